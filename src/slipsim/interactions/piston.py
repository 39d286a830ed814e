"""The piston (thesis §4.6, eq. 4.23): a wall at ``x_w(t)`` pushing the trailing face.

``F_x = kw · max(x_w − x_i, 0)`` on each trailing-face particle; the wall moves
at vw regardless of the slider, from its start time on (the settle time).
"""
from __future__ import annotations

import numpy as np

from .._jit import law


@law
def piston_force(x, xw, kw):
    overlap = xw - x
    return kw * overlap if overlap > 0.0 else 0.0   # a select: keeps particle loops vectorised


@law
def wall_position(t, x_w0, vw, start):
    """x_w(t): the wall's position at time t (the kernels and the observables use this)."""
    return x_w0 + vw * max(t - start, 0.0)


@law
def wall_speed(t, vw, start):
    """dx_w/dt at time t: vw from the start time on (the piston's power is F · this)."""
    return vw if t >= start else 0.0


def energy(x_face, xw: float, kw: float) -> float:
    """Elastic energy of the piston spring, ½ kw max(x_w − x, 0)² over the face."""
    return 0.5 * kw * float((np.maximum(xw - np.asarray(x_face), 0.0) ** 2).sum())
