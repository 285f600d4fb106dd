"""The tie-breaks of path extraction, each made decisive on a hand-made cost field.

Headings: 0 E, 1 NE, 2 N, 3 NW, 4 W, 5 SW, 6 S, 7 SE; N is +iy. Arrays are a[iy, ix]; -1 is
infinite cost. Each case lists the expected headings, worked out by hand in its comment.
"""
from __future__ import annotations

import numpy as np
import pytest

from canav import ca
from canav.grid import Cell, GridMap
from canav.planning import Planner, PlannerConfig
from canav.planning.path import VON_NEUMANN_HEADINGS, descend


def field(cells: dict[tuple[int, int], int], nx: int, ny: int) -> np.ndarray:
    """Cost array of ``{(ix, iy): cost}``, -1 elsewhere."""
    a = np.full((ny, nx), -1, np.int64)
    for (ix, iy), c in cells.items():
        a[iy, ix] = c
    return a


# Two routes from S = (1, 2) to the goal G = (4, 3), both first cells of cost 5:
#   A = N neighbour (1, 3), 3 cells from G straight: A (1,3) -> (2,4) -> (3,4) -> G   headings 2, 1, 0, 7
#   B = SE neighbour (2, 1), 2 diagonal cells from G: B (2,1) -> (3,2) -> G           headings 7, 1, 1
# Squared Euclidean distance of A to G: 3^2 = 9, of B: 2^2 + 2^2 = 8  -> Euclid picks B;
# Manhattan would pick A (3 < 4), so would the lower heading index (2 < 7).
TWO_ROUTES = field({(1, 2): 10, (1, 3): 5, (2, 4): 4, (3, 4): 3,
                    (2, 1): 5, (3, 2): 4, (4, 3): 0}, nx=5, ny=5)
ROUTE_A, ROUTE_B = [2, 1, 0, 7], [7, 1, 1]
START, GOAL = Cell(1, 2), Cell(4, 3)
# proximity: A far from obstacles (3), B near (2)
PROX = field({(1, 3): 3, (2, 1): 2}, nx=5, ny=5)

# Symmetric: from (1, 1) to (1, 3) over NE (2, 2) or NW (0, 2), both at squared distance 2 from
# the goal: only the lowest heading index decides -> NE (1) then NW (3).
SYMMETRIC = field({(1, 1): 10, (2, 2): 5, (0, 2): 5, (1, 3): 0}, nx=3, ny=4)


def chebyshev_to(goal: Cell, nx: int, ny: int) -> np.ndarray:
    iy, ix = np.mgrid[0:ny, 0:nx]
    return np.maximum(abs(ix - goal.ix), abs(iy - goal.iy)).astype(np.int64)


TABLE = [
    # id, cost, start, goal, keyword arguments, expected headings
    ("euclid-beats-lower-heading", TWO_ROUTES, START, GOAL, {}, ROUTE_B),
    # the same map mirrored on the diagonal (x <-> y; E <-> N, SE <-> NW): B now starts NW (3)
    ("euclid-beats-lower-heading-transposed", TWO_ROUTES.T.copy(), Cell(2, 1), Cell(3, 4), {},
     [3, 1, 1]),
    ("lowest-heading-last", SYMMETRIC, Cell(1, 1), Cell(1, 3), {}, [1, 3]),
    ("lowest-heading-ignores-start-heading", SYMMETRIC, Cell(1, 1), Cell(1, 3),
     {"heading": 3}, [1, 3]),
    ("keep-heading-beats-euclid", TWO_ROUTES, START, GOAL,
     {"heading": 2, "keep_heading": True}, ROUTE_A),
    ("keep-heading-off-uses-euclid", TWO_ROUTES, START, GOAL,
     {"heading": 2, "keep_heading": False}, ROUTE_B),
    ("keep-heading-on-but-no-heading", TWO_ROUTES, START, GOAL,
     {"heading": None, "keep_heading": True}, ROUTE_B),
    ("keep-heading-of-lowest-index-tie", SYMMETRIC, Cell(1, 1), Cell(1, 3),
     {"heading": 3, "keep_heading": True}, [3, 1]),
    # inside the safety area (cost >= proximity_above) the larger proximity wins first
    ("proximity-beats-euclid", TWO_ROUTES, START, GOAL,
     {"proximity": PROX, "proximity_above": 5}, ROUTE_A),
    ("proximity-only-at-or-above-threshold", TWO_ROUTES, START, GOAL,
     {"proximity": PROX, "proximity_above": 6}, ROUTE_B),
    ("proximity-beats-keep-heading", TWO_ROUTES, START, GOAL,
     {"proximity": field({(1, 3): 1, (2, 1): 4}, 5, 5), "proximity_above": 5, "heading": 2, "keep_heading": True}, ROUTE_B),
    ("proximity-needs-its-threshold", TWO_ROUTES, START, GOAL,
     {"proximity": PROX, "proximity_above": None}, ROUTE_B),
]


