"""The fewest samples for a tolerance: a surface of revolution meshed within a distance E of its
limit surface, with its profile and its rings sampled separately.

The limit surface is the revolve of the limit profile about the z axis (section 3.2 of the
paper: every cross-section is an exact circle, eq. 16 with c = β csc β), so a mesh of it is the
tensor product of profile samples and ring samples, whatever they are, as long as each is a
point of the exact curve:

- **rings**: R points of the unit circle at the angles 2πj/R — the limit points of the regular
  R-gon of eq. (16) with tension cos(2π/R), for any R ≥ 3, so R is free (or M·2^k when the
  number of copies M is given). A chord of a circle of radius r misses it by r(1 − cos(π/R)).
- **profile**: the exact limit points at a fine level L (`subdivide_curve` and `limit_curve`,
  eqs. 7, 8 and 13 with the exact limit masks of eq. 17 generalised), L high enough that the
  shortest chord spans SPAN of them, of which only as many are kept as the tolerance needs.
  Corners, poles and the ends of open profiles are always kept; a straight stretch keeps its
  two ends alone; where the curve bends the chords are short.

For a ring count R, the samples are first placed by the density that gives every chord the
same error: a chord of length L where the curve's curvature is κ misses it by κL²/8, and the
ring chords add their radial sag r(1 − cos(π/R)) times the radial part of the curve's normal
(little near a pole, where the surface is nearly flat across the ring). Then the deviation of
every chord's band of faces is measured where a mesh is measured — at the profile edge's and
the diagonal's midpoints and at both triangles' centroids, in the (r, z) half-plane, against
the exact samples' segments between the chord's ends plus those segments' own chord error — and
each chord's share of the samples is scaled by the square root of its measured error over E,
for ROUNDS rounds; the fewest samples found with every band within E are kept. The ring counts
tried run up from the fewest whose ring chords alone stay within E, and the one with the fewest
triangles wins. ``tests/test_adaptive.py`` measures the deviation of the result at vertices,
edge midpoints and face centroids against the exact surface, independently of this.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arrays import sorted_unique
from .curve import limit_curve, subdivide_curve
from .revolve import (
    RevolvedMesh,
    SampleLayout,
    check_segments,
    profile_polygon,
    sample_layout,
    tensor_mesh,
    weld_profile,
)
from .tension import MAX_OUTPUT_POINTS

#: the shortest chord spans at least this many exact samples of the fine level: their spacing
#: is what the chords' ends can be placed on (a chord may come out one spacing shorter or
#: longer than asked, up to 2/SPAN of its error) and what the deviation is measured on
SPAN = 48
#: the exact segments on each side of a measured point's own that its distance is taken to
WINDOW = 3
#: at least this many, where the finest level allowed gives no more
MIN_SPAN = 4
#: the finest profile level tried, and the most exact profile points computed
MAX_PROFILE_LEVEL = 20
MAX_PROFILE_POINTS = 1 << 18
#: the most profile samples a tolerance may keep: any profile needing more is far over a
#: triangle budget once revolved
MAX_KEPT = 20_000
#: rounds of moving the samples (each chord's share of the samples scaled by the square root of
#: its measured error over the tolerance: a chord's error goes as its length squared)
ROUNDS = 8
#: ... ending once this many rounds have found nothing better
PATIENCE = 3
#: the error of a sum of S shares, in units of S·2^-53 times their total, allowed for by
#: `_Profile.estimates` (two sums of at most 2 such errors, and the roundings around them)
SUM_SLACK = 8.0
#: `_Profile.deviation` measures the bands of all the ring counts placed together in one pass
#: over their samples up to this many samples in all, row by row beyond
BATCH = 1 << 14
#: ring counts tried around the best estimate, and their relative step
RING_STEPS = 24
RING_RATIO = 1.03


#: where along a chord `_Profile.deviation` looks for each of its four points' segments, and
#: the offsets of the segments it tries around that one
_SHARE = np.array([0.5, 0.5, 1 / 3, 2 / 3])
_OFFSETS = np.arange(-WINDOW, WINDOW + 1)[:, None, None]


@dataclass(frozen=True)
class Sampling:
    """Profile samples (T, 2) float64 with unit tangents (T, 2), the flags of `SampleLayout`
    (closed, poles), and the ring count R."""

    samples: np.ndarray
    tangents: np.ndarray
    closed: bool
    first_pole: bool
    last_pole: bool
    ring: int

    @property
    def size(self) -> tuple[int, int]:
        """(vertices, triangles) of the mesh."""
        T, R = self.samples.shape[0], self.ring
        if self.closed:
            return R * T, 2 * R * T
        poles = int(self.first_pole) + int(self.last_pole)
        body = T - poles
        return R * body + poles, 2 * R * (body - 1) + R * poles


def _fine(poly, ptens, closed, rule, kind, poles, level):
    """Welded exact limit points of the profile at ``level``: (samples, tangents, layout)."""
    layout = sample_layout(poly, closed, rule, level, True, kind, poles)
    pK, tK = subdivide_curve(poly, ptens, level, closed=closed, ends=rule)
    T = layout.samples
    # a profile mirrored about the axis: the limit points of its first half alone
    lp, tangent = limit_curve(pK, tK, closed=closed, ends=rule,
                              first=min(T, pK.shape[0]) if closed else None)
    s, t = weld_profile(lp[:T], tangent[:T], layout)
    return s, t, layout


def adaptive_sampling(profile, tensions, tolerance: float, *, kind: str = "axis",
                      poles: str = "pi", ends: str = "interpolate",
                      segments: int | None = None) -> Sampling:
    """The fewest profile samples and ring points whose mesh stays within ``tolerance`` (model
    units) of the limit surface (see the module docstring).

    profile (n, 2) float64 (x, z), tensions (n_seg,) float64 or a scalar, kind, poles, ends as
    for `revolve`; segments: M, the copies around the axis (the ring count is then M·2^k), or
    None (any ring count ≥ 3). Raises ValueError for a tolerance that is not positive or that
    needs more points than the kernel builds.
    """
    if not (isinstance(tolerance, int | float) and np.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be a positive number, got {tolerance!r}")
    if segments is not None:
        segments = check_segments(segments, pi_revolve=(kind == "axis" and poles == "pi"))
    poly, ptens, closed, rule = profile_polygon(profile, tensions, kind, poles, ends)

    def fine(level):
        s, t, layout = _fine(poly, ptens, closed, rule, kind, poles, level)
        welded = np.cumsum(layout.keep) - 1
        corners = {int(welded[c]) for c in layout.corners if layout.keep[c]}
        return s, t, corners, layout.closed, layout.first_pole, layout.last_pole

    return _adapt(fine, poly.shape[0], tolerance, segments)


def adaptive_chain_sampling(pieces, tolerance: float, *, closed: bool, first_pole: bool,
                            last_pole: bool, segments: int | None = None) -> Sampling:
    """`adaptive_sampling` for a chain profile (`revsub.kernel.chain`): the same choice on the
    exact samples of `chain_samples`, its joins and corners kept."""
    from .chain import chain_samples

    if not (isinstance(tolerance, int | float) and np.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be a positive number, got {tolerance!r}")
    if segments is not None:
        segments = check_segments(segments, pi_revolve=False)

    def fine(level):
        s, t, corners = chain_samples(pieces, level, closed=closed)
        return s, t, set(corners), closed, first_pole, last_pole

    return _adapt(fine, sum(np.asarray(p.points).shape[0] for p in pieces), tolerance, segments)


def _adapt(fine, n: int, tolerance: float, segments: int | None) -> Sampling:
    """The search of `adaptive_sampling` over the exact samples ``fine(level)`` gives:
    (samples (T, 2), tangents (T, 2), corner indices, closed, first_pole, last_pole).

    The level is raised until the shortest chord the tolerance allows spans SPAN samples. Then,
    for each ring count R tried, the profile samples are placed by the density that gives every
    chord the same error (`_Profile.density`), the deviation of every chord's band is measured
    at the points a mesh is measured at (`_Profile.deviation`), and the samples are moved until
    every band is within the tolerance with as few samples as the rounds find. The R with the
    fewest triangles wins.
    """
    level = 3
    while True:
        if n * 2**level > MAX_PROFILE_POINTS or level > MAX_PROFILE_LEVEL:
            raise ValueError(f"a tolerance of {tolerance:g} needs more than "
                             f"{MAX_PROFILE_POINTS:,} exact profile points: use a larger one")
        prof = _Profile(*fine(level))
        if level == 3 and prof.s[:, 0].max() > 0:  # too many ring points: said first
            _ring_count(float(prof.s[:, 0].max()), tolerance, segments)
        span = prof.span(tolerance)
        if span >= SPAN:
            break
        step = max(1, int(np.ceil(np.log2(SPAN / max(span, 1e-9)))))
        top = level
        while top < level + step and n * 2 ** (top + 1) <= MAX_PROFILE_POINTS and \
                top + 1 <= MAX_PROFILE_LEVEL:
            top += 1
        if top == level:  # no finer level is allowed
            if span >= MIN_SPAN:
                break
            raise ValueError(f"a tolerance of {tolerance:g} needs more than "
                             f"{MAX_PROFILE_POINTS:,} exact profile points: use a larger one")
        level = top
    rings = prof.ring_counts(tolerance, segments)
    # the estimated count for every ring count, then the verified one for the best few
    counts = prof.estimates(rings, tolerance)
    est = sorted(rings, key=lambda R: prof.triangles(R, counts[R]))
    best = None
    tried = est[:3]
    for R, idx in zip(tried, prof.place(tried, tolerance), strict=True):
        if idx is None:
            continue
        cand = Sampling(prof.s[idx], prof.t[idx], prof.closed, prof.first_pole, prof.last_pole,
                        R)
        if best is None or cand.size[1] < best.size[1]:
            best = cand
    if best is None:
        raise ValueError(f"a tolerance of {tolerance:g} is too small for this profile: use a "
                         "larger one")
    vertices = best.size[0]
    if vertices > MAX_OUTPUT_POINTS:
        raise ValueError(f"a tolerance of {tolerance:g} needs {vertices:,} vertices, "
                         f"over the kernel's limit of {MAX_OUTPUT_POINTS:,}")
    return best


class _Profile:
    """The exact samples of one level and what the choice needs of them: per segment (between
    samples j and j + 1; closed: also the last back to the first) its length ``ds`` (S,), the
    curve's turning over it ``turn`` (S,) (from the turning at its two samples, corners and ends
    excluded), the radial part of its normal ``nr`` (S,); and the pieces between the samples
    that are always kept (ends, poles, corners)."""

    def __init__(self, s, t, corners, closed, first_pole, last_pole):
        self.s, self.t = s, t
        self.closed, self.first_pole, self.last_pole = closed, first_pole, last_pole
        T = s.shape[0]
        self.ext = np.vstack([s, s[:1]]) if closed else s  # the closing copy when closed
        d = np.diff(self.ext, axis=0)
        self.ds = np.hypot(d[:, 0], d[:, 1])
        self.cum = np.r_[0.0, np.cumsum(self.ds)]  # arc length of the samples' polygon
        S = self.ds.shape[0]
        unit = d / np.maximum(self.ds, 1e-300)[:, None]
        # the turning at each sample: the angle between the segments on its two sides
        if closed:
            prev, nxt = np.roll(unit, 1, axis=0), unit
        else:
            prev, nxt = unit[:-1], unit[1:]
        cross = prev[:, 0] * nxt[:, 1] - prev[:, 1] * nxt[:, 0]
        # prev · nxt column by column: + 0.0 gives a zero sum the sign numpy's sum over the
        # axis of two gives it (+0), so that arctan2 below is the same at a zero segment
        dot = prev[:, 0] * nxt[:, 0] + prev[:, 1] * nxt[:, 1] + 0.0
        at = np.abs(np.arctan2(cross, dot))
        vturn = np.zeros(T)
        if closed:
            vturn[:] = at
        else:
            vturn[1:-1] = at
        stops = sorted({int(c) for c in corners if 0 <= c < T})
        vturn[stops] = 0.0  # a corner's turn is the corner's, not the curve's
        if not closed:  # an end's turning: its neighbour's
            vturn[0], vturn[-1] = vturn[min(1, T - 1)], vturn[max(T - 2, 0)]
        for c in stops:
            if not closed and c in (0, T - 1):
                continue
            vturn[c] = 0.5 * (vturn[(c - 1) % T] + vturn[(c + 1) % T])
        self.turn = 0.5 * (vturn[:S] + vturn[(np.arange(S) + 1) % T])
        self.nr = np.abs(unit[:, 1])  # |t_z| is the normal's radial part
        self.r = np.maximum(self.ext[:-1, 0], self.ext[1:, 0])
        # products every ring count and round reuse (the same values computed once), and the
        # samples' columns contiguous
        self.nr_r = self.nr * self.r
        self.turn_ds = self.turn * self.ds
        self.own = self.turn_ds / 8.0  # each segment's own chord error
        self.ex, self.ez = self.ext[:, 0].copy(), self.ext[:, 1].copy()
        # each segment's run and rise, and its squared length, made once
        self.sdx, self.sdz = self.ex[1:] - self.ex[:-1], self.ez[1:] - self.ez[:-1]
        self.sdd = np.maximum(self.sdx * self.sdx + self.sdz * self.sdz, 1e-300)
        keep = {0, *stops} if closed else {0, T - 1, *stops}
        self.stops = np.array(sorted(k for k in keep if 0 <= k <= S), dtype=np.int64)
        if not closed:
            self.stops = sorted_unique(np.r_[self.stops, S])
        else:
            self.stops = np.r_[self.stops, S]  # the closing copy ends the last piece
        self.pieces = np.arange(self.stops.shape[0] - 1)

    def span(self, tol: float) -> float:
        """Samples the shortest chord spans: with half the tolerance for the profile, a chord of
        curvature κ may be sqrt(4 tol / κ) long."""
        curved = self.turn > 1e-12 * np.maximum(self.ds, 1e-300)
        if not curved.any():
            return np.inf
        kappa = self.turn[curved] / self.ds[curved]
        return float(np.min(np.sqrt(4.0 * tol / kappa) / self.ds[curved]))

    def ring_counts(self, tol: float, segments: int | None) -> list[int]:
        """The ring counts to try: from the fewest whose ring chords alone stay within the
        tolerance at every sample, RING_STEPS steps of RING_RATIO (M·2^k: four of them)."""
        rmax = float(self.s[:, 0].max())
        if rmax <= 0:
            return [segments or 3]
        # the radial sag r (1 - cos(pi/R)) counts along the normal: where the curve is widest
        # it is all radial, elsewhere it may be less
        reach = float((np.abs(self.t[:, 1]) * self.s[:, 0]).max())
        R0 = _ring_count(max(reach, 1e-300), tol, segments)
        while self._ring_deviation(R0) > tol:
            R0 = R0 * 2 if segments is not None else max(R0 + 1, int(R0 * 1.01))
        if segments is not None:
            return [R0 * 2**k for k in range(4)]
        out, R = [], float(R0)
        for _ in range(RING_STEPS):
            if not out or round(R) > out[-1]:
                out.append(round(R))
            R *= RING_RATIO
        return out

    def _ring_deviation(self, R: int) -> float:
        """The largest distance from the curve of the midpoints of ring edges, (r cos(π/R), z)
        at every sample (to the segments on both sides of it)."""
        T = self.s.shape[0]
        S = self.ds.shape[0]
        qx, qz = self.ex[:T] * np.cos(np.pi / R), self.ez[:T]
        if self.closed:  # S = T: the segment before sample 0 is the closing one, S − 1
            before = self._to_segments(qx, qz, (np.arange(T) - 1) % S)
            return float(np.minimum(before, self._to_segments(qx, qz, slice(0, T))).max())
        best = np.full(T, np.inf)  # open: S = T − 1, no segment before the first or after
        best[1:] = self._to_segments(qx[1:], qz[1:], slice(0, T - 1))  # the last sample
        best[:S] = np.minimum(best[:S], self._to_segments(qx[:S], qz[:S], slice(0, S)))
        return float(best.max())

    def _to_segments(self, qx: np.ndarray, qz: np.ndarray, seg) -> np.ndarray:
        """Distances (N,) from the points (qx, qz) (N,) each to one segment of the samples'
        polygon, ``seg`` (N indices, or a slice of N), with the segments' runs, rises and
        squared lengths made once (`deviation` measures the same way)."""
        dx, dz = self.sdx[seg], self.sdz[seg]
        wx, wz = qx - self.ex[:-1][seg], qz - self.ez[:-1][seg]
        t = np.minimum(np.maximum((wx * dx + wz * dz) / self.sdd[seg], 0.0), 1.0)
        return np.hypot(wx - t * dx, wz - t * dz)

    def density(self, R: int, tol: float) -> np.ndarray:
        """Samples per segment (S,) that give every chord the same error: a chord of length L
        where the curvature is κ misses the curve by κL²/8, and its band's deviation adds the
        ring chords' radial sag r(1 − cos(π/R)) times the normal's radial part."""
        ring = self.nr_r * (1.0 - np.cos(np.pi / R))
        budget = np.maximum(tol - ring, 0.05 * tol)
        return np.sqrt(self.turn_ds / (8.0 * budget))

    def estimate(self, R: int, tol: float) -> int:
        """Profile samples the density of R asks for."""
        return self._count(self.density(R, tol)).sum() + self.stops.shape[0]

    def estimates(self, rings: list[int], tol: float) -> dict[int, int]:
        """`estimate` of every ring count R of ``rings``, the same integers: every piece's
        share of the density summed at once for all of them (numpy's sums in blocks), and the
        count `_count` takes of it (the sequential running sum, slower: a few ns a sample)
        only for an R where the two could round to different counts. The sums in blocks and
        the running sum are both within 2 S u of the exact sum of the S shares (u = 2^-53, all
        shares ≥ 0), so a count whose interval of that width holds no integer is the same."""
        c = np.array([1.0 - np.cos(np.pi / R) for R in rings])
        S = self.ds.shape[0]
        share = np.empty((c.shape[0], self.stops.shape[0] - 1))  # (K, P)
        total = np.empty((c.shape[0], 1))
        # a few ring counts at a time, in one scratch array of some 64k values: memory the
        # process has touched already (fresh pages cost a fault each)
        rows = max(1, (1 << 16) // max(S, 1))
        work = np.empty((min(rows, c.shape[0]), S))
        for lo in range(0, c.shape[0], rows):
            cb = c[lo : lo + rows]
            W = work[: cb.shape[0]]
            np.multiply.outer(cb, self.nr_r, out=W)  # `density`'s steps, row by row
            np.subtract(tol, W, out=W)
            np.maximum(W, 0.05 * tol, out=W)
            W *= 8.0
            np.divide(self.turn_ds, W, out=W)
            np.sqrt(W, out=W)
            share[lo : lo + rows] = np.add.reduceat(W, self.stops[:-1], axis=1)
            total[lo : lo + rows, 0] = W.sum(axis=1)
        # the running sums' error and the block sums' together, with room for the roundings
        # of the bound itself and of the subtraction of 1e-9
        slack = SUM_SLACK * (S + 2) * 2.0**-53 * total + 1e-300
        low = np.ceil(share - 1e-9 - slack)
        high = np.ceil(share - 1e-9 + slack)
        sure = np.all(low == high, axis=1)
        k = np.maximum(1, low.astype(np.int64)).sum(axis=1) + self.stops.shape[0]
        return {R: int(k[i]) if sure[i] else int(self.estimate(R, tol))
                for i, R in enumerate(rings)}

    def _count(self, w: np.ndarray, cum: np.ndarray | None = None) -> np.ndarray:
        """Chords of each piece (between stops) for the density w (S,) (``cum``: its
        `_cumulative`, when made already)."""
        if cum is None:
            cum = _cumulative(w)
        return np.maximum(1, np.ceil(np.diff(cum[self.stops]) - 1e-9).astype(np.int64))

    def chords(self, W: np.ndarray) -> list[np.ndarray]:
        """The kept sample indices (into ext) for each row of densities W (K, S): each piece
        cut into ceil(its samples) chords of equal share of w, their ends on the nearest
        samples. All the rows in the same numpy calls (each row's own arithmetic)."""
        K, S = W.shape
        cum = np.empty((K, S + 1))  # each row's `_cumulative`
        cum[:, 0] = 0.0
        np.cumsum(W, axis=1, out=cum[:, 1:])
        at = cum[:, self.stops]  # (K, P + 1)
        k = np.maximum(1, np.ceil(np.diff(at, axis=1) - 1e-9).astype(np.int64))  # `_count`
        P = k.shape[1]
        inner = (k - 1).ravel()  # each (row, piece)'s inner ends
        row, piece = np.divmod(np.repeat(np.arange(K * P), inner), P)
        frac = (np.arange(int(inner.sum())) - np.repeat(np.cumsum(inner) - inner, inner)
                + 1) / np.repeat(k.ravel(), inner)
        c_lo = at[row, piece]
        target = c_lo + frac * (at[row, piece + 1] - c_lo)
        pos = np.empty(target.shape[0], dtype=np.int64)
        rows = np.searchsorted(row, np.arange(K + 1))  # the targets of each row
        for r in range(K):
            pos[rows[r] : rows[r + 1]] = np.searchsorted(cum[r], target[rows[r] : rows[r + 1]])
        np.maximum(pos, 1, out=pos)
        np.minimum(pos, S, out=pos)
        flat, base = cum.ravel(), row * (S + 1)
        pos -= (target - flat[base + pos - 1]) < (flat[base + pos] - target)  # the nearer sample
        np.maximum(pos, self.stops[piece] + 1, out=pos)
        np.minimum(pos, self.stops[piece + 1] - 1, out=pos)
        # each row's stops and ends, sorted and once each: one sort of (row, index) keys
        span = S + 2
        keys = sorted_unique(np.concatenate(
            [(np.arange(K)[:, None] * span + self.stops).ravel(), row * span + pos]))
        cut = np.searchsorted(keys, np.arange(K + 1) * span)
        return [keys[cut[r] : cut[r + 1]] - r * span for r in range(K)]

    def deviation(self, idxs: list[np.ndarray], rings: list[int]) -> list[np.ndarray]:
        """The deviation of each chord's band (C,) for the kept samples idx (into ext, the stops
        among them) of each ring count R (the pairs of ``idxs`` and ``rings``, all in the same
        numpy calls): the largest distance to the curve of the points a mesh is measured at —
        the profile edge's midpoint, the diagonal's midpoint and the two triangles' centroids,
        in the (r, z) half-plane — to the exact samples' segments between the chord's ends,
        plus those segments' own chord error (turn · ds / 8) so that the exact curve is never
        nearer than measured."""
        K, S = len(idxs), self.ds.shape[0]
        chords = [i.shape[0] - 1 for i in idxs]
        a = np.concatenate([i[:-1] for i in idxs])
        b = np.concatenate([i[1:] for i in idxs])
        # each chord's ring count's constants (the same values as the scalars)
        c, sn, ct = (np.repeat(np.array([f(R) for R in rings]), chords) for f in
                     (lambda R: np.cos(np.pi / R), lambda R: np.sin(np.pi / R),
                      lambda R: np.cos(2 * np.pi / R)))
        ra, za, rb, zb = self.ex[a], self.ez[a], self.ex[b], self.ez[b]
        zm = 0.5 * (za + zb)
        # the four points (C, 4), column by column
        qx = np.stack([0.5 * (ra + rb),
                       0.5 * np.sqrt(np.maximum(ra * ra + rb * rb + 2 * ra * rb * ct, 0.0)),
                       np.hypot(c * (2 * ra + rb), sn * rb) / 3,
                       np.hypot(c * (ra + 2 * rb), sn * ra) / 3], axis=1)
        qz = np.stack([zm, zm, (2 * za + zb) / 3, (za + 2 * zb) / 3], axis=1)
        # each point's nearest segments: around the one at its share of the chord's length
        # (the points lie within the band of the chord; WINDOW segments on each side)
        cum = self.cum
        target = cum[a][:, None] + _SHARE * (cum[b] - cum[a])[:, None]  # (C, 4)
        mid = np.searchsorted(cum, target) - 1
        # every offset at once: (2·WINDOW + 1, C, 4) segments, each clipped to the chord's
        seg = mid + _OFFSETS
        np.maximum(seg, a[:, None], out=seg)
        np.minimum(seg, b[:, None] - 1, out=seg)
        # the distance to each segment (`_to_segments`'s steps on (2·WINDOW + 1, C, 4))
        dx, dz = self.sdx[seg], self.sdz[seg]
        wx, wz = qx - self.ex[seg], qz - self.ez[seg]
        t = np.minimum(np.maximum((wx * dx + wz * dz) / self.sdd[seg], 0.0), 1.0)
        best = np.hypot(wx - t * dx, wz - t * dz).min(axis=0)
        # the rows' segments one after the other: row r's segment j is r·S + j
        first = a + np.repeat(np.arange(K) * S, chords)
        own = np.maximum.reduceat(np.tile(self.own, K), first)
        if K * S <= BATCH:
            band = self._band_bound(a, b, first, 1.0 - c)
        else:  # long rows one by one: no copies of the samples' columns to lay them side by side
            cuts = np.cumsum([0, *chords])
            band = np.concatenate([
                self._band_bound(a[cuts[r] : cuts[r + 1]], b[cuts[r] : cuts[r + 1]],
                                 a[cuts[r] : cuts[r + 1]], 1.0 - c[cuts[r] : cuts[r + 1]])
                for r in range(K)])
        dev = np.maximum(best.max(axis=1), band) + own
        return np.split(dev, np.cumsum(chords)[:-1])

    def _band_bound(self, a: np.ndarray, b: np.ndarray, first: np.ndarray,
                    sag: np.ndarray) -> np.ndarray:
        """A bound (C,) of each band's deviation anywhere on its faces, not only where a mesh
        is measured: at every exact sample j between a chord's ends, its distance h_j from the
        chord plus the faces' radial sag at its place t along the chord — the cross-section of
        the band's two triangles there reaches the middle of a ring chord of radius
        (1 − t) r_a + t r_b, sag r (1 − cos(π/R)) — times the chord normal's radial part.
        Where the curve's bend is uneven (near a corner, a tight turn) the chord's worst point
        is not at its middle, and the faces' points there are not among those measured.
        ``first`` (C,): each chord's first segment among the rows' (K·S,) laid one after the
        other; ``sag`` (C,): its ring count's 1 − cos(π/R)."""
        S = self.ds.shape[0]
        K = (first.shape[0] and int(first[-1]) // S) + 1
        # column by column (numpy's reductions over an axis of two are slow); what depends on
        # the chord alone computed per chord and repeated over its segments (each row's
        # chords' segments are 0 .. S - 1 in order)
        ax, az, bx, bz = self.ex[a], self.ez[a], self.ex[b], self.ez[b]
        dx, dz = bx - ax, bz - az
        length2 = np.maximum(dx * dx + dz * dz, 1e-300)
        nr = np.abs(dz) / np.sqrt(length2)
        count = b - a
        ax, az, bx, dx, dz, length2, nr, sag = (np.repeat(x, count) for x in
                                                 (ax, az, bx, dx, dz, length2, nr, sag))
        ex, ez = (self.ex[:S], self.ez[:S]) if K == 1 else \
            (np.tile(self.ex[:S], K), np.tile(self.ez[:S], K))
        px, pz = ex - ax, ez - az
        tt = np.minimum(np.maximum((px * dx + pz * dz) / length2, 0.0), 1.0)
        h = np.hypot(px - tt * dx, pz - tt * dz)
        lin = (1.0 - tt) * ax + tt * bx
        return np.maximum.reduceat(h + lin * sag * nr, first)

    def place(self, rings: list[int], tol: float) -> list[np.ndarray | None]:
        """For each ring count R of ``rings``, the fewest kept samples (indices into s) found
        within ROUNDS rounds, or None. The ring counts' rounds side by side, each round of all
        the counts still placing in the same numpy calls (each count's own arithmetic)."""
        W = np.stack([self.density(R, tol) for R in rings])  # (K, S)
        best: list[np.ndarray | None] = [None] * len(rings)
        since = [0] * len(rings)
        live = list(range(len(rings)))
        for _ in range(ROUNDS):
            if not live:
                break
            idxs = self.chords(W[live])
            if max(i.shape[0] for i in idxs) > MAX_KEPT:
                raise ValueError(f"the tolerance is too small for this profile: it needs more "
                                 f"than {MAX_KEPT:,} samples along it")
            devs = self.deviation(idxs, [rings[r] for r in live])
            moving, scales, steps = [], [], []
            for r, idx, dev in zip(live, idxs, devs, strict=True):
                ratio = dev / tol
                since[r] += 1
                if ratio.max() <= 1.0 and (best[r] is None or idx.shape[0] < best[r].shape[0]):
                    best[r], since[r] = idx, 0
                if best[r] is not None and since[r] >= PATIENCE:
                    continue
                # every chord's share scaled by sqrt(its ratio): the errors even out at the
                # tolerance, less the one spacing by which a chord's ends may miss their
                # places; a failed chord's twice over, so that it does not fail again
                step = np.diff(idx)
                scale = np.sqrt(np.maximum(ratio, 1e-6)) * (1.0 + 1.0 / step)
                scale[ratio > 1.0] *= 1.01 * np.sqrt(ratio[ratio > 1.0])
                moving.append(r)
                scales.append(scale)
                steps.append(step)
            if moving:
                W[moving] = W[moving] * np.repeat(np.concatenate(scales),
                                                  np.concatenate(steps)).reshape(len(moving), -1)
            live = moving
        T = self.s.shape[0]
        return [None if i is None else (i[:-1] % T if self.closed else i) for i in best]

    def triangles(self, R: int, samples: int) -> int:
        poles = int(self.first_pole) + int(self.last_pole)
        if self.closed:
            return 2 * R * samples
        return 2 * R * (samples - poles - 1) + R * poles


def _cumulative(w: np.ndarray) -> np.ndarray:
    """(S + 1,): 0 and the running sums of w (S,) (``np.r_[0.0, np.cumsum(w)]``)."""
    cum = np.empty(w.shape[0] + 1)
    cum[0] = 0.0
    np.cumsum(w, out=cum[1:])
    return cum


def _ring_count(rmax: float, error: float, segments: int | None) -> int:
    """The fewest ring points (M·2^k with M = segments) whose chords miss the circle of
    radius rmax by at most ``error``."""
    ratio = min(error / rmax, 1.0)
    half = np.arccos(1.0 - ratio) if ratio > 1e-8 else np.sqrt(2.0 * ratio)  # π / R
    if np.pi / half > MAX_OUTPUT_POINTS:
        raise ValueError(f"the tolerance is too small for a radius of {rmax:g}: it needs more "
                         f"than {MAX_OUTPUT_POINTS:,} points around the axis")
    R = max(3, int(np.ceil(np.pi / half)))
    if segments is None:
        while rmax * (1.0 - np.cos(np.pi / R)) > error:
            R += 1
        return R
    k = max(0, int(np.ceil(np.log2(R / segments))))
    return segments * 2**k


def adaptive_revolve(profile, tensions, tolerance: float, *, kind: str = "axis",
                     poles: str = "pi", ends: str = "interpolate",
                     segments: int | None = None) -> RevolvedMesh:
    """`revolve` for a tolerance instead of levels: the mesh of `adaptive_sampling`, every
    vertex on the exact limit surface, every normal the limit surface's."""
    return sampled_mesh(adaptive_sampling(profile, tensions, tolerance, kind=kind, poles=poles,
                                          ends=ends, segments=segments))


def sampled_mesh(sm: Sampling) -> RevolvedMesh:
    """The mesh of a `Sampling`: its profile samples times its ring of exact circle points."""
    ang = 2.0 * np.pi * np.arange(sm.ring) / sm.ring
    ring = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    layout = SampleLayout(sm.samples.shape[0], (), sm.closed, sm.first_pole, sm.last_pole)
    return tensor_mesh(sm.samples.copy(), sm.tangents, ring, ring, layout)
