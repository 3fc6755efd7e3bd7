"""The curve scheme: masks, circles (Figs. 2, 3, 5), precision, invariance and limit points."""

import numpy as np
import pytest

from revsub.kernel import curve_vertices, limit_curve, round_steps, subdivide_curve

RNG = np.random.default_rng(20010601)


def regular(m, radius=1.0, phase=0.3):
    th = phase + 2 * np.pi * np.arange(m) / m
    return radius * np.stack([np.cos(th), np.sin(th)], axis=1)


def test_uniform_cubic_mask_is_lane_riesenfeld():
    # α0 = 1: the mask of eq. (4), (1, 4, 6, 4, 1)/8, read off a unit impulse.
    p = np.zeros((12, 1))
    p[6] = 1.0
    out, tens = subdivide_curve(p, np.ones(12), 1, closed=True)
    assert np.allclose(tens, 1.0)
    np.testing.assert_allclose(out[10:15, 0], np.array([1, 4, 6, 4, 1]) / 8, atol=1e-16)
    assert np.abs(out[:10]).max() == 0 and np.abs(out[15:]).max() == 0


@pytest.mark.parametrize("alpha0", [-1.0, -0.3, 0.0, 0.5, 2.0, 10.0, 100.0])
def test_uniform_mask_is_eq7_with_updated_tension(alpha0):
    p = np.zeros((10, 1))
    p[5] = 1.0
    out, tens = subdivide_curve(p, np.full(10, alpha0), 1, closed=True)
    a1 = np.sqrt((1 + alpha0) / 2)  # eq. (8) first, then the mask of eq. (7) with α1
    mask = np.array([1, 2 + 2 * a1, 2 + 4 * a1, 2 + 2 * a1, 1]) / (4 + 4 * a1)
    np.testing.assert_allclose(out[8:13, 0], mask, atol=1e-16)
    np.testing.assert_allclose(tens, a1, rtol=1e-15)


def test_non_uniform_vertex_rule_eq13():
    p = np.zeros((8, 1))
    tens = np.ones(8)
    tens[3], tens[4] = 0.2, 1.9  # the segments left and right of vertex 4 (Fig. 4)
    a, b = np.sqrt(1.2 / 2), np.sqrt(2.9 / 2)
    for j, expected in (
        (3, 1 / (4 + 4 * a)),
        (4, 1 - 1 / (4 + 4 * a) - 1 / (4 + 4 * b)),
        (5, 1 / (4 + 4 * b)),
    ):
        p[:] = 0
        p[j] = 1
        out, _ = subdivide_curve(p, tens, 1, closed=True)
        assert out[8, 0] == pytest.approx(expected, abs=1e-16)


@pytest.mark.parametrize("m", range(3, 65))
def test_regular_polygon_converges_to_its_circle(m):
    beta = 2 * np.pi / m
    R = 1.7
    p = regular(m, R)
    for level in range(11):
        pk, tk = subdivide_curve(p, np.full(m, np.cos(beta)), level, closed=True)
        # every polygon of every level is regular: equal radii and equal sides
        r = np.linalg.norm(pk, axis=1)
        side = np.linalg.norm(pk - np.roll(pk, 1, axis=0), axis=1)
        assert np.ptp(r) <= 1e-13 * R
        assert np.ptp(side) <= 1e-13 * R
        lp, tg = limit_curve(pk, tk, closed=True)
        radius = np.linalg.norm(lp, axis=1)
        np.testing.assert_allclose(radius, R * np.sin(beta) / beta, rtol=1e-13)
        assert np.abs(np.einsum("ij,ij->i", tg, lp)).max() < 1e-11 * R  # tangent ⟂ radius
        if level == 0:
            continue
        # uniform parameterization: the limit points are equally spaced in angle
        ang = np.unwrap(np.arctan2(lp[:, 1], lp[:, 0]))
        assert np.ptp(np.diff(ang)) < 1e-12


