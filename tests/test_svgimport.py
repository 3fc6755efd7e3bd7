"""revsub.svgimport: SVG paths as profile items (contract 7.1, docs/svg.md).

The deviation of the limit from the Béziers is measured here independently of the importer: the
stretch's polygon [C0 ×3, u…, C1 ×3] solved by `solve_through`, its limit by `subdivide_curve`
and `limit_curve` at level 7 (four times finer than the importer's), the Béziers sampled densely
from the control points written in the test, and the distance taken both ways against polylines.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest

from revsub.kernel import limit_curve, subdivide_curve
from revsub.kernel.interpolate import solve_through
from revsub.lang.vocabulary import MAX_FILE_BYTES
from revsub.svgimport import (
    SvgArc,
    SvgCorner,
    SvgError,
    SvgThrough,
    read_svg_items,
)

SVG = '<svg xmlns="http://www.w3.org/2000/svg">{}</svg>'


def write(tmp_path, body: str, name: str = "p.svg", raw: bool = False) -> str:
    path = tmp_path / name
    path.write_text(body if raw else SVG.format(body), encoding="utf-8")
    return str(path)


def flip(points, scale=1.0, move=(0.0, 0.0)):
    """SVG points (N, 2) → model (x, z) = (x, −y) · scale + move."""
    p = np.asarray(points, dtype=np.float64)
    return np.column_stack([p[:, 0], -p[:, 1]]) * scale + np.asarray(move)


def cubic_samples(ctrl, n=1000):
    c = np.asarray(ctrl, dtype=np.float64)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return ((1 - t) ** 3 * c[0] + 3 * (1 - t) ** 2 * t * c[1] + 3 * (1 - t) * t * t * c[2]
            + t ** 3 * c[3])


def polyline_distance(points, line, chunk=1500):
    """(N,) distance of each point to the polyline (M, 2)."""
    a, ab = line[:-1], np.diff(line, axis=0)
    den = np.maximum((ab * ab).sum(axis=1), 1e-300)
    out = np.empty(len(points))
    for i in range(0, len(points), chunk):
        p = points[i:i + chunk, None, :]
        w = np.clip(((p - a) * ab).sum(axis=2) / den, 0.0, 1.0)
        out[i:i + chunk] = np.linalg.norm(p - (a + w[..., None] * ab), axis=2).min(axis=1)
    return out


def two_way(a, b) -> float:
    return max(polyline_distance(a, b).max(), polyline_distance(b, a).max())


def stretch_limit(c0, points, c1, level=7):
    """The limit revsub builds for through points between corners c0 and c1."""
    q = np.asarray(points, dtype=np.float64)
    poly = np.vstack([[c0] * 3, q, [c1] * 3])
    unknown = np.zeros(len(poly), bool)
    unknown[3:-3] = True
    ones = np.ones(len(poly) - 1)
    u = solve_through(poly, ones, unknown, closed=False)
    pk, tk = subdivide_curve(u, ones, level, closed=False)
    return limit_curve(pk, tk, closed=False)[0]


def loop_limit(points, level=7):
    q = np.asarray(points, dtype=np.float64)
    n = len(q)
    u = solve_through(q, np.ones(n), np.ones(n, bool), closed=True)
    pk, tk = subdivide_curve(u, np.ones(n), level, closed=True)
    lim = limit_curve(pk, tk, closed=True)[0]
    return np.vstack([lim, lim[:1]])


def corner_xy(item):
    return (item.x, item.z)


def arc_point(arc: SvgArc, deg: float):
    a = math.radians(deg)
    return (arc.cx + arc.r * math.cos(a), arc.cz + arc.r * math.sin(a))


def check_chain(items, closed):
    """Consecutive items share their end points; arcs between corners; through points strictly
    between their corners."""
    n = len(items)
    for i, it in enumerate(items):
        if isinstance(it, SvgArc):
            prev, nxt = items[i - 1], items[(i + 1) % n]
            assert isinstance(prev, SvgCorner) and isinstance(nxt, SvgCorner)
            assert np.allclose(arc_point(it, it.start_deg), corner_xy(prev), rtol=0, atol=1e-10)
            assert np.allclose(arc_point(it, it.end_deg), corner_xy(nxt), rtol=0, atol=1e-10)
            assert 0 < abs(it.end_deg - it.start_deg) <= 360
        if isinstance(it, SvgThrough) and n > 1:
            prev, nxt = items[i - 1], items[(i + 1) % n]
            assert isinstance(prev, SvgCorner) and isinstance(nxt, SvgCorner)
            for p in it.points:
                assert p != corner_xy(prev) and p != corner_xy(nxt)
    if not closed:
        assert isinstance(items[0], SvgCorner) and isinstance(items[-1], SvgCorner)


# --- lines, orientation, scale, move ----------------------------------------------------------


def test_lines_flip_y_to_minus_z_then_scale_then_move(tmp_path):
    f = write(tmp_path, '<path id="a" d="M 0 0 h 10 V -5 l -4 -3"/>')
    r = read_svg_items(f, scale=2.0, move=(1.0, 3.0))
    expect = flip([(0, 0), (10, 0), (10, -5), (6, -8)], 2.0, (1.0, 3.0))
    assert [corner_xy(c) for c in r.items] == [tuple(p) for p in expect]
    assert all(isinstance(c, SvgCorner) for c in r.items)
    assert not r.closed and r.ids == ("a",) and r.path_id == "a"
    assert r.bbox == (1.0, 3.0, 21.0, 19.0)
    assert r.deviation == 0.0


def test_polygon_and_rect_are_closed_and_list_each_corner_once(tmp_path):
    f = write(tmp_path, '<polygon id="t" points="0,0 10,0 5,8"/><rect id="r" x="1" y="2" '
                        'width="3" height="4"/><polyline id="o" points="0 0 1 0 1 1"/>')
    t = read_svg_items(f, path_id="t")
    assert t.closed and [corner_xy(c) for c in t.items] == [(0, 0), (10, 0), (5, -8)]
    r = read_svg_items(f, path_id="r")
    assert r.closed and [corner_xy(c) for c in r.items] == [(1, -2), (4, -2), (4, -6), (1, -6)]
    o = read_svg_items(f, path_id="o")
    assert not o.closed and len(o.items) == 3


def test_a_path_back_at_its_start_is_closed_and_zero_length_segments_are_dropped(tmp_path):
    f = write(tmp_path, '<path d="M 0 0 L 0 0 L 10 0 L 10 0 L 10 10 L 0 0"/>')
    r = read_svg_items(f)
    assert r.closed and [corner_xy(c) for c in r.items] == [(0, 0), (10, 0), (10, -10)]


def test_a_bezier_written_straight_is_a_line(tmp_path):
    f = write(tmp_path, '<path d="M 0 0 C 2 0 8 0 10 0 L 10 5"/>')
    r = read_svg_items(f)
    assert all(isinstance(c, SvgCorner) for c in r.items) and len(r.items) == 3


# --- circular arcs: exact ---------------------------------------------------------------------


def test_an_svg_arc_is_an_exact_arc_counter_clockwise_after_the_flip(tmp_path):
    # From (10, 0) to (0, -10) about the origin: on screen (y down) that is counter-clockwise
    # (sweep 0), and after y → −z it runs from 0° to 90°, counter-clockwise in (x, z).
    f = write(tmp_path, '<path d="M 10 0 A 10 10 0 0 0 0 -10"/>')
    r = read_svg_items(f)
    c0, arc, c1 = r.items
    assert isinstance(arc, SvgArc)
    assert (arc.cx, arc.cz, arc.r) == pytest.approx((0.0, 0.0, 10.0), abs=1e-12)
    assert (arc.start_deg, arc.end_deg) == pytest.approx((0.0, 90.0), abs=1e-12)
    assert corner_xy(c0) == (10.0, 0.0) and corner_xy(c1) == (0.0, 10.0)
    # the other sweep: the long way round, clockwise in (x, z)
    f = write(tmp_path, '<path d="M 10 0 A 10 10 0 1 1 0 -10"/>', "q.svg")
    arc = read_svg_items(f).items[1]
    assert (arc.start_deg, arc.end_deg) == pytest.approx((0.0, -270.0), abs=1e-12)


def test_arc_radii_too_small_are_scaled_up_as_svg_says(tmp_path):
    f = write(tmp_path, '<path d="M 0 0 A 1 1 0 0 1 10 0"/>')
    arc = read_svg_items(f).items[1]
    assert (arc.cx, arc.cz, arc.r) == pytest.approx((5.0, 0.0, 5.0), abs=1e-12)
    assert abs(arc.end_deg - arc.start_deg) == pytest.approx(180.0, abs=1e-12)


def test_a_circle_element_is_one_full_exact_arc(tmp_path):
    f = write(tmp_path, '<circle cx="10" cy="20" r="5"/>')
    r = read_svg_items(f)
    assert r.closed
    corner, arc = r.items
    assert corner_xy(corner) == (15.0, -20.0)
    assert (arc.cx, arc.cz, arc.r) == (10.0, -20.0, 5.0)
    assert abs(arc.end_deg - arc.start_deg) == pytest.approx(360.0, abs=1e-12)
    assert r.bbox == pytest.approx((5.0, -25.0, 15.0, -15.0), abs=1e-12)
    check_chain(r.items, True)


def test_a_rounded_rect_has_four_exact_corner_arcs(tmp_path):
    f = write(tmp_path, '<rect x="0" y="0" width="10" height="6" rx="2"/>')
    r = read_svg_items(f)
    arcs = [it for it in r.items if isinstance(it, SvgArc)]
    assert len(arcs) == 4 and all(a.r == pytest.approx(2.0, abs=1e-12) for a in arcs)
    assert all(abs(a.end_deg - a.start_deg) == pytest.approx(90.0, abs=1e-12) for a in arcs)
    centres = sorted((round(a.cx, 9), round(a.cz, 9)) for a in arcs)
    assert centres == [(2.0, -4.0), (2.0, -2.0), (8.0, -4.0), (8.0, -2.0)]
    check_chain(r.items, True)


# --- transforms --------------------------------------------------------------------------------


def test_a_rotated_group_rotates_the_arc_exactly(tmp_path):
    f = write(tmp_path, '<g transform="rotate(30)"><g transform="translate(5, 0)">'
                        '<path d="M 10 0 A 10 10 0 0 0 0 -10"/></g></g>')
    c0, arc, c1 = read_svg_items(f).items
    # SVG rotate(30) turns +x towards +y (down); after the flip that is −30° in (x, z)
    a = math.radians(-30)
    centre = (5 * math.cos(a), 5 * math.sin(a))
    assert (arc.cx, arc.cz) == pytest.approx(centre, abs=1e-12)
    assert arc.r == pytest.approx(10.0, abs=1e-12)
    assert (arc.start_deg, arc.end_deg) == pytest.approx((-30.0, 60.0), abs=1e-9)
    check_chain([c0, arc, c1], False)


def test_a_scaled_group_scales_and_a_mirror_reverses_the_arc(tmp_path):
    f = write(tmp_path, '<g transform="scale(3)"><path d="M 10 0 A 10 10 0 0 0 0 -10"/></g>')
    arc = read_svg_items(f).items[1]
    assert arc.r == pytest.approx(30.0, abs=1e-12)
    assert (arc.start_deg, arc.end_deg) == pytest.approx((0.0, 90.0), abs=1e-12)
    f = write(tmp_path, '<g transform="scale(-1, 1)"><path d="M 10 0 A 10 10 0 0 0 0 -10"/></g>',
              "m.svg")
    arc = read_svg_items(f).items[1]
    assert (arc.start_deg % 360, arc.end_deg % 360) == pytest.approx((180.0, 90.0), abs=1e-12)
    assert arc.end_deg < arc.start_deg  # clockwise now


def ellipse_error(points, centre, jac):
    """|J⁻¹ (p − c)| − 1 for each point: zero on the ellipse c + J (cos θ, sin θ)."""
    rel = np.linalg.solve(jac, (np.asarray(points) - centre).T).T
    return np.abs(np.linalg.norm(rel, axis=1) - 1.0)


def test_a_skewed_circle_is_an_ellipse_followed_within_the_tolerance(tmp_path):
    f = write(tmp_path, '<g transform="skewX(30)"><circle cx="0" cy="0" r="3"/></g>')
    r = read_svg_items(f, tolerance=1e-3)
    assert r.closed and len(r.items) == 1 and isinstance(r.items[0], SvgThrough)
    lim = loop_limit(r.items[0].points)
    jac = np.array([[1.0, math.tan(math.radians(30))], [0.0, -1.0]]) * 3.0
    # distance to the ellipse, bounded by the implicit error times the largest semi-axis
    smax = np.linalg.svd(jac, compute_uv=False)[0]
    assert ellipse_error(lim, np.zeros(2), jac).max() * smax <= 1e-3 * 1.0001
    th = np.linspace(0, 2 * np.pi, 4000)
    exact = np.column_stack([np.cos(th), np.sin(th)]) @ jac.T
    assert two_way(exact, lim) <= 1e-3
    assert r.deviation <= 1e-3


def test_an_ellipse_stretched_into_a_circle_is_an_exact_arc(tmp_path):
    f = write(tmp_path, '<g transform="scale(2, 1)"><ellipse cx="0" cy="0" rx="2" ry="4"/></g>')
    r = read_svg_items(f)
    assert [type(i) for i in r.items] == [SvgCorner, SvgArc]
    assert r.items[1].r == pytest.approx(4.0, abs=1e-12)


def test_an_elliptical_arc_becomes_through_points_on_the_ellipse(tmp_path):
    f = write(tmp_path, '<path d="M 0 0 L 10 0 A 10 4 0 0 0 -10 0 Z"/>')
    r = read_svg_items(f, tolerance=1e-4)
    kinds = [type(i) for i in r.items]
    assert kinds == [SvgCorner, SvgCorner, SvgThrough, SvgCorner]
    c1, th, c2 = r.items[1], r.items[2], r.items[3]
    lim = stretch_limit(corner_xy(c1), th.points, corner_xy(c2))
    ang = np.linspace(0, np.pi, 4000)
    exact = np.column_stack([10 * np.cos(ang), 4 * np.sin(ang)])
    assert two_way(exact, lim) <= 1e-4


# --- Béziers: measured ---------------------------------------------------------------------------


@pytest.mark.parametrize("tol", [None, 1e-2, 1e-3, 1e-4])
def test_a_cubic_is_followed_within_the_tolerance_measured_independently(tmp_path, tol):
    f = write(tmp_path, '<path d="M 30 0 C 45 -20 10 -50 25 -80"/>')
    r = read_svg_items(f, tolerance=tol)
    c0, th, c1 = r.items
    lim = stretch_limit(corner_xy(c0), th.points, corner_xy(c1))
    bez = cubic_samples(flip([(30, 0), (45, -20), (10, -50), (25, -80)]))
    measured = two_way(bez, lim)
    assert measured <= r.tolerance
    assert r.deviation == pytest.approx(measured, rel=0.02)
    if tol is None:
        assert r.tolerance == pytest.approx(1e-3 * 80)
    # fewer points for a looser tolerance, and not absurdly many
    assert len(th.points) <= 20 * (80 / r.tolerance) ** 0.25


def test_a_smooth_run_of_beziers_is_one_stretch_and_a_kink_is_a_corner(tmp_path):
    # S reflects the handle: a C2 stretch across the join; the last C has a kink at its start
    f = write(tmp_path, '<path d="M 0 0 C 0 -10 10 -10 10 -20 S 20 -30 20 -40 C 30 -40 30 -50 '
                        '40 -50"/>')
    r = read_svg_items(f, tolerance=1e-3)
    kinds = [type(i) for i in r.items]
    assert kinds == [SvgCorner, SvgThrough, SvgCorner, SvgThrough, SvgCorner]
    assert corner_xy(r.items[2]) == (20.0, 40.0)
    first = [flip([(0, 0), (0, -10), (10, -10), (10, -20)]),
             flip([(10, -20), (10, -30), (20, -30), (20, -40)])]
    bez = np.vstack([cubic_samples(c) for c in first])
    lim = stretch_limit(corner_xy(r.items[0]), r.items[1].points, corner_xy(r.items[2]))
    assert two_way(bez, lim) <= 1e-3
    # the join (10, 20) is no corner: it is one of the through points or passed smoothly
    assert (10.0, 20.0) not in [corner_xy(c) for c in r.items if isinstance(c, SvgCorner)]


def test_quadratics_and_smooth_quadratics_are_followed(tmp_path):
    f = write(tmp_path, '<path d="M 0 0 Q 10 -20 20 0 T 40 0"/>')
    r = read_svg_items(f, tolerance=1e-3)
    c0, th, c1 = r.items
    t = np.linspace(0, 1, 3000)[:, None]

    def quad(a, b, c):
        a, b, c = (np.array(v, float) for v in (a, b, c))
        return (1 - t) ** 2 * a + 2 * (1 - t) * t * b + t * t * c

    exact = flip(np.vstack([quad((0, 0), (10, -20), (20, 0)), quad((20, 0), (30, 20), (40, 0))]))
    lim = stretch_limit(corner_xy(c0), th.points, corner_xy(c1))
    assert two_way(exact, lim) <= 1e-3


def test_a_closed_path_of_smooth_beziers_is_a_closed_stretch(tmp_path):
    # a smooth closed blob: every join has collinear handles, the closing one too
    d = "M 0 -10 C 6 -10 10 -6 10 0 C 10 8 5 12 0 12 C -6 12 -10 6 -10 0 C -10 -6 -6 -10 0 -10 Z"
    f = write(tmp_path, f'<path d="{d}"/>')
    r = read_svg_items(f, tolerance=5e-4)
    assert r.closed and len(r.items) == 1 and isinstance(r.items[0], SvgThrough)
    ctrl = [[(0, -10), (6, -10), (10, -6), (10, 0)], [(10, 0), (10, 8), (5, 12), (0, 12)],
            [(0, 12), (-6, 12), (-10, 6), (-10, 0)], [(-10, 0), (-10, -6), (-6, -10), (0, -10)]]
    bez = np.vstack([cubic_samples(flip(c)) for c in ctrl])
    assert two_way(bez, loop_limit(r.items[0].points)) <= 5e-4


def test_a_cusp_inside_a_bezier_is_a_corner(tmp_path):
    # B'(1/2) = 0: the curve turns back at (5, -3.75)
    f = write(tmp_path, '<path d="M 0 0 C 10 -5 0 -5 10 0"/>')
    r = read_svg_items(f)
    corners = [corner_xy(c) for c in r.items if isinstance(c, SvgCorner)]
    assert len(corners) == 3
    assert corners[1] == pytest.approx((5.0, 3.75), abs=1e-9)


# --- finding the path ----------------------------------------------------------------------------


def test_the_id_chooses_and_several_paths_without_one_are_an_error(tmp_path):
    f = write(tmp_path, '<path id="side" d="M0 0 L1 0"/><g id="grp"><path id="lip" d="M0 0 L0 1"/>'
                        '</g><path d="M0 0 L2 2"/><defs><path id="hidden" d="M0 0 L3 3"/></defs>')
    assert read_svg_items(f, path_id="lip").items[1] == SvgCorner(0.0, -1.0)
    assert read_svg_items(f, path_id="grp").path_id == "lip"  # a group holding one path
    assert read_svg_items(f, path_id="hidden").items[1] == SvgCorner(3.0, -3.0)
    with pytest.raises(SvgError, match=r"has 3 paths: choose one with path \"ID\" \(ids: "
                                       r"'side', 'lip' and 1 without an id\)"):
        read_svg_items(f)
    with pytest.raises(SvgError, match=r"no path with the id 'sdie' in 'p.svg' \(did you mean "
                                       r"'side'\?\)"):
        read_svg_items(f, path_id="sdie")


def test_errors_of_the_path_data(tmp_path):
    cases = {
        '<path id="a" d="M0 0 L1 1 M 2 2 L 3 3"/>': r"'a' has more than one subpath \(a new one "
                                                   r"begins at character 11",
        '<path id="a" d="M0 0 L1 1 Z L 3 3"/>': "more than one subpath",
        '<path id="a" d="M0 0 L1"/>': "expected a number at character 8",
        '<path id="a" d="M0 0 L1e999 1"/>': "out of range",
        '<path id="a" d="L 1 1"/>': "must begin with M",
        '<path id="a" d="M0 0 X 1 1"/>': "unknown path command 'X'",
        '<path id="a" d="M 1 1"/>': "draws nothing",
        '<path id="a" d="M0 0 L 1 1" transform="rotate(30"/>': "cannot read the transform",
        '<circle id="a" r="-1"/>': "radius that is not positive",
        '<text>hi</text>': "has no path",
    }
    for i, (body, message) in enumerate(cases.items()):
        f = write(tmp_path, body, f"e{i}.svg")
        with pytest.raises(SvgError, match=message):
            read_svg_items(f)


def test_huge_coordinates_after_scale_are_refused(tmp_path):
    f = write(tmp_path, '<path d="M0 0 L 1e9 0"/>')
    with pytest.raises(SvgError, match="over 1e\\+12 in magnitude"):
        read_svg_items(f, scale=1e4)
    with pytest.raises(SvgError, match="scale"):
        read_svg_items(f, scale=float("nan"))
    with pytest.raises(SvgError, match="tolerance"):
        read_svg_items(f, tolerance=0.0)
    with pytest.raises(SvgError, match="below 1e-07 of the path's size"):
        read_svg_items(f, tolerance=1.0)  # 1e-9 of 1e9


def test_a_bezier_beyond_the_point_budget_is_an_error(tmp_path, monkeypatch):
    import revsub.svgimport as svgimport

    monkeypatch.setattr(svgimport, "MAX_THROUGH", 10)
    f = write(tmp_path, '<path id="s" d="M 30 0 C 45 -20 10 -50 25 -80"/>')
    with pytest.raises(SvgError, match=r"segment 1 of the path 's' \(C at character 8 of its d "
                                       r"attribute\).*more than 10 through points"):
        read_svg_items(f, tolerance=1e-5)


# --- files and hostile XML -----------------------------------------------------------------------


def test_file_errors(tmp_path):
    with pytest.raises(SvgError, match=r"cannot find the SVG file 'nope\.svg'"):
        read_svg_items(str(tmp_path / "nope.svg"))
    (tmp_path / "dir.svg").mkdir()
    with pytest.raises(SvgError, match="is a folder"):
        read_svg_items(str(tmp_path / "dir.svg"))
    real = write(tmp_path, '<path d="M0 0 L1 1"/>', "real.svg")
    os.symlink(real, tmp_path / "link.svg")
    with pytest.raises(SvgError, match="is a symbolic link"):
        read_svg_items(str(tmp_path / "link.svg"))
    os.mkfifo(tmp_path / "fifo.svg")
    with pytest.raises(SvgError, match="not a regular file"):
        read_svg_items(str(tmp_path / "fifo.svg"))
    big = tmp_path / "big.svg"
    big.write_bytes(b"<svg>" + b" " * MAX_FILE_BYTES + b"</svg>")
    with pytest.raises(SvgError, match="over the limit"):
        read_svg_items(str(big))
    with pytest.raises(SvgError, match=r"not well-formed XML \(.*line 1"):
        read_svg_items(write(tmp_path, "<svg><path></svg>", "bad.svg", raw=True))
    with pytest.raises(SvgError, match=r"not an SVG file: its root element is <html>"):
        read_svg_items(write(tmp_path, "<html/>", "h.svg", raw=True))


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE svg [
 <!ENTITY a "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa">
 <!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">
 <!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">
 <!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;">
 <!ENTITY e "&d;&d;&d;&d;&d;&d;&d;&d;&d;&d;">
 <!ENTITY f "&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;">
 <!ENTITY g "&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;">
 <!ENTITY h "&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;">
 <!ENTITY i "&h;&h;&h;&h;&h;&h;&h;&h;&h;&h;">
]>
<svg xmlns="http://www.w3.org/2000/svg"><path id="p" class="&i;" d="M0 0 L1 1"/></svg>
"""

