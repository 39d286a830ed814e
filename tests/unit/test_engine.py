"""The compiled engine against its NumPy twin, and its determinism."""
from __future__ import annotations

import numpy as np
import pytest

from helpers import Recorder, make_config
from slipsim.engine.reference import reference_forces
from slipsim.engine.simulation import Simulation
from slipsim.interactions import contacts, springs

ROUGH = ("slider.nx=6", "slider.ny=5", "slider.nz=3", "base.roughness=0.1",
         "load.gravity=2e4", "damping.q=0.2", "run.steps=400", "piston.velocity=0.5")


def kernel_forces(sim):
    """Forces the kernel applies in one step: m0 Δv / dt, from a copy of the state."""
    s = sim.system
    saved = s.copy_state()
    b = sim.step % 2
    pos = s.lattice(s.pos, b).reshape(3, -1).T.copy()
    vel = s.lattice(s.vel, b).reshape(3, -1).T.copy()
    sim._advance_kernel(sim.step, 1)
    new_vel = s.lattice(s.vel, 1 - b).reshape(3, -1).T.copy()
    out = dict(total=sim.derived.m0 * (new_vel - vel) / sim.derived.dt,
               contact_force=(s.contact_force - s.contact_damping * vel[:s.contact_count.size].T).T,
               contact_count=s.contact_count.copy(), pos=pos, vel=vel,
               dissipation=s.dissipation.copy() - saved["dissipation"])
    s.restore_state(saved)
    return out


def test_compiled_forces_equal_numpy_twin_with_every_interaction_active():
    sim = Simulation(make_config(*ROUGH))
    sim.advance(300)       # landed, sliding, junctions forming and breaking
    k = kernel_forces(sim)
    ref = reference_forces(sim.system, sim.derived, k["pos"], k["vel"], sim.step * sim.derived.dt)
    assert k["contact_count"].sum() > 0 and np.abs(k["vel"]).max() > 0
    scale = sim.derived.k1 * sim.derived.l0
    # forces are sums of ~20 terms of size ~k1·l0·strain: round-off ~1e-15 relative to k1·l0
    np.testing.assert_allclose(k["total"], ref["total"], rtol=0, atol=1e-11 * scale)
    np.testing.assert_array_equal(k["contact_count"], ref["contact_count"])
    np.testing.assert_allclose(k["contact_force"], ref["contact_force"], rtol=0,
                               atol=1e-11 * scale)
    np.testing.assert_allclose(k["dissipation"], ref["dissipation_rate"] * sim.derived.dt,
                               rtol=1e-10, atol=1e-30)


def test_spring_twin_gives_equal_and_opposite_forces():
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(5, 3))
    vel = rng.normal(size=(5, 3))
    i, j = np.array([0, 1, 2, 3]), np.array([1, 2, 3, 4])
    ones = np.ones(4)
    el, dm, _ = springs.forces_reference(pos, vel, i, j, ones, ones, 0.3 * ones)
    np.testing.assert_allclose(el.sum(axis=0), 0, atol=1e-12)
    np.testing.assert_allclose(dm.sum(axis=0), 0, atol=1e-12)


def test_junction_pushes_only_in_compression():
    base = np.array([[0.0, 0.0, 0.0]])
    near = np.array([[0.0, 0.0, 0.9]])
    far = np.array([[0.0, 0.0, 1.1]])
    v = np.zeros((1, 3))
    el, _, count, _ = contacts.forces_reference(near, v, base, kb=10.0, l0=1.0, eta_b=0.0)
    assert count[0] == 1 and el[0, 2] == pytest.approx(10.0 * 0.1)   # kb·(l0 − r), upward
    el, _, count, _ = contacts.forces_reference(far, v, base, kb=10.0, l0=1.0, eta_b=0.0)
    assert count[0] == 0 and np.all(el == 0)


def run_arrays(*overrides):
    sim = Simulation(make_config(*ROUGH, *overrides))
    rec = Recorder(every=50, fields=True, positions=True)
    sim.run(reporters=[rec])
    return sim, rec


def assert_identical(a, b):
    np.testing.assert_array_equal(np.array(a.positions), np.array(b.positions))
    np.testing.assert_array_equal(np.array(a.velocities), np.array(b.velocities))
    for sa, sb in zip(a.series, b.series):
        for key in sa:
            np.testing.assert_array_equal(sa[key], sb[key], err_msg=key)
    for fa, fb in zip(a.fields, b.fields):
        for key in fa:
            np.testing.assert_array_equal(fa[key], fb[key], err_msg=key)


def test_one_and_two_threads_give_bitwise_identical_data():
    _, one = run_arrays("integrator.threads=1")
    sim, two = run_arrays("integrator.threads=2")
    assert sim.threads == 2
    assert_identical(one, two)


def test_same_seed_gives_identical_data_and_another_seed_another_base():
    a_sim, a = run_arrays("seed=11")
    b_sim, b = run_arrays("seed=11")
    c_sim, c = run_arrays("seed=12")
    assert_identical(a, b)
    np.testing.assert_array_equal(a_sim.system.base, b_sim.system.base)
    assert not np.array_equal(a_sim.system.base, c_sim.system.base)
    assert not np.array_equal(a.positions[-1], c.positions[-1])


def test_recorded_junction_energy_equals_the_numpy_twin():
    sim = Simulation(make_config(*ROUGH))
    rec = Recorder(every=400)
    sim.run(reporters=[rec])
    s, d = sim.system, sim.derived
    bottom = s.lattice(s.pos, rec.steps[-1] % 2)[:, 0].reshape(3, -1).T
    expected = contacts.junction_energy_reference(bottom, s.base, s.junctions, d.kb, d.l0)
    assert expected > 0
    assert rec.series[-1]["energy_contacts"] == pytest.approx(expected, rel=1e-12)


def test_compiled_spring_energy_equals_the_numpy_twin():
    sim = Simulation(make_config(*ROUGH))
    rec = Recorder(every=400)
    sim.run(reporters=[rec])
    s, d = sim.system, sim.derived
    pos = s.lattice(s.pos, rec.steps[-1] % 2)
    expected = springs.lattice_energy(pos, d.k1, d.k2, d.l0)
    assert expected > 0
    assert rec.series[-1]["energy_springs"] == pytest.approx(expected, rel=1e-12)


def test_restoring_a_saved_state_continues_bit_for_bit():
    sim = Simulation(make_config(*ROUGH))
    sim.advance(150)
    saved = sim.save_state()
    first = Recorder(every=50, positions=True)
    sim.run(reporters=[first])
    sim.restore_state(saved)
    again = Recorder(every=50, positions=True)
    sim.run(reporters=[again])
    assert first.steps == again.steps and first.steps[0] == 150
    np.testing.assert_array_equal(np.array(first.positions), np.array(again.positions))
    np.testing.assert_array_equal(first.column("energy_dissipated"),
                                  again.column("energy_dissipated"))
