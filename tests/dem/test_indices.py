"""Fracture indices on synthetic crack fields with known answers (dem.indices), and the
fracture figures (brittle.lab.figures)."""
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from brittle.checks import InputError
from brittle.dem import indices
from brittle.dem.bonds import Bonds
from brittle.lab import figures as fracture_plots

D = 5e-4        # particle diameter [m]
BOX = (0.0, 0.0, 0.05, 0.1)  # the paper's 5 cm x 10 cm specimen


def zigzag_crack(angle_deg, length, centre=(0.025, 0.05), d=D, box=None):
    """A crack trace at `angle_deg` through `centre`: two hexagonal rows of discs either side
    of the trace, the bonds crossing it broken (A_k-B_k and B_k-A_{k+1}, a zigzag chain).

    Break midpoints lie on the trace, symmetric about `centre`; bond normals are at ±60° to
    the trace, so the micro-crack normals are mostly perpendicular to it (fabric angle
    = angle + 90°, anisotropy 1 - (1/4)/(3/4) = 2/3). With `box`, the chain is cut to the
    discs inside it.
    """
    th = math.radians(angle_deg)
    t, n = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
    h = d * math.sqrt(3) / 2
    K = int(length / (2 * d))
    k = np.arange(-K, K + 1)
    a = np.asarray(centre) + np.outer(k * d, t) - 0.5 * h * n
    b = np.asarray(centre) + np.outer((k[:-1] + 0.5) * d, t) + 0.5 * h * n
    p = np.empty((len(a) + len(b), 2))
    p[0::2], p[1::2] = a, b                     # chain order A_-K, B_-K, A_-K+1, ...
    if box is not None:
        r = d / 2
        keep = ((p[:, 0] - r >= box[0]) & (p[:, 0] + r <= box[2])
                & (p[:, 1] - r >= box[1]) & (p[:, 1] + r <= box[3]))
        lo, hi = np.flatnonzero(keep)[[0, -1]]
        p = p[lo:hi + 1]
    i = np.arange(len(p) - 1)
    j = i + 1
    mid = 0.5 * (p[i] + p[j])
    return SimpleNamespace(px=p[:, 0], py=p[:, 1], r=np.full(len(p), d / 2), i=i, j=j,
                           x=mid[:, 0], y=mid[:, 1], area=np.full(len(i), d),
                           mode=np.ones(len(i), dtype=int))


def state_of(c, box=BOX, bond_area=None, **kw):
    return indices.fracture_state(bond_area=np.full(4 * len(c.i), D) if bond_area is None else bond_area,
                                  x=c.x, y=c.y, area=c.area, mode=c.mode, i=c.i, j=c.j,
                                  px=c.px, py=c.py, r=c.r, box=box, **kw)


def angle_diff(a, b):
    """Difference of two orientations modulo 180°, in [0, 90]."""
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


# ----- fracture degree -------------------------------------------------------------------
def test_fracture_degree_hand_computed():
    area = [1.0, 2.0, 3.0, 4.0]
    state = [0, 1, 2, 1]
    deg = indices.fracture_degree(area, state)
    assert deg.tensile == 0.6 and deg.shear == 0.3
    assert deg.total == pytest.approx(0.9, abs=1e-15)


def test_fracture_degree_series_cumulative():
    s = indices.fracture_degree_series(10.0, step=[5, 3, 5, 8], area=[1.0, 2.0, 3.0, 4.0],
                                       mode=[1, 2, 2, 1])
    np.testing.assert_array_equal(s.step, [3, 5, 8])
    np.testing.assert_allclose(s.tensile, [0.0, 0.1, 0.5])
    np.testing.assert_allclose(s.shear, [0.2, 0.5, 0.5])
    np.testing.assert_allclose(s.total, [0.2, 0.6, 1.0])
    at = indices.fracture_degree_series(10.0, [5, 3, 5, 8], [1.0, 2.0, 3.0, 4.0], [1, 2, 2, 1],
                                        steps=[0, 4, 5, 100])
    np.testing.assert_allclose(at.total, [0.0, 0.2, 0.6, 1.0])


