"""G_f back-analysis (the paper's section 4): the fit and bracket logic on known f(G_f),
the experiment CSV checks, and a synthetic recovery on a small particle scene."""
from functools import partial

import numpy as np
import pytest

from brittle.calibration.gf import back_analysis, check_curve, fit_root, read_curve, sign_change
from brittle.cases import cli
from brittle.checks import InputError
from brittle.lab.fracture_energy import back_analyse, scene, synthetic_experiment
from brittle.lab.specimens import Specimen

TRIALS = [20.0, 35.0, 50.0, 80.0, 120.0]


def test_linear_runner_gives_the_exact_root():
    a, b, w_e = 0.031, 0.42, 2.3
    res = back_analysis(lambda g: a * g + b, TRIALS, w_e)
    fit = res["fit"]
    assert fit.gf == pytest.approx((w_e - b) / a, rel=1e-12)
    assert fit.bracket == (50.0, 80.0)
    assert fit.r2 == pytest.approx(1.0, abs=1e-12)
    assert [r["f"] for r in res["trials"]] == pytest.approx([a * g + b - w_e for g in TRIALS])


def test_quadratic_fit_and_verification_run():
    runner = lambda g: 1e-4 * g**2 + 0.01 * g  # noqa: E731
    res = back_analysis(runner, TRIALS, runner(61.0), degree=2, verify=True)
    assert res["fit"].gf == pytest.approx(61.0, rel=1e-10)
    assert res["residual_work"] == pytest.approx(0.0, abs=1e-12)


def test_runner_may_return_a_dict_and_trials_are_sorted():
    res = back_analysis(lambda g: {"work": 2.0 * g, "peak": g}, [80.0, 20.0, 50.0], 100.0)
    assert [r["gf"] for r in res["trials"]] == [20.0, 50.0, 80.0]
    assert res["trials"][0]["peak"] == 20.0
    assert res["fit"].gf == pytest.approx(50.0)
    assert res["fit"].bracket == (50.0, 50.0)  # f = 0 at a trial: it brackets itself


@pytest.mark.parametrize("w_e, side", [(100.0, "higher"), (-5.0, "lower")])
def test_no_sign_change_says_to_widen(w_e, side):
    with pytest.raises(InputError, match=f"does not change sign.*widen the trial range toward {side} G_f"):
        back_analysis(lambda g: 0.03 * g, TRIALS, w_e)


def test_several_sign_changes_are_refused():
    with pytest.raises(InputError, match="changes sign 3 times"):
        sign_change([1, 2, 3, 4], [-1.0, 1.0, -1.0, 1.0])
    for f in ([1.0, -1.0, 0.0], [-1.0, 0.0, 1.0, -1.0]):  # a zero trial beside another sign change
        with pytest.raises(InputError, match="changes sign 2 times"):
            sign_change([1, 2, 3, 4][:len(f)], f)
    assert sign_change([1, 2, 3], [-2.0, -1.0, 0.0]) == (3.0, 3.0)  # a zero trial brackets itself


def test_bad_input_inside_a_worker_stays_an_input_error():
    from brittle.sweep import SweepError, sweep

    def refuse(x):
        raise InputError(f"x={x!r} must be > 0")

    with pytest.raises(InputError, match=r"runs: x=-1 must be > 0"):
        sweep(refuse, [-1])
    with pytest.raises(SweepError, match="the run for 0 failed: ZeroDivisionError"):
        sweep(lambda x: 1 / x, [0])


def test_root_just_outside_the_bracket_is_accepted_far_outside_refused():
    g = np.arange(1.0, 6.0)
    fit = fit_root(g, g**2 - 4.2, degree=1)  # bracket (2, 3); the line's root 1.87 is nearer 2 than 1
    assert fit.bracket == (2.0, 3.0) and fit.gf == pytest.approx(11.2 / 6.0)
    with pytest.raises(InputError, match=r"no root in \[2\.5, 4\.5\]"):
        fit_root(g, [-1.0, -1.0, -1.0, 1.0, 20.0], degree=1)  # bracket (3, 4), root 2.22


def test_too_few_distinct_trials_for_the_degree():
    with pytest.raises(InputError, match="at least 3"):
        fit_root([1.0, 2.0], [-1.0, 1.0], degree=2)


GOOD = ["0,0", "5e-06,8000", "1e-05,15000", "1.5e-05,20000", "2e-05,14000", "2.5e-05,9000", "3e-05,5000",
        "3.5e-05,2000", "4e-05,0"]


def curve_text(header="", **lines):
    """GOOD with line k (1-based, after the header) replaced by lines['l<k>']."""
    rows = [lines.get(f"l{k}", row) for k, row in enumerate(GOOD, start=1)]
    return header + "\n".join(rows) + "\n"


