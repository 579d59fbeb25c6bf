"""Packings and neighbour search: brute-force checks, lattices, relaxation, files, refusals."""
import math

import numpy as np
import pytest

from brittle.checks import InputError
from brittle.dem.neighbours import pairs_within, skip_lists
from brittle.dem.packing import (
    Packing,
    hex_lattice,
    radius_for_area_fraction,
    random_packing,
    sample_radii,
    square_lattice,
)


def brute_pairs(x, y, r, gap):
    g = np.hypot(x[None, :] - x[:, None], y[None, :] - y[:, None]) - r[:, None] - r[None, :]
    return np.nonzero(np.triu(g <= gap, 1))  # row-major: sorted by (i, j)


def degrees(p, gap=None):
    i, j = p.pairs(gap)
    return np.bincount(np.concatenate([i, j]), minlength=p.n)


# --- neighbour search --------------------------------------------------------------


@pytest.mark.parametrize("rlo,rhi", [(1.0, 1.0), (0.1, 1.4)])  # mono; radius ratio 14
@pytest.mark.parametrize("gap", [-0.3, -0.01, 0.0, 0.05, 0.7])
def test_pairs_match_brute_force(rlo, rhi, gap):
    rng = np.random.default_rng(7)
    n = 900
    x, y = rng.uniform(0, 40, n), rng.uniform(0, 25, n)
    r = rng.uniform(rlo, rhi, n)
    i, j = pairs_within(x, y, r, gap)
    bi, bj = brute_pairs(x, y, r, gap)
    assert i.dtype == np.int64 and j.dtype == np.int64
    assert bi.size > 0
    np.testing.assert_array_equal(i, bi)
    np.testing.assert_array_equal(j, bj)


def test_pairs_skip_the_excluded_pairs_only():
    # the contact search skips the bonded pairs: brute force less a random third of its
    # pairs (and pairs beyond the gap, which must not matter), same order
    rng = np.random.default_rng(11)
    n = 700
    x, y, r = rng.uniform(0, 30, n), rng.uniform(0, 20, n), rng.uniform(0.3, 1.1, n)
    bi, bj = brute_pairs(x, y, r, 0.1)
    drop = rng.random(bi.size) < 1 / 3
    far_i, far_j = np.array([0, 1]), np.array([n - 1, n - 2])  # surely beyond the gap
    skip = skip_lists(np.concatenate([bi[drop], far_i]), np.concatenate([bj[drop], far_j]), n)
    i, j = pairs_within(x, y, r, 0.1, skip)
    np.testing.assert_array_equal(i, bi[~drop])
    np.testing.assert_array_equal(j, bj[~drop])
    assert np.array_equal(pairs_within(x, y, r, 0.1, skip_lists([], [], n))[1], bj)
    with pytest.raises(InputError, match="skip lists are for 699 discs; 700 given"):
        pairs_within(x, y, r, 0.1, skip_lists([], [], n - 1))
    swapped = skip_lists(np.concatenate([bj[drop], far_j]), np.concatenate([bi[drop], far_i]), n)
    np.testing.assert_array_equal(pairs_within(x, y, r, 0.1, swapped)[1], bj[~drop])  # either order
    for a, b in (([0], [n]), ([-1], [3]), ([5], [5])):
        with pytest.raises(InputError, match="two different discs in 0 ... 699"):
            skip_lists(a, b, n)
    ptr, partners = skip_lists(bi[drop], bj[drop], n)
    with pytest.raises(InputError, match="pointers must rise"):
        pairs_within(x, y, r, 0.1, (ptr[::-1].copy(), partners))


def test_pairs_sparse_and_degenerate_sets():
    # far-apart clusters force coarser cells; a line has zero height; coincident centres
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(0, 1, 50), rng.uniform(1e4, 1e4 + 1, 50)])
    y = np.concatenate([rng.uniform(0, 1, 50), rng.uniform(-1e4, -1e4 + 1, 50)])
    r = rng.uniform(0.01, 0.1, 100)
    for xs, ys in [(x, y), (x, np.zeros_like(x)), (np.zeros(100), np.zeros(100))]:
        for gap in (-0.05, 0.0, 0.2):
            got = pairs_within(xs, ys, r, gap)
            want = brute_pairs(xs, ys, r, gap)
            np.testing.assert_array_equal(got[0], want[0])
            np.testing.assert_array_equal(got[1], want[1])
    assert pairs_within([0.0], [0.0], [1.0], 5.0)[0].size == 0
    assert pairs_within([0.0, 0.5], [0.0, 0.0], [1.0, 1.0], -2.5)[0].size == 0


