"""H5MD writer and run reader: layout, schedules, round trip, crash safety, live reading."""
from __future__ import annotations

import importlib.util
import os
import random
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

from slipsim.io.reader import RunData, open_run
from slipsim.observables import FIELDS, SERIES, SNAPSHOT

HERE = Path(__file__).resolve().parent
PROC = HERE / "h5md_writer_proc.py"
_spec = importlib.util.spec_from_file_location("h5md_writer_proc", PROC)
fake = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fake)

NX, NY, NZ = fake.SHAPE
N = NX * NY * NZ


def _env():
    env = dict(os.environ)
    src = str(HERE.parents[1] / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _run(tmp_path, stop=20, final_step=None, **kw):
    """Drive a writer over steps [0, stop) and a final frame; return the run directory."""
    w = fake.make_writer(tmp_path, **kw)
    fake.drive(w, 0, stop)
    w.report(fake.FakeFrame(stop if final_step is None else final_step), final=True)
    w.close()
    return tmp_path


def _check_values(run: RunData):
    """Every recorded row holds exactly what the fake frame of that step returned."""
    for name in SERIES:
        got = run.series[name].values
        want = np.array([fake.series_value(name, int(s)) for s in run.series.step.values])
        np.testing.assert_array_equal(got, want.reshape(got.shape))
    for name in FIELDS:
        got = run.fields[name].values
        for i, s in enumerate(run.fields.step.values):
            np.testing.assert_array_equal(got[i], fake.field_value(name, int(s), run.shape[0], run.shape[1]))
    n = run.shape[0] * run.shape[1] * run.shape[2]
    for i, s in enumerate(run.snapshots.step.values):
        np.testing.assert_array_equal(run.snapshots.position.values[i], fake.positions(int(s), n))
        np.testing.assert_array_equal(run.snapshots.velocity.values[i], fake.velocities(int(s), n))
        np.testing.assert_array_equal(run.snapshots.force.values[i], fake.forces(int(s), n))
        np.testing.assert_array_equal(run.snapshots.contacts.values[i], fake.contacts(int(s), n))
    for ds in (run.series, run.fields, run.snapshots):
        np.testing.assert_allclose(ds.time.values, ds.step.values * fake.DT)
        assert np.all(np.diff(ds.step.values) > 0)


def _text(v):
    """A string attribute as str (run files store fixed-length UTF-8 strings: bytes in h5py)."""
    return v.decode("utf-8") if isinstance(v, bytes) else v


def test_h5md_root_creator_author_and_unit_attributes(tmp_path):
    _run(tmp_path)
    with h5py.File(tmp_path / "run.h5", "r") as f:  # a cleanly closed file opens without SWMR
        attrs = lambda obj: {k: _text(v) for k, v in obj.attrs.items()}  # noqa: E731
        assert list(attrs(f["h5md"])["version"]) == [1, 1]
        assert attrs(f["h5md/creator"])["name"] == "slipsim"
        assert attrs(f["h5md/creator"])["version"] == "0.1.0-test"
        assert attrs(f["h5md/author"])["name"]
        for name, q in SERIES.items():
            assert attrs(f[f"observables/{name}/value"])["unit"] == q.unit
            assert attrs(f[f"observables/{name}/time"])["unit"] == "s"
        for name, q in FIELDS.items():
            assert attrs(f[f"observables/bottom/{name}/value"])["unit"] == q.unit
        for name, q in SNAPSHOT.items():
            assert attrs(f[f"particles/slider/{name}/value"])["unit"] == q.unit
        for part in ("slider", "base"):
            box = f[f"particles/{part}/box"]
            assert box.attrs["dimension"] == 3
            assert [b.decode() if isinstance(b, bytes) else b for b in box.attrs["boundary"]] == ["none"] * 3
        assert attrs(f["particles/base/position"])["unit"] == "m"
        p = f["parameters"]
        assert p.attrs["seed"] == 1234 and attrs(p)["version"] == "0.1.0-test"
        assert (p.attrs["nx"], p.attrs["ny"], p.attrs["nz"]) == fake.SHAPE
        assert p["config_json"].asstr()[()] == fake.CONFIG_JSON
        assert dict(p["derived"].attrs) == fake.DERIVED


def test_dataset_shapes_dtypes_and_resizable_chunking(tmp_path):
    _run(tmp_path, stop=20)  # series every 1 -> 0..19 + final 20; fields 0,3..18 + 20; snaps 0,5,10,15,20
    n_series, n_fields, n_snaps = 21, 8, 5
    with h5py.File(tmp_path / "run.h5", "r") as f:
        for name, q in SERIES.items():
            g = f[f"observables/{name}"]
            assert g["value"].shape == ((n_series, 3) if q.vector else (n_series,))
            assert g["step"].shape == g["time"].shape == (n_series,)
        for name, q in FIELDS.items():
            g = f[f"observables/bottom/{name}"]
            assert g["value"].shape == (n_fields, NY, NX) + ((3,) if q.vector else ())
            assert g["step"].shape == (n_fields,)
        for name, q in SNAPSHOT.items():
            g = f[f"particles/slider/{name}"]
            assert g["value"].shape == (n_snaps, N) + ((3,) if q.vector else ())
            assert g["step"].shape == (n_snaps,)
        assert f["particles/base/position"].shape == (10, 3)

        def datasets(group):
            out = []
            group.visititems(lambda k, o: out.append(o) if isinstance(o, h5py.Dataset) else None)
            return out

        for d in datasets(f["observables"]) + datasets(f["particles/slider"]):
            assert d.chunks is not None and d.maxshape[0] is None
            assert d.dtype == (np.int64 if d.name.endswith("/step") else np.float64)


def test_step_zero_and_final_recorded_by_every_schedule_without_duplicates(tmp_path):
    # final on a multiple of every schedule: recorded once, not twice
    _run(tmp_path, stop=30, final_step=30, series_every=10, field_every=15, snapshot_every=6)
    run = open_run(tmp_path)
    assert list(run.series.step.values) == [0, 10, 20, 30]
    assert list(run.fields.step.values) == [0, 15, 30]
    assert list(run.snapshots.step.values) == [0, 6, 12, 18, 24, 30]


def test_final_frame_recorded_even_off_schedule(tmp_path):
    _run(tmp_path, stop=23, final_step=23, series_every=10, field_every=7, snapshot_every=100)
    run = open_run(tmp_path)
    assert list(run.series.step.values) == [0, 10, 20, 23]
    assert list(run.fields.step.values) == [0, 7, 14, 21, 23]
    assert list(run.snapshots.step.values) == [0, 23]


def test_every_zero_switches_output_off_except_final_frame(tmp_path):
    w = fake.make_writer(tmp_path, series_every=4, field_every=0, snapshot_every=0)
    assert [w.next_step(s) for s in (0, 1, 4, 5)] == [0, 4, 4, 8]
    f0 = fake.FakeFrame(0)
    w.report(f0)
    assert f0.calls == {"series": 1, "fields": 0, "positions": 0, "velocities": 0,
                        "forces": 0, "contacts": 0}  # output is lazy
    fake.drive(w, 1, 12)
    w.report(fake.FakeFrame(12), final=True)
    w.report(fake.FakeFrame(12), final=True)  # a repeated final frame is not recorded twice
    w.close()
    run = open_run(tmp_path)
    assert list(run.series.step.values) == [0, 4, 8, 12]
    assert list(run.fields.step.values) == [12]
    assert list(run.snapshots.step.values) == [12]
    _check_values(run)


def test_all_outputs_off_gives_empty_datasets_not_errors(tmp_path):
    w = fake.make_writer(tmp_path, series_every=0, field_every=0, snapshot_every=0,
                         base=np.zeros((0, 3)))
    assert w.next_step(0) is None
    w.close()  # no final frame at all, e.g. a run that failed before its first step
    run = open_run(tmp_path)
    assert run.series.sizes["time"] == 0 and set(run.series.data_vars) == set(SERIES)
    assert run.series["piston_force"].shape == (0, 3)
    assert run.fields["velocity"].shape == (0, NY, NX, 3)
    assert run.snapshots.position.shape == (0, N, 3)
    assert run.base_positions.shape == (0, 3)


def test_round_trip_values_coords_and_units_through_open_run(tmp_path):
    _run(tmp_path, stop=20)
    run = open_run(tmp_path / "run.h5")  # a file path works as well as the directory
    assert isinstance(run, RunData)
    _check_values(run)
    s = run.series
    assert s.time.attrs["unit"] == "s" and s.sizes["time"] == 21
    for name, q in SERIES.items():
        assert s[name].dims == (("time", "component") if q.vector else ("time",))
        assert s[name].attrs["unit"] == q.unit and s[name].attrs["description"] == q.description
    assert list(s.component.values) == ["x", "y", "z"]
    fl = run.fields
    assert fl["speed"].dims == ("time", "y", "x")
    assert fl["velocity"].dims == ("time", "y", "x", "component")
    np.testing.assert_allclose(fl.x.values, np.arange(NX) * fake.DERIVED["l0"])
    np.testing.assert_allclose(fl.y.values, np.arange(NY) * fake.DERIVED["l0"])
    assert list(fl.ix.values) == list(range(NX)) and list(fl.iy.values) == list(range(NY))
    assert fl.x.attrs["unit"] == "m" and fl["height"].attrs["unit"] == "m"
    # label-based selection uses the coords: value at (ix=2, iy=3) of step 3
    assert fl["height"].sel(x=2 * 0.25, y=3 * 0.25).isel(time=1).item() == 3 + 30 + 0.2 + 1000 * 4
    sn = run.snapshots
    assert sn.position.dims == ("time", "particle", "component") and sn.position.attrs["unit"] == "m"
    assert sn.velocity.attrs["unit"] == "m/s"
    p = 1 + NX * 2 + NX * NY * 1  # particle index i + nx*j + nx*ny*k
    assert (sn.ix[p].item(), sn.iy[p].item(), sn.iz[p].item()) == (1, 2, 1)
    np.testing.assert_array_equal(run.base_positions, fake.base_positions())
    assert run.config == tomllib.loads(fake.CONFIG_TOML)
    assert run.derived == fake.DERIVED
    assert (run.version, run.seed, run.shape) == ("0.1.0-test", 1234, fake.SHAPE)


def test_config_toml_file_written_and_equal_to_stored_string(tmp_path):
    _run(tmp_path)
    on_disk = (tmp_path / "config.toml").read_text(encoding="utf-8")
    assert on_disk == fake.CONFIG_TOML == open_run(tmp_path).config_toml
    assert sorted(p.name for p in tmp_path.iterdir()) == ["config.toml", "run.h5"]  # no temp files left


def test_run_files_get_the_usual_permissions_not_those_of_a_temporary_file(tmp_path):
    old = os.umask(0o022)
    try:
        _run(tmp_path)
    finally:
        os.umask(old)
    for name in ("run.h5", "config.toml"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o644, name


def test_existing_run_h5_raises_file_exists_error(tmp_path):
    (tmp_path / "run.h5").write_bytes(b"precious")
    with pytest.raises(FileExistsError):
        fake.make_writer(tmp_path)
    assert (tmp_path / "run.h5").read_bytes() == b"precious"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".run.h5")]


