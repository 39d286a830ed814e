"""Fronts in field frames that come at irregular times: a run recorded densely while it
slips (output.field_every_slipping) against the same run at the regular interval only,
and a planted front in mostly sparse frames."""
from __future__ import annotations

import numpy as np
import pytest

import slipsim
from helpers import make_config
from slipsim import analysis
from slipsim.analysis.events import episodes
from slipsim.analysis.fronts import bracket_interval
from slipsim.analysis.inputs import Speeds, load_start, regular_frames
from slipsim.analysis.summary import slip_analyses

SPEEDS = Speeds(c_L=356.5, c_T=178.3, c_R=170.9)

#: the thesis preset up to just after its first global slip (t ≈ 0.117 s)
SHORT = ["run.time=0.13", "output.field_every=500", "output.snapshot_every=0",
         "output.field_every_slipping=0"]


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """(sparse, dense) recordings of the same run."""
    out = tmp_path_factory.mktemp("pair")
    runs = []
    for name, extra in (("sparse", ()), ("dense", ("output.field_every_slipping=5",))):
        slipsim.run(make_config(*SHORT, *extra, source="thesis"), out / name)
        runs.append(slipsim.open_run(out / name))
    return runs


def first_event_fronts(run):
    """The fronts of the first slip's first burst, by direction."""
    _, fronts = slip_analyses(run, (load_start(run), float(run.series.time.values[-1])))
    out = {}
    for f in sorted(fronts, key=lambda f: f["start_time"]):
        if f["event"] == 0:
            out.setdefault(f["direction"], f)
    return out


def test_dense_frames_split_no_slip_event_the_regular_frames_see(pair):
    sparse, dense = (slip_analyses(run, (load_start(run), float(run.series.time.values[-1])))
                     for run in pair)
    assert len(dense[0]) == len(sparse[0]) >= 1
    for a, b in zip(sparse[0], dense[0]):
        assert a["global_slip"] == b["global_slip"]
        assert b["start_time"] <= a["start_time"] and b["end_time"] >= a["end_time"] - 500 * 6e-6
    assert max(f["event"] for f in dense[1]) == len(dense[0]) - 1 < len(dense[1])


def test_dense_frames_resolve_a_front_the_regular_frames_only_bound(pair):
    sparse, dense = (first_event_fronts(run) for run in pair)
    assert sparse and all(f["speed"] is None for f in sparse.values())  # lower bounds only
    resolved = {d: f for d, f in dense.items() if f["speed"] is not None}
    assert resolved
    for direction, f in resolved.items():
        assert f["type"] != "unresolved" and f["speed_min"] <= f["speed"]
        # the bound the 3 ms frames gave holds for the speed the dense frames measure
        assert f["speed"] >= sparse[direction]["speed_min"]
        assert abs(f["start_time"] - sparse[direction]["start_time"]) < 500 * 6e-6


def test_field_spectra_use_the_regular_frames_only(pair):
    sparse, dense = pair
    keep = regular_frames(dense)
    assert keep.sum() == sparse.fields.sizes["time"] < keep.size
    a, b = (analysis.field_frequencies(run).as_dict() for run in pair)
    assert a == b


def planted_dense(speed=100.0, t0=0.0102, nx=10, ny=4):
    """A front from x = 0 at ``t0``, slip rate 1 m/s behind it until 12 ms, sampled every
    1 ms and densely (every 10 µs) from 10 to 11 ms: most frames are sparse."""
    x, y = np.arange(nx) * 0.0075, np.arange(ny) * 0.0075
    t = np.union1d(np.arange(0.0, 0.2, 1e-3), 0.010 + 1e-5 * np.arange(100))
    arrival = t0 + x / speed
    slipping = (t[:, None] >= arrival[None, :]) & (t[:, None] <= 0.012)
    return t, x, y, slipping[:, None, :] * np.ones((1, ny, 1))


def test_a_front_inside_dense_frames_is_resolved_by_their_spacing_not_the_median():
    t, x, y, rate = planted_dense()
    assert np.median(np.diff(t)) == pytest.approx(1e-3)  # crossing (0.68 ms) within one
    (front,) = analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS)
    assert front.speed == pytest.approx(100.0, rel=0.03) and front.type == "sub-Rayleigh"
    assert front.start_time == pytest.approx(0.0102, abs=1e-5)


def test_bracket_interval_is_the_longest_frame_interval_around_an_arrival():
    t = [0.0, 1.0, 1.1, 1.2, 3.0]
    assert bracket_interval(t, [1.05, 1.15]) == pytest.approx(0.1)
    assert bracket_interval(t, [1.05, 2.0]) == pytest.approx(1.8)
    assert bracket_interval(t, [np.nan]) == 0.0


def test_a_lull_seen_only_in_dense_frames_splits_no_event_but_starts_a_burst():
    t = np.union1d(np.arange(0.0, 20.0, 1.0), 10.0 + 0.01 * np.arange(100))
    active = ((t >= 10.0) & (t <= 10.3)) | ((t >= 10.6) & (t <= 11.0))
    assert len(episodes(active, 1)) == 2  # bursts: frames of any spacing
    (event,) = episodes(active, 1, t)  # events: in regular intervals
    assert t[event[0]] == 10.0 and t[event[1]] == 11.0


def test_events_of_evenly_spaced_frames_are_the_same_with_or_without_their_times():
    t = 0.003 * np.arange(400)
    for seed in range(5):
        active = np.random.default_rng(seed).random(t.size) < 0.3
        for merge in (0, 1, 2):
            assert episodes(active, merge, t) == episodes(active, merge)
