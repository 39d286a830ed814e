"""Dominant frequencies from a Welch power spectrum.

The signal (resampled onto its median spacing) is cut into segments of
``segment_time`` (default: a quarter of the window, so about 7 segments with 50 %
overlap), each linearly detrended and Hann-windowed (``scipy.signal.welch``).  Peaks of
the averaged spectrum are local maxima above ``min_frequency``, ranked by prominence
in log-power (by what factor a peak stands above the higher of the two troughs that
separate it from any higher peak: the ripples on one broad peak rank low); each
peak's frequency is refined by a parabola through the log-spectrum, and its power is
the spectrum integrated over the peak's three bins.  Peaks below ``min_frequency``
(default two resolution bins) are ignored: they hold the leakage of the mean and trend;
``max_frequency`` limits the search to a band.  The frequency resolution
(1/segment length) is reported with the peaks.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from slipsim.analysis.inputs import TooShort, field_of, in_window, is_run, series_of, uniform
from slipsim.errors import ConfigError

__all__ = ["welch_spectrum", "Peak", "Spectrum", "dominant_frequencies", "field_frequencies"]


def welch_spectrum(times, signal, *, segment_time: float | None = None):
    """(frequencies Hz, power spectral density unit²/Hz) of ``signal`` (last axis = time)."""
    from scipy.signal import welch

    t = np.asarray(times, dtype=np.float64)
    s = np.asarray(signal, dtype=np.float64)
    if t.size < 8:
        raise TooShort(f"window: a spectrum needs at least 8 samples (got {t.size})")
    flat = s.reshape(-1, t.size)
    rows = [uniform(t, row) for row in flat]
    dt = rows[0][2]
    n = rows[0][0].size
    if segment_time is None:
        nperseg = n // 4
        if nperseg < 8:
            raise TooShort(f"window: the default segments need at least 32 samples (got {n})")
    else:
        nperseg = int(round(segment_time / dt))
    if not 8 <= nperseg <= n:
        raise ConfigError(
            f"segment_time: must span 8 samples to the whole window "
            f"({8 * dt:.3g} to {n * dt:.3g} s; got {nperseg} samples)"
        )
    freq, psd = welch(np.stack([r[1] for r in rows]), fs=1.0 / dt, nperseg=nperseg, detrend="linear")
    return freq, psd.reshape(s.shape[:-1] + freq.shape)


@dataclass(frozen=True)
class Peak:
    """A spectral peak: ``frequency`` (Hz), ``power`` (integrated, unit²) and ``psd`` (unit²/Hz)."""

    frequency: float
    power: float
    psd: float

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Spectrum:
    """The first-ranked peaks (by prominence in log-power, see the module doc) and the
    spectrum's ``resolution`` (Hz)."""

    peaks: list[Peak]
    resolution: float
    frequencies: np.ndarray = field(repr=False)
    psd: np.ndarray = field(repr=False)

    def as_dict(self) -> dict:
        return {"peaks": [p.as_dict() for p in self.peaks], "resolution": self.resolution}


def _peaks(freq, psd, n, min_frequency, max_frequency) -> list[Peak]:
    from scipy.signal import find_peaks

    df = freq[1] - freq[0]
    if min_frequency is None:  # the lowest bins hold the leakage of the detrended mean
        min_frequency = 2 * df
    # ranked by prominence in log-power, so that the ripples on one broad peak (such as
    # the harmonics of a stick-slip cycle) do not outrank a distinct peak elsewhere
    idx, props = find_peaks(np.log(psd + 1e-300), prominence=0)
    keep = (freq[idx] >= min_frequency) & (freq[idx] <= (max_frequency or np.inf))
    idx, prominence = idx[keep], props["prominences"][keep]
    out = []
    for i in idx[np.argsort(prominence, kind="stable")[::-1][:n]]:
        la, lb, lc = np.log(psd[i - 1 : i + 2] + 1e-300)
        den = la - 2 * lb + lc
        shift = 0.5 * (la - lc) / den if den < 0 else 0.0
        out.append(Peak(float(freq[i] + shift * df), float(psd[i - 1 : i + 2].sum() * df), float(psd[i])))
    return out


def dominant_frequencies(
    times,
    signal=None,
    *,
    quantity: str = "base_force",
    component: str = "z",
    window=None,
    n: int = 3,
    segment_time: float | None = None,
    min_frequency: float | None = None,
    max_frequency: float | None = None,
) -> Spectrum:
    """The ``n`` first-ranked spectral peaks of ``signal`` (or of a run's series ``quantity``,
    by default the summed normal force ``base_force`` z) inside ``window``."""
    if is_run(times):
        times, signal = series_of(times, quantity, component, window=window)
        window = None
    t, s = np.asarray(times, dtype=np.float64), np.asarray(signal, dtype=np.float64)
    m = in_window(t, window)
    freq, psd = welch_spectrum(t[m], s[m], segment_time=segment_time)
    return Spectrum(_peaks(freq, psd, n, min_frequency, max_frequency), float(freq[1] - freq[0]), freq, psd)


def field_frequencies(
    times,
    field=None,
    *,
    quantity: str = "normal_force",
    window=None,
    n: int = 3,
    segment_time: float | None = None,
    min_frequency: float | None = None,
    max_frequency: float | None = None,
) -> Spectrum:
    """Peaks of the per-particle spectrum: the Welch spectra of every site of ``field``
    (time, y, x), averaged over the sites (or of a run's field ``quantity``, on its regular
    frames: the dense frames of slips would make the median spacing meaningless)."""
    if is_run(times):
        times, _, _, field = field_of(times, quantity, window=window, regular=True)
        window = None
    t = np.asarray(times, dtype=np.float64)
    m = in_window(t, window)
    f = np.moveaxis(np.asarray(field, dtype=np.float64)[m], 0, -1)
    freq, psd = welch_spectrum(t[m], f, segment_time=segment_time)
    mean = psd.reshape(-1, freq.size).mean(axis=0)
    return Spectrum(_peaks(freq, mean, n, min_frequency, max_frequency), float(freq[1] - freq[0]), freq, mean)
