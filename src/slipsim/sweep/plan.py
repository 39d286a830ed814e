"""The sweep file and its members: what to run, each member's id, seed and configuration.

A sweep file (TOML) names a base configuration, fixed overrides ``[set]``, a ``[grid]``
(every combination of its lists) and/or a ``[zip]`` (lists taken together; grid × zip when
both), ``replicas`` per point and the sweep's ``seed``.  :func:`plan_sweep` reads and
validates it once, every member's configuration included, so a sweep that cannot plan
fails before anything runs.

Seeds: replica ``r`` of every point gets the ``r``-th child of
``numpy.random.SeedSequence(seed)`` as the configuration's ``seed``.  Every point of one
replica so has the same roughness (common random numbers: the difference between two
points is the parameters', not the roughness's), and adding points or replicas never
changes an existing member's seed, configuration or id.

A member's id is the first 16 hex digits of the SHA-256 of its resolved configuration
(``config_to_dict``, JSON with sorted keys) without ``integrator.threads``, an execution
setting: members always run on one Numba thread.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import tomli_w

from slipsim.errors import ConfigError
from slipsim.model.derived import INT_MAX
from slipsim.model.parameters import PRESETS, SimulationConfig, config_to_dict, load_config

__all__ = ["Member", "Sweep", "make_member", "member_id", "plan_sweep", "replica_seed"]

#: The top-level keys of a sweep file.
KEYS = ("base", "seed", "replicas", "set", "grid", "zip")
#: Keys a sweep sets itself: the seed (from the sweep's seed and the replica), the threads.
RESERVED = {"seed": "set by the sweep's seed and its replicas",
            "integrator.threads": "members always run on one Numba thread"}


@dataclass(frozen=True)
class Member:
    """One run of a sweep: its configuration (validated, one thread), where it comes from
    (``base`` + ``overrides``), its swept values ``point``, ``replica`` and ``seed``."""

    id: str
    base: str
    overrides: tuple[str, ...]
    config: SimulationConfig
    label: str | None = None
    point: dict[str, Any] = field(default_factory=dict)
    replica: int = 0
    seed: int = 0


@dataclass(frozen=True)
class Sweep:
    """A planned sweep: its members and what the manifest records of it."""

    members: tuple[Member, ...]
    base: str
    seed: int | None = None
    replicas: int = 1
    swept: tuple[str, ...] = ()
    text: str = ""


def member_id(cfg: SimulationConfig) -> str:
    """16 hex digits of the SHA-256 of the resolved configuration, threads excluded."""
    data = config_to_dict(cfg)
    data.get("integrator", {}).pop("threads", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def make_member(base: str | Path, overrides: Sequence[str] = (), label: str | None = None, *,
                point: dict | None = None, replica: int = 0, seed: int | None = None) -> Member:
    """The member ``base`` (a preset name or a TOML path) with ``overrides`` (``--set``
    strings), run on one thread; ``seed`` (if given) replaces the configuration's.  Raises
    the configuration's one-line ConfigError."""
    extra = ([f"seed={seed}"] if seed is not None else []) + ["integrator.threads=1"]
    cfg = load_config(base, [*overrides, *extra])
    return Member(member_id(cfg), str(base), tuple(overrides), cfg, label, dict(point or {}),
                  replica, cfg.seed)


def replica_seed(seed: int, replica: int) -> int:
    """The configuration seed of ``replica``: its child of ``SeedSequence(seed)``, 63 bits
    (the configuration's seed is in [0, 2**63 - 1])."""
    import numpy as np

    child = np.random.SeedSequence(seed).spawn(replica + 1)[replica]
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))


def toml_value(value: Any) -> str:
    """``value`` in TOML syntax on one line, as ``--set`` reads it."""
    text = tomli_w.dumps({"v": value}).strip()
    if not text.startswith("v = "):  # a table: the --set table form {a = 1}
        raise ConfigError(f"value {value!r}: must be a TOML value, not a table")
    return " ".join(line.strip() for line in text[4:].splitlines())


def _fail(where: str, message: str):
    raise ConfigError(f"{where}: {message}")


def _read(path: Path) -> tuple[str, dict]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        _fail(str(path), "no such sweep file")
    except (OSError, UnicodeDecodeError) as exc:
        _fail(str(path), f"cannot read the sweep file: {getattr(exc, 'strerror', None) or exc}")
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        _fail(str(path), f"invalid TOML: {exc}")


