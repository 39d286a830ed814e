"""The derived lattice constants against what the lattice's own equations of motion give.

Instead of retyping derive()'s formulas, each constant is measured on the discrete
model it describes: the wave speeds and the highest frequency from the dynamical matrix
of the 18-neighbour cubic lattice (built from model/lattice.py's bond vectors), the
damping ratio from the two-body spring-damper, the stability limit from the damped
leapfrog's amplification matrix.
"""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from slipsim.model.derived import derive
from slipsim.model.lattice import NN_OFFSETS, NNN_OFFSETS
from slipsim.model.parameters import load_config

THESIS = derive(load_config("thesis"))


def dynamical_matrix(k, d) -> np.ndarray:
    """D(k) = Σ_bonds k_b (1 − cos k·r) r̂ r̂ᵀ / m0 of central springs (ω² its eigenvalues)."""
    out = np.zeros((3, 3))
    for offsets, kb in ((NN_OFFSETS, d.k1), (NNN_OFFSETS, d.k2)):
        for o in offsets:
            r = np.asarray(o, dtype=float) * d.l0
            u = r / np.linalg.norm(r)
            out += kb * (1.0 - math.cos(float(np.dot(k, r)))) * np.outer(u, u)
    return out / d.m0


def test_long_wave_speeds_are_c_L_and_c_T():
    # along [100] at k → 0: one longitudinal and two transverse acoustic branches
    k = 1e-4 / THESIS.l0
    w = np.sqrt(np.linalg.eigvalsh(dynamical_matrix(np.array([k, 0.0, 0.0]), THESIS)))
    assert w[2] / k == pytest.approx(THESIS.c_L, rel=1e-7)
    assert w[0] / k == pytest.approx(THESIS.c_T, rel=1e-7)
    assert w[1] / k == pytest.approx(THESIS.c_T, rel=1e-7)


def test_omega_max_is_the_highest_frequency_of_the_brillouin_zone():
    # a grid over [0, π/l0]³ (the zone is symmetric) that contains the zone's corners
    ks = np.linspace(0.0, math.pi / THESIS.l0, 9)
    top = max(np.linalg.eigvalsh(dynamical_matrix(np.array(k), THESIS))[-1]
              for k in itertools.product(ks, ks, ks))
    assert math.sqrt(top) == pytest.approx(THESIS.omega_max, rel=1e-12)


def test_tau_is_one_over_the_frequency_of_a_particle_on_one_spring_k1():
    # m0 ẍ = −k1 x: one eigenvalue pair ±i/τ of the first-order system
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-THESIS.k1 / THESIS.m0, 0.0]]))
    assert abs(lam[0].imag) == pytest.approx(1.0 / THESIS.tau, rel=1e-12)
    assert THESIS.dt == pytest.approx(THESIS.tau / 5, rel=1e-12)   # §6.3: about 30 steps a period


@pytest.mark.parametrize("k_name, eta_name", [("k1", "eta1"), ("k2", "eta2"),
                                              ("kb", "eta_contact")])
def test_every_damper_gives_its_spring_the_damping_ratio_q(k_name, eta_name):
    # two particles m0 joined by spring k and damper η: the relative coordinate (reduced
    # mass m0/2) is an oscillator whose damping ratio −Re λ/|λ| must be q = 0.1
    d = THESIS
    k, eta, mu = getattr(d, k_name), getattr(d, eta_name), d.m0 / 2
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-k / mu, -eta / mu]]))
    assert -lam[0].real / abs(lam[0]) == pytest.approx(0.1, rel=1e-10)


def _leapfrog_growth(omega: float, gamma: float, dt: float) -> float:
    """Spectral radius of one step of the engine's leapfrog on ẍ = −ω² x − γ v(t − dt/2)."""
    # (x, v_half) -> v' = v − dt (ω² x + γ v), x' = x + dt v'
    a = np.array([[1.0 - dt * dt * omega * omega, dt * (1.0 - gamma * dt)],
                  [-dt * omega * omega, 1.0 - gamma * dt]])
    return float(np.abs(np.linalg.eigvals(a)).max())


def test_dt_stable_is_where_the_fastest_damped_mode_starts_to_grow():
    d = THESIS
    # the stiffest mode: ω_max plus up to four junction springs, with the fastest damping
    omega = math.sqrt(d.omega_max**2 + 4 * d.kb / d.m0)
    assert _leapfrog_growth(omega, d.gamma_max, 0.999 * d.dt_stable) <= 1.0 + 1e-12
    assert _leapfrog_growth(omega, d.gamma_max, 1.001 * d.dt_stable) > 1.0 + 1e-6


def test_gravity_max_compresses_a_column_on_one_junction_by_a_tenth_of_l0():
    # eqs. 6.4-6.5: nz particles of weight m0 g' on one junction spring kb
    cfg = load_config("thesis", [f"load.gravity={THESIS.gravity_max!r}"])
    d = derive(cfg)
    assert d.nz * d.m0 * d.g / d.kb == pytest.approx(0.1 * d.l0, rel=1e-12)
    assert d.compression == pytest.approx(0.1, rel=1e-12)
