"""`slipsim run`: outputs, overwrite policy, failures and interruptions (as a user sees them)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import h5py
import numpy as np

import slipsim
from slipsim.cli import main
from slipsim.model.parameters import load_config

SRC = Path(slipsim.__file__).resolve().parents[1]
QUICK = ["--set", "slider.nx=5", "--set", "slider.ny=4", "--set", "slider.nz=3",
         "--set", "run.steps=300", "--set", "run.settle_time=0", "--set", "output.series_every=10",
         "--set", "output.field_every=50", "--set", "output.snapshot_every=100",
         "--set", "output.field_every_slipping=0"]


def _env_with_src():
    return dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def slipsim_process(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "slipsim", *args], env=_env_with_src(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def test_run_writes_h5md_with_config_version_seed_and_every_schedule_bounds(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "thesis", "--out", str(out), "--quiet", "--set", "seed=5", *QUICK]) == 0
    run = slipsim.open_run(out)
    assert run.seed == 5 and run.version == slipsim.__version__
    assert run.series.step.values[0] == 0 and run.series.step.values[-1] == 300
    assert run.fields.step.values.tolist() == [0, 50, 100, 150, 200, 250, 300]
    assert run.snapshots.step.values.tolist() == [0, 100, 200, 300]
    assert run.fields.speed.shape == (7, 4, 5)
    assert run.snapshots.position.shape == (4, 60, 3)
    # the stored configuration is the resolved one and reloads to the same config
    stored = load_config(out / "config.toml")
    assert stored == load_config("thesis", [q for q in QUICK if q != "--set"] + ["seed=5"])
    assert tomllib.loads((out / "config.toml").read_text())["seed"] == 5
    with h5py.File(out / "run.h5", "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1]
        assert f["observables/com_velocity/value"].attrs["unit"] in ("m/s", b"m/s")
    assert "done: 300 steps" in capsys.readouterr().out


def test_existing_output_is_never_overwritten_without_force(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "thesis", "--out", str(out), "--quiet", *QUICK]) == 0
    before = (out / "run.h5").read_bytes()
    capsys.readouterr()
    assert main(["run", "thesis", "--out", str(out), "--quiet", *QUICK]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--force" in err and "Traceback" not in err
    assert (out / "run.h5").read_bytes() == before
    assert main(["run", "thesis", "--out", str(out), "--quiet", "--force", *QUICK,
                 "--set", "seed=9"]) == 0
    assert slipsim.open_run(out).seed == 9


def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "never"
    p = slipsim_process("run", "thesis", "--out", str(out), "--set", "slider.nx=1")
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 2
    assert stderr.strip().count("\n") == 0 and "slider.nx" in stderr and "Traceback" not in stderr
    assert not out.exists()


def test_blow_up_exits_3_naming_quantity_particle_step_and_time_and_keeps_data(tmp_path):
    out = tmp_path / "boom"
    d = slipsim.derive(load_config("thesis"))
    p = slipsim_process("run", "thesis", "--out", str(out), "--quiet",
                        "--set", f"integrator.dt={2.5 / d.omega_max!r}",
                        "--set", "integrator.allow_unstable=true", "--set", "damping.q=0",
                        "--set", "run.steps=5000", "--set", "output.series_every=1")
    _, stderr = p.communicate(timeout=300)
    assert p.returncode == 3, stderr
    line = stderr.strip().splitlines()[-1]
    assert line.startswith("slipsim: error: simulation blew up at step ")
    assert "particle" in line and "t = " in line and "Traceback" not in stderr
    assert ("not finite" in line or "left the domain" in line or "compressed" in line)
    step = int(line.split("at step ")[1].split()[0])
    assert step < 5000
    run = slipsim.open_run(out)          # the data so far stays readable
    steps = run.series.step.values
    assert len(steps) > 0 and steps.max() < step
    assert np.all(np.isfinite(run.series.energy_kinetic.values))


def wait_for_frames(out: Path, timeout: float = 120.0) -> None:
    start = time.monotonic()
    while time.monotonic() - start < timeout:
        try:
            if slipsim.open_run(out).series.sizes.get("time", 0) > 0:
                return
        except Exception:  # noqa: BLE001 - not created yet
            pass
        time.sleep(0.5)
    raise AssertionError("the run never flushed a frame")


LONG = ["--set", "run.time=100", "--set", "output.series_every=10"]


def test_kill_9_during_a_run_leaves_a_readable_file(tmp_path):
    out = tmp_path / "killed"
    p = slipsim_process("run", "thesis", "--out", str(out), *LONG)
    try:
        wait_for_frames(out)
        time.sleep(2.5)                    # past another flush
    finally:
        p.send_signal(signal.SIGKILL)
        p.communicate(timeout=30)
    run = slipsim.open_run(out)
    steps = run.series.step.values
    assert len(steps) > 1 and np.all(np.diff(steps) == 10)
    assert run.series.energy_kinetic.shape[0] == len(steps)


def test_ctrl_c_writes_a_checkpoint_exits_75_and_adds_no_frame_off_schedule(tmp_path):
    out = tmp_path / "interrupted"
    p = slipsim_process("run", "thesis", "--out", str(out), *LONG)
    wait_for_frames(out)
    p.send_signal(signal.SIGINT)
    _, stderr = p.communicate(timeout=60)
    assert p.returncode == 75
    assert "stopped at step" in stderr and "--resume" in stderr and "Traceback" not in stderr
    assert slipsim.runner.has_checkpoint(out)
    run = slipsim.open_run(out)
    # the frames on schedule up to the checkpoint, and no "final" one (a resumed run lacks it)
    assert np.all(run.series.step.values % 10 == 0) and len(run.series.step) > 1
    assert np.all(run.snapshots.step.values % 5000 == 0)


def test_a_subcommand_parses_the_same_when_only_its_own_arguments_are_built():
    from slipsim.cli import COMMANDS, _command_of, build_parser

    argv = ["--debug", "run", "thesis", "--out", "x", "--set", "seed=5", "--quiet"]
    assert _command_of(argv) == "run"
    assert vars(build_parser("run").parse_args(argv)) == vars(build_parser().parse_args(argv))
    # every subcommand is still listed, so an unbuilt one is not "invalid choice"
    lean = build_parser("run")
    listed = next(a for a in lean._actions if a.dest == "command").choices
    assert set(listed) == set(COMMANDS)
    assert _command_of(["--version"]) is None and _command_of(["no-such-command"]) is None


def test_slipsim_run_does_not_import_the_other_subcommands_modules():
    code = ("import sys; from slipsim.cli import main; main(['run', '--help']); "
            "print(sorted(m for m in sys.modules if m.startswith(('slipsim.analysis', "
            "'slipsim.sweep', 'slipsim.studies', 'slipsim.bench', 'slipsim.viz'))))")
    assert _python(code, check=True).stdout.strip().splitlines()[-1] == "[]"


def _python(code, **kw):
    return subprocess.run([sys.executable, "-c", code], env=_env_with_src(), capture_output=True,
                          text=True, timeout=600, **kw)


def test_the_console_script_skips_the_teardown_but_runs_the_exit_handlers_and_flushes(tmp_path):
    # an object that says when the interpreter's teardown collects it: never, here
    setup = ("import atexit, sys; atexit.register(lambda: print('exit handler ran')); "
             "T = type('T', (), {'__del__': lambda self: print('teardown')}); kept = T(); ")
    done = _python(setup + "sys.argv = ['slipsim', 'info', 'thesis', '--json']; "
                   "from slipsim.cli import console; console()")
    assert done.returncode == 0
    *info, last = done.stdout.splitlines()
    assert last == "exit handler ran" and json.loads("\n".join(info))["l0"] > 0
    refused = _python(setup + "sys.argv = ['slipsim', 'run', 'thesis', "
                      f"'--out', {str(tmp_path)!r}, "
                      "'--set', 'run.steps=-1']; from slipsim.cli import console; console()")
    assert refused.returncode == 2 and refused.stdout == "exit handler ran\n"
    assert len(refused.stderr.splitlines()) == 1 and "run.steps" in refused.stderr


def test_the_console_script_leaves_the_exit_to_python_while_another_thread_runs():
    thread = ("import sys, threading, time; "
              "threading.Thread(target=lambda: (time.sleep(0.5), print('thread done'))).start(); ")
    done = _python(thread + "sys.argv = ['slipsim', '--version']; "
                   "from slipsim.cli import console; console()")
    assert done.returncode == 0 and done.stdout.splitlines()[-1] == "thread done"


def test_a_run_loads_numbas_blas_check_without_importing_scipy_linalg(tmp_path):
    out = tmp_path / "run"
    code = ("import sys; from slipsim.cli import main; "
            f"code = main(['run', 'thesis', '--out', {str(out)!r}, '--quiet', *{QUICK!r}]); "
            "from numba.np import arraymath; "
            "print(code, 'scipy.linalg' in sys.modules, arraymath._HAVE_BLAS)")
    assert _python(code, check=True).stdout.splitlines()[-1].split() == ["0", "False", "True"]


def test_the_blas_module_loaded_for_numba_serves_numba_and_scipy_as_imported_usually():
    code = ("import sys; from slipsim.cli import _preload_blas_check; "
            "first, again = _preload_blas_check(), _preload_blas_check(); "
            "import numba, numpy as np; "
            "dot = numba.njit(lambda a, b: np.dot(a, b)); "
            "a = np.arange(6.0).reshape(2, 3); "
            "assert (dot(a, a.T) == a @ a.T).all(); "
            "from scipy.linalg import cython_blas; import scipy.linalg, scipy.optimize; "
            "x = np.arange(5.0); fit = scipy.optimize.curve_fit(lambda x, k: k * x, x, 3 * x); "
            "print(first, again, cython_blas is sys.modules['scipy.linalg.cython_blas'], "
            "round(float(fit[0][0]), 9), float(scipy.linalg.solve(np.eye(2), np.ones(2))[0]))")
    assert _python(code, check=True).stdout.split() == ["True", "False", "True", "3.0", "1.0"]


def test_rerunning_over_a_run_with_force_does_not_import_xarray(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "thesis", "--out", str(out), "--quiet", *QUICK]) == 0
    code = ("import sys; from slipsim.cli import main; "
            f"code = main(['run', 'thesis', '--out', {str(out)!r}, '--force', '--quiet', "
            f"*{QUICK!r}]); "
            "print(code, 'xarray' in sys.modules)")
    assert _python(code, check=True).stdout.splitlines()[-1].split() == ["0", "False"]


def test_a_command_that_runs_no_engine_does_not_load_scipy_for_numba():
    code = ("import sys; from slipsim.cli import main; code = main(['info', 'thesis']); "
            "print(code, 'scipy.linalg.cython_blas' in sys.modules)")
    assert _python(code, check=True).stdout.splitlines()[-1].split() == ["0", "False"]
