"""Profiles made of pieces joined at corners: free spline stretches and exact circular arcs.

A version-2 profile mixes free control points with exact arcs (``arc``, ``round``). The scheme
cannot make an arc exact and a neighbouring free stretch smooth with one end rule, so the
profile is cut at its corners into pieces that are subdivided separately and joined again:

- a **free piece** is a v1 control polygon from corner to corner, its two end points repeated
  three times (sharp, as v1's ``sharp``) and the interpolating end rule (section 2.3), so its
  limit starts and ends exactly at the corners and leaves each along its first edge;
- an **arc piece** is the regular polygon of eq. (16) on the arc's circle — control radius
  c·r with c = δ csc δ and initial tension cos δ for an angular step δ — with one more point
  beyond each end and the extending end rule (section 2.3, Fig. 5): its limit runs exactly from
  the limit point of its second control point to that of its second to last, which are the
  arc's end points, and every limit point between lies on the circle (the paper's theorem on
  trigonometric splines, eqs. 7-8 with α = cos δ).

The pieces' limit samples at level K are concatenated, one sample kept at each join (the corner
itself, with the bisector of the two tangents as its tangent), and revolved by the same tensor
product as `revolve` (`tensor_mesh`). For a π-revolve (``poles="pi"``), a free piece that ends
on the axis is mirrored about the axis there, exactly as `profile_polygon` mirrors a v1 profile,
and only its own half is kept: the pole is smooth. Sizes come from topology alone
(`chain_size`), like `revolve_size`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .curve import curve_vertices, limit_curve, subdivide_curve
from .revolve import (
    RevolvedMesh,
    SampleLayout,
    check_segments,
    circle_polygon,
    oriented_profile,
    sample_layout,
    tensor_mesh,
)
from .tension import check_levels, check_output

RULES = ("interpolate", "extend")


@dataclass(frozen=True)
class Piece:
    """One piece of a chain profile.

    points (n, 2) float64 (x, z) control points; tensions (n − 1,) float64 initial tensions;
    rule "interpolate" (free piece) or "extend" (arc piece: the first and last points are the
    extension, trimmed); mirror None, "first" or "last": the end on the axis about which a
    π-revolve mirrors this piece; arc (cx, cz, r, a0, a1) with angles in radians for an arc
    piece, else None (kept for exact measures and exact B-rep edges); ends ((x, z), (x, z))
    the exact end points of the piece's limit, written over its end samples (an arc's end
    computed in degrees is exactly on the axis where the caller says so), or None.
    """

    points: np.ndarray
    tensions: np.ndarray
    rule: str = "interpolate"
    mirror: str | None = None
    arc: tuple[float, float, float, float, float] | None = None
    ends: tuple | None = None


def arc_piece(cx: float, cz: float, r: float, a0: float, a1: float, count: int,
              ends=None) -> Piece:
    """The arc piece of the circle (cx, cz), radius r, from angle a0 to a1 (radians, either
    direction, 0 < |a1 − a0| ≤ 2π) with ``count`` polygon segments: count + 3 control points
    at angles a0 + jδ, j = −1 … count + 1, δ = (a1 − a0)/count, radius r·δ/sin δ, tension cos δ.
    ``ends``: the exact end points, if the caller has them (see `Piece`)."""
    delta = (a1 - a0) / count
    if not 0 < abs(delta) <= 2 * np.pi / 3:
        raise ValueError(f"an arc's step must be in (0, 120°], got {np.degrees(delta):.6g}°")
    ang = a0 + delta * np.arange(-1, count + 2)
    scale = r * delta / np.sin(delta)
    pts = np.column_stack([cx + scale * np.cos(ang), cz + scale * np.sin(ang)])
    tens = np.full(count + 2, np.cos(delta))
    return Piece(pts, tens, "extend", None, (float(cx), float(cz), float(r), float(a0), float(a1)),
                 ends)


def piece_polygon(piece: Piece):
    """(polygon (m, 2), tensions (m − 1,), rule, start, stop): the piece's polygon, mirrored
    about the axis for a π-revolve pole, and the window [start, stop) of its level-0 vertices
    that are the piece's own (before trimming)."""
    p = np.asarray(piece.points, dtype=np.float64)
    t = np.asarray(piece.tensions, dtype=np.float64)
    if piece.rule not in RULES:
        raise ValueError(f"rule must be one of {RULES}, got {piece.rule!r}")
    n = p.shape[0]
    flip = np.array([-1.0, 1.0])
    if piece.mirror == "first":
        if p[0, 0] != 0.0:
            raise ValueError("a piece mirrored at its first end starts on the axis")
        return (np.concatenate([p[:0:-1] * flip, p]), np.concatenate([t[::-1], t]),
                "interpolate", n - 1, 2 * n - 1)
    if piece.mirror == "last":
        if p[-1, 0] != 0.0:
            raise ValueError("a piece mirrored at its last end ends on the axis")
        return (np.concatenate([p, p[-2::-1] * flip]), np.concatenate([t, t[::-1]]),
                "interpolate", 0, n)
    if piece.mirror is not None:
        raise ValueError(f"mirror must be None, 'first' or 'last', got {piece.mirror!r}")
    return p, t, piece.rule, 0, n


