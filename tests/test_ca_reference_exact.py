"""The plain CA rules of canav.ca.reference by literal values on hand-made grids.

The compiled automata are tested against these rules (tests/test_ca.py), so the rules themselves
and the input checks both share are pinned here by values worked out by hand: every neighbour
offset on its own, the distance range beyond a few dozen cells, the enlargement's largest step
count, the array, cell, neighbourhood, metric, step and keep checks with their messages, and the
keyword-only options.

Arrays are a[iy, ix]: the first printed row is iy = 0; cells are (ix, iy).
"""
from __future__ import annotations

import numpy as np
import pytest

from canav.ca import fast
from canav.ca import reference as ref
from canav.errors import InputError

# the rule and its compiled twin give the same literal values
GOAL = [ref.goal_distance_reference, fast.goal_distance]
TO_FREE = [ref.distance_to_free_reference, fast.distance_to_free]
ENLARGE = [ref.enlarge_reference, fast.enlarge]
PROXIMITY = [ref.obstacle_proximity_reference, fast.obstacle_proximity]

RING_MOORE = [[1, 1, 1], [1, 0, 1], [1, 1, 1]]
RING_VON_NEUMANN = [[2, 1, 2], [1, 0, 1], [2, 1, 2]]


def test_neighbourhood_offsets():
    assert ref.NEIGHBOURHOODS == {
        "moore": ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)),
        "von_neumann": ((-1, 0), (0, -1), (0, 1), (1, 0)),
    }


# --------------------------------------------------------------------------------------------
# every neighbour on its own: the centre of an open 3 x 3 is reached from each of its neighbours
# directly, and only through that neighbour's own offset
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fn", GOAL)
def test_goal_distance_from_the_centre_of_an_open_3x3(fn):
    free = np.ones((3, 3), bool)
    dist, steps = fn(free, (1, 1), return_steps=True)
    assert dist.tolist() == RING_MOORE and steps == 2
    dist, steps = fn(free, (1, 1), neighbourhood="von_neumann", return_steps=True)
    assert dist.tolist() == RING_VON_NEUMANN and steps == 3


@pytest.mark.parametrize("fn", GOAL)
def test_goal_distance_through_one_neighbour_at_a_time(fn):
    # only the centre and one neighbour (dy, dx) passable: Moore reaches it in 1; von Neumann only
    # when the offset is straight
    for dy, dx in ref.NEIGHBOURHOODS["moore"]:
        free = np.zeros((3, 3), bool)
        free[1, 1] = free[1 + dy, 1 + dx] = True
        want = np.full((3, 3), -1)
        want[1, 1], want[1 + dy, 1 + dx] = 0, 1
        assert fn(free, (1, 1)).tolist() == want.tolist()
        want[1 + dy, 1 + dx] = 1 if 0 in (dy, dx) else -1
        assert fn(free, (1, 1), neighbourhood="von_neumann").tolist() == want.tolist()


@pytest.mark.parametrize("fn", TO_FREE)
def test_distance_to_free_from_the_centre_of_a_3x3(fn):
    source = np.zeros((3, 3), bool)
    source[1, 1] = True
    dist, steps = fn(~source, source, return_steps=True)
    assert dist.tolist() == RING_MOORE and steps == 2
    dist, steps = fn(~source, source, neighbourhood="von_neumann", return_steps=True)
    assert dist.tolist() == RING_VON_NEUMANN and steps == 3


@pytest.mark.parametrize("fn", PROXIMITY)
def test_obstacle_proximity_around_a_centre_obstacle(fn):
    obs = np.zeros((3, 3), bool)
    obs[1, 1] = True
    assert fn(obs).tolist() == RING_MOORE
    assert fn(obs, metric="manhattan").tolist() == RING_VON_NEUMANN
    assert fn(obs, metric=" Manhattan ").tolist() == RING_VON_NEUMANN


@pytest.mark.parametrize("fn", ENLARGE)
def test_enlarge_around_a_centre_obstacle_and_along_a_row(fn):
    obs = np.zeros((3, 3), bool)
    obs[1, 1] = True
    assert fn(obs, 1).tolist() == [[1, 1, 1], [1, 2, 1], [1, 1, 1]]
    row = np.zeros((1, 6), bool)
    row[0, 4] = True
    # k = 2: the obstacle 3, then 2 and 1 on each side, the grid border stops the growth
    assert fn(row, 2).tolist() == [[0, 0, 1, 2, 3, 2]]
    assert fn(row, 3).tolist() == [[0, 1, 2, 3, 4, 3]]


# --------------------------------------------------------------------------------------------
# long distances, the largest step count
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fn", GOAL)
def test_goal_distance_along_an_80_cell_row(fn):
    dist, steps = fn(np.ones((1, 80), bool), (0, 0), return_steps=True)
    assert dist.tolist() == [list(range(80))] and steps == 80


