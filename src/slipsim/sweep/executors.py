"""Where members run: a local process pool, or a Dask cluster (``dask.distributed``).

Both take tasks ``(key, directory, config)`` and call ``on_result(key, MemberResult)`` as
each member finishes, in the driver's thread; both run :func:`~slipsim.sweep.member.run_member`,
so a member's results do not depend on where it ran.  A worker that dies takes its member
with it: the member is run again (it resumes from its checkpoint) — the pool does that itself
(at most :data:`ATTEMPTS` times for a member that had started), Dask reruns a lost worker's
task on its own.
"""
from __future__ import annotations

import multiprocessing
import os
from typing import Callable, Sequence

from slipsim.sweep.member import MemberResult, run_member, worker_setup

__all__ = ["ATTEMPTS", "Task", "run_on_pool", "run_on_dask", "dask_client"]

#: (member id, its directory, its configuration as plain data)
Task = tuple[str, str, dict]
OnResult = Callable[[str, MemberResult], None]

#: How often the pool runs a member whose worker died while it ran, before it is a failure.
ATTEMPTS = 3


def _context():
    # spawn: never fork a driver that has Numba's threads (and maybe Dask) loaded, and never
    # forkserver, whose workers are its children and keep it alive: they would not see
    # their driver die (PR_SET_PDEATHSIG)
    return multiprocessing.get_context("spawn")


def _terminate(pool) -> None:
    """SIGTERM the pool's workers (a run stopped so keeps its data to resume), then wait."""
    for process in list(getattr(pool, "_processes", {}).values()):  # no public API in 3.11
        process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def run_on_pool(tasks: Sequence[Task], workers: int, on_result: OnResult) -> None:
    """Run ``tasks`` on ``workers`` local processes (spawned, one Numba thread each)."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    deaths: dict[str, int] = {}
    todo = list(tasks)
    while todo:
        pool = ProcessPoolExecutor(min(workers, len(todo)), mp_context=_context(),
                                   initializer=worker_setup, initargs=(os.getpid(),))
        try:
            futures = {pool.submit(run_member, d, c): (key, d, c) for key, d, c in todo}
            todo = []
            for future in as_completed(futures):
                key, directory, config = futures[future]
                try:
                    result = future.result()
                except BrokenProcessPool:  # a worker died: the pool is lost, the member resumes
                    if os.path.exists(os.path.join(directory, "run.h5")):
                        deaths[key] = deaths.get(key, 0) + 1
                    if deaths.get(key, 0) < ATTEMPTS:
                        todo.append((key, directory, config))
                        continue
                    result = MemberResult("failed", f"its worker process died {ATTEMPTS} times "
                                          "while it ran (killed, e.g. out of memory)", 1)
                on_result(key, result)
        except BaseException:
            _terminate(pool)
            raise
        pool.shutdown(wait=True)


def dask_client(scheduler: str | None = None, local_workers: int | None = None):
    """A ``distributed.Client``: of the scheduler at ``scheduler``, or of a new LocalCluster
    of ``local_workers`` processes of one thread each."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        return Client(scheduler)
    cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1, processes=True,
                           env={"NUMBA_NUM_THREADS": "1"})
    return Client(cluster)


def run_on_dask(tasks: Sequence[Task], client, on_result: OnResult) -> None:
    """Run ``tasks`` on the Dask cluster of ``client``, one task per member keyed by its id
    (a second driver on the same scheduler shares the running task instead of repeating it)."""
    from distributed import as_completed

    futures = {client.submit(run_member, d, c, key=f"slipsim-member-{key}", pure=False): key
               for key, d, c in tasks}
    try:
        for future in as_completed(futures):
            try:
                result = future.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: the task's workers kept dying
                lines = str(exc).strip().splitlines()
                result = MemberResult("failed", f"{type(exc).__name__}: {lines[-1] if lines else ''}", 1)
            on_result(futures[future], result)
    except BaseException:
        client.cancel(list(futures))
        raise
