"""Column density of the shared GADGET-2 cosmological box from arrays read with h5py.

    python3 examples/python/gadget_box.py tests/data/gadget2-lcdm-gas-z0.hdf5 box.npy

GADGET writes SmoothingLength as the kernel's support radius (hsml="gadget": h = H/2) and the
gas particles' common mass in Header/MassTable[0]. The camera looks down z at the box from
outside it; with periodic=False the box is not wrapped (sphstream.open(path) would wrap and clip
it as `sphstream render` does).
"""
import sys

import h5py
import numpy as np

import sphstream

path, out = sys.argv[1], sys.argv[2]
with h5py.File(path) as f:
    box = float(f["Header"].attrs["BoxSize"])
    gas = f["PartType0"]
    pos, hsml = gas["Coordinates"][()], gas["SmoothingLength"][()]
    mass = np.full(len(pos), f["Header"].attrs["MassTable"][0])

centre = (box / 2,) * 3
camera = sphstream.Camera(eye=(box / 2, box / 2, 3.2 * box), look_at=centre, fov=30)
image, stats = sphstream.render(pos, hsml, mass, hsml="gadget", camera=camera, width=256,
                                height=256, stats=True)
np.save(out, image)
print(f"{len(pos)} particles, {stats['particles_in_view']} in view, backend {stats['backend']}; "
      f"column density {image.min():.3g} to {image.max():.3g} (mass/length²) -> {out}")
