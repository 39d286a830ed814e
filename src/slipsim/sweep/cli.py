"""``slipsim sweep SWEEP.toml --out DIR [--workers N] [--scheduler ADDRESS | --dask local] [--quiet]``,
and its sub-actions (``slipsim sweep plot DIR ...``).

The first word after ``sweep`` is a sub-action of :data:`ACTIONS` or the sweep file; what
follows it is parsed by that action's own parser (argparse has no optional sub-commands).
"""
from __future__ import annotations

import argparse
from typing import Callable, NamedTuple

__all__ = ["ACTIONS", "add_arguments", "run"]

USAGE = ("slipsim sweep SWEEP.toml --out DIR [--workers N] [--scheduler ADDRESS | --dask local] "
         "[--quiet]\n       slipsim sweep ACTION ...  (ACTION: {actions})")


class Action(NamedTuple):
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


#: The sub-actions of ``slipsim sweep``: name -> (help, add_arguments, run).
def _plot_arguments(p: argparse.ArgumentParser) -> None:
    from slipsim.sweep import plot  # matplotlib: only for this action

    plot.add_arguments(p)


def _plot(args: argparse.Namespace) -> int:
    from slipsim.sweep import plot

    return plot.run(args)


#: The sub-actions of ``slipsim sweep``: name -> (help, add_arguments, run).
ACTIONS: dict[str, Action] = {
    "plot": Action("draw each swept key against each quantity of the sweep's results "
                   "(replicas as error bars)", _plot_arguments, _plot),
}


def _add_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR",
                   help="the sweep's directory (sweep.json, members/); required")
    p.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes, or the LocalCluster's with --dask local "
                        "(default: the number of cores); each runs one member on one thread")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the members on the Dask cluster of this scheduler (tcp://host:8786)")
    p.add_argument("--dask", choices=["local"],
                   help="run the members on a new Dask LocalCluster of --workers processes")
    p.add_argument("--quiet", action="store_true", help="no progress line, no summary unless "
                                                         "a member failed")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.usage = USAGE.format(actions=", ".join(ACTIONS) or "none yet")
    p.add_argument("target", metavar="SWEEP.toml",
                   help="the sweep file (docs/sweeps.md), or a sub-action: "
                        f"{', '.join(ACTIONS) or 'none yet'}")
    p.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    _add_options(p)


def _parse(parser: argparse.ArgumentParser, argv, namespace=None) -> argparse.Namespace:
    try:
        return parser.parse_args(argv, namespace)
    except SystemExit as exc:  # usage error (2) or --help (0): cli.main's return value
        raise _Exit(exc.code if isinstance(exc.code, int) else 2) from None


def _parse_error(parser: argparse.ArgumentParser, message: str):
    try:
        parser.error(message)  # usage line and error on stderr, SystemExit(2)
    except SystemExit:
        raise _Exit(2) from None


class _Exit(Exception):
    def __init__(self, code: int):
        self.code = code


def run(args: argparse.Namespace) -> int:
    try:
        return _run(args)
    except _Exit as exc:
        return exc.code


def _run(args: argparse.Namespace) -> int:
    from slipsim.sweep.driver import run_sweep
    from slipsim.sweep.plan import plan_sweep

    action = ACTIONS.get(args.target)
    if action is not None:
        sub = argparse.ArgumentParser(prog=f"slipsim sweep {args.target}", description=action.help)
        action.add_arguments(sub)
        return action.run(_parse(sub, args.rest))
    parser = argparse.ArgumentParser(prog="slipsim sweep", usage=USAGE.format(
        actions=", ".join(ACTIONS) or "none yet"))
    _add_options(parser)
    _parse(parser, args.rest, args)  # the options given after SWEEP.toml
    if args.out is None:
        _parse_error(parser, "the following arguments are required: --out")
    sweep = plan_sweep(args.target)
    outcome = run_sweep(sweep, args.out, workers=args.workers, scheduler=args.scheduler,
                        dask_local=args.dask == "local", quiet=args.quiet)
    return outcome.exit_code
