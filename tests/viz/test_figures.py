"""Every figure type, drawn from a short real run: panels, labels, colour scales, files."""
from __future__ import annotations

import numpy as np
import pytest
from viz_helpers import pixel_std

from slipsim import viz
from slipsim.cli import main
from slipsim.viz.data import bottom_field
from slipsim.viz.fields import SYSTEM_FIELDS
from slipsim.viz.style import save

#: A drawn figure with content: white pages have std 0; a figure of lines on white is ~0.1.
MIN_PIXEL_STD = 0.03


def _data_axes(fig):
    """Axes that hold data (colour bars excluded)."""
    return [ax for ax in fig.axes if not hasattr(ax, "_colorbar")]


def _label(ax, axis):
    """The axes' label on ``axis``, or that of an axes sharing it (stacked panels label once)."""
    get, shared = (ax.get_xlabel, ax.get_shared_x_axes) if axis == "x" else \
        (ax.get_ylabel, ax.get_shared_y_axes)
    texts = [get()] + [(s.get_xlabel() if axis == "x" else s.get_ylabel())
                       for s in shared().get_siblings(ax)]
    return next((t for t in texts if t), "")


def _check_labelled(fig):
    for ax in _data_axes(fig):
        for axis in "xy":
            text = _label(ax, axis)
            assert "(" in text or text.startswith("number"), f"{ax.get_title()!r}: {axis} label {text!r}"


@pytest.mark.parametrize("name, panels", [("velocity", 1), ("forces", 2), ("position", 2),
                                          ("energies", 2), ("contacts", 1),
                                          ("displacement_profiles", 2), ("normal_force", 3),
                                          ("spacetime", 6), ("snapshot", 1)])
def test_each_figure_has_its_panels_axis_labels_and_caption(run, name, panels, tmp_path):
    fig = getattr(viz, name)(run)
    assert len(_data_axes(fig)) == panels
    if name != "snapshot":  # the 3-D axes label x, y and z instead
        _check_labelled(fig)
    captions = [t.get_text() for t in fig.texts]
    assert any("slider 6×4×3" in c and "seed 1" in c for c in captions)
    path = save(fig, tmp_path / name)
    assert path.suffix == ".png" and pixel_std(path) > MIN_PIXEL_STD


def test_velocity_zoom_adds_a_magnified_panel_of_the_window(run):
    fig = viz.velocity(run, zoom=(0.005, 0.01))
    overview, zoom = _data_axes(fig)
    lo, hi = zoom.get_lines()[0].get_xdata()[[0, -1]]
    assert 0.005 <= lo < hi <= 0.01
    assert any(p.get_label() == "zoom" for p in overview.patches)
    piston = [ln for ln in overview.get_lines() if ln.get_label() == "piston velocity vw"]
    assert piston and np.allclose(piston[0].get_ydata(), run.derived["vw"])


def test_energy_budget_panel_shows_the_closed_balance(run):
    fig = viz.energies(run)
    budget = _data_axes(fig)[1].get_lines()[0].get_ydata()
    dissipated = float(run.series.energy_dissipated[-1])
    # the balance closes to O(dt²): docs/model.md finds 0.08 % of E_diss for the thesis preset
    assert 0 < np.abs(budget).max() < 0.01 * dissipated  # integrator error, neither 0 nor large


def _map_images(fig):
    return {ax.get_title().split(" (")[0]: ax.images[0] for ax in _data_axes(fig) if ax.images}


def test_system_at_fixes_colour_limits_across_the_times_of_a_set(run, tmp_path):
    times = [0.004, 0.009, 0.0178]
    figs = viz.system_at(run, times)
    assert len(figs) == 3
    limits = [{k: im.get_clim() for k, im in _map_images(f).items()} for f in figs]
    assert len(limits[0]) == len(SYSTEM_FIELDS) and limits[0] == limits[1] == limits[2]
    speed = bottom_field(run, "speed")
    chosen = [int(np.abs(speed.time.values - t).argmin()) for t in times]
    assert limits[0]["speed |v|"] == pytest.approx((speed.values[chosen].min(),
                                                    speed.values[chosen].max()))
    shear = limits[0]["shear force F_x"]
    assert shear[0] == -shear[1]  # signed: symmetric about zero
    for f in figs:
        assert len(_data_axes(f)) == len(SYSTEM_FIELDS) + 2  # maps, v_cm and force traces
        marks = [ln for ln in _data_axes(f)[-1].get_lines() if ln.get_xdata()[0] == ln.get_xdata()[-1]]
        assert marks, "time t is marked on the traces"
        assert pixel_std(save(f, tmp_path / "system")) > MIN_PIXEL_STD


