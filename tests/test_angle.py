"""Partial revolves, the revolve option ``angle A`` (contract 7.2): exact arcs around the axis,
flat caps, watertight solids of genus 0, volumes A/360 of the whole revolve's."""

import math

import numpy as np
import pytest

from revsub.build import Run, load
from revsub.kernel.partial import arc_ring
from revsub.lang.source import Source
from revsub.solid import bodies

MODELS = """
profile ring closed { circle center (20, 0) radius 5 points 8 }
profile ball { circle center (0, 0) radius 10 points 8 }
profile cup { (0, 0) sharp (10, 0) sharp (10, 12) sharp (0, 12) sharp }
profile vase { (0, 0) (8, 0) sharp (12, 6) (5, 14) (7, 20) sharp (0, 20) }
solid quarter = revolve ring angle 90 levels 4
solid wedge = revolve ball angle 135 levels 3
solid slice = revolve cup angle 270 segments 6
solid fine = revolve ring angle 90 tolerance 0.001
solid part = revolve vase angle 300 tolerance 0.002
"""


@pytest.fixture(scope="module")
def run():
    return Run(load(Source("m.rsub", MODELS)), manifold=True)


@pytest.mark.parametrize("angle, segments, levels", [(90, 8, 4), (135, 3, 5), (359.5, 16, 2),
                                                     (0.25, 3, 6), (200, 7, 0)])
def test_the_arc_ring_is_on_the_unit_circle_from_0_to_a(angle, segments, levels):
    ring = arc_ring(angle, segments, levels)
    R = segments * 2**levels
    assert ring.shape == (R + 1, 2)
    phi = np.radians(angle) * np.arange(R + 1) / R
    assert np.abs(np.hypot(ring[:, 0], ring[:, 1]) - 1).max() <= 1e-15
    assert np.abs(ring - np.stack([np.cos(phi), np.sin(phi)], axis=1)).max() <= 1e-15
    assert tuple(ring[0]) == (1.0, 0.0)
    assert tuple(ring[-1]) == (math.cos(math.radians(angle)), math.sin(math.radians(angle)))


def test_a_quarter_torus(run):
    exact = math.pi**2 * 20 * 5**2 / 2  # π² R r² / 2
    r = run.result("fine")
    assert r.report.watertight and r.report.genus == 0 and bodies(r.mesh) == 1
    assert abs(r.report.volume - exact) <= r.report.area * 0.001
    shape = run.model.shapes["quarter"]
    volume, area = shape.limit_measures
    assert volume == pytest.approx(exact, rel=1e-12)
    assert area == pytest.approx(math.pi**2 * 20 * 5 + 2 * math.pi * 25, rel=1e-12)
    # every vertex on the exact torus (the caps have no vertices of their own)
    v = run.result("quarter").mesh.vertices
    d = np.hypot(np.hypot(v[:, 0], v[:, 1]) - 20, v[:, 2])
    assert np.abs(d - 5).max() <= 1e-12 * 25
    # within the quarter: 0 ≤ φ ≤ 90°
    assert v[:, 0].min() >= -1e-12 and v[:, 1].min() >= -1e-12


def test_a_wedge_of_a_sphere_keeps_its_poles_and_radius(run):
    r = run.result("wedge")
    v = r.mesh.vertices
    assert np.abs(np.linalg.norm(v, axis=1) - 10).max() <= 1e-12 * 10
    assert r.report.watertight and r.report.genus == 0
    assert run.model.shapes["wedge"].limit_measures[0] == pytest.approx(
        4 / 3 * math.pi * 1000 * 135 / 360, rel=1e-12)


def test_the_volume_is_a_360th_of_the_whole_per_degree(run):
    shape = run.model.shapes["part"]
    whole = shape.whole.limit_measures[0]
    assert shape.limit_measures[0] == pytest.approx(whole * 300 / 360, rel=1e-12)
    r = run.result("part")
    assert abs(r.report.volume - whole * 300 / 360) <= r.report.area * 0.002
    # the flat-bottomed cup: π r² h · 270/360
    s = run.result("slice")
    assert s.report.volume == pytest.approx(math.pi * 100 * 12 * 0.75, rel=2e-3)


