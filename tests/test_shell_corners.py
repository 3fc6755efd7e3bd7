"""Walls at corners (contract 7.2): ``check`` measures the wall ``build`` makes (the cut of the
two sides at a corner inside the turn is found at every sampling, the limit measures' fine
levels too), and a closed profile with fillets or arcs is offset through their tangent points
without a cut, the fillet's inner offset the arc of radius R − T. Every volume is checked
against Pappus on the wall's cross-section, computed here independently (polygons by the
shoelace moments, rounded rectangles and half discs in closed form), every cavity or offset
vertex against the exact offset boundary."""

import json
import math
import re

import numpy as np
import pytest
from test_cli import run as run_cli

from revsub.build import Run, load
from revsub.lang.source import Source

# -- independent cross-sections: boundaries (segments, arcs) and Pappus moments --------------


def polygon_moments(pts) -> tuple[float, float]:
    """(area, ∫ x dA) of a simple polygon (k, 2) in (x, z), either orientation."""
    p = np.asarray(pts, dtype=float)
    x, z = p[:, 0], p[:, 1]
    x1, z1 = np.roll(x, -1), np.roll(z, -1)
    cross = x * z1 - x1 * z
    area = cross.sum() / 2
    return abs(area), abs(((x + x1) * cross).sum() / 6)


def rounded_rectangle(x0, x1, z0, z1, radii):
    """The rounded rectangle [x0, x1] × [z0, z1] with corner radii (bottom-left, bottom-right,
    top-right, top-left; 0 sharp): ((area, ∫ x dA), boundary elements)."""
    rbl, rbr, rtr, rtl = radii
    area = (x1 - x0) * (z1 - z0)
    moment = area * (x0 + x1) / 2
    corners = ((x0, z0, rbl, +1, +1), (x1, z0, rbr, -1, +1), (x1, z1, rtr, -1, -1),
               (x0, z1, rtl, +1, -1))
    elements = []
    for x, z, r, sx, sz in corners:  # each corner: the square r × r less the quarter disc
        if r == 0:
            continue
        cx, cz = x + sx * r, z + sz * r
        q = math.pi * r * r / 4
        area -= r * r - q
        moment -= r * r * (x + sx * r / 2) - q * (cx - sx * 4 * r / (3 * math.pi))
        start = math.atan2(-sz, -sx) - math.pi / 4  # the quarter facing the corner
        elements.append(("arc", (cx, cz), r, start, start + math.pi / 2))
    elements += [("seg", (x0 + rbl, z0), (x1 - rbr, z0)), ("seg", (x1, z0 + rbr), (x1, z1 - rtr)),
                 ("seg", (x1 - rtr, z1), (x0 + rtl, z1)), ("seg", (x0, z1 - rtl), (x0, z0 + rbl))]
    return (area, moment), elements


def distance_to(elements, pts: np.ndarray) -> np.ndarray:
    """The distance (k,) of points (k, 2) to the nearest boundary element."""
    best = np.full(pts.shape[0], np.inf)
    for e in elements:
        if e[0] == "seg":
            a, b = np.asarray(e[1], float), np.asarray(e[2], float)
            ab = b - a
            t = np.clip((pts - a) @ ab / (ab @ ab), 0, 1)
            d = np.linalg.norm(pts - (a + t[:, None] * ab), axis=1)
        else:
            _, c, r, a0, a1 = e
            v = pts - np.asarray(c, float)
            ang = np.arctan2(v[:, 1], v[:, 0])
            inside = ((ang - a0) % (2 * np.pi)) <= (a1 - a0) + 1e-15
            ends = np.asarray(c, float) + r * np.array([[math.cos(a0), math.sin(a0)],
                                                        [math.cos(a1), math.sin(a1)]])
            d_end = np.min(np.linalg.norm(pts[:, None, :] - ends[None], axis=2), axis=1)
            d = np.where(inside, np.abs(np.linalg.norm(v, axis=1) - r), d_end)
        best = np.minimum(best, d)
    return best


def polygon_elements(pts):
    p = [tuple(map(float, q)) for q in pts]
    return [("seg", p[i], p[(i + 1) % len(p)]) for i in range(len(p))]


def section(mesh_vertices: np.ndarray) -> np.ndarray:
    """The (r, z) of mesh vertices (N, 3): their place in the profile plane."""
    return np.column_stack([np.hypot(mesh_vertices[:, 0], mesh_vertices[:, 1]),
                            mesh_vertices[:, 2]])


