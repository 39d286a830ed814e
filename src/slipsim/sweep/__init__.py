"""Sweeps: many runs from one file, on local cores or a Dask cluster, resumable (docs/sweeps.md).

>>> from slipsim.sweep import make_member
>>> make_member("thesis", ["damping.q=0.2"]).config.damping.q
0.2

``plan_sweep(path)`` reads a sweep file into a :class:`Sweep` of :class:`Member` s;
``make_member(base, overrides, label)`` makes one member (for a list of one's own:
``Sweep(members, base=...)``); ``run_sweep(sweep, out, ...)`` runs it into ``out``.
"""
from slipsim.sweep.driver import EXIT_FAILED, SweepOutcome, member_directory, run_sweep
from slipsim.sweep.member import MemberResult, run_member
from slipsim.sweep.plan import Member, Sweep, make_member, member_id, plan_sweep, replica_seed

__all__ = ["EXIT_FAILED", "Member", "MemberResult", "Sweep", "SweepOutcome", "make_member",
           "member_directory", "member_id", "plan_sweep", "replica_seed", "run_member", "run_sweep"]
