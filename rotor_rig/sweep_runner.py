"""Running a sweep: splitting it into independent tasks and running them on local processes or a Dask cluster.

Tasks are continuation chains (one per direction) or batches of fixed-start values (`plan_tasks`). Each task
is the same top-level function (`run_task`) wherever it runs, so a sweep gives bit-identical results on one
process, on a local pool or on ``--scheduler tcp://HOST:PORT``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any

from .config import RigConfig, config_to_dict
from .errors import ClusterError, ConfigError, RotorRigError
from .sweeps import PointResult, SweepResult, SweepSpec, run_value


@dataclass(frozen=True)
class Task:
    """A unit of work: values run in order, each starting from the previous one if ``chain``."""

    values: tuple[float, ...]
    direction: str
    chain: bool


def plan_tasks(spec: SweepSpec, n_workers: int) -> list[Task]:
    """Split the sweep into independent tasks (continuation chains, or batches of fixed starts).

    Fixed-start batches take every n-th value (value i goes to batch i mod n): neighbouring values cost
    about the same (a non-periodic stretch is recorded 4× longer), so interleaving keeps the batches even
    and the workers busy to the end. Results do not depend on the split.
    """
    if n_workers < 1:
        raise ConfigError("--workers", n_workers, "an integer >= 1")
    if spec.initial == "continuation":
        return [Task(tuple(spec.values) if d == "up" else tuple(spec.values[::-1]), d, True)
                for d in spec.directions]
    n_batches = max(1, min(len(spec.values), 4 * n_workers))
    return [Task(tuple(spec.values[b::n_batches]), "fixed", False) for b in range(n_batches)]


def run_task(cfg_dict: dict, spec: SweepSpec, task: Task,
             progress: Callable[[PointResult], None] | None = None) -> list[PointResult]:
    """Run one task (top-level and picklable, so process pools and Dask workers can call it)."""
    from .config import config_from_dict

    cfg = config_from_dict(cfg_dict)
    out = []
    state = None
    for v in task.values:
        res, end = run_value(cfg, spec, v, task.direction, state if task.chain else None)
        state = end
        out.append(res)
        if progress is not None:
            progress(res)
    return out


# Local worker processes report each finished value through this queue (set by the pool's initializer),
# so the progress bar moves per value even when a task is a whole continuation chain.
_PROGRESS_QUEUE = None


def _init_local_worker(queue) -> None:
    global _PROGRESS_QUEUE
    _PROGRESS_QUEUE = queue


def _run_task_local(cfg_dict: dict, spec: SweepSpec, task: Task) -> list[PointResult]:
    queue = _PROGRESS_QUEUE
    return run_task(cfg_dict, spec, task, None if queue is None else (lambda _: queue.put(1)))


def _run_task_dask(cfg_dict: dict, spec: SweepSpec, task: Task, topic: str) -> list[PointResult]:
    """`run_task` on a Dask worker, logging an event per finished value for the client's progress bar."""
    from distributed import get_worker

    worker = get_worker()
    return run_task(cfg_dict, spec, task, lambda _: worker.log_event(topic, 1))


def check_scheduler_address(address: str) -> tuple[str, int]:
    """(host, port) of a ``tcp://HOST:PORT`` scheduler address; else `ConfigError` naming ``--scheduler``."""
    valid = "an address tcp://HOST:PORT (the Dask scheduler's, e.g. tcp://127.0.0.1:8786)"
    if not isinstance(address, str) or not address.startswith("tcp://"):
        raise ConfigError("--scheduler", address, valid)
    host, sep, port = address[len("tcp://"):].rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError("--scheduler", address, valid)
    return host.strip("[]"), int(port)


def run_sweep(cfg: RigConfig, spec: SweepSpec, *, workers: int | None = None, scheduler: str | None = None,
              progress: Callable[[int, int], None] | None = None,
              connect_timeout_s: float = 10.0) -> SweepResult:
    """Run a sweep locally (``workers`` processes, default all cores) or on a Dask scheduler address.

    Parameters
    ----------
    cfg : RigConfig
        Everything but the swept parameter.
    spec : SweepSpec
    workers : int, optional
        Local processes (default ``os.cpu_count()``), always spawned, 1 included. Ignored with ``scheduler``.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running ``dask.distributed`` scheduler whose workers can import rotor_rig
        (the same installation); the tasks are split over the cluster's threads. Give each worker process
        one thread (``dask worker ADDR --nworkers N --nthreads 1``, with ``NUMBA_NUM_THREADS=1``): the
        integrator holds the GIL, so threads of one process would take turns.
    progress : callable, optional
        Called as ``progress(done, total)`` after each finished value, from this thread.
    connect_timeout_s : float
        How long to try reaching the scheduler, and then to wait for its first worker.

    Returns
    -------
    SweepResult
        Continuation runs in task order (directions as given, values in run order); fixed-start runs
        sorted by value. The numbers do not depend on ``workers`` or on where the tasks ran.

    Raises
    ------
    ConfigError
        A malformed scheduler address or worker count.
    ClusterError
        The scheduler cannot be reached, has no workers, or a task failed there for a reason other than a
        rotor_rig error (which is re-raised as is).
    """
    wall0 = time.perf_counter()
    cfg_dict = config_to_dict(cfg)
    if workers is not None and workers < 1:
        raise ConfigError("--workers", workers, "an integer >= 1")
    total = len(spec.values) * (len(spec.directions) if spec.initial == "continuation" else 1)
    done = 0

    def tick(n: int = 1) -> None:
        nonlocal done
        done = min(total, done + n)
        if progress is not None:
            progress(done, total)

    if scheduler:
        check_scheduler_address(scheduler)
        results, where = _run_dask(scheduler, cfg_dict, spec, tick, connect_timeout_s)
    else:
        n_workers = workers or os.cpu_count() or 1
        tasks = plan_tasks(spec, n_workers)
        # Always in fresh spawned processes, one worker included: the values then cannot depend on the state
        # of the calling process. A run inside a long-lived process (a test session that had run other
        # work) once differed from spawned workers by 5e-15 m in the Poincare points.
        n_proc = min(n_workers, len(tasks))
        results = _run_local_pool(n_proc, cfg_dict, spec, tasks, tick)
        where = f"local ({n_proc} process{'es' if n_proc > 1 else ''})"
    if done < total:  # the last per-value reports can arrive after their task's result
        tick(total - done)
    points = [p for r in results for p in r]
    if spec.initial == "fixed":
        points.sort(key=lambda p: p.value)
    from . import __version__

    return SweepResult(spec, cfg_dict, points, time.perf_counter() - wall0, where,
                       {"rotor_rig": __version__, "seed": 0, "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")})


