"""Size objectivity of the fracture energy (the paper's section 3; docs/theory.md,
'Fracture energy' and 'Closed forms'): a notched direct-tension specimen at several resolutions and bond models.

Specimen W x H (default 2.5 x 1.0 m, t = 1 m; see Specimen for why it is that large):
random packing of discs with mean radius r (radii uniform, std/mean = 0.15), area
fraction 0.85, baseline springs. Bottom band (2 r thick) clamped; top band clamped in x
and theta and pulled along +y at velocity v, ramped over 5 elastic-wave transits of H.
Notches: the bonds crossing y = H/2 at x < 0.2 W and (double, the default) at
x > 0.8 W are cut (they act as frictional contacts), ligament L = 0.6 W (0.8 W single).
Bond models: 'brittle' (linear to sigma_t, released), 'correction' (the paper's
kinetic-energy correction with its bank), 'softening' (linear softening to
w_f = 2 G_f / sigma_t). A run ends at complete separation (`separation`): after the
peak, the boundary force averaged over WINDOW_TRANSITS elastic-wave transits of the height
(at least 10 samples) is below 2 % of its peak, or that long after no path of intact bonds
joins the two clamped bands, and the correction's bank is paid (to BANK_TOLERANCE of
D_frac); else at MAX_OPENING = 60 w_f. Averaged: undamped (the correction), the separated
halves ring about the force still carried, by 10-20 % of the peak. A connected path is
no load path: a chain of bonds is a mechanism (a disc's rotation is free, so the bonds
meeting at it hinge) that carries nothing until pulled straight. The bank: the
correction pays G_f A_c of the late, quasi-static breaks of such chains only from the
kinetic energy of later breaks (the correction runs end at 6-21 w_f here).

Measures (A_b: sum of A_c over the bonds broken during the run, L t: ligament area):
    D_frac / A_b           fracture dissipation booked per broken area
    (D_frac + bank) / A_b  what the correction really took (bank = - energy still owed)
    (W - U_end) / (L t)    work of fracture: boundary work minus the elastic energy left
For the brittle bond theory gives D_frac / A_b ~ U/A = sigma_t^2 r / E (grows with r).
For the softening bond each separated bond dissipates G_f A_c exactly; bonds that soften
without separating add sigma_t A_c (w - w^2 / (2 w_f)) each (reported as 'diffuse').
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from brittle import checks
from brittle.atomic import save_figure, write_text
from brittle.calibration.gf import Loading, displacement_run, force_dropped
from brittle.coupling.output import write_csv
from brittle.dem.bonds import BROKEN_SHEAR, BROKEN_TENSILE
from brittle.dem.layout import BANK, D_FRAC
from brittle.dem.material import Material
from brittle.lab.specimens import MATERIAL, MODELS, Specimen, discs_for_radius, notched_tension
from brittle.sweep import sweep

RADII = (80e-3, 40e-3, 20e-3)


VELOCITY = 0.003  # m/s


SEPARATION_FRACTION, SEPARATION_WINDOW = 0.02, 10  # force fraction; fewest samples averaged


WINDOW_TRANSITS = 20.0  # averaging time: ~10 periods of a half's slowest ringing (quarter wave, 2 transits)


BANK_TOLERANCE = 1e-3  # owed fraction of D_frac at which the bank counts as paid


MAX_OPENING = 60.0  # run limit in w_f


SAMPLES_PER_WF = 2000 / 12  # curve samples per w_f of displacement


def disconnected(sim, a, b) -> bool:
    """No path of intact bonds joins particle sets a and b."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    bonds = sim.bonds
    ok = bonds.state == 0
    g = coo_matrix((np.ones(int(ok.sum())), (bonds.i[ok], bonds.j[ok])), shape=(sim.n, sim.n))
    lab = connected_components(g, directed=False)[1]
    return not np.intersect1d(lab[np.asarray(a)], lab[np.asarray(b)]).size


