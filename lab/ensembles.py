"""Ensembles of compression runs over packings and replicas, their statistics (the band
and direction over packings, the peak's mean and standard error) and the quasi-static
rate check.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from brittle import checks
from brittle.atomic import write_json, write_text
from brittle.lab.compression import STRAIN_RATE, check_options, has_angle_at_p1, run_ucs, to_horizontal
from brittle.sweep import sweep

SEED_COLUMNS = ("seed", "replica", "safety", "peak_stress", "strain_at_peak", "report_strain", "fracture_degree",
                "band_angle_deg", "angle_to_mohr_coulomb_deg", "crack_angle_deg", "direction_to_mohr_coulomb_deg",
                "energy_residual")


# replica k of a packing runs at the time-step fraction safety (1 - REPLICA_STEP k): an
# immaterial change (the leapfrog's error moves by ~1e-3 of itself) that samples where a
# chaotic break cascade goes (docs/results.md, "Replicas and the quasi-static check")
REPLICA_STEP = 5e-4


MAX_REPLICAS = 100


def replica_safety(safety: float, k: int) -> float:
    """Time-step fraction of replica k: safety (1 - REPLICA_STEP k), rounded to 12 decimals
    so that replica 1 of 0.8 is the 0.7996 a user would type."""
    return round(safety * (1.0 - REPLICA_STEP * k), 12)


def _ucs_case(case: dict) -> dict:
    """One run of an ensemble (module level: picklable for the process pool)."""
    case = dict(case)
    replica = case.pop("replica")
    r = run_ucs(progress=False, **case)
    return {"replica": replica, "safety": case["safety"], "stiffness": r["stiffness"],
            **{k: r[k] for k in SEED_COLUMNS[3:] + ("seed", "strain_rate", "mohr_coulomb_angle_deg", "wall_time")}}


def _within(rows, key: str, limit: float) -> int:
    """How many rows have rows[key] (not None) <= limit."""
    return int(sum(r[key] is not None and r[key] <= limit for r in rows))


def _mean_se(x) -> tuple[float, float | None]:
    """Mean and its standard error s/sqrt(n) (None for one value)."""
    x = np.asarray(x, float)
    return float(x.mean()), (float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else None)


def peak_change(peaks, half_rate_peaks) -> tuple[float, float | None]:
    """The quasi-static check of a packing: the change of its (replica-mean) peak at half
    the rate, m_half / m - 1, and its standard error from both rates' scatter (None for
    one run each)."""
    (ma, sa), (mb, sb) = _mean_se(peaks), _mean_se(half_rate_peaks)
    return mb / ma - 1.0, (mb / ma * math.hypot(sa / ma, sb / mb) if sa is not None else None)


def rate_check(res: dict, **kw) -> dict:
    """The quasi-static check of one run_ucs result `res` (its options kw, strain_rate
    among them): the same run at half the rate and the change of the peak."""
    rate = 0.5 * kw.pop("strain_rate")
    half = run_ucs(strain_rate=rate, **kw)
    return {"strain_rate": rate, "peak_stress": half["peak_stress"], "strain_at_peak": half["strain_at_peak"],
            "peak_change": peak_change([res["peak_stress"]], [half["peak_stress"]])[0],
            **{k: half[k] for k in ("report_strain", "fracture_degree", "band_angle_deg", "angle_to_mohr_coulomb_deg")},
            "holds": half["holds"], "wall_time": half["wall_time"]}


def over_packings(rows_by_seed, key: str, theta: float) -> dict:
    """An angle at P1 (rows[key], to x) as a property of the model rather than of one run:
    per packing the mean over its replicas of the angle to the horizontal (None where no
    replica reached P1 with that angle), and how many of those means lie within 10 deg of
    theta; over the packings that have one the mean m of the means, its standard error
    s/sqrt(n) over packings (replicas of one packing are not independent draws of the model,
    packings are), and the distance |m - theta| to the Mohr-Coulomb angle."""
    means = []
    for rows in rows_by_seed:
        a = [to_horizontal(r[key]) for r in rows if has_angle_at_p1(r, key)]
        means.append(float(np.mean(a)) if a else None)
    have = [m for m in means if m is not None]
    m, se = _mean_se(have) if have else (None, None)
    return {"per_seed": means, "packings": len(have), "mean": m, "se": se,
            "packings_within_10_deg": int(sum(abs(x - theta) <= 10.0 for x in have)),
            "to_mohr_coulomb_deg": None if m is None else abs(m - theta)}


def over_packings_line(name: str, o: dict) -> str:
    """One line of ensemble.md for an over_packings result."""
    missing = len(o["per_seed"]) - o["packings"]
    without = f" ({missing} without one at P1)" if missing else ""
    if o["mean"] is None:
        return f"{name}: no packing has one at P1."
    se = f" ± {o['se']:.1f}° (s.e.)" if o["se"] is not None else ""
    return (f"{name} to the horizontal over {o['packings']} packings{without}: {o['mean']:.1f}°{se}, "
            f"{o['to_mohr_coulomb_deg']:.1f}° from Mohr-Coulomb; {o['packings_within_10_deg']} packing means "
            "within 10°.")


def ensemble_table(res: dict) -> str:
    """Markdown of an ensemble: one row per run (with its peak at half the rate where the
    rate was checked), per seed the replica-mean peak and its change, then a line each for
    the band and the direction over packings."""
    rc = res.get("rate_check")
    head = SEED_COLUMNS + (("peak at half the rate",) if rc else ())
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for k, r in enumerate(res["rows"]):
        cells = [f"{r[c]:.6g}" if isinstance(r[c], float) else str(r[c]) for c in SEED_COLUMNS]
        lines.append("| " + " | ".join(cells + ([f"{rc['peak_stress'][k]:.6g}"] if rc else [])) + " |")
    lines += ["", "| seed | mean peak | its s.e. |" + (" change at half the rate | its s.e. |" if rc else ""),
              "|---|---|---|" + ("---|---|" if rc else "")]
    for k, p in enumerate(res["per_seed"]):
        se_p = f"{p['peak_stress_se']:.3g}" if p["peak_stress_se"] is not None else "-"
        extra = ""
        if rc:
            c, e = rc["peak_change"][k], rc["peak_change_se"][k]
            extra = f" {100 * c:+.2f} % | " + (f"{100 * e:.2f} % |" if e is not None else "- |")
        lines.append(f"| {p['seed']} | {p['peak_stress_mean']:.6g} | {se_p} |" + extra)
    lines += ["", over_packings_line("Band", res["band_over_packings"]),
              over_packings_line("Direction", res["direction_over_packings"])]
    return "\n".join(lines) + "\n"


def ensemble(seeds, *, replicas=1, strain_rate=STRAIN_RATE, check_rate=False, workers=1, scheduler=None, out=None,
             safety=0.8,
             **kw) -> dict:
    """run_ucs on every packing seed and `replicas` replicas of each (replica_safety; files of
    replica 0 under out/seed_S), with check_rate again at half the rate, through
    brittle.sweep.sweep. Returns the rows (one per run) and per seed the mean peak over
    its replicas and its standard error; over all runs: the mean and standard deviation of
    the peak; over the runs that reached P1, how many, those whose band lies within 10 deg of
    Mohr-Coulomb, the mean D at P1; the band and the direction over packings (over_packings);
    with
    check_rate, per seed the change of the replica-mean peak at half the rate (with its
    standard error, from both rates' scatter) and the change of the mean peak over all runs
    (the quasi-static check of a packing's expected peak and over packings)."""
    seeds = [int(s) for s in seeds]
    if not seeds or len(set(seeds)) != len(seeds):
        raise checks.InputError(f"seeds={seeds!r}: give distinct packing seeds")
    replicas = checks.positive_int("replicas", replicas)
    if replicas > MAX_REPLICAS:
        raise checks.InputError(f"replicas={replicas} is above the allowed {MAX_REPLICAS}")
    check_options(safety=safety, strain_rate=strain_rate, **kw)
    rates = (strain_rate, 0.5 * strain_rate) if check_rate else (strain_rate,)
    cases = [dict(kw, seed=s, replica=k, safety=replica_safety(safety, k), strain_rate=r,
                  out=(Path(out) / f"seed_{s}") if out and r == strain_rate and k == 0 else None)
             for r in rates for s in seeds for k in range(replicas)]
    runs = sweep(_ucs_case, cases, workers, scheduler=scheduler, weights=[1.0 / c["strain_rate"] for c in cases],
                 desc="ucs runs", store=Path(out) / "runs" if out else None)
    n = len(seeds) * replicas
    rows = runs[:n]
    peaks = np.array([r["peak_stress"] for r in rows])
    by_seed = peaks.reshape(len(seeds), replicas)
    at_p1 = [r for r in rows if r["report_strain"] is not None]
    res = {"seeds": seeds, "replicas": replicas, "strain_rate": strain_rate, "stiffness": rows[0]["stiffness"],
           "rows": rows,
           "per_seed": [dict(zip(("seed", "peak_stress_mean", "peak_stress_se"), (s, *_mean_se(p))))
                        for s, p in zip(seeds, by_seed)],
           "peak_stress_mean": float(peaks.mean()), "peak_stress_sd": float(peaks.std(ddof=1)) if n > 1 else None,
           # P1 statistics over the runs that reached P1 (the others report their last state)
           "runs_with_p1": len(at_p1),
           "band_within_10_deg": _within(at_p1, "angle_to_mohr_coulomb_deg", 10.0),
           "direction_within_10_deg": _within(at_p1, "direction_to_mohr_coulomb_deg", 10.0),
           "fracture_degree_mean": float(np.mean([r["fracture_degree"] for r in at_p1])) if at_p1 else None,
           "wall_time": float(sum(r["wall_time"] for r in runs))}
    theta = rows[0]["mohr_coulomb_angle_deg"]
    for name, key in (("band", "band_angle_deg"), ("direction", "crack_angle_deg")):
        res[f"{name}_over_packings"] = over_packings([[r for r in rows if r["seed"] == s] for s in seeds], key, theta)
    if check_rate:
        half = np.array([r["peak_stress"] for r in runs[n:]])
        half_by_seed = half.reshape(len(seeds), replicas)
        change, se = zip(*(peak_change(a, b) for a, b in zip(by_seed, half_by_seed)))
        change, se = list(change), list(se)
        res["rate_check"] = {"strain_rate": 0.5 * strain_rate, "peak_stress": half.tolist(),
                             "peak_change": change, "peak_change_se": se,
                             "within_2_percent": int(np.sum(np.abs(change) < 0.02)),
                             "mean_peak_change": float(half.mean() / peaks.mean() - 1.0)}
    if out:
        write_text(Path(out) / "ensemble.md", ensemble_table(res))
        write_json(Path(out) / "ensemble.json", res)
    return res
