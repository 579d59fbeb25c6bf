"""Energy-ledger residuals of the extreme scenes of tests/coupling/test_extremes.py and
tests/dem/test_dem_two_particle.py, printed as numbers (the tests only assert bounds).

- granular collapse (every bond broken, 90 grains under gravity in a box), frictionless
  and frictional (30 deg), at dt = 0.8, 0.4, 0.2 dt_crit: max |residual| / boundary work;
- oblique impact of two unbonded discs: friction booked against the kinetic energy lost,
  and the energy the frictionless impact creates (the compression-only normal spring);
- 'fe-static' platens, 200 discs, 1 MPa ramped over 1000 steps and sudden.

Usage: .venv/bin/python bench/bench_ledger.py
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path[:0] = [str(Path(__file__).resolve().parents[1] / "tests" / d) for d in ("coupling", "dem")]

import test_dem_two_particle as two  # noqa: E402
import test_extremes as ext  # noqa: E402

from brittle.coupling.platens import PlatenSpec  # noqa: E402
from brittle.coupling.scene import Pressure, calibration_scene  # noqa: E402


def main():
    print("| scene | friction | dt / dt_crit | max abs residual / W | friction / W |")
    print("|---|---|---|---|---|")
    for phi in (0.0, 30.0):
        for safety in (0.8, 0.4, 0.2):
            _, sim, rec, _ = ext.granular_collapse(phi, safety=safety)
            rf = ext.residual_fraction(rec)
            w = rec["boundary_work"][-1]
            print(f"| granular collapse | {phi:g} deg | {safety:g} | {np.max(np.abs(rf)):.2e} | "
                  f"{rec['friction_dissipation'][-1] / w:.3f} |")
    print()
    print("| oblique impact | dt / dt_crit | friction / KE0 | KE lost / KE0 | created without friction / KE0 | "
          "friction - lost - created |")
    print("|---|---|---|---|---|---|")
    for phi in (10.0, 30.0):
        for safety in (0.8, 0.2):
            ke0, e0, _ = two.oblique_impact(0.0, safety)
            created = (e0["kinetic_energy"] - ke0) / ke0
            ke0, e, _ = two.oblique_impact(phi, safety)
            fric, lost = e["friction_dissipation"] / ke0, 1.0 - e["kinetic_energy"] / ke0
            print(f"| {phi:g} deg | {safety:g} | {fric:.4f} | {lost:.4f} | {created:+.4f} | "
                  f"{fric - lost - created:+.1e} |")
    print()
    print("| fe-static platens | ramp steps | max abs residual / W | platen damping / W |")
    print("|---|---|---|---|")
    pack = ext.condition1(200)
    for ramp in (1000, 1):
        run = calibration_scene(pack, platens=PlatenSpec(model="fe-static"),
                                loading=Pressure(1e6, ramp_steps=ramp)).build()
        rec = run.run(3000, record_every=500)
        w = rec["boundary_work"][-1]
        print(f"| 200 discs, 1 MPa | {ramp} | {np.max(np.abs(rec['residual_fraction'])):.1e} | "
              f"{rec['damping_dissipation'][-1] / w:.3f} |")


if __name__ == "__main__":
    main()
