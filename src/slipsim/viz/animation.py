"""Animations: ``animate(run, out=None, view="bottom", field=None, fps=15, ...) -> Path``.

Views:

- ``bottom`` — the bottom-layer map of ``field`` (a key of :data:`slipsim.viz.names.BOTTOM`,
  default ``speed``) over the field frames, with the v_cm,x trace and a cursor;
- ``3d`` — the slider on the base (:mod:`slipsim.viz.snapshot3d`) over the snapshots,
  coloured by ``field`` (a key of :data:`slipsim.viz.names.PARTICLE`, default ``speed``);
- ``spacetime`` — the width-averaged space–time diagram of ``field`` (default
  ``slip_velocity``) with a cursor at t, beside the bottom-layer map at t.

The colour scale is fixed over all frames shown, and every frame carries its time stamp.
``format``: ``mp4`` (H.264 through the ffmpeg binary imageio-ffmpeg ships), ``gif``
(Pillow), or ``auto``: the suffix of ``out``, else mp4 where an ffmpeg binary exists for
the platform, else gif; ``out`` without a suffix gets one.  ``window=(t0, t1)``: only the
frames in that span (s); ``every``: every n-th of those, from the window's first.  ``progress``: a callable taking the
number of frames drawn (e.g. :class:`slipsim.io.progress.Count`).  Written to a temporary
file and renamed.  ``frames(run, view, every, window)`` tells which frames are drawn.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from slipsim.errors import ConfigError
from slipsim.io.files import replacing
from slipsim.viz.data import bottom_field, color_limits, window_frames
from slipsim.viz.names import ANIMATION_FORMATS, BOTTOM, PARTICLE, VIEWS
from slipsim.viz.style import RC, caption, label, new_figure, output_path

#: Frames per second an animation may have (ffmpeg refuses rates far outside).
FPS = (0.1, 1000.0)
#: 8 × 4.8 in at 100 dpi: 800 × 480 pixels, multiples of 16 as H.264 wants.
SIZE, DPI = (8.0, 4.8), 100


def have_ffmpeg() -> bool:
    """Whether imageio-ffmpeg has an ffmpeg binary for this platform."""
    import imageio_ffmpeg

    try:
        imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return False
    return True


def _check(view, field, fps):
    if view not in VIEWS:
        raise ConfigError(f"--view: must be one of {', '.join(VIEWS)} (got {view!r})")
    allowed = PARTICLE if view == "3d" else BOTTOM
    field = field or VIEWS[view]
    if field not in allowed:
        raise ConfigError(f"--field: for --view {view} must be one of {', '.join(allowed)} "
                          f"(got {field!r})")
    if not FPS[0] <= fps <= FPS[1]:
        raise ConfigError(f"--fps: must be in [{FPS[0]:g}, {FPS[1]:g}] (got {fps:g})")
    return field


def _output(out, fmt):
    """(path or None, format) from ``out`` and ``format`` (``auto``: out's suffix, else mp4
    where ffmpeg runs)."""
    if fmt not in ANIMATION_FORMATS:
        raise ConfigError(f"--format: must be one of {', '.join(ANIMATION_FORMATS)} (got {fmt!r})")
    formats = ANIMATION_FORMATS[1:]
    default = "mp4" if have_ffmpeg() else "gif"
    if out is None:
        fmt = default if fmt == "auto" else fmt
    else:
        out, fmt = output_path(out, None if fmt == "auto" else fmt, formats, default,
                               option="--format", out="--out")
    if fmt == "mp4" and not have_ffmpeg():
        raise ConfigError("--format: mp4 needs an ffmpeg binary, and imageio-ffmpeg has none "
                          "for this platform; use --format gif")
    return out, fmt


def _map_scene(fig, run, field, times, chosen, draw_in_time, map_left):
    """The bottom-layer map of ``field`` beside ``draw_in_time(ax, limits)`` (a plot against
    t, given a cursor at t); returns ``update(i)``, which shows frame ``i``."""
    from slipsim.viz.fields import draw_map

    da = bottom_field(run, field)
    lim = color_limits(da.values[chosen], BOTTOM[field][2])
    axes = fig.subplots(1, 2)
    ax_map, ax_t = axes if map_left else axes[::-1]
    im = draw_map(ax_map, run, da.values[chosen[0]], field, lim)
    draw_in_time(ax_t, lim)
    cursor = ax_t.axvline(times[chosen[0]], color="k")  # visible on the red-blue diagram too

    def update(i):
        im.set_data(da.values[i])
        cursor.set_xdata([times[i]])

    return update


def _bottom_scene(fig, run, field, times, chosen, window):
    from slipsim.viz.timeseries import velocity_trace

    def draw_in_time(ax, lim):
        velocity_trace(ax, run.series, run)
        ax.set_xlabel(label("t", "s"))

    return _map_scene(fig, run, field, times, chosen, draw_in_time, map_left=True)


def _spacetime_scene(fig, run, field, times, chosen, window):
    from slipsim.viz.spacetime_diagram import draw_profile, profile

    def draw_in_time(ax, lim):
        draw_profile(ax, profile(run, field, None, window), field, lim)
        ax.set_title("width mean")

    return _map_scene(fig, run, field, times, chosen, draw_in_time, map_left=False)


def _scene_3d(fig, run, field, times, chosen, window):
    from slipsim.viz.data import particle_field
    from slipsim.viz.fields import MM
    from slipsim.viz.snapshot3d import draw_snapshot

    ax = fig.add_subplot(projection="3d")
    ax.view_init(elev=22, azim=-60)
    values = particle_field(run, field)
    sc = draw_snapshot(ax, run, chosen[0], field, color_limits(values[chosen], PARTICLE[field][2]))
    pos = run.snapshots.position.values * MM

    def update(i):
        sc._offsets3d = tuple(pos[i].T)  # mplot3d has no public setter for 3-D offsets
        sc.set_array(values[i])

    return update


def frames(run, view, every=1, window=None):
    """(frame times, indices of the frames drawn) of ``view``: every ``every``-th of those in
    ``window``, from its first."""
    from slipsim.analysis.inputs import in_window

    if every < 1:
        raise ConfigError(f"--every: must be ≥ 1 (got {every})")
    kind = "snapshots" if view == "3d" else "fields"
    window_frames(run, kind, window)  # one-line errors for no frames, or none in the window
    times = getattr(run, kind).time.values
    return times, np.flatnonzero(in_window(times, window))[::every]


def _writer(path, fmt, fps):
    if fmt == "mp4":
        import imageio.v2 as imageio

        return imageio.get_writer(path, format="FFMPEG", fps=fps, codec="libx264",
                                  pixelformat="yuv420p", macro_block_size=16)
    return _GifWriter(path, fps)


class _GifWriter:
    """Collects frames and writes one looping GIF with Pillow at close."""

    def __init__(self, path, fps):
        self.path, self.duration, self.frames = path, 1000.0 / fps, []

    def append_data(self, rgb):
        from PIL import Image

        self.frames.append(Image.fromarray(rgb).quantize(colors=255))

    def close(self):
        if self.frames:
            self.frames[0].save(self.path, format="GIF", save_all=True, append_images=self.frames[1:],
                                duration=self.duration, loop=0)


def animate(run, out=None, view="bottom", field=None, fps=15, format="auto", every=1,
            window=None, progress=None) -> Path:
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    field = _check(view, field, fps)
    out, fmt = _output(out, format)
    times, chosen = frames(run, view, every, window)
    out = out if out is not None else run.directory / "figures" / f"{view}_{field}.{fmt}"
    scene = {"bottom": _bottom_scene, "spacetime": _spacetime_scene, "3d": _scene_3d}[view]
    with matplotlib.rc_context(RC), replacing(out) as tmp:
        fig = new_figure(*SIZE)
        canvas = FigureCanvasAgg(fig)
        update = scene(fig, run, field, times, chosen, window)
        stamp = fig.suptitle("")
        caption(fig, run, "colour scale fixed over all frames shown")
        writer = _writer(tmp, fmt, fps)
        for n, i in enumerate(chosen):
            update(i)
            stamp.set_text(f"t = {times[i]:.6f} s   ({view}: {field})")
            canvas.draw()
            writer.append_data(np.asarray(canvas.buffer_rgba())[..., :3].copy())
            if progress is not None:
                progress(n + 1)
        writer.close()
    return out
