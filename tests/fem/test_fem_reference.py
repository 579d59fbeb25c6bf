"""The reference continuum against closed forms; the `brittle reference` command."""
import json

import meshio
import numpy as np
import pytest

from brittle.cases.cli import main
from brittle.checks import InputError
from brittle.fem.elasticity import edge_pressure_forces
from brittle.fem.reference import analytic_energy, solve_reference

P, W, H, E, NU = 1e6, 0.1, 0.1, 30e9, 0.3
U_PAPER = 0.15166666666666667  # p^2 (1 - nu^2) W H / (2E), plane strain


def test_analytic_closed_form():
    assert analytic_energy(P, W, H, E, NU) == pytest.approx(U_PAPER, rel=1e-15)
    assert analytic_energy(P, W, H, E, NU, plane="stress") == pytest.approx(U_PAPER / (1 - NU**2), rel=1e-15)


@pytest.mark.parametrize("plane, factor", [("strain", 1 - NU**2), ("stress", 1.0)])
def test_no_platens_uniform_stress_exact(plane, factor):
    r = solve_reference(interface="none", elements=2000, plane=plane, thickness=2.0)
    assert abs(r.mesh.elements_in("specimen") - 2000) <= 10
    closed = P**2 * factor * W * H * 2.0 / (2 * E)
    assert r.energy_specimen == pytest.approx(closed, rel=1e-10)
    assert r.energy_platens == 0.0
    top = r.mesh.line_nodes("specimen.top")
    np.testing.assert_allclose(r.u[top, 1], -P * factor * H / E, rtol=1e-9)  # shortening
    s = r.summary()
    assert s["reaction_error"] < 1e-8 and s["applied_force"] == pytest.approx(P * W * 2.0)


def test_frictionless_platens_close_to_analytic():
    r = solve_reference(interface="frictionless", elements=2000)
    s = r.summary()
    # only the clamped bottom platen's slightly non-flat top face disturbs uniform stress
    assert abs(s["relative_error"]) < 1e-4
    assert s["reaction_error"] < 1e-8
    # free sliding: sigma_yy = -p in specimen and top platen, up to that disturbance
    # (measured: 1e-4 in the top platen, up to 3 % at the specimen's bottom corners);
    # equilibrium makes the area average of sigma_yy exactly -p
    stress = r.body.stress(r.u.ravel())
    for region, tol in (("specimen", 0.05), ("top_platen", 1e-3)):
        inside = r.mesh.region == r.mesh.region_id(region)
        np.testing.assert_allclose(stress[inside, 1], -P, rtol=tol)
        assert np.average(stress[inside, 1], weights=r.body.area[inside]) == pytest.approx(-P, rel=1e-9)
    # interface pairs share u_y, not u_x (sliding)
    a, b = r.mesh.line_nodes("specimen.top"), r.mesh.line_nodes("top_platen.bottom")
    assert not np.intersect1d(a, b).size
    np.testing.assert_allclose(r.u[a, 1], r.u[b, 1], rtol=0, atol=1e-18)
    assert np.abs(r.u[a, 0] - r.u[b, 0]).max() > 1e-7  # steel expands ~7x less than the specimen


def test_bonded_specimen_energy_few_percent_lower():
    r = solve_reference(interface="bonded", elements=2000)
    s = r.summary()
    assert -0.06 < s["relative_error"] < -0.02
    assert s["reaction_error"] < 1e-8


def test_total_energy_equals_half_external_work():
    r = solve_reference(interface="bonded", elements=1000, pressure=2e6)
    f = edge_pressure_forces(r.mesh.nodes, r.mesh.lines["top_platen.top"], 2e6, (0.0, -1.0))
    assert r.energy_total == pytest.approx(0.5 * f @ r.u.ravel(), rel=1e-10)


@pytest.mark.parametrize(
    "kwargs, match",
    [({"width": 0.0}, "width=0"), ({"height": -0.1}, "height=-0.1"), ({"thickness": 0}, "thickness=0"),
     ({"nu": 0.5}, "nu=0.5"), ({"nu": -1.0, "plane": "stress"}, "nu=-1"), ({"elements": 3}, "elements=3"),
     ({"elements": 10**7}, "elements=10000000"), ({"interface": "glued"}, "interface='glued'"),
     ({"pressure": 0.0}, "pressure=0")],
)
def test_bad_input_refused(kwargs, match):
    with pytest.raises(InputError, match=match):
        solve_reference(**kwargs)


def test_cli_json_and_files(tmp_path, printed_json):
    out = tmp_path / "ref"
    assert main(["reference", "--elements", "1500", "--interface", "none", "--out", str(out), "--json"]) == 0
    s = printed_json()
    for key in ("specimen_elements", "energy", "energy_platens", "energy_total", "analytic", "reaction_bottom",
                "applied_force", "wall_time", "relative_error", "interface", "plane"):
        assert key in s
    assert abs(s["relative_error"]) < 1e-10 and s["interface"] == "none" and s["plane"] == "strain"
    assert json.loads((out / "reference.json").read_text())["energy"] == s["energy"]
    vtu = meshio.read(out / "reference.vtu")
    assert len(vtu.cells_dict["triangle"]) == s["elements_total"]
    assert set(vtu.cell_data) >= {"stress", "strain_energy_density", "region"}
    assert vtu.point_data["displacement"].shape == (s["nodes"], 3)
    w = vtu.cell_data["strain_energy_density"][0]
    np.testing.assert_allclose(w, P**2 * (1 - NU**2) / (2 * E), rtol=1e-9)


def test_cli_refuses_bad_input(tmp_path, capsys):
    assert main(["reference", "--nu", "0.5", "--out", str(tmp_path)]) == 2
    assert "nu=0.5" in capsys.readouterr().err
