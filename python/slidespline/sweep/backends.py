"""Where a sweep's runs execute: a local process pool, or a Dask distributed cluster.

Both take the same tasks and yield the same rows (:func:`slidespline.sweep.runner.run_one`),
in the order runs finish; the caller puts them back in plan order, so the table does not depend
on the backend or on the number of workers.

``local``  a :class:`concurrent.futures.ProcessPoolExecutor` (``spawn`` start method: the same on
           Linux, macOS and Windows, and no engine state forked into the workers). The scene text
           is given to each worker once, by the pool's initializer. A worker that dies (killed,
           out of memory) breaks the pool: the runs it left unfinished are run again one at a
           time in a fresh pool, so a run that kills its worker again is the one recorded as
           ``status = "lost"``, and the others complete.
``dask``   a ``distributed.Client``: on the scheduler at ``address`` (``tcp://host:8786``: the
           same command on a cluster), or on a ``LocalCluster`` of ``workers`` processes (one
           thread each) started for this sweep. The scene text is scattered to the workers
           once; a task whose workers die repeatedly (Dask's ``KilledWorker``) is a ``lost``
           row. The workers need slidespline (the same version) installed; they share no files
           with the client: the record of a run comes back with its row.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

from .runner import run_one

__all__ = ["BACKENDS", "execute"]

BACKENDS = ("local", "dask")

_TEXT = None  # the scene text in a local worker process (set by the pool's initializer)


def _init(text: str) -> None:
    global _TEXT
    _TEXT = text


def _local_task(task: dict) -> dict:
    return run_one(task, _TEXT)


def lost_row(task: dict, why: str) -> dict:
    """The row of a run whose worker died: resume runs it again."""
    return {
        "run_id": task["run_id"],
        "status": "lost",
        "diverged": False,
        "error": f"worker lost: {why}",
    }


def execute(
    tasks: list[dict], text: str, backend: str = "local", *, address=None, workers=None, client=None
) -> Iterator[dict]:
    """Yield the row of every task (in the order they finish)."""
    if not tasks:
        return
    if backend == "local":
        yield from _local(tasks, text, workers)
    elif backend == "dask":
        yield from _dask(tasks, text, address, workers, client)
    else:
        from .params import SweepError

        raise SweepError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")


def _pool(workers: int, text: str):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(
        max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_init, initargs=(text,)
    )


def _local(tasks, text, workers, fn=_local_task) -> Iterator[dict]:
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    n = max(1, min(int(workers or os.cpu_count() or 1), len(tasks)))
    unfinished = []
    pool = _pool(n, text)
    try:
        futures = {pool.submit(fn, t): t for t in tasks}
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except BrokenProcessPool:
                unfinished.append(futures[fut])
                continue
            yield row
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    # the pool broke: rerun the runs it left one at a time in a one-process pool, so the run
    # in flight when it breaks again is the one that kills it (a new pool after each)
    pool = None
    try:
        for task in unfinished:
            pool = pool or _pool(1, text)
            try:
                yield pool.submit(fn, task).result()
            except BrokenProcessPool as e:
                pool.shutdown(wait=True)
                pool = None
                yield lost_row(task, f"the worker process died ({e})")
    finally:
        if pool is not None:
            pool.shutdown(wait=True)


def _dask(tasks, text, address, workers, client) -> Iterator[dict]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        from .params import SweepError

        raise SweepError(
            "backend 'dask' needs dask.distributed: pip install 'slidespline[cluster]'"
        ) from None
    cluster = None
    own = client is None
    if client is None:
        if address:
            client = Client(address, timeout="30s")
        else:
            n = max(1, min(int(workers or os.cpu_count() or 1), len(tasks)))
            cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
            )
            client = Client(cluster)
    try:
        text_future = client.scatter(text, broadcast=True, hash=False)
        futures = client.map(run_one, tasks, text=text_future, pure=False)
        by_key = {f.key: t for f, t in zip(futures, tasks)}
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception as e:  # KilledWorker, a lost connection
                row = lost_row(by_key[fut.key], f"{type(e).__name__}: {e}")
            fut.release()
            yield row
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
