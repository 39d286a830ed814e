"""Runs and options at the edges: no or one field frame, NaN in a field, windows, bad numbers."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from PIL import Image

from slipsim import open_run, viz
from slipsim.cli import main
from slipsim.errors import ConfigError
from slipsim.viz.data import color_limits
from slipsim.viz.html_report import explorer_data, render


def _no_constants(name):
    raise AssertionError(f"invalid JSON constant {name} in the report")


def _report_data(page: str) -> dict:
    """The explorer's JSON as a browser parses it: NaN and Infinity are not JSON."""
    start = page.index('<script type="application/json" id="run-data">')
    text = page[page.index(">", start) + 1:page.index("</script>", start)]
    return json.loads(text, parse_constant=_no_constants)


def _one_line_error(capsys, message):
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"slipsim: error: {message}"), err
    assert "\n" not in err


# ----------------------------------------------------------------------------- report


def test_report_of_a_field_with_nan_is_valid_json_with_null_there(nan_dir):
    data = _report_data(render(open_run(nan_dir)))
    speed = data["fields"]["speed"]
    nx = data["nx"]
    assert speed["values"][3][1 * nx + 2] is None
    assert all(v is not None for v in speed["values"][2])
    assert np.isfinite([speed["lo"], speed["hi"]]).all()


def test_report_of_a_run_without_field_frames_has_no_explorer(no_fields_dir, capsys):
    assert main(["report", str(no_fields_dir)]) == 0
    page = (no_fields_dir / "report.html").read_text(encoding="utf-8")
    assert _report_data(page)["times"] == []
    assert '<div id="view" hidden>' in page
    assert "No bottom-layer field frames recorded." in page
    assert page.count('src="data:image/png;base64,') == 4  # no space-time or system figure


def test_report_of_one_field_frame_skips_the_space_time_diagram(one_field_dir):
    page = render(open_run(one_field_dir))
    assert len(_report_data(page)["times"]) == 1
    assert "Space–time diagrams" not in page and "The system at the last field frame" in page


def test_explorer_colour_limits_span_the_frames_it_embeds(run):
    data = explorer_data(run, max_frames=3)
    shown = [int(np.abs(run.fields.time.values - t).argmin()) for t in data["times"]]
    limits = (data["fields"]["speed"]["lo"], data["fields"]["speed"]["hi"])
    assert limits == pytest.approx(color_limits(run.fields.speed.values[shown]))
    assert limits != pytest.approx(color_limits(run.fields.speed.values))  # not all frames


def test_colour_limits_of_all_nan_data_are_symmetric_when_signed():
    assert color_limits(np.full(4, np.nan), signed=True) == (-1.0, 1.0)
    assert color_limits(np.full(4, np.nan)) == (0.0, 1.0)


