"""The numpy half of the smooth B-rep (`revsub.export.brep_fit`) against slow, obvious
references: the banded least squares against dense normal equations, the block-tridiagonal
solve against numpy's, coarser levels against a direct sampling, the bisected sample windows
against masks, and the volume cuts against a bisection of the price. No OCP needed."""

import itertools
import math
import pathlib

import numpy as np
import pytest

from revsub.export import brep_fit as bf
from revsub.lang.source import Source
from revsub.model import load

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"

SHAPES = {
    "vase": (EXAMPLES / "vase.rsub").read_text(),
    "bottle": (EXAMPLES / "bottle.rsub").read_text(),
    "bell": "profile b { (10, 0) tension 2 (20, 10) (12, 25) tension 0.5 (4, 40) }\n"
    "surface bell = revolve b\n",
    "lens": "profile l { (0, 0) sharp (5, 5) tension 3 (0, 10) sharp }\nsolid lens = revolve l\n",
    "ring": "profile r closed { (20, 0) tension 2 (30, -5) tension 0.3 (35, 5) (25, 10) }\n"
    "solid ring = revolve r\n",
    "egg": "profile e { (0, 0) tension 3 (10, 2) tension 0.5 (12, 15) (6, 25) (0, 27) }\n"
    "solid egg = revolve e\n",
}


def shape(name):
    model = load(Source(f"{name}.rsub", SHAPES[name]))
    return next(iter(model.shapes.values()))


def dense_lsq(breaks, s, u, run):
    """The fit as the B-rep first made it: dense normal equations, the end conditions as a
    dense change of unknowns (O(n³))."""
    if run.periodic:
        k = len(breaks) - 1
        flat = bf.Spline(breaks, np.zeros((k, 2)), periodic=True)._flat()[0]
        first, N = bf._local_basis(flat, 3, u)
        idx = (first[:, None] + np.arange(4)) % k
        G, rhs = np.zeros((k, k)), np.zeros((k, 2))
        for r in range(4):
            np.add.at(rhs, idx[:, r], N[r][:, None] * s)
            for c in range(4):
                np.add.at(G, (idx[:, r], idx[:, c]), N[r] * N[c])
        return np.linalg.solve(G, rhs)
    t = bf._clamped(breaks)
    first, N = bf._local_basis(t, 3, u)
    n = len(t) - 4
    G, rhs = np.zeros((n, n)), np.zeros((n, 2))
    for r in range(4):
        np.add.at(rhs, first + r, N[r][:, None] * s)
        for c in range(4):
            np.add.at(G, (first + r, first + c), N[r] * N[c])
    c = np.zeros(2 * n)
    c[[0, n]], c[[n - 1, 2 * n - 1]] = s[0], s[-1]
    cols, free = [], list(range(1, n - 1))
    for i, d, p in ((1, run.d0, s[0]), (n - 2, None if run.d1 is None else -run.d1, s[-1])):
        if d is not None:
            free.remove(i)
            c[[i, n + i]] = p
            col = np.zeros(2 * n)
            col[[i, n + i]] = d
            cols.append(col)
    for i in free:
        for j in (i, n + i):
            col = np.zeros(2 * n)
            col[j] = 1.0
            cols.append(col)
    S = np.column_stack(cols)
    H = np.zeros((2 * n, 2 * n))
    H[:n, :n] = H[n:, n:] = G
    b = np.concatenate([rhs[:, 0], rhs[:, 1]]) - H @ c
    y = np.linalg.solve(S.T @ H @ S, S.T @ b)
    return (c + S @ y).reshape(2, n).T


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_banded_least_squares_is_the_dense_one(name):
    """Every curved run of every kind (end tangents or not, periodic), at the knots of its
    first refinement and finer ones: the same control points as the dense solve."""
    sh = shape(name)
    curve = bf.Curve(sh)
    runs = [r for r in bf.find_runs(curve) if not r.straight]
    assert runs
    kinds = set()
    for run in runs:
        s, u = curve.samples(run.j, bf.FIT_LEVEL, run.a, run.b)
        breaks = np.array([run.a, *range(math.floor(run.a) + 1, math.ceil(run.b)), run.b])
        for _ in range(3):
            fast = bf._lsq(breaks, s, u, run).P
            slow = dense_lsq(breaks, s, u, run)
            assert fast.shape == slow.shape
            assert np.abs(fast - slow).max() <= 1e-11 * curve.size
            breaks = np.sort(np.concatenate([breaks, 0.5 * (breaks[1:] + breaks[:-1])]))
        kinds.add((run.periodic, run.d0 is not None, run.d1 is not None))
    if name == "ring":
        assert (True, False, False) in kinds


