"""The cellular automata of canav (SPEC §2–4): enlargement, goal distance, distance to free
space and obstacle proximity.

The heading-augmented goal distance (8 layers, a cost per 45° turn; SPEC §4.5 extension) is in
:mod:`canav.ca.heading`, its reference CA beside its compiled Dijkstra.

Each automaton comes twice: the plain synchronous rule in :mod:`canav.ca.reference`
(``*_reference``, readable, slow) and a compiled version in :mod:`canav.ca.fast` (the unsuffixed
names, numba BFS / two-pass sweeps) that returns exactly the same array; ``tests/test_ca.py``
proves the equality on random maps, mazes and hand-written examples.

Arrays are indexed ``a[iy, ix]``; cells are ``Cell(ix, iy)`` or ``(ix, iy)``. Distances are int32
with -1 for "not reached"; the obstacle value of :func:`enlarge` is int16.
"""
from canav.ca.fast import distance_to_free, enlarge, goal_distance, obstacle_proximity
from canav.ca.heading import heading_distance, heading_distance_reference
from canav.ca.reference import (
    ENLARGE_DTYPE,
    MAX_ENLARGE_STEPS,
    METRICS,
    NEIGHBOURHOODS,
    distance_to_free_reference,
    enlarge_reference,
    goal_distance_reference,
    no_obstacle_sentinel,
    obstacle_proximity_reference,
)

__all__ = [
    "enlarge",
    "enlarge_reference",
    "goal_distance",
    "goal_distance_reference",
    "distance_to_free",
    "distance_to_free_reference",
    "obstacle_proximity",
    "obstacle_proximity_reference",
    "heading_distance",
    "heading_distance_reference",
    "no_obstacle_sentinel",
    "NEIGHBOURHOODS",
    "METRICS",
    "ENLARGE_DTYPE",
    "MAX_ENLARGE_STEPS",
]
