"""Limit points and limit normals of quad meshes (docs/limit-points.md derives the methods).

Two methods, both exact up to rounding:

1. *Closed form* at a regular vertex (four quads, interior) whose tensions have the tensor-product
   structure (one tension along each of its two grid lines): the limit mask is the tensor product
   of the curve masks (w, 1 − 2w, w) of `limit_weight` — eq. (17) generalised to every α ≥ −1 —
   and the tangents are the tensor products of (−1, 0, 1) with them.

2. *Local product* everywhere else (extraordinary vertices, tensions that differ around the
   vertex): the 2n + 1 points around a vertex of valence n (itself, its n edge neighbours, its n
   face neighbours) are mapped by one round onto the 2n + 1 points around the same vertex one level
   finer, by a matrix S_k built from eqs. (14)–(15) with the tensions of its n quads. The limit is
   lim l_∞ S_{k+L} ⋯ S_{k+1}, where l_∞ is the left eigenvector of the stationary (α = 1) matrix
   for eigenvalue 1; the tangents use its two left eigenvectors of the subdominant eigenvalue.
   Tensions reach 1 like 4^-L, so L = `PRODUCT_ROUNDS` rounds leave no error above rounding.

On boundary edges the mesh follows the curve scheme along the boundary, so boundary vertices use
the curve masks of `revsub.kernel.curve`; a vertex with a single quad is fixed. Normals at boundary
vertices are approximate (see `limit_points`).

Meshes laid out as `subdivide_quads` outputs them (checked quad by quad, `_find_patches`) are
evaluated patch by patch with the same two methods: the closed form as two curve masks on slices
of each patch grid, the local product once per input edge for all the nodes inside it (their rings
see the same tensions), and the ring walk of the general path only at the input vertices and at
nodes whose tangents degenerate.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .curve import PRODUCT_ROUNDS, limit_masks
from .quads import check_mesh, check_vertices
from .tension import limit_weight, update_tension
from .topology import QuadTopology, is_patch_quads, patch_nodes, patch_side

#: bytes of patch grid per block of patches in `_patch_limits` (2^19: a few 65 × 65 grids of
#: level 6 a block, measured 20% less CPU than one: fewer numpy calls, still in L2)
BLOCK_BYTES = 1 << 19


def _local_matrices(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """One round on the 2n + 1 points around a vertex (v, e_0…e_{n-1}, f_0…f_{n-1}).

    a, b: (B, n) updated tensions of quad i = (v, e_i, f_i, e_{i+1}) along v → e_i and v → e_{i+1}.
    Returns S (B, 2n + 1, 2n + 1) float64 with new ring = S @ old ring.
    """
    B, n = a.shape
    size = 2 * n + 1
    D = (1.0 + a) * (1.0 + b)
    # Coefficients of the centroids (eq. 14) of the four children of quad i on v, e_i, e_{i+1},
    # f_i — child at v: v full, e_i hb, e_{i+1} ha, f_i q; at e_i: v hb, e_i full, f_i ha,
    # e_{i+1} q; at e_{i+1}: v ha, e_{i+1} full, f_i hb, e_i q; at f_i: f_i full, e_i ha,
    # e_{i+1} hb, v q.
    full = (a * b + 0.5 * a + 0.5 * b + 0.25) / D
    ha = (0.5 * a + 0.25) / D
    hb = (0.5 * b + 0.25) / D
    q = 0.25 / D
    i = np.arange(n)
    prev = (i - 1) % n
    e, e_next, e_prev = 1 + i, 1 + (i + 1) % n, 1 + prev
    f, f_prev = 1 + n + i, 1 + n + prev
    S = np.zeros((B, size, size))
    # New v (eq. 15): the mean of the centroids of the children at v.
    S[:, 0, 0] = full.mean(axis=1)
    S[:, 0, e] = (hb + ha[:, prev]) / n
    S[:, 0, f] = q / n
    # New e_i: the mean of the centroids of the children at e_i of quads i and i − 1.
    S[:, e, 0] = (full + hb + full[:, prev] + ha[:, prev]) * 0.25
    S[:, e, e] = (hb + full + ha[:, prev] + full[:, prev]) * 0.25
    S[:, e, e_next] = (ha + q) * 0.25
    S[:, e, e_prev] = (hb[:, prev] + q[:, prev]) * 0.25
    S[:, e, f] = (q + ha) * 0.25
    S[:, e, f_prev] = (q[:, prev] + hb[:, prev]) * 0.25
    # New f_i: the mean of the four centroids of quad i's children, which is its bilinear centre.
    for col in (0, e, e_next, f):
        S[:, f, col] = 0.25
    return S


@lru_cache(maxsize=64)
def _stationary_vectors(n: int):
    """Left eigenvectors of the α = 1 matrix of valence n: limit (2n+1,), tangents (2, 2n+1)."""
    S = _local_matrices(np.ones((1, n)), np.ones((1, n)))[0]
    lam, vec = np.linalg.eig(S.T)
    order = np.argsort(-np.abs(lam))
    lim = np.real(vec[:, order[0]])
    lim = lim / lim.sum()
    sub = np.real(vec[:, order[1:3]])
    if not np.isclose(abs(lam[order[1]]), abs(lam[order[2]]), rtol=1e-9, atol=0):
        raise ArithmeticError(f"valence {n}: the subdominant eigenvalue is not double")
    sub -= np.outer(lim, sub.sum(axis=0))  # exactly no eigenvalue-1 part
    tan = np.linalg.qr(sub)[0].T.copy()
    # Orientation convention (as for the closed form): on a planar ring listed counter-clockwise,
    # t1 × t2 points towards the viewer.
    ang = 2.0 * np.pi * np.arange(n) / n
    ring = np.zeros((2 * n + 1, 3))
    ring[1 : n + 1, :2] = np.c_[np.cos(ang), np.sin(ang)]
    ring[n + 1 :, :2] = 1.5 * np.c_[np.cos(ang + np.pi / n), np.sin(ang + np.pi / n)]
    t1, t2 = tan @ ring
    if np.cross(t1, t2)[2] < 0:
        tan[1] *= -1
    return lim, tan


def _transposed_round(a: np.ndarray, b: np.ndarray):
    """x ↦ x S for the matrices S of `_local_matrices`, without forming them.

    a, b: (n, B) updated tensions, quad-major (the transpose of `_local_matrices`' arguments, so
    that numpy's inner loops run over the B vertices). Returns a function of x (K, 2n + 1, B) —
    K masks per vertex on the finer ring — giving x S (K, 2n + 1, B), the same masks on the
    coarser ring. Each column of S is gathered from the rows it appears in (v, e_i, f_i as in
    `_local_matrices`).
    """
    n = a.shape[0]
    D = (1.0 + a) * (1.0 + b)
    full = (a * b + 0.5 * a + 0.5 * b + 0.25) / D
    ha = (0.5 * a + 0.25) / D
    hb = (0.5 * b + 0.25) / D
    q = 0.25 / D
    full_p, ha_p, q_p = (np.roll(c, 1, axis=0) for c in (full, ha, q))  # of quad i − 1
    vv = full.mean(axis=0)  # v ← v
    ve = (full + hb + full_p + ha_p) * 0.25  # v ← e_i
    ev = (hb + ha_p) / n  # e_i ← v
    ee = (hb + full + ha_p + full_p) * 0.25  # e_i ← e_i
    e_from_prev = (ha_p + q_p) * 0.25  # e_i ← e_{i-1}
    e_from_next = (hb + q) * 0.25  # e_i ← e_{i+1}
    fv = q / n  # f_i ← v
    fe = (q + ha) * 0.25  # f_i ← e_i
    fe_next = (q + hb) * 0.25  # f_i ← e_{i+1}

    def apply(x):
        xv, xe, xf = x[:, :1], x[:, 1 : n + 1], x[:, n + 1 :]
        xe_next = np.roll(xe, -1, axis=1)
        out = np.empty_like(x)
        out[:, 0] = xv[:, 0] * vv + (xe * ve).sum(axis=1) + 0.25 * xf.sum(axis=1)
        out[:, 1 : n + 1] = (
            xv * ev
            + xe * ee
            + np.roll(xe, 1, axis=1) * e_from_prev
            + xe_next * e_from_next
            + 0.25 * (xf + np.roll(xf, 1, axis=1))
        )
        out[:, n + 1 :] = xv * fv + xe * fe + xe_next * fe_next + 0.25 * xf
        return out

    return apply


def ring_masks(a0: np.ndarray, b0: np.ndarray):
    """Limit and tangent masks around vertices by the local product (method 2).

    a0, b0: (B, n) current tensions (α_k) of the quads around each vertex, as in
    `_local_matrices`. Returns (limit (B, 2n+1), tangents (B, 2, 2n+1)) float64.
    """
    B, n = a0.shape
    lim0, tan0 = _stationary_vectors(n)
    a, b = a0.T.astype(np.float64), b0.T.astype(np.float64)
    rounds = []
    for _ in range(PRODUCT_ROUNDS):
        a, b = update_tension(a), update_tension(b)
        if np.all(a == 1.0) and np.all(b == 1.0):
            break  # the stationary matrix from here on: its eigenvectors stay as they are
        rounds.append((a, b))
    # Rows 0, 1, 2: the limit mask and the two tangent masks, carried from the finest level down.
    x = np.empty((3, 2 * n + 1, B))
    x[0] = lim0[:, None]
    x[1:] = tan0[:, :, None]
    for a, b in reversed(rounds):
        x = _transposed_round(a, b)(x)
        # A tangent mask annihilates constants (its weights sum to 0, invariant under S since
        # S·1 = 1). Rounding breaks that slightly, and renormalising the shrinking tangent part
        # would amplify the error 1/λ-fold a round: remove the eigenvalue-1 part every round.
        tan = x[1:]
        tan -= tan.sum(axis=1, keepdims=True) * lim0[:, None]
        tan /= np.sqrt((tan * tan).sum(axis=1, keepdims=True))
    return np.ascontiguousarray(x[0].T), np.ascontiguousarray(x[1:].transpose(2, 0, 1))


def _rings(topo: QuadTopology, alpha: np.ndarray, want: np.ndarray | None = None):
    """Ordered 1-rings of interior vertices (those in the mask ``want`` (V,) bool), by valence.

    Yields (vertex ids (B,), e (B, n), f (B, n), a (B, n), b (B, n)) where quad i of the ring is
    (v, e_i, f_i, e_{i+1}) and a, b are its tensions along v → e_i and v → e_{i+1}. Works on meshes
    that are not consistently oriented (the walk tracks the turning direction per quad).
    """
    q = topo.quads
    qflat = q.reshape(-1)
    order = np.argsort(qflat, kind="stable")
    first = np.full(topo.n_vertices, -1, dtype=np.int64)
    first[qflat[order[::-1]]] = order[::-1]  # some corner of every vertex
    interior = ~topo.boundary_vertex & (topo.valence > 0)
    if want is not None:
        interior &= want
    for n in np.unique(topo.valence[interior]):
        vid = np.flatnonzero(interior & (topo.valence == n))
        cid = first[vid]
        fwd = np.ones(vid.shape[0], dtype=bool)
        E = np.empty((vid.shape[0], n), np.int64)
        Fc = np.empty_like(E)
        A = np.empty((vid.shape[0], n))
        Bt = np.empty_like(A)
        for i in range(n):
            f, c = cid // 4, cid % 4
            exit_side = np.where(fwd, c, (c - 1) % 4)
            entry_side = np.where(fwd, (c - 1) % 4, c)
            E[:, i] = np.where(fwd, q[f, (c - 1) % 4], q[f, (c + 1) % 4])
            Fc[:, i] = q[f, (c + 2) % 4]
            A[:, i] = alpha[f, entry_side % 2]
            Bt[:, i] = alpha[f, exit_side % 2]
            h2 = topo.twin[4 * f + exit_side]
            g, s2 = h2 // 4, h2 % 4
            at_start = q[g, s2] == vid
            cid = 4 * g + np.where(at_start, s2, (s2 + 1) % 4)
            fwd = ~at_start
        yield vid, E, Fc, A, Bt


def limit_points(vertices, quads, tensions):
    """Project every vertex of a quad mesh onto the limit surface of the scheme.

    vertices: (N, 3) float64; quads: (F, 4) int64 (or a `QuadTopology`); tensions: (F, 2)
    float64, the *current* tensions α_k of the quads (as returned by `subdivide_quads`).
    Returns (points (N, 3) float64, normals (N, 3) float64 unit vectors). Normals point to the side
    of the quads' winding (counter-clockwise seen from the front) where that is consistent.

    Interior vertices: exact (closed form or local product, see the module docstring). Boundary
    vertices: exact limit positions (curve masks along the boundary); their normals are the
    normalised sum of the adjacent quads' normals, an approximation whose error falls like the
    edge length (measured in docs/limit-points.md).

    A mesh laid out as `subdivide_quads` outputs it (quads given as an array, tensions constant on
    each input quad) is recognised and evaluated patch by patch (`_patch_limits`), the same
    methods on array slices instead of gathered rings.
    """
    v = check_vertices(vertices)
    found = None if isinstance(quads, QuadTopology) else _find_patches(v, quads, tensions)
    if found is None:
        v, topo, alpha = check_mesh(v, quads, tensions)
    if v.shape[1] != 3:
        raise ValueError("limit_points needs vertices of shape (N, 3)")
    if found is not None:
        return _patch_limits(v, *found)
    return _mesh_limits(v, topo, alpha)


def _mesh_limits(v: np.ndarray, topo: QuadTopology, alpha: np.ndarray, want=None):
    """`limit_points` on any mesh: rings gathered through the topology. Same arrays.

    want: optional (V,) bool, the vertices to compute (each with all its quads in the mesh); the
    others are left as they are.
    """
    q = topo.quads
    out = v.copy()
    normals = np.zeros_like(v)
    # Fallback normals (boundary, degenerate rings): the area-weighted quad normals at a vertex.
    qn = np.cross(v[q[:, 2]] - v[q[:, 0]], v[q[:, 3]] - v[q[:, 1]])
    ref = np.zeros_like(v)
    for c in range(4):
        for j in range(3):
            ref[:, j] += np.bincount(q[:, c], weights=qn[:, j], minlength=v.shape[0])
    for vid, E, Fc, A, Bt in _rings(topo, alpha, want):
        n = E.shape[1]
        pv, pe, pf = v[vid], v[E], v[Fc]
        lim = np.empty_like(pv)
        t1 = np.empty_like(pv)
        t2 = np.empty_like(pv)
        uniform = np.zeros(vid.shape[0], dtype=bool)
        if n == 4:
            uniform = (
                np.all(A == np.roll(Bt, 1, axis=1), axis=1)
                & (A[:, 0] == A[:, 2])
                & (A[:, 1] == A[:, 3])
            )
        if np.any(uniform):
            wu = limit_weight(A[uniform, 0])[:, None]
            wv = limit_weight(A[uniform, 1])[:, None]
            e, f, c = pe[uniform], pf[uniform], pv[uniform]
            lim[uniform] = (
                (1 - 2 * wu) * (1 - 2 * wv) * c
                + wu * (1 - 2 * wv) * (e[:, 0] + e[:, 2])
                + wv * (1 - 2 * wu) * (e[:, 1] + e[:, 3])
                + wu * wv * f.sum(axis=1)
            )
            t1[uniform] = (1 - 2 * wv) * (e[:, 0] - e[:, 2]) + wv * (
                f[:, 0] + f[:, 3] - f[:, 1] - f[:, 2]
            )
            t2[uniform] = (1 - 2 * wu) * (e[:, 1] - e[:, 3]) + wu * (
                f[:, 0] + f[:, 1] - f[:, 2] - f[:, 3]
            )
        rest = ~uniform
        if np.any(rest):
            sig, inv = np.unique(
                np.concatenate([A[rest], Bt[rest]], axis=1), axis=0, return_inverse=True
            )
            lm, tm = ring_masks(sig[:, :n], sig[:, n:])
            inv = inv.ravel()
            ring = np.concatenate([pv[rest][:, None], pe[rest], pf[rest]], axis=1)  # (R, 2n+1, 3)
            lim[rest] = np.einsum("ri,rij->rj", lm[inv], ring)
            t1[rest] = np.einsum("ri,rij->rj", tm[inv, 0], ring)
            t2[rest] = np.einsum("ri,rij->rj", tm[inv, 1], ring)
        out[vid] = lim
        n1, n2 = np.linalg.norm(t1, axis=1), np.linalg.norm(t2, axis=1)
        cross = np.cross(_unit(t1), _unit(t2))
        # A tangent that vanishes against the other (the collapsed ring of a pole of degenerate
        # quads) gives no plane: use the Newell normal of the ring polygon e_0 f_0 e_1 f_1 … there.
        weak = np.minimum(n1, n2) <= 1e-9 * np.maximum(n1, n2)
        if np.any(weak):
            poly = np.stack([pe[weak], pf[weak]], axis=2).reshape(-1, 2 * n, 3)
            cross[weak] = _unit(np.cross(poly, np.roll(poly, -1, axis=1)).sum(axis=1))
        # The ring runs clockwise seen from the front of its first quad: the normal is −t1 × t2.
        normals[vid] = -cross
    bh = np.flatnonzero(topo.twin < 0)
    if bh.size:
        _boundary_limits(topo, alpha, v, bh, out, want)
        bv = topo.boundary_vertex
        normals[bv] = _unit(ref[bv])
    # Where the tangents are parallel or vanish (a crease, a pole of degenerate quads in a
    # non-orientable cage) fall back to the quads' own normal.
    weak = np.linalg.norm(normals, axis=1) < 1e-10
    normals[weak] = ref[weak]
    return out, _unit(normals)


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-300)


def _boundary_limits(topo, alpha, v, bh, out, want=None):
    """Curve limit masks along the boundary polygon (a corner with one quad stays fixed).

    want: optional (V,) bool mask of the vertices to compute.
    """
    q = topo.quads
    start = q.reshape(-1)[bh]
    end = topo.head[bh]
    tens = alpha[bh // 4, (bh % 4) % 2]
    # Two boundary edges at each boundary vertex: (vertex, other end, tension).
    ends = np.concatenate([start, end])
    other = np.concatenate([end, start])
    tt = np.concatenate([tens, tens])
    if want is not None:
        keep = want[ends]
        ends, other, tt = ends[keep], other[keep], tt[keep]
    order = np.argsort(ends, kind="stable")
    ends, other, tt = ends[order], other[order], tt[order]
    vid = ends[0::2]
    nb0, nb1 = other[0::2], other[1::2]
    lim, _ = limit_masks(tt[0::2], tt[1::2])
    res = lim[:, :1] * v[nb0] + lim[:, 1:2] * v[vid] + lim[:, 2:] * v[nb1]
    fixed = topo.valence[vid] == 1
    res[fixed] = v[vid[fixed]]
    out[vid] = res


# ---------------------------------------------------------------------------------------------
# Meshes laid out by subdivide_quads: patch by patch
# ---------------------------------------------------------------------------------------------


def _find_patches(v: np.ndarray, quads, tensions):
    """Recognise the layout of `subdivide_quads` (documented there and in `topology`).

    Returns (input topology, L, `topology.patch_nodes`, tensions per patch (F0, 2), quads (F, 4)
    int64, tensions (F, 2))
    if ``quads`` is `topology.patch_quads` of some input mesh at L = 2^K (K ≥ 1, the largest
    that fits) with the tensions constant on each patch, else None (the caller validates and takes
    the general path). The check compares every quad; it costs one pass over the quads.
    """
    q = np.asarray(quads)
    t = np.asarray(tensions)
    if q.ndim != 2 or q.shape[1] != 4 or not np.issubdtype(q.dtype, np.integer):
        return None
    F, N = q.shape[0], v.shape[0]
    if F == 0 or t.shape != (F, 2):
        return None
    t = t.astype(np.float64, copy=False)
    K = 0
    while F % 4 ** (K + 1) == 0:
        K += 1
    for L in (2**k for k in range(K, 0, -1)):
        F0, m = F // (L * L), L - 1
        base_f = N - F0 * m * m
        qq = q.reshape(F0, L, L, 4)
        # cheap test first: node (1, 1) of patch f is the first of its interior nodes
        if base_f < 0 or not np.array_equal(qq[:, 1, 1, 0], base_f + m * m * np.arange(F0)):
            continue
        corners = np.stack(
            [qq[:, 0, 0, 0], qq[:, L - 1, 0, 1], qq[:, L - 1, L - 1, 2], qq[:, 0, L - 1, 3]], axis=1
        ).astype(np.int64)
        if corners.min() < 0 or corners.max() >= base_f:
            continue
        try:
            topo = QuadTopology.build(corners, int(corners.max()) + 1)
            V0 = base_f - topo.n_edges * m  # the input vertices, used or not
            if V0 < topo.n_vertices:
                continue
            if V0 > topo.n_vertices:
                topo = QuadTopology.build(corners, V0)
        except ValueError:
            continue
        per_patch = t.reshape(F0, L * L, 2)
        alpha = per_patch[:, 0]
        # tensions constant on each patch (NaN fails) and valid, or else the general path
        if not np.array_equal(per_patch[:, 1:], per_patch[:, :-1]):
            continue
        if not (np.all(np.isfinite(alpha)) and np.all(alpha >= -1.0)):
            return None
        nodes = patch_nodes(topo, L)
        if is_patch_quads(topo, L, q, nodes):
            return topo, L, nodes, alpha.copy(), q.astype(np.int64, copy=False), t
    return None


def _patch_limits(v, topo: QuadTopology, L: int, nodes, alpha, q, t):
    """`limit_points` on a mesh of F0 patches of L × L quads (found by `_find_patches`).

    v (N, 3); topo the input mesh's topology (F0 quads); nodes (F0, L+1, L+1) the vertex ids of
    the patch grids (`topology.patch_nodes`); alpha (F0, 2) the tensions of each patch;
    q (F0·L², 4), t (F0·L², 2) the mesh. Interior nodes of the patches: the closed form
    (method 1) as a tensor product of curve masks on the patch grids. Nodes inside input edges
    between two patches: the local product (method 2) once per edge, applied to every node of
    the edge. Input vertices, nodes on boundary edges, and any node whose tangents degenerate:
    `_mesh_limits` on the quads around them.
    """
    F, N = topo.n_faces, v.shape[0]
    m = L - 1
    base_f = N - F * m * m
    out = np.empty_like(v)
    normals = np.empty_like(v)
    general = [np.arange(topo.n_vertices)]
    w = limit_weight(alpha)  # (F, 2): curve limit masks (w, 1 − 2w, w) along the two directions
    inner = v[base_f:].reshape(F, m, m, 3).transpose(3, 0, 1, 2)
    sides = [(slice(None), [0, L]), ([0, L], slice(1, -1))]  # columns b = 0, L; rows a = 0, L
    side_points = [v[nodes[(slice(None), *rows)]].transpose(3, 0, 1, 2) for rows in sides]
    step = max(1, BLOCK_BYTES // (24 * (L + 1) ** 2))
    G = np.empty((3, step, L + 1, L + 1))  # coordinate, patch, a, b
    work = {}
    with np.errstate(divide="ignore", invalid="ignore"):  # unused grid columns: 0 / 0
        for start in range(0, F, step):
            blk = slice(start, min(start + step, F))
            c = blk.stop - blk.start
            g = G[:, :c]
            g[:, :, 1:-1, 1:-1] = inner[:, blk]
            for rows, points in zip(sides, side_points, strict=True):
                g[(slice(None), slice(None), *rows)] = points[:, blk]
            lo, hi = base_f + blk.start * m * m, base_f + blk.stop * m * m
            weak = _grid_limits(g, w[blk, 0], w[blk, 1], out[lo:hi], normals[lo:hi], work)
            if weak.size:
                general.append(lo + weak)
    general.append(_edge_limits(v, topo, L, alpha, nodes, out, normals))
    _star_limits(v, q, t, topo, L, np.concatenate(general), out, normals)
    return out, normals


def _grid_limits(G, wa, wb, out, normals, work):
    """Closed-form limit points and normals (method 1, eq. 17) at the interior nodes of patch grids.

    G (3, c, L+1, L+1) float64: coordinate, patch, a, b; wa, wb (c,) the curve mask weights of
    the two directions (`limit_weight` of the patches' tensions). The limit mask is the tensor
    product (wa, 1 − 2wa, wa) ⊗ (wb, 1 − 2wb, wb); the tangents along a and b replace one factor
    by (−1, 0, 1); the normal is t_a × t_b (the patch's winding). Writes out and normals
    (c·(L−1)², 3), rows in patch, a, b order; returns the positions of the nodes whose tangents
    vanish or are parallel (the general method's fallbacks decide those). work: a dict of
    scratch arrays kept between calls (fresh temporaries would cost page faults every block).
    """
    _, c, n, _ = G.shape
    m = n - 2
    M = m * n
    if work.get("c") != c:
        work.clear()
        work.update(c=c, RD=np.empty((6, c, m, n)), X=np.zeros((9, c, M)), S=np.empty((6, c, M)))
        work.update(nrm=np.empty((3, c, M)), sums=np.empty((3, c, M)))
    RD, X, S, nrm = work["RD"], work["X"], work["S"], work["nrm"]
    s, nc, tmp = work["sums"]
    LT, tb = X[:6], X[6:]  # the limit points, t_a; t_b
    wa = wa[:, None, None]
    wb = wb[:, None]
    # along a: the limit mask (RD[:3]) and the difference (RD[3:]), (3, c, L−1, L+1) each
    Ra = RD[:3]
    np.add(G[:, :, :-2], G[:, :, 2:], out=Ra)
    Ra *= wa
    Ra += np.multiply(G[:, :, 1:-1], 1.0 - 2.0 * wa, out=S[:3].reshape(Ra.shape))
    np.subtract(G[:, :, 2:], G[:, :, :-2], out=RD[3:])
    # Along b on the rows laid end to end, so that numpy's loops are long: node (a, b ± 1) is
    # the flat neighbour. Columns b = 0 and b = L of the results straddle two rows: unused.
    RD = RD.reshape(6, c, M)
    mid = (Ellipsis, slice(1, -1))
    np.add(RD[..., :-2], RD[..., 2:], out=LT[mid])  # the limit points (LT[:3]), t_a (LT[3:])
    LT[mid] *= wb
    LT[mid] += np.multiply(RD[mid], 1.0 - 2.0 * wb, out=S[mid])
    np.subtract(RD[:3, :, 2:], RD[:3, :, :-2], out=tb[mid])
    lim, ta = LT[:3], LT[3:]
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):  # t_a × t_b
        np.multiply(ta[j], tb[k], out=nrm[i])
        nrm[i] -= np.multiply(ta[k], tb[j], out=tmp)
    for x, sq in ((X[3:], s), (nrm, nc)):  # |t_a|² + |t_b|², |t_a × t_b|²
        np.einsum("i...,i...->...", x, x, out=sq)
    nrm /= np.sqrt(nc, out=tmp)  # the unused columns may be 0: the caller silences that
    used = (Ellipsis, slice(None), slice(1, -1))  # columns b = 1 … L−1
    out.reshape(c, m, m, 3)[...] = lim.reshape(3, c, m, n)[used].transpose(1, 2, 3, 0)
    normals.reshape(c, m, m, 3)[...] = nrm.reshape(3, c, m, n)[used].transpose(1, 2, 3, 0)
    # As in `_mesh_limits`: a tangent below 1e-9 of the other, or sin(angle) below 1e-10. Both
    # imply nc < 1e-18 (|t_a|² + |t_b|²)², the cheaper test that picks the few candidates.
    np.multiply(s, s, out=tmp)
    tmp *= 1e-18
    cand = np.flatnonzero((nc < tmp).reshape(c, m, n)[used])
    if not cand.size:
        return cand
    n1, n2 = ((x * x).sum(axis=0).reshape(c, m, n)[used].ravel()[cand] for x in (X[3:6], X[6:]))
    nc = nc.reshape(c, m, n)[used].ravel()[cand]
    weak = (np.minimum(n1, n2) <= 1e-18 * np.maximum(n1, n2)) | (nc < 1e-20 * n1 * n2)
    return cand[weak]


def _edge_limits(v, topo: QuadTopology, L: int, alpha, nodes, out, normals):
    """Nodes inside input edges between two patches: one ring mask per edge (method 2).

    The ring of node t of side s of patch f (t along the side, the twin side s' of patch g):
    v = side(f)[t], e_0 = side(f)[t+1], e_1 = row 1 of f at t, e_2 = side(f)[t−1], e_3 = row 1 of
    g at the same node, faces in between — quad 0 = (v, e_0, f_0, e_1) is a child of f in f's own
    winding. Writes out and normals; returns the node ids left to the general method.
    """
    m = L - 1
    n4 = nodes[:, :, None, :]
    S0 = np.stack([patch_side(n4, s, 0)[:, :, 0] for s in range(4)], axis=1).reshape(-1, L + 1)
    S1 = np.stack([patch_side(n4, s, 1)[:, :, 0] for s in range(4)], axis=1).reshape(-1, L + 1)
    hf = topo.edge_half
    hg = topo.twin[hf]
    left = [S0[hf[hg < 0], 1:L].ravel()]  # boundary edges
    inner = hg >= 0
    hf, hg = hf[inner], hg[inner]
    if not hf.size or m == 0:
        return np.concatenate(left)
    # The three rows the rings take their points from, gathered once per edge, in f's order t:
    # f's side, f's row 1, and g's row 1 (read backwards where g's side runs the other way).
    rev = topo.twin_reversed[hf][:, None]
    g_row = np.where(rev, S1[hg][:, ::-1], S1[hg])
    F0, F1, G1 = v[S0[hf]], v[S1[hf]], v[g_row]  # (E, L+1, 3) each
    mid, up, down = slice(1, -1), slice(2, None), slice(None, -2)  # t, t + 1, t − 1
    ring = [  # (v, e_0 … e_3, f_0 … f_3): quad i = (v, e_i, f_i, e_{i+1})
        F0[:, mid], F0[:, up], F1[:, mid], F0[:, down], G1[:, mid],
        F1[:, up], F1[:, down], G1[:, down], G1[:, up],
    ]  # fmt: skip
    sf, sg = hf % 4 % 2, hg % 4 % 2  # direction of the side in f and in g
    along_f, across_f = alpha[hf // 4, sf], alpha[hf // 4, 1 - sf]
    along_g, across_g = alpha[hg // 4, sg], alpha[hg // 4, 1 - sg]
    # tensions of quad i along v → e_i and v → e_{i+1}
    A = np.stack([along_f, across_f, along_g, across_g], axis=1)
    B = np.stack([across_f, along_f, across_g, along_g], axis=1)
    sig, inv = np.unique(np.concatenate([A, B], axis=1), axis=0, return_inverse=True)
    lm, tm = ring_masks(sig[:, :4], sig[:, 4:])
    masks = np.concatenate([lm[:, None], tm], axis=1)[inv.ravel()]  # (E, 3, 9)
    E = hf.shape[0]
    R = (masks @ np.stack(ring, axis=1).reshape(E, 9, 3 * m)).reshape(E, 3, m, 3)
    lim, t1, t2 = R[:, 0], R[:, 1], R[:, 2]
    ids = S0[hf, 1:L].ravel()
    out[ids] = lim.reshape(-1, 3)
    t1, t2 = t1.reshape(-1, 3), t2.reshape(-1, 3)
    cross = np.cross(t1, t2)  # the ring runs counter-clockwise: the normal is t1 × t2
    n1, n2, nc = (np.einsum("ij,ij->i", x, x) for x in (t1, t2, cross))
    with np.errstate(divide="ignore", invalid="ignore"):
        normals[ids] = cross / np.sqrt(nc)[:, None]
    # as in `_mesh_limits`: a tangent below 1e-9 of the other, or sin(angle) below 1e-10
    weak = (np.minimum(n1, n2) <= 1e-18 * np.maximum(n1, n2)) | (nc < 1e-20 * n1 * n2)
    left.append(ids[weak])
    return np.concatenate(left)


def _star_limits(v, q, t, topo: QuadTopology, L: int, ids, out, normals):
    """`_mesh_limits` for the vertices ids (input vertices first), on the quads around them."""
    F = topo.n_faces
    corner_quads = np.array([0, (L - 1) * L, L * L - 1, L - 1])  # (a, b) of corners 0…3
    star = (L * L * np.arange(F)[:, None] + corner_quads[None, :]).ravel()
    if ids.size > topo.n_vertices:  # a few more than the input vertices: find their quads
        need = np.zeros(v.shape[0], dtype=bool)
        need[ids[topo.n_vertices :]] = True
        star = np.union1d(star, np.flatnonzero(need[q].any(axis=1)))
    used, local = np.unique(q[star], return_inverse=True)
    sub = QuadTopology.build(local.reshape(-1, 4), used.shape[0])
    pos = np.minimum(np.searchsorted(used, ids), used.shape[0] - 1)
    inside = used[pos] == ids
    want = np.zeros(used.shape[0], dtype=bool)
    want[pos[inside]] = True
    pts, nrm = _mesh_limits(v[used], sub, t[star], want)
    out[ids[inside]] = pts[pos[inside]]
    normals[ids[inside]] = nrm[pos[inside]]
    alone = ids[~inside]  # input vertices of no quad: they stay, without a normal
    out[alone] = v[alone]
    normals[alone] = 0.0
