"""Theorems 1 and 2 and the exact limit weight (sections 1.3 and 3.2)."""

import numpy as np
import pytest

from revsub.kernel import limit_weight, tension_sequence, vertex_limit_masks

GRID = np.concatenate([np.linspace(-1.0, 1.0, 41), np.linspace(1.0, 100.0, 60)[1:]])


@pytest.mark.parametrize("alpha0", GRID)
def test_theorem_1_recurrence_is_the_halved_knot_spacing(alpha0):
    # α_k = cos(θ0 / 2^k) (trigonometric) or cosh(θ0 / 2^k) (hyperbolic).
    seq = tension_sequence(alpha0, 30)
    k = np.arange(31)
    if alpha0 <= 1:
        exact = np.cos(np.arccos(alpha0) / 2.0**k)
    else:
        exact = np.cosh(np.arccosh(alpha0) / 2.0**k)
    assert np.allclose(seq, exact, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("alpha0", GRID[GRID != 1.0])
def test_theorem_2_rate_bound(alpha0):
    seq = tension_sequence(alpha0, 25)
    ratio = (1.0 - seq) / (1.0 - alpha0)
    k = np.arange(26)
    assert np.all(ratio >= 0)
    assert np.all(ratio <= 2.0**-k * (1 + 1e-12))
    # σ[α] of eq. (10) is the ratio of consecutive defects and lies in [0, 1/2].
    sigma = 1.0 / (2.0 + np.sqrt(2.0) * np.sqrt(1.0 + seq[:-1]))
    defect = 1.0 - seq
    nz = np.abs(defect[:-1]) > 1e-9
    assert np.allclose(defect[1:][nz] / defect[:-1][nz], sigma[nz], rtol=1e-6)


def test_limit_weight_special_values_and_eq17():
    assert limit_weight(1.0) == pytest.approx(1 / 6, abs=1e-17)
    assert limit_weight(-1.0) == pytest.approx(0.25, abs=1e-16)
    for m in (3, 4, 6, 12, 64):
        b = 2 * np.pi / m
        eq17 = (b - np.sin(b)) / (4 * b * np.sin(b / 2) ** 2)
        assert limit_weight(np.cos(b)) == pytest.approx(eq17, rel=1e-13)


def test_limit_weight_is_smooth_across_alpha_one():
    # No cancellation near α = 1: the series branch meets the closed forms smoothly.
    a = 1.0 + np.linspace(-0.6, 0.6, 20001)
    w = limit_weight(a)
    assert np.all(np.abs(np.diff(w, 2)) < 1e-9)
    assert np.all(np.diff(w) < 0)  # higher tension: the curve clings to the polygon


def test_product_method_agrees_with_closed_form_for_uniform_tension():
    a = np.concatenate([GRID, [1e3, 1e6, 1e12]])
    lim, tan = vertex_limit_masks(a, a)
    w = limit_weight(a)
    assert np.abs(lim[:, 0] - w).max() < 5e-16
    assert np.abs(lim[:, 2] - w).max() < 5e-16
    assert np.abs(lim.sum(axis=1) - 1).max() < 1e-15
    assert np.abs(tan - np.array([-0.5, 0.0, 0.5])).max() < 1e-14 * np.abs(tan).max()


def test_limit_weight_for_huge_tensions():
    # w = (sinh θ − θ)/(4θ sinh²(θ/2)) = 1/(2θ) · (1 + O(θ/α)): no overflow up to the float limit
    with np.errstate(all="raise"):
        for a in (1e100, 1e200, 1e305, 1e306, 1.7e308):
            assert limit_weight(a) == pytest.approx(1 / (2 * np.arccosh(a)), rel=1e-14)
