import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import canav
from canav.errors import InputError, UnreachableGoalError
from canav.grid import Cell, GridMap
from canav.maps.text import parse_text_map
from canav.navigation import plan
from canav.planning import Planner, PlannerConfig


def grid_of(text, cs=0.1):
    m = parse_text_map(text, cell_size=cs)
    return m.grid, m.start, m.goal


def test_paper_route_27_moves_2_09_m_11_turns():
    p = canav.plan("paper-9x18")
    assert p.moves == 27
    assert p.length_m == pytest.approx(2.09, abs=0.005)
    assert p.turns == 11
    assert p.cells[0] == Cell(1, 7) and p.cells[-1] == Cell(16, 2)
    assert p.ca_steps == int(p.fields["distance"].max()) + 1
    # it never enters the safety area or an obstacle
    for c in p.cells:
        assert p.fields["obstacle_value"][c.iy, c.ix] == 0


def test_hand_example_behring():
    # start at the left, goal at the right, a wall with a gap at the top
    g, s, goal = grid_of(
        ".....\n"
        "S.#.G\n"
        "..#..\n", cs=1.0)
    p = plan(g, start=s, goal=goal, enlarge=0)
    # distances (Moore, unit cost): the route goes over the wall's top end
    assert p.headings == [0, 1, 7, 0]  # E beats NE: nearer the goal
    assert p.length_m == pytest.approx(2 + 2 * math.sqrt(2))
    assert p.turns == 3


def test_euclidean_tie_break_on_an_open_field():
    # (the lowest-heading rule is decisive in test_tiebreak.py)
    # open 3x3 field: from (0,0) to (2,2); every route has 2 moves; diagonal is nearest to the goal
    g = GridMap(np.zeros((3, 3), bool))
    assert plan(g, start=(0, 0), goal=(2, 2), enlarge=0).headings == [1, 1]
    # from (0,1) to (2,1): NE, E and SE all cost 1 after the first move... E is nearest the goal
    assert plan(g, start=(0, 1), goal=(2, 1), enlarge=0).headings == [0, 0]


def test_start_and_goal_are_never_enlarged():
    g, s, goal = grid_of("S.#.G\n.....\n.....\n")
    p = plan(g, start=s, goal=goal, enlarge=1)
    assert p.fields["obstacle_value"][s.iy, s.ix] == 0
    assert p.fields["obstacle_value"][goal.iy, goal.ix] == 0
    assert p.cells[-1] == goal


def test_behring_unreachable_goal_is_reported():
    g, s, goal = grid_of("S.#.G\n..#..\n")
    with pytest.raises(UnreachableGoalError, match="unreachable"):
        plan(g, start=s, goal=goal, enlarge=0)


def test_behring_refuses_start_inside_safety_area():
    g, _, goal = grid_of("......\n..#..G\n......\n")
    planner = Planner(g, goal, PlannerConfig(model="behring"))
    with pytest.raises(UnreachableGoalError):
        planner.plan((1, 1))


def test_oliveira_leaves_safety_area_by_the_shortest_way():
    g, _, goal = grid_of(
        "..........\n"
        "..........\n"
        "...#......\n"
        "..........\n"
        ".........G\n")
    planner = Planner(g, goal, PlannerConfig(model="oliveira"))
    # (2, 2) is enlarged (next to the obstacle at (3, 2)); the route must step out at once
    p = planner.plan((2, 2), heading=0)
    assert planner.fields["enlarged"][2, 2]
    assert not planner.fields["enlarged"][p.cells[1].iy, p.cells[1].ix]
    assert planner.cost[2, 2] == planner.big + 1


def test_oliveira_pocket_closed_by_obstacles_is_unreachable():
    # (a pocket that only safety cells enclose is left: test_tiebreak.py)
    g, _, goal = grid_of(
        ".#....\n"
        ".#....\n"
        "##...G\n")
    planner = Planner(g, goal, PlannerConfig(model="oliveira", enlarge=0))
    # the free pocket (0, 1..2) is closed off: no goal distance, no route either
    assert planner.fields["distance"][2, 0] == -1
    with pytest.raises(UnreachableGoalError):
        planner.plan((0, 2))


def test_oliveira_start_on_obstacle_escapes():
    g, _, goal = grid_of("......\n..#...\n.....G\n")
    planner = Planner(g, goal, PlannerConfig(model="oliveira", enlarge=0))
    p = planner.plan((2, 1), heading=0)  # odometry says we are inside the obstacle
    assert p.cells[-1] == goal
    assert not g.is_obstacle(p.cells[1])


