"""H5MD 1.1 output: one ``run.h5`` per run, written with h5py.

Layout (https://www.nongnu.org/h5md/h5md.html)::

    /h5md                        version=[1, 1]; author (name), creator (name, version)
    /observables/<name>/         step, time, value   -- every name in SERIES
    /observables/bottom/<name>/  step, time, value   -- every name in FIELDS (and the law's LAW_FIELDS), (frame, ny, nx[, 3])
    /particles/slider/box        dimension=3, boundary=[none, none, none]
    /particles/slider/{position,velocity,force}/  step, time, value  (frame, n_slider, 3)
    /particles/slider/contacts/  step, time, value  (frame, n_slider)
    /particles/base/box, /particles/base/position (n_base, 3), time independent
    /parameters                  version, seed, nx, ny, nz; config_toml, config_json; derived/

Within one schedule (series, fields, snapshots) all elements share one ``step`` and one
``time`` dataset through hard links, as H5MD allows, so they can never disagree.

Crash safety
------------
A plain HDF5 file that is being modified is *not* safe against SIGKILL: HDF5 has no
journal, its metadata cache writes B-tree nodes, heaps and object headers back in any
order, and a file killed between two of those writes can be unreadable for good.  We
use SWMR (single-writer/multiple-reader) write mode instead: there HDF5 orders every
metadata write along flush dependencies so that the file on disk never points at
something not yet written -- it is always a valid file for a reader, even while being
written, which also means it stays valid when the writer dies at any moment (h5py docs,
"SWMR"; HDF5 SWMR user's guide).  What SWMR needs and what we do:

* file format >= v1.10 (``libver=("v110", "v110")``: new enough for SWMR, still
  readable by any HDF5 >= 1.10, whatever newer library wrote it);
* every group, dataset and attribute created *before* ``swmr_mode = True``; afterwards
  datasets are only resized and written.  We create all of them in ``__init__``;
* the file is built under a temporary name and hard-linked to ``run.h5`` only once it is
  in SWMR mode, so ``run.h5`` is never a half-made non-SWMR file (and the link, unlike a
  rename, refuses to replace an existing ``run.h5``);
* a writer killed leaves the superblock's "open for SWMR write" flag set, so the file
  must be *read* with ``swmr=True`` (``open_run`` does; plain ``h5py.File(p, "r")`` says
  "file is already open for write", which ``h5clear -s run.h5`` clears).

SWMR keeps the structure valid but does not make a batch of appends atomic: a dataset's
new extent can reach the disk before its data (a reader then sees fill values).  So rows
are buffered in memory and committed in two flushed phases: first ``time`` and every
``value``, then ``step``.  A row whose ``step`` is on disk therefore has its time and values
on disk too; ``step`` has fill value -1, and the reader keeps the rows before the first
missing step.  Everything committed by the last complete flush survives a SIGKILL.
Nothing here protects against power loss (no fsync): that is the OS page cache's business.

Full disk
---------
HDF5 cannot recover from a failed write: once a flush has failed for lack of space, closing
the file (or the interpreter's exit) crashes the process.  So before each flush the writer
allocates the bytes it will need past the end of the file (``posix_fallocate``: the new
chunks plus :data:`FLUSH_SLACK` of metadata) and HDF5 writes into blocks already
reserved; when that allocation fails, :class:`~slipsim.errors.DiskFull` stops the run
before HDF5 writes anything, and the file is closed with every frame of the previous
flushes readable.  Where the file system cannot allocate ahead, nothing is reserved.
"""
from __future__ import annotations

import getpass
import json
import os
import tempfile
import time as _time
from pathlib import Path

import h5py
import numpy as np

from slipsim.errors import NO_SPACE, CorruptFile, DiskFull
from slipsim.io.files import default_mode, write_text
from slipsim.io.reporters import Frame, Periodic, SlipTrigger
from slipsim.observables import INTERVAL_FIELDS, SERIES, SNAPSHOT, fields_of

__all__ = ["H5MDWriter", "RUN_FILE", "CONFIG_FILE"]

RUN_FILE = "run.h5"
CONFIG_FILE = "config.toml"

