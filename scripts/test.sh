#!/usr/bin/env bash
# The test suite: installs what is missing, builds, runs every test (GoogleTest through ctest).
# GL tests run on Mesa llvmpipe through headless EGL when there is no GPU. Then the same suite
# under ASan + UBSan (build-asan/, scripts/sanitize.sh) and each fuzz target for a minute
# (scripts/fuzz.sh; SPHSTREAM_FUZZ_SECONDS to change, 0 to skip).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j2 --timeout 900
bash scripts/sanitize.sh
fuzz_seconds="${SPHSTREAM_FUZZ_SECONDS:-60}"
if ((fuzz_seconds > 0)); then bash scripts/fuzz.sh "$fuzz_seconds"; fi
