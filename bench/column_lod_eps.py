#!/usr/bin/python3
"""The tables of runtime/core/column_lod_error.cpp: the level-of-detail error eps(s) of one
isolated column footprint with s level pixels per support radius.

For each s, a single particle is written as a GADGET HDF5 snapshot and rendered by the cpu
backend twice at 256x256 (eye 0,0,6, fov 40): with --splat-max-radius just above s and a
footprint radius of 2s pixels, so that it lands on level 1 (--level 2: radius 4s, level 2) with
s level pixels per radius, and with --splat-max-radius 0 (full resolution). eps(s) is the rms
over random sub-pixel positions near the centre of |LOD - full| / |full| (L2 over the pixels).
With --border the centres lie uniformly within one footprint radius of the image's right edge,
and the error is taken relative to the whole footprint's norm, |fp|^2 = F2 / (h^2 kappa^2 d^2)
(column_lod_error.h), since only part of it is in the image. Since the coarse levels reach past
the image (column_splats.h's level_margin) this is no larger than the interior eps (M4: 0.126 at
s = 2, 3.7e-3 at 4, 2.1e-4 at 8, 6.6e-6 at 16; it had been 3.0e-3 at 16 with the levels clamped
at the edge), so the estimate takes the interior table for every footprint.

Usage: bench/column_lod_eps.py [--kernel m4|wendland2] [--border] [--level 1] [--positions 6]
Needs build/sphstream (BUILD=dir picks another build folder) and python3-h5py.
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

try:
    import h5py
except ImportError:
    sys.exit("column_lod_eps.py: needs python3-h5py")

W, FOV, D = 256, 40.0, 6.0
KAPPA = 2.0 * math.tan(math.radians(FOV / 2)) / W
BIN = os.path.join(os.environ.get("BUILD", "build"), "sphstream")


def write_particle(path, x, y, support):
    """One particle of mass 1 at (x, y, 0) whose SmoothingLength (GADGET's support radius) is
    `support`."""
    with h5py.File(path, "w") as f:
        h = f.create_group("Header")
        n = np.array([1, 0, 0, 0, 0, 0])
        h.attrs["NumPart_ThisFile"] = n.astype(np.int32)
        h.attrs["NumPart_Total"] = n.astype(np.uint32)
        h.attrs["NumPart_Total_HighWord"] = np.zeros(6, dtype=np.uint32)
        h.attrs["MassTable"] = np.zeros(6)
        h.attrs["NumFilesPerSnapshot"] = 1
        for k in ("BoxSize", "Time", "Redshift", "Omega0", "OmegaLambda"):
            h.attrs[k] = 0.0
        h.attrs["HubbleParam"] = 1.0
        g = f.create_group("PartType0")
        g["Coordinates"] = np.array([[x, y, 0.0]])
        g["SmoothingLength"] = np.array([support], dtype=np.float32)
        g["Masses"] = np.array([1.0], dtype=np.float32)
        g["Density"] = np.array([1.0], dtype=np.float32)


def render(snap, r_max, kernel, out):
    subprocess.run([BIN, "render", snap, "--width", str(W), "--height", str(W), "--eye",
                    f"0,0,{D}", "--look-at", "0,0,0", "--fov", str(FOV), "--backend", "cpu",
                    "--kernel", kernel, "--splat-max-radius", repr(r_max), "--raw", out,
                    "--force"], check=True, capture_output=True)
    return np.load(out).astype(np.float64)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--kernel", default="m4")
    ap.add_argument("--border", action="store_true")
    ap.add_argument("--level", type=int, default=1)
    ap.add_argument("--positions", type=int, default=6)
    a = ap.parse_args()
    rng = np.random.default_rng(1)
    t = math.tan(math.radians(FOV / 2))
    sizes = [2, 3, 4, 6, 8, 12, 16] if a.border else [1, 1.5, 2, 2.5, 3, 3.5, 4, 5, 6, 8, 12, 16]
    with tempfile.TemporaryDirectory() as tmp:
        snap, lod, full = (os.path.join(tmp, n) for n in ("p.hdf5", "lod.npy", "full.npy"))
        for s in sizes:
            r_px = s * 2 ** a.level * 0.999  # the footprint's radius at full resolution
            support = D * math.sin(r_px * KAPPA)  # asin(support / d) / kappa = r_px on axis
            err2, f2 = [], []
            for _ in range(a.positions):
                if a.border:
                    u = W + rng.uniform(-r_px, r_px)  # centre within r of the right edge
                    x, y = (u - W / 2) / (W / 2) * t * D, rng.uniform(-0.5, 0.5)
                else:
                    x, y = rng.uniform(-0.05, 0.05, 2)
                write_particle(snap, x, y, support)
                img = render(snap, s * 1.0001, a.kernel, lod)
                ref = render(snap, 0.0, a.kernel, full)
                h, d2 = support / 2, x * x + y * y + D * D
                if not a.border:
                    f2.append((ref ** 2).sum() * h * h * KAPPA * KAPPA * d2)
                    err2.append(((img - ref) ** 2).sum() / (ref ** 2).sum())
                else:
                    whole2 = F2[a.kernel] / (h * h * KAPPA * KAPPA * d2)
                    err2.append(((img - ref) ** 2).sum() / whole2)
            line = f"s = {s:5.2f}: eps = {math.sqrt(np.mean(err2)):.4g}"
            if f2:
                line += f"   (F2 = {np.mean(f2):.4f})"
            print(line, flush=True)


# F2 = ∫ f² d²β of each kernel's column profile, as the runs without --border print it
# (column_lod_error.cpp computes it from the line-integral table).
F2 = {"m4": 0.2520, "wendland2": 0.2853}

if __name__ == "__main__":
    main()
