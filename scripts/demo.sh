#!/usr/bin/env bash
# The demo: installs what is missing, builds, generates a Plummer sphere and renders it in every
# mode with the GL renderer (Mesa llvmpipe when there is no GPU), a water column's free surface
# and signed pressure, converts the sphere into a LOD store
# and flies once around it from the store, renders the shared GADGET box from Python, then prints
# where the images and frames are.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
out=out/demo
mkdir -p "$out"
# Truncated at 5 scale radii so the camera, 12 scale radii away, is outside the data and the
# fitted depth range is tight.
./build/sphstream generate plummer --n 100000 --seed 1 --truncate 5 -o "$out/plummer.hdf5"
cam=(--eye 0,0,12 --look-at 0,0,0 --fov 50)
./build/sphstream render "$out/plummer.hdf5" "${cam[@]}" --width 768 --height 768 --mode column \
  -o "$out/column.png" --raw "$out/column.npy" --stats "$out/column.json"
vol=("${cam[@]}" --width 512 --height 512)
./build/sphstream render "$out/plummer.hdf5" "${vol[@]}" --mode dvr --log --tf magma \
  -o "$out/dvr.png" --stats "$out/dvr.json"
./build/sphstream render "$out/plummer.hdf5" "${vol[@]}" --mode iso --iso 0.02,0.2 \
  --iso-opacity 0.5 -o "$out/iso.png" --stats "$out/iso.json"
./build/sphstream render "$out/plummer.hdf5" "${vol[@]}" --mode mixed --log --tf viridis \
  --iso 0.2 --iso-opacity 0.6 -o "$out/mixed.png" --stats "$out/mixed.json"
# A fluid: a water column at rest (25k particles), its free surface as an iso-surface and its
# signed hydrostatic pressure in DVR, on the data-adaptive grid.
./build/sphstream generate dambreak -o "$out/water.hdf5"
wcam=(--eye 3.5,2.5,6.5 --look-at 0.5,1,0.26 --fov 30 --width 640 --height 360)
./build/sphstream render "$out/water.hdf5" "${wcam[@]}" --mode iso --iso 500 \
  -o "$out/water_iso.png" --stats "$out/water_iso.json"
./build/sphstream render "$out/water.hdf5" "${wcam[@]}" --mode dvr --field Pressure \
  -o "$out/water_pressure.png" --stats "$out/water_pressure.json"
# The out-of-core path: a LOD store, and an orbit from it through the pager (16 frames).
./build/sphstream preprocess "$out/plummer.hdf5" -o "$out/plummer.sphstore" --memory 256M
./build/sphstream fly "$out/plummer.sphstore" --orbit --frames 16 --orbit-radius 12 \
  --look-at 0,0,0 --fov 50 --width 256 --height 256 --quality 1 -o "$out/orbit/f%02d.png" \
  --stats "$out/orbit.json"
# From Python: the shared GADGET box's gas, read with h5py, rendered from the arrays.
PYTHONPATH=build/python /usr/bin/python3 - "$out/box.png" <<'PY'
import sys, h5py, sphstream
g = h5py.File("tests/data/gadget2-lcdm-gas-z0.hdf5")["PartType0"]
image = sphstream.render(g["Coordinates"][()], g["SmoothingLength"][()], 4.235, hsml="gadget", camera=sphstream.Camera(eye=(25000, 25000, 160000), look_at=(25000,) * 3, fov=30))
sphstream.save_png(sys.argv[1], image)
PY
echo
echo "demo images (with .json statistics beside them):"
for f in column dvr iso mixed water_iso water_pressure; do echo "  $(pwd)/$out/$f.png"; done
echo "  $(pwd)/$out/orbit/f00.png … f15.png (a fly-around from the LOD store)"
echo "  $(pwd)/$out/box.png (the GADGET box from Python: PYTHONPATH=build/python python3, import sphstream)"
