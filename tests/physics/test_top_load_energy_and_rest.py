"""Physics of a normal load on the top face: the energy budget still closes with it, and
at rest the base carries the weight plus the load (docs/model.md, "A load on the top face")."""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers import Recorder, make_config
from slipsim.engine.simulation import Simulation

SMALL = ("slider.nx=6", "slider.ny=6", "slider.nz=3")
# a weight of 2.7 kN and 6 kN on the top face: compression 0.057 of the bottom junctions
LOADED = ("load.gravity=5e4", "load.normal_force=6000")
MECHANICAL = ("energy_kinetic", "energy_springs", "energy_contacts", "energy_piston",
              "energy_gravity", "energy_load")


def run(*overrides, every):
    sim = Simulation(make_config(*SMALL, *LOADED, *overrides))
    rec = Recorder(every=every)
    sim.run(reporters=[rec])
    return sim, rec


@pytest.mark.parametrize("piston", [("piston.velocity=0.5", "piston.z_min=1"),
                                    ("piston.enabled=false",)],
                         ids=["pushed-at-a-height", "at-rest"])
def test_energy_budget_closes_with_a_load_on_the_top_face(piston):
    # ΔE_mech = W_piston − E_dissipated with the load's potential f Σ z_top in E_mech, to the
    # tolerance of the budget test without a load (test_validation.py)
    sim, rec = run("damping.q=0.2", "base.roughness=0.08", *piston, "run.time=0.02", every=10)
    mech = sum(rec.column(k) for k in MECHANICAL)
    budget = (mech - mech[0]) - (rec.column("work_piston") - rec.column("energy_dissipated"))
    assert np.abs(budget).max() / rec.column("energy_dissipated")[-1] < 5e-3
    # the load did work: its potential energy fell as the slider settled under it
    load = rec.column("energy_load")
    assert load[0] > 0 and load[-1] < load[0]
    assert load[0] == pytest.approx(sim.derived.applied_load * 3 * sim.derived.l0, rel=1e-12)


def test_slider_at_rest_under_a_top_load_presses_the_base_with_its_weight_plus_the_load():
    sim, rec = run("base.roughness=0", "piston.enabled=false", "damping.q=0.2",
                   "run.time=0.05", every=1)
    d = sim.derived
    assert d.normal_load == pytest.approx(d.weight + 6000, rel=1e-15)
    half = len(rec.steps) // 2
    fz = rec.column("base_force")[half:, 2]
    ke = rec.column("energy_kinetic")[half:]
    # Over a window T the mean total force is M Δv_cm / T, and ½ M v_cm² ≤ E_kin, so the mean
    # base force differs from N by at most (√(2 M E_kin(t0)) + √(2 M E_kin(t1))) / T (plus
    # the trapezoid's end terms, bounded the same way); the residual motion sets the tolerance.
    window = (len(fz) - 1) * d.dt
    residual = (math.sqrt(2 * d.mass_total * ke[0]) + math.sqrt(2 * d.mass_total * ke[-1])) / window
    assert residual < 1e-6 * d.normal_load          # the slider is at rest
    assert np.mean(fz) == pytest.approx(d.normal_load, abs=2 * residual + 1e-12 * d.normal_load)
