"""Command-line interface: ``slipsim [--debug] COMMAND ...``.

Each subcommand is a pair of functions (add its arguments, run it) registered
in ``COMMANDS``; adding one is adding a row.  Errors derived from
:class:`~slipsim.errors.SlipsimError` become one ``slipsim: error: ...`` line on
stderr and the error's exit code; ``--debug`` shows the traceback as well (same exit
code).  An output that cannot be written is one line too: exit 3 for a full disk, else 2.
SIGTERM stops a command like Ctrl-C (exit 130), so temporary files are removed; ``slipsim
run`` writes a checkpoint then and exits 75 (:class:`~slipsim.errors.Checkpointed`).
"""
from __future__ import annotations

import argparse
import atexit
import errno
import importlib.machinery
import importlib.util
import json
import os
import signal
import sys
import threading
import traceback
from pathlib import Path
from typing import Callable, NamedTuple, Sequence

from slipsim._version import __version__
from slipsim.arguments import add_config_arguments, config_from_args
from slipsim.errors import NO_SPACE, ConfigError, SlipsimError


class Command(NamedTuple):
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
    #: whether it runs the compiled engine (loads Numba's cached kernels)
    engine: bool = False


# ----------------------------------------------------------------------------
# info


def _add_info_arguments(p: argparse.ArgumentParser) -> None:
    add_config_arguments(p)
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (derived parameters + warnings)")


def _format_value(v: float | int) -> str:
    return str(v) if isinstance(v, int) else f"{v:.6g}"


def _cmd_info(args: argparse.Namespace) -> int:
    from slipsim.errors import UnrunnableConfig
    from slipsim.model.derived import Derived, calibration_warnings, derive

    try:
        cfg, refused = config_from_args(args), None
    except UnrunnableConfig as exc:
        # its derived values (dt_stable, ...) are what the user needs to fix it: shown, then
        # the error as the last line
        cfg, refused = exc.config, exc
    d = derive(cfg)
    warnings = calibration_warnings(cfg, d)
    values = d.as_dict()
    if args.json:
        error = {} if refused is None else {"error": str(refused)}
        print(json.dumps({**values, "warnings": warnings, **error}, indent=2))
    else:
        texts = {k: _format_value(v) for k, v in values.items()}
        wn = max(map(len, texts))
        wv = max(map(len, texts.values()))
        for name, text in texts.items():
            print(f"{name:<{wn}}  {text:>{wv}}  {Derived.units[name]}")
        for line in warnings:
            print(f"warning: {line}")
    if refused is not None:
        sys.stdout.flush()  # the values before the error line on a shared terminal
        raise refused
    return 0


# ----------------------------------------------------------------------------
# run


def _add_run_arguments(p: argparse.ArgumentParser) -> None:
    add_config_arguments(p, optional=True)
    p.add_argument("--out", metavar="DIR", help="output directory (run.h5, config.toml)")
    p.add_argument("--force", action="store_true",
                   help="overwrite the run in an existing DIR (its checkpoints too)")
    p.add_argument("--resume", metavar="DIR",
                   help="continue the run in DIR from its newest valid checkpoint "
                   "(no CONFIG, --set, --out or --force)")
    p.add_argument("--quiet", action="store_true", help="no progress display")


def _cmd_run(args: argparse.Namespace) -> int:
    from slipsim.io.progress import Progress
    from slipsim.model.derived import calibration_warnings, derive
    from slipsim.model.parameters import load_config
    from slipsim.runner import check_directory, has_checkpoint, resume, run

    if args.resume is not None:
        given = [name for name, on in (("CONFIG", args.config), ("--set", args.overrides),
                                       ("--out", args.out), ("--force", args.force)) if on]
        if given:
            raise ConfigError(f"--resume: takes no {', '.join(given)} (the run goes on with "
                              "its own DIR/config.toml)")
        config_file = Path(args.resume) / "config.toml"
        # the header only for a run that goes on (else resume's error is the one line)
        cfg = load_config(config_file) if has_checkpoint(args.resume) else None
    else:
        if args.config is None or args.out is None:
            raise ConfigError("run: CONFIG and --out DIR are required (or --resume DIR)")
        cfg = config_from_args(args)
        check_directory(args.out, args.force)
    if cfg is not None:
        d = derive(cfg)
        for line in calibration_warnings(cfg, d):
            print(f"warning: {line}", file=sys.stderr)
        print(f"slipsim {__version__}: {d.nx}x{d.ny}x{d.nz} slider ({d.n_slider} particles), "
              f"{d.n_base} base particles, {d.steps} steps of {d.dt:.4g} s, seed {cfg.seed}",
              file=sys.stderr)
    progress = None if args.quiet else Progress()
    if args.resume is not None:
        summary = resume(args.resume, progress=progress)
    else:
        summary = run(cfg, args.out, force=args.force, progress=progress)
    print(f"done: {summary.steps} steps ({summary.sim_time:.6g} s simulated) in "
          f"{summary.wall_seconds:.1f} s on {summary.threads} thread(s), "
          f"{summary.particle_steps_per_s / 1e6:.2f} M particle-steps/s; "
          f"data in {summary.directory / 'run.h5'}")
    return 0


