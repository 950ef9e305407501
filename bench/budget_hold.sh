#!/usr/bin/env bash
# #10's budget goal: `fly --target-ms T` over a LOD store, and the resting refinement.
# 1. An orbit of FRAMES frames (radius 12 about the origin, fov 50, SIZE², as
#    bench/gpu_cache_fly.sh flies) with --target-ms T: the frame time the target is for (acquire +
#    render, budget.measured_seconds), its median and p95, the share of frames within 1.5 T (all
#    frames, and after the first), the median particles, λ, grid scale and cut displacement.
# 2. A move-then-rest path (12 frames moving, then still): the frames at rest refine to the exact
#    frame; the last one's λ, grid scale and rel. L2 against `render` of its camera at --quality 1.
# Usage: bench/budget_hold.sh STORE [T=1000] [FRAMES=60] [SIZE=512] [MODE=column]
#   BACKEND=auto; OUT=out/bench-budget-hold
set -euo pipefail
cd "$(dirname "$0")/.."
store=${1:?usage: bench/budget_hold.sh STORE [T] [FRAMES] [SIZE] [MODE]}
target=${2:-1000}; frames=${3:-60}; size=${4:-512}; mode=${5:-column}
bin=${BUILD:-build}/sphstream
backend=${BACKEND:-auto}; out=${OUT:-out/bench-budget-hold}
mkdir -p "$out"
look=(--width "$size" --height "$size" --fov 50 --mode "$mode" --backend "$backend")
[[ $mode == column ]] || look+=(--log --tf magma)
$bin fly "$store" --orbit --frames "$frames" --orbit-radius 12 --look-at 0,0,0 "${look[@]}" \
  --target-ms "$target" --raw "$out/orbit-%03d.npy" --stats "$out/orbit.json" --force >/dev/null 2>&1
cat > "$out/rest.json" <<'JSON'
{"keyframes": [{"time": 0, "eye": [0, 0, 12], "look_at": [0, 0, 0], "fov": 50},
               {"time": 1, "eye": [7, 3, 9]}, {"time": 2, "eye": [7, 3, 9]},
               {"time": 3, "eye": [7, 3, 9]}]}
JSON
# Frame k at t = 3k/(n−1): n = 25 moves to t = 2 (k = 16), then rests for 8 frames.
$bin fly "$store" --path "$out/rest.json" --frames 25 "${look[@]}" --target-ms "$target" \
  --raw "$out/rest-%03d.npy" --stats "$out/rest-stats.json" --force >/dev/null 2>&1
/usr/bin/python3 - "$out" "$target" > "$out/camera.txt" <<'PY'
import json, sys
f = json.load(open(sys.argv[1] + "/rest-stats.json"))["frames"][-1]["camera"]
print(",".join(map(repr, f["eye"])), ",".join(map(repr, f["look_at"])), ",".join(map(repr, f["up"])))
PY
read -r eye at up < "$out/camera.txt"
$bin render "$store" "${look[@]}" --eye "$eye" --look-at "$at" --up "$up" --quality 1 \
  --raw "$out/rest-exact.npy" --force >/dev/null 2>&1
/usr/bin/python3 - "$out" "$target" <<'PY'
import json, statistics as st, sys
import numpy as np
out, target = sys.argv[1], float(sys.argv[2]) / 1000
f = json.load(open(out + "/orbit.json"))["frames"]
t = [x["budget"]["measured_seconds"] for x in f]
def p95(v):
    v = sorted(v); return v[min(len(v) - 1, int(round(0.95 * (len(v) - 1))))]
within = lambda v: sum(x <= 1.5 * target for x in v) / len(v)
err = [abs(x["budget"]["measured_seconds"] / x["budget"]["predicted_seconds"] - 1) for x in f[1:]]
print("| target ms | frames | median ms | p95 ms | within 1.5× (all) | within 1.5× (after the 1st) | "
      "median model error | median particles | median λ | median grid scale | median displacement px |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
print("| %.0f | %d | %.0f | %.0f | %.0f%% | %.0f%% | %.0f%% | %.0f | %.3g | %.3g | %.3g |" % (
    1e3 * target, len(f), 1e3 * st.median(t), 1e3 * p95(t), 100 * within(t), 100 * within(t[1:]),
    100 * st.median(err), st.median(x["particles_read"] for x in f),
    st.median(x["budget"]["quality"] for x in f), st.median(x["budget"]["grid_scale"] for x in f),
    st.median(x["budget"]["error_estimate"]["cut_displacement_px_rms"] for x in f)))
r = json.load(open(out + "/rest-stats.json"))["frames"]
last = r[-1]
a = np.load(out + "/rest-%03d.npy" % (len(r) - 1)); b = np.load(out + "/rest-exact.npy")
print()
print("rest: frames %d, resting from frame %d; per resting frame: λ %s, grid scale %s, particles %s" % (
    len(r), next(k for k, x in enumerate(r) if x["budget"]["resting"]),
    [round(x["budget"]["quality"], 3) for x in r if x["budget"]["resting"]],
    [round(x["budget"]["grid_scale"], 3) for x in r if x["budget"]["resting"]],
    [x["particles_read"] for x in r if x["budget"]["resting"]]))
print("last frame: λ %.3g, grid scale %.3g, rel. L2 against render --quality 1: %.3g" % (
    last["budget"]["quality"], last["budget"]["grid_scale"],
    np.linalg.norm(a - b) / np.linalg.norm(b)))
PY