def test_pairs_bad_input():
    with pytest.raises(InputError, match=r"x, y, r have lengths 2, 2, 1"):
        pairs_within([0, 1], [0, 1], [1], 0.0)
    with pytest.raises(InputError, match=r"r\[1\]=-1\.0 must be > 0"):
        pairs_within([0, 1], [0, 1], [1, -1], 0.0)
    with pytest.raises(InputError, match="gap=nan"):
        pairs_within([0, 1], [0, 1], [1, 1], float("nan"))


# --- radii -------------------------------------------------------------------------


def test_sample_radii_uniform_law():
    mean, std, n = 0.7e-3, 0.2e-3, 40000
    r = sample_radii(n, mean, std, seed=1)
    half = math.sqrt(3) * std
    assert r.min() >= mean - half and r.max() <= mean + half
    assert abs(r.mean() - mean) < 4 * std / math.sqrt(n)
    assert abs(r.std() - std) < 0.02 * std
    np.testing.assert_array_equal(r, sample_radii(n, mean, std, seed=1))  # the seed alone decides ...
    assert not np.any(r == sample_radii(n, mean, std, seed=2))  # ... and decides them all
    assert np.all(sample_radii(5, mean) == mean)
    r = sample_radii(1000, rmin=0.228e-3, rmax=0.422e-3, seed=2)
    assert r.min() >= 0.228e-3 and r.max() <= 0.422e-3
    np.testing.assert_array_equal(sample_radii(3, values=[1, 2, 3]), [1.0, 2.0, 3.0])


def test_sample_radii_refusals():
    with pytest.raises(InputError, match=r"std=0\.5 is too large for mean=0\.7.*std < mean/√3 = 0\.404145"):
        sample_radii(10, 0.7, 0.5)
    with pytest.raises(InputError, match="n=0 must be an integer >= 1"):
        sample_radii(0, 1.0)
    with pytest.raises(InputError, match="mean=-1"):
        sample_radii(3, -1.0)
    with pytest.raises(InputError, match=r"values\[1\]=-2\.0 must be a finite radius > 0"):
        sample_radii(3, values=[1, -2, 3])
    with pytest.raises(InputError, match="values has 2 radii; n=3"):
        sample_radii(3, values=[1, 2])
    with pytest.raises(InputError, match="exactly one"):
        sample_radii(3, 1.0, rmin=0.5, rmax=2.0)


# --- Packing basics ----------------------------------------------------------------


def test_area_fraction_radius_stats_and_overlaps_exact():
    p = Packing([1.0, 3.5, 8.0], [1.0, 1.0, 5.0], [1.0, 2.0, 3.0], 10.0, 10.0)
    assert p.n == 3
    assert p.area_fraction == pytest.approx(math.pi * 14 / 100, rel=1e-15)
    s = p.radius_stats()
    assert (s["min"], s["max"], s["mean"]) == (1.0, 3.0, 2.0)
    assert s["std"] == pytest.approx(math.sqrt(2 / 3), rel=1e-15)
    ov = p.overlap_stats()  # discs 0 and 1 overlap by 0.5; disc 2 pokes 1.0 out of x = 10
    assert ov["n_overlapping"] == 1
    assert ov["mean"] == pytest.approx(0.25) and ov["max"] == pytest.approx(0.25)
    assert ov["wall_max"] == pytest.approx(0.5)
    assert p.default_gap == pytest.approx(0.1)
    assert p.coordination() == pytest.approx(2 / 3)
    s = p.summary()
    assert s["n"] == 3 and s["gap"] == pytest.approx(0.1) and s["coordination"] == pytest.approx(2 / 3)


