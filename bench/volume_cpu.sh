#!/usr/bin/env bash
# The cpu backend's volume modes against GL (on this machine: Mesa llvmpipe) at equal settings
# (the defaults: the adaptive grid), on the scenes of bench/adaptive_grid.sh: the dam break
# 640x360 in iso, mixed and dvr, and a 1e5-particle Plummer sphere at 384² in dvr. The backends
# alternate for ROUNDS rounds (default 3), each a 3-frame still fly-through whose median frame
# counts (GL's shader compilation at the first frame is left out), so a shared machine's load
# cancels in the per-round ratios; errors are rel. L2 of the first frame against the exact
# full-resolution double-precision reference (made once, kept in out/bench-adaptive), peak RSS
# is the fly command's.
# Usage: bench/volume_cpu.sh   (needs build/sphstream)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${BUILD:-build}/sphstream
out=out/bench-adaptive
mkdir -p "$out"
py=/usr/bin/python3
rounds=${ROUNDS:-3}
[[ -f $out/water.hdf5 ]] || $bin generate dambreak -o "$out/water.hdf5" >/dev/null
[[ -f $out/plummer.hdf5 ]] || $bin generate plummer --n 100000 -o "$out/plummer.hdf5" >/dev/null
echo '{"keyframes": [{"time": 0, "eye": [3.5, 2.5, 6.5], "look_at": [0.5, 1, 0.26], "up": [0, 1, 0], "fov": 30}, {"time": 1, "eye": [3.5, 2.5, 6.5]}]}' >"$out/still-water.json"
echo '{"keyframes": [{"time": 0, "eye": [0, 3, 11], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 50}, {"time": 1, "eye": [0, 3, 11]}]}' >"$out/still-plummer.json"

# fly_frame TAG INPUT PATH ARGS... → "median_frame_s resample_s raycast_s peak_rss_mb"
fly_frame() {
  local tag=$1 input=$2 path=$3; shift 3
  rm -f "$out/$tag"-*.npy
  /usr/bin/time -f "%M" -o "$out/$tag.rss" $bin fly "$input" --path "$path" --frames 3 "$@" \
    -o "$out/$tag-%02d.png" --raw "$out/$tag-%02d.npy" --stats "$out/$tag.json" --force \
    >"$out/$tag.log" 2>&1 || { echo "$tag failed: $(tail -1 "$out/$tag.log")" >&2; exit 1; }
  $py - "$out/$tag.json" "$out/$tag.rss" <<'EOF'
import json, sys
frames = sorted((f.get("render", f) for f in json.load(open(sys.argv[1]))["frames"]),
                key=lambda f: f["stage_seconds"]["total"])
st = frames[len(frames) // 2]["stage_seconds"]
print("%.4f %.4f %.4f %.0f" % (st["total"], st.get("resample", 0), st.get("raycast", 0),
                               int(open(sys.argv[2]).read().split()[-1]) / 1024))
EOF
}

error() { $bin compare "$1" "$2" --json | $py -c "import json,sys; print('%.3g' % json.load(sys.stdin)['rel_l2'])"; }

echo "| scene (mode) | gl median frame s (resample, raycast) | cpu median frame s (resample, raycast) | cpu speed-up, median (range) of $rounds rounds | rel. L2 gl / cpu vs exact | peak RSS MB gl / cpu |"
echo "|---|---|---|---|---|---|"
row() {  # LABEL NAME INPUT PATH ARGS...
  local label=$1 name=$2 input=$3 path=$4; shift 4
  local exact=$out/$name-exact.npy g=() c=()
  if [[ ! -f $exact ]]; then
    local cam
    cam=$($py -c "
import json, sys; k = json.load(open(sys.argv[1]))['keyframes'][0]
print('--eye %s --look-at %s --up %s --fov %s' % tuple(','.join(map(str, k[x])) if isinstance(k[x], list) else k[x] for x in ('eye', 'look_at', 'up', 'fov')))" "$path")
    # shellcheck disable=SC2086
    $bin render "$input" $cam "$@" --backend reference --grid full --raw "$exact" \
      -o "$out/$name-exact.png" >/dev/null
  fi
  for ((r = 0; r < rounds; ++r)); do
    g+=("$(fly_frame "vcpu-$name-gl" "$input" "$path" --backend gl "$@")")
    c+=("$(fly_frame "vcpu-$name-cpu" "$input" "$path" --backend cpu "$@")")
  done
  local eg ec
  eg=$(error "$out/vcpu-$name-gl-00.npy" "$exact")
  ec=$(error "$out/vcpu-$name-cpu-00.npy" "$exact")
  $py -c "
import statistics as st, sys
label, r, eg, ec = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
rows = [list(map(float, x.split())) for x in sys.argv[5:]]
g, c = rows[:r], rows[r:]
q = [a[0] / b[0] for a, b in zip(g, c)]
med = lambda rs, k: st.median(x[k] for x in rs)
print('| %s | %.3f (%.3f, %.3f) | %.3f (%.3f, %.3f) | %.1fx (%.1f-%.1f) | %s / %s | %.0f / %.0f |' % (
    label, med(g, 0), med(g, 1), med(g, 2), med(c, 0), med(c, 1), med(c, 2), st.median(q), min(q),
    max(q), eg, ec, med(g, 3), med(c, 3)))
" "$label" "$rounds" "$eg" "$ec" "${g[@]}" "${c[@]}"
}
water=(--width 640 --height 360)
for mode in iso mixed dvr; do
  look=(--mode "$mode")
  [[ $mode == dvr ]] || look+=(--iso 500)
  row "dam break 640x360 ($mode)" "water-$mode" "$out/water.hdf5" "$out/still-water.json" \
    "${water[@]}" "${look[@]}"
done
row "Plummer 1e5 384x384 (dvr)" "plummer-dvr" "$out/plummer.hdf5" "$out/still-plummer.json" \
  --width 384 --height 384 --mode dvr --log
