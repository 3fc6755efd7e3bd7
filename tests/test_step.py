"""STEP export of the smooth B-rep: exact shapes, fitted and exact B-spline profiles, surfaces,
units, round trips, and what happens without OCP."""

import math
import pathlib
import sys

import numpy as np
import pytest
from cad_extra import need
from example_models import example, example_solids, v1_example

from revsub.export import MissingDependency
from revsub.export.brep import FIT_TOLERANCE, VOLUME_TOLERANCE, occ_shape
from revsub.export.step import read_step, step_stats, write_occ_step, write_step
from revsub.kernel.profile import limit_profile
from revsub.lang.source import Source
from revsub.model import load

need("OCP")

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"

SOURCES = {
    "sphere": "profile half { circle center (0, 0) radius 7 points 8 }\n"
    "solid sphere = revolve half\n",
    "torus": "profile tube closed { circle center (30, 2) radius 10 points 6 }\n"
    "solid torus = revolve tube\n",
    "cylinder": "param r = 10\nparam h = 20\n"
    "profile side { (0, 0) (r, 0) sharp (r, h) sharp (0, h) }\n"
    "solid cylinder = revolve side\n",
    "vase": (EXAMPLES / "vase.rsub").read_text(),
    # every tension 1: the exact uniform cubic B-spline, split at the sharp point
    "free": "profile f { (0, 0) (8, 1) (12, 9) sharp (5, 14) (9, 20) (0, 22) }\n"
    "solid free = revolve f\n",
    # an open sheet with mixed tensions (fitted)
    "bell": "profile b { (10, 0) tension 2 (20, 10) (12, 25) tension 0.5 (4, 40) }\n"
    "surface bell = revolve b\n",
    # sharp poles at both ends with a tension: the curve leaves the axis with zero speed
    "lens": "profile l { (0, 0) sharp (5, 5) tension 3 (0, 10) sharp }\nsolid lens = revolve l\n",
    # a smooth closed profile with mixed tensions: one periodic fitted edge
    "ring": "profile r closed { (20, 0) tension 2 (30, -5) tension 0.3 (35, 5) (25, 10) }\n"
    "solid ring = revolve r\n",
}

R, TR, Tr = 7.0, 30.0, 10.0
CR, CH = 10.0, 20.0
EXACT = {  # volume, area, faces, the STEP surface entities
    "sphere": (4 / 3 * math.pi * R**3, 4 * math.pi * R**2, 1, ["SPHERICAL_SURFACE"]),
    "torus": (2 * math.pi**2 * TR * Tr**2, 4 * math.pi**2 * TR * Tr, 1, ["TOROIDAL_SURFACE"]),
    "cylinder": (
        math.pi * CR**2 * CH,
        2 * math.pi * CR**2 + 2 * math.pi * CR * CH,
        3,
        ["CYLINDRICAL_SURFACE", "PLANE"],
    ),
}


def shape_of(name, text=None):
    model = load(Source(f"{name}.rsub", text or SOURCES[name]))
    return model, model.shapes[name]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """name → (path, info, shape, statistics of the file read back); each written once."""
    folder = tmp_path_factory.mktemp("step")
    cache = {}

    def get(name):
        if name not in cache:
            model, shape = shape_of(name)
            path = folder / f"{name}.step"
            info = write_step(str(path), shape, units=model.units)
            cache[name] = (path, info, shape, step_stats(read_step(str(path), model.units)))
        return cache[name]

    return get


def pappus(shape, levels=(10, 11)):
    """Volume and area of the exact revolve of the limit profile: π∮x² dz and 2π∫x ds over
    the dense limit polygon (frusta), Richardson-extrapolated over two levels."""
    out = []
    p = shape.profile
    for K in levels:
        s = shape.limit_profile(K)
        a, b = (s, np.roll(s, -1, axis=0)) if p.kind == "closed" else (s[:-1], s[1:])
        x, z, x2, z2 = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
        vol = abs(math.pi * np.sum((x * x + x * x2 + x2 * x2) / 3 * (z2 - z)))
        area = math.pi * np.sum((x + x2) * np.hypot(x2 - x, z2 - z))
        out.append((vol, area))
    (v0, a0), (v1, a1) = out
    return (4 * v1 - v0) / 3, (4 * a1 - a0) / 3


