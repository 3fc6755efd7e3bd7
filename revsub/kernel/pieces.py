"""The limit curve in closed form, span by span, and the measures of its revolve by quadrature.

The curve scheme's limit over a span of uniform tension α is a piece of the L-spline of the
paper's section 1 (Morin, Warren and Weimer 2001, eqs. 1–7): with α = cos θ (trigonometric),
1 (cubic) or cosh θ (hyperbolic), the piece lies in span{1, s, cos θs, sin θs}, {1, s, s², s³}
or {1, s, cosh θs, sinh θs} in the span's own parameter s ∈ [0, 1], and is
``q₋₁ N(s + 1) + q₀ N(s) + q₁ N(s − 1) + q₂ N(s − 2)`` of the span's four control points, N the
C² basis function of that space supported on [−2, 2] (`basis_coefficients`). At a vertex
between segments of different tension (section 2.2) the scheme abandons the basis functions:
there the span is still in its space on each level-k segment [2^-k, 2^-k+1] away from the
vertex (from level k on only the uniform rules reach it), given by the level-k control points
next to the vertex, which `limit_integrals` follows down 40 levels with the local 5-point rule
(`_mixed_pieces`); the last 2^-40 of the span is its chord. An interpolated end is the uniform
rule applied to the polygon reflected through its end point (the fixed end point is what the
uniform vertex rule gives there), so its spans are uniform pieces too.

`limit_integrals` integrates V = π ∫ x² dz and A = 2π ∫ x |p'| ds over every piece by adaptive
Gauss–Legendre quadrature: each interval's 8-point rule against the sum of its halves' rules,
halves bisected again until the estimated error of the halves' result is below ``rtol``
(default 1e-12) of the total, in proportion to the interval's share of the curve's parameter.
The difference overestimates the halves' error (it is the whole rule's: an analytic
integrand's error falls by about 2^-16 when the interval is halved); from the second level on
it is scaled by the rate observed from the parent's difference, never above 1 (a kink's rate,
about 1/4, gains nearly nothing). On the 100,000-point zigzag this kept one bisection of
three: 6.5 M → 4.2 M evaluations, the area 8e-15 from the tighter result, its estimate honest
(tests/test_limit_measures.py checks it against a fixed fine rule). The area's integrand
x·sqrt(x'² + z'²) has complex singularities close to the span where the curve turns sharply
(a zigzag profile's turns), which no fixed rule would meet; the bisection finds them.

Tests: tests/test_limit_measures.py holds these pieces to the scheme's own limit points at
dyadic parameters (tensions from −1 to 1e12, both end rules, closed polygons) and the measures
to an independent Romberg extrapolation of dense exact limit points (zigzag profiles of 200
and 2,000 points, mixed tensions, a region's area): agreement to 1e-13 asserted, a few 1e-15
measured; tests/test_limit_profile.py to the sphere's, torus's, cylinder's and cone's
formulas.
"""

from __future__ import annotations

import numpy as np

from .tension import update_tension

#: levels the pieces next to a vertex between different tensions are followed down
MIXED_LEVELS = 40
#: bisections of one interval at most (2^-48 of a span: below every coordinate's rounding)
MAX_DEPTH = 48

#: the 8-point Gauss–Legendre rule on [−1, 1], as numpy.polynomial.legendre.leggauss(8) gives
#: it to the bit (tests/test_limit_measures.py): written out, since importing numpy.polynomial
#: costs every check some 5 ms
_X8 = np.array([-0.9602898564975362, -0.7966664774136267, -0.525532409916329,
                -0.18343464249564978, 0.18343464249564978, 0.525532409916329,
                0.7966664774136267, 0.9602898564975362])
_W8 = np.array([0.10122853629037706, 0.22238103445337443, 0.3137066458778869,
                0.36268378337836166, 0.36268378337836166, 0.3137066458778869,
                0.22238103445337443, 0.10122853629037706])
_X8, _W8 = 0.5 * (_X8 + 1.0), 0.5 * _W8  # on [0, 1]
#: nodes of one interval's rule and its two halves' rules, in units of the interval
_NODES = np.concatenate([_X8, 0.5 * _X8, 0.5 + 0.5 * _X8])
#: (24, 3): the weights of the whole interval's rule and of each half's, over _NODES
_WEIGHTS = np.zeros((24, 3))
_WEIGHTS[:8, 0] = _W8
_WEIGHTS[8:16, 1] = 0.5 * _W8
_WEIGHTS[16:, 2] = 0.5 * _W8


