"""The compiled time loop: many velocity-Verlet steps per call, no Python per step.

Data layout: positions and velocities are structure-of-arrays, ``pos[b, c, pad + i]``
for buffer ``b``, component ``c`` and particle ``i = ix + nx*iy + nx*ny*iz``,
with ``pad`` unused slots at both ends so that every neighbour ``i + offset``
can be read without a bounds test; a per-particle bit mask says which of the
18 neighbours exist.  Step ``s`` reads buffer ``s % 2`` — x(t_s) and the
half-step velocity v(t_s − dt/2) — and writes buffer ``(s+1) % 2``:

    F(t_s)        = forces(x(t_s), v(t_s − dt/2))        (damping uses v(t_s − dt/2))
    v(t_s + dt/2) = v(t_s − dt/2) + F(t_s) dt / m0
    x(t_s+1)      = x(t_s) + v(t_s + dt/2) dt

which is velocity Verlet (thesis eqs. 5.1–5.3) written as leapfrog.  Every
write goes to the other buffer and every particle gathers the forces of its own
bonds (each bond's force is summed at both ends), so particles can be computed in
any order, in blocks or not, on any number of threads, with bitwise-identical
results.  After step s the two buffers hold the complete state at t_s: x(t_s) and
v(t_s) = (v(t_s − dt/2) + v(t_s + dt/2)) / 2.

Sums over particles (dissipated power, piston force) are taken serially in
index order after each step, never reduced across threads.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np

from .._jit import inlined_by_llvm, kernel, law, parallel_kernel, prange, serial_twin
from ..interactions.contacts import (
    ERR_BROKEN_TABLE_FULL,
    ERR_JUNCTION_TABLE_FULL,
    ERR_OVERCOMPRESSED,
    OVERCOMPRESSED,
    junction_force,
)
from ..interactions.micro_junctions import site_update
from ..interactions.piston import piston_force, wall_position, wall_speed
from ..interactions.springs import damper, spring_tension
from ..model.lattice import NN_HALF, NN_OFFSETS, NNN_HALF, NNN_OFFSETS

ERR_NONFINITE = 1
ERR_OUTSIDE = 2

# -- what the kernel is given, by concern (all built in engine/system.py) -------------------
# Static during a run:

#: Time step, particle mass and effective gravity g′.
Integrator = namedtuple("Integrator", "dt m0 g")
#: The domain: a particle leaving it means the integration has blown up.
Box = namedtuple("Box", "x_lo x_hi y_lo y_hi z_lo z_hi")
#: The lattice's springs: the 18 neighbour offsets o0..o17 in the flat index (6 NN, then 12
#: NNN, in the order of model/lattice.py), the NN / NNN stiffness, rest length and damping,
#: and the per-particle neighbour bit masks.  The offsets are separate scalar fields
#: because a parallel loop body cannot receive a tuple.
Springs = namedtuple("Springs", " ".join(f"o{o}" for o in range(18))
                     + " k1 k2 rest1 rest2 eta1 eta2 mask")
#: The order of the layers above the bottom one: blocks of ``slab`` rows (y), each taken
#: through every layer before the next (0: the whole slider in one pass).  Either way the
#: results are bitwise the same.
Blocks = namedtuple("Blocks", "slab")
#: The piston: the trailing-face particles it pushes (none: no piston), its segments' start
#: times, the wall's positions then and its velocities in them (one segment without a
#: schedule), and its stiffness.
Piston = namedtuple("Piston", "face_index starts positions velocities kw")
#: The load on the top face: the first particle of the top layer (the top layer is
#: ``first`` … n − 1) and the −z force on each of its particles (0: no load).
Load = namedtuple("Load", "first f")
#: The base (no particles: no base) and its static cell grid (cells of side ``cell`` from
#: (x0, y0), ncx × ncy of them; ``cell_start[c]:cell_start[c+1]`` indexes ``cell_items``).
Base = namedtuple("Base", "position x0 y0 cell ncx ncy cell_start cell_items")
#: The junction law: rest length l0, stiffness kb, damping η_b, reach A·l0, critical
#: force (inf: none), whether a junction broken by it may never form again, and whether
#: junctions age (contact.law = "aging": the critical force grows as
#: 1 + aging_rate ln(1 + age / aging_time), the age in the table's column AGE).
JunctionLaw = namedtuple("JunctionLaw", "l0 kb eta_b reach f_critical irreversible "
                                        "aging aging_rate aging_time")
#: The Oslo micro-junction law (interactions/micro_junctions.py), in place of the junctions
#: when ``on``: the track's plane z0, the foundation's stiffness and damping, the junctions'
#: tangential stiffness (a site's n_s together), μs, μd, until when they are locked (the
#: settling time), and per junction (sites, n_s) its threshold factor and re-attachment
#: time (quenched, drawn at build time).
MicroLaw = namedtuple("MicroLaw", "on z0 kn eta_n kt mu_s mu_d settle threshold reattach")

# The state (saved and restored whole, see System):

#: The junction table: bottom particle i's junctions in slots ``base[i, :]`` (base indices,
#: −1 free, the occupied ones first) and their per-junction state ``columns[i, slot, c]``
#: (one column per name in JUNCTION_COLUMNS[contact.law]).  The kernel keeps, compacts and frees
#: whole slots, so a new column moves with its junction without touching the kernel.
JunctionTable = namedtuple("JunctionTable", "base columns")
#: Per bottom particle: base particles it may never join again (irreversible breaks),
#: their count, the last search for new junctions (x, y, z, ρ²), and at the last step
#: the elastic junction force (3, nb), η_b × junction count, junction count, energy
#: released by breaking junctions, error code; and the energy it dissipated since the
#: last interval mark (engine/simulation.py).
Contacts = namedtuple("Contacts", "broken n_broken search force damping count loss err "
                                  "dissipation")
#: Per micro-junction (sites, n_s) of the Oslo law: its anchor, the time left before it
#: re-attaches (0: attached) and how long it has been attached (all (0, 0) under the others).
Sites = namedtuple("Sites", "anchor_x anchor_y wait age")
#: Running integrals and the last step's values (ACC_* entries), and the error report
#: (code, particle, step).
Totals = namedtuple("Totals", "acc error")

# Work arrays, rewritten every step (not state):

#: Per particle: the piston's push (zero off the face), the damping power, 1 where the
#: particle left the domain or is not finite (int64: a narrower store, uint8 or bool, stops
#: LLVM vectorising the particle loops, measured 2.5x slower), and the springs' elastic
#: force (3, n); per slot, the tensions of its 9 forward springs (9, pad + n + pad), or
#: (9, 0) to compute each tension at both ends of its spring instead (engine/system.py);
#: per bottom particle, the Oslo foundation's damping force (z).
Work = namedtuple("Work", "push power invalid elastic tension site_damping")

#: Names of the per-junction state columns (``JunctionTable.columns``) of each contact law.
JUNCTION_COLUMNS: dict[str, tuple[str, ...]] = {"thesis": (), "aging": ("age",), "oslo": ()}
#: The column of a junction's age (s since it formed) under the aging law.
AGE = JUNCTION_COLUMNS["aging"].index("age")

# Entries of ``acc``: running integrals and the last step's values.
ACC_WORK = 0           # cumulative piston work (trapezoid in time)
ACC_DISSIPATED = 1     # cumulative dissipated energy (trapezoid, plus junction break losses)
ACC_PISTON_POWER = 2   # piston power at the last step
ACC_DAMPING_POWER = 3  # damping power at the last step
ACC_PISTON_FX = 4      # piston force at the last step
N_ACC = 5


# The springs' elastic and damping parts are summed in loops of their own: together, the
# 7 sums and 6 values of the particle held across its 18 bonds outgrow the 16 vector
# registers, and the spills cost more than storing the elastic sum (docs/performance.md).
# (unsigned neighbour indices: a signed one gets Numba's negative-index wraparound, a
# select per lane that makes LLVM gather the neighbours instead of loading them
# contiguously; an absent neighbour's tension and damping coefficient are selected to zero,
# a select per bond, not per component: its position and velocity are finite, the pads'
# too, so the products are zero, while its tension may be infinite, at distance zero; no
# branch, so that the loops over particles vectorise)

@inlined_by_llvm
def _spring_bond(px, py, pz, b, on, k, rest, xi, yi, zi):
    """Elastic force of one spring on particle i (neighbour slot b); zero when it is absent."""
    b = np.uint64(b)
    dx = px[b] - xi
    dy = py[b] - yi
    dz = pz[b] - zi
    s = spring_tension(dx, dy, dz, k, rest)
    s = s if on != 0 else 0.0
    return s * dx, s * dy, s * dz


@inlined_by_llvm
def _forward_tension(px, py, pz, a, o, k, rest, xi, yi, zi):
    """Tension of the spring from the particle in slot ``a`` to the one in slot a + o."""
    b = np.uint64(a + o)
    return spring_tension(px[b] - xi, py[b] - yi, pz[b] - zi, k, rest)


@inlined_by_llvm
def _shared_spring_bond(px, py, pz, tension, h, c, b, on, xi, yi, zi):
    """``_spring_bond`` with the tension read from ``tension[h, c]``: the forward spring h of
    slot c (i's own slot for a forward spring, the neighbour's, b, for a backward one).  The
    tension is the same bit for bit from either end (the components of d only change sign),
    so the force is too."""
    b = np.uint64(b)
    s = tension[h, np.uint64(c)]
    s = s if on != 0 else 0.0
    return s * (px[b] - xi), s * (py[b] - yi), s * (pz[b] - zi)


@inlined_by_llvm
def _damper_bond(ux, uy, uz, b, on, eta, vxi, vyi, vzi):
    """Damping force of one bond on particle i and its dissipation rate; zero when absent."""
    b = np.uint64(b)
    return damper(ux[b] - vxi, uy[b] - vyi, uz[b] - vzi, eta if on != 0 else 0.0)


@law
def _store3(out, u, v):
    out[0, u] = v[0]
    out[1, u] = v[1]
    out[2, u] = v[2]


@law
def _add3(s, t):
    return s[0] + t[0], s[1] + t[1], s[2] + t[2]


@law
def _add4(s, t):
    return s[0] + t[0], s[1] + t[1], s[2] + t[2], s[3] + t[3]


@law
def _lattice_tensions(px, py, pz, tension, a, lat):
    """The tensions of the 9 springs from the particle in slot ``a`` to its forward
    neighbours (the other 9 are its neighbours' forward springs), into ``tension[:, a]``;
    an absent neighbour's is never read."""
    u = np.uint64(a)
    xi, yi, zi = px[u], py[u], pz[u]
    tension[0, u] = _forward_tension(px, py, pz, a, lat.o0, lat.k1, lat.rest1, xi, yi, zi)
    tension[1, u] = _forward_tension(px, py, pz, a, lat.o2, lat.k1, lat.rest1, xi, yi, zi)
    tension[2, u] = _forward_tension(px, py, pz, a, lat.o4, lat.k1, lat.rest1, xi, yi, zi)
    tension[3, u] = _forward_tension(px, py, pz, a, lat.o6, lat.k2, lat.rest2, xi, yi, zi)
    tension[4, u] = _forward_tension(px, py, pz, a, lat.o7, lat.k2, lat.rest2, xi, yi, zi)
    tension[5, u] = _forward_tension(px, py, pz, a, lat.o10, lat.k2, lat.rest2, xi, yi, zi)
    tension[6, u] = _forward_tension(px, py, pz, a, lat.o11, lat.k2, lat.rest2, xi, yi, zi)
    tension[7, u] = _forward_tension(px, py, pz, a, lat.o14, lat.k2, lat.rest2, xi, yi, zi)
    tension[8, u] = _forward_tension(px, py, pz, a, lat.o15, lat.k2, lat.rest2, xi, yi, zi)


@law
def _lattice_elastic(px, py, pz, a, m, lat):
    """Elastic force of the 18 internal springs on the particle in slot ``a`` (neighbour
    mask ``m``), written out bond by bond so that the loop around it vectorises."""
    u = np.uint64(a)
    xi, yi, zi = px[u], py[u], pz[u]
    k1, k2, r1, r2 = lat.k1, lat.k2, lat.rest1, lat.rest2
    s = _spring_bond(px, py, pz, a + lat.o0, m & 1, k1, r1, xi, yi, zi)
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o1, (m >> 1) & 1, k1, r1, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o2, (m >> 2) & 1, k1, r1, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o3, (m >> 3) & 1, k1, r1, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o4, (m >> 4) & 1, k1, r1, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o5, (m >> 5) & 1, k1, r1, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o6, (m >> 6) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o7, (m >> 7) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o8, (m >> 8) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o9, (m >> 9) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o10, (m >> 10) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o11, (m >> 11) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o12, (m >> 12) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o13, (m >> 13) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o14, (m >> 14) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o15, (m >> 15) & 1, k2, r2, xi, yi, zi))
    s = _add3(s, _spring_bond(px, py, pz, a + lat.o16, (m >> 16) & 1, k2, r2, xi, yi, zi))
    return _add3(s, _spring_bond(px, py, pz, a + lat.o17, (m >> 17) & 1, k2, r2, xi, yi, zi))