def test_fig3_square_first_round_steps():
    sq = regular(4, 1.0, phase=0.0)
    lin, weighted, final = round_steps(sq, np.zeros(4))  # α0 = cos(2π/4) = 0, α1 = sqrt(1/2)
    side = lambda p: np.linalg.norm(p - np.roll(p, 1, axis=0), axis=1)  # noqa: E731
    # linear subdivision is a square with midpoints, not a regular octagon
    assert np.ptp(np.linalg.norm(lin, axis=1)) > 0.2
    for poly in (weighted, final):  # the 'stop sign' and p1 are regular octagons
        assert np.ptp(np.linalg.norm(poly, axis=1)) < 1e-15
        assert np.ptp(side(poly)) < 1e-15
    # with midpoint averaging instead (α1 = 1) the octagon would not be regular
    _, wrong, _ = round_steps(sq, np.ones(4))
    assert np.ptp(side(wrong)) > 0.05


def test_extended_ends_keep_circular_arcs():
    # Fig. 5: a portion of a regular 16-gon plus one extra point at each end -> a circular arc.
    m = 16
    beta = 2 * np.pi / m
    th = beta * np.arange(-1, 6)  # arc from 0 to 4β (a quarter circle), extended by one segment
    p = np.stack([np.cos(th), np.sin(th)], axis=1)
    for level in range(8):
        pk, tk = subdivide_curve(p, np.full(6, np.cos(beta)), level, ends="extend")
        assert pk.shape[0] == 2**level * (7 - 3) + 3
        lp, _ = limit_curve(pk, tk, ends="extend")
        np.testing.assert_allclose(np.linalg.norm(lp, axis=1), np.sin(beta) / beta, rtol=1e-13)
        ang = np.arctan2(lp[:, 1], lp[:, 0])
        assert ang[0] == pytest.approx(0.0, abs=1e-13)  # from the limit of points[1] …
        assert ang[-1] == pytest.approx(4 * beta, abs=1e-13)  # … to that of points[-2]
        cv, _ = curve_vertices(pk, tk, ends="extend")
        assert cv.shape == lp.shape
    # the interpolating rule cannot: its end has zero curvature
    pk, tk = subdivide_curve(p[1:-1], np.full(4, np.cos(beta)), 6)
    lp, _ = limit_curve(pk, tk)
    assert np.ptp(np.linalg.norm(lp, axis=1)) > 1e-3


def test_interpolating_ends_are_fixed():
    p = RNG.normal(size=(7, 3))
    t = RNG.uniform(-1, 10, 6)
    for level in range(5):
        pk, tk = subdivide_curve(p, t, level)
        assert np.array_equal(pk[0], p[0]) and np.array_equal(pk[-1], p[-1])
        lp, _ = limit_curve(pk, tk)
        assert np.array_equal(lp[0], p[0]) and np.array_equal(lp[-1], p[-1])


@pytest.mark.parametrize("closed", [True, False])
def test_linear_precision_and_affine_invariance(closed):
    n = 9
    t = RNG.uniform(-1, 20, n if closed else n - 1)
    # points on a line stay on it (any tensions): an affine combination of collinear points
    s = np.sort(RNG.uniform(0, 5, n))
    a, d = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.4, 1.2])
    line = a + s[:, None] * d
    pk, tk = subdivide_curve(line, t, 5, closed=closed)
    lp, tg = limit_curve(pk, tk, closed=closed)
    for q in (pk, lp):
        off = np.cross(q - a, d)
        assert np.abs(off).max() < 1e-13
    # tangents are differences of nearby points: their rounding error is about eps·|p|/spacing
    assert np.abs(np.cross(tg, d)).max() < 1e-10
    # uniform tension reproduces linear functions of the parameter exactly (open, interpolating)
    if not closed:
        lin = np.arange(n, dtype=float)[:, None] * 0.7 - 2.0
        pk, tk = subdivide_curve(lin, np.full(n - 1, 3.0), 4)
        lp, _ = limit_curve(pk, tk)
        np.testing.assert_allclose(
            lp[:, 0], np.linspace(-2.0, 0.7 * (n - 1) - 2.0, pk.shape[0]), atol=1e-13
        )
    # affine invariance with random tensions
    p = RNG.normal(size=(n, 3))
    A = RNG.normal(size=(3, 3))
    b = RNG.normal(size=3)
    p1, t1 = subdivide_curve(p @ A.T + b, t, 4, closed=closed)
    p2, _ = subdivide_curve(p, t, 4, closed=closed)
    np.testing.assert_allclose(p1, p2 @ A.T + b, atol=1e-12)
    l1, _ = limit_curve(p1, t1, closed=closed)
    l2, _ = limit_curve(p2, t1, closed=closed)
    np.testing.assert_allclose(l1, l2 @ A.T + b, atol=1e-12)


