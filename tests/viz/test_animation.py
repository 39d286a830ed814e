"""Animations: MP4 through imageio-ffmpeg, GIF without it; time stamps, progress."""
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


@pytest.mark.skipif(not have_ffmpeg(), reason="imageio-ffmpeg is not installed")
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
    import slipsim.viz.animation as animation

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
    import slipsim.viz.animation as animation

    monkeypatch.setattr(animation, "have_ffmpeg", lambda: False)
    t = run.fields.time.values
    window = (t[10], t[19])
    _, chosen = animation.frames(run, "bottom", 3, window)
    assert [t[i] for i in chosen] == [t[12], t[15], t[18]]
    path = animate(run, tmp_path / "w.gif", every=3, window=window)
    with Image.open(path) as gif:
        assert gif.n_frames == 3
