#!/usr/bin/env bash
# Throughput and memory of `sphstream preprocess` at several input sizes under one memory budget:
# streams Plummer spheres to disk (`generate --smoothing analytic`, 4-file GADGET HDF5, kept in
# out/ for reruns), converts each with --memory BUDGET, and prints preprocess's own summary
# plus the peak RSS and wall time that /usr/bin/time measured for the whole process.
# Disk: about 56 B/particle of input, as much again in chunk files while preprocess runs, and
# ~17 B/particle of store (1e8: 13 GB at the peak).
# Usage: bench/preprocess_scale.sh [BUDGET=1G] [N...=1000000 10000000]   (needs build/sphstream)
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${1:-1G}; shift || true
sizes=("$@"); ((${#sizes[@]})) || sizes=(1000000 10000000)
bin=build/sphstream
out=out/bench-preprocess
mkdir -p "$out"
for n in "${sizes[@]}"; do
  base="$out/plummer-analytic-$n"
  files=$(( n >= 100000000 ? 16 : 4 ))
  if [[ ! -f "$base.0.hdf5" ]]; then
    gen=$( { /usr/bin/time -f "generate peak_rss_kb %M wall_s %e" $bin generate plummer --n "$n" \
             --smoothing analytic --files "$files" -o "$base.hdf5" >/dev/null; } 2>&1 | tail -1 )
    echo "n=$n $gen"
  fi
  in_bytes=$(cat "$base".*.hdf5 | wc -c)
  rm -f "$base.sphstore"
  log=$( { /usr/bin/time -f "peak_rss_kb %M wall_s %e" $bin preprocess "$base".*.hdf5 \
           -o "$base.sphstore" --memory "$budget"; } 2>&1 )
  store_bytes=$(wc -c < "$base.sphstore")
  echo "n=$n budget=$budget input_MB=$((in_bytes / 1000000)) store_MB=$((store_bytes / 1000000))"
  echo "$log" | tail -6 | sed 's/^/  /'
done
