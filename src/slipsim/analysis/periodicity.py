"""Period of a semi-periodic signal from its autocorrelation.

The autocorrelation of the mean-free signal is searched for peaks above
``min_correlation`` beyond its first zero crossing.  The first one at least half as prominent
as the most prominent gives a trial period T1 (ringing after each slip makes small early
peaks, multiples of the period make late ones); the peaks nearest k*T1 (k = 1, 2, ...) are
refined by a parabola through three lags, and the period is the least-squares slope of peak
lag against k, with its standard error as the uncertainty (never below half a sample spacing
divided by the largest k: what the sampling resolves).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from slipsim.analysis.inputs import in_window, is_run, series_of, uniform

__all__ = ["autocorrelation", "Period", "cycle_period"]

#: Lags searched, as a fraction of the window: beyond half, too few samples overlap.
MAX_LAG_FRACTION = 0.5


def autocorrelation(signal: np.ndarray) -> np.ndarray:
    """Normalised autocorrelation (1 at lag 0) of the mean-free signal, by FFT."""
    x = np.asarray(signal, dtype=np.float64) - np.mean(signal)
    n = x.size
    spec = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[:n]
    acf /= n - np.arange(n)  # unbiased: each lag averaged over its own overlap
    return acf / acf[0] if acf[0] > 0 else np.zeros(n)


@dataclass(frozen=True)
class Period:
    """``period`` and ``uncertainty`` (s), the autocorrelation at the first peak, how many
    peaks (multiples of the period) the fit used, and the window's number of cycles."""

    period: float
    uncertainty: float
    correlation: float
    peaks: int
    cycles: float

    def as_dict(self) -> dict:
        return asdict(self)


def _refine(acf: np.ndarray, i: int) -> float:
    """Sub-sample position of the maximum near index i (parabola through i-1, i, i+1)."""
    if i <= 0 or i >= acf.size - 1:
        return float(i)
    a, b, c = acf[i - 1], acf[i], acf[i + 1]
    den = a - 2 * b + c
    return float(i) if den >= 0 else i + 0.5 * (a - c) / den


def cycle_period(
    times,
    signal=None,
    *,
    quantity: str = "com_velocity",
    window=None,
    min_correlation: float = 0.2,
) -> Period | None:
    """Period of ``signal`` sampled at ``times`` (or of series ``quantity`` of a run), inside
    ``window``; None when the autocorrelation has no peak above ``min_correlation`` within
    :data:`MAX_LAG_FRACTION` of the window (the signal is not periodic there)."""
    from scipy.signal import find_peaks

    if is_run(times):
        times, signal = series_of(times, quantity, window=window)
        window = None
    t, s = np.asarray(times, dtype=np.float64), np.asarray(signal, dtype=np.float64)
    m = in_window(t, window)
    t, s, dt = uniform(t[m], s[m])
    acf = autocorrelation(s)
    max_lag = int(MAX_LAG_FRACTION * acf.size)
    negative = np.flatnonzero(acf[:max_lag] < 0)
    if negative.size == 0:
        return None
    peaks, props = find_peaks(acf[:max_lag], height=min_correlation, prominence=0)
    keep = peaks > negative[0]
    peaks, prominence = peaks[keep], props["prominences"][keep]
    if peaks.size == 0:
        return None
    best = int(peaks[np.argmax(prominence >= 0.5 * prominence.max())])
    first = _refine(acf, best)
    lags, ks = [first], [1]
    for k in range(2, int(max_lag / first) + 1):
        near = peaks[np.abs(peaks - k * first) < 0.25 * first]
        if near.size:
            lags.append(_refine(acf, int(near[np.argmax(acf[near])])))
            ks.append(k)
    ks_a, lags_a = np.asarray(ks, float), np.asarray(lags) * dt
    period = float(np.sum(ks_a * lags_a) / np.sum(ks_a**2))
    if ks_a.size > 1:
        resid = lags_a - period * ks_a
        err = float(np.sqrt(np.sum(resid**2) / (ks_a.size - 1) / np.sum(ks_a**2)))
    else:
        err = 0.0
    err = max(err, 0.5 * dt / ks_a[-1])  # never better than the sampling allows
    return Period(period, float(err), float(acf[best]), int(ks_a.size), float((t[-1] - t[0]) / period))
