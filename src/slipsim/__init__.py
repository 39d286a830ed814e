"""slipsim: the 3-D slider-spring model of a block slipping over a rough surface.

>>> import slipsim
>>> cfg = slipsim.load_config("thesis", ["run.steps=100"])
>>> slipsim.derive(cfg).n_slider
400
"""
from ._version import __version__
from .model.derived import derive
from .model.parameters import load_config

__all__ = ["__version__", "derive", "load_config", "open_run", "run", "Simulation"]


def __getattr__(name):
    # heavy imports (numba, h5py, xarray) only when used
    if name == "Simulation":
        from .engine.simulation import Simulation
        return Simulation
    if name == "open_run":
        from .io.reader import open_run
        return open_run
    if name == "run":
        from .runner import run
        return run
    raise AttributeError(name)