def test_good_curve_with_header_and_comments(write_file):
    c = read_curve(write_file(curve_text("# test\ndisplacement_m, force_N_per_m\n", l2="5e-06; 8000 # x"),
                              "curve.csv"))
    assert c.displacement.size == 9
    # the trapezoid by hand: steps of 5e-6 m, zero force at both ends, so h * (sum of the
    # inner forces) = 5e-6 * (8 + 15 + 20 + 14 + 9 + 5 + 2) kN/m = 0.365 J/m
    assert c.work() == pytest.approx(0.365)


@pytest.mark.parametrize("text, match", [
    (curve_text("d,F\n", l4="1.5e-05,abc"), r"line 5: .* not numeric"),
    (curve_text("d,F\n", l3="1e-05,15000,3"), r"line 4: 3 fields"),
    (curve_text(l3="1e-06,15000"), r"line 3: displacement=1e-06 does not exceed"),
    (curve_text(l3="1e-05,nan"), r"line 3: force=nan; allowed: finite"),
    ("0,0\n1e-5,100\n2e-5,50\n", r"3 points; allowed: at least 5"),
    (curve_text(l9="4,0"), r"line 9: displacement=4.0 m; allowed: \|d\| <= 1 m"),
    ("".join(f"{k * 1e-6},{-1.0 - k}\n" for k in range(6)), r"force <= 0 at every point"),
    (curve_text(l4="1.5e-05,2e9"), r"line 4: force=2000000000.0 N/m; allowed: \|F\| <= 1e\+08"),
    (curve_text(l1="-1e-06,0"), r"line 1: displacement=-1e-06 m; allowed: >= 0"),
    (curve_text(l8="3.5e-05,19000", l9="4e-05,19500"), r"line 9: the curve ends at .* never softens"),
])
def test_bad_curves_are_refused_with_the_line(text, match, write_file):
    with pytest.raises(InputError, match=match):
        read_curve(write_file(text, "curve.csv"))


def test_cli_refuses_a_bad_curve(tmp_path, capsys, write_file):
    p = write_file("d,F\n0,0\n1e-5,x\n", "curve.csv")
    assert cli.main(["gf", "--experiment", str(p), "--out", str(tmp_path / "o")]) == 2
    assert "line 3" in capsys.readouterr().err


def test_check_curve_without_lines_names_the_point():
    with pytest.raises(InputError, match="point 2"):
        check_curve([0, 1e-6, 1e-6, 2e-6, 3e-6], [1, 2, 3, 4, 5])


# four packings side by side (their mean): one alone scatters W(G_f) by ~10 % between
# nearby G_f (the crack path switches), enough to move the root by more than 5 %
SMALL = dict(radius=0.4e-3, model="softening", specimen=Specimen(width=0.008, height=0.008, copies=4))


def test_synthetic_back_analysis_on_the_same_packing_recovers_gf():
    """The whole chain (displacement control, W_c over the experiment's range, W_e by the
    trapezoid, fit, root) on a small scene: experiment G_f = 60 on the trials' packing, so
    that only the method's own error remains (another packing adds its scatter, see
    docs/results.md)."""
    curve = synthetic_experiment(partial(scene, seed=1, **SMALL), 60.0, 0.05, samples_per_wf=500 / 12)
    res = back_analyse(curve, partial(scene, seed=1, **SMALL), 0.05, [30.0, 45.0, 70.0, 120.0], degree=2,
                       workers=1)
    assert res["fit"].gf == pytest.approx(60.0, rel=0.05)
    assert abs(res["residual_work"]) < 0.05 * res["w_e"]
    assert all(abs(r["residual_fraction"]) < 0.01 for r in res["trials"])


def test_curve_without_positive_work_is_refused_before_any_run():
    from brittle.lab.fracture_energy import back_analyse

    d = np.linspace(0.0, 1e-4, 20)
    curve = check_curve(d, np.where(d < 2e-5, 1.0, -5.0))  # F > 0 somewhere, but W_e < 0
    with pytest.raises(InputError, match=r"W_e=-.* allowed: > 0"):
        back_analyse(curve, None, 1e-3)


def test_double_notches_must_leave_a_ligament():
    from brittle.lab.specimens import Specimen

    with pytest.raises(InputError, match=r"notch=0.5 is outside the allowed range \[0, 0.5\)"):
        Specimen(notch=0.5)
    assert Specimen(notch=0.6, double=False).ligament == pytest.approx(0.4 * Specimen().width)
    with pytest.raises(InputError, match="copies=0"):
        Specimen(copies=0)


def test_a_byte_order_mark_is_read_and_an_unseparated_tail_is_warned_of(write_file):
    from brittle.checks import BrittleWarning

    c = read_curve(write_file("\ufeff" + curve_text("displacement,force\n"), "bom.csv"))
    assert c.displacement.size == 9
    with pytest.warns(BrittleWarning, match=r"line 9: the curve ends at force=5000.0 N/m, 25% of its peak"):
        read_curve(write_file(curve_text(l9="4e-05,5000"), "tail.csv"))
