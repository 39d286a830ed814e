"""Bottom-layer maps (thesis figures 8.6–8.9, 9.6–9.13).

- ``system_at(run, times=None, limits=None, per_frame=False, fields=SYSTEM_FIELDS)`` —
  "the system at time t": one Figure per time with the bottom-layer maps side by side and
  the v_cm and force traces with t marked [8.6–8.9].  The colour scale of each field is
  fixed across all ``times`` of the set (``limits``: {field: (lo, hi)} to set it yourself;
  ``per_frame=True`` scales each figure to its own frame, and says so on every map).
  Times are snapped to the nearest recorded field frame (times snapping to the same frame
  give one figure); None: four times spread over the run.  Each figure's label
  (``fig.get_label()``) is the time of its frame (s).
- ``displacement_profiles(run, window=None)`` — x-displacement of every bottom particle
  over the window, one line per row, and the displacement of the mid row in time [9.6, 9.8].
- ``normal_force(run, window=None)`` — normal force per particle summed over the window
  (∫F_z dt), its profile along x, and the bottom layer's total normal force in time [9.9–9.13].
  Both need at least two field frames in the window.
- ``draw_map(ax, run, values, name, limits)`` — one bottom-layer map (used by the animations).
"""
from __future__ import annotations

import numpy as np

from slipsim.viz.data import (
    bottom_field,
    color_limits,
    default_times,
    frames_at,
    window_frames,
)
from slipsim.viz.names import BOTTOM
from slipsim.viz.style import SEQUENTIAL, caption, cmap, label, new_figure, styled
from slipsim.viz.timeseries import force_x_trace, velocity_trace

#: The maps of "the system at time t", in panel order.
SYSTEM_FIELDS = ("speed", "dissipation", "shear_force", "normal_force", "contacts", "height")
#: Map coordinates are shown in millimetres (l0 is a few mm).
MM = 1e3


def _extent(run):
    l0 = float(run.derived.get("l0", 1.0)) * MM
    nx, ny, _ = run.shape
    return (-0.5 * l0, (nx - 0.5) * l0, -0.5 * l0, (ny - 0.5) * l0)


def _image(ax, run, values, cmap, limits, title, bar_label):
    im = ax.imshow(values, origin="lower", extent=_extent(run), interpolation="nearest", cmap=cmap,
                   vmin=limits[0], vmax=limits[1])
    ax.set_title(title)
    ax.set_xlabel(label("x", "mm"))
    ax.set_ylabel(label("y", "mm"))
    ax.grid(False)
    ax.figure.colorbar(im, ax=ax, label=bar_label, shrink=0.9)
    return im


def draw_map(ax, run, values, name, limits, title=None):
    """Draw one (ny, nx) bottom-layer map of field ``name`` with its colour bar; returns the image."""
    text, unit, signed = BOTTOM[name]
    return _image(ax, run, values, cmap(signed), limits, title or text, label(text, unit))


@styled
def system_at(run, times=None, limits=None, per_frame=False, fields=SYSTEM_FIELDS) -> list:
    data = {name: bottom_field(run, name) for name in fields}
    ftimes = run.fields.time.values
    times = list(times) if times is not None else default_times(run)
    idx = list(dict.fromkeys(frames_at(ftimes, times)))  # one figure per frame
    fixed = {name: color_limits(data[name].values[idx], BOTTOM[name][2]) for name in fields}
    fixed.update(limits or {})
    figures = []
    for i in idx:
        t = float(ftimes[i])
        fig = new_figure(8.5, 9.0)
        fig.set_label(repr(t))
        ncol = 3
        rows = [list(fields[r:r + ncol]) + ["."] * (ncol - len(fields[r:r + ncol]))
                for r in range(0, len(fields), ncol)]
        mosaic = rows + [["velocity"] * ncol, ["force"] * ncol]
        axes = fig.subplot_mosaic(mosaic, height_ratios=[1.0] * len(rows) + [0.55, 0.55])
        for name in fields:
            values = data[name].values[i]
            lim = color_limits(values, BOTTOM[name][2]) if per_frame else fixed[name]
            title = BOTTOM[name][0] + (" (this frame's scale)" if per_frame else "")
            draw_map(axes[name], run, values, name, lim, title)
        if run.series.sizes.get("time"):
            velocity_trace(axes["velocity"], run.series, run)
            force_x_trace(axes["force"], run.series)
            for ax in (axes["velocity"], axes["force"]):
                ax.axvline(t, color="C3", lw=1.0)
            axes["force"].set_xlabel(label("t", "s"))
            axes["force"].legend(loc="upper left")
        scale = "colour scale of each map: its own frame" if per_frame else \
            f"colour scales fixed over the {len(idx)} time(s) of this set"
        fig.suptitle(f"bottom layer at t = {t:.6g} s (step {int(run.fields.step.values[i])})")
        caption(fig, run, scale)
        figures.append(fig)
    return figures