def test_distance_to_free_along_a_100_cell_column():
    region = np.ones((100, 1), bool)
    region[0, 0] = False
    sources = ~region
    assert ref.distance_to_free_reference(region, sources)[:, 0].tolist() == list(range(100))
    obs = np.zeros((1, 90), bool)
    obs[0, 89] = True
    assert ref.obstacle_proximity_reference(obs, metric="manhattan").tolist() == [list(range(89, -1, -1))]


def test_enlarge_with_the_largest_step_count():
    # MAX_ENLARGE_STEPS = 32766: the obstacle value steps + 1 = 32767 is int16's largest
    assert ref.MAX_ENLARGE_STEPS == 32766
    obs = np.array([[1, 0, 0]], bool)
    value = ref.enlarge_reference(obs, 32766)
    assert value.dtype == np.int16 and value.tolist() == [[32767, 32766, 32765]]
    with pytest.raises(InputError, match=r"^steps: must be an integer in 0\.\.32766, got 32767$"):
        ref.enlarge_reference(obs, 32767)
    with pytest.raises(InputError, match=r"^steps: must be an integer in 0\.\.32766, got -1$"):
        ref.enlarge_reference(obs, -1)


@pytest.mark.parametrize("steps", [True, False, 2.0, "2", None])
def test_enlarge_refuses_steps_that_are_not_integers(steps):
    with pytest.raises(InputError, match=r"^steps: expected a non-negative integer, got "):
        ref.enlarge_reference(np.array([[1, 0, 0]], bool), steps)


def test_enlarge_accepts_numpy_integer_steps_and_zero():
    obs = np.array([[1, 0, 0]], bool)
    assert ref.enlarge_reference(obs, np.int16(2)).tolist() == [[3, 2, 1]]
    assert ref.enlarge_reference(obs, 0).tolist() == [[1, 0, 0]]      # only the real obstacle


# --------------------------------------------------------------------------------------------
# array checks
# --------------------------------------------------------------------------------------------
EMPTY_MESSAGE = r"^{}: expected a non-empty 2-D array indexed \[iy, ix\], got shape \({}\)$"


@pytest.mark.parametrize("shape", [(3, 0), (0, 3), (0, 0), (4,), (2, 2, 2)])
def test_every_automaton_refuses_an_empty_or_not_2d_array_by_name(shape):
    text = ", ".join(str(n) for n in shape) + ("," if len(shape) == 1 else "")
    ones = np.ones(shape, bool)
    with pytest.raises(InputError, match=EMPTY_MESSAGE.format("obstacles", text)):
        ref.enlarge_reference(np.zeros(shape, bool), 1)
    with pytest.raises(InputError, match=EMPTY_MESSAGE.format("passable", text)):
        ref.goal_distance_reference(ones, (0, 0))
    with pytest.raises(InputError, match=EMPTY_MESSAGE.format("region", text)):
        ref.distance_to_free_reference(ones, ones)
    with pytest.raises(InputError, match=EMPTY_MESSAGE.format("sources", text)):
        ref.distance_to_free_reference(np.ones((2, 2), bool), ones)
    with pytest.raises(InputError, match=EMPTY_MESSAGE.format("obstacles", text)):
        ref.obstacle_proximity_reference(np.zeros(shape, bool))


def test_one_row_and_one_column_grids_are_grids():
    assert ref.goal_distance_reference(np.ones((1, 3), bool), (2, 0)).tolist() == [[2, 1, 0]]
    assert ref.goal_distance_reference(np.ones((3, 1), bool), (0, 2)).tolist() == [[2], [1], [0]]
    assert ref.goal_distance_reference(np.ones((1, 1), bool), (0, 0)).tolist() == [[0]]


def test_integer_and_float_zero_one_arrays_are_boolean():
    assert ref.goal_distance_reference(np.array([[1, 1, 0, 1]], np.int64), (0, 0)).tolist() == [[0, 1, -1, -1]]
    assert ref.goal_distance_reference(np.array([[1, 1, 0, 1]], np.uint8), (3, 0)).tolist() == [[-1, -1, -1, 0]]
    assert ref.goal_distance_reference(np.array([[1.0, 1.0, 1.0]]), (1, 0)).tolist() == [[1, 0, 1]]
    assert ref.goal_distance_reference([[1, 1], [0, 1]], (1, 1)).tolist() == [[1, 1], [-1, 0]]


@pytest.mark.parametrize("array, message", [
    (np.array([[1, 2]]), r"^passable: expected a boolean \(0/1\) array, got values other than 0 and 1$"),
    (np.array([[1, -1]]), r"^passable: expected a boolean \(0/1\) array, got values other than 0 and 1$"),
    (np.array([[1.0, 0.5]]), r"^passable: expected a boolean \(0/1\) array, got values other than 0 and 1$"),
    (np.array([["1", "0"]]), r"^passable: expected a boolean array, got dtype <U1$"),
    (np.array([[1 + 0j, 0j]]), r"^passable: expected a boolean array, got dtype complex128$"),
])
def test_arrays_that_are_not_boolean_are_refused(array, message):
    with pytest.raises(InputError, match=message):
        ref.goal_distance_reference(array, (0, 0))


