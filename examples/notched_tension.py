"""Notched direct tension to complete separation: the fracture energy a bond model dissipates.

bt.notched_tension builds the double-edge-notched specimen (2.5 m x 1.0 m, t = 1 m,
notches 0.2 W from both sides at mid-height, so the ligament is L = 0.6 W = 1.5 m) as a
random packing of discs of mean radius r with baseline springs; the bottom band is
clamped, the top band held in x and theta. Here the top band is pulled along +y at a
constant velocity (ramped as the scene sets it) until the specimen has separated: after
the peak, the force averaged over 20 elastic-wave transits of the height is below 2 % of
the peak (or the opening reaches 60 w_f, w_f = 2 G_f / sigma_t).

What it measures (A_b: the area of the bonds broken during the run):
    D_frac / A_b            fracture energy the bonds dissipated per broken area (ledger)
    (W - U_end) / (L t)     work of fracture: boundary work less the elastic energy left,
                            per ligament area (the experimentalist's number; it also holds
                            the energy the damping takes from the snap)
With model='softening' (linear softening to w_f) D_frac / A_b is the input G_f (plus the
diffuse softening of bonds beside the crack, a few per cent at coarse resolution); with
model='brittle' (linear to sigma_t, then released) it is about sigma_t^2 r / E: set by
the resolution, not by G_f.

Run it (writes notched_tension.json and curve.csv under OUT, default
results/examples/notched_tension):

    .venv/bin/python examples/notched_tension.py [OUT]
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

import brittle as bt

NAME = "notched_tension"
LIGAMENT = bt.Specimen().ligament  # bt.notched_tension's default specimen
SAMPLES_PER_WF = 2000 / 12      # force samples per w_f of opening
WINDOW_TRANSITS = 20.0          # averaging window for "separated", in wave transits of the height
SEPARATED = 0.02                # ... below this fraction of the peak force
MAX_OPENING = 60.0              # run limit, in w_f


def material(gf: float = 50.0) -> bt.Material:
    """A concrete-like material: l_ch = E G_f / sigma_t^2 = 167 mm at G_f = 50 J/m^2."""
    return bt.Material(E=30e9, nu=0.2, rho=2500.0, tensile_strength=3e6, cohesion=9e6, friction_angle=30.0,
                       fracture_energy=gf)


def pull_to_separation(sim, top, velocity: float, wf: float):
    """Pull particles `top` along +y at `velocity` until separation (module docstring).
    Returns (opening [m], force [N per m of thickness] per sample, separated)."""
    sim.fix(top, dofs=("y",), velocity=velocity)
    every = max(1, int(wf / (velocity * sim.dt) / SAMPLES_PER_WF))
    height = float(np.ptp(sim.q0[1]))
    window = max(10, math.ceil(WINDOW_TRANSITS * height / sim.material.wave_speed / (every * sim.dt)))
    y0 = sim.q0[1, top].mean()
    opening, force = [], []
    while True:
        sim.run(every)
        opening.append(sim.q[1, top].mean() - y0)
        force.append(sim.fb_prev[1, top].sum() / sim.material.thickness)
        F = np.asarray(force)
        if F.size > window and np.argmax(F) < F.size - window and F[-window:].mean() < SEPARATED * F.max():
            return np.asarray(opening), F, True
        if opening[-1] >= MAX_OPENING * wf:
            return np.asarray(opening), F, False


def main(radius: float = 0.02, *, model: str = "softening", gf: float = 50.0, velocity: float = 0.003,
         seed: int = 1, out=None) -> dict:
    """One notched tension test with discs of mean radius `radius` [m] (80, 40, 20 mm
    give about 100, 400, 1650 discs) and bond `model` ('softening', 'brittle' or
    'correction'); top velocity [m/s]. Returns the fracture energies [J/m^2] and the run."""
    mat = material(gf)
    sim, top = bt.notched_tension(radius, model, material=mat, seed=seed)
    wf = 2.0 * gf / mat.tensile_strength
    opening, force, separated = pull_to_separation(sim, top, velocity, wf)
    e = sim.energy()
    broken = float(sim.breaks().area.sum())  # A_b: bonds broken in the run (the notch was cut before)
    lig = LIGAMENT * mat.thickness
    u_end = e["bond_energy"] + e["contact_energy"]
    res = {"model": model, "radius": radius, "particles": int(sim.n), "bonds": int(sim.bonds.n),
           "input_fracture_energy": gf, "separated": bool(separated), "opening": float(opening[-1]),
           "peak_force": float(force.max()), "breaks": int(sim.breaks().bond.size),
           "broken_over_ligament": broken / lig,
           "fracture_energy": e["fracture_dissipation"] / broken if broken else float("nan"),
           "work_of_fracture": (e["boundary_work"] - u_end) / lig,
           "brittle_bond_energy": mat.tensile_strength**2 * radius / mat.E,  # sigma_t^2 r / E
           "damping_share": e["damping_dissipation"] / e["boundary_work"],
           "ledger_residual": e["residual_fraction"]}
    if out is not None:
        out = Path(out)
        bt.write_json(out / "notched_tension.json", res)
        bt.write_csv(out / "curve.csv", {"opening_m": opening, "force_N_per_m": force})
    return res


if __name__ == "__main__":
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else f"results/examples/{NAME}")
    print(json.dumps(main(out=folder), indent=1))
    print(f"written under {folder}", file=sys.stderr)
