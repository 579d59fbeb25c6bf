"""gmsh meshing of stacked layers: element-count targets, regions, faces, refusals."""
import numpy as np
import pytest

from brittle.checks import InputError
from brittle.fem.mesh import Layer, mesh_layers, mesh_to_target

STACK = [Layer("bottom_platen", -0.02, 0.0), Layer("specimen", 0.0, 0.1), Layer("top_platen", 0.1, 0.12)]


def _areas(mesh):
    a, b, c = (mesh.nodes[mesh.triangles[:, i]] for i in range(3))
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


@pytest.mark.parametrize("target", [500, 3000, 12345])
def test_target_count_reached_within_half_percent(target):
    mesh = mesh_to_target(0.1, STACK, target, "specimen")
    reached = mesh.elements_in("specimen")
    assert abs(reached - target) <= 0.005 * target
    assert len(mesh.triangles) > reached  # platens meshed too


def test_regions_areas_orientation_and_shared_interfaces():
    mesh = mesh_layers(0.1, STACK, 0.005)
    area = _areas(mesh)
    assert np.all(area > 0)  # counter-clockwise
    per_region = np.bincount(mesh.region, area)
    np.testing.assert_allclose(per_region, [0.002, 0.01, 0.002], rtol=1e-12)
    # conforming: the specimen's bottom face is the bottom platen's top face (same nodes)
    np.testing.assert_array_equal(mesh.line_nodes("specimen.bottom"), mesh.line_nodes("bottom_platen.top"))
    bottom = mesh.line_nodes("bottom_platen.bottom")
    np.testing.assert_allclose(mesh.nodes[bottom, 1], -0.02, atol=1e-15)
    assert np.all(np.diff(mesh.nodes[bottom, 0]) > 0)  # ordered by x
    np.testing.assert_allclose(mesh.nodes[bottom[[0, -1]], 0], [0.0, 0.1], atol=1e-15)
    for y in (-0.02, 0.0, 0.1, 0.12):  # every level has a node on the axis x = W/2
        mesh.node_at(0.05, y)


def test_half_width_specimen_and_platen_alone():
    half = mesh_to_target(0.05, [Layer("specimen", 0.0, 0.1)], 2000, "specimen")
    np.testing.assert_allclose(_areas(half).sum(), 0.005, rtol=1e-12)
    assert abs(half.elements_in("specimen") - 2000) <= 10
    alone = mesh_layers(0.1, [Layer("platen", -0.02, 0.0)], 0.004)
    np.testing.assert_allclose(_areas(alone).sum(), 0.002, rtol=1e-12)


@pytest.mark.parametrize("target", [5, 199, 6_000_000])
def test_unreachable_targets_refused(target):
    with pytest.raises(InputError, match=f"elements={target}"):
        mesh_to_target(0.1, STACK, target, "specimen")


def test_bad_geometry_refused():
    with pytest.raises(InputError, match="width=0"):
        mesh_layers(0.0, STACK, 0.01)
    with pytest.raises(InputError, match="h=-0.01"):
        mesh_layers(0.1, STACK, -0.01)
    with pytest.raises(InputError, match="height of layer 'specimen'"):
        mesh_layers(0.1, [Layer("specimen", 0.1, 0.1)], 0.01)
    with pytest.raises(InputError, match="must start where"):
        mesh_layers(0.1, [Layer("a", 0.0, 0.1), Layer("b", 0.2, 0.3)], 0.01)
    with pytest.raises(InputError, match="region='platen'"):
        mesh_to_target(0.1, STACK, 1000, "platen")
    for bad in (1000.5, None, "1000"):
        with pytest.raises(InputError, match=f"elements={bad!r}"):
            mesh_to_target(0.1, STACK, bad, "specimen")
