"""Real parts made of lines and exact arcs (examples/knob, teacup, bearing_race): their volumes
computed independently, in closed form, from the exact pieces of their profiles — Green's
theorem V = π ∮ x² dz on lines and circular arcs, with the fillets of ``round`` constructed
here from their definition (the circle of radius R tangent to both edges) — against the mesh's
``limit_volume`` (≤ 1e-9) and the STEP B-rep's volume (≤ 1e-7), and the B-rep's faces checked
to be analytic (planes, cylinders, cones, spheres, tori)."""

import math

import numpy as np
import pytest

from tests.example_models import EXAMPLES

# -- exact pieces --------------------------------------------------------------------------


def line_integral(p, q) -> float:
    """∫ x² dz along the segment p → q."""
    (x0, z0), (x1, z1) = p, q
    return (z1 - z0) * (x0 * x0 + x0 * x1 + x1 * x1) / 3.0


def arc_integral(cx, cz, r, t0, t1) -> float:
    """∫ x² dz along x = cx + r cos t, z = cz + r sin t, t from t0 to t1 (radians)."""
    def F(t):
        return (cx * cx * r * math.sin(t) + 2 * cx * r * r * (t / 2 + math.sin(2 * t) / 4)
                + r**3 * (math.sin(t) - math.sin(t) ** 3 / 3))
    return F(t1) - F(t0)


def fillet(u, v, w, R):
    """The fillet of radius R at corner v between edges to u and to w: (t1, centre, t2), by
    intersecting the two edge lines offset by R towards the inside of the corner."""
    u, v, w = (np.asarray(p, dtype=float) for p in (u, v, w))
    d1, d2 = (u - v) / np.linalg.norm(u - v), (w - v) / np.linalg.norm(w - v)
    side = np.sign(d1[0] * d2[1] - d1[1] * d2[0])
    n1 = side * np.array([-d1[1], d1[0]])   # normal of edge 1 towards edge 2's side
    n2 = -side * np.array([-d2[1], d2[0]])
    # centre: v + R n1 + s d1 = v + R n2 + t d2
    A = np.column_stack([d1, -d2])
    s, _ = np.linalg.solve(A, R * (n2 - n1))
    c = v + R * n1 + s * d1
    t1 = c - R * n1
    t2 = c - R * n2
    return t1, c, t2


def boundary_volume(path) -> float:
    """|π ∮ x² dz| of a closed boundary given as ("line", p, q) and ("arc", c, r, t0, t1)."""
    total = 0.0
    for seg in path:
        if seg[0] == "line":
            total += line_integral(seg[1], seg[2])
        else:
            _, c, r, t0, t1 = seg
            total += arc_integral(c[0], c[1], r, t0, t1)
    return abs(math.pi * total)


def rounded_polygon(corners, radii, closed):
    """The boundary of a polygon whose corners i have fillets radii[i] (0: a plain corner):
    [("line", …), ("arc", …)], closed along the axis for an open (axis) polygon."""
    n = len(corners)
    ends = []  # (entry point, arc or None, exit point) at each corner
    for i, v in enumerate(corners):
        R = radii[i]
        if R == 0 or (not closed and i in (0, n - 1)):
            ends.append((np.asarray(v, float), None, np.asarray(v, float)))
            continue
        t1, c, t2 = fillet(corners[i - 1], v, corners[(i + 1) % n], R)
        a0 = math.atan2(t1[1] - c[1], t1[0] - c[0])
        a1 = math.atan2(t2[1] - c[1], t2[0] - c[0])
        # the short way round (a fillet turns by less than 180 degrees)
        while a1 - a0 > math.pi:
            a1 -= 2 * math.pi
        while a0 - a1 > math.pi:
            a1 += 2 * math.pi
        ends.append((t1, ("arc", c, R, a0, a1), t2))
    path = []
    for i in range(n if closed else n - 1):
        path.append(("line", ends[i][2], ends[(i + 1) % n][0]))
        if ends[(i + 1) % n][1] is not None:
            path.append(ends[(i + 1) % n][1])
    if not closed:
        path.append(("line", ends[-1][2], ends[0][0]))  # the axis
    return path


# -- the parts, from their params -----------------------------------------------------------------

def knob_volume(h=25, r=16, base_r=9, base_t=2, neck_r=6, head_t=10, edge=4):
    zh = h - head_t
    corners = [(0, 0), (base_r, 0), (base_r, base_t), (neck_r, base_t), (neck_r, zh), (r, zh),
               (r, h), (0, h)]
    radii = [0, 0.5, 0.5, 1.5, 1.5, 1, edge, 0]
    return boundary_volume(rounded_polygon(corners, radii, closed=False))


