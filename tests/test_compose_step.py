"""Shapes from shapes in STEP (contract 7.3): the same expression on the smooth B-reps, by
OpenCASCADE's booleans and transforms; volumes against exact values and against the mesh."""

import math

import pytest
from cad_extra import need

need("OCP")

from revsub.build import Run, load  # noqa: E402
from revsub.export.brep import _volume  # noqa: E402
from revsub.export.step import read_step, step_stats  # noqa: E402
from revsub.lang.source import Source  # noqa: E402

NAPKIN = """
profile ball { circle center (0, 0) radius 10 points 8 }
profile rod { (0, -20) sharp (6, -20) sharp (6, 20) sharp (0, 20) sharp }
solid a = revolve ball tolerance 0.001
solid drill = revolve rod tolerance 0.001
solid napkin = a - drill rotate (0, 0, 17) move (0, 0, 0)
solid pair = (a move (-15, 0, 0) + a mirror (1, 0, 0) move (15, 0, 0)) scale 0.5
"""


def test_napkin_ring_b_rep_volume_is_exact_and_the_mesh_agrees():
    m = load(Source("m.rsub", NAPKIN))
    run = Run(m)
    occ, info = run.brep("napkin")
    exact = math.pi * 16**3 / 6
    assert _volume(occ) == pytest.approx(exact, rel=1e-7)
    mesh = run.result("napkin").report
    assert abs(mesh.volume - _volume(occ)) <= mesh.area * 0.001
    assert info["bodies"] == 1 and info["method"] == "boolean"


def test_placed_b_reps_and_a_compound_of_two(tmp_path):
    m = load(Source("m.rsub", NAPKIN))
    run = Run(m)
    occ, info = run.brep("pair")
    # two unit spheres of radius 10, placed apart, then all scaled by 0.5
    assert _volume(occ) == pytest.approx(2 * 4 / 3 * math.pi * 5**3, rel=1e-7)
    assert info["bodies"] == 2
    p = tmp_path / "set.rsub"
    p.write_text(NAPKIN + 'export (napkin, pair) "set.step"\n')
    from test_cli import run as run_cli

    status, _, err = run_cli("build", str(p))
    assert status == 0, err
    back = read_step(str(tmp_path / "set.step"))
    assert step_stats(back)["solids"] == 3
    assert _volume(back) == pytest.approx(math.pi * 16**3 / 6 + 2 * 4 / 3 * math.pi * 125,
                                          rel=1e-7)


def test_the_build123d_plugin_takes_a_shape_expression(tmp_path):
    need("build123d")
    from revsub.build123d import RevsubPart

    p = tmp_path / "m.rsub"
    p.write_text(NAPKIN)
    part = RevsubPart(str(p), solid="napkin")
    assert part.volume == pytest.approx(math.pi * 16**3 / 6, rel=1e-7)


FLUTED = """
profile body { (0, 0) sharp (10, 0) sharp (10, 8) sharp (0, 8) sharp }
profile rod { (0, -1) sharp (2, -1) sharp (2, 9) sharp (0, 9) sharp }
solid cap = revolve body tolerance 0.0005
solid flute = revolve rod tolerance 0.0005
solid knob = cap - flute move (10, 0, 0) around 9
"""


def test_fluted_knob_b_rep_volume_is_its_cross_section_times_height():
    # contract 7.3 in STEP: nine placed copies taken away by OpenCASCADE; the cross-section
    # π R² − 9 lens areas (radius 10 and 2 at distance 10), times the height 8
    run = Run(load(Source("m.rsub", FLUTED)))
    occ, info = run.brep("knob")
    R, a, d = 10.0, 2.0, 10.0
    lens = (a * a * math.acos((d * d + a * a - R * R) / (2 * d * a))
            + R * R * math.acos((d * d + R * R - a * a) / (2 * d * R))
            - 0.5 * math.sqrt((-d + a + R) * (d + a - R) * (d - a + R) * (d + a + R)))
    exact = (math.pi * R * R - 9 * lens) * 8
    assert _volume(occ) == pytest.approx(exact, rel=1e-7)
    assert info["bodies"] == 1 and step_stats(occ)["valid"]


def composed(name: str, tmp_path):
    """A composed example built by the command line into tmp_path (its exports)."""
    from pathlib import Path

    from test_cli import run as run_cli

    path = Path(__file__).resolve().parents[1] / "examples" / "composed" / f"{name}.rsub"
    status, _, err = run_cli("build", str(path), "--out-dir", str(tmp_path))
    assert status == 0, err
    m = load(Source.from_file(str(path)))
    return m, Run(m)


