"""Partial revolves (the revolve option ``angle A``, contract 7.2): the profile turned through
A degrees from the +x axis, counter-clockwise about +z.

Around the axis the ring is an open polygon: the regular polygon of M segments spanning the
angle, δ = A/M, with one extra point beyond each end, radius c = δ csc δ and tension cos δ,
subdivided with the extending end rule (section 2.3 of the paper: extend the polygon by one
segment and trim). Its limit is the exact unit-circle arc from angle 0 to A, so every cross-
section of the surface is an exact arc, and its end samples are the arc's ends.

The surface is the tensor product of the (welded) limit profile samples of the full revolve and
that arc: R + 1 columns of vertices for R = M·2^K arc segments. A solid is closed by the two flat
faces of the profile's region, which share the surface's first and last columns (and the poles),
so the result is watertight; their triangulation is left to the solid layer (`caps`: the
polygons' vertex indices), where manifold3d's polygon triangulation is.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .curve import curve_vertices, limit_curve, subdivide_curve


def arc_ring(angle: float, segments: int, levels: int, *, limit: bool = True) -> np.ndarray:
    """The limit points (R + 1, 2) float64 (cos φ, sin φ) of the arc from 0 to ``angle``
    degrees (0 < angle < 360), R = segments·2^levels: the extended regular polygon subdivided
    with tension cos δ and the extending end rule, then projected onto its limit. Every point is
    on the unit circle to rounding; the two ends are set to the arc's end points exactly as
    rounding allows ((1, 0) and (cos A, sin A)). ``limit=False``: the level-``levels`` control
    points instead (for ``limit off``), the extension's ends dropped."""
    if not 0 < angle < 360:
        raise ValueError(f"the angle must lie between 0 and 360 degrees, got {angle}")
    M = int(segments)
    if M < 1:
        raise ValueError(f"an arc needs at least one segment, got {M}")
    delta = np.radians(angle) / M
    j = np.arange(-1, M + 2)
    c = delta / np.sin(delta)
    poly = c * np.stack([np.cos(j * delta), np.sin(j * delta)], axis=1)
    pK, tK = subdivide_curve(poly, np.full(M + 2, np.cos(delta)), levels, closed=False,
                             ends="extend")
    if not limit:
        return curve_vertices(pK, tK, closed=False, ends="extend")[0]
    ring, _ = limit_curve(pK, tK, closed=False, ends="extend")
    ring[0] = (1.0, 0.0)
    a = np.radians(angle)
    ring[-1] = (np.cos(a), np.sin(a))
    return ring


@dataclass(frozen=True)
class PartialMesh:
    """A partial revolve: ``vertices`` (N, 3) float64 and ``normals`` (N, 3) float64 (the limit
    surface's unit outward normals; on the caps' edges, the side surface's), ``profile`` (T, 2)
    and ``profile_normals`` (T, 2) float64 (the welded limit profile samples), ``ring``
    (R + 1, 2) float64 (`arc_ring`), ``side`` (F, 3) int64 triangles counter-clockwise from
    outside, ``caps``: for a solid the two flat faces' polygons, each (P,) int64 vertex indices
    in the order of the profile, with ``cap_points`` (P, 2) float64 their (x, z) and
    ``cap_normals`` (2, 3) float64 their outward normals (first at angle 0, then at A)."""

    vertices: np.ndarray
    normals: np.ndarray
    profile: np.ndarray
    profile_normals: np.ndarray
    ring: np.ndarray
    side: np.ndarray
    caps: tuple[np.ndarray, ...]
    cap_points: np.ndarray | None
    cap_normals: np.ndarray | None

    def triangulate(self) -> np.ndarray:
        """The side surface's triangles (the caps' are made by the solid layer)."""
        return self.side

    @cached_property
    def cap_count(self) -> int:
        """Triangles of the caps: a simple polygon of P vertices has P − 2 in any
        triangulation without new vertices."""
        return sum(c.shape[0] - 2 for c in self.caps)


def partial_size(rows: int, poles: int, closed: bool, R: int, solid: bool) -> tuple[int, int]:
    """(vertices, triangles) of `partial_revolve` from topology alone: ``rows`` profile samples
    off the axis, ``poles`` (0, 1 or 2) on it, R arc segments."""
    C = R + 1
    quads = (rows if closed else rows - 1) * R
    tris = 2 * quads + poles * R
    if solid:
        P = rows + poles
        tris += 2 * (P - 2)
    return rows * C + poles, tris


