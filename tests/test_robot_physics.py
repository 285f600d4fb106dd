"""The simulated body and executor against analytic motion (SPEC §5, §6)."""
import math

import numpy as np
import pytest

from canav.errors import InputError
from canav.robot import (Body, DiffDriveBody, Drive, Geometry, Odometry, Pose, Rotate, World,
                         execute, load_robot)

IDEAL = load_robot("ideal", slip=0)


def test_ideal_drive_and_rotate_end_on_target():
    ex = execute(IDEAL, None, [Drive(0.5)], Pose(0, 0, 0), rng=0)
    assert ex.outcome == "done"
    assert abs(ex.true_pose.x - 0.5) < 5e-4 and abs(ex.true_pose.y) < 1e-12
    ex = execute(IDEAL, None, [Rotate(math.pi / 2)], Pose(0, 0, 0), rng=0)
    assert abs(math.degrees(ex.true_pose.theta) - 90) < 0.5
    assert math.hypot(ex.true_pose.x, ex.true_pose.y) < 1e-12          # on the spot
    ex = execute(IDEAL, None, [Drive(-0.2), Rotate(-math.pi)], Pose(1, 1, 0.3), rng=0)
    assert math.hypot(ex.true_pose.x - (1 - 0.2 * math.cos(0.3)), ex.true_pose.y - (1 - 0.2 * math.sin(0.3))) < 5e-4
    assert abs(ex.true_pose.theta - (0.3 - math.pi)) < math.radians(0.5)


def test_constant_unequal_wheel_speeds_follow_exact_circle():
    g = Geometry()
    b = DiffDriveBody(g, World.empty(), substeps=3)
    x0, y0, t0 = 0.2, -0.1, 0.7
    b.reset(Pose(x0, y0, t0))
    vl, vr = 200 * g.step_length_left, 350 * g.step_length_right          # m/s
    R = g.wheelbase / 2 * (vr + vl) / (vr - vl)
    cx, cy = x0 - R * math.sin(t0), y0 + R * math.cos(t0)
    pts = []
    for _ in range(500):
        b.step(0.008, 200, 350)
        pts.append(b.pose)
    pts = np.array(pts)
    assert np.allclose(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy), R, rtol=0, atol=1e-12)
    assert pts[-1, 2] == pytest.approx(t0 + 500 * 0.008 * (vr - vl) / g.wheelbase, abs=1e-12)
    assert b.distance == pytest.approx(R * (pts[-1, 2] - t0), rel=1e-6)   # chords of an arc


def test_encoders_count_whole_true_steps_with_fractions_carried():
    b = DiffDriveBody(Geometry(), World.empty())
    b.reset(Pose(0, 0, 0))
    counts = np.array([b.step(0.008, 130, -70) for _ in range(1000)])
    assert counts[:, 0].sum() == math.floor(1000 * 130 * 0.008 + 1e-9)
    assert counts[:, 1].sum() == math.floor(1000 * -70 * 0.008 + 1e-9)
    assert set(counts[:, 0]) <= {1, 2}                                    # 1.04 steps per control step
    assert b.step(0.008, 5000, 0)[0] == 8                                 # clipped to max 1000 steps/s


def test_unequal_diameters_curve_with_predicted_radius():
    r = load_robot("ideal", slip=0, true_d_left=0.0405, true_d_right=0.0415)
    ex = execute(r, None, [Drive(0.5)], Pose(0, 0, 0), rng=0)
    tr = ex.trajectory
    dl, dr, b = 0.0405, 0.0415, 0.053
    R = b / 2 * (dr + dl) / (dr - dl)                     # curves left (right wheel larger)
    d = np.hypot(tr.x - 0.0, tr.y - R)
    assert np.allclose(d, R, atol=1e-9)
    assert ex.true_pose.theta == pytest.approx(0.5 / R * 2 * 0.041 / (dl + dr), rel=2e-3)
    assert abs(ex.odom_pose.y) < 1e-12                     # odometry believes it went straight


@pytest.mark.parametrize("b_true", [0.050, 0.056])
def test_wheelbase_error_turns_by_predicted_angle(b_true):
    r = load_robot("ideal", slip=0, true_wheelbase=b_true)
    ex = execute(r, None, [Rotate(math.pi / 2)], Pose(0, 0, 0), rng=0)
    assert ex.odom_pose.theta == pytest.approx(math.pi / 2, abs=math.radians(0.1))
    assert ex.true_pose.theta == pytest.approx(ex.odom_pose.theta * 0.053 / b_true, abs=math.radians(0.1))
    assert r.e_b == pytest.approx(b_true / 0.053)


def test_odometry_midpoint_integration():
    g = Geometry()
    o = Odometry(g, Pose(0, 0, 0))
    o.update(100, 300)
    sl, sr = 100 * g.step_length_left, 300 * g.step_length_right
    dth = (sr - sl) / g.wheelbase
    assert o.pose == pytest.approx((0.5 * (sl + sr) * math.cos(dth / 2), 0.5 * (sl + sr) * math.sin(dth / 2), dth))


def _wall_world():
    return World(np.zeros((4, 10), bool), 0.07)           # 0.7 m x 0.28 m box, border walls


