"""Compiled versions of the canav automata (numba), equal cell for cell to :mod:`canav.ca.reference`.

Why they give the same arrays as the synchronous rules:

- **Distance diffusions** (goal distance, distance to free space). With unit cost the synchronous
  CA sets, at step ``t``, exactly the cells whose shortest neighbourhood path from a source has
  ``t`` steps (a cell can only improve from a neighbour that improved at the step before). A
  breadth-first search from the same sources, over the same cells and the same neighbourhood,
  assigns the same shortest-path lengths. It visits every cell once instead of once per CA step,
  so the whole field costs O(cells) instead of O(cells x steps). The CA step count follows from
  the field: the last changing step is the largest finite distance ``D`` and the CA then runs one
  more step to see that nothing changes, so ``steps = D + 1``.
- **Growth layers** (enlargement, obstacle proximity). Layer ``s`` of Moore growth from the
  obstacles is the set of cells at Chebyshev distance ``s``; von Neumann growth gives Manhattan
  distance. Both distances are computed exactly by the two-pass (forward + backward raster)
  chamfer sweep with the 3x3 unit mask (Chebyshev) or the 4-neighbour mask (Manhattan)
  (Rosenfeld & Pfaltz 1966). The enlargement's obstacle value is then ``max(k + 1 - c, 0)`` for
  Chebyshev distance ``c``.

Output arrays and the BFS queue are allocated with numpy outside the compiled kernels (so their
memory is visible to ``tracemalloc``); the kernels are ``@njit(cache=True)``, so the compile cost
is paid once per machine, not per process.
"""
from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numba import njit

from canav.ca.reference import (
    ENLARGE_DTYPE,
    METRICS,
    check_goal,
    check_grid,
    check_keep,
    check_metric,
    check_neighbourhood,
    check_same_shape,
    check_steps,
    no_obstacle_sentinel,
)

__all__ = ["enlarge", "goal_distance", "distance_to_free", "obstacle_proximity"]


# --------------------------------------------------------------------------------------------
# breadth-first diffusion
# --------------------------------------------------------------------------------------------
@njit(cache=True)
def _bfs_kernel(passable, sources, moore, dist, queue):  # pragma: no cover - compiled
    """Multi-source BFS over a flattened (ny, nx) grid.

    ``passable`` (bool, flat): cells the wave may enter. ``sources`` (int flat indices): cells at
    distance 0. ``dist`` (int32, flat, output): -1 unreached. ``queue``: scratch, one slot per
    cell. ``moore``: 8 neighbours, else 4. Returns the largest distance assigned (0 if only
    sources, -1 if there are none).
    """
    ny, nx = dist.shape
    d = dist.ravel()
    p = passable.ravel()
    n = d.size
    # -1 = may be entered and not reached yet, -2 = never enterable: one load per neighbour test
    for i in range(n):
        d[i] = -1 if p[i] else -2
    tail = 0
    for j in range(sources.size):
        s = sources[j]
        if d[s] != 0:
            d[s] = 0
            queue[tail] = s
            tail += 1
    head = 0
    last = -1 if tail == 0 else 0
    while head < tail:
        c = queue[head]
        head += 1
        v = d[c] + 1
        iy = c // nx
        ix = c - iy * nx
        if 0 < iy < ny - 1 and 0 < ix < nx - 1:
            # interior cell: all neighbours exist
            nb = c - nx
            if d[nb] == -1:
                d[nb] = v
                queue[tail] = nb
                tail += 1
            nb = c + nx
            if d[nb] == -1:
                d[nb] = v
                queue[tail] = nb
                tail += 1
            nb = c - 1
            if d[nb] == -1:
                d[nb] = v
                queue[tail] = nb
                tail += 1
            nb = c + 1
            if d[nb] == -1:
                d[nb] = v
                queue[tail] = nb
                tail += 1
            if moore:
                nb = c - nx - 1
                if d[nb] == -1:
                    d[nb] = v
                    queue[tail] = nb
                    tail += 1
                nb = c - nx + 1
                if d[nb] == -1:
                    d[nb] = v
                    queue[tail] = nb
                    tail += 1
                nb = c + nx - 1
                if d[nb] == -1:
                    d[nb] = v
                    queue[tail] = nb
                    tail += 1
                nb = c + nx + 1
                if d[nb] == -1:
                    d[nb] = v
                    queue[tail] = nb
                    tail += 1
        else:
            # border cell: clip the neighbourhood to the grid
            for dy in range(-1, 2):
                y = iy + dy
                if y < 0 or y >= ny:
                    continue
                for dx in range(-1, 2):
                    if dx == 0 and dy == 0:
                        continue
                    if not moore and dx != 0 and dy != 0:
                        continue
                    x = ix + dx
                    if x < 0 or x >= nx:
                        continue
                    nb = y * nx + x
                    if d[nb] == -1:
                        d[nb] = v
                        queue[tail] = nb
                        tail += 1
        last = v - 1
    for i in range(n):
        if d[i] < -1:
            d[i] = -1
    return last


