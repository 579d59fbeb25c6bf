"""The bonded assembly's own failure envelope from biaxial tests, and
the band angle its Mohr-Coulomb line predicts.

Each run is the uniaxial case (lab.compression.run_ucs) with a lateral pressure sigma_3 on both
sides (Scene.confinement), loaded axially through its peak sigma_1. A least-squares line
sigma_1 = sigma_c + N sigma_3 over all runs gives the assembly's Mohr-Coulomb parameters,
sin(phi) = (N - 1)/(N + 1) and c = sigma_c/(2 sqrt(N)), and the band angle to the minor
stress 45 deg + phi/2 of that phi. The band of every run at its report point P1 (to the
horizontal, lab.compression.to_horizontal) is set beside it and beside the bond's 45 + phi_b/2:
the question is whether the bands follow the assembly's friction or something else.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from brittle import checks
from brittle.atomic import write_json, write_text
from brittle.lab.compression import STRAIN_RATE, check_options, has_angle_at_p1, run_ucs, to_horizontal
from brittle.lab.figures import finish
from brittle.lab.specimens import UCS_MATERIAL
from brittle.sweep import sweep

COLUMNS = ("seed", "confinement", "peak_stress", "strain_at_peak", "report_strain", "fracture_degree",
           "band_angle_deg", "crack_angle_deg", "energy_residual", "wall_time")


def mohr_coulomb_fit(sigma3, sigma1) -> dict:
    """Least-squares sigma_1 = sigma_c + N sigma_3 (compression positive) and the Mohr-Coulomb
    parameters it implies: phi = asin((N - 1)/(N + 1)), c = sigma_c/(2 sqrt N), band angle
    45 + phi/2 to the minor stress; standard errors of N and sigma_c where there are more
    points than two."""
    s3 = np.asarray(sigma3, dtype=float)
    s1 = np.asarray(sigma1, dtype=float)
    if s3.shape != s1.shape or s3.ndim != 1:
        raise checks.InputError(f"sigma3 and sigma1 have shapes {s3.shape} and {s1.shape}: two 1-D arrays of one "
                                "length are required")
    if np.unique(s3).size < 2:
        raise checks.InputError(f"sigma3={s3.tolist()}: at least two different confinements are required")
    A = np.column_stack([s3, np.ones_like(s3)])
    (N, sc), *_ = np.linalg.lstsq(A, s1, rcond=None)
    if not (N >= 1.0 and sc > 0.0):
        raise checks.InputError(f"the fit sigma_1 = {sc:.4g} Pa + {N:.4g} sigma_3 is not a Mohr-Coulomb envelope: "
                                "N >= 1 (a friction angle >= 0) and sigma_c > 0 are required")
    phi = math.degrees(math.asin((N - 1.0) / (N + 1.0)))
    res = {"N": float(N), "sigma_c": float(sc), "friction_angle_deg": phi, "cohesion": float(sc / (2 * math.sqrt(N))),
           "band_angle_deg": 45.0 + 0.5 * phi, "N_se": None, "sigma_c_se": None, "points": int(s3.size)}
    if s3.size > 2:
        resid = s1 - A @ np.array([N, sc])
        cov = (resid @ resid / (s3.size - 2)) * np.linalg.inv(A.T @ A)
        res["N_se"], res["sigma_c_se"] = float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1]))
    return res


def _case(case: dict) -> dict:
    """One biaxial run (module level: picklable for the process pool)."""
    r = run_ucs(progress=False, **case)
    return {k: r[k] for k in COLUMNS}


def envelope(seeds, confinements, *, workers=1, scheduler=None, out=None, strain_rate=STRAIN_RATE, **kw) -> dict:
    """run_ucs for every packing seed at every confinement [Pa] (files of each run under
    out/seed_S_pP with P in MPa); the Mohr-Coulomb fit over all runs and per seed; per
    confinement the band angles to the horizontal, their mean and standard deviation."""
    seeds = [int(s) for s in seeds]
    if not seeds or len(set(seeds)) != len(seeds):
        raise checks.InputError(f"seeds={seeds!r}: give distinct packing seeds")
    conf = [checks.finite("confinements", c) for c in confinements]
    for c in conf:  # every run's options, before any runs
        try:
            check_options(strain_rate=strain_rate, confinement=c, **kw)
        except checks.InputError as exc:
            raise checks.InputError(f"confinements: {c:g} Pa: {exc}") from None
    if len(set(conf)) != len(conf) or len(conf) < 2:
        raise checks.InputError(f"confinements={list(confinements)!r}: give at least two different confinements")
    cases = [dict(kw, seed=s, confinement=c, strain_rate=strain_rate,
                  out=(Path(out) / f"seed_{s}_p{c / 1e6:g}") if out else None) for s in seeds for c in conf]
    # heavier first: a confined run goes further before it softens
    rows = sweep(_case, cases, workers, scheduler=scheduler, weights=[1.0 + x["confinement"] / 1e6 for x in cases],
                   desc="biaxial runs", store=Path(out) / "runs" if out else None)
    for r in rows:
        r["band_to_horizontal_deg"] = to_horizontal(r["band_angle_deg"])
    if out:  # the runs first: a fit that is refused loses none of them
        write_json(Path(out) / "envelope_runs.json", rows)
    fit = mohr_coulomb_fit([r["confinement"] for r in rows], [r["peak_stress"] for r in rows])
    bond = 45.0 + 0.5 * kw.get("material", UCS_MATERIAL).friction_angle
    per_conf = []
    for c in conf:
        bands = [r["band_to_horizontal_deg"] for r in rows if r["confinement"] == c and has_angle_at_p1(r)]
        peaks = [r["peak_stress"] for r in rows if r["confinement"] == c]
        per_conf.append({"confinement": c, "peak_stress_mean": float(np.mean(peaks)), "runs_with_p1": len(bands),
                         "band_to_horizontal_mean": float(np.mean(bands)) if bands else None,
                         "band_to_horizontal_sd": float(np.std(bands, ddof=1)) if len(bands) > 1 else None,
                         "bands": bands})
    res = {"seeds": seeds, "confinements": conf, "strain_rate": strain_rate, "rows": rows, "fit": fit,
           "per_seed_fit": [dict(seed=s, **mohr_coulomb_fit(conf, [r["peak_stress"] for r in rows if r["seed"] == s]))
                            for s in seeds],
           "per_confinement": per_conf, "bond_band_angle_deg": bond,
           "wall_time": float(sum(r["wall_time"] for r in rows))}
    if out:
        write_text(Path(out) / "envelope.md", table(res))
        write_json(Path(out) / "envelope.json", res)
        plot(Path(out) / "envelope.png", res)
    return res


def table(res: dict) -> str:
    """Markdown: one row per run, the fit, and the bands per confinement against both predictions."""
    f = res["fit"]
    se = f" ± {f['N_se']:.3g}" if f["N_se"] is not None else ""
    lines = ["| seed | sigma_3 (MPa) | peak sigma_1 (MPa) | strain at peak | band at P1 | to the horizontal "
             "| D at P1 |",
             "|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        band = "-" if r["band_angle_deg"] is None else f"{r['band_angle_deg']:.1f}°"
        hor = "-" if r["band_to_horizontal_deg"] is None else f"{r['band_to_horizontal_deg']:.1f}°"
        lines.append(f"| {r['seed']} | {r['confinement'] / 1e6:g} | {r['peak_stress'] / 1e6:.3f} | "
                     f"{1e6 * r['strain_at_peak']:.0f} µε | {band} | {hor} | {100 * r['fracture_degree']:.1f} % |")
    lines += ["", f"Fit over {f['points']} runs: sigma_1 = {f['sigma_c'] / 1e6:.3f} MPa + {f['N']:.3f}{se} sigma_3; "
                  f"phi = {f['friction_angle_deg']:.1f}°, c = {f['cohesion'] / 1e6:.3f} MPa; Mohr-Coulomb band "
                  f"{f['band_angle_deg']:.1f}° (the bond's phi gives {res['bond_band_angle_deg']:.1f}°).", "",
              "| sigma_3 (MPa) | mean peak sigma_1 (MPa) | runs with P1 | band to the horizontal, mean ± sd |",
              "|---|---|---|---|"]
    for p in res["per_confinement"]:
        m, s = p["band_to_horizontal_mean"], p["band_to_horizontal_sd"]
        band = "-" if m is None else f"{m:.1f}°" + (f" ± {s:.1f}°" if s is not None else "")
        lines.append(f"| {p['confinement'] / 1e6:g} | {p['peak_stress_mean'] / 1e6:.3f} | {p['runs_with_p1']} "
                     f"| {band} |")
    return "\n".join(lines) + "\n"


def plot(path, res: dict):
    """Peak sigma_1 against sigma_3 with the fitted line; band angle against sigma_3 with the
    Mohr-Coulomb angles of the assembly's and of the bond's friction."""
    from matplotlib.figure import Figure

    f = res["fit"]
    rows = res["rows"]
    s3 = np.array([r["confinement"] for r in rows]) / 1e6
    fig = Figure(figsize=(11, 4.4))
    a, b = fig.subplots(1, 2)
    a.plot(s3, [r["peak_stress"] / 1e6 for r in rows], "o", label="runs")
    xx = np.linspace(0.0, s3.max(), 50)
    a.plot(xx, f["sigma_c"] / 1e6 + f["N"] * xx, "-",
           label=f"σ1 = {f['sigma_c'] / 1e6:.2f} + {f['N']:.2f} σ3: φ = {f['friction_angle_deg']:.1f}°")
    a.set_xlabel("σ3, confinement (MPa)")
    a.set_ylabel("peak σ1 (MPa)")
    with_p1 = [r for r in rows if has_angle_at_p1(r)]
    b.plot([r["confinement"] / 1e6 for r in with_p1], [r["band_to_horizontal_deg"] for r in with_p1], "o",
           label="band at P1")
    b.axhline(f["band_angle_deg"], color="tab:orange", label=f"45 + φ/2, assembly: {f['band_angle_deg']:.1f}°")
    bond = res["bond_band_angle_deg"]
    b.axhline(bond, color="k", ls="--", label=f"45 + φ/2, bond: {bond:.1f}°")
    b.axhline(90.0, color="0.6", ls=":", label="axial splitting: 90°")
    b.set_xlabel("σ3, confinement (MPa)")
    b.set_ylabel("band to the horizontal (deg)")
    return finish(fig, (a, b), path)