@pytest.mark.parametrize("cost, start, goal, kw, expected", [t[1:] for t in TABLE],
                         ids=[t[0] for t in TABLE])
def test_tie_break_table(cost, start, goal, kw, expected):
    assert descend(cost, start, goal, **kw) == expected


def test_heading_kept_is_the_last_move_not_the_start_heading():
    # open 5 x 3 field, cost = Chebyshev distance to G = (4, 1), start (0, 1) facing NE (1).
    # keep heading: NE to (1, 2); there NE leaves the map, E (2, 2) and SE (2, 1) both turn:
    # Euclid (5 vs 4) -> SE; facing SE, SE (3, 0) keeps it; then only NE reaches G.
    cost = chebyshev_to(Cell(4, 1), 5, 3)
    assert descend(cost, Cell(0, 1), Cell(4, 1), heading=1, keep_heading=True) == [1, 7, 7, 1]
    assert descend(cost, Cell(0, 1), Cell(4, 1), heading=1) == [0, 0, 0, 0]
    # von Neumann moves only: E all the way
    assert descend(cost, Cell(0, 1), Cell(4, 1), heading=2, keep_heading=True,
                   headings=VON_NEUMANN_HEADINGS) == [0, 0, 0, 0]


def test_equal_cost_is_not_a_move():
    # a plateau: (1, 0) costs as much as the start, so there is no descending move
    from canav.errors import UnreachableGoalError

    cost = field({(0, 0): 3, (1, 0): 3, (2, 0): 0}, nx=3, ny=1)
    with pytest.raises(UnreachableGoalError):
        descend(cost, Cell(0, 0), Cell(2, 0))
    cost[0, 1] = 2
    assert descend(cost, Cell(0, 0), Cell(2, 0)) == [0, 0]


def test_start_with_infinite_cost_steps_to_the_smallest_finite_neighbour():
    # start (1, 1) unreached (-1): neighbours E 7, N 4, NE 3, all enterable from an infinite cost;
    # the smallest (NE) wins, then E to the goal
    cost = field({(1, 1): -1, (2, 1): 7, (1, 2): 4, (2, 2): 3, (3, 2): 0, (3, 1): 6}, nx=4, ny=3)
    assert descend(cost, Cell(1, 1), Cell(3, 2)) == [1, 0]


def test_no_finite_neighbour_is_unreachable():
    from canav.errors import UnreachableGoalError

    cost = field({(0, 0): -1, (2, 0): 0}, nx=3, ny=1)
    with pytest.raises(UnreachableGoalError, match=r"goal cell \(2, 0\) is unreachable from cell \(0, 0\)"):
        descend(cost, Cell(0, 0), Cell(2, 0))
    cost = field({(0, 0): 0}, nx=4, ny=2)
    with pytest.raises(UnreachableGoalError, match=r"goal cell \(0, 0\) is unreachable from cell \(3, 1\)"):
        descend(cost, Cell(3, 1), Cell(0, 0))


