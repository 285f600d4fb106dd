"""Dead reckoning from encoder steps with the believed (or calibrated) geometry (SPEC §5).

Midpoint integration of one control step with ``dl``, ``dr`` encoder steps (Borenstein & Feng
1996, eq. 1–6)::

    s_L = dl * pi D_L / N        s_R = dr * pi D_R / N
    ds  = (s_L + s_R) / 2        dth = (s_R - s_L) / b
    x  += ds cos(th + dth/2)     y  += ds sin(th + dth/2)     th += dth

The heading is not wrapped (it accumulates, so turns can be counted).
"""
from __future__ import annotations

import math

from canav.robot.geometry import Geometry, Pose

__all__ = ["Odometry", "odometry_step"]


def odometry_step(x, y, th, dl, dr, step_l, step_r, b):
    """One midpoint-integration step; ``step_l``/``step_r`` are metres per encoder step."""
    sl = dl * step_l
    sr = dr * step_r
    ds = 0.5 * (sl + sr)
    dth = (sr - sl) / b
    a = th + 0.5 * dth
    return x + ds * math.cos(a), y + ds * math.sin(a), th + dth


class Odometry:
    """Pose estimate integrated from encoder steps.

    Examples
    --------
    >>> o = Odometry(Geometry(), Pose(0.0, 0.0, 0.0))
    >>> p = o.update(1000, 1000)          # one wheel revolution each
    >>> round(p.x, 6), p.theta
    (0.128805, 0.0)
    """

    def __init__(self, geometry: Geometry, pose: Pose = Pose(0.0, 0.0, 0.0)):
        self.geometry = geometry
        self.step_left = math.pi * geometry.d_left / geometry.steps_per_rev
        self.step_right = math.pi * geometry.d_right / geometry.steps_per_rev
        self.x, self.y, self.theta = (float(v) for v in pose)

    @property
    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.theta)

    def reset(self, pose: Pose) -> None:
        self.x, self.y, self.theta = (float(v) for v in pose)

    def update(self, dl: int, dr: int) -> Pose:
        """Integrate ``dl``, ``dr`` encoder steps; return the new pose."""
        self.x, self.y, self.theta = odometry_step(self.x, self.y, self.theta, dl, dr,
                                                   self.step_left, self.step_right,
                                                   self.geometry.wheelbase)
        return self.pose
