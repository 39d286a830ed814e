"""Plain NumPy twin of the compiled force evaluation, for tests and for checking by hand.

Slow (all-pairs contacts, bond lists): for small systems only.  Geometric
friction (adhesion A = 1), where a junction exists exactly when |d| < l0.
"""
from __future__ import annotations

import numpy as np

from ..interactions import contacts, springs
from ..model.lattice import SQRT2, bond_list


def reference_forces(system, derived, pos: np.ndarray, vel: np.ndarray, t: float) -> dict:
    """Forces at positions ``pos`` and (damping) velocities ``vel``, both (n, 3), at time t.

    Returns ``total`` (n, 3), bottom-layer ``contact_force`` (nb, 3) including its damping,
    ``contact_count`` (nb,) and the bottom-layer ``dissipation_rate`` (nb,) of MODEL.md §5.
    """
    nx, ny, nz = system.shape
    nb = nx * ny
    d = derived
    i, j, nearest = bond_list(nx, ny, nz)
    k = np.where(nearest, d.k1, d.k2)
    rest = np.where(nearest, d.l0, SQRT2 * d.l0)
    eta = np.where(nearest, d.eta1, d.eta2)
    elastic, damping, rate = springs.forces_reference(pos, vel, i, j, k, rest, eta)
    total = elastic + damping
    total[:, 2] -= d.m0 * d.g
    p = system.params
    if p.piston_on:
        xw = p.x_w0 + p.vw * max(t - p.settle_time, 0.0)
        face = system.face_index
        total[face, 0] += d.kw * np.maximum(xw - pos[face, 0], 0.0)
    count = np.zeros(nb, dtype=np.int64)
    contact = np.zeros((nb, 3))
    if p.base_on:
        c_el, c_damp, count, c_rate = contacts.forces_reference(
            pos[:nb], vel[:nb], system.base, d.kb, d.l0, d.eta_contact)
        contact = c_el + c_damp
        total[:nb] += contact
        rate = rate.copy()
        rate[:nb] += c_rate
    return {"total": total, "contact_force": contact, "contact_count": count,
            "dissipation_rate": rate[:nb]}