def test_oliveira_leaves_a_two_step_band_towards_the_goal():
    # (was named for the proximity tie-break, which never decided here: see test_tiebreak.py for
    # cases where it does.) Obstacle (0, 2), k = 2, BIG = 29: the start (1, 2) costs 29 + 2; the
    # three cells of x = 2 cost 30 and are all 2 from the obstacle (Chebyshev), so the turn
    # (all turn from W) and then Euclid to (6, 0) decide: SE (17) over E (20) and NE (25);
    # then SE to (3, 0), which is free, and the goal wave E.
    g, _, goal = grid_of(
        ".......\n"
        "#......\n"
        ".......\n"
        "......G\n", cs=1.0)
    planner = Planner(g, goal, PlannerConfig(model="oliveira", enlarge=2, proximity="chebyshev",
                                             keep_heading=True, neighbourhood="moore"))
    assert planner.big == 29 and planner.cost[2, 1] == 31
    assert [int(planner.fields["proximity"][iy, 2]) for iy in (1, 2, 3)] == [2, 2, 2]
    assert planner.plan((1, 2), heading=4).headings == [7, 7, 0, 0, 0]


def test_oliveira_keeps_heading_among_equal_costs():
    g = GridMap(np.zeros((3, 5), bool))
    planner = Planner(g, (4, 1), PlannerConfig(model="oliveira", enlarge=0, keep_heading=True))
    # the heading-keeping extension: from (0,0) facing NE: NE and E reach cost 3; keeping NE wins over the Euclidean-nearer E
    assert planner.plan((0, 0), heading=1).headings[0] == 1
    assert planner.plan((0, 0), heading=0).headings[0] == 0


def test_plans_are_deterministic():
    a = canav.plan("paper-9x18", model="oliveira")
    b = canav.plan("paper-9x18", model="oliveira")
    assert a.to_json() == b.to_json()


def test_bad_endpoints():
    g = GridMap(np.zeros((3, 3), bool))
    with pytest.raises(InputError, match="outside"):
        plan(g, start=(0, 0), goal=(3, 0))
    with pytest.raises(InputError, match="needs start= and goal="):
        plan(g, start=(0, 0))


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 14), st.integers(2, 14), st.floats(0, 0.4), st.integers(0, 2**31 - 1),
       st.sampled_from(["behring", "oliveira"]))
def test_routes_descend_the_distance_field(nx, ny, density, seed, model):
    rng = np.random.default_rng(seed)
    obs = rng.random((ny, nx)) < density
    obs[0, 0] = obs[ny - 1, nx - 1] = False
    g = GridMap(obs)
    try:
        p = plan(g, start=(0, 0), goal=(nx - 1, ny - 1), model=model, enlarge=0)
    except UnreachableGoalError:
        assert canav.ca.goal_distance_reference(~obs, (nx - 1, ny - 1))[0, 0] == -1
        return
    d = p.fields["distance"]
    assert p.moves == d[0, 0]  # every move lowers the distance by exactly one
    assert [d[c.iy, c.ix] for c in p.cells] == list(range(p.moves, -1, -1))
    assert not any(obs[c.iy, c.ix] for c in p.cells)


def test_oliveira_without_heading_keeping_takes_the_euclidean_route():
    behring = canav.plan("paper-9x18", model="behring")
    cfg = PlannerConfig(model="oliveira", keep_heading=False)
    oliveira = canav.plan("paper-9x18", model="oliveira", config=cfg)
    assert oliveira.headings == behring.headings
    with pytest.raises(InputError, match="keep_heading"):
        PlannerConfig(keep_heading="yes")


def test_enlarge_border_lines_the_walls_with_safety_area():
    # on the paper map the only passage under the middle wall is the bottom border row
    with pytest.raises(UnreachableGoalError):
        canav.plan("paper-9x18", config=PlannerConfig(enlarge_border=True))
    g = GridMap(np.zeros((4, 5), bool))
    p = plan(g, start=(1, 1), goal=(3, 2), config=PlannerConfig(enlarge_border=True), enlarge=1)
    enlarged = p.fields["enlarged"]
    assert enlarged[0].all() and enlarged[-1].all() and enlarged[:, 0].all() and enlarged[:, -1].all()
    assert not enlarged[1:3, 1:4].any()
    assert p.fields["obstacle_value"][0, 2] == 1 and p.fields["obstacle_value"][1, 2] == 0


def test_margin_scenario_has_the_paper_routes_one_cell_off_the_wall():
    s = canav.load_scenario("paper-9x18-margin")
    assert s.grid.shape == (11, 20) and s.planner.enlarge_border
    for model in ("behring", "oliveira"):
        a = canav.plan("paper-9x18", model=model)
        b = canav.plan(s, model=model)
        assert b.headings == a.headings and b.length_m == pytest.approx(a.length_m)
        assert [(c.ix - 1, c.iy - 1) for c in b.cells] == [tuple(c) for c in a.cells]
        assert all(1 <= c.ix <= 18 and 1 <= c.iy <= 9 for c in b.cells)


def test_planner_config_is_immutable_and_hashable():
    """A plan's parameters cannot change under a planner that holds them, and a config can key a
    cache of plans."""
    import dataclasses

    cfg = PlannerConfig(model="oliveira", enlarge=2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.enlarge = 3
    assert cfg.enlarge == 2
    assert {cfg: "plan"}[PlannerConfig(model="oliveira", enlarge=2)] == "plan"
