"""Geometry of the slider lattice and of the rough base (thesis §4.2–4.4, §5.2)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from slipsim.engine.system import neighbour_mask
from slipsim.model.base import CellGrid, make_base
from slipsim.model.lattice import (
    NN_OFFSETS,
    NNN_OFFSETS,
    bond_list,
    lattice_indices,
    neighbour_counts,
    slider_positions,
    trailing_face,
)


def expected_counts(nx, ny, nz):
    """Neighbours from geometry: a_c directions open along axis c (1 on a face, 2 inside);
    NN = Σ a_c, NNN (face diagonals) = Σ_{c<c'} a_c a_c'."""
    ijk = lattice_indices(nx, ny, nz)
    a = np.stack([(ijk[:, c] > 0).astype(int) + (ijk[:, c] < n - 1)
                  for c, n in enumerate((nx, ny, nz))], axis=1)
    nn = a.sum(axis=1)
    nnn = a[:, 0] * a[:, 1] + a[:, 0] * a[:, 2] + a[:, 1] * a[:, 2]
    return nn, nnn


def test_interior_particle_has_18_neighbours_and_corner_6():
    nx, ny, nz = 5, 4, 3
    nn, nnn = neighbour_counts(nx, ny, nz)
    idx = lambda ix, iy, iz: ix + nx * (iy + ny * iz)  # noqa: E731
    assert (nn[idx(2, 2, 1)], nnn[idx(2, 2, 1)]) == (6, 12)        # interior: 18
    for corner in (idx(0, 0, 0), idx(4, 3, 2), idx(0, 3, 0), idx(4, 0, 2)):
        assert (nn[corner], nnn[corner]) == (3, 3)                 # corner: 6 (not 5)
    assert nn[idx(2, 0, 0)] + nnn[idx(2, 0, 0)] == 4 + 5           # edge: 9
    assert nn[idx(2, 2, 0)] + nnn[idx(2, 2, 0)] == 5 + 8           # face: 13


@pytest.mark.parametrize("shape", [(2, 2, 2), (10, 10, 4), (7, 3, 5)])
def test_neighbour_counts_match_geometry_for_every_particle(shape):
    nn, nnn = neighbour_counts(*shape)
    enn, ennn = expected_counts(*shape)
    np.testing.assert_array_equal(nn, enn)
    np.testing.assert_array_equal(nnn, ennn)


@pytest.mark.parametrize("shape", [(2, 2, 2), (10, 10, 4), (7, 3, 5)])
def test_kernel_neighbour_mask_agrees_with_bond_list(shape):
    offsets = np.array(NN_OFFSETS + NNN_OFFSETS)
    mask = neighbour_mask(*shape, offsets)
    bits = (mask[:, None] >> np.arange(18)) & 1
    nn, nnn = neighbour_counts(*shape)
    np.testing.assert_array_equal(bits[:, :6].sum(axis=1), nn)
    np.testing.assert_array_equal(bits[:, 6:].sum(axis=1), nnn)


def test_bonds_have_lengths_l0_and_sqrt2_l0():
    l0 = 7.5e-3
    pos = slider_positions(6, 5, 4, l0, origin=(l0, 2 * l0, l0))
    i, j, nearest = bond_list(6, 5, 4)
    r = np.linalg.norm(pos[j] - pos[i], axis=1)
    np.testing.assert_allclose(r[nearest], l0, rtol=1e-12)
    np.testing.assert_allclose(r[~nearest], math.sqrt(2) * l0, rtol=1e-12)
    # no body diagonals, every pair once
    n_nn = 5 * 5 * 4 + 6 * 4 * 4 + 6 * 5 * 3
    n_nnn = 2 * (5 * 4 * 4 + 5 * 5 * 3 + 6 * 4 * 3)
    assert nearest.sum() == n_nn and (~nearest).sum() == n_nnn
    assert len(set(zip(np.minimum(i, j), np.maximum(i, j)))) == len(i)


def test_particle_index_is_ix_plus_nx_iy_plus_nx_ny_iz():
    pos = slider_positions(4, 3, 2, 1.0)
    ix, iy, iz = 3, 1, 1
    np.testing.assert_array_equal(pos[ix + 4 * iy + 12 * iz], [3.0, 1.0, 1.0])


def test_trailing_face_is_the_minimum_x_column():
    pos = slider_positions(5, 4, 3, 1e-3)
    face = trailing_face(pos, 1e-3)
    assert face.sum() == 4 * 3
    assert np.all(lattice_indices(5, 4, 3)[face, 0] == 0)


def test_base_grid_has_requested_size_and_spacing():
    rng = np.random.default_rng(0)
    base = make_base(50, 14, 2e-3, 0.0, "uniform", rng)
    assert base.shape == (700, 3)
    np.testing.assert_allclose(base[1] - base[0], [2e-3, 0, 0])
    np.testing.assert_allclose(base[50] - base[0], [0, 2e-3, 0])


def test_uniform_roughness_has_the_moments_of_uniform_on_minus_a_a():
    l0, a = 1e-3, 0.08
    base = make_base(200, 200, l0, a, "uniform", np.random.default_rng(1))
    nominal = make_base(200, 200, l0, 0.0, "uniform", np.random.default_rng(1))
    jitter = (base - nominal) / l0
    n = jitter.size
    sigma = a / math.sqrt(3)                     # std of U(-a, a)
    assert abs(jitter.mean()) < 5 * sigma / math.sqrt(n)
    # the sample std of n uniform draws has relative error ~ 0.9/sqrt(n) (kurtosis 1.8)
    assert jitter.std() == pytest.approx(sigma, rel=5 * 0.9 / math.sqrt(n))
    assert np.abs(jitter).max() <= a


def test_gaussian_roughness_has_standard_deviation_a():
    l0, a = 1e-3, 0.05
    base = make_base(200, 200, l0, a, "gaussian", np.random.default_rng(2))
    nominal = make_base(200, 200, l0, 0.0, "gaussian", np.random.default_rng(2))
    jitter = (base - nominal) / l0
    n = jitter.size
    assert jitter.std() == pytest.approx(a, rel=5 / math.sqrt(2 * n))


def test_same_seed_same_base_other_seed_other_base():
    def base(seed):
        return make_base(20, 10, 1e-3, 0.05, "uniform", np.random.default_rng(seed))
    np.testing.assert_array_equal(base(7), base(7))
    assert not np.array_equal(base(7), base(8))


def test_cell_grid_lists_every_base_particle_once_in_its_cell():
    base = make_base(30, 12, 1e-3, 0.1, "gaussian", np.random.default_rng(3))
    grid = CellGrid(base, 1e-3)
    assert sorted(grid.items.tolist()) == list(range(len(base)))
    for c in range(grid.ncx * grid.ncy):
        members = grid.items[grid.start[c]:grid.start[c + 1]]
        cx = np.floor((base[members, 0] - grid.origin[0]) / grid.cell)
        cy = np.floor((base[members, 1] - grid.origin[1]) / grid.cell)
        assert np.all(cx + grid.ncx * cy == c)