@law
def _lattice_elastic_shared(px, py, pz, tension, a, m, lat):
    """``_lattice_elastic`` from the tensions of ``_lattice_tensions``: forward spring h of
    the mask's bit (0, 2, 4, 6, 7, 10, 11, 14, 15) is the backward one of bit (1, 3, 5,
    9, 8, 13, 12, 17, 16), the same neighbour offset with the opposite sign."""
    u = np.uint64(a)
    xi, yi, zi = px[u], py[u], pz[u]
    s = _shared_spring_bond(px, py, pz, tension, 0, a, a + lat.o0, m & 1, xi, yi, zi)
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 0, a + lat.o1, a + lat.o1,
                                     (m >> 1) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 1, a, a + lat.o2,
                                     (m >> 2) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 1, a + lat.o3, a + lat.o3,
                                     (m >> 3) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 2, a, a + lat.o4,
                                     (m >> 4) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 2, a + lat.o5, a + lat.o5,
                                     (m >> 5) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 3, a, a + lat.o6,
                                     (m >> 6) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 4, a, a + lat.o7,
                                     (m >> 7) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 4, a + lat.o8, a + lat.o8,
                                     (m >> 8) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 3, a + lat.o9, a + lat.o9,
                                     (m >> 9) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 5, a, a + lat.o10,
                                     (m >> 10) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 6, a, a + lat.o11,
                                     (m >> 11) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 6, a + lat.o12, a + lat.o12,
                                     (m >> 12) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 5, a + lat.o13, a + lat.o13,
                                     (m >> 13) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 7, a, a + lat.o14,
                                     (m >> 14) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 8, a, a + lat.o15,
                                     (m >> 15) & 1, xi, yi, zi))
    s = _add3(s, _shared_spring_bond(px, py, pz, tension, 8, a + lat.o16, a + lat.o16,
                                     (m >> 16) & 1, xi, yi, zi))
    return _add3(s, _shared_spring_bond(px, py, pz, tension, 7, a + lat.o17, a + lat.o17,
                                        (m >> 17) & 1, xi, yi, zi))


