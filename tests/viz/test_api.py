"""The Python API: matplotlib only when something is drawn; one-line errors for bad names."""
from __future__ import annotations

import subprocess
import sys

import pytest

from slipsim import viz
from slipsim.errors import ConfigError


def test_importing_the_api_and_exporting_vtk_do_not_import_matplotlib(run_dir, tmp_path):
    code = ("import sys, slipsim, slipsim.viz as viz\n"
            "names = [getattr(viz, n) for n in viz.__all__]\n"
            f"viz.export_vtk(slipsim.open_run({str(run_dir)!r}), {str(tmp_path)!r})\n"
            "print('matplotlib' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_every_public_name_takes_run_data_first_and_is_documented():
    import inspect

    for name in viz.__all__:
        first = next(iter(inspect.signature(getattr(viz, name)).parameters))
        assert first == ("fig" if name == "save" else "run"), name
        assert f"``{name}``" in viz.__doc__, name


@pytest.mark.parametrize("call, message", [
    (lambda run: viz.snapshot(run, field="pressure"), "field: must be one of speed, vx"),
    (lambda run: viz.spacetime(run, fields=("temperature",)), "field: must be one of speed, slip_velocity"),
    (lambda run: viz.animate(run, view="side"), "--view: must be one of bottom, 3d, spacetime"),
    (lambda run: viz.save(viz.contacts(run), "x.bmp"), "format: must be one of png, svg, pdf"),
])
def test_unknown_names_raise_one_line_config_errors(run, call, message):
    with pytest.raises(ConfigError, match=message) as err:
        call(run)
    assert "\n" not in str(err.value)
