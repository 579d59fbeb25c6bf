"""Executors for calibration sweeps: local processes, or a dask.distributed cluster.

Both are concurrent.futures executors, so a sweep is written once: `executor()` gives
a ProcessPoolExecutor(workers) of spawned processes, one BLAS thread each, by default,
or the executor of a dask Client connected to `scheduler` (an address such as
tcp://host:8786, or a LocalCluster's) when given; dask is imported only then (the
`dist` extra; its workers' threads are the cluster's business). Tasks must be
module-level functions of picklable arguments.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed

from tqdm import tqdm

from brittle import checks

SINGLE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


@contextlib.contextmanager
def executor(workers: int = 2, scheduler: str | None = None):
    """Yield a concurrent.futures executor (module docstring); closed on exit."""
    if scheduler is None:
        # spawn, not fork: a forked child inherits the parent's OpenBLAS/gmsh threads and
        # locks and can hang in its first BLAS call or mesh. One BLAS/OpenMP/Numba thread
        # per worker: the workers are the parallelism (OpenBLAS threads busy-wait, and
        # workers x threads > cores stalls SuperLU's dgemv for minutes).
        workers = checks.positive_int("workers", workers)
        saved = {v: os.environ.get(v) for v in SINGLE_THREAD}
        os.environ.update(dict.fromkeys(SINGLE_THREAD, "1"))
        try:
            with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as ex:
                yield ex
        finally:
            for v, old in saved.items():
                if old is None:
                    os.environ.pop(v, None)
                else:
                    os.environ[v] = old
        return
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover - the dist extra is installed in CI
        raise checks.InputError(f"scheduler={scheduler!r} needs dask.distributed: pip install 'brittle[dist]'") from None
    client = Client(scheduler)
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()


def run_tasks(ex, fn, items, *, weights=None, desc="runs") -> list:
    """fn(item) for every item on `ex`, heaviest first (by `weights`), results in the
    items' order; a task that raised gives {"error": "<Type>: <message>"}. Progress: tqdm
    on stderr."""
    items = list(items)
    if not items:
        raise checks.InputError(f"{desc}: nothing to run (empty sweep)")
    order = sorted(range(len(items)), key=lambda k: -(weights[k] if weights is not None else 0))
    futures = {ex.submit(fn, items[k]): k for k in order}
    out = [None] * len(items)
    with tqdm(total=len(items), desc=desc, file=sys.stderr, leave=False) as bar:
        for fut in as_completed(futures):
            k = futures[fut]
            exc = fut.exception()
            out[k] = {"error": f"{type(exc).__name__}: {exc}"} if exc is not None else fut.result()
            bar.update(1)
    return out
