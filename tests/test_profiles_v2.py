"""Version-2 profile items (contract 7.1): exact arcs, rounded corners and through points.

Every claim is measured on the exact geometry: arc samples on their circle to 1e-12 of the
size at every level (and the revolved vertices on the exact surface), straight spans exactly
straight, joins tangent where the contract says so, through points on the limit, and the
limit volume against Pappus' theorem on the exact pieces.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from revsub.kernel import limit_curve, subdivide_curve
from revsub.kernel.chain import arc_piece, chain_samples, chain_size
from revsub.kernel.interpolate import ThroughError, solve_through
from revsub.lang.source import RsubError, Source
from revsub.model import load

SIZE_TOL = 1e-12


def shape_of(text, name=None, **kw):
    m = load(Source("<t>", text), **kw)
    return m.shapes[name] if name else next(iter(m.shapes.values()))


def on_circle(pts, cx, cz, r):
    return np.abs(np.hypot(pts[:, 0] - cx, pts[:, 1] - cz) - r)


# -- arcs ----------------------------------------------------------------------------------------

BULGE = """
profile p {
    (0, 0)
    (8, 0) sharp
    arc center (8, 6) radius 6 from -90 to 90
    (0, 12)
}
solid s = revolve p segments 8 levels LEVEL
"""


@pytest.mark.parametrize("level", [0, 1, 3, 6])
def test_arc_samples_and_vertices_lie_on_the_exact_circle(level):
    s = shape_of(BULGE.replace("LEVEL", str(level)))
    mesh = s.mesh()
    prof = mesh.profile
    arc = prof[(prof[:, 0] > 8 - 1e-9) & (prof[:, 1] > -1e-9) & (prof[:, 1] < 12 + 1e-9)]
    assert arc.shape[0] >= 3  # both ends and the middle, at least
    size = 14.0 * math.sqrt(2)
    assert on_circle(arc, 8, 6, 6).max() <= SIZE_TOL * size
    # the two ends of the arc are samples, exactly
    assert any(np.array_equal(p, [8.0, 0.0]) for p in prof)
    assert any(np.array_equal(p, [8.0, 12.0]) for p in prof)
    # revolved: the vertices of the bulge are on the exact surface of revolution
    v = mesh.vertices
    rho = np.hypot(v[:, 0], v[:, 1])
    bulge = rho > 8 + 1e-9
    assert np.abs(np.hypot(rho[bulge] - 8, v[bulge, 2] - 6) - 6).max() <= SIZE_TOL * size * 10


def test_arc_runs_both_ways_and_its_default_points():
    for a0, a1 in ((-90, 90), (90, -90)):
        text = f"""profile p closed {{
            arc center (20, 0) radius 5 from {a0} to {a1}
            (10, 5) (10, -5)
        }}
        solid s = revolve p levels 3"""
        if a0 > a1:  # the other way round the polygon: the straight edge comes first
            text = text.replace("(10, 5) (10, -5)", "(10, -5) (10, 5)")
        s = shape_of(text)
        prof = s.mesh().profile
        arc = prof[prof[:, 0] > 20 + 1e-9]
        assert on_circle(arc, 20, 0, 5).max() <= 1e-12 * 30
        assert s.profile.spec.parts[0].points == 6  # one per 30 degrees


def test_a_neighbouring_point_equal_to_an_arc_end_is_that_end():
    text = BULGE.replace("LEVEL", "2").replace("(0, 12)\n", "(8, 12)\n    (0, 12)\n")
    a = shape_of(BULGE.replace("LEVEL", "2"))
    b = shape_of(text)
    assert np.array_equal(a.mesh().vertices, b.mesh().vertices)


def test_an_edge_tangent_to_an_arc_joins_it_smoothly():
    # the arc leaves (8, 12) going left (tangent (-1, 0)); the next edge runs left too
    s = shape_of(BULGE.replace("LEVEL", "5"))
    mesh = s.mesh()
    prof, nrm = mesh.profile, mesh.profile_normals
    i = next(k for k, p in enumerate(prof) if np.array_equal(p, [8.0, 12.0]))
    # the normals just before and after the join agree with the join's own (vertical)
    assert np.allclose(nrm[i], [0.0, 1.0], atol=1e-12)
    assert np.allclose(nrm[i - 1], nrm[i], atol=0.05) and np.allclose(nrm[i + 1], nrm[i],
                                                                      atol=0.05)


def test_arc_limit_volume_by_pappus():
    # the bulge: a cylinder r = 8, h = 12 plus the half disc of radius 6 at x = 8 revolved
    s = shape_of(BULGE.replace("LEVEL", "3"))
    half = math.pi * 36 / 2
    centroid = 8 + 4 * 6 / (3 * math.pi)
    exact = math.pi * 64 * 12 + 2 * math.pi * half * centroid
    volume, area = s.limit_measures
    assert volume == pytest.approx(exact, rel=1e-9)
    exact_area = math.pi * 64 + 2 * math.pi * (math.pi * 6) * (8 + 2 * 6 / math.pi) + math.pi * 64
    assert area == pytest.approx(exact_area, rel=1e-9)


# -- rounded corners ------------------------------------------------------------------------------

CUP = """
profile body {
    arc center (0, 10) radius 10 from -90 to 0
    (10, 30) round 3
    (0, 30)
}
solid cup = revolve body segments 16 levels LEVEL
"""


def cup_volume(r=10.0, h=20.0, R=3.0):
    hemi = 2 / 3 * math.pi * r**3
    cyl = math.pi * r * r * h
    corner = R * R * (r - R / 2) - math.pi * R * R / 4 * ((r - R) + 4 * R / (3 * math.pi))
    return hemi + cyl - 2 * math.pi * corner


@pytest.mark.parametrize("level", [1, 4])
def test_round_is_an_exact_tangent_fillet(level):
    s = shape_of(CUP.replace("LEVEL", str(level)))
    prof = s.mesh().profile
    size = math.hypot(10, 30)
    fillet = prof[(prof[:, 0] > 7 + 1e-9) & (prof[:, 1] > 27 + 1e-9)]
    assert fillet.shape[0] >= 3
    assert on_circle(fillet, 7, 27, 3).max() <= SIZE_TOL * size
    side = prof[(prof[:, 1] > 10) & (prof[:, 1] < 27)]
    assert np.all(side[:, 0] == 10.0)  # the straight span is exactly straight
    top = prof[(prof[:, 1] > 29.999) & (prof[:, 0] < 7)]
    assert np.abs(top[:, 1] - 30).max() <= SIZE_TOL * size
    # the tangent points are samples
    for p in ([10.0, 27.0], [7.0, 30.0]):
        assert np.abs(prof - p).sum(axis=1).min() <= SIZE_TOL * size


def test_round_limit_volume_by_pappus():
    s = shape_of(CUP.replace("LEVEL", "3"))
    assert s.limit_measures[0] == pytest.approx(cup_volume(), rel=1e-9)


def test_round_between_two_rounds_and_on_a_closed_profile():
    text = """profile sq closed {
        (10, -5) round 1
        (20, -5) round 2
        (20, 5) round 2
        (10, 5) round 1
    }
    solid t = revolve sq levels 3"""
    s = shape_of(text)
    # the region: a 10 x 10 square at x 10..20 less its four corner pieces (Pappus)
    def corner(R, x_corner, inward):
        # area R^2 - pi R^2/4; centroid of the removed piece (square minus quarter disc)
        a_sq, a_q = R * R, math.pi * R * R / 4
        xs = x_corner + inward * R / 2
        xq = x_corner + inward * (R - 4 * R / (3 * math.pi))
        return a_sq - a_q, (a_sq * xs - a_q * xq)
    area, moment = 100.0, 100.0 * 15
    for R, xc, inward in ((1, 10, 1), (2, 20, -1), (2, 20, -1), (1, 10, 1)):
        a, m = corner(R, xc, inward)
        area -= a
        moment -= m
    assert s.limit_measures[0] == pytest.approx(2 * math.pi * moment, rel=1e-9)


@pytest.mark.parametrize("text, message", [
    ("(0,0) (10,0) round 20 (10,20) sharp (0,20)", "too large for the edges"),
    ("(0,0) round 1 (10,0) (0,20)", "an end of an open profile has one edge only"),
    ("(0,0) (5,0) round 1 (10,0) (0,20)", "in line"),
    ("(0,0) (10,0) sharp round 1 (0,20)", "not sharp"),
    ("(0,0) (10,0) round -1 (0,20)", "must be positive"),
])
def test_round_errors_are_located(text, message):
    with pytest.raises(RsubError) as e:
        load(Source("<t>", f"profile p {{ {text} }}\nsolid s = revolve p"))
    assert message in str(e.value)
    assert "<t>:1:" in str(e.value)


# -- through points -------------------------------------------------------------------------------

@pytest.mark.parametrize("tensions", ["", "default tension 3", "default tension -0.5"])
def test_through_points_are_on_the_limit(tensions):
    pts = [(6, 1), (9, 4), (8, 9), (5, 13), (4.5, 16)]
    text = f"""profile p {{
        {tensions}
        (0, 0)
        through {{ {' '.join(f'({x}, {z})' for x, z in pts)} (3, 18) tension 2 }}
        (0, 19)
    }}
    solid s = revolve p levels 4"""
    for poles in ("pi", "interpolate"):
        s = shape_of(text.replace("levels 4", f"levels 4 poles {poles}"))
        prof = s.mesh().profile
        for p in [*pts, (3, 18)]:
            assert np.hypot(*(prof - p).T).min() <= 1e-12 * 19, (poles, p)


def test_through_beside_corners_arcs_and_rounds():
    text = """profile p {
        (0, 0)
        (10, 0) round 2
        through { (11, 5) (10.5, 9) }
        arc center (8, 14) radius 3 from -30 to 90
        through { (5, 18) }
        (0, 18)
    }
    solid s = revolve p levels 5"""
    s = shape_of(text)
    prof = s.mesh().profile
    for p in ((11, 5), (10.5, 9), (5, 18)):
        assert np.hypot(*(prof - p).T).min() <= 1e-12 * 20
    arc = prof[(prof[:, 1] > 14 - 3 * 0.5 + 1e-9) & (prof[:, 0] > 8 + 1e-9)]
    assert on_circle(arc, 8, 14, 3).max() <= 1e-12 * 20


def test_closed_profile_of_through_points_only():
    ang = np.linspace(0, 2 * np.pi, 9, endpoint=False)
    pts = " ".join(f"({20 + 5 * math.cos(a)!r}, {3 * math.sin(a)!r})" for a in ang)
    s = shape_of(f"profile e closed {{ through {{ {pts} }} }}\nsolid s = revolve e levels 4")
    prof = s.mesh().profile
    for a in ang:
        p = (20 + 5 * math.cos(a), 3 * math.sin(a))
        assert np.hypot(*(prof - p).T).min() <= 1e-12 * 30


def test_an_unsolvable_through_system_is_a_located_error():
    text = """profile p {
        default tension -1
        (0, 0)
        through { (5, 1) (6, 4) (5, 7) (4, 9) }
        (0, 10)
    }
    solid s = revolve p"""
    with pytest.raises(RsubError) as e:
        load(Source("<t>", text))
    assert "close to singular" in str(e.value) and "<t>:4:" in str(e.value)


def test_interior_through_points_with_ends_extend_are_on_the_limit():
    """ends extend keeps the vertex masks of every interior point, so through points between
    the two end control points are on the limit as with ends interpolate."""
    pts = [(24, 10), (18, 20), (22, 25)]
    text = ("profile p { (20, 0) (22, 4) through { "
            + " ".join(f"({x}, {z})" for x, z in pts) + " } (26, 30) }\n"
            "surface s = revolve p ends extend levels 5")
    prof = shape_of(text).mesh().profile
    for p in pts:
        assert np.hypot(*(prof - p).T).min() <= 1e-12 * 30, p


@pytest.mark.parametrize("profile, column", [
    ("through { (20,0) (24,10) (18,20) } (26,30)", 23),  # the first end
    ("(20,0) through { (24,10) (18,20) (26,30) }", 46),  # the last end
])
def test_a_through_point_at_an_end_with_ends_extend_is_a_located_error(profile, column):
    """Section 2.3: the end point of an extended polygon is not on the limit, so it cannot be
    a through point (it used to be dropped silently, 10 mm from the surface)."""
    text = f"profile p {{ {profile} }}\n"
    with pytest.raises(RsubError) as e:
        load(Source("<t>", text + "surface s = revolve p ends extend levels 3"))
    msg = str(e.value)
    assert "cannot pass through it" in msg and msg.count("error:") == 1, msg
    assert f"<t>:1:{column}:" in msg, msg
    # with ends interpolate the same profile passes through every point
    prof = shape_of(text + "surface s = revolve p levels 3").mesh().profile
    for p in ((20, 0), (24, 10), (18, 20), (26, 30)):
        assert np.hypot(*(prof - p).T).min() <= 1e-12 * 30, p


def test_a_through_solve_that_crosses_the_axis_is_one_error_at_the_through_point():
    """Every written point has x >= 0, but the control point solved for (0.001, 5) is at
    x < 0: one error at that through point (not the kernel's x >= 0 at every solid)."""
    text = """profile p { (0,0) through { (10,0) (0.001, 5) (10,10) } (0,10) }
    solid s = revolve p levels 3
    solid t = revolve p levels 2 poles interpolate"""
    with pytest.raises(RsubError) as e:
        load(Source("<t>", text))
    msg = str(e.value)
    assert msg.count("error:") == 1 and "<t>:1:36:" in msg, msg
    assert "would cross the axis" in msg and "x < 0" in msg
    assert "profile points need x >= 0" not in msg
    # the same through points farther from the axis solve fine
    s = shape_of(text.replace("(0.001, 5)", "(6, 5)"))
    assert s.profile.points[:, 0].min() >= 0


def test_solve_through_against_a_dense_solve():
    rng = np.random.default_rng(7)
    n = 40
    pts = np.column_stack([10 + rng.uniform(-1, 1, n), np.arange(n, dtype=float)])
    t = rng.uniform(-0.9, 4, n - 1)
    unknown = rng.random(n) < 0.6
    unknown[[0, -1]] = False
    out = solve_through(pts, t, unknown, closed=False)
    pK, tK = subdivide_curve(out, t, 3, closed=False)
    lp, _ = limit_curve(pK, tK, closed=False)
    assert np.abs(lp[::8][unknown] - pts[unknown]).max() <= 1e-12 * n
    assert np.array_equal(out[~unknown], pts[~unknown])
    with pytest.raises(ThroughError):
        solve_through(pts, t, np.r_[True, unknown[1:]], closed=False, ends="extend")


# -- the kernel's chain --------------------------------------------------------------------------

def test_chain_size_is_the_built_size():
    for level in range(5):
        for text in (BULGE, CUP):
            s = shape_of(text.replace("LEVEL", str(level)))
            mesh = s.mesh()
            n_tri = mesh.triangulate().shape[0] if hasattr(mesh, "triangulate") else None
            assert s.size[0] == mesh.vertices.shape[0]
            if n_tri is not None:
                assert s.size[1] == n_tri


def test_arc_piece_alone_is_exact_and_sized():
    pc = arc_piece(3.0, 1.0, 2.0, 0.3, 2.9, 4)
    for level in range(6):
        s, _, _ = chain_samples([pc], level, closed=False)
        assert on_circle(s, 3, 1, 2).max() <= 1e-15 * 10
        assert s.shape[0] == 4 * 2**level + 1
        assert chain_size([pc], 4, level, closed=False, first_pole=False,
                          last_pole=False)[0] == 4 * 2**level * s.shape[0]


def test_tolerance_on_a_chain_keeps_arcs_exact_and_lines_short():
    s = shape_of(CUP.replace("levels LEVEL", "tolerance 0.01"))
    prof = s.mesh().profile
    side = prof[(prof[:, 1] > 10) & (prof[:, 1] < 27) & (prof[:, 0] == 10)]
    assert side.shape[0] <= 2  # the straight side is not split
    fillet = prof[(prof[:, 0] > 7 + 1e-9) & (prof[:, 1] > 27 + 1e-9)]
    assert on_circle(fillet, 7, 27, 3).max() <= 1e-12 * 32


def test_v1_models_keep_their_geometry_bit_for_bit():
    """tests/v1_models/ holds the examples as they were in version 1, and geometry.json the
    SHA-256 of every mesh's arrays as the last version-1 code (commit fde1c3f) built them."""
    import hashlib
    import json
    import pathlib

    folder = pathlib.Path(__file__).parent / "v1_models"
    want = json.loads((folder / "geometry.json").read_text())
    got = {}
    for path in sorted(folder.glob("*.rsub")):
        m = load(Source.from_file(str(path)))
        for name, shape in m.shapes.items():
            assert shape.profile.pieces is None and shape.profile.stretches is None
            mesh = shape.mesh()
            h = hashlib.sha256()
            for a in (mesh.vertices, mesh.profile, mesh.profile_normals, mesh.quads,
                      mesh.pole_fans):
                h.update(a.tobytes())
            got[f"{path.stem}/{name}"] = h.hexdigest()
    assert got == want


# -- the property test -----------------------------------------------------------------------------

@st.composite
def chains(draw):
    """A closed star-shaped profile around (40, 0): plain points, sharp points, rounded points,
    through points and arcs centred on (40, 0), in angular order."""
    n = draw(st.integers(4, 9))
    cuts = sorted(draw(st.lists(st.floats(0, 360), min_size=n, max_size=n, unique=True)))
    if any(b - a < 8 for a, b in zip(cuts, [*cuts[1:], cuts[0] + 360], strict=True)):
        cuts = [i * 360 / n for i in range(n)]
    items, expect = [], {"arcs": [], "through": []}
    for i, a in enumerate(cuts):
        kind = draw(st.sampled_from(["point", "sharp", "round", "through", "arc"]))
        r = draw(st.floats(8, 14))
        if kind == "arc":
            span = min(0.6 * ((cuts[(i + 1) % n] - a) % 360 or 360), 60)
            items.append(f"arc center (40, 0) radius {r!r} from {a!r} to {a + span!r}")
            expect["arcs"].append((r, a, a + span))
            continue
        x, z = 40 + r * math.cos(math.radians(a)), r * math.sin(math.radians(a))
        if kind == "through":
            items.append(f"through {{ ({x!r}, {z!r}) }}")
            expect["through"].append((x, z))
        elif kind == "round":
            items.append(f"({x!r}, {z!r}) round {draw(st.floats(0.05, 0.5))!r}")
        else:
            items.append(f"({x!r}, {z!r}){' sharp' if kind == 'sharp' else ''}")
    return "profile p closed {\n" + "\n".join(items) + "\n}\nsolid s = revolve p levels 4", expect


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(chains())
def test_random_chains_are_exact_where_they_say(case):
    text, expect = case
    try:
        s = shape_of(text)
        samples, _, _ = chain_samples(s.profile.pieces, 6, closed=True) \
            if s.profile.pieces is not None else (s.mesh().profile, None, None)
    except RsubError as exc:  # a located refusal (a round too large, a crossing) is fine
        assert exc.diagnostics and all(d.span is not None for d in exc.diagnostics)
        return
    size = 60.0
    arcs = [pc for pc in s.profile.pieces or () if pc.arc is not None]
    for r, a0, a1 in expect["arcs"]:
        # the arc is one piece of the chain, exact on its circle, its ends samples of the chain
        (pc,) = [pc for pc in arcs if pc.arc[2] == r and abs(pc.arc[3] - math.radians(a0)) < 1e-12
                 and abs(pc.arc[4] - math.radians(a1)) < 1e-12]
        own, _, _ = chain_samples([pc], 6, closed=False)
        assert on_circle(own, 40, 0, r).max() <= 1e-12 * size
        for end in pc.ends:
            assert np.hypot(*(samples - end).T).min() == 0.0
    for p in expect["through"]:
        assert np.hypot(*(samples - p).T).min() <= 1e-11 * size


@pytest.mark.parametrize("text, volume", [
    ("profile c closed { arc center (20, 0) radius 5 from 0 to 360 }\nsolid t = revolve c",
     2 * math.pi**2 * 20 * 25),
    ("profile c closed { arc center (20, 0) radius 5 from 90 to -270 }\nsolid t = revolve c",
     2 * math.pi**2 * 20 * 25),
    ("profile b { arc center (0, 0) radius 10 from -90 to 90 }\nsolid b = revolve b",
     4 / 3 * math.pi * 1000),
    ("profile b { arc center (0, 0) radius 10 from -90 to 90 }\n"
     "solid b = revolve b poles interpolate", 4 / 3 * math.pi * 1000),
])
def test_whole_circles_and_spheres_from_arcs(text, volume):
    s = shape_of(text)
    assert s.limit_measures[0] == pytest.approx(volume, rel=1e-12)
    v = s.mesh().vertices
    rho = np.hypot(v[:, 0], v[:, 1])
    centre = 20.0 if "closed" in text else 0.0
    r = 5.0 if "closed" in text else 10.0
    assert np.abs(np.hypot(rho - centre, v[:, 2]) - r).max() <= 1e-12 * 50


# -- svg items -------------------------------------------------------------------------------------

VASE_SVG = """<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
  <g transform="translate(0, 0)">
    <path id="outline" d="M 0 0 L 20 0 L 20 -2 C 30 -20 10 -40 15 -60 A 3 3 0 0 1 12 -63
                          L 0 -63 Z"/>
  </g>
</svg>"""


def test_svg_profile_is_exact_where_the_drawing_is(tmp_path):
    (tmp_path / "vase.svg").write_text(VASE_SVG)
    m = tmp_path / "vase.rsub"
    m.write_text('profile body { svg "vase.svg" path "outline" tolerance 0.01 }\n'
                 "solid vase = revolve body levels 3\n")
    shape = load(Source.from_file(str(m))).shapes["vase"]
    assert shape.profile.kind == "axis"  # the closed drawing opened at its axis segment
    s = shape.limit_profile(8)
    # the corners are on the limit exactly, the straight spans straight
    for p in ((20, 0), (20, 2), (15, 60), (12, 63), (0, 63)):
        assert np.hypot(*(s - p).T).min() <= 1e-12 * 63
    bottom = s[s[:, 1] == 0]
    assert bottom.shape[0] >= 2 and bottom[:, 0].max() == 20
    # the Bézier (SVG y -> -z) within the tolerance of the limit, measured densely here
    t = np.linspace(0, 1, 2001)[:, None]
    b = np.array([(20, 2), (30, 20), (10, 40), (15, 60)], float)
    bez = ((1 - t) ** 3 * b[0] + 3 * (1 - t) ** 2 * t * b[1] + 3 * (1 - t) * t**2 * b[2]
           + t**3 * b[3])
    side = s[(s[:, 1] > 2) & (s[:, 1] < 60)]
    d = np.min(np.hypot(bez[:, None, 0] - side[None, :, 0], bez[:, None, 1] - side[None, :, 1]),
               axis=1)
    assert d.max() <= 0.01 * 1.02
    # the arc lip: exact on its circle (centre (12, 60) or (15, 63), radius 3)
    lip = s[(s[:, 1] > 60 + 1e-9) & (s[:, 0] > 12 + 1e-9)]
    centre = min(((12, 60), (15, 63)), key=lambda c: np.abs(on_circle(lip, *c, 3)).max())
    assert on_circle(lip, *centre, 3).max() <= 1e-12 * 63


# -- walls and partial revolves of chains ----------------------------------------------------------

def test_a_wall_of_a_chain_is_the_exact_offset(tmp_path):
    """shell T of the cup (a hemisphere, a cylinder and a round): its cavity is the cup of
    radius r − T, height h − T and fillet R − T, so the wall's volume is known in closed form;
    the joins of the chain are its corners (no false self-crossing at a fillet's ends)."""
    T = 1.5
    s = shape_of(CUP.replace("levels LEVEL", f"levels 3 shell {T}"), "cup")
    exact = cup_volume() - cup_volume(10 - T, 20 - T, 3 - T)
    assert s.limit_measures[0] == pytest.approx(exact, rel=1e-9)
    half = shape_of(CUP.replace("levels LEVEL", "levels 3 angle 90"), "cup")
    assert half.limit_measures[0] == pytest.approx(cup_volume() / 4, rel=1e-9)
