#!/usr/bin/env bash
# Speed-up of this build's volume modes (their defaults: the adaptive grid) over an earlier
# build's defaults, on the scenes of bench/adaptive_grid.sh, measured so that a shared machine's
# changing load cancels: the two builds alternate for ROUNDS rounds (default 3), each a 3-frame
# still fly-through whose median frame counts; the table gives each build's median over the
# rounds and the median and range of the per-round ratios. Errors are adaptive_grid.sh's.
# Usage: BASE=<build dir of the earlier commit> bench/adaptive_speedup.sh
set -euo pipefail
cd "$(dirname "$0")/.."
: "${BASE:?BASE=<build dir of the earlier commit>}"
bin=${BUILD:-build}/sphstream
out=out/bench-adaptive
mkdir -p "$out"
py=/usr/bin/python3
rounds=${ROUNDS:-3}
[[ -f $out/water.hdf5 ]] || $bin generate dambreak -o "$out/water.hdf5" >/dev/null
[[ -f $out/plummer.hdf5 ]] || $bin generate plummer --n 100000 -o "$out/plummer.hdf5" >/dev/null
echo '{"keyframes": [{"time": 0, "eye": [3.5, 2.5, 6.5], "look_at": [0.5, 1, 0.26], "up": [0, 1, 0], "fov": 30}, {"time": 1, "eye": [3.5, 2.5, 6.5]}]}' >"$out/still-water.json"
echo '{"keyframes": [{"time": 0, "eye": [0, 3, 11], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 50}, {"time": 1, "eye": [0, 3, 11]}]}' >"$out/still-plummer.json"

median_frame() {  # BIN INPUT PATH ARGS... → median frame seconds of a 3-frame fly
  local b=$1 input=$2 path=$3; shift 3
  $b fly "$input" --path "$path" --frames 3 "$@" -o "$out/speedup-%02d.png" \
    --stats "$out/speedup.json" >"$out/speedup.log" 2>&1 || { echo "failed: $(tail -1 "$out/speedup.log")" >&2; exit 1; }
  $py -c "
import json, sys
t = sorted(f.get('render', f)['stage_seconds']['total'] for f in json.load(open(sys.argv[1]))['frames'])
print(t[len(t) // 2])" "$out/speedup.json"
}

echo "| scene (mode) | base median s | this build median s | speed-up, median (range) of $rounds rounds |"
echo "|---|---|---|---|"
row() {  # LABEL INPUT PATH ARGS...
  local label=$1 input=$2 path=$3; shift 3
  local b=() n=()
  for ((r = 0; r < rounds; ++r)); do
    b+=("$(median_frame "$BASE/sphstream" "$input" "$path" "$@")")
    n+=("$(median_frame "$bin" "$input" "$path" "$@")")
  done
  $py -c "
import statistics as st, sys
r = int(sys.argv[2]); v = list(map(float, sys.argv[3:])); b, n = v[:r], v[r:]
q = [x / y for x, y in zip(b, n)]
print('| %s | %.3f | %.3f | %.1fx (%.1f-%.1f) |' % (sys.argv[1], st.median(b), st.median(n), st.median(q), min(q), max(q)))
" "$label" "$rounds" "${b[@]}" "${n[@]}"
}
water=(--width 640 --height 360)
for mode in iso mixed dvr; do
  look=(--mode "$mode")
  [[ $mode == dvr ]] || look+=(--iso 500)
  row "dam break 640x360 ($mode)" "$out/water.hdf5" "$out/still-water.json" "${water[@]}" "${look[@]}"
done
row "Plummer 1e5 384x384 (dvr)" "$out/plummer.hdf5" "$out/still-plummer.json" --width 384 --height 384 \
  --mode dvr --log
