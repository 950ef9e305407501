#!/usr/bin/env bash
# The GPU node cache (`--gpu-cache`, runtime/gl/gpu_node_cache.h) on a fly-through: an orbit of
# FRAMES frames over a LOD store on the GL backend, with the cache (SIZE, default 4G) and without
# it (every frame prepares its splats on the host and uploads them), ROUNDS alternating rounds.
# Per run: median and p95 frame time after the first frame, bytes uploaded per frame against the
# cut's bytes (its particles at 24 B, as they are resident: gpu_node_bytes), host time per frame
# outside the GL stages (frame time less the GL stages: column depth, prepare (resident: compute
# passes), splat and readback; volume resample, raycast, readback, and resident depth and sort
# (compute passes, the slab buffers) or host setup (the slab buffers); what is left is the cut, the pager, the host preparation and uploads,
# writing the frame) per 10⁷ particles of the cut, nodes loaded per frame, peak RSS and GPU
# bytes.
# Usage: bench/gpu_cache_fly.sh STORE [FRAMES=60] [SIZE=512] [QUALITY=1] [ROUNDS=1]
#   CACHE=4G BACKEND=gl MODE=column (or dvr, iso, mixed) GRID=full (or adaptive);
#   RUNS="cached uncached" (either alone: a 10⁸ store's flight takes half an hour a run here);
#   OUT=out/bench-gpu-cache (where the frames and figures go);
#   extra fly options after the positional ones are not taken.
set -euo pipefail
cd "$(dirname "$0")/.."
store=${1:?usage: bench/gpu_cache_fly.sh STORE [FRAMES] [SIZE] [QUALITY] [ROUNDS]}
frames=${2:-60}; size=${3:-512}; quality=${4:-1}; rounds=${5:-1}
bin=${BUILD:-build}/sphstream
cache=${CACHE:-4G}; backend=${BACKEND:-gl}; mode=${MODE:-column}; grid=${GRID:-full}
out=${OUT:-out/bench-gpu-cache}; runs=${RUNS:-"cached uncached"}
mkdir -p "$out"
run() {  # NAME GPU_CACHE
  local name=$1 gpu=$2
  /usr/bin/time -f "%M" -o "$out/$name.rss" $bin fly "$store" --orbit --frames "$frames" \
    --orbit-radius 12 --look-at 0,0,0 --fov 50 --width "$size" --height "$size" \
    --quality "$quality" --backend "$backend" --mode "$mode" --grid "$grid" --gpu-cache "$gpu" \
    --raw "$out/$name-%03d.npy" \
    --stats "$out/$name.json" > /dev/null 2>&1
}
for r in $(seq 1 "$rounds"); do
  [[ " $runs " == *" cached "* ]] && run "cached-$r" "$cache"
  [[ " $runs " == *" uncached "* ]] && run "uncached-$r" 0
done
/usr/bin/python3 - "$out" "$rounds" "$mode" "$runs" <<'PY'
import json, statistics, sys
out, rounds, mode, runs = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4].split()
def p95(v):
    v = sorted(v); return v[min(len(v) - 1, int(round(0.95 * (len(v) - 1))))]
print("| run | frame median s | p95 s | uploaded/frame MB (median, after the 1st) | cut MB | "
      "uploaded / cut | host s/frame | host s per 10⁷ cut particles | cut particles | "
      "nodes loaded/frame | peak RSS MB | GPU MB |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for kind in runs:
    for r in range(1, rounds + 1):
        name = f"{kind}-{r}"
        d = json.load(open(f"{out}/{name}.json")); f = d["frames"]
        later = f[1:] or f
        t = [x["frame_seconds"] for x in later]
        up = [x["extra"].get("uploaded_bytes", 0) for x in later]
        cut = [24 * x["particles_read"] for x in later]
        if mode == "column":
            gl_stages = ["depth", "splat", "readback"] + (["prepare"] if kind == "cached" else [])
        else:  # the adaptive grid's stitching too; with the cache its bricks are GPU passes
            gl_stages = ["resample", "raycast", "readback", "stitch"] + (
                ["depth", "sort", "bricks"] if kind == "cached" else ["setup"])
        host = [x["frame_seconds"] - sum(x["stage_seconds"].get(s, 0.0) for s in gl_stages)
                for x in later]
        per = [h / (x["particles_read"] / 1e7) for h, x in zip(host, later)]
        loaded = [x["lod"]["pager"]["loaded"] for x in later]
        rss = int(open(f"{out}/{name}.rss").read().split()[-1]) / 1024
        gpu = max(x["gpu_bytes"] for x in f) / 2**20
        print(f"| {name} | {statistics.median(t):.3f} | {p95(t):.3f} | "
              f"{statistics.median(up) / 1e6:.2f} | {statistics.median(cut) / 1e6:.1f} | "
              f"{statistics.median(up) / statistics.median(cut):.4f} | {statistics.median(host):.4f} | "
              f"{statistics.median(per):.4f} | {statistics.median(x['particles_read'] for x in later):.0f} | "
              f"{statistics.median(loaded):.0f} | {rss:.0f} | {gpu:.0f} |")
PY