EXTERNAL_ENTITY = """<?xml version="1.0"?>
<!DOCTYPE svg [ <!ENTITY x SYSTEM "file:///etc/passwd"> ]>
<svg xmlns="http://www.w3.org/2000/svg"><path id="&x;" d="M0 0 L1 1"/></svg>
"""


@pytest.mark.parametrize("text", [BILLION_LAUGHS, EXTERNAL_ENTITY], ids=["laughs", "external"])
def test_entities_are_refused_quickly(tmp_path, text):
    f = write(tmp_path, text, raw=True)
    start = time.perf_counter()
    with pytest.raises(SvgError, match="declares XML entities"):
        read_svg_items(f)
    assert time.perf_counter() - start < 1.0


def test_a_plain_doctype_without_entities_is_read_without_fetching(tmp_path):
    text = ('<?xml version="1.0" standalone="no"?>\n<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" '
            '"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">\n'
            '<svg xmlns="http://www.w3.org/2000/svg"><path d="M0 0 L10 0"/></svg>')
    r = read_svg_items(write(tmp_path, text, raw=True))
    assert [corner_xy(c) for c in r.items] == [(0.0, 0.0), (10.0, 0.0)]


# --- a real-world file ---------------------------------------------------------------------------

INKSCAPE_VASE = """<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<!-- Created with Inkscape (http://www.inkscape.org/) -->
<svg
   width="60mm"
   height="100mm"
   viewBox="0 0 60 100"
   version="1.1"
   id="svg1"
   inkscape:version="1.3.2 (091e20e, 2023-11-25)"
   sodipodi:docname="vase.svg"
   xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape"
   xmlns:sodipodi="http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd"
   xmlns="http://www.w3.org/2000/svg"
   xmlns:svg="http://www.w3.org/2000/svg">
  <sodipodi:namedview id="namedview1" pagecolor="#ffffff" inkscape:document-units="mm" />
  <defs id="defs1" />
  <metadata id="metadata1"><title>vase</title></metadata>
  <g inkscape:label="Layer 1" inkscape:groupmode="layer" id="layer1"
     transform="translate(0,100)">
    <path
       style="fill:none;stroke:#000000;stroke-width:0.264583"
       d="M 0,0 H 22 C 34,-6 36,-22 28,-38 20,-54 14,-70 20,-86 a 4,4 0 0 1 4,-4 H 26 L 0,-90"
       id="vase-profile"
       sodipodi:nodetypes="ccsscccc" />
  </g>
</svg>
"""