def test_system_at_by_default_follows_the_last_global_slip_from_stick_to_stick(run):
    from slipsim.analysis.summary import slip_analyses

    slip = [e for e in slip_analyses(run, None)[0] if e["global_slip"] and not e["truncated"]][-1]
    t = run.fields.time.values
    frame = float(np.median(np.diff(t)))
    times = [float(f.get_label()) for f in viz.system_at(run)]
    assert times == sorted(times) and len(times) >= 3
    assert times[0] == pytest.approx(slip["start_time"] - frame)        # before: still stuck
    assert slip["start_time"] in times                                    # nucleation
    assert times[-1] == pytest.approx(slip["end_time"] + frame)         # after: stuck again
    assert all(slip["start_time"] - 1.5 * frame < x < slip["end_time"] + 1.5 * frame for x in times)


def test_per_frame_colour_scales_are_only_on_request_and_labelled(run):
    figs = viz.system_at(run, [0.004, 0.0178], per_frame=True)
    speeds = [_map_images(f)["speed |v|"].get_clim() for f in figs]
    assert speeds[0] != speeds[1]
    assert all("this frame's scale" in ax.get_title() for f in figs for ax in _data_axes(f)
               if ax.images)


def test_spacetime_panels_share_one_colour_scale_per_field_and_average_the_width(run):
    fig = viz.spacetime(run)
    axes = _data_axes(fig)
    for row in (axes[:3], axes[3:]):
        assert len({ax.collections[0].get_clim() for ax in row}) == 1
    mean = axes[0].collections[0].get_array().reshape(run.shape[0], -1)  # (x, time)
    vx = bottom_field(run, "slip_velocity").values.mean(axis=1).T
    np.testing.assert_allclose(mean, vx)
    assert "width mean" in axes[0].get_title() and "edge row" in axes[2].get_title()


def test_slipsim_plot_writes_every_figure_type(run, run_dir, tmp_path, capsys):
    out = tmp_path / "figs"
    assert main(["plot", str(run_dir), "--out", str(out), "--at", "0.009", "--quiet"]) == 0
    names = sorted(p.name for p in out.iterdir())
    t_field = run.fields.time.values[np.abs(run.fields.time.values - 0.009).argmin()]
    t_snap = run.snapshots.time.values[np.abs(run.snapshots.time.values - 0.009).argmin()]
    assert names == sorted(["velocity.png", "forces.png", "position.png", "energies.png",
                            "contacts.png", f"system_t{t_field:.6f}.png", "displacement.png",
                            "normal-force.png", "spacetime.png", f"snapshot_speed_t{t_snap:.6f}.png",
                            "base.png"])
    for p in out.iterdir():
        assert pixel_std(p) > MIN_PIXEL_STD, p.name
    assert capsys.readouterr().out.count("\n") == len(names)


@pytest.mark.parametrize("fmt, magic", [("svg", b"<svg"), ("pdf", b"%PDF")])
def test_plot_writes_vector_formats(run_dir, tmp_path, fmt, magic):
    out = tmp_path / fmt
    assert main(["plot", str(run_dir), "--figure", "forces", "--format", fmt, "--out", str(out),
                 "--quiet"]) == 0
    assert magic in (out / f"forces.{fmt}").read_bytes()[:2000]


@pytest.mark.parametrize("args, message", [
    (["--window", "0.01:0.005"], "--window: T0 must be below T1"),
    (["--at", "9"], "--at: must be within the recorded times"),
    (["--figure", "normal-force", "--window", "5:6"], "--window: no recorded frames"),
])
def test_plot_rejects_bad_times_with_one_line(run_dir, tmp_path, capsys, args, message):
    assert main(["plot", str(run_dir), "--out", str(tmp_path), "--quiet", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"slipsim: error: {message}") and "\n" not in err


def _colour_bar_labels(fig):
    return [ax.get_ylabel() for ax in fig.axes if hasattr(ax, "_colorbar")]


def test_colour_bars_name_what_the_titles_name(run):
    system = _colour_bar_labels(viz.system_at(run, [0.009])[0])
    assert "junctions" in system and "shear force F_x (N)" in system
    assert not [b for b in system if b.startswith("contacts")]
    assert _colour_bar_labels(viz.spacetime(run)) == ["slip velocity v_x (m/s)", "junctions"]