def _window(layout: SampleLayout, start: int, stop: int, levels: int, rule: str):
    """Sample indices [lo, hi) of the level-``levels`` samples that belong to the window
    [start, stop) of level-0 vertices: all of them for an arc (extend) piece, whose samples
    run from its vertex 1 to its vertex n − 2."""
    if rule == "extend":
        return 0, layout.samples
    return start * 2**levels, (stop - 1) * 2**levels + 1


def _piece_samples(piece: Piece, levels: int, limit: bool):
    """Welded samples (T, 2), unit tangents (T, 2) and corner indices of one piece."""
    poly, tens, rule, start, stop = piece_polygon(piece)
    layout = sample_layout(poly, False, rule, levels, limit, "open", "pi")
    pK, tK = subdivide_curve(poly, tens, levels, closed=False, ends=rule)
    lp, tangent = limit_curve(pK, tK, closed=False, ends=rule)
    samples = lp if limit else curve_vertices(pK, tK, closed=False, ends=rule)[0]
    lo, hi = _window(layout, start, stop, levels, rule)
    keep = layout.keep.copy()
    keep[:lo] = False
    keep[hi:] = False
    keep[lo] = keep[hi - 1] = True  # the piece's ends (a pole is never inside a weld run)
    index = np.cumsum(keep) - 1
    corners = [int(index[c]) for c in layout.corners if lo < c < hi - 1 and keep[c]]
    s = samples[keep].copy()
    if piece.ends is not None:
        s[0], s[-1] = piece.ends
    return s, tangent[keep].copy(), corners


def _kept(piece: Piece, levels: int, limit: bool) -> int:
    """How many welded samples `_piece_samples` gives, from topology alone."""
    poly, _, rule, start, stop = piece_polygon(piece)
    layout = sample_layout(poly, False, rule, levels, limit, "open", "pi")
    lo, hi = _window(layout, start, stop, levels, rule)
    welded = 0
    for a, L in layout.runs:
        inside = min(a + L, hi) - max(a, lo)
        if inside >= 2:
            welded += inside - 1
    return hi - lo - welded


def check_pieces(pieces, *, closed: bool) -> tuple[Piece, ...]:
    """Validate a chain: at least one piece (two points each, four for an arc), finite points
    (n, 2), tensions (n − 1,) ≥ −1."""
    out = []
    for pc in pieces:
        p = np.asarray(pc.points, dtype=np.float64)
        t = np.asarray(pc.tensions, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < (4 if pc.rule == "extend" else 2):
            raise ValueError(f"a piece has (n, 2) points, n ≥ 2 (4 for an arc), got {p.shape}")
        if t.shape != (p.shape[0] - 1,):
            raise ValueError(f"a piece of {p.shape[0]} points has {p.shape[0] - 1} tensions, "
                             f"got {t.shape}")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(t)) and np.all(t >= -1)):
            raise ValueError("piece points and tensions must be finite, tensions at least -1")
        out.append(pc)
    if not out:
        raise ValueError("a chain needs at least one piece")
    if closed and any(pc.mirror for pc in out):
        raise ValueError("a closed chain has no poles to mirror at")
    return tuple(out)


def chain_samples(pieces, levels: int, *, closed: bool, limit: bool = True):
    """The level-``levels`` profile samples of a chain, joined.

    pieces: a sequence of `Piece`, each ending where the next begins (closed: the last ends
    where the first begins). Returns (samples (T, 2) float64, unit tangents (T, 2) float64,
    corners: sorted list of int, the sample indices of the joins and of the pieces' own sharp
    corners). At a join the sample of the free piece is kept (its end is a control point,
    exactly the corner), with the bisector of the two pieces' tangents.
    """
    pieces = check_pieces(pieces, closed=closed)
    levels = check_levels(levels)
    check_output(sum(np.asarray(p.points).shape[0] for p in pieces) * 2**levels,
                 "the profile samples")
    parts = [_piece_samples(pc, levels, limit) for pc in pieces]
    out_s, out_t, corners = [], [], []
    offset = 0
    for i, ((s, tg, cs), pc) in enumerate(zip(parts, pieces, strict=True)):
        if i:  # the join with the previous piece: one sample
            prev_free = pieces[i - 1].rule == "interpolate"
            if not prev_free and pc.rule == "interpolate":
                out_s[-1][-1] = s[0]
            out_t[-1][-1] = _bisector(out_t[-1][-1], tg[0])
            corners.append(offset - 1)
            s, tg, cs = s[1:], tg[1:], [c - 1 for c in cs]
        out_s.append(s)
        out_t.append(tg)
        corners.extend(c + offset for c in cs)
        offset += s.shape[0]
    samples, tangent = np.concatenate(out_s), np.concatenate(out_t)
    if closed:  # the last sample is the first one again
        if pieces[-1].rule == "interpolate" and pieces[0].rule != "interpolate":
            samples[0] = samples[-1]
        tangent[0] = _bisector(tangent[-1], tangent[0])
        samples, tangent = samples[:-1], tangent[:-1]
        corners = [0] + [c for c in corners if c < samples.shape[0]]
    return samples, tangent, sorted(set(corners))


