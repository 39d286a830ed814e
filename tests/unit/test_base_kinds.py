"""The kinds of base (base.kind): their configuration, geometry, placement of the slider, and
the junction search on them (the compiled kernel against its NumPy twin)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers import make_config
from slipsim.cli import main
from slipsim.engine.simulation import Simulation
from slipsim.engine.system import junction_capacity
from slipsim.errors import ConfigError
from slipsim.model.base import base_of, grid_count, highest_near, self_affine_heights
from slipsim.model.derived import derive
from slipsim.model.parameters import config_to_toml, load_config, validate_config
from test_engine import assert_kernel_step_equals_numpy_twin

SELF_AFFINE = ("base.kind=self_affine",)
ROTATED = ("base.kind=incommensurate", "base.spacing=1.0", "base.angle=17")
GOLDEN = ("base.kind=incommensurate",)


def base_and_config(*overrides, seed=0):
    cfg = make_config("slider.nx=8", "slider.ny=6", *overrides)
    d = derive(cfg)
    return base_of(cfg.base, d.l0, np.random.default_rng(seed)) / d.l0, cfg, d


# ---------------------------------------------------------------- configuration


def test_lattice_is_the_default_kind_and_keeps_its_keys_and_counts():
    cfg = make_config()
    b, d = cfg.base, derive(cfg)
    assert (b.kind, b.roughness, b.distribution) == ("lattice", 0.05, "uniform")
    assert (b.spacing, b.hurst, b.rms_height, b.angle) == (None,) * 4
    assert (d.base_nx, d.base_ny, d.n_base) == (50, 14, 700)


def test_self_affine_defaults_follow_the_spacing_and_the_base():
    b = make_config(*SELF_AFFINE, "base.spacing=0.5").base
    assert (b.hurst, b.rms_height, b.spacing) == (0.8, 0.3, 0.5)
    assert (b.short_cutoff, b.long_cutoff) == (1.0, 14.0)      # 2·spacing, min(length, width)
    assert b.roughness is None and b.distribution is None


@pytest.mark.parametrize("kind", [SELF_AFFINE, ROTATED, GOLDEN])
def test_a_resolved_base_of_any_kind_loads_back_equal(kind):
    import tomllib

    cfg = make_config(*kind)
    assert validate_config(tomllib.loads(config_to_toml(cfg))) == cfg


def test_setting_the_kind_drops_the_files_keys_of_other_kinds_but_not_the_overrides():
    cfg = load_config("thesis", ["base.kind=self_affine"])      # thesis gives base.roughness
    assert cfg.base.kind == "self_affine" and cfg.base.roughness is None
    assert load_config("thesis", ["base.kind=incommensurate"]).base.roughness == 0.075
    with pytest.raises(ConfigError, match="base.roughness: used only by"):
        load_config("thesis", ["base.roughness=0.1", "base.kind=self_affine"])


@pytest.mark.parametrize("overrides, expected", [
    (["base.kind=selfaffine"],
     "base.kind: must be one of 'lattice', 'self_affine' or 'incommensurate' (got 'selfaffine')"),
    (["base.hurst=0.5"],
     "base.hurst: used only by base.kind = 'self_affine' (got base.kind = 'lattice')"),
    (["base.kind=self_affine", "base.roughness=0.1"],
     "base.roughness: used only by base.kind = 'lattice' or 'incommensurate' "
     "(got base.kind = 'self_affine')"),
    (["base.kind=incommensurate", "base.rms_height=1"],
     "base.rms_height: used only by base.kind = 'self_affine' (got base.kind = 'incommensurate')"),
    (["base.spacing=2"],
     "base.spacing: used only by base.kind = 'self_affine' or 'incommensurate' "
     "(got base.kind = 'lattice')"),
    (["base.kind=self_affine", "base.angle=3"],
     "base.angle: used only by base.kind = 'incommensurate' (got base.kind = 'self_affine')"),
    ([*SELF_AFFINE, "base.hurst=1.2"], "base.hurst: must be in [0, 1] (got 1.2)"),
    ([*SELF_AFFINE, "base.hurst=-0.1"], "base.hurst: must be in [0, 1] (got -0.1)"),
    ([*SELF_AFFINE, "base.spacing=0"], "base.spacing: must be > 0 (got 0)"),
    (["base.kind=incommensurate", "base.spacing=-1"], "base.spacing: must be > 0 (got -1)"),
    ([*SELF_AFFINE, "base.rms_height=0"], "base.rms_height: must be > 0 (got 0)"),
    ([*SELF_AFFINE, "base.short_cutoff=8", "base.long_cutoff=4"],
     "base.short_cutoff: must be < base.long_cutoff = 4 (got 8)"),
    ([*SELF_AFFINE, "base.long_cutoff=20"],
     "base.long_cutoff: must be ≤ the base's extent min(base.length, base.width) = 14 (got 20)"),
    ([*SELF_AFFINE, "base.short_cutoff=1"],
     "base.short_cutoff: must be ≥ 2·base.spacing = 2, the grid's shortest wavelength (got 1)"),
    (["base.kind=incommensurate", "base.angle=60"], "base.angle: must be in [-45, 45] (got 60)"),
    (["base.kind=[1, 2]"],
     "base.kind: must be one of 'lattice', 'self_affine' or 'incommensurate' (got [1, 2])"),
    (["base.kind={steps=1}", "base.hurst=1"],
     "base.kind: must be one of 'lattice', 'self_affine' or 'incommensurate' (got a table)"),
])
def test_bad_base_keys_are_refused_naming_the_key_and_what_is_allowed(overrides, expected):
    with pytest.raises(ConfigError) as info:
        load_config(None, overrides)
    assert str(info.value) == expected


def test_cli_refuses_a_mistyped_kind_with_exit_2_and_one_line(capsys):
    assert main(["info", "thesis", "--set", "base.kind=selfaffine"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("slipsim: error: base.kind: must be one of")
    assert main(["info", "thesis", "--set", "base.kind=self_affine", "--set", "base.hurst=2"]) == 2
    assert "base.hurst: must be in [0, 1]" in capsys.readouterr().err


def test_the_self_affine_example_is_the_thesis_preset_on_the_default_self_affine_base():
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "self_affine.toml"
    assert load_config(example) == load_config("thesis", ["base.kind=self_affine"])


# ---------------------------------------------------------------- geometry


def test_self_affine_heights_are_reproducible_from_the_seed_and_periodic():
    def heights(seed):
        return self_affine_heights(64, 48, 1.0, 0.8, 0.5, 2.0, 48.0, np.random.default_rng(seed))
    h = heights(3)
    np.testing.assert_array_equal(h, heights(3))
    assert not np.allclose(h, heights(4))
    # periodic: across the wrap-around the surface steps no more than between neighbours
    # inside (a crop of a larger surface steps by ~ its rms there)
    for axis in (0, 1):
        inner = np.abs(np.diff(h, axis=axis)).max()
        wrap = np.abs(np.take(h, 0, axis=axis) - np.take(h, -1, axis=axis)).max()
        assert wrap <= inner
    crop = self_affine_heights(128, 96, 1.0, 0.8, 0.5, 2.0, 96.0,
                               np.random.default_rng(3))[:48, :64]
    assert np.abs(crop[:, 0] - crop[:, -1]).max() > np.abs(np.diff(crop, axis=1)).max()


def test_a_run_draws_its_self_affine_base_from_its_seed():
    a = Simulation(make_config(*SELF_AFFINE, "seed=5")).system.base.position
    b = Simulation(make_config(*SELF_AFFINE, "seed=5")).system.base.position
    c = Simulation(make_config(*SELF_AFFINE, "seed=6")).system.base.position
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("overrides", [
    (*SELF_AFFINE, "base.spacing=0.7"), (*SELF_AFFINE, "base.spacing=1.3"),
    (*SELF_AFFINE, "base.length=41", "base.width=9", "base.spacing=1.25"),
    GOLDEN, ROTATED, ("base.kind=incommensurate", "base.angle=-30", "base.spacing=0.9"),
    ("base.kind=incommensurate", "base.angle=45", "base.length=40", "base.width=7"),
])
def test_derived_counts_the_base_particles_exactly_and_they_cover_the_rectangle(overrides):
    base, cfg, d = base_and_config(*overrides, "base.roughness=0"
                                   if "incommensurate" in overrides[0] else "seed=0")
    L, W = cfg.base.length, cfg.base.width
    assert len(base) == d.n_base
    if cfg.base.kind == "self_affine":
        assert (d.base_nx, d.base_ny) == (grid_count(L, cfg.base.spacing),
                                          grid_count(W, cfg.base.spacing))
        assert d.n_base == d.base_nx * d.base_ny
    tiny = 1e-9
    assert base[:, 0].min() >= -tiny and base[:, 0].max() < L
    assert base[:, 1].min() >= -tiny and base[:, 1].max() < W
    # covered: every point a spacing or more inside the rectangle is within half a cell's
    # diagonal of a site
    s = cfg.base.spacing
    probes = np.random.default_rng(1).uniform([s, s], [L - s, W - s], size=(300, 2))
    gap = np.sqrt(((probes[:, None, :] - base[None, :, :2]) ** 2).sum(axis=2)).min(axis=1)
    assert gap.max() <= s / math.sqrt(2) + tiny


def test_incommensurate_lattice_has_its_spacing_and_angle():
    base, cfg, _ = base_and_config("base.kind=incommensurate", "base.angle=17",
                                   "base.spacing=1.618", "base.roughness=0")
    d = base[None, :, :2] - base[:, None, :2]
    r = np.sqrt((d ** 2).sum(axis=2))
    np.fill_diagonal(r, np.inf)
    np.testing.assert_allclose(r.min(axis=1), 1.618, rtol=1e-12)
    i, j = np.nonzero(np.isclose(r, 1.618, rtol=1e-12))
    angles = np.degrees(np.arctan2(d[i, j, 1], d[i, j, 0])) % 90
    np.testing.assert_allclose(angles, 17.0, atol=1e-9)


def test_incommensurate_base_is_jittered_as_the_lattice():
    base, _, d = base_and_config("base.kind=incommensurate", "base.roughness=0.1")
    flat, _, _ = base_and_config("base.kind=incommensurate", "base.roughness=0")
    jitter = base - flat
    assert np.abs(jitter).max() <= 0.1 and jitter.std() == pytest.approx(0.1 / math.sqrt(3),
                                                                        rel=0.1)


# ---------------------------------------------------------------- the slider over the base


@pytest.mark.parametrize("overrides", [(*SELF_AFFINE, "base.rms_height=2"), ROTATED, GOLDEN])
def test_slider_starts_just_above_the_base_under_it_and_nothing_inside_it(overrides):
    sim = Simulation(make_config("slider.nx=8", "slider.ny=6", *overrides))
    s, l0 = sim.system, sim.derived.l0
    base = s.base.position
    bottom = s.initial_positions[:48]
    x0, y0 = bottom[:, 0].min(), bottom[:, 1].min()
    top = highest_near(base, x0, bottom[:, 0].max(), y0, bottom[:, 1].max(), l0)
    np.testing.assert_allclose(bottom[:, 2], top + l0, rtol=1e-15)
    gaps = np.sqrt(((bottom[:, None, :] - base[None, :, :]) ** 2).sum(axis=2))
    assert gaps.min() >= l0 * (1 - 1e-12)                  # no junction starts compressed
    assert gaps.min() < math.sqrt(2) * l0                   # its highest site is near one
    assert s.box.z_lo == pytest.approx(base[:, 2].min() - 2 * l0, rel=1e-15)
    sim.advance(1)
    assert s.contacts.count.sum() == 0


def test_lattice_base_keeps_the_slider_at_l0_and_the_domain_at_minus_2_l0():
    sim = Simulation(make_config("slider.nx=6", "slider.ny=5", "slider.drop_height=1e-4"))
    l0 = sim.derived.l0
    assert np.all(sim.system.initial_positions[:30, 2] == l0 + 1e-4)
    assert sim.system.box.z_lo == -2.0 * l0


@pytest.mark.parametrize("spacing", [0.5, 0.8, 1.0, 1.618, 2.5])
@pytest.mark.parametrize("adhesion", [1.0, 1.5, 3.0])
def test_junction_capacity_holds_every_base_particle_within_reach(spacing, adhesion):
    base, _, _ = base_and_config("base.kind=incommensurate", f"base.spacing={spacing}",
                                 "base.angle=10", "base.roughness=0.5", "base.length=40",
                                 "base.width=16")
    rng = np.random.default_rng(2)
    probes = rng.uniform([adhesion + 2, adhesion + 2], [38 - adhesion, 14 - adhesion],
                         size=(4000, 2))
    d2 = ((probes[:, None, :] - base[None, :, :2]) ** 2).sum(axis=2)
    most = (d2 <= adhesion ** 2).sum(axis=1).max()          # in x-y: z only takes some away
    assert most <= junction_capacity(adhesion, spacing)
    assert junction_capacity(adhesion, 1.0) == int(math.pi * (adhesion + 1) ** 2) + 8


# ---------------------------------------------------------------- junctions on the kinds

TALL = ("slider.nx=6", "slider.ny=5", "slider.nz=3", "base.kind=self_affine",
        "base.rms_height=1.5", "base.hurst=0.5", "load.gravity=2e4", "damping.q=0.2",
        "piston.velocity=1.0", "run.settle_time=0")
TILTED = ("slider.nx=6", "slider.ny=5", "slider.nz=3", "base.kind=incommensurate",
          "base.spacing=0.8", "base.angle=23", "base.roughness=0.1", "load.gravity=2e4",
          "damping.q=0.2", "piston.velocity=1.0", "run.settle_time=0")


@pytest.mark.parametrize("overrides", [TALL, TILTED], ids=["tall-self-affine", "rotated"])
def test_compiled_junctions_equal_numpy_twin_on_the_other_kinds(overrides):
    sim = Simulation(make_config(*overrides, source="thesis"))
    z = sim.system.base.position[:, 2] / sim.derived.l0
    if "base.kind=self_affine" in overrides:
        assert z.max() - z.min() > 4                          # heights span several l0
    checked = 0
    for _ in range(6):
        sim.advance(150)
        k, _ = assert_kernel_step_equals_numpy_twin(sim)
        checked += int(k["contact_count"].sum() > 0)
    assert checked >= 4


@pytest.mark.parametrize("overrides", [TALL, TILTED], ids=["tall-self-affine", "rotated"])
def test_skipping_the_search_is_exact_on_the_other_kinds(overrides):
    cfg = make_config(*overrides, source="thesis")
    skipping, searching = Simulation(cfg), Simulation(cfg)
    skipping.advance(1200)
    for _ in range(1200):
        searching.system.contacts.search[:, 3] = -1.0      # forget every promise
        searching.advance(1)
    assert (skipping.system.contacts.search[:, 3] > 0).mean() > 0.3   # the skip was in use
    assert skipping.system.contacts.count.sum() > 0
    a, b = skipping.system.state_arrays(), searching.system.state_arrays()
    for name in ("pos", "vel", "table.base", "contacts.force", "totals.acc"):
        assert np.array_equal(a[name], b[name]), name


def test_a_base_spacing_past_sqrt2_is_warned_about_as_a_base_a_particle_can_sink_into():
    from slipsim.model.derived import calibration_warnings, derive

    def spacing_warnings(spacing):
        cfg = load_config("thesis", ["base.kind='incommensurate'", f"base.spacing={spacing}"])
        return [w for w in calibration_warnings(cfg, derive(cfg)) if w.startswith("base.spacing")]

    # over the middle of four sites s apart a particle is s/√2 away: beyond l0 when s > √2
    assert spacing_warnings(1.42) and "1 l0 from each" in spacing_warnings(1.42)[0]
    assert spacing_warnings(1.41) == []