def checked(tmp_path, text: str) -> dict:
    """`revsub check --json` on the model: exit 0, its one solid's row."""
    p = tmp_path / "m.rsub"
    p.write_text(text)
    status, out, err = run_cli("check", "--json", str(p))
    assert status == 0, err
    (row,) = json.loads(out)["solids"]
    return row


# -- A: check measures the wall that build makes ---------------------------------------------

OPEN = {
    # a tube with an inward lip: read from its first point (neither end on the axis), the
    # wall to the left (inside); its cross-section a polygon, cut at (29, 59)
    "lip": ("profile p { (30,0) sharp (30,60) sharp (25,60) sharp }\n"
            "solid s = revolve p shell 1 levels 3\n",
            lambda T: [(30, 0), (30, 60), (25, 60), (25, 60 - T), (30 - T, 60 - T),
                       (30 - T, 0)], 1.0),
    # a cup whose rim turns in and down: read from the axis, the wall inside; cut at three
    # corners, the lip's inner side at x = 8 + T
    "cup": ("profile p { (0,0) sharp (10,0) sharp (10,20) sharp (8,20) sharp (8,2) sharp }\n"
            "solid s = revolve p shell THICK levels 3\n",
            lambda T: [(0, 0), (10, 0), (10, 20), (8, 20), (8, 2), (8 + T, 2),
                       (8 + T, 20 - T), (10 - T, 20 - T), (10 - T, T), (0, T)], None),
}


@pytest.mark.parametrize("name, T", [("lip", 1.0), ("cup", 0.5), ("cup", 0.99)])
def test_check_measures_the_wall_build_makes(tmp_path, name, T):
    text, outline, _ = OPEN[name]
    text = text.replace("THICK", repr(T))
    poly = outline(T)
    _, moment = polygon_moments(poly)
    exact = 2 * math.pi * moment
    row = checked(tmp_path, text)
    assert row["limit_volume"] == pytest.approx(exact, rel=1e-9)
    assert row["watertight"] and row["bodies"] == 1
    status, _, err = run_cli("build", str(tmp_path / "m.rsub"), "-o", str(tmp_path / "m.stl"))
    assert status == 0, err
    # every vertex on the polygon (the surface, the offset, the flat rim)
    r = Run(load(Source("m.rsub", text)), manifold=True).result("s")
    assert r.report.watertight
    size = float(np.ptp(np.asarray(poly, float), axis=0).max())
    d = distance_to(polygon_elements(poly), section(r.mesh.vertices))
    assert d.max() <= 1e-12 * size


def test_the_cut_is_found_at_every_level():
    # the limit samples crowd towards a sharp corner: at a fine level the offset side must be
    # searched far beyond a fixed count of segments to reach the other side
    text, outline, _ = OPEN["lip"]
    poly = outline(1.0)
    for level in (0, 3, 6, 8):
        model = text.replace("levels 3", f"segments 3 levels {level}")
        shape = load(Source("m.rsub", model)).shapes["s"]
        (pts, _, closed, _, _), = shape._items
        assert closed
        assert distance_to(polygon_elements(poly), pts).max() <= 1e-12 * 60
        # the cut: the two offset sides' meeting point
        assert np.linalg.norm(pts - [29.0, 59.0], axis=1).min() <= 1e-12 * 60


# -- B: closed profiles with fillets and arcs --------------------------------------------------


def closed_model(items: str, T: float) -> str:
    return f"profile p closed {{ {items} }}\nsolid b = revolve p shell {T!r} levels 3\n"


ONE_ROUND = "(10,0) sharp (20,0) round 2 (20,10) sharp (10,10) sharp"
ALL_ROUND = "(10,0) round 2 (20,0) round 2 (20,10) round 2 (10,10) round 2"
ARC = ("(10,0) sharp (18,0) sharp arc center (18,2) radius 2 from -90 to 0 (20,10) sharp "
       "(10,10) sharp")


def reversed_items(items: str) -> str:
    """The same closed profile the other way round (clockwise in (x, z))."""
    if items == ARC:
        return ("(10,10) sharp (20,10) sharp arc center (18,2) radius 2 from 0 to -90 "
                "(10,0) sharp")
    parts = re.findall(r"\([^)]*\)[^(]*", items)
    return " ".join(reversed([p.strip() for p in parts]))


CASES = [  # items, radii (bottom-left, bottom-right, top-right, top-left) of the region
    (ONE_ROUND, (0, 2, 0, 0)),
    (ALL_ROUND, (2, 2, 2, 2)),
    (ARC, (0, 2, 0, 0)),
]


