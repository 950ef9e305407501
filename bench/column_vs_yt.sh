#!/usr/bin/env bash
# Column density of an N-particle Plummer sphere at W×W: yt (bench/yt_column.py) beside
# sphstream's default GL column render, on the same snapshot as bench/column_vs_splash.sh (its
# output folder is reused, or the snapshot generated the same way). Prints each one's wall time
# (median of REPEAT runs of the whole process, so yt's Python start-up, import and particle
# index count, as sphstream's start-up and read do) and its relative L2 error against the
# analytic column density (bench/plummer_error.cpp). yt projects orthographically; its window is
# SPLASH's, the width our perspective camera sees at the sphere's centre (6·tan 20° = 2.184), so
# each image is held against its own exact answer (orthographic for yt, perspective for us).
# Usage: bench/column_vs_yt.sh [N=1000000] [W=1024] [REPEAT=3]
#   (needs build/sphstream, build/bench/plummer_error — BUILD=dir picks another build folder —
#    and python3-yt)
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-1000000}; W=${2:-1024}; REPEAT=${3:-3}
build=${BUILD:-build}
bin=$build/sphstream
py=/usr/bin/python3
/usr/bin/python3 -c 'import yt' 2>/dev/null || { echo "column_vs_yt.sh: yt is missing: apt-get install -y python3-yt" >&2; exit 1; }
out=out/bench-column-$N-$W
mkdir -p "$out"
[[ -f $out/plummer.hdf5 ]] || $bin generate plummer --n "$N" --seed 1 -o "$out/plummer.hdf5"
cam="--width $W --height $W --eye 0,0,6 --look-at 0,0,0 --fov 40"

median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
time_cmd() {  # seconds of wall time of "$@", median over REPEAT runs; the last run's output → $log
  for _ in $(seq "$REPEAT"); do
    local t0 t1; t0=$(date +%s.%N); "$@" >"$log" 2>&1 </dev/null || { cat "$log" >&2; echo "failed: $*" >&2; exit 1; }
    t1=$(date +%s.%N)
    awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f\n", b - a }'
  done | median
}

echo "# $N particles, ${W}x${W}, column density; $(nproc) cores"
log=$out/gl-default.log
t=$(time_cmd $bin render "$out/plummer.hdf5" $cam --backend gl --raw "$out/gl-default.npy" --stats "$out/gl-default.json")
echo "sphstream gl (default settings): ${t} s   $($build/bench/plummer_error --npy "$out/gl-default.npy" --fov 40 --distance 6)   device: $(grep -m1 '"device"' "$out/gl-default.json" | cut -d'"' -f4)"
log=$out/yt.log
t=$(time_cmd $py bench/yt_column.py "$out/plummer.hdf5" "$out/yt.pfm" "$W" 2.184)
echo "yt: ${t} s   $($build/bench/plummer_error --pfm "$out/yt.pfm" --half-width 2.184)"
sed 's/^/  yt (last run): /' "$log"
