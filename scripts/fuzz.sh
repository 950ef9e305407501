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
  # libFuzzer's own single-malloc limit (rss_limit_mb by default) is lifted for the same reason:
  # a 2 GiB buffer H5C_protect asked for on a corrupt local heap stopped a 10-minute campaign,
  # while the Release program refuses that file in 0.05 s and 18 MB, naming file and dataset;
  # -rss_limit_mb still bounds what is really used.
  options="$ASAN_OPTIONS" limits=()
  if [[ "$target" == hdf5_snapshot ]]; then
    options+=":suppressions=$PWD/scripts/asan_libhdf5.supp:allocator_may_return_null=1"
    limits=(-malloc_limit_mb=16384)
  fi
  if ! ASAN_OPTIONS="$options" "build-asan/fuzz/${target}_fuzz" "$corpus" "$work/seeds/$seeds" -max_total_time="$seconds" \
    -timeout=10 -rss_limit_mb=2048 "${limits[@]}" -print_final_stats=1 \
    -artifact_prefix="$work/artifacts/$target-" \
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