# ----- literal Eq. 13-16 -------------------------------------------------------------------
def test_literal_closed_form_by_hand():
    # breaks (1, 1) area 2 and (3, 2) area 1 in a 4 x 5 box:
    # x: sum A (Ly - y) = 2*4 + 1*3 = 11; y: sum A (Lx - x) = 2*3 + 1*1 = 7
    v = indices.literal_gradient_vector([1.0, 3.0], [1.0, 2.0], [2.0, 1.0], (4.0, 5.0))
    np.testing.assert_array_equal(v, [11.0, 7.0])
    shifted = indices.literal_gradient_vector([11.0, 13.0], [-9.0, -8.0], [2.0, 1.0], (10, -10, 14, -5))
    np.testing.assert_allclose(shifted, [11.0, 7.0], rtol=1e-14)
    np.testing.assert_allclose(indices.literal_direction(v), np.array([11.0, 7.0]) / math.hypot(11, 7))


def test_cumulative_field_values():
    xg, yg, f = indices.cumulative_field([1.0, 3.0], [1.0, 2.0], [2.0, 1.0], (4.0, 5.0), nx=4, ny=5)
    assert f[0].max() == 0 and f[:, 0].max() == 0
    assert f[2, 2] == 2.0            # A_b(x < 2, y < 2): the first break only
    assert f[4, 2] == 2.0 and f[4, 3] == 3.0 and f[-1, -1] == 3.0


def test_literal_grid_converges_to_closed_form():
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, 0.05, 400), rng.uniform(0, 0.1, 400)
    a = rng.uniform(0.5, 1.5, 400) * D
    exact = indices.literal_gradient_vector(x, y, a, BOX)
    # the field turned by 180 deg in the box, (x, y) -> (L_x - x, L_y - y), adds up with the
    # original to the total broken area times the box's (L_y, L_x)
    turned = indices.literal_gradient_vector(0.05 - x, 0.1 - y, a, BOX)
    np.testing.assert_allclose(exact + turned, [np.sum(a) * 0.1, np.sum(a) * 0.05], rtol=1e-13)
    errors = []
    for n in (25, 250, 1500):
        grid = indices.literal_gradient_vector_grid(*indices.cumulative_field(x, y, a, BOX, nx=n, ny=n))
        errors.append(np.max(np.abs(grid / exact - 1)))
    assert errors[2] < 1e-3
    assert errors[0] > errors[1] > errors[2]
    gx, gy = indices.cumulative_gradient(*indices.cumulative_field(x, y, a, BOX, nx=50, ny=60))
    assert gx.shape == gy.shape == (51, 61)


def test_literal_vector_blind_to_crack_angle():
    vecs = [indices.literal_gradient_vector(c.x, c.y, c.area, BOX)
            for c in (zigzag_crack(ang, 0.03) for ang in (0, 30, 64, 90, 120))]
    for v in vecs[1:]:
        np.testing.assert_allclose(v, vecs[0], rtol=1e-12)


# ----- direction, clusters, penetration, fabric ---------------------------------------------------
@pytest.mark.parametrize("angle", [0.0, 30.0, 64.0, 90.0, 120.0])
def test_straight_crack_direction_and_fabric(angle):
    c = zigzag_crack(angle, 0.03)
    s = state_of(c)
    assert angle_diff(s["cluster_angle_deg"], angle) < 1.0
    assert angle_diff(s["crack_angle_deg"], angle) < 1.0
    assert s["cluster_anisotropy"] == pytest.approx(1.0, abs=1e-9)
    # breaks on one straight line: the axis is the trace itself, reported as its angle in
    # [0, 180) and as its unit vector (cos, sin) of that angle (so that u_y >= 0)
    th = math.radians(angle)
    assert s["cluster_angle_deg"] == pytest.approx(angle, abs=1e-9)
    assert s["direction"] == pytest.approx([math.cos(th), math.sin(th)], abs=1e-12)
    # micro-crack normals are perpendicular to the trace
    assert angle_diff(s["fabric_angle_deg"], angle + 90.0) < 1.0
    assert s["fabric_anisotropy"] == pytest.approx(2.0 / 3.0, rel=1e-6)
    assert s["largest_cluster_breaks"] == s["n_breaks"] == len(c.i) and s["n_clusters"] == 1


