"""Regenerate reference.json (run by hand after an intended change of the dynamics)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import numpy as np  # noqa: E402

from helpers import Recorder, make_config  # noqa: E402
from slipsim.engine.simulation import Simulation  # noqa: E402

#: The regression case: the thesis preset, smaller, every interaction active.
OVERRIDES = ["slider.nx=8", "slider.ny=6", "slider.nz=3", "run.steps=3000",
             "run.settle_time=0.002", "piston.velocity=0.5", "seed=3"]
KEYS = ["com_position", "com_velocity", "base_force", "contacts", "energy_kinetic",
        "energy_springs", "energy_contacts", "work_piston", "energy_dissipated"]


def summary() -> dict:
    sim = Simulation(make_config(*OVERRIDES, source="thesis"))
    rec = Recorder(every=1000)
    sim.run(reporters=[rec])
    return {"overrides": OVERRIDES, "steps": rec.steps,
            "series": {k: [np.atleast_1d(s[k]).astype(float).tolist() for s in rec.series]
                       for k in KEYS}}


if __name__ == "__main__":
    (HERE / "reference.json").write_text(json.dumps(summary(), indent=1) + "\n")
