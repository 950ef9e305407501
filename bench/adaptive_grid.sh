#!/usr/bin/env bash
# Error against run time of the volume modes' discretisation: the full perspective grid (with its
# particle level of detail --resample-max-radius R) and the data-adaptive grid (--grid-cell c),
# each timed as the median of 3 frames of a still camera (`fly`, so shader compilation, which
# llvmpipe does at the first dispatch, is left out) and compared with the exact full-resolution
# double-precision reference. Pareto-optimal rows (no other row both faster and more accurate)
# are marked '*'. BASE=DIR adds the rows of another build's sphstream (e.g. an earlier commit)
# with its default settings, its error against its own exact reference.
# Scenes: `generate dambreak` (25k particles, 640x360, a few column heights away) in iso, mixed
# and dvr; a 1e5-particle Plummer sphere seen from outside at 384² in dvr.
# Usage: bench/adaptive_grid.sh [SCENE...=water plummer]   (needs build/sphstream; RADII and
#   CELLS override the R and c values tried). Adaptive rows use --grid-depth-finer 1 (the
#   default) but for 'finer=0'.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${BUILD:-build}/sphstream
out=out/bench-adaptive
mkdir -p "$out"
scenes=("$@"); ((${#scenes[@]})) || scenes=(water plummer)
py=/usr/bin/python3

[[ -f $out/water.hdf5 ]] || $bin generate dambreak -o "$out/water.hdf5" >/dev/null
[[ -f $out/plummer.hdf5 ]] || $bin generate plummer --n 100000 -o "$out/plummer.hdf5" >/dev/null

# frame TAG BIN INPUT ARGS... → prints "median_s resample_s raycast_s vertices samples"
frame() {  # the still camera of the scene being run ($scene of the loop below)
  local tag=$1 b=$2 input=$3; shift 3
  $b fly "$input" --path "$out/still-$scene.json" --frames 3 "$@" -o "$out/$tag-%02d.png" \
    --stats "$out/$tag.json" >"$out/$tag.log" 2>&1 || { echo "$tag failed: $(tail -1 "$out/$tag.log")" >&2; exit 1; }
  $py - "$out/$tag.json" <<'EOF'
import json, sys
frames = [f.get("render", f) for f in json.load(open(sys.argv[1]))["frames"]]
frames.sort(key=lambda f: f["stage_seconds"]["total"])
m = frames[len(frames) // 2]
st, ex = m["stage_seconds"], m.get("extra", {})
g = ex.get("grid", {})
verts = g.get("vertices_resampled", m["grid"]["columns"] * m["grid"]["rows"] * m["grid"]["slices"])
samples = ex.get("samples_marched_bound", m["grid"]["columns"] * m["grid"]["rows"] * m["grid"]["slices"])
print("%.3f %.3f %.3f %d %d" % (st["total"], st.get("resample", 0), st.get("raycast", 0), verts, samples))
EOF
}

error() { $bin compare "$1" "$2" --json | $py -c "import json,sys; print('%.3g' % json.load(sys.stdin)['rel_l2'])"; }

table() {  # rows "label seconds resample raycast vertices samples error" → marked table
  $py -c '
import sys
rows = [l.split() for l in sys.stdin if l.strip()]
print("| setting | median frame s | resample s | raycast s | vertices | samples | rel. L2 | pareto |")
print("|---|---|---|---|---|---|---|---|")
for r in rows:
    t, e = float(r[1]), float(r[6])
    dominated = any(float(o[1]) <= t and float(o[6]) <= e and (float(o[1]) < t or float(o[6]) < e) for o in rows)
    print("| %s | %s | %s | %s | %s | %s | %s | %s |" % (r[0], r[1], r[2], r[3], r[4], r[5], r[6], "" if dominated else "*"))
'
}

run_scene() {  # name input mode WIDTH HEIGHT camera... (the still path holds the same camera)
  local name=$1 input=$2 mode=$3 w=$4 h=$5; shift 5
  local cam=("$@" --width "$w" --height "$h") size=(--width "$w" --height "$h")
  local look=(--mode "$mode")
  [[ $mode == dvr ]] || look+=(--iso 500)
  [[ $name == plummer ]] && look+=(--log --iso 0.05)
  echo "### $name, $mode"
  $bin render "$input" "${cam[@]}" "${look[@]}" --backend reference --grid full \
    --raw "$out/$name-$mode-exact.npy" -o "$out/$name-$mode-exact.png" >/dev/null
  {
    if [[ -n ${BASE:-} ]]; then
      # Its own exact reference: shading and default absorption differ between commits.
      $BASE/sphstream render "$input" "${cam[@]}" "${look[@]}" --backend reference \
        --raw "$out/$name-$mode-base-exact.npy" -o "$out/$name-$mode-base-exact.png" >/dev/null
      read -r t rs rc v sm < <(frame "$name-$mode-base" "$BASE/sphstream" "$input" "${size[@]}" "${look[@]}" --raw "$out/$name-$mode-base-%02d.npy")
      echo "base $t $rs $rc $v $sm $(error "$out/$name-$mode-base-00.npy" "$out/$name-$mode-base-exact.npy")"
    fi
    for r in ${RADII:-0 8 16}; do
      read -r t rs rc v sm < <(frame "$name-$mode-full$r" "$bin" "$input" "${size[@]}" "${look[@]}" --grid full --resample-max-radius $r --raw "$out/$name-$mode-full$r-%02d.npy")
      echo "full,R=$r $t $rs $rc $v $sm $(error "$out/$name-$mode-full$r-00.npy" "$out/$name-$mode-exact.npy")"
    done
    for c in ${CELLS:-0.35 0.5 0.75 1 1.5 2 3}; do
      read -r t rs rc v sm < <(frame "$name-$mode-c$c" "$bin" "$input" "${size[@]}" "${look[@]}" --grid adaptive --grid-cell $c --raw "$out/$name-$mode-c$c-%02d.npy")
      echo "adaptive,c=$c $t $rs $rc $v $sm $(error "$out/$name-$mode-c$c-00.npy" "$out/$name-$mode-exact.npy")"
    done
    # The default c with depth lattices as coarse as the columns (before --grid-depth-finer).
    read -r t rs rc v sm < <(frame "$name-$mode-iso" "$bin" "$input" "${size[@]}" "${look[@]}" --grid adaptive --grid-depth-finer 0 --raw "$out/$name-$mode-iso-%02d.npy")
    echo "adaptive,finer=0 $t $rs $rc $v $sm $(error "$out/$name-$mode-iso-00.npy" "$out/$name-$mode-exact.npy")"
  } | table
  echo
}

for scene in "${scenes[@]}"; do
  case $scene in
    water)
      echo '{"keyframes": [{"time": 0, "eye": [3.5, 2.5, 6.5], "look_at": [0.5, 1, 0.26], "up": [0, 1, 0], "fov": 30}, {"time": 1, "eye": [3.5, 2.5, 6.5]}]}' >"$out/still-water.json"
      for mode in iso mixed dvr; do
        run_scene water "$out/water.hdf5" $mode 640 360 --eye 3.5,2.5,6.5 --look-at 0.5,1,0.26 --fov 30
      done ;;
    plummer)
      echo '{"keyframes": [{"time": 0, "eye": [0, 3, 11], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 50}, {"time": 1, "eye": [0, 3, 11]}]}' >"$out/still-plummer.json"
      # R = 0 (exact resampling of the outskirts' huge particles) takes ~100 s a frame here.
      RADII="8 16" CELLS="0.35 0.75 1.5 3" run_scene plummer "$out/plummer.hdf5" dvr 384 384 --eye 0,3,11 --look-at 0,0,0 --fov 50 ;;
  esac
done
