"""The surface scheme on quad meshes (section 3.1 of Morin, Warren and Weimer 2001).

One round is bi-linear subdivision followed by *weighted quad averaging*: every child quad gets the
weighted centroid of eq. (14) — weight α⁰α¹ at the corner that is an old vertex, α¹ at the corner on
the old edge along direction 0, α⁰ at the corner on the old edge along direction 1, 1 at the old
face centre — and every vertex moves to the mean of the centroids of its quads (eq. 15). Each quad
carries two tensions, updated by eq. (8) before the round and handed to its four children in the
same directions.

Implementation. After k rounds, each quad of the input (a *patch*) is a (2^k + 1) × (2^k + 1) grid
of nodes ``P[f, a, b]`` — a along direction 0 (corner 0 → corner 1), b along direction 1
(corner 0 → corner 3) — and every child of a patch has the patch's two tensions. Inside a patch the
round is therefore the tensor product of two uniform curve rounds (eq. 7), computed with array
slices. Nodes on the patch's sides and corners depend on the neighbouring patches: they are
computed once per edge and once per vertex from the centroids of eq. (14) next to them, then
written into every patch that shares them, so shared nodes are bitwise identical.

Boundary rule (meshes with boundary): a vertex on a boundary edge moves by the curve scheme along
the boundary polygon — eq. (13) with the tensions along the two boundary edges — and new boundary
edge points are midpoints, so a boundary curve is the limit of its own polygon (the tensor product
with the curve's interpolating end rule of section 2.3). A vertex with only one quad (a corner of
the boundary) stays fixed.
"""

from __future__ import annotations

import numpy as np

from .tension import check_levels, check_tensions, update_tension
from .topology import QuadTopology


def _side(G: np.ndarray, s: int, depth: int) -> np.ndarray:
    """View of the nodes of side s of every patch, ``depth`` rows inwards, in traversal order.

    G (F, n, d, n) holds node (a, b) of patch f at G[f, a, :, b] (the coordinate axis sits between
    a and b so that numpy's inner loops run along b, not over three coordinates). Side 0:
    b = depth, a = t; side 1: a = n-1-depth, b = t; side 2: b = n-1-depth, a = n-1-t; side 3:
    a = depth, b = n-1-t. Returns a view (F, n, d) indexed [f, t, coordinate].
    """
    last = G.shape[1] - 1 - depth
    if s == 0:
        return G[:, :, :, depth]
    if s == 1:
        return G[:, last].transpose(0, 2, 1)
    if s == 2:
        return G[:, ::-1, :, last]
    return G[:, depth, :, ::-1].transpose(0, 2, 1)


def _corner_index(L: int):
    return [(0, 0), (L, 0), (L, L), (0, L)]


def check_mesh(vertices, quads, tensions):
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"vertices must have shape (N, d), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("vertices must be finite")
    topo = quads if isinstance(quads, QuadTopology) else QuadTopology.build(quads, v.shape[0])
    if topo.n_vertices != v.shape[0]:
        raise ValueError(f"the topology has {topo.n_vertices} vertices, the mesh {v.shape[0]}")
    t = check_tensions(tensions)
    if t.shape != (topo.n_faces, 2):
        raise ValueError(f"tensions must have shape ({topo.n_faces}, 2), got {t.shape}")
    return v, topo, t


def _boundary_halfedges(topo: QuadTopology):
    """Boundary half-edges and a check that each boundary vertex has exactly two of them."""
    bh = np.flatnonzero(topo.twin < 0)
    if bh.size:
        q = topo.quads.reshape(-1)
        ends = np.concatenate([q[bh], topo.head[bh]])
        count = np.bincount(ends, minlength=topo.n_vertices)
        if np.any(count[topo.boundary_vertex] != 2):
            raise ValueError("non-manifold boundary: a vertex lies on more than two boundary edges")
    return bh


