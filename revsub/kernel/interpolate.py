"""Control points whose limit curve passes through given points (``through``).

The limit point of vertex i of a polygon is a fixed combination of its three control points,
l_i p_{i−1} + m_i p_i + r_i p_{i+1}, with the exact limit masks of the scheme
(`curve.limit_masks`: the closed form w = (θ − sin θ)/(4θ sin²(θ/2)) of eq. 17 for α = cos θ,
its hyperbolic twin for α = cosh θ, 1/6 at α = 1, and the product method where the two
segments' tensions differ). Asking that vertex i's limit be a given point q_i, for every vertex
marked unknown, gives one linear equation per unknown point; the known control points (corners,
free points) move to the right-hand side. Consecutive unknowns form tridiagonal systems (cyclic
when every vertex of a closed polygon is unknown), solved by the Thomas algorithm (and
Sherman–Morrison for the cyclic one) in O(n).

Conditioning: the masks are diagonally dominant, m_i > l_i + r_i, for every tension above −1
(m = 1 − 2w ≥ 1/2 … and w < 1/4), so ‖A⁻¹‖∞ ≤ 1/min_i(m_i − l_i − r_i). Near α = −1 the margin
vanishes; a margin below `MIN_MARGIN` is refused (`ThroughError`), and every solution is checked
by evaluating its limit points again.
"""

from __future__ import annotations

import numpy as np

from .curve import check_curve, limit_masks

#: the smallest diagonal-dominance margin accepted: ‖A⁻¹‖∞ ≤ 1/margin ≤ 1e6
MIN_MARGIN = 1e-6
#: the largest residual accepted, relative to the polygon's size
MAX_RESIDUAL = 1e-9


class ThroughError(ValueError):
    """The through points cannot be solved for; ``index`` is the offending vertex."""

    def __init__(self, message: str, index: int):
        super().__init__(message)
        self.index = index


def _masks(t: np.ndarray, closed: bool, mirror_first: bool, mirror_last: bool, n: int):
    """(l, m, r) (n,) float64 limit-mask weights of every vertex (ends of an open polygon:
    their own point, or the mirrored stencil at a pole)."""
    if closed:
        left, right = np.roll(t, 1), t
    else:
        left = np.concatenate([t[:1], t])  # an end's missing segment: its mirror image
        right = np.concatenate([t, t[-1:]])
    lim, _ = limit_masks(left, right)
    lim = lim.copy()
    if not closed:
        for i, mirrored in ((0, mirror_first), (n - 1, mirror_last)):
            if not mirrored:
                lim[i] = (0.0, 1.0, 0.0)
    return lim[:, 0], lim[:, 1], lim[:, 2]


def _thomas(a, b, c, d):
    """Solve the tridiagonal system with sub-diagonal a, diagonal b, super-diagonal c, right
    side d: (L, k) arrays (a[0], c[-1] ignored). Returns x (L, k)."""
    L = b.shape[0]
    cp = np.empty_like(b)
    dp = np.empty_like(d)
    cp[0] = c[0] / b[0]
    dp[0] = d[0] / b[0]
    for i in range(1, L):
        den = b[i] - a[i] * cp[i - 1]
        cp[i] = c[i] / den
        dp[i] = (d[i] - a[i] * dp[i - 1]) / den
    x = np.empty_like(d)
    x[-1] = dp[-1]
    for i in range(L - 2, -1, -1):
        x[i] = dp[i] - cp[i] * x[i + 1]
    return x


def _cyclic(a, b, c, d):
    """The cyclic tridiagonal system (a[0] couples row 0 to the last unknown, c[-1] the last
    row to the first), by Sherman–Morrison on `_thomas`."""
    gamma = -b[0]
    bb = b.copy()
    bb[0] = b[0] - gamma
    bb[-1] = b[-1] - a[0] * c[-1] / gamma
    x = _thomas(a, bb, c, d)
    u = np.zeros_like(d)
    u[0], u[-1] = gamma, c[-1]
    z = _thomas(a, bb, c, u)
    fact = (x[0] + a[0] * x[-1] / gamma) / (1.0 + z[0] + a[0] * z[-1] / gamma)
    return x - fact * z


