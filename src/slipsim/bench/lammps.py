"""The LAMMPS peer: an external program (``run_lammps.py`` in ``../shared/bench``), run
in its own Python environment; nothing of it is imported."""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

from .cases import case_name

#: Cases with at least this many slider particles get LAMMPS only with --lammps-all.
LAMMPS_LIMIT = 10**6
#: LAMMPS configurations, one per repeat, alternating with slipsim's runs.
LAMMPS_CONFIGS = (("serial", ()), ("np2", ("--np", "2")), ("omp2", ("--omp", "2")))

#: The folder above ``src/`` when running from a checkout.
REPO_ROOT = Path(__file__).resolve().parents[3]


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


def open_peer(path: str) -> tuple[dict, tuple[Path, Path] | None]:
    """The report's ``lammps`` entry and (peer folder, its python), or None and why not."""
    peer, why = find_peer(path)
    python = peer_python()
    if peer is not None and not python.exists():
        why = (f"no LAMMPS peer environment at {python.parent.parent} "
               f"(bash {peer / 'setup.sh'} installs it; PEER_VENV names another)")
        peer = None
    if peer is None:
        return {"skipped": why}, None
    return {"path": str(peer), "python": str(python), "damp": 0, "results": []}, (peer, python)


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


def comparison(case, n_slider: int, slipsim_pss: float, runs: dict[str, dict]) -> dict:
    """One case's entry of ``lammps.results``: LAMMPS's runs by configuration, its best,
    and slipsim's median / that best."""
    ok = {k: v["pss"] for k, v in runs.items() if "pss" in v}
    best = max(ok, key=ok.get) if ok else None
    return {"case": case_name(case), "n_slider": n_slider, "slipsim_pss": slipsim_pss,
            "configs": runs, "pss": ok, "best": best,
            "best_pss": ok[best] if best else None,
            "ratio": slipsim_pss / ok[best] if best else None}