def test_the_608_bearing_example_in_step(tmp_path):
    m, run = composed("bearing608", tmp_path)
    p = m.description.params
    stats = step_stats(read_step(str(tmp_path / "bearing608.step")))
    # the races' exact volumes (their limit measures, Pappus for lines, fillets and grooves)
    # and seven balls
    exact = (m.shapes["inner_race"].limit_measures[0] + m.shapes["outer_race"].limit_measures[0]
             + 7 * 4 / 3 * math.pi * (p["ball"] / 2) ** 3)
    assert stats["valid"] and stats["solids"] == 9
    assert stats["volume"] == pytest.approx(exact, rel=1e-7)
    mesh = run.result("bearing").report
    assert abs(mesh.volume - stats["volume"]) <= mesh.area * 0.005


def test_the_knob_example_in_step(tmp_path):
    _, run = composed("knob", tmp_path)
    stats = step_stats(read_step(str(tmp_path / "knob.step")))
    assert stats["valid"] and stats["solids"] == 1
    mesh = run.result("knob").report  # every operand within 0.01 of its exact surface
    assert abs(mesh.volume - stats["volume"]) <= mesh.area * 0.01
    assert mesh.volume < run.result("body").report.volume


def test_the_mug_example_in_step(tmp_path):
    # the cup's round rim is a torus face: the mug's B-rep whole, and its cup against the
    # exact wall's volume
    m, run = composed("mug", tmp_path)
    occ, info = run.brep("mug")
    stats = step_stats(occ)
    assert stats["valid"] and stats["solids"] == 1 and info["bodies"] == 1
    cup, _ = run.brep("cup")
    assert _volume(cup) == pytest.approx(m.shapes["cup"].limit_measures[0], rel=1e-7)
    mesh = run.result("mug").report
    assert abs(mesh.volume - stats["volume"]) <= mesh.area * 0.02


def test_the_plugins_take_the_mug_expression():
    # issue 14: RevsubPart(..., solid="mug") and cadquery's solid(..., solid="mug") give the
    # shape expression's B-rep (the cup's round rim a torus face), one solid of the mug's volume
    from pathlib import Path

    path = str(Path(__file__).resolve().parents[1] / "examples" / "composed" / "mug.rsub")
    m = load(Source.from_file(path))
    occ, _ = Run(m).brep("mug", fewest_faces=True)
    volume = _volume(occ)
    need("build123d")
    from revsub.build123d import RevsubPart

    part = RevsubPart(path, solid="mug")
    # (Gauss–Kronrod: OCC's default rule, part.volume, is off by 3e-4 on the offset faces)
    assert _volume(part.wrapped) == pytest.approx(volume, rel=1e-7)
    assert len(part.solids()) == 1
    need("cadquery")
    import revsub.cadquery as rc

    s = rc.solid(path, solid="mug")
    assert _volume(s.wrapped) == pytest.approx(volume, rel=1e-7)
    assert s.label == "mug"


def test_each_shape_of_a_step_compound_is_a_product_with_its_own_name(tmp_path):
    """``export (A, B, C) "set.step"``: a CAD system's tree shows the compound named after the
    three and each part by its own name (read back through OCC's XDE reader, each name with its
    own solid's exact volume)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDF import TDF_LabelSequence
    from OCP.TDocStd import TDocStd_Document
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    text = (NAPKIN + 'profile tube closed { circle center (30, 0) radius 5 points 8 }\n'
            'solid ring = revolve tube tolerance 0.001\nsolid far = ring move (0, 0, 40)\n'
            'solid small = a scale 0.5 move (0, 0, -40)\n'
            'export (a, far, small) "set.step"\n')
    path = tmp_path / "m.rsub"
    path.write_text(text)
    m = load(Source.from_file(str(path)))
    run = Run(m)
    run.write(m.exports)
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    reader.ReadFile(str(tmp_path / "set.step"))
    reader.Transfer(doc)
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    labels = TDF_LabelSequence()
    tool.GetShapes(labels)
    found = {}
    for i in range(1, labels.Length() + 1):
        label, name = labels.Value(i), TDataStd_Name()
        assert label.FindAttribute(TDataStd_Name.GetID_s(), name)
        props = GProp_GProps()
        BRepGProp.VolumeProperties_s(tool.GetShape_s(label), props)
        found[name.Get().ToExtString()] = props.Mass()
    ball, ring = 4 / 3 * math.pi * 1000, 2 * math.pi**2 * 30 * 25
    want = {"a, far, small": ball + ring + ball / 8, "a": ball, "far": ring, "small": ball / 8}
    assert found.keys() == want.keys()
    for k, v in want.items():
        assert found[k] == pytest.approx(v, rel=1e-7), k
