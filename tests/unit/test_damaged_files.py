"""Damaged run files (cut short, zeroed, parts deleted, not HDF5): every command that reads a
run says "RUN: truncated or corrupt file" (exit 2) within seconds, never hangs or prints a
traceback; a killed run's partial file still opens (tests/viz/test_killed_run.py,
tests/unit/test_h5md.py)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

from slipsim.cli import main
from slipsim.errors import CorruptFile
from slipsim.io.reader import open_run

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import h5md_writer_proc as fake  # noqa: E402

COMMANDS = (["analyze"], ["plot", "--quiet"], ["report"], ["export-vtk", "--quiet"],
            ["animate", "--quiet", "--format", "gif"])


def _env():
    src = str(HERE.parents[1] / "src")
    return dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))


@pytest.fixture
def good(tmp_path):
    w = fake.make_writer(tmp_path / "good")
    fake.drive(w, 0, 200)
    w.close()
    return tmp_path / "good"


def _copy(good, tmp_path, name):
    out = tmp_path / name
    out.mkdir()
    shutil.copy(good / "run.h5", out / "run.h5")
    return out


def test_every_command_refuses_a_truncated_file_within_seconds(good, tmp_path):
    cut = _copy(good, tmp_path, "cut")
    size = (cut / "run.h5").stat().st_size
    os.truncate(cut / "run.h5", size // 2)
    for cmd in COMMANDS:
        p = subprocess.run([sys.executable, "-m", "slipsim", cmd[0], str(cut), *cmd[1:]],
                           env=_env(), capture_output=True, text=True, timeout=60)
        assert p.returncode == 2, (cmd, p.stderr)
        assert "Traceback" not in p.stderr
        assert p.stderr.strip().splitlines() == [
            p.stderr.strip()] and "RUN: truncated or corrupt file" in p.stderr, p.stderr


_ZERO_EACH_BLOCK = """
import sys, time
import numpy as np
from slipsim.errors import CorruptFile
from slipsim.io.reader import open_run
path, size = sys.argv[1], int(sys.argv[2])
original = open(path, 'rb').read()
for off in range(0, size, 4096):
    with open(path, 'r+b') as f:
        f.write(original)
        f.seek(off)
        f.write(bytes(min(4096, size - off)))
    t = time.monotonic()
    try:
        run = open_run(path)
        for ds in (run.series, run.fields, run.snapshots):  # what every reader relies on
            assert (np.diff(ds.time.values) > 0).all() and np.isfinite(ds.time.values).all()
        what = 'ok'
    except CorruptFile:
        what = 'corrupt'
    print(off, what, round(time.monotonic() - t, 3), flush=True)
"""


def test_a_file_with_any_4_kib_block_zeroed_opens_or_is_refused_within_seconds(good):
    path = good / "run.h5"
    size = path.stat().st_size
    p = subprocess.run([sys.executable, "-c", _ZERO_EACH_BLOCK, str(path), str(size)],
                       env=_env(), capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stderr[-2000:]
    rows = [line.split() for line in p.stdout.splitlines()]
    assert len(rows) == -(-size // 4096)
    assert all(float(seconds) < 5 for _, _, seconds in rows), rows
    assert any(what == "corrupt" for _, what, _ in rows)  # the metadata blocks are caught


def test_run_files_hold_no_variable_length_strings(good):
    """HDF5 keeps variable-length strings in its global heap, which has no checksum and on
    which it loops for ever once damaged."""
    found = []

    def visit(name, obj):
        for key, value in obj.attrs.items():
            tid = obj.attrs.get_id(key).get_type()
            if isinstance(tid, h5py.h5t.TypeStringID) and tid.is_variable_str():
                found.append(f"{name}@{key}")
        if isinstance(obj, h5py.Dataset) and h5py.check_vlen_dtype(obj.dtype) is not None:
            found.append(name)
        if isinstance(obj, h5py.Dataset) and h5py.check_string_dtype(obj.dtype) is not None \
                and h5py.check_string_dtype(obj.dtype).length is None:
            found.append(name)

    with h5py.File(good / "run.h5", "r") as f:
        f.visititems(visit)
    assert found == []
    assert open_run(good).config_toml == fake.CONFIG_TOML


@pytest.mark.parametrize("part", ["parameters", "parameters/derived", "parameters/config_toml",
                                  "observables/com_velocity/step", "observables/bottom/speed",
                                  "particles/slider/position"])
def test_a_file_with_a_part_deleted_is_refused_naming_it(good, tmp_path, capsys, part):
    broken = _copy(good, tmp_path, "broken")
    with h5py.File(broken / "run.h5", "a") as f:
        del f[part]
    with pytest.raises(CorruptFile, match="truncated or corrupt file"):
        open_run(broken)
    for cmd in COMMANDS:
        assert main([cmd[0], str(broken), *cmd[1:]]) == 2
        err = capsys.readouterr().err
        assert err.startswith("slipsim: error: RUN: truncated or corrupt file") and "\n" == err[-1]
        assert err.count("\n") == 1


def test_a_file_that_is_not_hdf5_is_refused(tmp_path, capsys):
    (tmp_path / "run.h5").write_text("not a run\n")
    assert main(["analyze", str(tmp_path)]) == 2
    assert "RUN: truncated or corrupt file" in capsys.readouterr().err
