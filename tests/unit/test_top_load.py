"""A normal load on the top face and a piston at a height: configuration, derived values,
where the engine applies them, and older run files without the load's energy."""
from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

import slipsim
from helpers import make_config
from slipsim.cli import main
from slipsim.engine.kernels import ACC_PISTON_FX
from slipsim.errors import ConfigError
from slipsim.io.reader import open_run
from slipsim.model.derived import Derived, calibration_warnings, derive
from slipsim.model.parameters import load_config

SMALL = ("slider.nx=4", "slider.ny=3", "slider.nz=4")


def error_of(*overrides, source=None) -> str:
    with pytest.raises(ConfigError) as info:
        load_config(source, overrides)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


# ---------------------------------------------------------------- the load


def test_without_an_applied_load_the_normal_load_and_compression_are_todays_exactly():
    for cfg in (make_config(), make_config("load.compression=0.05"), make_config(source="thesis")):
        d = derive(cfg)
        assert d.applied_load == 0.0 and d.top_force == 0.0
        assert d.normal_load == d.weight == d.mass_total * d.g
        assert d.compression == d.nz * d.m0 * d.g / (d.kb * d.l0)   # bit for bit


def test_normal_force_is_shared_by_the_top_layer_and_adds_to_the_weight():
    d = derive(make_config(*SMALL, "load.gravity=1e4", "load.normal_force=600"))
    assert d.applied_load == 600.0
    assert d.top_force == pytest.approx(600.0 / 12, rel=1e-15)
    assert d.normal_load == pytest.approx(d.weight + 600.0, rel=1e-15)
    # the compression of the bottom junctions from the whole load, per bottom particle
    assert d.compression == pytest.approx(d.normal_load / (12 * d.kb * d.l0), rel=1e-12)


def test_pressure_acts_on_the_nominal_area_of_the_top_face():
    d = derive(make_config(*SMALL, "load.pressure=2e5"))
    assert d.applied_load == pytest.approx(2e5 * 4 * 3 * d.l0 ** 2, rel=1e-15)


def test_a_load_raises_the_base_compression_warning_with_the_total_load():
    cfg = make_config("load.gravity=1e4", "load.normal_force=60000")   # 10x10x4 defaults
    d = derive(cfg)
    assert 0.1 < d.compression < 0.25
    found = [w for w in calibration_warnings(cfg, d) if "eqs. 6.4-6.5" in w]
    assert len(found) == 1 and "6e+04 N on the top face" in found[0]


@pytest.mark.parametrize("overrides, expected", [
    (("load.normal_force=-1",), "load.normal_force: must be ≥ 0 (got -1)"),
    (("load.pressure=-2.5",), "load.pressure: must be ≥ 0 (got -2.5)"),
    (("load.normal_force=1", "load.pressure=1"),
     "load: give either normal_force or pressure, not both"),
])
def test_bad_loads_are_refused_in_one_line_naming_the_key(overrides, expected):
    assert error_of(*overrides) == expected


def test_set_of_one_load_key_drops_the_other_given_by_the_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[load]\nnormal_force = 10.0\n")
    cfg = load_config(path, ["load.pressure=100.0"])
    assert (cfg.load.normal_force, cfg.load.pressure) == (None, 100.0)


def test_info_lists_the_applied_load_and_normal_load_in_newtons(capsys):
    assert main(["info", "thesis", "--set", "load.normal_force=50"]) == 0
    rows = {line.split()[0]: line.split()[1:] for line in capsys.readouterr().out.splitlines()
            if not line.startswith("warning")}
    assert Derived.units["applied_load"] == Derived.units["normal_load"] == "N"
    assert rows["applied_load"][-1] == "N" and float(rows["applied_load"][0]) == 50
    assert float(rows["normal_load"][0]) == pytest.approx(float(rows["weight"][0]) + 50, rel=1e-3)


# ---------------------------------------------------------------- the piston's band


