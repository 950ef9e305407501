#!/usr/bin/env python3
"""Column density of a GADGET HDF5 snapshot with py-sphviewer2, for bench/column_vs_sphviewer2.sh.

py-sphviewer2 (Benitez-Llambay 2025) is not a Debian package: column_vs_sphviewer2.sh builds it
from its source into a virtual environment and runs this script with that environment's python.
It projects orthographically along z over the square window |x|, |y| <= HALF_WIDTH centred on
the origin, 2^R_MAX pixels a side, and writes a grey PFM in the layout build/bench/plummer_error
--pfm reads (rows bottom to top, float32, little endian); its rows already run that way
(py-sphviewer2's cell (cx, cy) is at x = (cx + 1/2) delta, y = (cy + 1/2) delta from the corner).

Conventions: py-sphviewer2's h is the kernel's support radius, like GADGET's SmoothingLength
(= 2h in sphstream's notation), so the file's value is passed as it is. Its kernel is fixed in its
core, (5/(2 pi)) (1 - R^2/H^2)^(3/2) / H^2 in projection, not the M4 spline, so its image differs
from the exact one by the kernel's shape as well as by its level of detail; --full (every particle
on the finest level, r_min = r_max) isolates the latter. Its output is sum m W(R) per unit area:
a column density in the file's units, like sphstream's. It has no perspective projection; the
window is SPLASH's and yt's (bench/column_vs_yt.sh), the width sphstream's camera sees at the
sphere's centre.

--png PATH also writes the image as a user of the library would, through matplotlib (it has no
image writer of its own): log10 of the column density over the four decades below its maximum,
viridis, like sphstream's default column PNG.

Usage: sphviewer2_column.py SNAPSHOT.hdf5 OUT.pfm [--half-width 2.184] [--r-max 10]
         [--cells-per-h 4] [--threads 2] [--full] [--png PATH]
Prints the seconds of the read (h5py) and of the projection (project + collapse).
"""
import argparse
import sys
import time

import numpy as np

from pfm_image import write_pfm  # bench/, this script's folder

try:
    import h5py
    import sphviewer2
except ImportError as e:
    sys.exit(f"sphviewer2_column.py: {e}; run it with the virtual environment that "
             "bench/column_vs_sphviewer2.sh builds")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("snapshot")
    ap.add_argument("out")
    ap.add_argument("--half-width", type=float, default=2.184)
    ap.add_argument("--r-max", type=int, default=10)
    ap.add_argument("--cells-per-h", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--full", action="store_true", help="every particle on the finest level")
    ap.add_argument("--png", help="also write a PNG through matplotlib")
    a = ap.parse_args()

    t0 = time.perf_counter()
    with h5py.File(a.snapshot, "r") as f:
        gas = f["PartType0"]
        pos = gas["Coordinates"][()]
        hsml = gas["SmoothingLength"][()]
        mass = gas["Masses"][()]
    t1 = time.perf_counter()
    # Not periodic: the box only bounds h (py-sphviewer2 clamps h to Lbox/2), so make it ample.
    lbox = 4.0 * float(np.abs(pos).max()) + 4.0 * float(hsml.max())
    cam = sphviewer2.Camera(Lbox=lbox, extent=2.0 * a.half_width, xc=0.0, yc=0.0, zc=0.0,
                            periodic=False, target_cells_per_h=a.cells_per_h, r_max=a.r_max,
                            r_min=a.r_max if a.full else None)
    particles = sphviewer2.Particles(pos[:, 0], pos[:, 1], pos[:, 2], hsml, mass)
    t2 = time.perf_counter()
    proj = sphviewer2.Projector(cam)
    proj.project(particles, num_threads=a.threads)
    img = proj.collapse()
    t3 = time.perf_counter()
    write_pfm(a.out, img)
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        top = np.log10(img.max())
        plt.imsave(a.png, np.log10(np.maximum(img, 1e-300)), cmap="viridis", vmin=top - 4,
                   vmax=top, origin="lower")
    cell = 2.0 * a.half_width / img.shape[0]
    print(f"read {t1 - t0:.3f} s, arrays {t2 - t1:.3f} s, projection {t3 - t2:.3f} s; "
          f"image mass {img.sum() * cell * cell:.6f} of {mass.sum():.6f}")


if __name__ == "__main__":
    main()
