"""The ``slipsim bench`` command: its options and the order of the measurements."""
from __future__ import annotations

import argparse
import gc
import math
import sys

from slipsim._version import __version__
from slipsim.errors import ConfigError

from .cases import (COMPRESSION, PRESET, STANDARD_CASES, THREADS_CASE, case_config, case_name,
                    parse_cases)
from .lammps import LAMMPS_CONFIGS, LAMMPS_LIMIT, comparison, open_peer, run_lammps
from .measure import REPEATS, Measured, measure_compile, peak_rss_bytes
from .report import Report, machine_info


def add_arguments(p: argparse.ArgumentParser) -> None:
    default = ",".join(case_name(c) for c in STANDARD_CASES)
    p.add_argument("--cases", default=default, metavar="NXxNYxNZ[,...]",
                   help=f"slider sizes to measure (default {default})")
    p.add_argument("--threads", type=int, default=None, metavar="N",
                   help="Numba threads for every case (default: all cores, one below "
                        "2000 particles; also compares 2 threads with 1 at "
                        f"{case_name(THREADS_CASE)})")
    p.add_argument("--seconds", type=float, default=3.0, metavar="S",
                   help=f"loop time of each of the {REPEATS} measured runs per case, "
                        "and of the output run (default 3)")
    p.add_argument("--vs-lammps", nargs="?", const="", default=None, metavar="PATH",
                   help="alternate with the LAMMPS peer in PATH (default: the first of "
                        "../shared/bench beside the current directory or the repository)")
    p.add_argument("--lammps-all", action="store_true",
                   help="also run LAMMPS on cases of 10^6 particles or more")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    cases = parse_cases(args.cases)
    seconds = float(args.seconds)
    if not (math.isfinite(seconds) and seconds > 0):
        raise ConfigError(f"--seconds: must be a positive number of seconds (got {args.seconds})")
    threads = args.threads
    configs = [case_config(c, threads) for c in cases]   # every case validated before any run

    from slipsim._jit import available_threads  # numba only through _jit (cache dir)

    available = available_threads()
    if threads is not None and not 1 <= threads <= available:
        raise ConfigError(f"--threads: must be between 1 and {available} on this machine "
                          f"(got {threads})")

    report = Report(sys.stdout, as_json=args.json)
    result: dict = {"slipsim": __version__, "machine": machine_info(), "seconds": seconds,
                    "repeats": REPEATS, "compression": COMPRESSION, "preset": PRESET}
    peer = None
    if args.vs_lammps is not None:
        result["lammps"], peer = open_peer(args.vs_lammps)
        if peer is None and args.json:
            print(f"slipsim bench: {result['lammps']['skipped']}; skipping the LAMMPS "
                  "comparison", file=sys.stderr)
    report.start(result, available)

    # compilation: the first build, then the same case rebuilt with the kernels in memory
    rss_start = peak_rss_bytes()
    info, first_build, rebuilt = measure_compile(configs[0])
    rebuild = info.pop("rebuild_s")
    result.update(info, compile_case=case_name(cases[0]), rss_before_bytes=rss_start)
    report.compiled(result, first_build, rebuild)

    result["cases"] = []
    scaling = None
    for i, (case, cfg) in enumerate(zip(cases, configs)):
        if i == 0:
            main = Measured(cfg, seconds, build_s=first_build, sim=rebuilt)
            rebuilt = None
        else:
            main = Measured(cfg, seconds)
        extra: dict[int, Measured] = {}
        want_scaling = threads is None and tuple(case) == THREADS_CASE and available >= 2
        if want_scaling:
            for t in (1, 2):
                if main.sim.threads != t:
                    extra[t] = Measured(case_config(case, t), seconds)
        # the peer builds the lattice base only
        do_lammps = (peer is not None and len(case) == 3
                     and (args.lammps_all or main.n < LAMMPS_LIMIT))
        lammps: dict[str, dict] = {}
        for r in range(REPEATS):
            main.measure()
            if do_lammps and r < len(LAMMPS_CONFIGS):
                label, flags = LAMMPS_CONFIGS[r]
                lammps[label] = run_lammps(*peer, case, flags, seconds)
            for m in extra.values():
                m.measure()
        row = _case_row(case, main)
        result["cases"].append(row)
        report.case(row)
        if want_scaling:
            by = {main.sim.threads: main, **extra}
            p1, p2 = by[1].median, by[2].median
            scaling = {"case": case_name(case), "pss_1": p1, "pss_2": p2, "ratio": p2 / p1,
                       "pss_1_runs": list(by[1].runs), "pss_2_runs": list(by[2].runs)}
        if do_lammps:
            result["lammps"]["results"].append(comparison(case, main.n, main.median, lammps))
        del main, extra
        gc.collect()

    result["threads_scaling"] = scaling
    report.finish(result, threads, available, cases)
    return 0


def _case_row(case, main: Measured) -> dict:
    """One case's entry of ``cases``: throughput, build time, memory, output share."""
    state, static = main.memory_bytes()
    out_info = main.output_share()
    peak = peak_rss_bytes()
    return {"case": case_name(case), "nx": case[0], "ny": case[1], "nz": case[2],
            "n_slider": main.n, "n_base": main.sim.derived.n_base,
            "threads": main.sim.threads, "steps_per_run": main.steps,
            "pss_median": main.median, "pss_runs": list(main.runs),
            "build_s": main.build_s,
            "state_bytes": state, "static_bytes": static,
            "state_bytes_per_particle": (state + static) / main.n,
            "peak_rss_bytes": peak, "peak_rss_bytes_per_particle": peak / main.n,
            **out_info}
