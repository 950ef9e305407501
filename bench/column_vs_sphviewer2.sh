#!/usr/bin/env bash
# Column density of an N-particle Plummer sphere at 1024²: sphstream's cpu renderer beside
# py-sphviewer2 (Benitez-Llambay 2025, the fastest CPU tool issue #8 names), measured in one run
# on the same snapshot (the one bench/column_cpu.sh makes). py-sphviewer2 is not a Debian package
# and these machines reach no package index, so it is built from its source (SRC, a checkout of
# github.com/alejandrobll/py-sphviewer2, e.g. from the tool library's `fetch`) into a virtual
# environment over Debian's numpy, h5py, scipy and pybind11:
#   python3 -m venv --system-site-packages VENV
#   VENV/bin/pip install --no-deps --no-build-isolation --no-index SRC
# The tools alternate for ROUNDS rounds, so a shared machine's load falls on all of them; per row
# the medians of the whole process's wall time (start-up, read, projection, writing the image:
# see below) and of the projection alone (sphstream: the renderer's stage total, prepare + bin + splat +
# upsample, not the read, the depth fit or the write; py-sphviewer2: project + collapse),
# the peak RSS, and the rel. L2 error against the exact image of its own geometry and against the
# analytic column density (bench/plummer_error.cpp).
# Geometry: sphstream renders the benchmark's perspective camera (eye 0,0,6, fov 40); py-sphviewer2
# projects only orthographically, over SPLASH's and yt's window |x|, |y| <= 2.184 (what the
# camera sees at the centre). Its exact image is the reference backend's from eye 0,0,10⁵ with
# the fov that spans that window (rays parallel to 2·10⁻⁵ rad). Its kernel is fixed in its core
# ((1 − R²/H²)^{3/2} in projection, not M4: most of its error against the exact image); its own
# level-of-detail error is its image against its full-resolution deposition (--full, r_min = r_max).
# Usage: SRC=path/to/py-sphviewer2 bench/column_vs_sphviewer2.sh [N=4000000] [ROUNDS=5]
#   (VENV=out/venv-sphviewer2, RADII="5 6" the cpu rows, CELLS="4" py-sphviewer2's cells per h,
#    THREADS="2" its threads; needs build/sphstream, build/bench/plummer_error)
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-4000000}; ROUNDS=${2:-5}; W=1024
build=${BUILD:-build}
bin=$build/sphstream
py=/usr/bin/python3
venv=${VENV:-out/venv-sphviewer2}
if ! "$venv/bin/python" -c 'import sphviewer2' 2>/dev/null; then
  [[ -n ${SRC:-} ]] || { echo "column_vs_sphviewer2.sh: no py-sphviewer2 in $venv; set SRC to its source" >&2; exit 1; }
  $py -c 'import pybind11, scipy, h5py' 2>/dev/null ||
    { echo "column_vs_sphviewer2.sh: needs apt-get install -y python3-pybind11 python3-scipy python3-h5py" >&2; exit 1; }
  $py -m venv --system-site-packages "$venv"
  "$venv/bin/pip" install --no-deps --no-build-isolation --no-index "$SRC" >"$venv.log" 2>&1 ||
    { cat "$venv.log" >&2; exit 1; }
fi
out=out/bench-column-$N-$W
mkdir -p "$out"
snap=$out/plummer.hdf5
cam=(--width $W --height $W --eye 0,0,6 --look-at 0,0,0 --fov 40)
hw=2.184  # 6·tan 20°
[[ -f $snap ]] || $bin generate plummer --n "$N" --seed 1 -o "$snap" >/dev/null
[[ -f $out/ref.npy ]] || $bin render "$snap" "${cam[@]}" --backend reference --raw "$out/ref.npy" >/dev/null
ortho_fov=$($py -c "import math; print(repr(2 * math.degrees(math.atan($hw / 1e5))))")
[[ -f $out/ref-ortho.npy ]] ||
  $bin render "$snap" --width $W --height $W --eye 0,0,100000 --look-at 0,0,0 --fov "$ortho_fov" \
    --backend reference --raw "$out/ref-ortho.npy" >/dev/null
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Each row: a tag, then its command; the projection seconds are read from what it wrote.
declare -A cmd
tags=()
# Two outputs each: the raw image alone (sphstream's .npy, py-sphviewer2's PFM), and with a PNG
# as well (sphstream's -o; py-sphviewer2 through matplotlib, which a user of it needs for one).
for r in ${RADII:-5 6}; do
  tags+=("cpu-R$r-raw" "cpu-R$r-png")
  cmd["cpu-R$r-raw"]="$bin render $snap ${cam[*]} --backend cpu --splat-max-radius $r --raw $tmp/cpu-R$r-raw.npy --stats $tmp/cpu-R$r-raw.json --force"
  cmd["cpu-R$r-png"]="$bin render $snap ${cam[*]} --backend cpu --splat-max-radius $r -o $tmp/cpu-R$r.png --raw $tmp/cpu-R$r-png.npy --stats $tmp/cpu-R$r-png.json --force"
