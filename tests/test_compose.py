"""Shapes from shapes (contract 7.3): shape expressions, placements, several shapes in a file.

Volumes are checked against independent exact values (formulas) within the mesh's own
deviation bound (the shapes are meshed with `tolerance E`, so every vertex, edge and face of a
revolved mesh is within E of its exact surface: a volume differs from the exact one by at most
the area times E), and against the inputs' mesh volumes where the boolean is exact on meshes
(one shape inside or apart from the other). Exactness: vertices that came from a revolved
surface keep their place on its exact (placed) surface.
"""


import json
import math
import zipfile

import numpy as np
import pytest
from test_cli import run as run_cli

from revsub import solid as S
from revsub.build import Options, Run, load
from revsub.lang.parser import parse, parse_lark
from revsub.lang.source import Source

SPHERES = """
profile ball { circle center (0, 0) radius 10 points 8 }
profile small { circle center (0, 0) radius 6 points 8 }
solid a = revolve ball tolerance 0.001
solid b = revolve small tolerance 0.001
"""


def model(text: str):
    return load(Source("m.rsub", text))


def built(text: str, name: str):
    m = model(text)
    return m, Run(m, manifold=True).result(name)


def tolerance_bound(result, e: float) -> float:
    """|mesh volume − exact volume| for meshes within e of their exact surfaces."""
    return result.report.area * e * 1.01


# -- the language -----------------------------------------------------------------------------


def test_expressions_parse_with_lark_and_the_fast_path_gives_way():
    text = SPHERES + """
param move = 3
solid m = a + b rotate (90, 0, 0) move (move, 0, 45)
solid k = a - (b move (12, 0, 4)) around 9 - b move (0, 0, -1) & a scale 2 - b scale (1, 2, 3)
export (m, k) "set.3mf"
"""
    src = Source("m.rsub", text)
    assert parse(src) == parse_lark(src)
    k = parse(src).statements[-2]
    ops = [op for op, _, _ in k.expr.rest]
    assert ops == ["-", "-", "&", "-"]  # one precedence, left to right
    # `scale 2 - b` is a difference of shapes, not scale (2 - b)
    assert k.expr.rest[2][2].placements[0].args[0].value == 2.0


def test_placements_apply_left_to_right_and_rotate_is_x_then_y_then_z():
    m = model(SPHERES + "solid p = a rotate (90, 0, 0) move (1, 2, 3)\n"
                        "solid q = a move (1, 2, 3) rotate (90, 0, 0)\n"
                        "solid r = a rotate (90, 90, 0)\n")
    p, q, r = (m.shapes[n].tree.matrix for n in "pqr")
    assert np.array_equal(p[:3, 3], [1, 2, 3])
    assert np.array_equal(q[:3, 3], [1, -3, 2])  # (1, 2, 3) turned 90° about x
    # about x first: y goes to z, which the turn about y takes to x; x stays, then goes to -z
    assert np.array_equal(r[:3, :3] @ [0, 1, 0], [1, 0, 0])
    assert np.array_equal(r[:3, :3] @ [1, 0, 0], [0, 0, -1])


def test_composites_of_composites_and_around_copies():
    m = model(SPHERES + "solid p = a move (30, 0, 0)\nsolid q = p around 4 + b\n")
    q = m.shapes["q"]
    assert len(q.leaves) == 5
    centres = sorted(tuple(np.round(leaf.matrix[:3, 3], 12)) for leaf in q.leaves)
    assert centres == sorted([(0.0, 0.0, 0.0), (30.0, 0.0, 0.0), (0.0, 30.0, 0.0),
                              (-30.0, 0.0, 0.0), (0.0, -30.0, 0.0)])
    assert q.size[1] == 2 * (4 * m.shapes["a"].size[1] + m.shapes["b"].size[1])


# -- meshes: volumes against exact values ------------------------------------------------------


def test_sphere_minus_sphere_is_a_hollow_ball_of_one_body():
    _, r = built(SPHERES + "solid h = a - b\n", "h")
    m = model(SPHERES)
    run = Run(m)
    va, vb = run.result("a").report.volume, run.result("b").report.volume
    assert r.report.volume == pytest.approx(va - vb, rel=1e-12)  # exact on the meshes
    exact = 4 / 3 * math.pi * (10**3 - 6**3)
    assert abs(r.report.volume - exact) <= tolerance_bound(r, 0.001)
    assert r.report.watertight and r.report.genus == -1  # two shells, as manifold3d says
    assert S.bodies(r.mesh) == 1 and S.bodies(r.mesh, solid=False) == 2


