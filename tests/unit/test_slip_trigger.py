"""Dense field frames while the interface slips (output.field_every_slipping): which frames
the writer records, and that their interval fields are since the previous recorded frame."""
from __future__ import annotations

import numpy as np
import pytest

import slipsim
from helpers import make_config
from slipsim.engine.simulation import Simulation
from slipsim.io.reporters import Periodic, SlipTrigger
from slipsim.runner import h5md_writer

DENSE, LOOKBACK, EVERY = 10, 5, 500
#: the thesis preset up to just after its first slip (t ≈ 0.117 s)
SHORT = ["run.time=0.13", f"output.field_every={EVERY}", "output.series_every=100",
         "output.snapshot_every=0", "output.field_every_slipping=0"]


class Looker:
    """Sees every frame the trigger looks at (and the final one): the bottom layer's largest
    |v_x|, the velocity field and the cumulative interval quantities."""

    def __init__(self, every):
        self.trigger = Periodic(every)
        self.vmax, self.velocity, self.cumulative = {}, {}, {}

    def next_step(self, step):
        return self.trigger.next_step(step)

    def report(self, frame, final=False):
        v = frame.fields()["velocity"]
        self.vmax[frame.step] = float(np.abs(v[..., 0]).max())
        self.velocity[frame.step] = v
        self.cumulative[frame.step] = frame.cumulative()

    def close(self):
        pass


@pytest.fixture(scope="module")
def dense(tmp_path_factory):
    cfg = make_config(*SHORT, f"output.field_every_slipping={DENSE}",
                      f"output.slip_lookback={LOOKBACK}", source="thesis")
    out = tmp_path_factory.mktemp("dense")
    sim = Simulation(cfg)
    writer, looker = h5md_writer(sim, out), Looker(DENSE)
    try:
        sim.run(reporters=[writer, looker])
    finally:
        writer.close()
    return cfg, slipsim.open_run(out), looker


def expected_steps(looker, trigger, final):
    """The field frames the schedule asks for: regular and final ones, the frames looked at
    that slip, and up to LOOKBACK quiet ones just before a slipping frame (none before a
    regular frame recorded in between)."""
    fires = {s for s, v in looker.vmax.items() if v > trigger and s % DENSE == 0}
    regular = {s for s in looker.vmax if s % EVERY == 0} | {final}
    decisive = sorted(fires | regular)
    keep = set(decisive)
    for s in looker.vmax:
        if s in keep or s % DENSE:
            continue
        after = next(d for d in decisive if d > s)
        if after in fires and (after - s) // DENSE <= LOOKBACK:
            keep.add(s)
    return sorted(keep), fires


def test_fields_are_recorded_while_slipping_with_the_lookback_before_in_order(dense):
    cfg, run, looker = dense
    trigger = slipsim.derive(cfg).slip_trigger
    assert trigger == pytest.approx(2 * cfg.piston.velocity)
    want, fires = expected_steps(looker, trigger, slipsim.derive(cfg).steps)
    got = run.fields.step.values.tolist()
    assert got == want  # exactly these: ordered, no step twice
    assert fires, "the run must slip for this test to mean anything"
    lookback = [s for s in got if s % EVERY and s not in fires and s != got[-1]]
    assert lookback, "some frames recorded before the trigger fired"
    # it stops after the slip: frames looked at after the last slipping one are not recorded
    quiet_after = [s for s in looker.vmax if s > max(fires) and s % DENSE == 0 and s % EVERY
                   and s < got[-1]]
    assert quiet_after and not set(quiet_after) & set(got)
    for i, s in enumerate(got):  # the recorded values are the frame's
        np.testing.assert_array_equal(run.fields.velocity.values[i], looker.velocity[s])


def test_interval_fields_of_every_frame_are_since_the_previous_recorded_frame(dense):
    _, run, looker = dense
    steps = run.fields.step.values
    for name in ("dissipation", "displacement"):
        got = run.fields[name].values
        cum = np.stack([looker.cumulative[s][name] for s in steps])
        want = np.diff(cum, axis=0, prepend=np.zeros_like(cum[:1]))
        scale = np.abs(cum).max()
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * scale)
        assert np.abs(got).max() > 1e-6 * scale  # not all zero


def test_dense_recording_changes_no_dynamics_and_no_regular_frame(dense, tmp_path):
    cfg, run, _ = dense
    slipsim.run(make_config(*SHORT, source="thesis"), tmp_path / "sparse")
    sparse = slipsim.open_run(tmp_path / "sparse")
    for name in sparse.series.data_vars:
        np.testing.assert_array_equal(run.series[name].values, sparse.series[name].values)
    regular = run.fields.sel(time=sparse.fields.time)
    assert regular.step.values.tolist() == sparse.fields.step.values.tolist()
    for name in ("speed", "velocity", "shear_force", "normal_force", "height", "contacts"):
        np.testing.assert_array_equal(regular[name].values, sparse.fields[name].values)


def test_trigger_looks_every_so_many_steps_and_fires_on_bottom_vx_only():
    class Frame:
        def __init__(self, vx, vz=0.0):
            v = np.zeros((2, 3, 3))
            v[0, 1, 0], v[1, 2, 2] = vx, vz
            self._v = v

        def fields(self):
            return {"velocity": self._v}

    t = SlipTrigger(every=7, threshold=0.2, lookback=3)
    assert [t.next_step(s) for s in (0, 1, 7, 8)] == [0, 7, 7, 14]
    assert t.looks_at(14) and not t.looks_at(15)
    assert t.fires(Frame(-0.25)) and not t.fires(Frame(0.2)) and not t.fires(Frame(0.1, vz=5.0))
    assert SlipTrigger(0, 0.2).next_step(3) is None


@pytest.mark.parametrize(
    "overrides, expected",
    [
        (["output.field_every_slipping=-1"], "output.field_every_slipping: must be ≥ 0 (got -1)"),
        (["output.field_every_slipping=500"],
         "output.field_every_slipping: must be 0 (off) or below output.field_every = 500 (got 500)"),
        (["output.field_every=0", "output.field_every_slipping=5"],
         "output.field_every_slipping: must be 0 (off) while output.field_every = 0"),
        (["output.slip_trigger=0"], "output.slip_trigger: must be > 0 (got 0)"),
        (["output.slip_trigger=-0.1"], "output.slip_trigger: must be > 0 (got -0.1)"),
        (["output.slip_lookback=-1"], "output.slip_lookback: must be ≥ 0 (got -1)"),
    ],
)
def test_bad_dense_output_exits_2_with_one_line_naming_the_key(overrides, expected, tmp_path, capsys):
    from slipsim.cli import main

    args = [a for o in ["output.field_every=500", *overrides] for a in ("--set", o)]
    out = tmp_path / "never"
    assert main(["run", "thesis", "--out", str(out), "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"slipsim: error: {expected}") and err.count("\n") == 1
    assert not out.exists()