def _int(where: str, data: dict, key: str, lo: int, hi: int, default: int | None) -> int:
    v = data.get(key, default)
    if v is None:
        _fail(where, f"{key}: required, an integer in [{lo}, {hi}]")
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        _fail(where, f"{key}: must be an integer in [{lo}, {hi}] (got {v!r})")
    return v


def _table(where: str, data: dict, name: str) -> dict:
    table = data.get(name, {})
    if not isinstance(table, dict):
        _fail(where, f"[{name}]: must be a table of \"section.key\" = value (got {table!r})")
    table = {key.strip(): value for key, value in table.items()}
    for key in table:
        if key in RESERVED:
            _fail(where, f"[{name}] {key}: cannot be swept or set: {RESERVED[key]}")
    return table


def _lists(where: str, table: dict, name: str) -> dict[str, list]:
    for key, values in table.items():
        if not isinstance(values, list) or not values:
            _fail(where, f"[{name}] {key}: must be a non-empty list of values (got {values!r})")
    return table


def _base(where: str, data: dict, directory: Path) -> tuple[str, str | Path]:
    """(the base as written, what load_config reads: a path beside the sweep file or a preset)."""
    base = data.get("base")
    if not isinstance(base, str) or not base:
        _fail(where, f"base: required, a preset name ({', '.join(PRESETS)}) or a TOML path "
                     f"relative to the sweep file (got {base!r})")
    path = directory / base
    if path.exists():
        return base, path.resolve()
    if base in PRESETS:
        return base, base
    _fail(where, f"base: no such file {path} and no such preset (presets: {', '.join(PRESETS)})")


def _points(where: str, grid: dict[str, list], zipped: dict[str, list]) -> list[dict]:
    lengths = {len(v) for v in zipped.values()}
    if len(lengths) > 1:
        sizes = ", ".join(f"{k} has {len(v)}" for k, v in zipped.items())
        _fail(where, f"[zip]: every list must have the same length ({sizes})")
    rows = [dict(zip(zipped, row)) for row in zip(*zipped.values())] if zipped else [{}]
    combos = itertools.product(*grid.values()) if grid else [()]
    return [{**dict(zip(grid, combo)), **row} for combo in combos for row in rows]


def plan_sweep(path: str | Path) -> Sweep:
    """Read and validate the sweep file ``path``: every member, in grid order (the last
    key varying fastest), then zip rows, then replicas.  Raises one-line ConfigErrors."""
    path = Path(path)
    where = str(path)
    text, data = _read(path)
    unknown = [k for k in data if k not in KEYS]
    if unknown:
        _fail(where, f"{unknown[0]}: unknown key (allowed: {', '.join(KEYS)})")
    base, source = _base(where, data, path.parent)
    seed = _int(where, data, "seed", 0, INT_MAX, None)
    replicas = _int(where, data, "replicas", 1, 10**6, 1)
    fixed = _table(where, data, "set")
    grid = _lists(where, _table(where, data, "grid"), "grid")
    zipped = _lists(where, _table(where, data, "zip"), "zip")
    seen: dict[str, str] = {}
    for name, table in (("set", fixed), ("grid", grid), ("zip", zipped)):
        for key in table:
            if key in seen:
                _fail(where, f"{key}: given in both [{seen[key]}] and [{name}]; "
                             "give each key in one of them")
            seen[key] = name
    common = [f"{k}={toml_value(v)}" for k, v in fixed.items()]
    members: list[Member] = []
    ids: dict[str, dict] = {}  # id -> its point: two members of one id would share a directory
    for point in _points(where, grid, zipped):
        swept = [f"{k}={toml_value(v)}" for k, v in point.items()]
        for r in range(replicas):
            try:
                m = make_member(source, common + swept, point=point, replica=r,
                                seed=replica_seed(seed, r))
            except ConfigError as exc:
                shown = ", ".join(swept) or "(no swept keys)"
                _fail(where, f"member {shown}: {exc}")
            if m.id in ids:
                _fail(where, f"the points {ids[m.id]} and {point} give the same configuration; "
                             "give each value once")
            ids[m.id] = point
            members.append(m)
    return Sweep(tuple(members), base, seed, replicas, (*grid, *zipped),
                 text)
