#!/usr/bin/env bash
# Real data against an established tool: the column density of the whole GADGET-2 cosmological
# box (shared/data, 32³ gas, periodic) from sphstream with --periodic auto, against yt's periodic
# SPH projection of the same file. sphstream's camera is perspective, so it sits 200 box sides
# away on +z with the field of view that shows [0, L]² at the box's mid-plane: magnification
# varies by ±L/(2D) = ±0.25% across the box's depth. Prints the image integrals against the
# box's mass, the relative L2 per pixel and over 2×2 … 8×8 pixel blocks, the median pixel ratio
# and the mean ratio along the image edges (where the periodic wrap matters).
# Usage: bench/box_vs_yt.sh [N=128] [SNAPSHOT=../shared/data/gadget2-lcdm-gas-z0.hdf5]
#   (needs build/sphstream — BUILD=dir picks another folder — and python3-yt)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-128}
snap=${2:-../shared/data/gadget2-lcdm-gas-z0.hdf5}
bin=${BUILD:-build}/sphstream
out=out/bench-box-yt
mkdir -p "$out"
/usr/bin/python3 bench/yt_box.py "$snap" "$n" "$out/yt.npy"
L=$(/usr/bin/python3 -c "import h5py,sys; print(float(h5py.File(sys.argv[1])['Header'].attrs['BoxSize']))" "$snap")
read -r eye_z fov < <(/usr/bin/python3 -c "import math,sys; L=float(sys.argv[1]); D=200*L; print('%.17g %.17g' % (D, 2*math.degrees(math.atan(L/2/(D-L/2)))))" "$L")
c=$(/usr/bin/python3 -c "import sys; print('%.17g' % (float(sys.argv[1]) / 2))" "$L")
$bin render "$snap" --width "$n" --height "$n" --eye "$c,$c,$eye_z" --look-at "$c,$c,$c" --fov "$fov" \
  --splat-max-radius 0 --raw "$out/sphstream.npy"
/usr/bin/python3 - "$out/sphstream.npy" "$out/yt.npy" <<'PY'
import sys, numpy as np
a = np.load(sys.argv[1]).astype(float); y = np.load(sys.argv[2]).astype(float)
n = a.shape[0]
print(f"sum ratio sphstream / yt {a.sum() / y.sum():.6f}")
for b in (1, 2, 4, 8):
    A = a.reshape(n // b, b, n // b, b).sum(axis=(1, 3)); Y = y.reshape(n // b, b, n // b, b).sum(axis=(1, 3))
    print(f"rel. L2 over {b}x{b} blocks: {np.linalg.norm(A - Y) / np.linalg.norm(Y):.4f}")
r = a / np.maximum(y, 1e-300)
print(f"median pixel ratio {np.median(r):.4f}; edge rows/columns mean ratio "
      f"{r[0].mean():.4f} {r[-1].mean():.4f} {r[:, 0].mean():.4f} {r[:, -1].mean():.4f}")
PY