# ------------------------------------------------------------------ proximity metric (SPEC §4.3)

def test_proximity_metrics_literal():
    obs = np.zeros((3, 4), bool)
    obs[0, 0] = True
    assert ca.obstacle_proximity(obs, metric="chebyshev").tolist() == [
        [0, 1, 2, 3], [1, 1, 2, 3], [2, 2, 2, 3]]
    assert ca.obstacle_proximity(obs, metric="manhattan").tolist() == [
        [0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 5]]
    for metric in ("chebyshev", "manhattan"):
        assert (ca.obstacle_proximity_reference(obs, metric=metric)
                == ca.obstacle_proximity(obs, metric=metric)).all()


# ------------------------------------------------------- escape from a pocket only safety encloses

# 10 x 7 map, obstacles on a dotted ring; with k = 1 their safety cells enclose the free cell
# (3, 3), which the goal wave (from (9, 3), over free cells only) never reaches.
POCKET_OBSTACLES = [(1, 1), (3, 1), (5, 1), (1, 3), (5, 3), (1, 5), (3, 5), (5, 5)]


def pocket_planner(**cfg) -> Planner:
    obs = np.zeros((7, 10), bool)
    for ix, iy in POCKET_OBSTACLES:
        obs[iy, ix] = True
    config = PlannerConfig(enlarge=1, neighbourhood="moore", enlarge_border=False,
                           replan_every=0, **cfg)
    return Planner(GridMap(obs), (9, 3), config)


@pytest.mark.parametrize("proximity, keep_heading, expected", [
    # cost inside = 71 + distance to free; from (3, 3) all of x = 4 costs 74.
    # chebyshev proximity is 1 on (4, 2..4): keep E -> (4, 3); (5, 2)/(5, 4) tie on proximity,
    # turn and Euclid (17) -> lowest heading NE; keep NE -> (6, 5); out of the safety area the
    # wave's cost decides: (7, 5)/(7, 4) cost 2, Euclid 8 vs 5 -> SE, keep SE -> (8, 3), E.
    ("chebyshev", True, [0, 1, 1, 7, 7, 0]),
    # without heading keeping Euclid picks (4, 3), NE (tie), then (6, 3) (Euclid 9), then E x 3
    ("chebyshev", False, [0, 1, 7, 0, 0, 0]),
    # manhattan proximity: (4, 2) and (4, 4) are 2 from an obstacle, (4, 3) only 1 -> NE (lowest
    # of the tie); then (5, 4), (6, 4) (proximity 2 against 1), E kept to (8, 4), SE to the goal
    ("manhattan", True, [1, 0, 0, 0, 0, 7]),
    ("manhattan", False, [1, 0, 0, 7, 0, 0]),
])
def test_oliveira_escapes_a_free_pocket_enclosed_by_safety_cells(proximity, keep_heading, expected):
    planner = pocket_planner(model="oliveira", proximity=proximity, keep_heading=keep_heading)
    assert planner.fields["distance"][3, 3] == -1 and not planner.fields["enlarged"][3, 3]
    assert planner.cost[3, 3] == 71 + 4
    plan = planner.plan((3, 3), heading=0)
    assert plan.headings == expected
    assert plan.cells[0] == Cell(3, 3) and plan.cells[-1] == Cell(9, 3)


def test_behring_refuses_to_start_in_the_pocket():
    from canav.errors import UnreachableGoalError

    planner = pocket_planner(model="behring", proximity="chebyshev", keep_heading=False)
    with pytest.raises(UnreachableGoalError, match=r"\(3, 3\), a free cell the distance wave never reached"):
        planner.plan((3, 3))


# ------------------------------------------------------------ heading-augmented descent

def layers(entries: dict[tuple[int, int, int], int], nx: int, ny: int) -> np.ndarray:
    """Heading-augmented field of ``{(k, ix, iy): value}``, -1 elsewhere."""
    f = np.full((8, ny, nx), -1, np.int64)
    for (k, ix, iy), v in entries.items():
        f[k, iy, ix] = v
    return f


