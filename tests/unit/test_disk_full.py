"""A full disk stops a run with one line naming the file and the cause (exit 3), never a
crash, and every frame flushed before stays readable: on a real small tmpfs where the test
may mount one (root), and with ENOSPC injected into the space reservation everywhere."""
from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import pytest

import slipsim
from slipsim.cli import main
from slipsim.errors import DiskFull

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import h5md_writer_proc as fake  # noqa: E402

RUN = ["run", "thesis", "--quiet", "--set", "slider.nx=5", "--set", "slider.ny=4",
       "--set", "slider.nz=3", "--set", "run.steps=30000000", "--set", "output.series_every=10",
       "--set", "output.field_every=100", "--set", "output.snapshot_every=500"]


@pytest.fixture
def small_tmpfs(tmp_path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=12m", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {p.stderr.strip()}")
    yield mnt
    subprocess.run(["umount", str(mnt)], check=True)


def _check_stopped(stderr: str, out: Path) -> None:
    assert "Traceback" not in stderr and "Segmentation" not in stderr
    line = stderr.strip().splitlines()[-1]
    assert line.startswith(f"slipsim: error: {out / 'run.h5'}: No space left on device"), line
    run = slipsim.open_run(out)
    assert run.series.sizes["time"] > 0 and run.fields.sizes["time"] > 0
    assert line.endswith(f"frames up to step {run.series.step.values[-1]} are kept")


def test_a_full_tmpfs_stops_the_run_with_exit_3_and_keeps_the_flushed_frames(small_tmpfs):
    out = small_tmpfs / "run"
    src = str(Path(slipsim.__file__).resolve().parents[1])
    p = subprocess.run([sys.executable, "-m", "slipsim", *RUN, "--out", str(out)],
                       env=dict(os.environ, PYTHONPATH=src), capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 3, p.stderr[-3000:]
    _check_stopped(p.stderr, out)


def _fail_after(monkeypatch, calls: int) -> None:
    real, count = os.posix_fallocate, [0]

    def posix_fallocate(fd, offset, length):
        count[0] += 1
        if count[0] > calls:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd, offset, length)

    monkeypatch.setattr(os, "posix_fallocate", posix_fallocate)


@pytest.mark.skipif(not hasattr(os, "posix_fallocate"), reason="no posix_fallocate")
def test_enospc_stops_the_run_with_exit_3_and_keeps_the_flushed_frames(tmp_path, monkeypatch,
                                                                       capsys):
    _fail_after(monkeypatch, 3)  # the empty file, then two flushes
    out = tmp_path / "run"
    assert main([*RUN, "--out", str(out)]) == 3
    _check_stopped(capsys.readouterr().err, out)


@pytest.mark.skipif(not hasattr(os, "posix_fallocate"), reason="no posix_fallocate")
def test_enospc_in_the_writer_drops_only_the_unflushed_rows(tmp_path, monkeypatch):
    w = fake.make_writer(tmp_path, flush_seconds=1e9)
    fake.drive(w, 0, 40)
    w.flush()
    _fail_after(monkeypatch, 0)
    fake.drive(w, 40, 80)
    with pytest.raises(DiskFull, match="No space left on device.*frames up to step 39 are kept"):
        w.flush()
    w.close()
    run = slipsim.open_run(tmp_path)
    assert run.series.step.values.tolist() == list(range(40))
    assert os.path.getsize(tmp_path / "run.h5") < 1 << 20  # no reserved space left behind


@pytest.mark.skipif(not hasattr(os, "posix_fallocate"), reason="no posix_fallocate")
def test_enospc_before_the_file_exists_leaves_no_run_file(tmp_path, monkeypatch):
    _fail_after(monkeypatch, 0)
    with pytest.raises(DiskFull, match="No space left on device"):
        fake.make_writer(tmp_path)
    assert not (tmp_path / "run.h5").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["config.toml"]
