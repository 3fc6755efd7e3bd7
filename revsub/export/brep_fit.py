"""The numpy half of the smooth B-rep: the limit profile split into straight and curved runs,
cubic B-spline fits of the curved ones, and the model of OCC's default volume integration that
decides where their faces are cut. Nothing here imports OCP, so all of it can be tested without
the CAD extras; `revsub.export.brep` turns the result into OCC edges, faces and solids (its
docstring describes the method as a whole).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..errors import EnvironmentFailure
from ..kernel import limit_curve, sample_layout, subdivide_curve
from ..kernel.profile import limit_profile
from ..kernel.revolve import profile_polygon

#: the bound on the measured deviation of a fitted edge, relative to the model size
FIT_TOLERANCE = 1e-8
#: level of the limit points the ``"fit"`` method fits
FIT_LEVEL = 8
#: level of the limit points every edge is measured against
CHECK_LEVEL = 9
#: finest knot spacing of a fit: 2^-FINEST_KNOTS level-0 spans (4 fitted points per span)
FINEST_KNOTS = FIT_LEVEL - 2
#: straight-span detection: collinearity relative to the model size
LINE_TOLERANCE = 1e-13
#: bound on the error of OCC's default volume integration, relative to the solid's volume
VOLUME_TOLERANCE = 5e-7
#: Gauss points OCC's default integration puts on a profile edge of a surface of revolution
#: (BRepGProp_Face::VIntegrationOrder for GeomAbs_SurfaceOfRevolution)
OCC_GAUSS_POINTS = 18
#: longest edge, in knot spans, that the volume partition considers
MAX_EDGE_SPANS = 96


class BrepError(EnvironmentFailure):
    """No valid B-rep of the shape could be made (a fit that does not converge, or OCC refusing
    a face or a solid); the message says what failed."""


# ---------------------------------------------------------------------------------------------
# The profile curve, split into pieces and runs (numpy only)
# ---------------------------------------------------------------------------------------------


class Curve:
    """The limit profile of a shape and its structure: polygon, rule, kind, sizes."""

    def __init__(self, shape):
        prof = shape.profile
        self.kind = prof.kind
        self.poles = shape.poles
        self.ends = shape.ends
        self.points = np.asarray(prof.points, dtype=np.float64)
        self.tensions = np.asarray(prof.tensions, dtype=np.float64)
        poly, _, closed, rule = profile_polygon(
            self.points, self.tensions, self.kind, self.poles, self.ends
        )
        self.poly, self.poly_closed, self.rule = poly, closed, rule
        self.shift = 1 if (not closed and rule == "extend") else 0  # parameter 0 ↔ vertex shift
        self.period = poly.shape[0]  # closed profiles: the parameter period
        self._cache: dict[int, tuple] = {}
        self._spans: dict[int, list] = {}
        self._windows: dict[tuple, tuple] = {}
        s, _, corners = self.level(CHECK_LEVEL)
        #: a closed curve without corners: one piece, one period of a periodic curve
        self.periodic = self.kind == "closed" and not corners
        xmax = float(np.abs(s[:, 0]).max())
        dz = float(s[:, 1].max() - s[:, 1].min())
        self.size = math.sqrt(8.0 * xmax * xmax + dz * dz)  # the 3-D bounding box's diagonal
        self.zc = 0.5 * float(s[:, 1].max() + s[:, 1].min())

    def level(self, K: int):
        """The level-K limit samples (T, 2), their parameters (T,) and corner indices, as
        `limit_profile` gives them; from a finer level already sampled when there is one."""
        if K not in self._cache:
            finer = [L for L in self._cache if L > K]
            self._cache[K] = (coarser(self._cache[min(finer)], K) if finer else
                              self._sample(K))
        return self._cache[K]

    def _sample(self, K: int):
        return limit_profile(self.points, self.tensions, kind=self.kind, poles=self.poles,
                             ends=self.ends, levels=K)

    def spans(self, K: int):
        """The smooth pieces at level K: [(samples (m + 1, 2), params (m + 1,))], in order.

        A piece runs from a corner (or an end) to the next; its parameters are uniform with step
        2^-K (an end or corner where samples were welded gets the parameter where the curve
        reaches it). A closed curve without corners is one periodic piece of m = T samples whose
        last sample is its first, one period on.
        """
        if K not in self._spans:
            self._spans[K] = self._split(K)
        return self._spans[K]

    def _split(self, K: int):
        s, par, corners = self.level(K)
        h = 0.5**K
        T = s.shape[0]
        if self.kind == "closed":
            if not corners:
                idx = np.arange(T + 1) % T
                return [(s[idx], par[0] + h * np.arange(T + 1))]
            cuts = [*corners, corners[0] + T]
        else:
            cuts = [0, *corners, T - 1]
        out = []
        for a, b in itertools.pairwise(cuts):
            idx = np.arange(a, b + 1)
            unwrapped = par[idx % T] + self.period * (idx // T)
            start = unwrapped[1] - h if b > a + 1 else unwrapped[0]
            out.append((s[idx % T], start + h * np.arange(b - a + 1)))
        return out

    def samples(self, j: int, K: int, a: float, b: float):
        """The level-K limit points of piece j with parameters in [a, b] (the periodic piece:
        any [a, b] within two periods from its start): views (m, 2) and (m,) of the piece's
        arrays, found by bisection of its increasing parameters (not a mask over all of them:
        a profile's runs and edges each take their own stretch, so the cost stays linear)."""
        key = (j, K)
        if key not in self._windows:
            s, u = self.spans(K)[j]
            if self.periodic:
                s = np.vstack([s, s[1:]])
                u = np.concatenate([u, u[1:] + (u[-1] - u[0])])
            self._windows[key] = (s, u)
        s, u = self._windows[key]
        q = 0.25 * 0.5**K
        lo = int(np.searchsorted(u, a - q, side="left"))
        hi = int(np.searchsorted(u, b + q, side="right"))
        return s[lo:hi], u[lo:hi]

    def stencil(self, u0: float, u1: float) -> np.ndarray:
        """The control points that the limit curve on [u0, u1] depends on (vertices u0 − 1 …
        u1 + 1 of the polygon; clipped at open ends)."""
        v0 = math.floor(u0 + 1e-9) + self.shift - 1
        v1 = math.ceil(u1 - 1e-9) + self.shift + 1
        n = self.poly.shape[0]
        if self.poly_closed:
            return self.poly[np.arange(v0, v1 + 1) % n]
        return self.poly[max(v0, 0) : min(v1, n - 1) + 1]

    def bspline_controls(self, u0: int, u1: int) -> np.ndarray:
        """The uniform cubic B-spline control points of [u0, u1] (tension 1): vertices u0 − 1 …
        u1 + 1, with the phantom end points of the ``interpolate`` rule."""
        n = self.poly.shape[0]
        v = np.arange(u0 - 1, u1 + 2) + self.shift
        if self.poly_closed:
            return self.poly[v % n]
        p = self.poly
        ext = np.vstack([2.0 * p[0] - p[1], p, 2.0 * p[-1] - p[-2]])
        if self.rule == "extend":
            return p[v]
        return ext[v + 1]

    def pole_start(self, u: float) -> bool:
        """Whether a piece starting at parameter u starts at a smooth pole of a π-revolve."""
        return self.kind == "axis" and self.poles == "pi" and u == 0.0

    def pole_end(self, u: float) -> bool:
        last = float(self.level(0)[1][-1])  # the parameter of the second pole
        return self.kind == "axis" and self.poles == "pi" and u == last

    def volume(self) -> float:
        """The volume of the revolve of the level-CHECK_LEVEL limit polygon (a scale)."""
        s, _, _ = self.level(CHECK_LEVEL)
        a, b = s, np.roll(s, -1, axis=0)
        x, z, x2, z2 = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
        return abs(math.pi * float(np.sum((x * x + x * x2 + x2 * x2) / 3.0 * (z2 - z))))


class PieceCurve(Curve):
    """A free piece of a chain profile (`revsub.kernel.chain`) as a `Curve`: its own polygon
    (mirrored about the axis at a π-revolve pole, as the kernel builds it) with the
    interpolating end rule, restricted to the piece's own parameter window; ``size``,
    ``zc`` and ``volume`` are the whole profile's (the tolerances are relative to them)."""

    def __init__(self, piece, *, size: float, zc: float, volume: float):
        from ..kernel.chain import piece_polygon

        poly, tens, rule, start, stop = piece_polygon(piece)
        self.kind, self.poles, self.ends = "open", "pi", rule
        self.points, self.tensions = poly, tens
        self.poly, self.poly_closed, self.rule = poly, False, rule
        self.shift = 0
        self.period = poly.shape[0]
        self.window = (float(start), float(stop - 1))
        self.mirror = piece.mirror
        self._cache, self._spans, self._windows = {}, {}, {}
        self.periodic = False
        self.size, self.zc, self._volume = size, zc, volume

    def _sample(self, K: int):
        # `limit_profile`'s steps on the piece's polygon (which a mirror takes to x < 0)
        layout = sample_layout(self.poly, False, self.rule, K, True, "open", "pi")
        pK, tK = subdivide_curve(self.poly, self.tensions, K, closed=False, ends=self.rule)
        lp, _ = limit_curve(pK, tK, closed=False, ends=self.rule)
        T = layout.samples
        keep = layout.keep
        s = lp[:T][keep]
        par = (np.arange(T) * 0.5**K)[keep]
        index = np.cumsum(keep) - 1
        corners = sorted({int(index[c]) for c in layout.corners if keep[c]})
        lo, hi = self.window
        q = 0.25 * 0.5**K
        sel = np.flatnonzero((par >= lo - q) & (par <= hi + q))
        first = int(sel[0])
        inner = [c - first for c in corners if sel[0] < c < sel[-1]]
        return s[sel], par[sel], inner

    def set_scales(self, *, size: float, zc: float, volume: float) -> None:
        """The whole profile's size, zc and volume (known once every piece is sampled)."""
        self.size, self.zc, self._volume = size, zc, volume

    def pole_start(self, u: float) -> bool:
        return self.mirror == "first" and u == self.window[0]

    def pole_end(self, u: float) -> bool:
        return self.mirror == "last" and u == self.window[1]

    def volume(self) -> float:
        return self._volume


def coarser(sampled, K: int):
    """The level-K samples of a curve from its samples at a finer level (samples (T, 2),
    params (T,), corners): those at parameters on the 2^-K grid. A vertex keeps its limit point
    when the polygon is refined, so they are the level-K limit points (to rounding), and the
    welds and corners fall on that grid as well (tests/test_brep_fit.py holds them to a direct
    sampling); sampling once at the finest level saves a subdivision per level."""
    s, par, corners = sampled
    grid = par * 2.0**K
    on = np.abs(grid - np.round(grid)) < 1e-6
    index = np.cumsum(on) - 1
    return s[on], par[on], sorted({int(index[c]) for c in corners if on[c]})


def _straight(curve: Curve, samples, params, size) -> bool:
    """A stretch is a straight line when its whole control stencil is collinear and its limit
    points run monotonically from one end to the other."""
    a, b = samples[0], samples[-1]
    d = b - a
    length = float(np.hypot(*d))
    if length <= LINE_TOLERANCE * size:
        return False
    unit = d / length
    normal = np.array([-unit[1], unit[0]])
    st = curve.stencil(float(params[0]), float(params[-1]))
    if np.abs((st - a) @ normal).max() > LINE_TOLERANCE * size:
        return False
    along = (samples - a) @ unit
    return bool(np.all(np.diff(along) >= -LINE_TOLERANCE * size))


class Run:
    """A stretch [a, b] of piece j: straight (one line edge) or curved (one B-spline, cut into
    edges). d0, d1: the unit tangent the curve must have at its start and end (the direction of
    travel of a neighbouring straight edge, or square to the axis at a smooth pole), or None."""

    def __init__(self, j, a, b, straight):
        self.j, self.a, self.b, self.straight = j, a, b, straight
        self.first = self.last = None
        self.d0 = self.d1 = None
        self.periodic = False


def find_runs(curve: Curve) -> list[Run]:
    """Every piece split into maximal straight and curved runs of level-0 spans, in order."""
    K = FIT_LEVEL
    out = []
    for j, (s, u) in enumerate(curve.spans(K)):
        u0, u1 = float(u[0]), float(u[-1])
        cuts = [u0, *range(math.floor(u0) + 1, math.ceil(u1)), u1]
        flags = []
        for a, b in itertools.pairwise(cuts):
            ss, uu = curve.samples(j, K, a, b)
            flags.append(_straight(curve, ss, uu, curve.size))
        spans = list(zip(cuts[:-1], cuts[1:], flags, strict=True))
        if curve.periodic:
            if not any(flags):
                run = Run(j, u0, u1, False)
                run.periodic = True
                run.first = run.last = s[0]
                out.append(run)
                continue
            # start the cycle at a straight span that follows a curved one (or any straight one)
            n = len(spans)
            i = next((k for k in range(n) if flags[k] and not flags[k - 1]), flags.index(True))
            T = u1 - u0
            spans = spans[i:] + [(a + T, b + T, f) for a, b, f in spans[:i]]
        runs: list[Run] = []
        for a, b, flag in spans:
            last = runs[-1] if runs else None
            if last is not None and last.straight == flag:
                if not flag:
                    last.b = b
                    continue
                ss, uu = curve.samples(j, K, last.a, b)
                if _straight(curve, ss, uu, curve.size):  # the union is one line
                    last.b = b
                    continue
            runs.append(Run(j, a, b, flag))
        for run in runs:
            ss, _ = curve.samples(j, K, run.a, run.b)
            run.first, run.last = ss[0].copy(), ss[-1].copy()
        for k, run in enumerate(runs):
            if run.straight:
                continue
            prev = runs[k - 1] if k > 0 else (runs[-1] if curve.periodic else None)
            nxt = runs[k + 1] if k + 1 < len(runs) else (runs[0] if curve.periodic else None)
            if prev is not None and prev.straight:
                run.d0 = unit(prev.last - prev.first)
            elif k == 0 and curve.pole_start(run.a):
                run.d0 = np.array([1.0, 0.0])
            if nxt is not None and nxt.straight:
                run.d1 = unit(nxt.last - nxt.first)
            elif k + 1 == len(runs) and curve.pole_end(run.b):
                run.d1 = np.array([-1.0, 0.0])
        out.extend(runs)
    return out


def unit(d):
    return d / float(np.hypot(*d))


# ---------------------------------------------------------------------------------------------
# Cubic B-splines (numpy): basis, evaluation, least-squares fits
# ---------------------------------------------------------------------------------------------


def _local_basis(t: np.ndarray, deg: int, u: np.ndarray):
    """The nonzero B-spline basis functions of knot vector t and degree deg at u (m,): (first
    index (m,), values (deg + 1, m)), for u in [t[deg], t[-deg - 1]] (Cox–de Boor, The NURBS
    Book A2.2, on whole arrays of parameters: one row of values per basis function)."""
    u = np.asarray(u, dtype=np.float64)
    n = len(t) - deg - 1
    span = np.clip(np.searchsorted(t, u, side="right") - 1, deg, n - 1)
    left = [None] + [u - t[span + 1 - j] for j in range(1, deg + 1)]
    right = [None] + [t[span + j] - u for j in range(1, deg + 1)]
    N = [np.ones_like(u)]
    for j in range(1, deg + 1):
        saved = 0.0
        row = []
        for r in range(j):
            temp = N[r] / (right[r + 1] + left[j - r])
            row.append(saved + right[r + 1] * temp)
            saved = left[j - r] * temp
        row.append(saved)
        N = row
    return span - deg, np.stack(N) if u.shape[0] else np.zeros((deg + 1, 0))


class Spline:
    """A cubic B-spline of the (x, z) plane: knot vector t (clamped, or unclamped for the
    uniform B-spline of a polygon), control points P; periodic: t is one period of breakpoints
    and P its len(t) − 1 control points. Evaluated through its polynomial pieces (`pieces`):
    one bisection and one Horner scheme per point."""

    def __init__(self, t, P, periodic=False):
        self.t, self.P, self.periodic = np.asarray(t, float), np.asarray(P, float), periodic
        self._pp = None

    def _flat(self):
        """Knot vector and control points without periodicity."""
        if not self.periodic:
            return self.t, self.P
        b, k = self.t, self.t.shape[0] - 1
        T = b[-1] - b[0]
        t = np.concatenate([b[k - 3 : k] - T, b, b[1:4] + T])
        return t, self.P[np.arange(k + 3) % k]

    def de_boor(self, u, der: int = 0) -> np.ndarray:
        """The points (m, 2) (der > 0: derivatives) at u (m,), by the B-spline basis."""
        t, P = self._flat()
        deg = 3
        for _ in range(der):
            P = deg * np.diff(P, axis=0) / (t[deg + 1 : -1] - t[1 : -deg - 1])[:, None]
            t = t[1:-1]
            deg -= 1
        first, N = _local_basis(t, deg, np.asarray(u, float))
        out = np.empty((first.shape[0], 2))
        for k in range(2):  # one coordinate at a time: gathers of a contiguous column
            c = np.ascontiguousarray(P[:, k])
            acc = N[0] * c.take(first)
            for r in range(1, deg + 1):
                acc += N[r] * c.take(first + r)
            out[:, k] = acc
        return out

    def pieces(self):
        """The polynomial pieces: breaks (n + 1,) and coefficients (4, 2, n): on
        [breaks[i], breaks[i + 1]] the curve is Σ_d coefficients[d, :, i] (u − breaks[i])^d
        (its Taylor coefficients at the left end, by the B-spline basis)."""
        if self._pp is None:
            br = self.breaks
            left = br[:-1]
            C = np.stack([self.de_boor(left, d).T / math.factorial(d) for d in range(4)])
            self._pp = (br, np.ascontiguousarray(C))
        return self._pp

    def __call__(self, u, der: int = 0) -> np.ndarray:
        """The points (m, 2) at u (m,) (der 1, 2, 3: derivatives) in the curve's range."""
        br, C = self.pieces()
        u = np.asarray(u, dtype=np.float64)
        i = np.clip(np.searchsorted(br, u, side="right") - 1, 0, br.shape[0] - 2)
        h = u - br.take(i)
        scale = [math.perm(d, der) for d in range(4)]  # d!/(d − der)!: the derivative's factors
        out = np.empty((u.shape[0], 2))
        for k in range(2):
            acc = scale[3] * C[3, k].take(i)
            for d in range(2, der - 1, -1):
                acc = acc * h + scale[d] * C[d, k].take(i)
            out[:, k] = acc
        return out

    def jet(self, u):
        """The points and first derivatives at u (m,): ((x, z), (x', z')), each (2, m), from
        one bisection and one gather of the pieces (what the volume rule evaluates)."""
        br, C = self.pieces()
        u = np.asarray(u, dtype=np.float64)
        i = np.clip(np.searchsorted(br, u, side="right") - 1, 0, br.shape[0] - 2)
        h = u - br.take(i)
        c = C.take(i, axis=2)  # (4, 2, m)
        value = ((c[3] * h + c[2]) * h + c[1]) * h + c[0]
        slope = (3.0 * c[3] * h + 2.0 * c[2]) * h + c[1]
        return value, slope

    @property
    def breaks(self) -> np.ndarray:
        """The distinct knots over the curve's range."""
        t, _ = self._flat()
        lo, hi = t[3], t[-4]
        return np.unique(t[(t >= lo) & (t <= hi)])

    def local(self, a: float, b: float):
        """The knot vector and control points (unclamped; periodic ones flattened) of the curve
        on [a, b], two of its breaks: what an edge from a to b needs (its poles, not all)."""
        t, P = self._flat()
        i = max(int(np.searchsorted(t, a, side="right")) - 1, 3)
        j = min(int(np.searchsorted(t, b, side="left")), t.shape[0] - 4)
        return t[i - 3 : j + 4], P[i - 3 : j]


def _clamped(breaks) -> np.ndarray:
    b = np.asarray(breaks, float)
    return np.concatenate([[b[0]] * 3, b, [b[-1]] * 3])


#: unknowns per block of `_band_solve`'s block-tridiagonal elimination
_BLOCK = 32


def _band_dense(bands: np.ndarray) -> np.ndarray:
    """The symmetric (m, m) matrix of the upper bands (p + 1, m): bands[d, i] = A[i, i + d]."""
    p, m = bands.shape[0] - 1, bands.shape[1]
    A = np.diag(bands[0])
    for d in range(1, min(p, m - 1) + 1):
        off = np.diag(bands[d, : m - d], d)
        A += off + off.T
    return A


def _band_solve(bands: np.ndarray, B: np.ndarray) -> np.ndarray:
    """X (m, r) with A X = B, for the symmetric positive definite banded A of upper bands
    (p + 1, m) (bands[d, i] = A[i, i + d]; entries past the end ignored), p ≤ _BLOCK, and B
    (m, r): block-tridiagonal elimination in blocks of _BLOCK unknowns, one LAPACK solve per
    block, so the cost is linear in m (numpy has no banded solver, and scipy is no dependency)."""
    p, m = bands.shape[0] - 1, bands.shape[1]
    b = _BLOCK
    if m <= 2 * b:
        return np.linalg.solve(_band_dense(bands), B)
    nb = -(-m // b)
    M = nb * b
    bd = np.zeros((p + 1, M))
    bd[:, :m] = bands
    for d in range(1, p + 1):
        bd[d, m - d :] = 0.0  # nothing couples to the padding
    bd[0, m:] = 1.0  # the padding: identity rows
    R = np.zeros((M, B.shape[1]))
    R[:m] = B
    R = R.reshape(nb, b, -1)
    i = np.arange(M)
    D = np.zeros((nb, b, b))  # the diagonal blocks
    C = np.zeros((nb, b, b))  # C[k]: block k's rows, block k + 1's columns
    D[i // b, i % b, i % b] = bd[0]
    for d in range(1, p + 1):
        r, c, v = i[: M - d], i[d:], bd[d, : M - d]
        same = r // b == c // b
        rs, cs = r[same], c[same]
        D[rs // b, rs % b, cs % b] = v[same]
        D[rs // b, cs % b, rs % b] = v[same]
        rx, cx = r[~same], c[~same]
        C[rx // b, rx % b, cx % b] = v[~same]
    WA = np.empty((nb, b, b))  # S_k⁻¹ C_k, with S_k the Schur complements
    Wy = np.empty_like(R)  # S_k⁻¹ y_k
    S, y = D[0], R[0]
    for k in range(nb):
        if k:
            L = C[k - 1].T
            S = D[k] - L @ WA[k - 1]
            y = R[k] - L @ Wy[k - 1]
        if k + 1 < nb:
            W = np.linalg.solve(S, np.hstack([C[k], y]))
            WA[k], Wy[k] = W[:, :b], W[:, b:]
        else:
            Wy[k] = np.linalg.solve(S, y)
    X = np.empty_like(R)
    X[-1] = Wy[-1]
    for k in range(nb - 2, -1, -1):
        X[k] = Wy[k] - WA[k] @ X[k + 1]
    return X.reshape(M, -1)[:m]


def _band_matvec(bands: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A x for the symmetric banded A of upper bands (p + 1, m) and x (m,) or (m, r)."""
    m = bands.shape[1]
    xx = x if x.ndim == 2 else x[:, None]
    y = bands[0][:, None] * xx
    for d in range(1, min(bands.shape[0], m)):
        v = bands[d, : m - d][:, None]
        y[: m - d] += v * xx[d:]
        y[d:] += v * xx[: m - d]
    return y if x.ndim == 2 else y[:, 0]


def _normal(t, u, s):
    """The normal equations of fitting samples s (m, 2) at parameters u (m,) with the cubic
    B-splines of the clamped knot vector t: the Gram matrix as upper bands (4, n) (it is
    banded: each sample touches 4 consecutive basis functions) and the right-hand side (n, 2)."""
    first, N = _local_basis(t, 3, u)
    n = len(t) - 4
    bands, rhs = np.zeros((4, n)), np.zeros((n, 2))
    for r in range(4):
        row = first + r
        for k in range(2):
            rhs[:, k] += np.bincount(row, N[r] * s[:, k], minlength=n)
        for c in range(r, 4):
            bands[c - r] += np.bincount(row, N[r] * N[c], minlength=n)
    return bands, rhs


def _lsq_periodic(breaks, s, u) -> Spline:
    """The least-squares periodic cubic B-spline of one period of breakpoints through the
    samples s at u. Its Gram matrix is banded but for the wrap-around: the last three control
    points (a border) couple to the first ones, so the other k − 3 are solved banded and the
    border by their Schur complement."""
    k = len(breaks) - 1
    flat = Spline(breaks, np.zeros((k, 2)), periodic=True)._flat()[0]
    first, N = _local_basis(flat, 3, u)
    idx = (first[:, None] + np.arange(4)) % k
    rhs = np.zeros((k, 2))
    for r in range(4):
        for c in range(2):
            rhs[:, c] += np.bincount(idx[:, r], N[r] * s[:, c], minlength=k)
    if k < 8:  # too short for a border of three: dense
        G = np.zeros((k, k))
        for r in range(4):
            for c in range(4):
                np.add.at(G, (idx[:, r], idx[:, c]), N[r] * N[c])
        return Spline(breaks, np.linalg.solve(G, rhs), periodic=True)
    m = k - 3  # the banded part: control points 0 … k − 4; the border: k − 3 … k − 1
    bands, AIJ, AJJ = np.zeros((4, m)), np.zeros((m, 3)), np.zeros((3, 3))
    for r in range(4):
        for c in range(r, 4):
            i, j, v = idx[:, r], idx[:, c], N[r] * N[c]
            inner = (i < m) & (j < m)  # never wrapped: j = i + c − r
            bands[c - r] += np.bincount(i[inner], v[inner], minlength=m)
            cross = (i < m) != (j < m)
            a, bb = np.where(i[cross] < m, i[cross], j[cross]), np.maximum(i[cross], j[cross])
            np.add.at(AIJ, (a, bb - m), v[cross])
            both = (i >= m) & (j >= m)
            np.add.at(AJJ, (i[both] - m, j[both] - m), v[both])
            if c != r:
                np.add.at(AJJ, (j[both] - m, i[both] - m), v[both])
    X = _band_solve(bands, np.hstack([rhs[:m], AIJ]))
    Xr, XA = X[:, :2], X[:, 2:]
    yJ = np.linalg.solve(AJJ - AIJ.T @ XA, rhs[m:] - AIJ.T @ Xr)
    return Spline(breaks, np.vstack([Xr - XA @ yJ, yJ]), periodic=True)


def _lsq(breaks, s, u, run: Run) -> Spline:
    """The least-squares cubic B-spline with the given breakpoints through the samples s at
    parameters u: periodic, or through s[0] and s[-1] with the run's end tangents (by the
    normal equations: B-splines on dense samples are well conditioned).

    The end tangents tie x and z together by one unknown length each (P₁ = s[0] + α d0,
    P_{n−2} = s[−1] − β d1): the other control points are solved banded, for x and z apart
    with the one Gram matrix, and α, β by their Schur complement; linear in the knots."""
    if run.periodic:
        return _lsq_periodic(breaks, s, u)
    t = _clamped(breaks)
    bands, rhs = _normal(t, u, s)
    n = bands.shape[1]
    p0, p1 = s[0], s[-1]
    c = np.zeros((n, 2))  # the fixed part of the control points
    c[0], c[-1] = p0, p1
    lo, hi = 1, n - 1  # the free control points: lo … hi − 1
    dirs = []  # (index, direction) of each tangent unknown
    if run.d0 is not None:
        c[1] = p0
        dirs.append((1, np.asarray(run.d0, float)))
        lo = 2
    if run.d1 is not None:
        c[n - 2] = p1
        dirs.append((n - 2, -np.asarray(run.d1, float)))
        hi = n - 2
    q = len(dirs)
    resid = rhs - _band_matvec(bands, c)  # (n, 2)
    # U[:, coordinate, unknown]: the Gram matrix times the unknown's unit move of the points
    U = np.zeros((n, 2, q))
    for e, (i, d) in enumerate(dirs):
        unit_move = np.zeros(n)
        unit_move[i] = 1.0
        U[:, :, e] = _band_matvec(bands, unit_move)[:, None] * d[None, :]
    P = c.copy()
    if hi > lo:
        sub = bands[:, lo:hi].copy()
        for d in range(1, 4):  # no coupling past the free range
            sub[d, max(hi - lo - d, 0) :] = 0.0
        X = _band_solve(sub, np.hstack([resid[lo:hi], U[lo:hi].reshape(hi - lo, 2 * q)]))
        Xr, XU = X[:, :2], X[:, 2:].reshape(hi - lo, 2, q)
    else:
        Xr, XU = np.zeros((0, 2)), np.zeros((0, 2, q))
    if q:
        # the unknowns' own block: Σ over x, z of (their moves)ᵀ G (their moves), less the
        # coupling to the free points
        Dm = np.array([[dj[0] * U[i, 0, f] + dj[1] * U[i, 1, f] for f in range(q)]
                       for i, dj in dirs])
        sm = np.array([dj @ resid[i] for i, dj in dirs])
        Uf = U[lo:hi]
        Schur = Dm - np.einsum("mce,mcf->ef", Uf, XU)
        theta = np.linalg.solve(Schur, sm - np.einsum("mce,mc->e", Uf, Xr))
        free = Xr - np.einsum("mce,e->mc", XU, theta)
        for e, (i, d) in enumerate(dirs):
            P[i] += theta[e] * d
    else:
        free = Xr
    P[lo:hi] = free
    return Spline(t, P)


def fit_run(curve: Curve, run: Run, tol: float) -> Spline:
    """The ``"fit"`` method's B-spline of a curved run: knots refined until every knot span is
    within tol of the level-CHECK_LEVEL limit points. Where the limit curve bends so sharply
    (tensions near −1) that the finest knots at FIT_LEVEL do not reach tol, the fit is redone
    from limit points two and four levels finer, with knots as much finer."""
    error = None
    for extra in (0, 2, 4):
        try:
            return _fit_run_at(curve, run, tol, FIT_LEVEL + extra, CHECK_LEVEL + extra,
                               FINEST_KNOTS + extra)
        except BrepError as exc:
            error = exc
    raise error


def _fit_run_at(curve: Curve, run: Run, tol: float, fit_level: int, check_level: int,
                finest_knots: int) -> Spline:
    """The fit of `fit_run` from level-fit_level limit points, measured at level check_level:
    every knot span whose deviation is more than tol halved, and the least squares solved
    again (each solve linear in the knots), down to knots 2^-finest_knots apart.

    (Splitting a bad span at once into as many spans as a cubic's error, falling as the fourth
    power of the spacing, predicts takes fewer solves but gives about 20% more knots, and the
    solves are not what costs.)"""
    sc, uc = curve.samples(run.j, check_level, run.a, run.b)  # the finer first: see `coarser`
    s, u = curve.samples(run.j, fit_level, run.a, run.b)
    breaks = np.array([run.a, *range(math.floor(run.a) + 1, math.ceil(run.b)), run.b], float)
    finest = 0.5**finest_knots * (1.0 + 1e-9)
    while True:
        sp = _lsq(breaks, s, u, run)
        dev = np.linalg.norm(sp(uc) - sc, axis=1)
        where = np.clip(np.searchsorted(breaks, uc, side="right") - 1, 0, len(breaks) - 2)
        worst = np.zeros(len(breaks) - 1)
        np.maximum.at(worst, where, dev)
        bad = np.flatnonzero(worst > tol)
        if bad.size == 0:
            return sp
        width = breaks[bad + 1] - breaks[bad]
        if np.any(width <= finest):
            raise BrepError(
                f"the fitted profile is still {worst.max():.3g} from the limit curve with knots "
                f"2^-{finest_knots} apart (the bound is {tol:.3g})"
            )
        breaks = np.sort(np.concatenate([breaks, 0.5 * (breaks[bad] + breaks[bad + 1])]))


def exact_run(curve: Curve, run: Run) -> Spline:
    """The ``"bspline"`` method: the uniform cubic B-spline of the run, exactly."""
    u0, u1 = round(run.a), round(run.b)
    if abs(run.a - u0) > 1e-12 or abs(run.b - u1) > 1e-12:
        raise BrepError("a corner of a tension-1 profile is not at a whole parameter")
    return Spline(np.arange(u0 - 3, u1 + 4, dtype=float), curve.bspline_controls(u0, u1))


# ---------------------------------------------------------------------------------------------
# OCC's default volume integration, and the edges that keep it accurate
# ---------------------------------------------------------------------------------------------

#: candidate edges whose Gauss rules are evaluated together (about 1M nodes, tens of MB)
_CHUNK = 1 << 16
_G_OCC = np.polynomial.legendre.leggauss(OCC_GAUSS_POINTS)
_G_SPAN = np.polynomial.legendre.leggauss(6)  # exact on a cubic span (degree 8)


def _integrands(sp: Spline, v: np.ndarray, zc: float) -> np.ndarray:
    """x² z', (z − zc) x x', x x' at v (3, len(v)): the parts of what a face of revolution
    contributes to OCC's divergence integral of the volume (times 2π/3, about a reference point
    on the axis at height zc, and its shift along the axis)."""
    (x, z), (dx, dz) = sp.jet(v)
    return np.stack([x * x * dz, (z - zc) * x * dx, x * dx])


def _rule(sp: Spline, lo: np.ndarray, hi: np.ndarray, rule, zc: float) -> np.ndarray:
    """The three integrals over each [lo, hi] by a Gauss rule: (3, len(lo))."""
    nodes, weights = rule
    half = 0.5 * (hi - lo)
    v = (0.5 * (lo + hi))[:, None] + half[:, None] * nodes
    f = _integrands(sp, v.ravel(), zc).reshape(3, lo.shape[0], nodes.shape[0])
    return half * (f @ weights)


class EdgeErrors:
    """The error of OCC's one Gauss rule on the candidate edges of a curved run: the edges from
    knot i to knot i + d of the run's B-spline (``E[i, d]``, d ≤ MAX_EDGE_SPANS: a band, not
    every pair of knots), in volume units, for any reference point of OCC's within ``scale``
    of the axis point at height zc. Edges are lengthened (d doubled, up to MAX_EDGE_SPANS)
    only while their error is within ``budget``."""

    def __init__(self, sp: Spline, a: float, b: float, zc: float, scale: float, budget: float):
        br = sp.breaks
        self.breaks = br = br[(br >= a - 1e-12) & (br <= b + 1e-12)]
        n = self.n = br.shape[0] - 1
        W = self.width = max(1, min(n, MAX_EDGE_SPANS))
        exact = _rule(sp, br[:-1], br[1:], _G_SPAN, zc)
        cum = np.hstack([np.zeros((3, 1)), np.cumsum(exact, axis=1)])
        w = np.array([1.0, 1.0, scale]) * (2.0 * math.pi / 3.0)
        self.E = np.full((n + 1, W + 1), np.inf)
        self.E[:n, 1] = 0.0  # one cubic span: exact
        rows, lo = np.arange(n), 1
        while rows.size and lo < W:
            hi = min(2 * lo, W)
            d = np.arange(lo + 1, hi + 1)
            i = np.repeat(rows, d.size)
            dd = np.tile(d, rows.size)
            keep = i + dd <= n
            i, dd = i[keep], dd[keep]
            if i.size == 0:
                break
            for c in range(0, i.size, _CHUNK):  # bounded memory: 18 nodes per edge
                ic, dc = i[c : c + _CHUNK], dd[c : c + _CHUNK]
                kc = ic + dc
                err = np.abs(_rule(sp, br[ic], br[kc], _G_OCC, zc) - (cum[:, kc] - cum[:, ic]))
                self.E[ic, dc] = w @ err
            rows = rows[(rows + hi <= n) & (self.E[rows, hi] <= budget)]
            lo = hi
        self._into = self._reach = None

    def best(self, mu: np.ndarray):
        """For each price mu (M,): the edges minimising their number + mu × their error:
        (choices: each knot's previous cut per price (n + 1, M), for `path`; edges (M,);
        errors (M,)). One dynamic programme for all prices, over the knots, each looking back
        at most MAX_EDGE_SPANS knots."""
        mu = np.asarray(mu, dtype=np.float64)
        n, W, M = self.n, self.width, mu.shape[0]
        if self._into is None:
            # into[k, W − d]: the error of the edge from knot k − d to knot k (inf: none), so
            # that into[k, W − D:] lists the edges from knots k − D … k − 1 in that order
            into = np.full((n + 1, W + 1), np.inf)
            for d in range(1, W + 1):
                into[d:, W - d] = self.E[: n + 1 - d, d]
            finite = np.isfinite(into)
            self._reach = np.where(finite.any(axis=1), W - np.argmax(finite, axis=1), 0)
            self._into = into
        into, reach = self._into, self._reach
        cost = np.full((n + 1, M), np.inf)
        cost[0] = 0.0
        arg = np.zeros((n + 1, M), dtype=np.int64)
        cols = np.arange(M)
        reach_list = reach.tolist()
        for k0 in range(1, n + 1, 256):
            k1 = min(k0 + 256, n + 1)
            # the candidates' prices, 256 knots at a time: 1 + mu × error (B, W + 1, M)
            price = into[k0:k1, :, None] * mu + 1.0
            for k in range(k0, k1):
                D = reach_list[k]
                # the candidates from knot k − D up to k − 1 (the longest edge first, as
                # ties go)
                c = cost[k - D : k] + price[k - k0, W - D : W]
                arg[k] = c.argmin(axis=0)
                c.min(axis=0, out=cost[k])
            arg[k0:k1] += (np.arange(k0, k1) - reach[k0:k1])[:, None]
        # every price's edges and error at once, walking back from the last knot
        k = np.full(M, n)
        edges, errors = np.zeros(M, dtype=np.int64), np.zeros(M)
        while k.max() > 0:
            go = k > 0
            i = arg[k, cols]
            errors[go] += self.E[i[go], (k - i)[go]]
            edges += go
            k = np.where(go, i, 0)
        return arg, edges, errors

    @staticmethod
    def path(arg: np.ndarray, m: int) -> list[int]:
        """The cut indices of price m of `best`'s choices (arg)."""
        k = arg.shape[0] - 1
        out = [k]
        while k > 0:
            k = int(arg[k, m])
            out.append(k)
        return out[::-1]


def volume_cuts(tables: list[EdgeErrors], budget: float):
    """The fewest edges (the same trade-off of edges against error in every run) whose total
    error is within budget: ([cut parameters of each run], total error).

    The trade-off is a price mu of error (each run's edges minimise their number + mu × their
    error, `EdgeErrors.best`); the answer is the choice just above the price where the error
    comes within budget. A coarse grid of prices brackets it between an infeasible and a
    feasible choice; then the price where their two costs are equal is tried: a choice cheaper
    there lies between them and narrows the bracket, and when there is none the feasible one
    is the answer (a few dynamic programmes, not a bisection of 60)."""

    def choose(mu):
        picks = [t.best(mu) for t in tables]
        edges = sum(e for _, e, _ in picks)
        err = sum(e for _, _, e in picks)
        args = [a for a, _, _ in picks]
        return [(float(mu[m]), int(edges[m]), float(err[m]), (args, m)) for m in range(len(mu))]

    def bracket(found, lo, hi):
        """The dearest infeasible and the cheapest feasible choice (feasible ties: the fewest
        edges, then the least error)."""
        for f in found:
            if f[2] > budget:
                lo = f if lo is None or f[0] > lo[0] else lo
            elif hi is None or (f[1], f[2]) < (hi[1], hi[2]):
                hi = f
        return lo, hi

    lo, hi = bracket(choose(10.0 ** np.linspace(-6.0, 14.0, 16) / budget), None, None)
    if hi is None:  # (not reached: every knot span alone is integrated exactly)
        hi = choose(np.array([1e300]))[0]
    for _ in range(64):
        if lo is None or hi[1] <= lo[1] or lo[2] <= hi[2]:
            break
        cross = (hi[1] - lo[1]) / (lo[2] - hi[2])  # where the two choices cost the same
        a, b = math.log(min(lo[0], cross)), math.log(max(hi[0], cross))
        mus = np.concatenate([[cross], np.exp(np.linspace(a, b, 17)[1:-1])])
        found = choose(mus)
        line = lo[1] + cross * lo[2]
        if found[0][1] + cross * found[0][2] >= line - 1e-12 * line:
            break  # nothing between them costs less there: hi is the answer
        lo, hi = bracket(found, lo, hi)
    _, _, err, (args, m) = hi
    cuts = [t.breaks[np.asarray(EdgeErrors.path(a, m))]
            for t, a in zip(tables, args, strict=True)]
    return cuts, err