def test_heading_descent_euclid_beats_lower_heading():
    from canav.planning.path import descend_heading

    # from (0, 0) facing NE to (2, 3): E (1, 0) and N (0, 1) both cost 1 + 1 turn + 3 = 5;
    # squared distance to the goal 1 + 9 = 10 against 4 + 4 = 8 -> N, then NE (1 + 1 + 1), NE
    f = layers({(1, 0, 0): 5, (0, 1, 0): 3, (2, 0, 1): 3, (1, 1, 2): 1, (1, 2, 3): 0}, nx=3, ny=4)
    assert descend_heading(f, Cell(0, 0), Cell(2, 3), 1) == [2, 1, 1]


def test_heading_descent_euclid_towards_larger_x():
    from canav.planning.path import descend_heading

    # from (0, 0) facing NE to (3, 1): E (1, 0) and N (0, 1) both cost 1 + 1 + 3; squared
    # distances 4 + 1 = 5 against 9 + 0 = 9 -> E, E (1 + 0 + 1), then NE onto the goal
    f = layers({(1, 0, 0): 5, (0, 1, 0): 3, (2, 0, 1): 3, (0, 2, 0): 1, (1, 3, 1): 0}, nx=4, ny=2)
    assert descend_heading(f, Cell(0, 0), Cell(3, 1), 1) == [0, 0, 1]


def test_heading_descent_smaller_rotation_beats_lower_heading():
    from canav.planning.path import descend_heading

    # from (1, 0) facing NW to (1, 2): NW (0, 1) costs 1 + 0 + 3, NE (2, 1) 1 + 2 turns + 1: both 4,
    # both at squared distance 2 from the goal -> the smaller rotation (NW, k = 3) wins over k = 1
    f = layers({(3, 1, 0): 4, (3, 0, 1): 3, (1, 2, 1): 1, (1, 1, 2): 0}, nx=3, ny=3)
    assert descend_heading(f, Cell(1, 0), Cell(1, 2), 3) == [3, 1]
    # turn cost 2: NE now costs 1 + 4 + 1 = 6 > 4: NW on cost alone
    assert descend_heading(f, Cell(1, 0), Cell(1, 2), 3, turn_cost=2) == [3, 1]


def test_heading_descent_unreachable_start_layer():
    from canav.errors import UnreachableGoalError
    from canav.planning.path import descend_heading

    f = layers({(1, 1, 2): 0}, nx=3, ny=3)
    with pytest.raises(UnreachableGoalError, match=r"goal cell \(1, 2\) is unreachable from cell \(1, 0\)"):
        descend_heading(f, Cell(1, 0), Cell(1, 2), 3)


def test_cells_turns_and_length_of_a_move_list():
    from canav.planning.path import cells_of, count_turns
    from canav.planning.planner import route_length

    moves = [0, 0, 1, 2, 2, 7]
    assert cells_of((1, 1), moves) == [Cell(1, 1), Cell(2, 1), Cell(3, 1), Cell(4, 2), Cell(4, 3),
                                       Cell(4, 4), Cell(5, 3)]
    assert count_turns(moves) == 3                  # 0->1, 1->2, 2->7
    assert count_turns(moves, heading=0) == 3       # already facing the first move
    assert count_turns(moves, heading=4) == 4       # one more rotation before the first move
    assert count_turns([], heading=2) == 0
    assert route_length(moves, 0.07) == pytest.approx((4 + 2 * 2 ** 0.5) * 0.07, abs=1e-15)


def test_zero_cost_plateau_is_not_descended():
    # only the goal may cost 0: from another 0-cost cell nothing is strictly smaller
    from canav.errors import UnreachableGoalError

    cost = field({(0, 0): 0, (1, 0): 0, (2, 0): 0}, nx=3, ny=1)
    with pytest.raises(UnreachableGoalError):
        descend(cost, Cell(0, 0), Cell(2, 0))


