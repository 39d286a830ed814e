"""Slip events of the bottom layer: local slips and whether they grow into a global slip.

A bottom site *slips* in a field frame when its slip rate (by default v_x) exceeds
``threshold``.  A slip event is a run of consecutive frames in which some site slips
(gaps of up to ``merge_frames`` quiet frames are bridged).  It nucleates where the first
slipping sites are, and it is *global* when the sites that slipped at some moment of the
event cover at least ``global_fraction`` of the bottom layer (Zapperi et al.'s picture:
a local nucleus spreads until the whole interface has slipped), otherwise *local*.
An event that touches the window's first or last frame is *truncated*: it began before
the window (its nucleation was not seen, so it is never global) or was still running
at its end (its area and slip are lower bounds).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from slipsim.analysis.inputs import field_of, finite, in_window
from slipsim.errors import ConfigError

__all__ = [
    "slip_rate",
    "episodes",
    "SlipEvent",
    "slip_events",
    "slip_map",
    "check_threshold",
    "check_fraction",
]

RATES = ("velocity", "displacement", "contacts")


def slip_rate(run, quantity: str = "velocity", window=None):
    """(times, x, y, rate (time, y, x)) of a run inside ``window``: ``velocity`` x;
    ``displacement`` x divided by the frame interval (the mean velocity since the previous
    frame; zero in the first); or ``contacts``, the junctions each site has lost since the
    window's first frame (detachment, in junctions: for a window that starts stuck)."""
    if quantity not in RATES:
        raise ConfigError(f"slip_quantity: must be one of {', '.join(RATES)} (got {quantity!r})")
    t, x, y, v = field_of(run, quantity)
    if quantity == "displacement":
        dt = np.diff(t, prepend=t[0])
        v = np.divide(v, dt[:, None, None], out=np.zeros_like(v), where=dt[:, None, None] > 0)
    m = in_window(t, window)
    t, v = t[m], v[m]
    if quantity == "contacts" and t.size:
        v = v[0] - v
    return t, x, y, v


def episodes(active: np.ndarray, merge_frames: int = 1, times=None) -> list[tuple[int, int]]:
    """(first, last) frame indices of the runs of True in ``active``, bridging gaps of up to
    ``merge_frames`` quiet frames.  With the frame ``times``, a gap is bridged when its
    active frames are at most ``merge_frames + 1`` of the longest frame interval apart: the
    same for evenly spaced frames, and, when dense frames of slips were recorded between
    regular ones, a lull they show inside a slip splits no event the regular frames see
    as one."""
    idx = np.flatnonzero(active)
    if idx.size == 0:
        return []
    if times is not None:
        t = np.asarray(times, dtype=np.float64)
        longest = float(np.diff(t).max()) if t.size > 1 else 0.0
        breaks = np.flatnonzero(np.diff(t[idx]) > (merge_frames + 1) * longest * (1 + 1e-6))
    else:
        breaks = np.flatnonzero(np.diff(idx) > merge_frames + 1)
    starts = np.r_[idx[0], idx[breaks + 1]]
    ends = np.r_[idx[breaks], idx[-1]]
    return list(zip(starts.tolist(), ends.tolist()))


def slip_map(times, rate, first: int, last: int, displacement=None) -> np.ndarray:
    """Slip (m) of each site (y, x) during frames first..last: the recorded displacement
    summed over those frames, or the rate integrated by the trapezoid rule."""
    if displacement is not None:
        return np.asarray(displacement)[first : last + 1].sum(axis=0)
    from scipy.integrate import trapezoid

    lo, hi = max(first - 1, 0), min(last + 1, len(times) - 1)
    return trapezoid(rate[lo : hi + 1], times[lo : hi + 1], axis=0)


@dataclass(frozen=True)
class SlipEvent:
    """One slip event; fractions are of the bottom sites, slips in m over the slipped sites;
    ``truncated``: it touches the window's first or last frame (see the module doc)."""

    start_time: float
    end_time: float
    nucleation_x: float
    nucleation_y: float
    peak_fraction: float
    area_fraction: float
    global_slip: bool
    mean_slip: float
    max_slip: float
    truncated: bool

    def as_dict(self) -> dict:
        return asdict(self)


def check_threshold(threshold) -> None:
    """ConfigError unless the slip rate threshold is > 0."""
    if threshold is None or not threshold > 0:
        raise ConfigError(f"threshold: the slip rate threshold must be > 0 m/s (got {threshold})")


def check_fraction(global_fraction) -> None:
    """ConfigError unless 0 < global_fraction <= 1."""
    if not 0 < global_fraction <= 1:
        raise ConfigError(f"global_fraction: must be in (0, 1] (got {global_fraction})")


def slip_events(
    times,
    x,
    y,
    rate,
    *,
    threshold: float,
    global_fraction: float = 0.9,
    merge_frames: int = 1,
    displacement=None,
) -> list[SlipEvent]:
    """Slip events of a slip-rate field ``rate`` (time, y, x) on sites ``x``, ``y`` (m)."""
    check_threshold(threshold)
    check_fraction(global_fraction)
    t = np.asarray(times, dtype=np.float64)
    r = finite("rate", rate, t)
    slipping = r > threshold
    out = []
    for i0, i1 in episodes(slipping.any(axis=(1, 2)), merge_frames, t):
        started_before = i0 == 0
        first = slipping[i0]
        iy, ix = np.nonzero(first)
        covered = slipping[i0 : i1 + 1].any(axis=0)
        slip = slip_map(t, r, i0, i1, displacement)[covered]
        area = float(covered.mean())
        out.append(
            SlipEvent(
                float(t[i0]),
                float(t[i1]),
                float(np.mean(np.asarray(x)[ix])),
                float(np.mean(np.asarray(y)[iy])),
                float(slipping[i0 : i1 + 1].mean(axis=(1, 2)).max()),
                area,
                area >= global_fraction and not started_before,
                float(slip.mean()),
                float(slip.max()),
                started_before or i1 == t.size - 1,
            )
        )
    return out
