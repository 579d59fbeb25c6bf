"""A small uniaxial compression test of a bonded-disc specimen, loaded through its peak.

The paper's specimen shape (H = 2 W) and disc sizes (radii 0.228-0.422 mm), scaled to
`particles` discs (bt.ucs_pack); E = 30 GPa, nu = 0.22, sigma_t = c = 3 MPa, phi = 30 deg.
Bond springs are calibrated on the specimen itself by strain-energy equivalence
(alpha = U_dem / U_closed-form at 1 MPa between rigid frictionless platens). The top
discs are driven down at a constant strain rate (frictionless ends: bottom discs held
in y only, top discs free in x) through the peak into the softening, until a crack cuts
the specimen (report point P1) and the stress has fallen below half the peak.
bt.run_ucs does all of it and returns the macro results: peak stress, elastic moduli
fitted between 10 and 50 % of the peak, fracture degree and crack angle at P1, the
energy ledger.

Run it (writes ucs.json, the stress-strain series, breaks, figures and VTK frames under
OUT, default results/examples/uniaxial_compression):

    .venv/bin/python examples/uniaxial_compression.py [OUT]
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import brittle as bt

NAME = "uniaxial_compression"
MATERIAL = bt.Material(E=30e9, nu=0.22, rho=2500.0, tensile_strength=3e6, cohesion=3e6, friction_angle=30.0)
KEYS = ("particles", "bonds", "alpha", "peak_stress", "strain_at_peak", "plane_strain_modulus", "youngs_modulus",
        "poisson_ratio", "report_strain", "report_stress", "fracture_degree", "fracture_degree_at_peak",
        "band_angle_deg", "mohr_coulomb_angle_deg", "energy_residual", "wall_time")


def main(particles: int = 4000, *, strain_rate: float = 0.1, seed: int = 1, material: bt.Material = MATERIAL,
         out=None, progress: bool = False) -> dict:
    """One uniaxial test of `particles` discs at `strain_rate` [1/s] (0.025 /s is
    quasi-static for the paper's 13 097 discs; faster runs raise the peak by a few
    per cent). Returns the key numbers (SI: Pa, strains, degrees)."""
    r = bt.run_ucs(particles=particles, strain_rate=strain_rate, seed=seed, material=material, out=out,
                   progress=progress)
    return {k: r[k] for k in KEYS}


if __name__ == "__main__":
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else f"results/examples/{NAME}")
    print(json.dumps(main(out=folder, progress=True), indent=1))
    print(f"written under {folder}", file=sys.stderr)
