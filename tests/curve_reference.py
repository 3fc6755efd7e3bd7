"""A frozen copy of the limit points and tangents of `revsub.kernel.curve` as they were before
the speed-ups of the adaptive sampling (main at d11cae5): `limit_curve` and what it calls, for
`adaptive_reference` and the tests that hold the fast code to the bit against the old. Do not edit
it to follow the module."""

from __future__ import annotations

import numpy as np

from revsub.kernel.curve import check_curve
from revsub.kernel.tension import update_tension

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
    mats = np.zeros((PRODUCT_ROUNDS, a.shape[0], 3, 3))
    for m in mats:
        a, b = update_tension(a), update_tension(b)
        ua, ub = 1.0 / (4.0 + 4.0 * a), 1.0 / (4.0 + 4.0 * b)
        if end:
            m[:, 0, 0] = 1.0
            m[:, 1, 0] = m[:, 1, 1] = 0.5
            m[:, 2, 0], m[:, 2, 1], m[:, 2, 2] = ua, 1.0 - ua - ub, ub
        else:
            m[:, 0, 0] = m[:, 0, 1] = 0.5
            m[:, 1, 0], m[:, 1, 1], m[:, 1, 2] = ua, 1.0 - ua - ub, ub
            m[:, 2, 1] = m[:, 2, 2] = 0.5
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
    """Limit/tangent masks for many vertices: closed form where left == right, product elsewhere."""

    lim = np.empty((left.shape[0], 3))
    tan = np.empty((left.shape[0], 3))
    uni = left == right
    if uni.all():  # the common case: every vertex between segments of one tension
        w = _weights(left)
        lim[:, 0], lim[:, 1], lim[:, 2] = w, 1.0 - 2.0 * w, w
        tan[:] = (-0.5, 0.0, 0.5)
        return lim, tan
    w = _weights(left[uni])
    lim[uni, 0], lim[uni, 1], lim[uni, 2] = w, 1.0 - 2.0 * w, w
    tan[uni] = (-0.5, 0.0, 0.5)  # symmetric mask: the tangent is along p_1 − p_{-1}
    if np.any(~uni):
        # Few distinct (left, right) pairs: the vertices inherited from the coarse polygon.
        pairs, inv = np.unique(
            np.stack([left[~uni], right[~uni]], axis=1), axis=0, return_inverse=True
        )
        lm, tm = vertex_limit_masks(pairs[:, 0], pairs[:, 1])
        lim[~uni], tan[~uni] = lm[inv.ravel()], tm[inv.ravel()]
    return lim, tan


def _weights(t: np.ndarray) -> np.ndarray:
    """`limit_weight` of every entry of t (B,): computed once per distinct tension (a level-K
    polygon has as many as its coarse polygon), the same values."""
    from revsub.kernel.tension import limit_weight

    vals, inv = np.unique(t, return_inverse=True)
    if 8 * vals.size > t.size:
        return limit_weight(t)
    return limit_weight(vals)[inv.ravel()]


def limit_curve(points, tensions, *, closed: bool = False, ends: str = "interpolate"):
    """Project the vertices of a (subdivided) polygon onto its limit curve.

    points: (n, d) float64, tensions: (n_seg,) float64 — the current tensions α_k, as returned by
    `subdivide_curve`. Returns (limit (m, d) float64, tangent (m, d) float64 unit vectors along the
    direction of increasing index), with m = n except for ``ends="extend"`` (m = n − 2, see
    `curve_vertices`). Exact for uniform tension (closed form, eq. 17 generalised); the product
    method of `vertex_limit_masks` at vertices between segments of different tension. A zero
    tangent (at a sharp, triple point) is replaced by the bisector of the chords next to it.
    """
    p, t = check_curve(points, tensions, closed, ends)
    if closed:
        left, right = np.roll(t, 1), t
        pm, pp = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
        lim, tan = limit_masks(left, right)
        lp = lim[:, :1] * pm + lim[:, 1:2] * p + lim[:, 2:] * pp
        tg = tan[:, :1] * pm + tan[:, 1:2] * p + tan[:, 2:] * pp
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


def _unit_tangents(tg: np.ndarray, p: np.ndarray, *, closed: bool) -> np.ndarray:
    norm = np.linalg.norm(tg, axis=1)
    scale = max(float(np.abs(p).max()), 1e-300)
    bad = np.flatnonzero(norm <= 1e-12 * scale)
    if bad.size:
        # A corner (repeated control points): the tangent is not defined there; use the bisector of
        # the chords to the nearest distinct points on either side. Runs of equal points are found
        # once, so a long run costs O(n), not O(run²).
        tg = tg.copy()
        n = p.shape[0]
        diff = np.any(p != np.roll(p, -1, axis=0), axis=1)  # point i differs from point i + 1
        if not closed:
            diff[-1] = True
        if not diff.any():
            return tg  # every point equal: no direction at all
        idx = np.arange(n)
        # next distinct point after i: the first j ≥ i with diff[j], plus one
        nxt_change = np.where(diff, idx, n + idx.max() + 1)
        ahead = np.minimum.accumulate(np.concatenate([nxt_change, nxt_change + n])[::-1])[::-1]
        # previous distinct point before i: the last j < i with diff[j]
        prv_change = np.where(np.roll(diff, 1), idx, -1)
        if closed:
            behind = np.maximum.accumulate(np.concatenate([prv_change - n, prv_change]))[n:]
        else:
            prv_change[0] = -1
            behind = np.maximum.accumulate(prv_change)
        for i in bad:
            acc = np.zeros(p.shape[1])
            j_next = ahead[i] + 1
            j_prev = behind[i] - 1
            for j, step in ((j_prev, -1), (j_next, 1)):
                if closed or 0 <= j < n:
                    chord = (p[j % n] - p[i]) * step
                    length = np.linalg.norm(chord)
                    if length > 0:
                        acc += chord / length
            tg[i] = acc
        norm = np.linalg.norm(tg, axis=1)
    return tg / np.maximum(norm, 1e-300)[:, None]
