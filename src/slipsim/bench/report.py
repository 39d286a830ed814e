"""The benchmark's report: the machine it ran on, the text table, the ``--json`` object."""
from __future__ import annotations

import json
import os
import platform
from pathlib import Path

from slipsim._version import __version__

from .cases import COMPRESSION, THREADS_CASE
from .lammps import LAMMPS_CONFIGS
from .measure import CACHE_STATES, REPEATS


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


class Table:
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


_CASE_COLUMNS = [("case", 20, "<"), ("particles", 10, ">"), ("threads", 7, ">"),
                 ("Mpart-steps/s", 13, ">"), ("runs min-max", 12, ">"),
                 ("build s", 7, ">"), ("state B/p", 9, ">"), ("peak RSS B/p", 12, ">"),
                 ("output %", 8, ">")]


class Report:
    """Prints the text report section by section as the bench goes (nothing with
    ``--json``), or the whole result as one JSON object at the end."""

    def __init__(self, out, as_json: bool):
        self.out = out
        self.text = not as_json
        self.cases = Table(_CASE_COLUMNS, out)

    def say(self, *parts):
        if self.text:
            print(*parts, file=self.out, flush=True)

    def start(self, result: dict, available: int) -> None:
        m, lam = result["machine"], result.get("lammps")
        self.say(f"slipsim {__version__} bench on {m['cpu']}, {m['cores']} cores "
                 f"(numba {m['numba']}, {available} threads; numpy {m['numpy']})")
        if lam and "skipped" in lam:
            self.say(f"vs LAMMPS: skipped: {lam['skipped']}")
        self.say(f"cases: thesis preset, damped, load.compression={COMPRESSION}, piston "
                 f"from step 0; throughput = median of {REPEATS} runs of "
                 f"~{result['seconds']:g} s inside Simulation.advance")

    def compiled(self, result: dict, first_build: float, rebuild: float) -> None:
        self.say(f"numba kernels {CACHE_STATES[result['cache']]}: {result['compile_s']:.2f} s "
                 f"(first {result['compile_case']} build {first_build:.2f} s, rebuild "
                 f"{rebuild:.2f} s; cache {result['cache_path']})")
        self.say("")
        if self.text:
            self.cases.header()

    def case(self, row: dict) -> None:
        if self.text:
            runs = row["pss_runs"]
            self.cases.row([row["case"], _fmt_int(row["n_slider"]), str(row["threads"]),
                            _m(row["pss_median"]), f"{_m(min(runs))}-{_m(max(runs))}",
                            f"{row['build_s']:.3g}", f"{row['state_bytes_per_particle']:.0f}",
                            _fmt_int(row["peak_rss_bytes_per_particle"]),
                            f"{100 * row['output_share']:.1f}"])

    def finish(self, result: dict, threads: int | None, available: int, cases) -> None:
        if not self.text:
            print(json.dumps(result, indent=2), file=self.out, flush=True)
            return
        say = self.say
        scaling = result["threads_scaling"]
        if scaling:
            say("")
            say(f"2 threads / 1 thread at {scaling['case']}: {scaling['ratio']:.2f} "
                f"({_m(scaling['pss_2'])} vs {_m(scaling['pss_1'])} Mpart-steps/s)")
        elif threads is None and available < 2 and THREADS_CASE in map(tuple, cases):
            say("")
            say(f"2 threads / 1 thread: not measured (numba has {available} thread)")
        lam = result.get("lammps")
        if lam and lam.get("results"):
            self._lammps(lam)
        elif lam and "results" in lam:
            say("")
            say("vs LAMMPS: no case small enough (use --lammps-all)")
        say("")
        sched = "/".join(str(v) for v in result["cases"][0]["output_schedule"].values())
        say("Mpart-steps/s: slider particles x steps / seconds inside Simulation.advance")
        say("state B/p: bytes of the Simulation's arrays (state + static) per slider particle")
        say("peak RSS B/p: the process's peak RSS so far per slider particle")
        say(f"output %: share of run time spent on H5MD output at the default schedule "
            f"(series/fields/snapshots every {sched} steps), from each kind's measured "
            "cost per frame (one flush included)")

    def _lammps(self, lam: dict) -> None:
        self.say("")
        self.say(f"vs LAMMPS ({lam['path']}; LAMMPS undamped, its fastest deck; "
                 "slipsim damped), Mpart-steps/s:")
        t = Table([("case", 12, "<"), ("slipsim", 8, ">"),
                   *((k, 7, ">") for k, _ in LAMMPS_CONFIGS),
                   ("best", 13, ">"), ("slipsim/best", 12, ">")], self.out)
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
                    self.say(f"lammps {res['case']} {k} failed: {v['error']}")

