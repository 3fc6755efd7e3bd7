"""Topology of a quad mesh: edges, twins and vertex valences (integer arrays only).

Kept apart from positions, as OpenSubdiv separates topology refinement from evaluation: one
`QuadTopology` serves every level of `subdivide_quads` and the limit stencils of `limit_points`.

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
