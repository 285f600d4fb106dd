"""Animated GIF of one run: the robot disc and heading, its odometry ghost, the trail.

Frames are subsampled from the control-step trajectory to about ``fps`` frames per simulated
second divided by ``speedup`` (and at most ``max_frames``), drawn with matplotlib and written
with the Pillow writer, atomically (temp file + rename). Each collision is marked (a gold X
from the moment it happens, counted in the label); one last frame states the outcome (reached or
not, final error, collisions). The map legend counts the cells as the figures do.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from canav.io import atomic_path


def frame_indices(t: np.ndarray, *, fps: float = 10.0, speedup: float = 10.0,
                  max_frames: int = 120) -> np.ndarray:
    """Indices of the trajectory samples shown: evenly spaced in time, last sample included.

    Examples
    --------
    >>> frame_indices(np.linspace(0, 10, 1001), fps=10, speedup=10, max_frames=50).tolist()
    [0, 100, 200, 300, 400, 500, 600, 700, 800, 900, 1000]
    """
    t = np.asarray(t, float)
    if t.size == 0:
        return np.zeros(0, int)
    duration = float(t[-1] - t[0])
    n = int(min(max_frames, max(2, round(duration / speedup * fps) + 1)))
    targets = np.linspace(t[0], t[-1], n)
    idx = np.searchsorted(t, targets, side="left").clip(0, t.size - 1)
    return np.unique(idx)


#: the frame index that draws the final outcome frame
OUTCOME_FRAME = -1


def frame_label(fig, ax, title: str | None):
    """The per-frame text box of an animation (top left), after the title and the layout."""
    label = ax.text(0.01, 0.99, "", transform=ax.transAxes, va="top", ha="left", fontsize=8,
                    bbox={"facecolor": "white", "alpha": 0.7, "linewidth": 0}, zorder=10)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return label


def animation_figure(result, *, title: str | None = None, crop=None, dpi: float = 80):
    """The figure and an ``update(i)`` function drawing sample ``i`` of the trajectory of
    ``result`` (a :class:`canav.navigation.RunResult`); ``update(OUTCOME_FRAME)`` draws the end
    state with the outcome."""
    from canav.viz.grid_figure import draw_grid, draw_path, place_legend, view_window

    grid, plan, tr = result.grid, result.plan, result.trajectory
    x, y, th = (np.asarray(v, float) for v in (tr.x, tr.y, tr.theta))
    ox, oy, oth = (np.asarray(v, float) for v in (tr.odom_x, tr.odom_y, tr.odom_theta))
    t = np.asarray(tr.t, float)
    contact = np.asarray(tr.contact, bool)
    x0, x1, y0, y1 = view_window(grid, crop)
    w = 7.0
    fig = Figure(figsize=(w, min(12.0, max(3.2, w * (y1 - y0) / (x1 - x0) + 1.4))), dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    handles: list = []
    draw_grid(ax, grid, enlarged=result.enlarged, start=plan.start, goal=plan.goal, crop=crop,
              legend_handles=handles)
    draw_path(ax, grid, plan.cells, linewidth=1.2, alpha=0.6)
    hits = np.array(result.events.get("collisions", []), float).reshape(-1, 3)
    marks, = ax.plot([], [], linestyle="none", marker="X", markersize=10, color="gold",
                     markeredgecolor="black", zorder=11)
    from matplotlib.lines import Line2D
    handles.append(Line2D([], [], linestyle="none", marker="X", markersize=9, color="gold",
                          markeredgecolor="black", label=f"collision ({len(hits)} in the run)"))
    place_legend(ax, handles, ncol=3)
    m = result.metrics
    outcome = (f"{'REACHED' if m['reached'] else 'NOT REACHED'} ({m['outcome']})\n"
               f"final error {100 * m['final_error_m']:.1f} cm, {m['collisions']} collisions, "
               f"{t[-1]:.0f} s")
    banner = ax.text(0.5, 0.5, "", transform=ax.transAxes, ha="center", va="center", fontsize=12,
                     bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "black"}, zorder=12)
    radius = float(result.robot.true.body_radius)
    trail, = ax.plot([], [], color="black", linewidth=1.2, zorder=6)
    otrail, = ax.plot([], [], color="tab:blue", linewidth=0.9, linestyle="--", zorder=6)
    ghost = Circle((ox[0], oy[0]), radius, facecolor="none", edgecolor="tab:blue",
                   linestyle="--", linewidth=1.0, zorder=7)
    body = Circle((x[0], y[0]), radius, facecolor="#ffd27f", edgecolor="black", alpha=0.9,
                  zorder=8)
    ax.add_patch(ghost)
    ax.add_patch(body)
    heading, = ax.plot([], [], color="black", linewidth=1.5, zorder=9)
    oheading, = ax.plot([], [], color="tab:blue", linewidth=1.0, zorder=9)
    label = frame_label(fig, ax, title)

    def update(i: int):
        final = i == OUTCOME_FRAME
        i = t.size - 1 if final else i
        banner.set_text(outcome if final else "")
        seen = hits[hits[:, 0] <= t[i]] if hits.size else hits
        marks.set_data(seen[:, 1], seen[:, 2])
        trail.set_data(x[:i + 1], y[:i + 1])
        otrail.set_data(ox[:i + 1], oy[:i + 1])
        body.center = (x[i], y[i])
        ghost.center = (ox[i], oy[i])
        body.set_facecolor("#ff7f7f" if contact[i] else "#ffd27f")
        heading.set_data([x[i], x[i] + radius * np.cos(th[i])], [y[i], y[i] + radius * np.sin(th[i])])
        oheading.set_data([ox[i], ox[i] + radius * np.cos(oth[i])],
                          [oy[i], oy[i] + radius * np.sin(oth[i])])
        label.set_text(f"t = {t[i]:6.1f} s   solid: true, dashed: odometry   collisions so far: {len(seen)}")
        return trail, otrail, body, ghost, heading, oheading, label, marks, banner

    return fig, update


#: how long the outcome frame stays on screen (s)
OUTCOME_HOLD_S = 2.5


def save_animation(result, path, *, fps: float = 10.0, speedup: float = 15.0,
                   max_frames: int = 90, title: str | None = None, crop=None, dpi: float = 80) -> Path:
    """Write an animated GIF of ``result`` (a ``RunResult``) to ``path``.

    ``speedup`` simulated seconds per second of animation (a two-minute run → about 8 s of GIF);
    the GIF has ``len(frame_indices(...)) + 1`` frames, the last one stating the outcome (shown
    for :data:`OUTCOME_HOLD_S`). Frames are rendered with Agg and written with Pillow.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    path = Path(path)
    frames = frame_indices(result.trajectory.t, fps=fps, speedup=speedup, max_frames=max_frames)
    fig, update = animation_figure(result, title=title, crop=crop, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    images = []
    for i in [*frames.tolist(), OUTCOME_FRAME]:
        update(i)
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3].copy()).quantize(colors=255, method=Image.Quantize.MEDIANCUT))
    durations = [int(round(1000 / fps))] * (len(images) - 1) + [int(OUTCOME_HOLD_S * 1000)]
    with atomic_path(path, suffix=".gif") as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=durations,
                       loop=0)
    return path
