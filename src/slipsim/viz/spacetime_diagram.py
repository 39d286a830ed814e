"""Space–time diagrams of the bottom layer: x along the slider against t.

What a line-camera experiment (Rubinstein, Cohen & Fineberg 2004) sees: a field averaged
across the width, beside the same field along the mid-plane row and along an edge row.

- ``spacetime(run, fields=SPACETIME_FIELDS, window=None, limits=None)`` — one row of
  three panels (width mean, mid-plane row, edge row iy = 0) per field; each field has one
  colour scale over its three panels (``limits``: {field: (lo, hi)} to set it).  Needs at
  least two field frames in the window.
- ``draw_profile(ax, d, name, limits)`` — draw one such panel into ``ax``.
- ``profile(run, name, row, window=None)`` — the (time, x) array behind one panel: ``row``
  None for the width mean, else the row index iy.
"""
from __future__ import annotations

from slipsim.viz.data import bottom_field, cell_edges, color_limits, window_frames
from slipsim.viz.fields import MM
from slipsim.viz.names import BOTTOM
from slipsim.viz.style import caption, cmap, label, new_figure, styled

SPACETIME_FIELDS = ("slip_velocity", "contacts")


def rows(ny: int) -> list[tuple[str, int | None]]:
    """The three views: (title, row index or None for the width mean)."""
    return [("width mean", None), (f"mid-plane row iy = {ny // 2}", ny // 2),
            ("edge row iy = 0", 0)]


def profile(run, name: str, row: int | None, window=None):
    """Field ``name`` along x in time, (time, x): averaged over y (``row`` None) or one row."""
    da = bottom_field(run, name)
    if window is not None:
        da = da.sel(time=window_frames(run, "fields", window).time)
    return da.mean("y") if row is None else da.isel(y=row)


def draw_profile(ax, d, name, limits):
    """Draw one (time, x) panel of field ``name`` with colour ``limits``; returns the mesh.
    Each frame's cell spans its own time (frames come at irregular times when the slips
    were recorded densely: :func:`~slipsim.viz.data.cell_edges`)."""
    mesh = ax.pcolormesh(cell_edges(d.time.values), cell_edges(d.x.values * MM), d.values.T,
                         shading="flat",
                         cmap=cmap(BOTTOM[name][2]), vmin=limits[0],
                         vmax=limits[1], rasterized=True)
    ax.grid(False)
    ax.set_xlabel(label("t", "s"))
    ax.set_ylabel(label("x along the slider", "mm"))
    return mesh


@styled
def spacetime(run, fields=SPACETIME_FIELDS, window=None, limits=None):
    window_frames(run, "fields", window, at_least=2)  # one frame has no extent in time
    views = rows(run.shape[1])
    fig = new_figure(9.0, 2.6 * len(fields) + 0.4)
    axes = fig.subplots(len(fields), len(views), squeeze=False, sharex=True, sharey=True)
    for r, name in enumerate(fields):
        data = [profile(run, name, row, window) for _, row in views]  # checks the name
        text, unit, signed = BOTTOM[name]
        lo, hi = (limits or {}).get(name) or color_limits([d.values for d in data], signed)
        for c, ((title, _), d) in enumerate(zip(views, data)):
            ax = axes[r, c]
            im = draw_profile(ax, d, name, (lo, hi))
            ax.set_title(f"{text}\n{title}", fontsize="medium")
            if c:
                ax.set_ylabel("")
            if r < len(fields) - 1:
                ax.set_xlabel("")
        fig.colorbar(im, ax=list(axes[r]), label=label(text, unit), shrink=0.9)
    fig.suptitle("space–time diagrams of the bottom layer (piston at x = 0)")
    caption(fig, run)
    return fig
