"""Helpers of the visualisation tests."""
from __future__ import annotations

import numpy as np


def pixel_std(path) -> float:
    """Standard deviation of a PNG's pixel values (0..1): 0 for a blank image."""
    from matplotlib.image import imread

    return float(np.std(imread(path)[..., :3]))
