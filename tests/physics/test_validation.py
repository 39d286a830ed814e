"""Physics validation: each test checks a number the model's physics predicts (docs/model.md)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers import Recorder, bar_wave_speed_2x2, make_config
from slipsim.engine.simulation import Simulation
from slipsim.model.derived import derive

SMALL = ("slider.nx=6", "slider.ny=6", "slider.nz=3")


def series_run(*overrides, every=1):
    sim = Simulation(make_config(*overrides))
    rec = Recorder(every=every)
    sim.run(reporters=[rec])
    return sim, rec


def mechanical_energy(rec):
    return sum(rec.column(k) for k in ("energy_kinetic", "energy_springs", "energy_contacts",
                                        "energy_piston", "energy_gravity",
                                        "energy_load"))


def test_free_fall_reaches_the_base_after_sqrt_2h_over_g():
    # flat base right below every column: the first junction forms when the drop height is gone
    h, g = 2.0e-3, 2.0e4
    sim, rec = series_run(*SMALL, "base.roughness=0", "piston.enabled=false",
                          f"slider.drop_height={h}", f"load.gravity={g}", "run.time=6e-4")
    t = np.array(rec.steps) * sim.derived.dt
    first = t[np.argmax(rec.column("contacts") > 0)]
    # leapfrog is exact for constant force; the contact is seen at the first step past it
    assert first == pytest.approx(math.sqrt(2 * h / g), abs=1.01 * sim.derived.dt)


def rest_height_in_hollow(d):
    """Height h above a flat square base where 4 junctions at horizontal distance l0/√2
    carry a column: 4 kb (l0 − r) h / r = nz m0 g′, r = √(h² + l0²/2) (bisection)."""
    lo, hi = 0.0, d.l0 / math.sqrt(2)
    for _ in range(200):
        h = 0.5 * (lo + hi)
        r = math.sqrt(h * h + d.l0 ** 2 / 2)
        lo, hi = (h, hi) if 4 * d.kb * (d.l0 - r) * h / r > d.nz * d.m0 * d.g else (lo, h)
    return h


def test_slider_at_rest_sits_where_its_junctions_carry_its_weight():
    # On a flat base the on-top position is an unstable equilibrium: the slider settles into
    # the hollows between four base particles; there the junctions carry nz m0 g' per column.
    g = 5.0e4
    sim, rec = series_run(*SMALL, "base.roughness=0", "piston.enabled=false", "damping.q=0.2",
                          f"load.gravity={g}", "run.time=0.05", every=500)
    d = sim.derived
    assert rec.column("energy_kinetic")[-1] < 1e-12 * d.weight * d.l0   # at rest
    bottom_z = sim.system.lattice(sim.system.pos, sim.step % 2)[2, 0]
    assert rec.column("contacts")[-1] == 4 * d.n_bottom
    np.testing.assert_allclose(np.median(bottom_z), rest_height_in_hollow(d), rtol=1e-4)
    # base reaction balances the weight exactly at rest
    assert rec.series[-1]["base_force"][2] == pytest.approx(d.weight, rel=1e-9)


def impact(kw_ratio):
    """The free slider hit by the piston: (v_cm after separation / vw, the run, its recorder)."""
    vw = 0.05
    sim, rec = series_run("slider.nx=8", "slider.ny=4", "slider.nz=4", "base.enabled=false",
                          "load.gravity=0", "damping.q=0", "damping.q_contact=0",
                          f"piston.velocity={vw}", f"piston.kw_ratio={kw_ratio}",
                          "run.time=0.03", every=20)
    fp = rec.column("piston_force")[:, 0]
    v = rec.column("com_velocity")[:, 0]
    contact = np.flatnonzero(fp > 0)
    assert contact.size and contact[-1] < len(fp) - 10, "slider must separate from the piston"
    return v[contact[-1] + 1:].mean() / vw, sim, rec


def test_impact_leaves_slider_at_twice_piston_speed_when_piston_spring_is_soft():
    # a soft spring makes the collision quasi-static: elastic, v_cm -> 2 vw from below
    ratio, _, _ = impact(0.01)
    assert 1.9 <= ratio <= 2.0


def test_impact_with_stiff_piston_spring_conserves_momentum_and_energy_below_twice_piston_speed():
    # with kw = k1 part of the piston's work stays in lattice vibrations, so v_cm < 2 vw;
    # how much is fixed by two conservation laws, checked here instead of a band:
    ratio, sim, rec = impact(1.0)
    vw, m = sim.derived.vw, sim.derived.mass_total
    work = rec.column("work_piston")[-1]
    # impulse = momentum: the wall moves at vw throughout, so ∫F dt = W / vw (the force
    # vanishes at both ends, where the trapezoid and the leapfrog's kicks differ)
    assert ratio == pytest.approx(work / (m * vw * vw), rel=1e-9)
    assert ratio < 2.0
    # energy: W = ½ M v_cm² + the internal (vibrational + elastic) energy left behind, to
    # the undamped integrator's accuracy at dt = τ/5 (< 1e-3 W, cf. the dt² test below)
    v = ratio * vw
    internal = (rec.column("energy_kinetic")[-1] + rec.column("energy_springs")[-1]
                - 0.5 * m * v * v)
    assert internal > 0
    assert internal == pytest.approx(work - 0.5 * m * v * v, abs=1e-3 * work)


def energy_error(dt):
    sim, rec = series_run("slider.nx=6", "slider.ny=4", "slider.nz=4", "base.enabled=false",
                          "load.gravity=0", "damping.q=0", "piston.velocity=0.5",
                          "piston.kw_ratio=0.5", f"integrator.dt={dt}", "run.time=2e-3",
                          every=2)
    e = mechanical_energy(rec) - rec.column("work_piston")
    return np.abs(e - e[0]).max(), rec.column("work_piston").max()


def test_undamped_energy_error_falls_as_dt_squared():
    d = derive(make_config("slider.nx=6", "slider.ny=4", "slider.nz=4"))
    coarse, work = energy_error(d.tau / 5)
    fine, _ = energy_error(d.tau / 10)
    assert coarse < 1e-2 * work
    # O(dt²): halving dt divides the error by 4 (3–5 allows for the piston's kink)
    assert 3.0 < coarse / fine < 5.0


def test_damped_energy_budget_closes():
    # every interaction on: ΔE_mech = W_piston − E_dissipated, to integrator accuracy
    def residual(dt_div):
        d = derive(make_config(*SMALL))
        sim, rec = series_run(*SMALL, "load.gravity=5e4", "damping.q=0.2",
                              "base.roughness=0.08", "piston.velocity=0.5",
                              f"integrator.dt={d.tau / dt_div}", "run.time=0.02", every=10)
        budget = (mechanical_energy(rec) - mechanical_energy(rec)[0]
                  - (rec.column("work_piston") - rec.column("energy_dissipated")))
        return np.abs(budget).max() / rec.column("energy_dissipated")[-1]
    coarse, fine = residual(5), residual(10)
    assert coarse < 5e-3
    assert fine < coarse / 2     # at least first order in dt


@pytest.mark.slow
def test_compression_front_in_a_free_bar_travels_at_the_lattice_bar_speed():
    nx = 240
    sim = Simulation(make_config(f"slider.nx={nx}", "slider.ny=2", "slider.nz=2",
                                 "base.enabled=false", "load.gravity=0", "damping.q=0",
                                 "piston.velocity=0.2", "run.steps=1"))
    d = sim.derived
    c = bar_wave_speed_2x2(d)
    assert d.c_T < c < d.c_L
    every = 5
    arrival = np.full(nx, np.nan)
    step = 0
    while np.isnan(arrival[int(0.8 * nx)]):
        sim.advance(every)
        step += every
        vx = sim.system.lattice(sim.system.vel, sim.step % 2)[0]   # v(t − dt/2), fine here
        moving = vx.mean(axis=(0, 1)) > 0.5 * d.vw
        newly = moving & np.isnan(arrival)
        arrival[newly] = step * d.dt
    cols = np.arange(int(0.1 * nx), int(0.8 * nx))
    slope = np.polyfit(arrival[cols], cols * d.l0, 1)[0]
    # the half-amplitude point of a dispersing step front moves at the long-wave speed
    assert slope == pytest.approx(c, rel=0.03)
