"""The simulated differential-drive body: kinematics, wheel slip, collisions (SPEC §5, §6).

This module is the **readable rule** of the physics, one control step at a time
(:class:`DiffDriveBody`, the built-in implementation of the :class:`Body` protocol). The compiled
executor (:mod:`canav.robot.kernel`) compiles the same scalar helpers below with numba and runs
the same step sequence; a test proves both give the same trajectories.

Model of one control step of length ``dt`` with commanded wheel speeds ``left``, ``right``
(encoder steps per second of the true wheel, clipped to ``±max_speed``):

1. **Slip** (SPEC §5): ``u_L, u_R ~ U(-slip, slip)``, drawn once per control step. The generator
   is read in blocks: ``rng.random((noise_block, 2))`` whenever the previous block is used up, and
   ``u = slip * (2 r - 1)``; no draw at all when ``slip == 0``.
2. **Kinematics**: each wheel's ground speed is ``speed * (pi D_true / steps_per_rev) * (1 + u)``.
   Wheel speeds are constant during the step, so the motion is an exact circular arc; it is
   integrated in ``substeps`` equal pieces (exact chord formula, :func:`arc_step`) so that
   collisions are resolved finely.
3. **Collisions**: the body is a disc of radius ``body_radius``; obstacles are the solid squares of
   the :class:`~canav.robot.world.World` and its border. After each piece of motion the disc is
   pushed out of any penetrated geometry along the normal from the nearest point
   (:func:`resolve_position`): this removes the normal component of the motion into the contact,
   so the body slides along walls and around square corners (treated as points). The heading
   always turns (a disc can rotate in place). If pushing cannot find a free position the
   translation of that piece is cancelled, so the body never penetrates (tolerance 1e-12 m).
4. **Encoders** count whole steps of the **true** wheel rotation ``speed * dt`` (the fraction of a
   step carries over, snapped by ``ENCODER_EPS``), whether or not the body moves — a blocked robot's wheels keep turning.

Contact: the disc *touches* when its clearance is at most ``CONTACT_EPS`` (1e-9 m) at the end of a
sub-step. ``in_contact`` is the **contact episode** flag: it turns on at a touch (any sub-step of
the step) and off only once the clearance exceeds ``CONTACT_RELEASE`` (1 mm) — **[choice]** a
hysteresis, so that micrometre wobbles of a robot pressed against a wall (slip during a turn or
a slide) are one collision, not dozens.
"""
from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from canav.errors import InputError
from canav.robot.geometry import Geometry, Pose
from canav.robot.world import World

__all__ = ["Body", "DiffDriveBody", "arc_step", "nearest_geometry", "resolve_position",
           "CONTACT_EPS", "CONTACT_RELEASE", "ENCODER_EPS", "PENETRATION_TOL", "NOISE_BLOCK", "neighbour_reach"]

#: distance (m) within which the disc counts as touching an obstacle
CONTACT_EPS = 1e-9
#: clearance (m) beyond which a contact episode ends
CONTACT_RELEASE = 1e-3
#: largest accepted penetration (m) after resolving a sub-step
PENETRATION_TOL = 1e-12
#: control steps of slip noise drawn from the generator at a time
NOISE_BLOCK = 4096
#: encoder steps: a fraction within this of a whole step counts the step (float round-off)
ENCODER_EPS = 1e-9
#: push-out passes per sub-step before the move is cancelled
PUSH_PASSES = 8


@runtime_checkable
class Body(Protocol):
    """What the executor needs from a physics engine (ARCHITECTURE.md)."""

    def reset(self, pose: Pose) -> None: ...

    def step(self, dt: float, left: float, right: float) -> tuple[int, int]:
        """Advance ``dt`` seconds with wheel speeds in steps/s; return the encoder steps counted."""
        ...

    @property
    def pose(self) -> Pose: ...

    @property
    def in_contact(self) -> bool: ...


# ------------------------------------------------------------------------------------------------
# scalar helpers (plain Python; kernel.py compiles these very functions with numba)

def arc_step(x, y, th, ds, dth):
    """Exact motion along a circular arc of length ``ds`` turning by ``dth``.

    The chord has length ``ds * sin(dth/2) / (dth/2)`` and direction ``th + dth/2``.
    Returns ``(dx, dy, th_new)``.
    """
    h = 0.5 * dth
    if abs(h) > 1e-4:
        sinc = math.sin(h) / h
    else:
        sinc = 1.0 - h * h / 6.0
    chord = ds * sinc
    a = th + h
    return chord * math.cos(a), chord * math.sin(a), th + dth


