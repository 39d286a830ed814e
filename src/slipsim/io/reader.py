"""Reading a run back: ``open_run(path) -> RunData`` with xarray datasets.

Works on finished runs, on runs still being written (the writer uses SWMR) and on runs
whose writer was killed: the file is opened read-only in SWMR-read mode without file
locking, and each schedule is cut to the rows whose ``step`` was committed (see
:mod:`slipsim.io.h5md`).  Everything is loaded into memory and the file is closed.

A truncated, damaged or foreign file raises :class:`~slipsim.errors.CorruptFile` within a
second.  HDF5 re-reads checksummed metadata of a SWMR file after a mismatch (a live writer
may be half-way through writing it), sleeping 1, 2, 4, ... ns between its 100 default
attempts: on a file whose metadata is damaged for good that is 2^100 ns, a hang.  We allow
:data:`READ_ATTEMPTS` (at most ~2^25 ns = 34 ms of retrying per damaged entry).  HDF5's own
check of a truncated file (end of file before the end-of-address stored in the superblock)
is skipped in SWMR mode, so it is done here.
"""
from __future__ import annotations

import ctypes
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import h5py
import numpy as np

from slipsim.errors import CorruptFile
from slipsim.io.h5md import RUN_FILE
from slipsim.observables import FIELDS, LAW_FIELDS, SERIES, SNAPSHOT, ZERO_IF_ABSENT

if TYPE_CHECKING:
    # xarray (0.6 s to import, with pandas) is imported where the datasets are built, so that
    # a command that only opens a run file (`run --force`'s check that it is slipsim's) starts fast
    import xarray as xr

__all__ = ["RunData", "open_run"]

COMPONENTS = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class RunData:
    """One run's output, in memory.

    ``series``: dims (time[, component]); ``fields``: (time, y, x[, component]) with
    coords x, y (nominal bottom-layer positions, m), ix, iy; ``snapshots``: position,
    velocity and force (time, particle, component), contacts (time, particle); older runs
    have only position and velocity.  Each has coords ``time`` (s) and ``step``.
    """

    path: Path
    series: xr.Dataset
    fields: xr.Dataset
    snapshots: xr.Dataset
    base_positions: np.ndarray
    config: dict
    derived: dict
    version: str
    seed: int
    shape: tuple[int, int, int] = field(default=(0, 0, 0))
    config_toml: str = ""

    @property
    def directory(self) -> Path:
        return self.path.parent

    def __repr__(self) -> str:
        return (
            f"RunData({str(self.path)!r}, version={self.version!r}, seed={self.seed}, "
            f"shape={self.shape}, series={self.series.sizes.get('time', 0)} frames, "
            f"fields={self.fields.sizes.get('time', 0)} frames, "
            f"snapshots={self.snapshots.sizes.get('time', 0)} frames)"
        )


#: Metadata read attempts in SWMR-read mode (see the module docstring).
READ_ATTEMPTS = 25
#: /parameters/derived values every reader of a run needs (lengths and times).
REQUIRED_DERIVED = ("l0", "dt")


def _set_read_attempts(fapl, attempts: int) -> None:
    """``H5Pset_metadata_read_attempts``, which h5py does not wrap, from the HDF5 library h5py
    links (found through h5py's own extension module); left at HDF5's default if absent."""
    try:
        from h5py import defs

        fn = ctypes.CDLL(defs.__file__).H5Pset_metadata_read_attempts
    except (ImportError, OSError, AttributeError):
        return
    fn.argtypes, fn.restype = [ctypes.c_int64, ctypes.c_uint], ctypes.c_int
    fn(fapl.id, attempts)


def open_h5(path: Path) -> h5py.File:
    """A run file opened for reading, as every reader of slipsim opens it (also ``--force``'s
    check that a file is slipsim's); CorruptFile when it is shorter than it says."""
    # SWMR read: required for a file whose writer is alive or was killed (its superblock
    # still says "open for SWMR write"); no file locking: never wait for, or trip over, the
    # writer's lock (and work on file systems without flock).
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    fapl.set_file_locking(False, True)
    _set_read_attempts(fapl, READ_ATTEMPTS)
    try:
        f = h5py.File(h5py.h5f.open(os.fsencode(path), h5py.h5f.ACC_RDONLY | h5py.h5f.ACC_SWMR_READ,
                                    fapl=fapl))
    except OSError:
        return h5py.File(path, "r", locking=False)  # e.g. a pre-v1.10 format file
    size = os.path.getsize(path)
    if f.id.get_filesize() > size:  # max(end of file, stored end of address)
        f.close()
        raise CorruptFile(f"truncated or corrupt file {path} ({size} bytes, its superblock "
                          "says more)")
    return f


def _corrupt(file: Path, exc: BaseException) -> CorruptFile:
    detail = " ".join(str(exc).split())[:200] or type(exc).__name__
    return CorruptFile(f"truncated or corrupt file {file} ({detail})")