@law
def _lattice_damping(ux, uy, uz, a, m, lat):
    """Damping force of the 18 internal bonds on the particle in slot ``a`` and its
    dissipation rate Σ ½ η |Δv|², in the same order as ``_lattice_elastic``."""
    u = np.uint64(a)
    vxi, vyi, vzi = ux[u], uy[u], uz[u]
    e1, e2 = lat.eta1, lat.eta2
    s = _damper_bond(ux, uy, uz, a + lat.o0, m & 1, e1, vxi, vyi, vzi)
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o1, (m >> 1) & 1, e1, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o2, (m >> 2) & 1, e1, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o3, (m >> 3) & 1, e1, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o4, (m >> 4) & 1, e1, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o5, (m >> 5) & 1, e1, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o6, (m >> 6) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o7, (m >> 7) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o8, (m >> 8) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o9, (m >> 9) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o10, (m >> 10) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o11, (m >> 11) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o12, (m >> 12) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o13, (m >> 13) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o14, (m >> 14) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o15, (m >> 15) & 1, e2, vxi, vyi, vzi))
    s = _add4(s, _damper_bond(ux, uy, uz, a + lat.o16, (m >> 16) & 1, e2, vxi, vyi, vzi))
    return _add4(s, _damper_bond(ux, uy, uz, a + lat.o17, (m >> 17) & 1, e2, vxi, vyi, vzi))


