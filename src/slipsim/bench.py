"""``slipsim bench``: throughput, build/compile time, memory and output cost of standard cases.

Every case is the ``thesis`` preset resized to NX x NY x NZ, damped as the thesis
(q), under ``load.compression = 0.05`` (so the load scales with NZ), on the default
base (5·NX x (NY+4)), with the piston moving from step 0 (``run.settle_time = 0``)
and the default ``[output]`` schedule of the configuration schema.

What is measured, per case (numbers in the text table and in ``--json``):

* ``pss`` -- slider particle-steps per second of the time loop: n_slider x steps /
  seconds spent inside ``Simulation.advance``.  After a short warm-up the state is
  saved; each of ``REPEATS`` runs restarts from that state (so all runs do the same
  work) and lasts about ``--seconds``; the median is reported.
* ``build_s`` -- wall time of ``Simulation(config)``.  For the first case it includes
  Numba compilation or the load from Numba's cache; ``compile_s`` is that build minus
  an immediate rebuild of the same case (already compiled in memory), and ``cache``
  says whether the kernel was compiled (``cold``), loaded from the cache (``warm``),
  or already compiled in this process (``in-process``), from Numba's dispatcher stats.
* ``state_bytes_per_particle`` -- ``.nbytes`` of every array the ``System`` holds
  (``System.array_bytes``: the state and per-step work arrays plus the static arrays:
  lattice masks, initial positions, base, cell grid) / n_slider.  Output buffers are not included.
* ``peak_rss_bytes_per_particle`` -- the process's peak RSS so far
  (``getrusage``) / n_slider; it includes the interpreter and Numba, and a case run
  after a bigger one inherits that one's peak.
* ``output_share`` -- output seconds / total seconds of a ``Simulation.run`` from step
  0 with an ``H5MDWriter`` (into a temporary directory) at the default schedule; the
  writer's ``next_step``/``report``/``close`` calls are timed by a proxy.  The run
  lasts about ``--seconds``, and like any run it records step 0 and the final step on
  every schedule, which weighs more in short runs of large systems.

``--vs-lammps`` alternates slipsim's runs with LAMMPS's (``../shared/bench``, run as
an external program: serial, ``--np 2``, ``--omp 2``, undamped, its fastest deck) in
the same invocation, and reports slipsim's median / LAMMPS's best configuration.
"""
from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from slipsim._version import __version__
from slipsim.errors import ConfigError

__all__ = ["STANDARD_CASES", "add_arguments", "run", "parse_cases", "case_config"]

#: The default cases: the thesis block, two growing blocks and 10^6 slider particles.
STANDARD_CASES = ((10, 10, 4), (40, 40, 16), (100, 100, 40), (200, 200, 25))
#: The case at which 2 threads are compared with 1 (when --threads is not given).
THREADS_CASE = (100, 100, 40)
#: Relative compression of the bottom layer by the load (scales the load with nz).
COMPRESSION = 0.05
#: Measured runs per case (the median is reported).
REPEATS = 3
#: Cases with at least this many slider particles get LAMMPS only with --lammps-all.
LAMMPS_LIMIT = 10**6
#: LAMMPS configurations, one per repeat, alternating with slipsim's runs.
LAMMPS_CONFIGS = (("serial", ()), ("np2", ("--np", "2")), ("omp2", ("--omp", "2")))
#: Wall time of one compiled call while measuring (keeps Ctrl-C responsive).
CHUNK_SECONDS = 0.5

#: The folder above ``src/`` when running from a checkout.
REPO_ROOT = Path(__file__).resolve().parents[2]

_CASE_RE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*[xX]\s*(\d+)\s*$")


# ----------------------------------------------------------------------------
# Arguments


def add_arguments(p: argparse.ArgumentParser) -> None:
    default = ",".join(_name(c) for c in STANDARD_CASES)
    p.add_argument("--cases", default=default, metavar="NXxNYxNZ[,...]",
                   help=f"slider sizes to measure (default {default})")
    p.add_argument("--threads", type=int, default=None, metavar="N",
                   help="Numba threads for every case (default: all cores, one below "
                        "2000 particles; also compares 2 threads with 1 at "
                        f"{_name(THREADS_CASE)})")
    p.add_argument("--seconds", type=float, default=3.0, metavar="S",
                   help=f"loop time of each of the {REPEATS} measured runs per case, "
                        "and of the output run (default 3)")
    p.add_argument("--vs-lammps", nargs="?", const="", default=None, metavar="PATH",
                   help="alternate with the LAMMPS peer in PATH (default: the first of "
                        "../shared/bench beside the current directory or the repository)")
    p.add_argument("--lammps-all", action="store_true",
                   help="also run LAMMPS on cases of 10^6 particles or more")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _name(case) -> str:
    return "x".join(str(n) for n in case)


