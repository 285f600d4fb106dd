"""The planner's own code (planning/planner.py) pinned by literal values on hand-made maps: route
length and its JSON rounding, the Plan record, the fields of each model, the start and goal
checks with their messages, the arena-wall ring with kept cells, the von Neumann moves, the
heading model's choice of start heading, and cell_of's clamping.

Headings: 0 E, 1 NE, 2 N, 3 NW, 4 W, 5 SW, 6 S, 7 SE; N is +iy. Arrays are a[iy, ix]: the first
printed row is iy = 0.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from canav import ca
from canav.errors import InputError, UnreachableGoalError
from canav.grid import Cell, GridMap
from canav.planning import Planner, PlannerConfig
from canav.planning.planner import _with_border, route_length


def open_grid(nx: int, ny: int, cell_size: float = 1.0, origin=(0.0, 0.0)) -> GridMap:
    return GridMap(np.zeros((ny, nx), bool), cell_size=cell_size, origin=origin)


# --------------------------------------------------------------------------------------------
# route length and the Plan record
# --------------------------------------------------------------------------------------------
def test_route_length_counts_odd_headings_as_diagonal():
    # 4 straight (0, 2, 4, 6) and 4 diagonal (1, 3, 5, 7) moves of 0.25 m: (4 + 4 sqrt 2) / 4
    assert route_length([0, 2, 4, 6, 1, 3, 5, 7], 0.25) == pytest.approx(1 + math.sqrt(2), abs=1e-15)
    assert route_length([3], 2.0) == pytest.approx(2 * math.sqrt(2), abs=1e-15)
    assert route_length([2, 6], 0.5) == 1.0
    assert route_length([], 1.0) == 0.0


def test_to_json_rounds_the_length_to_nine_decimals():
    # one diagonal move of a 0.1 m cell: 0.1 sqrt 2 = 0.14142135623...
    p = Planner(open_grid(2, 2, cell_size=0.1), (1, 1)).plan((0, 0))
    assert p.length_m == pytest.approx(0.1 * math.sqrt(2), abs=1e-15)
    assert p.to_json() == {"cells": [[0, 0], [1, 1]], "headings": [1], "length_m": 0.141421356,
                           "turns": 0, "ca_steps": 2}


def test_plan_is_a_frozen_record_hashed_by_identity_without_its_fields_in_repr():
    p = Planner(open_grid(3, 1), (2, 0)).plan((0, 0))
    assert p.moves == 2 and p.headings == [0, 0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.turns = 5
    # eq=False: compared and hashed by identity (the fields dict of arrays is neither)
    assert {p: "plan"}[p] == "plan"
    text = repr(p)
    assert text.startswith("Plan(cells=[Cell(ix=0, iy=0), Cell(ix=1, iy=0), Cell(ix=2, iy=0)]")
    assert "fields" not in text and "array" not in text


# --------------------------------------------------------------------------------------------
# construction: configuration, endpoints, keyword-only options
# --------------------------------------------------------------------------------------------
def test_default_configuration_and_keyword_only_options():
    g = open_grid(3, 2)
    assert Planner(g, (2, 1)).config == PlannerConfig()
    assert Planner(g, (2, 1), config=PlannerConfig(enlarge=0)).config.enlarge == 0
    with pytest.raises(TypeError):
        Planner(g, (2, 1), None, [(0, 0)])     # keep_free is keyword-only


def test_start_and_goal_are_checked_with_their_own_names():
    obs = np.zeros((2, 3), bool)
    obs[0, 1] = True
    g = GridMap(obs)
    with pytest.raises(InputError, match=r"^start: cell \(1, 0\) is on an obstacle$"):
        Planner(g, (2, 1), keep_free=[(1, 0)])
    with pytest.raises(InputError, match=r"^start: cell \(3, 0\) is outside the 3 x 2 map$"):
        Planner(g, (2, 1), keep_free=[(3, 0)])
    with pytest.raises(InputError, match=r"^goal: cell \(1, 0\) is on an obstacle$"):
        Planner(g, (1, 0))
    with pytest.raises(InputError, match=r"^goal: cell \(0, 2\) is outside the 3 x 2 map$"):
        Planner(g, (0, 2))


def test_plan_refuses_a_start_outside_the_map():
    planner = Planner(open_grid(5, 3), (4, 2))
    with pytest.raises(InputError, match=r"^start: cell \(5, 0\) is outside the 5 x 3 map$"):
        planner.plan((5, 0))
    with pytest.raises(InputError, match=r"^start: cell \(0, -1\) is outside the 5 x 3 map$"):
        planner.plan((0, -1))


# --------------------------------------------------------------------------------------------
# Behring: start checks and the ignored heading-keeping option
# --------------------------------------------------------------------------------------------
# .....      iy = 2
# .#...      iy = 1: obstacle (1, 1), so (0..2, 0..2) is safety area for k = 1
# ....G      iy = 0 (printed last): goal (4, 0)
def behring_map() -> GridMap:
    obs = np.zeros((3, 5), bool)
    obs[1, 1] = True
    return GridMap(obs)


def test_behring_plan_from_the_goal_is_empty():
    p = Planner(behring_map(), (4, 0)).plan((4, 0))
    assert p.headings == [] and p.cells == [Cell(4, 0)] and p.length_m == 0.0 and p.turns == 0


def test_behring_unreachable_messages_tell_safety_area_from_free_cell():
    planner = Planner(behring_map(), (4, 0))
    assert planner.fields["obstacle_value"].tolist() == [[1, 1, 1, 0, 0], [1, 2, 1, 0, 0], [1, 1, 1, 0, 0]]
    with pytest.raises(UnreachableGoalError, match=r"from the start \(0, 0\), an obstacle or "
                                                   r"safety-area cell the distance wave never reached"):
        planner.plan((0, 0))
    # a free cell closed in by a wall of obstacles
    obs = np.zeros((1, 5), bool)
    obs[0, 1] = True
    closed = Planner(GridMap(obs), (4, 0), PlannerConfig(enlarge=0))
    with pytest.raises(UnreachableGoalError, match=r"from the start \(0, 0\), a free cell the "
                                                   r"distance wave never reached"):
        closed.plan((0, 0))


def test_behring_ignores_keep_heading():
    # open 5 x 3, cost = Chebyshev distance to the goal (4, 1), start (0, 0) facing E. E (1, 0)
    # and NE (1, 1) both cost 3. Keeping the heading (Oliveira) goes E, then E (2, 0) over NE
    # (2, 1) (both 2), E (3, 0) over NE (3, 1) (both 1), then NE to the goal. Behring takes
    # Euclid: NE (1, 1) is 3^2 = 9 from the goal, E (1, 0) 3^2 + 1^2 = 10; then E along iy = 1.
    g = open_grid(5, 3)
    cfg = dict(enlarge=0, keep_heading=True)
    oliveira = Planner(g, (4, 1), PlannerConfig(model="oliveira", **cfg))
    behring = Planner(g, (4, 1), PlannerConfig(model="behring", **cfg))
    assert oliveira.plan((0, 0), heading=0).headings == [0, 0, 0, 1]
    assert behring.plan((0, 0), heading=0).headings == [1, 0, 0, 0]


# --------------------------------------------------------------------------------------------
# von Neumann moves
# --------------------------------------------------------------------------------------------
def test_von_neumann_planner_moves_straight_only():
    # open 3 x 3, goal (2, 2): Manhattan cost 4 at (0, 0). E (1, 0) and N (0, 1) tie on cost and
    # Euclid (5): lowest heading E; then N (1, 1) (2 < 4); E (2, 1) and N (1, 2) tie (1): E; N.
    planner = Planner(open_grid(3, 3), (2, 2), PlannerConfig(enlarge=0, neighbourhood="von_neumann"))
    assert planner.fields["distance"].tolist() == [[4, 3, 2], [3, 2, 1], [2, 1, 0]]
    assert planner.ca_steps == 5
    p = planner.plan((0, 0))
    assert p.headings == [0, 2, 0, 2] and p.length_m == 4.0 and p.turns == 3


# --------------------------------------------------------------------------------------------
# Oliveira fields
# --------------------------------------------------------------------------------------------
def test_oliveira_fields_on_a_row():
    # . . # . G   k = 1: (1, 0) and (3, 0) enlarged; only the goal is passable and reached besides
    # (0, 0), which the obstacle cuts off.  BIG = 5 + 1.  Distance to free space spreads from the
    # goal into (3, 0) (1) and stops at the obstacle: (0, 0) and (1, 0) stay -1, so their cost is
    # -1 as is the obstacle's; (3, 0) costs BIG + 1 = 7.
    obs = np.zeros((1, 5), bool)
    obs[0, 2] = True
    planner = Planner(GridMap(obs), (4, 0), PlannerConfig(model="oliveira", enlarge=1))
    f = planner.fields
    assert f["obstacle_value"].tolist() == [[0, 1, 2, 1, 0]]
    assert f["enlarged"].tolist() == [[False, True, False, True, False]]
    assert f["distance"].tolist() == [[-1, -1, -1, -1, 0]]
    assert f["distance_to_free"].tolist() == [[-1, -1, -1, 1, 0]]
    assert planner.big == 6
    assert f["cost"].tolist() == [[-1, -1, -1, 7, 0]] and f["cost"] is planner.cost
    assert f["proximity"].tolist() == [[2, 1, 0, 1, 2]]          # Manhattan by default
    assert planner.plan((3, 0)).headings == [0]
    with pytest.raises(UnreachableGoalError):
        planner.plan((0, 0))


def test_behring_fields_have_no_oliveira_layers():
    planner = Planner(behring_map(), (4, 0))
    assert planner.big is None and planner.cost is planner.fields["distance"]
    assert sorted(planner.fields) == ["cost", "distance", "enlarged", "obstacle_value"]


# --------------------------------------------------------------------------------------------
# the arena wall ring and the kept cells
# --------------------------------------------------------------------------------------------
def test_enlarge_border_keeps_start_and_goal_beside_the_wall():
    # open 4 x 3 ringed by the wall, k = 1: every border cell is enlarged but the start (0, 0) and
    # the goal (3, 2); the route runs through the free middle row: NE (1, 1), E (2, 1), NE.
    cfg = PlannerConfig(enlarge=1, enlarge_border=True)
    planner = Planner(open_grid(4, 3), (3, 2), cfg, keep_free=[(0, 0)])
    assert planner.fields["obstacle_value"].tolist() == [[0, 1, 1, 1], [1, 0, 0, 1], [1, 1, 1, 0]]
    assert planner.fields["distance"].tolist() == [[3, -1, -1, -1], [-1, 2, 1, -1], [-1, -1, -1, 0]]
    assert planner.plan((0, 0)).headings == [1, 0, 1]
    # Oliveira: the wall is an obstacle for the proximity too (Manhattan, cropped back)
    oli = Planner(open_grid(4, 3), (3, 2), PlannerConfig(model="oliveira", enlarge=1,
                                                         enlarge_border=True), keep_free=[(0, 0)])
    assert oli.fields["proximity"].tolist() == [[1, 1, 1, 1], [1, 2, 2, 1], [1, 1, 1, 1]]


def test_with_border_options_are_keyword_only():
    obs = np.zeros((2, 2), bool)
    assert _with_border(ca.enlarge, obs, False, steps=0, keep=[Cell(0, 0)]).tolist() == [[0, 0], [0, 0]]
    with pytest.raises(TypeError):
        _with_border(ca.enlarge, obs, False, [Cell(0, 0)])


# --------------------------------------------------------------------------------------------
# heading model
# --------------------------------------------------------------------------------------------
def test_heading_model_starts_facing_its_cheapest_heading():
    # open 3 x 2, goal (0, 0), start (2, 1), one unit per 45 degrees. Costs at the start by start
    # heading: W (4) and SW (5) cost 3 (W, SW: 2 moves + 1 turn; SW, W likewise), E (0) costs 6.
    # Without a heading the planner faces the cheapest, the lower index on a tie: W -> [W, SW].
    # Facing E the cheapest route turns 135 degrees to SW first: [SW, W].
    g = open_grid(3, 2)
    planner = Planner(g, (0, 0), PlannerConfig(model="heading", enlarge=0, turn_cost=1))
    field = planner.fields["heading_distance"]
    np.testing.assert_array_equal(field, ca.heading_distance(np.ones((2, 3), bool), (0, 0), turn_cost=1))
    assert field[:, 1, 2].tolist() == [6, 6, 5, 4, 3, 3, 4, 5]
    assert planner.cost is planner.fields["distance"] and planner.big is None
    p = planner.plan((2, 1))
    assert p.headings == [4, 5] and p.heading is None and p.model == "heading"
    assert planner.plan((2, 1), heading=0).headings == [5, 4]
    assert planner.plan((2, 1), heading=5).headings == [5, 4]
    assert planner.plan((0, 0)).headings == []


def test_heading_model_refuses_an_unreached_start():
    obs = np.zeros((1, 3), bool)
    obs[0, 1] = True
    planner = Planner(GridMap(obs), (2, 0), PlannerConfig(model="heading", enlarge=0))
    with pytest.raises(UnreachableGoalError, match="a free cell the distance wave never reached"):
        planner.plan((0, 0))


# --------------------------------------------------------------------------------------------
# cell_of
# --------------------------------------------------------------------------------------------
def test_cell_of_clamps_each_axis_into_the_map():
    # 4 x 3 cells of 0.5 m, lower-left corner at (1, -2): x in [1, 3), y in [-2, -0.5)
    planner = Planner(open_grid(4, 3, cell_size=0.5, origin=(1.0, -2.0)), (3, 2))
    assert planner.cell_of(1.25, -1.75) == Cell(0, 0)
    assert planner.cell_of(2.125, -1.125) == Cell(2, 1)
    assert planner.cell_of(2.75, -0.75) == Cell(3, 2)
    assert planner.cell_of(0.75, -2.25) == Cell(0, 0)          # just outside, both axes below
    assert planner.cell_of(-40.0, 40.0) == Cell(0, 2)
    assert planner.cell_of(40.0, -40.0) == Cell(3, 0)
    assert planner.cell_of(3.25, -0.25) == Cell(3, 2)          # just outside, both axes above