def test_buffered_rows_are_written_in_batches_not_per_frame(tmp_path):
    w = fake.make_writer(tmp_path, flush_seconds=3600.0)
    fake.drive(w, 0, 10)
    assert w._series.pending == 10 and w._series.written == 0  # nothing written yet
    w.flush()
    assert w._series.pending == 0 and w._series.written == 10
    w.close()
    w.close()  # idempotent
    with pytest.raises(RuntimeError):
        w.report(fake.FakeFrame(99))


def test_frame_with_wrong_shape_is_rejected(tmp_path):
    class Bad(fake.FakeFrame):
        def positions(self):
            return np.zeros((N - 1, 3))

    with fake.make_writer(tmp_path) as w:
        with pytest.raises(ValueError, match="position"):
            w.report(Bad(0))


def test_buffer_copies_arrays_so_later_changes_to_state_do_not_leak(tmp_path):
    state = fake.positions(0, N).copy()

    class Live(fake.FakeFrame):
        def positions(self):
            return state  # a view of live engine state

    w = fake.make_writer(tmp_path, snapshot_every=1, flush_seconds=3600.0)
    w.report(Live(0))
    state += 1.0
    w.close()
    np.testing.assert_array_equal(open_run(tmp_path).snapshots.position.values[0], fake.positions(0, N))


