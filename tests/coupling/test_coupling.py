"""Coupling consistency: particles against FE steel platens (issue: coupling layer)."""
import math

import numpy as np
import pytest

from brittle.coupling.platens import PlatenSpec
from brittle.coupling.scene import Pressure, Scene, Velocity, calibration_scene
from brittle.dem.material import Material
from brittle.dem.packing import Packing

SIZE = 0.01


@pytest.fixture(scope="module")
def pack(dense_pack):
    return dense_pack(200, SIZE, seed=3)


def platen(model):
    """Platens of `model`, FE ones on a mesh of 10 elements (a rigid platen has none)."""
    return PlatenSpec(model=model, elements_along_width=None if model == "rigid" else 10)


def scene(pack, model, **kw):
    kw.setdefault("loading", Pressure(1e6, ramp_steps=1000))
    return calibration_scene(pack, platens=platen(model), **kw).build()


@pytest.mark.parametrize("model", ["rigid", "fe-static"])
def test_action_reaction_every_step(pack, model):
    run = scene(pack, model)
    loaded = 0
    for _ in range(300):
        run.run(1)
        on_particles = run.dem.f[:2].sum(axis=1)  # bonds cancel; what is left is the interface
        on_platens = run.pl.f[:2].sum(axis=1)
        scale = np.abs(run.pl.f[:2]).sum()
        loaded += scale > 0
        # round-off of the bond sums scales with the particle forces
        assert np.all(np.abs(on_particles + on_platens) <= 1e-12 * (scale + np.abs(run.dem.f[:2]).sum()))
    assert loaded > 100


def test_undamped_coupled_run_conserves_energy(pack):
    # a sudden load: waves go on; the error is O(dt^2) from contacts opening and closing
    run = scene(pack, "fe-dynamic", loading=Pressure(1e6), safety=0.3)
    rec = run.run(100_000, record_every=5000)
    W = rec["boundary_work"]
    assert W[-1] > 0
    assert np.max(np.abs(rec["residual"])) < 5e-3 * W[-1]
    assert rec["kinetic_energy"].max() > 0.05 * W[-1]  # really dynamic


@pytest.mark.parametrize("model", ["rigid", "fe-dynamic"])
def test_dynamic_relaxation_reaches_static_solution(pack, model):
    run = scene(pack, model)
    s = run.solve_static()
    assert s["reaction_bottom"] == pytest.approx(s["applied_force"], rel=1e-10)
    run.relax(tol=1e-9)
    e = run.energy()
    assert e["bond_energy"] == pytest.approx(s["energy_bonds"], rel=1e-3)
    assert e["interface_energy"] == pytest.approx(s["energy_interface"], rel=1e-3)
    assert run.reaction_bottom() == pytest.approx(s["applied_force"], rel=1e-6)


def test_stiff_fe_platens_give_rigid_answer_and_models_agree(pack):
    rigid = scene(pack, "rigid").solve_static()
    stiff = calibration_scene(pack, platens=PlatenSpec(model="fe-static", E=210e12, elements_along_width=10),
                              loading=Pressure(1e6)).build().solve_static()
    assert stiff["energy_dem"] == pytest.approx(rigid["energy_dem"], rel=1e-3)
    relaxed = {}
    for model in ("fe-static", "fe-dynamic"):
        run = scene(pack, model)
        run.relax(tol=1e-7)
        relaxed[model] = run.energy()
    for key in ("bond_energy", "interface_energy", "platen_energy"):
        assert relaxed["fe-static"][key] == pytest.approx(relaxed["fe-dynamic"][key], rel=1e-3)


def test_hex_specimen_between_frictionless_platens_matches_lattice(hex_platen_scene, hex_interior):
    """Interior bonds: the lattice energy density 1/2 lambda tr(e)^2 + mu e:e (docs/theory.md, 'Closed forms',
    lambda = sqrt3/4 (kn - ks), mu = sqrt3/4 (kn + ks)) at the interior strain; interface
    springs: F^2/(2 kn_i) per face disc with F = p W t / columns; the whole specimen within
    2 % above sigma^2 W_l H / (2 E_2D), sigma = p W / W_l on the lattice width W_l (the free
    edges' softer boundary layer makes the difference)."""
    p, pressure = hex_platen_scene.packing, hex_platen_scene.loading.value
    a = p.info["spacing"]
    run = hex_platen_scene.build()
    s = run.solve_static()
    b = run.dem.bonds
    kn, ks = b.kn[0], b.ks[0]
    nc = p.info["columns"]
    inside = hex_interior(p, b, s["u"])
    eps = inside.strain
    lam, mu = math.sqrt(3) / 4 * (kn - ks), math.sqrt(3) / 4 * (kn + ks)
    w = 0.5 * lam * np.trace(eps) ** 2 + mu * np.sum(eps * eps)
    assert inside.energy[inside.bonds].sum() == pytest.approx(w * inside.area, rel=5e-3)
    it = run.iface
    assert it["p"].size == 2 * nc
    F = pressure * p.width / nc
    assert s["energy_interface"] == pytest.approx(it["p"].size * F ** 2 / (2 * it["kn"][0]), rel=2e-2)
    E2d = 2 * math.sqrt(3) * kn * (kn + ks) / (3 * kn + ks)
    sigma = pressure * p.width / (nc * a)  # the load p W t spread over the lattice's width
    whole = sigma ** 2 / (2 * E2d) * nc * a * (p.y.max() - p.y.min())
    assert whole < s["energy_bonds"] < 1.02 * whole  # free edges: a softer boundary layer


