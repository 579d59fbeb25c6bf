"""The one sweep runner: independent runs in this process, in local processes, or on a
dask.distributed cluster.

`executor(workers, scheduler)` yields a concurrent.futures executor: the tasks in turn
in this process for workers == 1 (any callable, no pickling), a ProcessPoolExecutor of
`workers` spawned processes with one BLAS/OpenMP/Numba thread each, or, with
`scheduler` (an address such as tcp://host:8786), the executor of a dask Client (the
`dist` extra; dask is imported only then). `run_tasks` submits fn(item) for every item,
heaviest first, and returns the results in the items' order; `sweep` does both.

A task that raises comes back as a `Failed` record (its item, the exception's type and
message) where the caller keeps going past failures (on_error="keep"), or is raised
here (on_error="raise", the default): an InputError stays an InputError (bad input,
exit status 2 on the command line), anything else becomes a SweepError naming the item.

With `store` (a folder), every finished run's result is written there as it arrives
(atomically, under a digest of the task's function and item), and a task whose result
is already there is not run again: a sweep cut short (Ctrl-C, a lost scheduler, a
killed machine) resumes where it stopped when the same command is repeated. Results do
not depend on where or in which order the tasks ran: each task carries its inputs
(seeds included) and is returned in the items' order.
"""
from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import pickle
import sys
from concurrent.futures import CancelledError, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from tqdm import tqdm

from brittle import checks
from brittle.atomic import atomic_path
from brittle.digest import code_digest, digest

SINGLE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
THREADS_ENV = "BRITTLE_THREADS"  # the blocks of a run's threaded step (brittle.dem.simulation.default_threads)
# settings in this process's environment that fix a run's result: every task carries them
# (a cluster's workers do not share this environment) and a stored result is theirs only
CARRIED_ENV = (THREADS_ENV,)
CONNECT_TIMEOUT = "10s"  # to reach a dask scheduler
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
            yield InlineExecutor()
            return
        # spawn, not fork: a forked child inherits the parent's OpenBLAS/gmsh threads and
        # locks and can hang in its first BLAS call or mesh
        with _single_threaded_children():
            ex = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
        try:
            yield ex
        except BaseException:  # Ctrl-C or a failure: do not wait for the queued runs
            ex.shutdown(wait=False, cancel_futures=True)
            raise
        ex.shutdown()
        return
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover - the dist extra is installed in CI
        raise checks.InputError(f"scheduler={scheduler!r} needs dask.distributed: "
                                "pip install 'brittle[dist]'") from None
    # a lost scheduler is reported once, by SweepError, not by the tracebacks dask logs
    logs = [logging.getLogger(n) for n in ["distributed", "tornado", "asyncio", *logging.root.manager.loggerDict]
            if n.startswith(("distributed", "tornado", "asyncio"))]
    levels = [log.level for log in logs]
    for log in logs:
        log.setLevel(logging.CRITICAL)
    try:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, ValueError, TypeError) as exc:  # unreachable, or not an address
            raise SweepError(f"scheduler={scheduler!r}: cannot reach a dask scheduler there ({exc})") from None
        try:
            yield SchedulerExecutor(client, scheduler)
        finally:
            client.close()
    finally:
        for log, level in zip(logs, levels):
            log.setLevel(level)


class InlineExecutor:
    """One worker: each task runs in this process when it is submitted (any callable, no
    pickling; Ctrl-C stops at once)."""

    def submit(self, fn, *args) -> Future:
        fut = Future()
        try:
            fut.set_result(fn(*args))
        except Exception as exc:  # a failed run is an outcome; Ctrl-C is not
            fut.set_exception(exc)
        return fut


class SchedulerExecutor:
    """A dask Client's executor that knows its scheduler's address, so that a lost
    scheduler is reported by name."""

    def __init__(self, client, address: str):
        self._executor = client.get_executor(pure=False)
        self.address = address

    def submit(self, fn, *args):
        try:
            return self._executor.submit(fn, *args)
        except Exception as exc:  # the client lost its scheduler
            raise SweepError(f"scheduler {self.address}: {type(exc).__name__}: {exc}") from None


