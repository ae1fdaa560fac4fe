"""Where the flights of a sweep run: local processes (default), a Dask LocalCluster, or a Dask scheduler.

Every executor takes the same FlightContext and task dicts and hands each finished flight's result to
`on_result` in the parent as soon as it arrives, which stores it; nothing is kept only in memory. The
scheduling, and the retry of a dead Dask worker's flights, are the executor's own (no scheduler is written
here). Ctrl-C cancels what has not started, stops the workers and re-raises KeyboardInterrupt.

`engine` is what flies a task: "fmi" (one flight, harness.run.run_flight through the FMUs) or "batched" (a
task {"batch": [flight tasks]} flown as lanes of one harness.batch.run_batch call, harness.sweep.batched). A
task of either kind goes to one worker process, which returns one result or a list of them.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
from collections.abc import Callable
from typing import Any

from harness.sweep.flight import FlightContext, failed_row, fly

ENGINES = ("fmi", "batched")
OnResult = Callable[[dict[str, Any]], None]
OnProgress = Callable[[float], None]
POLL_S = 0.5  # how often the parent reads the batches' progress

_CONTEXT: FlightContext | None = None
_PROGRESS = None  # in a local worker: the pool's shared array, one fraction flown per task slot


def cpu_count() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def check_engine(engine: str) -> None:
    if engine not in ENGINES:
        raise ValueError(f"unknown engine '{engine}'; choose one of {', '.join(ENGINES)}")


def fly_task(
    ctx: FlightContext, task: dict[str, Any], progress: Callable[[float], None] | None = None
) -> list[dict[str, Any]]:
    """The results of one task: a flight through the FMUs, or a batch of flights as lanes (progress: called
    with the fraction of the batch flown, as it flies)."""
    if "batch" in task:
        from harness.sweep.batched import fly_batch

        return fly_batch(ctx, task["batch"], progress)
    return [fly(ctx, task)]


def failed_results(ctx: FlightContext, task: dict[str, Any], message: str) -> list[dict[str, Any]]:
    """An error row for every flight of a task that produced nothing."""
    flights = task["batch"] if "batch" in task else [task]
    return [{"row": failed_row(ctx, f["flight_id"], message), "trajectory": None} for f in flights]


def task_key(task: dict[str, Any]) -> str:
    first = task["batch"][0] if "batch" in task else task
    return f"cfsim-{'batch' if 'batch' in task else 'flight'}-{first['flight_id']}"


def _init_local(ctx: FlightContext, progress=None) -> None:  # noqa: ANN001 - a multiprocessing Array
    global _CONTEXT, _PROGRESS
    _CONTEXT, _PROGRESS = ctx, progress
    # Ctrl-C reaches the whole process group; only the parent acts on it, and it stops the workers itself.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _fly_local(task: dict[str, Any], slot: int) -> list[dict[str, Any]]:
    shared = _PROGRESS

    def report(fraction: float) -> None:
        shared[slot] = fraction

    return fly_task(_CONTEXT, task, report if shared is not None else None)


def _stop(pool) -> None:
    # The executor has no public way to stop a running task; its worker processes are ours to end (taken
    # before shutdown, which forgets them).
    workers = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in workers:
        proc.terminate()


def _fly_on_pool(
    ctx: FlightContext,
    tasks: list[dict[str, Any]],
    on_result: OnResult,
    jobs: int,
    on_progress: OnProgress | None = None,
):
    """Fly tasks with at most `jobs` in flight, so that when a worker dies the flights it may have been flying
    are known: return (those flights, the ones not started) then, or ([], []) when all are done.
    on_progress(flights): how many flights the batches in flight have flown (0 through the FMUs), every
    POLL_S."""
    from collections import deque
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    spawn = mp.get_context("spawn")
    batched = on_progress is not None and any("batch" in t for t in tasks)
    shared = spawn.Array("d", len(tasks), lock=False) if batched else None
    pool = ProcessPoolExecutor(jobs, mp_context=spawn, initializer=_init_local, initargs=(ctx, shared))
    queue, running = deque(enumerate(tasks)), {}
    try:
        while queue or running:
            while queue and len(running) < jobs:
                slot, task = queue.popleft()
                running[pool.submit(_fly_local, task, slot)] = (slot, task)
            polled = on_progress is not None
            done, _ = wait(running, timeout=POLL_S if polled else None, return_when=FIRST_COMPLETED)
            finished = [(fut, running.pop(fut)[1]) for fut in done]
            if polled:  # before the finished flights are counted, so that none is counted twice; through
                # the FMUs nothing is counted in flight, but the call keeps the progress line alive
                on_progress(
                    sum(shared[slot] * len(t["batch"]) for slot, t in running.values()) if batched else 0.0
                )
            broken = []
            for fut, task in finished:
                try:
                    results = fut.result()
                except BrokenProcessPool:
                    broken.append(task)
                    continue
                for result in results:
                    on_result(result)
            if broken:
                _stop(pool)
                return [*broken, *(t for _, t in running.values())], [t for _, t in queue]
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown()
    return [], []


def run_local(
    ctx: FlightContext,
    tasks: list[dict[str, Any]],
    on_result: OnResult,
    jobs: int | None,
    on_progress: OnProgress | None = None,
) -> None:
    """One process per core (or `jobs`), each a fresh interpreter (spawn: no FMU state through fork).
    on_progress(flights): the flights the running batches have flown so far (batched engine), every POLL_S.

    A worker that dies (a crash inside an FMU, the OOM killer) breaks the pool and every task in flight with
    it: those are flown again one at a time, so the one that kills its worker alone becomes error rows (one
    per flight) and the others their own rows; the rest of the sweep goes on in a new pool.
    """
    jobs = max(1, min(jobs or cpu_count(), len(tasks)))
    todo = list(tasks)
    while todo:
        suspects, todo = _fly_on_pool(ctx, todo, on_result, jobs, on_progress)
        for task in suspects:
            if _fly_on_pool(ctx, [task], on_result, 1)[0]:
                message = "the worker process died while flying this flight (also when flown alone)"
                for result in failed_results(ctx, task, message):
                    on_result(result)


def run_dask(
    ctx: FlightContext,
    tasks: list[dict[str, Any]],
    on_result: OnResult,
    *,
    local_workers: int | None = None,
    scheduler: str | None = None,
) -> None:
    """On a Dask cluster: an existing one (`scheduler`, tcp://HOST:PORT) or a LocalCluster of N processes.

    The context (FMU bytes included) is scattered to every worker once; a worker that dies has its flights
    rescheduled by Dask. A flight Dask gives up on (KilledWorker after its allowed failures) is a row too.
    """
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=local_workers or cpu_count(), threads_per_worker=1, processes=True,
            dashboard_address=None, silence_logs=logging.ERROR,
        )  # fmt: skip
    client = Client(cluster if cluster is not None else scheduler)
    futures = []
    try:
        ctx_future = client.scatter(ctx, broadcast=True, hash=False)
        futures = [client.submit(fly_task, ctx_future, t, key=task_key(t)) for t in tasks]
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        for fut in as_completed(futures):
            try:
                results = fut.result()
            except Exception as exc:  # whatever Dask raises for this task ends only its flights
                results = failed_results(ctx, by_key[fut.key], f"{type(exc).__name__}: {exc}")
            for result in results:
                on_result(result)
            fut.release()
    finally:
        if futures:
            client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()