def separation(sim, top, window: int | None = None):
    """stop(force) for displacement_run, called once a sample from the start of the run:
    complete separation (module docstring). `window`: samples to average over (default:
    WINDOW_TRANSITS transits of the specimen's height, from the steps a sample takes)."""
    bottom = np.setdiff1d(np.flatnonzero(sim.fixed[1]), top)
    transit = np.ptp(sim.q0[1]) / sim.material.wave_speed
    start = sim.step_count
    apart = []

    def stop(force) -> bool:
        n = len(force)
        elapsed = max((sim.step_count - start) * sim.dt, 1e-300)
        span = window or max(SEPARATION_WINDOW, int(np.ceil(WINDOW_TRANSITS * transit * n / elapsed)))
        if not apart and n % SEPARATION_WINDOW == 0 and disconnected(sim, bottom, top):
            apart.append(n)
        paid = -sim.ledger[BANK] <= BANK_TOLERANCE * sim.ledger[D_FRAC]
        return paid and ((bool(apart) and n - apart[0] >= span)
                         or force_dropped(force, SEPARATION_FRACTION, span))
    return stop


def to_separation(sim, top, velocity: float, wf: float, samples_per_wf: float = SAMPLES_PER_WF) -> dict:
    """displacement_run of `top` at `velocity` to complete separation, else to MAX_OPENING w_f."""
    loading = Loading(velocity, MAX_OPENING * wf, samples=int(samples_per_wf * MAX_OPENING))
    return displacement_run(sim, top, loading, stop=separation(sim, top))


def softening_dissipation(bonds) -> np.ndarray:
    """Energy each bond's softening has dissipated: sigma_t A (w - w^2 / (2 w_f))."""
    wf = 2.0 * bonds.gf / bonds.sigma_t
    w = np.minimum(bonds.w, wf)
    return bonds.sigma_t * bonds.area * (w - w**2 / (2.0 * wf))


def measure(radius: float, model: str, velocity: float = VELOCITY, *, specimen: Specimen = Specimen(),
            material: Material = MATERIAL, seed: int = 1, local_damping: float | None = None) -> dict:
    """Load one specimen to complete separation and measure its fracture energy (module
    docstring); returns one table row with the whole ledger and the curve."""
    t0 = time.perf_counter()
    sim, top = notched_tension(radius, model, specimen=specimen, material=material, seed=seed,
                               local_damping=local_damping)
    wf = 2.0 * material.fracture_energy / material.tensile_strength
    run = to_separation(sim, top, velocity, wf)
    e = run["energy"]
    brk = sim.breaks()
    a_b = float(brk.area.sum())
    lig = specimen.ligament * material.thickness
    u_end = e["bond_energy"] + e["contact_energy"]
    u_peak = float(np.max(run["bond_energy"] + run["contact_energy"]))  # the largest elastic energy of the run
    soft = softening_dissipation(sim.bonds) if model == "softening" else np.zeros(sim.bonds.n)
    separated, sheared = brk.bond[brk.mode == BROKEN_TENSILE], brk.bond[brk.mode == BROKEN_SHEAR]
    intact = sim.bonds.state == 0
    row = {
        "model": model, "radius": radius, "velocity": velocity, "local_damping": sim.local_damping,
        "particles": sim.n, "bonds": int(sim.bonds.n), "dt": sim.dt, "steps": sim.step_count,
        "separated": run["stopped"], "displacement": float(run["displacement"][-1]),
        "peak_force": float(run["force"].max()), "breaks": int(brk.bond.size),
        "shear_breaks": int(np.count_nonzero(brk.mode == BROKEN_SHEAR)), "broken_area": a_b,
        "broken_per_ligament": a_b / lig,
        "crack_spread": float(brk.y.std() / radius) if brk.y.size else 0.0,
        "crack_offset": float((brk.y.mean() - 0.5 * specimen.height) / radius) if brk.y.size else 0.0,
        "end_force": float(run["force"][-1] / run["force"].max()),
        "dfrac_per_area": e["fracture_dissipation"] / a_b if a_b else float("nan"),
        "paid_per_area": (e["fracture_dissipation"] + e["bank"]) / a_b if a_b else float("nan"),
        "released_per_area": float(brk.released.sum()) / a_b if a_b else float("nan"),
        "brittle_theory": material.tensile_strength**2 * radius / material.E,
        "separated_bonds_per_area": (float(soft[separated].sum() / sim.bonds.area[separated].sum())
                                     if separated.size and model == "softening" else float("nan")),
        "separated_dissipation": float(soft[separated].sum()),
        "shear_dissipation": float(soft[sheared].sum() + brk.released[brk.mode == BROKEN_SHEAR].sum()),
        "diffuse_dissipation": float(soft[intact].sum()),
        "softened_intact": int(np.count_nonzero(intact & (sim.bonds.w > 0))),
        "work_of_fracture": (e["boundary_work"] - u_end) / lig,
        "work_per_broken_area": (e["boundary_work"] - u_end) / a_b if a_b else float("nan"),
        "peak_elastic": u_peak,
        "stored_over_owed": u_peak / (material.fracture_energy * a_b) if a_b else float("nan"),
        "elastic_left": u_end, "damping_share": e["damping_dissipation"] / e["boundary_work"],
        **{k: e[k] for k in e}, "wall": time.perf_counter() - t0,
        "curve": {k: run[k] for k in ("displacement", "force", "boundary_work")},
    }
    return row


