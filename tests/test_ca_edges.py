"""The fast automata at the edges of their implementation: the enlargement beyond the separable
dilations (the chamfer sweep, k > 16) and grids one or two cells wide, against the plain CA rule
(:mod:`canav.ca.reference`) and literal values worked out by hand."""
from __future__ import annotations

import numpy as np
import pytest

from canav.ca import fast, reference


def strip(n: int, obstacle_at: int = 0) -> np.ndarray:
    obs = np.zeros((1, n), bool)
    obs[0, obstacle_at] = True
    return obs


@pytest.mark.parametrize("k", [16, 17, 20])
def test_enlarge_of_a_long_strip_saturates_at_zero(k):
    # obstacle value max(k + 1 - c, 0), c the distance to the obstacle in column 0
    got = fast.enlarge(strip(45), k)
    want = np.maximum(k + 1 - np.arange(45), 0)
    assert got.tolist() == [want.tolist()]
    assert got.min() == 0


@pytest.mark.parametrize("k", [17, 19, 25])
def test_enlarge_by_the_chamfer_sweep_equals_the_rule(k):
    rng = np.random.default_rng(k)
    obs = rng.random((40, 37)) < 0.01
    obs[5, 5] = True
    np.testing.assert_array_equal(fast.enlarge(obs, k), reference.enlarge_reference(obs, k))


@pytest.mark.parametrize("shape", [(1, 1), (1, 2), (2, 1), (2, 2), (3, 2), (2, 3), (5, 1), (1, 5)])
def test_narrow_grids_equal_the_rule(shape):
    rng = np.random.default_rng(sum(shape))
    for trial in range(6):
        obs = rng.random(shape) < 0.3
        for k in (1, 2, 3, 17):
            np.testing.assert_array_equal(fast.enlarge(obs, k), reference.enlarge_reference(obs, k))
        for metric in ("chebyshev", "manhattan"):
            np.testing.assert_array_equal(fast.obstacle_proximity(obs, metric=metric),
                                          reference.obstacle_proximity_reference(obs, metric=metric))


def test_enlarge_of_a_two_column_grid_literal():
    obs = np.array([[0, 0], [0, 1], [0, 0], [0, 0]], bool)
    # k = 2: the obstacle 3, its Moore ring 2, the next ring 1
    assert fast.enlarge(obs, 2).tolist() == [[2, 2], [2, 3], [2, 2], [1, 1]]
    assert fast.enlarge(obs.T, 2).tolist() == [[2, 2, 2, 1], [2, 3, 2, 1]]
