"""The one sweep runner: independent runs in this process, in local processes, or on a
dask.distributed cluster.

`executor(workers, scheduler)` yields a concurrent.futures executor: one worker thread
in this process for workers == 1 (any callable, no pickling), a ProcessPoolExecutor of
`workers` spawned processes with one BLAS/OpenMP/Numba thread each, or, with
`scheduler` (an address such as tcp://host:8786), the executor of a dask Client (the
`dist` extra; dask is imported only then). `run_tasks` submits fn(item) for every item,
heaviest first, and returns the results in the items' order; `sweep` does both.

A task that raises comes back as a `Failed` record (its item, the exception's type and
message) where the caller keeps going past failures (on_error="keep"), or is raised
here (on_error="raise", the default): an InputError stays an InputError (bad input,
exit status 2 on the command line), anything else becomes a SweepError naming the item.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from dataclasses import dataclass

from tqdm import tqdm

from brittle import checks

SINGLE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
ON_ERROR = ("raise", "keep")


def default_workers() -> int:
    """The cores this process may use: the default of every command's --workers."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


class SweepError(RuntimeError):
    """A run of a sweep failed for a reason other than bad input."""


@dataclass(frozen=True)
class Failed:
    """The outcome of a task that raised: its item, the exception's type name and message."""

    item: object
    kind: str
    message: str

    def __str__(self) -> str:
        return f"{self.kind}: {self.message}"


@contextlib.contextmanager
def _single_threaded_children():
    """One BLAS/OpenMP/Numba thread per spawned worker (set while the pool starts): the
    workers are the parallelism (OpenBLAS threads busy-wait, and workers x threads >
    cores stalls SuperLU's dgemv for minutes)."""
    saved = {v: os.environ.get(v) for v in SINGLE_THREAD}
    os.environ.update(dict.fromkeys(SINGLE_THREAD, "1"))
    try:
        yield
    finally:
        for v, old in saved.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old


@contextlib.contextmanager
def executor(workers: int = 1, scheduler: str | None = None):
    """Yield a concurrent.futures executor (module docstring); closed on exit."""
    if scheduler is None:
        workers = checks.positive_int("workers", workers)
        if workers == 1:
            with ThreadPoolExecutor(1) as ex:
                yield ex
            return
        # spawn, not fork: a forked child inherits the parent's OpenBLAS/gmsh threads and
        # locks and can hang in its first BLAS call or mesh
        with _single_threaded_children(), ProcessPoolExecutor(
                workers, mp_context=multiprocessing.get_context("spawn")) as ex:
            yield ex
        return
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover - the dist extra is installed in CI
        raise checks.InputError(f"scheduler={scheduler!r} needs dask.distributed: "
                                "pip install 'brittle[dist]'") from None
    client = Client(scheduler)
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()


def run_tasks(ex, fn, items, *, weights=None, desc="runs", on_error="raise") -> list:
    """fn(item) for every item on executor `ex`, heaviest first (by `weights`), results in
    the items' order; failures as the module docstring says. Progress: tqdm on stderr."""
    checks.choice("on_error", on_error, ON_ERROR)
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
            out[k] = fut.result() if exc is None else Failed(items[k], type(exc).__name__, str(exc))
            bar.update(1)
    if on_error == "raise":
        for r in out:
            if isinstance(r, Failed):
                if r.kind == "InputError":  # bad input stays bad input (a clean exit 2)
                    raise checks.InputError(f"{desc}: {r.message}")
                raise SweepError(f"{desc}: the run for {r.item!r} failed: {r}")
    return out


def sweep(fn, items, workers: int = 1, *, scheduler: str | None = None, weights=None, desc: str = "runs",
          on_error: str = "raise") -> list:
    """run_tasks on a fresh executor(workers, scheduler): [fn(x) for x in items]."""
    with executor(workers, scheduler) as ex:
        return run_tasks(ex, fn, items, weights=weights, desc=desc, on_error=on_error)