def distances_to(occ, shape, levels=8, count=40):
    """Distances from limit surface points (limit profile points turned to assorted angles) to
    a TopoDS_Shape, by OCC's own extrema."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt

    s = shape.limit_profile(levels)
    pick = np.linspace(0, s.shape[0] - 1, count).astype(int) | 1  # odd: between fitted points
    pick = np.minimum(pick, s.shape[0] - 1)
    out = []
    for k, (x, z) in enumerate(s[pick]):
        phi = 0.3 + 2.1 * k
        v = BRepBuilderAPI_MakeVertex(gp_Pnt(x * math.cos(phi), x * math.sin(phi), z)).Vertex()
        out.append(BRepExtrema_DistShapeShape(v, occ).Value())
    return np.array(out)


@pytest.mark.parametrize("name", ["sphere", "torus", "cylinder"])
def test_exact_shapes_are_exact(written, name):
    path, info, _, st = written(name)
    volume, area, faces, entities = EXACT[name]
    assert st["solids"] == 1 and st["shells"] == 1 and st["valid"]
    assert st["faces"] == faces
    assert abs(st["volume"] - volume) <= 1e-9 * volume
    assert abs(st["area"] - area) <= 1e-9 * area
    text = path.read_text()
    for entity in entities:
        assert f"{entity}(" in text
    assert "B_SPLINE" not in text
    assert info["method"] == ("bspline" if name == "cylinder" else "circle")
    assert info["max_deviation"] <= 1e-13 * info["size"]


def test_vase_fitted_within_tolerance_volume_of_the_limit_profile(written):
    path, info, shape, st = written("vase")
    assert info["method"] == "fit"
    assert info["max_deviation"] <= FIT_TOLERANCE * info["size"]
    assert st["solids"] == 1 and st["valid"]
    # flat bottom and top (planes), the straight spans into the two sharp points (cones), and
    # the curved side between them, in bands of revolution
    assert st["faces"] == info["faces"] == info["edges"] <= 10
    assert info["lines"] == 4
    text = path.read_text()
    assert text.count("PLANE(") == 2
    assert text.count("CONICAL_SURFACE(") == 2
    assert text.count("SURFACE_OF_REVOLUTION(") == info["faces"] - 4
    assert "PRODUCT('vase','vase'" in text and "'revsub " in text
    volume, area = pappus(shape)
    assert abs(st["volume"] - volume) <= 1e-6 * volume
    assert abs(st["area"] - area) <= 1e-6 * area
    # independently of the exporter's own measure: limit points between the fitted ones lie on
    # the surface read back from the file
    d = distances_to(read_step(str(path)), shape)
    assert d.max() <= FIT_TOLERANCE * info["size"]


def test_tension_one_is_the_exact_bspline(written):
    path, info, shape, st = written("free")
    assert info["method"] == "bspline"
    assert info["lines"] == 2  # the straight spans into the sharp point
    assert info["max_deviation"] <= 1e-12 * info["size"]
    assert st["solids"] == 1 and st["valid"] and st["faces"] == info["faces"] == info["edges"]
    d = distances_to(read_step(str(path)), shape)
    assert d.max() <= 1e-12 * info["size"]
    volume, _ = pappus(shape)
    assert abs(st["volume"] - volume) <= 1e-6 * volume


def test_open_profile_is_a_shell(written):
    path, info, shape, st = written("bell")
    assert st["solids"] == 0 and st["shells"] == 1 and st["valid"]
    assert 1 <= st["faces"] <= 10
    assert info["max_deviation"] <= FIT_TOLERANCE * info["size"]
    assert "SHELL_BASED_SURFACE_MODEL" in path.read_text()
    _, area = pappus(shape)
    assert abs(st["area"] - area) <= 1e-6 * area


@pytest.mark.parametrize("name", ["lens", "ring"])
def test_sharp_poles_and_periodic_profiles(written, name):
    path, info, shape, st = written(name)
    assert info["method"] == "fit"
    assert info["max_deviation"] <= FIT_TOLERANCE * info["size"]
    assert st["solids"] == 1 and st["valid"] and st["faces"] == info["faces"]
    # the lens reaches each sharp pole along a straight span: a cone with its apex on the axis
    assert info["lines"] == (2 if name == "lens" else 0)
    assert path.read_text().count("CONICAL_SURFACE(") == info["lines"]
    # (the kernel's tangents at welded runs cost the square of their length: the sharp poles'
    # runs of 2^K samples make level 11 slow, so the lens is integrated at levels 6 and 7, which
    # agree with levels 8 and 9 to 2e-9)
    volume, area = pappus(shape, (6, 7) if name == "lens" else (10, 11))
    assert abs(st["volume"] - volume) <= 1e-6 * volume
    assert abs(st["area"] - area) <= 1e-6 * area


def test_smooth_pole_meets_the_axis_square():
    """A fitted π-revolve profile ends perpendicular to the axis: no cone point at the pole."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    text = "profile e { (0, 0) tension 3 (10, 2) tension 0.5 (12, 15) (6, 25) (0, 27) }\n"
    _, shape = shape_of("egg", text + "solid egg = revolve e\n")
    occ, info = occ_shape(shape)
    assert info["method"] == "fit" and info["lines"] == 0
    ends = []  # the profile's ends on the axis, with the next pole
    ex = TopExp_Explorer(occ, TopAbs_FACE)
    while ex.More():
        curve = BRepAdaptor_Surface(TopoDS.Face_s(ex.Current())).BasisCurve().BSpline()
        n = curve.NbPoles()
        ends += [(curve.Pole(e), curve.Pole(i)) for e, i in ((1, 2), (n, n - 1))]
        ex.Next()
    poles = [(pole, inner) for pole, inner in ends if pole.X() == 0.0]
    p = shape.profile
    s, _, _ = limit_profile(
        p.points, p.tensions, kind=p.kind, poles=shape.poles, ends=shape.ends, levels=3
    )
    # at the limit curve's poles
    assert sorted(pole.Z() for pole, _ in poles) == pytest.approx([s[0, 1], s[-1, 1]], abs=1e-12)
    for pole, inner in poles:
        assert inner.Z() == pole.Z() and inner.X() > 0.0  # the end tangent is radial