def test_disjoint_copies_by_around_are_separate_bodies():
    m, r = built(SPHERES + "solid ring = b move (20, 0, 0) around 5\n", "ring")
    vb = Run(m).result("b").report.volume
    assert r.report.volume == pytest.approx(5 * vb, rel=1e-12)
    assert S.bodies(r.mesh) == 5


def test_napkin_ring_volume():
    # a sphere of radius 10 with a hole of radius 6 drilled along z: the napkin ring of height
    # L = 2 sqrt(10² − 6²) = 16, volume π L³ / 6 whatever the sphere's radius
    text = SPHERES + """
profile rod { (0, -20) sharp (6, -20) sharp (6, 20) sharp (0, 20) sharp }
solid drill = revolve rod tolerance 0.001
solid napkin = a - drill
"""
    _, r = built(text, "napkin")
    exact = math.pi * 16**3 / 6
    assert abs(r.report.volume - exact) <= tolerance_bound(r, 0.001)
    assert r.report.genus == 1 and S.bodies(r.mesh) == 1


def test_torus_cut_by_a_half_space():
    text = """
profile ring closed { circle center (20, 0) radius 5 points 8 }
profile slab { (0, -50) sharp (50, -50) sharp (50, 0) sharp (0, 0) sharp }
solid t = revolve ring tolerance 0.001
solid below = revolve slab tolerance 0.001
solid half = t - below
solid low = t & below
"""
    m = model(text)
    run = Run(m, manifold=True)
    exact = math.pi**2 * 20 * 5**2  # half of 2π² R r²
    for name in ("half", "low"):
        r = run.result(name)
        assert abs(r.report.volume - exact) <= tolerance_bound(r, 0.001), name
        assert r.report.genus == 1 and S.bodies(r.mesh) == 1  # half a ring is a ring
    total = run.result("half").report.volume + run.result("low").report.volume
    assert total == pytest.approx(run.result("t").report.volume, rel=1e-12)


def test_fluted_knob_volume_is_its_cross_section_times_height():
    # a cylinder of radius 10, height 8, with 9 flutes: cylinders of radius 2 centred on its
    # rim, taller than it. Cross-section: π R² − 9 lens areas of the two circles at distance R.
    text = """
profile body { (0, 0) sharp (10, 0) sharp (10, 8) sharp (0, 8) sharp }
profile rod { (0, -1) sharp (2, -1) sharp (2, 9) sharp (0, 9) sharp }
solid cap = revolve body tolerance 0.0005
solid flute = revolve rod tolerance 0.0005
solid knob = cap - flute move (10, 0, 0) around 9
"""
    _, r = built(text, "knob")
    R, a, d = 10.0, 2.0, 10.0
    lens = (a * a * math.acos((d * d + a * a - R * R) / (2 * d * a))
            + R * R * math.acos((d * d + R * R - a * a) / (2 * d * R))
            - 0.5 * math.sqrt((-d + a + R) * (d + a - R) * (d - a + R) * (d + a + R)))
    exact = (math.pi * R * R - 9 * lens) * 8
    assert abs(r.report.volume - exact) <= tolerance_bound(r, 0.0005)
    assert r.report.genus == 0 and S.bodies(r.mesh) == 1


# -- exactness survives composition -----------------------------------------------------------


def test_rigid_placements_keep_vertices_on_the_exact_sphere():
    _, r = built(SPHERES + "solid p = a rotate (30, 45, 60) move (1, 2, 3)\n", "p")
    d = np.linalg.norm(r.mesh.vertices - [1, 2, 3], axis=1)
    assert np.abs(d - 10).max() <= 1e-12 * 10
    # and the normals are the exact sphere's
    n = (r.mesh.vertices - [1, 2, 3]) / d[:, None]
    assert np.abs(r.normals - n).max() <= 1e-12


def test_vertices_away_from_the_intersection_stay_on_their_spheres():
    _, r = built(SPHERES + "solid c = a - b rotate (10, 20, 30) move (8, 1, 2)\n", "c")
    v = r.mesh.vertices
    da = np.abs(np.linalg.norm(v, axis=1) - 10)
    db = np.abs(np.linalg.norm(v - [8, 1, 2], axis=1) - 6)
    on = (da <= 1e-12 * 10) | (db <= 1e-12 * 10)
    # what is on neither exact sphere is on the intersection circle, within the mesh's
    # deviation of both
    off = ~on
    assert off.sum() < 0.05 * v.shape[0]
    assert da[off].max() < 0.01 and db[off].max() < 0.01


