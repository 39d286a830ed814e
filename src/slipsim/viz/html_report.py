"""A self-contained HTML report: ``report(run, out=None, max_frames=300, window=None) -> Path``.

``RUN/report.html`` (or ``out``) holds, with no network needed to open it: the run's key
parameters, an interactive explorer of the bottom-layer fields over time (a slider to
scrub through the frames, a menu for the field, play/pause, the colour scale fixed over
the frames shown, hovering a particle shows all its values; non-finite values are grey),
the key figures the run has the frames for as embedded PNGs, the resolved configuration and
every derived parameter with its unit.

The explorer embeds at most ``max_frames`` field frames, evenly spaced in number over the
run or over ``window=(t0, t1)`` (the first and last included), each labelled with its time:
a run that recorded its slips densely (``output.field_every_slipping``) spends most of them
on the slips.  The page says so when frames were left out.  Its colour scales span the frames it embeds.  A run without field frames (killed
before the first one) gets the page without the explorer.
"""
from __future__ import annotations

import base64
import html
import io
import json
import re
from importlib.resources import files
from pathlib import Path

import numpy as np

from slipsim.errors import ConfigError
from slipsim.io.files import write_text
from slipsim.viz.data import bottom_field, color_limits, needs, window_frames
from slipsim.viz.names import BOTTOM
from slipsim.viz.style import (
    DIVERGING,
    SEQUENTIAL,
    parameters_line,
    unit_text,
    write_figure,
)

REPORT = "report.html"
FPS = 10


def explorer_frames(n: int, max_frames: int) -> np.ndarray:
    """Indices of at most ``max_frames`` of ``n`` frames, evenly spaced, first and last kept."""
    if n <= max_frames:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max_frames).round().astype(int))


def _lut(name: str, n: int = 256) -> list[str]:
    import matplotlib
    from matplotlib.colors import to_hex

    cmap = matplotlib.colormaps[name]
    return [to_hex(cmap(i / (n - 1))) for i in range(n)]


def _json_values(values: np.ndarray) -> list:
    """Rows of values rounded to 5 digits, None where not finite (JSON has no NaN)."""
    return [[float(f"{v:.5g}") if np.isfinite(v) else None for v in row] for row in values]


def explorer_data(run, max_frames: int = 300, window=None) -> dict:
    """The JSON the explorer draws: frames, times, and per field its limits and values.

    ``window=(t0, t1)``: only the field frames in that time span (s).
    """
    ds = window_frames(run, "fields", window)
    idx = explorer_frames(ds.sizes["time"], max_frames)
    fields = {}
    for name, (text, unit, signed) in BOTTOM.items():
        values = bottom_field(run, name).sel(time=ds.time).values[idx]
        lo, hi = color_limits(values, signed)
        fields[name] = {"label": text, "unit": unit_text(unit), "signed": signed, "lo": lo, "hi": hi,
                        "values": _json_values(values.reshape(len(idx), -1).astype(np.float32))}
    nx, ny, _ = run.shape
    return {"nx": nx, "ny": ny, "fps": FPS,
            "times": ds.time.values[idx].tolist(),
            "steps": ds.step.values[idx].tolist(),
            "fields": fields, "luts": {"sequential": _lut(SEQUENTIAL), "diverging": _lut(DIVERGING)},
            "total_frames": int(ds.sizes["time"])}


def _png(fig) -> str:
    buf = io.BytesIO()
    write_figure(fig, buf, "png", 110)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _figures(run) -> list[tuple[str, object]]:
    """(title, Figure) of the report's figures that the run has the frames for."""
    from slipsim import viz

    def last_system(run):
        return viz.system_at(run, [float(run.fields.time.values[-1])])[0]

    drawn = (("velocity", "Centre-of-mass velocity (thesis 8.1, 9.1)", viz.velocity),
             ("forces", "Forces on the slider (8.2, 9.2)", viz.forces),
             ("energies", "Energies and the energy budget (8.4, 9.3)", viz.energies),
             ("spacetime", "Space–time diagrams of the bottom layer", viz.spacetime),
             ("system", "The system at the last field frame (8.6–8.9)", last_system),
             ("snapshot", "The slider on the base, last snapshot (4.8, 5.1)", viz.snapshot))
    return [(title, draw(run)) for figure, title, draw in drawn if needs(run, figure) is None]


def _derived_rows(derived: dict) -> str:
    from slipsim.model.derived import Derived

    rows = []
    for k, v in derived.items():
        text = f"{v:.6g}" if isinstance(v, float) else html.escape(str(v))
        unit = html.escape(Derived.units.get(k, ""))
        rows.append(f"<tr><td>{html.escape(k)}</td><td class='v'>{text}</td><td>{unit}</td></tr>")
    return "\n".join(rows)


def render(run, max_frames: int = 300, window=None) -> str:
    """The report page as a string."""
    if max_frames < 2:
        raise ConfigError(f"--max-frames: must be ≥ 2 (got {max_frames})")
    if run.fields.sizes["time"] == 0:
        data, note = {"times": []}, "No bottom-layer field frames recorded."
    else:
        data = explorer_data(run, max_frames, window)
        shown, total = len(data["times"]), data["total_frames"]
        span = "" if window is None else f" in {data['times'][0]:.6g} – {data['times'][-1]:.6g} s"
        note = (f"All {total} recorded field frames{span}." if shown == total else
                f"{shown} of the {total} recorded field frames{span}, evenly spaced in number "
                "(first and last included).")
    figures = "\n".join(
        f'<figure><img alt="{html.escape(title)}" src="data:image/png;base64,{_png(fig)}">'
        f"<figcaption>{html.escape(title)}</figcaption></figure>" for title, fig in _figures(run))
    page = files("slipsim.viz").joinpath("templates/report.html").read_text(encoding="utf-8")
    values = {
        "title": html.escape(run.directory.name),
        "parameters": html.escape(parameters_line(run)),
        "explorer_note": html.escape(note),
        "explorer_hidden": "" if data["times"] else " hidden",
        "figures": figures,
        "config": html.escape(run.config_toml),
        "derived": _derived_rows(run.derived),
        # inside <script>: "</" must not close the element
        "data": json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/"),
    }
    # one pass, so that no substituted text is itself searched for placeholders
    return re.sub(r"\{\{(\w+)\}\}", lambda m: values[m.group(1)], page)


def report(run, out=None, max_frames: int = 300, window=None) -> Path:
    """Write the report page; returns its path."""
    return write_text(Path(out) if out is not None else run.directory / REPORT,
                      render(run, max_frames, window))
