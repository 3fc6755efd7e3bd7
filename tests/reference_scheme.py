"""A slow, literal reference implementation of the quad-mesh scheme (section 3.1 of the paper).

Written independently of `revsub.kernel.quads` to test it: plain Python loops, tuples and dicts,
one whole-mesh round at a time, following the paper's description step by step.

One round on a mesh {T_{k-1}, p_{k-1}}:

(a) every quad's two tensions are updated by eq. (8), α_k = sqrt((1 + α_{k-1}) / 2);
(b) bi-linear subdivision: a node at every edge midpoint and at every face centroid (mean of the
    four corners); quad (q0, q1, q2, q3) splits into four children that keep its orientation and
    its two directions (corner 0 → corner 1 of every child is parallel to q0 → q1) and inherit the
    updated tensions;
(c) weighted quad averaging, eqs. (14)–(15): every child quad gets the centroid

        cent = (α⁰α¹ p[old vertex] + α¹ p[node on the old edge parallel to direction 0]
                + α⁰ p[node on the old edge parallel to direction 1] + p[old face centre])
               / ((α⁰ + 1)(α¹ + 1)),

    and every vertex moves to the mean of the centroids of the child quads containing it.

Boundary rule (meshes with boundary): a vertex on a boundary edge of T_{k-1} moves instead by the
curve rule of eq. (13) along the boundary polygon,

    p_prev / (4 + 4a) + (1 − 1/(4 + 4a) − 1/(4 + 4b)) p + p_next / (4 + 4b),

with a and b the updated tensions along the two boundary edges at it; a new node on a boundary
edge is the edge's midpoint; a vertex that belongs to only one quad stays where it is.

Vertex ordering of the result of one round: the old vertices first (same order), then one node per
edge in sorted (lower, higher) order, then one node per face in face order. Quads: the four children
of face f are 4 f + c, c the corner of f that the child contains.
"""

from __future__ import annotations

import math

import numpy as np


def _eq8(alpha: float) -> float:
    """Eq. (8): α_k = sqrt((1 + α_{k-1}) / 2)."""
    return math.sqrt((1.0 + alpha) / 2.0)


def _combine(terms):
    """Σ w · p over (w, p) pairs, p a tuple of floats. Returns a tuple."""
    d = len(terms[0][1])
    out = [0.0] * d
    for w, p in terms:
        for j in range(d):
            out[j] += w * p[j]
    return tuple(out)


def _edge_key(u: int, v: int) -> tuple[int, int]:
    return (u, v) if u < v else (v, u)


