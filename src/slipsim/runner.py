"""Run a configuration into an output directory: the ``slipsim run`` workflow.

Creates DIR (refusing to overwrite an existing run unless ``force``), writes
``DIR/run.h5`` (H5MD) and ``DIR/config.toml``, runs with progress, and closes
every writer whatever happens, so that the data so far stays readable.
"""
from __future__ import annotations

import json
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from ._version import __version__
from .errors import ConfigError, SlipsimError

#: What ``--force`` removes from an existing run directory (slipsim's own outputs only).
RUN_OUTPUTS = ("run.h5", "config.toml")


class Interrupted(SlipsimError):
    exit_code = 130


@dataclass(frozen=True)
class RunSummary:
    directory: Path
    steps: int
    sim_time: float
    wall_seconds: float
    particle_steps_per_s: float
    threads: int


def check_directory(out: Path, force: bool) -> None:
    """Refuse an output path that is a file, or a non-empty directory without ``force``."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")
    if out.exists() and any(out.iterdir()) and not force:
        raise ConfigError(f"--out: {out} already exists and is not empty "
                          "(use --force to overwrite its run)")


def prepare_directory(out: Path) -> None:
    """Create ``out``, removing slipsim's own outputs from it (after :func:`check_directory`)."""
    if out.exists():
        for name in RUN_OUTPUTS:
            target = out / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
    out.mkdir(parents=True, exist_ok=True)


def h5md_writer(sim, out, **schedule):
    """The H5MD writer of ``sim`` into directory ``out``; ``schedule`` overrides
    ``series_every``/``field_every``/``snapshot_every`` of the configuration."""
    from .io.h5md import H5MDWriter
    from .model.parameters import config_to_dict, config_to_toml

    cfg, o = sim.config, sim.config.output
    every = {"series_every": o.series_every, "field_every": o.field_every,
             "snapshot_every": o.snapshot_every, **schedule}
    return H5MDWriter(
        out, config_toml=config_to_toml(cfg), config_json=json.dumps(config_to_dict(cfg)),
        derived=sim.derived.as_dict(), seed=cfg.seed, version=__version__,
        shape=sim.system.shape, base_positions=sim.system.base.position, **every)


def run(config, out, *, force: bool = False, progress=None, reporters=()) -> RunSummary:
    """Simulate ``config`` into directory ``out``; returns a summary.

    ``progress`` is a callable (see :class:`slipsim.io.progress.Progress`) or None.
    """
    from .engine.simulation import Simulation

    out = Path(out)
    check_directory(out, force)
    sim = Simulation(config)       # validates threads etc. before anything is written
    prepare_directory(out)
    writer = h5md_writer(sim, out)
    all_reporters = [writer, *reporters]
    start_step = sim.step
    t0 = time.perf_counter()
    try:
        sim.run(reporters=all_reporters, progress=progress)
    except KeyboardInterrupt:
        last = sim.observe_last(all_reporters)
        raise Interrupted(f"interrupted at step {sim.step}; data up to step {last} saved "
                          f"in {out / 'run.h5'}") from None
    finally:
        for r in all_reporters:
            r.close()
        if progress is not None and hasattr(progress, "close"):
            progress.close()
    wall = time.perf_counter() - t0
    steps = sim.step - start_step
    return RunSummary(out, sim.derived.steps, sim.derived.steps * sim.derived.dt, wall,
                      sim.derived.n_slider * steps / wall if wall > 0 else 0.0, sim.threads)
