"""Both kinematic engines against runs worked out by hand: contact episodes, the stuck anchor,
the state a run leaves, a grid that is not at the origin.

The robot is binary-exact: its encoder step pi * D / 1000 is 2**-13 m (the diameter of
``tests/test_executor_dispatch.py``), its radius 1/32 m, cells of 1/4 m, no slow-down (cruise
250 steps/s = exactly 2 steps, i.e. 2 sub-steps of one encoder step, each 8 ms control step).
Every position, push-out and clearance below is then exact in floating point, so each contact
happens at a known step. The two engines (``fast``: the kernel, ``python``: the per-step loop)
must give these numbers alike.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from canav.robot import load_robot
from canav.robot.contact import CONTACT_EPS, CONTACT_RELEASE
from canav.robot.executor import Drive, Rotate, execute
from canav.robot.geometry import Pose
from canav.robot.world import World

ENGINES = ["fast", "python"]
S = 2 ** -13                   # encoder step (m)
R = 1 / 32                     # body radius (m)
BINARY_D = 0.03885618727829476
ORIGIN = (0.25, -0.75)         # the grid's lower-left corner: x and y differ, neither is 0
WALL_X = 0.75                  # west face of the obstacle column ix = 2
Y = -0.375                     # the middle of row iy = 1


@pytest.fixture(scope="module")
def binary():
    r = load_robot("ideal", slip=0, slowdown_steps=0)
    geo = dataclasses.replace(r.true, d_left=BINARY_D, d_right=BINARY_D, body_radius=R)
    assert math.pi * BINARY_D / 1000 == S
    return dataclasses.replace(r, true=geo, believed=geo)


def wall_world(origin=ORIGIN):
    """3 x 3 cells of 1/4 m at ``origin``, the column ix = 2 solid, a border around."""
    obs = np.zeros((3, 3), bool)
    obs[:, 2] = True
    return World(obs, 0.25, origin=origin)


@pytest.mark.parametrize("engine", ENGINES)
def test_two_contact_episodes_on_a_grid_off_the_origin(binary, engine):
    # 41 steps of gap. Drive 50 steps: 20 control steps to 1 step of gap, the 21st touches
    # (first sub-step to clearance r exactly, the second pushed back out): steps 21-25 in
    # contact, 5 contact steps, 5 without progress (the anchor stays at step 20's position).
    # Back 20 steps: the episode lasts while the clearance is <= 1 mm, i.e. 4 steps
    # (8 steps = 0.98 mm; 10 steps = 1.22 mm ends it); 10 steps. Forward 30 steps: the 20 steps
    # of gap close at the end of step 10 exactly (a new episode, collision 2), steps 10-15 in
    # contact: 6 more contact steps and 6 without progress. 50 steps, 5 + 4 + 6 = 15 in contact.
    x0 = WALL_X - R - 41 * S
    ex = execute(binary, wall_world(), [Drive(50 * S), Drive(-20 * S), Drive(30 * S)],
                 Pose(x0, Y, 0.0), rng=1, engine=engine)
    assert (ex.outcome, ex.moves_done, ex.collisions) == ("done", 3, 2)
    assert (ex.state.steps, ex.state.contact_steps, ex.state.stuck_steps) == (50, 15, 6)
    assert ex.contact_time_s == 15 * 0.008
    assert ex.true_pose == Pose(WALL_X - R, Y, 0.0)
    assert ex.odom_pose == Pose(x0 + 60 * S, Y, 0.0)
    assert ex.distance_m == 81 * S
    assert (ex.state.count_left, ex.state.count_right) == (60, 60)
    assert ex.state.contact
    assert ex.trajectory.contact.tolist() == [False] * 21 + [True] * 9 + [False] * 15 + [True] * 6


@pytest.mark.parametrize("engine", ENGINES)
def test_a_run_continued_in_contact_keeps_its_stuck_steps(binary, engine):
    # the run above, stopped after its first drive (5 steps in contact without progress) and
    # continued: with 6 no-progress steps allowed, the push goes on for one more step only
    x0 = WALL_X - R - 41 * S
    first = execute(binary, wall_world(), [Drive(50 * S)], Pose(x0, Y, 0.0), rng=1, engine=engine)
    assert (first.state.steps, first.state.contact_steps, first.state.stuck_steps) == (25, 5, 5)
    rest = execute(binary, wall_world(), [Drive(20 * S)], state=first.state, engine=engine,
                   stuck_time_s=6 * 0.008)
    assert (rest.outcome, rest.state.steps, rest.state.stuck_steps) == ("stuck", 26, 6)
    assert rest.collisions == 1 and rest.state.contact_steps == 6


@pytest.mark.parametrize("engine", ENGINES)
def test_a_body_that_starts_touching_counts_no_collision(binary, engine):
    # at clearance r exactly the body is in contact from the start: pushing on for 5 steps is
    # 5 contact steps and no collision (the episode began before the run)
    ex = execute(binary, wall_world(), [Drive(10 * S)], Pose(WALL_X - R, Y, 0.0), rng=1,
                 engine=engine)
    assert (ex.collisions, ex.state.steps, ex.state.contact_steps) == (0, 5, 5)
    assert ex.true_pose == Pose(WALL_X - R, Y, 0.0) and ex.distance_m == 0.0
    assert ex.trajectory.contact.tolist() == [True] * 6


@pytest.mark.parametrize("engine", ENGINES)
def test_a_body_that_starts_half_a_millimetre_off_counts_its_touch(binary, engine):
    # 4 steps (0.49 mm) of gap: not in contact at the start (the 1 mm release distance only
    # ends an episode), so the touch at the end of step 2 is a collision
    ex = execute(binary, wall_world(), [Drive(10 * S)], Pose(WALL_X - R - 4 * S, Y, 0.0), rng=1,
                 engine=engine)
    assert (ex.collisions, ex.state.steps, ex.state.contact_steps) == (1, 5, 4)
    assert ex.trajectory.contact.tolist() == [False] * 2 + [True] * 4


@pytest.mark.parametrize("engine", ENGINES)
def test_starting_within_contact_eps_of_the_border_is_contact(binary, engine):
    # the grid at x = 0 puts the west border there, so a centre at x has clearance x exactly:
    # at r + CONTACT_EPS it touches, and the episode lasts while driving away until the
    # clearance passes 1 mm, i.e. 4 steps (8 encoder steps = 0.98 mm); a centre one float
    # further does not touch
    world = wall_world(origin=(0.0, ORIGIN[1]))
    x = R + CONTACT_EPS
    assert world.clearance(x, Y) == R + CONTACT_EPS
    on = execute(binary, world, [Drive(20 * S)], Pose(x, Y, 0.0), rng=1, engine=engine)
    assert (on.state.steps, on.state.contact_steps, on.collisions) == (10, 4, 0)
    off = execute(binary, world, [Drive(20 * S)], Pose(math.nextafter(x, 1.0), Y, 0.0), rng=1,
                  engine=engine)
    assert (off.state.steps, off.state.contact_steps, off.collisions) == (10, 0, 0)


@pytest.mark.parametrize("engine", ENGINES)
def test_an_episode_ends_beyond_one_millimetre_not_at_it(binary, engine):
    # cruise 256 steps/s: each 4 ms sub-step moves 256 * 2**-13 * 0.004 = fl(0.000125) m, and
    # 8 of them from clearance r (touching the west border at x = 0) reach fl(r + 0.001) exactly
    # at the end of control step 4: still the episode (the clearance must exceed 1 mm); the
    # next sub-step ends it. Drive 10 steps: 2.048 counts a control step, done after 5.
    robot = dataclasses.replace(binary, motion=dataclasses.replace(binary.motion, cruise=256.0))
    world = wall_world(origin=(0.0, ORIGIN[1]))
    x = R
    for _ in range(8):
        x += 0.000125
    assert x == R + CONTACT_RELEASE
    ex = execute(robot, world, [Drive(10 * S)], Pose(R, Y, 0.0), rng=1, engine=engine)
    assert ex.trajectory.x[4] == R + CONTACT_RELEASE
    assert (ex.state.steps, ex.state.contact_steps, ex.collisions) == (5, 4, 0)
    assert ex.trajectory.contact.tolist() == [True] * 5 + [False]


@pytest.mark.parametrize("engine", ENGINES)
def test_sliding_exactly_one_millimetre_in_contact_is_no_progress(binary, engine):
    # touching the south border (y = 0) at x = 0, sliding east at 256 steps/s: each sub-step
    # moves fl(0.000125) m, and 8 of them (4 control steps) add up to fl(0.001) exactly, i.e.
    # STUCK_DISTANCE; that is not more than it, so 4 no-progress steps end the run at step 4
    robot = dataclasses.replace(binary, motion=dataclasses.replace(binary.motion, cruise=256.0))
    world = wall_world(origin=(-0.25, 0.0))
    ex = execute(robot, world, [Drive(0.01)], Pose(0.0, R, 0.0), rng=1, engine=engine,
                 stuck_time_s=4 * 0.008)
    assert ex.trajectory.x.tolist() == [0.0, 0.00025, 0.0005, 0.00075, 0.001]
    assert (ex.outcome, ex.state.steps, ex.state.stuck_steps, ex.collisions) == ("stuck", 4, 4, 0)
    assert ex.trajectory.contact.all()


@pytest.mark.parametrize("engine", ENGINES)
def test_turning_exactly_stuck_angle_in_contact_is_no_progress(binary, engine):
    # wheelbase 5/256 m, one sub-step: a control step turns (2 * 250 * 2**-13 m/s * 8 ms) / b
    # = 2**-11 / 0.01953125 = fl(0.025) rad, so two steps turn fl(0.05) rad = STUCK_ANGLE
    # exactly, which is not more: touching the south border all along, 2 no-progress steps
    # end the run at step 2
    geo = dataclasses.replace(binary.true, wheelbase=0.01953125)
    robot = dataclasses.replace(binary, true=geo, believed=geo)
    world = wall_world(origin=(-0.25, 0.0))
    ex = execute(robot, world, [Rotate(1.0)], Pose(0.0, R, 0.0), rng=1, engine=engine,
                 substeps=1, stuck_time_s=2 * 0.008)
    assert ex.trajectory.theta.tolist() == [0.0, 0.025, 0.05]
    assert (ex.outcome, ex.state.steps, ex.state.stuck_steps) == ("stuck", 2, 2)
    assert ex.true_pose == Pose(0.0, R, 0.05) and ex.trajectory.contact.all()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_touch_in_the_first_sub_step_counts_when_the_second_leaves(binary, engine):
    # 1 s control steps: a sub-step moves 125 steps = 15.26 mm. Heading -0.02 rad from 0.24 mm
    # above the square's top (y = 0.25 + r + 2**-12), the first sub-step dips 0.31 mm and is
    # pushed back onto the top face 3 mm before its east corner (0.5, 0.25): a touch; the second
    # passes the corner, 12.2 mm east of it and 30.9 mm above, i.e. 33.27 mm from it, beyond
    # the 1 mm release. The step is in contact (one collision); the next one is not.
    motion = dataclasses.replace(binary.motion, control_dt=1.0)
    robot = dataclasses.replace(binary, motion=motion)
    obs = np.zeros((2, 3), bool)
    obs[0, 1] = True                                 # the square [0.25, 0.5] x [0, 0.25]
    world = World(obs, 0.25)
    step = 125 * S
    th = -0.02
    x0 = 0.497 - step * math.cos(th)
    ex = execute(robot, world, [Drive(500 * S)], Pose(x0, 0.25 + R + 2 ** -12, th), rng=1,
                 engine=engine)
    assert ex.trajectory.contact.tolist() == [False, True, False]
    assert (ex.state.steps, ex.collisions, ex.state.contact_steps) == (2, 1, 1)
    end = Pose(x0 + 4 * step * math.cos(th), 0.25 + R + 3 * step * math.sin(th), th)
    assert tuple(ex.true_pose) == pytest.approx(tuple(end), abs=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_fine_grid_with_a_short_clock_still_sees_the_wall(binary, engine):
    # cells of 1/128 m: the collision search reaches ceil((r + 4 steps + 1 mm) / cell) = 5
    # cells, and the wall is 5 cells east of the body's cell; 3 steps of clock (fewer than
    # the reach) are enough to touch it 4 encoder steps away (end of step 2)
    cell = 1 / 128
    obs = np.zeros((16, 16), bool)
    obs[:, 12] = True                                # the wall at x = 12/128 = 0.09375
    world = World(obs, cell)
    x0 = 0.09375 - R - 4 * S
    y = 8.5 * cell
    assert int(x0 // cell) == 7
    ex = execute(binary, world, [Drive(50 * S)], Pose(x0, y, 0.0), rng=1, engine=engine,
                 max_time_s=3 * 0.008)
    assert (ex.outcome, ex.state.steps, ex.collisions, ex.state.contact_steps) == \
        ("timeout", 3, 1, 2)
    assert ex.true_pose == Pose(0.09375 - R, y, 0.0)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_run_without_slip_draws_nothing(binary, engine):
    # no slip: the generator is never read (SPEC §5), so a shared generator is left as it was
    g = np.random.default_rng(5)
    execute(binary, wall_world(), [Drive(50 * S), Rotate(0.5)], Pose(0.5, Y, 0.0), rng=g,
            engine=engine)
    assert g.random() == np.random.default_rng(5).random()


@pytest.mark.parametrize("engine", ENGINES)
def test_the_stuck_anchor_heading_follows_the_robot_outside_contact(engine):
    # ideal robot (test_robot_exact): the quarter turn clockwise takes 320 steps, then the drive
    # from x = 0.3 meets the wall at x = 0.4 - 0.035 on its 253rd step (505 encoder steps
    # > 0.065 m > 504). That step already makes no progress (0.26 mm from the anchor left by
    # the step before, same heading), so 10 no-progress steps end the run at 320 + 253 + 9.
    # An anchor heading still at the start's pi/2 would take the first contact step for
    # progress and end one step later.
    ideal = load_robot("ideal", slip=0)
    obs = np.zeros((3, 3), bool)
    obs[:, 2] = True
    ex = execute(ideal, World(obs, 0.2), [Rotate(-math.pi / 2), Drive(0.5)],
                 Pose(0.3, 0.3, math.pi / 2), rng=1, engine=engine, stuck_time_s=10 * 0.008)
    assert (ex.outcome, ex.moves_done, ex.collisions) == ("stuck", 1, 1)
    assert (ex.state.steps, ex.state.contact_steps, ex.state.stuck_steps) == (582, 10, 10)


@pytest.mark.parametrize("engine", ENGINES)
def test_the_anchor_is_the_last_pose_outside_contact(engine):
    ideal = load_robot("ideal", slip=0)
    ex = execute(ideal, None, [Drive(0.01), Rotate(1.0)], Pose(0.5, -0.25, 0.25), rng=1,
                 engine=engine)
    st = ex.state
    assert (st.anchor_x, st.anchor_y, st.anchor_theta) == tuple(ex.true_pose)
    assert st.anchor_theta != 0.25 and st.stuck_steps == 0


@pytest.mark.parametrize("engine", ENGINES)
def test_a_grid_one_cell_wide_still_has_walls(binary, engine):
    # one column of 1/4 m with a border: driving east the body stops against the east border
    # at x = 0.25 + 0.25 - r (41 steps of gap: touching on the 21st step, as above)
    world = World(np.zeros((3, 1), bool), 0.25, origin=ORIGIN)
    x0 = 0.5 - R - 41 * S
    ex = execute(binary, world, [Drive(50 * S)], Pose(x0, Y, 0.0), rng=1, engine=engine)
    assert (ex.collisions, ex.state.contact_steps) == (1, 5)
    assert ex.true_pose == Pose(0.5 - R, Y, 0.0)


@pytest.mark.parametrize("engine", ENGINES)
def test_the_border_stands_at_its_margin(binary, engine):
    # the same drive with the wall 1/16 m outside the grid edge: 0.0625 m = 512 steps more gap,
    # so the body rests against x = 0.5 + 0.0625 - r
    world = World(np.zeros((3, 1), bool), 0.25, origin=ORIGIN, border_margin=0.0625)
    x0 = 0.5625 - R - 41 * S
    ex = execute(binary, world, [Drive(50 * S)], Pose(x0, Y, 0.0), rng=1, engine=engine)
    assert (ex.collisions, ex.state.contact_steps) == (1, 5)
    assert ex.true_pose == Pose(0.5625 - R, Y, 0.0)


@pytest.mark.parametrize("engine", ENGINES)
def test_without_a_border_the_floor_goes_on_past_the_grid(binary, engine):
    # border off: nothing stands 1 m (or any distance) outside the grid edge x = 0.5; the body
    # drives its 50 steps freely where a wall 1 m out would have stopped it after 41
    world = World(np.zeros((3, 1), bool), 0.25, origin=ORIGIN, border=False)
    x0 = 1.5 - R - 41 * S
    ex = execute(binary, world, [Drive(50 * S)], Pose(x0, Y, 0.0), rng=1, engine=engine)
    assert (ex.collisions, ex.state.contact_steps) == (0, 0)
    assert ex.true_pose == Pose(x0 + 50 * S, Y, 0.0)


def test_a_contact_state_continued_on_the_open_floor_is_the_same_on_both_engines(binary):
    # the floor without obstacles never ends an episode (nothing to measure a clearance to):
    # the compiled and the Python loop must agree on it as on every other input
    x0 = WALL_X - R - 41 * S
    runs = {}
    for engine in ENGINES:
        first = execute(binary, wall_world(), [Drive(50 * S)], Pose(x0, Y, 0.0), rng=1,
                        engine=engine)
        runs[engine] = execute(binary, None, [Drive(-20 * S)], state=first.state, engine=engine)
    fast, py = runs["fast"], runs["python"]
    assert (fast.collisions, fast.state.contact_steps, fast.state.contact) == \
        (py.collisions, py.state.contact_steps, py.state.contact)
    assert fast.true_pose == py.true_pose and fast.state.steps == py.state.steps == 35