def _one_round(points, faces, tensions):
    n_old = len(points)

    # (a) Tension update, before the round.
    new_tensions = [(_eq8(a0), _eq8(a1)) for a0, a1 in tensions]

    # Edges of the old mesh: key -> list of (face, direction of that side in the face).
    edge_faces: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for f, q in enumerate(faces):
        for s in range(4):
            key = _edge_key(q[s], q[(s + 1) % 4])
            direction = 0 if s % 2 == 0 else 1  # sides 0 and 2 run along direction 0
            edge_faces.setdefault(key, []).append((f, direction))
    for key, users in edge_faces.items():
        if len(users) > 2:
            raise ValueError(f"non-manifold edge {key}")

    # (b) Bi-linear subdivision.
    hat = list(points)
    edge_node: dict[tuple[int, int], int] = {}
    for u, v in sorted(edge_faces):
        edge_node[(u, v)] = len(hat)
        hat.append(_combine([(0.5, points[u]), (0.5, points[v])]))
    face_node = []
    for q in faces:
        face_node.append(len(hat))
        hat.append(_combine([(0.25, points[i]) for i in q]))

    # Children: (corners, tensions, (old vertex, node on the old edge parallel to direction 0,
    # node on the old edge parallel to direction 1, old face centre)).
    children = []
    for f, (q0, q1, q2, q3) in enumerate(faces):
        m01 = edge_node[_edge_key(q0, q1)]  # on side 0: direction 0
        m12 = edge_node[_edge_key(q1, q2)]  # on side 1: direction 1
        m23 = edge_node[_edge_key(q2, q3)]  # on side 2: direction 0
        m30 = edge_node[_edge_key(q3, q0)]  # on side 3: direction 1
        c = face_node[f]
        t = new_tensions[f]
        # Each child lists its corners so that corner 0 → 1 runs along the parent's direction 0
        # and corner 0 → 3 along the parent's direction 1 (same orientation as the parent).
        children.append(((q0, m01, c, m30), t, (q0, m01, m30, c)))  # at corner 0
        children.append(((m01, q1, m12, c), t, (q1, m01, m12, c)))  # at corner 1
        children.append(((c, m12, q2, m23), t, (q2, m23, m12, c)))  # at corner 2
        children.append(((m30, c, m23, q3), t, (q3, m23, m30, c)))  # at corner 3

    # (c) Weighted quad averaging, eqs. (14) and (15).
    d = len(points[0])
    sums = [(0.0,) * d for _ in hat]
    count = [0] * len(hat)
    for corners, (a0, a1), (old, on_dir0, on_dir1, centre) in children:
        scale = 1.0 / ((a0 + 1.0) * (a1 + 1.0))
        cent = _combine(
            [
                (a0 * a1 * scale, hat[old]),
                (a1 * scale, hat[on_dir0]),
                (a0 * scale, hat[on_dir1]),
                (scale, hat[centre]),
            ]
        )
        for v in corners:
            sums[v] = _combine([(1.0, sums[v]), (1.0, cent)])
            count[v] += 1
    new_points = [_combine([(1.0 / count[v], sums[v])]) for v in range(len(hat))]

    # Boundary rule.
    valence = [0] * n_old
    for q in faces:
        for i in q:
            valence[i] += 1
    boundary_at: dict[int, list[tuple[int, float]]] = {}  # vertex -> [(neighbour, tension)]
    for (u, v), users in edge_faces.items():
        if len(users) == 1:
            f, direction = users[0]
            alpha = new_tensions[f][direction]
            boundary_at.setdefault(u, []).append((v, alpha))
            boundary_at.setdefault(v, []).append((u, alpha))
            new_points[edge_node[(u, v)]] = _combine([(0.5, points[u]), (0.5, points[v])])
    for v, nbrs in boundary_at.items():
        if len(nbrs) != 2:
            raise ValueError(f"vertex {v} lies on {len(nbrs)} boundary edges")
        if valence[v] == 1:
            new_points[v] = points[v]
            continue
        (prev, a), (nxt, b) = nbrs
        wa = 1.0 / (4.0 + 4.0 * a)
        wb = 1.0 / (4.0 + 4.0 * b)
        new_points[v] = _combine(
            [(wa, points[prev]), (1.0 - wa - wb, points[v]), (wb, points[nxt])]
        )

    new_faces = [corners for corners, _, _ in children]
    child_tensions = [t for _, t, _ in children]
    return new_points, new_faces, child_tensions


def reference_subdivide(vertices, quads, tensions, levels: int):
    """Subdivide ``levels`` times. Returns (vertices (N, d), quads (F, 4), tensions (F, 2)).

    The old vertices keep their indices at every round (so the input vertices come first, moved).
    """
    v = np.asarray(vertices, dtype=np.float64)
    d = v.shape[1]
    points = [tuple(float(x) for x in row) for row in v]
    faces = [tuple(int(i) for i in q) for q in np.asarray(quads)]
    tens = [(float(a), float(b)) for a, b in np.asarray(tensions, dtype=np.float64)]
    for _ in range(levels):
        points, faces, tens = _one_round(points, faces, tens)
    return (
        np.array(points, dtype=np.float64).reshape(len(points), d),
        np.array(faces, dtype=np.int64).reshape(len(faces), 4),
        np.array(tens, dtype=np.float64).reshape(len(tens), 2),
    )