@pytest.mark.parametrize("name", ["sphere", "vase", "bell"])
def test_write_read_write_read_is_stable(written, tmp_path, name):
    path, _, _, st = written(name)
    again = tmp_path / "again.step"
    write_occ_step(str(again), read_step(str(path)), name=name)
    st2 = step_stats(read_step(str(again)))
    for key in ("solids", "shells", "faces", "valid"):
        assert st2[key] == st[key]
    for key in ("volume", "area"):
        assert abs(st2[key] - st[key]) <= 1e-12 * max(abs(st[key]), 1.0)


@pytest.mark.parametrize(
    "units,entity,scale",
    [
        ("in", "CONVERSION_BASED_UNIT('INCH'", 25.4),
        ("mm", "SI_UNIT(.MILLI.,.METRE.)", 1.0),
        ("cm", "SI_UNIT(.CENTI.,.METRE.)", 10.0),
        ("m", "SI_UNIT($,.METRE.)", 1000.0),
    ],
)
def test_units(tmp_path, units, entity, scale):
    text = f"units {units}\nprofile half {{ circle center (0, 0) radius 2 points 8 }}\n"
    model, shape = shape_of("ball", text + "solid ball = revolve half\n")
    assert model.units == units
    path = tmp_path / "ball.step"
    write_step(str(path), shape, units=model.units)
    assert entity in path.read_text()
    exact = 4 / 3 * math.pi * 8.0
    same = step_stats(read_step(str(path), units))
    assert abs(same["volume"] - exact) <= 1e-9 * exact  # read in its own unit: the same size
    mm = step_stats(read_step(str(path), "mm"))
    assert abs(mm["volume"] - exact * scale**3) <= 1e-9 * exact * scale**3


def test_without_ocp_names_the_extra(tmp_path, monkeypatch):
    _, shape = shape_of("sphere")
    monkeypatch.setitem(sys.modules, "OCP.Message", None)  # `from OCP.Message import` fails
    path = tmp_path / "s.step"
    with pytest.raises(MissingDependency, match=r"revsub\[cad\]"):
        write_step(str(path), shape)
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    import revsub.export.step as step

    _, shape = shape_of("sphere")
    path = tmp_path / "s.step"
    path.write_text("old")

    def broken(units):
        raise step.StepError("boom")

    monkeypatch.setattr(step, "_set_units", broken)
    with pytest.raises(step.StepError):
        write_step(str(path), shape)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["s.step"]


