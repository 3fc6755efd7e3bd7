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

Speed (the 2M-vertex level 6 of a 512-quad cage): the interior pass runs over blocks of patches
small enough to stay in cache (`BLOCK_BYTES`), with its scratch arrays kept from block to block;
the last round writes straight into the output vertices (no final grid to copy), and the output
quads are one broadcast sum plus the patch sides (`topology.patch_quads`). Peak memory is about the
output arrays themselves.

Boundary rule (meshes with boundary): a vertex on a boundary edge moves by the curve scheme along
the boundary polygon — eq. (13) with the tensions along the two boundary edges — and new boundary
edge points are midpoints, so a boundary curve is the limit of its own polygon (the tensor product
with the curve's interpolating end rule of section 2.3). A vertex with only one quad (a corner of
the boundary) stays fixed.
"""

from __future__ import annotations

import numpy as np

from .tension import check_levels, check_output, check_tensions, update_tension
from .topology import QuadTopology, patch_corners, patch_quads, patch_side

#: bytes of output grid per block of patches in the interior pass (kept in cache)
BLOCK_BYTES = 1 << 19


def check_vertices(vertices) -> np.ndarray:
    """Validate mesh vertices: (N, d), finite. Returns them as float64 (N, d)."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"vertices must have shape (N, d), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("vertices must be finite")
    return v


def check_mesh(vertices, quads, tensions):
    """Validate a quad mesh. Returns (vertices (N, d) float64, `QuadTopology`, tensions (F, 2))."""
    v = check_vertices(vertices)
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


def _interior(P, a0, a1, out, work: dict):
    """The refined nodes inside a block of patches: eq. (7) along direction 0, then along 1.

    P (c, L+1, d, L+1) float64 patch grids; a0, a1 (c,) their updated tensions α_k; out
    (c, 2L-1, d, 2L-1) float64 receives the interior nodes of the refined grids. The pass along
    direction 0 works on whole rows; the pass along direction 1 (the last axis) computes its new
    edge and vertex points contiguous and interleaves them into out, the only strided writes.
    work: scratch arrays kept from block to block (fresh ones would cost page faults each block).
    """
    c, n1, d, _ = P.shape
    L = n1 - 1
    if work.get("shape") != P.shape:
        work.clear()
        work["shape"] = P.shape
        work["A"] = np.empty((c, 2 * L - 1, d, L + 1))  # rows a = 1 … 2L-1
        work["mid"] = np.empty((c, 2 * L - 1, d, L))  # new edge points along direction 1 …
        work["vert"] = np.empty((c, 2 * L - 1, d, L - 1))  # … and new vertex points
        work["S"] = np.empty(c * (2 * L - 1) * d * (L - 1))
    A, mid, vert, S = work["A"], work["mid"], work["vert"], work["S"]
    u0 = (1.0 / (4.0 + 4.0 * a0))[:, None, None, None]
    u1 = (1.0 / (4.0 + 4.0 * a1))[:, None, None, None]
    dst = A[:, 0::2]
    np.add(P[:, :-1], P[:, 1:], out=dst)
    dst *= 0.5
    if L >= 2:
        dst = A[:, 1::2]
        np.add(P[:, :-2], P[:, 2:], out=dst)
        dst *= u0
        dst += np.multiply(P[:, 1:-1], 1.0 - 2.0 * u0, out=S[: dst.size].reshape(dst.shape))
    np.add(A[..., :-1], A[..., 1:], out=mid)
    mid *= 0.5
    out[..., 0::2] = mid
    if L >= 2:
        np.add(A[..., :-2], A[..., 2:], out=vert)
        vert *= u1
        vert += np.multiply(A[..., 1:-1], 1.0 - 2.0 * u1, out=S.reshape(vert.shape))
        out[..., 1::2] = vert


