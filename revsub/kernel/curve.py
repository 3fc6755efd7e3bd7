"""The curve scheme (sections 1–2 of Morin, Warren and Weimer 2001).

A control polygon ``points`` (n, d) float64 in any dimension d carries one initial tension per
segment, ``tensions`` (n_seg,) float64 (n_seg = n for a closed polygon, n − 1 for an open one;
segment i runs from point i to point i + 1). One round of subdivision is:

1. update every segment's tension by eq. (8) — *before* the round;
2. edge points: the midpoint of every segment (the odd rows of eq. 11);
3. vertex points: the non-uniform rule of eq. (13),
   p'_0 = p_{-1}/(4+4α) + (1 − 1/(4+4α) − 1/(4+4α̂)) p_0 + p_1/(4+4α̂),
   with α, α̂ the updated tensions of the segments left and right of the vertex. With α = α̂ this
   is the uniform mask of eq. (7).

Each segment's two children inherit its updated tension.

Ends of open polygons (section 2.3):

- ``"interpolate"``: the end points stay fixed, the interior rules are unchanged (the limit has
  zero curvature at the ends).
- ``"extend"``: the first and the last segments are the extension of the polygon. Every round
  keeps only the half of each end segment that faces inwards (the new end point is the midpoint of
  the end segment), so the limit curve runs from the limit point of ``points[1]`` to that of
  ``points[-2]`` and an arc of a regular polygon stays an exact circular arc (Fig. 5).
  `subdivide_curve` returns the polygon with its (shrinking) end segments so that rounds compose;
  `curve_vertices` and `limit_curve` drop them.
"""

from __future__ import annotations

import numpy as np

from .tension import check_levels, check_output, check_tensions, update_tension

ENDS = ("interpolate", "extend")


