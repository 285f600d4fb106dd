"""The executor against numbers worked out by hand on the ideal robot (no slip).

Ideal robot: D = 0.041 m, N = 1000 steps/rev -> s = pi * 0.041 / 1000 m per encoder step;
b = 0.053 m; control_dt = 0.008 s; cruise 250 steps/s = 2 steps per control step, slow 50 steps/s
= 0.4 steps per control step once at most 80 steps remain; done when at most half a step remains.
An encoder counts floor(wheel position in steps) (so a wheel turning backwards by 0.4 steps
already reads -1).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from canav.robot import load_robot
from canav.robot.contact import PUSH_PASSES, resolve_position
from canav.robot.executor import Drive, Rotate, execute
from canav.robot.geometry import Pose
from canav.robot.odometry import Odometry
from canav.robot.world import World

S = math.pi * 0.041 / 1000
B = 0.053
ENGINES = ["fast", "python"]


@pytest.fixture(scope="module")
def ideal():
    return load_robot("ideal", slip=0)


@pytest.mark.parametrize("engine", ENGINES)
def test_drive_encoder_counts_and_duration(ideal, engine):
    # 0.1 m = 776.36 steps. Cruise while more than 80 remain: 349 steps to 698 counts (77.36 left
    # after the last); slow 0.4/step: 195 steps to 776 counts (0.36 <= 0.5 left) -> 544 steps.
    ex = execute(ideal, None, [Drive(0.1)], Pose(0, 0, 0), rng=1, engine=engine)
    assert ex.outcome == "done" and ex.moves_done == 1
    assert (ex.state.steps, ex.state.count_left, ex.state.count_right) == (544, 776, 776)
    assert ex.time_s == pytest.approx(4.352, abs=1e-12)
    assert ex.true_pose.x == pytest.approx(776 * S, abs=1e-13)
    assert ex.odom_pose.x == pytest.approx(776 * S, abs=1e-13)
    assert ex.true_pose.y == 0.0 and ex.true_pose.theta == 0.0
    assert ex.distance_m == pytest.approx(776 * S, abs=1e-13)
    assert len(ex.trajectory) == 545 and ex.trajectory.t[-1] == pytest.approx(4.352)


@pytest.mark.parametrize("engine", ENGINES)
def test_drive_backwards_counts_floor(ideal, engine):
    # backwards the counts read -ceil(position): 349 cruise steps to -698, then slow until
    # ceil(698 + 0.4 n) >= 776 (0.36 steps left at most): n = 193 -> 542 steps, wheels at 775.2
    ex = execute(ideal, None, [Drive(-0.1)], Pose(0, 0, 0), rng=1, engine=engine)
    assert (ex.state.steps, ex.state.count_left, ex.state.count_right) == (542, -776, -776)
    assert ex.true_pose.x == pytest.approx(-775.2 * S, abs=1e-13)
    assert ex.odom_pose.x == pytest.approx(-776 * S, abs=1e-13)


@pytest.mark.parametrize("engine", ENGINES)
def test_no_slowdown_drives_at_cruise_to_the_end(engine):
    robot = load_robot("ideal", slip=0, slowdown_steps=0)
    ex = execute(robot, None, [Drive(0.1)], Pose(0, 0, 0), rng=1, engine=engine)
    # 2 counts a step: 776 counts (0.36 left) after 388 steps
    assert (ex.state.steps, ex.state.count_left) == (388, 776)
    assert ex.time_s == pytest.approx(3.104, abs=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_quarter_turn_exact_angle_and_duration(ideal, engine):
    # pi/2 = 646.34 s/b (progress in s/b is right count - left count). Cruise 122 steps to
    # +-244 (progress 488, 79.17 counts per wheel left <= 80); slow: the wheels at q = 244 + 0.4 n
    # read floor(q) and -ceil(q); progress floor + ceil >= 646 first at n = 198 (q = 323.2,
    # 323 + 324 = 647) -> 320 steps = 2.56 s; the true wheels turned 323.2 steps each.
    ex = execute(ideal, None, [Rotate(math.pi / 2)], Pose(0, 0, 0), rng=1, engine=engine)
    assert ex.outcome == "done"
    assert (ex.state.steps, ex.state.count_left, ex.state.count_right) == (320, -324, 323)
    assert ex.time_s == pytest.approx(2.56, abs=1e-12)
    assert ex.true_pose.theta == pytest.approx(2 * 323.2 * S / B, abs=1e-12)   # 1.5709386 rad
    assert math.degrees(ex.true_pose.theta) == pytest.approx(90.0081, abs=1e-4)
    assert ex.odom_pose.theta == pytest.approx(647 * S / B, abs=1e-12)
    assert (ex.true_pose.x, ex.true_pose.y) == (0.0, 0.0) and ex.distance_m == 0.0


def test_odometry_step_formulas():
    # one wheel only: ds = s/2, dth = s/b, midpoint heading dth/2
    o = Odometry(load_robot("ideal").believed, Pose(1.0, 2.0, 0.5))
    p = o.update(0, 1)
    dth = S / B
    assert p.theta == pytest.approx(0.5 + dth, abs=1e-15)
    assert p.x == pytest.approx(1.0 + 0.5 * S * math.cos(0.5 + dth / 2), abs=1e-15)
    assert p.y == pytest.approx(2.0 + 0.5 * S * math.sin(0.5 + dth / 2), abs=1e-15)
    p = o.update(-3, 0)
    assert p.theta == pytest.approx(0.5 + 4 * dth, abs=1e-15)
    o.reset(Pose(0, 0, 0))
    assert o.pose == Pose(0.0, 0.0, 0.0)


# ---------------------------------------------------------------------------- concave corner

def corner_grid():
    """3 x 3 cells of 0.2 m: column ix = 2 and row iy = 2 solid, an inner corner at (0.4, 0.4)."""
    obs = np.zeros((3, 3), bool)
    obs[:, 2] = True
    obs[2, :] = True
    return obs


def test_push_out_of_a_concave_corner_takes_two_passes():
    # target (0.37, 0.37) is 0.03 from both walls: one push leaves it 0.03 from the other,
    # the second puts the disc (r = 0.035) at (0.365, 0.365), touching both
    assert PUSH_PASSES >= 2
    u = corner_grid().astype(np.uint8)
    x, y, d, contact = resolve_position(0.36, 0.36, 0.37, 0.37, 0.035, u, 0.0, 0.0, 0.2, -1.0, 2)
    assert (x, y) == (pytest.approx(0.365, abs=1e-15), pytest.approx(0.365, abs=1e-15))
    assert d == pytest.approx(0.035, abs=1e-15) and contact
    # along one wall only: one push, the y coordinate kept
    x, y, d, contact = resolve_position(0.36, 0.30, 0.37, 0.30, 0.035, u, 0.0, 0.0, 0.2, -1.0, 2)
    assert (x, y) == (pytest.approx(0.365, abs=1e-15), 0.30) and contact
    # free target: taken as it is, no contact
    x, y, d, contact = resolve_position(0.30, 0.30, 0.31, 0.30, 0.035, u, 0.0, 0.0, 0.2, -1.0, 2)
    assert (x, y, contact) == (0.31, 0.30, False) and d == pytest.approx(0.09, abs=1e-15)


@pytest.mark.parametrize("engine", ENGINES)
def test_drive_into_a_concave_corner_sticks_there(ideal, engine):
    # from (0.2, 0.2) at 45 deg: 0.165 * sqrt 2 = 0.23335 m to the touching pose (0.365, 0.365).
    # 905 cruise steps (2 counts each, 0.23313 m) stay clear; step 906 is pushed into the corner
    # and moves 0.2 mm < 1 mm, so it is the first no-progress step: stuck after 625 such steps
    # (5 s) -> 1530 steps = 12.24 s, one collision, the wheels still counting 2 a step.
    ex = execute(ideal, World(corner_grid(), 0.2), [Drive(0.5)], Pose(0.2, 0.2, math.pi / 4),
                 rng=1, engine=engine)
    assert ex.outcome == "stuck" and ex.moves_done == 0
    assert ex.true_pose.x == pytest.approx(0.365, abs=1e-12)
    assert ex.true_pose.y == pytest.approx(0.365, abs=1e-12)
    assert ex.collisions == 1
    assert ex.time_s == pytest.approx(12.24, abs=1e-12)
    assert ex.contact_time_s == pytest.approx(5.0, abs=1e-12)
    assert ex.distance_m == pytest.approx(0.165 * math.sqrt(2), abs=1e-12)
    assert ex.state.count_left == ex.state.count_right == 3060


def test_arc_step_quarter_circle_and_straight_limit():
    from canav.robot.contact import arc_step

    # a quarter of the unit circle from (0, 0) heading E: ends at (1, 1) heading N
    dx, dy, th = arc_step(0.0, 0.0, 0.0, math.pi / 2, math.pi / 2)
    assert (dx, dy, th) == (pytest.approx(1.0, abs=1e-15), pytest.approx(1.0, abs=1e-15), math.pi / 2)
    # half circle of radius 2 from heading N: chord 4 pointing W
    dx, dy, th = arc_step(5.0, 5.0, math.pi / 2, 2 * math.pi, math.pi)
    assert (dx, dy) == (pytest.approx(-4.0, abs=1e-14), pytest.approx(0.0, abs=1e-14))
    # below 2e-4 rad the series sin(h)/h = 1 - h^2/6 is used: chord 1 - (5e-5)^2 / 6
    dx, dy, th = arc_step(0.0, 0.0, 0.0, 1.0, 1e-4)
    assert math.hypot(dx, dy) == pytest.approx(1 - 5e-5 ** 2 / 6, abs=1e-16)
    assert math.atan2(dy, dx) == pytest.approx(5e-5, abs=1e-16) and th == 1e-4
    dx, dy, th = arc_step(0.0, 0.0, 0.0, 1.0, 0.0)
    assert (dx, dy, th) == (1.0, 0.0, 0.0)


def test_nearest_geometry_literal():
    from canav.robot.contact import nearest_geometry

    obs = np.zeros((3, 3), np.uint8)
    obs[1, 1] = 1                                   # the square [0.2, 0.4]^2 (cells of 0.2 m)
    # outside, off a corner: distance to the corner (0.2, 0.2), normal along the diagonal
    d, nx, ny = nearest_geometry(0.1, 0.1, obs, 0.0, 0.0, 0.2, -1.0, 2)
    assert d == pytest.approx(0.1 * math.sqrt(2)) and (nx, ny) == (pytest.approx(-math.sqrt(0.5)),) * 2
    # inside, nearest the top side (0.05 away): clearance -0.05, pushed out upwards
    d, nx, ny = nearest_geometry(0.28, 0.35, obs, 0.0, 0.0, 0.2, -1.0, 2)
    assert (d, nx, ny) == (pytest.approx(-0.05), 0.0, 1.0)
    # inside, nearest the left side
    d, nx, ny = nearest_geometry(0.21, 0.3, obs, 0.0, 0.0, 0.2, -1.0, 2)
    assert (d, nx, ny) == (pytest.approx(-0.01), -1.0, 0.0)
    # the border wall 0.01 outside the grid: the right wall at x = 0.61
    d, nx, ny = nearest_geometry(0.58, 0.3, obs, 0.0, 0.0, 0.2, 0.01, 2)
    assert (d, nx, ny) == (pytest.approx(0.03), -1.0, 0.0)
    # the bottom wall, nearer than the square
    d, nx, ny = nearest_geometry(0.3, 0.02, obs, 0.0, 0.0, 0.2, 0.0, 2)
    assert (d, nx, ny) == (pytest.approx(0.02), 0.0, 1.0)
    # the square beyond reach is not seen; nothing at all: inf
    d, _, _ = nearest_geometry(0.3, 0.1, obs, 0.0, 0.0, 0.2, -1.0, 0)
    assert d == math.inf
    assert nearest_geometry(0.3, 0.1, np.zeros((0, 0), np.uint8), 0.0, 0.0, 0.2, 0.0, 2)[0] == math.inf


def test_odometry_uses_each_wheels_own_diameter():
    from canav.robot.geometry import Geometry

    g = Geometry(0.040, 0.044, 0.050, 500, 0.035)
    o = Odometry(g)                               # starts at the origin facing E
    assert o.pose == Pose(0.0, 0.0, 0.0)
    sl, sr = math.pi * 0.040 / 500, math.pi * 0.044 / 500
    assert (o.step_left, o.step_right) == (pytest.approx(sl, abs=1e-18), pytest.approx(sr, abs=1e-18))
    p = o.update(10, 10)                          # the right wheel goes 10 % farther: turns left
    dth = 10 * (sr - sl) / 0.050
    assert p.theta == pytest.approx(dth, abs=1e-15)
    assert p.x == pytest.approx(5 * (sl + sr) * math.cos(dth / 2), abs=1e-15)
    assert p.y == pytest.approx(5 * (sl + sr) * math.sin(dth / 2), abs=1e-15)
    o.reset((1.0, -2.0, 3.0))
    assert o.pose == Pose(1.0, -2.0, 3.0) and isinstance(o.x, float)


@pytest.mark.parametrize("engine", ENGINES)
def test_timeout_and_stuck_limits_in_whole_control_steps(ideal, engine):
    # max_time_s 1.0 -> floor(1.0 / 0.008) = 125 steps, 250 counts of a 0.5 m drive
    ex = execute(ideal, None, [Drive(0.5)], Pose(0, 0, 0), rng=1, engine=engine, max_time_s=1.0)
    assert (ex.outcome, ex.state.steps, ex.state.count_left, ex.moves_done) == ("timeout", 125, 250, 0)
    assert ex.time_s == pytest.approx(1.0, abs=1e-12)
    # continuing keeps the clock: the limit is cumulative, so 0.5 s more runs 62 steps (0.496 s)
    more = execute(ideal, None, [Drive(0.5)], state=ex.state, engine=engine, max_time_s=1.5)
    assert (more.outcome, more.state.steps) == ("timeout", 187)
    assert more.time_s == pytest.approx(1.496, abs=1e-12)
    assert ex.state.steps == 125                     # the earlier state is not modified
    # stuck_time_s 0.1 -> ceil(0.1 / 0.008) = 13 no-progress steps in the corner
    stuck = execute(ideal, World(corner_grid(), 0.2), [Drive(0.5)], Pose(0.2, 0.2, math.pi / 4),
                    rng=1, engine=engine, stuck_time_s=0.1)
    assert stuck.outcome == "stuck" and stuck.state.steps == 905 + 13
    assert stuck.contact_time_s == pytest.approx(13 * 0.008, abs=1e-12)


def test_nearest_geometry_other_wall_and_square_sides():
    from canav.robot.contact import nearest_geometry

    obs = np.zeros((3, 3), np.uint8)
    obs[1, 1] = 1
    # the top wall (y = 0.6), pointing down
    d, nx, ny = nearest_geometry(0.3, 0.57, obs, 0.0, 0.0, 0.2, 0.0, 2)
    assert (d, nx, ny) == (pytest.approx(0.03), 0.0, -1.0)
    # the left wall beats a farther square
    d, nx, ny = nearest_geometry(0.01, 0.3, obs, 0.0, 0.0, 0.2, 0.0, 2)
    assert (d, nx, ny) == (pytest.approx(0.01), 1.0, 0.0)
    # inside the square, nearest its bottom side (y = 0.2): out downwards
    d, nx, ny = nearest_geometry(0.3, 0.21, obs, 0.0, 0.0, 0.2, -1.0, 2)
    assert (d, nx, ny) == (pytest.approx(-0.01), 0.0, -1.0)
    # inside, nearest the right side
    d, nx, ny = nearest_geometry(0.39, 0.3, obs, 0.0, 0.0, 0.2, -1.0, 2)
    assert (d, nx, ny) == (pytest.approx(-0.01), 1.0, 0.0)
    # a square in the bottom row seen from above it (the search window starts at row 0)
    low = np.zeros((3, 3), np.uint8)
    low[0, 1] = 1
    d, nx, ny = nearest_geometry(0.3, 0.25, low, 0.0, 0.0, 0.2, -1.0, 1)
    assert (d, nx, ny) == (pytest.approx(0.05), 0.0, 1.0)


def test_neighbour_reach_formula():
    from canav.robot.contact import neighbour_reach

    # move per sub-step = 1000 * 1.1 * 0.008 / 2 steps of pi * 0.041 / 1000 m = 0.000567 m;
    # radius + move + 1 mm = 0.0365674 m: 2 cells of 0.0365 m, 1 of 0.0366 m
    g = load_robot("ideal").true
    obs = np.zeros((2, 2), bool)
    assert neighbour_reach(g, World(obs, 0.0365), 1000.0, 0.1, 0.008, 2) == 2
    assert neighbour_reach(g, World(obs, 0.0366), 1000.0, 0.1, 0.008, 2) == 1
    assert neighbour_reach(g, World(obs, 0.07), 1000.0, 0.1, 0.008, 2) == 1


# ------------------------------------------------- contact geometry: ties, windows, tolerances
# Binary-exact coordinates (multiples of 1/64) so that every distance below is exact.

def test_nearest_geometry_nothing_near_has_no_normal():
    from canav.robot.contact import nearest_geometry

    obs = np.zeros((3, 3), np.uint8)
    obs[1, 1] = 1
    # no obstacle array at all, a square out of reach, walls infinitely far: (inf, 0, 0)
    assert nearest_geometry(0.3, 0.1, np.zeros((0, 0), np.uint8), 0.0, 0.0, 0.2, 0.0, 2) == (math.inf, 0.0, 0.0)
    assert nearest_geometry(0.3, 0.1, obs, 0.0, 0.0, 0.2, -1.0, 0) == (math.inf, 0.0, 0.0)
    assert nearest_geometry(0.3, 0.1, obs, 0.0, 0.0, 0.2, math.inf, 0) == (math.inf, 0.0, 0.0)


def test_nearest_geometry_ties_go_to_the_first_wall():
    from canav.robot.contact import nearest_geometry

    obs = np.zeros((4, 4), np.uint8)               # x in [1, 2], y in [2, 3] (origin (1, 2))
    # the centre: all four walls 0.5 away; the left one (checked first) wins
    assert nearest_geometry(1.5, 2.5, obs, 1.0, 2.0, 0.25, 0.0, 1) == (0.5, 1.0, 0.0)
    # left and right tie, bottom and top farther: the left wall
    narrow = np.zeros((4, 2), np.uint8)             # x in [1, 1.5], y in [2, 3]
    assert nearest_geometry(1.25, 2.5, narrow, 1.0, 2.0, 0.25, 0.0, 1) == (0.25, 1.0, 0.0)
    # right and bottom tie (0.125): the right wall comes before the bottom one
    assert nearest_geometry(1.875, 2.125, obs, 1.0, 2.0, 0.25, 0.0, 1) == (0.125, -1.0, 0.0)
    # bottom and top tie, left and right farther: the bottom wall
    wide = np.zeros((2, 4), np.uint8)               # x in [1, 2], y in [2, 2.5]
    assert nearest_geometry(1.5, 2.25, wide, 1.0, 2.0, 0.25, 0.0, 1) == (0.25, 0.0, 1.0)
    # right and top tie: the right wall; left and top tie: the left wall
    assert nearest_geometry(1.875, 2.875, obs, 1.0, 2.0, 0.25, 0.0, 1) == (0.125, -1.0, 0.0)
    assert nearest_geometry(1.125, 2.875, obs, 1.0, 2.0, 0.25, 0.0, 1) == (0.125, 1.0, 0.0)


def test_nearest_geometry_ties_between_squares_and_walls():
    from canav.robot.contact import nearest_geometry

    obs = np.zeros((3, 4), np.uint8)
    obs[1, 1] = 1                                   # the square [0.25, 0.5] x [0.25, 0.5]
    # the left wall and the square's left side both 0.125 away: the wall (checked first) wins
    assert nearest_geometry(0.125, 0.375, obs, 0.0, 0.0, 0.25, 0.0, 2) == (0.125, 1.0, 0.0)
    # two squares side by side, the point on their shared side (x = 0.5): clearance 0, and the
    # first square in row-major order (the left one) pushes out through its right side
    obs[1, 2] = 1
    d, nx, ny = nearest_geometry(0.5, 0.375, obs, 0.0, 0.0, 0.25, -1.0, 2)
    assert (d, nx, ny) == (0.0, 1.0, 0.0)
    # two squares 0.125 away on either side (left one first in row-major order)
    two = np.zeros((1, 3), np.uint8)
    two[0, 0] = two[0, 2] = 1                       # [0, 0.25] and [0.5, 0.75], y in [0, 0.25]
    assert nearest_geometry(0.375, 0.125, two, 0.0, 0.0, 0.25, -1.0, 1) == (0.125, 1.0, 0.0)


def test_nearest_geometry_inside_a_square():
    from canav.robot.contact import nearest_geometry

    obs = np.zeros((3, 3), np.uint8)
    obs[1, 1] = 1                                   # [1.25, 1.5] x [2.25, 2.5] (origin (1, 2))
    # the exact centre: all four sides 0.125 away, out through the left side (checked first)
    assert nearest_geometry(1.375, 2.375, obs, 1.0, 2.0, 0.25, -1.0, 1) == (-0.125, -1.0, 0.0)
    # inside a square at the border, nearest its left side, which is also the grid's edge where
    # the wall stands (wall 0): the left wall is 1/16 away, the square's side 1/16 inside -> -1/16
    edge = np.zeros((3, 3), np.uint8)
    edge[1, 0] = 1                                  # [0, 0.25] x [0.25, 0.5]
    assert nearest_geometry(0.0625, 0.375, edge, 0.0, 0.0, 0.25, 0.0, 1) == (-0.0625, -1.0, 0.0)


def test_nearest_geometry_search_window():
    from canav.robot.contact import nearest_geometry

    # a non-zero origin: the square of cell (1, 1) at [1.25, 1.5] x [2.25, 2.5], seen from below
    obs = np.zeros((3, 3), np.uint8)
    obs[1, 1] = 1
    assert nearest_geometry(1.375, 2.125, obs, 1.0, 2.0, 0.25, -1.0, 1) == (0.125, 0.0, -1.0)
    assert nearest_geometry(1.125, 2.375, obs, 1.0, 2.0, 0.25, -1.0, 1) == (0.125, -1.0, 0.0)
    # column 0 and row 0 are inside the window [c - reach, c + reach] clipped to the grid
    col0 = np.zeros((3, 3), np.uint8)
    col0[1, 0] = 1
    assert nearest_geometry(0.375, 0.375, col0, 0.0, 0.0, 0.25, -1.0, 1) == (0.125, 1.0, 0.0)
    # ... but never beyond it: the last column / row is not seen again at index -1 (no wrap-around)
    last_col = np.zeros((3, 3), np.uint8)
    last_col[1, 2] = 1
    assert nearest_geometry(0.0625, 0.375, last_col, 0.0, 0.0, 0.25, -1.0, 1) == (math.inf, 0.0, 0.0)
    last_row = np.zeros((3, 3), np.uint8)
    last_row[2, 1] = 1
    assert nearest_geometry(0.375, 0.0625, last_row, 0.0, 0.0, 0.25, -1.0, 1) == (math.inf, 0.0, 0.0)
    # the point's cell is floor((x - ox) / cell) as in GridMap.world_to_cell: x = 1.0 with cells of
    # 0.1 is cell 10 (1.0 / 0.1 rounds to 10.0, although 1.0 // 0.1 = 9.0), so with reach 1
    # the window is cells 9..11 and sees the square of cell 11 at [1.1, 1.2]
    far = np.zeros((13, 13), np.uint8)
    far[5, 11] = 1
    d, nx, ny = nearest_geometry(1.0, 0.55, far, 0.0, 0.0, 0.1, -1.0, 1)
    assert (d, nx, ny) == (pytest.approx(0.1, abs=1e-15), -1.0, 0.0)
    d, nx, ny = nearest_geometry(0.55, 1.0, far.T.copy(), 0.0, 0.0, 0.1, -1.0, 1)
    assert (d, nx, ny) == (pytest.approx(0.1, abs=1e-15), 0.0, -1.0)


def test_resolve_position_tolerances():
    from canav.robot.contact import CONTACT_EPS, PENETRATION_TOL

    assert (PENETRATION_TOL, CONTACT_EPS) == (1e-12, 1e-9)
    free = np.zeros((4, 4), np.uint8)               # walls at x = 0 and 1, y = 0 and 1
    r = 0.0625

    def resolve(tx):
        return resolve_position(0.5, 0.5, tx, 0.5, r, free, 0.0, 0.0, 0.25, 0.0, 1)

    # a penetration of 2^-42 m (< 1e-12) is accepted: the target stands as it is
    tx = 0.0625 - 2.0 ** -42
    assert resolve(tx) == (tx, 0.5, tx, True)
    # a penetration of exactly PENETRATION_TOL too (neither pushed nor cancelled)
    tx = 0.0625 - 1e-12
    assert resolve(tx) == (tx, 0.5, tx, True)
    # 2e-12 is pushed out to touch the wall exactly
    x, y, d, contact = resolve(0.0625 - 2e-12)
    assert (x, y, contact) == (0.0625, 0.5, True) and d == 0.0625
    # clearance exactly r + CONTACT_EPS is still contact; 2e-9 beyond it is not
    tx = 0.0625 + 1e-9
    assert resolve(tx) == (tx, 0.5, tx, True)
    tx = 0.0625 + 2e-9
    assert resolve(tx) == (tx, 0.5, tx, False)


def test_resolve_position_push_passes_through_a_solid_strip():
    # a row of n solid cells of 1/16 m (cells (0..n-1, 1), origin (1, 2)), disc radius 3/64 m.
    # The target, 1/64 m left of cell 0's right side, is pushed out through that side to 3/64 m
    # beyond it, i.e. 1/64 m left of the next cell's right side: one pass per cell. So 8 cells
    # take exactly PUSH_PASSES = 8 passes (ending 3/64 m right of the strip), 9 cells cannot be
    # left and the disc stays where it was.
    assert PUSH_PASSES == 8
    c, r = 0.0625, 0.046875
    start = (1.0 + 10.5 * c, 2.0 + 1.5 * c)      # free, 3/32 m right of the longest strip
    for n, expected in [(8, (1.0 + 8 * c + r, 2.0 + 1.5 * c, r, True)),
                        (9, (start[0], start[1], 1.5 * c, False))]:
        obs = np.zeros((3, 12), np.uint8)
        obs[1, :n] = 1
        got = resolve_position(*start, 1.0 + 3 / 64, 2.0 + 1.5 * c, r, obs, 1.0, 2.0, c, -1.0, 2)
        assert got == expected, n


def test_arc_step_series_at_the_threshold():
    from canav.robot.contact import arc_step

    # |dth / 2| = 1e-4 exactly is still the series side: chord 1 - h^2/6 = 0.9999999983333333
    # (sin(h)/h rounds to ...334); heading -h so that the chord points along +x (cos 0 = 1)
    dx, dy, th = arc_step(0.0, 0.0, -1e-4, 1.0, 2e-4)
    assert (dx, dy, th) == (0.9999999983333333, 0.0, 1e-4)
    dx, dy, th = arc_step(0.0, 0.0, 1e-4, 1.0, -2e-4)
    assert (dx, dy, th) == (0.9999999983333333, 0.0, -1e-4)


def test_neighbour_reach_per_substep():
    from canav.robot.contact import neighbour_reach

    # 5 sub-steps: 1000 * 1.1 * 0.008 / 5 = 1.76 steps of pi * 0.041 / 1000 m = 0.00022670 m;
    # radius + move + 1 mm = 0.0362267 m: 2 cells of 0.0362 m (1 cell if the 1.76 were floored)
    g = load_robot("ideal").true
    obs = np.zeros((2, 2), bool)
    assert neighbour_reach(g, World(obs, 0.0362), 1000.0, 0.1, 0.008, 5) == 2
    assert neighbour_reach(g, World(obs, 0.0363), 1000.0, 0.1, 0.008, 5) == 1


@pytest.mark.parametrize("engine", ENGINES)
def test_slip_noise_is_drawn_in_blocks_of_4096_steps(engine):
    # 125 noisy control steps take one block of 4096 x 2 uniforms from the caller's generator,
    # so the generator's next draw is the 8193rd of its stream
    robot = load_robot("ideal", slip=0.05)
    gen = np.random.default_rng(11)
    ex = execute(robot, None, [Drive(0.5)], Pose(0, 0, 0), rng=gen, engine=engine, max_time_s=1.0)
    assert ex.outcome == "timeout" and ex.state.steps == 125
    assert ex.state.noise.shape == (4096, 2) and ex.state.noise_index == 125
    ref = np.random.default_rng(11)
    assert np.array_equal(ex.state.noise, ref.random((4096, 2)))
    assert gen.random() == ref.random()