def signed_theta2(alpha) -> np.ndarray:
    """γ of the piece's space for initial tension α ≥ −1: −θ² for α = cos θ (trigonometric),
    +θ² for α = cosh θ (hyperbolic), 0 for α = 1; θ by the half-angle forms of
    `revsub.kernel.tension.limit_weight` (accurate near α = 1). (B,) float64."""
    a = np.asarray(alpha, dtype=np.float64)
    one_minus = 1.0 - a
    half = np.sqrt(np.abs(one_minus) * 0.5)
    theta = np.where(one_minus >= 0, 2.0 * np.arcsin(np.minimum(half, 1.0)),
                     2.0 * np.arcsinh(half))
    return np.where(one_minus >= 0, -theta * theta, theta * theta)


# Series of U(s) = (C(s) − 1)/γ and T(s) = (S(s) − s)/γ, C = cosh √γ s, S = sinh(√γ s)/√γ
# (cos and sin for γ < 0): U = s² Σ (γs²)^k / (2k + 2)!, T = s³ Σ (γs²)^k / (2k + 3)!; for
# |γ| ≤ 1 twenty terms leave less than 1e-40
_TERMS = 20
_U = [1.0 / float(np.prod(np.arange(1, 2 * k + 3, dtype=float))) for k in range(_TERMS)]
_T = [1.0 / float(np.prod(np.arange(1, 2 * k + 4, dtype=float))) for k in range(_TERMS)]


def _horner(coeffs, y):
    acc = np.full_like(y, coeffs[-1])
    for c in reversed(coeffs[:-1]):
        acc *= y
        acc += c
    return acc


def _functions(g, s, order: int):
    """The space's four functions and their derivatives up to ``order`` at s, for γ = g:
    (order + 1, ..., 4) float64 over the broadcast shape of g and s. |γ| ≤ 1: {1, s, U, T}
    (their series; exactly {1, s, s²/2, s³/6} at γ = 0); γ < −1: {1, s, cos θs, sin θs};
    γ > 1: {1, s, e^{θ(s−1)}, e^{−θs}} (bounded for any θ)."""
    g, s = np.broadcast_arrays(np.asarray(g, dtype=np.float64), np.asarray(s, dtype=np.float64))
    out = np.zeros((order + 1, *g.shape, 4))
    out[0, ..., 0] = 1.0
    out[0, ..., 1] = s
    if order >= 1:
        out[1, ..., 1] = 1.0
    small = np.abs(g) <= 1.0
    trig = g < -1.0
    hyp = g > 1.0
    if small.any():
        gs, ss = g[small], s[small]
        y = gs * ss * ss
        su = _horner(_U, y) * ss * ss  # U
        st = _horner(_T, y) * ss * ss * ss  # T
        sS = ss + gs * st  # S = U' = s + γT
        sC = 1.0 + gs * su  # C = U'' = 1 + γU
        vals = [(su, st), (sS, su), (sC, sS)]
        for r in range(order + 1):
            out[r, small, 2], out[r, small, 3] = vals[r]
    if trig.any():
        th = np.sqrt(-g[trig])
        c, sn = np.cos(th * s[trig]), np.sin(th * s[trig])
        vals = [(c, sn), (-th * sn, th * c), (-th * th * c, -th * th * sn)]
        for r in range(order + 1):
            out[r, trig, 2], out[r, trig, 3] = vals[r]
    if hyp.any():
        th = np.sqrt(g[hyp])
        e1, e2 = np.exp(th * (s[hyp] - 1.0)), np.exp(-th * s[hyp])
        vals = [(e1, e2), (th * e1, -th * e2), (th * th * e1, th * th * e2)]
        for r in range(order + 1):
            out[r, hyp, 2], out[r, hyp, 3] = vals[r]
    return out


