"""Build the arrays the kernels work on from a configuration (geometry, base, state).

Placement (thesis §5.2, docs/model.md): the bottom layer rests at height l0 (plus
an optional drop height) above the base plane (on the other kinds of base, above the
highest base particle within l0 of its footprint), the trailing face at x = l0, the
slider inset 2·l0 from the base's y = 0 edge.
"""
from __future__ import annotations

import inspect
import math
from dataclasses import dataclass

import numpy as np

from ..model.base import CellGrid, base_of, highest_near
from ..model.derived import piston_segments
from ..model.lattice import (
    NN_OFFSETS,
    NNN_OFFSETS,
    SLIDER_OFFSET,
    SQRT2,
    band_layers,
    lattice_indices,
    slider_positions,
    trailing_face,
)
from .kernels import (
    JUNCTION_COLUMNS,
    N_ACC,
    Base,
    Blocks,
    Box,
    Contacts,
    Integrator,
    JunctionLaw,
    JunctionTable,
    Load,
    MicroLaw,
    Piston,
    Sites,
    Springs,
    Totals,
    Work,
    advance,
)

#: advance()'s inputs after (pos, vel, step0, nsteps), by name: System has fields of these names.
KERNEL_INPUTS = tuple(inspect.signature(advance.py_func).parameters)[4:]

#: Capacity of the table of junctions a broken irreversibly (per bottom particle).
BROKEN_CAPACITY = 64

#: Each spring's tension is computed once a step and stored (72 B a particle), not at both
#: ends of the spring: half the square roots and divisions (docs/performance.md).  False
#: computes it at both ends, bitwise the same (the tests compare the two).
STORE_TENSIONS = True
#: Above this many particles the layers above the bottom one are stepped in blocks of about
#: BLOCK_PARTICLES (whole rows; kernels.Blocks), so that the positions and tensions a block
#: reads stay in the cache: below it they stay there anyway, and a block costs its parallel
#: regions.  Either way the run is bitwise the same.
BLOCKS_ABOVE = 500_000
BLOCK_PARTICLES = 32_768


