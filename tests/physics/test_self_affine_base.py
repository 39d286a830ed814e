"""The self-affine base has the spectrum it is asked for: its Hurst exponent and rms height,
measured with an estimator written independently of the generator (a radially averaged
periodogram, not the generator's filter)."""
from __future__ import annotations

import numpy as np
import pytest

from helpers import make_config
from slipsim.model.base import base_of
from slipsim.model.derived import derive


def hurst_from_periodogram(h: np.ndarray, spacing: float, q_lo: float, q_hi: float) -> float:
    """H of a 2-D map ``h`` from the log-log slope −2 − 2H of its radially averaged power
    spectrum between the wavenumbers q_lo and q_hi (logarithmic bins)."""
    ny, nx = h.shape
    power = np.abs(np.fft.fft2(h - h.mean())) ** 2
    qx = 2 * np.pi * np.fft.fftfreq(nx, d=spacing)
    qy = 2 * np.pi * np.fft.fftfreq(ny, d=spacing)
    q = np.sqrt(qx[None, :] ** 2 + qy[:, None] ** 2).ravel()
    edges = np.geomspace(q_lo, q_hi, 16)
    which = np.digitize(q, edges)
    centres, means = [], []
    for b in range(1, len(edges)):
        sel = which == b
        if sel.sum() >= 4:
            centres.append(np.exp(np.log(q[sel]).mean()))
            means.append(power.ravel()[sel].mean())
    slope = np.polyfit(np.log(centres), np.log(means), 1)[0]
    return -slope / 2 - 1


@pytest.mark.parametrize("hurst", [0.5, 0.8])
def test_self_affine_base_has_the_hurst_exponent_and_rms_height_asked_for(hurst):
    rms, short, long = 0.5, 4.0, 128.0
    cfg = make_config("slider.nx=10", "slider.ny=10", "base.kind=self_affine", "base.length=256",
                      "base.width=256", f"base.hurst={hurst}", f"base.rms_height={rms}",
                      f"base.short_cutoff={short}", f"base.long_cutoff={long}")
    l0 = derive(cfg).l0
    found, rms_found = [], []
    for seed in range(4):
        z = base_of(cfg.base, l0, np.random.default_rng(seed))[:, 2].reshape(256, 256) / l0
        # between the cut-offs, a factor of 2 away from each
        found.append(hurst_from_periodogram(z, 1.0, 2 * (2 * np.pi / long),
                                            0.5 * (2 * np.pi / short)))
        rms_found.append(np.sqrt(np.mean((z - z.mean()) ** 2)))
    assert np.mean(found) == pytest.approx(hurst, abs=0.05)
    np.testing.assert_allclose(rms_found, rms, rtol=0.03)
