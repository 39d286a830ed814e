"""Checkpoints: the whole state of a run, so that a resumed run goes on bit for bit.

What one holds:

* the simulation's state (:meth:`Simulation.save_state`): both leapfrog buffers, the
  junction tables and every per-junction state (the aging law's ages, the Oslo law's
  sites), the totals and integrals, the step, the first step not yet reported and the
  last interval mark;
* the quenched disorder drawn from the seed when the system is built (base positions,
  the Oslo law's thresholds and re-attachment times).  No random generator is used after
  the build, so there is no generator state to keep: a resumed run rebuilds these from
  ``seed`` and they are checked against the stored ones;
* the H5MD writer's state (each schedule's committed rows and last step, the slip
  trigger's look-back frames); ``run.h5`` is flushed first, so the two agree.

File ``DIR/checkpoints/step-<step>.ckpt``: one header line
``slipsim-checkpoint 1 <SHA-256 of the payload>`` and the payload, an uncompressed ``.npz``
(no pickles) whose ``meta`` entry is JSON.  Written atomically (a temporary file in the same
directory, fsync, rename, fsync of the directory); the :data:`KEEP` newest are kept.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from slipsim.errors import NO_SPACE, ConfigError, CorruptFile, DiskFull
from slipsim.io.files import default_mode
from slipsim.io.reporters import Periodic

#: Directory of a run's checkpoints, and how many of them are kept.
CHECKPOINTS = "checkpoints"
KEEP = 2
MAGIC = b"slipsim-checkpoint 1"
_PREFIX, _SUFFIX = "step-", ".ckpt"


def checkpoint_files(directory: Path) -> list[Path]:
    """The checkpoint files in ``directory``, newest (highest step) first."""
    try:
        names = [p for p in Path(directory).iterdir()
                 if p.name.startswith(_PREFIX) and p.name.endswith(_SUFFIX)]
    except (FileNotFoundError, NotADirectoryError):
        return []
    return sorted(names, key=lambda p: p.name, reverse=True)   # zero-padded steps


def _quenched(sim) -> dict[str, np.ndarray]:
    s = sim.system
    return {"quenched.base": s.base.position, "quenched.threshold": s.micro.threshold,
            "quenched.reattach": s.micro.reattach}


def _fsync_directory(directory: Path) -> None:
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_checkpoint(directory: Path, step: int, meta: dict, arrays: dict) -> Path:
    """Write one checkpoint atomically and keep the :data:`KEEP` newest; DiskFull (the
    temporary file removed, the older checkpoints untouched) when there is no room."""
    buf = io.BytesIO()
    np.savez(buf, meta=np.array(json.dumps(meta)), **arrays)
    payload = buf.getvalue()
    header = MAGIC + b" " + hashlib.sha256(payload).hexdigest().encode() + b"\n"
    path = directory / f"{_PREFIX}{step:012d}{_SUFFIX}"
    directory.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(header)
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, default_mode())
        os.replace(tmp, path)
        _fsync_directory(directory)
    except BaseException as exc:   # also a second Ctrl-C: never leave the temporary file
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.errno in NO_SPACE:
            raise DiskFull(f"{path}: {os.strerror(exc.errno)}; the run stops here, its previous "
                           "checkpoint and frames are kept") from None
        raise
    for old in checkpoint_files(directory)[KEEP:]:
        old.unlink(missing_ok=True)
    return path


def read_checkpoint(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(meta, arrays) of one checkpoint; CorruptFile when it is truncated or damaged."""
    data = Path(path).read_bytes()
    header, _, payload = data.partition(b"\n")
    magic, _, digest = header.rpartition(b" ")
    if magic != MAGIC:
        raise CorruptFile(f"{path}: not a slipsim checkpoint")
    if hashlib.sha256(payload).hexdigest().encode() != digest:
        raise CorruptFile(f"{path}: checksum mismatch (truncated or damaged)")
    try:
        with np.load(io.BytesIO(payload), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        return json.loads(str(arrays.pop("meta"))), arrays
    except Exception as exc:  # noqa: BLE001 - a payload with a right checksum but wrong content
        raise CorruptFile(f"{path}: unreadable ({exc})") from None


def newest_valid(directory: Path) -> tuple[Path, dict, dict] | None:
    """(path, meta, arrays) of the newest checkpoint that reads back, with a one-line warning
    on stderr for each newer damaged one; None when ``directory`` holds none; ConfigError
    when none of them is valid."""
    files = checkpoint_files(directory)
    for path in files:
        try:
            return (path, *read_checkpoint(path))
        except (CorruptFile, OSError) as exc:
            print(f"warning: {exc}; trying an older checkpoint", file=sys.stderr)
    if files:
        raise ConfigError(f"--resume: no valid checkpoint in {directory} "
                          f"({len(files)} damaged)")
    return None


def restore(sim, meta: dict, arrays: dict) -> dict:
    """Put the state of a checkpoint into ``sim`` (built from the run's configuration);
    returns the writer's state (:meth:`H5MDWriter.state`)."""
    from slipsim.model.parameters import config_to_dict

    if meta["config"] != json.loads(json.dumps(config_to_dict(sim.config))):
        raise ConfigError("--resume: the checkpoint was written for another configuration "
                          "than the run's config.toml")
    for name, value in _quenched(sim).items():
        if not np.array_equal(arrays[name], value):
            raise ConfigError(f"--resume: the disorder drawn from seed {sim.config.seed} "
                              f"differs from the checkpoint's ({name.split('.')[1]}); "
                              "resume with the NumPy that started the run")
    live = sim.system.state_arrays()
    system = {n: arrays[f"system.{n}"] for n in live}
    for n, a in system.items():
        if a.shape != live[n].shape or a.dtype != live[n].dtype:
            raise CorruptFile(f"checkpoint: {n} has shape {a.shape}, expected {live[n].shape}")
    sim.restore_state({"step": meta["step"], "next_observed": meta["next_observed"],
                       "mark": (meta["mark_step"], arrays["mark.bottom"],
                                arrays["mark.dissipated"]),
                       "system": system})
    w = meta["writer"]
    lookback = [(step, t, {n: arrays[f"lookback.{i}.{n}"] for n in names}, mark)
                for i, (step, t, mark, names) in enumerate(w["lookback"])]
    return {"schedules": w["schedules"], "lookback": lookback}


class Checkpointer:
    """Reporter writing checkpoints of ``sim`` and its H5MD ``writer`` into ``directory``:
    every ``every`` steps (None: not by steps) and every ``interval`` seconds of wall time,
    where no frame is half reported (:class:`~slipsim.io.reporters.BetweenFrames`)."""

    def __init__(self, sim, writer, directory: Path, every: int | None, interval: float):
        self.sim, self.writer, self.directory = sim, writer, Path(directory)
        self.every = Periodic(every or 0)
        self.interval = float(interval)
        self._due = False
        self._last = time.monotonic()

    def next_step(self, step: int) -> int | None:
        return self.every.next_step(max(step, 1))   # not at step 0: nothing to save yet

    def report(self, frame, final: bool = False) -> None:
        self._due = not final and self.every(frame.step)

    def between_frames(self, step: int) -> None:
        if self._due or time.monotonic() - self._last >= self.interval:
            self.save()

    def save(self) -> Path:
        """Write a checkpoint of the current state (between chunks or frames); its path."""
        state = self.sim.save_state()
        written = self.writer.state()          # flushes run.h5 first
        mark = state["mark"]
        arrays = {"mark.bottom": mark.bottom, "mark.dissipated": mark.dissipated,
                  **{f"system.{n}": a for n, a in state["system"].items()},
                  **_quenched(self.sim)}
        lookback = []
        for i, (step, t, values, since) in enumerate(written["lookback"]):
            arrays.update({f"lookback.{i}.{n}": a for n, a in values.items()})
            lookback.append((step, t, since, list(values)))
        from slipsim.model.parameters import config_to_dict

        meta = {"step": state["step"], "next_observed": state["next_observed"],
                "mark_step": mark.step, "seed": self.sim.config.seed,
                "config": config_to_dict(self.sim.config),
                "writer": {"schedules": written["schedules"], "lookback": lookback}}
        path = write_checkpoint(self.directory, state["step"], meta, arrays)
        self._due = False
        self._last = time.monotonic()
        return path

    def discard(self) -> None:
        """Remove the checkpoints (the run has finished: nothing is left to resume)."""
        shutil.rmtree(self.directory, ignore_errors=True)

    def close(self) -> None:
        pass