def _bfs(passable: np.ndarray, source_idx: np.ndarray, moore: bool) -> tuple[np.ndarray, int]:
    ny, nx = passable.shape
    index_dtype = np.int32 if ny * nx < 2**31 else np.int64
    dist = np.empty((ny, nx), dtype=np.int32)
    queue = np.empty(ny * nx, dtype=index_dtype)
    last = _bfs_kernel(passable, source_idx.astype(index_dtype, copy=False), moore, dist, queue)
    return dist, max(int(last), 0) + 1


def goal_distance(passable, goal, *, neighbourhood: str = "moore", return_steps: bool = False):
    """Goal distance (SPEC §3.2), unit cost, computed by breadth-first search.

    Returns exactly the array of :func:`canav.ca.reference.goal_distance_reference` (the
    synchronous CA run to convergence).

    Parameters
    ----------
    passable : bool array (ny, nx)
        Cells the wave may enter (free cells and the start; not obstacles nor enlarged cells).
    goal : Cell or (ix, iy)
        Must be inside the grid and passable, else :class:`~canav.errors.InputError`.
    neighbourhood : {"moore", "von_neumann"}
        8 neighbours (every step costs 1, diagonals included) or 4.
    return_steps : bool
        Also return the number of synchronous CA steps to convergence: the steps in which some cell
        changes (one per distance value 1..D, D the largest finite distance) plus the final step in
        which none does, i.e. ``D + 1`` (1 when only the goal is reachable). This is the count the
        reference CA reports from its actual iterations.

    Returns
    -------
    dist : int32 array (ny, nx)
        Steps from the goal; -1 where unreachable (non-passable cells included).
    steps : int
        Only with ``return_steps=True``.

    Examples
    --------
    >>> free = np.array([[1, 1, 1], [0, 0, 1], [1, 1, 1]], bool)
    >>> goal_distance(free, (0, 0), neighbourhood="von_neumann", return_steps=True)
    (array([[ 0,  1,  2],
           [-1, -1,  3],
           [ 6,  5,  4]], dtype=int32), 7)
    """
    free = check_grid(passable, "passable")
    g = check_goal(free, goal)
    moore = check_neighbourhood(neighbourhood) == "moore"
    src = np.array([g.iy * free.shape[1] + g.ix], dtype=np.int64)
    dist, steps = _bfs(free, src, moore)
    return (dist, steps) if return_steps else dist


def distance_to_free(region, sources, *, neighbourhood: str = "moore", return_steps: bool = False):
    """Distance to free space (SPEC §4.2, Oliveira's second CA), computed by multi-source BFS.

    Returns exactly the array of :func:`canav.ca.reference.distance_to_free_reference`.

    Parameters
    ----------
    region : bool array (ny, nx)
        Cells the diffusion may enter (enlarged cells and free cells the goal wave never reached).
    sources : bool array (ny, nx)
        Cells with value 0 (the cells with a finite goal distance). May be empty.
    neighbourhood : {"moore", "von_neumann"}
    return_steps : bool
        Also return the synchronous CA step count ``max(dist) + 1`` (changing steps plus the final
        unchanged one; 1 when nothing spreads or there is no source).

    Returns
    -------
    int32 array (ny, nx)
        0 on sources, steps to the nearest source for reached region cells, -1 elsewhere.

    Examples
    --------
    >>> distance_to_free(np.array([[0, 1, 1, 0]], bool), np.array([[1, 0, 0, 0]], bool))
    array([[ 0,  1,  2, -1]], dtype=int32)
    """
    reg = check_grid(region, "region")
    src = check_grid(sources, "sources")
    check_same_shape(reg, src, "region", "sources")
    moore = check_neighbourhood(neighbourhood) == "moore"
    dist, steps = _bfs(reg, np.flatnonzero(src), moore)
    return (dist, steps) if return_steps else dist


