#!/usr/bin/env bash
# The test suite: installs what is missing, builds, runs every test (GoogleTest through ctest).
# GL tests run on Mesa llvmpipe through headless EGL when there is no GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j2 --timeout 900
