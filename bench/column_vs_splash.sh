#!/usr/bin/env bash
# Column density of an N-particle Plummer sphere at W×W: sphstream's GL renderer (at several 2D
# level-of-detail settings), its exact CPU reference, and SPLASH on the same particles, in one run.
# Prints wall times (median of REPEAT runs), the relative L2 error of each GL image against the
# reference, and of every image (sphstream's and SPLASH's) against the analytic column density
# (bench/plummer_error.cpp). SPLASH projects orthographically; its window is set to the width our
# perspective camera sees at the sphere's centre (6·tan 20° = 2.184), so both spend their pixels on
# the same region.
# Usage: bench/column_vs_splash.sh [N=1000000] [W=1024] [REPEAT=3]   (needs build/sphstream, splash)
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-1000000}; W=${2:-1024}; REPEAT=${3:-3}
bin=build/sphstream
out=out/bench-column-$N-$W
mkdir -p "$out"
[[ -f $out/plummer.hdf5 ]] || $bin generate plummer --n "$N" --seed 1 -o "$out/plummer.hdf5"
[[ -f $out/plummer.gadget ]] || $bin generate plummer --n "$N" --seed 1 -o "$out/plummer.gadget" --format gadget1
cam="--width $W --height $W --eye 0,0,6 --look-at 0,0,0 --fov 40"

median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
time_cmd() {  # seconds of wall time of "$@", median over REPEAT runs
  for _ in $(seq "$REPEAT"); do
    local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1 </dev/null; t1=$(date +%s.%N)
    awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f\n", b - a }'
  done | median
}

echo "# $N particles, ${W}x${W}, column density; $(nproc) cores"
[[ -f $out/ref.npy ]] || { t=$(time_cmd $bin render "$out/plummer.hdf5" $cam --backend reference --raw "$out/ref.npy"); echo "reference (double, exact): ${t} s"; }
for r in 0 32 16 8; do
  t=$(time_cmd $bin render "$out/plummer.hdf5" $cam --backend gl --splat-max-radius $r --raw "$out/gl-$r.npy" --stats "$out/gl-$r.json")
  err=$($bin compare "$out/gl-$r.npy" "$out/ref.npy")
  ana=$(build/bench/plummer_error --npy "$out/gl-$r.npy" --fov 40 --distance 6)
  echo "gl splat-max-radius $r: ${t} s   vs reference: $err   $ana   device: $(grep -m1 '"device"' "$out/gl-$r.json" | cut -d'"' -f4)"
done
echo "reference: $(build/bench/plummer_error --npy "$out/ref.npy" --fov 40 --distance 6)"
if command -v splash >/dev/null; then
  # SPLASH 3.6: column 9 (density) rendered = column density; -p col reads col.limits, which
  # fixes the square window; -o pfm dumps the float pixel map.
  (cd "$out"
   printf ' -2.184 2.184\n -2.184 2.184\n -3 3\n' > col.limits
   for i in 4 5 6 7 8 9 10; do echo ' 0 0' >> col.limits; done
   t=$(time_cmd splash -p col -f gadget -x 1 -y 2 -r 9 --npix="$W" -dev /png -o pfm plummer.gadget)
   echo "splash: ${t} s   $(../../build/bench/plummer_error --pfm plummer.gadget_columndensity_proj.pfm --half-width 2.184)")
fi
