"""Calibration sweeps through executors: a dask LocalCluster, empty sweeps, the CLI."""
import json
import math

import numpy as np
import pytest
from scipy.stats import linregress

from brittle.calibration.conditions import HELDOUT, PackingSpec
from brittle.calibration.energy import ReferenceCache
from brittle.calibration.study import Options, run_study
from brittle.cases import cli
from brittle.checks import InputError
from brittle.dem.packing import radius_for_area_fraction
from brittle.sweep import executor, run_tasks

W = 0.1


def tiny_specs():
    """Five small packings over two conditions (N-bar 4.6 ... 5.4) and one held-out."""
    specs = [PackingSpec(1, f"n={n}", n, radius=radius_for_area_fraction(n, W, W)) for n in (200, 320)]
    specs += [PackingSpec(2, f"n={n}", n, radius=0.0032) for n in (260, 300, 340)]
    return specs + [PackingSpec(HELDOUT, "n=250-s5", 250, radius=radius_for_area_fraction(250, W, W), seed=5)]


def test_sweep_on_a_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        with executor(scheduler=cluster.scheduler_address) as ex:
            study = run_study(tiny_specs(), ex, ReferenceCache(tmp_path),
                              Options(elements=1500, two_parameter_nu=None, relax_runs=1))
    assert not study["failed"]
    runs = study["runs"]
    assert len(runs) == 6 and sum(r["heldout"] for r in runs) == 1
    law = study["laws"]["all"]
    assert law["runs"] == 5 and law["paper"]["b"] < 0 and 0 < law["paper"]["r2"]
    # the paper's law is a straight line in log-log: another regression of the fit runs
    fit = [r for r in runs if not r["heldout"]]
    ref = linregress(np.log([r["coordination"] for r in fit]), np.log([r["U_dem"] for r in fit]))
    assert law["paper"]["b"] == pytest.approx(ref.slope, rel=1e-9)
    assert law["paper"]["a"] == pytest.approx(math.exp(ref.intercept), rel=1e-9)
    assert law["paper"]["r2_log"] == pytest.approx(ref.rvalue**2, rel=1e-9)
    # FE reference between frictionless platens: the uniform plane-strain state,
    # U = p^2 (1 - nu^2) W H t / (2 E) with p = 1 MPa, nu = 0.3, E = 30 GPa, t = 1 m (to 1e-4)
    u_closed = 1e6**2 * (1 - 0.3**2) * W * W / (2 * 30e9)
    for r in runs:
        assert r["reaction_error"] < 1e-9  # each static solve in equilibrium: bottom reaction = load
        assert r["U_affine"] <= r["U_bonds"]  # the best affine field bounds the bond energy from below
        assert r["U_fem"] == pytest.approx(u_closed, rel=1e-4)
        assert r["alpha"] == pytest.approx(r["U_dem"] / u_closed, rel=1e-4)
        assert abs(r["error_extended"]) < abs(r["error_uncorrected"]) + 0.02
    assert abs(study["relax"][0]["difference"]) < 1e-3  # DR reaches the static energy


def test_empty_sweeps_are_refused(tmp_path):
    with executor(1) as ex:
        with pytest.raises(InputError, match="empty sweep"):
            run_tasks(ex, len, [])
        with pytest.raises(InputError, match="no packing of a condition"):
            run_study([tiny_specs()[-1]], ex, ReferenceCache(tmp_path))
    with pytest.raises(InputError, match="workers=0"):
        with executor(0):
            pass


@pytest.mark.parametrize("bad", ["0", "6", "x", ""])
def test_cli_refuses_bad_conditions(bad, capsys):
    assert cli.main(["calibrate", "--conditions", bad, "--json"]) == 2
    err = capsys.readouterr().err
    assert "conditions=" in err and "allowed" in err


def test_cli_writes_outputs(tmp_path, monkeypatch, printed_json):
    """The CLI path (CSV, figures, JSON line) on the tiny sweep."""
    import brittle.cases.calibrate as calibrate

    monkeypatch.setattr(calibrate, "sweep_specs", lambda conditions, heldout=True: tiny_specs())
    out = tmp_path / "cal"
    rc = cli.main(["calibrate", "--conditions", "1,2", "--workers", "1", "--elements", "1500",
                   "--two-parameter-nu", "0", "--out", str(out), "--json"])
    assert rc == 0
    res = printed_json()
    for key in ("runs", "fit_a", "fit_b", "fit_r2", "rival_r2", "alpha_a", "alpha_b", "coordination_at_alpha_1",
                "max_error_uncorrected", "max_error_corrected", "max_error_heldout", "wall_time"):
        assert key in res
    assert res["runs"] == 5 and res["heldout_runs"] == 1
    lines = (out / "runs.csv").read_text().splitlines()
    assert len(lines) == 7 and lines[0].startswith("key,condition,label")
    for name in ("energy_vs_coordination", "alpha_vs_coordination", "errors"):
        assert (out / f"{name}.png").stat().st_size > 1000
    assert json.loads((out / "study.json").read_text())["laws"]["all"]["runs"] == 5


def test_store_keys_are_by_value(tmp_path):
    """The same task gives the same key in another process and after a pickle round trip
    (the identity of its objects, a numpy integer for an int do not count); another item,
    another function or another lambda of the same file give another key."""
    import pickle
    import subprocess
    import sys

    import numpy as np

    from brittle.dem.packing import random_packing
    from brittle.lab.ensembles import _ucs_case
    from brittle.sweep import _digest

    item = {"seed": 3, "replica": 0, "safety": 0.8, "strain_rate": 0.025, "particles": 300}
    here = _digest(_ucs_case, item)
    code = ("from brittle.lab.ensembles import _ucs_case; from brittle.sweep import _digest; "
            f"print(_digest(_ucs_case, {item!r}))")
    there = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert there == here
    assert _digest(_ucs_case, dict(item, seed=np.int64(3))) == here
    assert _digest(_ucs_case, dict(item, seed=4)) != here
    assert _digest(len, item) != here
    pack = random_packing(60, 0.01, 0.01, radius=5e-4, seed=1)
    assert _digest(len, pack) == _digest(len, pickle.loads(pickle.dumps(pack)))
    assert _digest(lambda x: x, 1) != _digest(lambda x: x * 2, 1)


def test_a_stored_sweep_resumes_and_ctrl_c_stops_at_once(tmp_path):
    """With a store, a repeated sweep runs only what is missing; on one worker Ctrl-C stops
    the sweep at once, the runs finished before it kept."""
    from brittle.sweep import sweep

    calls = []

    def run(x):
        calls.append(x)
        if x == "stop":
            raise KeyboardInterrupt
        return x * 2

    store = tmp_path / "runs"
    with pytest.raises(KeyboardInterrupt):
        sweep(run, [1, "stop", 3], store=store)
    assert calls == [1, "stop"] and len(list(store.glob("*.pkl"))) == 1
    calls.clear()
    assert sweep(run, [1, 3], store=store) == [2, 6]
    assert calls == [3]  # 1 came from the store
    calls.clear()
    assert sweep(run, [1, 3], store=store) == [2, 6] and calls == []
