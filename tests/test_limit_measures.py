"""The exact limit surface's volume and area (`revsub.kernel.pieces`, used by
`revsub.kernel.profile.limit_measures` and ``revsub check``): the closed-form pieces against the
scheme's own limit points, and the measures against an independent computation, a Romberg
extrapolation over three fine levels of exact limit points (the polygon of level-K limit
points misses the curve's measures by c₂h² + c₄h⁴ + O(h⁶), h = 2^-K)."""

import numpy as np
import pytest

from revsub.kernel.curve import limit_curve, subdivide_curve
from revsub.kernel.pieces import (
    _padded,
    basis_coefficients,
    limit_integrals,
    signed_theta2,
    span_basis,
)
from revsub.kernel.profile import limit_measures
from revsub.kernel.revolve import profile_polygon
from revsub.kernel.tension import limit_weight

TENSIONS = [-1.0, -0.7, 0.2, 1.0 - 1e-6, 1.0, 1.0 + 1e-7, 1.9, 10.0, 1e6, 1e12]


def _polygon_measures(s, closed):
    """π Σ (x₀² + x₀x₁ + x₁²)/3 Δz and π Σ (x₀ + x₁) |Δ| of a polygon of (x, z) points."""
    b = np.roll(s, -1, axis=0) if closed else s[1:]
    a = s if closed else s[:-1]
    x0, z0, x1, z1 = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    return np.array([np.pi * np.sum((x0 * x0 + x0 * x1 + x1 * x1) * (z1 - z0)) / 3.0,
                     np.pi * np.sum((x0 + x1) * np.hypot(x1 - x0, z1 - z0))])


def _romberg(samples_at, level):
    """Two Richardson steps over the limit points at levels level, level + 1, level + 2:
    (estimate, the one-step estimate at the finest level) — their difference shows how far
    the reference itself has converged."""
    s = samples_at(level + 2)
    m = [_polygon_measures(s[::4], True), _polygon_measures(s[::2], True),
         _polygon_measures(s, True)]
    r1 = [(4.0 * m[1] - m[0]) / 3.0, (4.0 * m[2] - m[1]) / 3.0]
    return (16.0 * r1[1] - r1[0]) / 15.0, r1[1]


def _zigzag(n):
    """The profile of benchmarks/parser_speed.py: x climbing 1.25 … 7.25 and dropping back
    every seven points, z rising by 1 a point, both ends on the axis."""
    return np.array([(0.0, 0.0)] + [(1 + i % 7 + 0.25, i + 1.0) for i in range(n - 2)]
                    + [(0.0, n - 1.0)])


@pytest.mark.parametrize("alpha", TENSIONS)
def test_basis_is_the_schemes_limit_mask(alpha):
    """N(1) of each tension's basis function is the limit weight of the vertex mask (the
    closed form of docs/limit-points.md), and the four weights of a span sum to one."""
    g = signed_theta2(np.array([alpha]))
    coef = basis_coefficients(g)[0]
    s = np.linspace(0.0, 1.0, 33)
    w = span_basis(g[0], coef, s)
    assert w[0, 0, 0] == pytest.approx(limit_weight(alpha), abs=1e-15)
    assert np.abs(w[0].sum(axis=-1) - 1.0).max() < 1e-14
    assert np.abs(w[1].sum(axis=-1)).max() < 1e-12 * max(1.0, abs(g[0]))


@pytest.mark.parametrize("alpha", TENSIONS)
@pytest.mark.parametrize("closed, rule", [(False, "interpolate"), (False, "extend"),
                                          (True, "interpolate")])