def check_curve(points, tensions, closed: bool, ends: str):
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2:
        raise ValueError(f"points must have shape (n, d), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    n = p.shape[0]
    if ends not in ENDS:
        raise ValueError(f"ends must be one of {ENDS}, got {ends!r}")
    n_seg = n if closed else n - 1
    t = check_tensions(tensions)
    if t.ndim == 0:
        t = np.full(max(n_seg, 0), float(t))
    if t.shape != (n_seg,):
        raise ValueError(f"tensions must have shape ({n_seg},) for {n} points, got {t.shape}")
    minimum = 3 if closed else (4 if ends == "extend" else 2)
    if n < minimum:
        kind = "closed" if closed else f"open ({ends})"
        raise ValueError(f"a {kind} polygon needs at least {minimum} points, got {n}")
    return p, t


def subdivide_once(points: np.ndarray, tensions: np.ndarray, *, closed: bool, ends: str):
    """One round of the scheme. See the module docstring; returns (points, tensions)."""
    a = update_tension(tensions)
    n, d = points.shape
    u = 1.0 / (4.0 + 4.0 * a)  # the outer weight of eq. (13) for each segment
    if closed:
        prev_u = np.roll(u, 1)  # segment left of vertex i is segment i - 1
        nxt = np.roll(points, -1, axis=0)
        prv = np.roll(points, 1, axis=0)
        out = np.empty((2 * n, d))
        out[0::2] = prv * prev_u[:, None] + points * (1.0 - prev_u - u)[:, None] + nxt * u[:, None]
        out[1::2] = (points + nxt) * 0.5
        return out, np.repeat(a, 2)
    edge = (points[:-1] + points[1:]) * 0.5
    ul, ur = u[:-1], u[1:]  # interior vertex i (1..n-2): left segment i-1, right segment i
    inner = (
        points[:-2] * ul[:, None]
        + points[1:-1] * (1.0 - ul - ur)[:, None]
        + points[2:] * ur[:, None]
    )
    if ends == "interpolate":
        out = np.empty((2 * n - 1, d))
        out[0], out[-1] = points[0], points[-1]
        out[2:-1:2] = inner
        out[1::2] = edge
        return out, np.repeat(a, 2)
    # extend: the end points become the midpoints of the end segments (the outer halves go).
    out = np.empty((2 * n - 3, d))
    out[0::2] = edge
    out[1::2] = inner
    return out, np.repeat(a, 2)[1:-1]


def round_steps(points, tensions):
    """The three steps of one round of eq. (12) (Fig. 3), for pictures and tests.

    Returns (linear, weighted, final) polygons: linear subdivision p̂ (right factor), the weighted
    averages (α p̂_i + p̂_{i+1})/(α + 1) or (p̂_i + α p̂_{i+1})/(α + 1) with the weight α on the
    old vertex (middle factor), and their midpoints (left factor), which equal `subdivide_once`.
    Closed polygons only; tensions are the current ones and are updated first, by eq. (8).
    """
    p, t = check_curve(points, tensions, True, "interpolate")
    a = update_tension(t)
    n, d = p.shape
    nxt = np.roll(p, -1, axis=0)
    lin = np.empty((2 * n, d))
    lin[0::2], lin[1::2] = p, (p + nxt) * 0.5
    alpha = np.repeat(a, 2)  # each fine segment inherits its parent's tension
    lin_next = np.roll(lin, -1, axis=0)
    even = (np.arange(2 * n) % 2 == 0)[:, None]  # fine segment starts at an old vertex
    wa = alpha[:, None]
    weighted = np.where(even, wa * lin + lin_next, lin + wa * lin_next) / (wa + 1.0)
    final = (np.roll(weighted, 1, axis=0) + weighted) * 0.5
    return lin, weighted, final


def subdivide_curve(
    points, tensions, levels: int, *, closed: bool = False, ends: str = "interpolate"
):
    """Subdivide a polygon ``levels`` times.

    points: (n, d) float64; tensions: (n_seg,) float64 initial tensions α_0 ≥ −1 (a scalar is
    broadcast). Returns (points (n_K, d) float64, tensions (n_seg_K,) float64 = α_K), where
    n_K = 2^K n (closed), 2^K (n − 1) + 1 (interpolate), 2^K (n − 3) + 3 (extend).
    """
    p, t = check_curve(points, tensions, closed, ends)
    levels = check_levels(levels)
    check_output(p.shape[0] * 2**levels, "the subdivided polygon")
    for _ in range(levels):
        p, t = subdivide_once(p, t, closed=closed, ends=ends)
    return p, t


def curve_vertices(points, tensions, *, closed: bool = False, ends: str = "interpolate"):
    """The vertices of a (subdivided) polygon that lie on the curve's parameter domain.

    For ``ends="extend"`` the two end points (ends of the trimmed extension) are dropped; otherwise
    everything is kept. Returns (points (m, d), tensions (m_seg,)).
    """
    p, t = check_curve(points, tensions, closed, ends)
    if not closed and ends == "extend":
        return p[1:-1], t[1:-1]
    return p, t


# ---------------------------------------------------------------------------------------------
# Limit points and tangents
# ---------------------------------------------------------------------------------------------

#: rounds of the local product used by `vertex_limit_masks`; after them the tensions differ from 1
#: by (α_0 − 1)/4^_PRODUCT_ROUNDS ≈ 1e-20·(α_0 − 1), below rounding.
PRODUCT_ROUNDS = 40


def vertex_limit_masks(left, right):
    """Limit and tangent masks of a curve vertex whose segments have tensions ``left``, ``right``.

    left, right: (B,) float64, the *current* tensions α_k of the segments left and right of the
    vertex. Returns (limit (B, 3), tangent (B, 3)) float64: the limit point is
    limit · (p_{-1}, p_0, p_1) and the tangent direction is tangent · (p_{-1}, p_0, p_1) (scaled to
    the stationary (−1/2, 0, 1/2) at α = 1).

    Method (derived here, documented in docs/limit-points.md): the three points (p_{-1}, p_0, p_1)
    of level k are mapped by one round onto the three points around the same vertex at level
    k + 1 by the 3×3 matrix S_k(α_{k+1}, α̂_{k+1}) (rows: edge point, eq. 13, edge point). The
    limit is lim_{L→∞} l_∞ S_{k+L} ⋯ S_{k+1} with the stationary left eigenvector
    l_∞ = (1, 4, 1)/6 of the α = 1 matrix. Since the tensions converge to 1 like 4^-L, truncating
    after PRODUCT_ROUNDS rounds leaves an error far below rounding. For left = right it agrees
    with the closed form of `limit_weight` to about 1e-16.
    """
    mats = _stencil_matrices(left, right, end=False)
    limit0 = np.array([1.0, 4.0, 1.0]) / 6.0
    lim = _pull_back(mats, limit0, 1.0, None)
    tan = _pull_back(mats, np.array([-0.5, 0.0, 0.5]), 2.0, limit0)
    return lim, tan


def end_tangent_mask(first, second):
    """Tangent mask at the fixed end point of an open ``"interpolate"`` polygon.

    first, second: (B,) tensions of the first two segments. Returns (B, 3) weights on
    (p_0, p_1, p_2) giving the tangent direction (pointing into the curve). Same product method as
    `vertex_limit_masks`; the stationary one-sided matrix has the left eigenvector (−1, 1, 0) for
    its eigenvalue 1/2 (and (1, 0, 0) for eigenvalue 1: the end point is fixed).
    """
    mats = _stencil_matrices(first, second, end=True)
    return _pull_back(mats, np.array([-1.0, 1.0, 0.0]), 2.0, np.array([1.0, 0.0, 0.0]))


def _stencil_matrices(first, second, *, end: bool) -> np.ndarray:
    """S_{k+1} … S_{k+PRODUCT_ROUNDS} of a 3-point stencil, shape (PRODUCT_ROUNDS, B, 3, 3).

    Interior vertex (p_{-1}, p_0, p_1): rows edge point, eq. (13), edge point. Interpolated end
    (p_0, p_1, p_2): rows fixed end, edge point, eq. (13) at p_1. ``first``/``second`` are the
    current tensions of the stencil's two segments; eq. (8) updates them before each round.
    """
    a = np.asarray(first, dtype=np.float64)
    b = np.asarray(second, dtype=np.float64)
    B = a.shape[0]
    # the tensions of every round first (one after the other, both segments at once), then
    # every round's weights at once: the same values as round by round, in a few calls
    ab = np.empty((PRODUCT_ROUNDS, 2 * B))
    cur = np.concatenate([a, b])
    for row in ab:
        cur = update_tension(cur)
        row[:] = cur
    u = 1.0 / (4.0 + 4.0 * ab)
    ua, ub = u[:, :B], u[:, B:]
    mats = np.zeros((PRODUCT_ROUNDS, B, 3, 3))
    if end:
        mats[:, :, 0, 0] = 1.0
        mats[:, :, 1, 0] = mats[:, :, 1, 1] = 0.5
        mats[:, :, 2, 0], mats[:, :, 2, 1], mats[:, :, 2, 2] = ua, 1.0 - ua - ub, ub
    else:
        mats[:, :, 0, 0] = mats[:, :, 0, 1] = 0.5
        mats[:, :, 1, 0], mats[:, :, 1, 1], mats[:, :, 1, 2] = ua, 1.0 - ua - ub, ub
        mats[:, :, 2, 1] = mats[:, :, 2, 2] = 0.5
    return mats


def _pull_back(mats: np.ndarray, start: np.ndarray, scale: float, limit0) -> np.ndarray:
    """start · S_{k+L} ⋯ S_{k+1} for every stencil: (B, 3).

    scale undoes the eigenvalue of ``start`` each round (2 for a tangent). For a tangent, limit0
    (the eigenvalue-1 left eigenvector, summing to 1) is used to keep the weights summing to 0:
    rounding would otherwise grow 2-fold a round against the shrinking tangent part.
    """
    vec = np.tile(start, (mats.shape[1], 1))
    for m in mats[::-1]:
        vec = np.einsum("bi,bij->bj", vec, m) * scale
        if limit0 is not None:
            vec -= vec.sum(axis=1, keepdims=True) * limit0
    return vec


def limit_masks(left, right):
    """Limit/tangent masks for many vertices: closed form where left == right, product elsewhere.

    left, right (B,) float64; returns (limit (B, 3), tangent (B, 3)) float64. The closed form is
    written everywhere first (the same values at the vertices where it holds) and the few
    vertices between segments of different tension overwritten, with no boolean masks."""
    lim = np.empty((left.shape[0], 3))
    tan = np.empty((left.shape[0], 3))
    w = _weights(left)
    lim[:, 0], lim[:, 1], lim[:, 2] = w, 1.0 - 2.0 * w, w
    tan[:] = (-0.5, 0.0, 0.5)  # symmetric mask: the tangent is along p_1 − p_{-1}
    odd = np.flatnonzero(left != right)
    if odd.size:
        # Few distinct (left, right) pairs: the vertices inherited from the coarse polygon.
        pairs, inv = np.unique(np.stack([left[odd], right[odd]], axis=1), axis=0,
                               return_inverse=True)
        lm, tm = vertex_limit_masks(pairs[:, 0], pairs[:, 1])
        lim[odd], tan[odd] = lm[inv.ravel()], tm[inv.ravel()]
    return lim, tan


def _weights(t: np.ndarray) -> np.ndarray:
    """`limit_weight` of every entry of t (B,): computed once per run of equal tensions (a
    level-K polygon has as many as its coarse polygon has segments, each one run), the same
    values."""
    from .tension import limit_weight

    if t.size == 0:
        return limit_weight(t)
    starts = np.flatnonzero(np.r_[True, t[1:] != t[:-1]])
    if 8 * starts.size > t.size:
        return limit_weight(t)
    return np.repeat(limit_weight(t[starts]), np.diff(np.r_[starts, t.size]))


def limit_curve(points, tensions, *, closed: bool = False, ends: str = "interpolate",
                first: int | None = None):
    """Project the vertices of a (subdivided) polygon onto its limit curve.

    points: (n, d) float64, tensions: (n_seg,) float64 — the current tensions α_k, as returned by
    `subdivide_curve`. Returns (limit (m, d) float64, tangent (m, d) float64 unit vectors along the
    direction of increasing index), with m = n except for ``ends="extend"`` (m = n − 2, see
    `curve_vertices`). Exact for uniform tension (closed form, eq. 17 generalised); the product
    method of `vertex_limit_masks` at vertices between segments of different tension. A zero
    tangent (at a sharp, triple point) is replaced by the bisector of the chords next to it.
    ``first``: for a closed polygon, only its first ``first`` vertices (m = first ≤ n; the same
    values as the first rows of the whole), e.g. one half of a profile mirrored about the axis.
    """
    p, t = check_curve(points, tensions, closed, ends)
    if closed:
        n = p.shape[0]
        m = n if first is None else int(first)
        if not 1 <= m <= n:
            raise ValueError(f"first must be in 1..{n}, got {first!r}")
        # vertex i between segments i − 1 and i, with points i − 1 and i + 1 (cyclic)
        left, right = np.concatenate([t[-1:], t[: m - 1]]), t[:m]
        pm = np.concatenate([p[-1:], p[: m - 1]])
        pp = p[1 : m + 1] if m < n else np.concatenate([p[1:], p[:1]])
        p_m = p[:m]
        lim, tan = limit_masks(left, right)
        lp = lim[:, :1] * pm + lim[:, 1:2] * p_m + lim[:, 2:] * pp
        tg = tan[:, :1] * pm + tan[:, 1:2] * p_m + tan[:, 2:] * pp
        return lp, _unit_tangents(tg, p, closed=True)
    lim, tan = limit_masks(t[:-1], t[1:])
    lp = np.zeros_like(p)
    tg = np.zeros_like(p)
    lp[1:-1] = lim[:, :1] * p[:-2] + lim[:, 1:2] * p[1:-1] + lim[:, 2:] * p[2:]
    tg[1:-1] = tan[:, :1] * p[:-2] + tan[:, 1:2] * p[1:-1] + tan[:, 2:] * p[2:]
    if ends == "extend":
        return lp[1:-1], _unit_tangents(tg[1:-1], p[1:-1], closed=False)
    lp[0], lp[-1] = p[0], p[-1]
    if p.shape[0] >= 3:
        e0 = end_tangent_mask(t[:1], t[1:2])[0]
        e1 = end_tangent_mask(t[-1:], t[-2:-1])[0]
        tg[0] = e0 @ p[:3]
        tg[-1] = -(e1 @ p[::-1][:3])
    else:
        tg[0] = tg[-1] = p[1] - p[0]
    return lp, _unit_tangents(tg, p, closed=False)


def _norms(v: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(v, axis=1)`` of v (m, d), the same values: for d = 2 column by column
    (a reduction over an axis of two is slow)."""
    if v.ndim == 2 and v.shape[1] == 2:
        x, y = v[:, 0], v[:, 1]
        return np.sqrt(x * x + y * y)
    return np.linalg.norm(v, axis=1)


def _unit_tangents(tg: np.ndarray, p: np.ndarray, *, closed: bool) -> np.ndarray:
    """tg (m, d) made unit, the tangents of the first m ≤ n vertices of the polygon p (n, d);
    a zero one replaced by the bisector of the chords to the nearest distinct points."""
    norm = _norms(tg)
    scale = max(float(np.abs(p).max()), 1e-300)
    bad = np.flatnonzero(norm <= 1e-12 * scale)
    if bad.size:
        # A corner (repeated control points): the tangent is not defined there; use the bisector of
        # the chords to the nearest distinct points on either side. Runs of equal points are found
        # once, so a long run costs O(n), not O(run²); and only at the few points that need them.
        tg = tg.copy()
        n = p.shape[0]
        nxt_p = np.roll(p, -1, axis=0)
        if p.shape[1] == 2:  # point i differs from point i + 1 (column by column: the same)
            diff = (p[:, 0] != nxt_p[:, 0]) | (p[:, 1] != nxt_p[:, 1])
        else:
            diff = np.any(p != nxt_p, axis=1)
        if not closed:
            diff[-1] = True
        if not diff.any():
            return tg  # every point equal: no direction at all
        # next distinct point after i: the first j ≥ i with diff[j] (closed: else the first
        # one, a turn later), plus one
        ends = np.flatnonzero(diff)
        k = np.searchsorted(ends, bad)
        ahead = np.where(k < ends.size, ends[np.minimum(k, ends.size - 1)], ends[0] + n)
        # previous distinct point before i: the last j ≤ i with diff[j − 1] (-1: none), less one
        starts = np.roll(diff, 1)
        if not closed:
            starts[0] = False
        starts = np.flatnonzero(starts)
        k = np.searchsorted(starts, bad, side="right") - 1
        behind = np.where(k >= 0, starts[np.maximum(k, 0)] if starts.size else -1, -1)
        # every corner at once: the sum of the unit chords to the nearest distinct points
        # behind and ahead (a chord past an open end, or of length zero, left out)
        acc = np.zeros((bad.shape[0], p.shape[1]))
        for j, step in ((behind - 1, -1.0), (ahead + 1, 1.0)):
            chord = (p[j % n] - p[bad]) * step
            length = np.sqrt(np.einsum("ij,ij->i", chord, chord))
            use = length > 0
            if not closed:
                use &= (j >= 0) & (j < n)
            acc[use] += chord[use] / length[use, None]
        tg[bad] = acc
        norm = _norms(tg)
    return tg / np.maximum(norm, 1e-300)[:, None]