# --------------------------------------------------------------------------------------------
# two-pass chamfer sweeps
# --------------------------------------------------------------------------------------------
@njit(cache=True)
def _chamfer_kernel(obstacles, moore, cap, out):  # pragma: no cover - compiled
    """Exact Chebyshev (``moore``) or Manhattan distance to the nearest True of ``obstacles``,
    saturated at ``cap``, written into ``out`` (any integer dtype able to hold ``cap``).

    Cells outside the grid are neither obstacles nor paths: the masks are clipped at the border.
    """
    ny, nx = obstacles.shape
    # forward raster: neighbours above and to the left
    for iy in range(ny):
        for ix in range(nx):
            if obstacles[iy, ix]:
                out[iy, ix] = 0
                continue
            m = cap
            if ix > 0 and out[iy, ix - 1] + 1 < m:
                m = out[iy, ix - 1] + 1
            if iy > 0:
                if out[iy - 1, ix] + 1 < m:
                    m = out[iy - 1, ix] + 1
                if moore:
                    if ix > 0 and out[iy - 1, ix - 1] + 1 < m:
                        m = out[iy - 1, ix - 1] + 1
                    if ix < nx - 1 and out[iy - 1, ix + 1] + 1 < m:
                        m = out[iy - 1, ix + 1] + 1
            out[iy, ix] = m
    # backward raster: neighbours below and to the right
    for iy in range(ny - 1, -1, -1):
        for ix in range(nx - 1, -1, -1):
            m = out[iy, ix]
            if m == 0:
                continue
            if ix < nx - 1 and out[iy, ix + 1] + 1 < m:
                m = out[iy, ix + 1] + 1
            if iy < ny - 1:
                if out[iy + 1, ix] + 1 < m:
                    m = out[iy + 1, ix] + 1
                if moore:
                    if ix < nx - 1 and out[iy + 1, ix + 1] + 1 < m:
                        m = out[iy + 1, ix + 1] + 1
                    if ix > 0 and out[iy + 1, ix - 1] + 1 < m:
                        m = out[iy + 1, ix - 1] + 1
            out[iy, ix] = m


@njit(cache=True)
def _enlarge_kernel(obstacles, n, out):  # pragma: no cover - compiled
    """Obstacle value ``max(n - c, 0)``, ``c`` the Chebyshev distance to an obstacle (saturated)."""
    _chamfer_kernel(obstacles, True, n, out)
    ny, nx = out.shape
    for iy in range(ny):
        for ix in range(nx):
            out[iy, ix] = n - out[iy, ix]


@njit(cache=True)
def _hdilate_row(src, iy, hrow):  # pragma: no cover - compiled
    """``hrow`` = row ``iy`` of ``src`` dilated by 1 along x (clipped at the border)."""
    nx = src.shape[1]
    if nx == 1:
        hrow[0] = src[iy, 0]
        return
    hrow[0] = src[iy, 0] | src[iy, 1]
    for ix in range(1, nx - 1):
        hrow[ix] = src[iy, ix - 1] | src[iy, ix] | src[iy, ix + 1]
    hrow[nx - 1] = src[iy, nx - 2] | src[iy, nx - 1]


@njit(cache=True)
def _dilate_step(src, dst, write_dst, first, hbuf, out):  # pragma: no cover - compiled
    """One Moore growth step: D = ``src`` dilated by the 3x3 block (clipped at the border).

    ``out += D`` (``out = src + D`` when ``first``); D is stored in ``dst`` only if ``write_dst``.
    Separable (a horizontal then a vertical 3-max), using a ring of three horizontally dilated
    rows in ``hbuf`` (3, nx), so no full-size scratch image is needed; the inner loops are
    branch-free uint8 code the compiler vectorises.
    """
    ny, nx = src.shape
    _hdilate_row(src, 0, hbuf[0])
    for iy in range(ny):
        if iy + 1 < ny:
            _hdilate_row(src, iy + 1, hbuf[(iy + 1) % 3])
        here = hbuf[iy % 3]
        above = hbuf[(iy + 1) % 3] if iy + 1 < ny else here
        below = hbuf[(iy - 1) % 3] if iy > 0 else here
        for ix in range(nx):
            v = below[ix] | here[ix] | above[ix]
            if first:
                out[iy, ix] = src[iy, ix] + v
            else:
                out[iy, ix] += v
            if write_dst:
                dst[iy, ix] = v


@njit(cache=True)
def _enlarge_dilate_kernel(obstacles, k, out, hbuf, buf_a, buf_b):  # pragma: no cover - compiled
    """Obstacle value as the sum of the ``k + 1`` dilations D_0 = obstacles, D_s = dilate(D_{s-1}).

    A cell at Chebyshev distance ``c <= k`` is in D_c .. D_k, i.e. in ``k + 1 - c`` of them.
    """
    ny, nx = obstacles.shape
    if k == 0:
        for iy in range(ny):
            for ix in range(nx):
                out[iy, ix] = obstacles[iy, ix]
        return
    # the first step reads the (possibly read-only) obstacles; the next ones ping-pong between
    # the two writable buffers (kept apart so numba never unifies a read-only and a writable type)
    _dilate_step(obstacles, buf_a, k > 1, True, hbuf, out)
    src = buf_a
    dst = buf_b
    for s in range(1, k):
        _dilate_step(src, dst, s + 1 < k, False, hbuf, out)
        src, dst = dst, src


