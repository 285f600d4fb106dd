"""The heading-augmented goal distance (canav.ca.heading) by literal values worked out by hand:
the 45-degree turn table, the turn-cost check, the synchronous CA's step count, defaults and
keyword-only options, both neighbourhoods on a 2 x 2 grid, the int32/int64 thresholds of
field_dtype, and costs far beyond the plain distances (a huge turn cost).

Headings: 0 E, 1 NE, 2 N, 3 NW, 4 W, 5 SW, 6 S, 7 SE. D[k, iy, ix] is the cost from cell
(ix, iy) facing k: one per move plus turn_cost per 45 degrees turned.
"""
from __future__ import annotations

import numpy as np
import pytest

from canav.ca.heading import field_dtype, heading_distance, heading_distance_reference, turns_between
from canav.errors import InputError

BOTH = [heading_distance_reference, heading_distance]


def test_turn_table():
    # row k, column m: the shorter rotation from k to m in 45-degree steps
    table = [[turns_between(k, m) for m in range(8)] for k in range(8)]
    assert table == [[0, 1, 2, 3, 4, 3, 2, 1],
                     [1, 0, 1, 2, 3, 4, 3, 2],
                     [2, 1, 0, 1, 2, 3, 4, 3],
                     [3, 2, 1, 0, 1, 2, 3, 4],
                     [4, 3, 2, 1, 0, 1, 2, 3],
                     [3, 4, 3, 2, 1, 0, 1, 2],
                     [2, 3, 4, 3, 2, 1, 0, 1],
                     [1, 2, 3, 4, 3, 2, 1, 0]]
    assert turns_between(9, 0) == 1 and turns_between(-1, 3) == 4 and turns_between(np.int64(6), 1) == 3


@pytest.mark.parametrize("fn", BOTH)
@pytest.mark.parametrize("turn_cost", [True, False, 1.5, 1.0, "1", None, -1])
def test_turn_cost_must_be_a_whole_number_of_at_least_zero(fn, turn_cost):
    with pytest.raises(InputError, match=r"^turn_cost: expected a whole number >= 0, got "):
        fn(np.ones((1, 2), bool), (1, 0), turn_cost=turn_cost)


@pytest.mark.parametrize("fn", BOTH)
def test_a_numpy_integer_turn_cost_and_zero(fn):
    free = np.ones((1, 3), bool)
    assert fn(free, (2, 0), turn_cost=np.int64(2))[4, 0].tolist() == [10, 9, 0]
    assert fn(free, (2, 0), turn_cost=0)[4, 0].tolist() == [2, 1, 0]


@pytest.mark.parametrize("fn", BOTH)
def test_corridor_every_layer_with_the_default_turn_cost(fn):
    # 1 x 3, goal at the east end; turn_cost defaults to 1. The cell next to the goal costs one
    # move plus its turn to E, the far cell one move more.
    d = fn(np.ones((1, 3), bool), (2, 0))
    assert d.shape == (8, 1, 3)
    assert d[:, 0].tolist() == [[2, 1, 0], [3, 2, 0], [4, 3, 0], [5, 4, 0],
                                [6, 5, 0], [5, 4, 0], [4, 3, 0], [3, 2, 0]]


def test_reference_step_counts():
    # step 1 reaches the cells next to the goal, step 2 the next ones, step 3 changes nothing
    d, steps = heading_distance_reference(np.ones((1, 3), bool), (2, 0), return_steps=True)
    assert steps == 3 and d[0, 0].tolist() == [2, 1, 0]
    d, steps = heading_distance_reference(np.ones((2, 2), bool), (1, 1), return_steps=True)
    assert steps == 2
    d, steps = heading_distance_reference(np.ones((2, 2), bool), (1, 1), neighbourhood="von_neumann",
                                          return_steps=True)
    assert steps == 3
    d, steps = heading_distance_reference(np.ones((1, 1), bool), (0, 0), return_steps=True)
    assert steps == 1 and d[:, 0, 0].tolist() == [0] * 8
    assert isinstance(heading_distance_reference(np.ones((1, 1), bool), (0, 0)), np.ndarray)


