"""sphstream.render of arrays read where they lie against the same arrays copied into the
pipeline's double columns (issue #11: "without copies where the layout allows"). The copied case
is forced by handing the same values over big-endian, which the module must convert; the
conversion by NumPy happens before the timed call. Column density of a Plummer sphere, cpu
backend; per case the median of REPEAT calls in one process (the cases alternating) and, each in
a fresh process, the peak RSS a call adds over what the arrays took.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_borrowed.py [N=4000000] [SIZE=1024] [R=5] [REPEAT=5]
"""
import os
import statistics
import subprocess
import sys
import time

import h5py
import numpy as np

import sphstream

n = int(float(sys.argv[1])) if len(sys.argv) > 1 else 4000000
size = int(sys.argv[2]) if len(sys.argv) > 2 else 1024
r_max = float(sys.argv[3]) if len(sys.argv) > 3 else 5.0
repeat = int(sys.argv[4]) if len(sys.argv) > 4 else 5
binary = os.environ.get("SPHSTREAM_BINARY", "build/sphstream")
path = f"out/bench-python/plummer-{n}.hdf5"


def arrays(case):
    """The three columns as h5py reads them, or read straight into big-endian arrays (so that
    no second copy raises the peak before the call)."""
    out = []
    with h5py.File(path) as f:
        for name in ("Coordinates", "SmoothingLength", "Masses"):
            d = f["PartType0"][name]
            dtype = d.dtype if case == "borrowed" else d.dtype.newbyteorder(">")
            a = np.empty(d.shape, dtype)
            d.read_direct(a)
            out.append(a)
    return out


def peak():
    """VmHWM, kB: this process's own peak RSS (ru_maxrss keeps the forking parent's)."""
    return next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM"))


def call(a):
    cam = sphstream.Camera(eye=(0, 0, 6), look_at=(0, 0, 0), fov=40)
    t0 = time.perf_counter()
    sphstream.render(*a, hsml="gadget", camera=cam, width=size, height=size, backend="cpu",
                     splat_max_radius=r_max)
    return time.perf_counter() - t0


if len(sys.argv) > 5:  # child: one case's peak RSS over its arrays
    a = arrays(sys.argv[5])
    call([x[:1000] for x in a])
    before = peak()
    call(a)
    print((peak() - before) / 1024)
    sys.exit(0)

if not os.path.exists(path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    subprocess.run([binary, "generate", "plummer", "--n", str(n), "--seed", "1", "-o", path],
                   check=True, capture_output=True)
data = {case: arrays(case) for case in ("borrowed", "copied")}
for a in data.values():
    call(a)  # warm-up
times = {case: [] for case in data}
for _ in range(repeat):
    for case, a in data.items():
        times[case].append(call(a))
for case in data:
    out = subprocess.run([sys.executable, __file__, str(n), str(size), str(r_max), "1", case],
                         check=True, capture_output=True, text=True).stdout
    print(f"{n} particles, {size}², R = {r_max:g}, {case}: call {statistics.median(times[case]):.3f} s "
          f"(range {min(times[case]):.3f}-{max(times[case]):.3f}), peak RSS +{float(out):.0f} MB")
