"""Study 2, thesis chapter 9: the onset of sliding with the ``onset`` preset.

Region 1 is the first loading and global slip (from the piston's start to the end of
the first global slip event); region 2 is everything after it.  The thesis measured a
front of 2.5 m/s across the slider in region 1 (about 30 000 steps), typical fronts of
4.3 m/s in region 2, and normal-force oscillations of 64.59 Hz (region 1) and 91.19 Hz
(region 2).
"""

from __future__ import annotations

from pathlib import Path
from statistics import median

from slipsim.analysis.inputs import load_start
from slipsim.analysis.spectra import dominant_frequencies, field_frequencies
from slipsim.analysis.summary import Parameters, analyze, fmt, slip_analyses
from slipsim.errors import ConfigError
from slipsim.studies.common import (
    CHOSEN,
    Row,
    event_counts,
    events_cell,
    save_figures,
    markdown_table,
    simulate,
    sweep,
    write_outputs,
)

#: Slip-rate thresholds (multiples of vw) tried for the region-1 front.
THRESHOLDS = (0.5, 1.0, 2.0, 5.0)

#: The thesis's oscillations are slow ones (Figs. 9.12-9.13): the band searched, Hz.
BAND = (20.0, 200.0)


def regions(run) -> tuple[tuple[float, float], tuple[float, float]]:
    """(region 1, region 2) windows: region 1 ends with the last slipping frame of the first
    global slip event, region 2 starts at the next field frame (one that no longer slips)."""
    t_end = float(run.series.time.values[-1])
    events, _ = slip_analyses(run, (load_start(run), t_end))
    first = next((e for e in events if e["global_slip"]), None)
    if first is None:
        raise ConfigError(f"--time: the onset run must reach a global slip (got none by "
                          f"t = {t_end:.4g} s, so no region 1); give a longer --time")
    t1 = first["end_time"]
    later = run.fields.time.values[run.fields.time.values > t1]
    if later.size == 0:
        raise ConfigError(f"--time: the onset run must outlast its first global slip (got one "
                          f"running to t = {t_end:.4g} s, so no region 2); give a longer --time")
    return (load_start(run), t1), (float(later[0]), t_end)


def _speeds(fronts) -> list[float]:
    return [f["speed"] for f in fronts if f["speed"] is not None]


#: Junctions lost per site (width average) that mark the detachment front in region 1.
DETACHMENT = 0.5


def _first_front(run, region, threshold, quantity="velocity"):
    _, fronts = slip_analyses(run, region, Parameters(slip_quantity=quantity, slip_threshold=threshold))
    fronts = sorted((f for f in fronts if f["speed"] is not None), key=lambda f: f["start_time"])
    return fronts[0] if fronts else None


def _peaks(run, window) -> dict:
    """Up to three peaks in BAND of the summed and of the per-particle normal force, one
    Welch segment spanning the window (the regions are short)."""
    length = window[1] - window[0]
    # below two resolution bins (1/length) a peak is the window's leakage, not an oscillation
    spec = dict(
        window=window,
        segment_time=length,
        n=3,
        min_frequency=max(BAND[0], 2.0 / length),
        max_frequency=BAND[1],
    )
    summed, particle = dominant_frequencies(run, **spec), field_frequencies(run, **spec)
    return {
        "summed": [p.frequency for p in summed.peaks],
        "particle": [p.frequency for p in particle.peaks],
        "resolution": summed.resolution,
    }


def measure(run) -> dict:
    """The numbers the study compares, per region."""
    vw = float(run.derived["vw"])
    reg1, reg2 = regions(run)
    full = analyze(run)
    events2, fronts2 = slip_analyses(run, reg2)
    fronts1 = {f"{k:g}*vw": _first_front(run, reg1, k * vw) for k in THRESHOLDS}
    period = full["cycle_period"]["com_velocity"]
    speeds2 = _speeds(fronts2)
    return {
        "region_1": reg1,
        "region_2": reg2,
        "front_1": fronts1["2*vw"],
        "front_1_by_threshold": fronts1,
        "detachment_1": _first_front(run, reg1, DETACHMENT, "contacts"),
        "fronts_2": len(fronts2),
        "fronts_2_resolved": len(speeds2),
        "front_speed_2_median": median(speeds2) if speeds2 else None,
        "front_types_2": sorted({f["type"] for f in fronts2}),
        "frequencies_1": _peaks(run, reg1),
        "frequencies_2": _peaks(run, reg2),
        "cycle_period": period["period"] if period else None,
        "hop_time": float(run.derived["l0"]) / vw,
        "cycle_uncertainty": period["uncertainty"] if period else None,
        "mu_static": full["mu_static"],
        "mu_kinetic": full["mu_kinetic"]["mean"] if full["mu_kinetic"] else None,
        **dict(zip(("slip_events_2", "global_slips_2", "truncated_2"), event_counts(events2))),
        "wave_speeds": full["wave_speeds"],
        "analysis": full,
    }


def _front_text(f) -> str:
    if f is None:
        return "none resolved"
    direction = "forward" if f["direction"] > 0 else "backward"
    return (
        f"{f['speed']:.3g} ± {f['speed_uncertainty']:.2g} m/s, {direction} "
        f"from x = {f['nucleation_x'] * 1e3:.3g} mm, {f['type']}"
    )


