"""Run a scene declared in a TOML file: a specimen relaxed under its load between rigid platens.

The scene file (SCENE below, written to OUT/scene.toml; every value SI) declares a random
packing of discs in a 5 x 5 cm box, the material, rigid frictionless platens, a 1 MPa
pressure on the top platen ramped over 2000 steps, and the run: dynamic relaxation
(explicit steps with Cundall local damping) until the unbalanced-force ratio is below
`tol`. bt.scene_from_file checks it key by key (an unknown key, a wrong type or a value
out of its physical range is refused with the key and the range) and returns the Scene
and the [run] settings. The example builds and runs it, then solves the same scene
statically (one sparse solve) for comparison: the relaxed state is the static one.

Run it (writes scene.toml and scene_file.json under OUT, default
results/examples/scene_file):

    .venv/bin/python examples/scene_file.py [OUT]

The same file also runs through the command line: `brittle run OUT/scene.toml --out DIR`.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import brittle as bt

NAME = "scene_file"
SCENE = """\
# A specimen between rigid frictionless platens, relaxed under 1 MPa (SI units)
[packing]
generator = "random"
n = {particles}
width = 0.05
height = 0.05
radius = {radius}
std = {std}
seed = {seed}

[material]
E = 30e9
nu = 0.25
rho = 2500.0

[platens]
model = "rigid"

[interface]
kind = "frictionless"

[loading]
type = "pressure"
value = {pressure}
ramp_steps = 2000

[run]
mode = "relax"
tol = {tol}
local_damping = 0.7
"""


def write_scene(path, *, particles=2000, pressure=1e6, seed=1, tol=1e-6) -> Path:
    """SCENE with a mean radius that fills 80 % of the 5 x 5 cm box with `particles` discs."""
    radius = 0.9 * math.sqrt(0.05 * 0.05 / (math.pi * particles))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(SCENE.format(particles=particles, radius=f"{radius:.4e}", std=f"{0.15 * radius:.4e}",
                                 seed=seed, pressure=f"{pressure:g}", tol=f"{tol:g}"))
    return path


def main(particles: int = 2000, *, pressure: float = 1e6, seed: int = 1, tol: float = 1e-6, out=None) -> dict:
    """Write the scene file under `out` (default results/examples/scene_file), load it
    with bt.scene_from_file, run it as its [run] section says, and compare with the static
    solve of the same scene. Energies in J per m of thickness, forces in N/m."""
    out = Path(out if out is not None else f"results/examples/{NAME}")
    path = write_scene(out / "scene.toml", particles=particles, pressure=pressure, seed=seed, tol=tol)
    scene, settings = bt.scene_from_file(path)
    run = scene.build()
    if settings.get("mode", "static") != "relax":
        raise bt.InputError(f"{path}: this example runs [run] mode = \"relax\"")
    steps = run.relax(tol=settings.get("tol", 1e-5), local_damping=settings.get("local_damping", 0.7))
    e = run.energy()
    static = scene.build().solve_static()
    res = {"scene": str(path), "particles": int(run.dem.n), "bonds": int(run.dem.bonds.n), "steps": int(steps),
           "dt": run.dt, "unbalanced_force_ratio": float(run.unbalanced_force_ratio()),
           "energy_relaxed": e["bond_energy"] + e["interface_energy"],
           "energy_static": static["energy_dem"],
           "reaction_bottom": run.reaction_bottom(), "applied_force": static["applied_force"],
           "boundary_work": e["boundary_work"], "damping_dissipation": e["damping_dissipation"],
           "ledger_residual": e["residual_fraction"]}
    bt.write_json(out / "scene_file.json", res)
    return res


if __name__ == "__main__":
    print(json.dumps(main(out=sys.argv[1] if len(sys.argv) > 1 else None), indent=1))
