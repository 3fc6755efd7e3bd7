"""The fast quad kernel against the slow literal reference in `reference_scheme.py`.

Meshes: closed meshes with extraordinary vertices of valence 3, 5, 6 (and 7, 8), a non-orientable
closed mesh (Klein bottle), inconsistently oriented meshes, and meshes with boundary (grid patch,
L-shaped patch, open tube, Möbius strip, sphere with holes). Random tensions in [-1, 10].
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from reference_scheme import reference_subdivide

from revsub.kernel.quads import subdivide_quads

TOL = 1e-12
TENSION_TOL = 1e-15


# ---------------------------------------------------------------------------------------------
# Mesh construction
# ---------------------------------------------------------------------------------------------


def cube():
    v = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float) - 0.5
    q = np.array(
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    )
    return v, q


def triangles_to_quads(v, tris):
    """Split every triangle (a, b, c) into 3 quads around its centroid, through edge midpoints."""
    v = [np.asarray(p, dtype=float) for p in v]
    mid = {}

    def m(a, b):
        key = (min(a, b), max(a, b))
        if key not in mid:
            mid[key] = len(v)
            v.append((v[a] + v[b]) / 2)
        return mid[key]

    quads = []
    for a, b, c in tris:
        t = len(v)
        v.append((v[a] + v[b] + v[c]) / 3)
        mab, mbc, mca = m(a, b), m(b, c), m(c, a)
        quads += [(a, mab, t, mca), (b, mbc, t, mab), (c, mca, t, mbc)]
    return np.array(v), np.array(quads, dtype=np.int64)


def octahedron_tris():
    v = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
    t = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    return np.array(v, dtype=float), t


def icosahedron_tris():
    g = (1 + 5**0.5) / 2
    v = [
        [-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0],
        [0, -1, g], [0, 1, g], [0, -1, -g], [0, 1, -g],
        [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1],
    ]  # fmt: skip
    t = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
        (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
        (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
        (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]  # fmt: skip
    return np.array(v, dtype=float) / np.linalg.norm([1, g]), t


def bipyramid_tris(n):
    """Apexes 0 (top) and 1 (bottom) of valence n, equator vertices 2 … n+1."""
    ang = 2 * np.pi * np.arange(n) / n
    v = [[0, 0, 1], [0, 0, -1]] + [[np.cos(a), np.sin(a), 0] for a in ang]
    t = []
    for i in range(n):
        a, b = 2 + i, 2 + (i + 1) % n
        t += [(0, a, b), (1, b, a)]
    return np.array(v, dtype=float), t


def torus_tris(m, n):
    """A regular triangulation of the torus: every vertex has valence 6."""

    def idx(i, j):
        return (i % m) * n + (j % n)

    v = []
    for i in range(m):
        for j in range(n):
            u, w = 2 * np.pi * i / m, 2 * np.pi * j / n
            r = 1 + 0.4 * np.cos(w)
            v.append([r * np.cos(u), r * np.sin(u), 0.4 * np.sin(w)])
    t = []
    for i in range(m):
        for j in range(n):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            t += [(a, b, c), (a, c, d)]
    return np.array(v, dtype=float) / 1.4, t


def grid_quads(m, n, wrap_i=False, twist_j=False, wrap_j=False):
    """Quads of an m × n cell grid on vertices (i, j).

    wrap_i: periodic in i (a tube). wrap_j / twist_j: periodic in j, plain or with i ↦ −i
    (Klein bottle when wrap_i as well, Möbius strip when not).
    """
    ni = m if wrap_i else m + 1
    nj = n if (wrap_j or twist_j) else n + 1

    def idx(i, j):
        if j == nj and twist_j:
            i, j = (-i) % m if wrap_i else m - i, 0
        elif j == nj and wrap_j:
            j = 0
        if wrap_i:
            i %= m
        return i * nj + j

    q = [
        (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1))
        for i in range(m)
        for j in range(n)
    ]
    return ni * nj, np.array(q, dtype=np.int64)


def grid_positions(ni, nj):
    return np.array([[i / ni, j / nj, 0.0] for i in range(ni) for j in range(nj)])


def compact(v, q):
    """Drop unused vertices and renumber."""
    used = np.unique(q)
    new = -np.ones(len(v), dtype=np.int64)
    new[used] = np.arange(len(used))
    return v[used], new[q]


def perturb(v, rng, amount=0.1):
    return v + amount * rng.uniform(-1, 1, v.shape)


def random_tensions(rng, n_faces):
    t = rng.uniform(-1, 10, (n_faces, 2))
    t[rng.random((n_faces, 2)) < 0.1] = -1.0  # the extreme tension exactly
    t[rng.random((n_faces, 2)) < 0.1] = 1.0
    return t


def flip_some(q, t, rng):
    """Re-describe some quads: reversed (q0, q3, q2, q1) or rotated (q1, q2, q3, q0).

    Both swap the two directions, so the tension columns swap: the same mesh, differently
    oriented (the result is inconsistently oriented).
    """
    q, t = q.copy(), t.copy()
    for f in range(len(q)):
        r = rng.random()
        if r < 0.3:
            q[f] = q[f][[0, 3, 2, 1]]
            t[f] = t[f][::-1]
        elif r < 0.5:
            q[f] = q[f][[1, 2, 3, 0]]
            t[f] = t[f][::-1]
        elif r < 0.6:
            q[f] = q[f][[2, 3, 0, 1]]  # rotation by two corners: directions kept
    return q, t


def valences(q, n):
    return np.bincount(q.reshape(-1), minlength=n)


def closed_meshes():
    """(name, vertices, quads) of closed meshes."""
    out = [("cube", *cube())]
    v, q = cube()
    _, q1, _ = reference_subdivide(v, q, np.ones((6, 2)), 1)  # topology of a subdivided cube
    out.append(("subdivided cube", np.random.default_rng(7).uniform(-0.5, 0.5, (26, 3)), q1))
    out.append(("octahedron split", *triangles_to_quads(*octahedron_tris())))
    out.append(("icosahedron split", *triangles_to_quads(*icosahedron_tris())))
    out.append(("hexagonal bipyramid split", *triangles_to_quads(*bipyramid_tris(6))))
    out.append(("triangulated torus split", *triangles_to_quads(*torus_tris(3, 4))))
    n, q = grid_quads(4, 3, wrap_i=True, twist_j=True)
    out.append(("klein bottle", np.random.default_rng(8).uniform(-0.5, 0.5, (n, 3)), q))
    return out


def open_meshes():
    """(name, vertices, quads) of meshes with boundary."""
    out = []
    n, q = grid_quads(4, 3)
    out.append(("grid patch", grid_positions(5, 4), q))
    n, q = grid_quads(4, 4)
    keep = [f for f in range(len(q)) if not (f // 4 >= 2 and f % 4 >= 2)]  # L-shaped
    out.append(("L-shaped patch", *compact(grid_positions(5, 5), q[keep])))
    n, q = grid_quads(5, 3, wrap_i=True)
    ang = 2 * np.pi * np.arange(5) / 5
    tube = np.array([[np.cos(a) / 2, np.sin(a) / 2, j / 3] for a in ang for j in range(4)])
    out.append(("open tube", tube, q))
    n, q = grid_quads(5, 3, twist_j=True)
    out.append(("moebius strip", np.random.default_rng(9).uniform(-0.5, 0.5, (n, 3)), q))
    v, q = triangles_to_quads(*icosahedron_tris())
    holes = (0, 3)  # two original vertices far apart: remove their stars
    keep = [f for f in range(len(q)) if not any(h in q[f] for h in holes)]
    out.append(("icosahedron with holes", *compact(v, q[keep])))
    return out


# ---------------------------------------------------------------------------------------------
# Comparison
# ---------------------------------------------------------------------------------------------


def match_vertices(fast_v, ref_v):
    """For each fast vertex the index of the nearest reference vertex, and that distance."""
    idx = np.empty(len(fast_v), dtype=np.int64)
    dist = np.empty(len(fast_v))
    for start in range(0, len(fast_v), 256):
        block = fast_v[start : start + 256]
        d2 = ((block[:, None, :] - ref_v[None, :, :]) ** 2).sum(axis=2)
        j = d2.argmin(axis=1)
        idx[start : start + 256] = j
        dist[start : start + 256] = np.sqrt(d2[np.arange(len(block)), j])
    return idx, dist


def assert_same_mesh(fast, ref):
    """Same vertices (by position, 1e-12), same quads (matched), same tensions (1e-15)."""
    fv, fq, ft = fast
    rv, rq, rt = ref
    assert fv.shape == rv.shape
    assert fq.shape == rq.shape
    assert ft.shape == rt.shape
    idx, dist = match_vertices(fv, rv)
    assert dist.max() <= TOL, f"vertex {dist.argmax()} is {dist.max():.3g} from the reference"
    assert len(np.unique(idx)) == len(idx), "two fast vertices match the same reference vertex"
    mq = idx[fq]  # fast quads in reference vertex ids
    assert {frozenset(x) for x in mq.tolist()} == {frozenset(x) for x in rq.tolist()}
    # Stronger: the same corner order (the parent's orientation and directions are kept), so the
    # two tension columns can be compared column by column.
    ref_index = {tuple(x): f for f, x in enumerate(rq.tolist())}
    for f, x in enumerate(mq.tolist()):
        g = ref_index.get(tuple(x))
        assert g is not None, f"quad {f} {x} has another corner order in the reference"
        assert np.all(np.abs(ft[f] - rt[g]) <= TENSION_TOL), (f, ft[f], rt[g])


def seed(*key):
    """A reproducible seed per test case (hash() of a str changes between runs)."""
    return zlib.crc32(repr(key).encode())


def run_both(v, q, t, levels):
    fast = subdivide_quads(v, q, t, levels)
    ref = reference_subdivide(v, q, t, levels)
    return fast, ref


# ---------------------------------------------------------------------------------------------
# Tests
# ---------------------------------------------------------------------------------------------


def test_meshes_have_the_valences_they_claim():
    found = {name: set(valences(q, len(v)).tolist()) for name, v, q in closed_meshes()}
    assert found["cube"] == {3}
    assert found["subdivided cube"] == {3, 4}
    assert found["octahedron split"] == {3, 4}
    assert found["icosahedron split"] == {3, 4, 5}
    assert found["hexagonal bipyramid split"] == {3, 4, 6}
    assert found["triangulated torus split"] == {3, 4, 6}
    assert found["klein bottle"] == {4}
    for _, v, q in closed_meshes():
        subdivide_quads(v, q, np.ones((len(q), 2)), 0)  # valid manifold meshes (raises if not)
        assert (np.asarray(sorted(np.unique(q))) == np.arange(len(v))).all()
    # The Klein bottle cannot be oriented: some shared edge is run the same way by both quads.
    _, _, q = closed_meshes()[-1]
    half = {}
    for f in q.tolist():
        for s in range(4):
            half.setdefault((f[s], f[(s + 1) % 4]), 0)
            half[(f[s], f[(s + 1) % 4])] += 1
    assert max(half.values()) == 2


CLOSED = closed_meshes()
OPEN = open_meshes()


@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("mesh", CLOSED, ids=[m[0] for m in CLOSED])
def test_closed_meshes_match_reference(mesh, levels):
    name, v, q = mesh
    rng = np.random.default_rng(seed(*(name, levels)))
    v = perturb(v, rng)
    t = random_tensions(rng, len(q))
    fast, ref = run_both(v, q, t, levels)
    assert_same_mesh(fast, ref)


@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("mesh", OPEN, ids=[m[0] for m in OPEN])
def test_meshes_with_boundary_match_reference(mesh, levels):
    name, v, q = mesh
    rng = np.random.default_rng(seed(*(name, levels, "open")))
    v = perturb(v, rng, 0.05)
    t = random_tensions(rng, len(q))
    fast, ref = run_both(v, q, t, levels)
    assert_same_mesh(fast, ref)


@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("mesh", CLOSED + OPEN, ids=[m[0] for m in CLOSED + OPEN])
def test_inconsistently_oriented_meshes_match_reference(mesh, levels):
    name, v, q = mesh
    rng = np.random.default_rng(seed(*(name, levels, "flip")))
    v = perturb(v, rng)
    t = random_tensions(rng, len(q))
    q2, t2 = flip_some(q, t, rng)
    assert not np.array_equal(q2, q)
    fast, ref = run_both(v, q2, t2, levels)
    assert_same_mesh(fast, ref)
    # The scheme does not depend on the orientation: the same vertex set as for the original
    # description (quads and tensions are described differently, so compare positions only).
    fast_orig = subdivide_quads(v, q, t, levels)
    _, dist = match_vertices(fast[0], fast_orig[0])
    assert fast[0].shape == fast_orig[0].shape
    assert dist.max() <= TOL


def curve_subdivide(p, tensions, levels, closed):
    """The curve scheme of section 2.2 (eq. 13), with the interpolating end rule if not closed.

    p: values at the polygon's vertices; tensions: one per segment (len(p) if closed, else
    len(p) - 1). Each round: tensions by eq. (8), then vertex i → p[i-1]/(4+4a) +
    (1 − 1/(4+4a) − 1/(4+4b)) p[i] + p[i+1]/(4+4b) (a, b its two segments), segment midpoints;
    the end points of an open polygon stay.
    """
    p, tensions = list(p), list(tensions)
    for _ in range(levels):
        tensions = [np.sqrt((1 + a) / 2) for a in tensions]
        n = len(p)
        new = []
        for i in range(n):
            if not closed and i in (0, n - 1):
                new.append(p[i])
            else:
                a, b = tensions[i - 1], tensions[i % len(tensions)]
                wa, wb = 1 / (4 + 4 * a), 1 / (4 + 4 * b)
                new.append(wa * p[i - 1] + (1 - wa - wb) * p[i] + wb * p[(i + 1) % n])
            if closed or i < n - 1:
                new.append((p[i] + p[(i + 1) % n]) / 2)
        p = new
        tensions = [a for a in tensions for _ in (0, 1)]
    return np.array(p)


@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize(
    ("m", "n", "wrap_i", "wrap_j"), [(4, 5, True, True), (3, 4, False, False), (5, 3, True, False)]
)
def test_tensor_product_grids_are_products_of_curve_schemes(m, n, wrap_i, wrap_j, levels):
    """On a grid, tensions t0[i] (direction 0) and t1[j] (direction 1) and positions
    (f[i], g[j], f[i] g[j]), the scheme is the tensor product of two curve schemes (eq. 13 and,
    on a boundary, the end rule): every output vertex is (F[I], G[J], F[I] G[J]) with F and G the
    subdivided f and g. An independent check of the reference and the kernel."""
    rng = np.random.default_rng(seed(m, n, wrap_i, wrap_j, levels))
    ni, nj = (m if wrap_i else m + 1), (n if wrap_j else n + 1)
    _, q = grid_quads(m, n, wrap_i=wrap_i, wrap_j=wrap_j)
    f = np.sort(rng.uniform(-0.5, 0.5, ni))
    g = np.sort(rng.uniform(-0.5, 0.5, nj))
    t0, t1 = rng.uniform(-1, 10, m), rng.uniform(-1, 10, n)
    v = np.array([[f[i], g[j], f[i] * g[j]] for i in range(ni) for j in range(nj)])
    t = np.array([[t0[i], t1[j]] for i in range(m) for j in range(n)])
    F = curve_subdivide(f, t0, levels, wrap_i)
    G = curve_subdivide(g, t1, levels, wrap_j)
    expected = np.array([[a, b, a * b] for a in F for b in G])
    for got, _, _ in run_both(v, q, t, levels):
        assert got.shape == expected.shape
        _, dist = match_vertices(got, expected)
        assert dist.max() <= TOL
        _, dist = match_vertices(expected, got)
        assert dist.max() <= TOL


@pytest.mark.parametrize("d", [1, 2, 5])
def test_other_dimensions_match_reference(d):
    rng = np.random.default_rng(d)
    v, q = triangles_to_quads(*bipyramid_tris(5))
    v = rng.uniform(-0.5, 0.5, (len(v), d))
    t = random_tensions(rng, len(q))
    assert_same_mesh(*run_both(v, q, t, 2))


@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("mesh", CLOSED[:3] + OPEN, ids=[m[0] for m in CLOSED[:3] + OPEN])
def test_input_vertices_come_first(mesh, levels):
    """The first N output vertices are the N input vertices' new positions, in input order."""
    name, v, q = mesh
    rng = np.random.default_rng(seed(*(name, levels, "prefix")))
    v = perturb(v, rng)
    t = random_tensions(rng, len(q))
    (fv, _, _), (rv, _, _) = run_both(v, q, t, levels)
    n = len(v)
    assert np.abs(fv[:n] - rv[:n]).max() <= TOL


