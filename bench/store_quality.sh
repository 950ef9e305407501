#!/usr/bin/env bash
# Error against run time of the LOD cut: one camera, renders from a store at several --quality λ,
# each beside its relative L2 error against the λ = 0 render (every original particle) and the
# particles it read. Column mode by default (the cut's error alone: the 2D splat LOD is off).
# Usage: bench/store_quality.sh STORE [SIZE=512] [MODE=column] [λ...=0.25 0.5 1 2 4 8]
#   (needs build/sphstream; BUILD=dir picks another build folder)
set -euo pipefail
cd "$(dirname "$0")/.."
store=${1:?usage: bench/store_quality.sh STORE [SIZE] [MODE] [λ...]}
size=${2:-512}; mode=${3:-column}; shift $(( $# < 3 ? $# : 3 ))
lambdas=("$@"); ((${#lambdas[@]})) || lambdas=(0.25 0.5 1 2 4 8)
bin=${BUILD:-build}/sphstream
out=out/bench-quality
mkdir -p "$out"
cam=(--eye 0,3,11 --look-at 0,0,0 --fov 50 --width "$size" --height "$size" --mode "$mode"
     --splat-max-radius 0 --resample-max-radius 0)
[[ $mode == column ]] || cam+=(--log --tf magma)
run() {  # λ → prints "seconds particles"
  local t0 t1
  t0=$(date +%s.%N)
  $bin render "$store" "${cam[@]}" --quality "$1" --raw "$out/q$1.npy" --stats "$out/q$1.json" >/dev/null
  t1=$(date +%s.%N)
  local particles
  particles=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['particles_read'])" "$out/q$1.json")
  awk -v a="$t0" -v b="$t1" -v p="$particles" 'BEGIN { printf "%.2f %d\n", b - a, p }'
}
read -r t_ref p_ref < <(run 0)
printf "%-8s %10s %12s %12s\n" quality seconds particles "rel. L2"
printf "%-8s %10s %12s %12s\n" 0 "$t_ref" "$p_ref" "(reference)"
for l in "${lambdas[@]}"; do
  read -r t p < <(run "$l")
  err=$($bin compare "$out/q$l.npy" "$out/q0.npy" --json | /usr/bin/python3 -c "import json,sys; print('%.3g' % json.load(sys.stdin)['rel_l2'])")
  printf "%-8s %10s %12s %12s\n" "$l" "$t" "$p" "$err"
done