def _bisector(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    s = a + b
    n = float(np.linalg.norm(s))
    return s / n if n > 1e-12 else a


def chain_size(pieces, segments: int, levels: int, *, closed: bool, first_pole: bool,
               last_pole: bool, limit: bool = True) -> tuple[int, int]:
    """(vertices, triangles) of `chain_revolve`, from topology alone (as `revolve_size`)."""
    pieces = check_pieces(pieces, closed=closed)
    M = check_segments(segments, pi_revolve=False)
    levels = check_levels(levels)
    T = sum(_kept(pc, levels, limit) for pc in pieces) - (len(pieces) - 1) - int(closed)
    R = M * 2**levels
    if closed:
        return R * T, 2 * R * T
    nb = T - int(first_pole) - int(last_pole)
    if nb < 1:
        raise ValueError("the profile has no point off the axis")
    return (R * nb + int(first_pole) + int(last_pole),
            2 * R * (nb - 1) + R * (int(first_pole) + int(last_pole)))


def chain_revolve(pieces, segments: int, levels: int, *, closed: bool, first_pole: bool,
                  last_pole: bool, limit: bool = True) -> RevolvedMesh:
    """Revolve a chain profile with M = ``segments`` copies and ``levels`` rounds: the tensor
    product of `chain_samples` and the level-K circle of eq. (16) (as `revolve`).

    first_pole / last_pole: that end of an open chain lies on the axis and becomes one vertex.
    Returns a `RevolvedMesh` (vertices (N, 3) float64, profile samples (T, 2), normals).
    """
    M = check_segments(segments, pi_revolve=False)
    levels = check_levels(levels)
    samples, tangent, corners = chain_samples(pieces, levels, closed=closed, limit=limit)
    check_output(M * 2**levels * samples.shape[0], "the revolved mesh")
    circle, alpha = circle_polygon(M)
    cK, ct = subdivide_curve(circle, np.full(M, alpha), levels, closed=True)
    ring, _ = limit_curve(cK, ct, closed=True)
    layout = SampleLayout(samples.shape[0], (), closed, first_pole, last_pole, tuple(corners))
    return tensor_mesh(samples, tangent, ring, ring if limit else cK, layout)


def chain_profile(pieces, levels: int, *, closed: bool, first_pole: bool, last_pole: bool,
                  limit: bool = True):
    """The profile `chain_revolve` builds its rings on, without the rings: (samples (T, 2),
    unit outward normals (T, 2)) float64, equal to its `RevolvedMesh`'s profile and
    profile_normals."""
    levels = check_levels(levels)
    samples, tangent, corners = chain_samples(pieces, levels, closed=closed, limit=limit)
    layout = SampleLayout(samples.shape[0], (), closed, first_pole, last_pole, tuple(corners))
    samples, normals, _ = oriented_profile(samples, tangent, layout)
    return samples, normals


def chain_polygon(pieces) -> np.ndarray:
    """The chain's control points as one polyline (m, 2) float64, for pictures of the cage:
    each piece's own points (an arc's without its two extension points), joins once."""
    out = []
    for i, pc in enumerate(pieces):
        p = np.asarray(pc.points, dtype=np.float64)
        if pc.rule == "extend":
            p = p[1:-1]
        out.append(p if i == 0 else p[1:])
    return np.concatenate(out)


def chain_region_area(pieces) -> float:
    """The area of the region a chain profile bounds in the (x, z) plane (closed, or with the
    axis between its ends on it): |∮ x dz|, each piece's by `limit_integrals`."""
    from .pieces import limit_integrals

    total = 0.0
    for pc in pieces:
        poly, tens, rule, start, stop = piece_polygon(pc)
        window = {} if rule == "extend" else {"first": start, "stop": stop - 1}
        total += limit_integrals(poly, tens, closed=False, rule=rule, region=True,
                                 **window)[2]
    return abs(float(total))


def chain_measures(pieces, *, closed: bool, solid: bool) -> tuple[float | None, float]:
    """(volume or None, area) of the exact limit surface of a revolved chain profile: each
    piece's limit curve in closed form, integrated by adaptive quadrature
    (`revsub.kernel.pieces.limit_integrals`, to 1e-14), over the piece's own window; the
    pieces' integrals add up along the chain. ``solid``: the profile bounds a region (closed,
    or both ends on the axis); ``closed`` is implied by the pieces (the last ends where the
    first starts)."""
    from .pieces import limit_integrals

    volume = area = 0.0
    for pc in pieces:
        poly, tens, rule, start, stop = piece_polygon(pc)
        if rule == "extend":
            v, a, _ = limit_integrals(poly, tens, closed=False, rule=rule)
        else:
            v, a, _ = limit_integrals(poly, tens, closed=False, rule=rule, first=start,
                                      stop=stop - 1)
        volume += v
        area += a
    return (abs(float(volume)) if solid else None), float(area)
