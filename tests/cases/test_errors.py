"""Failures a user can cause end in one line and a documented exit status, never a
traceback (which --debug shows); the output folder is checked before any work."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from brittle.cases import cli
from brittle.dem.simulation import SimulationError

BIN = Path(sys.executable).parent


def setup_file(tmp_path: Path) -> Path:
    f = tmp_path / "a_file"
    f.write_text("not a folder\n")
    return f


# (arguments with {tmp} for the test's folder, exit status, words the one line must hold)
CASES = [
    (["ucs", "--out", "{tmp}/a_file/sub"], 2, ["out=", "is a file, not a folder"]),
    (["reference", "--out", "{tmp}/a_file"], 2, ["out=", "is a file, not a folder"]),
    (["bench", "--particles", "1000", "--out", "{tmp}/a_file/x/y"], 2, ["is a file, not a folder"]),
    (["run", "{tmp}", "--out", "{tmp}/out"], 2, ["Is a directory"]),
    (["run", "{tmp}/missing.toml", "--out", "{tmp}/out"], 2, ["missing.toml"]),
    (["run", "{tmp}/latin1.toml", "--out", "{tmp}/out"], 2, ["UTF-8"]),
    (["gf", "--out", "{tmp}/gf"], 2, ["--experiment", "--synthetic-gf"]),
    (["ucs", "--seeds", "1", "2", "--scheduler", "tcp://127.0.0.1:9", "--out", "{tmp}/u"], 3, ["tcp://127.0.0.1:9"]),
    (["calibrate", "--elements", "5", "--out", "{tmp}/c"], 2, ["elements=5", "[200, "]),
    (["reference", "--elements", "5", "--out", "{tmp}/r"], 2, ["elements=5", "[200, "]),
    (["ucs", "--seed", "-1", "--particles", "300", "--out", "{tmp}/u"], 2, ["seed=-1", ">= 0"]),
    (["reference", "--E", "30", "--elements", "500", "--out", "{tmp}/r"], 2, ["E=30.0", "[1e+06, 1e+13] Pa"]),
    (["reference", "--pressure", "1e300", "--elements", "500", "--out", "{tmp}/r"], 2, ["pressure=1e+300"]),
    (["ucs", "--strain-rate", "1e6", "--particles", "300", "--out", "{tmp}/u"], 2,
     ["strain_rate=1e+06", "lower the strain rate"]),
    (["gf", "--synthetic-gf", "1e300", "--out", "{tmp}/g"], 2, ["synthetic_gf=1e+300", "J/m^2"]),
    (["bench", "--particles", "200000000", "--out", "{tmp}/b"], 2, ["particles=200000000 discs", "GB", "at most"]),
    (["gf", "--radius", "5", "--synthetic-gf", "60", "--out", "{tmp}/g"], 2,
     ["radius=5.0 m leaves 0 discs", "at most"]),
    (["ucs", "--workers", "0", "--particles", "300", "--out", "{tmp}/u"], 2, ["workers=0"]),
    (["run", "{tmp}/dense.toml", "--out", "{tmp}/d"], 2, ["cover 11.9 of the", "at most 1.5"]),
    (["run", "{tmp}/gap.toml", "--out", "{tmp}/g"], 2, ["gap=1.0 m is more than the discs' mean diameter"]),
    (["run", "{tmp}/static.toml", "--checkpoint-every", "2", "--out", "{tmp}/s"], 2,
     ["--checkpoint-every applies to [run] mode = \"dynamic\" only"]),
    (["run", "{tmp}/fast.toml", "--out", "{tmp}/f"], 2,
     ["prescribed velocity 1e+04 m/s", "lower the loading velocity"]),
    (["run", "{tmp}/viscous.toml", "--out", "{tmp}/v"], 4, ["viscous damping 1e+08 1/s", "> 2"]),
    (["run", "{tmp}/rigid_e.toml", "--out", "{tmp}/r"], 2, ["[platens] E, nu: not used by a rigid platen"]),
    (["run", "{tmp}/static_steps.toml", "--out", "{tmp}/s"], 2, ["[run] steps: not used by mode = 'static'"]),
    (["run", "{tmp}/outside.toml", "--out", "{tmp}/o"], 2, ["outside.csv: disc 1 at (x=0.05", "outside the box"]),
    (["run", "{tmp}/corrupt.toml", "--out", "{tmp}/c"], 2, ["corrupt.npz: not a packing .npz"]),
    (["run", "{tmp}/folder.toml", "--out", "{tmp}/f"], 2, ["packing file", "is a folder"]),
    (["gf", "--synthetic-gf", "60", "--trials", "50", "60", "--n-trials", "7", "--out", "{tmp}/g"], 2,
     ["n_trials=7 with trials=[50.0, 60.0]", "not used"]),
    (["gf", "--experiment", "{tmp}/a_file", "--experiment-seed", "3", "--out", "{tmp}/g"], 2,
     ["experiment_seed=3 applies to --synthetic-gf only"]),
    (["ucs", "--seed", "3", "--seeds", "1", "2", "--out", "{tmp}/u"], 2, ["seed=3 with seeds=[1, 2]"]),
    (["size-objectivity", "--radii", "0.0005", "--out", "{tmp}/s"], 2, ["radii: 0.0005 mm: radius=5e-07 m", "GB"]),
    (["size-objectivity", "--damping", "2", "--out", "{tmp}/s"], 2, ["damping=2.0", "[0, 1)"]),
    (["ucs", "--platens", "steel", "--platen-friction", "-1", "--out", "{tmp}/u"], 2, ["platen_friction=-1.0"]),
    (["ucs", "--confinement", "-1e6", "--out", "{tmp}/u"], 2, ["confinement=-1000000.0 must be >= 0"]),
    (["envelope", "--particles", "5", "--out", "{tmp}/e"], 2, ["particles=5", ">= 50"]),
    (["ucs", "--seeds", "1", "2", "--local-damping", "1", "--out", "{tmp}/u"], 2, ["local_damping=1.0", "[0, 1)"]),
    (["run", "{tmp}/tensile.toml", "--out", "{tmp}/t"], 2,
     ["loading=Pressure(-1e+06) pulls the platen off", "interface='frictionless'", "'bonded'"]),
    (["run", "{tmp}/undamped.toml", "--out", "{tmp}/r"], 2, ["[run] local_damping = 0 with mode = 'relax'", "never"]),
    (["run", "{tmp}/static_contacts.toml", "--out", "{tmp}/s"], 2, ["[run] contacts: not used by mode = 'static'"]),
    (["run", "{tmp}/friction.toml", "--out", "{tmp}/f"], 2,
     ["[interface] friction: not used by kind = 'frictionless'"]),
    (["run", "{tmp}/no_platens.toml", "--out", "{tmp}/n"], 2, ["[interface] kind: not used with [platens] model"]),
    (["run", "{tmp}/suffix.toml", "--out", "{tmp}/s"], 2, ["[packing] file = 'pk'", "suffix=''"]),
    (["run", "{tmp}/static.toml", "--out", "{tmp}/dynamic_run"], 2, ["holds energy.csv, vtk of an earlier dynamic"]),
    (["ucs", "--records", "1", "--out", "{tmp}/u"], 2, ["records=1", ">= 20"]),
    (["ucs", "--strain-limit", "1e-5", "--out", "{tmp}/u"], 2, ["strain_limit=1e-05 ends within the load ramp"]),
    (["ucs", "--safety", "1e-300", "--out", "{tmp}/u"], 2, ["safety=1e-300", "[0.001, 1]"]),
    (["ucs", "--strain-rate", "1e-6", "--particles", "300", "--out", "{tmp}/u"], 2,
     ["strain_rate=1e-06 1/s: its load ramp_time=50 s needs", "more than the 1e+09 allowed"]),
    (["ucs", "--confinement", "2", "--out", "{tmp}/u"], 2, ["confinement=2 Pa is below 1000 Pa", "MPa meant as Pa"]),
    (["ucs", "--platens", "steel", "--platen-friction", "20", "--out", "{tmp}/u"], 2, ["platen_friction=20.0", "10]"]),
    (["ucs", "--out", ""], 2, ["out='': an output folder is required"]),
    (["envelope", "--confinements", "0", "2", "--out", "{tmp}/e"], 2, ["confinements: 2 Pa: confinement=2 Pa"]),
    (["size-objectivity", "--radii", "1", "1", "--out", "{tmp}/s"], 2, ["radii=[1.0, 1.0]: 1.0 is given twice"]),
    (["size-objectivity", "--models", "brittle", "brittle", "--out", "{tmp}/s"], 2, ["models=", "given twice"]),
    (["study", "--parts", "ucs,ucs", "--out", "{tmp}/s"], 2, ["parts=['ucs', 'ucs']: 'ucs' is given twice"]),
    (["gf", "--synthetic-gf", "60", "--trials", "40", "60", "--out", "{tmp}/g"], 2,
     ["trials=[40.0, 60.0] (--fit quadratic): 2 distinct", "at least 3"]),
    (["gf", "--synthetic-gf", "60", "--copies", "100000", "--out", "{tmp}/g"], 2, ["copies=100000 of"]),
    (["gf", "--experiment", "{tmp}/flat.csv", "--out", "{tmp}/g"], 2, ["flat.csv line 5", "never softens"]),
    (["reference", "--elements", "2000", "--height", "1e-3", "--out", "{tmp}/r"], 2,
     ["elements=2000 in the 0.1 x 0.001 m specimen", "allowed: at least"]),
    (["ucs-report", "{tmp}/damaged"], 2, ["ucs.json: not JSON"]),
    (["ucs-report", "{tmp}/dynamic_run"], 2, ["ucs.json: missing"]),
]

# a small scene in TOML's inline tables: 300 discs between rigid platens
PACKING = 'packing = {generator = "random", n = 300, width = 0.02, height = 0.02, radius = 0.55e-3, seed = 2}'


def scenes(tmp_path: Path) -> None:
    """A static scene, one driven too fast and one damped too hard (both dynamic, with
    records before the blow-up)."""
    dynamic = 'mode = "dynamic", steps = 2000, record_every = {every}'
    for name, loading, run in (("static", 'type = "pressure", value = 1e6', 'mode = "static"'),
                               ("fast", 'type = "velocity", value = -1e4', dynamic.format(every=50)),
                               ("viscous", 'type = "pressure", value = 1e6',
                                dynamic.format(every=2) + ", viscous_damping = 1e8"),
                               ("gap", 'type = "pressure", value = 1e6', 'mode = "static"}\nbonds = {gap = 1.0'),
                               ("dense", 'type = "pressure", value = 1e6', 'mode = "static"'),
                               ("static_steps", 'type = "pressure", value = 1e6', 'mode = "static", steps = 10'),
                               ("rigid_e", 'type = "pressure", value = 1e6', 'mode = "static"'),
                               ("tensile", 'type = "pressure", value = -1e6', 'mode = "static"'),
                               ("undamped", 'type = "pressure", value = 1e6', 'mode = "relax", local_damping = 0.0'),
                               ("static_contacts", 'type = "pressure", value = 1e6',
                                'mode = "static", contacts = true'),
                               ("friction", 'type = "pressure", value = 1e6',
                                'mode = "static"}\ninterface = {kind = "frictionless", friction = 0.3')):
        packing = PACKING.replace("n = 300", "n = 5000") if name == "dense" else PACKING
        platens = '{model = "rigid", E = 2e11, nu = 0.3}' if name == "rigid_e" else '{model = "rigid"}'
        (tmp_path / f"{name}.toml").write_text(f'{packing}\nmaterial = {{E = 30e9}}\nplatens = {platens}\n'
                                               f"loading = {{{loading}}}\nrun = {{{run}}}\n")
    (tmp_path / "outside.csv").write_text("# width=0.01 height=0.01\nx,y,r\n0.005,0.005,0.001\n0.05,0.005,0.001\n")
    (tmp_path / "corrupt.npz").write_bytes(b"PK\x03\x04 cut short")
    (tmp_path / "folder.npz").mkdir()
    for name in ("outside.csv", "corrupt.npz", "folder.npz"):
        (tmp_path / f"{name.split('.')[0]}.toml").write_text(f'packing = {{file = "{name}"}}\n')
    (tmp_path / "suffix.toml").write_text('packing = {file = "pk"}\n')
    (tmp_path / "no_platens.toml").write_text(f'{PACKING}\nplatens = {{model = "none"}}\ninterface = {{kind = '
                                              '"frictional"}\n')
    (tmp_path / "flat.csv").write_text("".join(f"{k * 1e-6},{1000.0 + k}\n" for k in range(5)))  # still rising
    for folder, files in (("dynamic_run", ("energy.csv", "vtk/run_id")), ("damaged", ("ucs.json",))):
        for f in files:
            (tmp_path / folder / f).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / folder / f).write_text("")


@pytest.mark.parametrize("argv, status, words", CASES, ids=[" ".join(c[0][:2]) for c in CASES])
def test_a_failure_is_one_line_and_its_status(argv, status, words, tmp_path, capsys):
    setup_file(tmp_path)
    scenes(tmp_path)
    (tmp_path / "latin1.toml").write_bytes("[packing]\nfile = \"caf\xe9.csv\"\n".encode("latin-1"))
    args = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert cli.main(args) == status
    err = capsys.readouterr().err
    line = err.strip().splitlines()[-1]  # after any progress bar: one line, no traceback
    assert line.startswith(f"brittle {args[0]}: error: ") and "Traceback" not in err, err
    for w in words:
        assert w in line


def test_a_stopped_run_keeps_its_records_marked_as_stopped(tmp_path, capsys):
    scenes(tmp_path)
    out = tmp_path / "v"
    assert cli.main(["run", str(tmp_path / "viscous.toml"), "--out", str(out)]) == 4
    rec = json.loads((out / "run.json").read_text())
    assert rec["stopped"].startswith("unstable at step") and rec["steps"] > 0
    rows = (out / "energy.csv").read_text().splitlines()
    assert rows[0].startswith("step,time,") and len(rows) >= 2  # the records before the blow-up


def test_the_output_folder_is_checked_before_any_work(tmp_path, monkeypatch, capsys):
    """A command whose --out is unusable never starts its computation."""
    import brittle.cases.calibrate as calibrate

    started = []
    monkeypatch.setattr(calibrate, "run_study", lambda *a, **k: started.append(1))
    f = setup_file(tmp_path)
    assert cli.main(["calibrate", "--out", str(f / "cal")]) == 2
    assert not started and "is a file" in capsys.readouterr().err


@pytest.mark.parametrize("exc, status", [(SimulationError("unstable at step 7"), 4), (RuntimeError("a bug"), 1),
                                         (OSError(28, "No space left on device", "out/x.csv"), 5),
                                         (KeyboardInterrupt(), 130)])
def test_every_kind_of_failure_has_its_status_and_debug_shows_the_traceback(exc, status, tmp_path, monkeypatch,
                                                                          capsys):
    import brittle.cases.reference as reference

    def fail(args):
        raise exc

    monkeypatch.setattr(reference, "run", fail)
    argv = ["reference", "--out", str(tmp_path / "r")]
    assert cli.main(argv) == status
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("brittle reference: error: ")
    with pytest.raises(type(exc)):
        cli.main([*argv, "--debug"])


@pytest.mark.parametrize("sig, status, said", [(signal.SIGINT, 130, "interrupted"),
                                               (signal.SIGTERM, 143, "stopped by SIGTERM")], ids=["int", "term"])
def test_ctrl_c_or_sigterm_ends_a_run_with_its_status_and_no_traceback(sig, status, said, tmp_path):
    proc = subprocess.Popen([str(BIN / "brittle"), "ucs", "--particles", "2000", "--out", str(tmp_path / "u")],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(4.0)
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == status
    assert said in err and "Traceback" not in err


@pytest.mark.parametrize("stop, status", [(SimulationError("unstable at step 99: kinetic energy blew up"), 4),
                                          (KeyboardInterrupt(), 130)], ids=["unstable", "ctrl-c"])
def test_a_stopped_uniaxial_run_keeps_its_curve_marked_as_stopped(stop, status, tmp_path, monkeypatch, capsys):
    from brittle.coupling.scene import CoupledRun

    calls = []
    plain = CoupledRun.energy

    def stopping(self):  # the ledger is read once a record: the run stops at the tenth
        calls.append(1)
        if len(calls) == 10:
            raise stop
        return plain(self)

    monkeypatch.setattr(CoupledRun, "energy", stopping)
    out = tmp_path / "u"
    assert cli.main(["ucs", "--particles", "300", "--records", "100", "--out", str(out)]) == status
    rec = json.loads((out / "ucs.json").read_text())
    assert rec["stopped"] == (str(stop) if status == 4 else "interrupted") and rec["records"] > 0
    rows = (out / "ucs_series.csv").read_text().splitlines()
    assert rows[0].startswith("step,time,strain,") and len(rows) == 1 + rec["records"]


def test_a_warning_is_one_line_and_listed_in_the_json(tmp_path, capsys):
    """Input that runs but is suspect: one line on stderr as it comes, and in --json."""
    scene = tmp_path / "squeezed.toml"
    scene.write_text(PACKING.replace("n = 300", "n = 600").replace("radius = 0.55e-3", "radius = 0.5e-3")
                     + '\nplatens = {model = "rigid"}\nrun = {mode = "static"}\n')
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "s"), "--json"]) == 0
    out, err = capsys.readouterr()
    (line,) = [w for w in err.splitlines() if "warning" in w]
    assert line.startswith("brittle run: warning: random_packing: 600 discs at area fraction 1.18 overlap by up to")
    assert json.loads(out.strip().splitlines()[-1])["warnings"] == [line.split("warning: ", 1)[1]]
