"""Navigation metrics on hand-made trajectories (binary-exact coordinates) and one pinned run."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from canav.grid import GridMap
from canav.navigation import metrics as M
from canav.navigation.loop import run

CELL = 0.125                      # binary exact, so the threshold points below are exact too
TOL = 1 / 32


def centre_grid():
    """3 x 3 cells of 0.125 m; the centre cell is the safety area, the corner (2, 2) an obstacle."""
    obs = np.zeros((3, 3), bool)
    obs[2, 2] = True
    region = np.zeros((3, 3), bool)
    region[1, 1] = True
    return GridMap(obs, cell_size=CELL), region


def test_rising_edges_counts_entries_only():
    f = np.array([1, 1, 0, 1, 0, 0, 1], bool)
    assert M.rising_edges(f) == 3
    assert M.rising_edges(f, initial=True) == 2          # already inside before the first sample
    assert M.rising_edges(np.array([], bool), initial=False) == 0


@pytest.mark.parametrize("x, expected", [
    (0.15625, True),                 # exactly TOL inside the left edge (0.125): counts
    (0.15625 - 2 ** -12, False),     # a hair less
    (0.21875 - 2 ** -12, True),      # a hair more than TOL from the right edge (0.25)
    (0.21875, False),                # exactly TOL from the right edge: the probe lands in the next cell
])
def test_safety_area_depth_threshold(x, expected):
    grid, region = centre_grid()
    got = M.in_safety_area(grid, region, np.array([x]), np.array([0.1875]), tol=TOL)
    assert got.tolist() == [expected]
    # the same along y
    got = M.in_safety_area(grid, region, np.array([0.1875]), np.array([x]), tol=TOL)
    assert got.tolist() == [expected]


def test_safety_area_default_depth_is_five_percent_of_a_cell():
    grid, region = centre_grid()
    depth = 0.05 * CELL
    x = np.array([CELL + depth * 1.01, CELL + depth * 0.99, 0.1875, 0.1875])
    y = np.array([0.1875, 0.1875, 0.1875, 0.5])   # last one outside the map
    assert M.in_safety_area(grid, region, x, y).tolist() == [True, False, True, False]
    assert M.in_region(grid, region, x, y).tolist() == [True, True, True, False]


def test_invasions_and_time_in_the_safety_area():
    grid, region = centre_grid()
    # out, in, in, out, in, out (0.008 s steps): 2 entries, 3 steps inside
    x = np.array([0.05, 0.19, 0.2, 0.05, 0.17, 0.3])
    y = np.full(6, 0.1875)
    assert M.safety_invasions(grid, region, x, y, 0.008, tol=TOL) == (2, pytest.approx(0.024))


def test_obstacle_distance_and_clearance_literal():
    grid, _ = centre_grid()
    # the obstacle square is [0.25, 0.375]^2; the border wall is the map edge
    x = np.array([0.125, 0.1875, 0.3, 0.0625])
    y = np.array([0.125, 0.3125, 0.3, 0.0625])
    no_wall = M.obstacle_distance(grid, x, y, wall=-1.0)
    assert no_wall == pytest.approx([0.125 * math.sqrt(2), 0.0625, 0.0, math.hypot(0.1875, 0.1875)])
    with_wall = M.obstacle_distance(grid, x, y, wall=0.0)
    assert with_wall == pytest.approx([0.125, 0.0625, 0.0, 0.0625])
    # 0.01 m outside the edge the wall is 0.01 farther
    assert M.obstacle_distance(grid, x[:1], y[:1], wall=0.01) == pytest.approx([0.135])
    assert M.min_clearance(grid, x[:2], y[:2], 0.035, wall=0.0) == pytest.approx(0.0625 - 0.035)
    assert M.min_clearance(grid, x[:2], y[:2], 0.035, wall=-1.0) == pytest.approx(0.0625 - 0.035)
    assert M.min_clearance(grid, x[:1], y[:1], 0.035, wall=-1.0) == pytest.approx(0.125 * math.sqrt(2) - 0.035)
    assert M.min_clearance(grid, x[2:3], y[2:3], 0.035) == 0.0
    assert math.isnan(M.min_clearance(grid, np.array([]), np.array([]), 0.035))


def test_run_events_tell_border_from_obstacle_collisions():
    grid, region = centre_grid()
    traj = SimpleNamespace(t=np.arange(5) * 0.5, x=np.array([0.06, 0.04, 0.06, 0.3, 0.06]),
                           y=np.array([0.06, 0.04, 0.06, 0.22, 0.19]),
                           contact=np.array([0, 1, 0, 1, 1], bool))
    inside = np.array([0, 0, 1, 0, 1], bool)
    ev = M.run_events(traj, inside, grid, wall=0.0)
    assert ev["collisions"] == [(0.5, 0.04, 0.04), (1.5, 0.3, 0.22)]
    assert ev["border_collisions"] == [(0.5, 0.04, 0.04)]       # 0.04 from the wall, 0.30 from the square
    assert ev["invasions"] == [(1.0, 0.06, 0.06), (2.0, 0.06, 0.19)]
    assert M.run_events(traj, inside, grid, wall=-1.0)["border_collisions"] == []


def test_pinned_seeded_run_on_the_paper_map():
    # Behring, the e-puck-webots geometry (D 40 mm, b 52 mm against the 41/53 mm datasheet it
    # believes), slip 0.1, seed 0, settings written out. Regression values (same seeds, same
    # numbers): three entries into the safety area, 218 control steps (1.744 s) inside.
    r = run("paper-9x18", model="behring", robot="epuck-webots", seed=0, enlarge=1,
            neighbourhood="moore", keep_heading=False, proximity="chebyshev", replan_every=0)
    m = r.metrics
    assert (m["outcome"], m["reached"], m["collisions"], m["replans"]) == ("arrived", True, 0, 0)
    assert m["invasions"] == 3
    assert m["time_in_safety_s"] == pytest.approx(218 * 0.008, abs=1e-12)
    assert m["time_s"] == pytest.approx(15249 * 0.008, abs=1e-9)
    assert m["final_error_m"] == pytest.approx(0.030694699235524404, rel=1e-9)
    assert m["min_clearance_m"] == pytest.approx(0.025073615177782747, rel=1e-9)
    # recomputed from the recorded trajectory with the documented rule
    inside = M.in_safety_area(r.scenario.grid, r.plan.fields["enlarged"], r.trajectory.x,
                              r.trajectory.y)
    assert M.rising_edges(inside) == 3 and int(inside.sum()) == 218


# --- literal cases for each rule of the module (closing the mutation-testing survivors) -------

def shifted_grid(obstacles=None, shape=(2, 3)):
    """``shape`` (ny, nx) cells of 0.125 m with the lower-left corner at (-0.5, 0.25)."""
    obs = np.zeros(shape, bool) if obstacles is None else obstacles
    return GridMap(obs, cell_size=CELL, origin=(-0.5, 0.25))


def test_options_are_keyword_only():
    grid, region = centre_grid()
    x = y = np.array([0.1875])
    with pytest.raises(TypeError):
        M.rising_edges(np.array([True]), True)
    with pytest.raises(TypeError):
        M.in_region(grid, region, x, y, TOL)
    with pytest.raises(TypeError):
        M.in_safety_area(grid, region, x, y, TOL)
    with pytest.raises(TypeError):
        M.obstacle_distance(grid, x, y, 0.0)
    with pytest.raises(TypeError):
        M.min_clearance(grid, x, y, 0.035, 0.0)


def test_rising_edges_of_a_single_sample():
    assert M.rising_edges(np.array([True])) == 1
    assert M.rising_edges(np.array([False])) == 0
    assert M.rising_edges(np.array([True]), initial=True) == 0


def test_cells_of_points_at_the_grid_edges():
    grid = shifted_grid()                       # x in [-0.5, -0.125], y in [0.25, 0.5]
    h = 2 ** -6
    x = np.array([-0.5, -0.5 - h, -0.125, -0.125 - h, -0.3125, -0.3125, -0.3125])
    y = np.array([0.25, 0.3125, 0.3125, 0.3125, 0.5, 0.5 - h, 0.25 - h])
    ix, iy, inside = M.cells_of_points(grid, x, y)
    assert ix.tolist() == [0, -1, 3, 2, 1, 1, 1]
    assert iy.tolist() == [0, 0, 0, 0, 2, 1, -1]
    assert inside.tolist() == [True, False, False, True, False, True, False]


def test_cells_of_points_divides_as_the_simulator_does():
    # 0.63 m is 9 cells of 0.07 m as typed: 0.63 / 0.07 rounds to 9.0, as in GridMap.world_to_cell
    # and the contact kernel (floor((x - ox) / cell)); the floor division 0.63 // 0.07 is 8.0
    grid = GridMap(np.zeros((10, 10), bool), cell_size=0.07)
    ix, iy, inside = M.cells_of_points(grid, np.array([0.63]), np.array([0.63]))
    assert (ix.tolist(), iy.tolist(), inside.tolist()) == ([9], [9], [True])
    assert tuple(grid.world_to_cell(0.63, 0.63)) == (9, 9)


# points 1/64 from each corner of the centre cell [0.125, 0.25]^2, closer than TOL (1/32)
CORNER_POINTS = {"lower-left": (0.140625, 0.140625), "upper-left": (0.140625, 0.234375),
                 "lower-right": (0.234375, 0.140625), "upper-right": (0.234375, 0.234375)}
CORNER_CELLS = {"lower-left": (0, 0), "upper-left": (2, 0), "lower-right": (0, 2), "upper-right": (2, 2)}


@pytest.mark.parametrize("missing", list(CORNER_CELLS))
def test_safety_depth_probes_every_diagonal(missing):
    # a 3 x 3 safety area less one corner cell: only the point next to that corner is too shallow
    grid, _ = centre_grid()
    region = np.ones((3, 3), bool)
    region[CORNER_CELLS[missing]] = False
    x, y = (np.array(v) for v in zip(*CORNER_POINTS.values()))
    got = M.in_region(grid, region, x, y, tol=TOL)
    assert got.tolist() == [name != missing for name in CORNER_POINTS]
    assert M.in_region(grid, np.ones((3, 3), bool), x, y, tol=TOL).tolist() == [True] * 4
    # no depth asked (zero or negative tolerance): plain membership of the point's own cell
    assert M.in_region(grid, region, x, y, tol=0.0).tolist() == [True] * 4
    assert M.in_region(grid, region, x, y, tol=-TOL).tolist() == [True] * 4


def test_clearance_window_is_three_cells_each_way():
    # one row of 9 cells, an obstacle in cell 4 (x in [1.0, 1.125]); points at the centres of
    # cells 0, 1, 7, 8: 3.5 cells away (outside the window: "at least 4 cells" = 0.5 m) or 2.5
    row = np.zeros((1, 9), bool)
    row[0, 4] = True
    grid = GridMap(row, cell_size=CELL, origin=(0.5, -0.25))
    x = np.array([0.5625, 0.6875, 1.4375, 1.5625])
    y = np.full(4, -0.1875)
    assert M.obstacle_distance(grid, x, y, wall=-1.0).tolist() == [0.5, 0.3125, 0.3125, 0.5]
    # the same along y (one column of 9 cells, the obstacle in y [0.25, 0.375])
    grid_t = GridMap(row.T, cell_size=CELL, origin=(0.5, -0.25))
    yt = np.array([-0.1875, -0.0625, 0.6875, 0.8125])
    xt = np.full(4, 0.5625)
    assert M.obstacle_distance(grid_t, xt, yt, wall=-1.0).tolist() == [0.5, 0.3125, 0.3125, 0.5]
    # the compiled clearance searches the same window and reports at most 4 cells
    r = 1 / 32
    assert M.min_clearance(grid, x[[0, 3]], y[[0, 3]], r, wall=-1.0) == 0.5 - r
    assert M.min_clearance(grid, x[1:2], y[1:2], r, wall=-1.0) == 0.3125 - r
    assert M.min_clearance(grid_t, xt[[0, 3]], yt[[0, 3]], r, wall=-1.0) == 0.5 - r
    assert M.min_clearance(grid_t, xt[1:2], yt[1:2], r, wall=-1.0) == 0.3125 - r


def test_obstacle_in_the_first_column_and_row():
    obs = np.zeros((3, 3), bool)
    obs[1, 0] = True                                 # square x [-0.5, -0.375], y [0.375, 0.5]
    grid = shifted_grid(obs, shape=(3, 3))
    # from the centre of cell (2, 1): 0.1875 to the square's right side
    assert M.obstacle_distance(grid, np.array([-0.1875]), np.array([0.4375]), wall=-1.0).tolist() == [0.1875]
    obs = np.zeros((3, 3), bool)
    obs[0, 1] = True                                 # square x [-0.375, -0.25], y [0.25, 0.375]
    grid = shifted_grid(obs, shape=(3, 3))
    assert M.obstacle_distance(grid, np.array([-0.3125]), np.array([0.5625]), wall=-1.0).tolist() == [0.1875]


def test_border_wall_distance_on_a_shifted_grid():
    grid = shifted_grid()                       # x in [-0.5, -0.125], y in [0.25, 0.5], no obstacles
    # 1/64 inside the left edge, 1/32 inside the right, 3/64 above the bottom, 1/16 below the top,
    # 1/64 outside the left edge
    x = np.array([-0.484375, -0.15625, -0.3125, -0.3125, -0.515625])
    y = np.array([0.375, 0.375, 0.296875, 0.4375, 0.375])
    assert M.obstacle_distance(grid, x, y, wall=0.0).tolist() == [0.015625, 0.03125, 0.046875, 0.0625, 0.0]
    assert M.obstacle_distance(grid, x, y, wall=1 / 32).tolist() == [0.046875, 0.0625, 0.078125, 0.09375,
                                                                      0.015625]
    # the compiled clearance, point by point (body radius 0)
    assert [M.min_clearance(grid, x[i:i + 1], y[i:i + 1], 0.0) for i in range(5)] == [
        0.015625, 0.03125, 0.046875, 0.0625, 0.0]


def test_run_events_on_the_first_sample_and_long_stays():
    grid, _ = centre_grid()
    traj = SimpleNamespace(t=np.arange(4) * 0.25, x=np.array([0.0625, 0.07, 0.0625, 0.0625]),
                           y=np.full(4, 0.1875), contact=np.array([1, 1, 0, 1], bool))
    inside = np.array([1, 1, 0, 1], bool)
    ev = M.run_events(traj, inside, grid, wall=0.0)
    assert ev["collisions"] == [(0.0, 0.0625, 0.1875), (0.75, 0.0625, 0.1875)]
    assert ev["invasions"] == [(0.0, 0.0625, 0.1875), (0.75, 0.0625, 0.1875)]
    assert ev["border_collisions"] == ev["collisions"]


def test_run_events_border_wall_far_outside_the_grid():
    # the wall stands 1 m outside the grid; the robot touches it 1/32 m from it, 0.97 m left of the
    # grid, where no obstacle square is within the search window (to the obstacles: >= 0.5 m)
    grid, _ = centre_grid()
    traj = SimpleNamespace(t=np.array([0.0]), x=np.array([-0.96875]), y=np.array([0.1875]),
                           contact=np.array([True]))
    ev = M.run_events(traj, np.array([False]), grid, wall=1.0)
    assert ev["border_collisions"] == [(0.0, -0.96875, 0.1875)]


def hand_run(final_x, outcome="done"):
    """run_metrics on a two-sample trajectory towards the goal cell (1, 1) of centre_grid."""
    grid, _ = centre_grid()
    traj = SimpleNamespace(x=np.array([0.0625, final_x]), y=np.array([0.1875, 0.1875]),
                           odom_x=np.array([0.0625, 0.3125 - 3 / 128]),
                           odom_y=np.array([0.1875, 0.1875 - 4 / 128]))
    robot = SimpleNamespace(motion=SimpleNamespace(control_dt=0.008),
                            true=SimpleNamespace(body_radius=1 / 32))
    ex = SimpleNamespace(collisions=2, distance_m=0.25, time_s=0.016)
    events = {"border_collisions": [(0.0, 0.0625, 0.1875)]}
    return M.run_metrics(grid, (1, 1), SimpleNamespace(length_m=0.25), traj, np.array([False, True]),
                         events, robot, outcome, 0, ex, wall=0.0)


def test_run_metrics_literal():
    # the final centre is exactly one cell (0.125 m) from the goal-cell centre (0.1875, 0.1875):
    # reached; the odometry believes (0.2890625, 0.15625): 3/128 and 4/128 off, 5/128 in all
    m = hand_run(0.3125)
    assert m == {"reached": True, "final_error_m": 0.125, "collisions": 2, "border_collisions": 1,
                 "invasions": 1, "time_in_safety_s": 0.008, "min_clearance_m": 0.03125,
                 "distance_m": 0.25, "planned_length_m": 0.25, "time_s": 0.016, "replans": 0,
                 "odometry_error_m": 0.0390625, "outcome": "arrived"}
    assert tuple(m) == M.METRIC_KEYS
    far = hand_run(0.3125 + 2 ** -12)
    assert (far["reached"], far["outcome"]) == (False, "off_goal")
    stuck = hand_run(0.3125, outcome="stuck")
    assert (stuck["reached"], stuck["outcome"]) == (False, "stuck")