def solve_through(points, tensions, unknown, *, closed: bool, ends: str = "interpolate",
                  mirror_first: bool = False, mirror_last: bool = False) -> np.ndarray:
    """Replace the rows ``unknown`` of a polygon by the control points whose limit points are
    those rows' given positions.

    points (n, 2) float64: every control point, and for an unknown vertex the point its limit
    must pass through; tensions (n_seg,) float64 initial tensions; unknown (n,) bool; closed,
    ends as for `curve.limit_curve`; mirror_first / mirror_last: that end of an open polygon is
    a pole of a π-revolve (its stencil holds the mirror image of its neighbour, x ↦ −x).
    Returns the new polygon (n, 2) float64. Raises `ThroughError` for an unknown vertex whose
    limit is not defined (the trimmed end of an extended polygon), for a system too close to
    singular, and when the solution's limit points miss their targets by more than
    MAX_RESIDUAL of the size.
    """
    p, t = check_curve(points, tensions, closed, ends)
    n = p.shape[0]
    unknown = np.asarray(unknown, dtype=bool)
    if unknown.shape != (n,):
        raise ValueError(f"unknown must have shape ({n},), got {unknown.shape}")
    if not closed and ends == "extend":
        for i in (0, n - 1):
            if unknown[i]:
                raise ThroughError("the end of a profile with ends extend is not on its "
                                   "limit curve, so the curve cannot pass through it", i)
        mirror_first = mirror_last = False
    lo, mid, hi = _masks(t, closed, mirror_first, mirror_last, n)
    out = p.copy()
    idx = np.flatnonzero(unknown)
    if idx.size == 0:
        return out
    flip = np.array([-1.0, 1.0])  # a mirrored neighbour: x ↦ −x
    for run, cyclic in _runs(idx, n, closed):
        a = np.repeat(lo[run][:, None], 2, axis=1)
        b = np.repeat(mid[run][:, None], 2, axis=1)
        c = np.repeat(hi[run][:, None], 2, axis=1)
        rhs = p[run].copy()
        for k, i in enumerate(run):
            for w, j, side in ((a, i - 1, 0), (c, i + 1, 1)):
                if not closed and (j < 0 or j >= n):
                    # a pole: the stencil's missing neighbour is the mirror of the other one
                    partner = i + 1 if j < 0 else i - 1
                    coeff = w[k].copy()
                    w[k] = 0.0
                    if unknown[partner]:  # folded onto the other neighbour's unknown
                        other = c if side == 0 else a
                        other[k] = other[k] + coeff * flip
                    else:
                        rhs[k] -= coeff * p[partner] * flip
                    continue
                j %= n
                if not unknown[j]:  # a known control point: to the right-hand side
                    rhs[k] -= w[k] * p[j]
                    w[k] = 0.0
        # (outside a cyclic run, a[0] and c[-1] are zero: runs are maximal)
        margin = np.abs(b) - np.abs(a) - np.abs(c)
        worst = int(np.argmin(margin.min(axis=1)))
        if margin.min() < MIN_MARGIN:
            raise ThroughError("the through points cannot be solved for reliably here: the "
                               "system is close to singular (tensions near -1 make the limit "
                               "curve insensitive to its control points)", int(run[worst]))
        out[run] = _cyclic(a, b, c, rhs) if cyclic else _thomas(a, b, c, rhs)
    _check_residual(out, t, unknown, p, closed, ends, mirror_first, mirror_last)
    return out


def _runs(idx: np.ndarray, n: int, closed: bool):
    """Maximal runs of consecutive unknown vertices: [(indices (L,) int64, cyclic)]."""
    if closed and idx.size == n:
        return [(idx, True)]
    breaks = np.flatnonzero(np.diff(idx) != 1) + 1
    runs = np.split(idx, breaks)
    if closed and len(runs) > 1 and runs[0][0] == 0 and runs[-1][-1] == n - 1:
        runs = [np.concatenate([runs[-1], runs[0]]), *runs[1:-1]]
    return [(run, False) for run in runs]


def _check_residual(out, t, unknown, target, closed, ends, mirror_first, mirror_last):
    n = out.shape[0]
    lo, mid, hi = _masks(t, closed, mirror_first, mirror_last, n)
    flip = np.array([-1.0, 1.0])
    prev = np.empty_like(out)
    nxt = np.empty_like(out)
    if closed:
        prev[:], nxt[:] = np.roll(out, 1, axis=0), np.roll(out, -1, axis=0)
    else:
        prev[1:], nxt[:-1] = out[:-1], out[1:]
        prev[0] = out[1] * flip if n > 1 else out[0]
        nxt[-1] = out[-2] * flip if n > 1 else out[-1]
    lim = lo[:, None] * prev + mid[:, None] * out + hi[:, None] * nxt
    size = max(float(np.ptp(target, axis=0).max()), 1e-300)
    miss = np.linalg.norm(lim - target, axis=1)
    miss[~unknown] = 0.0
    worst = int(np.argmax(miss))
    if miss[worst] > MAX_RESIDUAL * size:
        raise ThroughError(f"the limit curve misses this through point by {miss[worst]:.3g} "
                           "after solving: the system is ill-conditioned", worst)