# --- lattices ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "make,shift,pitch,z", [(hex_lattice, 0.5, math.sqrt(3) / 2, 6), (square_lattice, 0.0, 1.0, 4)]
)
@pytest.mark.parametrize("radius", [None, 0.728e-3])
def test_lattice_count_spacing_coordination(make, shift, pitch, z, radius):
    W = H = 0.1
    p = make(6000, W, H, radius=radius)
    info = p.info
    nc, nr, a = info["columns"], info["rows"], info["spacing"]
    assert p.n == info["n"] == nc * nr
    assert abs(p.n - 6000) < 0.02 * 6000
    assert info["row_pitch"] == pytest.approx(pitch * a)
    r = a / 2 if radius is None else radius
    assert np.all(p.r == r)
    # inside the box; fills it: less than one spacing left over in each direction
    assert p.x.min() - r >= -1e-15 and p.x.max() + r <= W + 1e-15
    assert p.y.min() - r >= -1e-15 and p.y.max() + r <= H + 1e-15
    free_x = W - (p.x.max() - p.x.min() + 2 * r)
    free_y = H - (p.y.max() - p.y.min() + 2 * r)
    assert min(free_x, free_y) < 1e-12 and max(free_x, free_y) < a
    # every neighbour pair at the spacing a, the same in both directions
    i, j = p.pairs()
    d = np.hypot(p.x[j] - p.x[i], p.y[j] - p.y[i])
    np.testing.assert_allclose(d, a, rtol=1e-9)
    dy = np.abs(p.y[j] - p.y[i])
    assert np.any(dy < 1e-12 * a) and np.any(np.abs(dy - pitch * a) < 1e-9 * a)
    # coordination: z inside, the exact bond count overall
    deg = degrees(p)
    inner = (p.x > p.x.min() + 1.5 * a) & (p.x < p.x.max() - 1.5 * a)
    inner &= (p.y > p.y.min() + 1.5 * a) & (p.y < p.y.max() - 1.5 * a)
    assert inner.sum() > 0.8 * p.n and np.all(deg[inner] == z)
    bonds = nr * (nc - 1) + ((nr - 1) * (2 * nc - 1) if z == 6 else nc * (nr - 1))
    assert i.size == bonds
    assert p.coordination() == pytest.approx(2 * bonds / p.n)
    assert z - 0.2 < p.coordination() < z


def test_dense_lattices_overlap_but_count_nearest_only():
    h = hex_lattice(6000, 0.1, 0.1, radius=0.728e-3)
    s = square_lattice(6000, 0.1, 0.1, radius=0.728e-3)
    assert h.area_fraction == pytest.approx(1.0, abs=0.01)
    assert s.area_fraction == pytest.approx(1.0, abs=0.02)
    assert 0.9 < h.area_fraction / (6000 * math.pi * 0.728e-3**2 / 0.01) < 1.0 + 1e-12
    for p in (h, s):
        ov = p.overlap_stats()
        assert ov["max"] == pytest.approx((2 * 0.728e-3 - p.info["spacing"]) / 0.728e-3, rel=1e-6)
        assert ov["max"] > p.default_gap / p.r.mean()  # nearest neighbours overlap
        assert ov["wall_max"] < 1e-12
    assert hex_lattice(6000, 0.1, 0.1).overlap_stats()["max"] < 1e-9  # touching lattice


def test_lattice_aspect_ratio_and_refusals():
    p = hex_lattice(13097, 0.05, 0.10)
    assert abs(p.n - 13097) < 0.02 * 13097 and p.info["rows"] > 1.5 * p.info["columns"]
    assert square_lattice(1, 1.0, 1.0).n == 1
    assert square_lattice(1, 1.0, 2.0).n == 2  # one disc cannot fill a 1 × 2 box
    with pytest.raises(InputError, match="n=0"):
        hex_lattice(0, 1.0, 1.0)
    with pytest.raises(InputError, match="radius=-0.1"):
        square_lattice(10, 1.0, 1.0, radius=-0.1)
    with pytest.raises(InputError, match="radius=0.6 does not fit"):
        square_lattice(10, 1.0, 1.0, radius=0.6)


# --- random packings ---------------------------------------------------------------


def inside(p, hard=True):
    lo = p.r if hard else 0.0
    return (
        np.all(p.x >= lo) and np.all(p.x <= p.width - lo) and np.all(p.y >= lo) and np.all(p.y <= p.height - lo)
    )


