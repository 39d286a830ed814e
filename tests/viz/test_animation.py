"""Animations: MP4 through imageio-ffmpeg, GIF without it; time stamps, progress, the
fixed colour scale."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from slipsim.cli import main
from slipsim.viz import animate
from slipsim.viz.animation import DPI, SIZE, have_ffmpeg


def _mp4_frames(path):
    import imageio.v2 as imageio

    with imageio.get_reader(path, format="FFMPEG") as reader:
        return [np.asarray(f) for f in reader]


@pytest.mark.skipif(not have_ffmpeg(), reason="imageio-ffmpeg has no ffmpeg for this platform")
@pytest.mark.parametrize("view", ["bottom", "3d", "spacetime"])
def test_mp4_has_one_frame_per_recorded_frame_and_each_differs(run, tmp_path, view):
    every = 5 if view != "3d" else 1
    path = animate(run, tmp_path / f"{view}.mp4", view=view, every=every, format="mp4")
    frames = _mp4_frames(path)
    n = run.snapshots.sizes["time"] if view == "3d" else -(-run.fields.sizes["time"] // every)
    assert len(frames) == n
    assert frames[0].shape == (SIZE[1] * DPI, SIZE[0] * DPI, 3)
    for a, b in zip(frames, frames[1:]):  # at least the time stamp changes
        assert np.abs(a.astype(int) - b.astype(int)).max() > 50


def test_gif_is_written_without_ffmpeg_and_loops(run, tmp_path, monkeypatch):
    from slipsim.viz import animation

    monkeypatch.setattr(animation, "have_ffmpeg", lambda: False)
    path = animate(run, tmp_path / "out.gif", field="normal_force", every=10)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == -(-run.fields.sizes["time"] // 10)
        assert gif.info.get("loop") == 0


def test_animate_command_shows_progress_and_rejects_unknown_fields(run_dir, tmp_path, capfd):
    out = tmp_path / "a.gif"
    assert main(["animate", str(run_dir), "--format", "gif", "--every", "10", "--out", str(out)]) == 0
    captured = capfd.readouterr()
    assert out.is_file() and str(out) in captured.out
    assert "frames 4/4 (100.0%)" in captured.err
    assert main(["animate", str(run_dir), "--view", "3d", "--field", "shear_force"]) == 2
    err = capfd.readouterr().err
    assert err.startswith("slipsim: error: --field: for --view 3d must be one of speed")
    assert not (run_dir / "figures" / "3d_shear_force.mp4").exists()


def test_window_keeps_only_its_frames_and_their_colour_scale(run, tmp_path, monkeypatch):
    from slipsim.viz import animation

    monkeypatch.setattr(animation, "have_ffmpeg", lambda: False)
    t = run.fields.time.values
    window = (t[10], t[19])
    _, chosen = animation.frames(run, "bottom", 3, window)
    assert [t[i] for i in chosen] == [t[10], t[13], t[16], t[19]]  # counted from the window
    path = animate(run, tmp_path / "w.gif", every=3, window=window)
    with Image.open(path) as gif:
        assert gif.n_frames == 4


def _scene(run, view, field, every, window):
    """(figure, update, times, chosen) of an animation scene, as animate builds it."""
    import matplotlib

    from slipsim.viz import animation

    times, chosen = animation.frames(run, view, every, window)
    scene = {"bottom": animation._bottom_scene, "spacetime": animation._spacetime_scene,
             "3d": animation._scene_3d}[view]
    with matplotlib.rc_context(animation.RC):
        fig = animation.new_figure(*SIZE)
        update = scene(fig, run, field, times, chosen, window)
    return fig, update, times, chosen


@pytest.mark.parametrize("view, field", [("bottom", "shear_force"), ("spacetime", "speed"),
                                         ("3d", "speed")])
def test_colour_scale_stays_fixed_over_the_frames_shown(run, view, field):
    from slipsim.viz.data import bottom_field, color_limits, particle_field
    from slipsim.viz.names import BOTTOM, PARTICLE

    t = run.fields.time.values
    fig, update, _, chosen = _scene(run, view, field, 2, (t[4], t[20]) if view != "3d" else None)
    if view == "3d":
        values, signed = particle_field(run, field), PARTICLE[field][2]
        artist = fig.axes[0].collections[-1]
    else:
        values, signed = bottom_field(run, field).values, BOTTOM[field][2]
        artist = next(im for ax in fig.axes for im in ax.images)
    fixed = color_limits(values[chosen], signed)
    assert fixed != color_limits(values[chosen[0]], signed)  # not the first frame's own scale
    for i in chosen:
        update(i)
        assert artist.get_clim() == pytest.approx(fixed)
        np.testing.assert_array_equal(np.asarray(artist.get_array()).ravel(), values[i].ravel())


def test_spacetime_animation_draws_only_the_window(run):
    t = run.fields.time.values
    fig, *_ = _scene(run, "spacetime", "slip_velocity", 1, (t[4], t[20]))
    mesh = next(c for ax in fig.axes for c in ax.collections)
    assert mesh.get_array().size == 17 * run.shape[0]  # frames 4..20, one row per x
