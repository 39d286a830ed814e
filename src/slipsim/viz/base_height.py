"""The base's height map (any kind of base: lattice, self-affine, incommensurate).

- ``base_map(run)`` — the base particles' heights z/l0 over x and y (mm), interpolated on
  their Delaunay triangulation (scattered points: any spacing, any rotation), with the
  slider's footprint outlined where it starts and, if the run has snapshots, where the last
  one has it.
"""
from __future__ import annotations

import numpy as np

from slipsim.errors import ConfigError
from slipsim.model.lattice import SLIDER_OFFSET
from slipsim.viz.fields import MM
from slipsim.viz.style import SEQUENTIAL, caption, label, new_figure, styled


def _outline(ax, xy, **style):
    """The rectangle spanned by the (n, 2) points ``xy`` (m), drawn in mm."""
    (x0, y0), (x1, y1) = xy.min(axis=0) * MM, xy.max(axis=0) * MM
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], **style)


@styled
def base_map(run):
    base = run.base_positions
    if len(base) < 3:
        raise ConfigError("base: the run has no base to draw (base.enabled = false)")
    l0 = float(run.derived["l0"])
    nx, ny, _ = run.shape
    span = np.ptp(base[:, :2], axis=0)
    # the map keeps its aspect: a figure about as tall as the map, between 3 and 8 inches
    fig = new_figure(8.0, float(np.clip(1.8 + 6.0 * span[1] / max(span[0], 1e-300), 3.0, 8.0)))
    ax = fig.subplots()
    x, y, z = base[:, 0] * MM, base[:, 1] * MM, base[:, 2] / l0
    im = ax.tripcolor(x, y, z, shading="gouraud", cmap=SEQUENTIAL)
    fig.colorbar(im, ax=ax, label=label("height z / l0", "1"), shrink=0.9)
    # the bottom layer's sites where the run starts (model/lattice.py places it)
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    start = (np.stack([ix.ravel(), iy.ravel()], axis=1) + np.array(SLIDER_OFFSET)) * l0
    _outline(ax, start, color="w", lw=1.5, label="slider at the start")
    snaps = run.snapshots
    if snaps.sizes.get("time", 0) and "position" in snaps:
        last = snaps.position.isel(time=-1).values[:nx * ny, :2]
        if np.isfinite(last).all():
            _outline(ax, last, color="w", lw=1.2, ls="--",
                     label=f"at the last snapshot (t = {float(snaps.time[-1]):.3g} s)")
    ax.set_aspect("equal")
    ax.set_xlabel(label("x", "mm"))
    ax.set_ylabel(label("y", "mm"))
    ax.grid(False)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.6)
    kind = run.config.get("base", {}).get("kind", "lattice")
    ax.set_title(f"base height map ({kind}, {len(base)} particles, "
                 f"z from {z.min():.3g} to {z.max():.3g} l0)")
    caption(fig, run)
    return fig