@pytest.mark.parametrize("delay", [0.05, 0.2, 0.45, 0.7, 1.0, 1.6])
def test_sigkill_mid_run_leaves_readable_consistent_file(tmp_path, delay):
    # jitter the moment so that repeated runs hit different points of a flush
    delay += random.uniform(0.0, 0.05)
    proc = subprocess.Popen([sys.executable, str(PROC), "loop", str(tmp_path)], env=_env(),
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "started"
        time.sleep(delay)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    assert proc.returncode == -signal.SIGKILL
    run = open_run(tmp_path)
    # every schedule: step/time/value agree in length, steps increase, values are exact
    for ds in (run.series, run.fields, run.snapshots):
        assert all(v.sizes["time"] == ds.sizes["time"] for v in ds.data_vars.values())
    assert list(run.series.step.values) == list(range(run.series.sizes["time"]))
    assert list(run.fields.step.values) == list(range(0, 2 * run.fields.sizes["time"], 2))
    assert list(run.snapshots.step.values) == list(range(0, 3 * run.snapshots.sizes["time"], 3))
    _check_values(run)
    if delay > 0.4:  # with flush_seconds=0 the writer commits every frame
        assert run.series.sizes["time"] > 0


def test_reading_while_writer_is_still_open_in_another_process(tmp_path):
    proc = subprocess.Popen([sys.executable, str(PROC), "hold", str(tmp_path), "20"], env=_env(),
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "flushed"
        live = open_run(tmp_path)  # writer holds the file open in SWMR mode
        assert list(live.series.step.values) == list(range(20))
        assert list(live.fields.step.values) == [0, 3, 6, 9, 12, 15, 18]
        assert list(live.snapshots.step.values) == [0, 5, 10, 15]
        _check_values(live)
        proc.stdin.write("go\n")
        proc.stdin.flush()
        assert proc.stdout.readline().strip() == "closed"
        assert proc.wait(20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    done = open_run(tmp_path)
    assert list(done.series.step.values) == list(range(41))
    assert list(done.snapshots.step.values) == [0, 5, 10, 15, 20, 25, 30, 35, 40]
    _check_values(done)
