"""Tests of canav.ca: the compiled automata equal the plain synchronous rules, cell for cell.

Literal arrays below are written in index order: the first printed row is ``iy = 0``.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from canav import ca
from canav.errors import InputError
from canav.grid import Cell

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
NEIGHBOURHOODS = ("moore", "von_neumann")


# --------------------------------------------------------------------------------------------
# map generators (seeded numpy Generators)
# --------------------------------------------------------------------------------------------
def random_map(rng: np.random.Generator, ny: int, nx: int, density: float) -> np.ndarray:
    """Random obstacles with a few closed rectangular rings (unreachable pockets)."""
    obs = rng.random((ny, nx)) < density
    for _ in range(int(rng.integers(0, 3))):
        if ny < 3 or nx < 3:
            break
        y0, x0 = int(rng.integers(0, ny - 2)), int(rng.integers(0, nx - 2))
        y1, x1 = int(rng.integers(y0 + 2, ny)), int(rng.integers(x0 + 2, nx))
        obs[y0, x0:x1 + 1] = obs[y1, x0:x1 + 1] = True
        obs[y0:y1 + 1, x0] = obs[y0:y1 + 1, x1] = True
    return obs


def perfect_maze(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """Obstacle array (2h+1, 2w+1) of a perfect maze (randomised depth-first search), 1-cell corridors."""
    obs = np.ones((2 * h + 1, 2 * w + 1), bool)
    seen = np.zeros((h, w), bool)
    stack = [(int(rng.integers(h)), int(rng.integers(w)))]
    seen[stack[0]] = True
    obs[2 * stack[0][0] + 1, 2 * stack[0][1] + 1] = False
    while stack:
        y, x = stack[-1]
        options = [(y + dy, x + dx) for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1))
                   if 0 <= y + dy < h and 0 <= x + dx < w and not seen[y + dy, x + dx]]
        if not options:
            stack.pop()
            continue
        ny_, nx_ = options[int(rng.integers(len(options)))]
        seen[ny_, nx_] = True
        obs[y + ny_ + 1, x + nx_ + 1] = False  # the wall between the two lattice cells
        obs[2 * ny_ + 1, 2 * nx_ + 1] = False
        stack.append((ny_, nx_))
    return obs


@st.composite
def maps(draw):
    kind = draw(st.sampled_from(["random", "random", "row", "column", "maze"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "maze":
        obs = perfect_maze(rng, draw(st.integers(1, 19)), draw(st.integers(1, 19)))
        if draw(st.booleans()):  # open some extra walls: loops
            obs &= rng.random(obs.shape) > 0.1
        return obs
    ny = 1 if kind == "row" else draw(st.integers(1, 40))
    nx = 1 if kind == "column" else draw(st.integers(1, 40))
    return random_map(rng, ny, nx, draw(st.floats(0.0, 0.9)))


def pick_free(obs: np.ndarray, where: str, rng: np.random.Generator) -> Cell | None:
    free = np.argwhere(~obs)
    if free.size == 0:
        return None
    if where == "corner":
        ny, nx = obs.shape
        for iy, ix in ((0, 0), (0, nx - 1), (ny - 1, 0), (ny - 1, nx - 1)):
            if not obs[iy, ix]:
                return Cell(ix, iy)
    iy, ix = free[int(rng.integers(len(free)))]
    return Cell(int(ix), int(iy))


# --------------------------------------------------------------------------------------------
# fast == reference
# --------------------------------------------------------------------------------------------
@SETTINGS
@given(maps(), st.sampled_from(NEIGHBOURHOODS), st.sampled_from(["corner", "random"]), st.integers(0, 1000))
def test_goal_distance_fast_equals_reference(obs, neighbourhood, where, seed):
    goal = pick_free(obs, where, np.random.default_rng(seed))
    if goal is None:
        return
    fast, fast_steps = ca.goal_distance(~obs, goal, neighbourhood=neighbourhood, return_steps=True)
    ref, ref_steps = ca.goal_distance_reference(~obs, goal, neighbourhood=neighbourhood, return_steps=True)
    assert fast.dtype == ref.dtype == np.int32
    np.testing.assert_array_equal(fast, ref)
    # the step-count identity: actual CA iterations == largest finite distance + 1
    assert fast_steps == ref_steps == int(ref.max()) + 1
    assert fast[goal.iy, goal.ix] == 0
    assert (fast[obs] == -1).all()
    np.testing.assert_array_equal(ca.goal_distance(~obs, goal, neighbourhood=neighbourhood), fast)


@SETTINGS
@given(maps(), st.sampled_from(NEIGHBOURHOODS), st.integers(0, 2**32 - 1), st.floats(0.0, 0.3))
def test_distance_to_free_fast_equals_reference(obs, neighbourhood, seed, source_density):
    rng = np.random.default_rng(seed)
    sources = (rng.random(obs.shape) < source_density) & ~obs
    region = ~sources & (obs | (rng.random(obs.shape) < 0.5))
    fast, fs = ca.distance_to_free(region, sources, neighbourhood=neighbourhood, return_steps=True)
    ref, rs = ca.distance_to_free_reference(region, sources, neighbourhood=neighbourhood, return_steps=True)
    np.testing.assert_array_equal(fast, ref)
    assert fs == rs == max(int(ref.max()), 0) + 1
    assert (fast[sources] == 0).all()
    assert (fast[~region & ~sources] == -1).all()


@SETTINGS
@given(maps(), st.sampled_from([0, 1, 1, 2, 3, 5, 16, 17, 25]), st.integers(0, 1000))
def test_enlarge_fast_equals_reference(obs, steps, seed):
    keep = [c for c in (pick_free(obs, "random", np.random.default_rng(seed)),
                        pick_free(obs, "corner", np.random.default_rng(seed))) if c is not None]
    fast = ca.enlarge(obs, steps, keep=keep)
    ref = ca.enlarge_reference(obs, steps, keep=keep)
    assert fast.dtype == ref.dtype == np.int16
    np.testing.assert_array_equal(fast, ref)
    # the value is max(k + 1 - Chebyshev distance, 0), keep cells reset to 0
    # (no obstacle at all: nothing is enlarged, whatever the proximity sentinel)
    expected = np.maximum(steps + 1 - ca.obstacle_proximity_reference(obs), 0) * obs.any()
    for c in keep:
        expected[c.iy, c.ix] = 0
    np.testing.assert_array_equal(fast, expected)


def test_enlarge_larger_map_every_k():
    # both fast paths (summed separable dilations for small k, chamfer sweep beyond) vs the CA
    obs = np.random.default_rng(3).random((97, 131)) < 0.004
    for k in range(0, 21):
        np.testing.assert_array_equal(ca.enlarge(obs, k), ca.enlarge_reference(obs, k))


@SETTINGS
@given(maps(), st.sampled_from(["chebyshev", "manhattan"]))
def test_obstacle_proximity_fast_equals_reference(obs, metric):
    fast = ca.obstacle_proximity(obs, metric=metric)
    ref = ca.obstacle_proximity_reference(obs, metric=metric)
    assert fast.dtype == ref.dtype == np.int32
    np.testing.assert_array_equal(fast, ref)


def test_mazes_goal_in_corner_both_neighbourhoods():
    rng = np.random.default_rng(7)
    for h, w in ((1, 12), (8, 8), (15, 6)):
        obs = perfect_maze(rng, h, w)
        goal = Cell(1, 1)
        for nb in NEIGHBOURHOODS:
            fast, fs = ca.goal_distance(~obs, goal, neighbourhood=nb, return_steps=True)
            ref, rs = ca.goal_distance_reference(~obs, goal, neighbourhood=nb, return_steps=True)
            np.testing.assert_array_equal(fast, ref)
            assert fs == rs
            # a perfect maze is connected: every corridor cell is reached
            assert (fast[~obs] >= 0).all()


# --------------------------------------------------------------------------------------------
# worked examples
# --------------------------------------------------------------------------------------------
PASSABLE_3x5 = np.array([[1, 1, 1, 1, 1],
                         [1, 0, 0, 0, 1],
                         [1, 1, 1, 0, 1]], bool)


@pytest.mark.parametrize("fn", [ca.goal_distance, ca.goal_distance_reference])
def test_goal_distance_worked_example_moore(fn):
    dist, steps = fn(PASSABLE_3x5, Cell(0, 0), return_steps=True)
    np.testing.assert_array_equal(dist, [[0, 1, 2, 3, 4],
                                         [1, -1, -1, -1, 4],
                                         [2, 2, 3, -1, 5]])
    assert steps == 6


@pytest.mark.parametrize("fn", [ca.goal_distance, ca.goal_distance_reference])
def test_goal_distance_worked_example_von_neumann(fn):
    dist, steps = fn(PASSABLE_3x5, (0, 0), neighbourhood="von_neumann", return_steps=True)
    np.testing.assert_array_equal(dist, [[0, 1, 2, 3, 4],
                                         [1, -1, -1, -1, 5],
                                         [2, 3, 4, -1, 6]])
    assert steps == 7


@pytest.mark.parametrize("fn", [ca.goal_distance, ca.goal_distance_reference])
def test_goal_distance_open_map_is_chebyshev_or_manhattan(fn):
    ny, nx, goal = 7, 11, Cell(3, 5)
    iy, ix = np.mgrid[0:ny, 0:nx]
    free = np.ones((ny, nx), bool)
    np.testing.assert_array_equal(fn(free, goal), np.maximum(abs(ix - 3), abs(iy - 5)))
    np.testing.assert_array_equal(fn(free, goal, neighbourhood="von_neumann"), abs(ix - 3) + abs(iy - 5))


@pytest.mark.parametrize("fn", [ca.goal_distance, ca.goal_distance_reference])
def test_goal_distance_single_cell_and_isolated_goal(fn):
    dist, steps = fn(np.ones((1, 1), bool), (0, 0), return_steps=True)
    np.testing.assert_array_equal(dist, [[0]])
    assert steps == 1
    free = np.array([[1, 0, 1]], bool)
    dist, steps = fn(free, (0, 0), return_steps=True)
    np.testing.assert_array_equal(dist, [[0, -1, -1]])
    assert steps == 1


@pytest.mark.parametrize("fn", [ca.enlarge, ca.enlarge_reference])
def test_enlarge_worked_example_two_steps(fn):
    obs = np.zeros((3, 8), bool)
    obs[0, 0] = obs[2, 7] = True
    expected = np.array([[3, 2, 1, 0, 0, 1, 1, 1],
                         [2, 2, 1, 0, 0, 1, 2, 2],
                         [1, 1, 1, 0, 0, 1, 2, 3]])
    np.testing.assert_array_equal(fn(obs, 2), expected)
    # a kept cell stays free, and growth still passes through it
    kept = expected.copy()
    kept[1, 1] = 0
    np.testing.assert_array_equal(fn(obs, 2, keep=[Cell(1, 1)]), kept)
    # k = 0: only the real obstacles, value 1
    np.testing.assert_array_equal(fn(obs, 0), obs.astype(int))
    # default k = 1
    np.testing.assert_array_equal(fn(obs), np.where(expected == 3, 2, np.where(expected == 2, 1, 0)))


@pytest.mark.parametrize("fn", [ca.enlarge, ca.enlarge_reference])
def test_enlarge_does_not_modify_input(fn):
    obs = np.zeros((4, 4), bool)
    obs[1, 2] = True
    before = obs.copy()
    fn(obs, 3)
    np.testing.assert_array_equal(obs, before)


@pytest.mark.parametrize("fn", [ca.distance_to_free, ca.distance_to_free_reference])
def test_distance_to_free_worked_example(fn):
    region = np.array([[0, 1, 1, 1, 0],
                       [0, 1, 1, 1, 0],
                       [0, 0, 0, 0, 1]], bool)
    sources = np.array([[1, 0, 0, 0, 0],
                        [0, 0, 0, 0, 0],
                        [0, 0, 0, 0, 0]], bool)
    np.testing.assert_array_equal(fn(region, sources), [[0, 1, 2, 3, -1],
                                                        [-1, 1, 2, 3, -1],
                                                        [-1, -1, -1, -1, 4]])
    np.testing.assert_array_equal(fn(region, sources, neighbourhood="von_neumann"),
                                  [[0, 1, 2, 3, -1],
                                   [-1, 2, 3, 4, -1],
                                   [-1, -1, -1, -1, -1]])
    dist, steps = fn(region, np.zeros_like(sources), return_steps=True)
    assert (dist == -1).all() and steps == 1


@pytest.mark.parametrize("fn", [ca.obstacle_proximity, ca.obstacle_proximity_reference])
def test_obstacle_proximity_worked_example(fn):
    obs = np.zeros((3, 4), bool)
    obs[1, 1] = True
    np.testing.assert_array_equal(fn(obs), [[1, 1, 1, 2],
                                            [1, 0, 1, 2],
                                            [1, 1, 1, 2]])
    np.testing.assert_array_equal(fn(obs, metric="manhattan"), [[2, 1, 2, 3],
                                                                [1, 0, 1, 2],
                                                                [2, 1, 2, 3]])
    # the border is not an obstacle
    np.testing.assert_array_equal(fn(np.array([[0, 0, 0, 0, 1]], bool)), [[4, 3, 2, 1, 0]])
    # no obstacle at all: the sentinel nx + ny
    none = fn(np.zeros((3, 4), bool))
    assert none.dtype == np.int32 and (none == 7).all() and ca.no_obstacle_sentinel((3, 4)) == 7


def test_read_only_inputs():
    # GridMap.obstacles is read-only: every automaton must accept such arrays, without copies
    obs = np.zeros((6, 7), bool)
    obs[2, 3] = obs[5, 0] = True
    obs.flags.writeable = False
    free = ~obs
    free.flags.writeable = False
    for k in (0, 1, 2, 3, 4, 20):
        np.testing.assert_array_equal(ca.enlarge(obs, k, keep=[(0, 0)]), ca.enlarge_reference(obs, k, keep=[(0, 0)]))
    for nb in NEIGHBOURHOODS:
        np.testing.assert_array_equal(ca.goal_distance(free, (0, 0), neighbourhood=nb),
                                      ca.goal_distance_reference(free, (0, 0), neighbourhood=nb))
        np.testing.assert_array_equal(ca.distance_to_free(obs, free, neighbourhood=nb),
                                      ca.distance_to_free_reference(obs, free, neighbourhood=nb))
    for metric in ("chebyshev", "manhattan"):
        np.testing.assert_array_equal(ca.obstacle_proximity(obs, metric=metric),
                                      ca.obstacle_proximity_reference(obs, metric=metric))


def test_accepts_integer_arrays_and_lists():
    free = PASSABLE_3x5.astype(np.uint8).tolist()
    np.testing.assert_array_equal(ca.goal_distance(free, (0, 0)), ca.goal_distance(PASSABLE_3x5, (0, 0)))
    np.testing.assert_array_equal(ca.goal_distance(np.asfortranarray(PASSABLE_3x5), (0, 0)),
                                  ca.goal_distance(PASSABLE_3x5, (0, 0)))


# --------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------
GD = [ca.goal_distance, ca.goal_distance_reference]


@pytest.mark.parametrize("fn", GD)
@pytest.mark.parametrize("goal, message", [((5, 0), "outside"), ((0, 3), "outside"), ((-1, 0), "outside"),
                                           ((1, 1), "not passable"), ((0.5, 0), "two integers"),
                                           ((1, 2, 3), "two integers"), (None, "two integers")])
def test_goal_errors(fn, goal, message):
    with pytest.raises(InputError, match=message):
        fn(PASSABLE_3x5, goal)


@pytest.mark.parametrize("fn", GD)
@pytest.mark.parametrize("array", [np.ones(5, bool), np.ones((2, 2, 2), bool), np.ones((0, 3), bool),
                                   np.full((2, 2), 2), np.array([["a", "b"]])])
def test_wrong_arrays(fn, array):
    with pytest.raises(InputError, match="passable"):
        fn(array, (0, 0))


@pytest.mark.parametrize("fn", GD)
def test_unknown_neighbourhood(fn):
    with pytest.raises(InputError, match="neighbourhood"):
        fn(PASSABLE_3x5, (0, 0), neighbourhood="hexagonal")


@pytest.mark.parametrize("fn", [ca.distance_to_free, ca.distance_to_free_reference])
def test_distance_to_free_errors(fn):
    with pytest.raises(InputError, match="shape"):
        fn(np.ones((2, 3), bool), np.zeros((3, 2), bool))
    with pytest.raises(InputError, match="neighbourhood"):
        fn(np.ones((2, 3), bool), np.zeros((2, 3), bool), neighbourhood="queen")
    with pytest.raises(InputError, match="region"):
        fn(np.ones(3, bool), np.zeros(3, bool))


@pytest.mark.parametrize("fn", [ca.enlarge, ca.enlarge_reference])
def test_enlarge_errors(fn):
    obs = np.zeros((3, 3), bool)
    obs[1, 1] = True
    for steps in (-1, 1.5, True, ca.MAX_ENLARGE_STEPS + 1):
        with pytest.raises(InputError, match="steps"):
            fn(obs, steps)
    with pytest.raises(InputError, match="real obstacle"):
        fn(obs, 1, keep=[(1, 1)])
    with pytest.raises(InputError, match="outside"):
        fn(obs, 1, keep=[(3, 0)])
    with pytest.raises(InputError, match="single cell"):
        fn(obs, 1, keep=(0, 0))
    with pytest.raises(InputError, match="obstacles"):
        fn(np.zeros((0, 0), bool))


@pytest.mark.parametrize("fn", [ca.obstacle_proximity, ca.obstacle_proximity_reference])
def test_unknown_metric(fn):
    with pytest.raises(InputError, match="metric"):
        fn(np.zeros((2, 2), bool), metric="euclid")