# ---------------------------------------------------------------------------------------------
# Sharp points, OCC's default volume, compact fits, and the B-rep against the mesh
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_the_span_into_a_sharp_point_is_straight(seed):
    """Control points …, a, p, p, p, b, …: the limit curve from the first copy of p to the middle
    one lies on the line a p, whatever the tensions (it depends on a, p, p, p only), and the
    span before it does not."""
    rng = np.random.default_rng(seed)
    pts = np.array([[0, 0], [10, 1], [14, 8], [9, 14], [12, 20], [0, 24]], float)
    pts[1:-1] += rng.uniform(-1, 1, (4, 2))
    k = 2 + seed % 3  # the sharp point
    points = np.insert(pts, [k, k], pts[k], axis=0)
    tensions = rng.uniform(-0.5, 6.0, points.shape[0] - 1)
    s, par, corners = limit_profile(
        points, tensions, kind="axis", poles="pi", ends="interpolate", levels=7
    )
    (c,) = corners
    p, size = s[c], np.ptp(s, axis=0).max()
    u = par[c]  # the middle copy
    for a, lo, hi in ((pts[k - 1], u - 1, u), (pts[k + 1], u, u + 1)):
        d = (a - p) / np.linalg.norm(a - p)
        off = np.abs((s - p) @ np.array([-d[1], d[0]]))
        on = (par >= lo) & (par <= hi)
        assert off[on].max() <= 1e-13 * size
        further = (par > lo - 1) & (par < lo) if lo < u else (par > hi) & (par < hi + 1)
        assert off[further].max() > 1e-3 * size


@pytest.mark.parametrize("name", ["vase", "knob", "goblet", "wineglass", "pawn", "bowl"])
def test_crease_circles_lie_between_faces_of_straight_lines(name):
    """The circle traced by a sharp point separates a plane, cone or cylinder from its
    neighbour: the curved faces end where the limit curve is regular, not at the corner."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Circle, GeomAbs_Cone, GeomAbs_Cylinder, GeomAbs_Plane
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape

    shape = v1_example(name)
    occ, _ = occ_shape(shape)
    pts = np.asarray(shape.profile.points)
    sharp = {
        (float(pts[i][0]), float(pts[i][1]))
        for i in range(1, len(pts) - 1)
        if np.array_equal(pts[i - 1], pts[i])
        and np.array_equal(pts[i], pts[i + 1])
        and pts[i][0] > 0
    }
    faces_of = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(occ, TopAbs_EDGE, TopAbs_FACE, faces_of)
    found = set()
    for i in range(1, faces_of.Extent() + 1):
        curve = BRepAdaptor_Curve(TopoDS.Edge_s(faces_of.FindKey(i)))
        if curve.GetType() != GeomAbs_Circle:
            continue
        circle = curve.Circle()
        key = (round(circle.Radius(), 9), round(circle.Location().Z(), 9))
        if key not in {(round(x, 9), round(z, 9)) for x, z in sharp}:
            continue
        found.add(key)
        kinds = {BRepAdaptor_Surface(TopoDS.Face_s(f)).GetType() for f in faces_of.FindFromIndex(i)}
        assert kinds <= {GeomAbs_Plane, GeomAbs_Cone, GeomAbs_Cylinder}
    assert len(found) == len(sharp) > 0


@pytest.mark.parametrize("stem,name", example_solids())
def test_occ_default_volume_is_accurate(stem, name):
    """OCC's default volume (BRepGProp.VolumeProperties_s: what build123d and CadQuery report)
    integrates a face of revolution with one 18-point Gauss rule along its profile edge; the
    curved runs are cut into edges on which that rule is accurate."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    model = load(Source.from_file(str(EXAMPLES / f"{stem}.rsub")))
    occ, info = occ_shape(model.shapes[name])
    default, accurate = GProp_GProps(), GProp_GProps()
    BRepGProp.VolumeProperties_s(occ, default)
    BRepGProp.VolumePropertiesGK_s(occ, accurate, 1e-10, True)
    assert info["volume_error"] <= VOLUME_TOLERANCE
    assert abs(default.Mass() - accurate.Mass()) <= 1e-6 * accurate.Mass()
    assert info["max_deviation"] <= FIT_TOLERANCE * info["size"]