def parse_cases(text: str) -> list[tuple[int, int, int]]:
    """``"10x10x4,40x40x16"`` -> [(10, 10, 4), (40, 40, 16)] (ConfigError if malformed)."""
    items = [t for t in text.split(",")]
    cases = []
    for item in items:
        m = _CASE_RE.match(item)
        if not m:
            raise ConfigError(f"--cases: expected NXxNYxNZ[,NXxNYxNZ...] such as "
                              f"10x10x4,40x40x16 (got {item.strip()!r} in {text!r})")
        cases.append(tuple(int(g) for g in m.groups()))
    return cases


def case_config(case, threads: int | None = None):
    """The benchmark configuration of slider size ``case`` = (nx, ny, nz)."""
    from slipsim.model.parameters import OutputConfig, load_config

    nx, ny, nz = case
    overrides = [f"slider.nx={nx}", f"slider.ny={ny}", f"slider.nz={nz}",
                 f"load.compression={COMPRESSION}", "run.settle_time=0"]
    # the schema's default output schedule (the thesis preset writes more often)
    overrides += [f"output.{k}={f.default}" for k, f in OutputConfig.model_fields.items()]
    if threads is not None:
        overrides.append(f"integrator.threads={threads}")
    try:
        return load_config("thesis", overrides)
    except ConfigError as exc:
        raise ConfigError(f"--cases {_name(case)}: {exc}") from None


# ----------------------------------------------------------------------------
# Measurements


def _peak_rss_bytes() -> int:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


def system_bytes(system) -> tuple[int, int]:
    """(state bytes, static bytes) of a System: its per-run arrays, its static ones."""
    return system.array_bytes()


def _kernel_cache_counts() -> tuple[int, int, str | None]:
    """(cache hits, cache misses, cache path) of the engine's compiled entry point."""
    from slipsim.engine import kernels

    try:
        st = kernels.advance.stats
        return sum(st.cache_hits.values()), sum(st.cache_misses.values()), st.cache_path
    except Exception:  # noqa: BLE001 -- the stats are a Numba detail: degrade to "unknown"
        return 0, 0, None


class _Measured:
    """One Simulation being measured: warmed up, its state saved, runs restarted from it."""

    def __init__(self, config, seconds: float, build_s: float | None = None, sim=None):
        from slipsim.engine.simulation import Simulation

        if sim is None:
            t0 = time.perf_counter()
            sim = Simulation(config)
            build_s = time.perf_counter() - t0
        self.sim = sim
        self.build_s = build_s
        self.n = sim.derived.n_slider
        # warm-up: doubling step counts until one call lasts long enough to give a rate
        warm = min(0.5, max(0.02, seconds / 10))
        n = 1
        while True:
            t = self._advance(n)
            if t >= warm or n >= 1 << 24:
                break
            n *= 2
        self.rate = n / max(t, 1e-9)                      # steps per second
        self.steps = max(1, round(seconds * self.rate))   # per measured run
        self.saved = sim.save_state()
        self.runs: list[float] = []

    def _advance(self, n: int) -> float:
        t0 = time.perf_counter()
        self.sim.advance(n)
        return time.perf_counter() - t0

    def measure(self) -> float:
        """One run of ``self.steps`` steps from the saved state; returns particle-steps/s."""
        self.sim.restore_state(self.saved)
        chunk = max(1, int(self.rate * CHUNK_SECONDS))
        left, inside = self.steps, 0.0
        while left > 0:
            n = min(chunk, left)
            inside += self._advance(n)
            left -= n
        pss = self.n * self.steps / inside
        self.runs.append(pss)
        return pss

    @property
    def median(self) -> float:
        return statistics.median(self.runs)

    def output_share(self, seconds: float) -> dict:
        """Share of run time spent on output at the configured (default) schedule.

        A short run cannot contain a typical mix of frames (a snapshot comes every 10⁴
        steps), so each kind is timed on its own: a writer recording only series, only
        fields or only snapshots, every step, for 50, 20 or 6 frames (the first and the
        final frame left out, the flush at close counted); then
        share = Σ cost/every ÷ (step time + Σ cost/every).
        """
        from slipsim.runner import h5md_writer

        sim = self.sim
        cfg = sim.config
        o = cfg.output
        schedule = {"series": o.series_every, "fields": o.field_every,
                    "snapshots": o.snapshot_every}
        # enough frames that the one flush at close is amortised roughly as in a real run
        # (which flushes every 2 s), few enough that 10⁶-particle snapshots stay cheap
        frames_of = {"series": 50, "fields": 20, "snapshots": 6}
        per_frame = {}
        for kind, every in schedule.items():
            if every <= 0:
                continue
            frames = frames_of[kind]
            only = {k: (1 if k == kind else 0) for k in schedule}
            self.sim.restore_state(self.saved)
            with tempfile.TemporaryDirectory(prefix="slipsim-bench-") as tmp:
                writer = _TimedReporter(h5md_writer(
                    sim, tmp, series_every=only["series"], field_every=only["fields"],
                    snapshot_every=only["snapshots"]))
                try:
                    sim.run(steps=sim.step + frames + 1, reporters=[writer])
                finally:
                    before = writer.seconds
                    writer.close()
            # the middle frames, plus the one flush (at close) that a real run amortises
            # over many more frames: an upper bound
            middle = writer.report_seconds[1:-1]
            per_frame[kind] = (sum(middle) + writer.seconds - before) / len(middle)
        step_s = self.n / self.median
        out_per_step = sum(per_frame[k] / schedule[k] for k in per_frame)
        return {"output_share": out_per_step / (step_s + out_per_step),
                "output_seconds_per_frame": per_frame, "step_seconds": step_s,
                "output_schedule": {"series_every": o.series_every,
                                    "field_every": o.field_every,
                                    "snapshot_every": o.snapshot_every}}


