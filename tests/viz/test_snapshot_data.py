"""Per-particle snapshot data: force, junction counts, classes (what the VTK export shows)."""
from __future__ import annotations

import numpy as np

from slipsim.viz.data import particle_class, particle_field


def test_particle_forces_sum_to_the_total_force_on_the_slider(run):
    # internal spring and damping forces cancel pairwise, so Σ_i F_i is the external force
    snaps, series = run.snapshots, run.series.set_index(time="step")
    total = series.total_force.sel(time=snaps.step.values).values
    summed = snaps.force.values.sum(axis=1)
    scale = run.derived["weight"]
    np.testing.assert_allclose(summed, total, rtol=0, atol=1e-9 * scale)
    assert np.abs(snaps.force.values).max() > 1e-3 * scale  # particles do feel forces


def test_particle_contacts_are_the_bottom_layer_junctions(run):
    snaps = run.snapshots
    counts = snaps.contacts.values
    nx, ny, _ = run.shape
    assert np.all(counts[:, nx * ny:] == 0)
    fields = run.fields.set_index(time="step")
    bottom = fields.contacts.sel(time=snaps.step.values).values.reshape(len(counts), -1)
    np.testing.assert_array_equal(counts[:, :nx * ny], bottom)
    assert counts.sum() > 0


def test_particle_classes_partition_the_lattice():
    nx, ny, nz = 6, 4, 3
    c = particle_class(nx, ny, nz)
    assert np.count_nonzero(c == 0) == nx * ny                       # bottom layer
    assert np.count_nonzero(c == 1) == ny * (nz - 1)                 # trailing face above it
    assert np.count_nonzero(c == 3) == (nx - 2) * (ny - 2) * (nz - 2)  # interior
    assert c.size == nx * ny * nz and set(np.unique(c)) == {0, 1, 2, 3}
    assert c[0 + nx * 1 + nx * ny * 1] == 1 and c[(nx - 1) + nx * ny * 2] == 2


def test_displacement_field_is_zero_at_the_first_snapshot_and_grows(run):
    u = particle_field(run, "displacement")
    assert np.all(u[0] == 0)
    pos = run.snapshots.position.values
    np.testing.assert_allclose(u[-1], np.linalg.norm(pos[-1] - pos[0], axis=1))
    assert u[-1].max() > 0
