"""sphstream for Python: column density and volume renderings of SPH particles, from NumPy arrays
or from snapshots and LOD stores, through the same frame pipeline as the ``sphstream`` program.

    import numpy as np, sphstream
    image = sphstream.render(pos, hsml, mass, hsml="gadget",
                             camera=sphstream.Camera(eye=(0, 0, 6), fov=40), width=512, height=512)

Images are NumPy float32 arrays shaped as the command line's ``--raw`` output: (height, width)
column density in input units, or (height, width, 4) premultiplied RGBA; row 0 is the top.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Callable, Iterable, Optional, Sequence

import numpy as np

from . import _sphstream
from .conventions import HSML_CONVENTIONS, h_factor, to_h

__all__ = ["Camera", "TransferFunction", "render", "open", "preprocess", "Source",
           "HSML_CONVENTIONS", "to_h", "settings", "save_png"]


@dataclass
class Camera:
    """A pinhole camera: ``fov`` is the vertical field of view in degrees (as ``--fov``)."""
    eye: Sequence[float] = (0.0, 0.0, 5.0)
    look_at: Sequence[float] = (0.0, 0.0, 0.0)
    up: Sequence[float] = (0.0, 1.0, 0.0)
    fov: float = 45.0

    @staticmethod
    def orbit(center=(0.0, 0.0, 0.0), distance=5.0, azimuth=0.0, elevation=0.0, fov=45.0,
              up=(0.0, 1.0, 0.0)) -> "Camera":
        """The camera at ``distance`` from ``center``, ``azimuth`` degrees about ``up`` from +z
        and ``elevation`` degrees above the plane normal to ``up``, looking at ``center``."""
        u = np.asarray(up, float)
        u = u / np.linalg.norm(u)
        # A fixed frame around up: z0 the +z axis made normal to up (x if up is along z).
        ref = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        z0 = ref - u * np.dot(ref, u)
        z0 /= np.linalg.norm(z0)
        x0 = np.cross(u, z0)
        a, e = math.radians(azimuth), math.radians(elevation)
        d = math.cos(e) * (math.cos(a) * z0 + math.sin(a) * x0) + math.sin(e) * u
        c = np.asarray(center, float)
        return Camera(eye=tuple(c + distance * d), look_at=tuple(c), up=tuple(u), fov=fov)

    def rotated(self, degrees: float) -> "Camera":
        """This camera turned by ``degrees`` about its ``up`` axis through ``look_at``."""
        c, e = np.asarray(self.look_at, float), np.asarray(self.eye, float)
        u = np.asarray(self.up, float)
        u = u / np.linalg.norm(u)
        v = e - c
        t = math.radians(degrees)
        # Rodrigues' rotation of v about u.
        v = v * math.cos(t) + np.cross(u, v) * math.sin(t) + u * np.dot(u, v) * (1 - math.cos(t))
        return Camera(eye=tuple(c + v), look_at=self.look_at, up=self.up, fov=self.fov)

    def _dict(self, width: int, height: int) -> dict:
        return {"eye": [float(x) for x in self.eye], "look_at": [float(x) for x in self.look_at],
                "up": [float(x) for x in self.up], "fov": float(self.fov),
                "width": int(width), "height": int(height)}


@dataclass
class TransferFunction:
    """A transfer function: a colormap name (viridis, magma, inferno, plasma, cividis, gray, hot,
    coolwarm) with an optional opacity curve ``alpha`` of (t, a) pairs, or control ``points`` of
    (t, (r, g, b), a); t in [0, 1] over the field's range (docs/transfer_function.md)."""
    colormap: Optional[str] = "viridis"
    alpha: Optional[Sequence[Sequence[float]]] = None
    points: Optional[Sequence[Sequence]] = None

    def spec(self) -> str:
        import json
        if self.points is not None:
            return json.dumps({"points": [{"t": float(t), "rgb": [float(c) for c in rgb],
                                           "alpha": float(a)} for t, rgb, a in self.points]})
        if self.alpha is not None:
            return json.dumps({"colormap": self.colormap,
                               "alpha": [[float(t), float(a)] for t, a in self.alpha]})
        return self.colormap


def settings() -> list:
    """The numeric settings ``render`` takes as keywords (the command line's options)."""
    return [n.replace("-", "_") for n in _sphstream.setting_names()]


_LOOK_NAMES = {"mode", "kernel", "backend", "field", "tf", "grid", "iso", "range", "normalize",
               "log", "resample_max_radius"}


def _look(mode, kernel, backend, tf, options) -> "_sphstream.Look":
    look = _sphstream.Look()
    look.mode, look.kernel, look.backend = mode, kernel, backend
    if tf is not None:
        look.tf = tf.spec() if isinstance(tf, TransferFunction) else str(tf)
    numbers = {}
    known = set(_sphstream.setting_names())
    for key, value in options.items():
        name = key.replace("_", "-")
        if key in ("iso", "range"):
            setattr(look, key, [float(v) for v in np.atleast_1d(value)])
        elif key in ("field", "grid"):
            setattr(look, key, str(value))
        elif key in ("normalize", "log"):
            setattr(look, key, bool(value))
        elif key == "resample_max_radius":
            look.resample_max_radius = float(value)
        elif name in known:
            numbers[name] = float(value)
        else:
            raise TypeError(f"render() got an unexpected keyword argument '{key}' (settings: "
                            f"{', '.join(sorted(_LOOK_NAMES | set(settings())))})")
    look.numbers = numbers
    return look


