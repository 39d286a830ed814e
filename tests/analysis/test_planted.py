"""Each analysis recovers an answer planted in a synthetic signal or field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slipsim import analysis
from slipsim.analysis.inputs import Speeds, check_window
from slipsim.errors import ConfigError
from slipsim.model.derived import rayleigh_speed



def rng(seed=7):
    """A generator of its own for each planted signal: no test depends on another's draws."""
    return np.random.default_rng(seed)

SPEEDS = Speeds(c_L=356.5, c_T=178.3, c_R=170.9)


def front_field(speed, x0, t0, *, arrest=None, nx=40, ny=6, frames=400, noise=0.05, seed=7):
    """Slip rate 1 m/s behind a bilateral front from x0 at t0 (until ``arrest`` m from x0),
    0 ahead of it, plus Gaussian noise of ``noise`` m/s."""
    x = np.arange(nx) * 0.0075
    y = np.arange(ny) * 0.0075
    t = np.linspace(0.0, 0.06, frames)
    reached = np.abs(x - x0) <= (np.inf if arrest is None else arrest)
    arrival = np.where(reached, t0 + np.abs(x - x0) / speed, np.inf)
    rate = (t[:, None, None] >= arrival[None, None, :]) * np.ones((1, ny, 1))
    return t, x, y, rate + noise * rng(seed).standard_normal(rate.shape)


def test_front_of_planted_speed_and_start_point_is_recovered_in_both_directions():
    x0 = 13 * 0.0075  # on a lattice column
    t, x, y, rate = front_field(speed=8.0, x0=x0, t0=0.01)
    fronts = analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS)
    assert sorted(f.direction for f in fronts) == [-1, 1]
    frame = t[1] - t[0]
    for f in fronts:
        # arrivals are read to a fraction of a frame: the speed within 2 %, with a quoted
        # uncertainty that is positive and small (coverage: the test below)
        assert f.speed == pytest.approx(8.0, rel=0.02)
        assert 0 < f.speed_uncertainty < 0.05 * f.speed
        assert f.nucleation_x == pytest.approx(x0)
        assert f.start_time == pytest.approx(0.01, abs=frame)
        assert f.whole_slider and f.type == "slow"
        assert all(s == pytest.approx(8.0, rel=0.05) for s in f.row_speeds)


def test_front_speed_uncertainty_covers_the_planted_speed_in_most_noisy_fields():
    hits = fronts = 0
    for seed in range(10):
        t, x, y, rate = front_field(speed=8.0, x0=13 * 0.0075, t0=0.01, seed=100 + seed)
        for f in analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS):
            fronts += 1
            hits += abs(f.speed - 8.0) <= f.speed_uncertainty
    assert fronts == 20 and hits / fronts >= 0.68  # a 68 % interval


def test_arrival_time_is_interpolated_between_the_frames_around_the_crossing():
    t = np.array([0.0, 1e-3, 2e-3, 3e-3])
    # column 0 crosses 0.5 a quarter of the way from frame 1 to 2; column 1 is above
    # the threshold from frame 0 on (the crossing is not in the frames); column 2 never is
    signal = np.array([[0.0, 0.9, 0.0], [0.2, 0.9, 0.1], [1.4, 0.9, 0.1], [1.4, 0.9, 0.1]])
    a = analysis.arrival_times(t, signal, 0.5)
    assert a[0] == pytest.approx(1e-3 + 0.25e-3, abs=1e-12)
    assert np.isnan(a[1]) and np.isnan(a[2])


def test_arrested_front_reports_how_far_it_got():
    t, x, y, rate = front_field(speed=20.0, x0=0.0, t0=0.005, arrest=0.15)
    (front,) = analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS)
    assert front.direction == 1 and not front.whole_slider
    assert front.extent == pytest.approx(0.15, abs=0.0075)  # one lattice spacing
    assert front.speed == pytest.approx(20.0, rel=0.03)


def test_row_speeds_need_min_columns_arrivals_like_the_front():
    t, x, y, rate = front_field(speed=8.0, x0=0.0, t0=0.01, arrest=0.03, noise=0.0)  # 5 columns
    rate[:, 0, 3:] = 0.0  # row 0 reaches 3 columns only; the width mean still reaches 5
    (front,) = analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS, min_columns=5)
    assert front.columns == 5
    assert front.row_speeds[0] is None and all(s is not None for s in front.row_speeds[1:])


