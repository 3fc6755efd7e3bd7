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
  eqs. 7, 8 and 13 with the exact limit masks of eq. 17 generalised), of which only as many are
  kept as the curve's own chord error needs: from each kept point the chord goes to the
  farthest exact point it can reach without missing one of the exact points in between by
  more than its share of E. A straight stretch keeps its two ends alone; where the curve bends
  the chords are short. Corners, poles and the ends of open profiles are always kept.

Between a face's corners the mesh is within the sum of the two chord errors of the surface (to
second order); E is split between them in the way that gives the fewest triangles
(`FRACTIONS` are tried). The chord errors are measured on the exact points one level finer than
the finest chord used, so a chord is never accepted on an estimate; the level grows until the
finest chords meet the bound. ``tests/test_adaptive.py`` measures the deviation of the result at
vertices, edge midpoints and face centroids against the exact surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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

#: shares of the tolerance given to the rings that are tried (the rest goes to the profile)
FRACTIONS = (0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7)
#: the chord errors are accepted up to this share of their budget: a face's triangles depart a
#: little from the band between its two profile chords and two ring chords (the sum of those
#: chords' errors bounds the band), and the exact curve between the points a chord is measured
#: on bulges a little further. 0.97 let the vase's face centroids out by 5 % (measured by
#: tests/test_adaptive.py); 0.9 keeps every case tested inside
SAFETY = 0.9
#: the finest profile level tried, and the most exact profile points computed
MAX_PROFILE_LEVEL = 20
MAX_PROFILE_POINTS = 1 << 21
#: the most profile samples a tolerance may keep: the choice is a loop over them, and any
#: profile needing more is far over a triangle budget once revolved
MAX_KEPT = 20_000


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
    lp, tangent = limit_curve(pK, tK, closed=closed, ends=rule)
    T = layout.samples
    s, t = weld_profile(lp[:T], tangent[:T], layout)
    return s, t, layout


def _chord_errors(s: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """For each chord s[lo] → s[hi] (lo < hi, indices into s), the largest distance from it of
    the points strictly between: (C,) float64. Vectorised over all chords at once."""
    counts = hi - lo - 1
    out = np.zeros(lo.shape[0])
    inner = counts > 0
    if not inner.any():
        return out
    lo_i, counts_i = lo[inner], counts[inner]
    idx = np.repeat(lo_i, counts_i) + (np.arange(counts_i.sum())
                                       - np.repeat(np.cumsum(counts_i) - counts_i, counts_i)) + 1
    owner = np.repeat(np.arange(lo_i.shape[0]), counts_i)
    a, b = s[lo_i][owner], s[hi[inner]][owner]
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    p = s[idx] - a
    along = np.clip((p * d).sum(axis=1) / np.maximum(length * length, 1e-300), 0.0, 1.0)
    dist = np.hypot(*(p - along[:, None] * d).T)
    err = np.zeros(lo_i.shape[0])
    np.maximum.at(err, owner, dist)
    out[inner] = err
    return out


def _chord_error(s: np.ndarray, a: int, b: int) -> float:
    """`_chord_errors` of the one chord s[a] → s[b] (a < b), on slices: the greedy search asks
    for thousands of single chords, where the fancy indexing of the vectorised form costs ten
    times the arithmetic. The same operations in the same order, so the same bits."""
    if b - a < 2:
        return 0.0
    a_pt = s[a]
    d = s[b] - a_pt
    length = np.hypot(d[0], d[1])
    p = s[a + 1 : b] - a_pt
    along = (p[:, 0] * d[0] + p[:, 1] * d[1]) / max(length * length, 1e-300)
    np.minimum(np.maximum(along, 0.0, out=along), 1.0, out=along)  # np.clip, without its wrapper
    return float(np.hypot(p[:, 0] - along * d[0], p[:, 1] - along * d[1]).max())


def _greedy(s: np.ndarray, budget, keep: set, closed: bool,
            errors: dict | None = None) -> np.ndarray | None:
    """The fewest chords through the exact points s (T, 2) (closed: with the chord back to the
    first), each within ``budget(s, lo, hi)`` (lo, hi: the chord's ends, ints) of every exact
    point it passes: from each kept sample the farthest sample still within budget (doubling,
    then bisection), never passing a sample of ``keep`` (corners). None when two neighbouring
    exact points are already too far apart (a finer level is needed). ``errors``: the chord
    errors already measured on these points, by (lo, hi), filled in here (they do not depend
    on the budget)."""
    T = s.shape[0]
    ext = np.vstack([s, s[:1]]) if closed else s
    end = T if closed else T - 1  # index of the last sample (the closing copy when closed)
    stops = [*sorted(i for i in keep if 0 < i < end), end]

    if errors is None:
        errors = {}

    def ok(a: int, b: int) -> bool:
        e = errors.get((a, b))
        if e is None:
            e = errors[(a, b)] = _chord_error(ext, a, b)
        return bool(e <= budget(ext, a, b))

    out, a, si = [0], 0, 0
    while a < end:
        while stops[si] <= a:
            si += 1
        limit = stops[si]
        if limit - a >= 2 and not ok(a, a + 2):
            return None  # the exact points themselves are too coarse here
        step, good = 1, a + 1
        while good + step <= limit and ok(a, good + step):
            good += step
            step *= 2
        lo, hi = good, min(good + step, limit + 1)  # ok(a, lo); not ok from hi on
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if ok(a, mid):
                lo = mid
            else:
                hi = mid
        out.append(lo)
        a = lo
        if len(out) > MAX_KEPT:
            raise ValueError(f"the tolerance is too small for this profile: it needs more than "
                             f"{MAX_KEPT:,} samples along it")
    return np.asarray(out[:-1] if closed else out) % T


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
    (samples (T, 2), tangents (T, 2), corner indices, closed, first_pole, last_pole)."""
    level = 2
    while True:
        if n * 2 ** (level + 1) > MAX_PROFILE_POINTS or level + 1 > MAX_PROFILE_LEVEL:
            raise ValueError(f"a tolerance of {tolerance:g} needs more than "
                             f"{MAX_PROFILE_POINTS:,} exact profile points: use a larger one")
        s, t, corners, closed, first_pole, last_pole = fine(level + 1)
        best = None
        errors: dict = {}  # shared by the splits of E tried: the chords start alike
        rmax = float(s[:, 0].max())
        for f in FRACTIONS:
            R = _ring_count(rmax, f * tolerance, segments)
            if R is None:
                continue
            sag = 1.0 - np.cos(np.pi / R)

            def budget(s, lo, hi, sag=sag):
                r = np.maximum(s[lo, 0], s[hi, 0])  # the wider end of the chord's band
                return SAFETY * (tolerance - r * sag)

            idx = _greedy(s, budget, corners, closed, errors)
            if idx is None:
                continue
            cand = Sampling(s[idx], t[idx], closed, first_pole, last_pole, R)
            if best is None or cand.size[1] < best.size[1]:
                best = cand
        if best is not None:
            vertices = best.size[0]
            if vertices > MAX_OUTPUT_POINTS:
                raise ValueError(f"a tolerance of {tolerance:g} needs {vertices:,} vertices, "
                                 f"over the kernel's limit of {MAX_OUTPUT_POINTS:,}")
            return best
        level += 1


def _ring_count(rmax: float, error: float, segments: int | None) -> int | None:
    """The fewest ring points (M·2^k with M = segments) whose chords miss the circle of
    radius rmax by at most ``error``."""
    if rmax <= 0:
        return segments or 3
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
