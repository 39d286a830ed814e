"""A run whose process was killed mid-way: plot and export work on the frames it has."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from viz_helpers import pixel_std

from slipsim import open_run
from slipsim.cli import main

SETTINGS = ["slider.nx=6", "slider.ny=4", "slider.nz=3", "run.steps=100000000",
            "output.series_every=20", "output.field_every=200", "output.snapshot_every=1000"]


@pytest.fixture
def killed_run(tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "slipsim", "run", "thesis", "--out", str(out), "--quiet"]
    for s in SETTINGS:
        cmd += ["--set", s]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if proc.poll() is not None:
                pytest.fail(f"the run ended early: {proc.stderr.read().decode()}")
            if (out / "run.h5").exists():
                run = open_run(out)
                if run.snapshots.sizes["time"] >= 3:
                    break
            time.sleep(0.3)
        else:
            pytest.fail("the run recorded no snapshots within 120 s")
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    return out


def test_plot_and_export_of_a_killed_run_use_the_frames_it_has(killed_run, capsys):
    run = open_run(killed_run)
    assert run.snapshots.step.values[-1] < 100000000  # it really stopped mid-way
    assert main(["plot", str(killed_run), "--quiet"]) == 0
    written = capsys.readouterr().out.split()
    assert len(written) >= 10
    for path in written:
        assert pixel_std(path) > 0.03, path
    assert main(["export-vtk", str(killed_run), "--quiet"]) == 0
    assert len(list((killed_run / "vtk").glob("slider_*.vtu"))) == run.snapshots.sizes["time"]
