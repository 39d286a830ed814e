"""Friction coefficients from the piston force: mu(t) = F_piston,x / N.

``N`` is the run's total normal load (derived ``normal_load``: the weight M g' when the
load is gravity alone).  The static coefficient is the
peak of mu(t) between the moment the piston starts pushing and the first global slip;
the kinetic coefficient is the mean (and spread) of mu(t) over a steady window.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from slipsim.analysis.inputs import (
    TooShort,
    finite,
    in_window,
    is_run,
    load_start,
    normal_load,
    series_of,
)
from slipsim.errors import ConfigError

__all__ = ["mu_series", "StaticFriction", "static_friction", "KineticFriction", "kinetic_friction"]


def mu_series(piston_force, load: float | None = None, *, window=None):
    """mu(t) = F_piston,x / N.  ``mu_series(run)`` returns (times, mu) of a run; with arrays,
    ``piston_force`` is F_piston,x (N) and ``load`` the normal load N (N)."""
    run = piston_force if is_run(piston_force) else None
    if run is not None:
        load = normal_load(run)
    if load is None or not load > 0:
        raise ConfigError(
            f"normal_load: the normal load N must be > 0 N for mu = F/N (got {load}; load.gravity = 0?)"
        )
    if run is None:
        return np.asarray(piston_force, dtype=np.float64) / load
    t, f = series_of(run, "piston_force", window=window)
    return t, f / load


@dataclass(frozen=True)
class StaticFriction:
    """``mu_static`` (None without a global slip), when it peaked, when the slip began;
    ``mu_max``: the largest mu(t) reached after loading began, slip or not."""

    mu_static: float | None
    peak_time: float | None
    slip_time: float | None
    global_slip: bool
    mu_max: float
    load_start: float
    criterion: str

    def as_dict(self) -> dict:
        return asdict(self)


def static_friction(
    times,
    mu=None,
    com_velocity=None,
    vw: float | None = None,
    *,
    load_start_time: float = 0.0,
    slip_factor: float = 1.0,
) -> StaticFriction:
    """Peak of mu(t) before the first global slip.

    The first global slip is the first sample after ``load_start_time`` (the piston starts
    pushing; the landing transient before it is ignored) at which the centre of mass moves
    faster than ``slip_factor * vw``: while the slider sticks, only its elastic compression
    moves the centre of mass (at most about vw/2).  ``static_friction(run)`` reads everything
    from the run.
    """
    if is_run(times):
        run = times
        t, mu = mu_series(run)
        _, v = series_of(run, "com_velocity")
        return static_friction(
            t, mu, v, float(run.derived["vw"]), load_start_time=load_start(run), slip_factor=slip_factor
        )
    if vw is None or not vw > 0:
        raise ConfigError(f"vw: the piston velocity must be > 0 m/s for a static friction (got {vw})")
    if not slip_factor > 0:
        raise ConfigError(f"slip_factor: must be > 0 (got {slip_factor})")
    t = finite("times", times)
    mu, v = finite("mu", mu, t), finite("com_velocity", com_velocity, t)
    loaded = t >= load_start_time
    criterion = (
        f"first global slip: v_cm,x > {slip_factor:g}*vw after the piston starts (t >= {load_start_time:g} s)"
    )
    if not loaded.any():
        raise ConfigError(f"load_start_time: {load_start_time:g} s is after the last sample ({t[-1]:g} s)")
    mu_max = float(mu[loaded].max())
    slip = np.flatnonzero(loaded & (v > slip_factor * vw))
    if slip.size == 0:
        return StaticFriction(None, None, None, False, mu_max, load_start_time, criterion)
    before = loaded & (t <= t[slip[0]])
    i = np.flatnonzero(before)[np.argmax(mu[before])]
    return StaticFriction(
        float(mu[i]), float(t[i]), float(t[slip[0]]), True, mu_max, load_start_time, criterion
    )


@dataclass(frozen=True)
class KineticFriction:
    """Mean and standard deviation of mu(t) over ``window`` (``samples`` of them)."""

    mean: float
    std: float
    window: tuple[float, float]
    samples: int

    def as_dict(self) -> dict:
        return asdict(self)


def kinetic_friction(times, mu=None, window: tuple[float, float] | None = None) -> KineticFriction:
    """mu_k over the steady ``window``; ``kinetic_friction(run, window=...)`` reads mu(t) from a run."""
    if is_run(times):
        times, mu = mu_series(times)
    t, mu = np.asarray(times, dtype=np.float64), np.asarray(mu, dtype=np.float64)
    m = in_window(t, window)
    if m.sum() < 2:
        raise TooShort(f"window: needs at least 2 samples of mu(t) (got {int(m.sum())} in {window})")
    return KineticFriction(
        float(mu[m].mean()), float(mu[m].std(ddof=1)), (float(t[m][0]), float(t[m][-1])), int(m.sum())
    )
