"""Energy-consistent breakage: the paper's correction with its bank, the softening bond."""
import numpy as np
import pytest

from brittle.checks import InputError
from brittle.dem.material import Material

R = 1e-3


@pytest.fixture
def chain(bonded_sim):
    """Factory chain(n, material, **kw): n equal discs in a row along x, touching, bonded
    neighbour to neighbour, without contacts."""
    def make(n, material, **kw):
        x = np.arange(n) * 2 * R
        return bonded_sim(x, np.zeros(n), np.full(n, R), material, 1e-9, contacts=False, **kw)[0]
    return make


def total(sim):
    e = sim.energy()
    return (e["bond_energy"] + e["contact_energy"] + e["kinetic_energy"] + e["damping_dissipation"]
            + e["friction_dissipation"] + e["fracture_dissipation"] + e["bank"])


def pull_apart(sim, speed):
    """Free pair flying apart (zero momentum): the bond stretches until it breaks."""
    sim.v[0, 0], sim.v[0, -1] = -speed, speed


def momentum(sim):
    return (sim.m[:2] * sim.v[:2]).sum(axis=1)


STRENGTH = dict(E=30e9, nu=0.25, tensile_strength=3e6, cohesion=1e9)


@pytest.mark.parametrize("gf, sign", [(1e-3, -1), (0.5, +1), (1e3, +1)])
def test_two_disc_break_ledger_is_exact(gf, sign, chain):
    """Kinetic energy 2e-3 J, stored at break 6e-4 J: G_f A = 2e-6 J (dE < 0, given back),
    1e-3 J (dE > 0, taken from the pair), 2 J (more than there is: banked)."""
    sim = chain(2, Material(**STRENGTH, fracture_energy=gf), fracture_correction=True, safety=0.02)
    pull_apart(sim, 0.5)
    sim.run(1)
    e0, p0 = total(sim), momentum(sim)
    for _ in range(400):
        sim.run(1)
        assert total(sim) == pytest.approx(e0, rel=1e-9)
        assert np.all(np.abs(momentum(sim) - p0) < 1e-12 * np.abs(sim.m[0, 0] * 1.0))
        assert sim.owed.min() >= 0.0 and sim.energy()["bank"] <= 0.0
    brk = sim.breaks()
    assert brk.bond.size == 1
    target = gf * brk.area[0]
    dE = target - brk.released[0]
    assert np.sign(dE) == sign
    e = sim.energy()
    assert e["fracture_dissipation"] == pytest.approx(target, rel=1e-12)
    kinetic_left = e["kinetic_energy"]
    if gf == 1e3:  # more than there is: all relative motion is taken, the rest is owed
        assert -e["bank"] == pytest.approx(target - (e0 - 0.0) + 0.0 + kinetic_left, rel=1e-9)
        assert kinetic_left == pytest.approx(0.0, abs=1e-12 * e0)
    else:
        assert e["bank"] == 0.0


def test_bank_is_drained_as_kinetic_energy_appears(chain):
    """Break a bond under a prescribed pull (no kinetic energy at hand: all banked), then
    the vibration of the rest of the chain pays the debt without ever overdrawing it."""
    mat = Material(**STRENGTH, fracture_energy=50.0)
    sim = chain(4, mat, fracture_correction=True, safety=0.3)
    sim.bonds.sigma_t[0] = 1e6  # the first bond is the weakest
    sim.fix(0)
    sim.v[0, 1:] = [0.5, 0.2, 0.8]  # away from the fixed disc, and vibrating among themselves
    owed = []
    for _ in range(4000):
        sim.run(1)
        assert sim.owed.min() >= 0.0
        owed.append(sim.owed.sum())
    owed = np.array(owed)
    assert owed.max() > 0
    assert owed[-1] < owed.max()  # drained
    assert -sim.energy()["bank"] == pytest.approx(owed[-1], rel=1e-12, abs=1e-18)


def test_softening_bond_dissipates_gf_area(chain):
    gf = 20.0
    mat = Material(**STRENGTH, fracture_energy=gf)
    sim = chain(2, mat, bond_model="softening", safety=0.5)
    sim.fix(0)
    sim.fix(1, dofs=("y", "theta"))
    wf = 2 * gf / mat.tensile_strength
    v = 0.05
    sim.fix(1, dofs=("x",), velocity=v)
    sim.run(int(1.3 * wf / (v * sim.dt)))
    assert sim.bonds.state[0] == 1
    e = sim.energy()
    area = sim.bonds.area[0]
    assert e["fracture_dissipation"] == pytest.approx(gf * area, rel=5e-3)
    # exact on each branch; the kinks at the peak and at separation cost O(step^2)
    assert abs(e["residual"]) < 1e-4 * e["boundary_work"]