def test_mirror_and_negative_scale_keep_solids_outward():
    text = SPHERES + ("solid m = a move (3, 0, 0) mirror (1, 0, 0)\n"
                      "solid n = a scale (-1, 2, 1)\n")
    m = model(text)
    run = Run(m, manifold=True)
    va = run.result("a").report.volume
    rm, rn = run.result("m"), run.result("n")
    assert rm.report.volume == pytest.approx(va, rel=1e-12)
    assert rm.mesh.vertices[:, 0].max() == pytest.approx(7.0, abs=0.01)  # the sphere at x = -3
    assert np.abs(np.linalg.norm(rm.mesh.vertices - [-3, 0, 0], axis=1) - 10).max() <= 1e-12
    assert rn.report.volume == pytest.approx(2 * va, rel=1e-12)
    # non-uniform scale: normals by the inverse transpose, still outward
    c = rn.mesh.vertices / [1, 2, 1]
    assert np.all(np.einsum("ij,ij->i", rn.normals, c) > 0)


# -- errors ------------------------------------------------------------------------------------


def check_error(tmp_path, text: str) -> str:
    p = tmp_path / "m.rsub"
    p.write_text(text)
    status, out, err = run_cli("check", str(p))
    assert status == 2, (out, err)
    return err


def test_empty_intersection_is_named(tmp_path):
    err = check_error(tmp_path, SPHERES + "solid e = a & b move (40, 0, 0)\n")
    assert "the intersection of 'a' and 'b move (40, 0, 0)' is empty" in err
    assert "m.rsub:6:13:" in err


def test_empty_difference_is_named(tmp_path):
    err = check_error(tmp_path, SPHERES + "solid e = b - a\n")
    assert "the difference 'b' - 'a' is empty" in err


def test_over_the_budget_before_geometry(tmp_path):
    err = check_error(tmp_path, SPHERES + "solid p = a move (30, 0, 0) around 100 around 100\n")
    assert "made of 10,000 placed shapes" in err and "over the budget" in err


# -- several shapes in one file ----------------------------------------------------------------


TWO = SPHERES + """
solid ring = b move (20, 0, 0) around 3
export (a, ring) "set.3mf"
export (a, ring) "set.stl"
export (a, ring) "set.glb"
"""


def test_export_several_shapes(tmp_path):
    p = tmp_path / "two.rsub"
    p.write_text(TWO)
    status, out, err = run_cli("build", str(p))
    assert status == 0, err
    assert "(solid a, solid ring," in out
    m = model(SPHERES + "solid ring = b move (20, 0, 0) around 3\n")
    run = Run(m)
    ta = run.result("a").mesh.triangles.shape[0]
    tr = run.result("ring").mesh.triangles.shape[0]
    with zipfile.ZipFile(tmp_path / "set.3mf") as z:
        model_xml = z.read("3D/3dmodel.model").decode()
    assert model_xml.count("<object ") == 2
    assert 'name="a"' in model_xml and 'name="ring"' in model_xml
    stl = (tmp_path / "set.stl").read_bytes()
    assert int.from_bytes(stl[80:84], "little") == ta + tr  # one mesh of both
    glb = (tmp_path / "set.glb").read_bytes()
    length = int.from_bytes(glb[12:16], "little")
    gltf = json.loads(glb[20 : 20 + length])
    assert {n.get("name") for n in gltf["nodes"]} >= {"a", "ring"}


def test_check_json_reports_bodies_and_genus(tmp_path):
    p = tmp_path / "m.rsub"
    p.write_text(SPHERES + "solid h = a - b\nsolid ring = b move (20, 0, 0) around 3\n")
    status, out, err = run_cli("check", str(p), "--json")
    assert status == 0, err
    rows = {r["name"]: r for r in json.loads(out)["solids"]}
    assert rows["a"]["bodies"] == 1 and rows["a"]["kind"] == "axis"
    assert rows["h"]["kind"] == "expression" and rows["h"]["bodies"] == 1
    assert rows["h"]["genus"] == -1 and rows["h"]["limit_volume"] is None
    assert rows["ring"]["bodies"] == 3


