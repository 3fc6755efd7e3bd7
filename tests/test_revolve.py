"""Surfaces of revolution (section 3.2): exact shapes, the separable path against the general
kernel, poles, sharp corners, orientation and the closed-form sizes."""

import numpy as np
import pytest
import shapes
from meshmatch import nearest

from revsub.kernel import limit_points, revolution_cage, revolve, subdivide_quads

RNG = np.random.default_rng(7)
LEVELS = range(7)


def signed_volume(m):
    t = m.triangulate()
    v = m.vertices
    return np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6.0


def edge_check(tris):
    """Every directed edge has exactly one opposite partner: closed and consistently oriented."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    fwd = {tuple(x) for x in e.tolist()}
    assert len(fwd) == e.shape[0], "a directed edge is used twice (inconsistent orientation)"
    assert all((b, a) in fwd for a, b in fwd), "an edge has no opposite partner (a hole)"


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("n", [4, 6, 8, 16])
def test_sphere_is_exact(level, n):
    p, t = shapes.half_circle(n, r=2.0, zc=0.5)
    for M in (4, 8, 12):
        m = revolve(p, t, M, level)
        assert shapes.distance_to_sphere(m.vertices, 2.0, 0.5).max() <= 1e-12 * 4.0
        exact_n = (m.vertices - [0, 0, 0.5]) / 2.0
        assert np.abs(m.normals - exact_n).max() < 1e-10
        assert signed_volume(m) > 0


@pytest.mark.parametrize("level", LEVELS)
def test_torus_is_exact(level):
    for n, M in ((3, 3), (6, 8), (8, 5)):
        p, t = shapes.circle(n, 3.0, 1.0)
        m = revolve(p, t, M, level, kind="closed")
        assert shapes.distance_to_torus(m.vertices, 3.0, 1.0).max() <= 1e-12 * 8.0
        rho = np.hypot(m.vertices[:, 0], m.vertices[:, 1])
        centre = m.vertices * np.stack([3.0 / rho, 3.0 / rho, 0 * rho], axis=1)
        assert np.abs(m.normals - (m.vertices - centre)).max() < 1e-10
        assert signed_volume(m) > 0


@pytest.mark.parametrize("level", LEVELS)
def test_ellipsoid_cylinder_and_cone_are_exact(level):
    p, t = shapes.half_circle(8, r=1.0, z_scale=2.5)  # affine image of the circle: an ellipse
    m = revolve(p, t, 8, level)
    assert shapes.distance_to_ellipsoid_level(m.vertices, 1.0, 2.5).max() <= 1e-12 * 5
    p, t = shapes.cylinder(1.5, 2.0)
    m = revolve(p, t, 8, level)
    assert shapes.distance_to_cylinder(m.vertices, 1.5, 2.0).max() <= 1e-12 * 2.5
    p, t = shapes.cone(1.0, 2.0)
    m = revolve(p, t, 8, level)
    assert shapes.distance_to_cone(m.vertices, 1.0, 2.0).max() <= 1e-12 * 2.3
    # the limit passes through the sharp points themselves
    zs = m.vertices[:, 2]
    assert np.any(np.all(np.abs(m.vertices - [0, 0, 2.0]) < 1e-15, axis=1))
    assert np.min(np.abs(np.hypot(m.vertices[:, 0], m.vertices[:, 1]) - 1.0) + np.abs(zs)) < 1e-15


def _cage_case(name):
    tens = lambda k: RNG.uniform(-0.9, 8.0, k)  # noqa: E731
    if name == "sphere":
        p, t = shapes.half_circle(8, 1.0)
        return p, t, 8, dict(kind="axis", poles="pi")
    if name == "vase":
        p = np.array([(0, 0), (0.8, 0), (1.3, 0.75), (0.6, 1.75), (1.0, 2.5), (0, 2.5)])
        return p, tens(5), 12, dict(kind="axis", poles="pi")
    if name == "cylinder":
        p, t = shapes.cylinder()
        return p, t, 6, dict(kind="axis", poles="pi")
    if name == "poles-interpolate":
        p = np.array([(0, 0), (1.0, 0.2), (1.2, 1.0), (0.4, 1.8), (0, 2.0)])
        return p, tens(4), 7, dict(kind="axis", poles="interpolate")
    if name == "torus":
        p, _ = shapes.circle(5, 3.0, 1.0)
        return p, tens(5), 6, dict(kind="closed")
    if name == "open":
        p = np.array([(1.0, 0), (1.4, 0.5), (0.9, 1.2), (1.3, 2.0)])
        return p, tens(3), 5, dict(kind="open")
    raise KeyError(name)


@pytest.mark.parametrize(
    "name", ["sphere", "vase", "cylinder", "poles-interpolate", "torus", "open"]
)
@pytest.mark.parametrize("limit", [False, True])
def test_separable_path_equals_general_kernel(name, limit):
    p, t, M, kw = _cage_case(name)
    V, Q, T = revolution_cage(p, t, M, **kw)
    size = np.ptp(V, axis=0).max()
    for level in range(5):
        fast = revolve(p, t, M, level, limit=limit, **kw)
        v, q, tk = subdivide_quads(V, Q, T, level)
        if limit:
            v, _ = limit_points(v, q, tk)
        # every general-kernel vertex is a vertex of the separable mesh, and vice versa
        spacing = np.linalg.norm(np.diff(fast.profile, axis=0), axis=1)
        cell = 0.25 * min(spacing[spacing > 0].min(), 2 * np.pi / (M * 2**level) * 0.5)
        idx, dist = nearest(v, fast.vertices, cell)
        assert dist.max() <= 1e-12 * size, (level, dist.max())
        assert np.unique(idx).shape[0] == fast.vertices.shape[0]


@pytest.mark.parametrize("name", ["sphere", "cylinder", "torus", "open"])
def test_stationary_ring_equals_general_kernel_with_every_tension_one(name):
    """ring_tension=1 with profile tensions 1 is Catmull–Clark (the stationary scheme) on the
    same cage: the separable path must equal the general kernel run with every tension 1."""
    p, _, M, kw = _cage_case(name)
    V, Q, T = revolution_cage(p, 1.0, M, **kw)
    size = np.ptp(V, axis=0).max()
    for level in range(4):
        fast = revolve(p, 1.0, M, level, ring_tension=1.0, **kw)
        v, q, tk = subdivide_quads(V, Q, np.ones_like(T), level)
        v, nrm = limit_points(v, q, tk)
        spacing = np.linalg.norm(np.diff(fast.vertices, axis=0), axis=1)
        cell = 0.25 * min(spacing[spacing > 0].min(), 2 * np.pi / (M * 2**level) * 0.5)
        idx, dist = nearest(v, fast.vertices, cell)
        assert dist.max() <= 1e-12 * size, (level, dist.max())
        assert np.unique(idx).shape[0] == fast.vertices.shape[0]
        if name == "cylinder":
            continue  # its creases have no normal to compare
        # the limit normals agree too (up to the orientation of the cage), off the poles and off
        # the boundary rings of an open sheet (the general kernel's normals are approximate
        # there, docs/limit-points.md)
        off = np.hypot(v[:, 0], v[:, 1]) > 1e-9 * size
        if name == "open":
            R = fast.ring.shape[0]
            off &= (idx >= R) & (idx < fast.vertices.shape[0] - R)
        dots = np.einsum("ij,ij->i", nrm[off], fast.normals[idx[off]])
        assert np.abs(np.abs(dots) - 1).max() < 1e-9


def test_default_ring_tension_is_the_circle():
    p, t, M, kw = _cage_case("vase")
    a = revolve(p, t, M, 3, **kw)
    b = revolve(p, t, M, 3, ring_tension=np.cos(2 * np.pi / M), **kw)
    assert np.abs(a.vertices - b.vertices).max() <= 1e-15 * np.abs(a.vertices).max()
    assert np.abs(a.normals - b.normals).max() < 1e-14


@pytest.mark.parametrize("profile", ["sphere", "vase", "cylinder", "poles-interpolate"])
def test_axis_solid_is_closed_oriented_with_single_poles(profile):
    p, t, M, kw = _cage_case(profile)
    for level in range(5):
        for reverse in (False, True):
            pp = p[::-1] if reverse else p
            tt = t[::-1] if np.ndim(t) else t
            m = revolve(pp, tt, M, level, **kw)
            tris = m.triangulate()
            edge_check(tris)
            V, F = m.vertices.shape[0], tris.shape[0]
            E = 3 * F // 2
            assert V - E + F == 2  # a sphere
            poles = np.flatnonzero((m.vertices[:, 0] == 0) & (m.vertices[:, 1] == 0))
            assert poles.shape[0] == 2
            assert signed_volume(m) > 0  # outward, whichever way the profile runs
            used = np.bincount(tris.ravel(), minlength=V)
            assert used.min() > 0


def test_listing_direction_gives_the_same_solid():
    p, t, M, kw = _cage_case("vase")
    a = revolve(p, t, M, 4, **kw)
    b = revolve(p[::-1], t[::-1], M, 4, **kw)
    assert signed_volume(a) == pytest.approx(signed_volume(b), rel=1e-13)
    idx, dist = nearest(a.vertices, b.vertices, 1e-4)
    assert dist.max() < 1e-12
    assert np.abs(a.normals - b.normals[idx]).max() < 1e-9
    c = revolve(*shapes.circle(6, 3.0, 1.0), 8, 3, kind="closed")
    pc, tc = shapes.circle(6, 3.0, 1.0)
    d = revolve(pc[::-1], tc, 8, 3, kind="closed")
    assert signed_volume(c) == pytest.approx(signed_volume(d), rel=1e-13) and signed_volume(d) > 0


@pytest.mark.parametrize("level", range(6))
def test_closed_form_sizes(level):
    L = 2**level
    cases = [
        (
            *_cage_case("vase")[:3],
            dict(kind="axis"),
            lambda n, R: (R * ((n - 1) * L - 1) + 2, 2 * R * ((n - 1) * L - 1)),
        ),
        (*_cage_case("torus")[:3], dict(kind="closed"), lambda n, R: (R * n * L, 2 * R * n * L)),
        (
            *_cage_case("open")[:3],
            dict(kind="open"),
            lambda n, R: (R * ((n - 1) * L + 1), 2 * R * (n - 1) * L),
        ),
    ]
    for p, t, M, kw, formula in cases:
        m = revolve(p, t, M, level, **kw)
        R = M * L
        nv, nt = formula(p.shape[0], R)
        assert m.vertices.shape[0] == nv
        assert m.triangulate().shape[0] == nt


def test_torus_and_open_surface_topology():
    p, t, M, kw = _cage_case("torus")
    m = revolve(p, t, M, 3, **kw)
    tris = m.triangulate()
    edge_check(tris)
    assert m.vertices.shape[0] - 3 * tris.shape[0] // 2 + tris.shape[0] == 0  # genus 1
    p, t, M, kw = _cage_case("open")
    m = revolve(p, t, M, 3, **kw)
    tris = m.triangulate()
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert np.sum(counts == 1) == 2 * M * 8  # two boundary rings of M·2^K edges


@pytest.mark.parametrize("limit", [True, False])
def test_sharp_corners_weld_and_leave_no_zero_area_triangles(limit):
    p, t = shapes.cylinder()
    for level in range(6):
        m = revolve(p, t, 8, level, limit=limit)
        tris = m.triangulate()
        edge_check(tris)
        v = m.vertices
        area = 0.5 * np.linalg.norm(
            np.cross(v[tris[:, 1]] - v[tris[:, 0]], v[tris[:, 2]] - v[tris[:, 0]]), axis=1
        )
        assert area.min() > 0
        # no two vertices coincide
        idx, _ = nearest(v, v, 1e-9)
        assert np.all(idx == np.arange(v.shape[0]))
    # with limit off the triple point's three coincident rings became one
    on, off = revolve(p, t, 8, 3, limit=True), revolve(p, t, 8, 3, limit=False)
    assert off.vertices.shape[0] == on.vertices.shape[0] - 2 * 2 * 64


def test_polyhedral_convergence_of_volume():
    p, t = shapes.half_circle(8, 1.0)
    errs = [abs(signed_volume(revolve(p, t, 8, k)) / (4 / 3 * np.pi) - 1) for k in range(2, 7)]
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - 2.0) < 0.05)  # second order in the edge length


def test_bad_arguments():
    p, t = shapes.half_circle(8)
    with pytest.raises(ValueError, match="even"):
        revolve(p, t, 7, 2)
    with pytest.raises(ValueError, match=">= 3"):
        revolve(p, t, 2, 2, poles="interpolate")
    with pytest.raises(ValueError, match="axis"):
        revolve(p + np.array([0.1, 0.0]), t, 8, 2)
    with pytest.raises(ValueError, match="kind"):
        revolve(p, t, 8, 2, kind="spiral")


def test_open_surface_orientation_does_not_depend_on_its_height():
    base = np.array([(1.0, 0.0), (1.5, 0.5), (2.0, 1.0)])
    signs = {
        revolve(base + np.array([0.0, dz]), 1.0, 8, 2, kind="open").outward_sign
        for dz in (-7, 0, 5, 100)
    }
    assert len(signs) == 1
    flipped = {
        revolve(base[::-1] + np.array([0.0, dz]), 1.0, 8, 2, kind="open").outward_sign
        for dz in (-7, 0, 5)
    }
    assert flipped == {-next(iter(signs))}


def test_welded_sharp_rim_takes_the_bisector_normal():
    p, t = shapes.cylinder(1.0, 2.0)
    m = revolve(p, t, 8, 3, limit=False)
    rims = np.isclose(m.profile[:, 0], 1.0) & (
        np.isclose(m.profile[:, 1], 0.0) | np.isclose(m.profile[:, 1], 2.0)
    )
    assert rims.sum() == 2
    np.testing.assert_allclose(np.abs(m.profile_normals[rims]), np.sqrt(0.5), atol=1e-12)


def test_profiles_the_kernel_refuses():
    with pytest.raises(ValueError, match="x >= 0"):
        revolve(np.array([(0.0, 0), (-1, 0), (-1, 1), (0, 1)]), 1.0, 8, 1)
    with pytest.raises(ValueError, match="touches the axis"):
        revolve(np.array([(0.0, 0), (1, 0), (0, 0.5), (1, 1), (0, 1)]), 1.0, 8, 1)
    with pytest.raises(ValueError, match="touches the axis"):
        revolve(np.array([(1.0, 0), (0, 0.5), (1, 1)]), 1.0, 8, 1, kind="closed")
    p, t = shapes.half_circle(8)
    with pytest.raises(ValueError, match="at least 6"):
        revolution_cage(p, t, 4)
    with pytest.raises(ValueError, match="even"):
        revolution_cage(p, t, 7)
    with pytest.raises(ValueError, match=">= 3"):
        revolution_cage(p, t, 2, poles="interpolate")
    with pytest.raises(ValueError, match="whole number"):
        revolve(p, t, 8.5, 1)
    with pytest.raises(ValueError, match="whole number"):
        revolve(p, t, 8, 1.5)
    # whole floats are whole numbers everywhere
    assert revolve(p, t, 8.0, 2.0).vertices.shape == revolve(p, t, 8, 2).vertices.shape
    assert revolve(p, t, 4, 3).vertices.shape[0] == 4 * 8 * (4 * 8 - 1) + 2  # M = 4 works here


@pytest.mark.parametrize("name", ["cone", "ellipsoid", "sphere", "torus"])
def test_exact_shapes_through_the_general_kernel_at_level_5(name):
    if name == "cone":
        p, t = shapes.cone()
        kw, dist = dict(kind="axis"), lambda v: shapes.distance_to_cone(v, 1.0, 2.0)
    elif name == "ellipsoid":
        p, t = shapes.half_circle(8, 1.0, z_scale=2.5)
        kw, dist = dict(kind="axis"), lambda v: shapes.distance_to_ellipsoid_level(v, 1.0, 2.5)
    elif name == "sphere":
        p, t = shapes.half_circle(8, 1.0)
        kw, dist = dict(kind="axis"), lambda v: shapes.distance_to_sphere(v, 1.0)
    else:
        p, t = shapes.circle(6, 3.0, 1.0)
        kw, dist = dict(kind="closed"), lambda v: shapes.distance_to_torus(v, 3.0, 1.0)
    V, Q, T = revolution_cage(p, t, 8, **kw)
    v, q, tk = subdivide_quads(V, Q, T, 5)
    lp, _ = limit_points(v, q, tk)
    assert dist(lp).max() <= 1e-12
    fast = revolve(p, t, 8, 5, **kw)
    assert dist(fast.vertices).max() <= 1e-12


def layout_mesh(R, nb, closed, first, last, sign, vertices=None):
    """A `RevolvedMesh` of R ring points and nb body rows (positions random unless given)."""
    from revsub.kernel.revolve import RevolvedMesh

    N = int(first) + nb * R + int(last)
    v = RNG.normal(size=(N, 3)) if vertices is None else vertices
    T = nb + int(first) + int(last)
    phi = 2 * np.pi * np.arange(R) / max(R, 1)
    ring = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    return RevolvedMesh(v, np.zeros((T, 2)), np.zeros((T, 2)), ring, closed, first, last, sign)


def test_edge_counts_from_the_layout_match_an_edge_sort():
    from revsub.solid import edge_report

    proven = 0
    for R in range(1, 7):
        for nb in range(1, 6):
            for closed in (True, False):
                for first, last in ([(False, False)] if closed else
                                    [(False, False), (True, False), (False, True), (True, True)]):
                    for sign in (1.0, -1.0):
                        m = layout_mesh(R, nb, closed, first, last, sign)
                        counts = m.edge_counts()
                        poles = int(first) + int(last)
                        expect_none = R < 3 or (nb < 3 if closed else nb == 1 and poles < 2)
                        assert (counts is None) == expect_none, (R, nb, closed, first, last)
                        if counts is None:
                            continue
                        t = m.triangulate()
                        assert not t.flags.writeable  # the checks vouch for it unread
                        assert counts == edge_report(np.array(t), m.vertices.shape[0])
                        if closed or poles == 2:
                            edge_check(np.array(t))
                        proven += 1
    assert proven == 4 * (3 * 2 + 5 * 2 + 4 * 3 * 2)  # R = 3..6: closed, one pole, others


def test_corner_grid_holds_the_corners_of_every_triangle():
    for closed, first, last in ((True, False, False), (False, True, True), (False, False, True)):
        for sign in (1.0, -1.0):
            m = layout_mesh(5, 4, closed, first, last, sign)
            G, t, v = m.corner_grid, m.triangulate(), m.vertices
            n_rows, R = G.shape[1] - 1, G.shape[2] - 1
            P = t.shape[0] - 2 * n_rows * R
            for k, corners in enumerate(m.quad_triangle_corners):
                rows = t[P + k * n_rows * R : P + (k + 1) * n_rows * R].reshape(n_rows, R, 3)
                for j, (dr, dc) in enumerate(corners):
                    got = G[:, dr : dr + n_rows, dc : dc + R].transpose(1, 2, 0)
                    assert np.array_equal(got, v[rows[..., j]])