def nearest_geometry(x, y, obs, ox, oy, cell, wall, reach):
    """Clearance from point ``(x, y)`` to the nearest obstacle geometry, and its outward normal.

    Parameters
    ----------
    obs : uint8 array (ny, nx)
        Solid cells (``obs[iy, ix] != 0``); an empty array means no obstacles and no border.
    ox, oy, cell : float
        Grid origin and cell size.
    wall : float
        Where the border wall stands: this far (m) outside the grid edge; negative = no wall.
    reach : int
        Only cells within ``reach`` cells (Chebyshev) of the point's cell are examined.

    Returns
    -------
    (d, nx, ny)
        ``d`` is the distance to the nearest geometry (negative if inside a square or outside the
        border, ``inf`` if none) and ``(nx, ny)`` the unit normal pointing from it to the point.
    """
    best = math.inf
    bnx = 0.0
    bny = 0.0
    ny_, nx_ = obs.shape
    if nx_ == 0:
        return best, bnx, bny
    if wall >= 0.0:
        x0 = ox - wall
        x1 = ox + nx_ * cell + wall
        y0 = oy - wall
        y1 = oy + ny_ * cell + wall
        d = x - x0
        if d < best:
            best, bnx, bny = d, 1.0, 0.0
        d = x1 - x
        if d < best:
            best, bnx, bny = d, -1.0, 0.0
        d = y - y0
        if d < best:
            best, bnx, bny = d, 0.0, 1.0
        d = y1 - y
        if d < best:
            best, bnx, bny = d, 0.0, -1.0
    cx = int(math.floor((x - ox) / cell))
    cy = int(math.floor((y - oy) / cell))
    ix0 = max(cx - reach, 0)
    ix1 = min(cx + reach, nx_ - 1)
    iy0 = max(cy - reach, 0)
    iy1 = min(cy + reach, ny_ - 1)
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            if obs[iy, ix] == 0:
                continue
            sx0 = ox + ix * cell
            sx1 = sx0 + cell
            sy0 = oy + iy * cell
            sy1 = sy0 + cell
            qx = min(max(x, sx0), sx1)
            qy = min(max(y, sy0), sy1)
            ddx = x - qx
            ddy = y - qy
            if ddx != 0.0 or ddy != 0.0:
                d = math.sqrt(ddx * ddx + ddy * ddy)
                if d < best:
                    best, bnx, bny = d, ddx / d, ddy / d
            else:
                # inside the square: out through the nearest side (negative clearance)
                d, nxx, nyy = x - sx0, -1.0, 0.0
                if sx1 - x < d:
                    d, nxx, nyy = sx1 - x, 1.0, 0.0
                if y - sy0 < d:
                    d, nxx, nyy = y - sy0, 0.0, -1.0
                if sy1 - y < d:
                    d, nxx, nyy = sy1 - y, 0.0, 1.0
                if -d < best:
                    best, bnx, bny = -d, nxx, nyy
    return best, bnx, bny


def resolve_position(x, y, tx, ty, r, obs, ox, oy, cell, wall, reach):
    """Move the disc from free position ``(x, y)`` towards ``(tx, ty)`` without penetrating.

    The target is pushed out of the nearest penetrated geometry along its normal, up to
    ``PUSH_PASSES`` times; if it still penetrates, the disc stays at ``(x, y)``.
    Returns ``(x_new, y_new, clearance, contact)``; ``contact`` means clearance <= r + CONTACT_EPS.
    """
    px = tx
    py = ty
    d, nx, ny = nearest_geometry(px, py, obs, ox, oy, cell, wall, reach)
    for _ in range(PUSH_PASSES):
        if d >= r - PENETRATION_TOL:
            break
        push = r - d
        px += push * nx
        py += push * ny
        d, nx, ny = nearest_geometry(px, py, obs, ox, oy, cell, wall, reach)
    if d < r - PENETRATION_TOL:
        px = x
        py = y
        d, nx, ny = nearest_geometry(px, py, obs, ox, oy, cell, wall, reach)
    return px, py, d, d <= r + CONTACT_EPS


def neighbour_reach(geometry: Geometry, world: World, max_speed: float, slip: float, dt: float,
                    substeps: int) -> int:
    """Cells (Chebyshev) around the body's cell that can hold geometry it may touch in a sub-step."""
    move = max_speed * (1.0 + slip) * dt / substeps * math.pi * max(geometry.d_left, geometry.d_right) \
        / geometry.steps_per_rev
    return int(math.ceil((geometry.body_radius + move + 1e-3) / world.cell_size))


# ------------------------------------------------------------------------------------------------