def test_spanning_crack_is_through_going_short_is_not():
    box = (0.0, 0.0, 0.05, 0.05)
    span = state_of(zigzag_crack(30.0, 0.1, centre=(0.025, 0.025), box=box), box=box)
    assert span["through_going"] == [True, False]
    assert span["penetration"][0] == pytest.approx(1.0, abs=2 * D / 0.05)
    assert span["penetration"][1] == pytest.approx(math.tan(math.radians(30)), abs=0.05)
    short = state_of(zigzag_crack(30.0, 0.01, centre=(0.025, 0.025)), box=box)
    assert short["through_going"] == [False, False]
    assert short["penetration"][0] == pytest.approx(0.01 * math.cos(math.radians(30)) / 0.05, abs=0.03)
    vertical = state_of(zigzag_crack(90.0, 0.2, box=BOX))
    assert vertical["through_going"] == [False, True]


def test_largest_cluster_is_label_zero():
    long, short = zigzag_crack(0.0, 0.02, centre=(0.02, 0.03)), zigzag_crack(90.0, 0.01, centre=(0.03, 0.07))
    off = len(short.px)  # particles: the short crack's, then the long one's
    i, j = np.concatenate((short.i, long.i + off)), np.concatenate((short.j, long.j + off))
    lab = indices.crack_clusters(i, j)
    assert set(lab[:len(short.i)]) == {1} and set(lab[len(short.i):]) == {0}
    # order of the bonds does not matter; union through a shared particle
    np.testing.assert_array_equal(indices.crack_clusters([5, 0, 9, 2], [7, 2, 8, 5]), [0, 0, 1, 0])
    merged = SimpleNamespace(**{k: np.concatenate((getattr(short, k), getattr(long, k)))
                                for k in ("px", "py", "r", "x", "y", "area", "mode")}, i=i, j=j)
    s = state_of(merged)
    assert s["n_clusters"] == 2 and s["largest_cluster_breaks"] == len(long.i)
    assert angle_diff(s["cluster_angle_deg"], 0.0) < 1e-6
    assert angle_diff(s["crack_angle_deg"], 0.0) > 1.0  # all breaks: pulled towards the short crack
    assert s["largest_cluster_area"] == pytest.approx(len(long.i) * D)


def test_scattered_breaks_are_isotropic():
    rng = np.random.default_rng(7)
    n = 5000
    th = rng.uniform(0, 2 * np.pi, n)
    a = rng.uniform(0.5, 1.5, n)
    fab = indices.principal_axis(indices.fabric_tensor(np.cos(th), np.sin(th), a))
    assert fab.anisotropy < 0.1
    edges, h = indices.rose(np.cos(th), np.sin(th), bins=12)
    assert h.sum() == n and len(edges) == 13 and h.min() > 0.8 * n / 12
    cov = indices.crack_direction(rng.uniform(0, 1, n), rng.uniform(0, 1, n), a)
    assert cov.anisotropy < 0.1


def test_rose_folds_opposite_normals():
    edges, h = indices.rose([1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0], area=[1, 2, 3, 4], bins=4)
    np.testing.assert_array_equal(edges, [0, 45, 90, 135, 180])
    np.testing.assert_array_equal(h, [3.0, 0.0, 7.0, 0.0])


# ----- fracture_state ------------------------------------------------------------------------------
def test_fracture_state_keys_and_json():
    c = zigzag_crack(64.0, 0.03)
    s = state_of(c, bond_area=np.full(1000, D))
    for key in ("fracture_degree", "fracture_degree_tensile", "fracture_degree_shear", "penetration",
                "through_going", "direction", "crack_angle_deg", "cluster_angle_deg", "fabric_angle_deg",
                "fabric_anisotropy", "literal_gradient_vector", "literal_direction", "n_breaks",
                "largest_cluster_breaks"):
        assert key in s
    assert s["n_breaks"] == len(c.i) and s["fracture_degree"] == pytest.approx(len(c.i) / 1000)
    assert s["fracture_degree_shear"] == 0.0
    json.dumps(s, allow_nan=False)


def test_fracture_state_without_breaks():
    empty = np.zeros(0)
    s = indices.fracture_state(bond_area=[1.0, 1.0], x=empty, y=empty, area=empty, mode=empty,
                               i=empty, j=empty, px=[0.0, 1.0], py=[0.0, 0.0], r=[0.5, 0.5])
    assert s["fracture_degree"] == 0 and s["n_breaks"] == 0 and s["through_going"] == [False, False]
    assert s["crack_angle_deg"] is None and s["direction"] == [None, None]
    json.dumps(s, allow_nan=False)