def test_an_inkscape_vase_profile(tmp_path):
    f = write(tmp_path, INKSCAPE_VASE, "vase.svg", raw=True)
    r = read_svg_items(f)
    assert r.path_id == "vase-profile" and r.ids == ("vase-profile",)
    assert r.mm_per_unit == pytest.approx(1.0)
    kinds = [type(i).__name__ for i in r.items]
    assert kinds == ["SvgCorner", "SvgCorner", "SvgThrough", "SvgCorner", "SvgArc", "SvgCorner",
                     "SvgCorner", "SvgCorner"]
    assert corner_xy(r.items[0]) == (0.0, -100.0)
    assert corner_xy(r.items[-1]) == (0.0, -10.0)
    arc = r.items[4]
    assert (arc.cx, arc.cz, arc.r) == pytest.approx((24.0, -14.0, 4.0), abs=1e-12)
    assert (arc.start_deg, arc.end_deg) == pytest.approx((180.0, 90.0), abs=1e-12)
    check_chain(r.items, r.closed)
    # the side: two cubics joined smoothly (the second's first handle mirrors the first's last)
    ctrl = [[(22, 0), (34, -6), (36, -22), (28, -38)], [(28, -38), (20, -54), (14, -70), (20, -86)]]
    bez = np.vstack([cubic_samples(flip(np.array(c) + np.array([0.0, 100.0]))) for c in ctrl])
    lim = stretch_limit(corner_xy(r.items[1]), r.items[2].points, corner_xy(r.items[3]))
    assert two_way(bez, lim) <= r.tolerance
    assert r.tolerance == pytest.approx(1e-3 * 90)
    assert r.bbox[1] == -100.0 and r.bbox[3] == -10.0


