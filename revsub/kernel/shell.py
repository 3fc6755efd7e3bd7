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
    raise ShellError("the two sides of the wall do not meet at this corner", corner)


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