def test_fracture_state_of_simulation_record():
    c = zigzag_crack(30.0, 0.01)
    n = len(c.i)
    bonds = Bonds(i=c.i, j=c.j, L0=np.full(n, D), ratio_i=np.full(n, 0.5), area=c.area,
                  length=np.full(n, D))
    rec = SimpleNamespace(bond=np.arange(n), step=np.arange(n), mode=np.where(np.arange(n) % 2, 2, 1),
                          x=c.x, y=c.y, area=c.area)  # the BreakRecord fields used
    sim = SimpleNamespace(bonds=bonds, breaks=lambda: rec, q=np.stack((c.px, c.py, 0 * c.px)), r=c.r)
    s = indices.fracture_state_of(sim, box=BOX)
    assert s["fracture_degree"] == pytest.approx(1.0)
    assert s["fracture_degree_shear"] == pytest.approx((n // 2) / n)
    assert angle_diff(s["cluster_angle_deg"], 30.0) < 1.0


# ----- bad input ------------------------------------------------------------------------------------
def test_bad_input_names_parameter_and_value():
    with pytest.raises(InputError, match=r"y has length 2.*\(3\)"):
        indices.literal_gradient_vector([0.1, 0.2, 0.3], [0.1, 0.2], [1, 1, 1], (1, 1))
    with pytest.raises(InputError, match="box width.*must be > 0"):
        indices.cumulative_field([0.1], [0.1], [1.0], (0.0, 0.0, 0.0, 1.0))
    with pytest.raises(InputError, match="box height.*-1.*must be > 0"):
        indices.literal_gradient_vector([0.1], [0.1], [1.0], (1.0, -1.0))
    with pytest.raises(InputError, match="outside the box"):
        indices.literal_gradient_vector([2.0], [0.1], [1.0], (1.0, 1.0))
    with pytest.raises(InputError, match=r"area\[0\]=-1.0 must be >= 0"):
        indices.crack_direction([0.0], [0.0], [-1.0])
    with pytest.raises(InputError, match=r"mode\[1\]=3"):
        indices.fracture_degree_series(1.0, [1, 2], [0.1, 0.1], [1, 3])
    with pytest.raises(InputError, match=r"state\[0\]=5"):
        indices.fracture_degree([1.0], [5])
    with pytest.raises(InputError, match=r"j\[0\]=9 is outside the allowed range \[0, 2\]"):
        indices.bond_normals([0], [9], [0, 1, 2], [0, 0, 0])
    with pytest.raises(InputError, match="total_area"):
        indices.fracture_degree_series(0.0, [1], [1.0], [1])
    with pytest.raises(InputError, match="nx"):
        indices.cumulative_field([0.1], [0.1], [1.0], (1, 1), nx=0)
    with pytest.raises(InputError, match=r"py has length 1.*px \(2\)"):
        indices.penetration([0], [1], [0.0, 1.0], [0.0], [0.1, 0.1], (1, 1))


# ----- figures --------------------------------------------------------------------------------------
def test_plots_write_pngs(tmp_path):
    c = zigzag_crack(64.0, 0.03)
    c.mode[::3] = 2
    m1 = fracture_plots.fracture_map(tmp_path / "map.png", c.px, c.py, c.r, c.x, c.y, c.mode,
                                     i=c.i, j=c.j, box=BOX)
    m2 = fracture_plots.fracture_map(tmp_path / "markers.png", c.px, c.py, c.r, c.x, c.y, c.mode)
    nx, ny = indices.bond_normals(c.i, c.j, c.px, c.py)
    r = fracture_plots.rose_diagram(tmp_path / "rose.png", *indices.rose(nx, ny, c.area))
    e = np.linspace(0, 1.2e-3, 50)
    d = np.clip((e - 2e-4) * 40, 0, None)
    s = fracture_plots.stress_strain_degree(tmp_path / "curve.png", e, 3e10 * e * np.exp(-e / 4e-4), d,
                                            tensile=0.7 * d, shear=0.3 * d)
    for p in (m1, m2, r, s):
        assert p.exists() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(InputError, match="stress has length"):
        fracture_plots.stress_strain_degree(tmp_path / "bad.png", e, e[:-1], d)
    assert not (tmp_path / "bad.png").exists()


def test_ladder_crack_is_one_cluster_with_links():
    """A crack between two rows of discs breaks the rungs; rungs share no particle, so
    only the links (the rows' own intact bonds) join them into one through-going crack."""
    from brittle.dem.indices import crack_clusters, penetration

    n = 20
    x = np.concatenate([np.arange(n), np.arange(n)]) * 1.0 + 0.5
    y = np.concatenate([np.zeros(n), np.ones(n)]) + 0.5
    r = np.full(2 * n, 0.5)
    rungs_i, rungs_j = np.arange(n), np.arange(n) + n
    rows = (np.concatenate([np.arange(n - 1), np.arange(n, 2 * n - 1)]),
            np.concatenate([np.arange(1, n), np.arange(n + 1, 2 * n)]))
    assert crack_clusters(rungs_i, rungs_j).max() == n - 1  # every rung alone
    assert crack_clusters(rungs_i, rungs_j, links=rows).max() == 0  # one crack
    pen = penetration(rungs_i, rungs_j, x, y, r, (0.0, 0.0, float(n), 2.0), links=rows)
    assert pen.through_going[0] and pen.penetration[0] == pytest.approx(1.0)


def test_band_angle_finds_a_straight_band_and_the_stronger_of_an_x():
    from brittle.dem.indices import band_angle

    rng = np.random.default_rng(5)

    def band(angle, n, length=0.04, c=(0.025, 0.05)):
        t = rng.uniform(-0.5, 0.5, n) * length
        off = rng.normal(0.0, 2e-4, n)
        a = np.radians(angle)
        return c[0] + t * np.cos(a) - off * np.sin(a), c[1] + t * np.sin(a) + off * np.cos(a)

    def off(a, b):  # angles modulo 180
        d = abs(a - b) % 180.0
        return min(d, 180.0 - d)

    for angle in (0.0, 30.0, 60.0, 64.0, 90.0, 120.0):
        x, y = band(angle, 300)
        assert off(band_angle(x, y, np.ones(300), 1e-3), angle) <= 1.0
    (x1, y1), (x2, y2) = band(60.0, 300), band(120.0, 150)
    x, y = np.concatenate([x1, x2]), np.concatenate([y1, y2])
    assert band_angle(x, y, np.ones(450), 1e-3) == pytest.approx(60.0, abs=1.0)


# ----- cracks that cut the specimen ----------------------------------------------------------------
def _crack_through(p, q, box=BOX):
    """A zigzag crack on the line through points p and q, cut to the discs inside `box`."""
    ang = math.degrees(math.atan2(q[1] - p[1], q[0] - p[0]))
    return zigzag_crack(ang, 0.3, centre=(0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])), box=box)


