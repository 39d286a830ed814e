"""Run a configuration into an output directory: the ``slipsim run`` workflow.

Creates DIR (refusing to overwrite an existing run unless ``force``), writes
``DIR/run.h5`` (H5MD) and ``DIR/config.toml``, runs with progress, and closes
every writer whatever happens, so that the data so far stays readable.

``force`` replaces only slipsim's own outputs (checkpoints included, so that a new run never
resumes an old one's), and only once the new run has recorded its first frame: the old ones
are set aside under hidden names and put back when the new run fails before that.

Checkpoints (:mod:`slipsim.io.checkpoint`) go to ``DIR/checkpoints`` as configured, and on
SIGTERM or Ctrl-C, which then raise :class:`~slipsim.errors.Checkpointed`: no extra frame is
recorded, so that :func:`resume` continues the file exactly as an uninterrupted run writes
it.  A run that finishes removes its checkpoints.
"""
from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from ._version import __version__
from .errors import Checkpointed, ConfigError, DiskFull
from .io.checkpoint import CHECKPOINTS, Checkpointer, checkpoint_files, newest_valid, restore

#: What ``--force`` removes from an existing run directory (slipsim's own outputs only):
#: these files, and the checkpoints directory.
RUN_OUTPUTS = ("run.h5", "config.toml")


@dataclass(frozen=True)
class RunSummary:
    directory: Path
    steps: int
    sim_time: float
    wall_seconds: float
    particle_steps_per_s: float
    threads: int


def _is_slipsim_run(path: Path) -> bool:
    """Whether ``path`` is an HDF5 file whose creator is slipsim (a killed run's too)."""
    from .io.reader import open_h5

    try:
        with open_h5(path) as f:
            name = f["h5md/creator"].attrs["name"]
    except Exception:  # noqa: BLE001 - anything unreadable is not ours to delete
        return False
    return (name.decode() if isinstance(name, bytes) else name) == "slipsim"


def check_directory(out: Path, force: bool) -> None:
    """Refuse an output path that is a file, a non-empty directory without ``force``, or with
    ``force`` one whose run.h5/config.toml are not slipsim's files."""
    out = Path(out)
    try:
        exists = out.exists()
    except OSError as exc:  # e.g. a name too long
        raise ConfigError(f"--out: cannot use {out}: {exc.strerror or exc}") from None
    if exists and not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")
    if exists and any(out.iterdir()) and not force:
        raise ConfigError(f"--out: {out} already exists and is not empty "
                          "(use --force to overwrite its run)")
    for name in RUN_OUTPUTS if force else ():
        target = out / name
        if not (target.exists() or target.is_symlink()):
            continue
        if target.is_symlink() or not target.is_file():
            raise ConfigError(f"--force: {target} is not a file written by slipsim; "
                              "--force replaces only those (move it away yourself)")
        if name == RUN_OUTPUTS[0] and not _is_slipsim_run(target):
            raise ConfigError(f"--force: {target} is not an HDF5 run file written by slipsim; "
                              "--force replaces only those (move it away yourself)")
    target = out / CHECKPOINTS
    if force and (target.is_symlink() or (target.exists() and not target.is_dir())):
        raise ConfigError(f"--force: {target} is not slipsim's checkpoints directory; "
                          "--force replaces only that (move it away yourself)")


class _SetAside:
    """slipsim's old outputs in ``out``, renamed to hidden names until :meth:`drop` (the new
    run has its first frame: delete them) or :meth:`restore` (it failed before: put back)."""

    def __init__(self, out: Path):
        self.out = out
        self.moved: list[tuple[Path, Path]] = []
        for name in (*RUN_OUTPUTS, CHECKPOINTS):
            target = out / name
            if target.is_file() or (name == CHECKPOINTS and target.is_dir()):
                aside = out / f".{name}.replaced-{os.getpid()}"
                os.replace(target, aside)
                self.moved.append((target, aside))

    def drop(self) -> None:
        for _, aside in self.moved:
            _remove(aside)
        self.moved = []

    def restore(self) -> None:
        for target, aside in self.moved:
            _remove(target)            # what the failed run wrote
            os.replace(aside, target)
        self.moved = []


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


class _FirstFrame:
    """Reporter after the writer: commits the writer's first frame at once and drops the old
    outputs set aside, then stays silent."""

    def __init__(self, writer, aside: _SetAside):
        self.writer, self.aside = writer, aside

    def next_step(self, step):
        return None if not self.aside.moved else self.writer.next_step(step)

    def report(self, frame, final=False):
        if self.aside.moved:
            self.writer.flush()
            if self.writer.committed:
                self.aside.drop()

    def close(self):
        pass