# ----------------------------------------------------------------------------
# bench


def _add_bench_arguments(p: argparse.ArgumentParser) -> None:
    from slipsim.bench import add_arguments

    add_arguments(p)


def _cmd_bench(args: argparse.Namespace) -> int:
    from slipsim.bench import run as run_bench

    return run_bench(args)


# ----------------------------------------------------------------------------
# analyze, study, sweep (slipsim.analysis, slipsim.studies, slipsim.sweep)


def _add_analyze_arguments(p: argparse.ArgumentParser) -> None:
    from slipsim.analysis.cli import add_arguments

    add_arguments(p)


def _cmd_analyze(args: argparse.Namespace) -> int:
    from slipsim.analysis.cli import run as run_analyze

    return run_analyze(args)


def _add_study_arguments(p: argparse.ArgumentParser) -> None:
    from slipsim.studies.cli import add_arguments

    add_arguments(p)


def _cmd_study(args: argparse.Namespace) -> int:
    from slipsim.studies.cli import run as run_study

    return run_study(args)


def _add_sweep_arguments(p: argparse.ArgumentParser) -> None:
    from slipsim.sweep.cli import add_arguments

    add_arguments(p)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from slipsim.sweep.cli import run as run_sweep

    return run_sweep(args)


# ----------------------------------------------------------------------------
# export-vtk, plot, animate, report (slipsim.viz)


def _viz(name: str) -> tuple[Callable, Callable]:
    """``add_<name>_arguments`` and ``run_<name>`` of :mod:`slipsim.viz.cli`, imported when used."""

    def add_arguments(p: argparse.ArgumentParser) -> None:
        from slipsim.viz import cli

        getattr(cli, f"add_{name}_arguments")(p)

    def run(args: argparse.Namespace) -> int:
        from slipsim.viz import cli

        return getattr(cli, f"run_{name}")(args)

    return add_arguments, run


#: Subcommand table: name -> (help, add_arguments, run).
COMMANDS: dict[str, Command] = {
    "info": Command("print the derived parameters and calibration warnings",
                    _add_info_arguments, _cmd_info),
    "run": Command("run a simulation into an output directory", _add_run_arguments, _cmd_run,
                   engine=True),
    "bench": Command("measure throughput, compile time, memory and output cost (optionally vs LAMMPS)",
                     _add_bench_arguments, _cmd_bench, engine=True),
    "analyze": Command("measure friction, steady state, cycles, spectra, slip events and fronts of a run",
                       _add_analyze_arguments, _cmd_analyze),
    "study": Command("reproduce a study of the thesis (steady: chapter 8, onset: chapter 9) or "
                     "ask chapter 8's questions on other bases (interfaces)",
                     _add_study_arguments, _cmd_study, engine=True),
    "sweep": Command("run the members of a sweep file (docs/sweeps.md), resumable, on local "
                     "cores or a Dask cluster", _add_sweep_arguments, _cmd_sweep, engine=True),
    "export-vtk": Command("write the snapshots as a ParaView time series (RUN/vtk/slider.pvd)",
                          *_viz("export_vtk")),
    "plot": Command("draw the figures of a run into RUN/figures", *_viz("plot")),
    "animate": Command("render an animation of a run (MP4, or GIF without ffmpeg)",
                       *_viz("animate")),
    "report": Command("write RUN/report.html: parameters, figures, an interactive field explorer",
                      *_viz("report")),
}


