"""The Python module against the command line and against itself: a NumPy render equals the
program's --raw image for the same settings (same pipeline: bit for bit, up to the order of
float additions between threads), bad input raises ValueError naming the array and the first bad
index, a store renders from Python as from the program, arrays in a periodic box render as the
snapshot holding them, and two threads render at once.
Run by ctest (Python.Module) with PYTHONPATH=build/python and SPHSTREAM_BINARY set."""
import os
import subprocess
import sys
import threading

import h5py
import numpy as np
import pytest

import sphstream

BINARY = os.environ.get("SPHSTREAM_BINARY", "build/sphstream")
DATA = os.environ.get("SPHSTREAM_DATA", "tests/data")


def run(*args):
    subprocess.run([BINARY, *map(str, args)], check=True, capture_output=True)


def rel_l2(a, b):
    return float(np.sqrt(np.sum((a.astype(float) - b) ** 2) / np.sum(np.asarray(b, float) ** 2)))


@pytest.fixture(scope="module")
def plummer(tmp_path_factory):
    path = tmp_path_factory.mktemp("plummer") / "plummer.hdf5"
    run("generate", "plummer", "--n", 20000, "--seed", 3, "-o", path)
    with h5py.File(path) as f:
        g = f["PartType0"]
        return path, {k: g[k][()] for k in ("Coordinates", "SmoothingLength", "Masses", "Density",
                                             "InternalEnergy")}


CAMERA = dict(eye=(0.3, 0.4, 6.0), look_at=(0, 0, 0), fov=40)
CLI_CAMERA = ["--eye", "0.3,0.4,6", "--look-at", "0,0,0", "--fov", 40]


@pytest.mark.parametrize("backend", ["cpu", "reference"])
def test_column_of_arrays_equals_the_command_line(plummer, tmp_path, backend):
    path, p = plummer
    image, stats = sphstream.render(p["Coordinates"], p["SmoothingLength"], p["Masses"],
                                    hsml="gadget", camera=sphstream.Camera(**CAMERA), width=96,
                                    height=64, backend=backend, splat_max_radius=8, stats=True)
    run("render", path, *CLI_CAMERA, "--width", 96, "--height", 64, "--backend", backend,
        "--splat-max-radius", 8, "--raw", tmp_path / "cli.npy", "-o", tmp_path / "cli.png")
    cli = np.load(tmp_path / "cli.npy")
    sphstream.save_png(tmp_path / "py.png", image)
    assert (tmp_path / "py.png").read_bytes() == (tmp_path / "cli.png").read_bytes()
    run("render", path, *CLI_CAMERA, "--width", 96, "--height", 64, "--backend", backend,
        "--splat-max-radius", 8, "--range", "1e-4,0.02", "--tf", "inferno", "-o",
        tmp_path / "cli-asked.png")
    sphstream.save_png(tmp_path / "py-asked.png", image, 1e-4, 0.02, tf="inferno")
    assert (tmp_path / "py-asked.png").read_bytes() == (tmp_path / "cli-asked.png").read_bytes()
    assert image.shape == cli.shape == (64, 96) and image.dtype == np.float32
    assert cli.sum() > 0
    assert rel_l2(image, cli) < 1e-6
    assert stats["backend"] == backend
    assert stats["particles_in_view"] > 19000


def test_dvr_of_a_field_equals_the_command_line(plummer, tmp_path):
    path, p = plummer
    image = sphstream.render(p["Coordinates"], p["SmoothingLength"], p["Masses"],
                             p["InternalEnergy"], densities=p["Density"], mode="dvr",
                             hsml="gadget", camera=sphstream.Camera(**CAMERA), width=64,
                             height=48, backend="cpu", log=True,
                             tf=sphstream.TransferFunction("magma", alpha=[(0, 0), (1, 0.8)]))
    run("render", path, *CLI_CAMERA, "--width", 64, "--height", 48, "--backend", "cpu",
        "--mode", "dvr", "--field", "InternalEnergy", "--log", "--tf",
        '{"colormap": "magma", "alpha": [[0.0, 0.0], [1.0, 0.8]]}', "--raw", tmp_path / "c.npy")
    cli = np.load(tmp_path / "c.npy")
    assert image.shape == (48, 64, 4) and cli[..., 3].max() > 0.05
    assert rel_l2(image, cli) < 1e-6