@pytest.mark.parametrize("clockwise", [False, True])
@pytest.mark.parametrize("items, radii", CASES)
@pytest.mark.parametrize("T", [0.5, 1.5])
def test_a_closed_profile_with_fillets_is_hollowed(tmp_path, items, radii, T, clockwise):
    if clockwise:
        items = reversed_items(items)
    text = closed_model(items, T)
    (_, m_out), outer = rounded_rectangle(10, 20, 0, 10, radii)
    inner_radii = tuple(r - T if r else 0 for r in radii)
    (a_in, m_in), inner = rounded_rectangle(10 + T, 20 - T, T, 10 - T, inner_radii)
    exact = 2 * math.pi * (m_out - m_in)
    row = checked(tmp_path, text)
    assert row["limit_volume"] == pytest.approx(exact, rel=1e-9)
    assert row["watertight"] and row["bodies"] == 1 and row["genus"] == 1
    shape = load(Source("m.rsub", text)).shapes["b"]
    (cavity, _, closed, _, _), = shape._items
    assert closed
    # every cavity sample on the exact inner boundary: the fillets' offsets are the arcs of
    # radius R − T around the same centres, the tangent points offset without a cut
    assert distance_to(inner, cavity).max() <= 1e-12 * 10
    assert polygon_moments(cavity)[0] == pytest.approx(a_in, rel=1e-2)  # all of it, inscribed
    r = Run(load(Source("m.rsub", text)), manifold=True).result("b")
    assert r.report.watertight and r.report.genus == 1
    v = section(r.mesh.vertices)
    d = np.minimum(distance_to(outer, v), distance_to(inner, v))
    assert d.max() <= 1e-12 * 20
    ring = shape.whole.mesh().ring.shape[0]
    assert (distance_to(inner, v) <= 1e-12 * 20).sum() == cavity.shape[0] * ring


def test_a_fillet_thicker_than_its_radius_is_refused_there(tmp_path):
    p = tmp_path / "m.rsub"
    p.write_text(closed_model(ONE_ROUND, 2.5))
    status, _, err = run_cli("check", str(p))
    assert status == 2
    assert "m.rsub:2:27: error: shell 2.5 is too thick" in err
    radius = float(re.search(r"on the offset side is ([0-9.e+-]+) at", err).group(1))
    assert radius == pytest.approx(2.0, rel=1e-6)  # the fillet's (three-point curvature)


def test_a_half_disc_by_an_arc_tangent_to_its_edges(tmp_path):
    # a D: the rectangle [10, 20] × [0, 10] and the half disc of radius 5 on its right, the
    # arc tangent to both edges; the cavity the D shrunk by T, its arc of radius 5 − T
    T = 1.25
    for items in ("(10,0) sharp (20,0) sharp arc center (20,5) radius 5 from -90 to 90 "
                  "(10,10) sharp",
                  "(10,10) sharp (20,10) sharp arc center (20,5) radius 5 from 90 to -90 "
                  "(10,0) sharp"):
        text = closed_model(items, T)

        def d_shape(x0, z0, z1, r):
            (a, m), el = rounded_rectangle(x0, 20, z0, z1, (0, 0, 0, 0))
            half = math.pi * r * r / 2
            el = [e for e in el if not (e[0] == "seg" and e[1][0] == 20 and e[2][0] == 20)]
            el.append(("arc", (20, 5), r, -math.pi / 2, math.pi / 2))
            return a + half, m + half * (20 + 4 * r / (3 * math.pi)), el

        _, m_out, _ = d_shape(10, 0, 10, 5)
        _, m_in, inner = d_shape(10 + T, T, 10 - T, 5 - T)
        row = checked(tmp_path, text)
        assert row["limit_volume"] == pytest.approx(2 * math.pi * (m_out - m_in), rel=1e-9)
        assert row["watertight"] and row["genus"] == 1
        (cavity, _, _, _, _), = load(Source("m.rsub", text)).shapes["b"]._items
        assert distance_to(inner, cavity).max() <= 1e-12 * 15


