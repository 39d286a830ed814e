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
