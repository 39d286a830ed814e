"""slipsim never loses a user's data: outputs never replace a run's own files, ``run --force``
replaces only slipsim's own run and only once the new run has its first frame; outputs
that cannot be written are one line (exit 2, 3 for a full disk), never a traceback."""
from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import slipsim
from slipsim.cli import main

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import h5md_writer_proc as fake  # noqa: E402

SRC = str(Path(slipsim.__file__).resolve().parents[1])
QUICK = ["--quiet", "--set", "slider.nx=5", "--set", "slider.ny=4", "--set", "slider.nz=3",
         "--set", "run.steps=300", "--set", "run.settle_time=0", "--set", "output.series_every=10",
         "--set", "output.field_every=50", "--set", "output.snapshot_every=100"]


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("safety") / "run"
    assert main(["run", "thesis", "--out", str(out), *QUICK]) == 0
    return out


def _snapshot(d: Path) -> dict:
    return {p.name: p.read_bytes() for p in d.iterdir() if p.is_file()}


def _one_line(err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def _last_line(err: str) -> str:
    """The error line of `slipsim run` (after its header line) or of a usage error."""
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) <= 2 or lines[0].startswith("usage:"), err
    return lines[-1]


@pytest.mark.parametrize("own", ["run.h5", "config.toml"])
@pytest.mark.parametrize("cmd", [["report"], ["plot", "--quiet", "--figure", "velocity"],
                                 ["animate", "--quiet", "--format", "gif"],
                                 ["export-vtk", "--quiet"]])
def test_no_output_replaces_the_runs_own_data_or_configuration(real_run, capsys, cmd, own):
    before = _snapshot(real_run)
    for out in (real_run / own, Path(os.path.relpath(real_run / own))):
        assert main([cmd[0], str(real_run), *cmd[1:], "--out", str(out)]) == 2
        line = _one_line(capsys.readouterr().err)
        assert line.startswith(f"slipsim: error: --out: must not be the run's own {own}"), line
    assert _snapshot(real_run) == before


def _prior_run(tmp_path) -> tuple[Path, dict]:
    out = tmp_path / "run"
    assert main(["run", "thesis", "--out", str(out), *QUICK, "--set", "seed=5"]) == 0
    (out / "notes.txt").write_text("mine\n")
    return out, _snapshot(out)


@pytest.mark.parametrize("bad", ["seed=99999999999999999999", "material.youngs_modulus=1e308",
                                 "run.time=1e300", "integrator.threads=100000"])
def test_force_with_a_failing_configuration_leaves_the_previous_run_untouched(tmp_path, capsys, bad):
    out, before = _prior_run(tmp_path)
    capsys.readouterr()
    code = main(["run", "thesis", "--out", str(out), *QUICK, "--force", "--set", bad])
    assert code == 2
    assert _last_line(capsys.readouterr().err).startswith("slipsim: error: ")
    assert _snapshot(out) == before
    assert sorted(p.name for p in out.iterdir()) == ["config.toml", "notes.txt", "run.h5"]


def test_force_keeps_the_old_run_until_the_new_one_has_its_first_frame(tmp_path, monkeypatch, capsys):
    out, before = _prior_run(tmp_path)
    from slipsim.engine.simulation import Simulation

    def fail(self, *a, **kw):
        raise slipsim.errors.SimulationBlowUp("simulation blew up at step 0 (injected)")

    monkeypatch.setattr(Simulation, "run", fail)
    assert main(["run", "thesis", "--out", str(out), *QUICK, "--force", "--set", "seed=6"]) == 3
    assert _snapshot(out) == before  # put back, and nothing of the failed run left
    monkeypatch.undo()
    assert main(["run", "thesis", "--out", str(out), *QUICK, "--force", "--set", "seed=7"]) == 0
    assert slipsim.open_run(out).seed == 7
    assert sorted(p.name for p in out.iterdir()) == ["config.toml", "notes.txt", "run.h5"]


