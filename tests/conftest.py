"""Shared helpers: small configurations built from the defaults plus overrides."""
from __future__ import annotations

import numpy as np
import pytest

from slipsim.model.parameters import load_config


def make_config(*overrides, source=None):
    """A validated configuration: ``source`` (None = defaults) with ``section.key=value`` overrides."""
    return load_config(source, list(overrides))


class Recorder:
    """A reporter keeping every series frame in memory (schedule: every ``every`` steps)."""

    def __init__(self, every=1, fields=False, positions=False):
        self.every = every
        self.want_fields = fields
        self.want_positions = positions
        self.steps, self.series, self.fields, self.positions, self.velocities = [], [], [], [], []

    def next_step(self, step):
        return -(-step // self.every) * self.every

    def report(self, frame, final=False):
        self.steps.append(frame.step)
        self.series.append(frame.series())
        if self.want_fields:
            self.fields.append(frame.fields())
        if self.want_positions:
            self.positions.append(frame.positions())
            self.velocities.append(frame.velocities())

    def close(self):
        pass

    def column(self, name):
        return np.array([s[name] for s in self.series])


@pytest.fixture
def recorder():
    return Recorder