def test_one_edge_per_run_on_request(tmp_path):
    """volume_tolerance=None: the fewest faces, one per straight or curved run (and OCC's default
    volume as it comes)."""
    shape = v1_example("goblet")
    occ, info = occ_shape(shape, volume_tolerance=None)
    default, default_info = occ_shape(shape)
    assert info["faces"] == info["edges"] == 3  # the flat foot, its edge's cone, the rest
    assert info["lines"] == 2 and math.isnan(info["volume_error"])
    assert default_info["faces"] > 3
    st, st_default = step_stats(occ), step_stats(default)
    assert st["valid"] and st["volume"] == pytest.approx(st_default["volume"], rel=1e-9)
    few, many = tmp_path / "few.step", tmp_path / "many.step"
    write_step(str(few), shape, volume_tolerance=None)
    write_step(str(many), shape)
    assert step_stats(read_step(str(few)))["faces"] == 3
    assert step_stats(read_step(str(many)))["faces"] == default_info["faces"]
    assert few.stat().st_size < many.stat().st_size


def test_fits_are_compact():
    """Least-squares fits with knots where the curve needs them (no longer a knot at every
    limit point of some level): the bottle had 1921, the vase 321."""
    for name, most in (("bottle", 200), ("vase", 120), ("knob", 200), ("pawn", 300)):
        _, info = occ_shape(v1_example(name))
        assert info["method"] == "fit" and info["knots"] <= most, (name, info["knots"])
        assert info["max_deviation"] <= FIT_TOLERANCE * info["size"]


@pytest.mark.parametrize("name", ["vase", "knob"])
def test_mesh_vertices_lie_on_the_brep(name):
    """The level-6 mesh's vertices are exact limit points: OCC's own distance to the B-rep's
    shell (as `revsub compare` measures it) is within the deviation brep measures, also next to
    the sharp points, where the limit curve's speed goes to 0 (a curved face reaching a corner
    there made OCC's extrema miss the face and report the neighbouring plane, 1.2e-7 of the
    vase's size away)."""
    from revsub.export.exact import distances, measure

    shape = v1_example(name, levels=6)
    occ, info = occ_shape(shape)
    vertices = np.asarray(shape.mesh().vertices)
    pick = np.unique(np.linspace(0, len(vertices) - 1, 400).astype(np.int64))
    r = np.hypot(vertices[:, 0], vertices[:, 1])
    pts = np.asarray(shape.profile.points)
    for i in range(1, len(pts) - 1):
        if np.array_equal(pts[i - 1], pts[i]) and np.array_equal(pts[i], pts[i + 1]):
            near = np.hypot(r - pts[i][0], vertices[:, 2] - pts[i][1])
            pick = np.union1d(pick, np.argsort(near)[:400:4])
    d = distances(measure(occ), vertices[pick])
    assert d.max() <= info["max_deviation"] + 1e-12 * info["size"]
    assert d.max() <= FIT_TOLERANCE * info["size"]


@pytest.mark.parametrize("name", ["vase", "goblet", "bottle", "teacup", "pawn"])
def test_limit_points_between_the_measured_ones(name):
    """Level-11 limit points between brep's measured (level-9) ones are within tolerance of the
    surface too."""
    shape = example(name)
    occ, info = occ_shape(shape)
    d = distances_to(occ, shape, levels=11, count=60)
    assert d.max() <= FIT_TOLERANCE * info["size"]


@pytest.mark.parametrize("tension", [-1.0, -0.9, -0.6, 6.0])
def test_extreme_tensions_fit_within_the_tolerance(tmp_path, tension):
    """Tensions near -1 bend the limit curve sharply; the fit refines from finer limit points."""
    from revsub.lang.source import Source
    from revsub.model import load

    text = f"profile o {{ (0,0) (5,5) tension {tension} (5,10) (0,12) }}\nsolid s = revolve o\n"
    shape = load(Source("t.rsub", text)).shapes["s"]
    path = tmp_path / "t.step"
    info = write_step(str(path), shape)
    assert info["max_deviation"] <= 1e-8 * info["size"]
    stats = step_stats(read_step(str(path)))
    assert stats["solids"] == 1 and stats["valid"]


@pytest.mark.parametrize("name", ["vase", "goblet", "pawn", "bottle"])
def test_limit_measures_agree_with_the_smooth_brep(name):
    """`check`'s limit_volume and limit_area (revsub's own extrapolation from exact limit
    points) against OCC's Gauss-Kronrod measures of the smooth B-rep (fitted to 1e-8 of the
    size): two independent computations of the exact surface's measures."""
    shape = example(name)
    v, a = shape.limit_measures
    stats = step_stats(occ_shape(shape)[0])
    assert v == pytest.approx(stats["volume"], rel=1e-9)
    assert a == pytest.approx(stats["area"], rel=1e-9)
