"""The one look of every slipsim figure: rc settings, labels, caption line, saving.

Figures are plain :class:`matplotlib.figure.Figure` objects (no pyplot state), drawn
with the Agg canvas, so they work the same in scripts, tests and notebooks.

- ``styled(fn)`` — decorator: draw under the slipsim rc settings.
- ``new_figure(width, height)`` — a constrained-layout Figure leaving room for the caption.
- ``label(name, unit)`` — ``"v_cm,x (m/s)"``-style axis label.
- ``caption(fig, run)`` — the run's key parameters as one line under the figure.
- ``save(fig, path, format=None, dpi=150)`` — write a figure (atomically); returns the path.
"""
from __future__ import annotations

import functools
from pathlib import Path

from slipsim.errors import ConfigError
from slipsim.io.files import replacing

#: Formats ``save`` and ``slipsim plot --format`` write.
FORMATS = ("png", "svg", "pdf")

#: Print-size rc settings: 9 pt text fits a 17 cm wide page at full figure width.
RC = {
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.0,
    "axes.formatter.limits": (-3, 4),
    "axes.formatter.use_mathtext": True,
    "image.cmap": "viridis",
    "savefig.facecolor": "white",
    "figure.facecolor": "white",
}

#: Colour maps: sequential for magnitudes, diverging (symmetric limits) for signed fields.
SEQUENTIAL = "viridis"
DIVERGING = "RdBu_r"
#: Fraction of the figure height kept for the caption line.
CAPTION_ROOM = 0.06

_UNITS = {"m/s^2": "m/s²", "1": ""}


def styled(fn):
    """Run a figure function under the slipsim rc settings (matplotlib imported here)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        import matplotlib

        with matplotlib.rc_context(RC):
            return fn(*args, **kwargs)

    return wrapper


def new_figure(width: float = 7.0, height: float = 4.0):
    """An empty constrained-layout Figure of ``width`` × ``height`` inches."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    fig.get_layout_engine().set(rect=(0, CAPTION_ROOM, 1, 1 - CAPTION_ROOM))
    return fig


def unit_text(unit: str) -> str:
    return _UNITS.get(unit, unit)


def label(name: str, unit: str) -> str:
    """Axis label: quantity and unit in brackets (a count gets no unit)."""
    u = unit_text(unit)
    return f"{name} ({u})" if u else name


def parameters_line(run) -> str:
    """The run's key parameters, one line (used as caption and in the report)."""
    d, c = run.derived, run.config
    nx, ny, nz = run.shape
    parts = [f"slider {nx}×{ny}×{nz}"]
    for key, fmt in (("vw", "vw = {:.3g} m/s"), ("E0", "E0 = {:.3g} Pa"), ("g", "g′ = {:.3g} m/s²"),
                     ("compression", "Δ = {:.3g}"), ("dt", "dt = {:.3g} s")):
        if key in d:
            parts.append(fmt.format(d[key]))
    base = c.get("base", {})
    if "roughness" in base:
        parts.append(f"a = {base['roughness']:g} l0 ({base.get('distribution', 'uniform')})")
    if "damping" in c and "q" in c["damping"]:
        parts.append(f"q = {c['damping']['q']:g}")
    parts.append(f"seed {run.seed}")
    parts.append(f"slipsim {run.version}")
    return ", ".join(parts)


def caption(fig, run, extra: str = "") -> None:
    """Write the run's parameters (and ``extra``) as one small line at the figure's foot."""
    text = f"{run.directory.name}: {parameters_line(run)}" + (f"; {extra}" if extra else "")
    fig.text(0.5, 0.008, text, ha="center", va="bottom", fontsize=6.5, color="0.3", wrap=True)


def save(fig, path, format: str | None = None, dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` (format from ``format`` or the suffix); returns the path.

    Written to a temporary file and renamed, so an existing figure is never left half-written.
    """
    path = Path(path)
    fmt = (format or path.suffix.lstrip(".") or "png").lower()
    if fmt not in FORMATS:
        raise ConfigError(f"format: must be one of {', '.join(FORMATS)} (got {fmt!r})")
    if path.suffix.lstrip(".").lower() != fmt:
        path = path.with_name(f"{path.name}.{fmt}")
    import matplotlib

    with replacing(path) as tmp, matplotlib.rc_context(RC):
        fig.savefig(tmp, format=fmt, dpi=dpi)
    return path
