"""Walls, the revolve option ``shell T [rim flat|round]`` (contract 7.2): offset vertices on
the exact offset surface, hollow solids with their cavities, rims, volumes against formulas
(Pappus for the cross-sections), and a thickness too large for the curvature refused where it
folds."""

import math

import numpy as np
import pytest
from test_cli import run as run_cli

from revsub.build import Run, load
from revsub.lang.source import Source
from revsub.solid import bodies

MODELS = """
profile ball { circle center (0, 0) radius 10 points 8 }
profile ring closed { circle center (20, 0) radius 5 points 8 }
profile cup { (0, 0) sharp (10, 0) sharp (10, 12) sharp }
profile cone { (8, 0) (12, 10) }
solid hollow = revolve ball shell 1.5 tolerance 0.001
solid tube = revolve ring shell 2 levels 4
solid mug = revolve cup shell 1 tolerance 0.001
solid mugr = revolve cup shell 1 rim round levels 4
solid shade = revolve cone shell 0.5 levels 4
solid shader = revolve cone shell 0.5 rim round levels 4
solid outside = revolve cone shell -0.5 levels 4
"""


@pytest.fixture(scope="module")
def run():
    return Run(load(Source("m.rsub", MODELS)), manifold=True)


def split_by_radius(v, r_outer, r_inner):
    d = np.linalg.norm(v, axis=1)
    return np.abs(d - r_outer), np.abs(d - r_inner)


def test_a_hollow_ball_has_its_cavity_on_the_exact_inner_sphere(run):
    r = run.result("hollow")
    v = r.mesh.vertices
    outer, inner = split_by_radius(v, 10, 8.5)
    assert np.all(np.minimum(outer, inner) <= 1e-12 * 10)
    assert (inner <= 1e-12 * 10).sum() == (outer <= 1e-12 * 10).sum()  # the same samples
    exact = 4 / 3 * math.pi * (10**3 - 8.5**3)
    assert abs(r.report.volume - exact) <= r.report.area * 0.001
    assert run.model.shapes["hollow"].limit_measures[0] == pytest.approx(exact, rel=1e-9)
    assert r.report.watertight and r.report.genus == -1 and bodies(r.mesh) == 1
    # the cavity's normals point into it (out of the material)
    cav = inner <= 1e-12 * 10
    n = r.normals[cav]
    assert np.all(np.einsum("ij,ij->i", n, v[cav]) < 0)


def test_a_hollow_torus(run):
    r = run.result("tube")
    v = r.mesh.vertices
    d = np.hypot(np.hypot(v[:, 0], v[:, 1]) - 20, v[:, 2])
    assert np.all(np.minimum(np.abs(d - 5), np.abs(d - 3)) <= 1e-12 * 25)
    exact = 2 * math.pi**2 * 20 * (5**2 - 3**2)
    assert run.model.shapes["tube"].limit_measures[0] == pytest.approx(exact, rel=1e-9)
    assert r.report.watertight and r.report.genus == 1 and bodies(r.mesh) == 1


def test_a_flat_bottomed_cup(run):
    # read from its end on the axis: along the bottom, up the side; the wall to the left
    # (inside): π (R² H − (R − T)² (H − T))
    exact = math.pi * (10**2 * 12 - 9**2 * 11)
    shape = run.model.shapes["mug"]
    assert shape.limit_measures[0] == pytest.approx(exact, rel=1e-9)
    r = run.result("mug")
    assert abs(r.report.volume - exact) <= r.report.area * 0.001
    assert r.report.watertight and r.report.genus == 0
    v = r.mesh.vertices
    rad = np.hypot(v[:, 0], v[:, 1])
    side = (v[:, 2] > 1.01) & (v[:, 2] < 11.99)
    # the side's vertices on the exact cylinders r = 10 and r = 9
    assert np.all(np.minimum(np.abs(rad[side] - 10), np.abs(rad[side] - 9)) <= 1e-12 * 15)
    # the inside corner is cut where the two inner walls meet: (9, 1)
    assert np.any((np.abs(rad - 9) <= 1e-12) & (np.abs(v[:, 2] - 1) <= 1e-12))


def test_a_round_rim_adds_a_half_disc(run):
    # Pappus: the half disc of diameter T on top of the wall, centred at x = 9.5, z = 12
    flat = run.model.shapes["mug"].limit_measures[0]
    rim = math.pi / 8 * 2 * math.pi * 9.5  # (π T²/8) · 2π x̄ (its centroid at x = 9.5)
    assert run.model.shapes["mugr"].limit_measures[0] == pytest.approx(flat + rim, rel=1e-9)
    z = run.result("mugr").mesh.vertices[:, 2]
    assert z.max() == pytest.approx(12.5, abs=1e-3)


