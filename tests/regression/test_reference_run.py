"""Regression: a short thesis-like run reproduces the stored reference (reference.json).

The reference was produced by ``make_reference.py`` with slipsim 0.1.0 (see README.md
here).  It guards against unintended changes of the dynamics, not physics: the physics
tests are in tests/physics.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from make_reference import summary

REFERENCE = json.loads((Path(__file__).parent / "reference.json").read_text())


def test_short_thesis_run_matches_the_stored_reference():
    now = summary()
    assert now["steps"] == REFERENCE["steps"]
    for key, expected in REFERENCE["series"].items():
        # 3000 steps amplify round-off (other compilers, libm) far less than 1e-7
        np.testing.assert_allclose(now["series"][key], expected, rtol=1e-7, atol=1e-12,
                                   err_msg=key)
