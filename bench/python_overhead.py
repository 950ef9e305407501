"""The Python module's overhead over the C++ frame pipeline (issue #11's goal: below 5 % for a
10^6-particle render). Each call's wall time in Python against the pipeline's own stage times of
that call (view transform + renderer, from its stats): what is left is the module's — arguments,
the arrays' conversion into the pipeline's double columns and their validation, the image and
stats handed back. Median of REPEAT calls after one warm-up (the line-integral tables, EGL).

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [N=1000000] [SIZE=512] [REPEAT=7]
"""
import os
import statistics
import subprocess
import sys
import time

import h5py
import numpy as np

import sphstream

n = int(float(sys.argv[1])) if len(sys.argv) > 1 else 1000000
size = int(sys.argv[2]) if len(sys.argv) > 2 else 512
repeat = int(sys.argv[3]) if len(sys.argv) > 3 else 7
binary = os.environ.get("SPHSTREAM_BINARY", "build/sphstream")
path = f"out/bench-python/plummer-{n}.hdf5"
if not os.path.exists(path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    subprocess.run([binary, "generate", "plummer", "--n", str(n), "--seed", "1", "-o", path],
                   check=True, capture_output=True)
with h5py.File(path) as f:
    g = f["PartType0"]
    pos, hsml, mass = g["Coordinates"][()], g["SmoothingLength"][()], g["Masses"][()]

camera = sphstream.Camera(eye=(0, 0, 6), fov=40)
for backend in ("cpu",):
    walls, stages = [], []
    for k in range(repeat + 1):
        t0 = time.perf_counter()
        image, st = sphstream.render(pos, hsml, mass, hsml="gadget", camera=camera, width=size,
                                     height=size, backend=backend, stats=True)
        wall = time.perf_counter() - t0
        inner = st["stage_seconds"]["total"] + st["stage_seconds"]["view_transform"]
        if k:  # the first call builds the tables
            walls.append(wall)
            stages.append(inner)
    w, s = statistics.median(walls), statistics.median(stages)
    ratios = sorted(a / b - 1 for a, b in zip(walls, stages))
    print(f"{n} particles, {size}², {backend}: Python call {w:.3f} s, pipeline stages {s:.3f} s, "
          f"overhead {100 * statistics.median(ratios):.1f} % "
          f"(range {100 * ratios[0]:.1f}-{100 * ratios[-1]:.1f} %), {repeat} calls")