class DiffDriveBody:
    """The built-in body: a differential-drive disc with slip and collisions (the readable rule).

    Parameters
    ----------
    geometry : Geometry
        The **true** geometry of the robot.
    world : World
        Obstacles and border.
    slip : float
        Slip amplitude (see module docstring); 0 = none.
    rng : numpy.random.Generator, int or None
        Source of the slip noise.
    max_speed : float
        Wheel-speed saturation (steps/s).
    substeps : int
        Physics sub-steps per control step.
    control_dt : float
        Control step used to size the collision search (``dt`` passed to :meth:`step` must not
        exceed it by much).
    noise_block : int
        Control steps of noise drawn at a time.

    Examples
    --------
    >>> b = DiffDriveBody(Geometry(), World.empty())
    >>> b.reset(Pose(0.0, 0.0, 0.0))
    >>> [b.step(0.008, 250.0, 250.0) for _ in range(3)]
    [(2, 2), (2, 2), (2, 2)]
    >>> round(b.pose.x * 1000, 4)   # 6 steps of 0.1288 mm
    0.7728
    """

    def __init__(self, geometry: Geometry, world: World | None = None, *, slip: float = 0.0,
                 rng=None, max_speed: float = 1000.0, substeps: int = 2, control_dt: float = 0.008,
                 noise_block: int = NOISE_BLOCK):
        self.geometry = geometry
        self.world = world if world is not None else World.empty()
        self.slip = float(slip)
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.max_speed = float(max_speed)
        if isinstance(substeps, bool) or int(substeps) != substeps or substeps < 1:
            raise InputError(f"substeps: must be a whole number >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.noise_block = int(noise_block)
        self.reach = neighbour_reach(geometry, self.world, self.max_speed, self.slip, control_dt, self.substeps)
        self.noise = np.zeros((0, 2))
        self.noise_index = 0
        self.x = self.y = self.theta = 0.0
        self.enc_frac_left = self.enc_frac_right = 0.0  # uncounted fraction of a step, ~[0, 1)
        self.count_left = self.count_right = 0         # whole steps counted
        self.distance = 0.0                            # true path length of the centre
        self._contact = False

    # -- Body protocol ---------------------------------------------------------------------------
    def reset(self, pose: Pose) -> None:
        """Place the body at ``pose`` (must not overlap an obstacle) and zero the encoders."""
        x, y, th = (float(v) for v in pose)
        if not all(math.isfinite(v) for v in (x, y, th)):
            raise InputError(f"start pose: must be finite, got {tuple(pose)!r}")
        d = self.clearance(x, y)
        if d < self.geometry.body_radius - 1e-9:
            raise InputError(f"start pose ({x:.4f}, {y:.4f}): the body (radius {self.geometry.body_radius} m) "
                             f"overlaps an obstacle or the border (clearance {d:.4f} m)")
        self.x, self.y, self.theta = x, y, th
        self.enc_frac_left = self.enc_frac_right = 0.0
        self.count_left = self.count_right = 0
        self.distance = 0.0
        self._contact = d <= self.geometry.body_radius + CONTACT_EPS

    @property
    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.theta)

    @property
    def in_contact(self) -> bool:
        return self._contact

    def clearance(self, x: float, y: float) -> float:
        """Distance from a centre position to the nearest obstacle geometry (local search)."""
        ox, oy, cell, wall = self.world.params()
        return nearest_geometry(x, y, self.world.obstacles, ox, oy, cell, wall, self.reach)[0]

    def draw_slip(self) -> tuple[float, float]:
        """This control step's ``(u_L, u_R)``."""
        if self.slip == 0.0:
            return 0.0, 0.0
        if self.noise_index == self.noise.shape[0]:
            self.noise = self.rng.random((self.noise_block, 2))
            self.noise_index = 0
        rl = float(self.noise[self.noise_index, 0])
        rr = float(self.noise[self.noise_index, 1])
        self.noise_index += 1
        return self.slip * (2.0 * rl - 1.0), self.slip * (2.0 * rr - 1.0)

    def step(self, dt: float, left: float, right: float) -> tuple[int, int]:
        g = self.geometry
        ms = self.max_speed
        left = min(max(left, -ms), ms)
        right = min(max(right, -ms), ms)
        ul, ur = self.draw_slip()
        # ground speeds (m/s) of the wheels: rotation times (1 + u)
        vl = left * (math.pi * g.d_left / g.steps_per_rev) * (1.0 + ul)
        vr = right * (math.pi * g.d_right / g.steps_per_rev) * (1.0 + ur)
        h = dt / self.substeps
        ds = 0.5 * (vl + vr) * h
        dth = (vr - vl) * h / g.wheelbase
        ox, oy, cell, wall = self.world.params()
        obs = self.world.obstacles
        episode = self._contact
        touched = False
        for _ in range(self.substeps):
            dx, dy, th_new = arc_step(self.x, self.y, self.theta, ds, dth)
            if obs.shape[1] > 0:
                nx, ny, d, c = resolve_position(self.x, self.y, self.x + dx, self.y + dy, g.body_radius,
                                                obs, ox, oy, cell, wall, self.reach)
                if c:
                    episode = touched = True
                elif d > g.body_radius + CONTACT_RELEASE:
                    episode = False
            else:
                nx, ny = self.x + dx, self.y + dy
            mx = nx - self.x
            my = ny - self.y
            self.distance += math.sqrt(mx * mx + my * my)
            self.x, self.y, self.theta = nx, ny, th_new
        self._contact = episode or touched
        # encoders: whole steps of the true wheel rotation, fractions carried over
        # (the fraction is kept small so float round-off cannot lose a step; ENCODER_EPS snaps it)
        fl = self.enc_frac_left + left * dt
        fr = self.enc_frac_right + right * dt
        dl = int(math.floor(fl + ENCODER_EPS))
        dr = int(math.floor(fr + ENCODER_EPS))
        self.enc_frac_left = fl - dl
        self.enc_frac_right = fr - dr
        self.count_left += dl
        self.count_right += dr
        return dl, dr
