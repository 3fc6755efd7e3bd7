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
        s, _, corners = self.level(CHECK_LEVEL)
        #: a closed curve without corners: one piece, one period of a periodic curve
        self.periodic = self.kind == "closed" and not corners
        xmax = float(np.abs(s[:, 0]).max())
        dz = float(s[:, 1].max() - s[:, 1].min())
        self.size = math.sqrt(8.0 * xmax * xmax + dz * dz)  # the 3-D bounding box's diagonal
        self.zc = 0.5 * float(s[:, 1].max() + s[:, 1].min())

    def level(self, K: int):
        if K not in self._cache:
            self._cache[K] = limit_profile(
                self.points,
                self.tensions,
                kind=self.kind,
                poles=self.poles,
                ends=self.ends,
                levels=K,
            )
        return self._cache[K]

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
        any [a, b] within two periods from its start)."""
        s, u = self.spans(K)[j]
        if self.periodic:
            s = np.vstack([s, s[1:]])
            u = np.concatenate([u, u[1:] + (u[-1] - u[0])])
        q = 0.25 * 0.5**K
        sel = (u >= a - q) & (u <= b + q)
        return s[sel], u[sel]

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
        self._cache, self._spans = {}, {}
        self.periodic = False
        self.size, self.zc, self._volume = size, zc, volume

    def level(self, K: int):
        if K not in self._cache:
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
            self._cache[K] = (s[sel], par[sel], inner)
        return self._cache[K]

    def pole_start(self, u: float) -> bool:
        return self.mirror == "first" and u == self.window[0]

    def pole_end(self, u: float) -> bool:
        return self.mirror == "last" and u == self.window[1]

    def volume(self) -> float:
        return self._volume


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
            run.first, run.last = ss[0], ss[-1]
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
    """The nonzero B-spline basis functions of knot vector t and degree deg at u: (first index
    (m,), values (m, deg + 1)), for u in [t[deg], t[-deg - 1]] (Cox–de Boor, The NURBS Book
    A2.2)."""
    u = np.asarray(u, dtype=np.float64)
    n = len(t) - deg - 1
    span = np.clip(np.searchsorted(t, u, side="right") - 1, deg, n - 1)
    N = np.zeros((u.shape[0], deg + 1))
    N[:, 0] = 1.0
    left = np.zeros((u.shape[0], deg + 1))
    right = np.zeros((u.shape[0], deg + 1))
    for j in range(1, deg + 1):
        left[:, j] = u - t[span + 1 - j]
        right[:, j] = t[span + j] - u
        saved = np.zeros(u.shape[0])
        for r in range(j):
            temp = N[:, r] / (right[:, r + 1] + left[:, j - r])
            N[:, r] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        N[:, j] = saved
    return span - deg, N


class Spline:
    """A cubic B-spline of the (x, z) plane: knot vector t (clamped, or unclamped for the
    uniform B-spline of a polygon), control points P; periodic: t is one period of breakpoints
    and P its len(t) − 1 control points."""

    def __init__(self, t, P, periodic=False):
        self.t, self.P, self.periodic = np.asarray(t, float), np.asarray(P, float), periodic

    def _flat(self):
        """Knot vector and control points without periodicity."""
        if not self.periodic:
            return self.t, self.P
        b, k = self.t, self.t.shape[0] - 1
        T = b[-1] - b[0]
        t = np.concatenate([b[k - 3 : k] - T, b, b[1:4] + T])
        return t, self.P[np.arange(k + 3) % k]

    def __call__(self, u, der: int = 0) -> np.ndarray:
        t, P = self._flat()
        deg = 3
        for _ in range(der):
            P = deg * np.diff(P, axis=0) / (t[deg + 1 : -1] - t[1 : -deg - 1])[:, None]
            t = t[1:-1]
            deg -= 1
        first, N = _local_basis(t, deg, np.asarray(u, float))
        return np.einsum("mr,mrk->mk", N, P[first[:, None] + np.arange(deg + 1)])

    @property
    def breaks(self) -> np.ndarray:
        """The distinct knots over the curve's range."""
        t, _ = self._flat()
        lo, hi = t[3], t[-4]
        return np.unique(t[(t >= lo) & (t <= hi)])


def _clamped(breaks) -> np.ndarray:
    b = np.asarray(breaks, float)
    return np.concatenate([[b[0]] * 3, b, [b[-1]] * 3])


def _normal(t, u, s, k=None):
    """The normal equations of fitting samples s at u with the cubic B-splines of knot vector t:
    Gram matrix and right-hand side (columns folded modulo k: a periodic spline)."""
    first, N = _local_basis(t, 3, u)
    n = len(t) - 4 if k is None else k
    idx = first[:, None] + np.arange(4)
    if k is not None:
        idx %= k
    G, rhs = np.zeros((n, n)), np.zeros((n, 2))
    for r in range(4):
        np.add.at(rhs, idx[:, r], N[:, r, None] * s)
        for c in range(4):
            np.add.at(G, (idx[:, r], idx[:, c]), N[:, r] * N[:, c])
    return G, rhs