@law
def _kick_drift(px, py, pz, ux, uy, uz, qx, qy, qz, wx, wy, wz, a, fx, fy, fz, gx, gy, gz,
                push, integ, box):
    """Add the piston's push and gravity, advance slot ``a`` from buffer (p, u) into (q, w).

    Returns its damping power −F_damp · v(t_s), and 1 if it left the domain or is not
    finite, else 0 (NaN fails every comparison, so one test catches both).  One-dimensional views
    and no branches: the loop over particles around it vectorises.
    """
    a = np.uint64(a)
    xi, yi, zi = px[a], py[a], pz[a]
    vxi, vyi, vzi = ux[a], uy[a], uz[a]
    fx += push
    fz -= integ.m0 * integ.g
    c = integ.dt / integ.m0
    vx = vxi + (fx + gx) * c
    vy = vyi + (fy + gy) * c
    vz = vzi + (fz + gz) * c
    x = xi + vx * integ.dt
    y = yi + vy * integ.dt
    z = zi + vz * integ.dt
    wx[a] = vx
    wy[a] = vy
    wz[a] = vz
    qx[a] = x
    qy[a] = y
    qz[a] = z
    power = -0.5 * (gx * (vxi + vx) + gy * (vyi + vy) + gz * (vzi + vz))
    inside = ((x >= box.x_lo) & (x <= box.x_hi) & (y >= box.y_lo) & (y <= box.y_hi)
              & (z >= box.z_lo) & (z <= box.z_hi) & (abs(vx) + abs(vy) + abs(vz) < np.inf))
    return power, 0 if inside else 1


@law
def _bulk_particle(px, py, pz, ux, uy, uz, qx, qy, qz, wx, wy, wz, i, pad, mask, springs,
                   elastic, push, integ, box):
    """Advance particle ``i`` above the bottom layer under its springs (the elastic part
    already summed, with any top load), the piston's push and gravity; returns (damping
    power, invalid) as _kick_drift."""
    a = pad + i
    u = np.uint64(i)
    g = _lattice_damping(ux, uy, uz, a, mask[u], springs)
    return _kick_drift(px, py, pz, ux, uy, uz, qx, qy, qz, wx, wy, wz, a, elastic[0, u],
                       elastic[1, u], elastic[2, u], g[0], g[1], g[2], push[u], integ, box)


