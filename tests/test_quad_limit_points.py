"""Limit points and normals of general quad meshes (revsub.kernel.limit)."""

import numpy as np
import pytest
import shapes
from test_quads_reference import closed_meshes, open_meshes, perturb

from revsub.kernel import (
    QuadTopology,
    limit_points,
    limit_weight,
    revolution_cage,
    ring_masks,
    subdivide_quads,
)

RNG = np.random.default_rng(11)
MESHES = closed_meshes() + open_meshes()


@pytest.mark.parametrize("mesh", MESHES, ids=[m[0] for m in MESHES])
@pytest.mark.parametrize("uniform", [True, False])
def test_limit_projection_is_level_invariant(mesh, uniform):
    _, v, q = mesh
    v = perturb(np.asarray(v, float), np.random.default_rng(1))
    t = np.full((q.shape[0], 2), 0.4) if uniform else RNG.uniform(-1, 10, (q.shape[0], 2))
    for k in (0, 1):
        vk, qk, tk = subdivide_quads(v, q, t, k)
        v2, q2, t2 = subdivide_quads(vk, qk, tk, 2)  # its first rows are the level-k vertices
        l1, n1 = limit_points(vk, qk, tk)
        l2, n2 = limit_points(v2, q2, t2)
        size = np.ptp(v, axis=0).max()
        assert np.abs(l2[: vk.shape[0]] - l1).max() <= 1e-10 * size
        # normals of interior vertices too (boundary normals are approximate by design)
        interior = ~QuadTopology.build(qk, vk.shape[0]).boundary_vertex
        assert np.abs(n2[: vk.shape[0]][interior] - n1[interior]).max() < 1e-8


def test_torus_cage_limit_points_and_normals_are_exact():
    p, t = shapes.circle(6, 3.0, 1.0)
    V, Q, T = revolution_cage(p, t, 8, kind="closed")
    for k in range(5):
        v, q, tk = subdivide_quads(V, Q, T, k)
        lp, nr = limit_points(v, q, tk)
        assert shapes.distance_to_torus(lp, 3.0, 1.0).max() < 1e-14 * 8
        rho = np.hypot(lp[:, 0], lp[:, 1])
        exact = lp - lp * np.stack([3 / rho, 3 / rho, 0 * rho], axis=1)
        assert np.abs(np.einsum("ij,ij->i", nr, exact) - 1).max() < 1e-12  # outward, exact


def test_ring_product_reduces_to_the_tensor_product_closed_form():
    for alpha in (-1.0, 0.0, 0.3, 1.0, 4.0, 100.0):
        lm, _ = ring_masks(np.full((1, 4), alpha), np.full((1, 4), alpha))
        w = limit_weight(alpha)
        assert lm[0, 0] == pytest.approx((1 - 2 * w) ** 2, abs=1e-15)
        np.testing.assert_allclose(lm[0, 1:5], w * (1 - 2 * w), atol=1e-15)
        np.testing.assert_allclose(lm[0, 5:], w * w, atol=1e-15)


@pytest.mark.parametrize("n", range(3, 9))
def test_stationary_limit_masks_sum_to_one_and_are_symmetric(n):
    lm, tm = ring_masks(np.ones((1, n)), np.ones((1, n)))
    assert lm.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.ptp(lm[0, 1 : n + 1]) < 1e-14 and np.ptp(lm[0, n + 1 :]) < 1e-14
    assert np.abs(tm.sum(axis=2)).max() < 1e-12  # tangents annihilate constants
    # a planar ring gives a normal perpendicular to the plane
    ang = 2 * np.pi * np.arange(n) / n
    ring = np.concatenate(
        [
            [[0, 0, 0]],
            np.c_[np.cos(ang), np.sin(ang), 0 * ang],
            np.c_[1.4 * np.cos(ang + np.pi / n), 1.4 * np.sin(ang + np.pi / n), 0 * ang],
        ]
    )
    t1, t2 = tm[0] @ ring
    normal = np.cross(t1, t2)
    assert abs(normal[2]) / np.linalg.norm(normal) == pytest.approx(1.0, abs=1e-12)


