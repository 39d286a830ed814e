"""The slider: a simple cubic lattice of point masses (thesis §4.2–4.3).

Particle (ix, iy, iz) has index ``ix + nx*iy + nx*ny*iz`` (thesis §5.2); the
bottom layer is ``iz = 0``.  Each particle is joined to its nearest neighbours
(distance l0, stiffness k1) and to its face-diagonal next-nearest neighbours
(distance √2·l0, stiffness k2); there are no body diagonals, so an interior
particle has 6 + 12 = 18 neighbours and a corner 3 + 3 = 6.
"""
from __future__ import annotations

import math

import numpy as np

#: Where the slider's first particle starts over the base's origin, (x, y) in l0: the trailing
#: face at x = l0, the slider inset 2·l0 from the base's y = 0 edge (engine/system.py).
SLIDER_OFFSET = (1.0, 2.0)

#: Nearest-neighbour offsets (dx, dy, dz), all six.
NN_OFFSETS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
#: Face-diagonal next-nearest offsets, all twelve.
NNN_OFFSETS = tuple(
    (a, b, 0) for a in (1, -1) for b in (1, -1)
) + tuple((a, 0, c) for a in (1, -1) for c in (1, -1)) + tuple(
    (0, b, c) for b in (1, -1) for c in (1, -1)
)
#: One of each ±pair: every bond listed once (for energies and bond lists).
NN_HALF = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
NNN_HALF = ((1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1))

SQRT2 = math.sqrt(2.0)


def slider_positions(nx: int, ny: int, nz: int, l0: float, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Initial (n, 3) positions, regular spacing l0, particle (0,0,0) at ``origin``."""
    iz, iy, ix = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    pos = np.stack([ix.ravel(), iy.ravel(), iz.ravel()], axis=1) * l0
    return pos + np.asarray(origin, dtype=np.float64)


def lattice_indices(nx: int, ny: int, nz: int) -> np.ndarray:
    """(n, 3) integer lattice coordinates (ix, iy, iz) in index order."""
    iz, iy, ix = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    return np.stack([ix.ravel(), iy.ravel(), iz.ravel()], axis=1)


def pair_slices(shape, offset) -> tuple[tuple[slice, ...], tuple[slice, ...]]:
    """Slices of a (..., nz, ny, nx) lattice array selecting every particle that has a
    neighbour at ``offset`` = (dx, dy, dz), and those neighbours, in the same order."""
    nz, ny, nx = shape
    here, there = [], []
    for n, d in zip((nz, ny, nx), reversed(offset)):
        here.append(slice(max(0, -d), n - max(0, d)))
        there.append(slice(max(0, d), n + min(0, d)))
    return tuple(here), tuple(there)


def bond_list(nx: int, ny: int, nz: int):
    """Every internal spring once: ``(i, j, nearest)`` with ``nearest`` True for NN bonds."""
    idx = np.arange(nx * ny * nz).reshape(nz, ny, nx)
    first, second, kind = [], [], []
    for nearest, offsets in ((True, NN_HALF), (False, NNN_HALF)):
        for offset in offsets:
            here, there = pair_slices(idx.shape, offset)
            src, dst = idx[here], idx[there]
            first.append(src.ravel())
            second.append(dst.ravel())
            kind.append(np.full(src.size, nearest))
    return np.concatenate(first), np.concatenate(second), np.concatenate(kind)


def neighbour_counts(nx: int, ny: int, nz: int) -> tuple[np.ndarray, np.ndarray]:
    """Per particle, the number of NN and of NNN neighbours (from the bond list)."""
    i, j, nearest = bond_list(nx, ny, nz)
    n = nx * ny * nz
    nn = np.bincount(i[nearest], minlength=n) + np.bincount(j[nearest], minlength=n)
    nnn = np.bincount(i[~nearest], minlength=n) + np.bincount(j[~nearest], minlength=n)
    return nn, nnn


def trailing_face(positions: np.ndarray, l0: float) -> np.ndarray:
    """Particles the piston pushes: initial x within 0.25·l0 of the minimum (thesis ``find_wall``)."""
    x = positions[:, 0]
    return (x - x.min()) < 0.25 * l0


def band_layers(nz: int, z_min: float | None = None, z_max: float | None = None) -> range:
    """The layers ``iz`` with z_min ≤ iz ≤ z_max (layer iz sits iz·l0 above the bottom
    layer; None: no bound): the piston's band (``piston.z_min``, ``piston.z_max``)."""
    lo = 0 if z_min is None else math.ceil(z_min)
    hi = nz - 1 if z_max is None else min(math.floor(z_max), nz - 1)
    return range(lo, hi + 1)