def _hz(peaks: dict) -> str:
    if not peaks["summed"] and not peaks["particle"]:
        return "none resolved"

    def one(fs):
        return ", ".join(f"{f:.4g}" for f in fs) or "none"

    return f"{one(peaks['summed'])} / {one(peaks['particle'])} Hz"


def _rows(m: dict, dt: float) -> list[Row]:
    f1 = m["front_1"]
    crossing = (
        "; ".join(
            f"{name}: {f['extent'] / f['speed'] / dt:.3g} steps over {f['extent'] * 1e3:.3g} mm"
            for name, f in (("slip", f1), ("detachment", m["detachment_1"]))
            if f
        )
        or "–"
    )
    per_threshold = "; ".join(
        f"{k}: {fmt(f['speed'] if f else None, '.3g')}" for k, f in m["front_1_by_threshold"].items()
    )
    hz = 1.0 / m["cycle_period"] if m["cycle_period"] else None
    return [
        Row("region-1 front speed", "2.5 m/s", _front_text(f1), f"by slip threshold: {per_threshold} m/s"),
        Row("region-1 front crossing", "≈ 30 000 steps", crossing, "extent / speed / dt"),
        Row(
            "region-1 detachment front",
            "2.5 m/s (the front seen in the fields)",
            _front_text(m["detachment_1"]),
            f"arrival of the loss of {DETACHMENT:g} junction per site (width average), from the piston side",
        ),
        Row(
            "typical region-2 front speed",
            "≈ 4.3 m/s",
            fmt(m["front_speed_2_median"], ".3g", " m/s"),
            f"median of {m['fronts_2_resolved']} resolved of {m['fronts_2']} fronts; "
            f"types {', '.join(m['front_types_2']) or '–'}",
        ),
        Row(
            "normal-force oscillation, region 1",
            "64.59 Hz",
            _hz(m["frequencies_1"]),
            f"Welch peaks in {BAND[0]:g}–{BAND[1]:g} Hz, summed / per particle; resolution "
            f"{m['frequencies_1']['resolution']:.3g} Hz (region 1 lasts one hop)",
        ),
        Row(
            "normal-force oscillation, region 2",
            "91.19 Hz",
            _hz(m["frequencies_2"]),
            f"resolution {m['frequencies_2']['resolution']:.3g} Hz",
        ),
        Row(
            "stick–slip cycle",
            "–",
            f"{fmt(m['cycle_period'], '.4g', ' s')} ({fmt(hz, '.4g', ' Hz')})",
            f"autocorrelation of v_cm; l0/vw = {m['hop_time']:.4g} s: one base spacing per cycle",
        ),
        Row(
            "mu_static / mu_kinetic",
            "not measured",
            f"{fmt(m['mu_static'], '.3g')} / {fmt(m['mu_kinetic'], '.3g')}",
            "",
        ),
        Row(
            "slip events in region 2",
            "–",
            events_cell(m["slip_events_2"], m["global_slips_2"], m["truncated_2"], "the run's end"),
            "local events that did not become global ones are the precursors",
        ),
    ]


SENSITIVITY_COLUMNS = [
    "run",
    "front_1",
    "detachment_1",
    "front_speed_2_median",
    "frequency_2",
    "cycle_period",
    "mu_static",
]


def _sensitivity(results: dict) -> str:
    rows = []
    for label, v in results.items():
        fronts = [fmt(v[k]["speed"] if v[k] else None, ".3g") for k in ("front_1", "detachment_1")]
        peak_2 = v["frequencies_2"]["summed"][:1]
        rows.append(
            [
                label,
                *fronts,
                fmt(v["front_speed_2_median"], ".3g"),
                fmt(peak_2[0] if peak_2 else None, ".3g"),
                fmt(v["cycle_period"], ".3g"),
                fmt(v["mu_static"], ".3g"),
            ]
        )
    return markdown_table(SENSITIVITY_COLUMNS, rows)


def run_study(
    out: Path,
    *,
    time: float | None,
    sensitivity_time: float | None,
    sensitivity: bool,
    force: bool,
    quiet: bool,
) -> dict:
    """Run, analyse and write the onset study into ``out``; returns its data."""
    out.mkdir(parents=True, exist_ok=True)
    extra = [f"run.time={time}"] if time else []
    run = simulate("onset", extra, out / "run", force=force, quiet=quiet, label="onset")
    main = measure(run)
    sens = {}
    if sensitivity:
        short = [f"run.time={sensitivity_time}"] if sensitivity_time else []
        sens = sweep("onset", short, CHOSEN, out / "sensitivity", measure, force=force, quiet=quiet)
    rows = _rows(main, float(run.derived["dt"]))
    figures = _figures(out, run, main["region_1"])
    notes = (
        "Main run: preset `onset`. Region 1: piston start to the end of the first global slip; "
        "region 2: the rest, from the next field frame on. See docs/studies.md for the discussion."
    )
    data = {"study": "onset", "main": main, "sensitivity": sens}
    write_outputs(
        out,
        "Onset of sliding (thesis chapter 9)",
        rows,
        _sensitivity(sens) if sens else "",
        data,
        figures,
        notes,
    )
    return data


def _figures(out: Path, run, region_1) -> list[str]:
    return save_figures(
        out,
        {
            "velocity": lambda viz: viz.velocity(run, zoom=region_1),
            "spacetime_region1": lambda viz: viz.spacetime(run, window=region_1),
            "normal_force": lambda viz: viz.normal_force(run),
        },
    )
