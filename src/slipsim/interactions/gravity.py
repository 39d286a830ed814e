"""Gravity and normal load (thesis §4.7, eq. 4.25): ``−m0 g′ ẑ`` on every slider particle.

The thesis folds the normal load into an effective g′ and (§4.7) writes "−y";
z is vertical everywhere else, so gravity acts along −z (docs/model.md, "Corrections of the thesis").
"""
from __future__ import annotations

import numpy as np


def energy(z, m0: float, g: float) -> float:
    """Potential energy m0 g′ z summed, zero at the base plane z = 0."""
    return m0 * g * float(np.sum(z))
