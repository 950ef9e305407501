#!/usr/bin/python3
"""Column density of a GADGET HDF5 snapshot with yt, for bench/column_vs_yt.sh.

Projects ("gas", "density") along z over the orthographic square window |x|, |y| <= HALF_WIDTH
centred on the origin, N x N pixels, and writes it as a grey PFM in the layout
build/bench/plummer_error --pfm reads (rows bottom to top, float32, little endian).

Why this API: in yt 4 a projection of an SPH field from a particle dataset (ds.proj -> a
YTParticleProj) computes nothing by itself; the FixedResolutionBuffer made from it calls
pixelize_sph_kernel_projection, which adds m_j/rho_j * A_j / H_j^2 * F(q^2) at each pixel centre,
F the cubic spline integrated along the line of sight (SPLASH's method, a 512-entry table in
q^2) -- a true line integral, not a deposit onto a 3D grid. ProjectionPlot does the same plus
matplotlib, which we do not want to time.

Conventions: yt's smoothing_length is the kernel's support radius H, like GADGET's
SmoothingLength (= 2h in sphstream's notation), so the file's value is used as it is; yt's
"cubic" kernel is the M4 spline sphstream uses. Units: yt maps the file's code units to kpc /
1e10 Msun; we convert the result back with .to("code_mass/code_length**2"), so the image is in
the file's units (M = 1, a = 1 for `sphstream generate plummer`), like the analytic
Sigma(R) = M a^2 / (pi (a^2 + R^2)^2).

Usage: yt_column.py SNAPSHOT.hdf5 OUT.pfm [N=1024] [HALF_WIDTH=2.184]
Prints the wall time of load (+ index) and of the projection, and the image's mass check.
"""
import math
import os
import sys
import tempfile
import time

import numpy as np

from pfm_image import write_pfm  # bench/, this script's folder

try:
    import yt
except ImportError:
    sys.exit("yt_column.py: python3 cannot import yt; install it with: apt-get install -y python3-yt")
import h5py  # a dependency of yt's GADGET HDF5 frontend, so present whenever yt is


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__.split("\n\n")[-2])
    snap, out = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 1024
    hw = float(sys.argv[4]) if len(sys.argv) > 4 else 2.184
    yt.set_log_level(40)  # errors only
    yt.config.ytcfg.set("yt", "suppress_stream_logging", True)  # and no progress bars

    t0 = time.perf_counter()
    # BoxSize is 0 in a non-periodic snapshot, so yt needs a bounding box; take the particles'
    # own, padded by the largest support so no kernel is clipped by the domain.
    with h5py.File(snap, "r") as f:
        pos = f["PartType0/Coordinates"][...]
        hmax = float(f["PartType0/SmoothingLength"][...].max())
    bbox = np.stack([pos.min(axis=0) - hmax, pos.max(axis=0) + hmax], axis=1)
    del pos
    # yt caches its particle index in a .ewah file beside the snapshot; put it in a temporary
    # folder instead, so every run pays the full cost (as sphstream does) and leaves no litter.
    with tempfile.TemporaryDirectory() as tmp:
        ds = yt.load(snap, bounding_box=bbox, index_filename=os.path.join(tmp, "index.ewah"))
        ds.index  # force the index build, so it counts as load, not projection
        t1 = time.perf_counter()

        proj = ds.proj(("gas", "density"), "z")  # axis 2; image x = x, image y = y
        frb = yt.FixedResolutionBuffer(proj, (-hw, hw, -hw, hw), (n, n), periodic=False)
        sigma = frb[("gas", "density")].to("code_mass/code_length**2")
        t2 = time.perf_counter()

    img = np.asarray(sigma.d)  # shape (n, n): [row from y_min, column from x_min]
    write_pfm(out, img)
    print(f"yt {yt.__version__}: load+index {t1 - t0:.3f} s, projection {t2 - t1:.3f} s "
          f"(kernel cubic, units {sigma.units}, ds code mass = {ds.mass_unit.to('Msun')})")

    # Sanity check: sum x pixel area against the analytic mass in the window, the integral of
    # M a^2/(pi (a^2+R^2)^2) / f_t over the square (inner y integral in closed form, outer by
    # midpoint rule), with M = a = 1 and f_t the mass fraction inside r_t = 50a.
    x = (np.arange(200000) + 0.5) / 200000 * 2 * hw - hw
    c = 1.0 + x * x
    inner = 2 * (hw / (2 * c * (c + hw * hw)) + np.arctan(hw / np.sqrt(c)) / (2 * c ** 1.5)) / math.pi
    ft = 50.0 ** 3 / (1.0 + 50.0 ** 2) ** 1.5
    m_exact = inner.sum() * (2 * hw / x.size) / ft
    m_img = img.sum() * (2 * hw / n) ** 2
    print(f"mass in window: image {m_img:.6f}, analytic {m_exact:.6f} (ratio {m_img / m_exact:.5f})")


if __name__ == "__main__":
    main()