@styled
def displacement_profiles(run, window=None):
    ds = window_frames(run, "fields", window, at_least=2)
    ux = ds.displacement.sel(component="x")
    # "since the previous frame" chains: the sum after the first frame is the window's total
    total = ux.isel(time=slice(1, None)).sum("time")
    nx, ny, _ = run.shape
    x = ds.x.values * MM
    fig = new_figure(8.0, 3.6)
    ax_p, ax_t = fig.subplots(1, 2)
    import matplotlib

    colors = matplotlib.colormaps[SEQUENTIAL](np.linspace(0, 0.9, ny))
    for iy in range(ny):
        ax_p.plot(x, total.values[iy] * MM, marker="o", ms=2.5, color=colors[iy], label=f"row {iy}")
    ax_p.set_xlabel(label("x (nominal)", "mm"))
    ax_p.set_ylabel(label("u_x over the window", "mm"))
    ax_p.set_title("displacement profile per row")
    if ny <= 12:
        ax_p.legend(fontsize=6, ncols=2)
    mid = ny // 2
    cum = ux.isel(y=mid).cumsum("time") - ux.isel(y=mid, time=0)
    for ix in sorted({0, nx // 2, nx - 1}):
        ax_t.plot(ds.time, cum.values[:, ix] * MM, label=f"ix = {ix}")
    ax_t.set_xlabel(label("t", "s"))
    ax_t.set_ylabel(label("u_x since the window start", "mm"))
    ax_t.set_title(f"mid row (iy = {mid}) in time")
    ax_t.legend()
    t0, t1 = float(ds.time[0]), float(ds.time[-1])
    caption(fig, run, f"window {t0:.4g} – {t1:.4g} s")
    return fig


@styled
def normal_force(run, window=None):
    from scipy.integrate import trapezoid  # np.trapezoid needs NumPy 2

    ds = window_frames(run, "fields", window, at_least=2)
    fz = ds.normal_force
    t = ds.time.values
    impulse = trapezoid(fz.values, t, axis=0)
    fig = new_figure(8.5, 6.0)
    axes = fig.subplot_mosaic([["map", "profile"], ["time", "time"]])
    _image(axes["map"], run, impulse, SEQUENTIAL, color_limits(impulse),
           "normal force summed over the window, ∫F_z dt", label("∫F_z dt", "N·s"))
    mean = fz.mean("time")
    x = ds.x.values * MM
    ap = axes["profile"]
    ap.plot(x, mean.mean("y"), color="k", marker="o", ms=3, label="mean over the width")
    ap.plot(x, mean.isel(y=0), color="C1", lw=0.8, label="edge row iy = 0")
    ap.plot(x, mean.isel(y=run.shape[1] // 2), color="C0", lw=0.8, label="mid row")
    ap.set_xlabel(label("x", "mm"))
    ap.set_ylabel(label("mean F_z per particle", "N"))
    ap.set_title("normal force per particle along x")
    ap.legend(fontsize=7)
    at = axes["time"]
    at.plot(t, fz.sum(("y", "x")), color="C0", label="Σ F_z, bottom layer")
    from slipsim.analysis.inputs import normal_load

    at.axhline(normal_load(run), color="0.4", ls="--", lw=0.9, label="normal load N")
    at.set_xlabel(label("t", "s"))
    at.set_ylabel(label("Σ F_z", "N"))
    at.legend(loc="best")
    caption(fig, run, f"window {t[0]:.4g} – {t[-1]:.4g} s")
    return fig
