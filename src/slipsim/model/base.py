"""The base: a rigid, immobile plane of particles with single-scale roughness (thesis §4.4).

Base particle (bx, by) has index ``bx + X*by`` and nominal position
(bx·l0, by·l0, 0); every coordinate is displaced by an independent random
amount, uniform on [-a, a]·l0 or Gaussian with standard deviation a·l0.
"""
from __future__ import annotations

import numpy as np


def make_base(length: int, width: int, l0: float, roughness: float, distribution: str,
              rng: np.random.Generator) -> np.ndarray:
    """(length·width, 3) base positions, displaced by ``rng`` (passed explicitly: reproducible)."""
    by, bx = np.meshgrid(np.arange(width), np.arange(length), indexing="ij")
    nominal = np.stack([bx.ravel(), by.ravel(), np.zeros(bx.size)], axis=1) * l0
    if distribution == "uniform":
        jitter = rng.uniform(-roughness, roughness, size=nominal.shape)
    elif distribution == "gaussian":
        jitter = rng.normal(0.0, roughness, size=nominal.shape)
    else:
        raise ValueError(f"base.distribution: must be 'uniform' or 'gaussian' (got {distribution!r})")
    return nominal + jitter * l0


class CellGrid:
    """A static cell list over the base, so that contact search is linear in the bottom layer.

    Cells are squares of side ``cell`` (≥ the contact search radius) in the x-y plane;
    ``start[c]:start[c+1]`` indexes ``items`` for cell c = cx + ncx*cy.
    """

    def __init__(self, base: np.ndarray, cell: float):
        if len(base) == 0:
            self.origin = np.zeros(2)
            self.ncx = self.ncy = 1
            self.start = np.zeros(2, dtype=np.int64)
            self.items = np.zeros(0, dtype=np.int64)
            self.cell = float(cell)
            return
        self.cell = float(cell)
        self.origin = base[:, :2].min(axis=0)
        span = base[:, :2].max(axis=0) - self.origin
        self.ncx, self.ncy = (np.floor(span / cell).astype(np.int64) + 1).tolist()
        cx = np.floor((base[:, 0] - self.origin[0]) / cell).astype(np.int64)
        cy = np.floor((base[:, 1] - self.origin[1]) / cell).astype(np.int64)
        c = cx + self.ncx * cy
        self.items = np.argsort(c, kind="stable").astype(np.int64)
        counts = np.bincount(c, minlength=self.ncx * self.ncy)
        self.start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