def _lsq(breaks, s, u, run: Run) -> Spline:
    """The least-squares cubic B-spline with the given breakpoints through the samples s at
    parameters u: periodic, or through s[0] and s[-1] with the run's end tangents (by the
    normal equations: B-splines on dense samples are well conditioned)."""
    if run.periodic:
        k = len(breaks) - 1
        sp = Spline(breaks, np.zeros((k, 2)), periodic=True)
        G, rhs = _normal(sp._flat()[0], u, s, k)
        sp.P = np.linalg.solve(G, rhs)
        return sp
    t = _clamped(breaks)
    G, rhs = _normal(t, u, s)
    n = G.shape[0]
    # the control points (x then z, 2n) are c + S y for the unknowns y
    c = np.zeros(2 * n)
    cols = []
    p0, p1 = s[0], s[-1]
    c[[0, n]], c[[n - 1, 2 * n - 1]] = p0, p1
    free = list(range(1, n - 1))
    if run.d0 is not None:
        free.remove(1)
        c[[1, n + 1]] = p0
        col = np.zeros(2 * n)
        col[[1, n + 1]] = run.d0
        cols.append(col)
    if run.d1 is not None:
        free.remove(n - 2)
        c[[n - 2, 2 * n - 2]] = p1
        col = np.zeros(2 * n)
        col[[n - 2, 2 * n - 2]] = -run.d1
        cols.append(col)
    for i in free:
        for j in (i, n + i):
            col = np.zeros(2 * n)
            col[j] = 1.0
            cols.append(col)
    P = c.reshape(2, n).T.copy()
    if cols:
        S = np.column_stack(cols)
        HS = np.vstack([G @ S[:n], G @ S[n:]])
        b = np.concatenate([rhs[:, 0] - G @ c[:n], rhs[:, 1] - G @ c[n:]])
        y = np.linalg.solve(S.T @ HS, S.T @ b)
        P = (c + S @ y).reshape(2, n).T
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
    s, u = curve.samples(run.j, fit_level, run.a, run.b)
    sc, uc = curve.samples(run.j, check_level, run.a, run.b)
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

_G_OCC = np.polynomial.legendre.leggauss(OCC_GAUSS_POINTS)
_G_SPAN = np.polynomial.legendre.leggauss(6)  # exact on a cubic span (degree 8)


def _integrands(sp: Spline, v: np.ndarray, zc: float) -> np.ndarray:
    """x² z', (z − zc) x x', x x' at v (3, len(v)): the parts of what a face of revolution
    contributes to OCC's divergence integral of the volume (times 2π/3, about a reference point
    on the axis at height zc, and its shift along the axis)."""
    p, d = sp(v), sp(v, 1)
    x, z, dx, dz = p[:, 0], p[:, 1], d[:, 0], d[:, 1]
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
    knot i to knot k of the run's B-spline, in volume units, for any reference point of OCC's
    within ``scale`` of the axis point at height zc. Edges are lengthened (k − i doubled, up to
    MAX_EDGE_SPANS) only while their error is within ``budget``."""

    def __init__(self, sp: Spline, a: float, b: float, zc: float, scale: float, budget: float):
        br = sp.breaks
        self.breaks = br = br[(br >= a - 1e-12) & (br <= b + 1e-12)]
        n = self.n = br.shape[0] - 1
        exact = _rule(sp, br[:-1], br[1:], _G_SPAN, zc)
        cum = np.hstack([np.zeros((3, 1)), np.cumsum(exact, axis=1)])
        w = np.array([1.0, 1.0, scale]) * (2.0 * math.pi / 3.0)
        self.E = np.full((n + 1, n + 1), np.inf)
        self.E[np.arange(n), np.arange(1, n + 1)] = 0.0  # one cubic span: exact
        rows, lo = np.arange(n), 1
        while rows.size and lo < min(n, MAX_EDGE_SPANS):
            hi = min(2 * lo, n, MAX_EDGE_SPANS)
            d = np.arange(lo + 1, hi + 1)
            i = np.repeat(rows, d.size)
            k = i + np.tile(d, rows.size)
            keep = k <= n
            i, k = i[keep], k[keep]
            if i.size == 0:
                break
            err = np.abs(_rule(sp, br[i], br[k], _G_OCC, zc) - (cum[:, k] - cum[:, i]))
            self.E[i, k] = w @ err
            longest = np.minimum(rows + hi, n)
            rows = rows[(longest - rows == hi) & (self.E[rows, longest] <= budget)]
            lo = hi

    def best(self, mu: float):
        """The edges minimising their number + mu × their error: (cut indices, error)."""
        n = self.n
        cost = np.full(n + 1, np.inf)
        cost[0] = 0.0
        arg = np.zeros(n + 1, dtype=np.int64)
        for k in range(1, n + 1):
            c = cost[:k] + 1.0 + mu * self.E[:k, k]
            arg[k] = int(np.argmin(c))
            cost[k] = c[arg[k]]
        cuts, k = [n], n
        while k > 0:
            k = int(arg[k])
            cuts.append(k)
        cuts = cuts[::-1]
        return cuts, float(sum(self.E[i, k] for i, k in itertools.pairwise(cuts)))


def volume_cuts(tables: list[EdgeErrors], budget: float):
    """The fewest edges (the same trade-off of edges against error in every run) whose total
    error is within budget: ([cut parameters of each run], total error)."""
    best = None
    lo, hi = -6.0, 14.0  # log10 of the price of an error of `budget`
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        picks = [t.best(10.0**mid / budget) for t in tables]
        err = sum(e for _, e in picks)
        edges = sum(len(c) - 1 for c, _ in picks)
        if err <= budget:
            if best is None or (edges, err) < (best[0], best[1]):
                best = (edges, err, picks)
            hi = mid
        else:
            lo = mid
    if best is None:  # (not reached: every knot span alone is integrated exactly)
        picks = [t.best(1e300) for t in tables]
        best = (0, sum(e for _, e in picks), picks)
    cuts = [t.breaks[np.asarray(c)] for t, (c, _) in zip(tables, best[2], strict=True)]
    return cuts, best[1]