def test_front_faster_than_the_frames_resolve_is_reported_as_a_lower_bound():
    t, x, y, rate = front_field(speed=5000.0, x0=0.0, t0=0.02)
    (front,) = analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS)
    assert front.speed is None and front.type == "unresolved"
    frame = t[1] - t[0]
    # a true lower bound: the arrivals of a crossing within one frame span at most two
    # frames, and the bound allows a frame more at either end
    assert x[-1] / (4 * frame) <= front.speed_min <= 5000.0


def test_speed_min_stays_below_a_front_that_crosses_in_one_to_two_frames():
    # starting just after a frame, the crossing (1.5 frames) reaches the columns within
    # two frame intervals: interpolated arrivals one frame apart
    frame = 0.06 / 399
    t, x, y, rate = front_field(speed=1300.0, x0=0.0, t0=133.01 * frame, noise=0.0)
    assert 1 < x[-1] / 1300.0 / frame < 2
    (front,) = analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS)
    assert front.speed is None and front.speed_min <= 1300.0


def test_slip_already_running_at_the_window_start_gives_a_truncated_event_and_no_front():
    t, x, y, rate = front_field(speed=20.0, x0=0.0, t0=0.01, noise=0.0)
    inside = t >= 0.02  # the window opens while the front is running
    t, rate = t[inside], rate[inside]
    (event,) = analysis.slip_events(t, x, y, rate, threshold=0.5, global_fraction=0.1)
    assert event.truncated and not event.global_slip  # its nucleation was before the window
    assert analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS) == []


def test_slip_running_into_the_window_end_is_flagged_truncated():
    t, x, y, rate = front_field(speed=20.0, x0=0.0, t0=0.01, noise=0.0)
    (event,) = analysis.slip_events(t, x, y, rate, threshold=0.5)
    (front,) = analysis.detect_fronts(t, x, y, rate, threshold=0.5, speeds=SPEEDS)
    assert event.truncated and event.global_slip  # seen from its start: a real global slip
    assert front.truncated and front.nucleation_x == 0.0
    quiet = rate.copy()
    quiet[-3:] = 0.0  # the slip ends inside the window
    (event,) = analysis.slip_events(t, x, y, quiet, threshold=0.5)
    (front,) = analysis.detect_fronts(t, x, y, quiet, threshold=0.5, speeds=SPEEDS)
    assert not event.truncated and not front.truncated


@pytest.mark.parametrize(
    "speed, kind",
    [
        (5.0, "slow"),
        (100.0, "sub-Rayleigh"),
        (175.0, "sub-shear"),
        (300.0, "intersonic"),
        (400.0, "supersonic"),
    ],
)
def test_front_types_follow_the_lattice_wave_speeds(speed, kind):
    assert analysis.classify_speed(speed, SPEEDS.c_L, SPEEDS.c_T, SPEEDS.c_R) == kind


def test_rayleigh_speed_of_an_isotropic_lattice_is_the_poisson_quarter_value():
    # k2 = k1 is isotropic with Poisson ratio 1/4: c_R/c_T = 0.919402 (root of the Rayleigh equation)
    assert rayleigh_speed(1.0, 1.0, 1.0, 1.0) == pytest.approx(0.919402, abs=2e-6)
    c_t = math.sqrt(0.5)
    assert 0.9 * c_t < rayleigh_speed(1.0, 0.5, 1.0, 1.0) < c_t  # anisotropic: still below c_T


def test_sum_of_sines_gives_its_frequencies_strongest_first():
    t = np.arange(0, 2.0, 1e-4)
    signal = 3.0 * np.sin(2 * np.pi * 64.59 * t) + 1.5 * np.sin(2 * np.pi * 91.19 * t + 1.0)
    signal += 0.5 * rng().standard_normal(t.size) + 200.0
    spec = analysis.dominant_frequencies(t, signal, n=2)
    f1, f2 = (p.frequency for p in spec.peaks)
    # parabolic interpolation of a Hann-window peak is good to a small fraction of a bin
    assert f1 == pytest.approx(64.59, abs=0.25 * spec.resolution)
    assert f2 == pytest.approx(91.19, abs=0.25 * spec.resolution)
    # power of a sine of amplitude A is A²/2; the three Hann bins around a peak hold
    # 98–100 % of it at any offset of the line from the bin centre
    assert spec.peaks[0].power == pytest.approx(4.5, rel=0.03)
    assert spec.peaks[1].power == pytest.approx(1.125, rel=0.03)


