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


def test_plot_adds_a_spacetime_diagram_of_the_longest_slip_recorded_densely(dense_run, tmp_path):
    from slipsim.cli import main
    from slipsim.viz.data import longest_slip_window

    t0, t1 = longest_slip_window(dense_run)
    steps = dense_run.fields.step.values
    inside = steps[(dense_run.fields.time.values >= t0) & (dense_run.fields.time.values <= t1)]
    # the frame before the slip, then only dense frames (10 steps apart), ended before the run
    assert np.all(np.diff(inside)[1:] <= 10) and inside[-1] < steps[-1] and inside.size >= 3
    # no burst of dense frames that ended before the run's last frame is longer
    marks = "".join("d" if g else "." for g in np.diff(steps) <= 10)
    ended = marks.split(".")[:-1] if marks.endswith("d") else marks.split(".")
    assert inside.size - 1 == max(len(b) for b in ended)
    assert main(["plot", str(dense_run.path), "--figure", "spacetime", "--out", str(tmp_path),
                 "--quiet"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spacetime.png", "spacetime_longest_slip.png"]


def test_a_run_without_dense_frames_has_no_longest_slip_window(tmp_path):
    import slipsim
    from slipsim.viz.data import longest_slip_window

    out = tmp_path / "run"
    slipsim.run(load_config("thesis", ["run.steps=400", "output.field_every=100",
                                       "output.field_every_slipping=0"]), out)
    assert longest_slip_window(slipsim.open_run(out)) is None
