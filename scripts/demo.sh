#!/usr/bin/env bash
# The demo: installs what is missing, builds, generates a Plummer sphere and renders it in every
# mode with the GL renderer (Mesa llvmpipe when there is no GPU), then prints where the images are.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
out=out/demo
mkdir -p "$out"
./build/sphstream generate plummer --n 200000 --seed 1 -o "$out/plummer.hdf5"
cam=(--width 768 --height 768 --eye 0,0,6 --look-at 0,0,0 --fov 40)
./build/sphstream render "$out/plummer.hdf5" "${cam[@]}" --mode column -o "$out/column.png" \
  --raw "$out/column.npy" --stats "$out/column.json"
./build/sphstream render "$out/plummer.hdf5" "${cam[@]}" --mode dvr --log --tf magma \
  -o "$out/dvr.png" --stats "$out/dvr.json"
./build/sphstream render "$out/plummer.hdf5" "${cam[@]}" --mode iso --iso 0.05,0.5 \
  --iso-opacity 0.5 -o "$out/iso.png" --stats "$out/iso.json"
./build/sphstream render "$out/plummer.hdf5" "${cam[@]}" --mode mixed --log --tf viridis \
  --iso 1.0 --iso-opacity 0.6 -o "$out/mixed.png" --stats "$out/mixed.json"
echo
echo "demo images (with .json statistics beside them):"
for f in column dvr iso mixed; do echo "  $(pwd)/$out/$f.png"; done