def test_ripples_of_a_broad_peak_do_not_crowd_out_a_weaker_distinct_line():
    # a resonance near 1 kHz driven by noise: its Welch estimate is a hump covered in
    # local maxima, each of them more powerful than the separate 300 Hz line
    from scipy.signal import lfilter

    fs, f_ring, r = 5000.0, 1000.0, 0.98            # half-width (1 - r) fs / 2π ≈ 16 Hz
    t = np.arange(0, 6.0, 1 / fs)
    w = 2 * np.pi * f_ring / fs
    hump = lfilter([1.0], [1.0, -2 * r * np.cos(w), r * r], rng().standard_normal(t.size))
    signal = hump + 0.25 * np.sin(2 * np.pi * 300.0 * t)
    spec = analysis.dominant_frequencies(t, signal, n=2, segment_time=0.5)
    top, line = spec.peaks
    assert top.frequency == pytest.approx(f_ring, abs=2 * 16.0)
    assert line.frequency == pytest.approx(300.0, abs=0.25 * spec.resolution)
    # the line sits on the noise of the hump's flank, which adds to its three bins
    assert line.power == pytest.approx(0.25 ** 2 / 2, rel=0.2)
    assert line.power < top.power / 10


def test_per_particle_spectrum_finds_the_frequency_every_site_shares():
    t = np.arange(0, 1.0, 2e-4)
    g = rng()
    phase = g.uniform(0, 2 * np.pi, (3, 4))
    field = np.sin(2 * np.pi * 120.0 * t[:, None, None] + phase) + 0.3 * g.standard_normal((t.size, 3, 4))
    spec = analysis.field_frequencies(t, field, n=1)
    assert spec.peaks[0].frequency == pytest.approx(120.0, abs=0.25 * spec.resolution)


def stick_slip(period, t):
    """A stick–slip velocity: slow creep, then a short burst, repeating every ``period``."""
    phase = (t / period) % 1.0
    return np.where(phase < 0.9, 0.05, 4.0 * np.sin(np.pi * (phase - 0.9) / 0.1))


def test_periodic_signal_gives_its_period_with_an_uncertainty_that_covers_it():
    t = np.arange(0, 3.0, 3e-4)
    v = stick_slip(0.0731, t) + 0.05 * rng().standard_normal(t.size)
    p = analysis.cycle_period(t, v)
    assert p.period == pytest.approx(0.0731, rel=0.005)
    assert abs(p.period - 0.0731) <= 3 * p.uncertainty
    assert p.peaks >= 5 and p.cycles == pytest.approx(3.0 / 0.0731, rel=0.01)


def test_noise_has_no_period():
    t = np.arange(0, 1.0, 1e-3)
    assert analysis.cycle_period(t, rng().standard_normal(t.size)) is None


def friction_trace():
    """mu rises linearly to 0.4 at t = 0.3 s, the slider slips, mu drops to 0.15 ± 0.01."""
    t, g = np.arange(0, 2.0, 1e-3), rng()
    mu = np.where(t < 0.3, 0.4 * t / 0.3, 0.15 + 0.01 * g.standard_normal(t.size))
    mu[t < 0.05] = 0.6  # landing transient before the piston starts: neither slip nor peak
    v = np.where(t < 0.3, 0.04, 0.3 + 0.1 * g.standard_normal(t.size))  # sliding: above vw
    v[t < 0.05] = 3.0
    return t, mu, v


def test_friction_trace_gives_its_peak_as_static_and_its_plateau_as_kinetic():
    t, mu, v = friction_trace()
    st = analysis.static_friction(t, mu, v, 0.1, load_start_time=0.05)
    assert st.global_slip and st.mu_static == pytest.approx(0.4, abs=0.002)
    assert st.slip_time == pytest.approx(0.3, abs=2e-3)
    kin = analysis.kinetic_friction(t, mu, window=(0.5, 2.0))
    assert kin.mean == pytest.approx(0.15, abs=3 * 0.01 / math.sqrt(kin.samples))
    assert kin.std == pytest.approx(0.01, rel=0.1)


def test_no_global_slip_when_the_slider_never_outruns_the_piston():
    t, mu, _ = friction_trace()
    st = analysis.static_friction(t, mu, np.full(t.size, 0.04), 0.1, load_start_time=0.05)
    assert not st.global_slip and st.mu_static is None and st.mu_max == pytest.approx(0.4, abs=0.02)


