"""`brittle bench --trade`: the speed-accuracy trade, measured.

Each fidelity preset, and each knob alone changed from the `accurate` setting, is run
on two reduced cases and compared with the `accurate` run:
- uniaxial compression of a 3000-disc specimen (lab.compression): peak stress, strain at
  peak, D at P1 and the band angle;
- the calibration energy of one condition-1 packing between steel platens
  (coupling.scene): U_dem by dynamic relaxation or the static solve, against the
  accurate static solve with FE platens.
Knobs: dt safety factor, loading (strain) rate, relaxation tolerance, particle count,
neighbour skin, platen model, ledger (record) interval.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from brittle.atomic import save_figure, write_json, write_text
from brittle.coupling.platens import PlatenSpec
from brittle.coupling.scene import Pressure, calibration_scene
from brittle.dem import indices
from brittle.dem.packing import random_packing
from brittle.lab.compression import run_ucs

UCS_BASE = {"particles": 3000, "strain_rate": 0.05, "safety": 0.5, "skin_factor": 0.1, "records": 960}
PRESETS = {"fast": {"strain_rate": 0.4, "safety": 0.8, "records": 120, "skin_factor": 0.3},
           "balanced": {"strain_rate": 0.1, "safety": 0.8, "records": 240},
           "accurate": {}}
KNOBS = {"safety": [0.8, 0.95], "strain_rate": [0.1, 0.4], "particles": [1500, 6000],
         "skin_factor": [0.3, 0.02], "records": [120]}
CAL_BASE = {"model": "fe-static", "tol": None}  # None: the static solve
CAL_KNOBS = {"tol": [1e-4, 1e-5, 1e-6], "model": ["rigid"]}


def _ucs(cfg):
    from brittle.lab.specimens import UCS_RMAX, UCS_RMIN
    skin = cfg["skin_factor"] * 0.5 * (UCS_RMIN + UCS_RMAX)
    t0 = time.perf_counter()
    r = run_ucs(particles=cfg["particles"], strain_rate=cfg["strain_rate"], safety=cfg["safety"], skin=skin,
                records=cfg["records"], progress=False)
    return {"wall_time": time.perf_counter() - t0, "peak_stress": r["peak_stress"],
            "strain_at_peak": r["strain_at_peak"], "fracture_degree": r["fracture_degree"],
            "band_angle_deg": r["band_angle_deg"], "energy_residual": r["energy_residual"]}


def _calibration(cfg, pack):
    t0 = time.perf_counter()
    # relaxation needs platens with mass: fe-static platens are relaxed as fe-dynamic ones
    # (the row's "platens" says which ran)
    spec = PlatenSpec(model=cfg["model"] if cfg["model"] != "fe-static" or cfg["tol"] is None else "fe-dynamic")
    run = calibration_scene(pack, platens=spec, loading=Pressure(1e6, 0 if cfg["tol"] is None else 2000)).build()
    if cfg["tol"] is None:
        u = run.solve_static()["energy_dem"]
    else:
        run.relax(tol=cfg["tol"])
        e = run.energy()
        u = e["bond_energy"] + e["interface_energy"]
    return {"wall_time": time.perf_counter() - t0, "energy_dem": u, "platens": spec.model}


def _rel(a, b):
    """|a/b - 1|; None where either is missing or the reference is 0 (no relative error)."""
    return None if a is None or b is None or b == 0 else abs(a / b - 1.0)


def _angle(a, b):
    return None if a is None or b is None else indices.axis_distance(a, b)


def trade(out) -> dict:
    out = Path(out)
    rows = []
    ref = None
    cases = [("preset", "accurate", {})] + [("preset", k, v) for k, v in PRESETS.items() if k != "accurate"]
    cases += [(knob, value, {knob: value}) for knob, values in KNOBS.items() for value in values]
    for kind, label, change in cases:
        cfg = {**UCS_BASE, **change}
        print(f"[trade] ucs {kind}={label}", file=sys.stderr, flush=True)
        res = _ucs(cfg)
        ref = ref or res
        rows.append({"case": "ucs", "knob": kind, "value": label, **res,
                     "error_peak_stress": _rel(res["peak_stress"], ref["peak_stress"]),
                     "error_strain_at_peak": _rel(res["strain_at_peak"], ref["strain_at_peak"]),
                     "error_fracture_degree": _rel(res["fracture_degree"], ref["fracture_degree"]),
                     "error_band_angle_deg": _angle(res["band_angle_deg"], ref["band_angle_deg"])})
    n = 3000
    pack = random_packing(n, 0.1, 0.1, radius=0.1 / math.sqrt(n * math.pi), seed=1)
    cref = None
    for knob, values in [("static", [None])] + list(CAL_KNOBS.items()):
        for value in values:
            cfg = dict(CAL_BASE, **({} if knob == "static" else {knob: value}))
            print(f"[trade] calibration {knob}={value}", file=sys.stderr, flush=True)
            res = _calibration(cfg, pack)
            cref = cref or res
            rows.append({"case": "calibration", "knob": knob, "value": value, **res,
                         "error_energy": _rel(res["energy_dem"], cref["energy_dem"])})
    write_json(out / "trade.json", rows)
    write_text(out / "trade.md", table(rows))
    plot(out / "trade.png", rows)
    return {"rows": rows, "table": str(out / "trade.md")}


def table(rows) -> str:
    def f(v):
        return "–" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v))
    lines = ["| case | knob | value | platens | wall (s) | peak stress err | strain@peak err | D err "
             "| band angle err (deg) | energy err |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| " + " | ".join(f(r.get(k)) for k in ("case", "knob", "value", "platens", "wall_time",
                                                            "error_peak_stress", "error_strain_at_peak",
                                                            "error_fracture_degree", "error_band_angle_deg",
                                                            "error_energy")) + " |")
    return "\n".join(lines) + "\n"


def plot(path, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for case, key, marker in (("ucs", "error_peak_stress", "o"), ("calibration", "error_energy", "s")):
        sel = [r for r in rows if r["case"] == case and r.get(key)]
        ax.loglog([r["wall_time"] for r in sel], [r[key] for r in sel], marker, label=f"{case}: {key}")
        for r in sel:
            ax.annotate(f"{r['knob']}={r['value']}", (r["wall_time"], r[key]), fontsize=6)
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("relative error against the accurate run")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    plt.close(fig)
    return path



