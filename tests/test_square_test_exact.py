"""The UMBMark square test (calibration/procedure.py) pinned on exact cases: the motions of a run,
centres of gravity and standard errors of hand-made binary-exact end errors, the tie between two
equally large c.g.s, the pooled covariance by hand, the random streams of the runs and of the tape,
a noise-free run's end poses, and the defaults."""
from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from canav.calibration import RunError, SquareTest, pooled_covariance, square_primitives, square_test
from canav.errors import InputError
from canav.robot import Drive, Pose, Rotate, World, execute, load_robot

U = 1.0 / 64.0   # binary-exact errors, metres


def _runs(direction, errors):
    return [RunError(direction, i, (e[0], e[1], 0.0), (0.0, 0.0, 0.0), e, e, 0.0, 1.0, "done")
            for i, e in enumerate(errors)]


def _test(cw, ccw):
    """A square test made of end errors given in units of U."""
    scaled = lambda errors: [(x * U, y * U) for x, y in errors]   # noqa: E731
    return SquareTest.from_runs(0.5, (0.041, 0.041, 0.053), _runs("cw", scaled(cw)),
                                _runs("ccw", scaled(ccw)))


# ------------------------------------------------------------------------------------------------
# the motions


def test_the_motions_of_one_run():
    h = math.pi / 2.0
    assert square_primitives(0.5, clockwise=True) == [Drive(0.5), Rotate(-h)] * 4
    assert square_primitives(0.25, clockwise=False) == [Drive(0.25), Rotate(h)] * 4
    assert Rotate(-h).angle == -1.5707963267948966


# ------------------------------------------------------------------------------------------------
# centres of gravity and standard errors by hand


def test_centre_of_gravity_and_standard_error_of_three_runs():
    # cw x errors 4, 4, 1 (mean 3, squared deviations 1 + 1 + 4 = 6, sample variance 3), y all 5:
    # c.g. (3, 5) U, standard error sqrt((3 + 0) / 3) U = U
    t = _test([(4, 5), (4, 5), (1, 5)], [(2, 0), (0, 2)])
    assert t.cg_cw == (3 * U, 5 * U)
    assert t.se_cw == U
    # ccw (2, 0), (0, 2): c.g. (1, 1) U, variances 2 and 2, standard error sqrt(4 / 2) U
    assert t.cg_ccw == (U, U)
    assert t.se_ccw == pytest.approx(math.sqrt(2.0) * U, rel=1e-15)
    assert t.e_max_syst == math.hypot(3 * U, 5 * U)
    assert t.std_error == t.se_cw          # the cw c.g. is the larger one
    assert t.side == 0.5 and t.believed == (0.041, 0.041, 0.053)
    np.testing.assert_array_equal(t.errors("cw"), np.array([[4, 5], [4, 5], [1, 5]]) * U)
    np.testing.assert_array_equal(t.errors("ccw"), np.array([[2, 0], [0, 2]]) * U)


def test_one_run_each_way_has_no_standard_error_and_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")    # no "degrees of freedom <= 0" from numpy
        t = _test([(1, 2)], [(-3, 5)])
    assert t.cg_cw == (U, 2 * U) and t.cg_ccw == (-3 * U, 5 * U)
    assert math.isnan(t.se_cw) and math.isnan(t.se_ccw)
    assert t.errors("cw").shape == (1, 2)
    d = t.to_dict()
    assert d["se_cw"] is None and d["se_ccw"] is None


def test_two_runs_have_a_standard_error():
    t = _test([(1, 0), (3, 0)], [(0, 0), (0, 0)])
    assert t.cg_cw == (2 * U, 0.0)
    assert t.se_cw == U                   # variance 2 U², sqrt(2 / 2) U
    assert t.se_ccw == 0.0


def test_equally_large_centres_of_gravity_take_the_clockwise_standard_error():
    # |(3, 4)| = |(5, 0)| = 5 U exactly; cw runs agree (s.e. 0), ccw runs differ (s.e. U)
    t = _test([(3, 4), (3, 4)], [(5, 1), (5, -1)])
    assert math.hypot(*t.cg_cw) == math.hypot(*t.cg_ccw) == 5 * U
    assert (t.se_cw, t.se_ccw) == (0.0, U)
    assert t.std_error == 0.0
    # the larger c.g. decides, in either direction
    assert _test([(3, 4), (3, 4)], [(4, 1), (4, -1)]).std_error == 0.0
    assert _test([(3, 4), (3, 4)], [(6, 1), (6, -1)]).std_error == U


def test_runs_and_tests_are_frozen_and_serialise_as_lists():
    t = _test([(1, 2)], [(3, 4)])
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.cw[0].index = 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.e_max_syst = 0.0
    assert t.cw[0].to_dict() == {"direction": "cw", "index": 0, "true_pose": [U, 2 * U, 0.0],
                                 "odom_pose": [0.0, 0.0, 0.0], "measured": [U, 2 * U],
                                 "error": [U, 2 * U], "error_theta": 0.0, "time_s": 1.0,
                                 "outcome": "done"}


# ------------------------------------------------------------------------------------------------
# the pooled covariance by hand