def h5md_writer(sim, out, resume=None, **schedule):
    """The H5MD writer of ``sim`` into directory ``out`` (continuing its run.h5 from the
    writer state ``resume`` of a checkpoint); ``schedule`` overrides
    ``series_every``/``field_every``/``snapshot_every``/``slip`` of the configuration."""
    from .io.h5md import H5MDWriter
    from .io.reporters import SlipTrigger
    from .model.parameters import config_to_dict, config_to_toml

    cfg, o = sim.config, sim.config.output
    slip = SlipTrigger(o.field_every_slipping, sim.derived.slip_trigger, o.slip_lookback)
    every = {"series_every": o.series_every, "field_every": o.field_every,
             "snapshot_every": o.snapshot_every,
             "slip": slip if o.field_every_slipping and o.field_every else None, **schedule}
    return H5MDWriter(
        out, config_toml=config_to_toml(cfg), config_json=json.dumps(config_to_dict(cfg)),
        derived=sim.derived.as_dict(), seed=cfg.seed, version=__version__,
        shape=sim.system.shape, base_positions=sim.system.base.position,
        law=cfg.contact.law, resume=resume, **every)


def run(config, out, *, force: bool = False, progress=None, reporters=()) -> RunSummary:
    """Simulate ``config`` into directory ``out``; returns a summary.

    ``progress`` is a callable (see :class:`slipsim.io.progress.Progress`) or None.
    """
    from .engine.simulation import Simulation

    out = Path(out)
    check_directory(out, force)
    sim = Simulation(config)       # validates threads etc. before anything is written
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: cannot create {out}: {exc.strerror or exc}") from None
    aside = _SetAside(out)
    writer = None
    try:
        try:
            writer = h5md_writer(sim, out)
        except DiskFull:
            raise
        except OSError as exc:
            raise ConfigError(f"--out: cannot write in {out}: {exc.strerror or exc}") from None
        summary = _simulate(sim, out, writer, [writer, _FirstFrame(writer, aside)],
                            reporters, progress)
    except BaseException:
        if writer is not None and writer.committed:
            aside.drop()  # the new run has frames (stopped, blown up, interrupted)
        else:
            aside.restore()
        raise
    aside.drop()
    return summary


def has_checkpoint(out) -> bool:
    """Whether ``out`` holds at least one checkpoint file (not validated)."""
    return bool(checkpoint_files(Path(out) / CHECKPOINTS))


def resume(out, *, progress=None, reporters=()) -> RunSummary:
    """Continue the run in directory ``out`` from its newest valid checkpoint, appending to
    ``out/run.h5`` (its frames after the checkpoint's step dropped first); ConfigError when
    there is none (a run that finished keeps none)."""
    from .engine.simulation import Simulation
    from .io.h5md import CONFIG_FILE
    from .model.parameters import load_config

    out = Path(out)
    if not (out / CONFIG_FILE).is_file():
        raise ConfigError(f"--resume: {out} holds no run to resume (no {CONFIG_FILE})")
    sim = Simulation(load_config(out / CONFIG_FILE))
    found = newest_valid(out / CHECKPOINTS)
    if found is None:
        raise ConfigError(f"--resume: {out} has no checkpoint"
                          + (f"; its run has finished (step {sim.derived.steps}), nothing to "
                             "resume" if finished_run(out, sim.config) is not None else ""))
    path, meta, arrays = found
    for newer in checkpoint_files(out / CHECKPOINTS):
        if newer.name > path.name:   # damaged: set aside, never tried again
            os.replace(newer, newer.with_name(f".{newer.name}.damaged"))
    written = restore(sim, meta, arrays)
    writer = h5md_writer(sim, out, resume=written)
    return _simulate(sim, out, writer, [writer], reporters, progress)


def finished_run(out, cfg):
    """``open_run`` of the run in ``out`` when it was run with exactly the configuration
    ``cfg`` and holds its final frame (every schedule records it); else None."""
    from .io.reader import open_run
    from .model.derived import derive
    from .model.parameters import config_to_dict

    try:
        old = open_run(out)
        steps = old.series.step.values
    except Exception:  # noqa: BLE001 - no readable file: not finished
        return None
    if old.config != json.loads(json.dumps(config_to_dict(cfg))):
        return None
    return old if steps.size and int(steps[-1]) == derive(cfg).steps else None


def _simulate(sim, out: Path, writer, own, reporters, progress) -> RunSummary:
    """Run ``sim`` to its end with the reporters ``own`` (the writer first) and the caller's,
    writing checkpoints; closes them all whatever happens."""
    o = sim.config.output
    checkpoints = Checkpointer(sim, writer, out / CHECKPOINTS, o.checkpoint_every,
                               o.checkpoint_interval)
    all_reporters = [*own, checkpoints, *reporters]
    start_step = sim.step
    t0 = time.perf_counter()
    try:
        sim.run(reporters=all_reporters, progress=progress)
    except KeyboardInterrupt:
        writer.flush()
        if not writer.committed:
            raise                     # no frame recorded yet: nothing to resume
        # between chunks: the state is whole; no extra frame (a resumed run would lack it)
        checkpoints.save()
        raise Checkpointed(f"stopped at step {sim.step}; checkpoint written; resume with "
                           f"`slipsim run --resume {out}`") from None
    finally:
        for r in all_reporters:
            r.close()
        if progress is not None and hasattr(progress, "close"):
            progress.close()
    checkpoints.discard()
    wall = time.perf_counter() - t0
    steps = sim.step - start_step
    return RunSummary(out, sim.derived.steps, sim.derived.steps * sim.derived.dt, wall,
                      sim.derived.n_slider * steps / wall if wall > 0 else 0.0, sim.threads)