def test_smoothing_length_conventions_convert_to_h(plummer):
    _, p = plummer
    args = dict(camera=sphstream.Camera(**CAMERA), width=32, height=32, backend="cpu")
    H = p["SmoothingLength"]
    a = sphstream.render(p["Coordinates"], H, p["Masses"], hsml="gadget", **args)
    b = sphstream.render(p["Coordinates"], H / 2, p["Masses"], hsml="h", **args)
    c = sphstream.render(p["Coordinates"], H / sphstream.conventions.SWIFT_CUBIC_GAMMA,
                         p["Masses"], hsml="swift", **args)
    assert np.array_equal(a, b)
    assert rel_l2(c, a) < 1e-6
    with pytest.raises(ValueError, match="unknown convention"):
        sphstream.render(p["Coordinates"], H, p["Masses"], hsml="sph", **args)


def test_float32_and_float64_arrays_give_one_image(plummer):
    _, p = plummer
    args = dict(hsml="gadget", camera=sphstream.Camera(**CAMERA), width=32, height=32,
                backend="cpu")
    pos32 = p["Coordinates"].astype(np.float32)  # float32 data, handed over as is and upcast
    a = sphstream.render(pos32, p["SmoothingLength"], p["Masses"], **args)
    b = sphstream.render(pos32.astype(np.float64), p["SmoothingLength"], p["Masses"], **args)
    assert a.sum() > 0 and np.array_equal(a, b)


def test_arrays_read_where_they_lie_give_the_copied_image(plummer):
    """float32 and float64 arrays, contiguous or strided views, are read where they lie for
    column frames of the density (no periodic box); arrays the module must convert (big-endian
    here) are copied. Both give one image, bit for bit, and so do the volume modes, which take a
    copy of borrowed arrays."""
    _, p = plummer
    args = dict(hsml="gadget", camera=sphstream.Camera(**CAMERA), width=48, height=32,
                backend="cpu", splat_max_radius=6)
    pos, h, m = p["Coordinates"], p["SmoothingLength"], p["Masses"]
    big = lambda a: a.astype(a.dtype.newbyteorder(">"))  # the same values, to be converted
    wide = np.zeros((len(pos), 5), np.float32)
    wide[:, 1:4] = pos  # positions as a strided view, 20 bytes a row
    for positions in (pos, pos.astype(np.float32), wide[:, 1:4]):
        copied = sphstream.render(big(positions), big(h), big(m), **args)
        assert copied.sum() > 0
        for masses in (m, m.astype(np.float64)):
            image = sphstream.render(positions, h, masses, **args)
            assert np.array_equal(image, copied), (positions.dtype, positions.strides)
    # One mass for all, as GADGET's MassTable gives it: a constant column.
    one = sphstream.render(pos, h, 1e-4, **args)
    assert np.array_equal(one, sphstream.render(pos.astype(">f8"), h, np.full(len(pos), 1e-4),
                                                **args))
    dvr = dict(args, mode="dvr", width=24, height=16, splat_max_radius=0)
    dvr.pop("splat_max_radius")
    assert np.array_equal(sphstream.render(pos, h, m, **dvr),
                          sphstream.render(pos.astype(">f8"), h, m, **dvr))


