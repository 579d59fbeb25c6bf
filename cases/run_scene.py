"""`brittle run SCENE.toml`: build the scene a file declares and run it.

[run] mode = static (one sparse solve), relax (dynamic relaxation to tol) or dynamic
(steps explicit steps, the ledger recorded every record_every steps, VTK frames,
checkpoints every --checkpoint-every records and at the end, --resume from one). A
checkpoint C.npz has its history beside it (C.json: the ledger rows and VTK frames so
far), so that a resumed run's energy.csv and .pvd carry on from the whole run.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

from brittle import checks
from brittle.atomic import write_json
from brittle.cases.contract import command
from brittle.coupling.output import VtkSeries, write_csv
from brittle.coupling.scene_file import scene_from_file


def add_parser(sub):
    p = command(sub, "run", run, help="run a scene file (TOML)", description=__doc__.splitlines()[0])
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--checkpoint-every", type=int, default=0, help="dynamic: records between checkpoints")
    p.add_argument("--resume", help="dynamic: continue from this checkpoint (.npz)")


def _plain(d):
    return {k: v for k, v in d.items() if not isinstance(v, np.ndarray)}


def _checkpoint(sim, path: Path, rows, series):
    sim.save_checkpoint(path)
    write_json(path.with_suffix(".json"), {"rows": rows, "frames": series.frames})


def _history(path: Path, step: int, series) -> list:
    """The ledger rows up to `step` and the VTK frames of the run a checkpoint continues."""
    side = path.with_suffix(".json")
    if not side.exists():
        print(f"run: no {side.name} beside the checkpoint: energy.csv and the .pvd start at the resume",
              file=sys.stderr)
        return []
    with open(side) as f:
        h = json.load(f)
    rows = [r for r in h["rows"] if r["step"] <= step]
    series.frames = {k: [tuple(x) for x in v][:len(rows)] for k, v in h["frames"].items()}
    return rows


def run(args) -> dict:
    every_ck = checks.positive_int("checkpoint_every", args.checkpoint_every, minimum=0)
    scene, cfg = scene_from_file(args.scene)
    out = Path(args.out)
    sim = scene.build()
    mode = cfg.get("mode", "static")
    res = {"scene": str(args.scene), "mode": mode, "particles": sim.dem.n, "bonds": sim.dem.bonds.n,
           "dt": sim.dt, "dt_crit": sim.dt_crit}
    if mode == "static":
        res.update(_plain(sim.solve_static()))
    elif mode == "relax":
        res["steps"] = sim.relax(tol=cfg.get("tol", 1e-5), local_damping=cfg.get("local_damping", 0.7))
        res.update(sim.energy())
    else:
        series = VtkSeries(out / "vtk")
        rows, k = [], 0
        if args.resume:
            sim.load_checkpoint(args.resume)
            rows = _history(Path(args.resume), sim.dem.step_count, series)
        steps, every = cfg.get("steps", 10_000), cfg.get("record_every", 1000)
        with tqdm(total=steps, initial=min(sim.dem.step_count, steps), desc="run", unit="step", file=sys.stderr,
                  mininterval=2.0) as bar:
            while sim.dem.step_count < steps:
                n = min(every, steps - sim.dem.step_count)
                sim.run(n)
                bar.update(n)
                rows.append({"step": sim.dem.step_count, "time": sim.dem.time, **sim.energy()})
                series.write(sim)
                k += 1
                if every_ck and k % every_ck == 0:
                    _checkpoint(sim, out / "checkpoint.npz", rows, series)
        if every_ck:
            _checkpoint(sim, out / "checkpoint.npz", rows, series)
        if rows:
            keys = ["step", "time", *sim.energy()]  # the ledger's order (a resumed history is key-sorted)
            write_csv(out / "energy.csv", {key: [r[key] for r in rows] for key in keys})
        res.update(sim.energy(), steps=sim.dem.step_count, breaks=int(sim.dem.ev_count[0]))
    write_json(out / "run.json", res)
    return res