#: HDF5 file-format bounds: v1.10 is the first with SWMR; pin it for portability.
LIBVER = ("v110", "v110")
#: Fill value of ``step`` datasets: marks rows whose step was never committed.
STEP_FILL = -1

#: Metadata one flush may add beyond the new chunks (measured up to 12 KiB; 10x that).
FLUSH_SLACK = 128 << 10

_TARGET_CHUNK_BYTES = 1 << 20  # ~1 MiB chunks
_SERIES_CHUNK_FRAMES = 64
_FIELD_CHUNK_FRAMES = 8
_SNAPSHOT_CHUNK_FRAMES = 4


def _chunks(frame_shape: tuple[int, ...], max_frames: int) -> tuple[int, ...]:
    """Chunk shape for a (frame, *frame_shape) float64 dataset: ~1 MiB, whole frames if they fit."""
    per_frame = 8 * int(np.prod(frame_shape, dtype=np.int64))
    if per_frame == 0:
        return (max_frames,) + tuple(max(1, s) for s in frame_shape)
    if per_frame <= _TARGET_CHUNK_BYTES:
        return (max(1, min(max_frames, _TARGET_CHUNK_BYTES // per_frame)),) + frame_shape
    # a frame bigger than the target: one frame per chunk, split evenly along the first axis
    pieces = -(-per_frame // _TARGET_CHUNK_BYTES)
    rows = max(1, -(-frame_shape[0] // pieces))
    return (1, rows) + frame_shape[1:]


def _fixed(text: str) -> np.ndarray:
    """``text`` as a fixed-length UTF-8 string.  Never variable-length: HDF5 keeps those in
    its global heap, the one metadata without a checksum, and loops for ever reading a
    damaged one; everything else it can tell is damaged (see :mod:`slipsim.io.reader`)."""
    b = text.encode("utf-8")
    return np.array(b, dtype=h5py.string_dtype("utf-8", max(1, len(b))))


def _attr_value(v):
    """A value h5py can store as an attribute (numbers as they are, others as text)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, (bool, int, float)):
        return v
    if isinstance(v, str):
        return _fixed(v)
    if v is None:
        return _fixed("null")
    return _fixed(json.dumps(v, default=str))


def disk_full(path, exc: OSError, kept: str = "") -> DiskFull:
    """The one-line error of an output ``path`` that ran out of space."""
    return DiskFull(f"{path}: {os.strerror(exc.errno)}{kept}")


def _stored_eoa(path) -> int | None:
    """The end-of-address a closed file's v2/v3 superblock stores (None for other formats)."""
    with open(path, "rb") as fh:
        head = fh.read(36)
    if len(head) < 36 or head[:8] != b"\x89HDF\r\n\x1a\n" or head[8] not in (2, 3) or head[9] != 8:
        return None
    return int.from_bytes(head[28:36], "little")


def _author() -> str:
    try:
        return getpass.getuser()
    except Exception:  # no user name in some containers
        return "unknown"


def _allocate(fd: int, offset: int, length: int) -> None:
    """posix_fallocate, where the platform and file system have it (else nothing); OSError
    only for lack of space."""
    if not hasattr(os, "posix_fallocate"):
        return
    try:
        os.posix_fallocate(fd, offset, length)
    except OSError as exc:
        if exc.errno in NO_SPACE:
            raise


class _Schedule:
    """One output schedule: its trigger, shared step/time datasets, value datasets and buffer.

    Rows are copied straight into preallocated, reused numpy buffers (one copy per row,
    no allocation in steady state) and written to the file as one slice per dataset.
    """

    def __init__(self, name: str, every: int, step_ds, time_ds, values: dict, shapes: dict):
        self.name = name
        self.trigger = Periodic(int(every))
        self.step_ds = step_ds
        self.time_ds = time_ds
        self.values = values  # quantity name -> h5py.Dataset
        self.shapes = shapes  # quantity name -> per-frame shape
        self.last_step = -1  # last step recorded (buffered or written)
        self.written = 0  # rows committed to the file
        self.last_committed: int | None = None  # step of the last committed row
        self.pending = 0  # rows buffered, not yet written
        self.row_bytes = 16 + sum(8 * int(np.prod(sh, dtype=np.int64)) for sh in shapes.values())
        self._cap = 0
        self._steps = self._times = None
        self._bufs: dict[str, np.ndarray] = {}

    @property
    def buf_bytes(self) -> int:
        return self.pending * self.row_bytes

    def wants(self, step: int, final: bool) -> bool:
        if step <= self.last_step:  # never the same step twice
            return False
        return final or self.trigger(step)

    def _grow(self) -> None:
        cap = max(2 * self._cap, min(64, max(1, (1 << 20) // self.row_bytes)))
        k = self.pending

        def grown(old, shape, dtype):
            new = np.empty((cap,) + shape, dtype=dtype)
            if old is not None and k:
                new[:k] = old[:k]
            return new

        self._steps = grown(self._steps, (), np.int64)
        self._times = grown(self._times, (), np.float64)
        self._bufs = {n: grown(self._bufs.get(n), sh, np.float64) for n, sh in self.shapes.items()}
        self._cap = cap

    def append(self, step: int, t: float, rows: dict) -> None:
        if self.pending == self._cap:
            self._grow()
        k = self.pending
        bufs = self._bufs
        for name, shape in self.shapes.items():
            try:
                a = rows[name]
            except KeyError:
                raise ValueError(f"frame at step {step} lacks {self.name} quantity {name!r}") from None
            sh = getattr(a, "shape", None)
            if sh is None:
                sh = () if isinstance(a, (float, int)) else np.shape(a)
            if sh != shape:
                raise ValueError(
                    f"{self.name} quantity {name!r} at step {step} has shape {sh}, expected {shape}"
                )
            bufs[name][k] = a  # a copy: frames may be views of live state
        self._steps[k] = step
        self._times[k] = t
        self.pending = k + 1  # only now is the row part of the buffer
        self.last_step = int(step)

    def new_chunk_bytes(self) -> int:
        """Bytes of the chunks that writing the buffered rows allocates (whole chunks)."""
        n0, n1 = self.written, self.written + self.pending
        total = 0
        for ds in (self.step_ds, self.time_ds, *self.values.values()):
            c = ds.chunks
            per_row_block = int(np.prod([-(-n // k) for n, k in zip(ds.shape[1:], c[1:])],
                                        dtype=np.int64))
            rows = -(-n1 // c[0]) - -(-n0 // c[0])
            total += rows * per_row_block * int(np.prod(c, dtype=np.int64)) * ds.dtype.itemsize
        return total

    def write_values(self) -> None:
        """Phase 1: append time and every value (not yet visible to readers: step is missing)."""
        k = self.pending
        if not k:
            return
        n0, n1 = self.written, self.written + k
        self.time_ds.resize((n1,))
        self.time_ds[n0:n1] = self._times[:k]
        for name, ds in self.values.items():
            ds.resize(n1, axis=0)
            ds[n0:n1] = self._bufs[name][:k]

    def write_steps(self) -> None:
        """Phase 2 (after a flush of phase 1): append the steps, which commits the rows."""
        k = self.pending
        if not k:
            return
        n0, n1 = self.written, self.written + k
        self.step_ds.resize((n1,))
        self.step_ds[n0:n1] = self._steps[:k]
        self.written = n1
        self.last_committed = int(self._steps[k - 1])
        self.pending = 0


class H5MDWriter:
    """Reporter writing an H5MD 1.1 file ``directory/run.h5`` (plus ``directory/config.toml``).

    Three schedules -- series (SERIES, every ``series_every``), bottom-layer fields
    (FIELDS and those of the contact ``law``, every ``field_every``) and slider snapshots (SNAPSHOT: positions, velocities,
    forces, junction counts, every ``snapshot_every``) -- each fire at the multiples of
    their period (so at step 0); ``every = 0`` switches one off.  A frame reported with
    ``final=True`` is recorded by all three, on schedule or not; no schedule records one
    step twice.

    Rows are buffered in memory and written and flushed in batches, at most every
    ``flush_seconds`` of wall time (sooner only when the buffer exceeds
    ``max_buffer_bytes``), on :meth:`flush` and at :meth:`close`.  The file stays readable
    if the process is killed at any moment; see the module docstring.

    ``slip`` (a :class:`~slipsim.io.reporters.SlipTrigger`, or None) adds dense field frames:
    the writer looks at every ``slip.every``-th step, and records the fields of those in
    which the trigger fires, plus the ``slip.lookback`` frames looked at just before it
    fired (held in memory until then, dropped when a frame is recorded without it), so the
    field frames come at irregular times, in order, each step once.  The interval fields
    (:data:`~slipsim.observables.INTERVAL_FIELDS`) of every recorded frame are since the
    previous recorded one: the writer marks the interval at each frame it records, and a
    look-back frame's is the difference of two frames' values since that same mark.

    ``resume`` (the :meth:`state` a checkpoint saved) continues an existing ``run.h5``: the
    file is built anew under a temporary name, the rows committed by that state are copied
    into it (any committed later are dropped) and it replaces ``run.h5`` atomically, so the
    finished file is the one an uninterrupted run writes.

    ``compression`` (None, "gzip" or "lzf") applies to fields and snapshots; their junction
    counts (``Quantity.count``) are gzip-compressed whatever it says (lossless, ~9x smaller,
    a few per cent of the write time).  Off by default for the rest: measured on
    10^5-particle snapshots, gzip-1 + shuffle shrinks positions and velocities only
    1.1-1.3x at ~8x the write time (lzf: 1.0-1.2x, and only h5py reads it).
    """

    def __init__(
        self,
        directory: str | os.PathLike,
        *,
        config_toml: str,
        config_json: str,
        derived: dict,
        seed: int,
        version: str,
        shape: tuple[int, int, int],
        base_positions: np.ndarray,
        series_every: int,
        field_every: int,
        snapshot_every: int,
        flush_seconds: float = 2.0,
        max_buffer_bytes: int = 256 << 20,
        compression: str | None = None,
        slip: SlipTrigger | None = None,
        law: str = "thesis",
        resume: dict | None = None,
    ):
        self.directory = Path(directory)
        self.path = self.directory / RUN_FILE
        if resume is None and self.path.exists():
            raise FileExistsError(f"{self.path} exists already; refusing to overwrite it")
        if resume is not None and not self.path.is_file():
            raise CorruptFile(f"{self.path}: missing; its checkpoint cannot be resumed without it")
        nx, ny, nz = (int(s) for s in shape)
        if min(nx, ny, nz) < 1:
            raise ValueError(f"slider shape must be positive, got {tuple(shape)}")
        for label, every in (("series_every", series_every), ("field_every", field_every),
                             ("snapshot_every", snapshot_every)):
            if int(every) < 0:
                raise ValueError(f"{label} must be >= 0, got {every}")
        base = np.asarray(base_positions, dtype=np.float64).reshape(-1, 3)
        self.shape = (nx, ny, nz)
        self.n_slider = nx * ny * nz
        self.flush_seconds = float(flush_seconds)
        self.max_buffer_bytes = int(max_buffer_bytes)
        self._closed = False
        self._file: h5py.File | None = None
        self._slip = slip if slip is not None and slip.every > 0 else None
        self._law = law  # the contact law: which fields it has (observables.fields_of)
        self._lookback: list[tuple] = []  # (step, time, fields, mark) looked at, not recorded

        try:
            write_text(self.directory / CONFIG_FILE, config_toml)
        except OSError as exc:
            if exc.errno in NO_SPACE:
                raise disk_full(self.directory / CONFIG_FILE, exc) from None
            raise

        # Build the whole file under a temporary name, switch it to SWMR, then link it.
        fd, tmp = tempfile.mkstemp(dir=self.directory, prefix=f".{RUN_FILE}.", suffix=".partial")
        try:  # is there room for the empty file? (HDF5 must not find out by failing)
            _allocate(fd, 0, base.nbytes + 2 * len(config_toml) + 2 * len(config_json)
                      + 4 * FLUSH_SLACK)
        except OSError as exc:
            os.close(fd)
            os.unlink(tmp)
            raise disk_full(self.path, exc) from None
        os.ftruncate(fd, 0)
        os.close(fd)
        os.chmod(tmp, default_mode())
        try:
            f = h5py.File(tmp, "w", libver=LIBVER, locking="best-effort",
                          rdcc_nbytes=32 << 20, rdcc_nslots=10007)
            self._file = f
            self._build(f, config_toml=config_toml, config_json=config_json, derived=derived,
                        seed=seed, version=version, base=base,
                        every=(series_every, field_every, snapshot_every),
                        compression=compression)
            f.swmr_mode = True  # flushes; from here on only resize + write
            if resume is not None:
                self._take_over(resume)
                os.replace(tmp, self.path)  # atomic: the old file or the resumed one
            else:
                self._link(tmp)
        except BaseException:
            if self._file is not None:
                try:
                    self._file.close()
                except Exception:
                    pass
                self._file = None
            try:
                os.unlink(tmp)
            except OSError:
                pass
            self._closed = True
            raise
        self._last_flush = _time.monotonic()

    def _link(self, tmp: str) -> None:
        """Give the new file at ``tmp`` its name, never replacing an existing run.h5."""
        try:
            os.link(tmp, self.path)  # atomic and never replaces an existing run.h5
        except FileExistsError:
            raise FileExistsError(f"{self.path} exists already; refusing to overwrite it") from None
        except OSError:  # file system without hard links
            if self.path.exists():
                raise FileExistsError(f"{self.path} exists already; refusing to overwrite it") from None
            os.rename(tmp, self.path)
        else:
            os.unlink(tmp)

    # -- checkpoints -------------------------------------------------------------------

    def state(self) -> dict:
        """What a writer resuming this one needs, after a :meth:`flush` (so that the file and
        the state agree): each schedule's committed rows and last step, the look-back
        frames held (``(step, time, fields, mark)``)."""
        self.flush()
        return {"schedules": {s.name: {"written": s.written, "last_step": s.last_step,
                                       "last_committed": s.last_committed}
                              for s in self._schedules},
                "lookback": [(step, t, dict(values), mark)
                             for step, t, values, mark in self._lookback]}

    def _take_over(self, state: dict) -> None:
        """Copy into the new file the rows of the run file that ``state`` (:meth:`state`)
        had committed, dropping any committed after it, and go on from that state."""
        for s in self._schedules:   # room for the copy, as for a flush
            s.pending = state["schedules"][s.name]["written"]
        try:
            self._reserve()
        finally:
            for s in self._schedules:
                s.pending = 0
        # as a reader opens it: a killed writer's file still says "open for SWMR write"
        with h5py.File(self.path, "r", swmr=True, locking=False) as old:
            for s in self._schedules:
                st = state["schedules"][s.name]
                n = st["written"]
                steps = old[s.step_ds.name][:n] if s.step_ds.name in old else np.zeros(0)
                if len(steps) < n or (n and (steps.min() < 0
                                             or int(steps[-1]) != st["last_committed"])):
                    raise CorruptFile(f"{self.path}: lacks {s.name} frames up to step "
                                      f"{st['last_committed']} that its checkpoint has")
                for ds in (s.step_ds, s.time_ds, *s.values.values()):
                    ds.resize(n, axis=0)
                    src = old[ds.name]
                    rows = max(1, (64 << 20) // max(1, src.dtype.itemsize
                                                    * int(np.prod(src.shape[1:], dtype=np.int64))))
                    for a in range(0, n, rows):
                        ds[a:min(n, a + rows)] = src[a:min(n, a + rows)]
                s.written = n
                s.last_step = int(st["last_step"])
                s.last_committed = st["last_committed"]
        self._lookback = list(state["lookback"])
        self._file.flush()

    # -- construction --------------------------------------------------------------

    def _build(self, f, *, config_toml, config_json, derived, seed, version, base, every, compression):
        nx, ny, nz = self.shape
        h5md = f.create_group("h5md")
        h5md.attrs["version"] = np.array([1, 1], dtype=np.int32)
        h5md.create_group("author").attrs["name"] = _fixed(_author())
        creator = h5md.create_group("creator")
        creator.attrs["name"] = _fixed("slipsim")
        creator.attrs["version"] = _fixed(str(version))

        params = f.create_group("parameters")
        params.attrs["version"] = _fixed(str(version))
        params.attrs["seed"] = np.int64(seed)
        params.attrs["nx"] = np.int64(nx)
        params.attrs["ny"] = np.int64(ny)
        params.attrs["nz"] = np.int64(nz)
        params.create_dataset("config_toml", data=_fixed(config_toml))
        params.create_dataset("config_json", data=_fixed(config_json))
        dgrp = params.create_group("derived")
        for k, v in (derived or {}).items():
            dgrp.attrs[str(k)] = _attr_value(v)

        def box(group):
            b = group.create_group("box")
            b.attrs["dimension"] = np.int32(3)
            b.attrs["boundary"] = np.array(["none"] * 3, dtype=h5py.string_dtype("ascii", 4))

        def schedule(name, every, parent, quantities, frame_shape, max_frames, compress):
            step_ds = time_ds = None
            values, shapes = {}, {}
            for qname, q in quantities.items():
                g = parent.create_group(qname)
                shp = frame_shape + ((3,) if q.vector else ())
                if step_ds is None:
                    c = (_SERIES_CHUNK_FRAMES,)
                    step_ds = g.create_dataset("step", shape=(0,), maxshape=(None,), dtype=np.int64,
                                               chunks=c, fillvalue=STEP_FILL)
                    time_ds = g.create_dataset("time", shape=(0,), maxshape=(None,), dtype=np.float64,
                                               chunks=c, fillvalue=np.nan)
                    time_ds.attrs["unit"] = _fixed("s")
                else:  # H5MD: step and time may be shared between elements by hard links
                    g["step"] = step_ds
                    g["time"] = time_ds
                kw, frames = {}, max_frames
                # junction counts compress ~9x losslessly (gzip-1 + shuffle, a few per cent
                # of the write time): always; the other quantities when asked to
                method = compression or ("gzip" if q.count else None)
                if compress and method:
                    # one frame per chunk: a compressed chunk is written once, never rewritten
                    kw = dict(compression=method, shuffle=True)
                    if method == "gzip":
                        kw["compression_opts"] = 1
                    frames = 1
                v = g.create_dataset("value", shape=(0,) + shp, maxshape=(None,) + shp,
                                     dtype=np.float64, chunks=_chunks(shp, frames),
                                     fillvalue=np.nan, **kw)
                v.attrs["unit"] = _fixed(q.unit)
                values[qname] = v
                shapes[qname] = shp
            return _Schedule(name, every, step_ds, time_ds, values, shapes)

        obs = f.create_group("observables")
        series = schedule("series", every[0], obs, SERIES, (), _SERIES_CHUNK_FRAMES, False)
        bottom = obs.create_group("bottom")
        fields = schedule("fields", every[1], bottom, fields_of(self._law), (ny, nx),
                          _FIELD_CHUNK_FRAMES, True)

        parts = f.create_group("particles")
        slider = parts.create_group("slider")
        box(slider)
        snaps = schedule("snapshots", every[2], slider, SNAPSHOT, (self.n_slider,),
                         _SNAPSHOT_CHUNK_FRAMES, True)
        base_grp = parts.create_group("base")
        box(base_grp)
        bpos = base_grp.create_dataset("position", data=base)
        bpos.attrs["unit"] = _fixed("m")

        self._series, self._fields, self._snaps = series, fields, snaps
        self._schedules = (series, fields, snaps)

    # -- Reporter protocol -----------------------------------------------------------

    def next_step(self, step: int) -> int | None:
        """The smallest step >= ``step`` at which any schedule fires (None if all are off)."""
        triggers = [s.trigger for s in self._schedules] + ([self._slip] if self._slip else [])
        nexts = [n for t in triggers if (n := t.next_step(step)) is not None]
        return min(nexts) if nexts else None

    @property
    def committed(self) -> bool:
        """Whether a frame has been committed to the file (readable from now on)."""
        return any(s.written for s in self._schedules)

    def report(self, frame: Frame, final: bool = False) -> None:
        if self._closed:
            raise RuntimeError("H5MDWriter.report() after close()")
        step, t = int(frame.step), float(frame.time)
        if self._series.wants(step, final):
            self._series.append(step, t, frame.series())
        if self._slip is not None:
            self._slipping_fields(frame, step, t, final)
        elif self._fields.wants(step, final):
            self._fields.append(step, t, frame.fields())
        if self._snaps.wants(step, final):
            self._snaps.append(step, t, {"position": frame.positions(), "velocity": frame.velocities(),
                                         "force": frame.forces(), "contacts": frame.contacts()})
        if (
            final
            or _time.monotonic() - self._last_flush >= self.flush_seconds
            or self._series.buf_bytes + self._fields.buf_bytes + self._snaps.buf_bytes
            > self.max_buffer_bytes
        ):
            self.flush()

    def _slipping_fields(self, frame: Frame, step: int, t: float, final: bool) -> None:
        """The field schedule with dense frames (see the class docstring)."""
        fields, slip, held = self._fields, self._slip, self._lookback
        if step <= fields.last_step:
            return
        looked = slip.looks_at(step)
        if looked and slip.fires(frame):
            previous = None
            for row in held:
                fields.append(*self._since(row, previous))
                previous = row
            fields.append(*self._since((step, t, frame.fields(), frame.since), previous))
        elif final or fields.trigger(step):
            fields.append(step, t, frame.fields())
        elif looked and slip.lookback:
            held.append((step, t, frame.fields(), frame.since))
            del held[:-slip.lookback]
            return
        else:
            return
        held.clear()  # a frame was recorded: what was held before it is never needed

    @staticmethod
    def _since(row, previous):
        """(step, time, fields) of ``row`` (step, time, fields, mark) with its interval fields
        since the ``previous`` row: the difference of the two when both count from the same
        mark, else (None, or another reporter marked in between) as they are."""
        step, t, values, mark = row
        if previous is None or previous[3] != mark:
            return step, t, values
        return step, t, {**values, **{n: values[n] - previous[2][n] for n in INTERVAL_FIELDS}}

    def marks_interval(self, step: int) -> bool:
        """Each recorded field frame ends an interval: its ``dissipation`` and
        ``displacement`` are since the previous recorded field frame (or the start)."""
        return self._fields.last_step == step

    def _reserve(self) -> None:
        """Allocate the space this flush will write (see "Full disk" in the module docstring);
        DiskFull, with the buffered rows dropped, when there is none."""
        f = self._file
        need = FLUSH_SLACK + sum(s.new_chunk_bytes() for s in self._schedules)
        try:
            _allocate(f.id.get_vfd_handle(), f.id.get_filesize(), need)
        except OSError as exc:
            for s in self._schedules:
                s.pending = 0
            last = self._series.last_committed
            kept = f"; the run stops here, frames up to step {last} are kept" if last is not None \
                else "; the run stops here, before its first frame"
            raise disk_full(self.path, exc, kept) from None

    def flush(self) -> None:
        """Write the buffered rows and flush the file (two phases: values, then steps)."""
        if self._file is None:
            return
        if any(s.pending for s in self._schedules):
            self._reserve()
            for s in self._schedules:
                s.write_values()
            self._file.flush()
            for s in self._schedules:
                s.write_steps()
            self._file.flush()
        self._last_flush = _time.monotonic()

    def close(self) -> None:
        """Flush what is buffered and close the file; safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        f = self._file
        if f is None:
            return
        try:
            self.flush()
        finally:
            self._file = None
            eoa = f.id.get_filesize()
            f.close()
            # the space reserved past the last flush's end is no part of the file
            if _stored_eoa(self.path) == eoa and os.path.getsize(self.path) > eoa:
                os.truncate(self.path, eoa)

    def __enter__(self) -> "H5MDWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"H5MDWriter({str(self.path)!r}, {state})"
