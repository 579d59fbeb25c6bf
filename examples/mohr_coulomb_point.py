"""One point of the Mohr-Coulomb envelope: a uniaxial and a confined (biaxial) test, and the fit.

The uniaxial specimen of examples/uniaxial_compression.py (bt.run_ucs) is loaded twice:
unconfined, and with a lateral pressure sigma_3 on both side faces (a biaxial test; the
pressure ramps up with the axial loading). Each run gives its peak axial stress sigma_1.
The straight line through the two peaks, sigma_1 = sigma_c + N sigma_3
(bt.mohr_coulomb_fit, compression positive), is the assembly's Mohr-Coulomb envelope:
sin(phi) = (N - 1)/(N + 1), c = sigma_c / (2 sqrt N), and the shear band it predicts
lies at 45 + phi/2 to the minor stress. Give more confinements for more points of the
envelope (the fit is then least squares, with standard errors).

Run it (writes mohr_coulomb.json under OUT, default results/examples/mohr_coulomb_point):

    .venv/bin/python examples/mohr_coulomb_point.py [OUT]
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import brittle as bt

NAME = "mohr_coulomb_point"
MATERIAL = bt.Material(E=30e9, nu=0.22, rho=2500.0, tensile_strength=3e6, cohesion=3e6, friction_angle=30.0)


def main(particles: int = 3000, *, confinements=(0.0, 4e6), strain_rate: float = 0.2, seed: int = 1,
         material: bt.Material = MATERIAL, out=None, progress: bool = False) -> dict:
    """A biaxial test of `particles` discs at each lateral pressure in `confinements` [Pa]
    (at least two different ones; 0 is the uniaxial test) and the Mohr-Coulomb fit of
    their peaks. Returns the peaks [Pa] and the envelope (friction angle [deg], cohesion
    [Pa], band angle [deg])."""
    runs = [bt.run_ucs(particles=particles, strain_rate=strain_rate, seed=seed, material=material,
                       confinement=s3, progress=progress) for s3 in confinements]
    sigma3 = [float(s3) for s3 in confinements]
    sigma1 = [r["peak_stress"] for r in runs]
    fit = bt.mohr_coulomb_fit(sigma3, sigma1)
    res = {"particles": runs[0]["particles"], "strain_rate": strain_rate, "sigma3": sigma3, "sigma1": sigma1,
           "band_angle_at_p1_deg": [r["band_angle_deg"] for r in runs],
           "friction_angle_deg": fit["friction_angle_deg"], "cohesion": fit["cohesion"],
           "uniaxial_strength": fit["sigma_c"], "N": fit["N"], "band_angle_deg": fit["band_angle_deg"],
           "bond_friction_angle_deg": material.friction_angle, "bond_cohesion": material.cohesion,
           "wall_time": sum(r["wall_time"] for r in runs)}
    if out is not None:
        bt.write_json(Path(out) / "mohr_coulomb.json", res)
    return res


if __name__ == "__main__":
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else f"results/examples/{NAME}")
    print(json.dumps(main(out=folder, progress=True), indent=1))
    print(f"written under {folder}", file=sys.stderr)
