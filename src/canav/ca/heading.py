"""Heading-augmented goal distance: 8 layers, a cost per 45° turn (SPEC §4.5 extension).

The source paper's stated future work, after Marchese (2002): on-the-spot rotations cause most of
the odometry error, so a planner that minimises them should drift less. The automaton has one layer
per heading: ``D[k, iy, ix]`` is the cost to reach the goal from cell ``(ix, iy)`` for a robot
that faces heading ``k`` there. A move in direction ``m`` costs ``1`` (unit cost, as the plain goal
distance) plus ``turn_cost`` per 45° of rotation from ``k`` to ``m`` (the shorter way, 0..4 steps)
and leaves the robot facing ``m``. The goal has cost 0 in every layer.

Synchronous rule (:func:`heading_distance_reference`)::

    D[k, c] <- min(D[k, c], min over moves m of  D[m, c + step(m)] + 1 + turn_cost * turns(k, m))

over passable cells ``c`` whose neighbour ``c + step(m)`` exists, run until no value changes. Its
fixed point is the shortest-path cost over the (cell, heading) graph, which :func:`heading_distance`
computes directly by Dijkstra's algorithm backwards from the goal states (compiled). With
``turn_cost = 0`` every layer equals the plain goal distance.

References
----------
- Marchese, F. M. (2002). A directional diffusion algorithm on cellular automata for robot path
  planning. *Future Generation Computer Systems* 18(7), 983–994.
"""
from __future__ import annotations

import heapq

import numpy as np
from numba import njit

from canav.ca.reference import check_grid, check_goal, check_neighbourhood
from canav.errors import InputError
from canav.grid import HEADING_STEPS

__all__ = ["heading_distance", "heading_distance_reference", "turns_between"]

#: move directions allowed by each neighbourhood
MOVES = {"moore": tuple(range(8)), "von_neumann": (0, 2, 4, 6)}
_INF = np.int64(2**40)


def turns_between(k: int, m: int) -> int:
    """45° steps of the shorter rotation from heading ``k`` to ``m`` (0..4).

    Examples
    --------
    >>> turns_between(0, 7), turns_between(1, 5), turns_between(6, 0)
    (1, 4, 2)
    """
    d = abs(int(k) - int(m)) % 8
    return min(d, 8 - d)


def _check_turn_cost(turn_cost) -> int:
    if isinstance(turn_cost, bool) or not isinstance(turn_cost, (int, np.integer)) or turn_cost < 0:
        raise InputError(f"turn_cost: expected a whole number >= 0, got {turn_cost!r}")
    return int(turn_cost)


def heading_distance_reference(passable, goal, *, turn_cost: int = 1, neighbourhood: str = "moore",
                               return_steps: bool = False):
    """The 8-layer synchronous CA of the module docstring (readable, slow).

    Returns
    -------
    int64 array (8, ny, nx)
        ``D[k, iy, ix]``; -1 where the goal cannot be reached (non-passable cells included).
        With ``return_steps`` also the number of synchronous steps run (the last one changes nothing).

    Examples
    --------
    >>> free = np.ones((1, 3), bool)
    >>> heading_distance_reference(free, (2, 0))[[0, 4], 0].tolist()   # facing E, facing W
    [[2, 1, 0], [6, 5, 0]]
    """
    free = check_grid(passable, "passable")
    g = check_goal(free, goal)
    tc = _check_turn_cost(turn_cost)
    moves = MOVES[check_neighbourhood(neighbourhood)]
    ny, nx = free.shape
    d = np.full((8, ny, nx), _INF, dtype=np.int64)
    d[:, g.iy, g.ix] = 0
    steps = 0
    while True:
        steps += 1
        new = d.copy()
        for m in moves:
            dx, dy = HEADING_STEPS[m]
            # value of the neighbour in direction m, for every cell that has one
            ahead = np.full((ny, nx), _INF, dtype=np.int64)
            ys, yd = (slice(0, ny - dy), slice(dy, ny)) if dy >= 0 else (slice(-dy, ny), slice(0, ny + dy))
            xs, xd = (slice(0, nx - dx), slice(dx, nx)) if dx >= 0 else (slice(-dx, nx), slice(0, nx + dx))
            ahead[ys, xs] = d[m][yd, xd]
            for k in range(8):
                cand = np.where(ahead < _INF, ahead + 1 + tc * turns_between(k, m), _INF)
                new[k] = np.where(free, np.minimum(new[k], cand), _INF)
        new[:, g.iy, g.ix] = 0
        if np.array_equal(new, d):
            break
        d = new
    d[d >= _INF] = -1
    return (d, steps) if return_steps else d


@njit(cache=True)
def _dijkstra(free, gx, gy, tc, moves, steps_x, steps_y, out):  # pragma: no cover - compiled
    ny, nx = free.shape
    n = ny * nx
    done = np.zeros(8 * n, dtype=np.uint8)
    heap = [(np.int64(0), np.int64(0))]
    heap.pop()
    g = gy * nx + gx
    for k in range(8):
        out[k, gy, gx] = 0
        heap.append((np.int64(0), np.int64(k * n + g)))
    heapq.heapify(heap)
    while len(heap) > 0:
        dist, s = heapq.heappop(heap)
        if done[s]:
            continue
        done[s] = 1
        m = s // n
        c = s - m * n
        cy = c // nx
        cx = c - cy * nx
        # states (k, c - step(m)) reach (m, c) with one move in direction m
        is_move = False
        for j in range(moves.size):
            if moves[j] == m:
                is_move = True
        if not is_move:
            continue
        px = cx - steps_x[m]
        py = cy - steps_y[m]
        if px < 0 or px >= nx or py < 0 or py >= ny or not free[py, px]:
            continue
        p = py * nx + px
        for k in range(8):
            t = abs(k - m) % 8
            if 8 - t < t:
                t = 8 - t
            nd = dist + 1 + tc * t
            cur = out[k, py, px]
            if cur < 0 or nd < cur:
                out[k, py, px] = nd
                heapq.heappush(heap, (nd, np.int64(k * n + p)))


def heading_distance(passable, goal, *, turn_cost: int = 1, neighbourhood: str = "moore") -> np.ndarray:
    """``D[k, iy, ix]`` of the module docstring, by Dijkstra's algorithm (compiled).

    Returns exactly the array of :func:`heading_distance_reference`.

    Parameters
    ----------
    passable : bool array (ny, nx)
    goal : Cell or (ix, iy)
        Must be passable.
    turn_cost : int
        Cost of one 45° rotation, in moves (0: every layer is the plain goal distance).
    neighbourhood : {"moore", "von_neumann"}
        Move directions (the robot may still face any of the 8 headings at the start).

    Examples
    --------
    >>> free = np.ones((2, 3), bool)
    >>> heading_distance(free, (2, 1), turn_cost=2)[0].tolist()    # facing east
    [[4, 3, 5], [2, 1, 0]]
    """
    free = check_grid(passable, "passable")
    g = check_goal(free, goal)
    tc = _check_turn_cost(turn_cost)
    moves = np.array(MOVES[check_neighbourhood(neighbourhood)], dtype=np.int64)
    sx = np.array([s[0] for s in HEADING_STEPS], dtype=np.int64)
    sy = np.array([s[1] for s in HEADING_STEPS], dtype=np.int64)
    out = np.full((8,) + free.shape, -1, dtype=np.int64)
    _dijkstra(np.ascontiguousarray(free), g.ix, g.iy, tc, moves, sx, sy, out)
    return out