@pytest.mark.parametrize("fn", BOTH)
def test_two_by_two_in_both_neighbourhoods(fn):
    # goal (1, 1), start (0, 0). Moore: NE is one move; facing E turn 1 then move: 2.
    # von Neumann: E then N (or N then E), with a 90-degree turn between: 1 + 2 + 1 = 4 facing E
    # or N, plus the turn to E or N first from anywhere else.
    free = np.ones((2, 2), bool)
    assert fn(free, (1, 1))[:, 0, 0].tolist() == [2, 1, 2, 3, 4, 5, 4, 3]
    assert fn(free, (1, 1), neighbourhood="von_neumann")[:, 0, 0].tolist() == [4, 5, 4, 5, 6, 7, 6, 5]
    # (1, 0), straight below the goal: N is one move in both
    assert fn(free, (1, 1))[:, 0, 1].tolist() == [3, 2, 1, 2, 3, 4, 5, 4]
    assert fn(free, (1, 1), neighbourhood="von_neumann")[:, 0, 1].tolist() == [3, 2, 1, 2, 3, 4, 5, 4]
    # goal (1, 0), start (0, 1): Moore one SE move; von Neumann E then S (or S then E)
    assert fn(free, (1, 0))[:, 1, 0].tolist() == [2, 3, 4, 5, 4, 3, 2, 1]
    assert fn(free, (1, 0), neighbourhood="von_neumann")[:, 1, 0].tolist() == [4, 5, 6, 7, 6, 5, 4, 5]


@pytest.mark.parametrize("fn", BOTH)
def test_an_obstacle_between_start_and_goal(fn):
    # 3 x 2: row iy = 0 is ". # .", row iy = 1 is ". . ."; goal (2, 0), turn cost 2.
    # From (0, 0) facing N: NE to (1, 1) (turn 1: 2 + 1), SE to the goal (turn 2: 4 + 1) = 8.
    # From (0, 0) facing E likewise 8; facing SE: 4 + 1 + 4 + 1 = 10. At (1, 1) the goal is one
    # SE move away: 1 + 2 * turns(k, SE) (no way round is cheaper).
    free = np.array([[1, 0, 1], [1, 1, 1]], bool)
    d = fn(free, (2, 0), turn_cost=2)
    assert d[:, 0, 0].tolist() == [8, 6, 8, 10, 12, 14, 12, 10]
    assert d[:, 0, 1].tolist() == [-1] * 8
    assert d[:, 1, 1].tolist() == [3, 5, 7, 9, 7, 5, 3, 1]
    np.testing.assert_array_equal(heading_distance(free, (2, 0), turn_cost=2, queue_size=1), d)


def test_options_are_keyword_only():
    free = np.ones((1, 2), bool)
    with pytest.raises(TypeError):
        heading_distance_reference(free, (1, 0), 1)
    with pytest.raises(TypeError):
        heading_distance(free, (1, 0), 1)


def test_field_dtype_thresholds():
    # the bound (cells - 1) * (1 + 4 * turn_cost) against 2**31 - 1
    assert field_dtype(2**31, 0) is np.int32            # bound 2**31 - 1 exactly: still int32
    assert field_dtype(2**31 + 1, 0) is np.int64
    assert field_dtype(1, 2**29) is np.int32            # one cell: no move, bound 0
    assert field_dtype(2, 2**29) is np.int64            # 1 + 2**31
    assert field_dtype(0, 5) is np.int32
    assert field_dtype(2, 536870911) is np.int32        # 1 + 4 * (2**29 - 1) = 2**31 - 3


@pytest.mark.parametrize("fn", BOTH)
def test_a_turn_cost_far_beyond_the_distances(fn):
    # 3 x 3, goal (2, 2), turn cost 2**38: from (0, 0) facing W, turn 135 degrees to NE and move
    # twice: 3 * 2**38 + 2, above 2**39; facing NE just the two moves
    tc = 2**38
    d = fn(np.ones((3, 3), bool), (2, 2), turn_cost=tc)
    assert d.dtype == np.int64
    assert d[4, 0, 0] == 3 * tc + 2 == 824633720834
    assert d[1, 0, 0] == 2 and d[0, 0, 0] == tc + 2 and d[3, 0, 0] == 2 * tc + 2


@pytest.mark.parametrize("fn", BOTH)
def test_each_straight_move_of_von_neumann(fn):
    # open 3 x 3, goal at the centre: the four edge cells are one move away facing the centre,
    # the corners (facing the centre diagonally) 1 + 1 + 2 + 1 = 5 (turn, move, 90-degree turn, move)
    d = fn(np.ones((3, 3), bool), (1, 1), neighbourhood="von_neumann")
    assert [d[0, 1, 0], d[4, 1, 2], d[2, 0, 1], d[6, 2, 1]] == [1, 1, 1, 1]
    assert [d[1, 0, 0], d[3, 0, 2], d[5, 2, 2], d[7, 2, 0]] == [5, 5, 5, 5]
    moore = fn(np.ones((3, 3), bool), (1, 1))
    assert [moore[1, 0, 0], moore[3, 0, 2], moore[5, 2, 2], moore[7, 2, 0]] == [1, 1, 1, 1]