class _TimedReporter:
    """Proxy adding up the wall time of a reporter's calls."""

    def __init__(self, inner):
        self.inner = inner
        self.seconds = 0.0
        self.reports = 0
        self.report_seconds: list[float] = []

    def _timed(self, fn, *args, **kw):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kw)
        finally:
            self.seconds += time.perf_counter() - t0

    def next_step(self, step):
        return self._timed(self.inner.next_step, step)

    def report(self, frame, final=False):
        self.reports += 1
        before = self.seconds
        self._timed(self.inner.report, frame, final=final)
        self.report_seconds.append(self.seconds - before)

    def close(self):
        return self._timed(self.inner.close)


# ----------------------------------------------------------------------------
# The LAMMPS peer (an external program; nothing of it is imported)


def find_peer(path: str) -> tuple[Path | None, str]:
    """(folder holding run_lammps.py, "") or (None, why not)."""
    if path:
        candidates = [Path(path)]
    else:
        candidates = [Path.cwd() / ".." / "shared" / "bench",
                      REPO_ROOT / ".." / "shared" / "bench"]
    for c in candidates:
        if (c / "run_lammps.py").is_file():
            return c.resolve(), ""
    return None, ("no LAMMPS peer (run_lammps.py) in "
                  + " or ".join(str(c) for c in dict.fromkeys(candidates)))


def peer_python() -> Path:
    venv = Path(os.environ.get("PEER_VENV", Path.home() / ".cache" / "slipsim-peer" / "venv"))
    return venv / "bin" / "python"


def run_lammps(peer: Path, python: Path, case, flags, seconds: float) -> dict:
    """One run_lammps.py run (undamped); its JSON line, or {"error": ...}."""
    cmd = [str(python), str(peer / "run_lammps.py"), *(str(n) for n in case), *flags,
           "--damp", "0", "--target", f"{seconds:g}"]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True,
                             timeout=max(900.0, 60 * seconds))
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    for line in res.stdout.splitlines():
        if line.startswith("{"):
            try:
                info = json.loads(line)
            except json.JSONDecodeError:
                continue
            if res.returncode == 0 and "pss" in info:
                return info
    tail = (res.stderr.strip() or res.stdout.strip()).splitlines()
    return {"error": f"exit {res.returncode}: {tail[-1] if tail else 'no output'}"}


# ----------------------------------------------------------------------------
# Report


def machine_info() -> dict:
    import numpy as np

    from slipsim._jit import available_threads, numba  # numba only through _jit (cache dir)

    cpu = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith(("model name", "hardware", "cpu model")):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    return {"cpu": cpu or platform.processor() or platform.machine(),
            "cores": os.cpu_count(), "cores_usable": usable,
            "numba_threads": available_threads(),
            "numba": numba.__version__, "numpy": np.__version__,
            "python": platform.python_version(), "platform": platform.platform(),
            "slipsim": __version__}


class _Table:
    """An aligned plain-text table printed one row at a time."""

    def __init__(self, columns, out):
        self.columns = columns  # (title, width, align)
        self.out = out

    def _line(self, cells):
        parts = [f"{c:<{w}}" if a == "<" else f"{c:>{w}}"
                 for c, (_, w, a) in zip(cells, self.columns)]
        print("  ".join(parts).rstrip(), file=self.out, flush=True)

    def header(self):
        self._line([t for t, _, _ in self.columns])

    def row(self, cells):
        self._line(cells)


