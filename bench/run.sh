#!/usr/bin/env bash
# The benchmark suite as one command (bench/suite/run.py): throughput, memory, frames, error
# against run time and peers into DIR/results.json, its plots and DIR/REPORT.md.
#   bench/run.sh -o DIR [--quick] [--sizes 1e6,1e7,1e8] [--peers] [--gpu] [--compare OLD.json]
set -euo pipefail
cd "$(dirname "$0")/.."
exec /usr/bin/python3 bench/suite/run.py "$@"
