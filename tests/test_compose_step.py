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
