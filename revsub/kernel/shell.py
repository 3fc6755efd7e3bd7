"""Walls (the revolve option ``shell T [rim flat|round]``, contract 7.2), in the profile plane.

The unit normal of a surface of revolution over profile sample (x, z), with unit profile normal
(n_r, n_z), is (n_r cos φ, n_r sin φ, n_z), so the offset surface p + T·n is the revolve of the
offset profile samples (x + T n_r, z + T n_z) on the same ring: every offset vertex lies on the
exact offset of the limit surface when the samples are exact limit points and the normals the
limit curve's (as `revsub.kernel.revolve` gives them).

At a sharp corner the two sides' offsets are joined as the exact offset of a corner is: away
from the turn by the arc of radius |T| around the corner; on the side of the turn by cutting
both offset sides where they meet. Each side's one-sided normal at the corner is the exact one
the caller gives (``sides``: the limit curve's one-sided tangents), else taken from its chord
next to the corner, which is exact for straight spans only. A join where the two sides are
tangent (a fillet's tangent points) is no corner: its normal is both sides' and its offset
point is the offset of both, so the caller leaves it out of ``corners``.

Pure numpy: points (n, 2) float64 of (x, z), unit normals and tangents (n, 2) float64.
"""

from __future__ import annotations

import math

import numpy as np


def _rot(v: np.ndarray) -> np.ndarray:
    """Turned a quarter counter-clockwise in (x, z): the left of a direction of travel."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _unrot(v: np.ndarray) -> np.ndarray:
    """The direction of travel whose left is ``v``."""
    return np.stack([v[..., 1], -v[..., 0]], axis=-1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


class ShellError(ValueError):
    """A wall that cannot be made; ``where`` (x, z) is the profile point it is about (None
    when it is about no point)."""

    def __init__(self, message: str, where):
        super().__init__(message)
        self.where = None if where is None else (float(where[0]), float(where[1]))


def left_normals(samples: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Unit normals (n, 2) turned to the left of the direction of travel (the order of
    ``samples``): ``normals`` or their opposite, whichever agrees with the chords."""
    chords = np.diff(samples, axis=0)
    mid = 0.5 * (normals[1:] + normals[:-1])
    agree = float(np.sum(np.einsum("ij,ij->i", _rot(chords), mid)))
    return normals if agree >= 0 else -normals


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


