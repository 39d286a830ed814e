"""The piston (thesis §4.6, eq. 4.23): a wall at ``x_w(t)`` pushing the trailing face.

``F_x = kw · max(x_w − x_i, 0)`` on each trailing-face particle; the wall moves
at vw regardless of the slider, starting after the settle time:
``x_w(t) = x_w0 + vw · max(t − t_settle, 0)``.
"""
from __future__ import annotations

import numpy as np

from .._jit import law


@law
def piston_force(x, xw, kw):
    overlap = xw - x
    return kw * overlap if overlap > 0.0 else 0.0   # a select: keeps particle loops vectorised


def wall_position(t, x_w0: float, vw: float, settle_time: float):
    return x_w0 + vw * np.maximum(np.asarray(t, dtype=np.float64) - settle_time, 0.0)


def energy(x_face, xw: float, kw: float) -> float:
    """Elastic energy of the piston spring, ½ kw max(x_w − x, 0)² over the face."""
    return 0.5 * kw * float((np.maximum(xw - np.asarray(x_face), 0.0) ** 2).sum())
