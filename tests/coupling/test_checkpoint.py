"""Checkpoints: a run resumed from one gives the same results bit for bit."""

import numpy as np
import pytest

from brittle.checks import InputError
from brittle.coupling.platens import PlatenSpec
from brittle.coupling.scene import Scene, Velocity


@pytest.fixture
def scene(dense_pack, breakable_rock):
    """Factory scene(n, model, seed): n discs in a 1 x 1 cm box pulled down at 0.3 m/s
    through FE platens of `model` (None: no platens), frictional interface, damped."""
    def make(n=300, model="fe-dynamic", seed=4):
        p = dense_pack(n, 0.01, seed)
        platens = PlatenSpec(model=model, elements_along_width=10) if model else None
        return Scene(p, breakable_rock, platens=platens, interface="frictional" if model else "frictionless",
                     loading=Velocity(-0.3, 200), local_damping=0.3)
    return make


@pytest.mark.parametrize("model", ["fe-dynamic", "fe-static", None])
def test_resume_is_bit_for_bit(tmp_path, model, scene):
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


def test_checkpoint_of_another_scene_is_refused(tmp_path, scene):
    a = scene(n=300).build()
    a.run(10)
    a.save_checkpoint(tmp_path / "a.npz")
    b = scene(n=200).build()
    with pytest.raises(InputError, match="another scene"):
        b.load_checkpoint(tmp_path / "a.npz")
