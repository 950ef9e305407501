#!/usr/bin/env bash
# Whole-command A/B of the cpu column renderer between two builds on the column_cpu.sh scenes
# (Plummer sphere, 1024², eye at 6, fov 40; the data and exact images column_cpu.sh made in
# out/bench-column-N-1024): the builds alternate for ROUNDS rounds, so a shared machine's load
# falls on both; per (N, R) the medians of the wall times (-o PNG and --raw written), their
# ratio new/old, each build's rel. L2 against the exact image and its peak RSS.
# Usage: OLD=/path/to/old/build bench/column_ab.sh   (NEW defaults to build; SIZES, RADII, ROUNDS)
set -euo pipefail
cd "$(dirname "$0")/.."
old=${OLD:?set OLD to the other build directory}/sphstream
new=${NEW:-build}/sphstream
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| N | R | old s | new s | ratio | rel. L2 old / new | peak RSS MB old / new |"
echo "|---|---|---|---|---|---|---|"
for N in ${SIZES:-4000000 1000000}; do
  d=out/bench-column-$N-1024
  [[ -f $d/ref.npy ]] || { echo "$d/ref.npy missing: run bench/column_cpu.sh $N first" >&2; exit 1; }
  for R in ${RADII:-4 5 6 8 16}; do
    for ((i = 0; i < ${ROUNDS:-5}; i++)); do
      for tag in old new; do
        /usr/bin/time -f "%e %M" -a -o "$tmp/$tag.t" "${!tag}" render "$d/plummer.hdf5" \
          --width 1024 --height 1024 --eye 0,0,6 --look-at 0,0,0 --fov 40 --backend cpu \
          --splat-max-radius "$R" --raw "$tmp/$tag.npy" -o "$tmp/$tag.png" --force >/dev/null
      done
    done
    err() { $new compare "$tmp/$1.npy" "$d/ref.npy" --json | $py -c "import json,sys; print('%.3g' % json.load(sys.stdin)['rel_l2'])"; }
    $py - "$N" "$R" "$(err old)" "$(err new)" "$tmp" <<'PY'
import statistics, sys
N, R, eo, en, tmp = sys.argv[1:]
def load(tag):
    rows = [l.split() for l in open(f"{tmp}/{tag}.t") if l.strip()]
    return statistics.median(float(r[0]) for r in rows), max(int(r[1]) for r in rows) / 1024
(o, ro), (n, rn) = load("old"), load("new")
print(f"| {N} | {R} | {o:.3f} | {n:.3f} | x{n / o:.3f} | {eo} / {en} | {ro:.0f} / {rn:.0f} |")
PY
    rm -f "$tmp"/*.t
  done
done
