"""Figures of a run whose field frames come at irregular times (dense while it slips)."""
from __future__ import annotations

import numpy as np
import pytest

from slipsim.model.parameters import load_config
from slipsim.viz.data import cell_edges


def test_evenly_spaced_frames_get_the_cells_of_nearest_shading():
    np.testing.assert_allclose(cell_edges([0.0, 1.0, 2.0, 3.0]), [-0.5, 0.5, 1.5, 2.5, 3.5])


def test_dense_frames_keep_their_own_cells_and_the_gaps_go_to_the_sparse_frames():
    t = [0.0, 3.0, 4.0, 4.1, 4.2, 4.3, 6.0, 9.0]
    e = cell_edges(t)
    assert np.all(np.diff(e) > 0) and np.all((e[:-1] < t) & (t < e[1:]))
    np.testing.assert_allclose(e[3:6], [4.05, 4.15, 4.25])  # inside the dense stretch
    np.testing.assert_allclose(e[2], 3.95)  # the first dense frame reaches half its spacing back
    np.testing.assert_allclose(e[6], 4.35)  # ... the last one half its spacing ahead
    np.testing.assert_allclose(e[7], 7.5)  # regular frames split their gap evenly


@pytest.fixture(scope="module")
def dense_run(tmp_path_factory):
    import slipsim

    out = tmp_path_factory.mktemp("dense") / "run"
    slipsim.run(load_config("thesis", ["run.time=0.125", "output.field_every=500",
                                       "output.field_every_slipping=10", "output.snapshot_every=0"]),
                out)
    return slipsim.open_run(out)


def test_spacetime_cells_follow_the_recorded_frame_times(dense_run):
    from slipsim.viz import spacetime

    t = dense_run.fields.time.values
    assert np.ptp(np.diff(t)) > 0  # irregular: dense frames in the slip
    fig = spacetime(dense_run)
    mesh = fig.axes[0].collections[0]
    edges = mesh.get_coordinates()[0, :, 0]  # (x edges, t edges) grid: the time edges
    np.testing.assert_allclose(edges, cell_edges(t))
