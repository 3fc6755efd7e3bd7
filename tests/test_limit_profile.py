"""`limit_profile`: the limit profile curve that `revolve` builds on, with its parameters and
sharp corners (the input of the smooth STEP export)."""

import ast
import pathlib

import numpy as np
import pytest
import shapes
from hypothesis import given, settings
from hypothesis import strategies as st

import revsub.kernel.profile as profile_module
from revsub.kernel import revolve
from revsub.kernel.profile import limit_profile


def _runs(points):
    """Maximal runs (start, length) of equal consecutive control points."""
    out, i, n = [], 0, points.shape[0]
    while i < n:
        j = i
        while j + 1 < n and np.array_equal(points[j + 1], points[i]):
            j += 1
        out.append((i, j - i + 1))
        i = j + 1
    return out


@st.composite
def profiles(draw):
    kind = draw(st.sampled_from(["axis", "closed", "open"]))
    n = draw(st.integers(2 if kind != "closed" else 3, 7))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "closed":
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        pts = np.column_stack([2 + np.cos(ang), np.sin(ang)])
    else:
        pts = np.column_stack([rng.uniform(0.5, 3.0, n), np.sort(rng.uniform(-2, 2, n))])
    if kind == "axis":
        pts[0, 0] = pts[-1, 0] = 0.0
    reps = [draw(st.sampled_from([1, 1, 1, 2, 3, 3, 4])) for _ in range(n)]
    pts = np.repeat(pts, reps, axis=0)
    poles = draw(st.sampled_from(["pi", "interpolate"]))
    ends = draw(st.sampled_from(["interpolate", "extend"])) if kind == "open" else "interpolate"
    if kind == "open" and ends == "extend" and pts.shape[0] < 4:
        pts = np.concatenate([pts, pts[-1:] + np.array([[0.5, 1.0], [0.7, 2.0]])])
    if kind == "axis" and len({tuple(p) for p in pts.tolist()}) < 3:
        pts = np.insert(pts, 1, [1.0, -2.5], axis=0)
    n_seg = pts.shape[0] if kind == "closed" else pts.shape[0] - 1
    tens = rng.choice([-0.5, 0.3, 1.0, 2.0, 7.0], n_seg)
    return kind, pts, tens, poles, ends, draw(st.integers(0, 4))


@settings(max_examples=150, deadline=None)
@given(profiles())
def test_agrees_with_revolve_corners_at_sharp_points_params_uniform(case):
    kind, pts, tens, poles, ends, K = case
    samples, params, corners = limit_profile(pts, tens, kind=kind, poles=poles, ends=ends, levels=K)
    m = revolve(pts, tens, 4, K, kind=kind, poles=poles, ends=ends)
    # the very samples revolve() puts its rings on, welded the same way
    np.testing.assert_array_equal(samples, m.profile)
    assert params.shape == (samples.shape[0],)
    # parameters: sample index / 2^K, so whole multiples of h, increasing, and spaced h except
    # where a run of coinciding samples was welded
    h = 0.5**K
    assert np.all(params / h == np.round(params / h))
    step = np.diff(params)
    assert np.all(step > 0)
    same = np.all(samples[1:] == samples[:-1], axis=1)
    assert not same.any()
    # corners: at the runs of ≥ 3 equal control points (sharp points), not at the ends
    shift = 1 if (kind == "open" and ends == "extend") else 0
    last = pts.shape[0] - 1 - 2 * shift  # parameter of the curve's end (not closed)
    expected = []
    for a, L in _runs(pts):
        if L < 3:
            continue
        lo, hi = a + 1 - shift, a + L - 2 - shift  # the parameters where the curve is the point
        at_end = a == 0 or a + L == pts.shape[0]
        if kind != "closed" and (lo <= 0 or hi >= last or (at_end and not shift)):
            continue  # a run holding an end point (a sharp pole): the end itself
        expected.append((lo, hi, pts[a]))
    assert len(corners) == len(expected)
    for c, (lo, hi, point) in zip(corners, expected, strict=True):
        np.testing.assert_allclose(samples[c], point, rtol=0, atol=1e-14 * np.abs(pts).max())
        assert lo <= params[c] <= hi
    if kind != "closed":
        assert all(0 < c < samples.shape[0] - 1 for c in corners)
    # away from welds the step is exactly h
    welded = np.zeros(step.shape[0], dtype=bool)
    for c in [0, *corners, samples.shape[0] - 2]:
        welded[max(c - 1, 0) : c + 1] = True
    assert np.all(step[~welded] == h)


def test_vase_corners_are_its_sharp_points():
    reps = [1, 3, 1, 1, 3, 1]  # examples/vase.rsub: two sharp points
    pts = np.repeat([(0.0, 0), (16, 0), (26, 15), (12, 35), (20, 50), (0, 50)], reps, axis=0)
    tens = np.array([1, 1, 1, 1, 4, 1, 1, 1, 1], dtype=float)
    for K in range(7):
        s, u, c = limit_profile(pts, tens, kind="axis", poles="pi", ends="interpolate", levels=K)
        assert c == [2 * 2**K, 7 * 2**K]  # the middle copies, indices 2 and 7
        np.testing.assert_array_equal(s[c], [(16, 0), (20, 50)])
        np.testing.assert_array_equal(u, np.arange(s.shape[0]) / 2**K)
        assert s[0, 0] == 0.0 and s[-1, 0] == 0.0