def test_force_drops_the_old_run_once_the_new_run_has_a_frame(tmp_path):
    """SIGKILL after the first frame: the new run's partial file is there, the old run gone."""
    out, _ = _prior_run(tmp_path)
    p = subprocess.Popen([sys.executable, "-m", "slipsim", "run", "thesis", "--out", str(out),
                          "--quiet", "--force", "--set", "seed=8", "--set", "run.time=100"],
                         env=dict(os.environ, PYTHONPATH=SRC), stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            try:
                if slipsim.open_run(out).seed == 8:
                    break
            except Exception:  # noqa: BLE001 - not there yet
                pass
            time.sleep(0.2)
    finally:
        p.kill()
        p.wait()
    run = slipsim.open_run(out)
    assert run.seed == 8 and run.series.sizes["time"] >= 1
    assert sorted(p.name for p in out.iterdir()) == ["config.toml", "notes.txt", "run.h5"]


def test_force_refuses_a_run_h5_that_is_a_directory_or_not_a_slipsim_file(tmp_path, capsys):
    out = tmp_path / "dir"
    (out / "run.h5").mkdir(parents=True)
    (out / "run.h5" / "precious.dat").write_text("x")
    assert main(["run", "thesis", "--out", str(out), *QUICK, "--force"]) == 2
    assert "is not a file written by slipsim" in _one_line(capsys.readouterr().err)
    assert (out / "run.h5" / "precious.dat").read_text() == "x"

    for name, make in (("text", lambda p: p.write_text("my notes")),
                       ("foreign", lambda p: h5py.File(p, "w").create_dataset("x", data=[1, 2]))):
        other = tmp_path / name
        other.mkdir()
        make(other / "run.h5")
        before = _snapshot(other)
        assert main(["run", "thesis", "--out", str(other), *QUICK, "--force"]) == 2
        assert "is not an HDF5 run file written by slipsim" in _one_line(capsys.readouterr().err)
        assert _snapshot(other) == before


def test_force_replaces_a_killed_runs_partial_file(tmp_path, capsys):
    p = subprocess.Popen([sys.executable, str(HERE / "h5md_writer_proc.py"), "hold",
                          str(tmp_path / "killed"), "10"], env=dict(os.environ, PYTHONPATH=SRC),
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "flushed"
    p.kill()
    p.wait()
    assert main(["run", "thesis", "--out", str(tmp_path / "killed"), *QUICK, "--force"]) == 0
    assert slipsim.open_run(tmp_path / "killed").series.sizes["time"] == 31


@pytest.mark.parametrize("out", ["/proc/slipsim-test", "/sys/slipsim-test", "FILE/sub",
                                 "x" * 300])
def test_run_into_an_unwritable_output_is_one_line_exit_2(tmp_path, capsys, out):
    (tmp_path / "FILE").write_text("a file\n")
    out = out.replace("FILE", str(tmp_path / "FILE")) if "FILE" in out else out
    if out.startswith("x"):
        out = str(tmp_path / out)
    assert main(["run", "thesis", "--out", out, *QUICK]) == 2
    assert _last_line(capsys.readouterr().err).startswith("slipsim: error: --out: ")


def test_outputs_of_the_readers_that_cannot_be_written_are_one_line(real_run, tmp_path, capsys):
    (tmp_path / "FILE").write_text("a file\n")
    for cmd in (["report", "--out", str(tmp_path / "FILE" / "r.html")],
                ["plot", "--quiet", "--figure", "velocity", "--out", "/proc/slipsim-test"],
                ["export-vtk", "--quiet", "--out", str(tmp_path / ("y" * 300))],
                ["animate", "--quiet", "--format", "gif", "--out", "/sys/slipsim.gif"]):
        assert main([cmd[0], str(real_run), *cmd[1:]]) == 2, cmd
        assert _one_line(capsys.readouterr().err).startswith("slipsim: error: "), cmd


def test_a_full_stdout_is_one_line_exit_3(real_run):
    with open("/dev/full", "w") as full:
        p = subprocess.run([sys.executable, "-m", "slipsim", "analyze", str(real_run), "--json"],
                           env=dict(os.environ, PYTHONPATH=SRC), stdout=full,
                           stderr=subprocess.PIPE, text=True, timeout=120)
    assert p.returncode == 3, p.stderr
    assert _one_line(p.stderr) == "slipsim: error: stdout: No space left on device"


@pytest.mark.parametrize("argv, code, text", [
    (["analyze", "RUN", "--set", "segment_time=1e400"], 2, "--set segment_time: must be a finite"),
    (["animate", "RUN", "--fps", "1e-9", "--quiet"], 2, "--fps: must be in [0.1, 1000]"),
    (["study", "onset", "--time", "inf", "--out", "STUDY"], 2, "--time: must be a finite time"),
    (["study", "onset", "--time", "1e-6", "--no-sensitivity", "--quiet", "--out", "STUDY"], 2,
     "--time: the onset run must reach a global slip"),
    (["info", "thesis", "--set", "seed=" + "9" * 5_000_000], 2, "seed: must be an integer in [0, "),
])
def test_options_out_of_range_are_one_line_naming_the_option(real_run, tmp_path, capsys, argv,
                                                             code, text):
    argv = [str(real_run) if a == "RUN" else str(tmp_path / "s") if a == "STUDY" else a
            for a in argv]
    assert main(argv) == code
    line = _last_line(capsys.readouterr().err)
    assert text in line and len(line) < 1000, line[:300]


def test_the_table_form_of_set_drops_the_exclusive_partner_like_the_dotted_form():
    from slipsim.model.parameters import load_config

    for override in ("run={steps=10}", "run.steps=10"):
        cfg = load_config("thesis", [override])  # the preset gives run.time
        assert (cfg.run.steps, cfg.run.time) == (10, None), override
    assert load_config("thesis", ["material={density=1000.0}"]).material.l0 is None
    for overrides in (["run.steps=10", "run.time=1.0"], ["run={steps=10}", "run.time=1.0"]):
        with pytest.raises(slipsim.errors.ConfigError, match="give either steps or time"):
            load_config(None, overrides)  # both given by the user: neither is dropped


def test_sigterm_stops_animate_without_leaving_a_temporary_file(real_run, tmp_path):
    out = tmp_path / "a.gif"
    p = subprocess.Popen([sys.executable, "-m", "slipsim", "animate", str(real_run), "--out", str(out),
                          "--every", "1", "--fps", "5", "--view", "3d"],
                         env=dict(os.environ, PYTHONPATH=SRC), stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(tmp_path.glob(".a.*")):
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    if p.returncode == 0:
        pytest.skip("the animation finished before SIGTERM arrived")
    assert p.returncode == 130, err
    assert list(tmp_path.iterdir()) == []
    assert "Traceback" not in err


def test_derived_values_that_overflow_are_refused_naming_the_settings(capsys):
    for setting, named in (("material.youngs_modulus=1e308", "material.youngs_modulus"),
                           ("material.particle_mass=1e-320", "run.steps / run.time"),
                           ("run.steps=100000000000000000000000000000", "run.steps"),
                           ("slider.nx=10000", "slider.nx")):
        argv = ["info", "thesis", "--json", "--set", setting]
        if setting.startswith("slider"):
            argv += ["--set", "slider.ny=10000", "--set", "slider.nz=10000"]
        assert main(argv) == 2, setting
        line = _one_line(capsys.readouterr().err)
        assert named in line and "(got " in line, line
    assert main(["info", "thesis", "--json"]) == 0
    assert "Infinity" not in capsys.readouterr().out


def test_np_int64_holds_every_accepted_seed():
    from slipsim.model.parameters import load_config

    assert np.int64(load_config(None, ["seed=9223372036854775807"]).seed) == 2**63 - 1


def test_enospc_of_an_output_is_exit_3(real_run, tmp_path, monkeypatch, capsys):
    import slipsim.io.files as files

    def full(*a, **kw):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(tmp_path / "report.html"))

    monkeypatch.setattr(files.os, "fsync", full)
    assert main(["report", str(real_run), "--out", str(tmp_path / "report.html")]) == 3
    assert _one_line(capsys.readouterr().err).endswith("report.html: No space left on device")


def test_run_into_a_read_only_file_system_is_one_line_exit_2(tmp_path, capsys):
    mnt = tmp_path / "ro"
    mnt.mkdir()
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("mounting a file system needs root")
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        for out in (mnt, mnt / "new"):
            assert main(["run", "thesis", "--out", str(out), *QUICK]) == 2
            line = _last_line(capsys.readouterr().err)
            assert line.startswith("slipsim: error: --out: cannot ") and "Read-only" in line, line
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


def test_an_interrupt_a_library_wraps_in_another_error_still_exits_130(monkeypatch, capsys):
    # SIGTERM during matplotlib's import surfaces as a RuntimeError from a class body
    import slipsim.cli as cli

    def wrapped(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise RuntimeError("Error calling __set_name__") from exc

    monkeypatch.setitem(cli.COMMANDS, "info", cli.COMMANDS["info"]._replace(run=wrapped))
    assert cli.main(["info", "thesis"]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