def _run_local_pool(n_proc: int, cfg_dict: dict, spec: SweepSpec, tasks: list[Task],
                    tick: Callable[[int], None]) -> list[list[PointResult]]:
    """Run ``tasks`` on ``n_proc`` spawned processes, ticking once per finished value."""
    import queue as queue_mod
    from concurrent.futures import FIRST_COMPLETED, wait

    # spawn, not fork: the parent may hold threads (a Dask client, a progress thread) and numba state.
    ctx = get_context("spawn")
    queue = ctx.Queue()
    results: list[list[PointResult]] = [[] for _ in tasks]

    def drain() -> None:
        n = 0
        while True:
            try:
                n += queue.get_nowait()
            except queue_mod.Empty:
                break
        if n:
            tick(n)

    pool = ProcessPoolExecutor(max_workers=n_proc, mp_context=ctx, initializer=_init_local_worker,
                               initargs=(queue,))
    try:
        futs = {pool.submit(_run_task_local, cfg_dict, spec, t): i for i, t in enumerate(tasks)}
        pending = set(futs)
        while pending:
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            drain()
            for fut in finished:
                results[futs[fut]] = fut.result()
    except BaseException:
        # An error or Ctrl-C: a continuation chain still running elsewhere could take minutes, and its
        # result is no longer wanted. The executor has no public way to stop its own workers on 3.11.
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    else:
        pool.shutdown(wait=True)
    finally:
        queue.close()
    return results


def _run_dask(address: str, cfg_dict: dict, spec: SweepSpec, tick: Callable[[int], None],
              connect_timeout_s: float) -> tuple[list[list[PointResult]], str]:
    """Run the sweep's tasks on the Dask cluster at ``address``; ticks come from the workers' events."""
    import threading
    import uuid

    from distributed import wait as dask_wait

    with connect_cluster(address, connect_timeout_s) as client:
        n_threads = sum(client.nthreads().values()) or 1
        tasks = plan_tasks(spec, n_threads)
        # Events arrive on the client's event-loop thread; count them there, tick from this thread.
        topic = f"rotor_rig-sweep-{uuid.uuid4().hex}"
        lock = threading.Lock()
        arrived = [0]

        def on_event(_event: object) -> None:
            with lock:
                arrived[0] += 1

        client.subscribe_topic(topic, on_event)
        reported = 0
        try:
            futures = [client.submit(_run_task_dask, cfg_dict, spec, t, topic, pure=False) for t in tasks]
            pending = set(futures)
            while pending:
                try:
                    dask_wait(list(pending), timeout=0.25, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    pass
                pending = {f for f in pending if not f.done()}
                with lock:
                    new, reported = arrived[0] - reported, arrived[0]
                if new:
                    tick(new)
            results = []
            for f in futures:
                try:
                    results.append(f.result())
                except RotorRigError:
                    raise
                except Exception as err:  # a worker that cannot import rotor_rig, a lost worker
                    raise ClusterError(f"a sweep task failed on the Dask cluster at {address}: "
                                       f"{type(err).__name__}: {one_line(err)}") from None
        finally:
            client.unsubscribe_topic(topic)
    return results, f"dask {address} ({n_threads} worker threads)"


def connect_cluster(address: str, connect_timeout_s: float) -> Any:
    """A `distributed.Client` of the scheduler at ``address`` that has at least one worker; `ClusterError`
    (one line) when it cannot be reached or has no worker within ``connect_timeout_s`` each."""
    from distributed import Client

    try:
        client = Client(address, timeout=connect_timeout_s)
    except (OSError, TimeoutError) as err:
        raise ClusterError(f"cannot connect to the Dask scheduler at {address}: {one_line(err)}") from None
    try:
        client.wait_for_workers(1, timeout=connect_timeout_s)
    except (OSError, TimeoutError):
        client.close()
        raise ClusterError(f"the Dask scheduler at {address} has no workers "
                           f"(waited {connect_timeout_s:g} s)") from None
    return client


def one_line(err: BaseException) -> str:
    """An exception's message on one line (its type's name if it has none)."""
    return " ".join(str(err).split()) or type(err).__name__


