"""Figures of a team run: every robot in its own colour, its true trail solid, its odometry ghost
dashed, start (circle) and goal (square) marked; and an animated GIF of the same.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.patches import Circle

from canav.io import atomic_path
from canav.viz.animation import frame_indices, frame_label
from canav.viz.grid_figure import draw_grid, new_figure

__all__ = ["team_figure", "save_team_animation", "robot_colour"]

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
            "tab:olive", "tab:cyan", "tab:gray")


def robot_colour(k: int) -> str:
    """Colour of robot ``k`` (0-based)."""
    return _COLOURS[k % len(_COLOURS)]


def _draw_base(ax, result):
    draw_grid(ax, result.grid, enlarged=result.planners[0].fields["enlarged"] if result.planners else None)
    for k, m in enumerate(result.scenario.robots):
        c = robot_colour(k)
        sx, sy = result.grid.cell_center(m.start)
        gx, gy = result.grid.cell_center(m.goal)
        ax.plot([sx], [sy], marker="o", color=c, markersize=7, markeredgecolor="black", zorder=5)
        ax.plot([gx], [gy], marker="s", color=c, markersize=8, markeredgecolor="black", zorder=5)
        ax.text(sx, sy, str(k + 1), fontsize=6, ha="center", va="center", zorder=6)


def team_figure(result, *, title: str | None = None):
    """A figure of a :class:`canav.navigation.team.TeamResult`."""
    fig, ax = new_figure(result.grid)
    _draw_base(ax, result)
    for k, tr in enumerate(result.trajectories):
        c = robot_colour(k)
        ax.plot(tr.x, tr.y, color=c, linewidth=1.4, zorder=6, label=f"robot {k + 1}")
        ax.plot(tr.odom_x, tr.odom_y, color=c, linewidth=1.0, linestyle="--", alpha=0.7, zorder=6)
    for e in result.events:
        if "robot_collision_t_s" in e:
            i, j = (r - 1 for r in e["robots"])
            t = e["robot_collision_t_s"]
            tr = result.full_trajectories[i]
            n = min(int(np.searchsorted(tr.t, t)), len(tr.t) - 1)
            ax.plot([tr.x[n]], [tr.y[n]], marker="X", color="gold", markeredgecolor="black", markersize=9,
                    zorder=7)
    tm = result.metrics["team"]
    ax.set_title(title or (f"{tm['strategy']}: {tm['reached']}/{tm['team_size']} reached, makespan "
                           f"{tm['makespan_s']:.1f} s, {tm['robot_collisions']} robot–robot collisions, "
                           f"{tm['deadlocks']} deadlocks"), fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=min(8, len(result.trajectories)),
              fontsize=7, frameon=False)
    fig.tight_layout()
    return fig


def save_team_animation(result, path, *, fps: float = 10.0, speedup: float = 20.0, max_frames: int = 90,
                        title: str | None = None) -> Path:
    """An animated GIF of a team run: discs (true), dashed ghosts (odometry), trails."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    path = Path(path)
    trs = result.full_trajectories
    t = np.asarray(trs[0].t, float)
    frames = frame_indices(t, fps=fps, speedup=speedup, max_frames=max_frames)
    grid = result.grid
    ny, nx = grid.shape
    w = 7.0
    fig = Figure(figsize=(w, max(2.5, w * ny / nx + 0.7)), dpi=80)
    ax = fig.add_subplot(1, 1, 1)
    _draw_base(ax, result)
    artists = []
    for k, tr in enumerate(trs):
        c = robot_colour(k)
        r = float(result.robots[k].true.body_radius)
        trail, = ax.plot([], [], color=c, linewidth=1.2, zorder=6)
        ghost = Circle((tr.odom_x[0], tr.odom_y[0]), r, facecolor="none", edgecolor=c, linestyle="--", zorder=7)
        body = Circle((tr.x[0], tr.y[0]), r, facecolor=c, edgecolor="black", alpha=0.8, zorder=8)
        ax.add_patch(ghost)
        ax.add_patch(body)
        artists.append((tr, trail, ghost, body))
    label = frame_label(fig, ax, title)

    def update(i: int):
        out = []
        for tr, trail, ghost, body in artists:
            trail.set_data(tr.x[:i + 1], tr.y[:i + 1])
            ghost.center = (tr.odom_x[i], tr.odom_y[i])
            body.center = (tr.x[i], tr.y[i])
            out += [trail, ghost, body]
        label.set_text(f"t = {t[i]:6.1f} s   discs: true, dashed: odometry")
        return out + [label]

    anim = FuncAnimation(fig, update, frames=frames.tolist(), blit=False)
    with atomic_path(path, suffix=".gif") as tmp:
        anim.save(tmp, writer=PillowWriter(fps=fps))
    return path
