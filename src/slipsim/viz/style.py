"""The one look of every slipsim figure: rc settings, labels, caption line, saving.

Figures are plain :class:`matplotlib.figure.Figure` objects (no pyplot state), drawn
with the Agg canvas, so they work the same in scripts, tests and notebooks.

- ``styled(fn)`` — decorator: draw under the slipsim rc settings.
- ``new_figure(width, height)`` — a constrained-layout Figure leaving room for the caption.
- ``label(name, unit)`` — ``"v_cm,x (m/s)"``-style axis label.
- ``caption(fig, run)`` — the run's key parameters as one line under the figure.
- ``cmap(signed)`` — the colour map of a magnitude or of a signed field.
- ``output_path(path, format, formats, default)`` — (path, format) of an output file.
- ``write_figure(fig, target, format, dpi)`` — ``savefig`` under the slipsim rc settings.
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


def cmap(signed: bool) -> str:
    """Diverging for a signed field (drawn with symmetric limits), else sequential."""
    return DIVERGING if signed else SEQUENTIAL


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
    if base.get("kind") == "self_affine":
        parts.append(f"self-affine base H = {base['hurst']:g}, h_rms = {base['rms_height']:g} l0")
    elif base.get("kind") == "incommensurate":
        parts.append(f"base spacing {base['spacing']:.4g} l0 at {base['angle']:g}°")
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


def output_path(path, format, formats, default, option="format", out="path"):
    """(path, format) of an output file: ``format``, else the path's suffix, else ``default``.

    A suffix naming another of ``formats`` is an error; a path without one (``system_t0.004``
    has none) gets ``.format`` appended.  ``option`` and ``out`` name the two in errors.
    """
    path = Path(path)
    suffix = path.suffix.lstrip(".").lower()
    fmt = (format or suffix or default).lower()
    if fmt not in formats:
        raise ConfigError(f"{option}: must be one of {', '.join(formats)} (got {fmt!r})")
    if suffix in formats and suffix != fmt:
        raise ConfigError(f"{out}: suffix .{suffix} does not match {option} {fmt}")
    if suffix != fmt:
        path = path.with_name(f"{path.name}.{fmt}")
    return path, fmt


def write_figure(fig, target, format: str, dpi: int) -> None:
    """``fig.savefig`` to a file name or a binary file object, under the slipsim rc settings."""
    import matplotlib

    with matplotlib.rc_context(RC):
        fig.savefig(target, format=format, dpi=dpi)


def save(fig, path, format: str | None = None, dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` (format from ``format`` or the suffix); returns the path.

    Written to a temporary file and renamed, so an existing figure is never left half-written.
    """
    path, fmt = output_path(path, format, FORMATS, "png")
    with replacing(path) as tmp:
        write_figure(fig, tmp, fmt, dpi)
    return path