# --------------------------------------------------------------------------------------------
# cell checks
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("goal", [(0, -1), (-1, 0), (5, 0), (0, 3), (-1, -1), (5, 3)])
def test_a_goal_outside_the_grid_is_refused_on_every_side(goal):
    # every cell of the grid is passable, so a negative index that wrapped around would pass
    ix, iy = goal
    with pytest.raises(InputError, match=rf"^goal: cell \(ix={ix}, iy={iy}\) is outside the 5 x 3 grid$"):
        ref.goal_distance_reference(np.ones((3, 5), bool), goal)


def test_corner_goals_are_inside():
    free = np.ones((2, 3), bool)
    assert ref.goal_distance_reference(free, (2, 1)).tolist() == [[2, 1, 1], [2, 1, 0]]
    assert ref.goal_distance_reference(free, (0, 0)).tolist() == [[0, 1, 2], [1, 1, 2]]


def test_a_goal_on_an_obstacle_is_refused():
    free = np.array([[1, 0, 1]], bool)
    with pytest.raises(InputError, match=r"^goal: cell \(ix=1, iy=0\) is not passable \(obstacle or enlarged\)$"):
        ref.goal_distance_reference(free, (1, 0))


@pytest.mark.parametrize("cell", [(0, -1), (-1, 0), (4, 0), (0, 3)])
def test_a_keep_cell_outside_the_grid_is_refused(cell):
    obs = np.zeros((3, 4), bool)
    obs[1, 1] = True
    ix, iy = cell
    with pytest.raises(InputError, match=rf"^keep\[1\]: cell \(ix={ix}, iy={iy}\) is outside the 4 x 3 grid$"):
        ref.enlarge_reference(obs, 1, keep=[(0, 0), cell])


def test_keep_cells_of_any_iterable():
    obs = np.zeros((1, 4), bool)
    obs[0, 1] = True
    full = [[1, 2, 1, 0]]
    assert ref.enlarge_reference(obs, 1, keep=None).tolist() == full
    assert ref.enlarge_reference(obs, 1, keep=[]).tolist() == full
    assert ref.enlarge_reference(obs, 1, keep=()).tolist() == full
    # a tuple of two cells is two cells, not one
    assert ref.enlarge_reference(obs, 1, keep=((0, 0), (2, 0))).tolist() == [[0, 2, 0, 0]]
    assert ref.enlarge_reference(obs, 1, keep=(c for c in [(2, 0)])).tolist() == [[1, 2, 0, 0]]
    with pytest.raises(InputError, match=r"^keep: expected an iterable of cells, got the single cell \(2, 0\)"):
        ref.enlarge_reference(obs, 1, keep=(2, 0))
    with pytest.raises(InputError, match=r"^keep\[0\]: cell \(ix=1, iy=0\) is a real obstacle"):
        ref.enlarge_reference(obs, 1, keep=[(1, 0)])


# --------------------------------------------------------------------------------------------
# neighbourhood and metric names, keyword-only options
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["von_neumann", "VonNeumann", "vonneumann", "Von-Neumann", " von neumann "])
def test_von_neumann_spellings(name):
    free = np.ones((3, 3), bool)
    assert ref.goal_distance_reference(free, (1, 1), neighbourhood=name).tolist() == RING_VON_NEUMANN


@pytest.mark.parametrize("name", ["moore", " Moore", "MOORE"])
def test_moore_spellings(name):
    free = np.ones((3, 3), bool)
    assert ref.goal_distance_reference(free, (1, 1), neighbourhood=name).tolist() == RING_MOORE


def test_unknown_names_list_the_known_ones():
    free = np.ones((2, 2), bool)
    with pytest.raises(InputError, match=r"^neighbourhood: unknown neighbourhood 'hex' \(use one of moore, von_neumann\)$"):
        ref.goal_distance_reference(free, (0, 0), neighbourhood="hex")
    with pytest.raises(InputError, match=r"^metric: unknown metric 'euclid' \(use one of chebyshev, manhattan\)$"):
        ref.obstacle_proximity_reference(~free, metric="euclid")


def test_options_are_keyword_only_and_return_steps_is_off_by_default():
    free = np.ones((1, 3), bool)
    obs = np.array([[1, 0, 0]], bool)
    with pytest.raises(TypeError):
        ref.enlarge_reference(obs, 1, [(2, 0)])
    with pytest.raises(TypeError):
        ref.goal_distance_reference(free, (0, 0), "moore")
    with pytest.raises(TypeError):
        ref.distance_to_free_reference(~obs, obs, "moore")
    with pytest.raises(TypeError):
        ref.obstacle_proximity_reference(obs, "manhattan")
    assert ref.goal_distance_reference(free, (0, 0)).tolist() == [[0, 1, 2]]
    assert ref.distance_to_free_reference(~obs, obs).tolist() == [[0, 1, 2]]
    assert ref.enlarge_reference(obs).tolist() == [[2, 1, 0]]          # one step by default
