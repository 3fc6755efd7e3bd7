"""`revsub.kernel.shell.offset_curve` (cuts on a slot polyline with a tree of boxes, near
linear) against the straightforward algorithm it replaced (kept below verbatim: each cut an
O(m) rebuild of the arrays and a box test of every outgoing segment), on random profiles with
sharp corners, open and closed, both signs of T, samples crowding towards the corners, meetings
near and far and cuts that swallow other corners: the same points and tangents bit for bit, or
the same ShellError with the same ``where``."""

from __future__ import annotations

import collections

import numpy as np
import pytest

from revsub.kernel.shell import ShellError, offset_curve

RAISED: collections.Counter = collections.Counter()

# -- the reference: main's offset_curve before the slot polyline (d11cae5), verbatim but for
# -- its name and the counters of which error it raised ------------------------------------


def _rot(v: np.ndarray) -> np.ndarray:
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _unrot(v: np.ndarray) -> np.ndarray:
    return np.stack([v[..., 1], -v[..., 0]], axis=-1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _crossings(A, B, C, D):
    """Where segments A[j] → B[j] (a, 2) meet segments C[k] → D[k] (b, 2): (j (h,), k (h,),
    t (h,)) int, int, float64, the meeting point A[j] + t (B[j] − A[j])."""
    r = (B - A)[:, None, :]
    s = (D - C)[None, :, :]
    q = C[None, :, :] - A[:, None, :]
    den = r[..., 0] * s[..., 1] - r[..., 1] * s[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (q[..., 0] * s[..., 1] - q[..., 1] * s[..., 0]) / den
        u = (q[..., 0] * r[..., 1] - q[..., 1] * r[..., 0]) / den
    hit = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    jj, kk = np.nonzero(hit)
    return jj, kk, t[jj, kk]


def _fit(p: np.ndarray, a: int, side: tuple[int, int]):
    """The line or circle through the offset points (m, 2) of one side (indices side[0] ..
    side[1]) around its segment a → a + 1: ("line", point (2,), direction (2,)), ("circle",
    centre (2,), radius), or None where the points are too close to tell. Three consecutive
    exact offset points of an arc lie on its offset circle and of a straight span on its
    offset line, so their meeting is exact there."""
    lo, hi = side
    i = a - 1 if a - 1 >= lo else a
    if i + 2 > hi:
        return "line", p[a], p[a + 1] - p[a]
    q0, q1, q2 = p[i], p[i + 1], p[i + 2]
    u, v = q1 - q0, q2 - q1
    cross = u[0] * v[1] - u[1] * v[0]
    # rounding moves each point by up to δ and the cross product by up to 2δ(|u| + |v|):
    # below that the points are straight; a circle not far above it is not told by them
    noise = 8 * np.finfo(np.float64).eps * float(np.abs(p[i : i + 3]).max()) * (
        float(np.linalg.norm(u)) + float(np.linalg.norm(v)))
    if abs(cross) <= noise:
        return "line", p[a], p[a + 1] - p[a]
    if abs(cross) < 1e6 * noise:
        return None
    w = q2 - q0  # the circumcentre, from q0: |u|² (w⊥) − |w|² (u⊥) over 2 (u × w)
    uw = u[0] * w[1] - u[1] * w[0]
    uu, ww = float(u @ u), float(w @ w)
    centre = q0 + np.array([w[1] * uu - u[1] * ww, u[0] * ww - w[0] * uu]) / (2 * uw)
    return "circle", centre, float(np.linalg.norm(q1 - centre))


def _meetings(f, g) -> list:
    """The meeting points (2,) of two lines or circles (`_fit`)."""
    if f[0] == "circle" and g[0] == "line":
        f, g = g, f
    if f[0] == "line" and g[0] == "line":
        (_, p, d), (_, q, e) = f, g
        den = d[0] * e[1] - d[1] * e[0]
        if den == 0:
            return []
        r = q - p
        return [p + (r[0] * e[1] - r[1] * e[0]) / den * d]
    if f[0] == "line":  # |p + t d − c|² = R²
        (_, p, d), (_, c, R) = f, g
        r = p - c
        aa, bb, cc = float(d @ d), 2 * float(d @ r), float(r @ r) - R * R
        disc = bb * bb - 4 * aa * cc
        if disc < 0:
            return []
        sq = np.sqrt(disc)
        return [p + ((-bb - sq) / (2 * aa)) * d, p + ((-bb + sq) / (2 * aa)) * d]
    (_, c0, r0), (_, c1, r1) = f, g
    dv = c1 - c0
    dist = float(np.linalg.norm(dv))
    if dist == 0:
        return []
    x = (dist * dist + r0 * r0 - r1 * r1) / (2 * dist)
    h2 = r0 * r0 - x * x
    if h2 < 0:
        return []
    h = np.sqrt(h2)
    base, perp = c0 + x * dv / dist, np.array([-dv[1], dv[0]]) / dist
    return [base - h * perp, base + h * perp]


def _refine(p, a: int, side_a, b: int, side_b, meet: np.ndarray) -> np.ndarray:
    """The meeting of the offset polylines' segments a → a + 1 and b → b + 1, ``meet`` (2,),
    moved onto the meeting of the two sides' exact offsets where those are lines or circles
    (`_fit`): a chord of a curved side meets the other side off its offset by the chord's
    sagitta. Kept where no meeting of the fits is within a segment of ``meet``."""
    reach = 0.5 * max(float(np.linalg.norm(p[a + 1] - p[a])),
                      float(np.linalg.norm(p[b + 1] - p[b])))
    f, g = _fit(p, a, side_a), _fit(p, b, side_b)
    if f is None or g is None or (f[0] == "line" and g[0] == "line"):
        return meet  # the chords' meeting is the lines' (to rounding)
    best = None
    for q in _meetings(f, g):
        d = float(np.linalg.norm(q - meet))
        if d <= reach and (best is None or d < best[0]):
            best = (d, q)
    return meet if best is None else best[1]


def _cut(p: np.ndarray, tans: np.ndarray, mark: np.ndarray, c: int, corner):
    """Cut the offset polyline ``p`` (m, 2) (unit tangents ``tans`` (m, 2), cut marks ``mark``
    (m,) int) where its side up to index ``c`` (the incoming side's last point) meets its side
    from ``c + 1``: the points between are replaced by the meeting point, a corner of the
    offset (its tangent the bisector, no mark). Returns the new (p, tans, mark).

    The meeting nearest the corner along the incoming side is taken (the last incoming
    segment that meets the outgoing side, at its first outgoing segment). The whole of both
    sides is searched, whatever the sampling: the limit samples crowd towards a sharp corner,
    so a fixed count of segments reaches a shorter distance at each finer level. Incoming
    segments are taken in blocks from the corner back, each against the outgoing segments
    whose boxes overlap the block's, so the work stays near linear."""
    m = p.shape[0]
    if c < 1 or c + 2 > m - 1:
        RAISED["bounds"] += 1
        raise ShellError("the wall cannot be cut at this corner", corner)
    C, D = p[c + 1 : m - 1], p[c + 2 : m]  # outgoing segments k → k + 1
    lo_o, hi_o = np.minimum(C, D), np.maximum(C, D)
    block = 256
    hi_j = c  # incoming segments j → j + 1 for j in [lo_j, hi_j)
    while hi_j > 0:
        lo_j = max(0, hi_j - block)
        A, B = p[lo_j:hi_j], p[lo_j + 1 : hi_j + 1]
        lo_b = np.minimum(A, B).min(axis=0)
        hi_b = np.maximum(A, B).max(axis=0)
        near = np.flatnonzero(np.all((hi_o >= lo_b) & (lo_o <= hi_b), axis=1))
        if near.size:
            jj, kk, tt = _crossings(A, B, C[near], D[near])
            if jj.size:
                best = np.lexsort((kk, -jj))[0]  # the last j, its first k
                j, k = int(jj[best]), int(near[kk[best]])
                meet = A[j] + tt[best] * (B[j] - A[j])
                meet = _refine(p, lo_j + j, (0, c), c + 1 + k, (c + 1, m - 1), meet)
                first, last = lo_j + j + 1, c + 1 + k  # points first..last become the meeting
                bisector = _unit(_unit(B[j] - A[j]) + _unit(D[k] - C[k]))
                keep = np.r_[0:first, last + 1 : m]
                at = first
                p = np.insert(p[keep], at, meet, axis=0)
                tans = np.insert(tans[keep], at, bisector, axis=0)
                mark = np.insert(mark[keep], at, -1)
                return p, tans, mark
        hi_j = lo_j
    RAISED["no meeting"] += 1
    raise ShellError("the two sides of the wall do not meet at this corner", corner)


def reference_offset_curve(samples, left, corners, T: float, *, closed: bool,
                           arc_step: float, sides=None):
    """The offset of a sampled curve by T along its left unit normals, corners joined.

    samples (n, 2), left (n, 2) unit normals to the left of travel, corners (n,) bool (sharp
    corners, where ``left`` is the bisector, the normal of neither side), closed: periodic.
    arc_step: the largest angle (radians) between points of a corner's arc. sides: None or
    (n, 2, 2) float64, at each corner the unit tangents (incoming, outgoing) of its two sides
    along the travel, exact (the limit curve's one-sided tangents); None takes each side's
    tangent from its chord next to the corner, exact for straight spans only (so does a corner
    whose row of ``sides`` is not finite). Returns (points
    (m, 2), unit tangents (m, 2) along the travel direction). Raises ShellError where the
    sides of a corner do not meet."""
    n = samples.shape[0]
    pts: list = []
    tans: list = []
    cuts: list[tuple[int, np.ndarray]] = []
    travel = _unrot(left)
    for i in range(n):
        s = samples[i]
        if not corners[i] or (not closed and i in (0, n - 1)):
            pts.append(s + T * left[i])
            tans.append(travel[i])
            continue
        if sides is not None and np.all(np.isfinite(sides[i])):
            t_in, t_out = sides[i, 0], sides[i, 1]
        else:
            t_in = _unit(s - samples[(i - 1) % n])
            t_out = _unit(samples[(i + 1) % n] - s)
        l_in, l_out = _rot(t_in), _rot(t_out)
        turn = t_in[0] * t_out[1] - t_in[1] * t_out[0]  # > 0: the curve turns left
        if turn * T > 0:  # the wall is inside the turn: its two sides are cut where they meet
            cuts.append((len(pts), s))
            pts += [s + T * l_in, s + T * l_out]
            tans += [t_in, t_out]
            continue
        # away from the turn: the arc of radius |T| around the corner, from side to side
        a0 = np.arctan2(l_in[1], l_in[0])
        da = (np.arctan2(l_out[1], l_out[0]) - a0 + np.pi) % (2 * np.pi) - np.pi
        k = max(1, int(np.ceil(abs(da) / arc_step)))
        for j in range(k + 1):
            a = a0 + da * j / k
            d = np.array([np.cos(a), np.sin(a)])
            pts.append(s + T * d)
            tans.append(_unit(np.sign(T) * np.sign(da) * _rot(d)))
    p, t = np.asarray(pts, dtype=np.float64), np.asarray(tans, dtype=np.float64)
    mark = np.full(p.shape[0], -1)
    for q, (c, _) in enumerate(cuts):
        mark[c] = q
    for q in reversed(range(len(cuts))):
        corner = cuts[q][1]
        at = np.flatnonzero(mark == q)
        if not at.size:  # another corner's cut took this one away: the wall folds there
            RAISED["swallowed"] += 1
            raise ShellError("the two sides of the wall do not meet at this corner", corner)
        c = int(at[0])
        if closed:  # the corner in the middle, each side half of the loop
            shift = c - p.shape[0] // 2
            p, t, mark = (np.roll(a, -shift, axis=0) for a in (p, t, mark))
            c -= shift
        p, t, mark = _cut(p, t, mark, c, corner)
    return _weld(p, t, closed)


def _weld(p: np.ndarray, t: np.ndarray, closed: bool):
    keep = np.ones(p.shape[0], dtype=bool)
    keep[1:] = np.any(p[1:] != p[:-1], axis=1)
    if closed and p.shape[0] > 1 and np.array_equal(p[0], p[-1]):
        keep[-1] = False
    return p[keep], t[keep]


# -- random profiles ------------------------------------------------------------------------


def crowded(rng, a, b, bulge):
    """Samples (k, 2) of a span from a to b (a included, b not), crowding geometrically
    towards both ends as limit samples do towards a sharp corner; bowed sideways by ``bulge``
    (a parabola: 0 keeps the span straight)."""
    k = int(rng.integers(1, 6))
    ratio = rng.uniform(0.3, 0.7)
    half = 0.5 * ratio ** np.arange(k)[::-1]  # 0 < ... < 0.5
    u = np.unique(np.concatenate([[0.0], half, 1.0 - half]))
    u = u[u < 1.0]
    d = b - a
    side = np.array([-d[1], d[0]])
    return a + u[:, None] * d + (bulge * 4 * u * (1 - u))[:, None] * side


def sampled(rng, corner_pts, closed):
    """The samples (n, 2) of the polygon through corner_pts (open or closed) and which are its
    corners (n,) bool."""
    pts, flags = [], []
    K = corner_pts.shape[0]
    for i in range(K if closed else K - 1):
        a, b = corner_pts[i], corner_pts[(i + 1) % K]
        bulge = 0.0 if rng.random() < 0.6 else rng.uniform(-0.2, 0.2)
        s = crowded(rng, a, b, bulge)
        pts.append(s)
        flags.append(np.r_[True, np.zeros(s.shape[0] - 1, dtype=bool)])
    if not closed:
        pts.append(corner_pts[-1:])
        flags.append(np.array([True]))
    return np.concatenate(pts), np.concatenate(flags)


def normals_and_sides(rng, samples, corners, closed):
    """Unit left normals (n, 2): the chords' bisector at corners, the neighbours' chord's
    normal elsewhere; sides None or (n, 2, 2) the chords' tangents at the corners (a few rows
    NaN: taken from the chords by offset_curve)."""
    n = samples.shape[0]
    nxt = samples[(np.arange(n) + 1) % n]
    prv = samples[(np.arange(n) - 1) % n]
    if not closed:
        nxt[-1] = 2 * samples[-1] - samples[-2]
        prv[0] = 2 * samples[0] - samples[1]
    t_in, t_out = _unit(samples - prv), _unit(nxt - samples)
    left = _rot(_unit(t_in + t_out))
    left[~corners] = _rot(_unit(nxt - prv))[~corners]
    sides = None
    if rng.random() < 0.5:
        sides = np.full((n, 2, 2), np.nan)
        sides[corners, 0], sides[corners, 1] = t_in[corners], t_out[corners]
        sides[rng.random(n) < 0.2] = np.nan
    return left, sides


def random_case(rng):
    closed = bool(rng.random() < 0.4)
    K = int(rng.integers(3, 40))
    if closed:  # a star-shaped polygon: simple, of K sharp corners
        th = np.sort(rng.uniform(0, 2 * np.pi, K))
        r = rng.uniform(0.5, 1.5, K)
        corner_pts = np.stack([3 + r * np.cos(th), r * np.sin(th)], axis=1)
    else:  # a random walk, turning up to 170 degrees at each corner
        ang = np.cumsum(rng.uniform(-1, 1, K) * np.radians(170))
        step = rng.uniform(0.2, 1.0, K)[:, None] * np.stack([np.cos(ang), np.sin(ang)], 1)
        corner_pts = np.cumsum(np.r_[[[2.0, 0.0]], step], axis=0)
    samples, corners = sampled(rng, corner_pts, closed)
    left, sides = normals_and_sides(rng, samples, corners, closed)
    T = float(rng.choice([-1, 1]) * 10 ** rng.uniform(-2.5, -0.3))
    return samples, left, corners, T, closed, float(rng.uniform(0.05, 1.0)), sides


def outcome(fn, *args, **kw):
    try:
        return "ok", fn(*args, **kw)
    except ShellError as exc:
        return "error", (str(exc), exc.where)


def same(samples, left, corners, T, closed, arc_step, sides):
    """Both offset_curves on one profile: the same points and tangents bit for bit or the same
    error at the same point. Returns what happened."""
    kw = dict(closed=closed, arc_step=arc_step, sides=sides)
    ref = outcome(reference_offset_curve, samples, left, corners, T, **kw)
    new = outcome(offset_curve, samples, left, corners, T, **kw)
    assert new[0] == ref[0], (new, ref)
    if ref[0] == "error":
        assert new[1] == ref[1]
        return ref[1][0]
    (p, t), (p0, t0) = new[1], ref[1]
    assert p.dtype == p0.dtype == np.float64 and p.shape == p0.shape and t.shape == t0.shape
    # NaN where both make one (a degenerate random profile): bit for bit otherwise
    assert np.array_equal(p, p0, equal_nan=True) and np.array_equal(t, t0, equal_nan=True)
    return "ok"


def test_random_profiles_give_the_old_walls_bit_for_bit():
    rng = np.random.default_rng(20261222)
    RAISED.clear()
    seen: collections.Counter = collections.Counter()
    for _ in range(400):
        seen[same(*random_case(rng))] += 1
    # the cases reach every way out: walls, corners swallowed by a neighbour's cut, sides
    # that never meet
    assert seen["ok"] >= 120, seen
    assert RAISED["swallowed"] >= 10 and RAISED["no meeting"] >= 10, RAISED


def zigzag(n, crowd):
    pts = np.array([(20 + (i % 2) * 2, 2 * i) for i in range(n)], dtype=float)
    half = 0.5 ** np.arange(1, crowd + 1)
    u = np.unique(np.r_[0.0, half, 1 - half])  # each span's samples crowding at both ends
    spans = pts[:-1, None, :] + u[None, :, None] * (pts[1:] - pts[:-1])[:, None, :]
    samples = np.concatenate([spans.reshape(-1, 2), pts[-1:]])
    corners = np.zeros(samples.shape[0], dtype=bool)
    corners[:: u.size] = True
    return samples, corners


@pytest.mark.parametrize(("T", "raised"), [(0.3, None), (-0.3, None), (-2.5, None),
                                           (4.0, "no meeting"), (-6.0, "swallowed")])
def test_a_long_zigzag_crowded_at_its_corners(T, raised):
    # 120 sharp corners, 24 samples a span: the benchmark's wall; thick enough, a corner's
    # sides meet nowhere (4) or its cut point is taken by its neighbour's cut (-6)
    samples, corners = zigzag(120, 12)
    rng = np.random.default_rng(7)
    left, sides = normals_and_sides(rng, samples, corners, False)
    RAISED.clear()
    got = same(samples, left, corners, T, False, 0.2, sides)
    assert (got == "ok") == (raised is None), got
    assert list(RAISED) == ([] if raised is None else [raised])


@pytest.mark.parametrize("closed", [False, True])
def test_a_meeting_beyond_the_first_block(closed):
    # a thin spike, its samples crowding geometrically towards its tip: the inside offset's
    # sides meet some 500 segments back from the tip, beyond the first block of 256
    h, w, k = 10.0, 0.05, 600
    g = np.geomspace(1, 1e-4, k)[:, None]  # the fraction of a side from the tip
    tip, right, left_ = np.array([0.0, h]), np.array([w, 0.0]), np.array([-w, 0.0])
    samples = np.concatenate([tip + g * (right - tip), [tip], tip + g[::-1] * (left_ - tip)])
    corners = np.zeros(samples.shape[0], dtype=bool)
    corners[k] = True
    if closed:  # the spike closed by its base
        base = np.stack([np.linspace(-w, w, 40)[1:-1], np.zeros(38)], 1)
        samples = np.concatenate([samples, base])
        corners = np.r_[corners, np.zeros(38, dtype=bool)]
        corners[[0, 2 * k]] = True
    samples[:, 0] += 5.0
    rng = np.random.default_rng(3)
    left, sides = normals_and_sides(rng, samples, corners, closed)
    for T in (0.02, -0.02, 0.045):
        assert same(samples, left, corners, T, closed, 0.3, sides) == "ok"


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("n", [3, 4])
@pytest.mark.parametrize("T", [0.1, -0.1])
def test_the_fewest_points(n, closed, T):
    # a triangle or a square of corners only: a closed triangle's inside wall runs out of
    # points to cut (its last corner cannot be cut: the same error at the same point)
    pts = np.array([[3, 0], [4, 0], [3.5, 1]] if n == 3 else [[3, 0], [4, 0], [4, 1], [3, 1]],
                   dtype=float)
    corners = np.ones(n, dtype=bool)
    left, _ = normals_and_sides(np.random.default_rng(0), pts, corners, closed)
    RAISED.clear()
    got = same(pts, left, corners, T, closed, 0.5, None)
    bounds = n == 3 and closed and T > 0
    assert got == ("the wall cannot be cut at this corner" if bounds else "ok")
    assert list(RAISED) == (["bounds"] if bounds else [])