@pytest.mark.parametrize("method", ["uniform", "grid-jitter"])
def test_random_packing_reproducible(method):
    kw = dict(radius=0.01, std=0.003, seed=5, method=method)
    a = random_packing(300, 1.0, 0.8, **kw)
    b = random_packing(300, 1.0, 0.8, **kw)
    c = random_packing(300, 1.0, 0.8, **{**kw, "seed": 6})
    for k in "xyr":
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert not np.array_equal(a.x, c.x)
    assert a.info == b.info and a.info["seed"] == 5 and a.info["method"] == method


@pytest.mark.parametrize("method", ["uniform", "grid-jitter"])
def test_relaxation_removes_overlap_at_low_density(method):
    n, W, H = 1500, 0.1, 0.05
    r = radius_for_area_fraction(n, W, H, 0.6)
    raw = random_packing(n, W, H, radius=r, seed=2, method=method, iterations=0)
    p = random_packing(n, W, H, radius=r, seed=2, method=method)
    assert p.area_fraction == pytest.approx(0.6, rel=1e-12)
    assert raw.overlap_stats()["max"] > 0.3
    assert p.info["converged"] and 0 < p.info["iterations"] < p.info["parameters"]["iterations"]
    assert p.overlap_stats()["max"] < 1e-3
    # the largest overlap by brute force over every pair, relative to the mean radius
    i, j = np.triu_indices(p.n, 1)
    gap = np.hypot(p.x[j] - p.x[i], p.y[j] - p.y[i]) - p.r[i] - p.r[j]
    assert p.info["overlap_max"] == max(-gap.min(), 0.0) / p.r.mean()
    assert inside(p)


def test_relaxation_at_area_fraction_1_2_reports_residual_overlap():
    n = 2000
    r = radius_for_area_fraction(n, 0.1, 0.1, 1.2)
    raw = random_packing(n, 0.1, 0.1, radius=r, seed=3, iterations=0)
    p = random_packing(n, 0.1, 0.1, radius=r, seed=3)
    assert p.area_fraction == pytest.approx(1.2, rel=1e-12)
    assert p.info["converged"] and p.info["max_force"] <= 1e-4
    # compressing a hex lattice to φ = 1.2 overlaps it by 2 − 2√(0.9069/1.2) ≈ 0.26 r
    assert 0.2 < p.info["overlap_mean"] < 0.35
    assert p.info["overlap_max"] > p.info["overlap_mean"] > 0
    assert p.info["energy"] < 0.25 * raw.info["energy"]
    assert p.overlap_stats()["mean"] < 0.6 * raw.overlap_stats()["mean"]
    assert p.overlap_stats()["wall_max"] == 0.0 and inside(p)
    assert 5.5 < p.coordination() < 6.5


def test_soft_walls_and_polydisperse():
    p = random_packing(1500, 0.05, 0.05, radius=0.7e-3, std=0.35e-3, walls="soft", seed=4)  # φ ≈ 1.15
    assert p.r.max() / p.r.min() > 10
    assert p.info["converged"] and p.info["walls"] == "soft"
    assert inside(p, hard=False)
    assert 0.0 < p.info["wall_overlap_max"] < 2 * p.info["overlap_max"]  # walls yield like contacts
    r = radius_for_area_fraction(1000, 0.05, 0.1, 1.0)
    q = random_packing(1000, 0.05, 0.1, rmin=0.8 * r, rmax=1.2 * r, seed=1, iterations=50)  # capped
    assert q.info["iterations"] == 50 and not q.info["converged"]
    assert inside(q)


def test_random_packing_refusals():
    with pytest.raises(InputError, match="n=0"):
        random_packing(0, 1.0, 1.0, radius=0.1)
    with pytest.raises(InputError, match="n=-5"):
        random_packing(-5, 1.0, 1.0, radius=0.1)
    with pytest.raises(InputError, match="mean=-0.1"):
        random_packing(5, 1.0, 1.0, radius=-0.1)
    with pytest.raises(InputError, match="std=0.1 is too large"):
        random_packing(5, 1.0, 1.0, radius=0.1, std=0.1)
    with pytest.raises(InputError, match="exactly one of radius"):
        random_packing(5, 1.0, 1.0)
    with pytest.raises(InputError, match="exactly one of radius"):
        random_packing(5, 1.0, 1.0, radius=0.1, rmin=0.1, rmax=0.2)
    with pytest.raises(InputError, match="method='hex'"):
        random_packing(5, 1.0, 1.0, radius=0.1, method="hex")
    with pytest.raises(InputError, match="does not fit the box"):
        random_packing(5, 1.0, 0.1, radius=0.06)
    with pytest.raises(InputError, match="width=0"):
        random_packing(5, 0, 1.0, radius=0.01)