#: Up to this many growth steps ``enlarge`` sums separable dilations (O(k) vectorised passes);
#: beyond it the two-pass chamfer sweep (O(1) passes, branchy) is faster.
_DILATE_MAX_STEPS = 16


def enlarge(obstacles, steps: int = 1, *, keep: Iterable | None = None) -> np.ndarray:
    """Obstacle enlargement (SPEC §2, §3.1): the obstacle value after ``steps`` Moore growth steps.

    Returns exactly the array of :func:`canav.ca.reference.enlarge_reference`. A free cell is
    enlarged at growth step ``s`` iff its Chebyshev distance (in cells, inside the grid) to the
    nearest real obstacle is ``s``.

    Parameters
    ----------
    obstacles : bool array (ny, nx)
        Real obstacles.
    steps : int
        Number of growth steps ``k`` (default 1; 0 marks only the real obstacles; at most 32766).
    keep : iterable of cells, optional
        Cells never enlarged (start and goal). Rule: the layers are grown ignoring ``keep`` and
        the kept cells are then reset to 0, so growth passes through a kept cell as if it had been
        enlarged. A kept cell on a real obstacle or outside the grid is an
        :class:`~canav.errors.InputError`.

    Returns
    -------
    int16 array (ny, nx)
        0 free, ``n = steps + 1`` on real obstacles, ``n - s`` for a cell enlarged at step ``s``
        (larger = nearer). ``enlarged = (value > 0) & ~obstacles``.

    Examples
    --------
    >>> obs = np.zeros((3, 5), bool); obs[1, 0] = True
    >>> enlarge(obs, 2, keep=[(1, 1)])
    array([[2, 2, 1, 0, 0],
           [3, 0, 1, 0, 0],
           [2, 2, 1, 0, 0]], dtype=int16)
    """
    obs = check_grid(obstacles, "obstacles")
    k = check_steps(steps)
    kept = check_keep(keep, obs)
    out = np.empty(obs.shape, dtype=ENLARGE_DTYPE)
    if k <= _DILATE_MAX_STEPS:
        o8 = obs.view(np.uint8)  # may be read-only (GridMap.obstacles): the kernel only reads it
        hbuf = np.empty((3, obs.shape[1]), np.uint8)
        # intermediate dilations, needed only for k >= 2 (resp. 3); else 1x1 placeholders
        buf_a = np.empty(obs.shape if k >= 2 else (1, 1), np.uint8)
        buf_b = np.empty(obs.shape if k >= 3 else (1, 1), np.uint8)
        _enlarge_dilate_kernel(o8, k, out, hbuf, buf_a, buf_b)
    else:
        _enlarge_kernel(obs, ENLARGE_DTYPE(k + 1), out)
    for c in kept:
        out[c.iy, c.ix] = 0
    return out


def obstacle_proximity(obstacles, *, metric: str = "chebyshev") -> np.ndarray:
    """Distance in cells to the nearest real obstacle (SPEC §4.3), by a two-pass chamfer sweep.

    Returns exactly the array of :func:`canav.ca.reference.obstacle_proximity_reference`.

    Parameters
    ----------
    obstacles : bool array (ny, nx)
    metric : {"chebyshev", "manhattan"}
        Chebyshev = Moore growth layers (the enlargement's layers); Manhattan = von Neumann growth
        (the offset measure of the group's code). The grid border is **not** an obstacle here.

    Returns
    -------
    int32 array (ny, nx)
        0 on obstacles; on a map with no obstacle every cell holds the sentinel ``nx + ny``
        (larger than any distance possible on the grid).

    Examples
    --------
    >>> obstacle_proximity(np.array([[1, 0, 0], [0, 0, 0]], bool))
    array([[0, 1, 2],
           [1, 1, 2]], dtype=int32)
    """
    obs = check_grid(obstacles, "obstacles")
    moore = METRICS[check_metric(metric)] == "moore"
    if not obs.any():
        return np.full(obs.shape, no_obstacle_sentinel(obs.shape), dtype=np.int32)
    out = np.empty(obs.shape, dtype=np.int32)
    _chamfer_kernel(obs, moore, np.int32(no_obstacle_sentinel(obs.shape)), out)
    return out