def render(positions, smoothing_lengths, masses, values=None, *, densities=None,
           mode: str = "column", camera: Optional[Camera] = None, width: int = 512,
           height: int = 512, hsml: str = "h", kernel: str = "m4", backend: str = "auto",
           tf=None, near: float = 0.0, far: float = 0.0, box_size: float = 0.0,
           periodic: str = "auto", stats: bool = False, **settings):
    """Renders particles given as arrays: ``positions`` (N, 3), ``smoothing_lengths`` (N,) in the
    convention ``hsml`` names (see ``HSML_CONVENTIONS``), ``masses`` (N,), optionally ``values``
    (N,) of a field to render instead of the density (with ``densities``, for the volumes m/ρ);
    ``masses`` may be one number for all. ``box_size`` > 0: the particles fill a periodic box of
    that side, [0, L)³ (GADGET) or [−L/2, L/2)³ (Phantom), as a snapshot's BoxSize makes it on the
    command line: kernels crossing a face reach in from the opposite one, nothing outside is drawn
    (``periodic="auto"``); ``periodic="tile"``: the box's periodic copies fill space, up to ``far``
    from the eye (0: two box sides), as ``--periodic tile``; ``"off"``: the box is ignored.
    Keywords are the command line's look options (``iso=[...]``, ``range=(lo, hi)``, ``log=True``,
    ``splat_max_radius=8``, ...). Returns the image, or ``(image, stats)`` with ``stats=True``
    (the ``--stats`` figures of the frame). Bad input raises ValueError naming the array and the
    first bad index. The GIL is released while rendering."""
    camera = camera or Camera()
    # Arrays go down as they are: float32 and float64 ones are read where they lie for column
    # frames of the density (no copy, h's convention a factor applied as they are read).
    positions = np.asarray(positions)
    h_scale = h_factor(hsml)
    masses = np.asarray(masses)
    mass = 0.0
    if masses.ndim == 0:  # one mass for all (GADGET's MassTable)
        masses, mass = None, float(masses)
    look = _look(mode, kernel, backend, tf, settings)
    image, st = _sphstream.render_arrays(positions, np.asarray(smoothing_lengths), h_scale,
                                         masses, mass, values, densities,
                                         camera._dict(width, height), look, float(near),
                                         float(far), float(box_size), periodic)
    return (image, st) if stats else image


def save_png(path, image, lo: float = 0.0, hi: float = 0.0, tf: str = "auto") -> None:
    """Writes an image as ``sphstream render -o`` does: column density through log10 over
    [lo, hi] (``--range``; default: four decades below the maximum) and the colours of ``tf``
    (``--tf``: a colormap name or JSON; "auto": viridis), RGBA over black."""
    _sphstream.write_png(os.fspath(path), np.asarray(image, np.float32), float(lo), float(hi),
                         str(tf))


def _half_the_memory() -> int:
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2
    except (ValueError, OSError):
        return 4 << 30


class Source:
    """A snapshot (GADGET/SWIFT/EAGLE HDF5, GADGET binary, sphstream raw; all parts of a
    multi-file snapshot) or a LOD store, opened once (``sphstream.open``)."""

    def __init__(self, paths, *, particle_type: int = 0, field: str = "density",
                 quality: float = 1.0, memory: Optional[int] = None, periodic=True):
        paths = [os.fspath(paths)] if isinstance(paths, (str, os.PathLike)) else \
            [os.fspath(p) for p in paths]
        o = _sphstream.SourceOptions()
        # periodic: True/"auto" (wrap into the input's box), False/"off", or "tile" (as the
        # command line's --periodic).
        if periodic not in (True, False, "auto", "off", "tile"):
            raise ValueError(f"periodic: {periodic!r} is none of True, False, 'auto', 'off', 'tile'")
        o.particle_type, o.field, o.quality = particle_type, field, quality
        o.periodic, o.tile = periodic not in (False, "off"), periodic == "tile"
        o.frame_bytes = int(memory) if memory else _half_the_memory()
        self._field = field
        self._source = _sphstream.Source(paths, o)

    @property
    def info(self) -> dict:
        """Format, particle count, box, smoothing-length convention, fields, bounds."""
        return self._source.info

    def render(self, camera: Optional[Camera] = None, *, mode: str = "column", width: int = 512,
               height: int = 512, kernel: str = "m4", backend: str = "auto", tf=None,
               near: float = 0.0, far: float = 0.0, stats: bool = False, **settings):
        """As ``sphstream render`` of this input: the image, or ``(image, stats)``."""
        settings.setdefault("field", self._field)
        look = _look(mode, kernel, backend, tf, settings)
        image, st = self._source.render((camera or Camera())._dict(width, height), look,
                                        float(near), float(far))
        return (image, st) if stats else image


def open(paths, **options) -> Source:  # noqa: A001 - the module's own open, as h5py.File
    """Opens a snapshot or LOD store for rendering (``Source``)."""
    return Source(paths, **options)


def preprocess(inputs, output, *, memory: int = 2 << 30, kernel: str = "m4",
               leaf_capacity: int = 0, lossless: bool = False, force: bool = False,
               progress: Optional[Callable[[str], None]] = None) -> dict:
    """``sphstream preprocess``: snapshots to a LOD store under a memory budget (bytes).
    ``progress`` is called with each progress line (from the build's threads, with the GIL); an
    exception it raises is raised once the build is done, and does not stop it. Returns the
    build's figures."""
    inputs = [os.fspath(inputs)] if isinstance(inputs, (str, os.PathLike)) else \
        [os.fspath(p) for p in inputs]
    return _sphstream.preprocess(inputs, os.fspath(output), int(memory), kernel,
                                 int(leaf_capacity), bool(lossless), bool(force), progress)
