"""``slipsim analyze RUN [--json] [--window T0:T1] [--set NAME=VALUE ...]``."""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import fields

from slipsim.arguments import add_run_argument, open_run_argument
from slipsim.errors import ConfigError


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_run_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.add_argument(
        "--window",
        metavar="T0:T1",
        help="time window (s) of the steady-sliding measurements, e.g. 1:3 or 2: (default: "
        "steady_state_time to the end)",
    )
    p.add_argument(
        "--set",
        dest="params",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        help="change an analysis threshold, e.g. --set slip_threshold=0.5 (see docs/analysis.md)",
    )


def parameters(pairs: list[str]):
    """Parameters from ``NAME=VALUE`` strings (numbers, or a word for slip_quantity)."""
    from slipsim.analysis.summary import Parameters

    known = {f.name for f in fields(Parameters)}
    values = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        if not sep or name not in known:
            raise ConfigError(f"--set: NAME must be one of {', '.join(sorted(known))} (got {pair[:60]!r})")
        if name == "slip_quantity":
            values[name] = text
            continue
        try:
            values[name] = int(text) if name in ("n_frequencies", "min_columns") else float(text)
        except ValueError:
            raise ConfigError(f"--set {name}: must be a number (got {text[:40]!r})") from None
        if not math.isfinite(values[name]):
            raise ConfigError(f"--set {name}: must be a finite number (got {text[:40]!r})")
    return Parameters(**values)


def run(args: argparse.Namespace) -> int:
    from slipsim.analysis.inputs import parse_window
    from slipsim.analysis.summary import analyze, format_table

    window = parse_window(args.window)
    params = parameters(args.params)
    data = open_run_argument(args.run)
    result = analyze(data, window, params)
    print(json.dumps(result, indent=2, allow_nan=False) if args.json else format_table(result))
    return 0