def wall_volume(T: float, round_rims: bool) -> float:
    """The frustum wall of the cone profile (8, 0) → (12, 10) offset by T to the left."""
    s0, s1 = np.array([8.0, 0.0]), np.array([12.0, 10.0])
    t = (s1 - s0) / np.linalg.norm(s1 - s0)
    left = np.array([-t[1], t[0]])
    o0, o1 = s0 + T * left, s1 + T * left
    quad = np.array([s0, s1, o1, o0])
    x, z = quad[:, 0], quad[:, 1]
    cross = x * np.roll(z, -1) - np.roll(x, -1) * z
    area = 0.5 * cross.sum()
    cx = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
    volume = 2 * math.pi * cx * abs(area)
    if round_rims:
        for c, out in ((0.5 * (s1 + o1), t), (0.5 * (s0 + o0), -t)):
            centroid = c + 2 * abs(T) / (3 * math.pi) * out  # a half disc of radius |T|/2
            volume += 2 * math.pi * centroid[0] * math.pi * T * T / 8
    return volume


@pytest.mark.parametrize("name, T, rims", [("shade", 0.5, False), ("shader", 0.5, True),
                                           ("outside", -0.5, False)])
def test_an_open_wall_by_pappus(run, name, T, rims):
    shape = run.model.shapes[name]
    assert shape.limit_measures[0] == pytest.approx(wall_volume(T, rims), rel=1e-9)
    r = run.result(name)
    assert r.report.watertight and r.report.genus == 1 and bodies(r.mesh) == 1
    assert r.report.volume == pytest.approx(wall_volume(T, rims), rel=2e-2)


def test_offset_vertices_lie_on_the_exact_offset_of_a_free_curve():
    text = """
profile vase { (0, 0) (8, 0) (12, 6) (5, 14) (7, 20) }
solid v = revolve vase shell 0.4 levels 4
"""
    m = load(Source("m.rsub", text))
    shape = m.shapes["v"]
    base = shape.whole.mesh()
    s, n = base.profile, base.profile_normals
    pts, _, _, _, _ = shape._items[0]
    # every offset sample is a limit point moved by T along its unit normal
    off = pts[s.shape[0] :][::-1]
    moved = s + 0.4 * n * np.sign(np.sum((off - s) * n))
    assert np.abs(off - moved).max() <= 1e-12 * 20
    assert np.abs(np.linalg.norm(off - s, axis=1) - 0.4).max() <= 1e-12 * 20


def check(tmp_path, text: str):
    p = tmp_path / "m.rsub"
    p.write_text(text)
    return run_cli("check", str(p))


def test_too_thick_for_the_curvature_is_named(tmp_path):
    status, _, err = check(tmp_path, "profile ball { circle center (0, 0) radius 10 points 8 }\n"
                                     "solid s = revolve ball shell 10\n")
    assert status == 2
    assert "m.rsub:2:30: error: shell 10 is too thick" in err
    assert "on the offset side is 10" in err


def half_torus(T: float, x: float) -> float:
    """Pappus: a half disc of diameter |T| whose centroid is at distance x from the axis (its
    bulge along the axis' direction), revolved."""
    return math.pi * T * T / 8 * 2 * math.pi * x


ROUND = """
profile cup { (0, 0) sharp (10, 0) sharp (10, 12) sharp }
profile pipe { (10, 0) (10, 12) }
profile cone { (8, 0) (12, 10) }
profile bowl { arc center (0, 0) radius 10 from 270 to 360 }
solid mugr = revolve cup shell 1 rim round tolerance 0.001
solid piper = revolve pipe shell 1 rim round tolerance 0.001
solid outer = revolve pipe shell -1.5 rim round tolerance 0.001
solid shader = revolve cone shell 0.5 rim round tolerance 0.001
solid bowlr = revolve bowl shell 1.5 rim round tolerance 0.001
"""

