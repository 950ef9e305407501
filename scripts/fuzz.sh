#!/usr/bin/env bash
# Runs every libFuzzer target for SECONDS each (default 60) on corpora seeded from tests/data,
# after building them (scripts/sanitize.sh --build-only: ASan + UBSan, clang). A crash, a leak,
# an error that does not name its file or an accepted non-finite particle fails the run; the
# input that did it is left in build-asan/fuzz/artifacts/. A SEGV inside libhdf5 itself (README,
# Limits) goes to build-asan/fuzz/library-faults/ once the Release program (build/) is shown to
# refuse it, and the campaign goes on. Usage: scripts/fuzz.sh [SECONDS]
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

# Whether the ASan report in log $1 is libhdf5 faulting on its own (README, Limits): a SEGV or
# BUS whose innermost frames, below any libc or sanitizer string routine, are all in libhdf5 and
# were entered from sphstream's HDF5 reader. A fault in our code, or a report of any other kind
# (an overflow, a leak, an error that does not name the file), is not.
library_fault() {
  awk '
    /ERROR: AddressSanitizer: (SEGV|BUS)/ { report = 1; next }
    report && /^ *#[0-9]+ / {
      if ($0 ~ /libhdf5(_serial)?\.so/) { in_lib = 1; next }
      if (!in_lib && ($0 ~ /sysdeps|libc\.so|__interceptor_|__asan_/)) next
      verdict = in_lib && ($0 ~ /formats\/hdf5_/)
      exit
    }
    report && /^$/ { exit }
    END { exit verdict ? 0 : 1 }
  ' "$1"
}

# The shipped program must refuse a library-fault input as the README says: exit 1 with one
# line naming the file (hdf5::CrashGuard, or an earlier check), leaving no output behind.
release_refuses() {
  local input="$1" out="$work/release-check.png" err
  [[ -x build/sphstream ]] || { echo "fuzz: build/sphstream missing (build Release first)"; return 1; }
  rm -f "$out"
  if err=$(build/sphstream render "$input" -o "$out" --width 16 --height 16 2>&1 >/dev/null); then
    echo "fuzz: Release accepted $input"; return 1
  fi
  [[ ! -e "$out" && "$err" == *"$input"* && $(wc -l <<<"$err") -eq 1 ]] && return 0
  echo "fuzz: Release did not refuse $input in one line naming it: $err"
  return 1
}

# Inputs run by the campaign in log $1 (libFuzzer prints it at exit, crash or not).
executed_units() {
  local n
  n=$(grep -m1 -oP 'stat::number_of_executed_units: \K[0-9]+' "$1" || true)
  echo "${n:-0}"
}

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
  # libhdf5 1.10 still dereferences NULL after some failed allocations (README, Limits), so a
  # random campaign can end on it within its minute. Such an input is kept in library-faults/,
  # checked against the Release program, and the campaign goes on with the corpus it has grown
  # for the time left; at most 8 restarts, so a flood of them cannot hide the other checks.
  deadline=$((SECONDS + seconds)) runs=0 faults=0
  while :; do
    left=$((deadline - SECONDS))
    ((left > 0)) || break
    if ASAN_OPTIONS="$options" "build-asan/fuzz/${target}_fuzz" "$corpus" "$work/seeds/$seeds" \
      -max_total_time="$left" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$work/artifacts/$target-" >"$log" 2>&1; then
      runs=$((runs + $(executed_units "$log")))
      break
    fi
    artifact=$(grep -m1 -oP 'Test unit written to \K\S+' "$log" || true)
    if [[ "$target" == hdf5_snapshot && -n "$artifact" ]] && library_fault "$log" &&
      release_refuses "$artifact" && ((faults < 8)); then
      faults=$((faults + 1))
      mkdir -p "$work/library-faults"
      mv "$artifact" "$work/library-faults/"
      runs=$((runs + $(executed_units "$log")))
      echo "fuzz: $target: libhdf5 faulted inside itself on $work/library-faults/$(basename "$artifact")" \
        "(in $(grep -m1 -oP ' in \K\S+(?= \(\S*libhdf5)' "$log" || echo '?')); Release refuses it naming the file; going on"
      continue
    fi
    status=1
    echo "fuzz: $target FAILED (log: $log)"
    grep -m5 -E "ERROR|fuzz:|runtime error|SUMMARY" "$log" || tail -20 "$log"
    break
  done
  cov=$(grep -oP '#[0-9]+\s+(DONE|pulse|NEW|REDUCE|INITED)\s+cov: \K[0-9]+' "$log" | tail -1 || echo "?")
  ft=$(grep -oP 'ft: \K[0-9]+' "$log" | tail -1 || echo "?")
  echo "fuzz: $target: ${runs} runs in ${seconds} s, coverage ${cov} edges, ${ft} features," \
    "corpus $(ls "$corpus" | wc -l) inputs, ${faults} libhdf5 faults"
done
exit $status