def _measure_case(case: dict) -> dict:
    return measure(**case)


def study(radii=RADII, models=tuple(MODELS), velocity: float = VELOCITY, *, specimen: Specimen = Specimen(),
          material: Material = MATERIAL, seed: int = 1, local_damping: float | None = None,
          rate_check: bool = True, workers: int = 1, scheduler: str | None = None, store=None) -> dict:
    """Every (model, radius) at `velocity`, and with rate_check every model on the coarsest
    radius at velocity/2. Returns rows and rate_check rows (the coarsest at v and v/2)."""
    radii = sorted((checks.positive("radius", r) for r in radii), reverse=True)
    for r in radii:  # every resolution refused now, not after the coarser ones ran
        discs_for_radius(r, specimen)
    if local_damping is not None:
        checks.in_range("local_damping", local_damping, 0.0, 1.0, hi_open=True)
    for m in models:
        checks.choice("model", m, tuple(MODELS))
    common = dict(specimen=specimen, material=material, seed=seed, local_damping=local_damping)
    cases = [dict(radius=r, model=m, velocity=velocity, **common) for m in models for r in radii]
    slow = [dict(radius=radii[0], model=m, velocity=0.5 * velocity, **common) for m in models] if rate_check else []
    runs = cases + slow
    rows = sweep(_measure_case, runs, workers, scheduler=scheduler,
                 weights=[1.0 / (c["radius"] ** 3 * c["velocity"]) for c in runs],
                   desc="size objectivity", store=store)
    main, halved = rows[:len(cases)], rows[len(cases):]
    pairs = [(next(r for r in main if r["model"] == s["model"] and r["radius"] == s["radius"]), s) for s in halved]
    return {"rows": main, "rate_check": [rate_row(a, b) for a, b in pairs]}


def rate_row(fast: dict, slow: dict) -> dict:
    """Relative change of the measures when the velocity is halved."""
    out = {"model": fast["model"], "radius": fast["radius"], "velocity": fast["velocity"]}
    for k in ("peak_force", "dfrac_per_area", "paid_per_area", "work_of_fracture"):
        out[k] = fast[k]
        out[k + "_halved"] = slow[k]
        out[k + "_change"] = slow[k] / fast[k] - 1.0 if fast[k] else float("nan")
    out["residual_fraction_halved"] = slow["residual_fraction"]
    out["separated_halved"] = slow["separated"]
    return out