def _blocks(F: int, L: int, d: int):
    """Slices of patches whose refined grids take about `BLOCK_BYTES` each."""
    step = max(1, BLOCK_BYTES // (8 * d * (2 * L + 1) ** 2))
    return [slice(i, min(i + step, F)) for i in range(0, F, step)]


def _shared_nodes(P, Vpos, alpha, topo: QuadTopology, bh: np.ndarray):
    """The refined nodes on patch sides and corners, once per edge and vertex (eqs. 14–15).

    P (F, L+1, d, L+1) patch grids, Vpos (V, d) the current vertices, alpha (F, 2) updated
    tensions α_k. Returns (W (F, 4, d, 2L-1): the new interior nodes of side s of patch f in
    traversal order, bitwise equal for the two patches of an edge; newV (V, d): the moved
    vertices). The side rows are kept coordinate-major so that numpy's loops run along them.
    """
    F, n1, d, _ = P.shape
    L2 = 2 * (n1 - 1)

    def sides(depth):  # (F, 4, d, L+1)
        return np.stack([patch_side(P, s, depth).transpose(0, 2, 1) for s in range(4)], axis=1)

    S0 = sides(0)
    al = alpha[:, [0, 1, 0, 1]][:, :, None, None]  # tension along side s
    ai = alpha[:, [1, 0, 1, 0]][:, :, None, None]  # tension across side s
    # Bi-linear rows 0 and 1 of the refined strip, folded across: H = (α_in ĝ0 + ĝ1)/(1 + α_in),
    # which is linear in the old rows, so its odd nodes are midpoints of its even nodes.
    H0 = ((ai + 0.5) * S0 + 0.5 * sides(1)) / (1.0 + ai)

    def refine_and_average(row):
        fine = np.empty((F, 4, d, L2 + 1))
        fine[..., 0::2] = row
        fine[..., 1::2] = (row[..., :-1] + row[..., 1:]) * 0.5
        cen = np.empty((F, 4, d, L2))
        cen[..., 0::2] = (al * fine[..., 0:-1:2] + fine[..., 1::2]) / (1.0 + al)
        cen[..., 1::2] = (fine[..., 1::2] + al * fine[..., 2::2]) / (1.0 + al)
        return cen

    C = refine_and_average(H0)  # (F, 4, d, 2L): centroid of child quad t along each side
    R = (C[..., :-1] + C[..., 1:]).reshape(F * 4, d, L2 - 1)  # two centroids next to node t
    W = np.empty_like(R)
    tw = topo.twin
    inside = tw >= 0
    Rt = R[tw[inside]]
    rev = topo.twin_reversed[inside]
    Rt[rev] = Rt[rev][..., ::-1]
    W[inside] = (R[inside] + Rt) * 0.25  # a + b == b + a: both patches get the same bits

    newV = np.empty_like(Vpos)
    # Interior vertices: the mean of the centroids of the child quads at the vertex (eq. 15).
    qflat = topo.quads.reshape(-1)
    corner_cen = C[..., 0].reshape(F * 4, d)
    for j in range(d):
        newV[:, j] = np.bincount(qflat, weights=corner_cen[:, j], minlength=topo.n_vertices)
    newV /= np.maximum(topo.valence, 1)[:, None]

    if bh.size:
        # Boundary: the curve rule along the boundary polygon (weighted midpoints, then means).
        A = refine_and_average(S0).reshape(F * 4, d, L2)[bh]
        W[bh] = (A[..., :-1] + A[..., 1:]) * 0.5
        start = qflat[bh]
        end = topo.head[bh]
        ends = np.concatenate([start, end])
        vals = np.concatenate([A[..., 0], A[..., -1]])
        bv = topo.boundary_vertex
        acc = np.empty((topo.n_vertices, d))
        for j in range(d):
            acc[:, j] = np.bincount(ends, weights=vals[:, j], minlength=topo.n_vertices)
        newV[bv] = acc[bv] * 0.5
        corner = bv & (topo.valence == 1)
        newV[corner] = Vpos[corner]
    return W.reshape(F, 4, d, L2 - 1), newV


def _round(P, Vpos, alpha, topo: QuadTopology, bh: np.ndarray):
    """One round on the patch grids. P (F, L+1, d, L+1) -> (F, 2L+1, d, 2L+1); alpha is α_k."""
    F, n1, d, _ = P.shape
    L2 = 2 * (n1 - 1)
    Pn = np.empty((F, L2 + 1, d, L2 + 1))
    work: dict = {}
    for b in _blocks(F, n1 - 1, d):
        _interior(P[b], alpha[b, 0], alpha[b, 1], Pn[b, 1:-1, :, 1:-1], work)
    W, newV = _shared_nodes(P, Vpos, alpha, topo, bh)
    for s in range(4):
        patch_side(Pn, s, 0)[:, 1:-1] = W[:, s].transpose(0, 2, 1)
    for c, (ia, ib) in enumerate(patch_corners(L2)):
        Pn[:, ia, :, ib] = newV[topo.quads[:, c]]
    return Pn, newV


def _last_round(P, Vpos, alpha, topo: QuadTopology, bh: np.ndarray):
    """The last round, written straight into the output vertices (ordering in `subdivide_quads`).

    P (F, L/2+1, d, L/2+1) patch grids, alpha (F, 2) α_K. Returns vertices (N_K, d) float64.
    """
    F, n1, d, _ = P.shape
    V, E = topo.n_vertices, topo.n_edges
    m = 2 * (n1 - 1) - 1  # new nodes per edge and per patch row
    base_f = V + E * m
    verts = np.empty((base_f + F * m * m, d))
    W, verts[:V] = _shared_nodes(P, Vpos, alpha, topo, bh)
    eh = topo.edge_half
    rows = W.reshape(F * 4, d, m)[eh]
    back = ~topo.forward[eh]
    rows[back] = rows[back][..., ::-1]
    verts[V:base_f].reshape(E, m, d)[...] = rows.transpose(0, 2, 1)
    inner = verts[base_f:].reshape(F, m, m, d)
    work: dict = {}
    for b in _blocks(F, n1 - 1, d):
        _interior(P[b], alpha[b, 0], alpha[b, 1], inner[b].transpose(0, 1, 3, 2), work)
    return verts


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
    (a, b), (a+1, b), (a+1, b+1), (a, b+1): the parent's orientation and directions
    (`topology.patch_nodes`, `topology.patch_quads`).
    """
    v, topo, alpha = check_mesh(vertices, quads, tensions)
    levels = check_levels(levels)
    check_output(topo.n_faces * 4**levels, "the subdivided mesh")
    if levels == 0:
        return v.copy(), topo.quads.copy(), alpha.copy()
    bh = _boundary_halfedges(topo)
    P = np.empty((topo.n_faces, 2, v.shape[1], 2))
    for c, (ia, ib) in enumerate(patch_corners(1)):
        P[:, ia, :, ib] = v[topo.quads[:, c]]
    Vpos = v
    for _ in range(levels - 1):
        alpha = update_tension(alpha)  # eq. (8) first; the round uses α_k
        P, Vpos = _round(P, Vpos, alpha, topo, bh)
    alpha = update_tension(alpha)
    verts = _last_round(P, Vpos, alpha, topo, bh)
    del P
    L = 2**levels
    return verts, patch_quads(topo, L), np.repeat(alpha, L * L, axis=0)
