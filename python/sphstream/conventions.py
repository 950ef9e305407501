"""Smoothing-length conventions of the SPH codes and Python tools, and their conversion to
sphstream's h (kernel support 2h, M4 and Wendland C2 as in the README's Conventions).

Each entry gives the factor f with h = f * (the tool's smoothing length) and what the tool's
number means. The table is the README's ("Smoothing lengths in other tools").
"""
from __future__ import annotations

import numpy as np

# SWIFT's kernel_gamma (support / h_SWIFT) of the cubic spline in 3D (Dehnen & Aly 2012), what
# formats/hdf5_reader.cpp assumes when /HydroScheme has no "Kernel gamma".
SWIFT_CUBIC_GAMMA = 1.825742

HSML_CONVENTIONS = {
    "h": (1.0, "sphstream's h: the kernel reaches 2h"),
    "gadget": (0.5, "GADGET/EAGLE SmoothingLength (and SPLASH's h for GADGET data): the support "
                    "radius H; h = H/2"),
    "swift": (SWIFT_CUBIC_GAMMA / 2, "SWIFT SmoothingLengths h_S with support gamma*h_S "
                                     "(gamma = 1.825742, cubic spline); h = gamma*h_S/2"),
    "swiftsimio": (SWIFT_CUBIC_GAMMA / 2, "swiftsimio's smoothing_lengths are SWIFT's h_S; its "
                                          "projection kernels reach gamma*h_S"),
    "phantom": (1.0, "Phantom h (M4 reaches 2h)"),
    "sarracen": (1.0, "sarracen's h column is Phantom's (M4 reaches 2h)"),
    "pynbody": (1.0, "pynbody's 'smooth' is h, its kernels reach 2h"),
    "yt": (0.5, "yt's smoothing_length is the support radius (its kernels are defined on "
                "r/H in [0, 1]); h = H/2"),
}


def h_factor(convention: str = "h", gamma: float | None = None) -> float:
    """The factor f with sphstream's h = f * (a tool's smoothing length). For "swift" and
    "swiftsimio", ``gamma`` is the snapshot's /HydroScheme "Kernel gamma" when it is not the
    cubic spline's."""
    try:
        factor, _ = HSML_CONVENTIONS[convention]
    except KeyError:
        raise ValueError(f"hsml: unknown convention '{convention}' (one of "
                         f"{', '.join(HSML_CONVENTIONS)})") from None
    if gamma is not None:
        if convention not in ("swift", "swiftsimio"):
            raise ValueError("hsml: gamma applies to the swift and swiftsimio conventions")
        factor = gamma / 2
    return factor


def to_h(smoothing_lengths, convention: str = "h", gamma: float | None = None) -> np.ndarray:
    """sphstream's h from a tool's smoothing lengths (h_factor's conversion)."""
    factor = h_factor(convention, gamma)
    a = np.asarray(smoothing_lengths)
    return a if factor == 1.0 else a * factor
