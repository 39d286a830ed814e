"""Internal springs with relative-velocity damping (thesis eqs. 4.3–4.5, 4.13).

Law for the bond from particle i to its neighbour j, ``d = r_j − r_i``:
``F_i = k (|d| − eq) d/|d|  +  η (v_j − v_i)``, the full relative velocity damped
(thesis eq. 4.5), ``η = q √(2 k m0)``.  Rest lengths are l0 (NN) and √2·l0 (NNN).
"""
from __future__ import annotations

import numpy as np

from .._jit import law
from ..model.lattice import NN_HALF, NNN_HALF, SQRT2, pair_slices


@law
def spring_tension(dx, dy, dz, k, rest):
    """The spring to the neighbour at ``d`` = (dx, dy, dz) pulls i with the force s d;
    returns s = k (1 − eq/|d|)."""
    return k * (1.0 - rest / np.sqrt(dx * dx + dy * dy + dz * dz))


@law
def damper(dvx, dvy, dvz, eta):
    """Damping force on i of the bond whose far end moves at ``Δv`` relative to i, and its
    half of the dissipation rate, ½ η |Δv|² (the other end counts the other half)."""
    w = 0.5 * eta * (dvx * dvx + dvy * dvy + dvz * dvz)
    return eta * dvx, eta * dvy, eta * dvz, w


def forces_reference(pos, vel, i, j, k, rest, eta):
    """NumPy twin: per-particle elastic and damping forces from a bond list.

    ``pos``/``vel`` (n, 3); bonds ``i``–``j`` with per-bond ``k``, ``rest``, ``eta``.
    Returns ``(elastic (n, 3), damping (n, 3), dissipation_rate (n,))`` where the
    dissipation rate gives each end half of ``η |v_i − v_j|²``.
    """
    d = pos[j] - pos[i]
    dv = vel[j] - vel[i]
    r = np.linalg.norm(d, axis=1)
    f = (k * (r - rest) / r)[:, None] * d
    g = eta[:, None] * dv
    n = len(pos)
    elastic = np.zeros((n, 3))
    damping = np.zeros((n, 3))
    np.add.at(elastic, i, f)
    np.add.at(elastic, j, -f)
    np.add.at(damping, i, g)
    np.add.at(damping, j, -g)
    rate = 0.5 * eta * np.einsum("ij,ij->i", dv, dv)
    diss = np.zeros(n)
    np.add.at(diss, i, rate)
    np.add.at(diss, j, rate)
    return elastic, damping, diss


def lattice_energy_reference(pos, k1: float, k2: float, l0: float) -> float:
    """NumPy twin of the compiled ``lattice_energy``: ½ k (|d| − eq)² of every internal spring,
    ``pos`` shaped (3, nz, ny, nx)."""
    total = 0.0
    for k, rest, offsets in ((k1, l0, NN_HALF), (k2, SQRT2 * l0, NNN_HALF)):
        for offset in offsets:
            here, there = pair_slices(pos.shape[1:], offset)
            r = np.sqrt(((pos[(slice(None),) + there] - pos[(slice(None),) + here]) ** 2)
                        .sum(axis=0))
            total += 0.5 * k * float(((r - rest) ** 2).sum())
    return total
