"""A run that blows up keeps the last frame whose state passed every check (step 0 at
least), and says what happened in one line."""
from __future__ import annotations

import numpy as np
import pytest
from helpers import Recorder

import slipsim
from slipsim.cli import main
from slipsim.engine.simulation import Simulation
from slipsim.errors import SimulationBlowUp
from slipsim.model.parameters import load_config

UNSTABLE = ["integrator.allow_unstable=true", "damping.q=0", "run.steps=5000"]


def _blow_up(dt_factor):
    """Run the thesis slider at ``dt_factor``/ω_max, undamped, recording every step."""
    d = slipsim.derive(load_config("thesis"))
    sim = Simulation(load_config("thesis", [f"integrator.dt={dt_factor / d.omega_max!r}",
                                            *UNSTABLE]))
    rec = Recorder(every=1, positions=True)
    with pytest.raises(SimulationBlowUp) as exc:
        sim.run(reporters=[rec])
    return sim, rec, int(str(exc.value).split("at step ")[1].split()[0])


def test_a_run_blowing_up_in_its_first_step_still_writes_step_0(tmp_path, capsys):
    out = tmp_path / "boom"
    code = main(["run", "thesis", "--out", str(out), "--quiet",
                 "--set", "integrator.dt=1e-3", "--set", "integrator.allow_unstable=true"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 3
    assert err[-1].startswith("slipsim: error: simulation blew up at step 1 ")
    assert not any("Traceback" in line for line in err)
    run = slipsim.open_run(out)
    # every schedule has step 0, the initial lattice at rest
    assert run.series.step.values.tolist() == [0]
    assert run.fields.step.values.tolist() == [0] and run.snapshots.step.values.tolist() == [0]
    initial = Simulation(load_config("thesis")).system.initial_positions
    np.testing.assert_array_equal(run.snapshots.position.values[0], initial)
    assert np.all(np.isfinite(run.snapshots.velocity.values))


def test_a_later_blow_up_records_the_step_before_it_as_the_final_frame():
    sim, rec, step = _blow_up(10.0)
    assert rec.steps == list(range(step))          # the last one given as the final frame
    assert all(np.isfinite(s["energy_kinetic"]) for s in rec.series)
    assert sim.observe_last([]) == step - 1


def test_a_frame_whose_own_junctions_failed_their_check_is_not_recorded():
    # at 5/ω_max the state of step 2 already has junctions compressed below the limit;
    # the particle is caught leaving the domain at step 3
    sim, rec, step = _blow_up(5.0)
    assert step == 3 and sim.system.contacts.err.any()
    assert rec.steps == [0, 1] and sim.observe_last([]) is None


SHORT_BASE = ["--set", "slider.nx=5", "--set", "slider.ny=4", "--set", "slider.nz=3",
              "--set", "run.time=0.2", "--set", "run.settle_time=0.01", "--quiet"]


def test_a_slider_pushed_off_the_end_of_the_base_is_told_the_base_length_it_needs(tmp_path,
                                                                                    capsys):
    code = main(["run", "thesis", "--out", str(tmp_path / "short"), *SHORT_BASE,
                 "--set", "base.length=6"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 3
    line = err[-1]
    assert line.startswith("slipsim: error: the slider left the base at step ")
    assert "fell off its end" in line and "blew up" not in line and "domain" not in line
    need = int(line.split("needs base.length >= ")[1].split()[0])
    assert need == 9 and line.endswith("got 6)")
    assert slipsim.open_run(tmp_path / "short").series.sizes["time"] > 0
    # the length it names is enough: the same run on it ends normally
    assert main(["run", "thesis", "--out", str(tmp_path / "long"), *SHORT_BASE,
                 "--set", f"base.length={need}"]) == 0
