"""Borenstein & Feng's UMBMark formulas (calibration/formulas.py) against worked examples by hand:
the limits of the formulas hit exactly (|α| = π/2, |R| = b/2), a case whose x and y forms differ,
unequal believed wheels, the exact square in closed form, and predicted_e_max on cases whose
expectation is known (no scatter; scatter along one line)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from canav.calibration.formulas import (
    MODEL_DIRECTIONS,
    corrected_geometry,
    predicted_e_max,
    square_end_error,
    umbmark_correction,
)
from canav.errors import InputError

U = 1.0 / 64.0


# ------------------------------------------------------------------------------------------------
# umbmark_correction


def test_x_and_y_forms_that_differ_by_hand():
    """L = 1/4 m (so −4L = −1), cw (−3, −1) U, ccw (+1, −2) U:
    α_x = −(−3 + 1) U = 2U, α_y = −(−1 + 2) U = −U, β_x = −(−3 − 1) U = 4U, β_y = −(−1 − 2) U = 3U,
    α = U/2, β = 7U/2."""
    c = umbmark_correction((-3 * U, -U), (U, -2 * U), side=0.25, wheelbase=0.0625)
    assert (c.alpha_x, c.alpha_y, c.beta_x, c.beta_y) == (2 * U, -U, 4 * U, 3 * U)
    assert (c.alpha, c.beta) == (U / 2, 7 * U / 2)
    s = math.sin(7 * U / 4)
    assert c.radius == 0.125 / s
    assert c.e_d == (0.25 + 0.0625 * s) / (0.25 - 0.0625 * s)
    assert c.e_d == pytest.approx(1.0137643, rel=1e-7)
    assert c.e_b == (math.pi / 2) / (math.pi / 2 - U / 2)
    assert c.e_b == pytest.approx(1.0049985, rel=1e-7)
    assert c.c_left == 2 / (c.e_d + 1) and c.c_right == 2 / (1 / c.e_d + 1)
    assert c.e_max_syst == math.hypot(3 * U, U)            # the cw c.g. is the larger
    assert (c.side, c.wheelbase, c.cg_cw, c.cg_ccw) == (0.25, 0.0625, (-3 * U, -U), (U, -2 * U))
    d = c.to_dict()
    assert d["radius"] == c.radius and d["cg_cw"] == [-3 * U, -U] and d["cg_ccw"] == [U, -2 * U]
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.alpha = 0.0


def test_larger_ccw_centre_of_gravity_is_e_max():
    c = umbmark_correction((0.0, U), (3 * U, -4 * U), side=0.5, wheelbase=0.05)
    assert c.e_max_syst == 5 * U


def test_alpha_exactly_pi_over_two_is_refused():
    # L = 1: cw (−π, −π), ccw (−π, π) gives α_x = α_y = 2π/4 = π/2 exactly, β = 0
    with pytest.raises(InputError, match="alpha"):
        umbmark_correction((-math.pi, -math.pi), (-math.pi, math.pi), 1.0, 0.05)


def test_alpha_between_one_and_pi_over_two_is_accepted():
    # α = 1.5 rad (cw (−3, −3), ccw (−3, 3), L = 1): far outside first order, but a valid input
    c = umbmark_correction((-3.0, -3.0), (-3.0, 3.0), 1.0, 0.05)
    assert c.alpha == 1.5 and c.beta == 0.0
    assert c.e_b == (math.pi / 2) / (math.pi / 2 - 1.5)
    c = umbmark_correction((3.0, 3.0), (3.0, -3.0), 1.0, 0.05)
    assert c.alpha == -1.5


def test_radius_exactly_half_the_wheelbase_is_refused():
    # L = 1: cw (−2π, −2π), ccw (2π, −2π) gives α = 0 and β = π, so sin(β/2) = 1 exactly and
    # R = L/2 = b/2 for b = 1
    c = umbmark_correction((-2 * math.pi, -2 * math.pi), (2 * math.pi, -2 * math.pi), 1.0, 0.5)
    assert c.beta == math.pi and c.alpha == 0.0 and c.radius == 0.5
    assert c.e_d == 3.0                                     # (1 + 0.5) / (1 − 0.5)
    with pytest.raises(InputError, match="degenerate"):
        umbmark_correction((-2 * math.pi, -2 * math.pi), (2 * math.pi, -2 * math.pi), 1.0, 1.0)


def test_curving_right_gives_a_negative_radius():
    c = umbmark_correction((0.010, 0.010), (-0.010, 0.010), 0.5, 0.05)
    assert c.beta == pytest.approx(-0.01, rel=1e-15) and c.alpha == 0.0
    assert c.radius == pytest.approx(-0.25 / math.sin(0.005), rel=1e-15)
    assert c.e_d < 1.0 and c.c_left > 1.0 > c.c_right


def test_non_finite_coordinates_of_either_point_are_refused():
    for bad in [(math.nan, 0.0), (0.0, math.inf), (-math.inf, 0.0)]:
        with pytest.raises(InputError, match="cg_ccw: coordinates must be finite"):
            umbmark_correction((0.0, 0.0), bad, 0.5, 0.05)
    with pytest.raises(InputError, match=r"cg_ccw: expected a point \(x, y\)"):
        umbmark_correction((0.0, 0.0), ("a", 0.0), 0.5, 0.05)


# ------------------------------------------------------------------------------------------------
# the exact square


def test_square_end_error_closed_forms():
    # no error: the square closes (to rounding)
    assert square_end_error(1.0, 0.0, 0.0, True) == pytest.approx((0.0, 0.0), abs=1e-15)
    # α = π/2: no turning at all, four legs straight ahead
    assert square_end_error(0.25, math.pi / 2, 0.0, True) == (1.0, 0.0)
    assert square_end_error(0.25, math.pi / 2, 0.0, False) == (1.0, 0.0)
    # α = π/2 and β = π/2: each leg is a quarter arc of chord L, turning left by π/2 in all:
    # the chord headings are π/4, 3π/4, 5π/4, 7π/4 and the path closes
    x, y = square_end_error(1.0, math.pi / 2, math.pi / 2, True)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-15)
    # α = 0, β = π/2: the turns and the arcs add up; cw: chord headings π/4, π/4, π/4, π/4
    x, y = square_end_error(1.0, 0.0, math.pi / 2, True)
    assert (x, y) == pytest.approx((4 * math.sqrt(0.5), 4 * math.sqrt(0.5)), rel=1e-15)
    # ccw: chord headings π/4, 5π/4, π/4 + 2π, 5π/4 + 2π: back at the start
    x, y = square_end_error(1.0, 0.0, math.pi / 2, False)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-15)


def test_square_end_error_first_order():
    L, a, b = 0.5, 1e-4, 2e-4
    # cw ≈ −2L(α + β)(1, 1), ccw ≈ −2L(α − β)(1, −1)
    cw = square_end_error(L, a, b, True)
    ccw = square_end_error(L, a, b, False)
    assert cw == pytest.approx((-2 * L * (a + b), -2 * L * (a + b)), rel=2e-3)
    assert ccw == pytest.approx((-2 * L * (a - b), 2 * L * (a - b)), rel=2e-3)


# ------------------------------------------------------------------------------------------------
# corrected_geometry


def test_corrected_geometry_from_unequal_wheels_by_hand():
    # believed D_L = 40, D_R = 42 (mean 41) mm, b = 50 mm; a correction with E_d = 21/20 makes the
    # ratio (42/40)(21/20) = 1.1025 and keeps the mean: D_L = 82/2.1025, D_R = 82/(1/1.1025 + 1)
    c = dataclasses.replace(umbmark_correction((0, 0), (0, 0), 0.5, 0.05), e_d=1.05, e_b=1.25)
    d_l, d_r, b = corrected_geometry((0.040, 0.042, 0.050), c)
    assert d_l == pytest.approx(0.082 / 2.1025, rel=1e-15)
    assert d_r == pytest.approx(0.082 / (1 / 1.1025 + 1), rel=1e-15)
    assert d_r / d_l == pytest.approx(1.1025, rel=1e-14)
    assert (d_l + d_r) / 2 == pytest.approx(0.041, rel=1e-15)
    assert b == 0.0625


# ------------------------------------------------------------------------------------------------
# predicted_e_max


def test_model_directions():
    h = math.sqrt(0.5)
    assert MODEL_DIRECTIONS == {"cw": (h, h), "ccw": (h, -h)}
    assert h == 0.7071067811865476


def test_without_scatter_the_prediction_is_the_larger_systematic_error():
    z = np.zeros((2, 2))
    assert predicted_e_max(z, z, 5, systematic_cw=(3 * U, 4 * U), systematic_ccw=(0.0, U),
                           samples=10) == 5 * U
    assert predicted_e_max(z, z, 5, systematic_cw=(0.0, U), systematic_ccw=(3 * U, -4 * U),
                           samples=10) == 5 * U
    assert predicted_e_max(z, z, 5, samples=10) == 0.0
    assert predicted_e_max(z.ravel(), z.tolist(), 1, samples=1) == 0.0


def test_scatter_along_the_model_direction():
    """cw runs scatter only along (1, 1)/√2 with variance σ² = 1e-4 m², ccw runs not at all: the
    c.g. of 4 runs is N(0, σ²/4) along that line and E|N(0, s²)| = s·√(2/π). A correction from an
    independent test removes the projection of its noise too, doubling the variance."""
    u = np.array(MODEL_DIRECTIONS["cw"])
    cov = 1e-4 * np.outer(u, u)
    z = np.zeros((2, 2))
    half = math.sqrt(1e-4 / 4) * math.sqrt(2 / math.pi)           # 3.99 mm
    # 50 000 samples: the Monte Carlo error is 0.6/sqrt(50 000) = 0.27 % of the mean
    assert predicted_e_max(cov, z, 4, samples=50_000) == pytest.approx(half, rel=0.01)
    assert predicted_e_max(cov, z, 4, corrected=True, samples=50_000) == pytest.approx(math.sqrt(2) * half, rel=0.01)
    # scatter across the model direction is not removed
    v = np.array(MODEL_DIRECTIONS["ccw"])
    across = 1e-4 * np.outer(v, v)
    assert predicted_e_max(across, z, 4, corrected=True, samples=50_000) == pytest.approx(half, rel=0.01)
    assert predicted_e_max(z, across, 4, corrected=True, samples=50_000) == pytest.approx(math.sqrt(2) * half, rel=0.01)


def test_prediction_defaults_and_seeding():
    s2 = 1e-4 * np.eye(2)
    a = predicted_e_max(s2, s2, 5)
    assert a == predicted_e_max(s2, s2, 5, systematic_cw=(0.0, 0.0), systematic_ccw=(0.0, 0.0),
                                corrected=False, samples=200_000, rng=0)
    with pytest.raises(TypeError):
        predicted_e_max(s2, s2, 5, (0.0, 0.0))     # the options are keyword-only