# ----------------------------------------------------------------------------


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The command line's parser; with ``command``, only that subcommand gets its arguments
    (the others are listed): each subcommand's module is imported for them, which took a
    twentieth of a warm ``slipsim run`` (docs/performance.md, round four)."""
    parser = argparse.ArgumentParser(
        prog="slipsim",
        description="3-D slider-spring friction model of a block sliding over a rough base",
    )
    parser.add_argument("--version", action="version", version=f"slipsim {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, cmd in COMMANDS.items():
        p = sub.add_parser(name, help=cmd.help, description=cmd.help)
        # Also accepted after the subcommand; SUPPRESS keeps a global --debug.
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show tracebacks on errors")
        if command is None or name == command:
            cmd.add_arguments(p)
        p.set_defaults(_run=cmd.run)
    return parser


def _command_of(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names: its first word that is not an option (the global
    options take no value), if it is one; else None."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else None


#: The module Numba imports at its first compilation or cache load to learn whether a BLAS
#: is there (``numba.np.arraymath``), whether or not a kernel uses one.
NUMBA_BLAS_CHECK = "scipy.linalg.cython_blas"


def _preload_blas_check() -> bool:
    """Load SciPy's BLAS extension module for Numba's check, without the rest of scipy.linalg.

    The usual import first runs ``scipy.linalg``'s ``__init__``: 0.19 s of a command's start
    with SciPy 1.17 (its array-API layer imports ``numpy.f2py``); the extension module alone
    loads in 0.02-0.03 s (docs/performance.md, warm start).  Done here, in the command line's
    own process, because a ``scipy.linalg`` imported after it has no attribute
    ``cython_blas`` (``from scipy.linalg import cython_blas`` and Numba's BLAS calls still
    work).  Anything unexpected leaves the import to Numba.  Returns whether it loaded it.
    """
    if NUMBA_BLAS_CHECK in sys.modules or "scipy.linalg" in sys.modules:
        return False
    try:
        scipy = importlib.util.find_spec("scipy")
        folder = os.path.join(scipy.submodule_search_locations[0], "linalg")
        path = next(p for p in (os.path.join(folder, "cython_blas" + suffix)
                                for suffix in importlib.machinery.EXTENSION_SUFFIXES)
                    if os.path.isfile(p))
        spec = importlib.util.spec_from_file_location(NUMBA_BLAS_CHECK, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[NUMBA_BLAS_CHECK] = module
        spec.loader.exec_module(module)
    except Exception:  # noqa: BLE001 - no SciPy, another layout: Numba imports it as usual
        sys.modules.pop(NUMBA_BLAS_CHECK, None)
        return False
    return True


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (``argv``, default ``sys.argv[1:]``); returns the exit code
    (:func:`console` is the console script)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    command = _command_of(argv)
    parser = build_parser(command)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # usage errors (2), --help/--version (0)
        return exc.code if isinstance(exc.code, int) else 0 if exc.code is None else 2
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    if command is not None and COMMANDS[command].engine:
        _preload_blas_check()   # before Numba's first cache load: a faster start
    previous = signal.getsignal(signal.SIGTERM)
    try:
        signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread
        previous = None
    try:
        code = int(args._run(args) or 0)
        sys.stdout.flush()  # a full stdout fails here, not at exit
        return code
    except BrokenPipeError:  # e.g. `slipsim info --json | head`
        sys.stdout = open(os.devnull, "w")
        return 0
    except SlipsimError as exc:
        return _error(args, " ".join(str(exc).splitlines()) or type(exc).__name__, exc.exit_code)
    except OSError as exc:  # an output that cannot be written (stdout, --out)
        if exc.errno in NO_SPACE and _is_stdout(exc):
            sys.stdout = open(os.devnull, "w")
        where = exc.filename if exc.filename is not None else "stdout" if _is_stdout(exc) else ""
        text = f"{where}: {exc.strerror or exc}" if where else str(exc.strerror or exc)
        return _error(args, text, 3 if exc.errno in NO_SPACE else 2)
    except KeyboardInterrupt:
        return _error(args, "interrupted", 130, prefix="slipsim: ")
    except Exception as exc:
        if _caused_by_interrupt(exc):  # e.g. Ctrl-C inside an import, wrapped by the library
            return _error(args, "interrupted", 130, prefix="slipsim: ")
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def console() -> None:
    """The ``slipsim`` console script and ``python -m slipsim``: ``main()``, then the process
    ends without the interpreter's teardown of its modules.

    Numba's thousands of objects made that teardown 0.15-0.2 s of every command (a warm
    100-step run took 1.1 s, 0.85 s without it; docs/performance.md).  Nothing is left to it:
    every output is closed when ``main`` returns, and the exit handlers are run and the
    standard streams flushed here.  While another thread is alive, or a stream cannot be
    flushed, the usual exit does the rest."""
    code = main()
    if threading.active_count() == 1:
        try:
            atexit._run_exitfuncs()
            sys.stdout.flush()
            sys.stderr.flush()
        except Exception:  # noqa: BLE001 - e.g. a closed pipe: the interpreter reports it
            sys.exit(code)
        os._exit(code)
    sys.exit(code)


def _terminate(signum, frame):
    raise KeyboardInterrupt


def _caused_by_interrupt(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt is in the chain of causes of ``exc``."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _is_stdout(exc: OSError) -> bool:
    return exc.filename is None and exc.errno in (*NO_SPACE, errno.EIO)


def _error(args, message: str, code: int, prefix: str = "slipsim: error: ") -> int:
    """Print the one-line error (after the traceback with ``--debug``); return ``code``."""
    if args.debug:
        traceback.print_exc()
    if len(message) > 500:  # never echo a huge input whole
        message = message[:500] + " ..."
    print(f"{prefix}{message}", file=sys.stderr)
    return code
