"""A normal load on the top face: ``−f ẑ`` on each top-layer particle, besides gravity.

The configuration gives the total force (``load.normal_force``) or a pressure on the
top face's nominal area (``load.pressure``); ``derive`` shares it equally among the
nx·ny top-layer particles (``Derived.top_force``).  A constant force is conservative:
its potential energy is ``f Σ z`` over the top layer, zero at the base plane like
gravity's, and it joins the energy budget as ``energy_load``.  As for gravity, the
kernel adds the constant force itself (``engine/kernels.py`` ``advance``: the top
layer has a loop of its own); ``engine/system.py`` builds its input ``Load``.
"""
from __future__ import annotations

import numpy as np


def forces_reference(n: int, first: int, f: float) -> np.ndarray:
    """NumPy twin: the −z force on each of ``n`` particles, ``f`` from index ``first`` on."""
    out = np.zeros(n)
    out[first:] = f
    return out


def energy(z_top, f: float) -> float:
    """Potential energy f Σ z of the top layer's particles (zero at the base plane z = 0)."""
    return f * float(np.sum(z_top))
