#!/usr/bin/env bash
# `fly --target-ms`: how close a frame-time target holds a fly-through's frames, against the
# same path without a target (every frame at --quality). An orbit of FRAMES frames around a
# Plummer store (N particles, made once under out/bench-budget), for each target in TARGETS
# (ms): the median and 90th-percentile frame time (acquire + render, what the target is for),
# the median |measured/predicted − 1| of the model, the median particles and λ per frame (the
# first two frames are warm-up and left out).
# Usage: bench/frame_budget.sh [N=2000000] [FRAMES=24] [SIZE=512] [MODE=column] [TARGETS="50 100 200"]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-2000000}; frames=${2:-24}; size=${3:-512}; mode=${4:-column}; targets=${5:-"50 100 200"}
bin=${BUILD:-build}/sphstream
out=out/bench-budget
mkdir -p "$out"
store=$out/plummer-$n.sphstore
if [[ ! -f $store ]]; then
  $bin generate plummer --n "$n" -o "$out/plummer-$n.hdf5" >/dev/null
  $bin preprocess "$out/plummer-$n.hdf5" -o "$store" >/dev/null 2>&1
fi
extra=(); [[ $mode == column ]] || extra=(--log --tf magma)
echo "| target ms | median frame ms | p90 frame ms | median model error | median particles | median λ |"
echo "|---|---|---|---|---|---|"
for t in none $targets; do
  opt=(); [[ $t == none ]] || opt=(--target-ms "$t")
  $bin fly "$store" --orbit --frames "$frames" --orbit-radius 6 --look-at 0,0,0 --fov 50 \
    --width "$size" --height "$size" --mode "$mode" "${extra[@]}" "${opt[@]}" \
    --raw "$out/f-%03d.npy" --stats "$out/budget-$t.json" --force >/dev/null 2>&1
  /usr/bin/python3 - "$out/budget-$t.json" "$t" <<'PY'
import json, statistics as st, sys
f = json.load(open(sys.argv[1]))["frames"][2:]
def pipeline(x):  # acquire + render: the budget's own measurement, else the same stages
    return x["budget"]["measured_seconds"] if "budget" in x else x["stage_seconds"]["read"] + x["stage_seconds"]["view_transform"] + x["stage_seconds"]["total"]
ms = sorted(1e3 * pipeline(x) for x in f)
err = [abs(x["budget"]["measured_seconds"] / x["budget"]["predicted_seconds"] - 1) for x in f if "budget" in x]
print("| %s | %.0f | %.0f | %s | %.0f | %.3g |" % (
    sys.argv[2], st.median(ms), ms[int(0.9 * (len(ms) - 1))], "%.0f%%" % (100 * st.median(err)) if err else "-",
    st.median(x["particles_read"] for x in f), st.median(x["lod"]["quality"] for x in f)))
PY
done
