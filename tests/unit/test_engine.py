"""The compiled engine against its NumPy twin, and its determinism."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers import ROUGH, Recorder, assert_identical, make_config, recorded_run
from slipsim.engine import kernels
from slipsim.engine.kernels import AGE
from slipsim.engine.reference import reference_forces
from slipsim.engine.simulation import Simulation
from slipsim.interactions import contacts, springs



def kernel_forces(sim):
    """Forces the kernel applies in one step: m0 Δv / dt, from a copy of the state."""
    s = sim.system
    saved = s.copy_state()
    b = sim.step % 2
    pos = s.lattice(s.pos, b).reshape(3, -1).T.copy()
    vel = s.lattice(s.vel, b).reshape(3, -1).T.copy()
    sim._advance_kernel(sim.step, 1)
    new_vel = s.lattice(s.vel, 1 - b).reshape(3, -1).T.copy()
    c, m = s.contacts, len(s.base.position)
    out = dict(total=sim.derived.m0 * (new_vel - vel) / sim.derived.dt,
               contact_force=(c.force - c.damping * vel[:c.count.size].T).T,
               contact_count=c.count.copy(), pos=pos, vel=vel,
               dissipation=c.dissipation - saved["contacts.dissipation"],
               break_loss=c.loss.copy(), joined=contacts.pairs(s.table.base, m),
               broken=contacts.pairs(c.broken, m))
    if s.law.aging:
        out["age"] = contacts.pairs(s.table.base, m, s.table.columns[..., AGE])
    s.restore_state(saved)
    return out


def assert_kernel_step_equals_numpy_twin(sim):
    """One compiled step against the NumPy twin from the same state; returns both."""
    k = kernel_forces(sim)
    ref = reference_forces(sim.system, sim.derived, k["pos"], k["vel"], sim.step * sim.derived.dt)
    scale = sim.derived.k1 * sim.derived.l0
    # forces are sums of ~20 terms of size ~k1·l0·strain: round-off ~1e-15 relative to k1·l0
    np.testing.assert_allclose(k["total"], ref["total"], rtol=0, atol=1e-11 * scale)
    np.testing.assert_array_equal(k["contact_count"], ref["contact_count"])
    np.testing.assert_array_equal(k["joined"], ref["joined"])
    np.testing.assert_array_equal(k["broken"], ref["broken"])
    if "age" in ref:   # the same sums of dt
        np.testing.assert_array_equal(k["age"], ref["age"])
    np.testing.assert_allclose(k["contact_force"], ref["contact_force"], rtol=0,
                               atol=1e-11 * scale)
    np.testing.assert_allclose(k["dissipation"], ref["dissipation_rate"] * sim.derived.dt,
                               rtol=1e-10, atol=1e-30)
    # a break releases ½ kb (r − l0)² ~ kb·l0²·1e-3: round-off far below 1e-12 of it
    np.testing.assert_allclose(k["break_loss"], ref["break_loss"], rtol=1e-12,
                               atol=1e-15 * sim.derived.kb * sim.derived.l0 ** 2)
    return k, ref


def test_compiled_forces_equal_numpy_twin_with_every_interaction_active():
    sim = Simulation(make_config(*ROUGH))
    sim.advance(300)       # landed, sliding, junctions forming and breaking
    k, _ = assert_kernel_step_equals_numpy_twin(sim)
    assert k["contact_count"].sum() > 0 and np.abs(k["vel"]).max() > 0


def test_compiled_forces_equal_numpy_twin_with_a_top_load_and_a_piston_band():
    sim = Simulation(make_config(*ROUGH, "load.normal_force=300", "piston.z_min=1",
                                 "piston.z_max=1"))
    sim.advance(300)
    k, ref = assert_kernel_step_equals_numpy_twin(sim)
    # the twin without the load differs by exactly the load, on the top layer only
    s, d = sim.system, sim.derived
    unloaded = reference_forces(dataclasses.replace(s, load=s.load._replace(f=0.0)), d, k["pos"], k["vel"], sim.step * d.dt)
    nb = d.n_bottom
    dz = ref["total"][:, 2] - unloaded["total"][:, 2]
    np.testing.assert_allclose(dz[-nb:], -d.top_force, rtol=1e-12)
    np.testing.assert_array_equal(dz[:-nb], 0.0)


@pytest.mark.parametrize("contact", [
    ("contact.adhesion=1.05",),
    ("contact.adhesion=1.5", "contact.critical_force=200", "contact.irreversible=true"),
    ("contact.adhesion=1.5", "contact.critical_force=100", "contact.irreversible=true",
     "contact.law=aging", "contact.aging_rate=0.5", "contact.aging_time=2e-5"),
], ids=["adhesive-reach", "critical-force-irreversible", "aging-irreversible"])
def test_compiled_junction_rules_equal_numpy_twin_while_adhesive_junctions_break(contact):
    sim = Simulation(make_config(*ROUGH, "piston.velocity=1.0", "run.settle_time=0", *contact))
    sim.advance(200)
    irreversible = "contact.irreversible=true" in contact
    aging = sim.system.law.aging
    checked = breaking = broken_for_good = held_by_age = 0
    for _ in range(5000):
        # find the steps at which junctions break, and check those (and a few others)
        saved = sim.save_state()
        n_broken = int(sim.system.contacts.n_broken.sum())
        sim.advance(1)
        broke = sim.system.contacts.loss.sum() > 0
        if broke or checked < 5:
            sim.restore_state(saved)
            k, ref = assert_kernel_step_equals_numpy_twin(sim)
            assert k["joined"].sum() > 0
            checked += 1
            breaking += int(broke)
            broken_for_good += int(ref["broken"].sum()) - n_broken
            if aging:   # junctions the thesis law would have broken at Fc
                held_by_age += int((ref["joined"] & ~unaged_junctions(sim, k)).sum())
            sim.advance(1)
        if (breaking >= 3 and (broken_for_good > 0 or not irreversible)
                and (held_by_age > 0 or not aging)):
            break
    assert breaking >= 3
    assert held_by_age > 0 or not aging
    assert (broken_for_good > 0) if irreversible else (broken_for_good == 0)


def unaged_junctions(sim, k):
    """The junctions after this step under the same law without aging (the twin)."""
    s, d = sim.system, sim.derived
    nb, m = d.n_bottom, len(s.base.position)
    return contacts.forces_reference(
        k["pos"][:nb], k["vel"][:nb], s.base.position, d.kb, d.l0, d.eta_contact,
        reach=s.law.reach, f_critical=s.law.f_critical, joined=contacts.pairs(s.table.base, m),
        broken=contacts.pairs(s.contacts.broken, m), irreversible=True)["joined"]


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
    c = contacts.forces_reference(near, v, base, kb=10.0, l0=1.0, eta_b=0.0)
    assert c["count"][0] == 1 and c["elastic"][0, 2] == pytest.approx(10.0 * 0.1)  # upward
    c = contacts.forces_reference(far, v, base, kb=10.0, l0=1.0, eta_b=0.0)
    assert c["count"][0] == 0 and np.all(c["elastic"] == 0)


def test_junction_twin_keeps_an_adhesive_junction_until_its_reach_or_critical_force():
    base = np.zeros((1, 3))
    v = np.zeros((1, 3))
    joined = np.ones((1, 1), dtype=bool)
    at = lambda z, **kw: contacts.forces_reference(  # noqa: E731
        np.array([[0.0, 0.0, z]]), v, base, kb=10.0, l0=1.0, eta_b=0.0, joined=joined, **kw)
    c = at(1.2, reach=1.5)
    assert c["count"][0] == 1 and c["elastic"][0, 2] == pytest.approx(-10.0 * 0.2)  # pulls
    c = at(1.6, reach=1.5)
    assert c["count"][0] == 0 and c["loss"][0] == pytest.approx(0.5 * 10.0 * 0.6 ** 2)
    c = at(1.2, reach=1.5, f_critical=1.0, irreversible=True)   # tension 2 > Fc
    assert c["count"][0] == 0 and c["broken"][0, 0]
    c = contacts.forces_reference(np.array([[0.0, 0.0, 0.9]]), v, base, kb=10.0, l0=1.0,
                                  eta_b=0.0, broken=c["broken"])
    assert c["count"][0] == 0                                    # never again


def run_arrays(*overrides):
    return recorded_run(make_config(*ROUGH, *overrides))


AGING = ("contact.law=aging", "contact.adhesion=1.5", "contact.critical_force=100",
         "contact.irreversible=true", "contact.aging_rate=0.5", "contact.aging_time=2e-5")


@pytest.mark.parametrize("overrides", [(), ("contact.law=oslo",), AGING, ("load.pressure=1e6",)],
                         ids=["thesis", "oslo", "aging", "top load"])
def test_the_serial_build_on_one_thread_gives_the_parallel_builds_bits_on_two(overrides):
    # the serial twin's loops are vectorised behind LLVM's run-time overlap checks, the
    # parallel build's in parfor bodies: the same arithmetic, so the same bits
    one_sim, one = run_arrays(*overrides, "integrator.threads=1")
    sim, two = run_arrays(*overrides, "integrator.threads=2")
    assert one_sim._kernel is kernels.advance_serial and sim._kernel is kernels.advance
    assert sim.threads == 2
    assert_identical(one, two)


def test_the_serial_twin_has_a_cache_of_its_own():
    # Numba's cache keys an entry by the function's name and bytecode, not its options
    twin, parallel = kernels.advance_serial.py_func, kernels.advance.py_func
    assert twin.__code__.co_code == parallel.__code__.co_code
    assert (kernels.advance_serial._cache._cache_file._index_name
            != kernels.advance._cache._cache_file._index_name)
    assert "parallel" in kernels.advance.targetoptions
    assert "parallel" not in kernels.advance_serial.targetoptions


@pytest.mark.parametrize("overrides", [(), ("contact.law=oslo",), ("load.pressure=1e6",)],
                         ids=["thesis", "oslo", "top load"])
def test_tensions_stored_once_per_spring_give_the_run_of_tensions_computed_at_both_ends(
        monkeypatch, overrides):
    # the stored tension of a spring is read by its far end in place of its own: the same
    # bits only if d's components merely change sign and every mask bit meets its partner
    from slipsim.engine import system

    sim, shared = run_arrays(*overrides)
    assert sim.system.work.tension.shape[1] > 0
    monkeypatch.setattr(system, "STORE_TENSIONS", False)
    sim, at_both_ends = run_arrays(*overrides)
    assert sim.system.work.tension.shape[1] == 0
    assert_identical(shared, at_both_ends)


@pytest.mark.parametrize("overrides", [(), ("contact.law=oslo",), ("load.pressure=1e6",)],
                         ids=["thesis", "oslo", "top load"])
@pytest.mark.parametrize("block_particles", [1, 13], ids=["one row", "2+2+1 rows"])
def test_layers_stepped_in_blocks_run_as_when_stepped_whole(monkeypatch, overrides,
                                                            block_particles):
    # in blocks, a block reads tensions that the layer above stores (springs 11 and 15 end
    # there) and its own layer's next row (spring 7): the same bits only if each is stored
    # before it is read; the blocks on two threads, the whole slider on one
    from slipsim.engine import system

    size = ("slider.nz=4",)
    whole_sim, whole = run_arrays(*size, *overrides, "integrator.threads=1")
    assert whole_sim.system.blocks.slab == 0
    monkeypatch.setattr(system, "BLOCKS_ABOVE", 0)
    monkeypatch.setattr(system, "BLOCK_PARTICLES", block_particles)
    blocks_sim, blocks = run_arrays(*size, *overrides, "integrator.threads=2")
    assert blocks_sim.system.blocks.slab == {1: 1, 13: 2}[block_particles]
    assert blocks_sim.threads == 2
    assert_identical(whole, blocks)


def test_without_stored_tensions_a_slider_above_the_block_limit_is_stepped_whole(monkeypatch):
    # blocks read the tensions the layer above stored: computed at both ends there are none
    from slipsim.engine import system

    _, whole = run_arrays("slider.nz=4")
    monkeypatch.setattr(system, "STORE_TENSIONS", False)
    monkeypatch.setattr(system, "BLOCKS_ABOVE", 0)
    monkeypatch.setattr(system, "BLOCK_PARTICLES", 1)
    sim, at_both_ends = run_arrays("slider.nz=4")
    assert sim.system.blocks.slab == 1 and sim.system.work.tension.shape[1] == 0
    assert_identical(whole, at_both_ends)


def test_a_layer_is_cut_into_the_fewest_slabs_of_equal_rows(monkeypatch):
    from slipsim.engine import system

    monkeypatch.setattr(system, "BLOCK_PARTICLES", 32_768)
    # 250 000 particles a layer: 8 slabs, 7 of 63 rows and one of 59
    assert system.slab_rows(500, 500) == 63
    assert system.slab_rows(200, 200) == 100      # 2 slabs
    assert system.slab_rows(100, 100) == 100      # the whole layer
    assert system.slab_rows(40_000, 2) == 1       # rows longer than a block: one each


def test_the_written_out_tension_pass_pairs_each_forward_spring_with_its_backward_end():
    # _lattice_tensions stores the springs of these mask bits; _lattice_elastic_shared reads
    # spring h back at bit BACKWARD[h], the neighbour at the opposite offset
    from slipsim.engine.kernels import HALF_BITS
    from slipsim.model.lattice import NN_OFFSETS, NNN_OFFSETS

    forward, backward = (0, 2, 4, 6, 7, 10, 11, 14, 15), (1, 3, 5, 9, 8, 13, 12, 17, 16)
    offsets = np.array(NN_OFFSETS + NNN_OFFSETS)
    assert HALF_BITS == forward
    np.testing.assert_array_equal(offsets[list(backward)], -offsets[list(forward)])


def test_same_seed_gives_identical_data_and_another_seed_another_base():
    a_sim, a = run_arrays("seed=11")
    b_sim, b = run_arrays("seed=11")
    c_sim, c = run_arrays("seed=12")
    assert_identical(a, b)
    np.testing.assert_array_equal(a_sim.system.base.position, b_sim.system.base.position)
    assert not np.array_equal(a_sim.system.base.position, c_sim.system.base.position)
    assert not np.array_equal(a.positions[-1], c.positions[-1])


def test_recorded_junction_energy_is_the_potential_of_the_kernels_junction_forces():
    sim = Simulation(make_config(*ROUGH))
    rec = Recorder(every=400)
    sim.run(reporters=[rec])
    s, d = sim.system, sim.derived
    # the last step's junction forces were computed from these positions and this table
    bottom = s.lattice(s.pos, rec.steps[-1] % 2)[:, 0].reshape(3, -1).copy()
    assert rec.series[-1]["energy_contacts"] == sim.junction_energy(bottom)
    joined = np.flatnonzero(s.contacts.count)
    assert joined.size > 5
    h = 1e-7 * d.l0
    for i in joined[:5]:
        for c in range(3):
            up, down = bottom.copy(), bottom.copy()
            up[c, i] += h
            down[c, i] -= h
            force = -(sim.junction_energy(up) - sim.junction_energy(down)) / (2 * h)
            # central difference: error ~ kb h² / l0 and round-off ~ 1e-16 E / h
            assert force == pytest.approx(s.contacts.force[c, i], rel=1e-5,
                                          abs=1e-6 * d.kb * d.l0)


def test_compiled_spring_energy_equals_the_numpy_twin():
    sim = Simulation(make_config(*ROUGH))
    rec = Recorder(every=400)
    sim.run(reporters=[rec])
    s, d = sim.system, sim.derived
    pos = s.lattice(s.pos, rec.steps[-1] % 2)
    expected = springs.lattice_energy_reference(pos, d.k1, d.k2, d.l0)
    assert expected > 0
    assert rec.series[-1]["energy_springs"] == pytest.approx(expected, rel=1e-12)


def _spring_energy_in_index_order(px, py, pz, lat, pad):
    """The recorded spring energy's summation order, spelled out: particle by particle, its
    forward springs in HALF_BITS order, absent ones skipped (the compiled kernel's until it
    summed through a buffer; the regression reference holds its bits)."""
    offsets = [getattr(lat, f"o{o}") for o in range(18)]
    total = 0.0
    for i, m in enumerate(lat.mask.tolist()):
        a = pad + i
        for h, bit in enumerate(kernels.HALF_BITS):
            if (m >> bit) & 1:
                b = a + offsets[bit]
                dx, dy, dz = px[b] - px[a], py[b] - py[a], pz[b] - pz[a]
                r = np.sqrt(dx * dx + dy * dy + dz * dz)
                k, rest = (lat.k1, lat.rest1) if h < kernels._N_NN_HALF else (lat.k2, lat.rest2)
                total += 0.5 * k * (r - rest) * (r - rest)
    return total


@pytest.mark.parametrize("nx, ny, chunks", [(6, 4, 1), (40, 20, 3)])
def test_the_compiled_spring_energy_sums_in_index_order_bit_for_bit(nx, ny, chunks):
    # 40 × 20 × 3 = 2400 particles: three of the kernel's chunks, the last one short
    sim = Simulation(make_config(f"slider.nx={nx}", f"slider.ny={ny}", "slider.nz=3"))
    sim.advance(300)
    s = sim.system
    assert -(-s.n // kernels._ENERGY_CHUNK) == chunks
    px, py, pz = (s.pos[sim.step % 2, c] for c in range(3))
    expected = _spring_energy_in_index_order(px, py, pz, s.springs, s.pad)
    assert expected > 0
    assert kernels.lattice_energy(px, py, pz, s.springs, s.pad) == expected


def test_compiled_junction_energy_gives_the_numpy_twins_bits():
    sim = Simulation(make_config(*ROUGH))
    s, d = sim.system, sim.derived
    seen = 0
    for _ in range(6):
        sim.advance(150)
        bottom = s.lattice(s.pos, sim.step % 2)[:, 0].reshape(3, -1)
        args = (s.base.position, s.table.base, d.kb, d.l0)
        seen += int((s.table.base >= 0).sum())
        assert contacts.junction_energy(bottom, *args) == \
            contacts.junction_energy_reference(bottom, *args)
    assert seen > 0
    # a table with rows empty, full and in between, on contiguous arrays
    rng = np.random.default_rng(7)
    base = rng.normal(size=(30, 3))
    bottom = rng.normal(size=(3, 8))
    table = rng.integers(-1, 30, size=(8, 4))
    table[0] = -1
    assert contacts.junction_energy(bottom, base, table, 2.0, 0.5) == \
        contacts.junction_energy_reference(bottom, base, table, 2.0, 0.5)
    assert contacts.junction_energy(bottom, base, np.full((8, 4), -1), 2.0, 0.5) == 0.0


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


class Cumulative(Recorder):
    """A recorder of fields that also keeps the frames' cumulative quantities."""

    def __init__(self, every):
        super().__init__(every=every, fields=True)
        self.cumulative, self.since = [], []

    def report(self, frame, final=False):
        super().report(frame, final)
        self.cumulative.append(frame.cumulative())
        self.since.append(frame.since)