def basis_coefficients(g) -> np.ndarray:
    """The basis function N of each γ in g (B,): (B, 2, 4) float64, the coefficients of its
    pieces P0(s) = N(s) and P1(s) = N(s + 1), s ∈ [0, 1], in the functions of `_functions`.

    N is even, C² and zero with two derivatives at ±2, and its translates sum to one:
    P1, P1', P1'' vanish at 1; P0 and P1 meet with two derivatives (P0(1) = P1(0), ...);
    P0'(0) = 0; N(0) + 2N(1) = 1. Eight linear conditions on eight coefficients."""
    g = np.atleast_1d(np.asarray(g, dtype=np.float64))
    at0 = _functions(g, 0.0, 2)  # (3, B, 4)
    at1 = _functions(g, 1.0, 2)
    m = np.zeros((g.shape[0], 8, 8))
    rhs = np.zeros((g.shape[0], 8))
    for r in range(3):
        m[:, r, 4:] = at1[r]
        m[:, 3 + r, :4] = at1[r]
        m[:, 3 + r, 4:] = -at0[r]
    m[:, 6, :4] = at0[1]
    m[:, 7, :4] = at0[0]
    m[:, 7, 4:] = 2.0 * at0[0]
    rhs[:, 7] = 1.0
    return np.linalg.solve(m, rhs[..., None])[..., 0].reshape(-1, 2, 4)


def span_basis(g, coef, s, order: int = 1) -> np.ndarray:
    """The weights of a span's four control points (q₋₁, q₀, q₁, q₂) at s and their
    derivatives: (order + 1, ..., 4) float64, for γ g and `basis_coefficients` coef (..., 2, 4)
    broadcast against s: N(s + 1) = P1(s), N(s) = P0(s), N(s − 1) = P0(1 − s),
    N(s − 2) = P1(1 − s)."""
    f = _functions(g, s, order)
    r = _functions(g, 1.0 - np.asarray(s, dtype=np.float64), order)
    c0, c1 = coef[..., 0, :], coef[..., 1, :]
    out = np.empty((order + 1, *np.broadcast_shapes(np.shape(g), np.shape(s)), 4))
    for k in range(order + 1):
        sign = -1.0 if k % 2 else 1.0  # d/ds of a function of 1 − s
        out[k, ..., 0] = np.einsum("...j,...j->...", f[k], c1)
        out[k, ..., 1] = np.einsum("...j,...j->...", f[k], c0)
        out[k, ..., 2] = sign * np.einsum("...j,...j->...", r[k], c0)
        out[k, ..., 3] = sign * np.einsum("...j,...j->...", r[k], c1)
    return out


