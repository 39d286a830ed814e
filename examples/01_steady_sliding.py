"""Steady sliding (thesis chapter 8) from Python: run, read back, look at the numbers.

    python examples/01_steady_sliding.py            # about half a minute

Runs the thesis preset for 1 s of simulated time into runs/example-01 and prints
the centre-of-mass velocity against the piston's, the mean friction force ratio
F_piston / W and the closure of the energy budget.
"""
import numpy as np

import slipsim

cfg = slipsim.load_config("thesis", ["run.time=1.0"])
slipsim.run(cfg, "runs/example-01", force=True)
run = slipsim.open_run("runs/example-01")

s = run.series
late = s.time > 0.5
v = s.com_velocity.sel(component="x")[late]
ratio = s.piston_force.sel(component="x")[late] / run.derived["weight"]
print(f"piston velocity vw = {run.derived['vw']:.3g} m/s; "
      f"v_cm after 0.5 s: mean {float(v.mean()):.3g}, std {float(v.std()):.3g} m/s")
print(f"F_piston / W after 0.5 s: mean {float(ratio.mean()):.3f}")

mech = sum(s[k] for k in ("energy_kinetic", "energy_springs", "energy_contacts",
                          "energy_piston", "energy_gravity"))
budget = (mech - mech[0]) - (s.work_piston - s.energy_dissipated)
print(f"energy budget: |ΔE_mech − (W − E_diss)| ≤ {float(np.abs(budget).max()):.3g} J "
      f"of {float(s.energy_dissipated[-1]):.3g} J dissipated")