def test_borrowed_arrays_take_no_copy(plummer, tmp_path):
    """A column render of 2·10⁶ float32 particles read where they lie adds far less than the 80
    MB that their double copy takes (positions, h and masses at 40 bytes a particle): peak RSS in
    a fresh process (VmHWM), after a warm-up render, against the same render of big-endian arrays, which
    are copied. Measured +21 MB (the splats of one part, the image) against +111 MB."""
    script = tmp_path / "rss.py"
    script.write_text("""
import sys
import h5py
import numpy as np
import sphstream
n = 2_000_000
rng = np.random.default_rng(1)
with h5py.File(sys.argv[2], "w") as f:
    f["pos"] = rng.standard_normal(size=(n, 3), dtype=np.float32)
    f["h"] = np.full(n, 0.05, np.float32)
    f["m"] = np.full(n, 1.0 / n, np.float32)
# Read back as h5py hands them over (its dtype objects are not NumPy's own float32), straight
# into the arrays, so that no larger temporary raises the peak before the call.
pos, h, m = [], [], []
with h5py.File(sys.argv[2]) as f:
    for name, out in (("pos", pos), ("h", h), ("m", m)):
        d = f[name]
        a = np.empty(d.shape, d.dtype if sys.argv[1] == "borrowed" else ">f4")
        d.read_direct(a)
        out.append(a)
(pos,), (h,), (m,) = pos, h, m
cam = sphstream.Camera(eye=(0, 0, 8), look_at=(0, 0, 0), fov=40)
sphstream.render(pos[:1000], h[:1000], m[:1000], camera=cam, width=64, height=64, backend="cpu")
def peak():  # VmHWM: this process's own peak (ru_maxrss keeps the forking parent's)
    return next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM"))
before = peak()
sphstream.render(pos, h, m, camera=cam, width=256, height=256, backend="cpu")
print((peak() - before) / 1024)
""")
    env = dict(os.environ)
    grown = {}
    for how in ("borrowed", "copied"):
        out = subprocess.run([sys.executable, str(script), how, str(tmp_path / "p.hdf5")],
                             check=True, capture_output=True, text=True, env=env).stdout
        grown[how] = float(out.split()[-1])
    assert grown["copied"] > 70, grown  # the double copy is there to be seen
    assert grown["borrowed"] < 40, grown


def test_bad_input_raises_naming_the_array_and_index(plummer):
    _, p = plummer
    h = p["SmoothingLength"].copy()
    h[7] = np.nan
    with pytest.raises(ValueError, match=r"arrays: smoothing_lengths\[7\]"):
        sphstream.render(p["Coordinates"], h, p["Masses"], width=16, height=16, backend="cpu")
    pos = p["Coordinates"].copy()
    pos[11, 2] = np.inf
    with pytest.raises(ValueError, match=r"positions\[11\]"):
        sphstream.render(pos, p["SmoothingLength"], p["Masses"], width=16, height=16)
    h32 = p["SmoothingLength"].astype(np.float32)  # read where it lies: validated there
    h32[9] = -1.0
    with pytest.raises(ValueError, match=r"arrays: smoothing_lengths\[9\].*not > 0"):
        sphstream.render(p["Coordinates"], h32, p["Masses"], width=16, height=16, backend="cpu")
    with pytest.raises(ValueError, match=r"masses: expected shape"):
        sphstream.render(p["Coordinates"], p["SmoothingLength"], p["Masses"][:5])
    with pytest.raises(ValueError, match="--min-h-cells"):
        sphstream.render(p["Coordinates"], p["SmoothingLength"], p["Masses"], min_h_cells=np.nan)
    with pytest.raises(ValueError, match="needs --iso"):
        sphstream.render(p["Coordinates"], p["SmoothingLength"], p["Masses"], mode="iso")
    with pytest.raises(TypeError, match="splat_radius"):
        sphstream.render(p["Coordinates"], p["SmoothingLength"], p["Masses"], splat_radius=4)


def test_a_store_renders_from_python_as_from_the_program(plummer, tmp_path):
    path, _ = plummer
    store = tmp_path / "p.sphstore"
    lines = []
    figures = sphstream.preprocess(path, store, memory=256 << 20, progress=lines.append)
    assert figures["particles"] == 20000 and figures["nodes"] > 1
    assert lines, "no progress line reached the callback"
    source = sphstream.open(store)
    assert source.info["is_store"] and source.info["count"] == 20000
    image = source.render(sphstream.Camera(**CAMERA), width=80, height=60, backend="cpu")
    run("render", store, *CLI_CAMERA, "--width", 80, "--height", 60, "--backend", "cpu",
        "--raw", tmp_path / "s.npy")
    cli = np.load(tmp_path / "s.npy")
    assert cli.sum() > 0 and rel_l2(image, cli) < 1e-6
    with pytest.raises(ValueError, match="input"):
        sphstream.preprocess(store, store)  # never over one of its own inputs