def _padded(points, tensions, closed: bool, rule: str):
    """The polygon with two points more at each end, the points of the infinite polygon whose
    uniform subdivision the scheme's is (closed: wrapped; an interpolated end: reflected
    through the end point, tensions mirrored; an extended end: nothing is needed beyond it),
    its segments' tensions, and the spans (indices into it) that make up the curve's domain.
    Returns (E (m + 4, 2), TE (m + 3,), first, stop): spans first..stop − 1, span i from E[i]
    to E[i + 1]."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(tensions, dtype=np.float64)
    n = p.shape[0]
    if closed:
        if n >= 2:  # wrapped by copies of the ends (as the indices mod n below, faster)
            return (np.concatenate([p[n - 2 :], p, p[:2]]), np.concatenate([t[n - 2 :], t, t[:1]]),
                    2, n + 2)
        idx = np.arange(-2, n + 2) % n
        tidx = np.arange(-2, n + 1) % n
        return p[idx], t[tidx], 2, n + 2
    if rule == "extend":
        # the domain runs from points[1] to points[-2]; a span's neighbours are real points
        E = np.concatenate([np.full((2, 2), np.nan), p, np.full((2, 2), np.nan)])
        TE = np.concatenate([np.full(2, np.nan), t, np.full(2, np.nan)])
        return E, TE, 3, n
    # interpolate: the reflections through each end, applied as often as a short polygon needs
    # (only the two virtual points and segments beyond each end; the rest is the polygon's)
    E = np.empty((n + 4, 2))
    TE = np.empty(n + 3)
    E[2 : n + 2] = p
    TE[2 : n + 1] = t[: n - 1]
    for k in (0, 1, n + 2, n + 3):
        E[k] = _reflected(p, k - 2)
    for k in (0, 1, n + 1, n + 2):  # segment j = k − 2 runs from virtual point j to j + 1
        TE[k] = t[_reflected_segment(n, k - 2)]
    return E, TE, 2, n + 1


def _reflected(p, j):
    """Virtual point j of an open polygon reflected through its end points (j may be outside
    0..n − 1): 2 p0 − p(−j) before it, 2 p(n−1) − p(2(n − 1) − j) after it."""
    n = p.shape[0]
    if 0 <= j < n:
        return p[j]
    if j < 0:
        return 2.0 * p[0] - _reflected(p, -j)
    return 2.0 * p[-1] - _reflected(p, 2 * (n - 1) - j)


def _reflected_segment(n, j):
    """The real segment whose tension virtual segment j (from point j to j + 1) carries."""
    while not 0 <= j < n - 1:
        j = -j - 1 if j < 0 else 2 * (n - 1) - j - 1
    return j


def limit_integrals(points, tensions, *, closed: bool, rule: str, first: int | None = None,
                    stop: int | None = None, rtol: float = 1e-12, region: bool = False):
    """(V, A, error) of the limit curve of a polygon: V = π ∫ x² dz (signed, along the
    curve's direction) and A = 2π ∫ x |p'| ds, the volume swept by the region between the
    curve and the axis and the area of the surface of revolution of the curve, and the
    estimated error of each (2,) float64 (the sum of the accepted intervals' estimates).

    points (m, 2) float64 (x, z); tensions (m_seg,) float64 initial tensions; closed, rule
    (``"interpolate"`` | ``"extend"``) as for `revsub.kernel.curve.subdivide_curve`. ``first``
    and ``stop``: only spans first..stop − 1 of the polygon (span i from point i to i + 1; a
    closed polygon's π-profile half), else the whole domain. ``rtol``: the error estimate of
    each integral held below rtol of the sum of its contributions' magnitudes. ``region``:
    (V, A, R, error (3,)) with R = ∫ x dz (signed), the area a closed curve bounds."""
    p = np.asarray(points, dtype=np.float64)
    E, TE, lo, hi = _padded(p, tensions, closed, rule)
    if first is not None:
        lo, hi = first + 2, stop + 2
    spans = np.arange(lo, hi)
    left, right = TE[lo - 1 : hi - 1], TE[lo + 1 : hi + 1]  # TE[spans ∓ 1], as slices
    here = TE[lo:hi]
    mixed_start = left != here  # the vertex at the span's start joins different tensions
    mixed_end = right != here
    uni = ~(mixed_start | mixed_end)
    # every piece as a base point and its control points' offsets from it: a span's
    # derivative is then a sum of small offsets, not of coordinates far from the origin
    # (a 100,000-point profile's z reaches 1e5 over spans of length 1)
    q = np.stack([E[lo - 1 : hi - 1], E[lo:hi], E[lo + 1 : hi + 1], E[lo + 2 : hi + 2]],
                 axis=1)  # (S, 4, 2): E[spans − 1 … spans + 2]
    if uni.all():  # the common case: no copies by a mask
        base = [E[lo:hi].copy()]  # not a view of q, which the next line changes
        q -= base[0][:, None]
        Q = [q]
        one = here.min() == here.max()  # one tension: its γ computed once
        G = [np.full(here.shape, signed_theta2(here[0])) if one else signed_theta2(here)]
    else:
        base = [q[uni, 1]]
        Q = [q[uni] - base[0][:, None]]
        G = [signed_theta2(here[uni])]
    share = [np.ones(int(uni.sum()))]
    sign = [np.ones(int(uni.sum()))]
    chords = []
    for at_start in (True, False):
        which = np.flatnonzero(mixed_start if at_start else mixed_end)
        if not which.size:
            continue
        s = spans[which]
        far_mixed = (mixed_end if at_start else mixed_start)[which]
        if at_start:  # the vertex s, the span to its right, read forward
            win = np.stack([E[s - 1], E[s], E[s + 1], E[s + 2]], axis=1)
            ta, tb, tc = TE[s - 1], TE[s], TE[s + 1]
            direction = 1.0
        else:  # the vertex s + 1, the span to its left, read backward
            win = np.stack([E[s + 2], E[s + 1], E[s], E[s - 1]], axis=1)
            ta, tb, tc = TE[s + 1], TE[s], TE[s - 1]
            direction = -1.0
        pb, pq, pg, psh, chord = _mixed_pieces(win, ta, tb, tc, far_mixed)
        base.append(pb)
        Q.append(pq)
        G.append(pg)
        share.append(psh)
        sign.append(np.full(pg.shape[0], direction))
        chords.append((chord, direction))
    Q, base, G, share, sign = (x[0] if len(x) == 1 else np.concatenate(x)
                               for x in (Q, base, G, share, sign))
    out, err = _integrate(base, Q, G, share, sign, rtol, region)
    for (a, b), direction in chords:  # the last 2^-MIXED_LEVELS of a span: its chord
        x0, z0, x1, z1 = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
        out[0] += direction * np.pi * float(np.sum((x0 * x0 + x0 * x1 + x1 * x1) * (z1 - z0))) / 3.0
        out[1] += np.pi * float(np.sum((x0 + x1) * np.hypot(x1 - x0, z1 - z0)))
        out[2] += direction * 0.5 * float(np.sum((x0 + x1) * (z1 - z0)))
    if region:
        return out[0], out[1], out[2], err
    return out[0], out[1], err[:2]


def _mixed_pieces(win, ta, tb, tc, far_mixed):
    """The pieces of spans next to a vertex between different tensions, read from that vertex
    into the span: win (B, 4, 2) the level-0 points v − 1, v, v + 1, v + 2 in that order, ta
    the tension of the segment behind v, tb the span's, tc the next one's; far_mixed (B,)
    whether the span's other end is such a vertex too (then this side stops at the middle).
    Returns (base (P, 2), Q (P, 4, 2), γ (P,), share (P,), (start (B, 2), end (B, 2))): the
    pieces' control points (offsets from base, the vertex at each level: followed as
    offsets, which shrink with the level and keep their relative precision) and spaces,
    their lengths in the span's parameter, and the chord left over at the vertex (from its
    limit point to the deepest piece's start)."""
    # level 1: indices −1..3 around v (edge, vertex v, edge, vertex v + 1, edge)
    a, b, c = update_tension(ta), update_tension(tb), update_tension(tc)
    ua, ub, uc = (1.0 / (4.0 + 4.0 * x) for x in (a, b, c))
    origin = win[:, 1]
    p_, p0, p1, p2 = (win[:, k] - origin for k in range(4))
    w = np.empty((win.shape[0], 5, 2))
    w[:, 0] = 0.5 * (p_ + p0)
    w[:, 1] = ua[:, None] * p_ + (1.0 - ua - ub)[:, None] * p0 + ub[:, None] * p1
    w[:, 2] = 0.5 * (p0 + p1)
    w[:, 3] = ub[:, None] * p0 + (1.0 - ub - uc)[:, None] * p1 + uc[:, None] * p2
    w[:, 4] = 0.5 * (p1 + p2)
    origin = origin + w[:, 1]
    w -= w[:, 1:2]
    g0 = signed_theta2(tb)
    Q, G, share, base = [], [], [], []
    for k in range(1, MIXED_LEVELS + 1):
        use = ~far_mixed if k == 1 else np.ones(win.shape[0], dtype=bool)
        Q.append(w[use, 1:5])  # the level-k segment [1, 2] from v: control points 0..3
        base.append(origin[use])
        G.append(g0[use] / 4.0**k)
        share.append(np.full(int(use.sum()), 0.5**k))
        if k == MIXED_LEVELS:
            break
        a, b = update_tension(a), update_tension(b)
        ua, ub = 1.0 / (4.0 + 4.0 * a), 1.0 / (4.0 + 4.0 * b)
        n = np.empty_like(w)
        n[:, 0] = 0.5 * (w[:, 0] + w[:, 1])
        n[:, 1] = (ua[:, None] * w[:, 0] + (1.0 - ua - ub)[:, None] * w[:, 1]
                   + ub[:, None] * w[:, 2])
        n[:, 2] = 0.5 * (w[:, 1] + w[:, 2])
        n[:, 3] = ub[:, None] * (w[:, 1] + w[:, 3]) + (1.0 - 2.0 * ub)[:, None] * w[:, 2]
        n[:, 4] = 0.5 * (w[:, 2] + w[:, 3])
        # recentred on the vertex every level: the offsets shrink with the window
        origin = origin + n[:, 1]
        w = n - n[:, 1:2]
    # at the deepest level the tensions are 1 to rounding: the cubic masks (1, 4, 1)/6
    start = origin + (w[:, 0] + 4.0 * w[:, 1] + w[:, 2]) / 6.0
    end = origin + (w[:, 1] + 4.0 * w[:, 2] + w[:, 3]) / 6.0
    return (np.concatenate(base), np.concatenate(Q), np.concatenate(G), np.concatenate(share),
            (start, end))


def _integrate(base, Q, G, share, sign, rtol, region=True):
    """Adaptive Gauss–Legendre over pieces: base (P, 2) and Q (P, 4, 2) the control points'
    offsets from it, G (P,) γ, share (P,)
    each piece's length in level-0 span units, sign (P,) ±1 for V (a piece read backward).
    Returns ([V, A, R], [error V, error A, error R]); R and its error zero unless ``region``
    (the volume and the area need not pay for it)."""
    total_share = float(share.sum())
    if G.size and G.min() == G.max():  # one tension throughout (the common case): no sort
        vals, inv = G[:1], np.zeros(G.shape[0], dtype=np.int64)
    else:
        vals, inv = np.unique(G, return_inverse=True)
    coef = basis_coefficients(vals) if vals.size else np.zeros((0, 2, 4))
    piece = np.arange(G.shape[0])
    lo = np.zeros(G.shape[0])
    width = np.ones(G.shape[0])
    out = np.zeros(3)
    err = np.zeros(3)
    tol = None
    whole = None  # after the first pass: each interval's rule, its parent's half
    parent = None  # after the first pass: each interval's parent's difference (I, 3)
    for depth in range(MAX_DEPTH + 1):
        if not piece.size:
            break
        if whole is None:
            res = _rules(base, Q, inv, vals, coef, piece, lo, width, sign, _NODES, _WEIGHTS,
                         region)
            whole, parts = res[..., 0], res[..., 1:]
        else:  # only the halves' rules are new
            parts = _rules(base, Q, inv, vals, coef, piece, lo, width, sign, _NODES[8:],
                           _WEIGHTS[8:, 1:], region)
        halves = parts[..., 0] + parts[..., 1]
        diff = np.abs(whole - halves)  # (I, 3)
        # |whole − halves| estimates the error of the whole interval's rule; the halves'
        # result, the one kept, is better by the rate the differences shrink at. Observed
        # from the parent's difference (half of it per child), and never taken above 1
        # (no gain): smooth integrands converge by ~2^-16 a bisection, a kink by ~1/4
        est = diff
        if parent is not None:
            with np.errstate(divide="ignore", invalid="ignore"):
                rate = np.where(parent > 0, 2.0 * diff / parent, 1.0)
            est = diff * np.minimum(rate, 1.0)
        if tol is None:  # the scale: the sum of the magnitudes (V may cancel along a curve)
            scale = [np.abs(np.ascontiguousarray(halves[:, j])).sum() for j in range(3)]
            tol = rtol * np.maximum(scale, np.finfo(float).tiny)
        allow = (share[piece] * width / total_share)[:, None] * tol
        ok = np.all(est <= allow, axis=1) | (depth == MAX_DEPTH)
        # column by column: numpy sums a contiguous 1-D array pairwise, but a reduction along
        # the rows of an (I, 3) array one row after another (an error growing with I)
        out += [np.ascontiguousarray(halves[ok, j]).sum() for j in range(3)]
        err += [np.ascontiguousarray(est[ok, j]).sum() for j in range(3)]
        parent = np.repeat(diff[~ok], 2, axis=0)
        piece, lo, width = piece[~ok], lo[~ok], width[~ok]
        whole = parts[~ok].transpose(0, 2, 1).reshape(-1, 3)  # (2I, 3): the children's rules
        piece = np.repeat(piece, 2)
        width = np.repeat(0.5 * width, 2)
        lo = np.repeat(lo, 2) + np.tile([0.0, 1.0], lo.shape[0]) * width
    return out, err


#: intervals per block of `_rules`
_CHUNK = 2048


def _rules(base, Q, inv, vals, coef, piece, lo, width, sign, nodes, weights, region):
    """Rules over every interval: (I, 3, R) float64, [V, A, R] × the R columns of ``weights``
    (N, R) over ``nodes`` (N,) in units of the interval (`_NODES`, `_WEIGHTS`: the interval's
    8-point rule and its halves'). Every interval of one pass has the same width."""
    # intervals sharing a space and a position share their basis weights: group them
    w = float(width[0])
    scale = round(1.0 / w)
    kid = inv[piece].astype(np.int64) * scale + np.rint(lo * scale).astype(np.int64)
    if kid.size and kid.min() == kid.max():  # one group (a first pass of one tension): no sort
        keys, kinv = kid[:1], np.zeros(kid.shape[0], dtype=np.int64)
    else:
        keys, kinv = np.unique(kid, return_inverse=True)
        kinv = kinv.ravel()
    g_of, lo_of = keys // scale, (keys % scale) * w
    res = np.empty((piece.shape[0], 3, weights.shape[1]))
    if keys.shape[0] <= 64:
        if keys.shape[0] == 1:
            groups = [np.arange(piece.shape[0])]
        else:
            order = np.argsort(kinv, kind="stable")
            bounds = np.searchsorted(kinv[order], np.arange(keys.shape[0] + 1))
            groups = [order[bounds[k] : bounds[k + 1]] for k in range(keys.shape[0])]
        for k, rows in enumerate(groups):
            gi = int(g_of[k])
            B = span_basis(vals[gi], coef[gi], lo_of[k] + w * nodes)  # (2, N, 4): d/ds too
            bv, bd = np.ascontiguousarray(B[0].T), np.ascontiguousarray(B[1].T)
            for c in range(0, rows.shape[0], _CHUNK):  # temporaries that stay in the cache
                r = rows[c : c + _CHUNK]
                q, b = Q[piece[r]], base[piece[r]]
                res[r] = _sums(b[:, :1] + q[..., 0] @ bv, b[:, 1:] + q[..., 1] @ bv,
                               q[..., 0] @ bd, q[..., 1] @ bd, w, sign[piece[r]], weights,
                               region)
        return res
    s = lo_of[:, None] + w * nodes  # (K, N)
    B = span_basis(vals[g_of][:, None], coef[g_of][:, None], s)  # (2, K, N, 4)
    for start in range(0, piece.shape[0], _CHUNK):
        rows = slice(start, start + _CHUNK)
        kk = kinv[rows]
        q, b = Q[piece[rows]], base[piece[rows]]
        x = b[:, :1] + np.einsum("inj,ij->in", B[0][kk], q[..., 0])
        z = b[:, 1:] + np.einsum("inj,ij->in", B[0][kk], q[..., 1])
        dx = np.einsum("inj,ij->in", B[1][kk], q[..., 0])
        dz = np.einsum("inj,ij->in", B[1][kk], q[..., 1])
        res[rows] = _sums(x, z, dx, dz, w, sign[piece[rows]], weights, region)
    return res


def _sums(x, z, dx, dz, width, sign, weights, region=True):
    """(I, 3, R) from the values x, z (I, N) and derivatives d/ds at the intervals' nodes,
    the width of every interval and sign (I,): ∫ π x² z' ds, ∫ 2π x |p'| ds and ∫ x z' ds
    (the first and last times sign) by each of the R rules of ``weights`` (N, R); the last
    zero unless ``region``."""
    dx *= dx
    dz2 = dz * dz
    dx += dz2
    np.sqrt(dx, out=dx)
    dx *= x  # x |p'|
    out = np.empty((x.shape[0], 3, weights.shape[1]))
    if region:
        np.multiply(x, dz, out=dz2)  # x z' (dz2 reused)
        out[:, 2] = (dz2 @ weights) * width
        out[:, 2] *= sign[:, None]
    else:
        out[:, 2] = 0.0
    x *= x
    x *= dz  # x² z'
    out[:, 0] = (x @ weights) * (np.pi * width)
    out[:, 0] *= sign[:, None]
    out[:, 1] = (dx @ weights) * (2.0 * np.pi * width)
    return out
