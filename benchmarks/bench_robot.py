"""Benchmark the robot simulator: compiled kernel vs the per-step Python rule, same run.

One run = the paper route (SPEC §9: 9 x 18 map of 7 cm cells, S at cell (1, 7) facing east; 27
moves, ~2.09 m, 11 heading changes) executed plan-once by the ``epuck-webots`` robot with slip
0.1, i.e. ~2 minutes of robot time. The route comes from the CA planner when it is importable,
else from the hand-written heading list below (the same route).

Usage::

    .venv/bin/python benchmarks/bench_robot.py [--runs 200] [--python-runs 3]
"""
from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from canav.robot import Drive, Pose, Rotate, World, execute, load_robot

MAP = """\
....#.............
.S..#.....#.......
....#.....#.......
....#.....#.......
....#.....#...#...
..........#...#...
..........#...#.G.
..............#...
..............#...
"""
CELL = 0.07
#: Behring route on MAP from S facing east by a plain enlarge + wave + descent (25 moves, 1.95 m,
#: 11 turns); used only if canav.planning cannot be imported or fails
FALLBACK_HEADINGS = [7, 6, 6, 6, 7, 0, 0, 0, 0, 7, 7, 0, 0, 1, 2, 2, 2, 2, 1, 0, 0, 7, 6, 6, 6]


def parse_map(text: str):
    rows = [r for r in text.splitlines() if r.strip()]
    ny, nx = len(rows), len(rows[0])
    obs = np.zeros((ny, nx), bool)
    start = goal = None
    for r, line in enumerate(rows):
        iy = ny - 1 - r
        for ix, ch in enumerate(line):
            obs[iy, ix] = ch == "#"
            if ch == "S":
                start = (ix, iy)
            elif ch == "G":
                goal = (ix, iy)
    return obs, start, goal


def route_headings(obs, start, goal) -> tuple[list[int], str]:
    try:
        from canav.grid import GridMap
        from canav.planning import plan
        p = plan(GridMap(obs, CELL), start=start, goal=goal, heading=0)
        return [int(k) for k in p.headings], "canav.planning (behring)"
    except Exception as exc:   # planner not available: the hand-written route
        return FALLBACK_HEADINGS, f"hand-written ({type(exc).__name__})"


def primitives_of(headings, cell=CELL, heading0=0):
    prims, cur = [], heading0
    for k in headings:
        d = (k - cur + 4) % 8 - 4
        if d:
            prims.append(Rotate(d * math.pi / 4))
        prims.append(Drive(cell * (math.sqrt(2) if k % 2 else 1.0)))
        cur = k
    return prims


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="fast runs to time")
    ap.add_argument("--python-runs", type=int, default=3, help="python baseline runs to time")
    ap.add_argument("--no-record", action="store_true", help="do not keep trajectories")
    a = ap.parse_args(argv)

    obs, start, goal = parse_map(MAP)
    world = World(obs, CELL)
    headings, source = route_headings(obs, start, goal)
    prims = primitives_of(headings)
    robot = load_robot("epuck-webots")
    x0, y0 = (start[0] + 0.5) * CELL, (start[1] + 0.5) * CELL
    pose = Pose(x0, y0, 0.0)
    rec = not a.no_record
    turns = sum(isinstance(p, Rotate) for p in prims)
    print(f"route: {len(headings)} moves, {turns} rotations, "
          f"{sum(abs(p.distance) for p in prims if isinstance(p, Drive)):.3f} m  [{source}]")

    t0 = time.perf_counter()
    from canav.robot.kernel import warm_up
    warm_up()
    print(f"compile / cache load: {time.perf_counter() - t0:.2f} s")

    ex = execute(robot, world, prims, pose, rng=0, record=rec)
    print(f"one run: outcome {ex.outcome}, robot time {ex.time_s:.1f} s, "
          f"{ex.state.steps} control steps, distance {ex.distance_m:.3f} m, collisions {ex.collisions}, "
          f"end error {math.hypot(ex.true_pose.x - (goal[0] + .5) * CELL, ex.true_pose.y - (goal[1] + .5) * CELL) * 100:.2f} cm")

    fast = []
    robot_time = []
    for s in range(a.runs):
        t = time.perf_counter()
        e = execute(robot, world, prims, pose, rng=s, record=rec)
        fast.append(time.perf_counter() - t)
        robot_time.append(e.time_s)
    py = []
    for s in range(a.python_runs):
        t = time.perf_counter()
        e2 = execute(robot, world, prims, pose, rng=s, record=rec, engine="python")
        py.append(time.perf_counter() - t)
        e1 = execute(robot, world, prims, pose, rng=s, record=rec)
        assert e1.true_pose == e2.true_pose and e1.odom_pose == e2.odom_pose, "fast != python"
    tf = statistics.median(fast)
    tp = statistics.median(py)
    rt = statistics.mean(robot_time)
    print(f"fast   : {tf * 1e3:8.3f} ms/run (median of {a.runs}; min {min(fast) * 1e3:.3f}), "
          f"real-time factor {rt / tf:,.0f}")
    print(f"python : {tp * 1e3:8.1f} ms/run (median of {a.python_runs}), real-time factor {rt / tp:,.0f}")
    print(f"ratio python/fast: {tp / tf:,.0f}x   (record={rec}; fast == python checked)")
    return {"fast_s": tf, "python_s": tp, "robot_time_s": rt, "ratio": tp / tf}


if __name__ == "__main__":
    main()