def _m(pss: float | None) -> str:
    return "-" if pss is None else f"{pss / 1e6:.3g}"


def _fmt_int(v: float) -> str:
    return f"{v:,.0f}"


# ----------------------------------------------------------------------------
# The command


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

    text = not args.json
    out = sys.stdout
    say = (lambda *a: print(*a, file=out, flush=True)) if text else (lambda *a: None)
    machine = machine_info()
    result: dict = {"slipsim": __version__, "machine": machine, "seconds": seconds,
                    "repeats": REPEATS, "compression": COMPRESSION, "preset": "thesis"}

    peer = python = None
    if args.vs_lammps is not None:
        peer, why = find_peer(args.vs_lammps)
        if peer is not None and not peer_python().exists():
            why = (f"no LAMMPS peer environment at {peer_python().parent.parent} "
                   f"(bash {peer / 'setup.sh'} installs it; PEER_VENV names another)")
            peer = None
        if peer is None:
            if not text:
                print(f"slipsim bench: {why}; skipping the LAMMPS comparison", file=sys.stderr)
            result["lammps"] = {"skipped": why}
        else:
            python = peer_python()
            result["lammps"] = {"path": str(peer), "python": str(python), "damp": 0,
                                "results": []}

    say(f"slipsim {__version__} bench on {machine['cpu']}, {machine['cores']} cores "
        f"(numba {machine['numba']}, {available} threads; numpy {machine['numpy']})")
    if peer is None and args.vs_lammps is not None:
        say(f"vs LAMMPS: skipped: {result['lammps']['skipped']}")
    say(f"cases: thesis preset, damped, load.compression={COMPRESSION}, piston from step 0; "
        f"throughput = median of {REPEATS} runs of ~{seconds:g} s inside Simulation.advance")

    # -- compilation: the first build, then the same case rebuilt with the kernels in memory
    from slipsim.engine.simulation import Simulation

    rss_start = _peak_rss_bytes()
    hits0, misses0, cache_path = _kernel_cache_counts()
    t0 = time.perf_counter()
    first = Simulation(configs[0])
    first_build = time.perf_counter() - t0
    hits1, misses1, cache_path = _kernel_cache_counts()
    del first
    gc.collect()
    t0 = time.perf_counter()
    rebuilt = Simulation(configs[0])
    rebuild = time.perf_counter() - t0
    compile_s = max(0.0, first_build - rebuild)
    if misses1 > misses0:
        cache = "cold"
        how = "compiled (cold cache)"
    elif hits1 > hits0:
        cache = "warm"
        how = "loaded from the cache (warm cache)"
    elif hits0 or misses0:
        cache = "in-process"
        how = "already compiled in this process"
    else:
        cache = "unknown"
        how = "cache state unknown"
    result.update(compile_s=compile_s, cache=cache, cache_path=cache_path,
                  compile_case=_name(cases[0]), rss_before_bytes=rss_start)
    say(f"numba kernels {how}: {compile_s:.2f} s (first {_name(cases[0])} build "
        f"{first_build:.2f} s, rebuild {rebuild:.2f} s; cache {cache_path})")
    say("")

    table = _Table([("case", 12, "<"), ("particles", 10, ">"), ("threads", 7, ">"),
                    ("Mpart-steps/s", 13, ">"), ("runs min-max", 12, ">"),
                    ("build s", 7, ">"), ("state B/p", 9, ">"), ("peak RSS B/p", 12, ">"),
                    ("output %", 8, ">")], out)
    if text:
        table.header()

    rows = []
    result["cases"] = rows
    scaling = None
    for i, (case, cfg) in enumerate(zip(cases, configs)):
        if i == 0:
            main = _Measured(cfg, seconds, build_s=first_build, sim=rebuilt)
            rebuilt = None
        else:
            main = _Measured(cfg, seconds)
        extra: dict[int, _Measured] = {}
        want_scaling = threads is None and tuple(case) == THREADS_CASE and available >= 2
        if want_scaling:
            for t in (1, 2):
                if main.sim.threads != t:
                    extra[t] = _Measured(case_config(case, t), seconds)
        do_lammps = (peer is not None
                     and (args.lammps_all or main.n < LAMMPS_LIMIT))
        lammps: dict[str, dict] = {}
        for r in range(REPEATS):
            main.measure()
            if do_lammps and r < len(LAMMPS_CONFIGS):
                label, flags = LAMMPS_CONFIGS[r]
                lammps[label] = run_lammps(peer, python, case, flags, seconds)
            for m in extra.values():
                m.measure()
        state, static = system_bytes(main.sim.system)
        out_info = main.output_share(seconds)
        peak = _peak_rss_bytes()
        row = {"case": _name(case), "nx": case[0], "ny": case[1], "nz": case[2],
               "n_slider": main.n, "n_base": main.sim.derived.n_base,
               "threads": main.sim.threads, "steps_per_run": main.steps,
               "pss_median": main.median, "pss_runs": list(main.runs),
               "build_s": main.build_s,
               "state_bytes": state, "static_bytes": static,
               "state_bytes_per_particle": (state + static) / main.n,
               "peak_rss_bytes": peak, "peak_rss_bytes_per_particle": peak / main.n,
               **out_info}
        rows.append(row)
        if text:
            table.row([row["case"], _fmt_int(main.n), str(main.sim.threads),
                       _m(main.median), f"{_m(min(main.runs))}-{_m(max(main.runs))}",
                       f"{main.build_s:.3g}", f"{row['state_bytes_per_particle']:.0f}",
                       _fmt_int(row["peak_rss_bytes_per_particle"]),
                       f"{100 * row['output_share']:.1f}"])
        if want_scaling:
            by = {main.sim.threads: main, **extra}
            p1, p2 = by[1].median, by[2].median
            scaling = {"case": _name(case), "pss_1": p1, "pss_2": p2, "ratio": p2 / p1,
                       "pss_1_runs": list(by[1].runs), "pss_2_runs": list(by[2].runs)}
        if do_lammps:
            ok = {k: v["pss"] for k, v in lammps.items() if "pss" in v}
            best = max(ok, key=ok.get) if ok else None
            result["lammps"]["results"].append({
                "case": _name(case), "n_slider": main.n, "slipsim_pss": main.median,
                "configs": lammps, "pss": ok, "best": best,
                "best_pss": ok[best] if best else None,
                "ratio": main.median / ok[best] if best else None})
        del main, extra
        gc.collect()

    result["threads_scaling"] = scaling
    if text:
        if scaling:
            say("")
            say(f"2 threads / 1 thread at {scaling['case']}: {scaling['ratio']:.2f} "
                f"({_m(scaling['pss_2'])} vs {_m(scaling['pss_1'])} Mpart-steps/s)")
        elif threads is None and available < 2 and THREADS_CASE in map(tuple, cases):
            say("")
            say(f"2 threads / 1 thread: not measured (numba has {available} thread)")
        lam = result.get("lammps")
        if lam and lam.get("results"):
            say("")
            say(f"vs LAMMPS ({lam['path']}; LAMMPS undamped, its fastest deck; "
                "slipsim damped), Mpart-steps/s:")
            t = _Table([("case", 12, "<"), ("slipsim", 8, ">"),
                        *((k, 7, ">") for k, _ in LAMMPS_CONFIGS),
                        ("best", 13, ">"), ("slipsim/best", 12, ">")], out)
            t.header()
            for res in lam["results"]:
                cells = [res["case"], _m(res["slipsim_pss"])]
                cells += [_m(res["pss"].get(k)) if k in res["pss"] else
                          ("fail" if k in res["configs"] else "-") for k, _ in LAMMPS_CONFIGS]
                cells += [f"{res['best']} {_m(res['best_pss'])}" if res["best"] else "-",
                          f"{res['ratio']:.2f}" if res["ratio"] else "-"]
                t.row(cells)
            for res in lam["results"]:
                for k, v in res["configs"].items():
                    if "error" in v:
                        say(f"lammps {res['case']} {k} failed: {v['error']}")
        elif lam and "results" in lam:
            say("")
            say("vs LAMMPS: no case small enough (use --lammps-all)")
        say("")
        sched = "/".join(str(v) for v in rows[0]["output_schedule"].values())
        say("Mpart-steps/s: slider particles x steps / seconds inside Simulation.advance")
        say("state B/p: bytes of the System's arrays (state + static) per slider particle")
        say("peak RSS B/p: the process's peak RSS so far per slider particle")
        say(f"output %: share of run time spent on H5MD output at the default schedule "
            f"(series/fields/snapshots every {sched} steps), from each kind's measured "
            "cost per frame (one flush included)")
    else:
        print(json.dumps(result, indent=2), file=out, flush=True)
    return 0


def main(argv=None) -> int:
    """``python -m slipsim.bench`` / ``benchmarks/bench.py``: same as ``slipsim bench``."""
    from slipsim.cli import main as cli_main

    return cli_main(["bench", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