def test_closed_corner_at_the_first_point_counts():
    p = np.array([(2, 0), (2, 0), (2, 0), (3, -1), (4, 1), (3, 2)], dtype=float)
    s, u, c = limit_profile(p, 2.0, kind="closed", poles="pi", ends="interpolate", levels=3)
    assert c == [8]
    np.testing.assert_array_equal(s[8], (2, 0))
    np.testing.assert_array_equal(u, np.arange(48) / 8)


def test_sphere_profile_is_the_exact_half_circle_pole_to_pole():
    p, t = shapes.half_circle(8, r=2.0, zc=0.5)
    s, u, c = limit_profile(p, t, kind="axis", poles="pi", ends="interpolate", levels=5)
    assert c == []
    assert np.abs(np.hypot(s[:, 0], s[:, 1] - 0.5) - 2.0).max() < 1e-14
    np.testing.assert_allclose(s[[0, -1]], [(0, -1.5), (0, 2.5)], rtol=0, atol=1e-15)
    assert s[0, 0] == s[-1, 0] == 0.0
    assert u[-1] == 4.0


def _uniform_cubic(C, t):
    """The uniform cubic B-spline with control points C (C[j + 1] belongs to parameter j)."""
    j = np.minimum(np.floor(t).astype(int), C.shape[0] - 4)
    v = (t - j)[:, None]
    basis = [(1 - v) ** 3, 3 * v**3 - 6 * v**2 + 4, -3 * v**3 + 3 * v**2 + 3 * v + 1, v**3]
    return sum(b * C[j + k] for k, b in enumerate(basis)) / 6.0


@pytest.mark.parametrize(
    "kind,poles,ends",
    [
        ("axis", "pi", "interpolate"),
        ("axis", "interpolate", "interpolate"),
        ("closed", "pi", "interpolate"),
        ("open", "pi", "interpolate"),
        ("open", "pi", "extend"),
    ],
)
def test_tension_one_is_the_uniform_cubic_bspline(kind, poles, ends):
    """The claim the exact STEP method rests on: with every α₀ = 1 the limit curve is the uniform
    cubic B-spline of the polygon — phantom end points 2p₀ − p₁, 2pₙ − pₙ₋₁ for interpolating
    ends, the mirrored polygon for the π-revolve, the polygon itself for extended ends."""
    rng = np.random.default_rng(3)
    p = np.column_stack([rng.uniform(0.5, 2, 7), np.sort(rng.uniform(0, 6, 7))])
    if kind == "closed":
        ang = np.sort(rng.uniform(0, 2 * np.pi, 7))
        p = np.column_stack([3 + np.cos(ang), np.sin(ang)])
    if kind == "axis":
        p[0, 0] = p[-1, 0] = 0.0
    p = np.insert(p, [3, 3], p[3], axis=0)  # a sharp point
    n = p.shape[0]
    if kind == "closed":
        C = p[np.arange(-1, n + 2) % n]
    elif kind == "axis" and poles == "pi":
        mirror = np.array([-1.0, 1.0])
        C = np.vstack([p[1] * mirror, p, p[-2] * mirror])
    elif ends == "interpolate":
        C = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    else:
        C = p
    n_seg = n if kind == "closed" else n - 1
    for K in (0, 3, 6):
        s, u, _ = limit_profile(p, np.ones(n_seg), kind=kind, poles=poles, ends=ends, levels=K)
        assert np.abs(_uniform_cubic(C, u) - s).max() < 1e-14 * np.abs(p).max()


def test_pure_numpy():
    tree = ast.parse(pathlib.Path(profile_module.__file__).read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add("." if node.level else node.module.split(".")[0])
    assert names <= {"numpy", ".", "__future__"}


@pytest.mark.parametrize("name, make, kind, volume, area", [
    ("sphere", lambda: shapes.half_circle(8, 10.0), "axis", 4 / 3 * np.pi * 1000,
     4 * np.pi * 100),
    ("torus", lambda: shapes.circle(8, 30.0, 10.0), "closed", 2 * np.pi**2 * 30 * 100,
     4 * np.pi**2 * 300),
    ("cylinder", lambda: shapes.cylinder(1.5, 2.0), "axis", np.pi * 2.25 * 2,
     2 * np.pi * 1.5 * 2 + 2 * np.pi * 2.25),
    ("cone", lambda: shapes.cone(1.0, 2.0), "axis", np.pi * 2 / 3,
     np.pi * np.sqrt(5) + np.pi),
])
def test_limit_measures_are_the_exact_surfaces(name, make, kind, volume, area):
    """The limit surface's volume and area (Richardson on two fine levels of exact limit
    points) against the formulas, to 1e-9 relative or better."""
    from revsub.kernel.profile import limit_measures

    p, t = make()
    v, a = limit_measures(p, t, kind=kind, poles="pi", ends="interpolate")
    assert v == pytest.approx(volume, rel=1e-12) and a == pytest.approx(area, rel=1e-12)