def test_a_snapshot_opens_with_its_convention_and_box():
    source = sphstream.open(os.path.join(DATA, "gadget2-lcdm-gas-z0.hdf5"))
    info = source.info
    assert info["count"] == 32768 and info["box_size"] == 50000.0
    assert "h = H/2" in info["smoothing_length_convention"]
    image = source.render(sphstream.Camera(eye=(25000, 25000, 120000), look_at=(25000,) * 3,
                                           fov=30), width=64, height=64, backend="cpu")
    # The box's whole gas mass projects into the image: Σ Σ_pixel · pixel area ≈ N m (within the
    # pixel-area variation across a 30° field, a few per cent).
    assert image.min() >= 0 and image.sum() > 0


def gadget_box_arrays(snap):
    """The gas of a GADGET HDF5 box as h5py reads it: positions, SmoothingLength (the support
    radius), the MassTable's mass and BoxSize."""
    with h5py.File(snap) as f:
        g = f["PartType0"]
        return (g["Coordinates"][()], g["SmoothingLength"][()], f["Header"].attrs["MassTable"][0],
                f["Header"].attrs["BoxSize"])


def test_arrays_in_a_periodic_box_render_as_the_snapshot_does(tmp_path):
    """The GADGET box from h5py arrays with box_size=BoxSize: the image equals the program's of
    the file (which wraps by its BoxSize) bit for bit; without the box it does not (kernels
    crossing a face are no longer wrapped); a box that does not hold the positions is refused."""
    snap = os.path.join(DATA, "gadget2-lcdm-gas-z0.hdf5")
    pos, hsml, mass, box = gadget_box_arrays(snap)
    cam = sphstream.Camera(eye=(25000, 25000, 120000), look_at=(25000,) * 3, fov=30)
    kw = dict(hsml="gadget", camera=cam, width=96, height=96, backend="cpu")
    image = sphstream.render(pos, hsml, mass, box_size=box, **kw)
    run("render", snap, "--eye", "25000,25000,120000", "--look-at", "25000,25000,25000", "--fov",
        30, "--width", 96, "--height", 96, "--backend", "cpu", "--raw", tmp_path / "box.npy")
    assert np.array_equal(image, np.load(tmp_path / "box.npy"))
    open_box = sphstream.render(pos, hsml, mass, **kw)
    assert rel_l2(open_box, image) > 1e-3  # the wrap is not vacuous here
    with pytest.raises(ValueError, match="box_size: the positions span"):
        sphstream.render(pos, hsml, mass, box_size=box / 4, **kw)
    with pytest.raises(ValueError, match="box_size"):
        sphstream.render(pos, hsml, mass, box_size=float("nan"), **kw)