def test_rounds_compose():
    p = RNG.normal(size=(6, 2))
    t = RNG.uniform(-1, 5, 6)
    a, ta = subdivide_curve(*subdivide_curve(p, t, 2, closed=True), 3, closed=True)
    b, tb = subdivide_curve(p, t, 5, closed=True)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ta, tb)


@pytest.mark.parametrize(
    "closed,ends", [(True, "interpolate"), (False, "interpolate"), (False, "extend")]
)
def test_limit_points_are_level_invariant_with_non_uniform_tensions(closed, ends):
    n = 8
    p = RNG.normal(size=(n, 3))
    t = RNG.uniform(-1, 50, n if closed else n - 1)
    pk, tk = subdivide_curve(p, t, 2, closed=closed, ends=ends)
    pk2, tk2 = subdivide_curve(pk, tk, 2, closed=closed, ends=ends)
    l1, g1 = limit_curve(pk, tk, closed=closed, ends=ends)
    l2, g2 = limit_curve(pk2, tk2, closed=closed, ends=ends)
    idx = 4 * np.arange(l1.shape[0])  # vertex i of level k is vertex 4i of level k + 2
    np.testing.assert_allclose(l2[idx], l1, atol=1e-12)
    np.testing.assert_allclose(g2[idx], g1, atol=1e-9)


def test_limit_points_match_deep_subdivision():
    # The limit of vertices between segments of different tension: the product method against
    # more rounds of the scheme itself. Control points converge like 4^-k, so the distance to our
    # limit must fall 16-fold every two levels, down to rounding.
    p = np.random.default_rng(3).normal(size=(7, 2))
    t = np.array([-1.0, 0.0, 0.2, 1.9, 10.0, 100.0, 1.0])
    lp, _ = limit_curve(p, t, closed=True)
    err = {}
    for k in (14, 16, 18):
        deep, _ = subdivide_curve(p, t, k, closed=True)
        err[k] = np.abs(deep[:: 2**k] - lp).max()
    assert 12 < err[14] / err[16] < 20 and 8 < err[16] / err[18] < 20
    assert err[18] < 1e-10  # a wrong limit would stall at its own error instead


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="at least -1"):
        subdivide_curve(np.zeros((4, 2)), [0, 0, -1.5], 1)
    with pytest.raises(ValueError, match="shape"):
        subdivide_curve(np.zeros((4, 2)), [0, 0], 1)
    with pytest.raises(ValueError, match="finite"):
        subdivide_curve(np.array([[0, 0], [np.nan, 1]]), [1.0], 1)
    with pytest.raises(ValueError, match="at least 4"):
        subdivide_curve(np.zeros((3, 2)), [1, 1], 1, ends="extend")


def test_corner_tangents_vectorised_equal_the_loop():
    """The bisectors at corners (zero tangents at repeated points), all at once, equal the
    former loop over them (tests/curve_reference.py) to the bit: random polygons of repeated
    points, open and closed, every point one, tangents zero at random."""
    from curve_reference import _unit_tangents as _unit_tangents_loop

    from revsub.kernel.curve import _unit_tangents

    rng = np.random.default_rng(3)
    for _ in range(1500):
        n = int(rng.integers(1, 30))
        p = np.repeat(rng.normal(size=(n, 2)), rng.integers(1, 4, size=n), axis=0)
        if rng.random() < 0.1:
            p[:] = p[0]
        tg = rng.normal(size=p.shape)
        tg[rng.random(p.shape[0]) < 0.4] = 0.0
        for closed in (True, False):
            assert np.array_equal(_unit_tangents_loop(tg, p, closed=closed),
                                  _unit_tangents(tg, p, closed=closed), equal_nan=True)