@pytest.mark.parametrize("mesh", CLOSED + OPEN, ids=[m[0] for m in CLOSED + OPEN])
def test_level_one_ordering(mesh):
    """Level 1: vertices, edges (sorted), faces; child (a, b) of quad f is quad 4 f + 2 a + b.

    The reference uses the same vertex order at one level, so the arrays compare directly.
    """
    name, v, q = mesh
    rng = np.random.default_rng(seed(*(name, "order")))
    v = perturb(v, rng)
    t = random_tensions(rng, len(q))
    (fv, fq, ft), (rv, rq, rt) = run_both(v, q, t, 1)
    assert np.abs(fv - rv).max() <= TOL
    # Reference child 4 f + c contains corner c of f; corner c sits at (a, b) = (0,0), (1,0),
    # (1,1), (0,1); the kernel numbers child (a, b) as 4 f + 2 a + b.
    c_to_ab = [0, 2, 3, 1]
    perm = np.array([4 * f + c_to_ab[c] for f in range(len(q)) for c in range(4)])
    assert np.array_equal(fq[perm], rq)
    assert np.abs(ft[perm] - rt).max() <= TENSION_TOL


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8])
def test_unit_tension_mask_at_extraordinary_vertex(n):
    """α = 1: the new centre is 9/16 centre + 3/(8n) per edge neighbour + 1/(16n) per face one."""
    v, q = triangles_to_quads(*bipyramid_tris(n))
    t = np.ones((len(q), 2))
    apex = 0
    assert valences(q, len(v))[apex] == n
    edge_nbrs, face_nbrs = set(), set()
    for f in q.tolist():
        if apex in f:
            k = f.index(apex)
            edge_nbrs |= {f[(k + 1) % 4], f[(k + 3) % 4]}
            face_nbrs.add(f[(k + 2) % 4])
    assert len(edge_nbrs) == n and len(face_nbrs) == n and not edge_nbrs & face_nbrs

    def weight(source):
        x = np.zeros((len(v), 1))
        x[source, 0] = 1.0
        return subdivide_quads(x, q, t, 1)[0][apex, 0]

    assert abs(weight(apex) - 9 / 16) <= 1e-15
    for e in sorted(edge_nbrs):
        assert abs(weight(e) - 3 / (8 * n)) <= 1e-15, e
    for f in sorted(face_nbrs):
        assert abs(weight(f) - 1 / (16 * n)) <= 1e-15, f
    for other in sorted(set(range(len(v))) - edge_nbrs - face_nbrs - {apex}):
        assert weight(other) == 0.0
    # The reference agrees with the same mask (a check of the reference itself).
    x = np.zeros((len(v), 1))
    x[apex, 0] = 1.0
    assert abs(reference_subdivide(x, q, t, 1)[0][apex, 0] - 9 / 16) <= 1e-15