TABLE = (("model", "model", "{}"), ("r̄ (mm)", "radius", "{:.3g}"), ("N", "particles", "{}"),
         ("breaks (shear)", None, None), ("A_b / L t", "broken_per_ligament", "{:.2f}"),
         ("D_frac / A_b (N/m)", "dfrac_per_area", "{:.4g}"), ("(D_frac + bank) / A_b", "paid_per_area", "{:.4g}"),
         ("(W − U) / L t (N/m)", "work_of_fracture", "{:.4g}"), ("(W − U) / A_b", "work_per_broken_area", "{:.4g}"),
         ("U_peak / G_f A_b", "stored_over_owed", "{:.2f}"), ("W (J/m)", "boundary_work", "{:.4g}"),
         ("D_damp / W", "damping_share", "{:.1%}"), ("residual / W", "residual_fraction", "{:+.2e}"),
         ("separated", "separated", "{}"))


# where the energy went (J/m): D_frac split for the softening bond, the bank, the other sinks
LEDGER_TABLE = (("model", "model", "{}"), ("r̄ (mm)", "radius", "{:.3g}"),
                ("D_frac", "fracture_dissipation", "{:.4g}"),
                ("separated bonds", "separated_dissipation", "{:.4g}"), ("shear breaks", "shear_dissipation", "{:.4g}"),
                ("diffuse (intact, softened)", "diffuse_dissipation", "{:.4g}"), ("bank", "bank", "{:.4g}"),
                ("D_damp", "damping_dissipation", "{:.4g}"), ("D_fric", "friction_dissipation", "{:.3g}"),
                ("K_end", "kinetic_energy", "{:.2g}"), ("U_end", "elastic_left", "{:.3g}"),
                ("residual", "residual", "{:+.2e}"), ("crack offset / r̄", "crack_offset", "{:+.1f}"),
                ("F_end / F_peak", "end_force", "{:.3f}"), ("u_end (µm)", "displacement", "{:.1f}"))