def teacup_volume(r=38, h=52, wall=3, foot_r=22, base=5, bend=60):
    zt = h - wall / 2
    a0 = -math.asin((zt - base - 2) / bend)
    a1 = -math.asin((zt - base - 3) / (bend - wall))
    cx = r - bend
    start = (cx + bend * math.cos(a0), zt + bend * math.sin(a0))
    inner_end = (cx + (bend - wall) * math.cos(a1), zt + (bend - wall) * math.sin(a1))
    xi = inner_end[0]
    # the foot: corners (0,0), (foot_r, 0) R1, (foot_r, base) R1, then the outer arc's start
    foot = rounded_polygon([(0, 0), (foot_r, 0), (foot_r, base), start], [0, 1, 1, 0],
                           closed=False)[:-1]  # without the closing axis line
    t1, c, t2 = fillet(inner_end, (xi, base), (0, base), 2.5)
    a_in = math.atan2(t1[1] - c[1], t1[0] - c[0])
    a_out = math.atan2(t2[1] - c[1], t2[0] - c[0])
    path = [*foot,
            ("arc", (cx, zt), bend, a0, 0.0),
            ("arc", (r - wall / 2, zt), wall / 2, 0.0, math.pi),
            ("arc", (cx, zt), bend - wall, 0.0, a1),
            ("line", inner_end, t1),
            ("arc", c, 2.5, a_in, a_out),
            ("line", t2, (0, base)),
            ("line", (0, base), (0, 0))]
    return boundary_volume(path)


def race_volume(D=47, B=14, shoulder=20.5, pitch=16.75, groove=4.13, edge=0.6):
    a = math.acos((shoulder - pitch) / groove)
    top = (shoulder, B / 2 + groove * math.sin(a))
    bottom = (shoulder, B / 2 - groove * math.sin(a))
    corners = [(shoulder, 0), (D / 2, 0), (D / 2, B), (shoulder, B)]
    # the rounded corners: the previous/next points of the first and last corner are the
    # groove's ends
    pts = [bottom, *corners, top]
    path = rounded_polygon(pts, [0, edge, edge, edge, edge, 0], closed=False)[:-1]
    path.append(("arc", (pitch, B / 2), groove, a, -a))
    return boundary_volume(path)


PARTS = {"knob": knob_volume, "teacup": teacup_volume, "bearing_race": race_volume}


@pytest.mark.parametrize("name", sorted(PARTS))
def test_limit_volume_is_the_exact_volume(name):
    shape = next(iter(_model(name).shapes.values()))
    volume, _ = shape.limit_measures
    assert volume == pytest.approx(PARTS[name](), rel=1e-9)


@pytest.mark.parametrize("name", sorted(PARTS))
def test_mesh_volume_converges_to_it(name):
    """The mesh is inscribed: below the exact volume, and within its deviation of it."""
    from revsub.solid import TriMesh, check_result

    shape = next(iter(_model(name).shapes.values()))
    mesh = TriMesh.from_revolved(shape.mesh())
    report = check_result(mesh, solid=True, genus=shape.genus, size=shape.size)
    exact = PARTS[name]()
    assert report.volume < exact * (1 + 1e-12)
    assert report.volume == pytest.approx(exact, rel=2e-3)


def test_the_volume_follows_the_params():
    from revsub.lang.source import Source
    from revsub.model import load

    m = load(Source.from_file(str(EXAMPLES / "knob.rsub")), {"edge": 2.5, "r": 18})
    assert m.shapes["knob"].limit_measures[0] == pytest.approx(knob_volume(edge=2.5, r=18),
                                                               rel=1e-9)


def _model(name):
    from revsub.lang.source import Source
    from revsub.model import load

    return load(Source.from_file(str(EXAMPLES / f"{name}.rsub")))


# -- STEP --------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(PARTS))
def test_step_is_exact_lines_and_arcs(name):
    from tests.cad_extra import need

    need("OCP")
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepGProp import BRepGProp
    from OCP.GeomAbs import GeomAbs_SurfaceType as T
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    from revsub.export.brep import occ_shape

    shape = next(iter(_model(name).shapes.values()))
    solid, info = occ_shape(shape)
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid, props)  # OCC's default, what CAD tools report
    assert props.Mass() == pytest.approx(PARTS[name](), rel=1e-7)
    from OCP.GeomAbs import GeomAbs_CurveType as C

    kinds = set()
    ex = TopExp_Explorer(solid, TopAbs_FACE)
    while ex.More():
        surface = BRepAdaptor_Surface(TopoDS.Face_s(ex.Current()))
        kind = surface.GetType()
        if kind == T.GeomAbs_SurfaceOfRevolution:
            # OCC names no torus whose centre circle would cross the axis (the teacup's walls,
            # arcs about a centre at x < 0): it is the revolve of an exact circle all the same
            assert surface.BasisCurve().GetType() == C.GeomAbs_Circle
            kind = T.GeomAbs_Torus
        kinds.add(kind)
        ex.Next()
    assert kinds <= {T.GeomAbs_Plane, T.GeomAbs_Cylinder, T.GeomAbs_Cone, T.GeomAbs_Sphere,
                     T.GeomAbs_Torus}, kinds
    assert T.GeomAbs_Torus in kinds
    assert info["max_deviation"] <= 1e-12 * info["size"]
