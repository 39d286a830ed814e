"""The base: a rigid, immobile set of particles the slider rests on (docs/model.md, "Kinds of base").

Three kinds (``base.kind``), each covering the rectangle [0, length·l0) × [0, width·l0):

- ``lattice`` (thesis §4.4): particle (bx, by) has index ``bx + X*by`` and nominal position
  (bx·l0, by·l0, 0);
- ``self_affine``: a square grid of spacing s·l0 (index ``i + nx*j``) at the heights of a
  periodic self-affine height field (:func:`self_affine_heights`);
- ``incommensurate``: a square lattice of spacing s·l0 rotated by ``angle`` about the origin,
  the sites inside the rectangle, row by row (:func:`rotated_rows`).

On the lattice and incommensurate kinds every coordinate is then displaced by an independent
random amount, uniform on [-a, a]·l0 or Gaussian with standard deviation a·l0.  The counting
functions here are plain Python (no NumPy), so that ``derive`` can count the base's particles
exactly, as they are built.
"""
from __future__ import annotations

import math

import numpy as np


def grid_count(extent: float, spacing: float) -> int:
    """How many sites i·spacing (i = 0, 1, ...) lie in [0, extent) (2^63 when more than 2^62:
    past what a run can count)."""
    if not extent / spacing < 2.0**62:
        return 2**63
    n = max(math.ceil(extent / spacing), 1)
    while n > 1 and (n - 1) * spacing >= extent:
        n -= 1
    while n * spacing < extent:
        n += 1
    return n


def _rotation(angle: float) -> tuple[float, float]:
    # math, not NumPy: the rows are counted in plain Python and built in NumPy from these
    return math.cos(math.radians(angle)), math.sin(math.radians(angle))


def _rotated_site(i: int, j: int, spacing: float, c: float, s: float) -> tuple[float, float]:
    """Site (i, j) of the rotated lattice, in l0 (the same operations as in make_base)."""
    return (i * c - j * s) * spacing, (i * s + j * c) * spacing


def rotated_rows(length: float, width: float, spacing: float,
                 angle: float) -> list[tuple[int, int, int]]:
    """(j, i_lo, i_hi) of each row j of the lattice of spacing ``spacing`` rotated by ``angle``
    (degrees, |angle| ≤ 45) whose sites i_lo ≤ i < i_hi lie in [0, length) × [0, width)."""
    c, s = _rotation(angle)

    def inside(i, j):
        x, y = _rotated_site(i, j, spacing, c, s)
        return 0.0 <= x < length and 0.0 <= y < width

    corners = [(0.0, 0.0), (length, 0.0), (0.0, width), (length, width)]
    along = [(-x * s + y * c) / spacing for x, y in corners]      # row coordinate j
    rows = []
    for j in range(math.floor(min(along)) - 1, math.ceil(max(along)) + 2):
        # the row's line meets the rectangle on an interval of i, from the four edges
        lo, hi = j * s / c, (length / spacing + j * s) / c          # 0 ≤ x < length
        if s > 0:
            lo, hi = max(lo, -j * c / s), min(hi, (width / spacing - j * c) / s)
        elif s < 0:
            lo, hi = max(lo, (width / spacing - j * c) / s), min(hi, -j * c / s)
        elif not 0.0 <= j * c * spacing < width:
            continue
        if hi < lo - 2:
            continue
        i_lo, i_hi = math.floor(lo) - 1, math.ceil(hi) + 1
        # settle the ends on the exact test, as make_base's sites will be
        while i_lo < i_hi and not inside(i_lo, j):
            i_lo += 1
        while i_hi > i_lo and not inside(i_hi - 1, j):
            i_hi -= 1
        if i_hi > i_lo:
            rows.append((j, i_lo, i_hi))
    return rows


def self_affine_heights(nx: int, ny: int, spacing: float, hurst: float, rms_height: float,
                        short_cutoff: float, long_cutoff: float,
                        rng: np.random.Generator) -> np.ndarray:
    """(ny, nx) heights of a periodic self-affine surface on a grid of spacing ``spacing``.

    Fourier filtering of white noise: the power spectrum is C(q) ∝ q^(−2−2H) for
    q_long ≤ q ≤ q_short (q = 2π/wavelength), C(q_long) below q_long (the roll-off), zero
    above q_short and at q = 0; the noise is drawn from ``rng``.  Lengths are in any one
    unit (the base uses l0); the result has zero mean and exactly the rms ``rms_height``.
    """
    noise = rng.standard_normal((ny, nx))
    qx = 2.0 * np.pi * np.fft.rfftfreq(nx, d=spacing)
    qy = 2.0 * np.pi * np.fft.fftfreq(ny, d=spacing)
    q = np.hypot(qx[None, :], qy[:, None])
    q_long, q_short = 2.0 * np.pi / long_cutoff, 2.0 * np.pi / short_cutoff
    # amplitude √C(q), with C(q_long) = 1
    amplitude = (np.maximum(q, q_long) / q_long) ** (-1.0 - hurst)
    amplitude[(q > q_short * (1.0 + 1e-12)) | (q == 0.0)] = 0.0
    h = np.fft.irfft2(np.fft.rfft2(noise) * amplitude, s=(ny, nx))
    h -= h.mean()
    return h * (rms_height / np.sqrt(np.mean(h * h)))