@pytest.mark.parametrize("m", [1, 5, 64, 65, 97, 1000])
@pytest.mark.parametrize("p", [1, 3])
def test_band_solve_is_numpy_solve(m, p):
    rng = np.random.default_rng(m + 10 * p)
    bands = rng.uniform(-0.4, 0.4, (p + 1, m)) / p
    bands[0] = 2.0 + rng.uniform(0.0, 1.0, m)
    B = rng.normal(size=(m, 3))
    A = bf._band_dense(bands)
    assert np.array_equal(A, A.T)
    X = bf._band_solve(bands, B)
    np.testing.assert_allclose(X, np.linalg.solve(A, B), rtol=0, atol=1e-12)
    np.testing.assert_allclose(bf._band_matvec(bands, X), B, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_coarser_levels_are_the_direct_samples(name):
    """Level FIT_LEVEL taken from level CHECK_LEVEL's samples: the same parameters and corners
    as sampling it directly, the same points to rounding."""
    sh = shape(name)
    curve = bf.Curve(sh)
    fine = curve.level(bf.CHECK_LEVEL)
    for K in (bf.FIT_LEVEL, 5, 2):
        s, par, corners = bf.coarser(fine, K)
        s0, par0, corners0 = curve._sample(K)
        assert np.array_equal(par, par0)
        assert corners == list(corners0)
        assert np.abs(s - s0).max() <= 1e-13 * curve.size


def test_sample_windows_are_the_masked_ones():
    sh = shape("vase")
    curve = bf.Curve(sh)
    for j, (s, u) in enumerate(curve.spans(bf.FIT_LEVEL)):
        q = 0.25 * 0.5**bf.FIT_LEVEL
        for a, b in itertools.combinations(np.linspace(u[0] - 0.3, u[-1] + 0.3, 9), 2):
            got, at = curve.samples(j, bf.FIT_LEVEL, a, b)
            sel = (u >= a - q) & (u <= b + q)
            assert np.array_equal(got, s[sel]) and np.array_equal(at, u[sel])


def test_polynomial_pieces_are_the_bspline():
    sh = shape("egg")
    curve = bf.Curve(sh)
    (run,) = [r for r in bf.find_runs(curve) if not r.straight]
    sp = bf.fit_run(curve, run, bf.FIT_TOLERANCE * curve.size)
    u = np.linspace(run.a, run.b, 2001)
    for der in range(4):
        scale = np.abs(sp.de_boor(u, der)).max()
        assert np.abs(sp(u, der) - sp.de_boor(u, der)).max() <= 1e-11 * scale
    # an edge's own poles and knots make the same curve on its stretch
    br = sp.breaks
    a, b = br[3], br[9]
    t, P = sp.local(a, b)
    v = np.linspace(a, b, 101)
    assert np.abs(bf.Spline(t, P).de_boor(v) - sp.de_boor(v)).max() <= 1e-12 * curve.size


def bisected_cuts(tables, budget):
    """The volume cuts as the B-rep first chose them: 60 bisections of the log price, every
    price's dynamic programme on its own."""
    best = None
    lo, hi = -6.0, 14.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        picks = []
        for t in tables:
            arg, edges, err = t.best(np.array([10.0**mid / budget]))
            picks.append((t.path(arg, 0), float(err[0])))
        err = sum(e for _, e in picks)
        edges = sum(len(c) - 1 for c, _ in picks)
        if err <= budget:
            if best is None or (edges, err) < (best[0], best[1]):
                best = (edges, err)
            hi = mid
        else:
            lo = mid
    return best


@pytest.mark.parametrize("name", ["vase", "bottle", "egg", "ring"])
def test_volume_cuts_are_the_bisected_ones(name):
    sh = shape(name)
    curve = bf.Curve(sh)
    curved = [r for r in bf.find_runs(curve) if not r.straight]
    budget = bf.VOLUME_TOLERANCE * curve.volume()
    splines = [bf.fit_run(curve, r, bf.FIT_TOLERANCE * curve.size) for r in curved]
    tables = [bf.EdgeErrors(sp, r.a, r.b, curve.zc, curve.size, budget)
              for sp, r in zip(splines, curved, strict=True)]
    cuts, err = bf.volume_cuts(tables, budget)
    edges = sum(len(c) - 1 for c in cuts)
    assert err <= budget
    assert (edges, err) == pytest.approx(bisected_cuts(tables, budget), rel=1e-12)
    for c, t in zip(cuts, tables, strict=True):
        assert c[0] == t.breaks[0] and c[-1] == t.breaks[-1] and np.all(np.diff(c) > 0)