def test_extraordinary_limit_matches_deep_subdivision():
    # valence 3 (cube corners) with random tensions: control points converge to the projected ones
    from test_quads_reference import cube

    v, q = cube()
    v = perturb(np.asarray(v, float), np.random.default_rng(4))
    t = RNG.uniform(-0.5, 5, (6, 2))
    lp, _ = limit_points(v, q, t)
    err = []
    for k in (4, 6):
        vk, _, _ = subdivide_quads(v, q, t, k)
        err.append(np.abs(vk[:8] - lp).max())
    assert err[1] < err[0] / 8  # converging to our limit (rate λ² ≥ … between 1/4 and 1/16)
    assert err[1] < 1e-3


@pytest.mark.parametrize("mesh", MESHES, ids=[m[0] for m in MESHES])
def test_mesh_scheme_is_affine_invariant_and_keeps_planes(mesh):
    _, v, q = mesh
    v = perturb(np.asarray(v, float), np.random.default_rng(2))
    t = RNG.uniform(-1, 10, (q.shape[0], 2))
    A = RNG.normal(size=(3, 3))
    b = RNG.normal(size=3)
    v1, _, t1 = subdivide_quads(v @ A.T + b, q, t, 2)
    v2, q2, _ = subdivide_quads(v, q, t, 2)
    np.testing.assert_allclose(v1, v2 @ A.T + b, atol=1e-12)
    l1, _ = limit_points(v1, q2, t1)
    l2, _ = limit_points(v2, q2, t1)
    np.testing.assert_allclose(l1, l2 @ A.T + b, atol=1e-12)
    # linear precision: a planar mesh stays in its plane, with normals along the plane's normal
    flat = v.copy()
    flat[:, 2] = 0.3 * flat[:, 0] - 0.2 * flat[:, 1] + 1.0
    vf, qf, tf = subdivide_quads(flat, q, t, 2)
    lf, nf = limit_points(vf, qf, tf)
    for pts in (vf, lf):
        assert np.abs(pts[:, 2] - (0.3 * pts[:, 0] - 0.2 * pts[:, 1] + 1.0)).max() < 1e-13
    plane = np.array([0.3, -0.2, -1.0]) / np.linalg.norm([0.3, -0.2, -1.0])
    interior = ~QuadTopology.build(qf, vf.shape[0]).boundary_vertex
    assert np.abs(np.abs(nf[interior] @ plane) - 1).max() < 1e-9


# revolution cages unperturbed: the pi-revolve's pole copies coincide (degenerate quads)
PATCH_CASES = [(name, perturb(np.asarray(v, float), np.random.default_rng(5), 0.02), q)
               for name, v, q in MESHES]  # fmt: skip
PATCH_CASES.append(("sphere cage, pi-revolve", *revolution_cage(*shapes.half_circle(8), 8)[:2]))
TORUS_CAGE = revolution_cage(*shapes.circle(6, 3.0, 1.0), 8, kind="closed")
PATCH_CASES.append(("torus cage", *TORUS_CAGE[:2]))


@pytest.mark.parametrize("mesh", PATCH_CASES, ids=[m[0] for m in PATCH_CASES])
@pytest.mark.parametrize("levels", [1, 2])
def test_subdivided_layout_gives_the_general_result(mesh, levels):
    """Meshes laid out by subdivide_quads are evaluated patch by patch; the general method (a
    `QuadTopology` is always taken through it) must agree, also once the layout is broken."""
    _, v, q = mesh
    t = np.random.default_rng(6).uniform(-1, 5, (q.shape[0], 2))
    vk, qk, tk = subdivide_quads(v, q, t, levels)
    size = np.ptp(v, axis=0).max()
    fast = limit_points(vk, qk, tk)
    general = limit_points(vk, QuadTopology.build(qk, vk.shape[0]), tk)
    assert np.abs(fast[0] - general[0]).max() <= 1e-13 * size
    assert np.abs(fast[1] - general[1]).max() <= 1e-9
    # the same mesh with its quads listed in another order: no layout, the general method
    perm = np.random.default_rng(7).permutation(qk.shape[0])
    shuffled = limit_points(vk, qk[perm], tk[perm])
    assert np.abs(shuffled[0] - general[0]).max() <= 1e-13 * size
    # tensions that vary inside a patch: the general method too
    tv = tk.copy()
    tv[1] += 0.5
    varied = limit_points(vk, qk, tv)
    reference = limit_points(vk, QuadTopology.build(qk, vk.shape[0]), tv)
    assert np.abs(varied[0] - reference[0]).max() <= 1e-13 * size