def slab_rows(nx: int, ny: int) -> int:
    """Rows per block: the layer's ny rows in ⌈nx·ny / BLOCK_PARTICLES⌉ slabs of equal
    rows (the last one shorter where they do not divide)."""
    slabs = -(-nx * ny // BLOCK_PARTICLES)
    return -(-ny // slabs)


def junction_capacity(adhesion: float, spacing: float = 1.0) -> int:
    """Junctions one bottom particle can hold: sites of a base grid of spacing s·l0 within
    its reach A·l0, with a margin of one spacing (the disc's rim, the roughness) and 8."""
    return int(math.pi * (adhesion / spacing + 1.0) ** 2) + 8


def junction_table(nb: int, capacity: int, columns: int = 0) -> JunctionTable:
    """An empty junction table: ``capacity`` free slots per bottom particle."""
    return JunctionTable(base=np.full((nb, capacity), -1, dtype=np.int64),
                         columns=np.zeros((nb, capacity, columns)))


def base_with_grid(position: np.ndarray, l0: float) -> Base:
    """The base at ``position`` (m, 3) and its cell grid."""
    # new junctions form within l0, so cells of side l0 and their 3 x 3 neighbourhood suffice
    grid = CellGrid(position, l0)
    return Base(position=position, x0=float(grid.origin[0]), y0=float(grid.origin[1]),
                cell=grid.cell, ncx=int(grid.ncx), ncy=int(grid.ncy), cell_start=grid.start,
                cell_items=grid.items)


@dataclass
class System:
    """Everything a run needs besides the configuration: geometry, base, state arrays.

    Per-particle arrays follow the particle index ``i = ix + nx*iy + nx*ny*iz``; the
    bottom-layer arrays are the first ``nx*ny`` of them (``ix + nx*iy``).  The kernel's
    inputs are grouped by concern (engine/kernels.py); the state is ``pos``, ``vel`` and
    every array of :data:`STATE_GROUPS`, the work arrays are rewritten every step.
    """

    shape: tuple[int, int, int]          # (nx, ny, nz)
    pad: int                             # unused slots before and after the particles
    initial_positions: np.ndarray        # (n, 3)
    # static
    integrator: Integrator
    box: Box
    springs: Springs
    blocks: Blocks
    piston: Piston
    load: Load
    base: Base
    law: JunctionLaw
    micro: MicroLaw
    # state: positions and velocities double-buffered, (2, 3, pad + n + pad)
    pos: np.ndarray
    vel: np.ndarray
    table: JunctionTable
    sites: Sites
    contacts: Contacts
    totals: Totals
    # rewritten every step
    work: Work

    #: The state besides ``pos`` and ``vel``: these fields, each a namedtuple of arrays.
    STATE_GROUPS = ("table", "sites", "contacts", "totals")

    @property
    def n(self) -> int:
        return self.springs.mask.shape[0]

    def lattice(self, array: np.ndarray, buffer: int) -> np.ndarray:
        """View of ``pos`` or ``vel`` buffer as (3, nz, ny, nx)."""
        nx, ny, nz = self.shape
        return array[buffer, :, self.pad:self.pad + self.n].reshape(3, nz, ny, nx)

    def state_arrays(self) -> dict[str, np.ndarray]:
        """Every state array by name (``pos``, ``vel``, then ``group.field``)."""
        arrays = {"pos": self.pos, "vel": self.vel}
        for g in self.STATE_GROUPS:
            group = getattr(self, g)
            arrays.update({f"{g}.{f}": a for f, a in zip(group._fields, group)})
        return arrays

    def kernel_args(self) -> tuple:
        """The arguments of :func:`slipsim.engine.kernels.advance` after step0 and nsteps:
        the fields of the same names, ``micro`` None unless the Oslo law is on (a type of its
        own: the kernel is then compiled without the law it does not use)."""
        return tuple(None if name == "micro" and not self.micro.on else getattr(self, name)
                     for name in KERNEL_INPUTS)

    def copy_state(self) -> dict:
        return {n: a.copy() for n, a in self.state_arrays().items()}

    def restore_state(self, saved: dict) -> None:
        arrays = self.state_arrays()
        for n, a in saved.items():
            arrays[n][...] = a


def micro_junctions(cfg, d, z0: float, rng: np.random.Generator) -> tuple[MicroLaw, Sites]:
    """The Oslo law's inputs and state (anchors to be set where the sites start), each
    junction's threshold factor and re-attachment time drawn once from
    ``rng`` (uniform within ± the spread), so they follow the seed and no thread count.
    Under another law all empty."""
    c = cfg.contact
    nb = d.n_bottom
    on = c.law == "oslo" and bool(cfg.base.enabled)
    ns = c.junctions_per_site if on else 0
    shape = (nb if on else 0, ns)
    threshold = 1.0 + c.threshold_spread * rng.uniform(-1.0, 1.0, shape) if on else np.zeros(shape)
    reattach = (c.reattach_time * (1.0 + c.reattach_spread * rng.uniform(-1.0, 1.0, shape))
                if on else np.zeros(shape))
    micro = MicroLaw(on=on, z0=z0, kn=d.kn, eta_n=d.eta_normal, kt=d.kt,
                     mu_s=float(c.mu_static or 0.0), mu_d=float(c.mu_dynamic or 0.0),
                     # held unstretched while the slider settles under its load
                     settle=float(cfg.run.settle_time),
                     threshold=threshold, reattach=reattach)
    return micro, Sites(anchor_x=np.zeros(shape), anchor_y=np.zeros(shape),
                        wait=np.zeros(shape), age=np.zeros(shape))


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
    base_on = bool(cfg.base.enabled)
    base = base_of(cfg.base, l0, rng) if base_on else np.zeros((0, 3))
    x0, y0 = SLIDER_OFFSET[0] * l0, SLIDER_OFFSET[1] * l0
    # the bottom layer at l0 above the base plane; on a base of another kind, above its
    # highest particle within l0 (where junctions form) of the footprint: none starts joined
    floor = 0.0
    if base_on and cfg.base.kind != "lattice":
        floor = highest_near(base, x0, x0 + (nx - 1) * l0, y0, y0 + (ny - 1) * l0, l0)
        floor = floor if np.isfinite(floor) else 0.0
    z0 = floor + l0 + cfg.slider.drop_height
    while z0 - floor < l0:  # (floor + l0) − floor may round below l0: it would start joined
        z0 = float(np.nextafter(z0, np.inf))
    initial = slider_positions(nx, ny, nz, l0, (x0, y0, z0))
    on_face = trailing_face(initial, l0)
    x_w0 = float(initial[on_face, 0].min()) - cfg.piston.gap
    # the wall's segments: each starts where the previous one ended (x_0 = x_w0 exactly)
    starts, velocities, travel = (np.array(c, dtype=np.float64) for c in zip(*piston_segments(cfg)))
    # the piston's band of layers (the whole face by default); the wall stays where the face is
    in_band = np.isin(np.arange(n) // nb, band_layers(nz, cfg.piston.z_min, cfg.piston.z_max))

    # the domain: leaving it means the integration has blown up
    pts = np.vstack([initial, base]) if base_on else initial
    margin = 10.0 * max(nx, ny, nz) * l0
    lo = pts.min(axis=0) - margin
    hi = pts.max(axis=0) + margin
    # below the base: 2 l0 under its plane (lattice) or its lowest particle
    if base_on:
        z_lo = -2.0 * l0 if cfg.base.kind == "lattice" else float(base[:, 2].min()) - 2.0 * l0
    else:
        z_lo = lo[2]

    offsets = np.array(NN_OFFSETS + NNN_OFFSETS, dtype=np.int64)
    flat = offsets @ np.array([1, nx, nx * ny])
    f_critical = cfg.contact.critical_force
    pad = nx * ny + nx + 1
    # unused slots sit far away (never at distance zero), and are masked out anyway
    pos = np.full((2, 3, n + 2 * pad), 1.0e6 * max(nx, ny, nz) * l0)
    pos[:, :, pad:pad + n] = initial.T
    # the Oslo law's track: the plane the bottom layer rests on unloaded (its placement
    # height without the drop), its junctions attached where the sites start
    micro, sites = micro_junctions(cfg, d, floor + l0, rng)
    if micro.on:
        sites.anchor_x[...] = initial[:nb, 0:1]
        sites.anchor_y[...] = initial[:nb, 1:2]
    return System(
        shape=(nx, ny, nz), pad=pad, initial_positions=initial,
        integrator=Integrator(dt=d.dt, m0=d.m0, g=d.g),
        box=Box(x_lo=float(lo[0]), x_hi=float(hi[0]), y_lo=float(lo[1]), y_hi=float(hi[1]),
                z_lo=float(z_lo), z_hi=float(hi[2])),
        springs=Springs(*(int(o) for o in flat), k1=d.k1, k2=d.k2, rest1=l0, rest2=SQRT2 * l0,
                        eta1=d.eta1, eta2=d.eta2, mask=neighbour_mask(nx, ny, nz, offsets)),
        blocks=Blocks(slab=slab_rows(nx, ny) if n > BLOCKS_ABOVE else 0),
        # no piston: no particle on its face
        piston=Piston(face_index=np.flatnonzero(on_face & in_band & bool(cfg.piston.enabled)),
                      starts=starts, positions=x_w0 + travel, velocities=velocities, kw=d.kw),
        load=Load(first=n - nb, f=d.top_force),
        base=base_with_grid(base, l0),
        law=JunctionLaw(l0=l0, kb=d.kb, eta_b=d.eta_contact, reach=cfg.contact.adhesion * l0,
                        f_critical=np.inf if f_critical is None else float(f_critical),
                        irreversible=bool(cfg.contact.irreversible),
                        aging=cfg.contact.law == "aging",
                        aging_rate=float(cfg.contact.aging_rate or 0.0),
                        aging_time=float(cfg.contact.aging_time or 1.0)),
        micro=micro, sites=sites,
        pos=pos, vel=np.zeros_like(pos),
        # (the Oslo law's sites hold no junctions with base particles)
        table=junction_table(nb, 0 if micro.on else junction_capacity(cfg.contact.adhesion,
                                                                      cfg.base.spacing or 1.0),
                             len(JUNCTION_COLUMNS[cfg.contact.law])),
        contacts=Contacts(
            broken=np.full((nb, BROKEN_CAPACITY if cfg.contact.irreversible else 1), -1,
                           dtype=np.int64),
            n_broken=np.zeros(nb, dtype=np.int64),
            search=np.full((nb, 4), -1.0),           # ρ² < 0: search at the first step
            force=np.zeros((3, nb)), damping=np.zeros(nb),
            count=np.zeros(nb, dtype=np.int64), loss=np.zeros(nb),
            err=np.zeros(nb, dtype=np.int64), dissipation=np.zeros(nb)),
        totals=Totals(acc=np.zeros(N_ACC), error=np.zeros(3, dtype=np.int64)),
        work=Work(push=np.zeros(n), power=np.zeros(n), invalid=np.zeros(n, dtype=np.int64),
                  elastic=np.zeros((3, n)),
                  tension=np.zeros((9, n + 2 * pad if STORE_TENSIONS else 0)),
                  site_damping=np.zeros(nb)),
    )