# --- files -------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_save_load_round_trip(tmp_path, suffix):
    p = random_packing(200, 0.05, 0.1, rmin=0.228e-3, rmax=0.422e-3, seed=9, iterations=100)
    path = p.save(tmp_path / f"pack{suffix}")
    q = Packing.load(path)
    for k in "xyr":
        np.testing.assert_array_equal(getattr(q, k), getattr(p, k))
    assert (q.width, q.height) == (p.width, p.height)
    assert q.info == p.info
    assert [f.name for f in tmp_path.iterdir()] == [f"pack{suffix}"]  # no temporary left behind


@pytest.mark.parametrize(
    "text,match",
    [
        ("# width=1 height=1\nx,y,r\n0.1,0.2,0.05\n0.3,oops,0.05\n", "line 4: '0.3,oops,0.05' must be three numbers"),
        ("# width=1 height=1\nx,y,r\n0.1,0.2\n", "line 3: '0.1,0.2' must be three numbers"),
        ("# width=1 height=1\nx,y,r\n0.1,0.2,0.05\n\n0.1,0.2,-1\n", "line 5: .* radius r > 0"),
        ("# width=1 height=1\nx,y\n", "line 2: 'x,y' must be the column header"),
        ("# width=one height=1\nx,y,r\n", "line 1: .* must read '# width=<number> height=<number>'"),
        ("# info={bad\n# width=1 height=1\nx,y,r\n", "line 1: info is not valid JSON"),
        ("x,y,r\n0.1,0.2,0.05\n", "no '# width=<number> height=<number>' line"),
        ("# width=1 height=1\nx,y,r\n", "no particles"),
    ],
)
def test_malformed_csv_refused_with_line_number(text, match, write_file):
    with pytest.raises(InputError, match=match):
        Packing.load(write_file(text, "bad.csv"))


def test_unknown_file_type_refused(tmp_path):
    p = Packing([0.5], [0.5], [0.1], 1.0, 1.0)
    with pytest.raises(InputError, match=r"path suffix='\.txt' is not one of '\.npz', '\.csv'"):
        p.save(tmp_path / "p.txt")


def test_packing_files_with_a_bom_a_second_box_a_disc_inside_another_or_a_box_array(tmp_path):
    from brittle.checks import BrittleWarning

    body = "# width=0.02 height=0.02\nx,y,r\n0.005,0.005,0.001\n0.012,0.005,0.001\n"
    (tmp_path / "bom.csv").write_text("\ufeff" + body)
    assert Packing.load(tmp_path / "bom.csv").n == 2
    (tmp_path / "box2.csv").write_text("# width=0.02 height=0.02\n" + body)
    with pytest.raises(InputError, match=r"box2.csv: line 2: .* gives the box again"):
        Packing.load(tmp_path / "box2.csv")
    (tmp_path / "inside.csv").write_text(body + "0.0051,0.005,0.0004\n")
    with pytest.warns(BrittleWarning, match=r"inside.csv: discs 0 and 2 overlap by more than the smaller radius"):
        Packing.load(tmp_path / "inside.csv")
    np.savez(tmp_path / "w.npz", x=[0.005], y=[0.005], r=[0.001], width=[0.02, 0.03], height=0.02)
    with pytest.raises(InputError, match=r"w.npz: width has shape \(2,\); allowed: one number"):
        Packing.load(tmp_path / "w.npz")
    with pytest.raises(InputError, match=r"packing file 'pk': its suffix=''"):
        Packing.load("pk")
    with pytest.warns(BrittleWarning, match=r"cover only .* of the 2 x 2 m box"):
        random_packing(50, 2.0, 2.0, radius=1e-3)
