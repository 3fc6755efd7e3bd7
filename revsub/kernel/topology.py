"""Topology of a quad mesh: edges, twins and vertex valences (integer arrays only).

Kept apart from positions, as OpenSubdiv separates topology refinement from evaluation: one
`QuadTopology` serves every level of `subdivide_quads` and the limit stencils of `limit_points`.

`patch_nodes` and `patch_quads` give the vertex layout `subdivide_quads` outputs (each input quad
a patch of L × L quads), so the limit stencils can recognise it (`is_patch_quads`).

Conventions. ``quads`` (F, 4) int64. Side s of face f is the half-edge h = 4 f + s from corner s to
corner (s + 1) mod 4. An edge is an unordered vertex pair; its canonical direction runs from its
lower vertex index to its higher one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class QuadTopology:
    """Edges and adjacency of a quad mesh.

    Attributes (H = 4 F half-edges, E edges, V vertices):
      quads (F, 4) int64; n_vertices int.
      head (H,) int64: the vertex each half-edge runs to (it starts at quads.reshape(-1)).
      edge_of (H,) int64: the edge of each half-edge.
      edges (E, 2) int64: the vertex pairs, lower index first.
      edge_half (E,) int64: one half-edge of each edge (the first in half-edge order).
      twin (H,) int64: the other half-edge of the same edge, −1 on the boundary.
      twin_reversed (H,) bool: the twin runs the opposite way (always so on an oriented mesh).
      forward (H,) bool: the half-edge runs in its edge's canonical direction.
      valence (V,) int64: number of quads at each vertex.
      boundary_vertex (V,) bool: the vertex lies on a boundary edge.
    """

    quads: np.ndarray
    n_vertices: int
    head: np.ndarray
    edge_of: np.ndarray
    edges: np.ndarray
    edge_half: np.ndarray
    twin: np.ndarray
    twin_reversed: np.ndarray
    forward: np.ndarray
    valence: np.ndarray
    boundary_vertex: np.ndarray

    @property
    def n_faces(self) -> int:
        return self.quads.shape[0]

    @property
    def n_edges(self) -> int:
        return self.edges.shape[0]

    @property
    def closed(self) -> bool:
        return bool(np.all(self.twin >= 0))

    @classmethod
    def build(cls, quads, n_vertices: int) -> QuadTopology:
        q = np.asarray(quads)
        if q.ndim != 2 or q.shape[1] != 4:
            raise ValueError(f"quads must have shape (F, 4), got {q.shape}")
        if not np.issubdtype(q.dtype, np.integer):
            raise ValueError("quads must be an integer array")
        q = q.astype(np.int64, copy=False)
        if q.size and (q.min() < 0 or q.max() >= n_vertices):
            raise ValueError("quads refer to vertices that do not exist")
        start = q.reshape(-1)
        end = np.roll(q, -1, axis=1).reshape(-1)
        if np.any(start == end) or np.any(q[:, 0] == q[:, 2]) or np.any(q[:, 1] == q[:, 3]):
            raise ValueError("a quad uses the same vertex twice")
        lo, hi = np.minimum(start, end), np.maximum(start, end)
        key = lo * n_vertices + hi
        uniq, first, inverse, counts = np.unique(
            key, return_index=True, return_inverse=True, return_counts=True
        )
        if np.any(counts > 2):
            raise ValueError("non-manifold mesh: an edge is shared by more than two quads")
        inverse = inverse.ravel()
        H = start.shape[0]
        # Pair the two half-edges of each edge: sort by edge, neighbours in that order are twins.
        order = np.argsort(inverse, kind="stable")
        twin = np.full(H, -1, dtype=np.int64)
        e_sorted = inverse[order]
        same = e_sorted[:-1] == e_sorted[1:]
        a, b = order[:-1][same], order[1:][same]
        twin[a], twin[b] = b, a
        twin_reversed = np.zeros(H, dtype=bool)
        has = twin >= 0
        twin_reversed[has] = start[has] == end[twin[has]]
        valence = np.bincount(start, minlength=n_vertices).astype(np.int64)
        boundary_vertex = np.zeros(n_vertices, dtype=bool)
        boundary_vertex[start[~has]] = True
        boundary_vertex[end[~has]] = True
        edges = (
            np.stack([uniq // n_vertices, uniq % n_vertices], axis=1)
            if n_vertices
            else np.zeros((0, 2), np.int64)
        )
        return cls(
            quads=q,
            n_vertices=int(n_vertices),
            head=end,
            edge_of=inverse.astype(np.int64),
            edges=edges.astype(np.int64),
            edge_half=first.astype(np.int64),
            twin=twin,
            twin_reversed=twin_reversed,
            forward=start < end,
            valence=valence,
            boundary_vertex=boundary_vertex,
        )


# ---------------------------------------------------------------------------------------------
# Patch grids: the layout of a mesh subdivided by `subdivide_quads`
# ---------------------------------------------------------------------------------------------


def patch_side(G: np.ndarray, s: int, depth: int = 0) -> np.ndarray:
    """View of the nodes of side s of every patch grid, ``depth`` rows inwards, in traversal order.

    G (F, n, d, n) holds node (a, b) of patch f at G[f, a, :, b] (a along direction 0, corner 0 →
    corner 1; b along direction 1, corner 0 → corner 3). Side s runs from corner s to corner
    s + 1: side 0: b = depth, a = t; side 1: a = n-1-depth, b = t; side 2: b = n-1-depth,
    a = n-1-t; side 3: a = depth, b = n-1-t. Returns a view (F, n, d) indexed [f, t, coordinate].
    """
    last = G.shape[1] - 1 - depth
    if s == 0:
        return G[:, :, :, depth]
    if s == 1:
        return G[:, last].transpose(0, 2, 1)
    if s == 2:
        return G[:, ::-1, :, last]
    return G[:, depth, :, ::-1].transpose(0, 2, 1)


def patch_corners(L: int) -> list[tuple[int, int]]:
    """Grid positions (a, b) of corners 0…3 of a patch of L × L quads."""
    return [(0, 0), (L, 0), (L, L), (0, L)]


def patch_nodes(topo: QuadTopology, L: int) -> np.ndarray:
    """Vertex ids of the (L + 1)² nodes of every patch of the mesh ``subdivide_quads`` makes.

    L = 2^K. Returns (F, L + 1, L + 1) int64, [f, a, b]: corner nodes are the input vertices,
    side nodes the new nodes of the patch's edges (edge e's L − 1 nodes follow the input
    vertices, from its lower-index end), interior nodes the patch's own (L − 1)², row-major.
    """
    F, V, E = topo.n_faces, topo.n_vertices, topo.n_edges
    m = L - 1
    base_e, base_f = V, V + E * m
    idx = np.empty((F, L + 1, L + 1), dtype=np.int64)
    if m:
        idx[:, 1:-1, 1:-1] = (base_f + np.arange(F * m * m, dtype=np.int64)).reshape(F, m, m)
        t = np.arange(m, dtype=np.int64)
        for s in range(4):
            h = 4 * np.arange(F) + s
            e = topo.edge_of[h][:, None]
            fw = topo.forward[h][:, None]
            patch_side(idx[:, :, None, :], s)[:, 1:-1, 0] = (
                base_e + e * m + np.where(fw, t, m - 1 - t)
            )
    for c, (ia, ib) in enumerate(patch_corners(L)):
        idx[:, ia, ib] = topo.quads[:, c]
    return idx


def _patch_quad_blocks(topo: QuadTopology, L: int, nodes: np.ndarray | None = None):
    """The quads of `patch_quads` in blocks: yields (index into (F, L, L, 4), (start, offsets)).

    A block's values are start + offsets (broadcast; start (F, 1, 1, 1)). The bulk (quads with no
    corner on a patch side) is affine in (f, a, b), so it is one broadcast sum instead of four
    strided gathers; the quads along the sides are gathered from `patch_nodes` (start 0).
    """
    F = topo.n_faces
    m = L - 1
    if L > 2:
        base_f = topo.n_vertices + topo.n_edges * m
        a = np.arange(L - 2)[:, None, None]
        b = np.arange(L - 2)[None, :, None]
        corner = np.array([0, m, m + 1, 1])[None, None, :]  # (a, b), (a+1, b), (a+1, b+1), (a, b+1)
        offsets = (a * m + b + corner).astype(np.int64)[None]  # quad (a + 1, b + 1)
        start = base_f + m * m * np.arange(F, dtype=np.int64)[:, None, None, None]
        yield (slice(None), slice(1, -1), slice(1, -1)), (start, offsets)
    idx = patch_nodes(topo, L) if nodes is None else nodes
    zero = np.zeros((F, 1, 1, 1), dtype=np.int64)

    def from_nodes(ra: slice, rb: slice):
        corners = ((0, 0), (1, 0), (1, 1), (0, 1))
        sub = [idx[:, ra.start + i : ra.stop + i, rb.start + j : rb.stop + j] for i, j in corners]
        return zero, np.stack(sub, axis=-1)

    rows = [slice(0, 1), slice(L - 1, L)] if L > 1 else [slice(0, 1)]
    for ra in rows:  # the first and last row of quads, every column
        yield (slice(None), ra, slice(0, L)), from_nodes(ra, slice(0, L))
    if L > 2:
        for rb in rows:  # the first and last column, rows in between
            yield (slice(None), slice(1, L - 1), rb), from_nodes(slice(1, L - 1), rb)


def patch_quads(topo: QuadTopology, L: int) -> np.ndarray:
    """The quads ``subdivide_quads`` outputs at L = 2^K: (F·L², 4) int64.

    Child quad (a, b) of patch f is row f·L² + a·L + b with corners (a, b), (a+1, b), (a+1, b+1),
    (a, b+1) of `patch_nodes`.
    """
    F = topo.n_faces
    out = np.empty((F, L, L, 4), dtype=np.int64)
    blocks = list(_patch_quad_blocks(topo, L))
    step = max(1, (1 << 21) // (32 * L * L))  # patches per pass: the writes stay in cache
    for i in range(0, F, step):
        part = out[i : i + step]
        for where, (start, offsets) in blocks:
            offs = offsets if offsets.shape[0] == 1 else offsets[i : i + step]
            np.add(start[i : i + step], offs, out=part[where])
    return out.reshape(-1, 4)


def is_patch_quads(topo: QuadTopology, L: int, quads: np.ndarray, nodes=None) -> bool:
    """Whether ``quads`` (F·L², 4) equals `patch_quads` (topo, L), without building it.

    nodes: `patch_nodes` (topo, L) if the caller has it already.
    """
    F = topo.n_faces
    if quads.shape != (F * L * L, 4):
        return False
    q = quads.reshape(F, L, L, 4)
    step = max(1, (1 << 16) // (L * L))  # patches per comparison: small temporaries
    for where, (start, offsets) in _patch_quad_blocks(topo, L, nodes):
        block = q[where]
        for i in range(0, F, step):
            part = block[i : i + step] - (
                offsets if offsets.shape[0] == 1 else offsets[i : i + step]
            )
            if not np.all(part == start[i : i + step]):
                return False
    return True