def _digest(fn, item) -> str:
    """The name under which a task's result is stored: a digest of the code, the task's
    function and its item, by value (brittle.digest)."""
    return digest((code_digest(), fn, item))[:32]


def _stored(store, key):
    path = store / f"{key}.pkl"
    if not path.exists():
        return None
    with open(path, "rb") as f:
        return (pickle.load(f),)


def _store(store, key, result) -> None:
    with atomic_path(store / f"{key}.pkl") as tmp:
        with open(tmp, "wb") as f:
            pickle.dump(result, f, protocol=4)


def run_tasks(ex, fn, items, *, weights=None, desc="runs", on_error="raise", store=None) -> list:
    """fn(item) for every item on executor `ex`, heaviest first (by `weights`), results in
    the items' order; failures and `store` as the module docstring says. Progress: tqdm
    on stderr."""
    checks.choice("on_error", on_error, ON_ERROR)
    items = list(items)
    if not items:
        raise checks.InputError(f"{desc}: nothing to run (empty sweep)")
    out = [None] * len(items)
    keys = [None] * len(items)
    env = {k: os.environ[k] for k in CARRIED_ENV if k in os.environ}
    if store is not None:
        store = Path(store)
        store.mkdir(parents=True, exist_ok=True)
        keys = [_digest(fn, {"item": item, "env": env}) for item in items]
        for k, key in enumerate(keys):
            hit = _stored(store, key)
            if hit is not None:
                out[k] = hit[0]
    todo = [k for k in range(len(items)) if keys[k] is None or out[k] is None]
    order = sorted(todo, key=lambda k: -(weights[k] if weights is not None else 0))
    with tqdm(total=len(items), initial=len(items) - len(todo), desc=desc, file=sys.stderr, leave=False) as bar:
        for k, fut in _outcomes(ex, partial(_with_env, env, fn), items, order):
            exc = CancelledError() if fut.cancelled() else fut.exception()
            if exc is None:
                out[k] = fut.result()
                if store is not None:
                    _store(store, keys[k], out[k])
            elif isinstance(ex, SchedulerExecutor) and _lost(exc):
                done = sum(r is not None for r in out)
                kept = (f"; {done} of {len(items)} runs finished, kept in {store}: the same command resumes from "
                        "them" if store else "")
                why = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                raise SweepError(f"{desc}: scheduler {ex.address} is gone ({why}){kept}")
            else:
                out[k] = Failed(items[k], type(exc).__name__, str(exc))
            bar.update(1)
    if on_error == "raise":
        for r in out:
            if isinstance(r, Failed):
                if r.kind == "InputError":  # bad input stays bad input (a clean exit 2)
                    raise checks.InputError(f"{desc}: {r.message}")
                raise SweepError(f"{desc}: the run for {r.item!r} failed: {r}")
    return out


def _with_env(env: dict, fn, item):
    """fn(item) with the carried settings `env` in the environment (CARRIED_ENV)."""
    os.environ.update(env)
    return fn(item)


def _outcomes(ex, fn, items, order):
    """(index, finished future) of every task: in turn on an InlineExecutor (each stored as
    it finishes), else submitted at once and taken as they complete."""
    if isinstance(ex, InlineExecutor):
        for k in order:
            yield k, ex.submit(fn, items[k])
        return
    futures = {ex.submit(fn, items[k]): k for k in order}
    for fut in as_completed(futures):
        yield futures[fut], fut


def _lost(exc) -> bool:
    """Did a task fail because the cluster went away (not because its run raised)?"""
    return isinstance(exc, CancelledError) or type(exc).__name__ in ("CommClosedError", "FutureCancelledError")


def sweep(fn, items, workers: int = 1, *, scheduler: str | None = None, weights=None, desc: str = "runs",
          on_error: str = "raise", store=None) -> list:
    """run_tasks on a fresh executor(workers, scheduler): [fn(x) for x in items]."""
    with executor(workers, scheduler) as ex:
        return run_tasks(ex, fn, items, weights=weights, desc=desc, on_error=on_error, store=store)
