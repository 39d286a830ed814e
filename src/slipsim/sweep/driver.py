"""Run a planned sweep into a directory: the manifest, skipping what is done, the executor,
progress, and the summary of failures.

``DIR/sweep.json`` (the manifest) is rewritten atomically as members finish;
``DIR/members/<id>/`` holds each member (see :mod:`slipsim.sweep.member`).  Running the
same sweep again skips the members marked done and resumes or reruns the others, so a
driver killed at any moment loses at most each running member's work since its last
checkpoint.  Members of an earlier, smaller sweep into the same directory are found by
their ids: extending a grid runs only the new points.
"""
from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from slipsim._version import __version__
from slipsim.errors import ConfigError
from slipsim.sweep.member import DONE, MemberResult, read_status
from slipsim.sweep.plan import Member, Sweep

__all__ = ["EXIT_FAILED", "SweepOutcome", "member_directory", "run_sweep"]

#: Exit code of ``slipsim sweep`` when some member failed (the others finished).
EXIT_FAILED = 4


@dataclass(frozen=True)
class SweepOutcome:
    """Every member's result, by id, and where the sweep lives."""

    directory: Path
    members: tuple[Member, ...]
    results: dict[str, MemberResult]

    @property
    def failed(self) -> list[Member]:
        return [m for m in self.members if self.results[m.id].status == "failed"]

    @property
    def exit_code(self) -> int:
        return EXIT_FAILED if self.failed else 0


def member_directory(out: str | os.PathLike, member: Member) -> Path:
    """Where ``member`` of a sweep in ``out`` lives."""
    return Path(out) / "members" / member.id


def _manifest(sweep: Sweep, results: dict[str, MemberResult]) -> dict:
    return {
        "slipsim_version": __version__, "sweep_file": sweep.text, "base": sweep.base,
        "seed": sweep.seed, "replicas": sweep.replicas, "swept": list(sweep.swept),
        "members": [{"id": m.id, "label": m.label, "point": m.point, "replica": m.replica,
                     "seed": m.seed, "overrides": list(m.overrides),
                     "status": results[m.id].status, "message": results[m.id].message,
                     "exit_code": results[m.id].exit_code} for m in sweep.members],
    }


def _prepare(out: Path) -> None:
    try:
        if out.exists() and not out.is_dir():
            raise ConfigError(f"--out: {out} exists and is not a directory")
        (out / "members").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: cannot create {out}: {exc.strerror or exc}") from None


class _Tracker:
    """The members' results as they come, the manifest and the progress line."""

    def __init__(self, sweep: Sweep, out: Path, slots: int, progress):
        self.sweep, self.out, self.slots, self.progress = sweep, out, slots, progress
        self.results = {m.id: MemberResult("pending") for m in sweep.members}
        self.refresh()
        self.walls: list[float] = []  # of the members finished by this driver

    def refresh(self) -> None:
        """The members marked done on disk (by an earlier driver, or just before a stop)."""
        for m in self.sweep.members:
            where = member_directory(self.out, m)
            if self.results[m.id].status == "pending" and (where / DONE).exists():
                self.results[m.id] = read_status(where) or MemberResult("done")

    def write(self) -> None:
        from slipsim.io.files import write_text

        write_text(self.out / "sweep.json",
                   json.dumps(_manifest(self.sweep, self.results), indent=1, allow_nan=False))

    def count(self, status: str) -> int:
        return sum(r.status == status for r in self.results.values())

    def show(self, force: bool = False) -> None:
        if self.progress is None:
            return
        pending = self.count("pending")
        running = min(self.slots, pending)
        mean = sum(self.walls) / len(self.walls) if self.walls else float("nan")
        self.progress(done=self.count("done"), running=running, failed=self.count("failed"),
                      pending=pending - running, eta_s=mean * pending / max(self.slots, 1),
                      force=force)

    def __call__(self, key: str, result: MemberResult) -> None:
        self.results[key] = result
        if result.status != "pending":
            self.walls.append(result.wall_s)
        self.write()
        self.show()


def _summary(outcome: SweepOutcome, seconds: float, stream) -> None:
    n = len(outcome.members)
    done = sum(r.status == "done" for r in outcome.results.values())
    print(f"sweep: {done}/{n} members done, {len(outcome.failed)} failed, in {seconds:.1f} s; "
          f"manifest {outcome.directory / 'sweep.json'}", file=stream)
    for m in outcome.failed:
        r = outcome.results[m.id]
        where = ", ".join(f"{k}={v}" for k, v in m.point.items()) or m.label or "base"
        print(f"  failed {m.id} ({where}, replica {m.replica}): {r.message} (exit {r.exit_code})",
              file=stream)


def run_sweep(sweep: Sweep, out: str | os.PathLike, *, workers: int | None = None,
              scheduler: str | None = None, dask_local: bool = False, client=None,
              quiet: bool = False, stream=None) -> SweepOutcome:
    """Run the members of ``sweep`` not yet done into ``out``: on a local pool of ``workers``
    processes (default: the number of cores), or on Dask: the scheduler at ``scheduler``, a
    LocalCluster of ``workers`` processes (``dask_local``), or an existing ``client``.
    Progress and the summary go to ``stream`` (stderr) unless ``quiet`` (the summary's
    failures always).  Returns every member's result; raises only for bad input or a stop
    (KeyboardInterrupt: the members then resume on the next run)."""
    from slipsim.io.progress import Members
    from slipsim.model.parameters import config_to_dict
    from slipsim.sweep import executors
    from slipsim.sweep.results import write_results
    from slipsim.sweep.warmup import warm_cache

    if workers is not None and workers < 1:
        raise ConfigError(f"--workers: must be ≥ 1 (got {workers})")
    if (scheduler is not None) + bool(dask_local) + (client is not None) > 1:
        raise ConfigError("--scheduler, --dask (or client): give at most one of them")
    stream = stream or sys.stderr
    out = Path(out)
    _prepare(out)
    t0 = time.perf_counter()
    workers = workers or os.cpu_count() or 1
    tracker = _Tracker(sweep, out, workers, None if quiet else Members(stream))
    tracker.write()
    todo = [m for m in sweep.members if tracker.results[m.id].status != "done"]
    if todo:
        warm_cache(m.config for m in todo)  # once, before any worker starts
        tasks = [(m.id, str(member_directory(out, m)), config_to_dict(m.config)) for m in todo]
        for m in todo:
            tracker.results[m.id] = MemberResult("pending")
        tracker.show(force=True)
        try:
            if client is None and scheduler is None and not dask_local:
                executors.run_on_pool(tasks, workers, tracker)
            else:
                own = client is None
                client = client or executors.dask_client(scheduler, workers)
                tracker.slots = sum(client.nthreads().values()) or 1
                try:
                    executors.run_on_dask(tasks, client, tracker)
                finally:
                    if own:
                        cluster = client.cluster
                        client.close()
                        if cluster is not None:
                            cluster.close()
        finally:
            tracker.refresh()
            tracker.write()
            if tracker.progress is not None:
                tracker.progress.close()
    write_results(out)
    outcome = SweepOutcome(out, sweep.members, dict(tracker.results))
    if not quiet or outcome.failed:
        _summary(outcome, time.perf_counter() - t0, stream)
    return outcome