class Marking(Cumulative):
    """... that marks an interval at each of its frames."""

    def marks_interval(self, step):
        return bool(self.steps) and self.steps[-1] == step


def test_interval_fields_add_up_to_the_cumulative_ones_and_start_at_each_mark():
    sim = Simulation(make_config(*ROUGH))
    rec = Marking(every=100)
    sim.run(reporters=[rec])
    assert rec.steps == [0, 100, 200, 300, 400] and rec.since == [0, 0, 100, 200, 300]
    for key in ("dissipation", "displacement"):
        total = np.cumsum([f[key] for f in rec.fields], axis=0)
        cumulative = np.array([c[key] for c in rec.cumulative])
        assert np.abs(cumulative).max() > 0
        np.testing.assert_allclose(total, cumulative, rtol=1e-12, atol=1e-15 * np.abs(total).max())


def test_a_reporter_that_does_not_mark_leaves_the_intervals_of_one_that_does_unchanged():
    alone = Marking(every=100)
    Simulation(make_config(*ROUGH)).run(reporters=[alone])
    marking, other = Marking(every=100), Recorder(every=30, fields=True)
    Simulation(make_config(*ROUGH)).run(reporters=[marking, other])
    assert other.steps[:3] == [0, 30, 60]
    assert_identical(alone, marking)


