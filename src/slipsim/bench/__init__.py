"""``slipsim bench``: throughput, build/compile time, memory and output cost of standard cases.

The modules, by concern: :mod:`~slipsim.bench.cases` (the cases, ``--cases``, each
case's configuration), :mod:`~slipsim.bench.measure` (what is measured, below),
:mod:`~slipsim.bench.lammps` (the LAMMPS peer), :mod:`~slipsim.bench.report` (text
table, ``--json``) and :mod:`~slipsim.bench.command` (the options, the order of the runs).

What is measured, per case (numbers in the text table and in ``--json``):

* ``pss`` -- slider particle-steps per second of the time loop: n_slider x steps /
  seconds spent inside ``Simulation.advance``.  After a short warm-up the state is
  saved; each of ``REPEATS`` runs restarts from that state (so all runs do the same
  work) and lasts about ``--seconds``; the median is reported.
* ``build_s`` -- wall time of ``Simulation(config)``.  For the first case it includes
  Numba compilation or the load from Numba's cache; ``compile_s`` is that build minus
  an immediate rebuild of the same case (already compiled in memory), and ``cache``
  says whether the kernels were compiled (``cold``), loaded from the cache (``warm``),
  or already compiled in this process (``in-process``), from the cache statistics of
  slipsim's Numba dispatchers.
* ``state_bytes_per_particle`` -- ``.nbytes`` of every array the ``Simulation`` holds,
  each memory block once (the state, ``state_bytes``: what ``Simulation.save_state``
  copies; and the static arrays, ``static_bytes``: lattice masks, initial positions,
  base, cell grid) / n_slider.  Output buffers are not included.
* ``peak_rss_bytes_per_particle`` -- the process's peak RSS so far
  (``getrusage``) / n_slider; it includes the interpreter and Numba, and a case run
  after a bigger one inherits that one's peak.
* ``output_share`` -- output seconds / total seconds at the default schedule, from
  each kind of frame's cost measured by an ``H5MDWriter`` (into a temporary
  directory) whose calls are timed by a proxy.

``--vs-lammps`` alternates slipsim's runs with LAMMPS's (``../shared/bench``, run as
an external program: serial, ``--np 2``, ``--omp 2``, undamped, its fastest deck) in
the same invocation, and reports slipsim's median / LAMMPS's best configuration.
"""
from .cases import STANDARD_CASES, case_config, parse_cases
from .command import add_arguments, run

__all__ = ["STANDARD_CASES", "add_arguments", "run", "parse_cases", "case_config"]