#: closed forms of the walls with round rims (each rim a half disc of diameter T, centred on
#: the wall's end, bulging along the profile beyond it)
ROUND_EXACT = {
    # the flat-bottomed cup and its one rim on top, centred at x = R − T/2
    "mugr": math.pi * (10**2 * 12 - 9**2 * 11) + half_torus(1, 9.5),
    # a pipe: the wall R − T .. R, two rims
    "piper": math.pi * 12 * (10**2 - 9**2) + 2 * half_torus(1, 9.5),
    # a negative T: the wall outside, R .. R + 1.5
    "outer": math.pi * 12 * (11.5**2 - 10**2) + 2 * half_torus(1.5, 10.75),
    # the hemispherical bowl: (2/3)π(R³ − (R − T)³) and its rim at the equator
    "bowlr": 2 / 3 * math.pi * (10**3 - 8.5**3) + half_torus(1.5, 9.25),
}


def test_round_rims_against_their_closed_forms():
    run = Run(load(Source("m.rsub", ROUND)), manifold=True)
    for name, exact in ROUND_EXACT.items():
        assert run.model.shapes[name].limit_measures[0] == pytest.approx(exact, rel=1e-9), name
        r = run.result(name)
        assert abs(r.report.volume - exact) <= r.report.area * 0.001 * 1.01, name
    assert run.model.shapes["shader"].limit_measures[0] == pytest.approx(
        wall_volume(0.5, True), rel=1e-9)


def test_step_of_walls_with_round_rims(tmp_path):
    """The B-rep of a round rim is the sheet, its offset and an exact torus face per free end,
    sewn: volumes to 1e-7 of the closed forms, valid (BRepCheck), and the same read back from
    the STEP file."""
    from cad_extra import need

    need("OCP")
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_SurfaceType
    from OCP.gp import gp_Dir
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    from revsub.export.brep import _volume
    from revsub.export.step import read_step, step_stats

    p = tmp_path / "m.rsub"
    p.write_text(ROUND + "".join(f'export {n} "{n}.step"\n' for n in [*ROUND_EXACT, "shader"]))
    run = Run(load(Source.from_file(str(p))))
    exact = {**ROUND_EXACT, "shader": wall_volume(0.5, True)}
    rims = {"mugr": 1, "piper": 2, "outer": 2, "shader": 2, "bowlr": 1}
    for name, volume in exact.items():
        occ, info = run.brep(name)
        assert _volume(occ) == pytest.approx(volume, rel=1e-7), name
        tori = []
        ex = TopExp_Explorer(occ, TopAbs_FACE)
        while ex.More():
            surface = BRepAdaptor_Surface(TopoDS.Face_s(ex.Current()))
            if surface.GetType() == GeomAbs_SurfaceType.GeomAbs_Torus:
                tori.append(surface.Torus())
            ex.Next()
        assert len(tori) == rims[name], name
        T = abs(run.model.shapes[name].shell)
        for torus in tori:  # the rim: a tube of diameter T about the z axis
            assert torus.MinorRadius() == pytest.approx(T / 2, rel=1e-9)
            assert torus.Axis().Direction().IsParallel(gp_Dir(0, 0, 1), 1e-12)
        assert info["method"].endswith("+offset")
    status, _, err = run_cli("build", str(p))
    assert status == 0, err
    for name, volume in exact.items():
        stats = step_stats(read_step(str(tmp_path / f"{name}.step")))
        assert stats["valid"] and stats["solids"] == 1, name
        assert stats["volume"] == pytest.approx(volume, rel=1e-7), name


def test_step_of_open_walls_with_flat_rims():
    from cad_extra import need

    need("OCP")
    from revsub.export.brep import _volume

    text = MODELS + "profile back { (10, 12) sharp (10, 0) sharp (0, 0) sharp }\n" \
                    "solid back = revolve back shell 1 tolerance 0.001\n"
    run = Run(load(Source("m.rsub", text)))
    cup = math.pi * (10**2 * 12 - 9**2 * 11)
    for name, exact in [("mug", cup), ("back", cup), ("shade", wall_volume(0.5, False)),
                        ("outside", wall_volume(-0.5, False))]:
        occ, _ = run.brep(name)
        assert _volume(occ) == pytest.approx(exact, rel=1e-7), name


def test_step_of_hollow_solids():
    from cad_extra import need

    need("OCP")
    from revsub.export.brep import _volume

    text = MODELS + """
profile vase { (0, 0) (8, 0) (12, 6) (5, 14) (7, 20) (0, 20) }
solid thin = revolve vase shell 0.5 tolerance 0.001
"""
    run = Run(load(Source("m.rsub", text)))
    for name, exact in [("hollow", 4 / 3 * math.pi * (10**3 - 8.5**3)),
                        ("tube", 2 * math.pi**2 * 20 * (5**2 - 3**2))]:
        occ, _ = run.brep(name)
        assert _volume(occ) == pytest.approx(exact, rel=1e-7), name
    # a free curve: OpenCASCADE's offset of the B-rep against the exact wall's measures, and
    # the mesh within its deviation bound
    occ, info = run.brep("thin")
    limit = run.model.shapes["thin"].limit_measures[0]
    assert _volume(occ) == pytest.approx(limit, rel=1e-7)
    mesh = run.result("thin").report
    assert abs(mesh.volume - limit) <= mesh.area * 0.001
    assert info["method"].endswith("+offset")