def test_driving_into_wall_never_penetrates_and_counts_one_collision():
    w = _wall_world()
    ex = execute(IDEAL, w, [Drive(0.4)], Pose(0.5, 0.14, 0.0), rng=0, stuck_time_s=20)
    tr = ex.trajectory
    assert ex.outcome == "done"                            # encoders reached the count
    assert tr.x.max() <= 0.7 - 0.035 + 1e-9
    assert ex.true_pose.x == pytest.approx(0.665, abs=1e-9)
    assert ex.collisions == 1
    assert ex.odom_pose.x == pytest.approx(0.9, abs=5e-4)   # wheels kept turning while blocked
    assert ex.distance_m == pytest.approx(0.165, abs=1e-9)
    assert ex.contact_time_s > 1.0


def test_wobble_against_wall_is_one_contact_episode():
    r = load_robot("ideal", slip=0.1)
    ex = execute(r, _wall_world(), [Drive(0.3), Rotate(3.0), Rotate(-3.0)], Pose(0.5, 0.14, 0.0), rng=2,
                 stuck_time_s=20)
    assert ex.collisions == 1 and ex.trajectory.contact[-1]
    ex = execute(r, _wall_world(), [Drive(0.3), Rotate(math.pi), Drive(0.1), Rotate(math.pi), Drive(0.2)],
                 Pose(0.5, 0.14, 0.0), rng=2, stuck_time_s=20)
    assert ex.collisions == 2                             # left the wall, came back


def test_stuck_detection_ends_a_blocked_motion():
    ex = execute(IDEAL, _wall_world(), [Drive(3.0), Rotate(1.0)], Pose(0.5, 0.14, 0.0), rng=0,
                 stuck_time_s=1.0)
    assert ex.outcome == "stuck" and ex.moves_done == 0 and ex.collisions == 1
    t_hit = ex.trajectory.t[np.argmax(ex.trajectory.contact)]
    assert ex.time_s == pytest.approx(t_hit + 1.0, abs=0.02)


def test_slides_along_wall_and_around_square_corner():
    obs = np.zeros((6, 10), bool)
    obs[2, 4] = True                                       # one square at x 0.28..0.35, y 0.14..0.21
    w = World(obs, 0.07)
    r = load_robot("ideal", slip=0.1)
    # aimed at the square's lower-left corner region: must slide around it
    ex = execute(r, w, [Drive(0.4)], Pose(0.1, 0.13, 0.0), rng=3)
    tr = ex.trajectory
    clear = np.array([w.clearance(x, y) for x, y in zip(tr.x, tr.y)])
    assert clear.min() >= 0.035 - 1e-9
    assert ex.collisions >= 1 and tr.x[-1] > 0.35           # got past the square
    # sliding along the bottom border at a shallow angle into it
    ex = execute(IDEAL, w, [Drive(0.4)], Pose(0.05, 0.036, -0.1), rng=0)
    assert ex.trajectory.y.min() >= 0.035 - 1e-9 and ex.collisions == 1
    assert ex.true_pose.x > 0.4                             # slid along, x kept advancing
    assert ex.true_pose.y == pytest.approx(0.035, abs=1e-9)


def test_disc_squeezes_through_a_gap_exactly_its_size_or_stops():
    obs = np.zeros((5, 7), bool)
    obs[1, 3] = obs[3, 3] = True                           # gap of one cell (70 mm = body diameter) at iy 2
    w = World(obs, 0.07)
    ex = execute(IDEAL, w, [Drive(0.3)], Pose(0.105, 0.175, 0.0), rng=0)
    clear = np.array([w.clearance(x, y) for x, y in zip(ex.trajectory.x, ex.trajectory.y)])
    assert clear.min() >= 0.035 - 1e-9


def test_start_overlapping_obstacle_is_an_input_error():
    with pytest.raises(InputError, match="overlaps"):
        execute(IDEAL, _wall_world(), [Drive(0.1)], Pose(0.01, 0.14, 0.0), rng=0)
    with pytest.raises(InputError, match="overlaps"):
        execute(IDEAL, _wall_world(), [Drive(0.1)], Pose(0.01, 0.14, 0.0), rng=0, engine="python")


def test_builtin_body_satisfies_protocol():
    assert isinstance(DiffDriveBody(Geometry(), World.empty()), Body)


@pytest.mark.parametrize("engine", ["fast", "python"])
def test_border_wall_margin_moves_the_wall_outward(engine):
    # an empty 3 x 3 grid of 0.1 m cells; the border wall stands 5 mm outside the grid
    w = World(np.zeros((3, 3), bool), 0.1, border_margin=0.005)
    ex = execute(IDEAL, w, [Drive(0.3)], Pose(0.15, 0.15, 0.0), rng=0, engine=engine)
    assert ex.trajectory.x.max() <= 0.3 + 0.005 - 0.035 + 1e-9
    assert ex.true_pose.x == pytest.approx(0.27, abs=1e-9)
    assert ex.collisions == 1
    assert w.clearance(0.15, 0.15) == pytest.approx(0.155)
    with pytest.raises(InputError, match="border_margin"):
        World(np.zeros((3, 3), bool), 0.1, border_margin=-1.0)
