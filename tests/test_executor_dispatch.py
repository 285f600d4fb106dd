"""The executor's own contract: which engine runs, what it accepts, its step limits.

The fast-equals-python proofs (``test_robot_kernel.py``) are only proofs if ``engine="python"``
really runs the per-step loop and ``engine="fast"`` the kernel; these tests pin that, and the
limits the executor derives from its arguments, in whole control steps (ideal robot, 8 ms).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from canav.errors import InputError
from canav.robot import executor, load_robot
from canav.robot.engines import kinematic_kernel
from canav.robot.executor import Drive, Rotate, execute
from canav.robot.geometry import Pose
from canav.robot.world import World


@pytest.fixture(scope="module")
def ideal():
    return load_robot("ideal", slip=0)


def _refuse(name):
    def refuse(*args, **kwargs):
        raise AssertionError(f"{name} must not run")
    return refuse


@pytest.mark.parametrize("engine, other", [("python", "run_fast"), ("fast", "_run_python"),
                                           ("kinematic", "_run_python")])
def test_each_engine_runs_its_own_loop(ideal, monkeypatch, engine, other):
    target = kinematic_kernel if other == "run_fast" else executor
    monkeypatch.setattr(target, other, _refuse(other))
    ex = execute(ideal, None, [Drive(0.1)], Pose(0, 0, 0), rng=1, engine=engine)
    assert (ex.outcome, ex.state.steps, ex.state.count_left) == ("done", 544, 776)


def test_a_custom_body_runs_the_python_loop(ideal, monkeypatch):
    from canav.robot.engines.kinematic import DiffDriveBody

    monkeypatch.setattr(kinematic_kernel, "run_fast", _refuse("run_fast"))
    body = DiffDriveBody(ideal.true, World.empty(), max_speed=ideal.motion.max_speed)
    ex = execute(ideal, None, [Drive(0.1)], Pose(0, 0, 0), rng=1, engine="fast", body=body)
    assert ex.state.steps == 544 and ex.state.body is body


@pytest.mark.parametrize("substeps", [1, 2, 3, 4.0])
def test_whole_substeps_from_one_are_accepted(ideal, substeps):
    ex = execute(ideal, None, [Drive(0.01)], Pose(0, 0, 0), rng=1, substeps=substeps)
    assert ex.outcome == "done"


@pytest.mark.parametrize("substeps", [0, -1, 1.5, 2.5, True, False])
def test_other_substeps_are_refused(ideal, substeps):
    with pytest.raises(InputError, match="substeps"):
        execute(ideal, None, [Drive(0.01)], Pose(0, 0, 0), rng=1, substeps=substeps)


@pytest.mark.parametrize("engine", ["fast", "python"])
def test_the_stuck_limit_is_at_least_one_step(ideal, engine):
    # the corner of test_robot_exact: 905 steps to the jam, then ceil(stuck_time_s / 8 ms)
    # no-progress steps, but never fewer than one
    from test_robot_exact import corner_grid

    w = World(corner_grid(), 0.2)

    def steps(stuck_time_s):
        ex = execute(ideal, w, [Drive(0.5)], Pose(0.2, 0.2, math.pi / 4), rng=1, engine=engine,
                     stuck_time_s=stuck_time_s)
        assert ex.outcome == "stuck"
        return ex.state.steps

    assert [steps(t) for t in (1e-12, 0.001, 0.008, 0.0081, 0.016)] == [906, 906, 906, 907, 907]


@pytest.mark.parametrize("engine", ["fast", "python"])
def test_the_clock_limit_counts_whole_steps(ideal, engine):
    # floor(max_time_s / 8 ms), with 1e-9 of round-off allowed: 0.024 s is 3 steps, not 2
    def steps(max_time_s):
        return execute(ideal, None, [Drive(0.5)], Pose(0, 0, 0), rng=1, engine=engine,
                       max_time_s=max_time_s).state.steps

    assert [steps(t) for t in (0.0, 0.007, 0.008, 0.024, 0.0239)] == [0, 0, 1, 3, 2]


def test_without_recording_there_is_no_trajectory(ideal):
    for engine in ("fast", "python"):
        ex = execute(ideal, None, [Drive(0.02), Rotate(0.1)], Pose(0, 0, 0), rng=1, engine=engine,
                     record=False)
        assert ex.trajectory is None and ex.outcome == "done" and ex.moves_done == 2


def test_only_the_first_four_arguments_are_positional(ideal):
    ex = execute(ideal, world=None, primitives=[Drive(0.01)], start=Pose(0, 0, 0), rng=1)
    assert ex.outcome == "done"
    with pytest.raises(TypeError):
        execute(ideal, None, [Drive(0.01)], Pose(0, 0, 0), 1)   # rng only by name


def test_two_substeps_by_default():
    # a slipping drive that slides along a wall: the sub-step count changes the last bits
    obs = np.zeros((4, 6), bool)
    obs[3, :] = True
    w = World(obs, 0.1)
    robot = load_robot("ideal", slip=0.1)

    def end(**kw):
        return execute(robot, w, [Drive(0.3)], Pose(0.1, 0.2, math.radians(30)), rng=1,
                       **kw).true_pose

    assert end() == end(substeps=2)
    assert end(substeps=3) != end(substeps=2)      # the case does see the sub-step count


class ScriptedBody:
    """A body always in contact that goes through the given poses, one a control step, and
    then stays at the last; each step counts one encoder step on each wheel."""

    def __init__(self, poses):
        self.poses = list(poses)
        self.k = 0
        self._pose = Pose(0.0, 0.0, 0.0)

    def reset(self, pose):
        self._pose = pose

    def step(self, dt, left, right):
        if self.k < len(self.poses):
            self._pose = self.poses[self.k]
            self.k += 1
        return 1, 1

    @property
    def pose(self):
        return self._pose

    @property
    def in_contact(self):
        return True


@pytest.mark.parametrize("moved", [Pose(1e-3, 0.0, 0.0), Pose(0.0, 0.0, 0.05)])
def test_moving_exactly_the_stuck_threshold_is_no_progress(ideal, moved):
    # STUCK_DISTANCE = 1 mm and STUCK_ANGLE = 0.05 rad must be exceeded to count as progress:
    # a first step of exactly that much leaves the anchor, so 5 no-progress steps end the run
    # at step 5 (it would be step 6 if the step had reset the anchor)
    from canav.robot.primitives import STUCK_ANGLE, STUCK_DISTANCE

    assert (STUCK_DISTANCE, STUCK_ANGLE) == (1e-3, 0.05)
    ex = execute(ideal, None, [Drive(1.0)], Pose(0, 0, 0), body=ScriptedBody([moved]),
                 stuck_time_s=5 * 0.008)
    assert (ex.outcome, ex.state.steps, ex.collisions) == ("stuck", 5, 0)
    beyond = Pose(moved.x * 1.001, 0.0, moved.theta * 1.001)
    ex = execute(ideal, None, [Drive(1.0)], Pose(0, 0, 0), body=ScriptedBody([beyond]),
                 stuck_time_s=5 * 0.008)
    assert (ex.outcome, ex.state.steps) == ("stuck", 6)


def _wall_world():
    obs = np.zeros((3, 3), bool)
    obs[:, 2] = True                     # a wall at x = 0.4 for every y
    return World(obs, 0.2)


@pytest.mark.parametrize("engine", ["fast", "python"])
def test_continuing_keeps_the_contact_episode(ideal, engine):
    # touch the wall, back off 0.5 mm (inside the 1 mm release distance: the same episode), touch
    # again: one collision, whether the run is one execution or continued from a state
    r = ideal.true.body_radius
    w = _wall_world()
    start = Pose(0.4 - r - 0.002, 0.3, 0.0)
    prims = [Drive(0.0023), Drive(-0.0005), Drive(0.001)]
    whole = execute(ideal, w, prims, start, rng=1, engine=engine)
    first = execute(ideal, w, prims[:2], start, rng=1, engine=engine)
    assert first.state.contact and 0.4 - r - first.true_pose.x > 1e-4
    rest = execute(ideal, w, prims[2:], state=first.state, engine=engine)
    assert (whole.outcome, whole.collisions) == ("done", 1)
    assert (rest.outcome, rest.collisions, rest.state.steps) == ("done", 1, whole.state.steps)


def test_unequal_believed_wheels_are_commanded_as_in_the_kernel(ideal):
    # the controller drives each wheel at level * mean diameter / its believed diameter, so that
    # the believed wheels cover equal distances; the Python loop must do as the kernel does
    import dataclasses

    robot = dataclasses.replace(ideal, believed=dataclasses.replace(
        ideal.believed, d_left=0.0414, d_right=0.0406))
    fast = execute(robot, None, [Drive(0.1), Rotate(1.0)], Pose(0, 0, 0), rng=1, engine="fast")
    py = execute(robot, None, [Drive(0.1), Rotate(1.0)], Pose(0, 0, 0), rng=1, engine="python")
    assert (py.state.count_left, py.state.count_right) == (fast.state.count_left,
                                                           fast.state.count_right)
    assert py.true_pose == fast.true_pose and py.odom_pose == fast.odom_pose
    assert py.state.steps == fast.state.steps


@pytest.mark.parametrize("bad, field", [(5, "start"), ((0.0, 0.0), "start"), ("abc", "start"),
                                        ((0.0, float("nan"), 0.0), "start.y")])
def test_a_pose_that_is_not_three_finite_numbers_is_refused(ideal, bad, field):
    with pytest.raises(InputError, match=field):
        execute(ideal, None, [Drive(0.01)], bad, rng=1)


def test_warm_up_compiles_the_kernel():
    executor.warm_up()
    assert len(kinematic_kernel._kernel.signatures) >= 1


def test_a_negative_clock_limit_is_refused(ideal):
    with pytest.raises(InputError, match="max_time_s"):
        execute(ideal, None, [Drive(0.01)], Pose(0, 0, 0), rng=1, max_time_s=-0.5)


#: a wheel diameter whose encoder step pi * D / 1000 is exactly 2**-13 m, so that distances in
#: steps are exact and the executor's thresholds can be hit exactly
BINARY_D = 0.03885618727829476


@pytest.fixture(scope="module")
def binary():
    import dataclasses

    r = load_robot("ideal", slip=0)
    geo = dataclasses.replace(r.true, d_left=BINARY_D, d_right=BINARY_D)
    assert math.pi * BINARY_D / 1000 == 2 ** -13
    return dataclasses.replace(r, true=geo, believed=geo)


@pytest.mark.parametrize("engine", ["fast", "python"])
def test_exactly_half_a_step_left_is_done(binary, engine):
    # 7.5 steps: slow from the start (7.5 <= 80 steps left), 0.4 steps a control step; at 7
    # counts (step 18, wheels at 7.2) exactly 0.5 steps remain, which is done
    ex = execute(binary, None, [Drive(7.5 * 2 ** -13)], Pose(0, 0, 0), rng=1, engine=engine)
    assert (ex.state.steps, ex.state.count_left, ex.state.count_right) == (18, 7, 7)


@pytest.mark.parametrize("engine", ["fast", "python"])
def test_exactly_eighty_steps_left_is_slow(binary, engine):
    # 100 steps: cruise (2 a control step) while more than 80 remain, i.e. 10 steps to 20 counts;
    # then exactly 80 remain, which is slow: 0.4 a step, 200 steps to 100 counts -> 210 steps
    ex = execute(binary, None, [Drive(100 * 2 ** -13)], Pose(0, 0, 0), rng=1, engine=engine)
    assert (ex.state.steps, ex.state.count_left) == (210, 100)