def _jittered(x: np.ndarray, y: np.ndarray, l0: float, roughness: float, distribution: str,
              rng: np.random.Generator) -> np.ndarray:
    """Sites (x, y, 0)·l0 with every coordinate displaced by ``rng`` (roughness a in l0)."""
    nominal = np.stack([x, y, np.zeros(x.size)], axis=1) * l0
    if distribution == "uniform":
        jitter = rng.uniform(-roughness, roughness, size=nominal.shape)
    elif distribution == "gaussian":
        jitter = rng.normal(0.0, roughness, size=nominal.shape)
    else:
        raise ValueError(f"base.distribution: must be 'uniform' or 'gaussian' (got {distribution!r})")
    return nominal + jitter * l0


def make_base(length: int, width: int, l0: float, roughness: float, distribution: str,
              rng: np.random.Generator) -> np.ndarray:
    """(length·width, 3) lattice base positions, displaced by ``rng`` (passed explicitly:
    reproducible)."""
    by, bx = np.meshgrid(np.arange(width), np.arange(length), indexing="ij")
    return _jittered(bx.ravel(), by.ravel(), l0, roughness, distribution, rng)


def incommensurate_base(length: int, width: int, l0: float, spacing: float, angle: float,
                        roughness: float, distribution: str,
                        rng: np.random.Generator) -> np.ndarray:
    """(n_base, 3) positions of the rotated lattice's sites in the base's rectangle, row by
    row (:func:`rotated_rows`), displaced by ``rng`` as the lattice's."""
    c, s = _rotation(angle)
    rows = rotated_rows(length, width, spacing, angle)
    i = np.concatenate([np.arange(lo, hi) for _, lo, hi in rows]).astype(np.float64)
    j = np.concatenate([np.full(hi - lo, r) for r, lo, hi in rows]).astype(np.float64)
    x, y = _rotated_site(i, j, spacing, c, s)
    return _jittered(x, y, l0, roughness, distribution, rng)


def self_affine_base(length: int, width: int, l0: float, spacing: float, hurst: float,
                     rms_height: float, short_cutoff: float, long_cutoff: float,
                     rng: np.random.Generator) -> np.ndarray:
    """(nx·ny, 3) positions of the grid of spacing ``spacing`` over the base's rectangle
    (index ``i + nx*j``) at the heights of :func:`self_affine_heights` (lengths in l0)."""
    nx, ny = grid_count(length, spacing), grid_count(width, spacing)
    h = self_affine_heights(nx, ny, spacing, hurst, rms_height, short_cutoff, long_cutoff, rng)
    by, bx = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    return np.stack([bx.ravel() * spacing, by.ravel() * spacing, h.ravel()], axis=1) * l0


def base_of(b, l0: float, rng: np.random.Generator) -> np.ndarray:
    """The base of the resolved configuration section ``b`` (``cfg.base``), in metres."""
    if b.kind == "self_affine":
        return self_affine_base(b.length, b.width, l0, b.spacing, b.hurst, b.rms_height,
                                b.short_cutoff, b.long_cutoff, rng)
    if b.kind == "incommensurate":
        return incommensurate_base(b.length, b.width, l0, b.spacing, b.angle, b.roughness,
                                   b.distribution, rng)
    return make_base(b.length, b.width, l0, b.roughness, b.distribution, rng)


def highest_near(base: np.ndarray, x0: float, x1: float, y0: float, y1: float,
                 within: float) -> float:
    """The highest z of the base particles within ``within`` (in x-y) of the rectangle
    [x0, x1] × [y0, y1]; −inf when there is none."""
    dx = np.maximum(np.maximum(x0 - base[:, 0], base[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - base[:, 1], base[:, 1] - y1), 0.0)
    near = dx * dx + dy * dy <= within * within
    return float(base[near, 2].max()) if near.any() else -np.inf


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
