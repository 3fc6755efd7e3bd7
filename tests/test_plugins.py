"""The build123d and CadQuery plugins: revsub solids as parts, combined, filleted, exported to
STEP and read back; params, solid choice, units and located errors; the examples and the code
of docs/plugins.md run; and revsub itself never imports a CAD package."""

import math
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from cad_extra import need

bd = need("build123d")
cq = need("cadquery")
import revsub.build123d as rb  # noqa: E402
import revsub.cadquery as rc  # noqa: E402
from revsub.lang.source import RsubError  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
PI = math.pi

#: an exact sphere of radius r (a `circle` profile: the B-rep is a Geom_SphericalSurface)
BALL = """
units mm
param r = 10
profile ball { circle center (0, 0) radius r points 8 }
solid ball = revolve ball
"""
#: two solids: the sphere and an exact torus
TWO = (
    BALL
    + """
param R = 30
param t = 5
profile tube closed { circle center (R, 0) radius t points 12 }
solid ring = revolve tube segments 16
"""
)
BALL_VOLUME = 4 / 3 * PI * 1000


def volume(shape) -> float:
    """Accurate volume (Gauss–Kronrod, 1e-9): OCC's default integration is off by ~1e-3 on
    fitted B-spline faces."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumePropertiesGK_s(shape.wrapped, props, 1e-9, True)
    return props.Mass()


def valid_step(path) -> "bd.Shape":
    """Read a STEP file back with build123d; it must hold one valid solid."""
    from OCP.BRepCheck import BRepCheck_Analyzer

    shape = bd.import_step(path)
    assert len(shape.solids()) == 1
    assert shape.is_valid and BRepCheck_Analyzer(shape.wrapped).IsValid()
    return shape


def limit_volume(text: str, name: str, *, below: float = math.inf, levels: int = 10) -> float:
    """The volume of revolving the limit profile (its level-`levels` limit points, closed along
    the axis), the part below z = `below` only."""
    import numpy as np

    from revsub.kernel.profile import limit_profile
    from revsub.lang.source import Source
    from revsub.model import load

    sh = load(Source("v", text)).shapes[name]
    s, _, _ = limit_profile(
        sh.profile.points,
        sh.profile.tensions,
        kind=sh.profile.kind,
        poles=sh.poles,
        ends=sh.ends,
        levels=levels,
    )
    clipped = []  # the closed polygon clipped to z <= below (Sutherland–Hodgman)
    for a, b in zip(s, np.roll(s, -1, axis=0), strict=True):
        if a[1] <= below:
            clipped.append(a)
        if (a[1] - below) * (b[1] - below) < 0:
            t = (below - a[1]) / (b[1] - a[1])
            clipped.append(a + t * (b - a))
    c = np.array(clipped)
    r, z = np.append(c[:, 0], c[0, 0]), np.append(c[:, 1], c[0, 1])
    return abs(float(np.sum(PI / 3 * np.diff(z) * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2))))


# ---------------------------------------------------------------------------------------------
# build123d
# ---------------------------------------------------------------------------------------------


def test_box_joined_with_a_ball_has_the_exact_volume():
    with bd.BuildPart() as part:
        bd.Box(20, 20, 20, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MAX))
        ball = rb.RevsubPart(BALL)  # centred on the box's top face: half of it inside
    exact = 20**3 + BALL_VOLUME / 2
    assert isinstance(ball, bd.BasePartObject) and ball.brep["method"] == "circle"
    assert len(part.part.solids()) == 1 and part.part.is_valid
    assert part.part.volume == pytest.approx(exact, rel=1e-4)
    assert volume(part.part) == pytest.approx(exact, rel=1e-9)


def test_algebra_mode():
    box = bd.Box(20, 20, 20, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MAX))
    ball = rb.RevsubPart(BALL)
    assert (box + ball).volume == pytest.approx(8000 + BALL_VOLUME / 2, rel=1e-9)
    assert (box - ball).volume == pytest.approx(8000 - BALL_VOLUME / 2, rel=1e-9)
    assert (box & ball).volume == pytest.approx(BALL_VOLUME / 2, rel=1e-9)
    moved = bd.Pos(0, 0, 30) * ball
    assert moved.center().Z == pytest.approx(30, abs=1e-9)
    assert (box + moved).volume == pytest.approx(8000 + BALL_VOLUME, rel=1e-9)


def test_subtracted_from_a_cylinder_filleted_and_exported_to_step(tmp_path):
    # a spherical dimple: exact surfaces throughout
    with bd.BuildPart() as dimple:
        bd.Cylinder(20, 20, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MAX))
        rb.RevsubPart(BALL, mode=bd.Mode.SUBTRACT)
    assert dimple.part.volume == pytest.approx(PI * 400 * 20 - BALL_VOLUME / 2, rel=1e-9)
    # the vase (a fitted B-spline surface) cut into a cylinder, and its rim filleted
    vase = (EXAMPLES / "vase.rsub").read_text()
    with bd.BuildPart() as cup:
        bd.Cylinder(40, 30, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MAX))
        with bd.Locations((0, 0, -30)):
            rb.RevsubPart(EXAMPLES / "vase.rsub", mode=bd.Mode.SUBTRACT)
        before = volume(cup.part)
        top = cup.edges().group_by(bd.Axis.Z)[-1]  # the cylinder's rim and the vase's
        rim = top.sort_by(bd.SortBy.LENGTH)[0]
        assert rim.geom_type == bd.GeomType.BSPLINE  # a plane meeting the revsub face
        bd.fillet(rim, 1.5)
    # the cylinder less the vase's part below its top (z < 30 in the vase's own coordinates)
    exact = PI * 40**2 * 30 - limit_volume(vase, "vase", below=30)
    assert before == pytest.approx(exact, rel=1e-7)
    after = volume(cup.part)
    assert cup.part.is_valid and len(cup.part.solids()) == 1
    # rounding the rim (length ~105 mm) with 1.5 mm removes less than 1.5² · 105
    assert 0 < before - after < 1.5**2 * rim.length
    path = tmp_path / "cup.step"
    assert bd.export_step(cup.part, path)
    back = valid_step(path)
    # OCC's fillet states its own edge tolerance (1.5e-5 here, against 1e-7 for revsub's faces),
    # and the STEP reader's healing re-fits the fillet face's boundary within it: the volume read
    # back may move by that tolerance over the fillet face (rim length x quarter circle), and a
    # rounding-level change of the vase's fit moved it by 0.2-2.4e-9 relative. revsub's own
    # B-rep round-trips to 1e-12 (test_step).
    from OCP.ShapeAnalysis import ShapeAnalysis_ShapeTolerance
    from OCP.TopAbs import TopAbs_EDGE

    stated = ShapeAnalysis_ShapeTolerance().Tolerance(cup.part.wrapped, 1, TopAbs_EDGE)
    assert stated < 1e-4
    assert abs(volume(back) - after) <= stated * rim.length * 1.5 * PI / 2


def test_modes_and_locations_in_a_builder():
    with bd.BuildPart() as two:
        with bd.Locations((-30, 0, 0), (30, 0, 0)):
            rb.RevsubPart(BALL)
    assert len(two.part.solids()) == 2
    assert two.part.volume == pytest.approx(2 * BALL_VOLUME, rel=1e-9)
    with bd.BuildPart() as upper:
        bd.Box(30, 30, 30, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN))
        rb.RevsubPart(BALL, mode=bd.Mode.INTERSECT)
    assert upper.part.volume == pytest.approx(BALL_VOLUME / 2, rel=1e-9)
    with bd.BuildPart() as private:
        bd.Box(30, 30, 30)
        rb.RevsubPart(BALL, mode=bd.Mode.PRIVATE)
    assert private.part.volume == pytest.approx(30**3, rel=1e-12)


def test_params_solid_and_attributes():
    ring = rb.RevsubPart(TWO, solid="ring", params={"R": 40, "t": 4})
    assert ring.solid_name == "ring" and ring.label == "ring"
    assert ring.params == {"R": 40, "t": 4}
    assert ring.source == TWO and ring.units == "mm" and ring.mm_per_unit == 1.0
    assert ring.mode == bd.Mode.ADD and ring.align is None and ring.rotation == bd.Rotation()
    assert volume(ring) == pytest.approx(2 * PI**2 * 40 * 4**2, rel=1e-9)
    ball = rb.RevsubPart(TWO, solid="ball", params={"r": 7}, mode=bd.Mode.PRIVATE)
    assert ball.mode == bd.Mode.PRIVATE
    assert ball.volume == pytest.approx(4 / 3 * PI * 343, rel=1e-9)
    # rotation and align as for build123d's parts
    vase = rb.RevsubPart(EXAMPLES / "vase.rsub", rotation=(90, 0, 0))
    bb = vase.bounding_box()
    assert bb.size.Y == pytest.approx(50, abs=1e-3) and bb.size.Z < 50
    top = rb.RevsubPart(BALL, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN))
    assert top.bounding_box().min.Z == pytest.approx(0, abs=1e-6)
    assert top.align == (bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN)


def test_sources_a_path_a_str_path_or_text(tmp_path, monkeypatch):
    f = tmp_path / "ball.rsub"
    f.write_text(BALL)
    monkeypatch.chdir(tmp_path)
    for source in (f, str(f), "ball.rsub", BALL, BALL.replace("\n", "\r\n")):
        assert rb.RevsubPart(source).volume == pytest.approx(BALL_VOLUME, rel=1e-9)
    with pytest.raises(RsubError, match=r"nosuch\.rsub: error: cannot read"):
        rb.RevsubPart("nosuch.rsub")
    with pytest.raises(TypeError):
        rb.RevsubPart(b"units mm")


@pytest.mark.parametrize("units, scale", [("mm", 1.0), ("cm", 10.0), ("m", 1000.0), ("in", 25.4)])
def test_units_become_millimetres(units, scale):
    part = rb.RevsubPart(BALL.replace("units mm", f"units {units}"), params={"r": 1})
    assert part.units == units and part.mm_per_unit == scale
    assert part.bounding_box().max.Z == pytest.approx(scale, rel=1e-9)
    assert part.volume == pytest.approx(4 / 3 * PI * scale**3, rel=1e-9)
    assert part.is_valid
    assert rc.solid(BALL.replace("units mm", f"units {units}"), params={"r": 1}).Volume() == (
        pytest.approx(4 / 3 * PI * scale**3, rel=1e-9)
    )


def test_a_bad_model_raises_a_located_rsub_error(tmp_path):
    bad = tmp_path / "bad.rsub"
    bad.write_text(
        "units mm\nparam r = 10\nprofile p { (0, 0) (r, 0) tension -3 (0, r) }\n"
        "solid s = revolve p\n"
    )
    with pytest.raises(RsubError) as info, bd.BuildPart():
        rb.RevsubPart(bad)
    text = info.value.render()
    assert text.startswith(f"{bad}:3:27: error: tension must be at least -1 (got -3)")
    assert text.splitlines()[2] == " " * 26 + "^~~~~~~~~~"
    assert info.value.diagnostics[0].span.line == 3
    typo = "param width = 2\nprofile p { (0, 0) (widht, 0) (0, 1) }\nsolid s = revolve p\n"
    with pytest.raises(RsubError, match=r"<string>:2:\d+: error: unknown name 'widht'"):
        rb.RevsubPart(typo)


def test_params_and_solid_errors():
    with pytest.raises(RsubError, match=r"'rr' is not a param of this model \(did you mean 'r'"):
        rb.RevsubPart(BALL, params={"rr": 3})
    with pytest.raises(RsubError, match="finite"):
        rb.RevsubPart(BALL, params={"r": math.inf})
    with pytest.raises(TypeError):
        rb.RevsubPart(BALL, params={"r": "3"})
    with pytest.raises(RsubError, match=r"several solids \(ball, ring\); pick one with solid="):
        rb.RevsubPart(TWO)
    with pytest.raises(
        RsubError,
        match=r"solid='rng': no solid of that name \(did you mean "
        r"'ring'\?\); the model has ball, ring",
    ):
        rb.RevsubPart(TWO, solid="rng")
    shade = "profile lip { (20, 0) (24, 10) (18, 20) }\nsurface shade = revolve lip\n"
    with pytest.raises(
        RsubError,
        match=r"<string>:2:1: error: solid='shade': 'shade' is a "
        "surface",
    ):
        rb.RevsubPart(shade, solid="shade")
    with pytest.raises(RsubError, match=r"no solid \(only the surface shade"):
        rb.RevsubPart(shade)


def test_revolve_points():
    # a cylinder: straight pieces between sharp corners, exact
    pts = [(0, 0), (10, 0), (10, 20), (0, 20)]
    cyl = rb.revolve_points(pts, sharp=[1, 2])
    assert isinstance(cyl, rb.RevsubPart) and cyl.label == "revolved"
    assert cyl.brep["lines"] == 3
    assert cyl.volume == pytest.approx(PI * 100 * 20, rel=1e-12)
    # the same from Vectors, and from a half-section outline drawn on Plane.XZ
    vecs = [bd.Vector(x, 0, z) for x, z in pts]
    assert rb.revolve_points(vecs, sharp=[1, -2]).volume == pytest.approx(cyl.volume, rel=1e-12)
    with bd.BuildLine(bd.Plane.XZ) as outline:
        bd.Polyline(*pts, close=True)
    assert rb.rsub_text(outline.line, sharp=[1, 2]) == rb.rsub_text(pts, sharp=[1, 2])
    wire = bd.Polyline(*[(x, 0, z) for x, z in pts])  # algebra mode: a Wire, open
    assert rb.revolve_points(wire, sharp=[1, 2]).volume == pytest.approx(cyl.volume, rel=1e-12)
    # a ring: tension 0 on a square traces a circle of radius 5·sqrt(2)/(pi/2)
    ring = rb.revolve_points([(25, -5), (35, -5), (35, 5), (25, 5)], tensions=0)
    assert "closed" in ring.source and ring.brep["method"] == "fit"
    assert volume(ring) == pytest.approx(12000, rel=1e-6)  # 2 pi^2 · 30 · 200/pi^2
    # per-segment tensions and coordinates reach the model exactly
    text = rb.rsub_text([(0, 0), (0.1 + 0.2, 1 / 3), (0, 1)], tensions=[2.5, 1])
    assert text.splitlines()[3:6] == [
        "    (0.0, 0.0) tension 2.5  # points[0]",
        "    (0.30000000000000004, 0.3333333333333333)  # points[1]",
        "    (0.0, 1.0)  # points[2]",
    ]
    from revsub.lang.source import Source
    from revsub.model import load

    profile = load(Source("t", text)).profiles["revolved"]
    assert profile.points[1].tolist() == [0.1 + 0.2, 1 / 3]
    assert profile.tensions.tolist() == [2.5, 1.0]
    # it is a RevsubPart: it works in a builder with a mode
    with bd.BuildPart() as part:
        bd.Cylinder(15, 20, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN))
        rb.revolve_points(pts, sharp=[1, 2], mode=bd.Mode.SUBTRACT)
    assert part.part.volume == pytest.approx(PI * (225 - 100) * 20, rel=1e-9)


def test_revolve_points_errors():
    with pytest.raises(RsubError) as info:
        rb.revolve_points([(0, 0), (10, 0), (10, 20), (0, 20)], tensions=[1, -3, 1])
    lines = info.value.render().splitlines()
    assert re.match(r"<string>:5:\d+: error: tension must be at least -1", lines[0])
    assert lines[1].endswith("# points[1]")  # the point is named in the shown line
    with pytest.raises(RsubError, match="touches the axis"):
        rb.revolve_points([(0, 0), (10, 0), (0, 5), (10, 10), (0, 10)])
    with pytest.raises(ValueError, match="3 given for 4 segments"):
        rb.revolve_points([(25, 0), (35, 0), (30, 5), (28, 4)], tensions=[1, 1, 1])
    with pytest.raises(ValueError, match="off the XZ plane"):
        rb.revolve_points([(0, 0, 0), (10, 1, 0), (0, 0, 10)])
    with pytest.raises(ValueError, match="straight edges only"):
        rb.revolve_points(bd.Spline((0, 0, 0), (10, 0, 5), (0, 0, 10)))
    with pytest.raises(ValueError, match="no point 7"):
        rb.revolve_points([(0, 0), (10, 0), (0, 5)], sharp=[7])
    # arguments of the wrong kind are named, not taken for something else
    with pytest.raises(TypeError, match="closed must be True or False, not 'yes'"):
        rb.revolve_points([(10, 0), (12, 0), (11, 2)], closed="yes")
    with pytest.raises(TypeError, match="fewest_faces must be True or False"):
        rb.RevsubPart(BALL, fewest_faces="no")
    with pytest.raises(TypeError, match="mode must be a build123d Mode"):
        rb.RevsubPart(BALL, mode="add")
    with pytest.raises(ValueError, match="combine must be"):
        cq.Workplane("XY").revsub(BALL, combine="union")


# ---------------------------------------------------------------------------------------------
# CadQuery
# ---------------------------------------------------------------------------------------------


def core(radius: float, r: float) -> float:
    """The volume of the upper half of a ball of radius `radius` that lies inside a cylinder of
    radius r about its vertical axis: the integral of 2 pi rho sqrt(radius² - rho²), 0..r."""
    return 2 * PI / 3 * (radius**3 - (radius**2 - r**2) ** 1.5)


def test_workplane_revsub_between_other_operations():
    part = (
        cq.Workplane("XY")
        .box(30, 30, 10)
        .faces(">Z")
        .workplane()
        .revsub(BALL, params={"r": 5})  # half a ball on the top face, fused
        .faces("<Z")
        .workplane()
        .hole(2)  # through the box and the ball
    )
    solids = part.solids().vals()
    assert len(solids) == 1 and solids[0].isValid()
    exact = 30 * 30 * 10 + 2 / 3 * PI * 125 - PI * 10 - core(5, 1)
    assert part.val().Volume() == pytest.approx(exact, rel=1e-9)
    bb = part.val().BoundingBox()
    assert bb.zmax == pytest.approx(5 + math.sqrt(24), abs=1e-6)  # the hole takes the top


def test_combine_both_ways_and_cut():
    base = cq.Workplane("XY").box(30, 30, 10).faces(">Z").workplane()
    fused = base.revsub(BALL, params={"r": 5})
    assert len(fused.vals()) == 1
    assert fused.val().Volume() == pytest.approx(9000 + 2 / 3 * PI * 125, rel=1e-9)
    alone = base.revsub(BALL, params={"r": 5}, combine=False)
    assert len(alone.vals()) == 1 and isinstance(alone.val(), cq.Solid)
    assert alone.val().Volume() == pytest.approx(4 / 3 * PI * 125, rel=1e-9)
    assert alone.val().Center().z == pytest.approx(5, abs=1e-9)  # at the top face's centre
    cut = base.revsub(BALL, params={"r": 5}, combine="cut")
    assert cut.val().Volume() == pytest.approx(9000 - 2 / 3 * PI * 125, rel=1e-9)


def test_one_solid_at_each_point_on_the_stack_or_at_the_origin():
    corners = (
        cq.Workplane("XY")
        .rect(40, 20, forConstruction=True)
        .vertices()
        .revsub(BALL, params={"r": 3}, combine=False)
    )
    centres = sorted((round(s.Center().x, 9), round(s.Center().y, 9)) for s in corners.vals())
    assert centres == [(-20, -10), (-20, 10), (20, -10), (20, 10)]
    origin = cq.Workplane("XY", origin=(5, 6, 7)).revsub(BALL, combine=False)
    assert origin.val().Center().toTuple() == pytest.approx((5, 6, 7), abs=1e-9)
    # the model's z axis runs along the workplane's normal
    vase = cq.Workplane("YZ").revsub(EXAMPLES / "vase.rsub").val().BoundingBox()
    assert vase.xlen == pytest.approx(50, abs=1e-3) and vase.xmin == pytest.approx(0, abs=1e-3)
    with pytest.raises(RsubError, match="did you mean 'r'"):
        cq.Workplane("XY").revsub(BALL, params={"rr": 1})


def test_solid_with_add_and_step_export(tmp_path):
    ring = rc.solid(TWO, solid="ring")
    assert isinstance(ring, cq.Solid) and ring.label == "ring"
    assert ring.revsub_info["method"] == "circle" and ring.revsub_info["units"] == "mm"
    assert ring.Volume() == pytest.approx(2 * PI**2 * 30 * 25, rel=1e-9)
    plate = (
        cq.Workplane("XY")
        .box(80, 80, 4)
        .faces(">Z")
        .workplane()
        .hole(20)
        .add(ring)  # a Solid on the stack, then fused with the plate
        .combine()
    )
    assert len(plate.solids().vals()) == 1 and plate.val().isValid()
    # the torus's tube (radius 5 about z = 0, 30 from the axis) overlaps the plate's slab
    # |z| <= 2 in a band of cross-section `band`, whose centroid is 30 from the axis
    band = 2 * (2 * math.sqrt(21) + 25 * math.asin(2 / 5))
    exact = 80 * 80 * 4 + 2 * PI**2 * 30 * 25 - 2 * PI * 30 * band - PI * 10**2 * 4
    assert plate.val().Volume() == pytest.approx(exact, rel=1e-9)
    with_invoke = cq.Workplane("XY").invoke(lambda w: w.add(rc.solid(BALL)))
    assert with_invoke.val().Volume() == pytest.approx(BALL_VOLUME, rel=1e-9)
    path = tmp_path / "plate.step"
    cq.exporters.export(plate, str(path))
    back = valid_step(path)
    assert volume(back) == pytest.approx(plate.val().Volume(), rel=1e-9)
    again = cq.importers.importStep(str(path))
    assert again.val().isValid()


# ---------------------------------------------------------------------------------------------
# Both
# ---------------------------------------------------------------------------------------------


def test_revsub_itself_never_imports_a_cad_package(tmp_path):
    code = (
        "import contextlib, io, sys\n"
        "import revsub, revsub.cli, revsub.model, revsub.export, revsub.export.brep\n"
        "import revsub.export.step\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert revsub.cli.main(['check', {str(EXAMPLES / 'vase.rsub')!r}]) == 0\n"
        "heavy = sorted(m for m in sys.modules if m.split('.')[0] in "
        "('build123d', 'cadquery', 'OCP'))\n"
        "print(heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("plugin, other", [("build123d", "cadquery"), ("cadquery", "build123d")])
def test_each_plugin_imports_only_its_own_cad_package(plugin, other):
    code = (
        f"import sys, revsub.{plugin}; print({other!r} in sys.modules, {plugin!r} in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True"]


def test_the_two_plugins_share_the_same_helpers():
    assert rb._load_solid is rc._load_solid and rb._occ_solid_mm is rc._occ_solid_mm
    assert rb.MM_PER_UNIT is rc.MM_PER_UNIT


@pytest.mark.parametrize(
    "script, stem",
    [("plugin_build123d.py", "knob_build123d"), ("plugin_cadquery.py", "tray_cadquery")],
)
def test_examples_run(tmp_path, script, stem):
    out = tmp_path / "out"
    subprocess.run(
        [sys.executable, str(EXAMPLES / script), str(out)], check=True, capture_output=True
    )
    assert (out / f"{stem}.stl").stat().st_size > 10_000
    valid_step(out / f"{stem}.step")


def test_the_code_in_docs_plugins_runs(tmp_path, monkeypatch, capsys):
    text = (ROOT / "docs" / "plugins.md").read_text()
    blocks = [textwrap.dedent(b) for b in re.findall(r"```python\n(.*?)```", text, re.S)]
    runnable = [b for b in blocks if not re.match(r"\w+(\.\w+)*\(", b)]  # not a signature
    assert len(runnable) >= 5
    for f in ("vase.rsub", "sphere.rsub", "cylinder.rsub", "torus.rsub"):
        shutil.copy(EXAMPLES / f, tmp_path / f)
    monkeypatch.chdir(tmp_path)
    namespace = {}  # one session, block after block
    for block in runnable:
        exec(compile(block, "docs/plugins.md", "exec"), namespace)
    printed = capsys.readouterr().out
    assert ("vase.rsub:4:7: error: -D rr: 'rr' is not a param of this model (did you mean "
            "'r'?)\nparam r = 20") in printed
    assert "<string>:1:28: error: tension must be at least -1 (got -3)" in printed
    assert "55471.3" in printed  # the accurate volume of the vase
    valid_step(tmp_path / "stand.step")
    valid_step(tmp_path / "vase_on_base.step")


def test_fewest_faces_trades_volume_accuracy_for_seamless_faces():
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    vase = str(EXAMPLES / "vase.rsub")
    cut = rb.RevsubPart(vase)
    few = rb.RevsubPart(vase, fewest_faces=True)
    assert few.fewest_faces and not cut.fewest_faces
    assert len(few.faces()) < len(cut.faces())
    exact = []
    for part in (cut, few):
        props = GProp_GProps()
        BRepGProp.VolumePropertiesGK_s(part.wrapped, props, 1e-9, True)
        exact.append(props.Mass())
    assert exact[0] == pytest.approx(exact[1], rel=1e-9)  # the same surface
    assert cut.volume == pytest.approx(exact[0], rel=1e-6)  # build123d's own volume is right
    wp = cq.Workplane().revsub(vase, fewest_faces=True)
    assert len(wp.val().Faces()) == len(few.faces())