def at_the_peak(chain, gf, speed, fix_first=False):
    """A softening pair (the chain factory) stretched to its strength, pulled apart at 2 x
    speed: on the envelope from the first step, so the only kink is the step that crosses w_f."""
    mat = Material(**STRENGTH, fracture_energy=gf)
    sim = chain(2, mat, bond_model="softening", safety=0.5)
    b = sim.bonds
    sim.q[0, 1] += b.sigma_t[0] * b.area[0] / b.kn[0]
    if fix_first:
        sim.fix(0)
        sim.v[0, 1] = 2 * speed
    else:
        pull_apart(sim, speed)
    sim.run(1)
    return sim, 2 * gf / mat.tensile_strength


@pytest.mark.parametrize("speed", [3.0, 10.0, 20.0])
def test_softening_separation_returns_what_the_crossing_step_releases(speed, chain):
    """A step opens the pair by 0.14, 0.46, 0.93 w_f: the bond separates past w_f, still
    stretched (stored 0.01 ... 48 G_f A at x_n). What that step really released is given
    back to the pair by an impulse: D_frac = G_f A, the ledger closes, momentum is kept."""
    gf = 20.0
    sim, wf = at_the_peak(chain, gf, speed)
    e0, p0 = total(sim), momentum(sim)
    assert 2 * speed * sim.dt / wf == pytest.approx(0.0464 * speed, rel=0.01)
    for _ in range(30):
        sim.run(1)
        assert total(sim) == pytest.approx(e0, rel=1e-11)
        assert np.all(np.abs(momentum(sim) - p0) < 1e-12 * sim.m[0, 0] * speed)
    brk = sim.breaks()
    assert brk.bond.size == 1 and brk.mode[0] == 1
    target = gf * brk.area[0]
    assert sim.energy()["fracture_dissipation"] == pytest.approx(target, rel=5e-3)
    assert sim.energy()["fracture_dissipation"] == pytest.approx(target, rel=1e-12)
    assert 0.0 < brk.released[0] < 0.1 * brk.energy[0]  # returned: what the step released, not U(x_n)
    assert sim.energy()["bank"] == 0.0


def test_softening_separation_next_to_a_support_returns_to_the_free_disc(chain):
    gf = 20.0
    sim, wf = at_the_peak(chain, gf, 10.0, fix_first=True)
    e0 = total(sim)
    sim.run(30)
    e = sim.energy()
    assert sim.bonds.state[0] == 1
    assert e["fracture_dissipation"] == pytest.approx(gf * sim.bonds.area[0], rel=1e-12)
    assert e["boundary_work"] == 0.0 and total(sim) == pytest.approx(e0, rel=1e-11)  # the support does no work


def test_fracture_options_need_a_fracture_energy(chain):
    with pytest.raises(InputError, match="G_f"):
        chain(2, Material(**STRENGTH), fracture_correction=True)
    with pytest.raises(InputError, match="G_f"):
        chain(2, Material(**STRENGTH), bond_model="softening")
    with pytest.raises(InputError, match="bond_model"):
        chain(2, Material(**STRENGTH, fracture_energy=1.0), bond_model="plastic")
    with pytest.raises(InputError, match="fracture_correction=True with bond_model='softening'"):
        chain(2, Material(**STRENGTH, fracture_energy=1.0), bond_model="softening", fracture_correction=True)


def test_synchronised_velocity_is_the_midpoint_of_the_step_under_a_ramped_load(chain):
    """The correction takes kinetic energy at the synchronised velocity v- + dt/2 a; for a
    disc whose load is still ramping that is the midpoint of integrate's v- and v+ (with
    the full load instead it was not)."""
    from brittle.dem.fracture import _sync
    from brittle.dem.kernels import ramp_factor

    mat = Material(**STRENGTH)
    sim = chain(2, mat)
    sim.fix(0)
    sim.set_load(1, fx=5.0)
    sim.ramp_steps = 10
    sim.run(3)
    v_minus = sim.v.copy()
    ramp = ramp_factor(sim.step_count, sim.ramp_steps)  # of the next step
    sim.run(1)  # f: the forces of that step, at its start
    mid = _sync(v_minus, sim.f, sim.fext, ramp, sim.m, 0.0, 0, 1, sim.dt)
    assert 0.0 < ramp < 1.0
    assert mid == pytest.approx(0.5 * (v_minus[0, 1] + sim.v[0, 1]), rel=1e-12)