def test_a_placed_surface(tmp_path):
    text = """
profile lip { (5, 0) (6, 1) (5, 2) }
surface s = revolve lip
surface t = s move (0, 0, 10) rotate (0, 0, 45)
"""
    m = model(text)
    r = Run(m).result("t")
    assert r.mesh.vertices[:, 2].min() == pytest.approx(10.0, abs=0.2)
    assert not r.report.watertight



def test_long_chains_need_no_recursion():
    # thousands of alternating operators, placements and composites of composites: the trees
    # are built and walked without recursion (Python's limit is 1,000 frames)
    ops = " ".join(f"{'+-'[k % 2]} b move ({k % 7}, 0, 0)" for k in range(3000))
    chain = "\n".join(f"solid c{k + 1} = c{k} move (0, 0, 1)" for k in range(1500))
    text = (SPHERES.replace("tolerance 0.001", "levels 0")
            + f"solid x = a {ops}\nsolid p = a" + " move (0, 0, 0.001)" * 3000
            + "\nsolid c0 = a\n" + chain + "\n")
    m = load(Source("m.rsub", text), Options(max_triangles=10**9))
    x = m.shapes["x"].tree
    assert x.op == "difference" or x.op == "union"
    assert len(m.shapes["x"].leaves) == 3001
    assert m.shapes["p"].tree.matrix[2, 3] == pytest.approx(3.0)
    assert m.shapes["c1500"].tree.matrix[2, 3] == pytest.approx(1500.0)
    r = Run(m).result("c1500")
    assert np.abs(np.linalg.norm(r.mesh.vertices - [0, 0, 1500], axis=1) - 10).max() < 1e-9


def test_a_run_of_one_operator_is_one_boolean():
    m = model(SPHERES + "solid d = a - b move (8, 0, 0) - b move (-8, 0, 0) + b\n")
    tree = m.shapes["d"].tree
    assert tree.op == "union" and tree.parts[0].op == "difference"
    assert len(tree.parts[0].parts) == 3


