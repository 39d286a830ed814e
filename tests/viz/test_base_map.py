"""The base's height map (`slipsim plot --figure base`) on every kind of base."""
from __future__ import annotations

import numpy as np
import pytest
from viz_helpers import pixel_std

import slipsim
from slipsim import viz
from slipsim.cli import main
from slipsim.errors import ConfigError
from slipsim.model.parameters import load_config
from slipsim.viz.style import save

SMALL = ("slider.nx=6", "slider.ny=4", "slider.nz=3", "run.steps=20", "output.snapshot_every=10")


def _rectangles(ax):
    """The outlines drawn (closed 5-point lines), as (x0, x1, y0, y1) in mm."""
    return [(min(xs), max(xs), min(ys), max(ys)) for xs, ys in
            (line.get_data() for line in ax.get_lines()) if len(xs) == 5]


def test_base_map_of_the_lattice_run_shows_heights_in_l0_and_the_footprint(run, tmp_path):
    fig = viz.base_map(run)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x (mm)" and "height z / l0" in fig.axes[1].get_ylabel()
    l0_mm = run.derived["l0"] * 1e3
    start = _rectangles(ax)[0]
    # the slider's bottom layer starts at x = l0 ... nx·l0, y = 2 l0 ... (ny + 1) l0
    np.testing.assert_allclose(start, [l0_mm, 6 * l0_mm, 2 * l0_mm, 5 * l0_mm], rtol=1e-12)
    assert len(_rectangles(ax)) == 2                       # and where the last snapshot has it
    assert pixel_std(save(fig, tmp_path / "base")) > 0.03


@pytest.mark.parametrize("kind", [("base.kind=self_affine", "base.rms_height=1.5"),
                                  ("base.kind=incommensurate", "base.angle=20")],
                         ids=["self_affine", "incommensurate"])
def test_plot_draws_the_height_map_of_scattered_bases(kind, tmp_path, capsys):
    out = tmp_path / "r"
    slipsim.run(load_config("thesis", [*SMALL, *kind]), out)
    run = slipsim.open_run(out)
    fig = viz.base_map(run)
    z = run.base_positions[:, 2] / run.derived["l0"]
    lo, hi = fig.axes[0].collections[0].get_clim()
    assert (lo, hi) == pytest.approx((z.min(), z.max()))   # the colours span the heights
    assert main(["plot", str(out), "--figure", "base", "--out", str(tmp_path / "f"),
                 "--quiet"]) == 0
    assert pixel_std(tmp_path / "f" / "base.png") > 0.03


def test_base_map_without_a_base_is_refused_and_skipped_by_plot(tmp_path, capsys):
    out = tmp_path / "r"
    slipsim.run(load_config("thesis", [*SMALL, "base.enabled=false", "piston.enabled=false"]),
                out)
    with pytest.raises(ConfigError, match="no base"):
        viz.base_map(slipsim.open_run(out))
    assert main(["plot", str(out), "--out", str(tmp_path / "f"), "--quiet"]) == 0
    assert "skipping 'base'" in capsys.readouterr().err
