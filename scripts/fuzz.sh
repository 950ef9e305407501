#!/usr/bin/env bash
# Runs every libFuzzer target for SECONDS each (default 60) on corpora seeded from tests/data,
# after building them (scripts/sanitize.sh --build-only: ASan + UBSan, clang). A crash, a leak,
# an error that does not name its file or an accepted non-finite particle fails the run; the
# input that did it is left in build-asan/fuzz/artifacts/. Usage: scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
bash scripts/sanitize.sh --build-only
source scripts/sanitizer_env.sh
work=build-asan/fuzz
mkdir -p "$work/artifacts"
if [[ ! -d "$work/seeds" ]]; then
  build-asan/fuzz/make_seeds tests/data "$work/seeds.tmp" && mv "$work/seeds.tmp" "$work/seeds"
fi
status=0
for target in hdf5_snapshot gadget_snapshot raw_snapshot store; do
  case "$target" in
    hdf5_snapshot) seeds=hdf5 ;; gadget_snapshot) seeds=gadget ;; raw_snapshot) seeds=raw ;;
    store) seeds=store ;;
  esac
  corpus="$work/corpus/$target"
  mkdir -p "$corpus"
  log="$work/$target.log"
  # -rss_limit_mb: a header's declared count may not make the reader allocate past it;
  # -timeout: no input may take longer than 10 s (a hang).
  # For the HDF5 target only (README, Limits): libhdf5's own out-of-bounds reads on corrupt
  # metadata are suppressed (scripts/asan_libhdf5.supp), and a failed malloc returns NULL as it
  # does outside ASan (libhdf5 sizes allocations from corrupt metadata, 0x808080808080858 bytes
  # in H5C_protect, and fails cleanly when refused); a std::bad_alloc must still name the file.
  # Allocations past 1 GiB fail there too (max_allocation_size_mb), as a smaller machine's would:
  # libhdf5 asked for 2 GiB and more on corrupt local heaps, which stopped 10-minute campaigns
  # (libFuzzer's single-malloc limit, or ASan poisoning the buffer for 56 s), while the Release
  # program refuses those files in 0.06 s and 18 MB, naming file and dataset.
  options="$ASAN_OPTIONS"
  if [[ "$target" == hdf5_snapshot ]]; then
    options+=":suppressions=$PWD/scripts/asan_libhdf5.supp:allocator_may_return_null=1"
    options+=":max_allocation_size_mb=1024"
  fi
  if ! ASAN_OPTIONS="$options" "build-asan/fuzz/${target}_fuzz" "$corpus" "$work/seeds/$seeds" -max_total_time="$seconds" \
    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$work/artifacts/$target-" \
    >"$log" 2>&1; then
    status=1
    echo "fuzz: $target FAILED (log: $log)"
    grep -m5 -E "ERROR|fuzz:|runtime error|SUMMARY" "$log" || tail -20 "$log"
  fi
  runs=$(grep -m1 -oP 'stat::number_of_executed_units: \K[0-9]+' "$log" || echo "?")
  cov=$(grep -oP '#[0-9]+\s+(DONE|pulse|NEW|REDUCE|INITED)\s+cov: \K[0-9]+' "$log" | tail -1 || echo "?")
  ft=$(grep -oP 'ft: \K[0-9]+' "$log" | tail -1 || echo "?")
  echo "fuzz: $target: ${runs} runs in ${seconds} s, coverage ${cov} edges, ${ft} features, corpus $(ls "$corpus" | wc -l) inputs"
done
exit $status
