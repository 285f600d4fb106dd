"""UMBMark figure in the style of Borenstein & Feng: end-point errors of the cw and ccw runs.

One panel per test (before calibration, after each correction pass): the error ``ε = true −
odometry`` of each run's end point, x against y in millimetres, clockwise runs as circles,
counter-clockwise as squares, each direction's centre of gravity as a large cross with a circle of
radius ``E_max,syst`` around the origin. Drawn with matplotlib's object API (works headless, Agg).
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from canav.errors import InputError

__all__ = ["umbmark_figure", "draw_square_test"]

CW_COLOUR = "#1f77b4"
CCW_COLOUR = "#d62728"


def draw_square_test(ax, test, title: str = "") -> None:
    """Draw one :class:`canav.calibration.SquareTest` on ``ax`` (errors in mm)."""
    e_cw = test.errors("cw") * 1000.0
    e_ccw = test.errors("ccw") * 1000.0
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvline(0, color="0.6", lw=0.6)
    ax.scatter(e_cw[:, 0], e_cw[:, 1], marker="o", s=28, facecolors="none", edgecolors=CW_COLOUR,
               label="cw runs")
    ax.scatter(e_ccw[:, 0], e_ccw[:, 1], marker="s", s=28, facecolors="none", edgecolors=CCW_COLOUR,
               label="ccw runs")
    cg_cw = np.array(test.cg_cw) * 1000.0
    cg_ccw = np.array(test.cg_ccw) * 1000.0
    ax.plot(*cg_cw, marker="X", ms=11, color=CW_COLOUR, mec="k", mew=0.6, ls="none", label="c.g. cw")
    ax.plot(*cg_ccw, marker="X", ms=11, color=CCW_COLOUR, mec="k", mew=0.6, ls="none", label="c.g. ccw")
    r = test.e_max_syst * 1000.0
    if r > 0:
        ax.add_patch(Circle((0, 0), r, fill=False, ls="--", lw=0.8, color="0.3"))
    pts = np.vstack([e_cw, e_ccw, cg_cw, cg_ccw, [[0.0, 0.0]]])
    half = max(float(np.abs(pts).max()), r, 1e-3) * 1.15
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xlabel("x error (mm)")
    ax.set_ylabel("y error (mm)")
    ax.set_title(f"{title}\nE_max,syst = {r:.3g} mm" if title else f"E_max,syst = {r:.3g} mm", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)


def umbmark_figure(result, *, title: str | None = None) -> Figure:
    """Figure of a :class:`canav.calibration.UMBMarkResult` (or a sequence of SquareTests).

    Parameters
    ----------
    result : UMBMarkResult or sequence of SquareTest
        The tests to draw, one panel each (before, then after each pass).
    title : str, optional
        Figure title; default names the robot and the improvement.

    Returns
    -------
    matplotlib.figure.Figure
    """
    tests = getattr(result, "tests", result)
    try:
        tests = list(tests)
    except TypeError:
        raise InputError(f"umbmark_figure: expected a UMBMarkResult or SquareTests, got {type(result).__name__}") from None
    if not tests:
        raise InputError("umbmark_figure: nothing to draw (no tests)")
    n = len(tests)
    fig = Figure(figsize=(4.2 * n, 4.6), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)[0]
    for k, (ax, t) in enumerate(zip(axes, tests)):
        name = "before calibration" if k == 0 else ("after calibration" if n == 2 else f"after pass {k}")
        draw_square_test(ax, t, name)
    axes[0].legend(loc="best", fontsize=8)
    if title is None and hasattr(result, "improvement"):
        title = (f"UMBMark, {result.robot}: L = {result.side:g} m, {result.runs}+{result.runs} runs, "
                 f"slip {result.slip:g} — E_max,syst {result.e_max_before_m * 1000:.3g} → "
                 f"{result.e_max_after_m * 1000:.3g} mm ({result.improvement:.3g}×)")
    if title:
        fig.suptitle(title, fontsize=11)
    return fig