def _round(P, Vpos, alpha, topo: QuadTopology, bh: np.ndarray):
    """One round on the patch grids. P (F, L+1, d, L+1) -> (F, 2L+1, d, 2L+1)."""
    F, n1, d, _ = P.shape
    L = n1 - 1
    L2 = 2 * L
    alpha = update_tension(alpha)  # eq. (8) first; the round uses α_k
    a0 = alpha[:, 0][:, None, None, None]
    a1 = alpha[:, 1][:, None, None, None]  # broadcast over (a, coordinate, b)
    u0 = 1.0 / (4.0 + 4.0 * a0)
    u1 = 1.0 / (4.0 + 4.0 * a1)

    # Interior of every patch: uniform curve round along direction 1 on the coarse grid, then
    # along direction 0 on the fine one (the order that keeps the innermost axis short).
    G1 = np.empty((F, L + 1, d, L2 - 1))  # columns b = 1 … 2L-1
    dst = G1[..., 0::2]
    np.add(P[..., :-1], P[..., 1:], out=dst)
    dst *= 0.5
    if L >= 2:
        dst = G1[..., 1::2]
        np.add(P[..., :-2], P[..., 2:], out=dst)
        dst *= u1
        dst += P[..., 1:-1] * (1.0 - 2.0 * u1)
    Pn = np.empty((F, L2 + 1, d, L2 + 1))
    inner = Pn[..., 1:-1]
    dst = inner[:, 1::2]
    np.add(G1[:, :-1], G1[:, 1:], out=dst)
    dst *= 0.5
    if L >= 2:
        dst = inner[:, 2:-1:2]
        np.add(G1[:, :-2], G1[:, 2:], out=dst)
        dst *= u0
        dst += G1[:, 1:-1] * (1.0 - 2.0 * u0)
    del G1

    # Sides: the centroids (eq. 14) of the child quads along each side.
    S0 = np.stack([_side(P, s, 0) for s in range(4)], axis=1)  # (F, 4, L+1, d)
    S1 = np.stack([_side(P, s, 1) for s in range(4)], axis=1)
    al = alpha[:, [0, 1, 0, 1]][:, :, None, None]  # tension along side s
    ai = alpha[:, [1, 0, 1, 0]][:, :, None, None]  # tension across side s
    # Bi-linear rows 0 and 1 of the refined strip, folded across: H = (α_in ĝ0 + ĝ1)/(1 + α_in),
    # which is linear in the old rows, so its odd nodes are midpoints of its even nodes.
    H0 = ((ai + 0.5) * S0 + 0.5 * S1) / (1.0 + ai)

    def refine_and_average(row):
        fine = np.empty((F, 4, L2 + 1, d))
        fine[:, :, 0::2] = row
        fine[:, :, 1::2] = (row[:, :, :-1] + row[:, :, 1:]) * 0.5
        cen = np.empty((F, 4, L2, d))
        cen[:, :, 0::2] = (al * fine[:, :, 0:-1:2] + fine[:, :, 1::2]) / (1.0 + al)
        cen[:, :, 1::2] = (fine[:, :, 1::2] + al * fine[:, :, 2::2]) / (1.0 + al)
        return cen

    C = refine_and_average(H0)  # (F, 4, 2L, d): centroid of child quad t along each side
    R = (C[:, :, :-1] + C[:, :, 1:]).reshape(F * 4, L2 - 1, d)  # two centroids next to node t
    W = np.empty_like(R)
    tw = topo.twin
    inside = tw >= 0
    Rt = R[tw[inside]]
    rev = topo.twin_reversed[inside]
    Rt[rev] = Rt[rev][:, ::-1]
    W[inside] = (R[inside] + Rt) * 0.25  # a + b == b + a: both patches get the same bits

    newV = np.empty_like(Vpos)
    # Interior vertices: the mean of the centroids of the child quads at the vertex (eq. 15).
    qflat = topo.quads.reshape(-1)
    corner_cen = C[:, :, 0].reshape(F * 4, d)
    for j in range(d):
        newV[:, j] = np.bincount(qflat, weights=corner_cen[:, j], minlength=topo.n_vertices)
    newV /= np.maximum(topo.valence, 1)[:, None]

    if bh.size:
        # Boundary: the curve rule along the boundary polygon (weighted midpoints, then means).
        A = refine_and_average(S0).reshape(F * 4, L2, d)[bh]
        W[bh] = (A[:, :-1] + A[:, 1:]) * 0.5
        start = qflat[bh]
        end = topo.head[bh]
        ends = np.concatenate([start, end])
        vals = np.concatenate([A[:, 0], A[:, -1]])
        bv = topo.boundary_vertex
        acc = np.empty((topo.n_vertices, d))
        for j in range(d):
            acc[:, j] = np.bincount(ends, weights=vals[:, j], minlength=topo.n_vertices)
        newV[bv] = acc[bv] * 0.5
        corner = bv & (topo.valence == 1)
        newV[corner] = Vpos[corner]

    W = W.reshape(F, 4, L2 - 1, d)
    for s in range(4):
        _side(Pn, s, 0)[:, 1:-1] = W[:, s]
    for c, (ia, ib) in enumerate(_corner_index(L2)):
        Pn[:, ia, :, ib] = newV[topo.quads[:, c]]
    return Pn, newV, alpha