def test_dropped_disc_contact_duration():
    r = 1e-3
    mat = Material(E=30e9, nu=0.25)
    # 0.1 r above the floor: beyond the installation gap (0.05 r), found by the contact search
    p = Packing(np.array([5e-3]), np.array([r + 0.1 * r]), np.array([r]), 0.01, 0.02)
    run = Scene(p, mat, platens=PlatenSpec(model="rigid"), loading=Velocity(0.0), contacts=True,
                safety=0.02, faces=(0.0, 0.02)).build()
    assert run.iface["p"].size == 0
    v0 = 2.0
    run.dem.v[1, 0] = -v0
    touching = []
    for _ in range(8000):
        run.run(1)
        touching.append(run.energy()["interface_energy"] > 0)
    touching = np.array(touching)
    assert touching.any() and not touching[-1]
    duration = touching.sum() * run.dt
    m, k = run.dem.m[0, 0], 2 * mat.E * mat.thickness
    assert duration == pytest.approx(math.pi * math.sqrt(m / k), rel=1e-2)
    assert run.dem.v[1, 0] == pytest.approx(v0, rel=1e-2)  # elastic rebound


@pytest.mark.parametrize("model", ["rigid", "fe-dynamic"])
def test_servo_holds_the_target_stress(pack, model):
    from brittle.coupling.scene import Servo

    mat = Material(E=30e9, nu=0.3)
    probe = scene(pack, model)
    gain = 0.3 * SIZE / (mat.E * probe.dt * 50)  # gain E dt every / H = 0.3
    run = calibration_scene(pack, platens=platen(model),
                            loading=Servo(1e6, gain, every=50), local_damping=0.7).build()
    run.run(20_000)
    assert run.reaction_bottom() / SIZE == pytest.approx(1e6, rel=1e-2)
    static = scene(pack, model).solve_static()
    assert run.energy()["bond_energy"] == pytest.approx(static["energy_bonds"], rel=3e-2)


@pytest.mark.parametrize("model", ["rigid", "fe-dynamic"])
def test_ramp_in_seconds_uses_the_scene_time_step(pack, model):
    """Velocity/Pressure(ramp_time=T): int(T/dt) steps of the scene's own dt (platens lower
    dt, so the ramp keeps its duration); steps and seconds together are refused."""
    from brittle.checks import InputError

    T = 1e-5
    run = scene(pack, model, loading=Velocity(-0.01, ramp_time=T))
    assert run.ramp_steps == int(T / run.dt) > 0 and run.dem.ramp_steps == run.ramp_steps
    with pytest.raises(InputError, match="ramp_steps=10 and ramp_time=1e-05"):
        scene(pack, model, loading=Velocity(-0.01, 10, T))
    with pytest.raises(InputError, match="ramp_time=-1"):
        scene(pack, model, loading=Pressure(1e6, ramp_time=-1.0))


def test_pressure_on_the_top_particles_is_ramped(pack):
    """Without platens the top particles carry the pressure as loads; they ramp like a
    prescribed velocity (linearly over N steps), so the first step moves them by 1/N of it."""
    N = 400
    run = Scene(pack, Material(E=30e9, nu=0.25), platens=None, loading=Pressure(1e6, ramp_steps=N)).build()
    top = run.top_particles
    full = run.dem.fext[1, top].copy()
    run.run(1)  # from rest and (all but round-off) stress free: the load acts alone in the first step
    expected = run.dt * (1.0 / N) * full / run.dem.m[1, top]  # the first step carries 1/N of the load
    assert np.allclose(run.dem.v[1, top], expected, rtol=1e-6, atol=0.0)  # unramped: N times more


def test_pressure_on_a_dynamic_platen_is_ramped_once(pack):
    """The top platen's nodal load ramps like the particles' (integrate applies ramp_factor
    to it: 1/N in the first step; a second ramp in the coupled loop once made it ramp
    squared, 1/N^2)."""
    N = 300
    run = scene(pack, "fe-dynamic", loading=Pressure(1e6, ramp_steps=N))
    pl = run.pl
    loaded = np.nonzero(pl.fext0 != 0.0)
    run.run(1)  # from rest: the undeformed platen's nodes feel only the load in the first step
    expected = run.dt * (1.0 / N) * pl.fext0[loaded] / pl.m[loaded]  # 1/N of the load in the first step
    assert np.allclose(pl.v[loaded], expected, rtol=1e-6, atol=0.0)