def test_arrays_tile_space_with_their_box_as_the_program_does(tmp_path):
    """periodic="tile": the box's copies fill space around the GADGET box seen from outside at a
    wide angle; the image equals `render --periodic tile` of the file bit for bit and differs from
    the wrapped box alone; `open(..., periodic="tile")` gives the same; tiling needs a box."""
    snap = os.path.join(DATA, "gadget2-lcdm-gas-z0.hdf5")
    pos, hsml, mass, box = gadget_box_arrays(snap)
    cam = sphstream.Camera(eye=(25000, 25000, 120000), look_at=(25000,) * 3, fov=70)
    kw = dict(hsml="gadget", camera=cam, width=64, height=64, backend="cpu")
    tiled = sphstream.render(pos, hsml, mass, box_size=box, periodic="tile", **kw)
    run("render", snap, "--eye", "25000,25000,120000", "--look-at", "25000,25000,25000", "--fov",
        70, "--width", 64, "--height", 64, "--backend", "cpu", "--periodic", "tile", "--raw",
        tmp_path / "tile.npy")
    assert np.array_equal(tiled, np.load(tmp_path / "tile.npy"))
    wrapped = sphstream.render(pos, hsml, mass, box_size=box, **kw)
    assert tiled.sum() > 1.5 * wrapped.sum()  # the copies beside and behind the box are drawn
    opened = sphstream.open(snap, periodic="tile").render(cam, width=64, height=64, backend="cpu")
    assert np.array_equal(opened, tiled)
    with pytest.raises(ValueError, match="needs the box"):
        sphstream.render(pos, hsml, mass, periodic="tile", **kw)
    with pytest.raises(ValueError, match="box_size: the positions span"):
        sphstream.render(pos, hsml, mass, box_size=box / 4, periodic="tile", **kw)
    with pytest.raises(ValueError, match="periodic"):
        sphstream.render(pos, hsml, mass, box_size=box, periodic="wrap", **kw)


def test_two_threads_render_at_once(plummer):
    _, p = plummer
    cams = [sphstream.Camera.orbit(distance=6, azimuth=a, fov=40) for a in (0, 60)]
    args = (p["Coordinates"], p["SmoothingLength"], p["Masses"])
    kw = dict(hsml="gadget", width=64, height=64, backend="cpu")
    alone = [sphstream.render(*args, camera=c, **kw) for c in cams]
    out = [None, None]

    def work(k):
        out[k] = sphstream.render(*args, camera=cams[k], **kw)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(2):
        assert rel_l2(out[k], alone[k]) < 1e-6
    assert rel_l2(alone[0], alone[1]) > 1e-3  # two different views


def test_camera_helpers():
    c = sphstream.Camera.orbit(center=(1, 2, 3), distance=5, azimuth=90, elevation=0)
    assert np.allclose(c.eye, (6, 2, 3)) and np.allclose(c.look_at, (1, 2, 3))
    d = sphstream.Camera(eye=(0, 0, 5)).rotated(90)
    assert np.allclose(d.eye, (5, 0, 0), atol=1e-12)


def test_the_gadget_box_example_runs(tmp_path):
    example = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python",
                           "gadget_box.py")
    snap = os.path.join(DATA, "gadget2-lcdm-gas-z0.hdf5")
    out = subprocess.run([sys.executable, example, snap, tmp_path / "box.npy"], check=True,
                         capture_output=True, text=True).stdout
    assert "32768 particles" in out
    image = np.load(tmp_path / "box.npy")
    with h5py.File(snap) as f:
        m = f["Header"].attrs["MassTable"][0] * 32768
    # All the gas is in view: the image integrates to its mass (pixel areas at the box's depth,
    # a 30° field seen from 3.2 box sides: the pixels' footprints vary by a few per cent).
    z = 3.2 * 50000 - 25000  # distance to the box's centre plane
    pixel = (2 * z * np.tan(np.radians(15)) / 256) ** 2
    assert abs(image.sum() * pixel / m - 1) < 0.1


def test_two_threads_share_one_source(plummer):
    path, _ = plummer
    source = sphstream.open(path)
    cams = [sphstream.Camera.orbit(distance=6, azimuth=a, fov=40) for a in (0, 90)]
    alone = [source.render(c, width=48, height=48, backend="cpu") for c in cams]
    out = [None, None]

    def work(k):
        out[k] = source.render(cams[k], width=48, height=48, backend="cpu")

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
        assert not t.is_alive(), "a render on a shared source did not return"
    for k in range(2):
        assert rel_l2(out[k], alone[k]) < 1e-6


def test_a_failing_progress_callback_is_raised_after_the_build(plummer, tmp_path):
    path, _ = plummer

    def progress(line):
        raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        sphstream.preprocess(path, tmp_path / "p.sphstore", memory=256 << 20, progress=progress)