def test_pieces_are_the_schemes_limit_points(alpha, closed, rule):
    """Every span's closed-form piece at the dyadic parameters j/64 is the scheme's level-6
    limit point there (subdivision, then the exact limit masks), for every tension and end."""
    rng = np.random.default_rng(7)
    n = 9
    p = rng.uniform(0.0, 5.0, (n, 2))
    t = np.full(n if closed else n - 1, alpha)
    level = 6
    pk, tk = subdivide_curve(p, t, level, closed=closed, ends=rule)
    lp, _ = limit_curve(pk, tk, closed=closed, ends=rule)
    E, _, lo, hi = _padded(p, t, closed, rule)
    g = signed_theta2(np.array([alpha]))
    w = span_basis(g[0], basis_coefficients(g)[0], np.arange(2**level + 1) / 2**level)[0]
    worst = 0.0
    for k, i in enumerate(range(lo, hi)):
        piece = w @ np.stack([E[i - 1], E[i], E[i + 1], E[i + 2]])
        idx = np.arange(k * 2**level, (k + 1) * 2**level + 1) % lp.shape[0]
        worst = max(worst, float(np.abs(piece - lp[idx]).max()))
    assert worst < 1e-14 * 5.0 * 4


@pytest.mark.parametrize("n", [200, 2000])
def test_zigzag_measures_against_romberg(n):
    """The hard case of issue 18: a zigzag profile of many points (its sharp turns put the
    area integrand's complex singularities near the real span). The measures agree with the
    Romberg extrapolation of 1,024-4,096 exact limit points a span to 1e-13 relative, and the
    reference has itself converged that far. The two-level Richardson this replaced, at the
    level it used for 100,000 points (16 samples a span), was 3.5e-7 off."""
    pts = _zigzag(n)
    v, a, err = limit_measures(pts, np.ones(n - 1), kind="axis", poles="pi",
                               ends="interpolate", with_error=True)
    poly, ptens, _, rule = profile_polygon(pts, np.ones(n - 1), "axis", "pi",
                                                "interpolate")

    def half(level):  # the limit points from pole to pole, the poles on the axis
        pk, tk = subdivide_curve(poly, ptens, level, closed=True, ends=rule)
        lp, _ = limit_curve(pk, tk, closed=True, ends=rule)
        s = lp[: (n - 1) * 2**level + 1].copy()
        s[0, 0] = s[-1, 0] = 0.0
        return s

    ref, coarser = _romberg(half, 10)
    ref = np.abs(ref)
    assert np.all(np.abs(np.abs(coarser) - ref) <= 1e-13 * ref)  # the reference converged
    assert abs(v - ref[0]) <= 1e-13 * ref[0]
    assert abs(a - ref[1]) <= 1e-13 * ref[1]
    assert np.all(err <= 1e-12 * np.array([v, a]))  # the quadrature's own estimate
    # the old method at 16 samples a span is visibly worse: the test can tell them apart
    s = half(4)
    old = (4.0 * _polygon_measures(s, True) - _polygon_measures(s[::2], True)) / 3.0
    assert abs(abs(old[1]) - ref[1]) > 1e-9 * ref[1]


@pytest.mark.parametrize("n", [200, 3000])
def test_the_error_estimate_is_honest_and_within_its_bound(n):
    """The quadrature's estimate of its own error (the kept halves' rule, scaled by the rate
    its differences shrink at) bounds its actual error, against a fixed composite rule of 32
    8-point pieces a span (whose own error is some 2^-80 of the first rule's), up to the
    rounding of the sums; and it stays below 1e-12 of the measures."""
    from revsub.kernel.pieces import _padded, basis_coefficients, span_basis

    pts = _zigzag(n)
    v, a, err = limit_measures(pts, np.ones(n - 1), kind="axis", poles="pi",
                               ends="interpolate", with_error=True)
    poly, ptens, closed, rule = profile_polygon(pts, np.ones(n - 1), "axis", "pi",
                                                "interpolate")
    E, _, _, _ = _padded(poly, ptens, closed, rule)
    spans = np.arange(2, n + 1)  # pole to pole: spans 0 .. n − 2 of the padded polygon
    q = np.stack([E[spans - 1], E[spans], E[spans + 1], E[spans + 2]], axis=1)  # (S, 4, 2)
    x8, w8 = np.polynomial.legendre.leggauss(8)
    sub = 32
    s = ((np.arange(sub)[:, None] + 0.5 * (x8 + 1.0)) / sub).ravel()
    w = np.tile(0.5 * w8, sub) / sub
    B = span_basis(0.0, basis_coefficients(0.0)[0], s)  # (2, N, 4): values, d/ds
    base = q[:, 1]  # offsets from the span's start: z reaches n, the spans are 1 long
    d = q - base[:, None]
    x = base[:, :1] + d[..., 0] @ B[0].T
    dx, dz = d[..., 0] @ B[1].T, d[..., 1] @ B[1].T
    ref_v = abs(np.pi * float(np.sum((x * x * dz) @ w)))
    ref_a = 2.0 * np.pi * float(np.sum((x * np.hypot(dx, dz)) @ w))
    rounding = 1e-15 * np.array([ref_v, ref_a])
    assert np.all(np.abs([v - ref_v, a - ref_a]) <= err + rounding)
    assert np.all(err <= 1e-12 * np.array([v, a]))


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("closed, rule", [(False, "interpolate"), (False, "extend"),
                                          (True, "interpolate")])
