# Sourced by sanitize.sh and fuzz.sh: how the sanitized binaries report. Leaks inside Mesa's
# llvmpipe and the EGL loader (allocated once per process, never freed by design) are
# suppressed by scripts/lsan.supp; the project's own leaks are not.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$here/lsan.supp:print_suppressions=0"