def test_without_a_mark_the_interval_fields_are_the_cumulative_ones():
    rec = Cumulative(every=100)
    Simulation(make_config(*ROUGH)).run(reporters=[rec])
    assert set(rec.since) == {0}
    for key in ("dissipation", "displacement"):
        assert np.abs(rec.fields[-1][key]).max() > 0
        np.testing.assert_array_equal(rec.fields[-1][key], rec.cumulative[-1][key])


def test_the_time_loop_is_built_per_law_family_so_a_thesis_run_compiles_no_oslo_law():
    # ``micro`` is None outside the Oslo law: a type of its own, whose branch Numba prunes
    # before typing (the cold compile then builds only the law a run uses)
    from slipsim.engine.system import KERNEL_INPUTS

    micro = KERNEL_INPUTS.index("micro")
    thesis = Simulation(make_config("slider.nx=4", "slider.ny=3", "slider.nz=2"))
    assert thesis.system.kernel_args()[micro] is None
    thesis.advance(2)
    oslo = Simulation(make_config("slider.nx=4", "slider.ny=3", "slider.nz=2", "contact.law=oslo"))
    assert type(oslo.system.kernel_args()[micro]).__name__ == "MicroLaw"
    oslo.advance(2)
    assert oslo._kernel is thesis._kernel   # the build for their thread count
    kinds = {str(sig[4 + micro]) for sig in thesis._kernel.signatures}  # after pos, vel, step0, nsteps
    assert "none" in kinds and any("MicroLaw" in k for k in kinds)
