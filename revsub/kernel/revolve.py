"""Surfaces of revolution (section 3.2 of Morin, Warren and Weimer 2001).

A profile polygon ``profile`` (n, 2) float64 of (x, z) points, x = distance from the z axis, with
one initial tension per segment, is revolved around the z axis with M = ``segments`` copies. The
control mesh is eq. (16): copy i is the profile turned by 2πi/M with its x scaled by
c = β csc β, β = 2π/M; the tension around the axis is cos(2π/M), so every cross-section of the
limit is an exact circle and the limit surface passes through the limit profile.

Kinds of profile:

- ``"closed"``: a closed polygon off the axis, revolved through 2π (genus 1).
- ``"axis"``: an open polygon whose two end points lie on the axis. With ``poles="pi"`` the
  profile is mirrored into a polygon symmetric about the axis and revolved through π (the paper's
  single-sheeted construction; poles are degenerate quads during subdivision, Fig. 10). With
  ``poles="interpolate"`` the open profile is revolved through 2π with the interpolating end rule.
  Either way each pole is one vertex of the output.
- ``"open"``: any other open profile, an open sheet with the end rule ``ends``.

The surface is a tensor product, so its level-K mesh is the outer product of the level-K profile
and the level-K circle polygon (`revolve`, the fast path); `revolution_cage` builds the quad mesh of
eq. (16) for the general kernel, which must agree with it (tests/test_revolve.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from .curve import check_curve, curve_vertices, limit_curve, subdivide_curve
from .runs import limit_runs, polygon_runs, refine_runs
from .tension import check_levels, check_output, check_whole

KINDS = ("axis", "closed", "open")
POLES = ("pi", "interpolate")


@dataclass(frozen=True)
class RevolvedMesh:
    """The output of `revolve`: positions and normals, with the faces derived on demand.

    vertices (N, 3) float64; profile (T, 2) float64, the profile samples (limit points with
    ``limit=True``) that every ring is built on, welded; profile_normals (T, 2) float64, the unit
    outward normals (radial, z) of the limit profile there; ring (R, 2) float64, the unit circle
    samples (cos φ, sin φ). ``normals`` (N, 3) float64, the limit surface's unit outward normals,
    is computed from these when first asked for.
    Vertex layout: [first pole] + T_body rows of R points (row-major: profile sample, then angle)
    + [last pole]. ``quads`` (Q, 4) int64 and ``pole_fans`` (P, 3) int64 (the triangles around
    the poles) are counter-clockwise seen from outside; they are integer topology only, computed
    from the layout when first asked for (OpenSubdiv's split of topology from evaluation).
    """

    vertices: np.ndarray
    profile: np.ndarray
    profile_normals: np.ndarray
    ring: np.ndarray
    closed_profile: bool
    first_pole: bool
    last_pole: bool
    outward_sign: float
    ring_tangent: np.ndarray | None = None  # (R, 2) unit tangents when the ring is no circle

    @cached_property
    def normals(self) -> np.ndarray:
        nr, nz = self.profile_normals[:, 0], self.profile_normals[:, 1]
        lo, hi = int(self.first_pole), self.profile.shape[0] - int(self.last_pole)
        R = self.ring.shape[0]
        out = np.empty_like(self.vertices)
        body = out[lo : lo + (hi - lo) * R].reshape(hi - lo, R, 3)
        if self.ring_tangent is None:
            _outer_rows(body, nr[lo:hi], self.ring, nz[lo:hi])
        else:
            # S = (x(u) c(v), z(u)): S_u × S_v ∝ (−z' c'_y, z' c'_x, x' (c × c')); the profile
            # normal (nr, nz) = sign·(z', −x') gives z' = sign·nr and x' = −sign·nz.
            c, dc = self.ring, self.ring_tangent
            sgn = self.outward_sign
            zp, xp = sgn * nr[lo:hi, None], -sgn * nz[lo:hi, None]
            cross = c[:, 0] * dc[:, 1] - c[:, 1] * dc[:, 0]
            body[..., 0] = -zp * dc[None, :, 1]
            body[..., 1] = zp * dc[None, :, 0]
            body[..., 2] = xp * cross[None, :]
            body *= -sgn / np.linalg.norm(body, axis=-1, keepdims=True)
        # a pole's normal is the axis direction, outward
        if self.first_pole:
            out[0] = (0.0, 0.0, 1.0 if nz[0] >= 0 else -1.0)
        if self.last_pole:
            out[-1] = (0.0, 0.0, 1.0 if nz[-1] >= 0 else -1.0)
        return out

    @property
    def rows(self) -> int:
        """Number of body rows (profile samples that are not poles)."""
        return self.profile.shape[0] - int(self.first_pole) - int(self.last_pole)

    @cached_property
    def quads(self) -> np.ndarray:
        R, nb, lo = self.ring.shape[0], self.rows, int(self.first_pole)
        phi = np.arange(R, dtype=np.int64)
        nxt = (phi + 1) % R
        rows = np.arange(nb if self.closed_profile else nb - 1, dtype=np.int64)
        r0 = lo + rows[:, None] * R
        r1 = lo + ((rows + 1) % nb)[:, None] * R
        quads = np.empty((rows.shape[0], R, 4), dtype=np.int64)
        quads[..., 0] = r0 + phi
        quads[..., 1] = r0 + nxt
        quads[..., 2] = r1 + nxt
        quads[..., 3] = r1 + phi
        quads = quads.reshape(-1, 4)
        return quads[:, ::-1].copy() if self.outward_sign < 0 else quads

    @cached_property
    def pole_fans(self) -> np.ndarray:
        """The triangles around the poles (P, 3) int64; `triangulate` gives every face."""
        R, nb, lo = self.ring.shape[0], self.rows, int(self.first_pole)
        N = self.vertices.shape[0]
        phi = np.arange(R, dtype=np.int64)
        nxt = (phi + 1) % R
        fans = []
        if self.first_pole:
            fans.append(np.stack([np.zeros(R, np.int64), lo + nxt, lo + phi], axis=1))
        if self.last_pole:
            last = lo + (nb - 1) * R
            fans.append(np.stack([last + phi, last + nxt, np.full(R, N - 1, np.int64)], axis=1))
        tris = np.concatenate(fans) if fans else np.zeros((0, 3), np.int64)
        return tris[:, ::-1].copy() if self.outward_sign < 0 else tris

    def triangulate(self) -> np.ndarray:
        """All faces as triangles (F, 3) int64, counter-clockwise from outside: the pole fans,
        then every quad's triangle (0, 1, 2), then every quad's triangle (0, 2, 3).

        Written straight into one array from the layout (no intermediate quad array): at a
        million triangles the copies would cost more than the geometry. Computed once.
        """
        return self._triangulated

    @cached_property
    def _triangulated(self) -> np.ndarray:
        R, nb, lo = self.ring.shape[0], self.rows, int(self.first_pole)
        fans = self.pole_fans
        n_rows = nb if self.closed_profile else nb - 1
        Q = n_rows * R
        out = np.empty((fans.shape[0] + 2 * Q, 3), dtype=np.int64)
        out[: fans.shape[0]] = fans
        phi = np.arange(R, dtype=np.int64)
        nxt = (phi + 1) % R
        rows = np.arange(n_rows, dtype=np.int64)
        r0 = lo + rows * R
        r1 = lo + ((rows + 1) % nb) * R
        # quad corner c of body quad (i, j) is row part [c][i] + column part [c][j]
        row_part, col_part = (r0, r0, r1, r1), (phi, nxt, nxt, phi)
        corners = (0, 1, 2, 3) if self.outward_sign > 0 else (3, 2, 1, 0)
        for k, tri in enumerate(((0, 1, 2), (0, 2, 3))):
            cs = [corners[c] for c in tri]
            # one contiguous broadcast sum per triangle kind (column writes would be strided)
            np.add(np.stack([row_part[c] for c in cs], axis=1)[:, None, :],
                   np.stack([col_part[c] for c in cs], axis=1)[None, :, :],
                   out=out[fans.shape[0] + k * Q : fans.shape[0] + (k + 1) * Q]
                   .reshape(n_rows, R, 3))
        # read-only: `edge_counts` and the grid passes of revsub.solid and revsub.export vouch
        # for these indices without reading them, so nobody may change them afterwards
        out.flags.writeable = False
        return out

    def edge_counts(self) -> tuple[int, int, int] | None:
        """What an edge sort of `triangulate` would count, from the layout alone: (unpaired
        directed edges, directed edges used more than once, distinct undirected edges), as
        `revsub.solid.edge_report` defines them; None outside the layouts this is proven for.

        Proof: with R ≥ 3 ring points the body is a grid of distinct vertex indices, R columns
        (cyclic) by the body rows (cyclic for a closed profile with ≥ 3 rows); every grid quad
        is split along one diagonal and every grid edge is shared by the two triangles on its
        sides, which run along it in opposite directions (one winding for the whole grid); a
        pole's fan closes the end ring the same way. An open profile's end without a pole
        leaves its R ring edges unpaired. Edges: R per body row, two (along the profile and
        the diagonal) per quad, R per pole. tests/test_revolve.py compares this with the sort
        for every small layout.
        """
        R, nb = self.ring.shape[0], self.rows
        if R < 3 or nb < 1 or (self.closed_profile and (nb < 3 or self.first_pole
                                                        or self.last_pole)):
            return None
        n_rows = nb if self.closed_profile else nb - 1
        poles = int(self.first_pole) + int(self.last_pole)
        if not self.closed_profile and n_rows == 0 and poles < 2:
            return None  # a single ring with at most one fan: no grid to reason about
        unpaired = 0 if self.closed_profile else R * (2 - poles)
        return unpaired, 0, R * nb + 2 * R * n_rows + R * poles

    @cached_property
    def corner_grid(self) -> np.ndarray:
        """The body vertices as a grid with its wrap-arounds repeated: (3, n_rows + 1, R + 1)
        float64, coordinate first; ``G[:, i, j]`` is corner 0 of body quad (i, j) (row i,
        ring point j) and ``G[:, i + di, j + dj]`` its other corners (`quad_triangle_corners`).
        n_rows = `rows` for a closed profile, else `rows` − 1. Passes over the triangles
        read their corners as slices of it instead of gathering them by index."""
        R, nb, lo = self.ring.shape[0], self.rows, int(self.first_pole)
        body = self.vertices[lo : lo + nb * R].reshape(nb, R, 3)
        n_rows = nb if self.closed_profile else nb - 1
        G = np.empty((3, n_rows + 1, R + 1))
        G[:, :nb, :R] = body.transpose(2, 0, 1)
        G[:, :nb, R] = G[:, :nb, 0]
        if self.closed_profile:
            G[:, nb] = G[:, 0]
        return G

    @cached_property
    def corner_grid_columns(self) -> np.ndarray:
        """`corner_grid` with its two grid axes swapped: (3, R + 1, n_rows + 1) float64,
        ``G[:, j, i]`` corner 0 of body quad (i, j). Passes over narrow rings of many rows
        read it: numpy's inner loops then run along the rows, not along R points."""
        R, nb, lo = self.ring.shape[0], self.rows, int(self.first_pole)
        body = self.vertices[lo : lo + nb * R].reshape(nb, R, 3)
        n_rows = nb if self.closed_profile else nb - 1
        G = np.empty((3, R + 1, n_rows + 1))
        G[:, :R, :nb] = body.transpose(2, 1, 0)
        G[:, R, :nb] = G[:, 0, :nb]
        if self.closed_profile:
            G[:, :, nb] = G[:, :, 0]
        return G

    @property
    def quad_triangle_corners(self) -> tuple[tuple[tuple[int, int], ...], ...]:
        """The (row, column) offsets in `corner_grid` of the corners of the two triangles of
        every body quad, in `triangulate`'s corner order: the first triangles, then the
        second ones. Triangle ``t`` of quad (i, j) is row ``P + t·Q + i·R + j`` of
        `triangulate`, with P the pole-fan triangles and Q the quads."""
        if self.outward_sign < 0:  # the quad's corners reversed: (3, 2, 1, 0)
            return ((1, 0), (1, 1), (0, 1)), ((1, 0), (0, 1), (0, 0))
        return ((0, 0), (0, 1), (1, 1)), ((0, 0), (1, 1), (1, 0))


def circle_polygon(M: int):
    """Eq. (16)'s circle: the regular M-gon of radius c = β csc β, β = 2π/M, and its tension
    cos β. Returns ((M, 2) float64, float)."""
    beta = 2.0 * np.pi / M
    ang = beta * np.arange(M)
    return np.stack([np.cos(ang), np.sin(ang)], axis=1) * (beta / np.sin(beta)), np.cos(beta)


def _outer_rows(out: np.ndarray, radial: np.ndarray, ring: np.ndarray, axial: np.ndarray) -> None:
    """out[t, φ] = (radial[t]·ring[φ, 0], radial[t]·ring[φ, 1], axial[t]): the tensor product.

    out (T, R, 3) float64 view; radial, axial (T,); ring (R, 2). One contiguous broadcast over
    whole rows, then the z column: faster here than three strided column writes.
    """
    ring3 = np.zeros((ring.shape[0], 3))
    ring3[:, :2] = ring
    np.multiply(radial[:, None, None], ring3[None], out=out)
    out[..., 2] = axial[:, None]


def _sharp_end_copies(p: np.ndarray, inner: np.ndarray) -> bool:
    """Interior points on the axis are allowed only as copies of an end point (a sharp pole)."""
    on_axis = np.flatnonzero(inner == 0) + 1
    return bool(
        np.all([np.array_equal(p[i], p[0]) or np.array_equal(p[i], p[-1]) for i in on_axis])
    )


def check_segments(segments, *, pi_revolve: bool) -> int:
    """Validate M, the copies around the axis: a whole number ≥ 3, even for the π-revolve."""
    M = check_whole(segments, "segments", 3)
    if pi_revolve and M % 2:
        raise ValueError(f"the pi-revolve needs an even number of segments, got {M}")
    return M


def profile_polygon(profile, tensions, kind: str, poles: str, ends: str):
    """The polygon and curve rule that generate the profile direction (validated).

    profile (n, 2) float64 (x, z), tensions (n_seg,) float64 or a scalar. Returns (polygon
    (m, 2) float64, tensions (m_seg,) float64, closed: bool, rule: "interpolate" | "extend"):
    for ``kind="axis"`` with ``poles="pi"`` the profile mirrored about the axis into a closed
    polygon (m = 2n − 2), otherwise the profile itself.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if poles not in POLES:
        raise ValueError(f"poles must be one of {POLES}, got {poles!r}")
    closed = kind == "closed"
    p, t = check_curve(profile, tensions, closed, ends if kind == "open" else "interpolate")
    if p.shape[1] != 2:
        raise ValueError(f"a profile has shape (n, 2) of (x, z) points, got {p.shape}")
    x = p[:, 0]
    if np.any(x < 0):
        raise ValueError("profile points need x >= 0 (x is the distance from the axis)")
    inner = x if closed else x[1:-1]
    if np.any(inner == 0) and (closed or not _sharp_end_copies(p, inner)):
        where = "a closed profile" if closed else "the interior of a profile"
        raise ValueError(f"{where} touches the axis (x = 0)")
    if kind == "axis":
        if p[0, 0] != 0.0 or p[-1, 0] != 0.0:
            raise ValueError("an axis profile starts and ends on the axis (x = 0)")
        if p.shape[0] < 3:
            raise ValueError("an axis profile needs a point off the axis")
        if poles == "pi":
            # Mirror into a closed polygon symmetric about the axis: vertex j's partner is −j mod N.
            mirrored = p[-2:0:-1] * np.array([-1.0, 1.0])
            return np.concatenate([p, mirrored]), np.concatenate([t, t[::-1]]), True, "interpolate"
        return p, t, False, "interpolate"
    return p, t, closed, ends


def revolve(
    profile,
    tensions,
    segments: int,
    levels: int,
    *,
    kind: str = "axis",
    poles: str = "pi",
    ends: str = "interpolate",
    limit: bool = True,
    ring_tension: float | None = None,
) -> RevolvedMesh:
    """Revolve a profile polygon and subdivide it ``levels`` times (the separable fast path).

    profile: (n, 2) float64 (x, z); tensions: (n_seg,) float64 initial tensions ≥ −1 (n_seg = n
    for ``kind="closed"``, else n − 1), or a scalar. segments: M ≥ 3 (even for the π-revolve).
    limit: project the vertices onto the limit surface (exact), otherwise keep the level-K control
    mesh. Normals are always the limit surface's. ring_tension: the initial tension around the
    axis; None is the scheme's cos(2π/M), which makes every cross-section an exact circle; 1.0
    gives the stationary bicubic (Catmull–Clark) surface on the same cage, for comparisons.

    Output sizes, with R = M·2^K rings points and T profile samples (T = n·2^K closed,
    (n−1)·2^K + 1 axis/interpolate, (n−3)·2^K + 1 extend): vertices R·T, less R − 1 for every end
    on the axis; quads R·(T − 1) (R·T closed) less R for every pole, which gives R triangles.
    Consecutive profile samples that coincide (the middle of a sharp, triple point with
    ``limit=False``) are welded and their zero-area faces dropped.
    """
    M = check_segments(segments, pi_revolve=(kind == "axis" and poles == "pi"))
    levels = check_levels(levels)
    poly, ptens, closed, rule = profile_polygon(profile, tensions, kind, poles, ends)
    check_output(M * 2**levels * poly.shape[0] * 2**levels, "the revolved mesh")
    layout = sample_layout(poly, closed, rule, levels, limit, kind, poles)

    circle, alpha = circle_polygon(M)
    if ring_tension is not None:
        alpha = float(ring_tension)
    cK, ct = subdivide_curve(circle, np.full(M, alpha), levels, closed=True)
    ring, ring_tangent = limit_curve(cK, ct, closed=True)  # the unit circle, to rounding
    pos_ring = ring if limit else cK

    samples, tangent = _profile_samples(poly, ptens, closed, rule, levels, limit, layout)
    mesh = tensor_mesh(samples, tangent, ring, pos_ring, layout)
    if ring_tension is None:
        return mesh
    # a ring that is no circle: keep its limit points and tangents for the normals
    return replace(mesh, ring=ring, ring_tangent=ring_tangent)


def _profile_samples(poly, ptens, closed: bool, rule: str, levels: int, limit: bool, layout):
    """`revolve`'s profile samples (T, 2) float64 (limit points, or the level-K polygon) and
    unit tangents (T, 2), before welding."""
    pK, pt = subdivide_curve(poly, ptens, levels, closed=closed, ends=rule)
    lp, tangent = limit_curve(pK, pt, closed=closed, ends=rule)
    samples = lp if limit else curve_vertices(pK, pt, closed=closed, ends=rule)[0]
    T = layout.samples
    return samples[:T].copy(), tangent[:T]


def revolve_profile(profile, tensions, levels: int, *, kind: str = "axis", poles: str = "pi",
                    ends: str = "interpolate", limit: bool = True):
    """The profile `revolve` builds its rings on, without the rings: (samples (T, 2), unit
    outward normals (T, 2)) float64, equal to its `RevolvedMesh`'s profile and
    profile_normals (for any segments: the profile's direction does not depend on them)."""
    levels = check_levels(levels)
    poly, ptens, closed, rule = profile_polygon(profile, tensions, kind, poles, ends)
    check_output(poly.shape[0] * 2**levels, "the revolved profile")
    layout = sample_layout(poly, closed, rule, levels, limit, kind, poles)
    samples, tangent = _profile_samples(poly, ptens, closed, rule, levels, limit, layout)
    samples, normals, _ = oriented_profile(samples, tangent, layout)
    return samples, normals


@dataclass(frozen=True)
class SampleLayout:
    """The profile samples' structure, from topology alone: ``samples`` T, ``runs`` of welded
    samples [(start, length)] (closed: may wrap), which ends are poles, whether it is closed."""

    samples: int
    runs: tuple[tuple[int, int], ...]
    closed: bool
    first_pole: bool
    last_pole: bool
    #: sample indices (before welding) of the sharp corners: runs of three or more equal control
    #: points at the finest level, whose middle limit point is the corner itself
    corners: tuple[int, ...] = ()

    @property
    def kept(self) -> int:
        """Samples left after welding."""
        return self.samples - sum(L - 1 for _, L in self.runs)

    @cached_property
    def keep(self) -> np.ndarray:
        """The weld mask (T,) bool: of each run of coinciding samples (sharp points) the middle
        one is kept, whose tangent is the corner's bisector, or the end one for a run at an
        end of an open profile."""
        T, closed = self.samples, self.closed
        keep = np.ones(T, dtype=bool)
        for a, L in self.runs:
            idx = np.arange(a, a + L) % T
            keep[idx] = False
            if not closed and a == 0:
                keep[0] = True
            elif not closed and a + L == T:
                keep[T - 1] = True
            else:
                keep[idx[(L - 1) // 2]] = True
        return keep


def sample_layout(poly, closed: bool, rule: str, levels: int, limit: bool, kind: str,
                  poles: str) -> SampleLayout:
    """The layout of the level-``levels`` profile samples of `profile_polygon`'s output
    (``limit``: of its limit points, else of its control points), from topology alone."""
    n = poly.shape[0]
    control, nK = refine_runs(polygon_runs(poly, closed=closed), n, levels, closed=closed,
                              ends=rule)
    runs = limit_runs(control, nK, closed=closed, ends=rule) if limit else control
    extend = not closed and rule == "extend"
    if extend:  # the samples drop the trimmed end points
        T = nK - 2
        runs = _clip(runs, T, offset=-1)
    elif kind == "axis" and poles == "pi":  # the half of the mirrored polygon, pole to pole
        T = (n // 2) * 2**levels + 1
        runs = _clip(runs, T, period=nK)
    else:
        T = nK
    corners = set()
    for a, L in control:
        if L < 3 or (not closed and rule == "interpolate" and (a == 0 or a + L == nK)):
            continue  # a run holding an end point is the end itself
        keep = a + 1 + (L - 3) // 2 - int(extend)  # the middle of its limit run, which is kept
        keep = keep % nK if closed else keep
        if 0 <= keep < T:  # not on the mirrored half of a pi-revolve
            corners.add(keep)
    first_pole = kind == "axis" or (kind == "open" and rule == "interpolate" and poly[0, 0] == 0)
    last_pole = kind == "axis" or (kind == "open" and rule == "interpolate" and poly[-1, 0] == 0)
    return SampleLayout(T, tuple(runs), kind == "closed", bool(first_pole), bool(last_pole),
                        tuple(sorted(corners)))


def _clip(runs, T, *, offset=0, period=None):
    """Runs shifted by ``offset`` and cut to the window [0, T); ``period``: runs are cyclic."""
    out = []
    for a, L in runs:
        pieces = [(a + offset, a + offset + L - 1)]
        if period is not None:
            pieces = [(a + k * period, a + L - 1 + k * period) for k in (-1, 0)]
        for lo, hi in pieces:
            lo, hi = max(lo, 0), min(hi, T - 1)
            if hi - lo + 1 >= 2:
                out.append((lo, hi - lo + 1))
    return out


def revolve_size(
    profile,
    segments: int,
    levels: int,
    *,
    kind: str = "axis",
    poles: str = "pi",
    ends: str = "interpolate",
    limit: bool = True,
) -> tuple[int, int]:
    """(vertices, triangles) of `revolve` for this profile, from topology alone.

    profile (n, 2) float64 (only which consecutive points coincide, and which ends lie on the
    axis, matter). Costs O(n + runs·levels): nothing is subdivided, so it answers at once even
    for a result far too large to build. Equal to the counts `revolve` produces (tested).
    """
    M = check_segments(segments, pi_revolve=(kind == "axis" and poles == "pi"))
    levels = check_levels(levels)
    p = np.asarray(profile, dtype=np.float64)
    n_seg = p.shape[0] if kind == "closed" else p.shape[0] - 1
    poly, _, closed, rule = profile_polygon(p, np.ones(max(n_seg, 0)), kind, poles, ends)
    lay = sample_layout(poly, closed, rule, levels, limit, kind, poles)
    R = M * 2**levels
    T = lay.kept
    if lay.closed:
        return R * T, 2 * R * T
    nb = T - int(lay.first_pole) - int(lay.last_pole)
    if nb < 1:
        raise ValueError("the profile has no point off the axis")
    if T < 2:
        raise ValueError("the profile's samples all coincide: it has no length")
    quads = R * (nb - 1)
    return R * nb + int(lay.first_pole) + int(lay.last_pole), 2 * quads + R * (
        int(lay.first_pole) + int(lay.last_pole)
    )


def weld_profile(samples, tangent, layout: SampleLayout):
    """Profile samples (T, 2) float64 and their unit tangents (T, 2) welded by ``layout``
    (`SampleLayout.keep`), with the x of each pole exactly 0: two new (T_kept, 2) arrays."""
    samples, tangent = samples[layout.keep], tangent[layout.keep]
    if layout.first_pole:
        samples[0, 0] = 0.0
    if layout.last_pole:
        samples[-1, 0] = 0.0
    return samples, tangent


def tensor_mesh(samples, tangent, ring, pos_ring, layout: SampleLayout) -> RevolvedMesh:
    """The tensor product of profile samples (T, 2) float64 (unit tangents (T, 2)) and ring
    points: ``ring`` (R, 2) float64 the unit directions, ``pos_ring`` (R, 2) where the vertices
    go (the ring itself for limit points): the welded, outward-oriented `RevolvedMesh`."""
    R = ring.shape[0]
    closed = layout.closed
    samples, pn, sign = oriented_profile(samples, tangent, layout)
    T = samples.shape[0]
    first_pole, last_pole = layout.first_pole, layout.last_pole
    x, z = samples[:, 0], samples[:, 1]
    ring = ring / np.linalg.norm(ring, axis=1, keepdims=True)

    # Vertices: [first pole] + body rows of R ring points + [last pole].
    lo, hi = int(first_pole), T - int(last_pole)
    nb = hi - lo
    if nb < 1:
        raise ValueError("the profile has no point off the axis")
    if T < 2:
        raise ValueError("the profile's samples all coincide: it has no length")
    N = lo + nb * R + int(last_pole)
    verts = np.empty((N, 3))
    _outer_rows(verts[lo : lo + nb * R].reshape(nb, R, 3), x[lo:hi], pos_ring, z[lo:hi])
    if first_pole:
        verts[0] = (0.0, 0.0, z[0])
    if last_pole:
        verts[-1] = (0.0, 0.0, z[-1])
    return RevolvedMesh(verts, samples, pn, ring, closed, first_pole, last_pole, sign)


def oriented_profile(samples, tangent, layout: SampleLayout):
    """The profile samples (T, 2) float64 and unit tangents (T, 2) welded (`weld_profile`),
    with their unit outward normals (T', 2) float64 and the winding sign ±1 (`RevolvedMesh`'s
    profile, profile_normals and outward_sign): what a revolve's rings are built on."""
    samples, tangent = weld_profile(samples, tangent, layout)
    # Outward: the winding is outward when the profile, closed along the axis, runs
    # counter-clockwise in the (x, z) plane (positive shoelace area); otherwise flip it.
    x, z = samples[:, 0], samples[:, 1]
    if layout.closed:
        area = 0.5 * np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z)
    else:  # closed along the axis: from the last point to the axis, down it, out to the first
        area = 0.5 * (np.sum(x[:-1] * z[1:] - x[1:] * z[:-1]) + x[-1] * z[-1] - x[0] * z[0])
    sign = 1.0 if area >= 0 else -1.0
    # Right-hand normal of the profile; the ring is the unit circle and the tangent a unit
    # vector, so the normals come out unit length without a pass over the big arrays.
    return samples, np.stack([sign * tangent[:, 1], -sign * tangent[:, 0]], axis=1), sign


def revolution_cage(profile, tensions, segments: int, *, kind: str = "axis", poles: str = "pi"):
    """The control mesh of eq. (16) for the general quad kernel.

    Returns (vertices (N, 3) float64, quads (F, 4) int64, tensions (F, 2) float64). Column 0 of
    the tensions runs around the axis (cos(2π/M)), column 1 along the profile. For the π-revolve
    the M/2 copies of the mirrored polygon are joined back to copy 0 with vertex j matched to its
    mirror partner −j mod N; the pole copies stay distinct vertices (degenerate quads, Fig. 10).
    Only the interpolating end rule exists on meshes with boundary (``kind="open"`` with
    ``ends="extend"`` has no cage).

    Orientation: the closed and open cages are wound like `revolve`'s faces for a profile running
    counter-clockwise in (x, z). The π-revolve cage cannot be oriented at all: with its pole copies
    kept apart it is a Klein bottle (the mirrored half is wound the other way), which the
    scheme does not mind; `revolve` welds the poles and orients the result.
    """
    pi_revolve = kind == "axis" and poles == "pi"
    M = check_segments(segments, pi_revolve=pi_revolve)
    if pi_revolve and M < 6:
        # with two copies the two pole edges would join the same pair of vertices 4 times
        raise ValueError("the pi-revolve cage needs at least 6 segments (revolve takes 4)")
    poly, ptens, closed, _ = profile_polygon(profile, tensions, kind, poles, "interpolate")
    n = poly.shape[0]
    circle, alpha = circle_polygon(M)
    copies = M // 2 if pi_revolve else M
    by_point = np.empty((n, copies, 3))
    _outer_rows(by_point, poly[:, 0], circle[:copies], poly[:, 1])
    verts = np.ascontiguousarray(by_point.transpose(1, 0, 2))  # vertex id = copy·n + point
    vid = np.arange(copies * n).reshape(copies, n)
    n_seg = n if closed else n - 1
    j = np.arange(n_seg)
    quads = []
    for i in range(copies):
        a, d = vid[i, j], vid[i, (j + 1) % n]
        if i + 1 < copies:
            b, cc = vid[i + 1, j], vid[i + 1, (j + 1) % n]
        elif pi_revolve:
            b, cc = vid[0, (-j) % n], vid[0, (-(j + 1)) % n]
        else:
            b, cc = vid[0, j], vid[0, (j + 1) % n]
        quads.append(np.stack([a, b, cc, d], axis=1))
    quads = np.concatenate(quads).astype(np.int64)
    tens = np.stack([np.full(quads.shape[0], alpha), np.tile(ptens, copies)], axis=1)
    return verts.reshape(-1, 3), quads, tens
