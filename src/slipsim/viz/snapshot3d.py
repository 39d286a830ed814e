"""3-D view of the slider on the base, coloured by a per-particle quantity [4.8, 5.1, 6.1].

- ``snapshot(run, t=None, field="speed", limits=None)`` — the slider particles at the
  snapshot nearest to ``t`` (None: the last), coloured by ``field`` (a key of
  :data:`slipsim.viz.names.PARTICLE`) on a colour scale fixed over all snapshots of the run
  (``limits=(lo, hi)`` to set it), over the base particles under the slider's path (grey).
- ``draw_snapshot(ax, run, index, field, limits)`` — the same into an existing 3-D axes;
  returns the slider's scatter artist (the animations move it).
"""
from __future__ import annotations

import numpy as np

from slipsim.viz.data import color_limits, frames_at, particle_field, require_frames
from slipsim.viz.fields import MM
from slipsim.viz.names import PARTICLE
from slipsim.viz.style import caption, cmap, label, new_figure, styled


def field_limits(run, field):
    return color_limits(particle_field(run, field), PARTICLE[field][2])


def _base_under_path(run, margin_l0=2.0):
    """Base particles within ``margin_l0``·l0 of the slider's x range over the run."""
    pos = run.snapshots.position.values
    base = run.base_positions
    m = margin_l0 * float(run.derived.get("l0", 0.0))
    keep = (base[:, 0] >= pos[..., 0].min() - m) & (base[:, 0] <= pos[..., 0].max() + m)
    return base[keep]


def draw_snapshot(ax, run, index, field, limits):
    pos = run.snapshots.position.values
    values = particle_field(run, field)[index]
    base = _base_under_path(run)
    if base.size:
        ax.scatter(*(base.T * MM), s=4, color="0.7", depthshade=False)
    sc = ax.scatter(*(pos[index].T * MM), c=values, s=18, cmap=cmap(PARTICLE[field][2]),
                    vmin=limits[0], vmax=limits[1], depthshade=False, edgecolors="none")
    everything = np.concatenate([pos.reshape(-1, 3), base]) * MM
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    for set_lim, a, b in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lo, hi):
        set_lim(a, b)
    ax.set_box_aspect(np.maximum(hi - lo, 1e-9))
    ax.set_xlabel(label("x", "mm"))
    ax.set_ylabel(label("y", "mm"))
    ax.set_zlabel(label("z", "mm"))
    text, unit, _ = PARTICLE[field]
    ax.figure.colorbar(sc, ax=ax, label=label(text, unit), shrink=0.6, pad=0.1)
    return sc


@styled
def snapshot(run, t=None, field="speed", limits=None):
    require_frames(run, "snapshots")
    times = run.snapshots.time.values
    index = len(times) - 1 if t is None else frames_at(times, [t])[0]
    limits = limits or field_limits(run, field)
    fig = new_figure(8.0, 4.6)
    ax = fig.add_subplot(projection="3d")
    ax.view_init(elev=22, azim=-60)
    draw_snapshot(ax, run, index, field, limits)
    ax.set_title(f"slider on the base at t = {times[index]:.6g} s, coloured by {PARTICLE[field][0]}")
    caption(fig, run, "colour scale fixed over all snapshots")
    return fig