def test_mixed_tensions_against_romberg(seed, closed, rule):
    """Vertices between different tensions (the scheme's own rule there, whose pieces are
    followed level by level) and extreme tensions: the integrals agree with the Romberg
    extrapolation of level 11-13 limit points."""
    rng = np.random.default_rng(seed)
    n = 9
    p = np.c_[rng.uniform(1.0, 5.0, n), np.cumsum(rng.uniform(0.2, 1.0, n))]
    t = rng.choice([-1.0, 0.2, 1.0, 1.9, 10.0, 100.0], n if closed else n - 1)
    v, a, _ = limit_integrals(p, t, closed=closed, rule=rule)

    def samples(level):
        pk, tk = subdivide_curve(p, t, level, closed=closed, ends=rule)
        lp, _ = limit_curve(pk, tk, closed=closed, ends=rule)
        return lp

    if closed:
        ref, _ = _romberg(samples, 11)
    else:  # an open curve's polygon measures without the closing segment
        def m(s):
            return _polygon_measures(s, False)
        s = samples(13)
        r1 = [(4.0 * m(s[::2]) - m(s[::4])) / 3.0, (4.0 * m(s) - m(s[::2])) / 3.0]
        ref = (16.0 * r1[1] - r1[0]) / 15.0
    scale = _polygon_measures(np.abs(p), False)[1] + abs(ref[0])
    assert abs(v - ref[0]) <= 1e-13 * scale
    assert abs(a - ref[1]) <= 1e-13 * ref[1]


def test_region_area_against_romberg():
    """A partial revolve's flat faces: the area the zigzag's limit profile bounds with the
    axis (|∮ x dz|, `limit_region_area`) against the Romberg extrapolation of the shoelace
    areas of its exact limit points, to 1e-13."""
    from revsub.kernel.profile import limit_region_area

    n = 500
    pts = _zigzag(n)
    got = limit_region_area(pts, np.ones(n - 1), kind="axis", poles="pi", ends="interpolate")
    poly, ptens, _, rule = profile_polygon(pts, np.ones(n - 1), "axis", "pi", "interpolate")
    level = 12
    pk, tk = subdivide_curve(poly, ptens, level, closed=True, ends=rule)
    lp, _ = limit_curve(pk, tk, closed=True, ends=rule)
    s = lp[: (n - 1) * 2**level + 1].copy()
    s[0, 0] = s[-1, 0] = 0.0

    def shoelace(q):  # by trapezoids along z (no large products that cancel), summed pairwise
        x, z = q[:, 0], q[:, 1]
        return abs(float(np.sum((x[:-1] + x[1:]) * np.diff(z)))) / 2

    m = [shoelace(s[::4]), shoelace(s[::2]), shoelace(s)]
    r1 = [(4 * m[1] - m[0]) / 3, (4 * m[2] - m[1]) / 3]
    ref = (16 * r1[1] - r1[0]) / 15
    assert abs(r1[1] - ref) <= 1e-13 * ref
    assert abs(got - ref) <= 1e-13 * ref


def test_the_written_out_gauss_rule_is_numpys():
    """The 8-point rule kernel.pieces writes out (not to import numpy.polynomial) is
    leggauss(8)'s to the bit."""
    import revsub.kernel.pieces as pieces

    x, w = np.polynomial.legendre.leggauss(8)
    assert np.array_equal(0.5 * (x + 1.0), pieces._X8) and np.array_equal(0.5 * w, pieces._W8)
