"""
Where the chunks run: in this process, on local worker processes, or on a Dask cluster.

The scenario travels once to each worker (the pool's initializer; Dask's ``scatter`` with
broadcast), never with each chunk, and each worker keeps one Assessor for it
(:func:`.compute.assessor_for`).  Each completed chunk is handed to ``done`` in this
process as it arrives, in whatever order the chunks finish.  A KeyboardInterrupt cancels
what has not started and is raised again once the workers are stopped.  On a Dask cluster
a chunk whose worker dies is recomputed elsewhere (``retries``).
"""

from __future__ import annotations

from concurrent.futures import as_completed, ProcessPoolExecutor
import multiprocessing
import os
import signal
from typing import Any, Callable, Sequence

from .cells import Chunk
from .compute import assessor_for, run_chunk
from ...core import Scenario

Done = Callable[[Chunk, dict], None]
SCHEDULER_VARIABLE = 'DASK_SCHEDULER_ADDRESS'
RETRIES = 2       # a chunk is recomputed this often when its Dask worker dies
# fork where there is one: spawn would import the caller's main module again in every
# worker, which a script without an ``if __name__ == '__main__'`` guard cannot take.  The
# workers fork when the pool starts, before any thread of ours (the progress bar has none).
START_METHOD = 'fork' if 'fork' in multiprocessing.get_all_start_methods() else 'spawn'


class ExecutionError(Exception):
    """The chosen executor cannot be used (Dask missing, scheduler unreachable, ...)."""


def local_workers() -> int:
    """Return the number of cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:       # not on Linux
        return os.cpu_count() or 1


def run_serial(scenario: Scenario, key: str, todo: Sequence[Chunk], done: Done) -> None:
    """Compute the chunks one after the other in this process."""
    assessor = assessor_for(key, scenario)
    from .compute import compute_chunk
    for chunk in todo:
        done(chunk, compute_chunk(assessor, chunk.start, chunk.stop))


_worker_scenario: tuple[str, Scenario] | None = None


def _init_worker(key: str, scenario: Scenario) -> None:
    global _worker_scenario
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C is the parent's to handle
    _worker_scenario = (key, scenario)


def _local_chunk(start: int, stop: int) -> dict:
    key, scenario = _worker_scenario
    return run_chunk(key, scenario, start, stop)


def run_local(scenario: Scenario, key: str, todo: Sequence[Chunk], workers: int,
              done: Done) -> None:
    """Compute the chunks on ``workers`` local processes."""
    context = multiprocessing.get_context(START_METHOD)
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_init_worker,
                               initargs=(key, scenario))
    try:
        futures = {pool.submit(_local_chunk, c.start, c.stop): c for c in todo}
        for future in as_completed(futures):
            done(futures[future], future.result())
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def dask_client(scheduler: Any) -> tuple[Any, bool]:
    """Return a Dask client for ``scheduler`` (an address or a Client) and if it is ours."""
    try:
        from distributed import Client
    except ImportError:
        raise ExecutionError("--scheduler needs Dask: pip install 'drone_risk_ros[cluster]'"
                             ) from None
    if isinstance(scheduler, Client):
        return scheduler, False
    try:
        return Client(scheduler, timeout='10s'), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise ExecutionError(f'--scheduler {scheduler}: cannot connect ({exc})') from None


def run_dask(scenario: Scenario, key: str, todo: Sequence[Chunk], client: Any,
             done: Done) -> None:
    """Compute the chunks on the Dask cluster of ``client`` (see :func:`dask_client`)."""
    from distributed import as_completed as dask_completed
    futures: list[Any] = []
    try:
        shared = client.scatter(scenario, broadcast=True, hash=False)
        futures = [client.submit(run_chunk, key, shared, c.start, c.stop, pure=False,
                                 retries=RETRIES, key=f'drone-risk-map-{key[:12]}-{c.index}')
                   for c in todo]
        chunk_of = {f.key: c for f, c in zip(futures, todo)}
        for future in dask_completed(futures):
            done(chunk_of[future.key], future.result())
            future.release()
    except BaseException:
        client.cancel(futures)
        raise
