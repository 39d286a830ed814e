"""Property: whatever configuration file and ``--set`` strings a user gives, slipsim exits 0, 2
or 3 with at most one error line and never a traceback, and every derived value it accepts
is finite (``info --json`` is strict JSON); ``load_config`` itself gives a configuration or a
one-line ConfigError.  Then named bad inputs of every section and of ``--set`` itself, each
one line naming its field, exit 2."""
from __future__ import annotations

import contextlib
import io
import json
import math
import tempfile
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slipsim import __version__
from slipsim.cli import main
from slipsim.errors import ConfigError
from slipsim.model.parameters import SimulationConfig, load_config

#: Every section.key of the configuration, plus top-level keys and some that do not exist.
KEYS = sorted(
    [f"{section}.{key}" for section, field in SimulationConfig.model_fields.items()
     if isinstance(field.annotation, type) and hasattr(field.annotation, "model_fields")
     for key in field.annotation.model_fields]
    + ["seed", "slider", "run", "material", "nosuch", "slider.nosuch", "a.b.c", ".x", ""]
)

NUMBERS = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 1, 2, 3, 10, 10**4, 10**6, 2**63 - 1, 2**63, 10**29, 10**400]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-320, 5e-324, 1e-300, 1e-30, 1e-9, 0.5, 1.0, 1e30, 1e300,
                     1e308, 1.7976931348623157e308]),
)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    return str(v)


VALUES = st.one_of(
    NUMBERS.map(_toml_value),
    st.booleans().map(_toml_value),
    st.sampled_from(['"uniform"', '"gaussian"', "gaussian", '"x"', "[1, 2]", "{steps=10}",
                     "{time=1e300}", "{nx=3, ny=3}", "{}", "", "=", "'", '"unterminated',
                     "1e400", "-1e400", "0x10", "1_000", "9" * 5000]),
    st.text(max_size=20),
)
OVERRIDES = st.lists(st.tuples(st.sampled_from(KEYS), VALUES).map(lambda kv: f"{kv[0]}={kv[1]}"),
                     max_size=6)
SECTIONS = st.dictionaries(
    st.sampled_from(KEYS[:-4]),
    st.one_of(NUMBERS.filter(lambda v: not (isinstance(v, int) and abs(v) >= 2**63)),
              st.booleans(), st.text(max_size=8)),
    max_size=6,
)