def test_end_to_side_shear_fracture_cuts_but_a_corner_chip_does_not():
    # a single shear fracture from the bottom face (x = 3 cm) out through the left face
    # (y = 5.2 cm), at 120 deg: not through-going (no two opposite faces), but it cuts
    shear = state_of(_crack_through((0.03, 0.0), (0.0, 0.052)))
    assert shear["through_going"] == [False, False]
    assert shear["cut"] is True and shear["cut_band_angle_deg"] == pytest.approx(120.0, abs=1.0)
    # the same orientation 2 cm from the corner: a chip joining two faces, too short to cut
    chip = state_of(_crack_through((0.01, 0.0), (0.0, 0.0173)))
    assert chip["through_going"] == [False, False] and chip["cut"] is False
    assert chip["cut_band_angle_deg"] is None
    # through-going cracks cut; a crack that touches no face does not
    assert state_of(zigzag_crack(90.0, 0.2, box=BOX))["cut"] is True
    assert state_of(zigzag_crack(60.0, 0.03))["cut"] is False


def test_through_going_counts_any_cluster_not_only_the_largest():
    long = zigzag_crack(90.0, 0.08, centre=(0.035, 0.05))          # the largest, inside
    span = _crack_through((0.0, 0.005), (0.05, 0.005))             # shorter, left to right face
    off = len(long.px)
    c = SimpleNamespace(**{k: np.concatenate((getattr(long, k), getattr(span, k)))
                           for k in ("px", "py", "r", "x", "y", "area", "mode")},
                        i=np.concatenate((long.i, span.i + off)), j=np.concatenate((long.j, span.j + off)))
    s = state_of(c)
    assert s["n_clusters"] == 2 and s["largest_cluster_breaks"] == len(long.i)
    assert s["through_going"] == [True, False] and s["cut"] is True
    assert s["penetration"][1] == pytest.approx(0.8, abs=0.02)  # the largest cluster's extent / L_y
    assert angle_diff(s["cut_band_angle_deg"], 0.0) <= 1.0  # only the cutting cluster


