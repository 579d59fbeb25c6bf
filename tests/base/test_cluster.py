"""Sweeps on a real dask cluster: a `dask scheduler` and two `dask worker` processes on
127.0.0.1, driven through the `brittle` command line; the same JSON as a local run, a
worker killed mid-sweep, the scheduler gone (exit 3 naming it, the finished runs kept
and not run again), an unreachable address. Every process is shut down by its pid."""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("dask.distributed")

BIN = Path(sys.executable).parent
SWEEP = ["ucs", "--seeds", "1", "2", "3", "4", "--particles", "300", "--strain-rate", "0.4", "--records", "50"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(args, cwd, **kw) -> subprocess.Popen:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    return subprocess.Popen(args, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **kw)


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    proc.communicate()


class Cluster:
    def __init__(self, where: Path, workers: int = 2):
        from dask.distributed import Client

        self.address = f"tcp://127.0.0.1:{free_port()}"
        port = self.address.rsplit(":", 1)[1]
        self.scheduler = start([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", port,
                                "--no-dashboard"], where)
        self.workers = [start([str(BIN / "dask"), "worker", self.address, "--nworkers", "1", "--nthreads", "1",
                               "--no-dashboard", "--memory-limit", "0"], where) for _ in range(workers)]
        with Client(self.address, timeout="60s") as c:
            c.wait_for_workers(workers, timeout=120)

    def close(self):
        for p in [*self.workers, self.scheduler]:
            stop(p)


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(tmp_path)
    yield c
    c.close()


def brittle(args, cwd, timeout=600) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / "brittle"), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def results(stdout: str) -> dict:
    """The ensemble's JSON less what depends on where and when it ran."""
    res = json.loads(stdout.strip().splitlines()[-1])
    for key in ("wall_time",):
        res.pop(key)
    for row in res["rows"]:
        row.pop("wall_time")
    return res


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> dict:
    where = tmp_path_factory.mktemp("local")
    done = brittle([*SWEEP, "--workers", "1", "--out", str(where / "out"), "--json"], where)
    assert done.returncode == 0, done.stderr
    return results(done.stdout)


def test_a_cluster_sweep_gives_the_local_results(cluster, local, tmp_path):
    done = brittle([*SWEEP, "--scheduler", cluster.address, "--out", str(tmp_path / "out"), "--json"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert results(done.stdout) == local


def wait_for_runs(store: Path, n: int, proc: subprocess.Popen, limit: float = 300.0) -> None:
    t0 = time.monotonic()
    while len(list(store.glob("*.pkl"))) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < limit, "no run finished"
        time.sleep(0.2)


def test_a_worker_killed_mid_sweep_changes_nothing(cluster, local, tmp_path):
    out = tmp_path / "out"
    proc = start([str(BIN / "brittle"), *SWEEP, "--scheduler", cluster.address, "--out", str(out), "--json"], tmp_path)
    wait_for_runs(out / "runs", 1, proc)
    os.killpg(cluster.workers[0].pid, signal.SIGKILL)  # its task runs again on the other worker
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr
    assert results(stdout) == local


def test_the_scheduler_gone_stops_the_sweep_and_the_runs_done_are_kept(cluster, local, tmp_path):
    out = tmp_path / "out"
    proc = start([str(BIN / "brittle"), *SWEEP, "--scheduler", cluster.address, "--out", str(out), "--json"], tmp_path)
    wait_for_runs(out / "runs", 1, proc)
    os.killpg(cluster.scheduler.pid, signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 3, stderr
    assert cluster.address in stderr and "Traceback" not in stderr
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.pkl")}
    assert kept
    # the same sweep again (here on local processes): the finished runs are not run again
    again = brittle([*SWEEP, "--workers", "2", "--out", str(out), "--json"], tmp_path)
    assert again.returncode == 0, again.stderr
    assert results(again.stdout) == local
    assert all((out / "runs" / name).stat().st_mtime_ns == t for name, t in kept.items())


def test_an_unreachable_scheduler_is_named(tmp_path):
    address = f"tcp://127.0.0.1:{free_port()}"
    done = brittle([*SWEEP, "--scheduler", address, "--out", str(tmp_path / "out")], tmp_path, timeout=120)
    assert done.returncode == 3
    assert address in done.stderr and "Traceback" not in done.stderr