def partial_revolve(full, ring: np.ndarray, *, solid: bool,
                    pos_ring: np.ndarray | None = None) -> PartialMesh:
    """The partial revolve of the profile of ``full`` (a `revsub.kernel.RevolvedMesh` of the
    same profile: its welded samples, normals, poles and orientation are reused) through the
    arc ``ring`` (R + 1, 2) (the normals' directions); ``pos_ring`` (R + 1, 2) where the
    vertices go (default the ring itself: limit points). ``solid``: add the two caps (axis and
    closed profiles)."""
    pos = ring if pos_ring is None else pos_ring
    prof, pn = full.profile, full.profile_normals
    lo = int(full.first_pole)
    hi = prof.shape[0] - int(full.last_pole)
    nb = hi - lo
    C = ring.shape[0]
    R = C - 1
    poles = int(full.first_pole) + int(full.last_pole)
    N = nb * C + poles
    v = np.empty((N, 3))
    n = np.empty((N, 3))
    body_v = v[lo : lo + nb * C].reshape(nb, C, 3)
    body_n = n[lo : lo + nb * C].reshape(nb, C, 3)
    x, z = prof[lo:hi, 0], prof[lo:hi, 1]
    body_v[..., 0] = x[:, None] * pos[None, :, 0]
    body_v[..., 1] = x[:, None] * pos[None, :, 1]
    body_v[..., 2] = z[:, None]
    body_n[..., 0] = pn[lo:hi, 0, None] * ring[None, :, 0]
    body_n[..., 1] = pn[lo:hi, 0, None] * ring[None, :, 1]
    body_n[..., 2] = pn[lo:hi, 1, None]
    if full.first_pole:
        v[0] = (0.0, 0.0, prof[0, 1])
        n[0] = (0.0, 0.0, 1.0 if pn[0, 1] >= 0 else -1.0)
    if full.last_pole:
        v[-1] = (0.0, 0.0, prof[-1, 1])
        n[-1] = (0.0, 0.0, 1.0 if pn[-1, 1] >= 0 else -1.0)
    closed = bool(full.closed_profile)
    phi = np.arange(R, dtype=np.int64)
    rows = np.arange(nb if closed else nb - 1, dtype=np.int64)
    r0 = lo + rows[:, None] * C
    r1 = lo + ((rows + 1) % nb)[:, None] * C
    c0, c1, c2, c3 = r0 + phi, r0 + phi + 1, r1 + phi + 1, r1 + phi
    if full.outward_sign < 0:
        c0, c1, c2, c3 = c3, c2, c1, c0
    parts = []
    if full.first_pole:
        fan = np.stack([np.zeros(R, np.int64), lo + phi + 1, lo + phi], axis=1)
        parts.append(fan[:, ::-1] if full.outward_sign < 0 else fan)
    if full.last_pole:
        last = lo + (nb - 1) * C
        fan = np.stack([last + phi, last + phi + 1, np.full(R, N - 1, np.int64)], axis=1)
        parts.append(fan[:, ::-1] if full.outward_sign < 0 else fan)
    parts.append(np.stack([c0, c1, c2], axis=-1).reshape(-1, 3))
    parts.append(np.stack([c0, c2, c3], axis=-1).reshape(-1, 3))
    side = np.ascontiguousarray(np.concatenate(parts))
    caps: tuple[np.ndarray, ...] = ()
    cap_points = cap_normals = None
    if solid:
        column = lo + np.arange(nb, dtype=np.int64) * C
        first = [np.zeros(1, np.int64)] if full.first_pole else []
        last = [np.full(1, N - 1, np.int64)] if full.last_pole else []
        start = np.concatenate([*first, column, *last])
        caps = (start, np.concatenate([*first, column + R, *last]))
        cap_points = prof.copy()
        cap_normals = np.array([[0.0, -1.0, 0.0], [-pos[-1, 1], pos[-1, 0], 0.0]])
    return PartialMesh(v, n, prof, pn, ring, side, caps, cap_points, cap_normals)