def test_fracture_state_of_reference_positions():
    """reference=True measures cluster extents on the elastic state's positions (q0)."""
    c = zigzag_crack(90.0, 0.2, box=BOX)
    n = len(c.i)
    bonds = Bonds(i=c.i, j=c.j, L0=np.full(n, D), ratio_i=np.full(n, 0.5), area=c.area, length=np.full(n, D))
    rec = SimpleNamespace(bond=np.arange(n), step=np.arange(n), mode=c.mode, x=c.x, y=c.y, area=c.area)
    q0 = np.stack((c.px, c.py, 0 * c.px))
    q = q0.copy()
    q[1] = 0.05 + 0.5 * (q[1] - 0.05)  # the discs moved: the crack now spans half the height
    sim = SimpleNamespace(bonds=bonds, breaks=lambda: rec, q=q, q0=q0, r=c.r)
    assert indices.fracture_state_of(sim, box=BOX)["through_going"] == [False, False]
    assert indices.fracture_state_of(sim, box=BOX, reference=True)["through_going"] == [False, True]


def test_corner_chip_with_a_tail_does_not_cut():
    """A chip across the top-right corner joined to a long crack running down into the
    specimen: it touches two faces and spans 5 cm, but the faces are joined 1.4 cm apart."""
    chip = _crack_through((0.04, 0.1), (0.05, 0.09))
    tail = zigzag_crack(90.0, 0.05, centre=(0.045, 0.07))
    off = len(chip.px)
    c = SimpleNamespace(**{k: np.concatenate((getattr(chip, k), getattr(tail, k)))
                           for k in ("px", "py", "r", "x", "y", "area", "mode")},
                        i=np.concatenate((chip.i, tail.i + off)), j=np.concatenate((chip.j, tail.j + off)))
    a = int(np.argmin(np.hypot(chip.px - 0.045, chip.py - 0.095)))
    b = off + int(np.argmax(tail.py))
    s = state_of(c, links=([a], [b]))
    assert s["n_clusters"] == 1 and s["penetration"][1] > 0.5
    assert s["through_going"] == [False, False] and s["cut"] is False


@pytest.mark.parametrize("angle", [0.0, 30.0, 90.0, 120.0])
def test_literal_direction_of_a_centred_field_is_the_box_diagonal(angle):
    """Literal Eq. 16 of any crack field centred in the 5 x 10 cm box is (L_y, L_x)/|L|;
    with its components read the other way round, (L_x, L_y)/|L| = (0.447, 0.894) at
    atan(2) = 63.43 deg, whatever the crack angle: the paper's direction vector
    (0.44, 0.90), 64 deg, within its rounding (docs/results.md, UCS section)."""
    c = zigzag_crack(angle, 0.03)
    u = indices.literal_direction(indices.literal_gradient_vector(c.x, c.y, c.area, BOX))
    assert math.degrees(math.atan2(u[0], u[1])) == pytest.approx(math.degrees(math.atan(2.0)), abs=0.2)
    np.testing.assert_allclose(u[::-1], [0.447, 0.894], atol=2e-3)


def test_an_infinite_step_is_refused_not_wrapped_to_an_integer():
    with pytest.raises(InputError, match=r"step\[1\]=inf must be a finite number"):
        indices.fracture_degree_series(1.0, [1, np.inf], [0.1, 0.1], [1, 1])
    with pytest.raises(InputError, match=r"mode has length 1, allowed: the length of step \(2\)"):
        indices.fracture_degree_series(1.0, [1, 2], [0.1, 0.1], [1])


@pytest.mark.parametrize("a, b, d", [(10.0, 170.0, 20.0), (0.0, 90.0, 90.0), (64.0, 64.0, 0.0), (179.5, 0.5, 1.0),
                                     (108.5, 0.0, 71.5), (30.0, 210.0, 0.0)])
def test_axis_distance_is_the_angle_between_two_lines(a, b, d):
    from brittle.dem.indices import axis_distance

    assert axis_distance(a, b) == pytest.approx(d, abs=1e-12) and axis_distance(b, a) == pytest.approx(d, abs=1e-12)