def test_run_given_as_dot_or_bare_run_h5_keeps_its_name(run_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(run_dir)
    assert open_run("run.h5").directory.name == run_dir.name
    out = tmp_path / "r.html"
    assert main(["report", ".", "--out", str(out)]) == 0
    assert f"<title>slipsim report: {run_dir.name}</title>" in out.read_text(encoding="utf-8")
    caption = [t.get_text() for t in viz.contacts(open_run(".")).texts]
    assert any(c.startswith(f"{run_dir.name}: slider") for c in caption)


# ----------------------------------------------------------------------------- plot


def test_plot_notes_what_a_run_without_field_frames_lacks(no_fields_dir, tmp_path, capsys):
    assert main(["plot", str(no_fields_dir), "--out", str(tmp_path), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert ("note: skipping 'system': the run has no bottom-layer field frames "
            "(output.field_every = 0, or killed before the first flush)") in err
    assert {p.stem for p in tmp_path.iterdir()} >= {"velocity", "contacts"}


def test_plot_skips_profiles_and_space_time_with_one_field_frame(one_field_dir, tmp_path, capsys):
    assert main(["plot", str(one_field_dir), "--out", str(tmp_path), "--quiet"]) == 0
    err = capsys.readouterr().err
    for name in ("displacement", "normal-force", "spacetime"):
        assert f"note: skipping '{name}': the run has 1 bottom-layer field frame(s), needs at " \
               "least 2" in err
    stems = {p.stem.split("_t")[0] for p in tmp_path.iterdir()}
    assert "system" in stems and not stems & {"displacement", "normal-force", "spacetime"}


@pytest.mark.parametrize("figure", [viz.displacement_profiles, viz.normal_force, viz.spacetime])
def test_figures_over_time_refuse_a_window_of_one_field_frame(run, figure):
    t = run.fields.time.values[5]
    with pytest.raises(ConfigError, match=r"^--window: needs at least 2 bottom-layer field frames "
                                          r"\(got 1\)$"):
        figure(run, window=(t - 1e-5, t + 1e-5))


def test_normal_force_needs_no_numpy_2(run, monkeypatch):
    monkeypatch.delattr(np, "trapezoid", raising=False)  # as on NumPy 1.26, which we allow
    fig = viz.normal_force(run)
    assert fig.axes[0].images


@pytest.mark.parametrize("args, message", [
    (["--figure", "velocity", "--zoom", "5:6"], "--zoom: no recorded frames in [5, 6] s"),
    (["--figure", "velocity", "--zoom", "0.01"], "--zoom: must be T0:T1 in seconds"),
    (["--figure", "forces", "--window", "0.01 0.02"], "--window: must be T0:T1 in seconds"),
    (["--figure", "forces", "--dpi", "100000"], "--dpi: must be in 10..1200 (got 100000)"),
    (["--figure", "forces", "--dpi", "5"], "--dpi: must be in 10..1200 (got 5)"),
])
def test_plot_names_the_option_at_fault(run_dir, tmp_path, capsys, args, message):
    assert main(["plot", str(run_dir), "--out", str(tmp_path), "--quiet", *args]) == 2
    _one_line_error(capsys, message)


def test_plot_window_takes_an_open_end(run, run_dir, tmp_path, capsys):
    assert main(["plot", str(run_dir), "--figure", "contacts", "--window", "0.01:",
                 "--out", str(tmp_path), "--quiet"]) == 0


def test_velocity_under_a_window_keeps_its_time_range(run):
    # the piston's start is the derived piston_start (its run.settle_time)
    settled = dataclasses.replace(run, config={**run.config,
                                               "run": {**run.config["run"], "settle_time": 0.004}},
                                  derived={**run.derived, "piston_start": 0.004})
    ax = viz.velocity(settled, window=(0.01, 0.015)).axes[0]
    assert 0.0095 < ax.get_xlim()[0] and ax.get_xlim()[1] < 0.0155
    assert not [ln for ln in ax.get_lines() if ln.get_label() == "piston starts"]
    marks = [ln for ln in viz.velocity(settled).axes[0].get_lines()
             if ln.get_label() == "piston starts"]
    assert marks and marks[0].get_xdata()[0] == 0.004
    no_piston = dataclasses.replace(settled, config={**settled.config, "piston": {"enabled": False}},
                                    derived={**settled.derived, "piston_start": 0.0, "vw": 0.0})
    assert not [ln for ln in viz.velocity(no_piston).axes[0].get_lines()
                if ln.get_label() == "piston starts"]


def test_times_snapping_to_one_frame_give_one_figure(run, run_dir, tmp_path, capsys):
    t = run.fields.time.values
    assert len(viz.system_at(run, [t[4], t[4] + 1e-6, t[9]])) == 2
    assert main(["plot", str(run_dir), "--figure", "system", "--figure", "snapshot",
                 "--at", str(t[4]), "--at", str(t[4] + 1e-6), "--out", str(tmp_path),
                 "--quiet"]) == 0
    written = capsys.readouterr().out.split()
    assert len(written) == len(set(written)) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.split("/")[-1] for p in written)


# ----------------------------------------------------------------------------- animate


@pytest.fixture
def without_ffmpeg(monkeypatch):
    from slipsim.viz import animation

    monkeypatch.setattr(animation, "have_ffmpeg", lambda: False)


def test_animation_format_follows_the_suffix_of_out(run, tmp_path):
    path = viz.animate(run, tmp_path / "a.gif", every=10)  # format auto, ffmpeg or not
    assert path == tmp_path / "a.gif"
    with Image.open(path) as gif:
        assert gif.format == "GIF"


def test_animation_out_without_suffix_gets_one(run, tmp_path, without_ffmpeg):
    path = viz.animate(run, tmp_path / "c", every=10)
    assert path == tmp_path / "c.gif" and path.is_file() and not (tmp_path / "c").exists()


def test_animate_refuses_a_suffix_other_than_the_format(run_dir, tmp_path, capsys):
    assert main(["animate", str(run_dir), "--out", str(tmp_path / "b.mp4"), "--format", "gif",
                 "--quiet"]) == 2
    _one_line_error(capsys, "--out: suffix .mp4 does not match --format gif")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("fps", ["inf", "nan", "0"])
def test_animate_refuses_fps_that_is_not_a_finite_positive_number(run_dir, tmp_path, capsys, fps):
    assert main(["animate", str(run_dir), "--fps", fps, "--out", str(tmp_path / "x.gif")]) == 2
    _one_line_error(capsys, "--fps: must be in [0.1, 1000]")


def test_every_counts_from_the_window_start(run, run_dir, tmp_path, capsys):
    t = run.fields.time.values
    out = tmp_path / "w.gif"
    assert main(["animate", str(run_dir), "--window", f"{t[10]}:{t[12]}", "--every", "7",
                 "--out", str(out), "--quiet"]) == 0
    with Image.open(out) as gif:
        assert gif.n_frames == 1