def test_heading_descent_along_the_east_edge():
    from canav.ca import heading_distance
    from canav.planning.path import descend_heading

    # from the east edge facing N on an open 5 x 3 field: straight up, E is off the map
    f = heading_distance(np.ones((3, 5), bool), (4, 2))
    assert descend_heading(f, Cell(4, 0), Cell(4, 2), 2) == [2, 2]
    # facing W at the top-left corner: a half turn, then E four times along the top row
    assert descend_heading(f, Cell(0, 2), Cell(4, 2), 4) == [0, 0, 0, 0]


def test_von_neumann_moves_are_the_four_straight_headings():
    assert VON_NEUMANN_HEADINGS == (0, 2, 4, 6)
    iy, ix = np.mgrid[0:3, 0:2]
    cost = (ix + iy).astype(np.int64)               # Manhattan distance to (0, 0)
    assert descend(cost, Cell(0, 2), Cell(0, 0), headings=VON_NEUMANN_HEADINGS) == [6, 6]
    # from (1, 2): W and S both cost 2, S is nearer (2 < 4); at (1, 1) W and S tie on cost and
    # distance: the lower heading W (4) goes first
    assert descend(cost, Cell(1, 2), Cell(0, 0), headings=VON_NEUMANN_HEADINGS) == [6, 4, 6]


def test_already_at_the_goal_is_no_move():
    from canav.ca import heading_distance
    from canav.planning.path import MOORE_HEADINGS, descend_heading

    f = heading_distance(np.ones((3, 5), bool), (4, 2))
    assert descend_heading(f, Cell(4, 2), Cell(4, 2), 5) == []
    assert descend(chebyshev_to(Cell(1, 1), 3, 3), Cell(1, 1), Cell(1, 1)) == []
    with pytest.raises(TypeError):
        descend_heading(f, Cell(0, 0), Cell(4, 2), 0, MOORE_HEADINGS)
    with pytest.raises(TypeError):
        descend(chebyshev_to(Cell(1, 1), 3, 3), Cell(0, 0), Cell(1, 1), 0)


def _field(rows, goal):
    from canav.ca import heading_distance

    return heading_distance(np.array(rows, bool)[::-1], goal)   # rows listed top (north) first


def test_heading_descent_ties_go_to_the_cell_nearest_the_goal():
    # from (4, 0) NW to (3, 1); there, facing NW, W then SW and SW then W both cost 3 turns; SW's cell (2, 0) is 2 from
    # the goal (squared 4), W's (2, 1) is sqrt(5) (squared 5): SW first
    from canav.planning.path import descend_heading

    f = _field([[1, 0, 1, 1, 1],
                [1, 1, 1, 0, 1]], (0, 0))
    assert descend_heading(f, Cell(4, 0), Cell(0, 0), 3) == [3, 5, 4, 4]


def test_heading_descent_does_not_wrap_below_the_bottom_row():
    # from the bottom row the moves south (SW, S, SE) leave the grid; they must not wrap to the
    # top row, where the goal is
    from canav.planning.path import descend_heading

    f = _field([[0, 1, 1, 1, 0],
                [0, 1, 1, 0, 1],
                [1, 1, 1, 1, 1],
                [1, 1, 1, 1, 1]], (2, 3))
    assert descend_heading(f, Cell(3, 0), Cell(2, 3), 5) == [3, 2, 2]


def test_heading_descent_default_turn_cost_is_the_fields():
    # a field of the default turn cost (1) descends with the default: one move NE after 4 turns
    from canav.planning.path import descend_heading

    f = _field([[1, 1, 1, 1],
                [0, 1, 1, 1],
                [1, 1, 1, 1],
                [1, 1, 1, 1]], (2, 2))
    assert descend_heading(f, Cell(1, 1), Cell(2, 2), 5) == [1]
