"""Grey PFM images as the benchmarks exchange them with SPLASH, yt and py-sphviewer2 (the layout
build/bench/plummer_error --pfm reads): a header, then float32 rows from the bottom (y_min) up;
a negative scale means little endian."""
import numpy as np


def write_pfm(path, img):
    """Writes a 2D array, row 0 the bottom, as a little-endian grey PFM."""
    h, w = img.shape
    with open(path, "wb") as f:
        f.write(b"Pf\n%d %d\n-1.0\n" % (w, h))
        f.write(np.ascontiguousarray(img, dtype="<f4").tobytes())


def read_pfm(path):
    """The first channel of a PFM (grey or colour, either byte order) in float64, row 0 the
    bottom."""
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    channels = 3 if kind == b"PF" else 1
    img = data[: w * h * channels].reshape(h, w, channels)
    return img[:, :, 0].astype(np.float64)