def test_straight_spans_have_no_curvature_where_their_samples_crowd():
    # towards a sharp end the samples of a fine level are closer than rounding can tell a
    # straight span from a tight curve: no radius of curvature is made of that rounding
    from revsub.kernel.profile import limit_profile
    from revsub.kernel.shell import curvature_problem

    text, _, _ = OPEN["lip"]
    shape = load(Source("m.rsub", text)).shapes["s"]
    prof = shape.profile
    for level in (9, 11):
        dense, _, corners = limit_profile(prof.points, prof.tensions, kind=prof.kind,
                                          poles=shape.poles, ends=shape.ends, levels=level)
        mask = np.zeros(dense.shape[0], dtype=bool)
        mask[list(corners)] = True
        assert np.min(np.linalg.norm(np.diff(dense, axis=0), axis=1)) < 1e-7  # they crowd
        assert curvature_problem(dense, mask, 1.0, kind="open") is None
    # a real radius of curvature at that level still is one
    ball = load(Source("m.rsub", "profile q { circle center (0, 0) radius 10 points 8 }\n"
                                 "solid s = revolve q levels 3\n")).shapes["s"]
    q = ball.profile
    dense, _, corners = limit_profile(q.points, q.tensions, kind=q.kind, poles=ball.poles,
                                      ends=ball.ends, levels=9)
    mask = np.zeros(dense.shape[0], dtype=bool)
    problem = curvature_problem(dense, mask, 10.0, kind=q.kind)
    assert problem is not None and problem[1] == pytest.approx(10.0, rel=1e-6)


@pytest.mark.parametrize("T", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("clockwise", [False, True])
def test_a_half_disc_cut_where_its_arc_meets_its_flat_side(tmp_path, T, clockwise):
    # the closed half disc right of x = 20 (radius 5): its joins are corners inside the turn,
    # the cavity the circular segment of radius 5 − T right of x = 20 + T, cut where the
    # offset line meets the offset circle, exactly (not on a chord of the circle)
    items = ("(20,-5) sharp arc center (20,0) radius 5 from -90 to 90 (20,5) sharp"
             if not clockwise else
             "(20,5) sharp arc center (20,0) radius 5 from 90 to -90 (20,-5) sharp")
    text = closed_model(items, T)
    rho, d = 5 - T, T
    half = math.pi * 25 / 2
    m_out = half * (20 + 4 * 5 / (3 * math.pi))
    seg = rho * rho * math.acos(d / rho) - d * math.sqrt(rho * rho - d * d)
    m_in = 20 * seg + 2 / 3 * (rho * rho - d * d) ** 1.5  # ∫ x dA of the circular segment
    row = checked(tmp_path, text)
    assert row["limit_volume"] == pytest.approx(2 * math.pi * (m_out - m_in), rel=1e-9)
    assert row["watertight"] and row["genus"] == 1
    (cavity, _, _, _, _), = load(Source("m.rsub", text)).shapes["b"]._items
    zc = math.sqrt(rho * rho - d * d)
    inner = [("seg", (20 + T, -zc), (20 + T, zc)),
             ("arc", (20, 0), rho, -math.asin(zc / rho), math.asin(zc / rho))]
    assert distance_to(inner, cavity).max() <= 1e-12 * 10
    for z in (zc, -zc):  # the two cuts, exactly
        assert np.linalg.norm(cavity - [20 + T, z], axis=1).min() <= 1e-12 * 10


def test_a_zigzag_wall_of_many_corners_by_its_pieces(tmp_path):
    # sixty sharp points, alternately turning left (the wall inside the turn: the two offset
    # bands overlap in a kite, cut) and right (outside: a sector of radius T round the
    # corner); the cross-section's moment is the bands' plus the sectors' less the kites'
    pts = np.array([(20 + (i % 2) * 2, 2 * i) for i in range(60)], dtype=float)
    T = 0.3
    text = ("profile p { " + " ".join(f"({x:g},{z:g}) sharp" for x, z in pts) + " }\n"
            f"solid s = revolve p shell {T} levels 3\n")

    def left(v):
        return np.array([-v[1], v[0]])

    tang = np.diff(pts, axis=0)
    tang /= np.linalg.norm(tang, axis=1)[:, None]
    moment = 0.0
    for i, t in enumerate(tang):
        a, b = pts[i], pts[i + 1]
        moment += polygon_moments([a, b, b + T * left(t), a + T * left(t)])[1]
    for i in range(1, len(pts) - 1):
        t_in, t_out, c = tang[i - 1], tang[i], pts[i]
        l_in, l_out = left(t_in), left(t_out)
        ang = math.acos(float(np.clip(t_in @ t_out, -1, 1)))
        if t_in[0] * t_out[1] - t_in[1] * t_out[0] > 0:
            meet = c + T * (l_in + l_out) / (1 + l_in @ l_out)
            moment -= polygon_moments([c, c + T * l_in, meet, c + T * l_out])[1]
        else:
            bis = (l_in + l_out) / np.linalg.norm(l_in + l_out)
            centroid = c[0] + 4 * T * math.sin(ang / 2) / (3 * ang) * bis[0]
            moment += 0.5 * T * T * ang * centroid
    row = checked(tmp_path, text)
    assert row["limit_volume"] == pytest.approx(2 * math.pi * moment, rel=1e-9)
    assert row["watertight"] and row["bodies"] == 1
