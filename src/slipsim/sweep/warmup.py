"""Warm Numba's on-disk cache before members run, so that workers never compile at once.

The driver warms it once before any worker starts; each worker process warms it again
before its first member, which on a warm cache only loads the kernels.  Every warm-up
holds a file lock in the cache directory, so processes sharing one cache (the workers of
one node, or of a shared file system) compile into it one at a time, and the others then
find it warm.  One warm-up per distinct contact law and kind of base: a two-step run of a
member's configuration, through the writer, so every compiled function a run uses is built.
"""
from __future__ import annotations

import contextlib
import tempfile
from pathlib import Path
from typing import Iterable

__all__ = ["cache_directory", "warm_cache"]

#: The warm-up keys already warmed in this process.
_WARMED: set[tuple] = set()


def cache_directory() -> Path:
    """The directory of Numba's cache of the time loop (``$SLIPSIM_CACHE_DIR`` when set)."""
    from slipsim.engine.kernels import advance

    return Path(advance._cache._cache_path)  # numba's own choice of locator (no public API)


@contextlib.contextmanager
def _cache_lock():
    import fcntl

    directory = cache_directory()
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / "slipsim-warmup.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _key(cfg) -> tuple:
    return (cfg.contact.law, cfg.base.enabled, cfg.base.kind, cfg.piston.enabled)


def _two_steps(cfg):
    from slipsim.model.parameters import config_to_dict, validate_config

    data = config_to_dict(cfg)
    data["run"] = {"steps": 2}
    return validate_config(data)


def warm_cache(configs: Iterable) -> int:
    """Build the kernels ``configs`` (SimulationConfigs) need, once per process and key;
    returns how many warm-ups ran."""
    from slipsim.errors import SlipsimError
    from slipsim.runner import run

    todo = {}
    for cfg in configs:
        if _key(cfg) not in _WARMED:
            todo.setdefault(_key(cfg), cfg)
    if not todo:
        return 0
    with _cache_lock():
        for key, cfg in todo.items():
            with tempfile.TemporaryDirectory(prefix="slipsim-warmup-") as tmp:
                # a member that blows up at once has compiled the kernels all the same; its
                # own run records the failure
                with contextlib.suppress(SlipsimError):
                    run(_two_steps(cfg), Path(tmp) / "run")
            _WARMED.add(key)
    return len(todo)
