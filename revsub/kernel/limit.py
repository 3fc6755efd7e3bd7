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
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .curve import PRODUCT_ROUNDS, limit_masks
from .quads import check_mesh
from .tension import limit_weight, update_tension
from .topology import QuadTopology


def _local_matrices(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """One round on the 2n + 1 points around a vertex (v, e_0…e_{n-1}, f_0…f_{n-1}).

    a, b: (B, n) updated tensions of quad i = (v, e_i, f_i, e_{i+1}) along v → e_i and v → e_{i+1}.
    Returns S (B, 2n + 1, 2n + 1) float64 with new ring = S @ old ring.
    """
    B, n = a.shape
    size = 2 * n + 1
    D = (1.0 + a) * (1.0 + b)
    ab = a * b
    i = np.arange(n)
    e = 1 + i
    e1 = 1 + (i + 1) % n
    f = 1 + n + i
    # Coefficients of the centroids (eq. 14) of the four children of quad i on v, e_i, e_{i+1}, f_i.
    full = (ab + 0.5 * a + 0.5 * b + 0.25) / D
    ha = (0.5 * a + 0.25) / D
    hb = (0.5 * b + 0.25) / D
    q = 0.25 / D
    # child at v: v full, e_i hb, e_{i+1} ha, f q; at e_i: v hb, e_i full, f ha, e_{i+1} q;
    # at e_{i+1}: v ha, e_{i+1} full, f hb, e_i q; at f_i: f full, e_i ha, e_{i+1} hb, v q.
    cols = np.stack([np.zeros(n, int), e, e1, f], axis=0)  # (4, n): v, e_i, e_{i+1}, f_i
    Q0 = np.stack([full, hb, ha, q], axis=1)  # (B, 4, n) coefficient on cols
    Q1 = np.stack([hb, full, q, ha], axis=1)
    Q3 = np.stack([ha, q, full, hb], axis=1)
    Q2 = np.stack([q, ha, hb, full], axis=1)

    def dense(Qc):
        out = np.zeros((B, n, size))
        for r in range(4):
            np.add.at(out, (slice(None), i, cols[r]), Qc[:, r])
        return out  # (B, n, size): centroid of that child of quad i

    C0, C1, C2, C3 = dense(Q0), dense(Q1), dense(Q2), dense(Q3)
    S = np.empty((B, size, size))
    S[:, 0] = C0.mean(axis=1)
    prev = (i - 1) % n
    S[:, 1 : n + 1] = (C0 + C1 + C0[:, prev] + C3[:, prev]) * 0.25
    S[:, n + 1 :] = (C0 + C1 + C2 + C3) * 0.25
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


def ring_masks(a0: np.ndarray, b0: np.ndarray):
    """Limit and tangent masks around vertices by the local product (method 2).

    a0, b0: (B, n) current tensions (α_k) of the quads around each vertex, as in
    `_local_matrices`. Returns (limit (B, 2n+1), tangents (B, 2, 2n+1)) float64.
    """
    B, n = a0.shape
    lim0, tan0 = _stationary_vectors(n)
    a, b = a0.astype(np.float64), b0.astype(np.float64)
    mats = []
    for _ in range(PRODUCT_ROUNDS):
        a, b = update_tension(a), update_tension(b)
        mats.append(_local_matrices(a, b))
    lim = np.tile(lim0, (B, 1))
    tan = np.tile(tan0, (B, 1, 1))
    for S in reversed(mats):
        lim = np.einsum("bi,bij->bj", lim, S)
        tan = np.einsum("bki,bij->bkj", tan, S)
        # A tangent mask annihilates constants (its weights sum to 0, invariant under S since
        # S·1 = 1). Rounding breaks that slightly, and renormalising the shrinking tangent part
        # would amplify the error 1/λ-fold a round: remove the eigenvalue-1 part every round.
        tan -= tan.sum(axis=2, keepdims=True) * lim0
        tan /= np.linalg.norm(tan, axis=2, keepdims=True)
    return lim, tan


def _rings(topo: QuadTopology, alpha: np.ndarray):
    """Ordered 1-rings of interior vertices, grouped by valence.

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
    """
    v, topo, alpha = check_mesh(vertices, quads, tensions)
    if v.shape[1] != 3:
        raise ValueError("limit_points needs vertices of shape (N, 3)")
    q = topo.quads
    out = v.copy()
    normals = np.zeros_like(v)
    # Fallback normals (boundary, degenerate rings): the area-weighted quad normals at a vertex.
    qn = np.cross(v[q[:, 2]] - v[q[:, 0]], v[q[:, 3]] - v[q[:, 1]])
    ref = np.zeros_like(v)
    for c in range(4):
        for j in range(3):
            ref[:, j] += np.bincount(q[:, c], weights=qn[:, j], minlength=v.shape[0])
    for vid, E, Fc, A, Bt in _rings(topo, alpha):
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
        _boundary_limits(topo, alpha, v, bh, out)
        bv = topo.boundary_vertex
        normals[bv] = _unit(ref[bv])
    # Where the tangents are parallel or vanish (a crease, a pole of degenerate quads in a
    # non-orientable cage) fall back to the quads' own normal.
    weak = np.linalg.norm(normals, axis=1) < 1e-10
    normals[weak] = ref[weak]
    return out, _unit(normals)


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-300)


def _boundary_limits(topo, alpha, v, bh, out):
    """Curve limit masks along the boundary polygon (a corner with one quad stays fixed)."""
    q = topo.quads
    start = q.reshape(-1)[bh]
    end = topo.head[bh]
    tens = alpha[bh // 4, (bh % 4) % 2]
    # Two boundary edges at each boundary vertex: (vertex, other end, tension).
    ends = np.concatenate([start, end])
    other = np.concatenate([end, start])
    tt = np.concatenate([tens, tens])
    order = np.argsort(ends, kind="stable")
    ends, other, tt = ends[order], other[order], tt[order]
    vid = ends[0::2]
    nb0, nb1 = other[0::2], other[1::2]
    lim, _ = limit_masks(tt[0::2], tt[1::2])
    res = lim[:, :1] * v[nb0] + lim[:, 1:2] * v[vid] + lim[:, 2:] * v[nb1]
    fixed = topo.valence[vid] == 1
    res[fixed] = v[vid[fixed]]
    out[vid] = res
