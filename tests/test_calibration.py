"""UMBMark and the scale test (SPEC §7): formulas, signs, the simulated procedure, the CLI."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from canav.calibration import (
    UMBMarkCorrection,
    corrected_geometry,
    square_end_error,
    umbmark_correction,
)
from canav.errors import InputError


def sig5(v: float) -> float:
    return float(f"{v:.5g}")


# ------------------------------------------------------------------------------------------------
# the pure formulas


def test_spec_test_vector_to_five_significant_digits():
    c = umbmark_correction((-0.020, -0.020), (0.010, -0.010), side=0.5, wheelbase=0.052)
    assert isinstance(c, UMBMarkCorrection)
    assert sig5(c.alpha) == 0.005 and sig5(c.beta) == 0.015
    assert sig5(c.alpha_x) == sig5(c.alpha_y) == 0.005
    assert sig5(c.beta_x) == sig5(c.beta_y) == 0.015
    assert f"{c.e_d:.6g}" == "1.00156"
    assert f"{c.e_b:.6g}" == "1.00319"
    assert f"{c.c_left:.5g}" == "0.99922"
    assert f"{c.c_right:.6g}" == "1.00078"
    assert f"{c.e_max_syst * 1000:.3g}" == "28.3"
    assert c.radius == pytest.approx(0.25 / math.sin(0.0075))
    # E_d from R as written in SPEC §7
    b = 0.052
    assert c.e_d == pytest.approx((c.radius + b / 2) / (c.radius - b / 2), rel=1e-14)
    # the corrections keep the mean diameter and their ratio is E_d
    assert (c.c_left + c.c_right) / 2 == pytest.approx(1.0, abs=1e-15)
    assert c.c_right / c.c_left == pytest.approx(c.e_d, rel=1e-14)


def test_x_and_y_forms_reported_separately_and_averaged():
    c = umbmark_correction((-0.030, -0.010), (0.012, -0.004), side=1.0, wheelbase=0.05)
    assert c.alpha_x == pytest.approx((-0.030 + 0.012) / -4.0)
    assert c.alpha_y == pytest.approx((-0.010 + 0.004) / -4.0)
    assert c.beta_x == pytest.approx((-0.030 - 0.012) / -4.0)
    assert c.beta_y == pytest.approx((-0.010 - 0.004) / -4.0)
    assert c.alpha == pytest.approx((c.alpha_x + c.alpha_y) / 2)
    assert c.beta == pytest.approx((c.beta_x + c.beta_y) / 2)
    json.dumps(c.to_dict())


def test_beta_zero_gives_infinite_radius_and_unit_e_d():
    # pure type-B error: cw (−2Lα, −2Lα), ccw (−2Lα, +2Lα)
    L, a = 0.5, 0.01
    c = umbmark_correction((-2 * L * a, -2 * L * a), (-2 * L * a, 2 * L * a), L, 0.053)
    assert c.beta == 0.0 and math.isinf(c.radius)
    assert c.e_d == 1.0 and c.c_left == 1.0 and c.c_right == 1.0
    assert c.alpha == pytest.approx(a)
    assert c.to_dict()["radius"] is None
    c0 = umbmark_correction((0, 0), (0, 0), L, 0.053)
    assert (c0.e_d, c0.e_b, c0.e_max_syst) == (1.0, 1.0, 0.0)


@pytest.mark.parametrize("side, wheelbase", [(0, 0.05), (-1, 0.05), (0.5, 0), (0.5, -0.1),
                                             (math.nan, 0.05), (0.5, math.inf), ("x", 0.05)])
def test_non_positive_side_or_wheelbase_is_input_error(side, wheelbase):
    with pytest.raises(InputError, match="side|wheelbase"):
        umbmark_correction((0, 0), (0, 0), side, wheelbase)


@pytest.mark.parametrize("cw, ccw", [((0, 0, 0), (0, 0)), ("ab", (0, 0)), ((0, math.nan), (0, 0)), (None, (0, 0))])
def test_malformed_centres_of_gravity(cw, ccw):
    with pytest.raises(InputError, match="cg_cw"):
        umbmark_correction(cw, ccw, 0.5, 0.05)


def test_degenerate_centres_of_gravity():
    with pytest.raises(InputError, match="alpha"):        # |α| ≥ π/2
        umbmark_correction((-2.0, -2.0), (-2.0, 2.0), 0.5, 0.05)
    with pytest.raises(InputError, match="degenerate"):   # |R| ≤ b/2
        umbmark_correction((-0.11, -0.11), (0.11, -0.11), 0.05, 0.1)


def test_formulas_invert_the_ideal_square_to_first_order():
    """The analytic square (arcs of curvature β, turns short by α): the formulas recover α, β
    with an error of second order — halving the errors quarters the residual."""
    L, b = 0.5, 0.053
    resid = []
    for k in (1.0, 0.5):
        a, be = 0.02 * k, -0.03 * k
        c = umbmark_correction(square_end_error(L, a, be, True), square_end_error(L, a, be, False), L, b)
        assert c.alpha == pytest.approx(a, rel=0.1) and c.beta == pytest.approx(be, rel=0.1)
        resid.append(math.hypot(c.alpha - a, c.beta - be))
    assert resid[1] / resid[0] == pytest.approx(0.25, abs=0.05)


def test_signs_of_the_ideal_square():
    """SPEC §7: α > 0 (under-turning) and β > 0 (legs curve left) give positive estimates."""
    L, b = 0.5, 0.053
    for a, be in [(0.01, 0), (-0.01, 0), (0, 0.01), (0, -0.01)]:
        cw, ccw = square_end_error(L, a, be, True), square_end_error(L, a, be, False)
        c = umbmark_correction(cw, ccw, L, b)
        if a:
            assert np.sign(c.alpha) == np.sign(a) and np.sign(c.e_b - 1) == np.sign(a)
            assert abs(c.beta) < 0.01 * abs(a)       # the other error: second order only
        else:
            assert np.sign(c.beta) == np.sign(be) and np.sign(c.e_d - 1) == np.sign(be)
            assert abs(c.alpha) < 0.01 * abs(be)
    # ccw under-turning ends behind and to the left: (−2Lα, +2Lα)
    x, y = square_end_error(L, 0.01, 0.0, False)
    assert x < 0 < y


def test_corrected_geometry_matches_spec_and_composes():
    c = umbmark_correction((-0.020, -0.020), (0.010, -0.010), side=0.5, wheelbase=0.052)
    d_l, d_r, b = corrected_geometry((0.041, 0.041, 0.052), c)
    assert d_l == pytest.approx(c.c_left * 0.041, rel=1e-14)
    assert d_r == pytest.approx(c.c_right * 0.041, rel=1e-14)
    assert b == pytest.approx(c.e_b * 0.052, rel=1e-14)
    d_l2, d_r2, b2 = corrected_geometry((d_l, d_r, b), c)   # a second pass on top
    assert (d_l2 + d_r2) / 2 == pytest.approx(0.041, rel=1e-14)
    assert d_r2 / d_l2 == pytest.approx(c.e_d ** 2, rel=1e-14)
    assert b2 == pytest.approx(0.052 * c.e_b ** 2, rel=1e-14)