def markdown(rows, columns=TABLE) -> str:
    """A table, one line per run (columns: header, row key, format; key None: breaks (shear))."""
    head = "| " + " | ".join(t[0] for t in columns) + " |\n|" + "---|" * len(columns) + "\n"
    scale = {"radius": 1e3, "displacement": 1e6}
    lines = []
    for r in rows:
        cells = [f"{r['breaks']} ({r['shear_breaks']})" if key is None
                 else fmt.format(r[key] * scale[key] if key in scale else r[key]) for _, key, fmt in columns]
        lines.append("| " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


def rate_markdown(rows) -> str:
    head = ("| model | r̄ (mm) | v (m/s) | peak force change | D_frac/A_b change | (D_frac+bank)/A_b change "
            "| (W−U)/L t: v → v/2 (N/m) |\n|---|---|---|---|---|---|---|\n")
    return head + "\n".join(
        f"| {r['model']} | {r['radius'] * 1e3:.3g} | {r['velocity']:g} | {r['peak_force_change']:+.1%} | "
        f"{r['dfrac_per_area_change']:+.1%} | {r['paid_per_area_change']:+.1%} | "
        f"{r['work_of_fracture']:.4g} → {r['work_of_fracture_halved']:.4g} |" for r in rows) + "\n"


def report(res) -> str:
    """The three markdown tables: measures, ledger, rate halving."""
    text = markdown(res["rows"]) + "\nLedger at the end of each run (J/m):\n\n" + markdown(res["rows"], LEDGER_TABLE)
    if res["rate_check"]:
        text += "\nRate halving on the coarsest resolution:\n\n" + rate_markdown(res["rate_check"])
    return text


def plot(path, rows, gf: float, material: Material = MATERIAL):
    """Three panels: D_frac / A_b and (D_frac + bank) / A_b against r; work of fracture per
    ligament area against r; force-displacement curves."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 4.6))
    ax = fig.subplots(1, 3)
    colours = {"brittle": "tab:red", "correction": "tab:blue", "softening": "tab:green"}
    styles = ["-", "--", ":", "-."]
    radii = sorted({r["radius"] for r in rows})
    for m in MODELS:
        rr = sorted((r for r in rows if r["model"] == m), key=lambda r: r["radius"])
        if not rr:
            continue
        x = [r["radius"] * 1e3 for r in rr]
        ax[0].plot(x, [r["dfrac_per_area"] for r in rr], "o-", color=colours[m], label=f"{m}: D_frac/A_b")
        if m == "correction":
            ax[0].plot(x, [r["paid_per_area"] for r in rr], "s--", color=colours[m], label="correction: paid")
        if m == "softening":
            ax[0].plot(x, [r["separated_bonds_per_area"] for r in rr], "^--", color=colours[m],
                       label="softening: separated bonds")
        ax[1].plot(x, [r["work_of_fracture"] for r in rr], "o-", color=colours[m], label=m)
        for r in rr:
            c = r["curve"]
            ax[2].plot(c["displacement"] * 1e6, c["force"] * 1e-3, styles[radii.index(r["radius"]) % 4],
                       color=colours[m], lw=1, label=f"{m} r̄={r['radius'] * 1e3:g} mm")
    rs = np.array([min(radii), max(radii)]) * 1e3
    ax[0].plot(rs, material.tensile_strength**2 * rs * 1e-3 / material.E, "k:", label="σ_t² r/E")
    ticks = [r * 1e3 for r in radii]
    for a in ax[:2]:
        a.axhline(gf, color="grey", lw=0.8, ls="--", label=f"G_f = {gf:g} N/m")
        a.set_xscale("log")
        a.set_xticks(ticks, [f"{t:g}" for t in ticks])
        a.minorticks_off()
        a.set_xlabel("mean radius r̄ (mm)")
    ax[0].set_yscale("log")
    ax[0].set_ylabel("fracture energy per broken area (N/m)")
    ax[1].set_ylabel("(W − U_end) / ligament area (N/m)")
    ax[2].set_xlabel("top displacement (µm)")
    ax[2].set_ylabel("boundary force (kN/m)")
    for a in ax:
        a.legend(fontsize=6)
        a.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, dpi=150)


def _table_csv(path, rows: list, keys: list) -> Path:
    """Rows of mixed values (model names and numbers) as CSV with a header line."""
    return write_text(path, "\n".join([",".join(keys)] + [",".join(str(r[k]) for k in keys) for r in rows]) + "\n")


def write_outputs(out: Path, res: dict, gf: float) -> dict:
    rows = res["rows"]
    scalar = [k for k, v in rows[0].items() if k != "curve" and not isinstance(v, dict)]
    files = {"table": _table_csv(out / "size_objectivity.csv", rows, scalar)}
    curves = [np.column_stack([np.full(r["curve"]["force"].size, k), np.full(r["curve"]["force"].size, r["radius"]),
                               r["curve"]["displacement"], r["curve"]["force"], r["curve"]["boundary_work"]])
              for k, r in enumerate(rows)]
    c = np.vstack(curves)
    files["curves"] = write_csv(out / "curves.csv", {"run": c[:, 0], "radius": c[:, 1], "displacement": c[:, 2],
                                                     "force": c[:, 3], "boundary_work": c[:, 4]})
    if res["rate_check"]:
        files["rate_check"] = _table_csv(out / "rate_check.csv", res["rate_check"], list(res["rate_check"][0]))
    files["plot"] = plot(out / "size_objectivity.png", rows, gf)
    files["markdown"] = write_text(out / "size_objectivity.md", report(res))
    return {k: str(v) for k, v in files.items()}