def _assemble(P, Vpos, alpha, topo: QuadTopology):
    """Unique vertices, quads and tensions from the patch grids (ordering in `subdivide_quads`)."""
    F, n1, d, _ = P.shape
    L = n1 - 1
    V, E = topo.n_vertices, topo.n_edges
    m = L - 1
    base_e = V
    base_f = V + E * m
    N = base_f + F * m * m
    verts = np.empty((N, d))
    verts[:V] = Vpos
    if m:
        eh = topo.edge_half
        rows = np.stack([_side(P, s, 0)[:, 1:-1] for s in range(4)], axis=1).reshape(F * 4, m, d)[
            eh
        ]
        back = ~topo.forward[eh]
        rows[back] = rows[back][:, ::-1]
        verts[base_e:base_f] = rows.reshape(E * m, d)
        verts[base_f:].reshape(F, m, m, d)[...] = P[:, 1:-1, :, 1:-1].transpose(0, 1, 3, 2)
    idx = np.empty((F, n1, n1), dtype=np.int64)
    if m:
        idx[:, 1:-1, 1:-1] = (base_f + np.arange(F * m * m, dtype=np.int64)).reshape(F, m, m)
        t = np.arange(m, dtype=np.int64)
        for s in range(4):
            h = 4 * np.arange(F) + s
            e = topo.edge_of[h][:, None]
            fw = topo.forward[h][:, None]
            _side(idx[:, :, None, :], s, 0)[:, 1:-1, 0] = (
                base_e + e * m + np.where(fw, t, m - 1 - t)
            )
    for c, (ia, ib) in enumerate(_corner_index(L)):
        idx[:, ia, ib] = topo.quads[:, c]
    quads = np.empty((F, L, L, 4), dtype=np.int64)
    quads[..., 0] = idx[:, :-1, :-1]
    quads[..., 1] = idx[:, 1:, :-1]
    quads[..., 2] = idx[:, 1:, 1:]
    quads[..., 3] = idx[:, :-1, 1:]
    quads = quads.reshape(F * L * L, 4)
    tensions = np.repeat(alpha, L * L, axis=0)
    return verts, quads, tensions


def subdivide_quads(vertices, quads, tensions, levels: int):
    """Subdivide a quad mesh ``levels`` times with the scheme of section 3.1.

    vertices: (N, d) float64 (d = 3 for surfaces; any d works). quads: (F, 4) int64, a manifold
    mesh (each edge in one or two quads), closed or with boundary, any valences. tensions: (F, 2)
    float64 initial tensions ≥ −1; column 0 is the tension along the edge quads[:, 0] → quads[:, 1],
    column 1 along quads[:, 0] → quads[:, 3]. The mesh need not be consistently oriented.

    Returns (vertices (N_K, d) float64, quads (F·4^K, 4) int64, tensions (F·4^K, 2) float64 = α_K).
    With L = 2^K the vertices are ordered: the N input vertices first (same order, moved), then for
    every edge of the input (sorted by (lower, higher) vertex index) its L − 1 new nodes from the
    lower-index end, then for every input quad its (L − 1)² interior nodes, row-major in (a, b)
    with a along direction 0. Child quad (a, b) of input quad f has index f·L² + a·L + b and corners
    (a, b), (a+1, b), (a+1, b+1), (a, b+1): the parent's orientation and directions.
    """
    v, topo, alpha = check_mesh(vertices, quads, tensions)
    levels = check_levels(levels)
    bh = _boundary_halfedges(topo)
    q = topo.quads
    P = np.empty((topo.n_faces, 2, v.shape[1], 2))
    for c, (ia, ib) in enumerate(_corner_index(1)):
        P[:, ia, :, ib] = v[q[:, c]]
    Vpos = v.copy()
    for _ in range(levels):
        P, Vpos, alpha = _round(P, Vpos, alpha, topo, bh)
    return _assemble(P, Vpos, alpha, topo)
