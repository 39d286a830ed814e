"""Slider–base junctions (thesis §4.5, §5.4.3): compression-only springs, adhesion, breaking.

A junction forms when a bottom-layer particle comes within l0 of a base
particle.  Its spring ``kb`` has rest length l0: ``F_i = kb (|d| − l0) d/|d|``
with ``d = r_base − r_i``, plus damping ``−η_b v_i`` (the base is fixed).
Without adhesion (A = 1) it acts only in compression (geometric friction,
eqs. 4.21–4.22).  With A > 1 a formed junction also pulls, until ``|d| > A·l0``
or, if a critical force is set, until its tension exceeds ``Fc``; a junction
broken by ``Fc`` with ``irreversible`` never re-forms between the same pair.
The elastic energy a junction holds when it breaks is counted as dissipated.
Under ``contact.law = "aging"`` a junction carries its age t (0 when it forms) and
breaks above the aged critical force ``Fc (1 + β ln(1 + t/τ))`` (:func:`aged_strength`).
"""
from __future__ import annotations

import numpy as np

from .._jit import kernel, law
from ..model.derived import OVERCOMPRESSED

#: Error codes the contact kernel reports (shared with the engine's messages).
ERR_OVERCOMPRESSED = 3
ERR_JUNCTION_TABLE_FULL = 4
ERR_BROKEN_TABLE_FULL = 5


@law
def junction_force(dx, dy, dz, kb, l0):
    """Elastic force on the slider particle and the spring's length, for d = r_base − r_i."""
    r = np.sqrt(dx * dx + dy * dy + dz * dz)
    s = kb * (r - l0) / r
    return s * dx, s * dy, s * dz, r


def aged_strength(f_critical, age, aging_rate, aging_time):
    """Critical force of a junction of age ``age``: Fc (1 + β ln(1 + t/τ)) (NumPy)."""
    return f_critical * (1.0 + aging_rate * np.log1p(age / aging_time))


def forces_reference(bottom, vel, base, kb, l0, eta_b, reach=None, f_critical=np.inf,
                     joined=None, broken=None, irreversible=False, age=None, aging_rate=0.0,
                     aging_time=1.0, dt=0.0):
    """NumPy twin of one step's junction rules and forces, all pairs at once.

    ``bottom``/``vel`` (n, 3), ``base`` (m, 3); ``joined`` (n, m) bool: the pairs joined
    before this step (none by default), ``broken`` (n, m) bool: the pairs that may never
    join again.  A joined pair stays joined while ``|d| ≤ reach`` (default l0) and its
    tension ``kb (|d| − l0) ≤ f_critical``; a pair not joined nor broken joins when
    ``|d| < l0``.  With the defaults (A = 1) the junctions are all pairs closer than l0.
    ``age`` (n, m): the joined pairs' ages before the step (the aging law; None: no aging);
    a joined pair is then ``dt`` older at this step and its critical force aged by it.
    Returns a dict: ``elastic`` (n, 3), ``damping`` (n, 3), ``count`` (n,),
    ``dissipation_rate`` (n,), ``joined`` (n, m) after the step, ``loss`` (n,) energy
    released by junctions breaking (adhesive ones only), ``broken`` (n, m) after it and,
    with ``age``, ``age`` (n, m) after it (0 off the junctions).
    All pairs: for tests on small systems only.
    """
    reach = l0 if reach is None else reach
    d = base[None, :, :] - bottom[:, None, :]
    r = np.linalg.norm(d, axis=2)
    before = np.zeros(r.shape, dtype=bool) if joined is None else joined
    broken = np.zeros(r.shape, dtype=bool) if broken is None else broken
    tension = kb * (r - l0)
    strength = f_critical
    if age is not None:
        age = np.where(before, age + dt, 0.0)
        strength = aged_strength(f_critical, age, aging_rate, aging_time)
    kept = before & (r <= reach) & (tension <= strength)
    breaking = before & ~kept
    on = kept | (~before & ~broken & (r < l0))
    loss = (0.5 * kb * (r - l0) ** 2 * breaking).sum(axis=1) if reach > l0 else np.zeros(len(r))
    if irreversible:
        broken = broken | (breaking & (tension > strength))
    s = np.where(on, kb * (r - l0) / r, 0.0)
    count = on.sum(axis=1)
    out = {"elastic": (s[:, :, None] * d).sum(axis=1),
           "damping": -eta_b * count[:, None] * vel, "count": count,
           "dissipation_rate": eta_b * count * np.einsum("ij,ij->i", vel, vel),
           "joined": on, "loss": loss, "broken": broken}
    if age is not None:
        out["age"] = np.where(kept, age, 0.0)
    return out


def pairs(rows, m: int, values=None) -> np.ndarray:
    """(n, m) bool of the pairs listed in ``rows`` (n, k) of base indices, −1 = empty; with
    ``values`` (n, k), those values at the listed pairs (0 elsewhere) instead."""
    out = np.zeros((len(rows), m), dtype=bool if values is None else np.float64)
    i, q = np.nonzero(rows >= 0)
    out[i, rows[i, q]] = True if values is None else values[i, q]
    return out


def junction_energy(bottom, base, junctions, kb, l0) -> float:
    """½ kb (|d| − l0)² summed over the junctions: ``bottom`` (3, n) positions, ``junctions``
    (n, k) rows of base indices (−1 = empty).  The stretches compiled, their sum NumPy's: the
    same bits as :func:`junction_energy_reference` at a tenth of its cost (it is in every
    series frame)."""
    stretches = np.empty(junctions.size)
    m = _junction_stretches(bottom, base, junctions, l0, stretches)
    if m == 0:
        return 0.0
    return 0.5 * kb * float(stretches[:m].sum())


@kernel
def _junction_stretches(bottom, base, junctions, l0, out):
    """(|d| − l0)² of each junction into ``out``, in the row-major order of ``junctions``
    (np.nonzero's); returns how many there are."""
    m = 0
    for i in range(junctions.shape[0]):
        for q in range(junctions.shape[1]):
            j = junctions[i, q]
            if j >= 0:
                dx = base[j, 0] - bottom[0, i]
                dy = base[j, 1] - bottom[1, i]
                dz = base[j, 2] - bottom[2, i]
                e = np.sqrt(dx * dx + dy * dy + dz * dz) - l0
                out[m] = e * e
                m += 1
    return m


def junction_energy_reference(bottom, base, junctions, kb, l0) -> float:
    """NumPy twin of :func:`junction_energy`."""
    mask = junctions >= 0
    if not mask.any():
        return 0.0
    i, _ = np.nonzero(mask)
    d = base[junctions[mask]] - bottom[:, i].T
    r = np.sqrt((d * d).sum(axis=1))
    return 0.5 * kb * float(((r - l0) ** 2).sum())