def test_deeply_nested_groups_apply_every_transform(tmp_path):
    depth = 3000
    body = ('<g transform="translate(1,0)">' * depth + '<path id="p" d="M0 0 L 1 1"/>'
            + "</g>" * depth)
    r = read_svg_items(write(tmp_path, body), path_id="p")
    assert [corner_xy(c) for c in r.items] == [(3000.0, 0.0), (3001.0, -1.0)]


def test_the_declared_document_units_are_reported_not_applied(tmp_path):
    px = ('<svg xmlns="http://www.w3.org/2000/svg" width="100" height="50">'
          '<path d="M0 0 L 96 0"/></svg>')
    r = read_svg_items(write(tmp_path, px, "px.svg", raw=True))
    assert r.mm_per_unit is None and r.items[1] == SvgCorner(96.0, 0.0)
    inch = ('<svg xmlns="http://www.w3.org/2000/svg" width="2in" height="1in" '
            'viewBox="0 0 192 96"><path d="M0 0 L 96 0"/></svg>')
    r = read_svg_items(write(tmp_path, inch, "in.svg", raw=True))
    assert r.mm_per_unit == pytest.approx(25.4 / 96) and r.items[1] == SvgCorner(96.0, 0.0)


def test_a_closed_single_bezier_has_its_corner_where_it_closes(tmp_path):
    # one cubic from (0, 0) back to (0, 0): leaving along (20, -10), arriving along (20, 10)
    f = write(tmp_path, '<path d="M 0 0 C 20 10 -20 10 0 0 Z"/>')
    r = read_svg_items(f, tolerance=1e-3)
    assert r.closed and [type(i) for i in r.items] == [SvgCorner, SvgThrough]
    assert corner_xy(r.items[0]) == (0.0, 0.0)
    bez = cubic_samples(flip([(0, 0), (20, 10), (-20, 10), (0, 0)]))
    lim = stretch_limit(corner_xy(r.items[0]), r.items[1].points, corner_xy(r.items[0]))
    assert two_way(bez, lim) <= 1e-3
