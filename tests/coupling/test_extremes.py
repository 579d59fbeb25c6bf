"""Stability at the extremes.

Every scenario either runs bounded (finite state, no NaN) with the energy ledger
closed, or stops at once with an error that says what went wrong and what to change.

Ledger bounds (|residual| / |boundary work| unless said otherwise), and why:
- 1e-3 for elastic runs whose contacts do not open or close (unbreakable bonds, ramped
  loads, relaxation): the leapfrog ledger of linear springs is exact, what is left is the
  shear spring accumulated incrementally and rotated with the bond (not a potential: an
  error of the order of the rotations, ~1e-4 here) and local damping booked per step;
  measured 1e-10 .. 4e-4.
- 1e-2 where bonds break and contacts open and close: each change of contact state
  costs an O(dt^2) ledger error (measured 2e-3 .. 5e-3).
- 3e-2 ("a few %") for free granular flow: thousands of collisions, each an O(dt^2)
  error (measured 1.5e-2 frictionless at the default safety 0.8).
Loads are ramped where the specimen-platen interface is compression-only: under a sudden
load the platen rattles on the specimen and every opening or closing of an interface
contact costs an O(dt^2) error, |residual_fraction| up to 9e-2 at safety 0.95 (4e-2 at
0.8, 8e-3 at 0.25) for condition 1 at 200 discs; the bonded interface stays at 2e-4.
Where the boundary work is zero or negligible (a single disc, a disc given a velocity),
the test checks the energy itself instead of residual_fraction, which is 0 whenever
the boundary work is 0.
"""
import math
import re

import numpy as np
import pytest

from brittle.checks import InputError
from brittle.coupling import interface as itf
from brittle.coupling.platens import PlatenSpec
from brittle.coupling.scene import Pressure, Scene, Velocity, calibration_scene
from brittle.dem.bonds import BROKEN_TENSILE, baseline_stiffness, install_bonds
from brittle.dem.material import Material
from brittle.dem.packing import Packing, random_packing
from brittle.dem.simulation import LEDGER_KEYS, Simulation, SimulationError

ROCK = Material(E=30e9, nu=0.3, rho=2500.0)
LINEAR = 1e-3      # ledger bound: elastic, no contact changes
BREAKING = 1e-2    # ledger bound: bonds break, contacts open and close
GRANULAR = 3e-2    # ledger bound: free granular flow (chaotic: 0.5-1.2 % measured at safety 0.8)


