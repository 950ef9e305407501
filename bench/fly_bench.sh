#!/usr/bin/env bash
# Frames per second of `sphstream fly` from a LOD store, and what the pager contributes: an orbit
# of FRAMES frames rendered (1) with the node cache and prefetching (the default), (2) with
# prefetching off, (3) without a cache (every frame reads and decodes its whole cut), and
# (4) with --stand-ins (frames never wait for loads). Prints each run's summary line, the median
# time per frame spent getting particles, and the pager's totals.
# Usage: bench/fly_bench.sh STORE [FRAMES=24] [SIZE=256] [MODE=column] [QUALITY=2]
#   (needs build/sphstream; a store from bench/preprocess_scale.sh, e.g.
#    out/bench-preprocess/plummer-analytic-10000000.sphstore)
set -euo pipefail
cd "$(dirname "$0")/.."
store=${1:?usage: bench/fly_bench.sh STORE [FRAMES] [SIZE] [MODE] [QUALITY]}
frames=${2:-24}; size=${3:-256}; mode=${4:-column}; quality=${5:-2}
bin=${BUILD:-build}/sphstream
out=out/bench-fly
mkdir -p "$out"
extra=(); [[ $mode == column ]] || extra=(--log --tf magma)
run() {
  local name=$1; shift
  local log
  log=$( { /usr/bin/time -f "peak_rss_kb %M" $bin fly "$store" --orbit --frames "$frames" \
           --orbit-radius 12 --look-at 0,0,0 --fov 50 --width "$size" --height "$size" \
           --mode "$mode" "${extra[@]}" --quality "$quality" --raw "$out/$name-%03d.npy" \
           --stats "$out/$name.json" "$@"; } 2>&1 | grep -v '^fly: frame' | tr '\r' '\n' | grep -v '^fly: frame' )
  echo "== $name ($*)"
  echo "$log" | sed 's/^/  /'
  /usr/bin/python3 - "$out/$name.json" <<'PY'
import json, statistics, sys
d = json.load(open(sys.argv[1])); f = d["frames"]
rd = [x["stage_seconds"]["read"] for x in f]
loaded = [x["lod"]["pager"]["loaded"] for x in f]
print(f"  read per frame: median {statistics.median(rd):.3f} s, first {rd[0]:.3f} s; "
      f"nodes loaded while waiting: first {loaded[0]}, later median {statistics.median(loaded[1:] or [0])}; "
      f"particles/frame median {statistics.median(x['particles_read'] for x in f):.0f}")
PY
}
run cached
run no-prefetch --no-prefetch
run no-cache --cache 0 --no-prefetch
run stand-ins --stand-ins
