#!/usr/bin/env bash
# Throughput and memory of `sphstream preprocess` at several input sizes under one memory budget:
# generates Plummer spheres (4-file GADGET HDF5, kept in out/ for reruns), converts each with
# --memory BUDGET, and prints preprocess's own summary line plus the peak RSS that /usr/bin/time
# measured for the whole process.
# Usage: bench/preprocess_scale.sh [BUDGET=1G] [N...=1000000 10000000]   (needs build/sphstream)
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${1:-1G}; shift || true
sizes=("$@"); ((${#sizes[@]})) || sizes=(1000000 10000000)
bin=build/sphstream
out=out/bench-preprocess
mkdir -p "$out"
for n in "${sizes[@]}"; do
  base="$out/plummer-$n.hdf5"
  [[ -f "$out/plummer-$n.0.hdf5" ]] || $bin generate plummer --n "$n" --files 4 -o "$base" >/dev/null
  in_bytes=$(cat "$out"/plummer-"$n".*.hdf5 | wc -c)
  rm -f "$out/plummer-$n.sphstore"
  log=$( { /usr/bin/time -f "peak_rss_kb %M wall_s %e" $bin preprocess "$out"/plummer-"$n".*.hdf5 \
           -o "$out/plummer-$n.sphstore" --memory "$budget"; } 2>&1 )
  store_bytes=$(wc -c < "$out/plummer-$n.sphstore")
  echo "n=$n budget=$budget input_MB=$((in_bytes / 1000000)) store_MB=$((store_bytes / 1000000))"
  echo "$log" | tail -6 | sed 's/^/  /'
done