# The blocks of a step.  Without ``Blocks.slab``: block 0 is every tension and elastic force
# and the bottom layer's step, block 1 the other layers' step.  With it: block 0 is the
# bottom layer's and the next one's tensions, the bottom layer's elastic forces and step;
# then ``slab`` rows of one layer at a time, the slab taken up through every layer before
# the next slab, so that the positions and tensions a block reads stay in the cache.  A
# particle reads the tensions of its springs 11 and 15, stored by the particle at their
# other end, in the layer above (rows y and y − 1), and of spring 7, in its own layer's next
# row: so a block first stores those of the layer above, for its rows and the next one (the
# row before is the previous slab's).  A tension stored twice has the same bits both times.

@law
def _n_blocks(n, nb, slab, row):
    if slab == 0:
        return 2
    rows, layers = nb // row, n // nb
    return 1 + (rows + slab - 1) // slab * (layers - 1)


@law
def _block(blk, n, nb, slab, row):
    """Block ``blk``'s particles: (tensions from, to, elastic forces from, to, step from, to)."""
    if slab == 0:
        return (0, n, 0, n, 0, nb) if blk == 0 else (0, 0, 0, 0, nb, n)
    if blk == 0:
        return 0, min(2 * nb, n), 0, nb, 0, nb
    layers = n // nb
    k = blk - 1
    z = 1 + k % (layers - 1)
    y0 = k // (layers - 1) * slab
    lo = z * nb + y0 * row
    hi = min(lo + slab * row, (z + 1) * nb)
    if z + 1 == layers:
        return 0, 0, lo, hi, lo, hi
    return lo + nb, min(hi + row, (z + 1) * nb) + nb, lo, hi, lo, hi


@law
def _junctions(x, y, z, base, l0, kb, reach, f_critical, irreversible, aging, aging_rate,
               aging_time, dt, jl, columns, row, broken, nb_broken, last):
    """Update the junctions of one bottom particle and return their elastic force.

    ``jl`` holds its junctions' base indices (−1 = free), ``columns[row]`` their
    per-junction state (one row per slot, moved with it; zero when formed; the whole
    table and a row index, not a view of the row: a view per particle and step costs a
    few per cent of the step); ``broken`` the base particles it may never join again.
    ``last`` = (x, y, z, ρ²) of the last search for new junctions: every base particle
    it could join was then farther than l0 + ρ, so
    while it stays within ρ of that point and no junction breaks, no junction can form
    and the search is skipped (the result is the same as searching every step).
    With ``aging`` a junction's age (column AGE) grows by ``dt`` per step it holds, and
    its critical force is ``f_critical (1 + aging_rate ln(1 + age / aging_time))``.
    Returns (fx, fy, fz, count, break_loss, n_broken, error).
    """
    position = base.position
    ncol = columns.shape[2]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    loss = 0.0
    err = 0
    n = 0
    had = 0
    # existing junctions: keep, or break past the reach or the critical tension
    for q in range(jl.shape[0]):
        j = jl[q]
        if j < 0:
            break
        had += 1
        ax, ay, az, r = junction_force(position[j, 0] - x, position[j, 1] - y,
                                       position[j, 2] - z, kb, l0)
        tension = kb * (r - l0)
        strength = f_critical
        age = 0.0
        if aging:
            age = columns[row, q, AGE] + dt
            # the aged strength is never below Fc: its log only where it decides
            if tension > f_critical:
                strength = f_critical * (1.0 + aging_rate * np.log1p(age / aging_time))
        if r > reach or tension > strength:
            if reach > l0:
                # an adhesive junction releases its stretch energy; a compression-only
                # one leaves at r = l0, where its potential is already zero
                loss += 0.5 * kb * (r - l0) * (r - l0)
            if irreversible and tension > strength:
                if nb_broken < broken.shape[0]:
                    broken[nb_broken] = j
                    nb_broken += 1
                else:
                    err = ERR_BROKEN_TABLE_FULL
            continue
        jl[n] = j
        for k in range(ncol):
            columns[row, n, k] = columns[row, q, k]
        if aging:
            columns[row, n, AGE] = age
        n += 1
        fx += ax
        fy += ay
        fz += az
        if r < OVERCOMPRESSED * l0:
            err = ERR_OVERCOMPRESSED
    n_kept = n
    for q in range(n, jl.shape[0]):
        jl[q] = -1
    mx = x - last[0]
    my = y - last[1]
    mz = z - last[2]
    if n_kept == had and mx * mx + my * my + mz * mz < last[3]:
        return fx, fy, fz, n, loss, nb_broken, err
    # new junctions: base particles closer than l0, searched in the 3 x 3 cells around
    cx = int(np.floor((x - base.x0) / base.cell))
    cy = int(np.floor((y - base.y0) / base.cell))
    # a base particle outside the 3 x 3 cells is at least l0 + (distance to the edge of
    # the particle's own cell) away (cells have side l0)
    ex = x - (base.x0 + cx * base.cell)
    ey = y - (base.y0 + cy * base.cell)
    clear = min(min(ex, base.cell - ex), min(ey, base.cell - ey))
    if cx < 0 or cy < 0 or cx >= base.ncx or cy >= base.ncy:
        clear = 0.0
    # nearest base particle at or beyond l0 (joined ones included: that only makes ρ
    # smaller, and saves a table lookup per candidate)
    d2_far = np.inf
    for ky in range(max(cy - 1, 0), min(cy + 2, base.ncy)):
        for kx in range(max(cx - 1, 0), min(cx + 2, base.ncx)):
            c = kx + base.ncx * ky
            for t in range(base.cell_start[c], base.cell_start[c + 1]):
                j = base.cell_items[t]
                dx = position[j, 0] - x
                dy = position[j, 1] - y
                dz = position[j, 2] - z
                d2 = dx * dx + dy * dy + dz * dz
                if d2 >= l0 * l0:
                    d2_far = min(d2_far, d2)
                    continue
                known = False
                for q in range(n_kept):
                    known = known or jl[q] == j
                for q in range(nb_broken):
                    known = known or broken[q] == j
                if known:
                    continue
                if n == jl.shape[0]:
                    err = ERR_JUNCTION_TABLE_FULL
                    continue
                jl[n] = j
                for k in range(ncol):
                    columns[row, n, k] = 0.0
                n += 1
                ax, ay, az, r = junction_force(dx, dy, dz, kb, l0)
                fx += ax
                fy += ay
                fz += az
                if r < OVERCOMPRESSED * l0:
                    err = ERR_OVERCOMPRESSED
    clear = min(clear, np.sqrt(d2_far) - l0)
    last[0] = x
    last[1] = y
    last[2] = z
    # a margin of 1e-9 l0 against round-off in the distances
    clear -= 1.0e-9 * l0
    last[3] = clear * clear if clear > 0.0 else -1.0
    return fx, fy, fz, n, loss, nb_broken, err


