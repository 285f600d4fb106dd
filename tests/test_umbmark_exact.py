"""UMBMark's procedure (calibration/umbmark.py) pinned on exact cases: a body whose odometry is
perfect (every end error exactly 0), the square's size limit hit exactly, Borenstein's 3-standard-
error rule on hand-made tests, the number of passes and which test each result comes from on a
seeded noisy run, the random streams, the defaults and the result's fields."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from canav.calibration import SquareTest, square_test, umbmark
from canav.calibration.procedure import RunError
from canav.calibration.umbmark import _significant
from canav.errors import InputError
from canav.robot import Calibration, Pose, load_robot
from canav.robot.odometry import odometry_step


class PerfectOdometryBody:
    """A physics engine in which the robot moves exactly as its odometry computes: each control
    step counts the commanded wheel travel in whole encoder steps and moves the pose by the
    odometry step of those counts with the believed geometry, so true and odometry poses agree
    bit for bit and every UMBMark end error is exactly 0."""

    def __init__(self, geometry):
        self.step_left = math.pi * geometry.d_left / geometry.steps_per_rev
        self.step_right = math.pi * geometry.d_right / geometry.steps_per_rev
        self.wheelbase = geometry.wheelbase
        self.reset(Pose(0.0, 0.0, 0.0))

    def reset(self, pose):
        self.x, self.y, self.theta = (float(v) for v in pose)
        self.frac_left = self.frac_right = 0.0

    def step(self, dt, left, right):
        self.frac_left += left * dt
        self.frac_right += right * dt
        dl, dr = int(self.frac_left), int(self.frac_right)
        self.frac_left -= dl
        self.frac_right -= dr
        self.x, self.y, self.theta = odometry_step(self.x, self.y, self.theta, dl, dr,
                                                   self.step_left, self.step_right, self.wheelbase)
        return dl, dr

    @property
    def pose(self):
        return Pose(self.x, self.y, self.theta)

    @property
    def in_contact(self):
        return False


@pytest.fixture(scope="module")
def ideal():
    return load_robot("ideal", slip=0)


@pytest.fixture(scope="module")
def perfect(ideal):
    return umbmark(ideal, runs=1, second_pass=True, body=PerfectOdometryBody(ideal.believed))


def test_perfect_odometry_gives_exactly_zero_errors(perfect):
    for t in perfect.tests:
        assert t.cg_cw == (0.0, 0.0) and t.cg_ccw == (0.0, 0.0) and t.e_max_syst == 0.0
    assert (perfect.e_d, perfect.e_b) == (1.0, 1.0)
    assert perfect.e_max_before_m == 0.0 and perfect.e_max_after_m == 0.0
    # nothing left after the correction: the improvement is infinite, not a division by zero
    assert perfect.improvement == math.inf
    assert perfect.to_dict()["improvement"] is None


def test_perfect_odometry_one_run_each_way_is_not_significant(perfect):
    # one run per direction: no standard error, so the rule is "not zero"; zero is not significant
    assert math.isnan(perfect.residual_std_error_m)
    assert perfect.residual_significant is False
    assert perfect.passes == 1 and len(perfect.tests) == 2


# ------------------------------------------------------------------------------------------------
# the smallest square: exactly min_side_bodies body diameters (2 * 0.07 m)


def test_a_side_of_exactly_two_body_diameters_is_accepted(ideal):
    side = 2.0 * (2.0 * ideal.true.body_radius)      # the limit, computed as umbmark computes it
    res = umbmark(ideal, side=side, runs=1)
    assert res.side == side
    assert res.before.side == side


def test_a_side_just_below_two_body_diameters_is_refused(ideal):
    with pytest.raises(InputError, match=r"^side: 0\.139 m is smaller than 2 body diameters "
                                         r"\(0\.14 m\); the square would be mostly turning$"):
        umbmark(ideal, side=0.139, runs=1)
    with pytest.raises(InputError, match=r"smaller than 3 body diameters \(0\.21 m\)"):
        umbmark(ideal, side=0.2, runs=1, min_side_bodies=3.0)


# ------------------------------------------------------------------------------------------------
# Borenstein's rule on hand-made tests: E_max,syst against 3 standard errors


def _test(cw_errors, ccw_errors):
    def runs(direction, errors):
        return [RunError(direction, i, (e[0], e[1], 0.0), (0.0, 0.0, 0.0), e, e, 0.0, 1.0, "done")
                for i, e in enumerate(errors)]
    return SquareTest.from_runs(0.5, (0.041, 0.041, 0.053), runs("cw", cw_errors),
                                runs("ccw", ccw_errors))


U = 1.0 / 64.0   # binary-exact errors: the c.g. and the standard error are exact


@pytest.mark.parametrize("a, b, ratio, significant", [
    (2, 1, 3.0, False),     # exactly 3 standard errors: not above
    (9, 5, 3.5, True),
    (7, 3, 2.5, False),
])
def test_three_standard_errors_rule(a, b, ratio, significant):
    # two cw runs (a, 0) and (b, 0): c.g. (a + b)/2, standard error |a - b|/2; ccw all zero
    t = _test([(a * U, 0.0), (b * U, 0.0)], [(0.0, 0.0), (0.0, 0.0)])
    assert t.e_max_syst == (a + b) / 2 * U and t.std_error == abs(a - b) / 2 * U
    assert t.e_max_syst == ratio * t.std_error
    assert _significant(t) is significant


def test_one_run_each_way_is_significant_unless_zero():
    assert _significant(_test([(U, 0.0)], [(0.0, 0.0)])) is True
    assert _significant(_test([(0.0, 0.0)], [(0.0, -U)])) is True
    assert _significant(_test([(0.0, 0.0)], [(0.0, 0.0)])) is False


# ------------------------------------------------------------------------------------------------
# a seeded noisy run: epuck-real, slip 0.1, 3 + 3 runs, seed 0


@pytest.fixture(scope="module")
def real():
    return load_robot("epuck-real")


@pytest.fixture(scope="module")
def noisy(real):
    return umbmark(real, runs=3, seed=0, second_pass=True, max_passes=3)


def test_second_pass_stops_once_the_residual_is_within_three_standard_errors(noisy):
    t = noisy.tests
    # before: 575.6 mm, after one pass 81.3 mm (both far above 3 s.e.: 49.9 and 29.8 mm), after
    # two 10.3 mm (3 s.e. = 20.2 mm: not)
    assert len(t) == 3 and noisy.passes == 2 and len(noisy.corrections) == 2
    assert [_significant(x) for x in t] == [True, True, False]
    assert t[0].e_max_syst == pytest.approx(0.5755563, rel=1e-6)
    assert t[1].e_max_syst == pytest.approx(0.0813256, rel=1e-6)
    assert t[2].e_max_syst == pytest.approx(0.01027982, rel=1e-6)
    assert noisy.residual_significant is False


def test_results_come_from_the_first_and_the_last_test(noisy):
    t = noisy.tests
    assert noisy.before is t[0] and noisy.after is t[2]
    assert noisy.e_max_before_m == t[0].e_max_syst and noisy.e_max_after_m == t[2].e_max_syst
    assert noisy.improvement == t[0].e_max_syst / t[2].e_max_syst
    assert noisy.residual_std_error_m == t[2].std_error != t[1].std_error
    # each pass is computed from the test before it, with the wheelbase then believed
    for k, c in enumerate(noisy.corrections):
        assert (c.cg_cw, c.cg_ccw) == (t[k].cg_cw, t[k].cg_ccw)
        assert c.wheelbase == t[k].believed[2]
    assert noisy.corrections[0].wheelbase == 0.053
    assert noisy.corrections[1].wheelbase == pytest.approx(0.053 * noisy.corrections[0].e_b, rel=1e-15)


def test_estimates_are_the_product_of_the_passes(noisy):
    c0, c1 = noisy.corrections
    assert noisy.e_d == pytest.approx(c0.e_d * c1.e_d, rel=1e-13)
    assert noisy.e_b == pytest.approx(c0.e_b * c1.e_b, rel=1e-13)
    cal = noisy.calibration
    assert noisy.e_b == cal.wheelbase / 0.053
    assert noisy.e_d == (cal.d_right / cal.d_left) / (0.041 / 0.041)
    assert cal.source == "umbmark L=0.5 m, 3+3 runs, 2 pass(es), seed=0"


def test_a_third_pass_when_the_second_is_still_significant(real):
    res = umbmark(real, runs=3, seed=4, second_pass=True, max_passes=3)
    assert res.passes == 3 and len(res.tests) == 4
    assert [_significant(x) for x in res.tests] == [True, True, True, False]
    assert res.after is res.tests[3]
    assert res.e_max_after_m == res.tests[3].e_max_syst
    # max_passes is a bound: two passes at most by default, even though the residual is significant
    two = umbmark(real, runs=3, seed=4, second_pass=True)
    assert two.passes == 2 and two.residual_significant is True


def test_the_before_test_uses_the_first_substream_of_key_zero(real):
    res = umbmark(real, runs=2, seed=5, measurement_error_mm=1.0)
    first = np.random.SeedSequence(5, spawn_key=(0,)).spawn(3)[0]
    again = square_test(real, 0.5, 2, first, 1.0)
    assert [r.error for r in res.before.cw + res.before.ccw] == [r.error for r in again.cw + again.ccw]
    assert res.before.cg_cw == again.cg_cw and res.before.cg_ccw == again.cg_ccw


def test_unequal_believed_wheels_give_the_ratio_relative_to_the_belief(ideal):
    # believed D_L = 40, D_R = 42 mm, b = 55 mm; the true wheels are 41 / 41 mm, b = 53 mm
    r = ideal.with_calibration(Calibration(0.040, 0.042, 0.055))
    res = umbmark(r, runs=1)
    assert res.believed == (0.040, 0.042, 0.055)
    d = res.to_dict(runs=False)
    assert d["believed"] == {"d_left_m": 0.040, "d_right_m": 0.042, "wheelbase_m": 0.055}
    assert "tests" not in d
    cal = res.calibration
    c = res.corrections[0]
    assert c.wheelbase == 0.055
    assert res.e_d == pytest.approx(c.e_d, rel=1e-13)
    assert res.e_d == pytest.approx((cal.d_right / cal.d_left) / (0.042 / 0.040), rel=1e-15)
    assert res.e_b == pytest.approx(cal.wheelbase / 0.055, rel=1e-15)
    # the right wheel is believed too large, so the correction makes the ratio smaller
    assert res.e_d < 1.0


def test_defaults(ideal):
    res = umbmark(ideal)
    assert (res.side, res.runs, res.seed, res.measurement_error_mm) == (0.5, 5, 0, 0.0)
    assert res.passes == 1 and len(res.tests) == 2
    assert len(res.before.cw) == len(res.before.ccw) == 5
    assert res.before.cw[0].measured == res.before.cw[0].true_pose[:2]
    assert "tests" in res.to_dict()


def test_the_default_seed_is_zero():
    r = load_robot("ideal")          # slip 0.1: the seed matters
    assert umbmark(r, runs=1).to_dict() == umbmark(r, runs=1, seed=0).to_dict()


def test_seed_is_reported_only_when_it_is_an_integer(ideal):
    assert umbmark(ideal, runs=1, seed=7).seed == 7
    assert umbmark(ideal, runs=1, seed=np.int64(7)).seed == 7
    assert umbmark(ideal, runs=1, seed=np.random.default_rng(7)).seed is None
    src = umbmark(ideal, runs=1, seed=np.random.SeedSequence(7)).calibration.source
    assert src == "umbmark L=0.5 m, 1+1 runs, 1 pass(es), seed=None"


def test_the_result_is_frozen(ideal):
    res = umbmark(ideal, runs=1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.e_d = 2.0


def test_effective_wheelbase_ratio_of_epuck_webots():
    r = load_robot("epuck-webots", slip=0)
    res = umbmark(r, runs=1)
    # true b 52 mm, believed 53; true D 40 mm, believed 41: E_b / E_s = (52/53) / (40/41)
    assert res.true_e_b_effective == pytest.approx((52 / 53) / (40 / 41), rel=1e-12)