def test_pooled_covariance_by_hand():
    a = _test([(4, 5), (2, 5)], [(1, 0), (-1, 0), (0, 1), (0, -1)])
    b = _test([(2, 3), (0, 1)], [(7, 7)])
    # cw deviations (1, 0), (-1, 0) and (1, 1), (-1, -1): sum of outer products [[4, 2], [2, 2]] U²
    # over (2 - 1) + (2 - 1) = 2 degrees of freedom
    np.testing.assert_array_equal(pooled_covariance([a, b], "cw"), np.array([[2, 1], [1, 1]]) * U * U)
    # ccw: [[2, 0], [0, 2]] U² from a, nothing from b's single run, (4 - 1) + (1 - 1) = 3 dof
    np.testing.assert_allclose(pooled_covariance([a, b], "ccw"), np.eye(2) * 2 / 3 * U * U, rtol=1e-15)
    # one test of two runs: one degree of freedom
    np.testing.assert_array_equal(pooled_covariance([a], "cw"), np.array([[2, 0], [0, 0]]) * U * U)


def test_pooled_covariance_needs_two_runs():
    one = _test([(1, 2)], [(3, 4)])
    with pytest.raises(InputError, match="at least two runs"):
        pooled_covariance([one, one], "cw")


# ------------------------------------------------------------------------------------------------
# the simulated test


def test_noise_free_run_end_poses():
    """The ideal robot, noise-free, one run each way: the cw and ccw squares are mirror images;
    the end poses are pinned (each quarter turn is 90.008°, the encoders' quantisation)."""
    t = square_test(load_robot("ideal", slip=0), runs=1)
    cw, ccw = t.cw[0], t.ccw[0]
    assert (cw.direction, cw.index, ccw.direction, ccw.index) == ("cw", 0, "ccw", 0)
    assert cw.true_pose == pytest.approx((-0.0018011648667, -0.00078135952679, -6.2759774266760), rel=1e-9)
    assert cw.odom_pose == pytest.approx((-0.0020513968362, -0.00076149584808, -6.2774355998702), rel=1e-9)
    assert cw.error == pytest.approx((0.000250231970, -0.0000198636787), rel=1e-8)
    assert cw.error_theta == pytest.approx(0.00145817319, rel=1e-8)
    assert cw.measured == cw.true_pose[:2]
    assert cw.time_s == pytest.approx(77.416, abs=1e-9) and cw.outcome == "done"
    assert ccw.true_pose == pytest.approx((cw.true_pose[0], -cw.true_pose[1], -cw.true_pose[2]), rel=1e-12)
    assert ccw.error_theta == pytest.approx(-cw.error_theta, rel=1e-9)


def test_the_heading_error_is_true_minus_odometry_wrapped():
    t = square_test(load_robot("epuck-real", slip=0), runs=1)
    # the true robot under-turns by about 0.16 rad a corner: cw ends 0.63 rad left of the odometry
    assert t.cw[0].error_theta == pytest.approx(-6.910979869 + 6.277435600, rel=1e-8)
    assert t.ccw[0].error_theta == pytest.approx(4.842617432 - 6.277435600, rel=1e-8)


def test_runs_and_tape_use_their_own_substreams():
    r = load_robot("epuck-webots")        # slip 0.1
    t = square_test(r, 0.5, 2, np.random.SeedSequence(11), measurement_error_mm=2.0)
    *run_streams, tape_stream = np.random.SeedSequence(11).spawn(3)
    tape = np.random.default_rng(tape_stream)
    for runs, dss, cw in ((t.cw, run_streams[0], True), (t.ccw, run_streams[1], False)):
        for run, rss in zip(runs, dss.spawn(2)):
            ex = execute(r, World.empty(), square_primitives(0.5, cw), Pose(0.0, 0.0, 0.0),
                         rng=np.random.default_rng(rss), record=False)
            assert run.true_pose == (ex.true_pose.x, ex.true_pose.y, ex.true_pose.theta)
            assert run.odom_pose == (ex.odom_pose.x, ex.odom_pose.y, ex.odom_pose.theta)
            mx = ex.true_pose.x + 0.002 * tape.standard_normal()
            my = ex.true_pose.y + 0.002 * tape.standard_normal()
            assert run.measured == (mx, my)
            assert run.error == (mx - ex.odom_pose.x, my - ex.odom_pose.y)


def test_defaults_and_an_int_seed():
    r = load_robot("ideal")               # slip 0.1: the seed matters
    t = square_test(r)
    assert t.side == 0.5 and len(t.cw) == len(t.ccw) == 5
    assert all(run.measured == run.true_pose[:2] for run in t.cw + t.ccw)
    assert t.to_dict() == square_test(r, 0.5, 5, 0, 0.0).to_dict()
    assert t.to_dict() == square_test(r, 0.5, 5, np.random.SeedSequence(0, spawn_key=(0,))).to_dict()


def test_a_run_that_does_not_finish_is_refused():
    with pytest.raises(InputError, match=r"^UMBMark: cw run 0 did not finish \(timeout\)"):
        square_test(load_robot("ideal", slip=0), runs=1, max_time_s=1.0)