def test_shell_parses_alike_and_its_words_stay_names():
    from revsub.lang.parser import parse, parse_lark

    text = "param shell = 1\nparam rim = 2\nparam flat = 3\n" + MODELS.replace(
        "shell 1 rim round", "shell shell rim round")
    src = Source("m.rsub", text)
    assert parse(src) == parse_lark(src)
    assert load(src).shapes["mugr"].rim == "round"


def test_a_hemispherical_bowl_from_a_hollow_ball_and_a_half_space():
    # contract 7.3 on 7.2: the hollow ball cut by a cylinder holding z > 0; volume
    # (2/3) π (R³ − (R − T)³), every inner vertex at R − T
    text = """
profile ball { circle center (0, 0) radius 10 points 8 }
profile top { (0, 0) sharp (20, 0) sharp (20, 20) sharp (0, 20) sharp }
solid hollow = revolve ball shell 1.5 tolerance 0.001
solid above = revolve top tolerance 0.001
solid bowl = hollow - above
"""
    r = Run(load(Source("m.rsub", text)), manifold=True).result("bowl")
    exact = 2 / 3 * math.pi * (10**3 - 8.5**3)
    assert abs(r.report.volume - exact) <= r.report.area * 0.001
    v = r.mesh.vertices
    d = np.linalg.norm(v, axis=1)
    below = v[:, 2] < -1e-9
    inner = below & (d < 9.25)
    assert inner.sum() > 100
    assert np.abs(d[inner] - 8.5).max() <= 1e-12 * 10
    assert r.report.watertight and r.report.genus == 0 and bodies(r.mesh) == 1


def test_a_hemispherical_bowl_from_an_arc_and_a_shell():
    # contract 7.2 on 7.1: the exact quarter arc from the pole to the equator, walled inward:
    # volume (2/3) π (R³ − (R − T)³), every inner vertex on the sphere of radius R − T, and
    # the STEP B-rep's volume to 1e-7
    R, T = 10.0, 1.5
    text = f"""
profile bowl {{ arc center (0, 0) radius {R} from 270 to 360 }}
solid b = revolve bowl shell {T} tolerance 0.001
"""
    run = Run(load(Source("m.rsub", text)), manifold=True)
    exact = 2 / 3 * math.pi * (R**3 - (R - T) ** 3)
    assert run.model.shapes["b"].limit_measures[0] == pytest.approx(exact, rel=1e-9)
    r = run.result("b")
    assert abs(r.report.volume - exact) <= r.report.area * 0.001
    assert r.report.watertight and r.report.genus == 0 and bodies(r.mesh) == 1
    v = r.mesh.vertices
    d = np.linalg.norm(v, axis=1)
    rim = np.abs(v[:, 2]) <= 1e-12 * R  # the flat rim's ring: both radii
    inner = (d < R - T / 2) & ~rim
    outer = (d >= R - T / 2) & ~rim
    assert inner.sum() > 100 and outer.sum() > 100
    assert np.abs(d[inner] - (R - T)).max() <= 1e-12 * R
    assert np.abs(d[outer] - R).max() <= 1e-12 * R
    assert np.all(v[:, 2] <= 1e-12 * R)  # nothing above the equator
    from cad_extra import need

    need("OCP")
    from revsub.export.brep import _volume

    occ, _ = run.brep("b")
    assert _volume(occ) == pytest.approx(exact, rel=1e-7)


def test_a_negative_wall_of_a_solid_is_named_as_written(tmp_path):
    """The message echoes the thickness written (-1, not 1) and names no profile point: the
    problem is the sign, not a place."""
    import subprocess
    import sys

    path = tmp_path / "m.rsub"
    path.write_text("profile b { circle center (0, 0) radius 10 points 8 }\n"
                    "solid s = revolve b shell -1\n")
    out = subprocess.run([sys.executable, "-m", "revsub", "check", str(path)],
                         capture_output=True, text=True)
    assert out.returncode == 2
    assert "m.rsub:2:27: error: shell -1: the wall of a solid is offset inward: its " \
           "thickness must be positive\n" in out.stderr
