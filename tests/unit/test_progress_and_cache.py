"""Progress lines for long runs, and the Numba cache location."""
from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

import slipsim
from slipsim.io.progress import Progress

SRC = Path(slipsim.__file__).resolve().parents[1]


def test_progress_off_a_terminal_prints_plain_lines_with_step_time_speed_and_eta():
    out = io.StringIO()
    p = Progress(stream=out, every_seconds=0.0)
    p(step=500, total=1000, sim_time=2.5e-3, particle_steps_per_s=12.3e6, eta_s=65.0)
    p(step=1000, total=1000, sim_time=5e-3, particle_steps_per_s=12.0e6, eta_s=0.0)
    p.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in out.getvalue()
    assert lines[0].startswith("step  500/1000 ( 50.0%)")
    assert "t = 0.0025 s" in lines[0] and "12.30 M particle-steps/s" in lines[0]
    assert lines[0].endswith("ETA 1:05")


def test_progress_is_throttled_but_always_shows_the_last_step():
    out = io.StringIO()
    p = Progress(stream=out, every_seconds=3600.0)
    for step in (1, 2, 3, 10):
        p(step=step, total=10, sim_time=step * 1e-6, particle_steps_per_s=1e6, eta_s=1.0)
    lines = out.getvalue().splitlines()
    assert [ln.split()[1] for ln in lines] == ["1/10", "10/10"]


@pytest.mark.slow
def test_slipsim_cache_dir_receives_the_compiled_kernels(tmp_path):
    cache = tmp_path / "cache"
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(cache),
               PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("NUMBA_CACHE_DIR", None)
    code = ("from slipsim.engine.simulation import Simulation\n"
            "from slipsim.model.parameters import load_config\n"
            "Simulation(load_config(None, ['run.steps=10'])).run()\n")
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=600)
    assert list(cache.rglob("*.nbi")), "no Numba cache index written to SLIPSIM_CACHE_DIR"
