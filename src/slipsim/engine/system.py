"""Build the arrays the kernels work on from a configuration (geometry, base, state).

Placement (MODEL.md §1, thesis §5.2): the bottom layer rests at height l0 (plus
an optional drop height) above the base plane, the trailing face at x = l0, the
slider inset 2·l0 from the base's y = 0 edge.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.base import CellGrid, make_base
from ..model.lattice import (
    NN_OFFSETS,
    NNN_OFFSETS,
    SQRT2,
    lattice_indices,
    slider_positions,
    trailing_face,
)
from .kernels import N_ACC, Springs, StepParams

#: Capacity of the table of junctions a broken irreversibly (per bottom particle).
BROKEN_CAPACITY = 64


def junction_capacity(adhesion: float) -> int:
    """Junctions one bottom particle can hold: base sites within reach A·l0, with margin."""
    return int(math.pi * (adhesion + 1.0) ** 2) + 8


@dataclass
class System:
    """Everything a run needs besides the configuration: geometry, base, state arrays.

    Per-particle arrays follow the particle index ``i = ix + nx*iy + nx*ny*iz``; the
    bottom-layer arrays are the first ``nx*ny`` of them (``ix + nx*iy``).
    """

    shape: tuple[int, int, int]          # (nx, ny, nz)
    pad: int                             # unused slots before and after the particles
    initial_positions: np.ndarray        # (n, 3)
    base: np.ndarray                     # (n_base, 3)
    grid: CellGrid
    face_index: np.ndarray               # particles of the trailing face
    params: StepParams
    springs: Springs
    mask: np.ndarray                     # (n,) bit o set: neighbour o exists
    face: np.ndarray                     # (n,) 1.0 on the trailing face (0 if no piston)
    # state, double-buffered: (2, 3, pad + n + pad)
    pos: np.ndarray
    vel: np.ndarray
    junctions: np.ndarray                # (nb, capacity) base indices, −1 free
    broken: np.ndarray                   # (nb, BROKEN_CAPACITY or 1)
    n_broken: np.ndarray                 # (nb,)
    junction_search: np.ndarray          # (nb, 4) where the last search for new junctions was, ρ²
    contact_force: np.ndarray            # (3, nb) elastic junction force at the last step
    contact_damping: np.ndarray          # (nb,) η_b × junction count at the last step
    contact_count: np.ndarray            # (nb,)
    break_loss: np.ndarray               # (nb,)
    contact_err: np.ndarray              # (nb,)
    dissipation: np.ndarray              # (nb,) accumulated since the last field frame
    power: np.ndarray                    # (n,) damping power at the last step
    acc: np.ndarray                      # (N_ACC,)
    error: np.ndarray                    # (3,)

    _STATE = ("pos", "vel", "junctions", "broken", "n_broken", "junction_search",
              "contact_force", "contact_damping", "contact_count", "break_loss", "contact_err",
              "dissipation", "power", "acc", "error")

    @property
    def n(self) -> int:
        return self.mask.shape[0]

    def lattice(self, array: np.ndarray, buffer: int) -> np.ndarray:
        """View of ``pos`` or ``vel`` buffer as (3, nz, ny, nx)."""
        nx, ny, nz = self.shape
        return array[buffer, :, self.pad:self.pad + self.n].reshape(3, nz, ny, nx)

    def kernel_args(self) -> tuple:
        """The arrays of :func:`slipsim.engine.kernels.advance`, after step0 and nsteps."""
        return (self.params, self.springs, self.mask, self.face, self.face_index, self.base,
                self.grid.start, self.grid.items, self.junctions, self.broken, self.n_broken,
                self.junction_search, self.contact_force, self.contact_damping,
                self.contact_count, self.break_loss, self.contact_err, self.dissipation,
                self.power, self.acc, self.error)

    def copy_state(self) -> dict:
        return {n: getattr(self, n).copy() for n in self._STATE}

    def restore_state(self, saved: dict) -> None:
        for n, a in saved.items():
            getattr(self, n)[...] = a


def neighbour_mask(nx: int, ny: int, nz: int, offsets: np.ndarray) -> np.ndarray:
    """Per particle, bit o set when neighbour ``offsets[o]`` lies inside the lattice."""
    ijk = lattice_indices(nx, ny, nz)
    mask = np.zeros(len(ijk), dtype=np.int64)
    for o, off in enumerate(offsets):
        q = ijk + off
        ok = ((q >= 0) & (q < np.array([nx, ny, nz]))).all(axis=1)
        mask |= ok.astype(np.int64) << o
    return mask


def build_system(cfg, d, rng: np.random.Generator) -> System:
    """Lattice, base and initial state for configuration ``cfg`` with derived values ``d``."""
    nx, ny, nz, l0 = d.nx, d.ny, d.nz, d.l0
    n, nb = nx * ny * nz, nx * ny
    origin = (l0, 2.0 * l0, l0 + cfg.slider.drop_height)
    initial = slider_positions(nx, ny, nz, l0, origin)
    base_on = bool(cfg.base.enabled)
    if base_on:
        base = make_base(d.base_nx, d.base_ny, l0, cfg.base.roughness, cfg.base.distribution, rng)
    else:
        base = np.zeros((0, 3))
    # new junctions form within l0, so cells of side l0 and their 3 x 3 neighbourhood suffice
    grid = CellGrid(base, l0)
    on_face = trailing_face(initial, l0)
    x_w0 = float(initial[on_face, 0].min()) - cfg.piston.gap
    piston_on = bool(cfg.piston.enabled)

    # the domain: leaving it means the integration has blown up
    pts = np.vstack([initial, base]) if base_on else initial
    margin = 10.0 * max(nx, ny, nz) * l0
    lo = pts.min(axis=0) - margin
    hi = pts.max(axis=0) + margin
    z_lo = -2.0 * l0 if base_on else lo[2]

    f_critical = cfg.contact.critical_force
    params = StepParams(
        dt=d.dt, m0=d.m0, g=d.g, x_w0=x_w0, vw=d.vw, settle_time=cfg.run.settle_time,
        kw=d.kw, piston_on=piston_on, l0=l0, kb=d.kb, eta_b=d.eta_contact,
        reach=cfg.contact.adhesion * l0,
        f_critical=np.inf if f_critical is None else float(f_critical),
        irreversible=bool(cfg.contact.irreversible), base_on=base_on,
        grid_x=float(grid.origin[0]), grid_y=float(grid.origin[1]), grid_cell=grid.cell,
        grid_nx=int(grid.ncx), grid_ny=int(grid.ncy),
        x_lo=float(lo[0]), x_hi=float(hi[0]), y_lo=float(lo[1]), y_hi=float(hi[1]),
        z_lo=float(z_lo), z_hi=float(hi[2]),
    )
    offsets = np.array(NN_OFFSETS + NNN_OFFSETS, dtype=np.int64)
    flat = offsets @ np.array([1, nx, nx * ny])
    springs = Springs(*(int(o) for o in flat), k1=d.k1, k2=d.k2, rest1=l0,
                      rest2=SQRT2 * l0, eta1=d.eta1, eta2=d.eta2)
    pad = nx * ny + nx + 1

    # unused slots sit far away (never at distance zero), and are masked out anyway
    pos = np.full((2, 3, n + 2 * pad), 1.0e6 * max(nx, ny, nz) * l0)
    pos[:, :, pad:pad + n] = initial.T
    cap = junction_capacity(cfg.contact.adhesion)
    return System(
        shape=(nx, ny, nz), pad=pad, initial_positions=initial, base=base, grid=grid,
        face_index=np.flatnonzero(on_face).astype(np.int64) if piston_on
        else np.zeros(0, dtype=np.int64),
        params=params, springs=springs, mask=neighbour_mask(nx, ny, nz, offsets),
        face=(on_face & piston_on).astype(np.float64),
        pos=pos, vel=np.zeros_like(pos),
        junctions=np.full((nb, cap), -1, dtype=np.int64),
        broken=np.full((nb, BROKEN_CAPACITY if cfg.contact.irreversible else 1), -1,
                       dtype=np.int64),
        n_broken=np.zeros(nb, dtype=np.int64),
        # ρ² < 0: search at the first step
        junction_search=np.full((nb, 4), -1.0),
        contact_force=np.zeros((3, nb)), contact_damping=np.zeros(nb),
        contact_count=np.zeros(nb, dtype=np.int64), break_loss=np.zeros(nb),
        contact_err=np.zeros(nb, dtype=np.int64), dissipation=np.zeros(nb),
        power=np.zeros(n), acc=np.zeros(N_ACC), error=np.zeros(3, dtype=np.int64),
    )
