"""Slider–base junctions (thesis §4.5, §5.4.3): compression-only springs, adhesion, breaking.

A junction forms when a bottom-layer particle comes within l0 of a base
particle.  Its spring ``kb`` has rest length l0: ``F_i = kb (|d| − l0) d/|d|``
with ``d = r_base − r_i``, plus damping ``−η_b v_i`` (the base is fixed).
Without adhesion (A = 1) it acts only in compression (geometric friction,
eqs. 4.21–4.22).  With A > 1 a formed junction also pulls, until ``|d| > A·l0``
or, if a critical force is set, until its tension exceeds ``Fc``; a junction
broken by ``Fc`` with ``irreversible`` never re-forms between the same pair.
The elastic energy a junction holds when it breaks is counted as dissipated.
"""
from __future__ import annotations

import numpy as np

from .._jit import law

#: Error codes the contact kernel reports (shared with the engine's messages).
ERR_OVERCOMPRESSED = 3
ERR_JUNCTION_TABLE_FULL = 4
ERR_BROKEN_TABLE_FULL = 5

#: A junction shorter than this fraction of l0 has been driven through the base.
OVERCOMPRESSED = 0.5


@law
def junction_force(dx, dy, dz, kb, l0):
    """Elastic force on the slider particle and the spring's length, for d = r_base − r_i."""
    r = np.sqrt(dx * dx + dy * dy + dz * dz)
    s = kb * (r - l0) / r
    return s * dx, s * dy, s * dz, r


def forces_reference(bottom, vel, base, kb, l0, eta_b):
    """NumPy twin for geometric friction (A = 1): all pairs closer than l0 are junctions.

    ``bottom``/``vel`` (n, 3), ``base`` (m, 3).  Returns ``(elastic (n,3), damping (n,3),
    count (n,), dissipation_rate (n,))``.  All pairs: for tests on small systems only.
    """
    d = base[None, :, :] - bottom[:, None, :]
    r = np.linalg.norm(d, axis=2)
    on = r < l0
    s = np.where(on, kb * (r - l0) / r, 0.0)
    elastic = (s[:, :, None] * d).sum(axis=1)
    count = on.sum(axis=1)
    damping = -eta_b * count[:, None] * vel
    rate = eta_b * count * np.einsum("ij,ij->i", vel, vel)
    return elastic, damping, count, rate


def junction_energy_reference(bottom, base, junctions, kb, l0) -> float:
    """½ kb (|d| − l0)² summed over the listed junctions (rows of base indices, −1 = empty)."""
    total = 0.0
    for i, row in enumerate(junctions):
        for j in row[row >= 0]:
            r = np.linalg.norm(base[j] - bottom[i])
            total += 0.5 * kb * (r - l0) ** 2
    return total
