#!/usr/bin/env bash
# Configures and builds sphstream (Release) into build/; the program lands at build/sphstream.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
