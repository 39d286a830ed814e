"""A short real run shared by the visualisation tests (one per session, a few seconds), and
edge-case copies of it: no field frames, one field frame, a NaN in a field."""
from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

from slipsim.model.parameters import load_config

#: 6×4×3 slider, 3000 steps: 301 series, 31 field and 7 snapshot frames.
SHORT_RUN = ("slider.nx=6", "slider.ny=4", "slider.nz=3", "run.steps=3000", "run.settle_time=0.0",
             "piston.velocity=0.5", "output.series_every=10", "output.field_every=100",
             "output.snapshot_every=500", "output.field_every_slipping=0")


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



def _copy(run_dir, tmp_path_factory, name):
    out = tmp_path_factory.mktemp(name)
    shutil.copy(run_dir / "run.h5", out / "run.h5")
    return out


@pytest.fixture(scope="session")
def no_fields_dir(run_dir, tmp_path_factory):
    """The short run without bottom-layer field frames (a run killed before its first flush)."""
    out = _copy(run_dir, tmp_path_factory, "nofields")
    with h5py.File(out / "run.h5", "a") as f:
        del f["observables/bottom"]
    return out


@pytest.fixture(scope="session")
def one_field_dir(tmp_path_factory):
    """A run with one field frame only (output.field_every = 0 records the final frame)."""
    import slipsim

    out = tmp_path_factory.mktemp("onefield") / "one"
    slipsim.run(load_config("thesis", [*SHORT_RUN[:3], "run.steps=300", "run.settle_time=0.0",
                                       "output.series_every=10", "output.field_every=0",
                                       "output.field_every_slipping=0",
                                       "output.snapshot_every=100"]), out)
    return out


@pytest.fixture(scope="session")
def nan_dir(run_dir, tmp_path_factory):
    """The short run with one non-finite bottom-layer speed."""
    out = _copy(run_dir, tmp_path_factory, "nan")
    with h5py.File(out / "run.h5", "a") as f:
        f["observables/bottom/speed/value"][3, 1, 2] = np.nan
    return out
