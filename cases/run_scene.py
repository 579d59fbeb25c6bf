"""`brittle run SCENE.toml`: build the scene a file declares and run it.

[run] mode = static (one sparse solve), relax (dynamic relaxation to tol) or dynamic
(steps explicit steps, the ledger recorded every record_every steps, VTK frames,
checkpoints every --checkpoint-every records and --resume from one).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

from brittle.atomic import write_json
from coupling.output import VtkSeries, write_csv
from coupling.scene_file import scene_from_file


def add_parser(sub):
    p = sub.add_parser("run", help="run a scene file (TOML)", description=__doc__.splitlines()[0])
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--out", default="results/run")
    p.add_argument("--checkpoint-every", type=int, default=0, help="dynamic: records between checkpoints")
    p.add_argument("--resume", help="dynamic: continue from this checkpoint (.npz)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def _plain(d):
    return {k: v for k, v in d.items() if not isinstance(v, np.ndarray)}


def run(args) -> dict:
    scene, cfg = scene_from_file(args.scene)
    out = Path(args.out)
    sim = scene.build()
    mode = cfg.get("mode", "static")
    res = {"scene": str(args.scene), "mode": mode, "particles": sim.dem.n, "bonds": sim.dem.bonds.n,
           "dt": sim.dt, "dt_crit": sim.dt_crit}
    if mode == "static":
        res.update(_plain(sim.solve_static()))
    elif mode == "relax":
        res["steps"] = sim.relax(tol=cfg.get("tol", 1e-5))
        res.update(sim.energy())
    else:
        if args.resume:
            sim.load_checkpoint(args.resume)
        steps, every = cfg.get("steps", 10_000), cfg.get("record_every", 1000)
        series = VtkSeries(out / "vtk")
        rows, k = [], 0
        with tqdm(total=steps, initial=min(sim.dem.step_count, steps), desc="run", unit="step", file=sys.stderr,
                  mininterval=2.0) as bar:
            while sim.dem.step_count < steps:
                n = min(every, steps - sim.dem.step_count)
                sim.run(n)
                bar.update(n)
                rows.append({"step": sim.dem.step_count, "time": sim.dem.time, **sim.energy()})
                series.write(sim)
                k += 1
                if args.checkpoint_every and k % args.checkpoint_every == 0:
                    sim.save_checkpoint(out / "checkpoint.npz")
        if rows:
            write_csv(out / "energy.csv", {key: [r[key] for r in rows] for key in rows[0]})
        res.update(sim.energy(), steps=sim.dem.step_count, breaks=int(sim.dem.ev_count[0]))
    write_json(out / "run.json", res)
    return res