def numbers(text):
    """Every number written in a message."""
    return [float(s) for s in re.findall(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?", text)]


def mentions(text, value, rel=1e-3):
    return any(math.isclose(v, value, rel_tol=rel) for v in numbers(text))


def residual_fraction(rec):
    """Ledger residual over |boundary work| from Simulation.run's record (it has no residual key)."""
    stored = sum(rec[k] for k in LEDGER_KEYS[1:])
    return (rec["boundary_work"] - stored) / np.abs(rec["boundary_work"])


def finite(run_or_sim):
    sim = getattr(run_or_sim, "dem", run_or_sim)
    ok = np.all(np.isfinite(sim.q)) and np.all(np.isfinite(sim.v))
    pl = getattr(run_or_sim, "pl", None)
    if pl is not None:
        ok = ok and np.all(np.isfinite(pl.q)) and np.all(np.isfinite(pl.v))
    return bool(ok)


def condition1(n, size=0.1, seed=1):
    """Condition 1: n equal discs, area fraction 1.0 in size x size."""
    return random_packing(n, size, size, radius=math.sqrt(size * size / (n * math.pi)), seed=seed)


@pytest.fixture(scope="module")
def pack200():
    return condition1(200)


# ----- condition 5 at std 0.35 mm (radius ratio about 14) ----------------------------------
def test_condition5_radius_ratio_14_runs_and_relaxes_to_the_static_solution():
    # the paper's radii on a 3 x 3 cm box: n from n pi E[r^2] = W H, E[r^2] = mean^2 + std^2
    mean, std, size = 0.7e-3, 0.35e-3, 0.03
    n = round(size * size / (math.pi * (mean ** 2 + std ** 2)))
    p = random_packing(n, size, size, radius=mean, std=std, seed=1)
    assert p.r.max() / p.r.min() > 12
    assert p.r.std() == pytest.approx(std, rel=0.1)
    assert p.area_fraction == pytest.approx(1.0, abs=0.1)
    run = calibration_scene(p, platens=PlatenSpec(model="fe-dynamic"), loading=Pressure(1e6, ramp_steps=1000)).build()
    assert 0 < run.dt == pytest.approx(0.8 * run.dt_crit, rel=1e-12)
    s = run.solve_static()
    assert s["reaction_bottom"] == pytest.approx(s["applied_force"], rel=1e-6)
    rec = run.run(5000, record_every=500)
    assert finite(run)
    assert rec["boundary_work"][-1] > 0
    assert np.max(np.abs(rec["residual_fraction"])) < LINEAR
    run.relax(tol=1e-6, max_steps=100_000)
    e = run.energy()  # relaxation books local damping
    assert e["bond_energy"] == pytest.approx(s["energy_bonds"], rel=1e-3)
    assert e["interface_energy"] == pytest.approx(s["energy_interface"], rel=1e-3)
    assert run.reaction_bottom() == pytest.approx(s["applied_force"], rel=1e-4)
    assert abs(e["residual_fraction"]) < LINEAR


# ----- condition 1 at 200 and 50 000 particles -------------------------------------------
def plane_strain_energy(p, pressure, material):
    """U = p^2 (1 - nu^2) W H t / (2 E) of the continuum the packing stands for."""
    return pressure ** 2 * (1 - material.nu ** 2) * p.width * p.height * material.thickness / (2 * material.E)


def test_condition1_200_particles_static_relaxed_and_dynamic(pack200):
    p = pack200
    assert p.n == 200 and p.area_fraction == pytest.approx(1.0, rel=1e-12)
    run = calibration_scene(p, loading=Pressure(1e6, ramp_steps=2000)).build()   # FE quasi-static platens
    s = run.solve_static()
    assert s["reaction_bottom"] == pytest.approx(s["applied_force"], rel=1e-6)
    assert s["energy_platens"] > 0 and s["energy_interface"] > 0
    # an uncalibrated network: the same order as the continuum, not equal to it
    assert 0.5 < s["energy_bonds"] / plane_strain_energy(p, 1e6, ROCK) < 2.0
    run.relax(tol=1e-6)
    e = run.energy()
    assert finite(run)
    assert e["bond_energy"] == pytest.approx(s["energy_bonds"], rel=1e-3)
    assert e["interface_energy"] == pytest.approx(s["energy_interface"], rel=1e-3)
    assert e["platen_energy"] == pytest.approx(s["energy_platens"], rel=1e-3)
    assert run.reaction_bottom() == pytest.approx(s["applied_force"], rel=1e-4)
    # undamped dynamics with FE explicit platens
    dyn = calibration_scene(p, platens=PlatenSpec(model="fe-dynamic"), loading=Pressure(1e6, ramp_steps=1000)).build()
    rec = dyn.run(20_000, record_every=1000)
    assert finite(dyn)
    assert rec["kinetic_energy"].max() > 1e-4 * rec["boundary_work"][-1]  # it really moves
    assert np.max(np.abs(rec["residual_fraction"])) < LINEAR


@pytest.mark.slow
def test_condition1_50000_particles_static_solve_and_steps():
    p = condition1(50_000)
    assert p.n == 50_000 and p.info["converged"]
    run = calibration_scene(p, platens=PlatenSpec(model="fe-dynamic"), loading=Pressure(1e6, ramp_steps=200)).build()
    s = run.solve_static()
    assert s["reaction_bottom"] == pytest.approx(s["applied_force"], rel=1e-6)
    assert 0.5 < s["energy_bonds"] / plane_strain_energy(p, 1e6, ROCK) < 2.0
    rec = run.run(300, record_every=100)
    assert finite(run)
    assert rec["boundary_work"][-1] > 0
    assert np.max(np.abs(rec["residual_fraction"])) < LINEAR


# ----- time step at 0.95 and 1.05 of the limit --------------------------------------------
def test_dt_above_the_limit_is_refused_naming_both_numbers(pack200, bonded_sim):
    p = pack200
    sim, _ = bonded_sim(p.x, p.y, p.r, ROCK, p.default_gap, contacts=False)
    crit = sim.dt_crit
    with pytest.raises(InputError) as e:
        sim.dt = 1.05 * crit
    assert mentions(str(e.value), 1.05 * crit, 1e-5) and mentions(str(e.value), crit, 1e-5)
    assert sim.dt == pytest.approx(0.8 * crit)   # the refused value was not kept
    with pytest.raises(InputError) as e:
        bonded_sim(p.x, p.y, p.r, ROCK, p.default_gap, contacts=False, dt=1.05 * crit)
    assert mentions(str(e.value), 1.05 * crit, 1e-5) and mentions(str(e.value), crit, 1e-5)
    # coupled: the particles' dt is checked against the coupled limit
    run = calibration_scene(pack200, platens=PlatenSpec(model="fe-dynamic")).build()
    with pytest.raises(InputError) as e:
        run.dem.dt = 1.05 * run.dt_crit
    assert mentions(str(e.value), 1.05 * run.dt_crit, 1e-5) and mentions(str(e.value), run.dt_crit, 1e-5)
    with pytest.raises(InputError, match="safety"):
        calibration_scene(pack200, safety=1.05).build()


def test_coupled_dt_above_the_limit_is_refused(pack200):
    run = calibration_scene(pack200, platens=PlatenSpec(model="rigid")).build()
    with pytest.raises(InputError) as e:
        run.dt = 1.05 * run.dt_crit
    assert mentions(str(e.value), 1.05 * run.dt_crit, 1e-5) and mentions(str(e.value), run.dt_crit, 1e-5)


def test_dt_at_095_of_the_limit_runs_bounded_with_the_ledger_closed(pack200, bonded_sim):
    p = pack200
    sim, _ = bonded_sim(p.x, p.y, p.r, ROCK, p.default_gap, contacts=False)
    sim.dt = 0.95 * sim.dt_crit
    bottom = p.y - p.r < (p.y - p.r).min() + p.default_gap
    top = p.y + p.r > (p.y + p.r).max() - p.default_gap
    sim.fix(bottom, dofs=("y",))
    sim.fix(np.flatnonzero(bottom)[0], dofs=("x",))
    sim.set_load(top, fy=-1e5 / top.sum())      # sudden load: undamped waves
    rec = sim.run(20_000, record_every=1000)
    assert finite(sim)
    assert rec["kinetic_energy"].max() > 0.1 * rec["boundary_work"][-1]
    assert np.max(np.abs(residual_fraction(rec))) < LINEAR
    # coupled, FE explicit platens at 0.95 of the coupled limit
    run = calibration_scene(p, platens=PlatenSpec(model="fe-dynamic"), loading=Pressure(1e6, ramp_steps=1000),
                            safety=0.95).build()
    assert run.dt == pytest.approx(0.95 * run.dt_crit, rel=1e-12)
    rec = run.run(20_000, record_every=1000)
    assert finite(run)
    assert np.max(np.abs(rec["residual_fraction"])) < LINEAR


# ----- steel-to-rock stiffness ratio 1000 -------------------------------------------------
def test_platens_1000_times_stiffer_than_rock(pack200):
    p = pack200
    stiff = PlatenSpec(model="fe-dynamic", E=1000 * ROCK.E)
    steel = calibration_scene(p, platens=PlatenSpec(model="fe-dynamic")).build()
    rigid = calibration_scene(p, platens=PlatenSpec(model="rigid")).build()
    run = calibration_scene(p, platens=stiff, loading=Pressure(1e6, ramp_steps=2000)).build()
    # steel platens already limit the step; 1000 x rock shrinks it by sqrt(E ratio)
    assert steel.dt < rigid.dt
    assert run.dt / steel.dt == pytest.approx(math.sqrt(210e9 / (1000 * ROCK.E)), rel=0.05)
    rec = run.run(20_000, record_every=2000)
    assert finite(run)
    assert rec["boundary_work"][-1] > 0
    assert np.max(np.abs(rec["residual_fraction"])) < LINEAR
    # the coupled static solve approaches the rigid-platen answer
    s_rigid = rigid.solve_static()
    s_steel = steel.solve_static()
    s_stiff = calibration_scene(p, platens=PlatenSpec(model="fe-static", E=1000 * ROCK.E)).build().solve_static()
    assert s_stiff["reaction_bottom"] == pytest.approx(s_stiff["applied_force"], rel=1e-6)
    # within 2e-3; what is left (7e-4, the same at 1e6 x rock) is the FE top platen's freedom to
    # tilt (one face node pinned in x), which the rigid platen (rotation fixed) does not have
    assert s_stiff["energy_dem"] == pytest.approx(s_rigid["energy_dem"], rel=2e-3)
    assert abs(s_stiff["energy_dem"] - s_rigid["energy_dem"]) < 0.5 * abs(s_steel["energy_dem"] - s_rigid["energy_dem"])
    assert s_stiff["energy_platens"] < 0.02 * s_steel["energy_platens"]   # platen strain ~ 1/E


# ----- zero friction with breakable bonds ------------------------------------------------
def test_zero_friction_with_breakable_bonds(pack200):
    mat = Material(E=30e9, friction_angle=0.0, contact_friction=0.0, tensile_strength=5e6, cohesion=15e6)
    assert mat.mu == 0.0 and mat.tan_phi == 0.0
    run = Scene(pack200, mat, platens=PlatenSpec(model="rigid"), loading=Velocity(-0.02, ramp_steps=500)).build()
    assert run.dem.contacts  # breakable bonds: the contact search is on
    rec = run.run(12_000, record_every=1000)
    assert finite(run)
    b = run.dem.bonds
    assert np.count_nonzero(b.state) > 0.5 * b.n   # the specimen failed
    assert rec["fracture_dissipation"][-1] > 0
    assert np.all(rec["friction_dissipation"] == 0.0)
    assert np.max(np.abs(rec["residual_fraction"])) < BREAKING


def test_open_frictional_interface_contact_books_no_friction():
    r = 1e-3
    p = Packing(np.array([5e-3]), np.array([r]), np.array([r]), 0.01, 0.02)
    run = Scene(p, ROCK, platens=PlatenSpec(model="rigid"), loading=Velocity(0.0), interface="frictional",
                interface_friction=0.0, contacts=True, faces=(0.0, 0.02)).build()
    assert run.iface["p"].size == 1   # resting on the floor, zero force
    run.dem.v[0, 0] = 1.0             # slides along it
    run.run(1000)
    e = run.energy()
    assert run.dem.v[0, 0] == 1.0     # no force acted
    assert e["friction_dissipation"] == 0.0
    assert e["kinetic_energy"] == pytest.approx(0.5 * run.dem.m[0, 0], rel=1e-12)


# ----- every bond broken: free granular flow ---------------------------------------------
def granular_collapse(friction_angle, safety=0.8):
    """A column of 90 grains (1.2 cm x 3 cm) with every bond broken, released under gravity
    in a closed box of fixed discs 5 cm x 5 cm. Soft grains (E = 10 MPa) so that 0.1 s of
    flow takes ~10^4 steps."""
    R = 1e-3
    g = random_packing(90, 0.012, 0.03, radius=R, std=0.15 * R, seed=2)
    xs = np.arange(-R, 0.05 + 2 * R, 2 * R)
    ys = np.arange(R, 0.05, 2 * R)
    wx = np.concatenate([xs, np.full(ys.size, xs[0]), np.full(ys.size, xs[-1]), xs[1:-1]])
    wy = np.concatenate([np.full(xs.size, -R), ys, ys, np.full(xs.size - 2, ys[-1])])
    x, y = np.concatenate([g.x, wx]), np.concatenate([g.y, wy])
    r = np.concatenate([g.r, np.full(wx.size, R)])
    mat = Material(E=1e7, rho=2500.0, friction_angle=friction_angle)
    b = install_bonds(x, y, r, gap=0.05 * R)
    baseline_stiffness(b, mat)
    b.set_strength(mat)
    b.state[:] = BROKEN_TENSILE
    sim = Simulation(x, y, r, b, mat, contacts=True, gravity=(0.0, -9.81), safety=safety)
    sim.fix(np.arange(g.n, x.size))
    rec = sim.run(int(0.1 / sim.dt), record_every=int(0.1 / sim.dt) // 10)
    box = (xs[0], xs[-1], -R, ys[-1])
    return g, sim, rec, box


def check_flow(g, sim, rec, box):
    assert finite(sim)
    q = sim.q[:, :g.n]
    assert np.all((q[0] > box[0]) & (q[0] < box[1]) & (q[1] > box[2]) & (q[1] < box[3]))  # contained
    assert q[0].max() > g.x.max() + 0.01                 # the column collapsed sideways
    assert rec["boundary_work"][-1] > 0                  # gravity did work
    assert rec["kinetic_energy"].max() > 0.3 * rec["boundary_work"][-1]


def test_every_bond_broken_frictionless_granular_flow():
    g, sim, rec, box = granular_collapse(0.0)
    check_flow(g, sim, rec, box)
    assert np.all(rec["friction_dissipation"] == 0.0)
    assert np.max(np.abs(residual_fraction(rec))) < GRANULAR


def test_every_bond_broken_frictional_granular_flow_at_small_safety():
    g, sim, rec, box = granular_collapse(30.0, safety=0.2)
    check_flow(g, sim, rec, box)
    assert rec["friction_dissipation"][-1] > 0.1 * rec["boundary_work"][-1]
    assert np.max(np.abs(residual_fraction(rec))) < GRANULAR


def test_every_bond_broken_frictional_granular_flow_at_default_safety():
    g, sim, rec, box = granular_collapse(30.0)
    check_flow(g, sim, rec, box)
    assert np.max(np.abs(residual_fraction(rec))) < GRANULAR


# ----- one particle ------------------------------------------------------------------------
def one_disc_sim(contacts):
    r = np.array([1e-3])
    b = install_bonds(np.zeros(1), np.zeros(1), r, gap=5e-5)
    assert b.n == 0
    return Simulation(np.zeros(1), np.zeros(1), r, b, ROCK, contacts=contacts)


def test_single_disc_with_contacts_runs_and_conserves_energy():
    sim = one_disc_sim(contacts=True)
    assert np.isfinite(sim.dt) and sim.dt > 0
    v0 = np.array([1.0, -0.5, 40.0])
    sim.v[:, 0] = v0
    ke0 = 0.5 * float(np.sum(sim.m[:, 0] * v0 ** 2))
    sim.run(5000)
    assert np.all(sim.v[:, 0] == v0)
    assert sim.q[:, 0] == pytest.approx(v0 * sim.time, rel=1e-9)
    e = sim.energy()
    assert e["kinetic_energy"] == pytest.approx(ke0, rel=1e-12)
    assert e["residual"] == pytest.approx(-ke0, rel=1e-12)  # only the velocity given by hand
    for k in ("contact_energy", "friction_dissipation", "damping_dissipation", "boundary_work"):
        assert e[k] == 0.0


def test_single_disc_without_contacts_is_refused_with_a_clear_message():
    with pytest.raises(InputError, match=r"(?i)time scale|spring|contact"):
        one_disc_sim(contacts=False)


def test_single_disc_without_supports_is_refused_with_a_clear_message():
    r = 1e-3
    p = Packing(np.array([5e-3]), np.array([5e-3]), np.array([r]), 0.01, 0.01)
    with pytest.raises(InputError, match="no bonded particle touches the bottom or the top"):
        Scene(p, ROCK, platens=None, contacts=True).build()


def test_single_disc_between_platens_with_default_contacts_runs():
    r = 1e-3
    p = Packing(np.array([5e-3]), np.array([r]), np.array([r]), 0.01, 0.002)
    run = Scene(p, ROCK, platens=PlatenSpec(model="rigid"), loading=Pressure(1e6, ramp_steps=200)).build()
    rec = run.run(5000, record_every=500)
    assert finite(run)
    assert np.max(np.abs(rec["residual_fraction"])) < LINEAR


def test_single_disc_pressed_between_platens_conserves_energy():
    r = 1e-3
    p = Packing(np.array([5e-3]), np.array([r]), np.array([r]), 0.01, 0.002)
    run = Scene(p, ROCK, platens=PlatenSpec(model="rigid"), loading=Pressure(1e6, ramp_steps=200),
                contacts=True).build()
    rec = run.run(20_000, record_every=2000)
    assert finite(run)
    assert np.max(np.abs(rec["residual_fraction"])) < LINEAR
    assert rec["interface_energy"][-1] > 0


def test_single_disc_pressed_between_platens_relaxes():
    r = 1e-3
    p = Packing(np.array([5e-3]), np.array([r]), np.array([r]), 0.01, 0.002)
    run = Scene(p, ROCK, platens=PlatenSpec(model="rigid"), loading=Pressure(1e6, ramp_steps=200),
                contacts=True).build()
    run.relax(tol=1e-6, max_steps=20_000)
    e = run.energy()
    assert e["damping_dissipation"] >= 0
    assert abs(e["residual_fraction"]) < LINEAR
    assert run.reaction_bottom() == pytest.approx(1e6 * p.width, rel=1e-4)


# ----- a particle touching nothing ----------------------------------------------------------
def test_isolated_disc_keeps_its_velocity(pack200):
    p = pack200
    far = Packing(np.append(p.x, 1.5 * p.width), np.append(p.y, 0.5 * p.height), np.append(p.r, p.r[0]),
                  2.0 * p.width, p.height)  # a box that holds it, the platens as wide
    k = p.n
    faces = ((p.y - p.r).min(), (p.y + p.r).max())
    run = Scene(far, ROCK, platens=PlatenSpec(model="rigid"), loading=Pressure(1e6, ramp_steps=1000),
                contacts=True, faces=faces).build()
    sim = run.dem
    v0 = np.array([0.3, -0.2, 5.0])
    sim.v[:, k] = v0
    ke0 = 0.5 * float(np.sum(sim.m[:, k] * v0 ** 2))
    rec = run.run(4000, record_every=500)
    assert finite(run)
    assert np.all(sim.v[:, k] == v0)
    assert sim.q[:, k] - sim.q0[:, k] == pytest.approx(v0 * sim.time, rel=1e-9)
    assert k not in run.iface["p"]
    assert k not in sim.contact_arrays["i"] and k not in sim.contact_arrays["j"]
    assert sim.rebuilds > 1          # the search ran while it moved
    # the ledger closes but for the kinetic energy given by hand
    W = rec["boundary_work"]
    assert W[-1] > 0
    assert np.max(np.abs(rec["residual"] + ke0)) < LINEAR * W[-1]


def top_interface_open(run):
    """Every interface contact of the top platen has a non-negative opening (no force)."""
    pl, it = run.pl, run.iface
    *_, dist = itf.contact_frames(run.dem.q, it["p"], it["face"], pl.face_start, pl.face_sign, pl.fX0,
                                  pl.fowner, pl.q, pl.q0)
    top = it["face"] == 1
    return bool(top.any() and np.all(dist[top] - run.dem.r[it["p"][top]] - it["g0"][top] >= 0.0))


# ----- a platen that loses contact ------------------------------------------------------------
@pytest.mark.parametrize("model", ["rigid", "fe-dynamic"])
def test_top_platen_lifting_off_the_specimen(pack200, model):
    run = Scene(pack200, ROCK, platens=PlatenSpec(model=model), loading=Velocity(-0.02, ramp_steps=200)).build()
    run.run(2000)
    assert run.pl.total_face_force("top")[1] > 1e5       # compressed
    run.pl.vpres[1, run.pl.top_face_nodes] = 0.05          # now pulled upward, away from the specimen
    force, opened = [], []
    for _ in range(60):
        run.run(50)
        force.append(run.pl.total_face_force("top"))
        opened.append(top_interface_open(run))
    force = np.array(force)
    assert finite(run)
    assert all(opened[-30:])                               # separated: every top contact open
    # FE platens: the face force sums -K u over the body too, zero to round-off
    assert np.all(np.abs(force[-30:]) <= 1e-12 * np.abs(force[:, 1]).max())
    assert np.abs(force[:, 1]).max() > 1e5 and np.all(np.isfinite(force))
    assert np.all(run.pl.q[1, run.pl.top_face_nodes] > run.pl.q0[1, run.pl.top_face_nodes])
    e = run.energy()
    assert abs(e["residual_fraction"]) < BREAKING
    run.run(1000)                                          # the run goes on
    assert finite(run) and top_interface_open(run)


def test_top_platen_lifted_beyond_the_skin_finds_the_specimen_again(pack200):
    """Lifted 3 skins off the specimen and driven back, the platen presses it again: its
    face discs stay interface candidates while it is away."""
    run = Scene(pack200, ROCK, platens=PlatenSpec(model="rigid"), loading=Velocity(-0.02, ramp_steps=200)).build()
    run.run(2000)
    before = run.pl.total_face_force("top")[1]
    top = run.pl.top_face_nodes
    run.pl.vpres[1, top] = 0.5
    run.run(3000)
    assert run.pl.q[1, top].mean() - run.pl.q0[1, top].mean() > 3 * run.dem.skin
    assert top_interface_open(run)
    run.pl.vpres[1, top] = -0.5
    run.run(6000)
    assert finite(run) and not top_interface_open(run)
    assert run.pl.total_face_force("top")[1] > 10 * before  # driven well past where it left
    assert abs(run.energy()["residual_fraction"]) < BREAKING


# ----- watchdog -------------------------------------------------------------------------------
def test_watchdog_stops_a_run_with_dt_beyond_the_limit(pack200, bonded_sim):
    p = pack200
    sim, _ = bonded_sim(p.x, p.y, p.r, ROCK, p.default_gap, contacts=False)
    rng = np.random.default_rng(4)
    sim.v[:2] = rng.normal(0.0, 1e-3, size=(2, sim.n))
    sim._dt = 10 * sim.dt_crit           # past the setter's check, on purpose
    with pytest.raises(SimulationError) as e:
        sim.run(100_000)
    msg = str(e.value)
    assert sim.step_count < 1000         # at once, not after the requested steps
    step = int(re.search(r"step (\d+)", msg).group(1))
    assert step == sim.step_count
    k = int(re.search(r"particle (\d+)", msg).group(1))
    speed = np.hypot(sim.v[0], sim.v[1])
    assert not np.isfinite(speed[k]) or speed[k] == np.nanmax(speed)  # the fastest (or a non-finite) disc
    assert mentions(msg, sim.dt, 1e-3) and mentions(msg, sim.dt_crit, 1e-3)   # the likely cause
    assert "safety" in msg


def coincident_pair_sim(pack, k=57):
    """The packing with a disc placed on top of disc k (same centre), not bonded to it."""
    b = install_bonds(pack.x, pack.y, pack.r, pack.default_gap)
    baseline_stiffness(b, ROCK)
    x, y, r = np.append(pack.x, pack.x[k]), np.append(pack.y, pack.y[k]), np.append(pack.r, pack.r[k])
    return Simulation(x, y, r, b, ROCK, contacts=True)


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_watchdog_stops_a_run_with_coincident_unbonded_discs(pack200):
    k = 57
    sim = coincident_pair_sim(pack200, k)
    with pytest.raises(SimulationError) as e:
        sim.run(1000)
    msg = str(e.value)
    assert sim.step_count < 10
    assert int(re.search(r"step (\d+)", msg).group(1)) == sim.step_count
    assert int(re.search(r"particle (\d+)", msg).group(1)) in (k, pack200.n)


def test_watchdog_names_the_overlap_of_coincident_unbonded_discs(pack200):
    sim = coincident_pair_sim(pack200, 57)
    with pytest.raises(SimulationError) as e:
        sim.run(1000)
    msg = str(e.value)
    assert "overlap" in msg and "nan" not in msg.lower()


def test_watchdog_stops_a_run_with_a_huge_unbonded_overlap(pack200):
    p = pack200
    k = 100
    b = install_bonds(p.x, p.y, p.r, p.default_gap)
    baseline_stiffness(b, ROCK)
    R = p.r[k]
    x, y, r = np.append(p.x, p.x[k] + 0.1 * R), np.append(p.y, p.y[k]), np.append(p.r, R)
    with pytest.raises((SimulationError, InputError)) as e:
        sim = Simulation(x, y, r, b, ROCK, contacts=True)
        sim.run(2000)
    msg = str(e.value)
    assert re.search(rf"particle (?:{k}|{p.n})\b", msg)
    assert "overlap" in msg


def coupled_run_at(pack, factor):
    """A coupled run (rigid platens, sudden 1 MPa) stepped at factor x dt_crit, past the checks."""
    run = calibration_scene(pack, platens=PlatenSpec(model="rigid")).build()
    bad = factor * run.dt_crit
    if "dt" in vars(run):  # a plain attribute (today): the coupled loop steps with it
        run.dt = bad
    else:                  # a guarded property: write past its check, as for Simulation
        run.dem._dt = bad
    return run, bad


def test_coupled_watchdog_stops_an_unstable_run(pack200):
    run, bad = coupled_run_at(pack200, 10)
    with pytest.raises(SimulationError) as e:
        run.run(100_000)
    msg = str(e.value)
    assert run.dem.step_count < 1000
    assert int(re.search(r"step (\d+)", msg).group(1)) == run.dem.step_count
    k = int(re.search(r"particle (\d+)", msg).group(1))
    speed = np.hypot(run.dem.v[0], run.dem.v[1])
    assert not np.isfinite(speed[k]) or speed[k] == np.nanmax(speed)  # the fastest (or a non-finite) disc


def test_coupled_watchdog_names_the_time_step_in_use(pack200):
    run, bad = coupled_run_at(pack200, 10)
    with pytest.raises(SimulationError) as e:
        run.run(100_000)
    msg = str(e.value)
    used = run.dem.time / run.dem.step_count
    assert used == pytest.approx(bad, rel=1e-9)
    assert mentions(msg, used, 1e-3) and mentions(msg, run.dt_crit, 1e-3)


# ----- quasi-static FE platens: the ledger -------------------------------------------------
@pytest.mark.parametrize("ramp, bound, interface", [(1000, LINEAR, "frictionless"), (1, BREAKING, "frictionless"),
                                                   (1000, LINEAR, "frictional"), (1000, LINEAR, "bonded")])
def test_fe_static_platens_close_the_ledger(pack200, ramp, bound, interface):
    """Massless platens jump to equilibrium after every step: the jumps' dissipation is
    booked (platen damping), their tangential motion goes into the interface's shear
    springs at once, and the ledger closes, ramped (measured 1e-5 .. 3e-5) or sudden
    (1.5e-3: half the first jump's work is dissipated, as for any dead load)."""
    run = calibration_scene(pack200, platens=PlatenSpec(model="fe-static"), interface=interface,
                            loading=Pressure(1e6, ramp_steps=ramp)).build()
    rec = run.run(3000, record_every=500)
    assert finite(run)
    assert np.all(rec["damping_dissipation"] > 0)
    assert np.max(np.abs(rec["residual_fraction"])) < bound


def test_loads_time_steps_and_relaxation_limits_are_checked(pack200):
    """Bad loads, a non-finite time step, relaxation limits that cannot work, rigid platens
    against the FE reference and a load on a DOF nothing resists: refused by name."""
    from brittle.calibration.energy import reference_key
    from brittle.dem import static

    for bad, match in ((lambda: Pressure(0.0), "value=0.0"), (lambda: Velocity(math.nan), "value=nan"),
                       (lambda: Pressure(1e6, ramp_steps=-1), "ramp_steps=-1"),
                       (lambda: Velocity(-1.0, ramp_time=math.inf), "ramp_time=inf")):
        with pytest.raises(InputError, match=match):
            bad()
    b = install_bonds(pack200.x, pack200.y, pack200.r, pack200.default_gap, ROCK.thickness)
    baseline_stiffness(b, ROCK)
    for dt in (math.nan, -math.inf, 0.0):
        with pytest.raises(InputError, match="dt="):
            Simulation(pack200.x, pack200.y, pack200.r, b, ROCK, dt=dt)
    sim = Simulation(pack200.x, pack200.y, pack200.r, b, ROCK)
    with pytest.raises(InputError, match="check_every=0"):
        sim.relax(check_every=0)
    with pytest.raises(InputError, match="max_steps=100 must exceed"):
        sim.relax(max_steps=100, check_every=100)
    rigid = calibration_scene(pack200, platens=PlatenSpec(model="rigid"), loading=Pressure(1e6))
    with pytest.raises(InputError, match="model='rigid'"):
        reference_key(rigid)
    K = static.spring_stiffness(2, np.array([0.0, 1.0]), np.zeros(2), np.array([0]), np.array([1]),
                                np.array([0.5]), np.array([1.0]), np.array([0.0]))
    f = np.zeros(6)
    f[2] = 1.0  # a moment on disc 0, whose rotation no shear spring resists (ks = 0)
    with pytest.raises(static.MechanismError, match="particle 0 carries a load on a DOF without stiffness"):
        static.solve_supported(K, f, np.array([True, True, False, False, True, True]))


def test_fe_and_calibration_inputs_are_checked():
    """Unit direction of a pressure, platen mesh counts, meshing iterations, study options
    and CSV columns: refused by name, not silently used."""
    from brittle.calibration.study import Options
    from brittle.coupling.output import write_csv
    from brittle.fem.elasticity import edge_pressure_forces
    from brittle.fem.mesh import Layer, mesh_to_target

    with pytest.raises(InputError, match="direction=.* must be a unit vector"):
        edge_pressure_forces(np.zeros((2, 2)), np.array([[0, 1]]), 1e6, (0.0, -2.0))
    with pytest.raises(InputError, match="elements_along_width=1"):
        PlatenSpec(elements_along_width=1)
    with pytest.raises(InputError, match="max_iter=0"):
        mesh_to_target(0.1, [Layer("s", 0.0, 0.1)], 2000, "s", max_iter=0)
    for bad, match in ((dict(relax_runs=-1), "relax_runs=-1"), (dict(interface="glued"), "interface='glued'"),
                       (dict(relax_tol=0.0), "relax_tol=0.0")):
        with pytest.raises(InputError, match=match):
            Options(**bad)
    assert Options(two_parameter_nu=0.0).two_parameter_nu == 0.0  # a Poisson ratio of 0 is one
    with pytest.raises(InputError, match="unequal length"):
        write_csv("/nonexistent/x.csv", {"a": [1, 2], "b": [1]})


# ----- the Python API refuses what a scene file refuses, naming the parameter ----------------
@pytest.mark.parametrize("make, match", [
    (lambda p: Scene(None), r"packing=None must be a Packing"),
    (lambda p: Scene(p, gravity=-9.81), r"gravity=-9.81 must be \(gx, gy\)"),
    (lambda p: Scene(p, material={"E": 30e9}), r"material=.* must be a Material"),
    (lambda p: Scene(p, calibration=np.ones(3)).build(), r"calibration: shape \(3,\) for \d+ bonds"),
    (lambda p: Scene(p, loading=Pressure(-1e6)), r"Pressure\(-1e\+06\) pulls the platen off.*'frictionless'"),
    (lambda p: Scene(p, loading=Velocity(0.1), interface="frictional"), r"Velocity\(0.1\) pulls the platen off"),
    (lambda p: Scene(p, interface_friction=0.3), r"interface_friction=0.3 is not used by interface='frictionless'"),
    (lambda p: Scene(p, platens=None, interface="bonded"), r"not used with platens=None"),
    (lambda p: Scene(p, safety=1e-300).build(), r"safety=1e-300 is outside the allowed range \[0.001, 1\]"),
    (lambda p: Scene(p, platens=PlatenSpec(model="rigid"), loading=Velocity(-1e4)).build(),
     r"prescribed velocity 1e\+04 m/s moves the driven body .* \(dt = .* lower the loading velocity below"),
    (lambda p: PlatenSpec(model="rigid", E=2e11), r"platen E=2.*not used by a rigid platen"),
    (lambda p: PlatenSpec(E=200.0), r"platen E=200.0 is outside the allowed range \[1e\+06, 1e\+15\] Pa"),
    (lambda p: Material(rho=2.5), r"rho=2.5 is outside the allowed range \[100, "),
    (lambda p: Material(tensile_strength=3.0), r"tensile_strength=3.0 Pa; allowed: >= 1000 Pa"),
])
def test_the_api_refuses_meaningless_scenes_naming_the_parameter(make, match, pack200):
    with pytest.raises(InputError, match=match):
        make(pack200)


def test_suspect_scenes_are_warned_of(pack200):
    from brittle.checks import BrittleWarning

    with pytest.warns(BrittleWarning, match=r"the discs span 0.1 m of the box width 0.2 m \(50%\)"):
        Scene(Packing(pack200.x, pack200.y, pack200.r, 0.2, pack200.height), ROCK,
              platens=PlatenSpec(model="rigid")).build()
    with pytest.warns(BrittleWarning, match=r"fracture_energy=50 J/m\^2 is not used by brittle bonds"):
        Scene(pack200, Material(E=30e9, tensile_strength=3e6, fracture_energy=50.0))
    with pytest.warns(BrittleWarning, match=r"friction_angle=0.5 deg: below 1 degree, an angle in radians"):
        Material(friction_angle=0.5)
    with pytest.warns(BrittleWarning, match=r"Pressure value=5.0 Pa: below 1000 Pa"):
        Pressure(5.0)


def test_a_checkpoint_is_refused_when_its_folder_is_a_file_or_its_json_is_damaged(pack200, tmp_path):
    run = Scene(pack200, ROCK, platens=PlatenSpec(model="rigid")).build()
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(InputError, match=r"save_checkpoint path=.*a_file/ck.npz.*is a file, not a folder"):
        run.save_checkpoint(tmp_path / "a_file" / "ck.npz")
    good = dict(np.load(run.save_checkpoint(tmp_path / "ck.npz")))
    np.savez(tmp_path / "bad.npz", **{**good, "history": np.array("{not json")})
    with pytest.raises(InputError, match=r"bad.npz': its history is not JSON"):
        run.load_checkpoint(tmp_path / "bad.npz")