def test_the_composed_mug_example():
    """examples/composed/mug.rsub (kept apart from examples/, whose files the fast parser and
    the revolve-only tests take): a shelled cup and half a torus, united."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "composed" / "mug.rsub"
    m = load(Source.from_file(str(path)))
    run = Run(m, manifold=True)
    r = run.result("mug")
    assert r.report.watertight and r.report.genus == 1 and S.bodies(r.mesh) == 1
    p = m.description.params
    (xlo, _, zlo), (xhi, _, zhi) = r.report.bbox
    assert zlo == pytest.approx(0, abs=1e-9) and zhi == pytest.approx(p["h"] + p["t"] / 2)
    assert xlo == pytest.approx(-p["r"]) and xhi > p["r"] + p["reach"]
    # the cup's wall: its inside at r − t along the straight side
    v = run.result("cup").mesh.vertices
    rad = np.hypot(v[:, 0], v[:, 1])
    side = (v[:, 2] > 0.5 * p["h"] + 1) & (v[:, 2] < p["h"] - 1)
    assert np.all(np.minimum(np.abs(rad[side] - p["r"]), np.abs(rad[side] - (p["r"] - p["t"])))
                  <= 1e-12 * p["h"])


def composed_example(name: str):
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "composed" / f"{name}.rsub"
    m = load(Source.from_file(str(path)))
    return m, Run(m, manifold=True)


def test_the_fluted_knob_example_with_its_d_shaft_hole():
    m, run = composed_example("knob")
    p = m.description.params
    r = run.result("knob")
    assert r.report.watertight and r.report.genus == 0 and S.bodies(r.mesh) == 1
    # what the booleans take away, bounded by the meshes' deviation (each within 0.01)
    body = run.result("body").report
    assert r.report.volume < body.volume
    # the D: the shaft's circle less the segment beyond the flat, over the pin's length
    rs, f = p["shaft_r"], p["flat"]
    d_area = math.pi * rs * rs - (rs * rs * math.acos(f / rs) - f * math.sqrt(rs * rs - f * f))
    hole = run.result("hole").report
    assert abs(hole.volume - d_area * (p["depth"] + 1)) <= hole.area * 0.01 * 1.01
    assert hole.bbox[1][0] == pytest.approx(f, abs=1e-12 * p["r"])  # the flat, exactly
    assert hole.bbox[0][0] == pytest.approx(-rs, abs=0.01)  # within the tolerance
    v = r.mesh.vertices
    # nine flutes: the side's vertices at the full radius come in nine equal runs of angle
    rad = np.hypot(v[:, 0], v[:, 1])
    side = np.abs(rad - p["r"]) <= 1e-12 * p["r"]  # the ring vertices left of the cylinder
    ang = np.sort(np.mod(np.degrees(np.arctan2(v[side, 1], v[side, 0])), 360.0))
    gaps = np.diff(np.concatenate([ang, ang[:1] + 360.0]))
    assert (gaps > 10).sum() == 9  # a flute between each two runs
    # the flute's depth: nothing of the side is left within reach − flute_r of the axis
    # except the flutes' own (exact) cylinders
    fl = np.zeros(len(v), dtype=bool)
    for k in range(9):
        c = p["reach"] * np.array([math.cos(2 * math.pi * k / 9), math.sin(2 * math.pi * k / 9)])
        fl |= np.abs(np.hypot(v[:, 0] - c[0], v[:, 1] - c[1]) - p["flute_r"]) <= 1e-9
    assert fl.sum() > 100


def test_the_608_bearing_example_is_nine_bodies():
    m, run = composed_example("bearing608")
    p = m.description.params
    r = run.result("bearing")
    # two rings (genus 1) and seven balls apart: manifold3d's genus of the whole is 1 − χ/2
    # with χ = 2·0 + 7·2
    assert r.report.watertight and r.report.genus == -6 and S.bodies(r.mesh) == 9
    parts = [run.result(n).report for n in ("inner_race", "outer_race", "ball1")]
    # the union of bodies apart is their meshes together: volumes add exactly (to rounding)
    assert r.report.volume == pytest.approx(parts[0].volume + parts[1].volume
                                            + 7 * parts[2].volume, rel=1e-12)
    exact = (m.shapes["inner_race"].limit_measures[0] + m.shapes["outer_race"].limit_measures[0]
             + 7 * 4 / 3 * math.pi * (p["ball"] / 2) ** 3)
    assert abs(r.report.volume - exact) <= r.report.area * 0.005 * 1.01
    # every ball vertex on its exact sphere, each centred on the pitch circle
    v = r.mesh.vertices
    found = 0
    for k in range(7):
        a = 2 * math.pi * k / 7
        c = np.array([p["pitch"] * math.cos(a), p["pitch"] * math.sin(a), p["width"] / 2])
        d = np.linalg.norm(v - c, axis=1)
        mine = d < p["ball"] / 2 + 0.04  # the grooves are 0.08 clear of the balls
        found += mine.sum()
        assert np.abs(d[mine] - p["ball"] / 2).max() <= 1e-12 * p["od"]
    assert found == 7 * run.result("ball1").report.vertices


@pytest.mark.parametrize("name", ["mug", "knob", "bearing608"])
def test_the_composed_examples_are_in_fmt_s_layout(name):
    from pathlib import Path

    from revsub.fmt import format_source

    path = Path(__file__).resolve().parents[1] / "examples" / "composed" / f"{name}.rsub"
    assert format_source(Source.from_file(str(path))) == path.read_text()


def test_an_operand_s_checks_catch_what_manifold3d_lets_through():
    # manifold3d keeps a zero-area triangle (a sliver along an edge of a tetrahedron), so the
    # checks of an operand built only for a boolean measure it themselves
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.5, 0, 0]], dtype=np.float64)
    t = np.array([[0, 2, 4], [2, 1, 4], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 4, 1]])
    mesh = S.TriMesh(v, t)
    man = S.solid_of(mesh)
    assert man.num_tri() == 6  # kept
    with pytest.raises(S.InvalidMesh, match="1 zero-area triangles"):
        S.operand_checks(man, mesh, genus=0, size=(5, 6))
    with pytest.raises(S.InvalidMesh, match="predicted 5 and 7"):
        S.operand_checks(man, mesh, genus=0, size=(5, 7))
    with pytest.raises(S.InvalidMesh, match="genus 0, expected 1"):
        S.operand_checks(man, mesh, genus=1, size=None)
    tet = S.TriMesh(v[:4], np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))
    S.operand_checks(S.solid_of(tet), tet, genus=0, size=(4, 4))  # a good one passes
    inside_out = S.TriMesh(tet.vertices, tet.triangles[:, ::-1].copy())
    with pytest.raises(S.InvalidMesh, match="not outward"):
        S.operand_checks(S.solid_of(inside_out), inside_out, genus=0, size=None)
