"""A short real run shared by the visualisation tests (one per session, a few seconds)."""
from __future__ import annotations

import pytest

from slipsim.model.parameters import load_config

#: 6×4×3 slider, 3000 steps: 301 series, 31 field and 7 snapshot frames.
SHORT_RUN = ("slider.nx=6", "slider.ny=4", "slider.nz=3", "run.steps=3000", "run.settle_time=0.0",
             "piston.velocity=0.5", "output.series_every=10", "output.field_every=100",
             "output.snapshot_every=500")


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory):
    import slipsim

    out = tmp_path_factory.mktemp("viz") / "short"
    slipsim.run(load_config("thesis", list(SHORT_RUN)), out)
    return out


@pytest.fixture(scope="session")
def run(run_dir):
    import slipsim

    return slipsim.open_run(run_dir)

