#!/usr/bin/env bash
# Error against run time of the column mode without a GPU: the native cpu renderer at several
# 2D level-of-detail settings (--splat-max-radius R), the GL renderer on Mesa llvmpipe at the
# default and at 8 px, and the exact double-precision reference, on one N-particle Plummer
# sphere at W×W (the camera of bench/column_vs_splash.sh), in one run. Per row: the whole
# command's wall time (median of REPEAT runs: start-up, HDF5 read, view transform, render,
# write), the projection alone (the renderer's stage total), peak RSS, the rel. L2 error against
# the exact image and against the analytic column density (bench/plummer_error.cpp). Rows on the
# Pareto front of (whole time, error vs exact) are marked '*'. The peers are measured beside it
# by column_vs_sphviewer2.sh (py-sphviewer2, built from its source), column_vs_splash.sh and
# column_vs_yt.sh; pynbody and swiftsimio, not Debian packages either, are quoted from issue #8
# in bench/results/column_cpu.md.
# Usage: bench/column_cpu.sh [N=1000000] [W=1024] [REPEAT=3]   (RADII overrides the R tried)
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-1000000}; W=${2:-1024}; REPEAT=${3:-3}
build=${BUILD:-build}
bin=$build/sphstream
py=/usr/bin/python3
out=out/bench-column-$N-$W
mkdir -p "$out"
[[ -f $out/plummer.hdf5 ]] || $bin generate plummer --n "$N" --seed 1 -o "$out/plummer.hdf5" >/dev/null
cam=(--width "$W" --height "$W" --eye 0,0,6 --look-at 0,0,0 --fov 40)
[[ -f $out/ref.npy ]] || $bin render "$out/plummer.hdf5" "${cam[@]}" --backend reference --raw "$out/ref.npy" >/dev/null

# row LABEL TAG ARGS... → "label whole_s projection_s rss_mb rel_l2 analytic_l2"
row() {
  local label=$1 tag=$2; shift 2
  local times=() rss=0
  for _ in $(seq "$REPEAT"); do
    local t0 t1
    t0=$(date +%s.%N)
    /usr/bin/time -f "%M" -o "$out/$tag.rss" "$bin" render "$out/plummer.hdf5" "${cam[@]}" "$@" \
      --raw "$out/$tag.npy" --stats "$out/$tag.json" >"$out/$tag.log" 2>&1 </dev/null ||
      { cat "$out/$tag.log" >&2; exit 1; }
    t1=$(date +%s.%N)
    times+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')")
    rss=$(tail -1 "$out/$tag.rss")
  done
  local whole proj err ana
  whole=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  proj=$($py -c "import json,sys; print('%.3f' % json.load(open(sys.argv[1]))['stage_seconds']['total'])" "$out/$tag.json")
  err=$($bin compare "$out/$tag.npy" "$out/ref.npy" --json | $py -c "import json,sys; print('%.3g' % json.load(sys.stdin)['rel_l2'])")
  ana=$($build/bench/plummer_error --npy "$out/$tag.npy" --fov 40 --distance 6 | awk '{print $2}')
  echo "$label $whole $proj $((rss / 1024)) $err ${ana:-nan}"
}

echo "# $N particles, ${W}x${W}, column density; $(nproc) cores; $(date -u +%F)"
{
  for r in ${RADII:-4 6 8 12 16 32 0}; do row "cpu,R=$r" "cpu-$r" --backend cpu --splat-max-radius "$r"; done
  row "gl,R=16" gl-16 --backend gl --splat-max-radius 16
  row "gl,R=8" gl-8 --backend gl --splat-max-radius 8
} | $py -c '
import sys
rows = [l.split() for l in sys.stdin if l.strip()]
print("| setting | whole command s | projection s | peak RSS MB | rel. L2 vs exact | rel. L2 vs analytic | pareto |")
print("|---|---|---|---|---|---|---|")
for r in rows:
    t, e = float(r[1]), float(r[4])
    dominated = any(float(o[1]) <= t and float(o[4]) <= e and (float(o[1]) < t or float(o[4]) < e) for o in rows)
    print("| %s | %s | %s | %s | %s | %s | %s |" % (r[0], r[1], r[2], r[3], r[4], r[5], "" if dominated else "*"))
'
