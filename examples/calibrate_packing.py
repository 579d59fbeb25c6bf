"""Calibrate a packing's bond stiffness by strain-energy equivalence (paper Eq. 2-4).

A random packing of discs (a 10 x 10 cm specimen, t = 1 m) is pressed by 1 MPa between
FE steel platens with a frictionless interface (bt.calibration_scene). One static solve
gives the DEM strain energy U_dem (bonds and interface springs); the FE reference
continuum of the same specimen between the same platens (bt.solve_reference) gives
U_fem, which for a frictionless specimen is the closed form p^2 (1 - nu^2) W H t / (2E)
(plane strain, uniform stress). The factor alpha = U_dem / U_fem then scales every bond
spring (Scene(calibration=alpha)), and a second static solve shows the calibrated
packing storing the continuum's energy.

Run it (writes calibration.json under OUT, default results/examples/calibrate_packing):

    .venv/bin/python examples/calibrate_packing.py [OUT]
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import brittle as bt

NAME = "calibrate_packing"


def main(particles: int = 6000, *, width: float = 0.1, height: float = 0.1, pressure: float = 1e6,
         E: float = 30e9, nu: float = 0.3, seed: int = 1, elements: int = 20_000, out=None) -> dict:
    """Calibrate one packing of `particles` discs in a width x height box (mean radius
    sqrt(W H / (pi N)), the README's 0.728 mm for 6000 discs in 10 x 10 cm: the discs'
    area is the box's, and the packing relaxes their overlaps); `elements`: FE triangles
    of the reference specimen. Returns the energies [J per m of thickness] and alpha."""
    material = bt.Material(E=E, nu=nu, rho=2500.0)
    radius = math.sqrt(width * height / (math.pi * particles))  # mean radius for the box
    pack = bt.random_packing(particles, width, height, radius=radius, seed=seed)
    H = pack.extent[3] - pack.extent[1]

    # 1. DEM: baseline springs, steel platens, frictionless interface, pressure on top
    run = bt.calibration_scene(pack, material=material, loading=bt.Pressure(pressure)).build()
    base = run.solve_static()
    # 2. FE reference continuum of the same specimen and platens
    ref = bt.solve_reference(width=pack.width, height=H, pressure=pressure, E=E, nu=nu,
                             thickness=material.thickness, interface="frictionless", elements=elements)
    alpha = base["energy_dem"] / ref.energy_specimen
    # 3. the calibrated packing: every bond spring times alpha
    cal = bt.calibration_scene(pack, material=material, loading=bt.Pressure(pressure),
                               calibration=alpha).build().solve_static()
    res = {
        "particles": int(pack.n), "bonds": int(run.dem.bonds.n),
        "coordination": float(run.dem.bonds.coordination(pack.n)), "radius": radius,
        "width": float(pack.width), "height": float(H),
        "energy_dem": base["energy_dem"], "energy_bonds": base["energy_bonds"],
        "energy_interface": base["energy_interface"], "energy_fem": ref.energy_specimen,
        "energy_closed_form": ref.analytic, "alpha": alpha,
        "energy_dem_calibrated": cal["energy_dem"],
        "calibrated_over_fem": cal["energy_dem"] / ref.energy_specimen,
        "reaction_bottom": base["reaction_bottom"], "applied_force": base["applied_force"],
        "fe_elements": int(ref.summary()["specimen_elements"]),
    }
    if out is not None:
        bt.write_json(Path(out) / "calibration.json", res)
    return res


if __name__ == "__main__":
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else f"results/examples/{NAME}")
    print(json.dumps(main(out=folder), indent=1))
    print(f"written under {folder}", file=sys.stderr)