def test_comparison_detects_errors():
    """The harness is not vacuous: small wrong changes to a correct result are caught."""
    rng = np.random.default_rng(0)
    v, q = triangles_to_quads(*icosahedron_tris())
    v = perturb(v, rng)
    t = random_tensions(rng, len(q))
    fast, ref = run_both(v, q, t, 2)
    assert_same_mesh(fast, ref)
    fv, fq, ft = fast

    bad_v = fv.copy()
    bad_v[17, 1] += 1e-10
    with pytest.raises(AssertionError):
        assert_same_mesh((bad_v, fq, ft), ref)

    bad_t = ft.copy()
    bad_t[5] = bad_t[5][::-1]
    with pytest.raises(AssertionError):
        assert_same_mesh((fv, fq, bad_t), ref)

    bad_q = fq.copy()
    bad_q[3] = bad_q[3][[1, 2, 3, 0]]  # same vertex set, other directions
    with pytest.raises(AssertionError):
        assert_same_mesh((fv, bad_q, ft), ref)

    # Swapping the two tension columns of the input changes the surface: direction mix-ups in
    # either implementation would be seen.
    swapped = reference_subdivide(v, q, t[:, ::-1], 2)
    with pytest.raises(AssertionError):
        assert_same_mesh(fast, swapped)
    # So does forgetting the boundary rule's tensions on an open mesh.
    _, vo, qo = OPEN[0]
    to = random_tensions(rng, len(qo))
    to2 = to.copy()
    to2[0] = to2[0] + 1.0
    with pytest.raises(AssertionError):
        assert_same_mesh(subdivide_quads(vo, qo, to, 1), reference_subdivide(vo, qo, to2, 1))
