"""Checkpoints: a run resumed from one gives the same results bit for bit."""
import math

import numpy as np
import pytest

from brittle.checks import InputError
from brittle.coupling.platens import PlatenSpec
from brittle.coupling.scene import Scene, Velocity
from brittle.dem.material import Material
from brittle.dem.packing import random_packing

MAT = Material(E=30e9, nu=0.22, tensile_strength=3e6, cohesion=3e6, friction_angle=30.0)


def scene(n=300, model="fe-dynamic", seed=4):
    size = 0.01
    p = random_packing(n, size, size, radius=size / math.sqrt(n * math.pi), seed=seed)
    platens = PlatenSpec(model=model, elements_along_width=10) if model else None
    return Scene(p, MAT, platens=platens, interface="frictional", loading=Velocity(-0.3, 200), local_damping=0.3)


@pytest.mark.parametrize("model", ["fe-dynamic", "fe-static", None])
def test_resume_is_bit_for_bit(tmp_path, model):
    sc = scene(model=model)
    whole = sc.build()
    whole.run(3000)
    first = sc.build()
    first.run(1500)
    first.save_checkpoint(tmp_path / "c.npz")
    resumed = sc.build()
    resumed.load_checkpoint(tmp_path / "c.npz")
    resumed.run(1500)
    assert whole.dem.breaks().bond.size > 0  # bonds broke and contacts formed on the way
    assert np.array_equal(whole.dem.q, resumed.dem.q)
    assert np.array_equal(whole.dem.v, resumed.dem.v)
    assert np.array_equal(whole.dem.bonds.state, resumed.dem.bonds.state)
    assert whole.energy() == resumed.energy()
    if model:
        assert np.array_equal(whole.pl.q, resumed.pl.q)


def test_checkpoint_of_another_scene_is_refused(tmp_path):
    a = scene(n=300).build()
    a.run(10)
    a.save_checkpoint(tmp_path / "a.npz")
    b = scene(n=200).build()
    with pytest.raises(InputError, match="another scene"):
        b.load_checkpoint(tmp_path / "a.npz")
