#!/usr/bin/python3
"""Periodic column density of a whole GADGET HDF5 box with yt, for bench/box_vs_yt.sh.

Projects ("gas", "density") along z over the full box [0, L]^2 with periodic pixelisation (a
kernel crossing a face is wrapped to the opposite one) at N x N and writes it as float32 .npy,
rows from the top (y = L) like sphstream's --raw, in the file's code units
(code_mass / code_length^2). yt's smoothing_length is the support radius, as GADGET's.
Prints L, the image's integral against the box's mass, and the time of load + projection.

Usage: yt_box.py SNAPSHOT.hdf5 N OUT.npy
"""
import os
import sys
import tempfile
import time

import numpy as np

try:
    import yt
except ImportError:
    sys.exit("yt_box.py: python3 cannot import yt; install it with: apt-get install -y python3-yt")


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__.split("\n\n")[-1])
    snap, n, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    yt.set_log_level(40)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:  # keep yt's index cache out of the data folder
        ds = yt.load(snap, index_filename=os.path.join(tmp, "index.ewah"))
        L = float(ds.domain_width[0].to("code_length"))
        proj = ds.proj(("gas", "density"), "z")
        frb = yt.FixedResolutionBuffer(proj, (0, L, 0, L), (n, n), periodic=True)
        sigma = np.asarray(frb[("gas", "density")].to("code_mass/code_length**2").d)
        mass = float(ds.all_data()[("gas", "mass")].sum().to("code_mass"))
    t1 = time.perf_counter()
    np.save(out, np.ascontiguousarray(sigma[::-1], dtype=np.float32))
    print(f"yt {yt.__version__}: L {L:g}, image integral / mass {sigma.sum() * (L / n) ** 2 / mass:.6f}, "
          f"{t1 - t0:.2f} s")


if __name__ == "__main__":
    main()