done
for c in ${CELLS:-4}; do
  for t in ${THREADS:-2}; do
    tags+=("sphviewer2-c$c-t$t-raw" "sphviewer2-c$c-t$t-png")
    cmd["sphviewer2-c$c-t$t-raw"]="$venv/bin/python bench/sphviewer2_column.py $snap $tmp/sphviewer2-c$c-t$t-raw.pfm --half-width $hw --cells-per-h $c --threads $t"
    cmd["sphviewer2-c$c-t$t-png"]="$venv/bin/python bench/sphviewer2_column.py $snap $tmp/sphviewer2-c$c-t$t-png.pfm --half-width $hw --cells-per-h $c --threads $t --png $tmp/sphviewer2-c$c-t$t.png"
  done
done
for ((i = 0; i < ROUNDS; i++)); do
  for tag in "${tags[@]}"; do
    t0=$(date +%s.%N)
    /usr/bin/time -f "%M" -o "$tmp/$tag.rss" ${cmd[$tag]} >"$tmp/$tag.log" 2>&1 </dev/null ||
      { cat "$tmp/$tag.log" >&2; exit 1; }
    t1=$(date +%s.%N)
    echo "$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }') $(tail -1 "$tmp/$tag.rss")" >>"$tmp/$tag.t"
    case $tag in
      cpu-*) $py -c "import json,sys; print('%.3f' % json.load(open(sys.argv[1]))['stage_seconds']['total'])" "$tmp/$tag.json" ;;
      *) sed -n 's/.*projection \([0-9.]*\) s.*/\1/p' "$tmp/$tag.log" ;;
    esac >>"$tmp/$tag.p"
  done
done
$venv/bin/python bench/sphviewer2_column.py "$snap" "$tmp/sphviewer2-full.pfm" --half-width $hw --full --threads 2 >/dev/null

echo "# $N particles, ${W}x${W}, column density; $(nproc) cores; $ROUNDS alternating rounds; $(date -u +%F)"
echo "| tool, setting | whole command s | projection s | peak RSS MB | rel. L2 vs exact | rel. L2 vs analytic | LOD error (vs own full resolution) |"
echo "|---|---|---|---|---|---|---|"
for tag in "${tags[@]}"; do
  case $tag in
    cpu-*)
      exact=$($bin compare "$tmp/$tag.npy" "$out/ref.npy" --json | $py -c "import json,sys; print('%.3g' % json.load(sys.stdin)['rel_l2'])")
      ana=$($build/bench/plummer_error --npy "$tmp/$tag.npy" --fov 40 --distance 6 | awk '{print $2}')
      lod=$exact ;;
    *)
      read -r exact lod < <($py - "$tmp/$tag.pfm" "$out/ref-ortho.npy" "$tmp/sphviewer2-full.pfm" <<'PY'
import sys
import numpy as np
sys.path.insert(0, "bench")
from pfm_image import read_pfm
img, full = read_pfm(sys.argv[1]), read_pfm(sys.argv[3])
ref = np.load(sys.argv[2]).astype(np.float64)[::-1]  # .npy row 0 is the top; PFM's the bottom
l2 = lambda a, b: np.sqrt(((a - b) ** 2).sum() / (b ** 2).sum())
print("%.3g %.3g" % (l2(img, ref), l2(img, full)))
PY
)
      ana=$($build/bench/plummer_error --pfm "$tmp/$tag.pfm" --half-width $hw | awk '{print $2}') ;;
  esac
  $py - "$tag" "$tmp/$tag.t" "$tmp/$tag.p" "$exact" "$ana" "$lod" <<'PY'
import statistics, sys
tag, tfile, pfile, exact, ana, lod = sys.argv[1:]
rows = [l.split() for l in open(tfile) if l.strip()]
proj = [float(l) for l in open(pfile) if l.strip()]
whole = statistics.median(float(r[0]) for r in rows)
rss = max(int(r[1]) for r in rows) / 1024
print(f"| {tag} | {whole:.3f} | {statistics.median(proj):.3f} | {rss:.0f} | {exact} | {ana} | {lod} |")
PY
done