@law
def _ordered_sum(x, start, stop):
    """Sum in a fixed order (four interleaved partial sums): the same on any thread count."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    i = start
    while i + 4 <= stop:
        s0 += x[i]
        s1 += x[i + 1]
        s2 += x[i + 2]
        s3 += x[i + 3]
        i += 4
    while i < stop:
        s0 += x[i]
        i += 1
    return (s0 + s1) + (s2 + s3)


@law
def _any(flags, n):
    """Whether any of the first ``n`` flags is set (a sum: no branch, it vectorises)."""
    total = 0
    for i in range(n):
        total += flags[i]
    return total != 0


@parallel_kernel
def advance(pos, vel, step0, nsteps, integrator, box, springs, blocks, piston, load, base, law,
            micro, table, sites, contacts, totals, work):
    """Advance ``nsteps`` steps from step ``step0``; returns the number of steps done.

    Stops after the first step whose checks failed; ``totals.error`` then holds
    (code, particle index, step at which the bad state was reached).  The inputs after
    ``nsteps`` are the namedtuples above; ``System.kernel_args`` passes them by these names.
    """
    mask = springs.mask
    face_index = piston.face_index
    junctions, columns = table.base, table.columns
    broken, n_broken, search = contacts.broken, contacts.n_broken, contacts.search
    contact_force, contact_damping = contacts.force, contacts.damping
    contact_count, break_loss, contact_err = contacts.count, contacts.loss, contacts.err
    dissipation = contacts.dissipation
    push, power, invalid, elastic = work.push, work.power, work.invalid, work.elastic
    site_damping = work.site_damping
    tension = work.tension
    shared_tensions = tension.shape[1] > 0
    acc, error = totals.acc, totals.error
    n = mask.shape[0]
    nb = contact_count.shape[0]
    slab = blocks.slab if shared_tensions else 0  # blocks read stored tensions
    n_blocks = _n_blocks(n, nb, slab, springs.o2)
    pad = (pos.shape[2] - n) // 2
    dt = integrator.dt
    base_on = base.position.shape[0] > 0
    top, f_top = load.first, load.f
    for s in range(nsteps):
        step = step0 + s
        cur = step % 2
        px, py, pz = pos[cur, 0], pos[cur, 1], pos[cur, 2]
        ux, uy, uz = vel[cur, 0], vel[cur, 1], vel[cur, 2]
        qx, qy, qz = pos[1 - cur, 0], pos[1 - cur, 1], pos[1 - cur, 2]
        wx, wy, wz = vel[1 - cur, 0], vel[1 - cur, 1], vel[1 - cur, 2]
        t = step * dt
        # 1. the piston's push on the trailing face, from x(t_s), and its sum in index order
        xw = wall_position(t, piston.starts, piston.positions, piston.velocities)
        fx_piston = 0.0
        for q in range(face_index.shape[0]):
            i = face_index[q]
            f = piston_force(px[pad + i], xw, piston.kw)
            push[i] = f
            fx_piston += f
        # 2.-4. a block at a time (_block): each spring's tension, the springs' elastic
        #    forces, from x(t_s) (loops of their own: see _spring_bond), then the block's step
        for blk in range(n_blocks):
            t_lo, t_hi, e_lo, e_hi, lo, hi = _block(blk, n, nb, slab, springs.o2)
            if shared_tensions and t_hi > t_lo:
                # each spring's square root and division once, not from both ends (a pass
                # of its own, so that every tension a particle reads is there before it)
                for i in prange(t_lo, t_hi):
                    _lattice_tensions(px, py, pz, tension, pad + i, springs)
            if e_hi > e_lo:
                if shared_tensions:
                    for i in prange(e_lo, e_hi):
                        u = np.uint64(i)
                        _store3(elastic, u, _lattice_elastic_shared(px, py, pz, tension, pad + i,
                                                                    mask[u], springs))
                else:
                    for i in prange(e_lo, e_hi):
                        u = np.uint64(i)
                        _store3(elastic, u, _lattice_elastic(px, py, pz, pad + i, mask[u],
                                                             springs))
            if blk == 0:
                # 2. junctions of the bottom layer, from x(t_s) (the law chosen once per
                #    step; ``micro is None`` is known when this compiles, so only the law
                #    used is built)
                if micro is None and base_on:
                    for i in prange(nb):
                        a = pad + i
                        fx, fy, fz, cnt, loss, nbr, err = _junctions(
                            px[a], py[a], pz[a], base, law.l0, law.kb, law.reach,
                            law.f_critical, law.irreversible, law.aging, law.aging_rate,
                            law.aging_time, dt, junctions[i], columns, i, broken[i],
                            n_broken[i], search[i])
                        n_broken[i] = nbr
                        contact_force[0, i] = fx
                        contact_force[1, i] = fy
                        contact_force[2, i] = fz
                        contact_damping[i] = law.eta_b * cnt
                        contact_count[i] = cnt
                        break_loss[i] = loss
                        contact_err[i] = err
                if micro is not None:
                    # the Oslo law: each site's junctions from x(t_s) and v(t_s − dt/2),
                    # their elastic force added to the site's stored spring force, the
                    # foundation's damping kept for the step (a loop of its own: its
                    # branches would stop the step's vectorising)
                    locked = t < micro.settle  # no junction breaks while the slider settles
                    for i in prange(nb):
                        u = np.uint64(i)
                        ua = np.uint64(pad + i)
                        ex, ey, ez, gz, cnt, loss = site_update(
                            px[ua], py[ua], pz[ua], uz[ua], micro.z0, micro.kn, micro.eta_n,
                            micro.kt, micro.mu_s, micro.mu_d, dt, locked, sites.anchor_x,
                            sites.anchor_y, sites.wait, sites.age, micro.threshold,
                            micro.reattach, i)
                        contact_force[0, u] = ex
                        contact_force[1, u] = ey
                        contact_force[2, u] = ez + gz
                        contact_count[u] = cnt
                        break_loss[u] = loss
                        elastic[0, u] += ex
                        elastic[1, u] += ey
                        elastic[2, u] += ez
                        site_damping[u] = gz
                # 3. the bottom layer: springs, junctions, and its dissipation
                #    (unsigned indices throughout: see _spring_bond)
                if micro is not None:
                    # the foundation's damping counts as damping, the junctions' losses at
                    # the site
                    for i in prange(nb):
                        a = pad + i
                        u = np.uint64(i)
                        g = _lattice_damping(ux, uy, uz, a, mask[u], springs)
                        vzi = uz[np.uint64(a)]
                        gz = site_damping[u]
                        dissipation[u] += (g[3] - gz * vzi) * dt + break_loss[u]
                        power[u], invalid[u] = _kick_drift(
                            px, py, pz, ux, uy, uz, qx, qy, qz, wx, wy, wz, a, elastic[0, u],
                            elastic[1, u], elastic[2, u], g[0], g[1], g[2] + gz, push[u],
                            integrator, box)
                else:
                    for i in prange(nb):
                        a = pad + i
                        u = np.uint64(i)
                        g = _lattice_damping(ux, uy, uz, a, mask[u], springs)
                        ua = np.uint64(a)
                        vxi, vyi, vzi = ux[ua], uy[ua], uz[ua]
                        eta_b = contact_damping[u]
                        dissipation[u] += (g[3] + eta_b * (vxi * vxi + vyi * vyi
                                                           + vzi * vzi)) * dt
                        power[u], invalid[u] = _kick_drift(
                            px, py, pz, ux, uy, uz, qx, qy, qz, wx, wy, wz, a,
                            elastic[0, u] + contact_force[0, u],
                            elastic[1, u] + contact_force[1, u],
                            elastic[2, u] + contact_force[2, u], g[0] - eta_b * vxi,
                            g[1] - eta_b * vyi, g[2] - eta_b * vzi, push[u], integrator, box)
            else:
                # 4. the other layers, the load on the top one taken off its elastic force
                #    first (serially: one layer, and a parallel region fewer per step)
                for i in range(max(lo, top), hi):
                    elastic[2, np.uint64(i)] -= f_top
                for i in prange(lo, hi):
                    u = np.uint64(i)
                    power[u], invalid[u] = _bulk_particle(px, py, pz, ux, uy, uz, qx, qy, qz,
                                                          wx, wy, wz, i, pad, mask, springs,
                                                          elastic, push, integrator, box)
        # 5. sums in index order, and the checks
        damping_power = _ordered_sum(power, 0, n)
        loss = _ordered_sum(break_loss, 0, nb) if base_on else 0.0
        piston_power = fx_piston * wall_speed(t, piston.starts, piston.velocities)
        if step > 0:
            acc[ACC_WORK] += 0.5 * (acc[ACC_PISTON_POWER] + piston_power) * dt
            acc[ACC_DISSIPATED] += 0.5 * (acc[ACC_DAMPING_POWER] + damping_power) * dt
        acc[ACC_DISSIPATED] += loss
        acc[ACC_PISTON_POWER] = piston_power
        acc[ACC_DAMPING_POWER] = damping_power
        acc[ACC_PISTON_FX] = fx_piston
        if _any(invalid, n):
            for i in range(n):
                if invalid[i]:
                    a = pad + i
                    finite = True
                    for c in range(3):
                        finite = (finite and np.isfinite(pos[1 - cur, c, a])
                                  and np.isfinite(vel[1 - cur, c, a]))
                    error[0] = ERR_NONFINITE if not finite else ERR_OUTSIDE
                    error[1] = i
                    error[2] = step + 1
                    return s + 1
        if base_on:
            for i in range(nb):
                if contact_err[i] != 0:
                    error[0] = contact_err[i]
                    error[1] = i
                    error[2] = step
                    return s + 1
    return nsteps


#: ``advance`` for a Simulation on one thread: the same loops with no parallel regions to
#: enter (1.6 µs each, five a step: a third of a 400-particle slider's step), the same bits.
advance_serial = serial_twin(advance, "advance_serial")


#: Bits of the forward half of the neighbours (each spring once), in the mask's numbering:
#: the NN then the NNN halves of model/lattice.py.
HALF_BITS = tuple((NN_OFFSETS + NNN_OFFSETS).index(o) for o in NN_HALF + NNN_HALF)
_N_NN_HALF = len(NN_HALF)


#: Particles per chunk of ``lattice_energy`` (its spring energies' buffer, 72 kB).
_ENERGY_CHUNK = 1024


@kernel
def lattice_energy(px, py, pz, springs, pad):
    """Elastic energy ½ k (|d| − eq)² of every internal spring (each counted once), summed
    in index order: particle by particle, its forward springs in ``HALF_BITS`` order.  A
    chunk of particles' spring energies first goes into a buffer, a spring at a time (a
    loop that vectorises), then into the sum (an absent spring's selected to zero: adding
    it changes no bit of a sum that is never −0)."""
    lat = springs
    offsets = (lat.o0, lat.o1, lat.o2, lat.o3, lat.o4, lat.o5, lat.o6, lat.o7, lat.o8, lat.o9,
               lat.o10, lat.o11, lat.o12, lat.o13, lat.o14, lat.o15, lat.o16, lat.o17)
    mask = lat.mask
    n = mask.shape[0]
    n_half = len(HALF_BITS)
    energy = np.empty((n_half, _ENERGY_CHUNK))
    total = 0.0
    for lo in range(0, n, _ENERGY_CHUNK):
        hi = min(lo + _ENERGY_CHUNK, n)
        for h in range(n_half):
            bit = HALF_BITS[h]
            o = offsets[bit]
            k, rest = (lat.k1, lat.rest1) if h < _N_NN_HALF else (lat.k2, lat.rest2)
            for i in range(lo, hi):
                a = np.uint64(pad + i)
                b = np.uint64(pad + i + o)
                dx = px[b] - px[a]
                dy = py[b] - py[a]
                dz = pz[b] - pz[a]
                r = np.sqrt(dx * dx + dy * dy + dz * dz)
                e = 0.5 * k * (r - rest) * (r - rest)
                energy[h, i - lo] = e if (mask[np.uint64(i)] >> bit) & 1 else 0.0
        for i in range(hi - lo):
            for h in range(n_half):
                total += energy[h, i]
    return total