class _Boxes:
    """The bounding boxes of the segments of a polyline held in slots (M) and the count of its
    live slots, in a tree of fan-out F over slot order, all levels in one array ``G`` (N, 4)
    float64 of (lo_x, lo_z, −hi_x, −hi_z), so that a box overlaps the box lo_b .. hi_b iff
    G ≤ (hi_b, −lo_b) in all four (the same comparisons as hi ≥ lo_b and lo ≤ hi_b): level 0
    one box per slot (+inf where the slot starts no segment), each level above the union of
    F boxes of the one below. A node's box only ever grows when a leaf changes (it stays a
    box around its leaves: a leaf that goes away leaves it as it was), which is all the
    search needs. So the slots whose boxes overlap a box are found by visiting the nodes that
    overlap it, and a rank among the live slots by the counts ``cnt`` (N,) int64, kept when
    ``counted`` (a closed polyline: its sides are half its live points)."""

    F = 16

    def __init__(self, lo: np.ndarray, hi: np.ndarray, counted: bool):
        F = self.F
        levels, self.off, self.counted = [np.concatenate([lo, -hi], axis=1)], [0], counted
        cnts = [np.ones(lo.shape[0], dtype=np.int64)]
        while levels[-1].shape[0] > 1:
            n = levels[-1].shape[0]
            pad = -n % F  # padding nodes: empty boxes, no live slots (never entered)
            levels[-1] = np.concatenate([levels[-1], np.full((pad, 4), np.inf)])
            cnts[-1] = np.concatenate([cnts[-1], np.zeros(pad, dtype=np.int64)])
            self.off.append(self.off[-1] + n + pad)
            # fmin: a NaN box (never in practice) stays out of its parent's union
            levels.append(np.fmin.reduce(levels[-1].reshape(-1, F, 4), axis=1))
            cnts.append(cnts[-1].reshape(-1, F).sum(axis=1))
        self.G, self.cnt = np.concatenate(levels), np.concatenate(cnts)
        self.top = len(self.off) - 1

    def _ancestors(self, slots) -> list:
        """The flat indices of the nodes above the slots, level 1 up (with repeats)."""
        F, off = self.F, self.off
        return [off[lev] + s // F**lev for s in slots for lev in range(1, self.top + 1)]

    def grow(self, slots: list, lo: np.ndarray, hi: np.ndarray) -> None:
        """Slots (s,) (distinct) get the boxes lo, hi (s, 2); the nodes above them grow to
        hold the union of them all (more than one slot's own: still a box around its
        leaves)."""
        g = np.concatenate([lo, -hi], axis=1)
        self.G[slots] = g
        anc = list(set(self._ancestors(slots)))
        self.G[anc] = np.fmin(self.G[anc], np.fmin.reduce(g, axis=0))

    def drop(self, slots: list) -> None:
        """Slots (distinct) go: no box, not live."""
        self.G[slots] = np.inf
        if self.counted:
            self.cnt[slots] = 0
            np.subtract.at(self.cnt, self._ancestors(slots), 1)

    def cover(self, a: int, b: int) -> tuple[list, list]:
        """The flat indices of the fewest nodes whose slots are exactly [a, b), and their
        levels."""
        F, nodes, levels, lev = self.F, [], [], 0
        while a < b:
            base = self.off[lev]
            if lev == self.top:
                parts = [range(base + a, base + b)]
                a = b
            else:
                a2 = min(b, -(-a // F) * F)
                b2 = max(a2, b // F * F)
                parts = [range(base + a, base + a2), range(base + b2, base + b)]
                a, b = a2 // F, b2 // F
            for r in parts:
                nodes.extend(r)
                levels.extend([lev] * len(r))
            lev += 1
        return nodes, levels

    def overlapping(self, lo_b: np.ndarray, hi_b: np.ndarray, a: int, b: int) -> np.ndarray:
        """The slots in [a, b), ascending (h,) int64, whose boxes overlap the box lo_b .. hi_b
        (2,): at level 0 by the very test the polyline's segments were filtered by (boxes that
        touch overlap); above it a node is entered only if its box overlaps."""
        nodes, level = self.cover(a, b)
        nodes, level = np.array(nodes, dtype=np.int64), np.array(level, dtype=np.int64)
        key = np.concatenate([hi_b, -lo_b])
        off = np.asarray(self.off)
        found = []
        while nodes.size:
            ok = np.all(self.G[nodes] <= key, axis=1)
            nodes, level = nodes[ok], level[ok]
            leaf = level == 0
            if leaf.all():
                found.append(nodes)
                break
            found.append(nodes[leaf])
            nodes, level = nodes[~leaf], level[~leaf]
            # their children: level − 1, slots i·F .. i·F + F − 1
            first = off[level - 1] + (nodes - off[level]) * self.F
            nodes = (first[:, None] + np.arange(self.F)).ravel()
            level = np.repeat(level - 1, self.F)
        out = np.concatenate(found) if len(found) > 1 else found[0] if found else \
            np.zeros(0, dtype=np.int64)
        if len(found) > 1:
            out.sort()
        return out

    def rank(self, s: int) -> int:
        """The number of live slots before slot s."""
        return int(self.cnt[self.cover(0, s)[0]].sum())

    def select(self, r: int) -> int:
        """The slot of the live slot of rank r (0 ≤ r < the live count)."""
        node = 0
        for lev in range(self.top - 1, -1, -1):
            start = self.off[lev] + node * self.F
            cs = np.cumsum(self.cnt[start : start + self.F])
            i = int(np.searchsorted(cs, r, "right"))
            r -= int(cs[i - 1]) if i else 0
            node = node * self.F + i
        return node


def _seg_boxes(P: np.ndarray, nxt: np.ndarray, slots: np.ndarray):
    """The boxes (lo (s, 2), hi (s, 2)) of the segments from slots (s,) to their next slots
    (nxt −1: no segment, an empty box)."""
    slots = np.asarray(slots, dtype=np.int64)
    to = nxt[slots]
    a, b = P[slots], P[np.maximum(to, 0)]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    none = to < 0
    lo[none], hi[none] = np.inf, -np.inf
    return lo, hi


class _Polyline:
    """The offset polyline while its corners are cut: slots (M,) of points P (M, 2) and unit
    tangents Tn (M, 2) float64, cut marks ``mark`` (M,) int, ``alive`` (M,) bool, the live
    slots linked by ``nxt``/``prv`` (M,) int (−1 past an open end; round the loop when
    closed), ``m`` live points. A cut replaces a run of live points by one meeting point
    kept in the run's first slot, so the live slots, in (cyclic) slot order, are the polyline
    in order: no array is rebuilt per cut. ``start``: the slot the polyline is read from."""

    def __init__(self, P: np.ndarray, Tn: np.ndarray, mark: np.ndarray, closed: bool):
        M = P.shape[0]
        self.P, self.Tn, self.mark, self.closed = P, Tn, mark, closed
        self.alive = np.ones(M, dtype=bool)
        ar = np.arange(M, dtype=np.int64)
        self.nxt, self.prv = ar + 1, ar - 1
        if closed:
            self.nxt[-1], self.prv[0] = 0, M - 1
        else:
            self.nxt[-1] = -1
        self.m, self.start = M, 0
        lo, hi = _seg_boxes(P, self.nxt, ar)
        self.boxes = _Boxes(lo, hi, closed)

    def back(self, s: int, count: int) -> np.ndarray:
        """Up to ``count`` live slots before slot s, nearest first (count below the live
        count: the walk never comes round to s)."""
        out, pos, need, M = [], s, count, self.P.shape[0]
        width = 64
        while need > 0:
            if pos == 0:
                if not self.closed:
                    break
                pos = M
            lo = max(0, pos - width)
            got = np.flatnonzero(self.alive[lo:pos])[::-1][:need] + lo
            out.append(got)
            need -= got.size
            pos, width = lo, 2 * width
        return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)

    def cut(self, first: int, last: int, meet: np.ndarray, bisector: np.ndarray) -> None:
        """The live points from slot ``first`` to slot ``last`` (along the polyline) replaced
        by the point ``meet`` (2,) with tangent ``bisector`` (2,), no mark, in slot first."""
        nxt, prv = self.nxt, self.prv
        gone = []
        s = first
        while s != last:
            s = int(nxt[s])
            gone.append(s)
        after, before = int(nxt[last]), int(prv[first])
        self.P[first], self.Tn[first], self.mark[first] = meet, bisector, -1
        self.alive[gone] = False
        nxt[gone] = -1
        # after and before exist: a cut keeps the first incoming and last outgoing points
        nxt[first], prv[after] = after, first
        self.m -= len(gone)
        self.boxes.drop(gone)
        ends = self.P[[before, first, after]]  # the segments into and out of the meeting
        a, b = ends[:-1], ends[1:]
        self.boxes.grow([before, first], np.minimum(a, b), np.maximum(a, b))

    def order(self) -> np.ndarray:
        """The live slots (m,) in order, from ``start``."""
        live = np.flatnonzero(self.alive)
        if self.closed:
            at = int(np.searchsorted(live, self.start))
            live = np.concatenate([live[at:], live[:at]])
        return live


def _cut(pl: _Polyline, s_c: int, corner) -> None:
    """Cut the offset polyline ``pl`` where its side up to slot ``s_c`` (the incoming side's
    last point, index c) meets its side from the next point (index c + 1): the points between
    are replaced by the meeting point, a corner of the offset (its tangent the bisector, no
    mark). An open polyline's sides are all of it before and after the corner; a closed
    one's each half of the loop (as if turned to put the corner in its middle, c = m // 2:
    incoming indices 0 .. c, outgoing c + 1 .. m − 1, the loop's closing segment in neither).

    The meeting nearest the corner along the incoming side is taken (the last incoming
    segment that meets the outgoing side, at its first outgoing segment). The whole of both
    sides is searched, whatever the sampling: the limit samples crowd towards a sharp corner,
    so a fixed count of segments reaches a shorter distance at each finer level. Incoming
    segments are taken in blocks of 256 from the corner back, each against the outgoing
    segments whose boxes overlap the block's box (found in the tree of boxes, `_Boxes`,
    visiting only what overlaps: a corner whose sides meet near it costs its neighbourhood,
    not the polyline), and the first block with a meeting has the nearest one; within a
    block, its 16 segments nearest the corner are tried first (the same pairs: a meeting
    there is the block's last)."""
    m, M = pl.m, pl.P.shape[0]
    if pl.closed:
        c = m // 2
    else:
        c = s_c  # an open polyline is cut from its end back: nothing up to s_c was cut
    if c < 1 or c + 2 > m - 1:
        raise ShellError("the wall cannot be cut at this corner", corner)
    P, nxt = pl.P, pl.nxt
    s_c1 = int(nxt[s_c])
    if pl.closed:  # outgoing segments start at the slots from s_c1 up to (not) e_end
        e_end = pl.boxes.select((pl.boxes.rank(s_c) - (m // 2 + 1)) % m)
        ranges = [(s_c1, e_end)] if s_c1 < e_end else [(s_c1, M), (0, e_end)]
        back = np.array([s_c], dtype=np.int64)  # the incoming points' slots: index c − i at i
    else:  # ... up to the last, which starts none; the incoming points are slots 0 .. s_c
        ranges = [(s_c1, M)]
    block = 256
    hi_j = c  # incoming segments j → j + 1 for j in [lo_j, hi_j)
    while hi_j > 0:
        lo_j = max(0, hi_j - block)
        if pl.closed:
            if back.size < c - lo_j + 1:
                back = np.concatenate([back, pl.back(int(back[-1]), c - lo_j + 1 - back.size)])
            slots = back[c - hi_j : c - lo_j + 1][::-1]  # indices lo_j .. hi_j
            A, B = P[slots[:-1]], P[slots[1:]]
        else:
            slots = None
            A, B = P[lo_j:hi_j], P[lo_j + 1 : hi_j + 1]
        lo_b = np.minimum(A, B).min(axis=0)
        hi_b = np.maximum(A, B).max(axis=0)
        near = [pl.boxes.overlapping(lo_b, hi_b, a, b) for a, b in ranges]
        near = near[0] if len(near) == 1 else np.concatenate(near)
        if near.size:
            C, D = P[near], P[nxt[near]]
            split = max(0, A.shape[0] - 16)
            for j0, j1 in ((split, A.shape[0]), (0, split)):
                if j1 <= j0:
                    continue
                jj, kk, tt = _crossings(A[j0:j1], B[j0:j1], C, D)
                if not jj.size:
                    continue
                best = np.lexsort((kk, -jj))[0]  # the last j, its first k
                j, k = j0 + int(jj[best]), int(kk[best])
                s_a = lo_j + j if slots is None else int(slots[j])
                s_b = int(near[k])
                meet = A[j] + tt[best] * (B[j] - A[j])
                meet = _refine_at(pl, lo_j + j, s_a, c, s_b, s_b == s_c1, meet)
                sides = _unit(np.stack([B[j] - A[j], D[k] - C[k]]))
                bisector = _unit(sides[0] + sides[1])
                if pl.closed:  # the polyline now reads from the incoming side's start
                    pl.start = int(nxt[e_end])
                pl.cut(int(nxt[s_a]), s_b, meet, bisector)  # points a + 1 .. b: the meeting
                return
        hi_j = lo_j
    raise ShellError("the two sides of the wall do not meet at this corner", corner)


_EPS = float(np.finfo(np.float64).eps)


def _fit_kind(p: list, a: int, side: tuple[int, int]):
    """What `_fit` (p as nested lists of floats) returns, "line" or None, when that is
    certain without its norms (np.linalg.norm may round differently from a Python square
    root: a relative margin of 1e-9 covers it); else "?" (ask `_fit`)."""
    lo, hi = side
    i = a - 1 if a - 1 >= lo else a
    if i + 2 > hi:
        return "line"
    (x0, z0), (x1, z1), (x2, z2) = p[i], p[i + 1], p[i + 2]
    ux, uz, vx, vz = x1 - x0, z1 - z0, x2 - x1, z2 - z1
    cross = abs(ux * vz - uz * vx)
    big = max(abs(x0), abs(z0), abs(x1), abs(z1), abs(x2), abs(z2))
    noise = 8 * _EPS * big * (math.sqrt(ux * ux + uz * uz) + math.sqrt(vx * vx + vz * vz))
    if cross <= noise * (1 - 1e-9):
        return "line"
    if noise * (1 + 1e-9) < cross < 1e6 * noise * (1 - 1e-9):
        return None
    return "?"


def _refine_at(pl: _Polyline, a: int, s_a: int, c: int, s_b: int, b_first: bool, meet):
    """`_refine` of the meeting of the incoming segment at index a (slot s_a; the incoming
    side indices 0 .. c) with the outgoing segment at slot s_b (``b_first``: the side's first
    segment), on the few points around the two segments that `_fit` may read, copied with
    their sides' bounds into a local array of 8 points: incoming indices a − 1 .. a + 2 at
    0 .. 3, outgoing b − 1 .. b + 2 at 4 .. 7 (b = c + 1 + k, the side c + 1 .. m − 1)."""
    nxt, prv = pl.nxt, pl.prv
    s_a1, s_b1 = int(nxt[s_a]), int(nxt[s_b])
    at = [s_a, s_a, s_a1, s_a, s_b, s_b, s_b1, s_b]  # unread entries: any slot
    if a >= 1:
        at[0] = int(prv[s_a])
    if a + 2 <= c:
        at[3] = int(nxt[s_a1])
    side_a = (0 if a >= 1 else 1, min(3, 1 + c - a))
    if not b_first:  # `_fit` reads b − 1 .. b + 1, all inside (b ≤ m − 2)
        at[4] = int(prv[s_b])
        side_b = (4, 6)
    elif c + 3 <= pl.m - 1:  # b = c + 1: it reads b .. b + 2 when b + 2 is inside
        at[7] = int(nxt[s_b1])
        side_b = (5, 7)
    else:
        side_b = (5, 6)
    loc = pl.P[at]
    pts = loc.tolist()
    f, g = _fit_kind(pts, 1, side_a), _fit_kind(pts, 5, side_b)
    if f is None or g is None or (f == "line" and g == "line"):
        return meet  # what `_refine` returns then
    return _refine(loc, 1, side_a, 5, side_b, meet)


def offset_curve(samples, left, corners, T: float, *, closed: bool, arc_step: float,
                 sides=None):
    """The offset of a sampled curve by T along its left unit normals, corners joined.

    samples (n, 2), left (n, 2) unit normals to the left of travel, corners (n,) bool (sharp
    corners, where ``left`` is the bisector, the normal of neither side), closed: periodic.
    arc_step: the largest angle (radians) between points of a corner's arc. sides: None or
    (n, 2, 2) float64, at each corner the unit tangents (incoming, outgoing) of its two sides
    along the travel, exact (the limit curve's one-sided tangents); None takes each side's
    tangent from its chord next to the corner, exact for straight spans only (so does a corner
    whose row of ``sides`` is not finite). Returns (points
    (m, 2), unit tangents (m, 2) along the travel direction). Raises ShellError where the
    sides of a corner do not meet.

    The corners are cut from the last to the first (`_cut`), each on the polyline the later
    ones left: a cut that takes another corner's cut point away folds the wall there."""
    samples = np.asarray(samples, dtype=np.float64)
    left = np.asarray(left, dtype=np.float64)
    n = samples.shape[0]
    travel = _unrot(left)
    at = np.flatnonzero(corners)
    if not closed:
        at = at[(at != 0) & (at != n - 1)]
    s = samples[at]
    t_in = _unit(s - samples[(at - 1) % n])
    t_out = _unit(samples[(at + 1) % n] - s)
    if sides is not None and at.size:
        own = np.all(np.isfinite(sides[at]), axis=(1, 2))
        t_in[own], t_out[own] = sides[at[own], 0], sides[at[own], 1]
    l_in, l_out = _rot(t_in), _rot(t_out)
    turn = t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0]  # > 0: the curve turns left
    cut = turn * T > 0  # the wall is inside the turn: its two sides are cut where they meet
    # away from the turn: the arc of radius |T| around the corner, from side to side
    a0 = np.arctan2(l_in[:, 1], l_in[:, 0])
    da = (np.arctan2(l_out[:, 1], l_out[:, 0]) - a0 + np.pi) % (2 * np.pi) - np.pi
    k = np.maximum(1, np.ceil(np.abs(da) / arc_step)).astype(np.int64)
    count = np.ones(n, dtype=np.int64)  # the offset points of each sample
    count[at] = np.where(cut, 2, k + 1)
    offs = np.concatenate([[0], np.cumsum(count)])
    p = np.empty((int(offs[-1]), 2))
    t = np.empty((int(offs[-1]), 2))
    plain = np.ones(n, dtype=bool)
    plain[at] = False
    p[offs[:-1][plain]] = samples[plain] + T * left[plain]
    t[offs[:-1][plain]] = travel[plain]
    o, c_at = offs[at[cut]], at[cut]
    sc, li, lo_ = samples[c_at], l_in[cut], l_out[cut]
    p[o], p[o + 1] = sc + T * li, sc + T * lo_
    t[o], t[o + 1] = t_in[cut], t_out[cut]
    arc = ~cut
    if arc.any():
        ka = k[arc]
        rep = np.repeat(np.arange(ka.size), ka + 1)
        j = np.arange(rep.size) - np.repeat(np.cumsum(ka + 1) - (ka + 1), ka + 1)
        a = a0[arc][rep] + da[arc][rep] * j / ka[rep]
        d = np.stack([np.cos(a), np.sin(a)], axis=-1)
        where = offs[at[arc]][rep] + j
        p[where] = samples[at[arc]][rep] + T * d
        t[where] = _unit((np.sign(T) * np.sign(da[arc][rep]))[:, None] * _rot(d))
    mark = np.full(p.shape[0], -1)
    mark[o] = np.arange(o.size)
    pl = _Polyline(p, t, mark, closed)
    for q in reversed(range(o.size)):
        corner = sc[q]
        s_c = int(o[q])
        if not pl.alive[s_c] or pl.mark[s_c] != q:
            # another corner's cut took this one away: the wall folds there
            raise ShellError("the two sides of the wall do not meet at this corner", corner)
        _cut(pl, s_c, corner)
    live = pl.order()
    return _weld(pl.P[live], pl.Tn[live], closed)


def _weld(p: np.ndarray, t: np.ndarray, closed: bool):
    keep = np.ones(p.shape[0], dtype=bool)
    keep[1:] = np.any(p[1:] != p[:-1], axis=1)
    if closed and p.shape[0] > 1 and np.array_equal(p[0], p[-1]):
        keep[-1] = False
    return p[keep], t[keep]


def _half_circle(a: np.ndarray, b: np.ndarray, bulge: np.ndarray, arc_step: float):
    """The interior points and unit tangents of the half circle with diameter a → b that bulges
    along the unit vector ``bulge`` (perpendicular to b − a), traversed from a to b."""
    c = 0.5 * (a + b)
    rad = 0.5 * float(np.linalg.norm(b - a))
    u = (a - c) / rad
    k = max(2, int(np.ceil(np.pi / arc_step)))
    th = np.pi * np.arange(1, k) / k
    pts = c + rad * (np.cos(th)[:, None] * u + np.sin(th)[:, None] * bulge)
    tan = -np.sin(th)[:, None] * u + np.cos(th)[:, None] * bulge
    return pts, tan


def _rotate_start(samples, normals, corners, sides):
    """A closed curve turned to start at a sample that is no corner."""
    free = np.flatnonzero(~corners)
    if not free.size:
        raise ShellError("a closed profile made only of corners cannot be offset", samples[0])
    k = int(free[0])
    return (np.roll(samples, -k, axis=0), np.roll(normals, -k, axis=0), np.roll(corners, -k),
            None if sides is None else np.roll(sides, -k, axis=0))


def _reverse(sides):
    """One-sided tangents (n, 2, 2) of the curve read backwards: sample order, the two sides
    and the directions all reversed."""
    return None if sides is None else -sides[::-1, ::-1]


def shell_profile(samples, normals, corners, T: float, *, kind: str, rim: str,
                  arc_step: float, sides=None):
    """The profile samples of a wall of thickness T, to be revolved on the surface's ring.

    samples (n, 2) float64 the welded limit profile samples, normals (n, 2) their unit normals
    (outward, as `revsub.kernel.RevolvedMesh.profile_normals`), corners (n,) bool the sharp
    corners (not the tangent joins); kind "open" | "axis" | "closed"; rim "flat" | "round";
    sides None or (n, 2, 2) float64: at each corner the exact unit tangents (incoming,
    outgoing) of its two sides, in the order of ``samples`` (see `offset_curve`).

    - open: one closed wall: the profile read from its end on the axis (else from its first
      point), offset by T to the left of travel (a negative T: to the right), the two joined at
      each free end by a straight span (flat) or the half circle of diameter |T| (round).
      Returns [(points, tangents, closed, first_pole, last_pole)] with one item;
    - axis or closed: the inner wall of a hollow solid, offset inward by T > 0: one item (the
      cavity's profile, to be revolved and turned inside out by the caller).
    """
    samples = np.asarray(samples, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    corners = np.asarray(corners, dtype=bool)
    if kind in ("axis", "closed"):
        if not T > 0:
            raise ShellError("the wall of a solid is offset inward: its thickness must be "
                             "positive", None)
        closed = kind == "closed"
        if closed:
            samples, normals, corners, sides = _rotate_start(samples, normals, corners, sides)
        left = left_normals(samples, normals)
        inward = -T if np.array_equal(left, normals) else T
        pts, tan = offset_curve(samples, left, corners, inward, closed=closed,
                                arc_step=arc_step, sides=sides)
        if kind == "axis":
            pts[0, 0] = pts[-1, 0] = 0.0  # a pole's normal is the axis: its offset stays on it
        return [(pts, tan, closed, kind == "axis", kind == "axis")]
    if samples[-1, 0] == 0.0 and samples[0, 0] != 0.0:  # read from the end on the axis
        samples, normals, corners = samples[::-1], normals[::-1], corners[::-1]
        sides = _reverse(sides)
    pole = samples[0, 0] == 0.0
    left = left_normals(samples, normals)
    travel = _unrot(left)
    off, off_t = offset_curve(samples, left, corners, T, closed=False, arc_step=arc_step,
                              sides=sides)
    if pole:
        off[0, 0] = 0.0
    parts_p, parts_t = [samples], [travel]
    if rim == "round":  # from the surface's end to the offset's, bulging beyond the end
        p, t = _half_circle(samples[-1], off[-1], travel[-1], arc_step)
        parts_p.append(p)
        parts_t.append(t)
    parts_p.append(off[::-1])
    parts_t.append(-off_t[::-1])
    if not pole and rim == "round":
        p, t = _half_circle(off[0], samples[0], -travel[0], arc_step)
        parts_p.append(p)
        parts_t.append(t)
    pts, tan = _weld(np.concatenate(parts_p), np.concatenate(parts_t), not pole)
    return [(pts, tan, not pole, bool(pole), bool(pole))]


def rim_ends(samples, normals, T: float) -> list:
    """The round rims of an open profile's wall, as `shell_profile` makes them: for each free
    end (not on the axis), (surface end (2,), offset end (2,), bulge (2,)) float64 in (x, z),
    the offset end the surface end moved by T along the left unit normal and ``bulge`` the
    unit direction beyond the end that the half circle between them bulges to. samples (n, 2)
    and normals (n, 2) as for `shell_profile`; the far end first, then the first end."""
    samples = np.asarray(samples, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    if samples[-1, 0] == 0.0 and samples[0, 0] != 0.0:  # read from the end on the axis
        samples, normals = samples[::-1], normals[::-1]
    left = left_normals(samples, normals)
    travel = _unrot(left)
    out = [(samples[-1], samples[-1] + T * left[-1], travel[-1])]
    if samples[0, 0] != 0.0:
        out.append((samples[0], samples[0] + T * left[0], -travel[0]))
    return out


def curvature_problem(dense, corners, T: float, *, kind: str):
    """Where a wall of thickness T folds: the first of the dense limit samples (n, 2) (corners
    (n,) bool excluded) at which T is at least the radius of curvature on the offset side, of
    the profile (κ1, from three consecutive samples) or of the revolution (the offset reaches
    the axis: x + T·n_r ≤ 0). ``T`` signed as the offset along the left of travel (the order of
    ``dense``). Returns None or (where (2,), radius of curvature, "profile" | "revolution")."""
    a, b, c = dense[:-2], dense[1:-1], dense[2:]
    if kind == "closed":
        a, b, c = np.roll(dense, 1, axis=0), dense, np.roll(dense, -1, axis=0)
        mid = corners
    else:
        mid = corners[1:-1]
    ab, bc, ac = b - a, c - b, c - a
    cross = ab[:, 0] * bc[:, 1] - ab[:, 1] * bc[:, 0]
    norm = np.linalg.norm(ab, axis=1) * np.linalg.norm(bc, axis=1) * np.linalg.norm(ac, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(norm > 0, 2.0 * cross / norm, 0.0)  # > 0: turning left
        # the rounding of the samples moves each by up to δ, the cross product by up to
        # 2δ(|ab| + |bc|): where the samples crowd (towards a sharp end or corner) that is
        # all of a straight span's three-point curvature, so only what is left above it counts
        delta = 4 * np.finfo(np.float64).eps * np.abs(b).max(axis=1)
        noise = np.where(norm > 0, 4.0 * delta * (np.linalg.norm(ab, axis=1)
                                                  + np.linalg.norm(bc, axis=1)) / norm, 0.0)
        kappa = np.sign(kappa) * np.maximum(np.abs(kappa) - noise, 0.0)
    slack = 1e-9  # a thickness equal to a radius (to rounding) folds the wall into a point
    bad = (T * kappa >= 1.0 - slack) & ~mid
    left = _rot(_unit(ac))
    x_off = b[:, 0] + T * left[:, 0]
    axis_bad = (b[:, 0] > 0) & (x_off <= slack * b[:, 0]) & ~mid
    first = None
    for mask, what in ((bad, "profile"), (axis_bad, "revolution")):
        idx = np.flatnonzero(mask)
        if idx.size and (first is None or idx[0] < first[0]):
            i = int(idx[0])
            radius = 1.0 / abs(kappa[i]) if what == "profile" else float(b[i, 0] / abs(left[i, 0]))
            first = (i, b[i], radius, what)
    return None if first is None else first[1:]
