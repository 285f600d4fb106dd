"""The built-in body (:class:`DiffDriveBody`) on its own, and the start check every engine shares
(:func:`canav.robot.body.checked_start`), against numbers worked out by hand.

Default geometry: D = 0.041 m, 1000 steps/rev (s = pi * 0.041 / 1000 = 0.128805 mm a step),
body radius 0.035 m. The grids that put the west border at x = 0 make a centre's clearance
exactly its x, so the thresholds (contact within CONTACT_EPS, overlap beyond 1e-9) are hit
exactly.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from canav.errors import InputError
from canav.robot.body import Body, checked_start
from canav.robot.contact import CONTACT_EPS
from canav.robot.engines.kinematic import DiffDriveBody
from canav.robot.geometry import Geometry, Pose
from canav.robot.world import World

S = math.pi * 0.041 / 1000
R = 0.035


def border_world(cell=0.25):
    """An empty 3 x 3 grid at the origin with its border: the west wall is the line x = 0."""
    return World(np.zeros((3, 3), bool), cell)


def test_a_new_body_stands_at_the_origin_with_zeroed_encoders():
    b = DiffDriveBody(Geometry(), World.empty())
    assert isinstance(b, Body)
    assert b.pose == Pose(0.0, 0.0, 0.0) and not b.in_contact
    assert (b.count_left, b.count_right, b.enc_frac_left, b.enc_frac_right) == (0, 0, 0.0, 0.0)
    assert b.distance == 0.0
    # stepped as it is (no reset): 250 steps/s for 8 ms are 2 whole steps on each wheel
    assert b.step(0.008, 250.0, 250.0) == (2, 2)
    assert (b.count_left, b.count_right) == (2, 2)
    assert b.pose.x == pytest.approx(2 * S, abs=1e-15) and (b.pose.y, b.pose.theta) == (0.0, 0.0)
    assert b.distance == pytest.approx(2 * S, abs=1e-15)


def test_reset_zeroes_the_encoders_and_the_distance():
    b = DiffDriveBody(Geometry(), World.empty())
    b.reset(Pose(0.0, 0.0, 0.0))
    b.step(0.008, 310.0, 100.0)                     # 2.48 and 0.8 steps: fractions left over
    assert (b.count_left, b.count_right) == (2, 0)
    b.reset(Pose(1.0, -2.0, 0.5))
    assert b.pose == Pose(1.0, -2.0, 0.5)
    assert (b.count_left, b.count_right, b.enc_frac_left, b.enc_frac_right) == (0, 0, 0.0, 0.0)
    assert b.distance == 0.0
    # no fraction carried over: 0.6 steps on each wheel is no step
    assert b.step(0.008, 75.0, 75.0) == (0, 0)


def test_the_default_max_speed_is_1000_steps_a_second():
    b = DiffDriveBody(Geometry(), World.empty())
    b.reset(Pose(0.0, 0.0, 0.0))
    assert b.step(1.0, 5000.0, -5000.0) == (1000, -1000)
    assert b.step(1.0, -1000.5, 1000.5) == (-1000, 1000)


@pytest.mark.parametrize("cell, reach", [(0.0365, 2), (0.0366, 1), (0.07, 1)])
def test_the_default_collision_search_is_sized_for_8_ms_and_two_substeps(cell, reach):
    # reach = ceil((radius + 1000 steps/s * 8 ms / 2 sub-steps * s + 1 mm) / cell)
    #       = ceil(0.0365152 m / cell): just above 1 cell of 0.0365, just below 1 of 0.0366
    # (3 sub-steps would be 0.0363435 m, 1 sub-step 0.0370304 m, a 1.008 s step 0.10 m)
    b = DiffDriveBody(Geometry(), World(np.zeros((4, 4), bool), cell))
    assert b.substeps == 2 and b.reach == reach


def test_only_geometry_and_world_are_positional():
    b = DiffDriveBody(Geometry(), world=World.empty(), slip=0.0, rng=1)
    assert b.world.nx == 0 and b.slip == 0.0
    with pytest.raises(TypeError):
        DiffDriveBody(Geometry(), World.empty(), 0.1)        # slip only by name


@pytest.mark.parametrize("substeps", [0, -1, 1.5, 2.5, True, False])
def test_other_substeps_are_refused(substeps):
    with pytest.raises(InputError, match="substeps"):
        DiffDriveBody(Geometry(), World.empty(), substeps=substeps)


@pytest.mark.parametrize("substeps", [1, 3, 4.0])
def test_whole_substeps_are_kept(substeps):
    b = DiffDriveBody(Geometry(), World.empty(), substeps=substeps)
    assert b.substeps == substeps and type(b.substeps) is int


@pytest.mark.parametrize("x, touching", [(R, True), (R + CONTACT_EPS, True),
                                         (math.nextafter(R + CONTACT_EPS, 1.0), False),
                                         (R + 1e-6, False)])
def test_reset_touches_within_contact_eps(x, touching):
    b = DiffDriveBody(Geometry(), border_world())
    assert b.clearance(x, 0.375) == x
    b.reset(Pose(x, 0.375, 0.0))
    assert b.in_contact is touching


def test_a_body_driven_into_the_border_stays_on_it():
    # pressed on the west border and driven into it: in contact, not moved, wheels counted
    b = DiffDriveBody(Geometry(), border_world())
    b.reset(Pose(R, 0.375, math.pi))
    assert b.step(0.008, 250.0, 250.0) == (2, 2)
    assert b.in_contact and b.pose.x == pytest.approx(R, abs=1e-15) and b.distance < 1e-15


def test_a_grid_one_cell_wide_has_its_east_border():
    b = DiffDriveBody(Geometry(), World(np.zeros((2, 1), bool), 0.25))
    b.reset(Pose(0.125, 0.25, 0.0))
    for _ in range(400):                  # 800 steps = 0.103 m, more than the 0.09 m of gap
        b.step(0.008, 250.0, 250.0)
    assert b.in_contact and b.pose.x == pytest.approx(0.25 - R, abs=1e-12)


# ---- checked_start (robot/body.py) -----------------------------------------------------------

def test_checked_start_returns_the_pose_and_its_clearance():
    w = border_world()
    got = checked_start(Pose(0.0625, 0.375, -1.0), w.clearance, R)
    assert got == (0.0625, 0.375, -1.0, 0.0625)
    wide = World(np.zeros((3, 3), bool), 1.0)
    assert checked_start((1, 2, 0), wide.clearance, R) == (1.0, 2.0, 0.0, 1.0)
    assert all(type(v) is float for v in checked_start((1, 2, 0), wide.clearance, R))


@pytest.mark.parametrize("x, ok", [(R, True), (R - 1e-9, True), (math.nextafter(R - 1e-9, 0.0), False),
                                   (R - 1e-6, False), (-0.01, False)])
def test_an_overlap_of_more_than_1e9_is_refused(x, ok):
    # the clearance of a centre at x is x: it may fall short of the radius by 1e-9 at most
    w = border_world()
    assert w.clearance(x, 0.375) == x
    if ok:
        assert checked_start(Pose(x, 0.375, 0.0), w.clearance, R)[3] == x
    else:
        with pytest.raises(InputError, match=r"overlaps an obstacle or the border"):
            checked_start(Pose(x, 0.375, 0.0), w.clearance, R)


@pytest.mark.parametrize("pose", [(math.nan, 0.3, 0.0), (0.3, math.inf, 0.0), (0.3, 0.3, -math.inf)])
def test_a_start_that_is_not_finite_is_refused(pose):
    with pytest.raises(InputError, match="start pose: must be finite"):
        checked_start(pose, border_world().clearance, R)
    with pytest.raises(InputError, match="start pose: must be finite"):
        DiffDriveBody(Geometry(), World.empty()).reset(Pose(*pose))