def _cli(argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def _config_file(entries: dict, directory: Path) -> Path:
    data: dict = {}
    for key, value in entries.items():
        section, _, name = key.partition(".")
        if name:
            table = data.setdefault(section, {})
            if isinstance(table, dict):
                table[name] = value
        else:
            data[section] = value
    path = directory / "config.toml"
    try:
        path.write_text(tomli_w.dumps(data))
    except (TypeError, ValueError):  # not representable in TOML: a broken file instead
        path.write_text(f"{entries!r}\n")
    return path


def _check(code: int, out: str, err: str) -> None:
    assert "Traceback" not in err
    assert code in (0, 2, 3), (code, err)
    if code:
        lines = err.strip().splitlines()
        assert lines and lines[-1].startswith("slipsim: error: "), err
        assert len(lines[-1]) < 1000, err[:2000]
        # before it only a usage line, or run's warnings and header
        assert all(line.startswith(("usage:", "warning: ", f"slipsim {__version__}: "))
                   for line in lines[:-1]), err[:2000]


def _strict_finite(text: str) -> dict:
    def refuse(name):
        raise AssertionError(f"{name} in JSON output")

    data = json.loads(text, parse_constant=refuse)
    for key, value in data.items():
        if key != "warnings":
            assert isinstance(value, (int, float)) and math.isfinite(value), (key, value)
    return data


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(base=st.sampled_from(["thesis", "onset", "FILE"]), entries=SECTIONS, overrides=OVERRIDES)
def test_info_exits_0_or_2_with_one_line_and_only_finite_derived_values(base, entries, overrides):
    with tempfile.TemporaryDirectory() as tmp:
        source = str(_config_file(entries, Path(tmp))) if base == "FILE" else base
        argv = ["info", source, "--json"]
        for o in overrides:
            argv += ["--set", o]
        code, out, err = _cli(argv)
    _check(code, out, err)
    assert code in (0, 2)
    if code == 0:
        _strict_finite(out)


#: Keys a short run may take any value of: sizes, steps and threads are kept small below.
RUN_KEYS = [k for k in KEYS if k.split(".")[0] in ("material", "damping", "contact", "piston",
                                                     "load", "base", "integrator")
            and k not in ("base.length", "base.width", "integrator.threads")]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(overrides=st.lists(st.tuples(st.sampled_from(RUN_KEYS), VALUES)
                          .map(lambda kv: f"{kv[0]}={kv[1]}"), max_size=4),
       steps=st.integers(0, 40))
def test_a_short_run_exits_0_2_or_3_with_one_line(overrides, steps):
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["run", "thesis", "--out", str(Path(tmp) / "r"), "--quiet"]
        for o in [*overrides, "slider.nx=3", "slider.ny=3", "slider.nz=2",
                  f"run.steps={steps}", "base.length=15", "base.width=7"]:
            argv += ["--set", o]
        code, out, err = _cli(argv)
    _check(code, out, err)


# ---------------------------------------------------------------- the parser alone, in process

def _one_line_config_error(call) -> None:
    """``call()`` gives a configuration or a ConfigError of one short non-empty line."""
    try:
        cfg = call()
    except ConfigError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and len(msg) < 1000, msg[:2000]
    else:
        assert isinstance(cfg, SimulationConfig)


#: ``--set`` strings of any shape: free text, and KEY=VALUE with keys and values of any text.
SET_STRINGS = st.one_of(
    st.text(max_size=30),
    st.tuples(st.one_of(st.sampled_from(KEYS), st.text(max_size=12)),
              st.sampled_from(["=", "==", " = ", ""]),
              st.one_of(VALUES, st.text(max_size=12))).map("".join),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(base=st.sampled_from([None, "thesis", "onset"]), overrides=st.lists(SET_STRINGS, max_size=5))
def test_any_set_strings_give_a_config_or_a_one_line_config_error(base, overrides):
    _one_line_config_error(lambda: load_config(base, overrides))
    # --set=VALUE: a value such as "-x" reaches the parser (argparse takes "--set -x" as a
    # usage error)
    _check(*_cli(["info", base or "thesis", *(f"--set={o}" for o in overrides)]))


#: A TOML value of any type (dates and times, nested arrays and tables too).
TOML_VALUES = st.recursive(
    st.one_of(NUMBERS.filter(lambda v: not (isinstance(v, int) and abs(v) >= 2**63)),
              st.booleans(), st.text(max_size=8), st.dates(), st.times(),
              st.datetimes(), st.sampled_from(["uniform", "oslo", "aging", "self_affine"])),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=6,
)
SECTION_NAMES = [n for n, f in SimulationConfig.model_fields.items() if n != "seed"]


def _section_keys(name: str) -> list[str]:
    return list(SimulationConfig.model_fields[name].annotation.model_fields)


#: Values near the ranges of the keys more often than not, so that documents get past the
#: first key to the cross-checks and the derived values.
KEY_VALUES = st.one_of(TOML_VALUES, st.sampled_from([0, 1, 2, 3, 10, 0.0, 0.05, 0.5, 1.0, 1e5]))


def _section(name: str):
    """A table of section ``name``: some of its keys (or an unknown one) with any values."""
    keys = _section_keys(name) + ["nosuch"] if name != "nosuch" else ["x"]
    return st.dictionaries(st.sampled_from(keys), KEY_VALUES, max_size=3)


#: A document of known sections and keys (and some unknown ones) with values of any type;
#: ``piston.schedule`` a list of segments of any content; rarely a seed.
SCHEDULES = st.lists(st.dictionaries(st.sampled_from(["duration", "velocity", "x"]),
                                     KEY_VALUES, max_size=3), max_size=3)
DOCUMENTS = st.builds(
    lambda sections, seed, schedule: {**sections, **seed, **schedule},
    st.lists(st.sampled_from(SECTION_NAMES + ["nosuch"]), unique=True, max_size=4).flatmap(
        lambda names: st.fixed_dictionaries({n: _section(n) for n in names})),
    st.one_of(st.just({}), st.just({}), st.just({}), KEY_VALUES.map(lambda v: {"seed": v})),
    st.one_of(st.just({}), SCHEDULES.map(lambda s: {"piston": {"schedule": s}})),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(document=DOCUMENTS)
def test_any_toml_document_of_known_keys_gives_a_config_or_a_one_line_config_error(document):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        try:
            path.write_text(tomli_w.dumps(document))
        except (TypeError, ValueError):  # not representable in TOML (e.g. a list of mixed types)
            path.write_text(f"{document!r}\n")
        _one_line_config_error(lambda: load_config(path))
        _check(*_cli(["info", str(path)]))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=st.one_of(st.text(max_size=80),
                      st.binary(max_size=40).map(lambda b: b.decode("latin-1"))))
def test_any_text_as_a_configuration_file_gives_a_config_or_a_one_line_config_error(text):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        _one_line_config_error(lambda: load_config(path))


# ---------------------------------------------------------------- named bad inputs

OSLO, AGING = "contact.law=oslo", "contact.law=aging"
#: (``--set`` overrides on the thesis preset, the field the error must start with); the
#: exact messages of the common ones are pinned in test_config.py.
BAD_SETS = [
    # slider
    pytest.param(["slider.ny=0"], "slider.ny", id="slider-ny-zero"),
    pytest.param(["slider.nz=1"], "slider.nz", id="slider-nz-one-layer"),
    pytest.param(["slider.nx=2.5"], "slider.nx", id="slider-nx-fraction"),
    pytest.param(["slider.drop_height=-1"], "slider.drop_height", id="slider-drop-negative"),
    pytest.param(["slider.nx=1979-05-27"], "slider.nx", id="slider-nx-a-date"),
    pytest.param(["slider={nx=0}"], "slider.nx", id="slider-table-form-bad-nx"),
    # material
    pytest.param(["material.l0=0"], "material.l0", id="material-l0-zero"),
    pytest.param(["material.density=-5"], "material.density", id="material-density-negative"),
    pytest.param(["material.particle_mass=inf"], "material.particle_mass", id="material-mass-inf"),
    pytest.param(["material.k2_ratio=11"], "material.k2_ratio", id="material-k2-ratio-above-10"),
    pytest.param(["material.youngs_modulus=[1,2]"], "material.youngs_modulus",
                 id="material-modulus-a-list"),
    pytest.param(["material.l0=0.01", "material.density=1000"], "material",
                 id="material-l0-and-density"),
    pytest.param(["material.l0=1e-300"], "material.youngs_modulus, material.particle_mass, "
                 "material.l0", id="material-l0-overflows-the-derived-values"),
    pytest.param(["material.youngs_modulus=1e300"], "run.steps / run.time, integrator.dt",
                 id="material-modulus-makes-too-many-steps"),
    # damping
    pytest.param(["damping.q=-0.1"], "damping.q", id="damping-q-negative"),
    pytest.param(["damping.q_contact=2"], "damping.q_contact", id="damping-q-contact-above-1"),
    pytest.param(['damping.q="high"'], "damping.q", id="damping-q-a-string"),
    pytest.param(["damping.eta=1"], "damping.eta", id="damping-unknown-key"),
    # base
    pytest.param(["base.kind=square"], "base.kind", id="base-unknown-kind"),
    pytest.param(["base.hurst=0.5"], "base.hurst", id="base-self-affine-key-on-lattice"),
    pytest.param(["base.kind=self_affine", "base.hurst=2"], "base.hurst", id="base-hurst-above-1"),
    pytest.param(["base.kind=self_affine", "base.short_cutoff=0.5"], "base.short_cutoff",
                 id="base-short-cutoff-below-nyquist"),
    pytest.param(["base.kind=self_affine", "base.long_cutoff=1000"], "base.long_cutoff",
                 id="base-long-cutoff-beyond-the-base"),
    pytest.param(["base.kind=incommensurate", "base.angle=60"], "base.angle",
                 id="base-angle-above-45"),
    pytest.param(["base.kind=incommensurate", "base.spacing=1e-5"], "base.length, base.width, "
                 "base.spacing", id="base-incommensurate-too-many-spacings"),
    pytest.param(["base.width=3.5"], "base.width", id="base-width-fraction"),
    pytest.param(["base.enabled=yes"], "base.enabled", id="base-enabled-not-a-bool"),
    pytest.param(["base.length=9223372036854775807"], "base.length", id="base-length-huge"),
    # contact, the thesis law, the Oslo and the aging law
    pytest.param(["contact.law=coulomb"], "contact.law", id="contact-unknown-law"),
    pytest.param(["contact.kb_ratio=0"], "contact.kb_ratio", id="contact-kb-ratio-zero"),
    pytest.param(["contact.critical_force=-1"], "contact.critical_force",
                 id="contact-critical-force-negative"),
    pytest.param(["contact.irreversible=true"], "contact.irreversible",
                 id="contact-irreversible-without-critical-force"),
    pytest.param(["contact.mu_static=0.4"], "contact.mu_static", id="contact-oslo-key-on-thesis"),
    pytest.param([OSLO, "contact.mu_dynamic=0.5"], "contact.mu_dynamic",
                 id="contact-oslo-dynamic-above-static"),
    pytest.param([OSLO, "contact.junctions_per_site=0"], "contact.junctions_per_site",
                 id="contact-oslo-no-junctions"),
    pytest.param([OSLO, "contact.threshold_spread=1"], "contact.threshold_spread",
                 id="contact-oslo-spread-one"),
    pytest.param([OSLO, "contact.reattach_time=0"], "contact.reattach_time",
                 id="contact-oslo-reattach-zero"),
    pytest.param([OSLO, "contact.kt_ratio=nan"], "contact.kt_ratio", id="contact-oslo-kt-nan"),
    pytest.param([OSLO, "contact.adhesion=1.5"], "contact.adhesion",
                 id="contact-oslo-with-adhesion"),
    pytest.param([OSLO, "base.kind=self_affine"], "contact.law", id="contact-oslo-on-rough-base"),
    pytest.param([AGING], "contact.law", id="contact-aging-without-rate-and-time"),
    pytest.param(["contact.aging_time=1"], "contact.aging_time",
                 id="contact-aging-key-on-thesis"),
    # piston, its schedule
    pytest.param(["piston.velocity=-1"], "piston.velocity", id="piston-velocity-negative"),
    pytest.param(["piston.kw_ratio=20"], "piston.kw_ratio", id="piston-kw-ratio-above-10"),
    pytest.param(["piston.gap=-1"], "piston.gap", id="piston-gap-negative"),
    pytest.param(["piston.z_min=10"], "piston.z_min", id="piston-band-above-the-slider"),
    pytest.param(["piston.z_min=2", "piston.z_max=1"], "piston.z_min, piston.z_max",
                 id="piston-band-reversed"),
    pytest.param(["piston.z_min=0.2", "piston.z_max=0.5"], "piston.z_min, piston.z_max",
                 id="piston-band-between-layers"),
    pytest.param(["piston.schedule=[]"], "piston.schedule", id="piston-schedule-empty"),
    pytest.param(["piston.schedule=3"], "piston.schedule", id="piston-schedule-a-number"),
    pytest.param(["piston.schedule=[{duration=1}]"], "piston.schedule[0].velocity",
                 id="piston-schedule-segment-without-velocity"),
    pytest.param(["piston.schedule=[{duration=1, velocity=0.1}, {duration=-1, velocity=0}]"],
                 "piston.schedule[1].duration", id="piston-schedule-negative-duration"),
    pytest.param(["piston.schedule=[{duration=1, velocity=0.1, x=1}]"], "piston.schedule[0].x",
                 id="piston-schedule-unknown-key"),
    pytest.param(['piston.schedule=[{duration=1, velocity="fast"}]'],
                 "piston.schedule[0].velocity", id="piston-schedule-velocity-a-string"),
    pytest.param(["piston.velocity=0.1", "piston.schedule=[{duration=1, velocity=0.1}]"],
                 "piston", id="piston-velocity-and-schedule"),
    # load
    pytest.param(["load.gravity=-1"], "load.gravity", id="load-gravity-negative"),
    pytest.param(["load.compression=-0.1"], "load.compression", id="load-compression-negative"),
    pytest.param(["load.normal_force=-3"], "load.normal_force", id="load-force-negative"),
    pytest.param(["load.pressure=nan"], "load.pressure", id="load-pressure-nan"),
    pytest.param(["load.normal_force=1", "load.pressure=1"], "load",
                 id="load-force-and-pressure"),
    pytest.param(["load.gravity=1", "load.compression=0.1"], "load",
                 id="load-gravity-and-compression"),
    # integrator
    pytest.param(["integrator.dt=inf"], "integrator.dt", id="integrator-dt-inf"),
    pytest.param(["integrator.dt=-1"], "integrator.dt", id="integrator-dt-negative"),
    pytest.param(["integrator.threads=0"], "integrator.threads", id="integrator-no-threads"),
    pytest.param(["integrator.threads=1.5"], "integrator.threads", id="integrator-threads-fraction"),
    pytest.param(["integrator.allow_unstable=1"], "integrator.allow_unstable",
                 id="integrator-allow-unstable-not-a-bool"),
    # run
    pytest.param(["run.steps=-1"], "run.steps", id="run-steps-negative"),
    pytest.param(["run.time=-1"], "run.time", id="run-time-negative"),
    pytest.param(["run.settle_time=-1"], "run.settle_time", id="run-settle-negative"),
    pytest.param(["run.steps=1e3"], "run.steps", id="run-steps-a-float"),
    pytest.param(["run.time=1e300"], "run.steps / run.time", id="run-time-too-many-steps"),
    pytest.param(["run.time=07:32:00"], "run.time", id="run-time-a-toml-time"),
    pytest.param(["run.steps=1", "run.time=1"], "run", id="run-steps-and-time"),
    # output
    pytest.param(["output.series_every=-1"], "output.series_every", id="output-series-negative"),
    pytest.param(["output.snapshot_every=1.5"], "output.snapshot_every",
                 id="output-snapshots-fraction"),
    pytest.param(["output.slip_trigger=0"], "output.slip_trigger", id="output-trigger-zero"),
    pytest.param(["output.slip_lookback=-2"], "output.slip_lookback", id="output-lookback-negative"),
    pytest.param(["output.field_every_slipping=2000"], "output.field_every_slipping",
                 id="output-dense-above-sparse"),
    pytest.param(["output.field_every=0", "output.field_every_slipping=5"],
                 "output.field_every_slipping", id="output-dense-without-fields"),
    pytest.param(["output.nosuch=1"], "output.nosuch", id="output-unknown-key"),
    # seed
    pytest.param(["seed=1.5"], "seed", id="seed-fraction"),
    pytest.param(["seed=18446744073709551616"], "seed", id="seed-above-2-63"),
    pytest.param(['seed="one"'], "seed", id="seed-a-string"),
    pytest.param(["seed=1979-05-27"], "seed", id="seed-a-date"),
    # --set itself
    pytest.param(["slider.nx"], "--set", id="set-without-equals"),
    pytest.param(["=3"], "--set", id="set-without-key"),
    pytest.param(["slider.=3"], "--set", id="set-empty-key-part"),
    pytest.param(["a.b.c=1"], "--set", id="set-three-part-key"),
    pytest.param(["slider..nx=1"], "--set", id="set-double-dot"),
    pytest.param(["slider.n\nx=1"], "slider.n\\nx: unknown key", id="set-key-with-a-line-break"),
    pytest.param(["slider.nx="], "slider.nx", id="set-empty-value"),
    pytest.param(["slider.nx==3"], "slider.nx", id="set-double-equals"),
    pytest.param(["nosuch.key=1"], "nosuch", id="set-unknown-section"),
    pytest.param(["run=3", "run.steps=1"], "--set run.steps=1", id="set-into-a-non-table"),
    pytest.param(["slider=[1]"], "slider", id="set-a-section-to-a-list"),
]


@pytest.mark.parametrize("overrides, field", BAD_SETS)
def test_each_named_bad_input_is_one_line_naming_its_field_with_exit_2(overrides, field, capsys):
    assert main(["info", "thesis", *(f"--set={o}" for o in overrides)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith(f"slipsim: error: {field}"), captured.err


#: (a configuration file's text, the field its error must start with).
BAD_FILES = [
    pytest.param("[[slider]]\nnx = 3\n", "slider", id="file-slider-an-array-of-tables"),
    pytest.param("[piston.schedule]\nduration = 1\nvelocity = 1\n", "piston.schedule",
                 id="file-schedule-a-single-table"),
    pytest.param("[piston]\nschedule = [{duration = 1, velocity = 0.1}, 3]\n",
                 "piston.schedule[1]", id="file-schedule-item-a-number"),
    pytest.param("[slider.sub]\nx = 1\n", "slider.sub", id="file-unknown-subsection"),
    pytest.param("[run]\nsteps = [1, 2]\n", "run.steps", id="file-steps-a-list"),
    pytest.param("[contact]\nlaw = ['oslo']\n", "contact.law", id="file-law-a-list"),
    pytest.param("[slider]\nnx = 1e400\n", "slider.nx", id="file-nx-overflowing-float"),
    pytest.param('"a\\nb" = 1\n', "a\\nb: unknown key", id="file-key-with-a-line-break"),
]


@pytest.mark.parametrize("text, field", BAD_FILES)
def test_each_named_bad_file_is_one_line_naming_its_field_with_exit_2(text, field, tmp_path,
                                                                     capsys):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["info", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith(f"slipsim: error: {field}"), captured.err