def test_steady_state_time_of_a_planted_ramp():
    # v_cm ramps linearly from 0 to vw over 2 s, then stays
    vw, t = 0.1, np.arange(0, 5.0, 1e-3)
    v = np.minimum(t / 2.0, 1.0) * vw
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    st = analysis.steady_state_time(t, x, vw, averaging_time=0.2, tolerance=0.02)
    # a window [s, s + 0.2] with 1.8 < s < 2 misses vw (2 - s)²/4 of displacement:
    # mean = vw [1 - (2 - s)² / 0.8] = 0.98 vw  →  (2 - s)² = 0.016
    assert st.time == pytest.approx(2 - math.sqrt(0.016), abs=2e-3)


def test_slip_events_tell_a_local_slip_from_a_global_one():
    t = np.arange(100) * 1e-4
    rate = np.full((100, 4, 10), 0.5)  # creep below the threshold
    rate[10:15, 1:3, 4:6] = 2.0  # a local nucleus, 4 of 40 sites
    rate[50:70, :, :] = 2.0  # the whole interface
    events = analysis.slip_events(t, np.arange(10) * 0.0075, np.arange(4) * 0.0075, rate, threshold=1.0)
    assert [e.global_slip for e in events] == [False, True]
    assert events[0].area_fraction == pytest.approx(0.1)
    assert events[0].nucleation_x == pytest.approx(4.5 * 0.0075)
    assert events[1].start_time == pytest.approx(50e-4)
    # slip left behind: the trapezoid from the frame before the event to the one after,
    # 0.5 -> 2 (20 frames) -> 0.5 m/s: (1.25 + 19 * 2 + 1.25) m/s * 1e-4 s, exactly
    assert events[1].mean_slip == pytest.approx(40.5e-4, rel=1e-12)
    assert not any(e.truncated for e in events)


@pytest.mark.parametrize("gap, count", [(1, 1), (2, 2)])
def test_one_quiet_frame_inside_a_slip_is_bridged_two_are_not(gap, count):
    t = np.arange(60) * 1e-4
    rate = np.zeros((60, 2, 5))
    rate[10:20] = rate[20 + gap : 30 + gap] = 2.0
    events = analysis.slip_events(t, np.arange(5) * 0.0075, np.arange(2) * 0.0075, rate, threshold=1.0)
    assert len(events) == count


def test_window_without_recorded_frames_is_refused_with_the_recorded_span():
    t = np.linspace(0.0, 0.5, 11)
    check_window(t, (0.1, 0.2))  # holds frames: accepted
    refused = r"--window: no recorded frames in \[0.6, 0.9\] s \(recorded: 0 to 0.5 s\)"
    with pytest.raises(ConfigError, match=refused):
        check_window(t, (0.6, 0.9))
    with pytest.raises(ConfigError, match="--zoom"):
        check_window(t, (0.11, 0.12), what="--zoom")  # between two frames


def test_nan_in_a_signal_is_refused_with_its_name_and_time():
    t = np.arange(0, 1.0, 1e-3)
    v = np.sin(2 * np.pi * 10 * t)
    v[300] = np.nan
    with pytest.raises(ConfigError, match=r"signal: must be finite \(NaN/inf at t = 0.3 s\)"):
        analysis.cycle_period(t, v)
    with pytest.raises(ConfigError, match="signal: must be finite"):
        analysis.dominant_frequencies(t, v)
    with pytest.raises(ConfigError, match="mu: must be finite"):
        analysis.static_friction(t, v, np.zeros(t.size), 0.1)
    with pytest.raises(ConfigError, match="com_position: must be finite"):
        analysis.steady_state_time(t, v, 0.1, averaging_time=0.1)
    with pytest.raises(ConfigError, match="rate: must be finite"):
        analysis.slip_events(t[:3], [0.0], [0.0], np.full((3, 1, 1), np.nan), threshold=1.0)


@pytest.mark.parametrize("text", ["1", "2:1", "a:b", "1:2:3"])
def test_bad_window_is_refused_with_its_name(text):
    with pytest.raises(ConfigError, match="--window"):
        analysis.parse_window(text)


def test_open_windows_reach_the_ends():
    assert analysis.parse_window("2:") == (2.0, math.inf)
    assert analysis.parse_window(":1.5") == (-math.inf, 1.5)