def _scalar(v):
    if isinstance(v, np.ndarray) and v.shape == ():
        v = v[()]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bytes):  # fixed-length strings
        return v.decode("utf-8")
    return v


def _text(ds) -> str:
    v = ds.asstr()[()] if ds.dtype.kind in "OS" else ds[()]
    return _scalar(v)


def _committed(step: np.ndarray) -> int:
    """Rows before the first uncommitted one (step fill value -1) or non-increasing step."""
    bad = step < 0
    if step.size > 1:
        bad[1:] |= np.diff(step) <= 0
    hits = np.flatnonzero(bad)
    return int(hits[0]) if hits.size else int(step.size)


def _read_schedule(parent, names):
    """Read a set of elements sharing one schedule; returns step, time, {name: (value, unit)}."""
    groups = [(n, parent[n]) for n in names if n in parent and isinstance(parent[n], h5py.Group)
              and "value" in parent[n]]
    if not groups:
        return np.zeros(0, np.int64), np.zeros(0), {}
    for n, g in groups:
        for part in ("step", "time"):
            if not isinstance(g.get(part), h5py.Dataset):
                raise CorruptFile(f"truncated or corrupt file {parent.file.filename} "
                                  f"(no {g.name}/{part})")
    # step first: whatever step row is on disk, its time and value rows were flushed before.
    steps = [g["step"][()] for _, g in groups]
    n = min(_committed(s) for s in steps)
    step = steps[0][:n].astype(np.int64)
    for s in steps[1:]:
        if not np.array_equal(s[:n], step):
            raise ValueError(f"{parent.file.filename}: elements of {parent.name} disagree on steps")
    time_ds = groups[0][1]["time"]
    n = min(n, time_ds.shape[0])
    values = {}
    for name, g in groups:
        v = g["value"]
        n = min(n, v.shape[0])
        values[name] = v
    step = step[:n]
    time = time_ds[:n].astype(np.float64)
    if not (np.isfinite(time).all() and (np.diff(time) > 0).all()):  # time = step * dt
        raise CorruptFile(f"truncated or corrupt file {parent.file.filename} "
                          f"(the times of {parent.name} do not increase)")
    out = {name: (np.asarray(v[:n], dtype=np.float64), _scalar(v.attrs.get("unit", ""))) for name, v in values.items()}
    return step, time, out


def _coords(step, time):
    return {
        "time": ("time", time, {"unit": "s", "long_name": "simulated time"}),
        "step": ("time", step, {"long_name": "integration step"}),
    }


def _description(name, quantities):
    q = quantities.get(name)
    return q.description if q is not None else ""


def _ordered(group, known):
    if group is None:
        return []
    present = [k for k in group.keys() if isinstance(group[k], h5py.Group) and "value" in group[k]]
    return [k for k in known if k in present] + sorted(k for k in present if k not in known)


def _series(f) -> xr.Dataset:
    import xarray as xr
    obs = f.get("observables")
    names = _ordered(obs, SERIES)
    step, time, vals = _read_schedule(obs, names) if names else (np.zeros(0, np.int64), np.zeros(0), {})
    data_vars = {}
    for name, (v, unit) in vals.items():
        dims = ("time", "component") if v.ndim == 2 else ("time",)
        data_vars[name] = (dims, v, {"unit": unit, "description": _description(name, SERIES)})
    for name in ZERO_IF_ABSENT:
        if vals and name not in data_vars:
            data_vars[name] = (("time",), np.zeros(len(step)),
                               {"unit": SERIES[name].unit, "description": SERIES[name].description})
    coords = _coords(step, time)
    if any(v.ndim == 2 for v, _ in vals.values()):
        coords["component"] = ("component", list(COMPONENTS))
    return xr.Dataset(data_vars, coords=coords)


def _fields(f, nx, ny, l0) -> xr.Dataset:
    import xarray as xr
    bottom = f.get("observables/bottom")
    names = _ordered(bottom, {**FIELDS, **LAW_FIELDS})
    step, time, vals = _read_schedule(bottom, names) if names else (np.zeros(0, np.int64), np.zeros(0), {})
    data_vars = {}
    for name, (v, unit) in vals.items():
        dims = ("time", "y", "x", "component") if v.ndim == 4 else ("time", "y", "x")
        data_vars[name] = (dims, v, {"unit": unit,
                                     "description": _description(name, {**FIELDS, **LAW_FIELDS})})
    ix, iy = np.arange(nx), np.arange(ny)
    if l0 is None:
        xattrs = yattrs = {"unit": "1", "long_name": "lattice index (l0 unknown)"}
        x, y = ix.astype(np.float64), iy.astype(np.float64)
    else:
        x, y = ix * float(l0), iy * float(l0)
        xattrs = {"unit": "m", "long_name": "nominal x of the bottom-layer lattice site (ix*l0)"}
        yattrs = {"unit": "m", "long_name": "nominal y of the bottom-layer lattice site (iy*l0)"}
    coords = _coords(step, time)
    coords.update(
        x=("x", x, xattrs), y=("y", y, yattrs), ix=("x", ix), iy=("y", iy),
        component=("component", list(COMPONENTS)),
    )
    return xr.Dataset(data_vars, coords=coords)