def face_layers(*overrides):
    sim = slipsim.Simulation(make_config(*SMALL, "run.steps=0", *overrides))
    nx, ny, _ = sim.system.shape
    face = sim.system.piston.face_index
    assert np.all(face % nx == 0)                       # on the trailing face only
    return sorted(set((face // (nx * ny)).tolist())), len(face), sim


def test_the_piston_acts_on_the_layers_of_its_band():
    assert face_layers()[:2] == ([0, 1, 2, 3], 12)
    assert face_layers("piston.z_min=1", "piston.z_max=2")[:2] == ([1, 2], 6)
    assert face_layers("piston.z_max=0.5")[:2] == ([0], 3)
    assert face_layers("piston.z_min=2.5")[:2] == ([3], 3)


def test_the_piston_force_sums_over_the_band_only():
    # the wall starts at the face and moves from t = 0: every face particle would be pushed
    layers, count, sim = face_layers("piston.z_min=1", "piston.z_max=1", "run.settle_time=0",
                                     "piston.velocity=1")
    sim.advance(20)
    push = sim.system.work.push
    on = np.flatnonzero(push)
    assert set(on.tolist()) == set(sim.system.piston.face_index.tolist()) and count == 3
    assert sim.system.totals.acc[ACC_PISTON_FX] == pytest.approx(push.sum(), rel=1e-14)


@pytest.mark.parametrize("overrides, expected", [
    (("piston.z_min=2", "piston.z_max=1"),
     "piston.z_min, piston.z_max: z_min must be ≤ z_max (got z_min = 2, z_max = 1)"),
    (("piston.z_max=4",), "piston.z_max: must be in [0, 3] l0 above the bottom layer "
                          "(slider.nz = 4) (got 4)"),
    (("piston.z_min=3.5",), "piston.z_min: must be in [0, 3] l0 above the bottom layer "
                            "(slider.nz = 4) (got 3.5)"),
    (("piston.z_min=1.2", "piston.z_max=1.8"),
     "piston.z_min, piston.z_max: the band [1.2, 1.8] l0 holds no layer of the slider "
     "(layers at 0, 1, …, 3 l0)"),
    (("piston.z_min=-1",), "piston.z_min: must be ≥ 0 (got -1)"),
])
def test_a_band_outside_the_slider_is_refused_naming_the_keys(overrides, expected):
    assert error_of(*SMALL, *overrides) == expected


# ---------------------------------------------------------------- files


def test_a_run_file_without_the_load_energy_reads_it_as_zero(tmp_path):
    cfg = make_config(*SMALL, "run.steps=30", "output.series_every=10")
    slipsim.run(cfg, tmp_path, force=True)
    with h5py.File(tmp_path / "run.h5", "a") as f:   # as a file written before energy_load
        del f["observables/energy_load"]
    run = open_run(tmp_path)
    np.testing.assert_array_equal(run.series.energy_load.values, np.zeros(4))
    assert run.series.energy_load.attrs["unit"] == "J"


# ---------------------------------------------------------------- over-compression


def most_that_fits(message: str) -> float:
    """The bound of 'load.<key>: must be < X ...'."""
    return float(message.split("must be < ")[1].split()[0])


def test_the_thesis_preset_at_100x100x40_is_refused_naming_the_gravity_that_fits():
    # static Δ = 0.47: it ran and blew up at step 134 on landing before this rule
    big = ("slider.nx=100", "slider.ny=100", "slider.nz=40")
    msg = error_of(*big, source="thesis")
    assert msg.startswith("load.gravity: must be < ") and "m/s^2" in msg and "(got 100000)" in msg
    g = most_that_fits(msg)
    assert derive(load_config("thesis", [*big, f"load.gravity={g * 0.999}"])).compression_peak < 0.5
    error_of(*big, f"load.gravity={g * 1.001}", source="thesis")


@pytest.mark.parametrize("key, unit", [("normal_force", "N"), ("pressure", "Pa"),
                                       ("compression", "")])
def test_an_overcompressing_load_is_refused_with_the_most_of_its_key_that_fits(key, unit):
    huge = {"normal_force": 1e6, "pressure": 1e10, "compression": 0.4}[key]
    msg = error_of(*SMALL, f"load.{key}={huge}", "slider.drop_height=0.001")
    assert msg.startswith(f"load.{key}: must be < ") and f"{unit} so that no junction" in msg
    most = most_that_fits(msg)
    load_config(None, [*SMALL, f"load.{key}={most * 0.999}", "slider.drop_height=0.001"])
    error_of(*SMALL, f"load.{key}={most * 1.001}", "slider.drop_height=0.001")


def test_a_weight_too_heavy_by_itself_is_refused_naming_gravity_even_with_a_top_load():
    msg = error_of(*SMALL, "load.gravity=1e6", "load.normal_force=1")
    assert msg.startswith("load.gravity: must be < ") and "with no load on the top face" in msg


def test_without_a_base_any_load_runs():
    load_config(None, [*SMALL, "base.enabled=false", "load.normal_force=1e9"])


def test_presets_examples_and_bench_cases_pass_the_overcompression_rule():
    from pathlib import Path

    from slipsim.bench.cases import STANDARD_CASES, case_config
    for path in sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.toml")):
        if path.name == "sweep.toml":  # a sweep file, planned by test_sweep_plan.py
            continue
        assert derive(load_config(path)).compression_peak < 0.5, path.name
    for case in STANDARD_CASES:
        assert derive(case_config(case)).compression_peak < 0.5


def test_an_enormous_load_gets_the_overcompression_message_not_an_overflow():
    assert error_of("load.normal_force=1e300").startswith("load.normal_force: must be < ")