def test_caps_share_the_side_vertices_and_are_flat(run):
    r = run.result("slice")
    mesh = r.mesh
    side = run.model.shapes["slice"].mesh()
    caps = mesh.triangles[side.side.shape[0]:]
    assert caps.shape[0] == side.cap_count
    c = mesh.vertices[caps]
    at0 = np.all(c[..., 1] == 0.0, axis=1)
    a = math.radians(270)
    at_a = np.all(np.abs(c[..., 0] * math.sin(a) - c[..., 1] * math.cos(a)) <= 1e-12, axis=1)
    assert np.all(at0 | at_a) and at0.sum() == at_a.sum()


def test_an_open_profile_makes_a_partial_sheet():
    m = load(Source("m.rsub", "profile lip { (5, 0) (6, 1) (5, 2) }\n"
                              "surface s = revolve lip angle 120\n"))
    r = Run(m).result("s")
    assert not r.report.watertight and r.report.boundary_edges > 0


def test_step_of_a_partial_revolve():
    from cad_extra import need

    need("OCP")
    from revsub.export.brep import _volume

    run = Run(load(Source("m.rsub", MODELS)))
    for name, exact in [("quarter", math.pi**2 * 20 * 25 / 2),
                        ("wedge", 4 / 3 * math.pi * 1000 * 135 / 360),
                        ("slice", math.pi * 100 * 12 * 0.75)]:
        occ, _ = run.brep(name)
        assert _volume(occ) == pytest.approx(exact, rel=1e-7), name


def test_angle_parses_alike_on_both_paths_and_stays_a_name_elsewhere():
    from revsub.lang.parser import parse, parse_fast, parse_lark

    text = "param angle = 30\n" + MODELS.replace("angle 90 levels 4", "angle angle levels 4")
    src = Source("m.rsub", text)
    assert parse_fast(src) == parse_lark(src) == parse(src)
    shape = load(src).shapes["quarter"]
    assert shape.angle == 30.0


def test_limit_off_keeps_the_control_mesh_and_closes_it():
    m = load(Source("m.rsub", "profile ring closed { circle center (20, 0) radius 5 points 8 }\n"
                              "solid q = revolve ring angle 90 levels 2 limit off\n"))
    r = Run(m, manifold=True).result("q")
    assert r.report.watertight and r.report.genus == 0
    # control points lie outside the exact torus, at the cage's distance
    v = r.mesh.vertices
    d = np.hypot(np.hypot(v[:, 0], v[:, 1]) - 20, v[:, 2])
    assert d.max() > 5 + 1e-3


def test_render_draws_the_caps(tmp_path):
    p = tmp_path / "m.rsub"
    p.write_text(MODELS)
    from test_cli import run as run_cli

    status, _, err = run_cli("render", str(p), "--solid", "slice", "-o", str(tmp_path / "s.png"))
    assert status == 0, err


def test_angle_with_poles_pi_is_part_of_the_whole_pi_revolve():
    """Issue 14 listed `angle` with `poles pi` among the errors; revsub allows it (the
    default for axis profiles), because the partial revolve is the whole π-revolve's surface
    cut at 0 and A: its side vertices are the whole revolve's at the same angles, to rounding,
    so a wedge of a free axis profile keeps the exact poles and smoothness the π rule gives
    (with `poles interpolate` the surface is another one, with a cone at each pole where the
    profile does not meet the axis square)."""
    text = """
profile vase { (0, 0) (8, 3) (12, 6) (5, 14) (7, 17) (0, 20) }
solid whole = revolve vase segments 12 levels 3 poles pi
solid part = revolve vase angle 90 segments 3 levels 3 poles pi
solid other = revolve vase angle 90 segments 3 levels 3 poles interpolate
"""
    m = load(Source("m.rsub", text))
    run = Run(m, manifold=True)
    whole = run.result("whole").mesh.vertices
    part = run.result("part")
    v = part.mesh.vertices
    # every vertex of the part is a vertex of the whole (the caps add none)
    d = np.linalg.norm(v[:, None, :] - whole[None, :, :], axis=2).min(axis=1)
    assert d.max() <= 1e-12 * 20
    assert part.report.watertight and part.report.genus == 0
    assert m.shapes["part"].limit_measures[0] == pytest.approx(
        m.shapes["whole"].limit_measures[0] / 4, rel=1e-9)
    other = run.result("other").mesh.vertices
    d = np.linalg.norm(other[:, None, :] - whole[None, :, :], axis=2).min(axis=1)
    assert d.max() > 1e-3  # the interpolating rule's surface is not the π-revolve's