def _snapshots(f, nx, ny, nz) -> xr.Dataset:
    import xarray as xr
    slider = f.get("particles/slider")
    names = _ordered(slider, SNAPSHOT)
    step, time, vals = _read_schedule(slider, names) if names else (np.zeros(0, np.int64), np.zeros(0), {})
    data_vars = {
        name: (("time", "particle", "component")[:v.ndim], v,
               {"unit": unit, "description": _description(name, SNAPSHOT)})
        for name, (v, unit) in vals.items()
    }
    n = nx * ny * nz
    if vals:
        n = next(iter(vals.values()))[0].shape[1]
    p = np.arange(n)
    coords = _coords(step, time)
    coords["particle"] = ("particle", p)
    coords["component"] = ("component", list(COMPONENTS))
    if n == nx * ny * nz:  # particle index i + nx*j + nx*ny*k
        coords.update(ix=("particle", p % nx), iy=("particle", (p // nx) % ny), iz=("particle", p // (nx * ny)))
    return xr.Dataset(data_vars, coords=coords)


def _require(f, file: Path) -> None:
    """CorruptFile unless ``f`` has what every run file has (a killed run's too)."""
    missing = [name for name in ("parameters/derived", "parameters/config_toml",
                                 "particles/base/position") if name not in f]
    if not missing:
        attrs, derived = f["parameters"].attrs, f["parameters/derived"].attrs
        missing = [f"parameters@{k}" for k in ("nx", "ny", "nz") if k not in attrs]
        missing += [f"parameters/derived@{k}" for k in REQUIRED_DERIVED if k not in derived]
    required = [n for n in SERIES if n not in ZERO_IF_ABSENT]
    for parent, names, needed in (("observables", SERIES, required),
                                  ("observables/bottom", FIELDS, FIELDS),
                                  ("particles/slider", SNAPSHOT, ("position", "velocity"))):
        group = f.get(parent)
        if isinstance(group, h5py.Group) and any(n in group for n in names):
            missing += [f"{parent}/{n}" for n in needed if n not in group]
    if missing:
        raise CorruptFile(f"truncated or corrupt file {file} (no {', '.join(missing[:3])}"
                          f"{' ...' if len(missing) > 3 else ''}); not a complete slipsim run")


def open_run(path) -> RunData:
    """Read a run directory (or its ``run.h5``) into memory; see :class:`RunData`.

    Raises FileNotFoundError when there is no file, :class:`~slipsim.errors.CorruptFile`
    when it is truncated, damaged or not a slipsim run.
    """
    p = Path(path).resolve()  # a run given as "." or a bare run.h5 still has a directory name
    file = p / RUN_FILE if p.is_dir() else p
    if not file.is_file():
        raise FileNotFoundError(f"no run file at {file}")
    try:
        return _read(file)
    except (CorruptFile, PermissionError):
        raise
    except (OSError, RuntimeError, KeyError, ValueError, TypeError, IndexError) as exc:
        # h5py's errors of a damaged file (bad checksum, header, heap, B-tree, shape ...)
        raise _corrupt(file, exc) from None


def _read(file: Path) -> RunData:
    with open_h5(file) as f:
        _require(f, file)
        params = f.get("parameters")
        pattrs = params.attrs if params is not None else {}
        nx, ny, nz = (int(_scalar(pattrs.get(k, 0))) for k in ("nx", "ny", "nz"))
        derived = {}
        if params is not None and "derived" in params:
            derived = {k: _scalar(v) for k, v in params["derived"].attrs.items()}
        config_toml = _text(params["config_toml"]) if params is not None and "config_toml" in params else ""
        version = _scalar(pattrs.get("version", ""))
        if not version and "h5md/creator" in f:
            version = _scalar(f["h5md/creator"].attrs.get("version", ""))
        seed = pattrs.get("seed")
        seed = int(_scalar(seed)) if seed is not None else None

        series = _series(f)
        fields = _fields(f, nx, ny, derived.get("l0"))
        snapshots = _snapshots(f, nx, ny, nz)
        base = f.get("particles/base/position")
        base_positions = np.asarray(base[()], dtype=np.float64).reshape(-1, 3) if base is not None else np.zeros((0, 3))

    for ds in (series, fields, snapshots):
        ds.attrs.update(source=str(file), slipsim_version=str(version))
    return RunData(
        path=file,
        series=series,
        fields=fields,
        snapshots=snapshots,
        base_positions=base_positions,
        config=tomllib.loads(config_toml) if config_toml else {},
        derived=derived,
        version=str(version),
        seed=seed,
        shape=(nx, ny, nz),
        config_toml=config_toml,
    )
