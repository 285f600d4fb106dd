"""UMBMark: the bidirectional square test and its odometry corrections (SPEC §7).

Reference: J. Borenstein and L. Feng, "UMBmark — a method for measuring, comparing, and
correcting dead-reckoning errors in mobile robots", University of Michigan, Technical Report
UM-MEAM-94-22 (1994); and "Measurement and correction of systematic odometry errors in mobile
robots", IEEE Transactions on Robotics and Automation 12(6):869–880 (1996).

The robot drives a square of side ``L`` on an open floor, stopping at each corner for a 90° turn on
the spot, ``runs`` times clockwise and ``runs`` times counter-clockwise. After each run the true
("measured") end position is compared with the odometry's: ``ε = true − odometry`` in the frame of
the start (x along the first leg, y to the robot's left). Two systematic errors close the square
badly in opposite ways in the two directions:

* **type A** — unequal wheel diameters, ``E_d = D_R / D_L``: each straight leg curves by ``β``
  (``β > 0``: to the left, right wheel larger);
* **type B** — wrong wheelbase, ``E_b = b_true / b_believed``: each 90° turn is short by ``α``
  (``α > 0``: under-turning, true wheelbase larger than believed).

To first order the centres of gravity of the end errors are
``cw = −2L(α + β)·(1, 1)`` and ``ccw = −2L(α − β)·(1, −1)``, whence the formulas of
:func:`umbmark_correction`. :func:`umbmark` runs the whole procedure on a simulated robot: test,
correct, test again.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from canav.errors import InputError
from canav.validate import non_negative as _non_negative, positive as check_positive

__all__ = [
    "UMBMarkCorrection",
    "umbmark_correction",
    "RunError",
    "SquareTest",
    "UMBMarkResult",
    "square_primitives",
    "square_test",
    "square_end_error",
    "corrected_geometry",
    "umbmark",
    "predicted_e_max",
    "pooled_covariance",
    "MODEL_DIRECTIONS",
]


def _point(value, name: str) -> tuple[float, float]:
    """``(x, y)`` as two finite floats, or :class:`InputError` naming ``name``."""
    try:
        x, y = value
        x, y = float(x), float(y)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a point (x, y) in metres, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{name}: coordinates must be finite, got {value!r}")
    return x, y


@dataclass(frozen=True)
class UMBMarkCorrection:
    """The result of the UMBMark formulas for one pair of centres of gravity (SPEC §7).

    Attributes
    ----------
    side, wheelbase : float
        Side ``L`` of the square and the (believed) wheelbase ``b`` used, metres.
    cg_cw, cg_ccw : tuple of float
        Centres of gravity ``(x, y)`` of the clockwise / counter-clockwise end errors, metres.
    alpha, beta : float
        Turn error per corner and curvature per leg, radians: the mean of the x and y forms.
    alpha_x, alpha_y, beta_x, beta_y : float
        The x and y forms separately (equal in the ideal, noise-free, first-order case).
    radius : float
        Radius of curvature of a straight leg, ``R = (L/2) / sin(β/2)``, metres; ``inf`` when
        ``β = 0``; negative when the legs curve right.
    e_d : float
        Estimated wheel-diameter ratio ``E_d = D_R / D_L = (R + b/2) / (R − b/2)``.
    e_b : float
        Estimated wheelbase ratio ``E_b = b_actual / b_believed = (π/2) / (π/2 − α)``.
    c_left, c_right : float
        Diameter correction factors that keep the mean diameter: ``D_L ← c_L·D``, ``D_R ← c_R·D``.
    e_max_syst : float
        ``max(r_cg,cw, r_cg,ccw)``, metres: Borenstein's measure of systematic odometry error.
    """

    side: float
    wheelbase: float
    cg_cw: tuple[float, float]
    cg_ccw: tuple[float, float]
    alpha: float
    beta: float
    alpha_x: float
    alpha_y: float
    beta_x: float
    beta_y: float
    radius: float
    e_d: float
    e_b: float
    c_left: float
    c_right: float
    e_max_syst: float

    def to_dict(self) -> dict:
        """Plain JSON-serialisable data (``radius`` is ``None`` when infinite)."""
        d = asdict(self)
        d["cg_cw"], d["cg_ccw"] = list(self.cg_cw), list(self.cg_ccw)
        if not math.isfinite(self.radius):
            d["radius"] = None
        return d


def umbmark_correction(cg_cw, cg_ccw, side: float, wheelbase: float) -> UMBMarkCorrection:
    """Borenstein's UMBMark corrections from the two centres of gravity (SPEC §7).

    Parameters
    ----------
    cg_cw, cg_ccw : (float, float)
        Centres of gravity ``(x, y)`` of the end errors ``ε = true − odometry`` of the clockwise and
        counter-clockwise runs, metres, in the frame of the start (x along the first leg, y to the
        robot's left).
    side : float
        Side ``L`` of the square, metres (> 0).
    wheelbase : float
        Wheelbase ``b`` the odometry used during the test, metres (> 0).

    Returns
    -------
    UMBMarkCorrection
        ``α = (x_cw + x_ccw)/(−4L)`` and ``(y_cw − y_ccw)/(−4L)``,
        ``β = (x_cw − x_ccw)/(−4L)`` and ``(y_cw + y_ccw)/(−4L)`` (each the mean of its two forms),
        ``R = (L/2)/sin(β/2)``, ``E_d = (R + b/2)/(R − b/2)``, ``E_b = (π/2)/(π/2 − α)``,
        ``c_L = 2/(E_d + 1)``, ``c_R = 2/(1/E_d + 1)`` and ``E_max,syst``.

    Raises
    ------
    InputError
        Non-positive or non-finite ``side`` or ``wheelbase``, malformed points, or centres of
        gravity so large that the formulas break down (``|α| ≥ π/2`` or ``|R| ≤ b/2``).

    Notes
    -----
    ``E_d`` is computed as ``(L + b·sin(β/2)) / (L − b·sin(β/2))``, algebraically the same as
    ``(R + b/2)/(R − b/2)`` but without the infinite radius: ``β = 0`` gives exactly ``E_d = 1``.

    Examples
    --------
    The test vector of SPEC §7 (L = 0.5 m, b = 0.052 m, cw (−20, −20) mm, ccw (+10, −10) mm):

    >>> c = umbmark_correction((-0.020, -0.020), (0.010, -0.010), side=0.5, wheelbase=0.052)
    >>> round(c.alpha, 6), round(c.beta, 6)
    (0.005, 0.015)
    >>> round(c.e_d, 5), round(c.e_b, 5), round(c.c_left, 5), round(c.c_right, 5)
    (1.00156, 1.00319, 0.99922, 1.00078)
    >>> round(c.e_max_syst * 1000, 1)
    28.3
    """
    L = check_positive(side, "side")
    b = check_positive(wheelbase, "wheelbase")
    xcw, ycw = _point(cg_cw, "cg_cw")
    xccw, yccw = _point(cg_ccw, "cg_ccw")

    alpha_x = (xcw + xccw) / (-4.0 * L)
    alpha_y = (ycw - yccw) / (-4.0 * L)
    beta_x = (xcw - xccw) / (-4.0 * L)
    beta_y = (ycw + yccw) / (-4.0 * L)
    alpha = 0.5 * (alpha_x + alpha_y)
    beta = 0.5 * (beta_x + beta_y)

    if abs(alpha) >= math.pi / 2:
        raise InputError(
            f"UMBMark: turn error alpha = {alpha:.4g} rad is not below pi/2: the centres of gravity "
            f"({xcw:.4g}, {ycw:.4g}) m and ({xccw:.4g}, {yccw:.4g}) m are too large for side {L:g} m"
        )
    s = math.sin(beta / 2.0)
    if L - b * abs(s) <= 0.0:  # |R| <= b/2: one wheel would turn backwards on a straight leg
        raise InputError(
            f"UMBMark: curvature beta = {beta:.4g} rad gives a radius no larger than half the "
            f"wheelbase {b:g} m; the test is degenerate"
        )
    radius = (L / 2.0) / s if s != 0.0 else math.inf
    e_d = (L + b * s) / (L - b * s)
    e_b = (math.pi / 2.0) / (math.pi / 2.0 - alpha)
    c_left = 2.0 / (e_d + 1.0)
    c_right = 2.0 / (1.0 / e_d + 1.0)
    e_max = max(math.hypot(xcw, ycw), math.hypot(xccw, yccw))
    return UMBMarkCorrection(
        side=L, wheelbase=b, cg_cw=(xcw, ycw), cg_ccw=(xccw, yccw),
        alpha=alpha, beta=beta, alpha_x=alpha_x, alpha_y=alpha_y, beta_x=beta_x, beta_y=beta_y,
        radius=radius, e_d=e_d, e_b=e_b, c_left=c_left, c_right=c_right, e_max_syst=e_max,
    )


def square_end_error(side: float, alpha: float, beta: float, clockwise: bool) -> tuple[float, float]:
    """Exact end error ``ε = true − odometry`` of one ideal square run with errors ``α`` and ``β``.

    The odometry believes it drove a perfect square and ends at the start; the true robot drives
    four circular arcs of chord ``side`` whose heading changes by ``β`` each (left for ``β > 0``),
    and turns ``±(π/2 − α)`` at each corner (minus for clockwise). This is the geometric model the
    UMBMark formulas linearise; the tests use it to separate the linearisation error from the
    simulator's.

    Examples
    --------
    >>> x, y = square_end_error(0.5, 0.01, 0.0, clockwise=False)   # under-turning, ccw
    >>> round(x / (-2 * 0.5 * 0.01), 2), round(y / (2 * 0.5 * 0.01), 2)   # ≈ (−2Lα, +2Lα)
    (0.99, 1.02)
    """
    sign = -1.0 if clockwise else 1.0
    x = y = th = 0.0
    for _ in range(4):
        chord = th + beta / 2.0
        x += side * math.cos(chord)
        y += side * math.sin(chord)
        th += beta + sign * (math.pi / 2.0 - alpha)
    return x, y


# ------------------------------------------------------------------------------------------------
# the procedure on the simulated robot


@dataclass(frozen=True)
class RunError:
    """One square run: where the robot really ended, where its odometry says, and the error.

    Attributes
    ----------
    direction : str
        ``"cw"`` or ``"ccw"``.
    index : int
        Run number within its direction, from 0.
    true_pose, odom_pose : tuple of float
        ``(x, y, theta)`` at the end, metres / radians, in the frame of the start.
    measured : tuple of float
        ``(x, y)`` the "tape" reports: the true position plus the measurement error.
    error : tuple of float
        ``ε = measured − odometry`` ``(x, y)``, metres.
    error_theta : float
        True minus odometry heading at the end, wrapped to (−π, π], radians.
    time_s : float
        Simulated duration of the run.
    outcome : str
        The executor's outcome (``"done"`` for every accepted run).
    """

    direction: str
    index: int
    true_pose: tuple[float, float, float]
    odom_pose: tuple[float, float, float]
    measured: tuple[float, float]
    error: tuple[float, float]
    error_theta: float
    time_s: float
    outcome: str

    def to_dict(self) -> dict:
        """Plain JSON-serialisable data."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def _cg_and_se(errors: np.ndarray) -> tuple[tuple[float, float], float]:
    """Centre of gravity of ``errors`` (n × 2) and its radial standard error ``√((s_x²+s_y²)/n)``."""
    n = errors.shape[0]
    cg = errors.mean(axis=0)
    if n < 2:
        return (float(cg[0]), float(cg[1])), math.nan
    var = errors.var(axis=0, ddof=1)
    return (float(cg[0]), float(cg[1])), float(math.sqrt(var.sum() / n))


@dataclass(frozen=True)
class SquareTest:
    """The bidirectional square test with one believed geometry: ``runs`` runs each way.

    Attributes
    ----------
    side : float
        Side of the square, metres.
    believed : tuple of float
        ``(d_left, d_right, wheelbase)`` the controller and odometry used, metres.
    cw, ccw : tuple of RunError
        The runs in each direction.
    cg_cw, cg_ccw : tuple of float
        Centres of gravity ``(x, y)`` of the end errors, metres.
    se_cw, se_ccw : float
        Radial standard errors of the centres of gravity, ``√((s_x² + s_y²)/n)`` with the sample
        variances of the ``n`` runs (``nan`` for a single run), metres.
    e_max_syst : float
        ``max(|cg_cw|, |cg_ccw|)``, metres.
    """

    side: float
    believed: tuple[float, float, float]
    cw: tuple[RunError, ...]
    ccw: tuple[RunError, ...]
    cg_cw: tuple[float, float]
    cg_ccw: tuple[float, float]
    se_cw: float
    se_ccw: float
    e_max_syst: float

    @classmethod
    def from_runs(cls, side, believed, cw, ccw) -> "SquareTest":
        """Summarise the runs: centres of gravity, standard errors and ``E_max,syst``."""
        e_cw = np.array([r.error for r in cw], dtype=float).reshape(-1, 2)
        e_ccw = np.array([r.error for r in ccw], dtype=float).reshape(-1, 2)
        cg_cw, se_cw = _cg_and_se(e_cw)
        cg_ccw, se_ccw = _cg_and_se(e_ccw)
        e_max = max(math.hypot(*cg_cw), math.hypot(*cg_ccw))
        return cls(float(side), tuple(float(v) for v in believed), tuple(cw), tuple(ccw),
                   cg_cw, cg_ccw, se_cw, se_ccw, e_max)

    def errors(self, direction: str) -> np.ndarray:
        """End errors ``(n, 2)`` of the ``"cw"`` or ``"ccw"`` runs, metres."""
        runs = {"cw": self.cw, "ccw": self.ccw}[direction]
        return np.array([r.error for r in runs], dtype=float).reshape(-1, 2)

    @property
    def std_error(self) -> float:
        """Standard error of ``E_max,syst``: that of the direction with the larger c.g."""
        big_cw = math.hypot(*self.cg_cw) >= math.hypot(*self.cg_ccw)
        return self.se_cw if big_cw else self.se_ccw

    def to_dict(self) -> dict:
        """Plain JSON-serialisable data."""
        return {
            "side": self.side, "believed": list(self.believed),
            "cg_cw": list(self.cg_cw), "cg_ccw": list(self.cg_ccw),
            "se_cw": _finite_or_none(self.se_cw), "se_ccw": _finite_or_none(self.se_ccw),
            "e_max_syst": self.e_max_syst,
            "cw": [r.to_dict() for r in self.cw], "ccw": [r.to_dict() for r in self.ccw],
        }


def _finite_or_none(v: float):
    return float(v) if math.isfinite(v) else None


def _wrap(a: float) -> float:
    """Angle wrapped to (−π, π]."""
    w = math.remainder(a, 2.0 * math.pi)
    return math.pi if w == -math.pi else w


def square_primitives(side: float, clockwise: bool) -> list:
    """The motions of one UMBMark run: four times (drive ``side``, turn ∓90° on the spot).

    Clockwise turns −90° (to the right) at each corner, counter-clockwise +90°. The fourth turn
    brings the robot back to its start heading; it does not change the position error.
    """
    from canav.robot import Drive, Rotate

    turn = -math.pi / 2.0 if clockwise else math.pi / 2.0
    prims = []
    for _ in range(4):
        prims += [Drive(side), Rotate(turn)]
    return prims


def seed_sequence(seed, *, key: int = 0) -> np.random.SeedSequence:
    """A :class:`numpy.random.SeedSequence` from ``seed`` (int, SeedSequence, Generator or None).

    ``key`` separates procedures sharing one seed (UMBMark uses 0, the scale test 1). A Generator
    contributes one draw of entropy (it is advanced); ``None`` means fresh OS entropy.
    """
    if isinstance(seed, np.random.SeedSequence):
        return np.random.SeedSequence(seed.entropy, spawn_key=tuple(seed.spawn_key) + (key,))
    if isinstance(seed, np.random.Generator):
        seed = int(seed.integers(0, 2**63))
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise InputError(f"seed: expected a non-negative integer, got {seed!r}")
    return np.random.SeedSequence(None if seed is None else int(seed), spawn_key=(key,))


def _check_runs(runs, name: str = "runs") -> int:
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs <= 0:
        raise InputError(f"{name}: expected a positive integer number of runs, got {runs!r}")
    return int(runs)


def _empty_world():
    from canav.robot import World

    return World.empty()


def square_test(robot, side: float = 0.5, runs: int = 5, seed=0,
                measurement_error_mm: float = 0.0, **execute_kw) -> SquareTest:
    """Run the bidirectional square test once with the robot's current believed geometry.

    Parameters
    ----------
    robot : canav.robot.Robot
        The simulated robot (true and believed geometry, noise, motion).
    side : float
        Side of the square, metres.
    runs : int
        Runs in each direction.
    seed : int, SeedSequence, Generator or None
        Root of the random streams: run ``i`` in direction ``d`` uses its own substream, and the
        tape has its own, so the result does not depend on the order the runs are done in.
    measurement_error_mm : float
        Standard deviation (mm) of the Gaussian error of the tape measuring each end point, per
        coordinate; 0 measures the true pose exactly.
    **execute_kw
        Passed to :func:`canav.robot.execute` (e.g. ``max_time_s``).

    Returns
    -------
    SquareTest
    """
    from canav.robot import execute
    from canav.robot import Pose

    L = check_positive(side, "side")
    runs = _check_runs(runs)
    sigma = _non_negative(measurement_error_mm, "measurement_error_mm") / 1000.0
    ss = seed if isinstance(seed, np.random.SeedSequence) else seed_sequence(seed)
    ss_cw, ss_ccw, ss_tape = ss.spawn(3)
    tape = np.random.default_rng(ss_tape)
    world = _empty_world()
    start = Pose(0.0, 0.0, 0.0)
    results = {}
    for direction, dss in (("cw", ss_cw), ("ccw", ss_ccw)):
        prims = square_primitives(L, clockwise=direction == "cw")
        out = []
        for i, rss in enumerate(dss.spawn(runs)):
            ex = execute(robot, world, prims, start, rng=np.random.default_rng(rss),
                         odom_start=start, record=False, **execute_kw)
            if ex.outcome != "done":
                raise InputError(f"UMBMark: {direction} run {i} did not finish ({ex.outcome}) on an empty "
                                 f"floor with side {L:g} m; check the robot's motion settings")
            t, o = ex.true_pose, ex.odom_pose
            meas = (t.x + sigma * tape.standard_normal(), t.y + sigma * tape.standard_normal()) if sigma else (t.x, t.y)
            out.append(RunError(direction, i, (float(t.x), float(t.y), float(t.theta)),
                                (float(o.x), float(o.y), float(o.theta)),
                                (float(meas[0]), float(meas[1])),
                                (float(meas[0] - o.x), float(meas[1] - o.y)),
                                _wrap(float(t.theta - o.theta)), float(ex.time_s), str(ex.outcome)))
        results[direction] = out
    b = robot.believed
    return SquareTest.from_runs(L, (b.d_left, b.d_right, b.wheelbase), results["cw"], results["ccw"])


def corrected_geometry(believed: tuple[float, float, float], correction: UMBMarkCorrection) -> tuple[float, float, float]:
    """Apply a correction on top of a believed geometry ``(d_left, d_right, wheelbase)``.

    The diameter ratio is multiplied by ``E_d`` and the mean diameter kept; the wheelbase is
    multiplied by ``E_b``. From equal wheels ``D`` this is exactly ``D_L = c_L·D``,
    ``D_R = c_R·D``, ``b = E_b·b`` of SPEC §7; a second pass composes with the first.
    """
    d_l, d_r, b = believed
    d_mean = 0.5 * (d_l + d_r)
    ratio = (d_r / d_l) * correction.e_d
    return (d_mean * 2.0 / (ratio + 1.0), d_mean * 2.0 / (1.0 / ratio + 1.0), b * correction.e_b)


@dataclass(frozen=True)
class UMBMarkResult:
    """Everything the UMBMark procedure measured, estimated and corrected.

    Attributes
    ----------
    robot : str
        Name of the robot tested.
    side, runs, seed, slip, measurement_error_mm
        The settings (``seed`` is ``None`` when fresh entropy was used).
    tests : tuple of SquareTest
        ``tests[0]`` before any correction, ``tests[k]`` after ``k`` passes of corrections.
    corrections : tuple of UMBMarkCorrection
        ``corrections[k]`` computed from ``tests[k]``.
    believed : tuple of float
        ``(d_left, d_right, wheelbase)`` the robot believed before calibration, metres.
    calibration : canav.robot.Calibration
        The final calibrated geometry (what ``canav run --calibration`` reads).
    true_e_d, true_e_b, true_e_s : float
        The simulated robot's errors (``robot.e_d``, ``robot.e_b``, ``robot.e_s``).
    true_e_b_effective : float
        ``E_b / E_s``: the rotation error UMBMark sees when the scale is also wrong (§ docs).
    e_d, e_b : float
        Estimated errors: the calibrated diameter ratio and wheelbase relative to the believed ones.
    e_max_before_m, e_max_after_m : float
        ``E_max,syst`` before and after calibration, metres.
    improvement : float
        ``e_max_before_m / e_max_after_m`` (``inf`` if the residual is exactly 0).
    residual_std_error_m : float
        Standard error of ``e_max_after_m`` from the scatter of the last test's runs.
    residual_significant : bool
        Whether the residual exceeds 3 standard errors (Borenstein's rule for another pass).
    """

    robot: str
    side: float
    runs: int
    seed: int | None
    slip: float
    measurement_error_mm: float
    tests: tuple[SquareTest, ...]
    corrections: tuple[UMBMarkCorrection, ...]
    believed: tuple[float, float, float]
    calibration: object
    true_e_d: float
    true_e_b: float
    true_e_s: float
    true_e_b_effective: float
    e_d: float
    e_b: float
    e_max_before_m: float
    e_max_after_m: float
    improvement: float
    residual_std_error_m: float
    residual_significant: bool

    @property
    def before(self) -> SquareTest:
        """The test before any correction."""
        return self.tests[0]

    @property
    def after(self) -> SquareTest:
        """The test with the final calibration."""
        return self.tests[-1]

    @property
    def passes(self) -> int:
        """Number of correction passes applied."""
        return len(self.corrections)

    def to_dict(self, runs: bool = True) -> dict:
        """Plain JSON-serialisable data (non-finite numbers become ``None``)."""
        cal = self.calibration
        d = {
            "robot": self.robot, "side_m": self.side, "runs": self.runs, "seed": self.seed,
            "slip": self.slip, "measurement_error_mm": self.measurement_error_mm,
            "passes": self.passes,
            "true_e_d": self.true_e_d, "true_e_b": self.true_e_b, "true_e_s": self.true_e_s,
            "true_e_b_effective": self.true_e_b_effective,
            "e_d": self.e_d, "e_b": self.e_b,
            "e_max_before_m": self.e_max_before_m, "e_max_after_m": self.e_max_after_m,
            "improvement": _finite_or_none(self.improvement),
            "residual_std_error_m": _finite_or_none(self.residual_std_error_m),
            "residual_significant": self.residual_significant,
            "believed": {"d_left_m": self.believed[0], "d_right_m": self.believed[1],
                         "wheelbase_m": self.believed[2]},
            "calibration": {"d_left_m": cal.d_left, "d_right_m": cal.d_right,
                            "wheelbase_m": cal.wheelbase, "source": cal.source},
            "corrections": [c.to_dict() for c in self.corrections],
        }
        if runs:
            d["tests"] = [t.to_dict() for t in self.tests]
        return d


def umbmark(robot, side: float = 0.5, runs: int = 5, seed=0, measurement_error_mm: float = 0.0,
            second_pass: bool = False, *, max_passes: int = 2, min_side_bodies: float = 2.0,
            **execute_kw) -> UMBMarkResult:
    """Calibrate a simulated robot's odometry with UMBMark: test, correct, test again.

    Parameters
    ----------
    robot : canav.robot.Robot
        The robot; its believed geometry is what gets calibrated.
    side : float
        Side of the square, metres (default 0.5 m, SPEC §7). Must be at least
        ``min_side_bodies`` body diameters (a square smaller than that is mostly turning).
    runs : int
        Runs in each direction (Borenstein: 5).
    seed : int, SeedSequence, Generator or None
        Root of all random streams. Each test (before, after each pass) and each run has its own
        substream (``SeedSequence(seed).spawn``), so the after-test uses fresh slip, as a real
        repetition would: the same seed gives the same result bit for bit.
    measurement_error_mm : float
        Standard deviation of the tape measuring the end points, mm per coordinate.
    second_pass : bool
        If the residual ``E_max,syst`` after the first correction is still above 3 times its standard
        error (Borenstein's rule), compute corrections from the after-test and apply them on top of
        the first ones, then test again — up to ``max_passes`` passes in all.
    max_passes : int
        Upper bound of correction passes when ``second_pass`` is set (default 2).
    min_side_bodies : float
        Smallest side allowed, in body diameters.
    **execute_kw
        Passed to :func:`canav.robot.execute`.

    Returns
    -------
    UMBMarkResult

    Raises
    ------
    InputError
        Non-positive ``side`` or ``runs``, a side smaller than ``min_side_bodies`` body diameters, or
        a degenerate result (the formulas break down, a run does not finish).

    Notes
    -----
    The formulas are first order in ``α`` and ``β``: with large errors (``epuck-real``: 3 % diameter
    ratio over a 0.5 m leg is ``β ≈ 0.26 rad``) one pass leaves a residual of the order of
    ``α·β``; the second pass removes most of it (see ``docs/calibration.md``).
    """
    from canav.robot import Calibration

    L = check_positive(side, "side")
    runs = _check_runs(runs)
    max_passes = _check_runs(max_passes, "max_passes")
    body = 2.0 * robot.true.body_radius
    if L < min_side_bodies * body:
        raise InputError(f"side: {L:g} m is smaller than {min_side_bodies:g} body diameters "
                         f"({min_side_bodies * body:g} m); the square would be mostly turning")
    meas = _non_negative(measurement_error_mm, "measurement_error_mm")
    root = seed_sequence(seed, key=0)
    n_tests = 1 + (max_passes if second_pass else 1)
    test_seeds = root.spawn(n_tests)

    b0 = robot.believed
    believed0 = (float(b0.d_left), float(b0.d_right), float(b0.wheelbase))
    geometry = believed0
    tests = [square_test(robot, L, runs, test_seeds[0], meas, **execute_kw)]
    corrections = []
    cal = None
    while True:
        corr = umbmark_correction(tests[-1].cg_cw, tests[-1].cg_ccw, L, geometry[2])
        corrections.append(corr)
        geometry = corrected_geometry(geometry, corr)
        cal = Calibration(*geometry, source=f"umbmark L={L:g} m, {runs}+{runs} runs, "
                                            f"{len(corrections)} pass(es), seed={seed if isinstance(seed, int) else None}")
        tests.append(square_test(robot.with_calibration(cal), L, runs, test_seeds[len(tests)], meas, **execute_kw))
        last = tests[-1]
        significant = _significant(last)
        if not (second_pass and significant and len(corrections) < max_passes):
            break

    before, after = tests[0].e_max_syst, tests[-1].e_max_syst
    e_d = (geometry[1] / geometry[0]) / (believed0[1] / believed0[0])
    e_b = geometry[2] / believed0[2]
    return UMBMarkResult(
        robot=str(robot.name), side=L, runs=runs, seed=seed if isinstance(seed, (int, np.integer)) else None,
        slip=float(robot.noise.slip), measurement_error_mm=meas,
        tests=tuple(tests), corrections=tuple(corrections), believed=believed0, calibration=cal,
        true_e_d=float(robot.e_d), true_e_b=float(robot.e_b), true_e_s=float(robot.e_s),
        true_e_b_effective=float(robot.e_b / robot.e_s),
        e_d=float(e_d), e_b=float(e_b), e_max_before_m=before, e_max_after_m=after,
        improvement=before / after if after > 0 else math.inf,
        residual_std_error_m=tests[-1].std_error, residual_significant=_significant(tests[-1]),
    )


def _significant(test: SquareTest) -> bool:
    """Borenstein's rule: the residual ``E_max,syst`` exceeds 3 standard errors (or, with a single
    run per direction, is not zero)."""
    se = test.std_error
    if not math.isfinite(se):
        return test.e_max_syst > 0.0
    return test.e_max_syst > 3.0 * se


#: unit vectors of the model directions of the centres of gravity: cw ∝ (1, 1), ccw ∝ (1, −1)
MODEL_DIRECTIONS = {"cw": (math.sqrt(0.5), math.sqrt(0.5)), "ccw": (math.sqrt(0.5), -math.sqrt(0.5))}


def predicted_e_max(cov_cw, cov_ccw, runs: int, *, systematic_cw=(0.0, 0.0), systematic_ccw=(0.0, 0.0),
                    corrected: bool = False, samples: int = 200_000, rng=0) -> float:
    """Expected ``E_max,syst`` of a test whose runs scatter randomly about systematic c.g.s.

    Parameters
    ----------
    cov_cw, cov_ccw : (2, 2) array_like
        Covariance of one run's end error (m²) in each direction (random slip, tape).
    runs : int
        Runs per direction; the centre of gravity's covariance is ``Σ / runs``.
    systematic_cw, systematic_ccw : (float, float)
        The systematic part of the centres of gravity (metres): the noise-free c.g.s before a
        correction, or the residual left by the linearised formulas after one.
    corrected : bool
        The test follows a correction estimated from an *independent* test with the same scatter.
        The formulas project each c.g. onto its model direction (cw ∝ (1, 1), ccw ∝ (1, −1)) —
        averaging the x and y forms is that least-squares projection ``P`` — so the correction
        also removes ``P·n`` of the first test's noise ``n`` and the after-test's c.g. is
        ``n' − P·n`` with covariance ``(Σ + PΣP) / runs``.
    samples : int
        Monte Carlo samples (the expectation of a maximum of two norms has no closed form).
    rng : Generator, int or None
        Source of the samples (seeded: the prediction is reproducible).

    Returns
    -------
    float
        ``E[max(|s_cw + c_cw|, |s_ccw + c_ccw|)]``, metres.

    Examples
    --------
    Isotropic scatter σ = 10 mm per axis, 5 runs, no systematic error left: the expected residual
    is about 2 σ/√5 ≈ 9 mm, i.e. UMBMark cannot certify a systematic error below that.

    >>> s2 = 0.010 ** 2 * np.eye(2)
    >>> round(predicted_e_max(s2, s2, 5, corrected=True) * 1000, 1)
    8.9
    """
    runs = _check_runs(runs)
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    norms = []
    for d, cov, sys_ in (("cw", cov_cw, systematic_cw), ("ccw", cov_ccw, systematic_ccw)):
        c = np.asarray(cov, dtype=float).reshape(2, 2)
        if corrected:
            u = np.array(MODEL_DIRECTIONS[d])
            p = np.outer(u, u)
            c = c + p @ c @ p
        c = c / runs
        pts = gen.multivariate_normal(np.asarray(sys_, dtype=float), c, size=int(samples), method="eigh")
        norms.append(np.hypot(pts[:, 0], pts[:, 1]))
    return float(np.maximum(norms[0], norms[1]).mean())


def pooled_covariance(tests, direction: str) -> np.ndarray:
    """Per-run end-error covariance (2 × 2, m²) pooled over ``tests`` about each test's own c.g."""
    dev = [t.errors(direction) - np.asarray(getattr(t, f"cg_{direction}")) for t in tests]
    dev = np.vstack(dev)
    dof = sum(len(t.cw if direction == "cw" else t.ccw) - 1 for t in tests)
    if dof <= 0:
        raise InputError("pooled_covariance: need at least two runs per test")
    return dev.T @ dev / dof
