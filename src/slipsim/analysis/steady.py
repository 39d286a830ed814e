"""Time to steady sliding: when the centre of mass settles around the piston velocity.

Criterion: the mean sliding velocity over a trailing averaging window,
``(x_cm(t) - x_cm(t - T_avg)) / T_avg``, lies within ``tolerance * vw`` of ``vw`` at
every later time.  The steady-state time is the start of the first such window.
Averaging the displacement instead of the sampled velocity makes the criterion exact
for stick–slip, where v_cm bursts far above vw between long stops.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from slipsim.analysis.inputs import finite, is_run, load_start, series_of
from slipsim.errors import ConfigError

__all__ = ["SteadyState", "steady_state_time"]


@dataclass(frozen=True)
class SteadyState:
    """``time`` (None: never steady), ``resolution`` (sample spacing) and the criterion."""

    time: float | None
    resolution: float
    averaging_time: float
    tolerance: float
    criterion: str

    def as_dict(self) -> dict:
        return asdict(self)


def steady_state_time(
    times,
    com_position=None,
    vw: float | None = None,
    *,
    averaging_time: float,
    tolerance: float = 0.2,
    start: float = 0.0,
) -> SteadyState:
    """First time after which the running mean of v_cm,x stays within ``tolerance * vw`` of vw.

    ``times``, ``com_position`` (x of the centre of mass, m) and ``vw`` (m/s), or a run as
    ``steady_state_time(run, averaging_time=...)``.  Windows starting before ``start``
    (the piston's start) are not considered.
    """
    if is_run(times):
        run = times
        t, x = series_of(run, "com_position")
        return steady_state_time(
            t,
            x,
            float(run.derived["vw"]),
            averaging_time=averaging_time,
            tolerance=tolerance,
            start=max(start, load_start(run)),
        )
    if vw is None or not vw > 0:
        raise ConfigError(f"vw: must be > 0 m/s to define steady sliding (got {vw})")
    if not averaging_time > 0:
        raise ConfigError(f"averaging_time: must be > 0 s (got {averaging_time})")
    if not 0 < tolerance < 1:
        raise ConfigError(f"tolerance: must be in (0, 1) (got {tolerance})")
    t = finite("times", times)
    x = finite("com_position", com_position, t)
    criterion = (
        f"mean v_cm,x over every later {averaging_time:.4g} s window within "
        f"±{tolerance:.0%} of vw = {vw:g} m/s"
    )
    resolution = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    window_start = t - averaging_time
    ends = np.flatnonzero(window_start >= max(start, t[0]))
    if ends.size == 0:
        return SteadyState(None, resolution, averaging_time, tolerance, criterion)
    v_mean = (x[ends] - np.interp(window_start[ends], t, x)) / averaging_time
    bad = np.flatnonzero(np.abs(v_mean - vw) > tolerance * vw)
    first = 0 if bad.size == 0 else bad[-1] + 1
    if first >= ends.size:
        return SteadyState(None, resolution, averaging_time, tolerance, criterion)
    return SteadyState(float(window_start[ends[first]]), resolution, averaging_time, tolerance, criterion)
