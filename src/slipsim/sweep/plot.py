"""The figures of a sweep: each swept key against each quantity of its results table.

- ``plot_sweep(directory, out=None, quantities=None)`` — one figure per swept key × quantity
  (of :data:`~slipsim.sweep.results.QUANTITIES`, or those that ``quantities``' names or
  patterns select, see :func:`quantities_of`) that has at least one
  finite value, written to ``out`` (default ``directory/figures``) as
  ``<quantity>_vs_<key>.png``; returns the files written.  x: the key's values (as
  categories where they are not all numbers); y: the mean over the replicas, with their
  sample standard deviation as error bars (none with one replica); one line per combination of
  the other swept keys' values (up to :data:`MAX_LINES`; with more, one line over all of
  them).  Members not ``done`` are left out and counted in the caption.
- ``figure(table, quantity, key, swept)`` — one of them, as a Figure, from a
  :func:`~slipsim.sweep.results.collect` table;
- ``add_arguments(p)`` / ``run(args)`` — ``slipsim sweep plot DIR [--out FIGDIR]
  [--quantity NAME ...]`` (a NAME may be a pattern: ``'fronts.*'``).
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from difflib import get_close_matches
from fnmatch import fnmatchcase
from pathlib import Path

from slipsim.errors import ConfigError
from slipsim.sweep.results import QUANTITIES, collect, manifest, swept_keys
from slipsim.viz.style import label, new_figure, save, styled

__all__ = ["MAX_LINES", "add_arguments", "figure", "file_name", "plot_sweep", "quantities_of", "run"]

#: Most lines (combinations of the other swept keys) one figure draws apart.
MAX_LINES = 6

#: Units of the quantities, by the last part of their name that has one.
_UNITS = {"time": "s", "period": "s", "uncertainty": "s", "hold_time": "s", "peak_time": "s",
          "slip_time": "s", "frequency": "Hz", "speed": "m/s", "extent": "m", "mean_slip": "m",
          "dc": "m", "normal_load": "N"}


def _unit(name: str) -> str:
    parts = [p for p in name.split(".") if p not in ("mean", "std")]
    return "1" if parts[-1] == "count" else _UNITS.get(parts[-1], "1")


def file_name(quantity: str, key: str) -> str:
    """``<quantity>_vs_<key>.png`` with every character but letters, digits, ``.``, ``-``
    and ``_`` replaced by ``_``."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", f"{quantity}_vs_{key}") + ".png"


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _excluded(table) -> str:
    """What the caption says of the members left out: '1 failed, 2 not finished'."""
    failed = int((table["status"] == "failed").sum())
    other = int((~table["status"].isin(["done", "failed"])).sum())
    parts = [f"{failed} failed"] * bool(failed) + [f"{other} not finished"] * bool(other)
    return ", ".join(parts) + " (left out)" if parts else "none left out"


@styled
def figure(table, quantity: str, key: str, swept: list[str], caption: str = ""):
    """The Figure of ``quantity`` against swept ``key`` of results ``table`` (the done
    members; the other keys of ``swept`` make the lines)."""
    done = table[table["status"] == "done"]
    others = [k for k in swept if k != key]
    values = list(dict.fromkeys(done[key].tolist()))  # manifest order
    numeric = all(_is_number(v) for v in values)
    position = {v: (v if numeric else i) for i, v in enumerate(values)}
    groups = [((), done)]
    apart = bool(others) and done.groupby(others, sort=False, dropna=False).ngroups <= MAX_LINES
    if apart:
        groups = list(done.groupby(others, sort=False, dropna=False))
    fig = new_figure(6.0, 4.0)
    ax = fig.add_subplot()
    for combination, rows in groups:
        stats = rows.groupby(key, sort=False)[quantity].agg(["mean", "std", "count"])
        stats = stats[stats["count"] > 0]  # NaN values are not counted
        if stats.empty:
            continue
        stats = stats.sort_index() if numeric else stats
        x = [position[v] for v in stats.index]
        err = stats["std"].where(stats["count"] > 1)
        name = ", ".join(f"{k} = {v}" for k, v in zip(others, combination))  # () for one line
        yerr = None if err.isna().all() else err.to_numpy(float)
        ax.errorbar(x, stats["mean"].to_numpy(float), yerr=yerr, marker="o", ms=3, capsize=3,
                    label=name or None)
    if not numeric:
        ax.set_xticks(list(position.values()), [str(v) for v in values])
    ax.set_xlabel(key)
    ax.set_ylabel(label(quantity, _unit(quantity)))
    if apart and len(groups) > 1:
        ax.legend()
    note = (f"; one line: mean ± std over the replicas and every value of {', '.join(others)}"
            if others and not apart else "")
    fig.text(0.5, 0.008, caption + note, ha="center", va="bottom", fontsize=6.5, color="0.3", wrap=True)
    return fig


def plot_sweep(directory, out=None, quantities=None) -> list[Path]:
    """Draw the figures of sweep ``directory`` (see the module doc); returns their paths."""
    directory = Path(directory)
    chosen = quantities_of(quantities) or QUANTITIES  # before any reading: a bad name is the error
    table = collect(directory)
    swept = swept_keys(manifest(directory))
    out = Path(out) if out is not None else directory / "figures"
    done = table[table["status"] == "done"]
    caption = (f"{directory.name}: {len(done)} of {len(table)} members, "
               f"mean ± sample std over replicas; {_excluded(table)}")
    written = []
    for quantity in chosen:
        if not done[quantity].map(math.isfinite).any():
            continue
        for key in swept:
            fig = figure(table, quantity, key, swept, caption)
            written.append(save(fig, out / file_name(quantity, key)))
    return written


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("directory", metavar="DIR", help="sweep directory (slipsim sweep --out DIR)")
    p.add_argument("--out", metavar="FIGDIR", help="output directory (default DIR/figures)")
    p.add_argument("--quantity", action="append", metavar="NAME",
                   help="quantity to draw, or a pattern such as 'fronts.*', repeatable (default: "
                        "every one with a value; the names are the columns of DIR/results.csv)")


def _allowed() -> str:
    """The quantities in short (all of them would not fit one line): a group of several
    names as ``fronts.*``."""
    groups: dict[str, list[str]] = {}
    for q in QUANTITIES:
        groups.setdefault(q.split(".")[0], []).append(q)
    names = [g[0] if len(g) == 1 else f"{head}.*" for head, g in groups.items()]
    return f"the {len(QUANTITIES)} quantities {', '.join(names)} (docs/sweeps.md lists them all)"


def quantities_of(patterns) -> list[str] | None:
    """The quantities that ``--quantity`` names or patterns (``fronts.*``) select, in table
    order (None: no --quantity, all); ConfigError for one that selects none."""
    if not patterns:
        return None
    for pattern in patterns:
        if not any(fnmatchcase(q, pattern) for q in QUANTITIES):
            hint = "".join(f"; did you mean {m}?" for m in get_close_matches(pattern, QUANTITIES, 1))
            raise ConfigError(f"--quantity: must be one of {_allowed()} (got {pattern[:60]!r}{hint})")
    return [q for q in QUANTITIES if any(fnmatchcase(q, p) for p in patterns)]


def run(args: argparse.Namespace) -> int:
    written = plot_sweep(args.directory, args.out, args.quantity)
    if not written:
        print("note: no figure: no finished member has a value of the quantities asked for",
              file=sys.stderr)
    for path in written:
        print(path)
    return 0
