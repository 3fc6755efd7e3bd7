"""The models in examples/: each loads, builds and passes revsub's and manifold3d's checks with
the genus its profile gives, its limit profile does not cross itself, its bounding box has the
dimensions its params say (at the defaults and with `-D` overrides, through the command line),
`revsub params` lists its params, and the exact features the examples advertise hold."""

import contextlib
import io
import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from revsub import cli
from revsub.lang.source import Source
from revsub.model import load
from revsub.solid import TriMesh, check_result, to_manifold

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
FILES = sorted(EXAMPLES.glob("*.rsub"))
STEMS = [p.stem for p in FILES]

#: genus of every solid of each example (closed profiles revolve into a torus)
GENUS = {
    "bottle": 0,
    "bowl": 0,
    "cylinder": 0,
    "goblet": 0,
    "knob": 0,
    "lampshade": 0,
    "pawn": 0,
    "ring": 1,
    "sphere": 0,
    "torus": 1,
    "vase": 0,
    "wineglass": 0,
}
#: examples that are open surfaces, not solids
SURFACES = {"lampshade"}


def axis_box(radius, z0, z1):
    return radius, z0, z1


#: stem -> (the bounding box from the params: (radius or None, zmin, zmax), a -D override that
#: changes it). The radius is the largest distance from the axis; every example pins its
#: dimensions with sharp corners, runs of three collinear control points or exact circles, so
#: the limit surface meets them exactly (to rounding), at any level.
EXPECT = {
    "bottle": (lambda p: axis_box(p["r"], 0, p["h"]), {"h": 300, "r": 35}),
    "bowl": (lambda p: axis_box(p["rim_r"], 0, p["h"]), {"h": 90, "rim_r": 70}),
    "cylinder": (lambda p: axis_box(p["r"], 0, p["h"]), {"h": 35}),
    "goblet": (lambda p: axis_box(p["r"], 0, p["h"]), {"h": 200, "r": 45}),
    "knob": (lambda p: axis_box(p["r"], 0, p["h"]), {"h": 30, "r": 20}),
    "lampshade": (lambda p: axis_box(p["bot_r"], 0, p["h"]), {"h": 220, "bot_r": 130}),
    "pawn": (lambda p: axis_box(p["base_r"], 0, p["h"]), {"h": 60, "base_r": 16}),
    "ring": (
        lambda p: axis_box(p["inner_d"] / 2 + p["thickness"], 0, p["width"]),
        {"inner_d": 20, "width": 7, "thickness": 2.5},
    ),
    "sphere": (lambda p: axis_box(p["r"], -p["r"], p["r"]), {"r": 15}),
    "torus": (lambda p: axis_box(p["R"] + p["r"], -p["r"], p["r"]), {"R": 40, "r": 5}),
    # the vase's width is the bulge of a tension-4 curve, not a param
    "vase": (lambda p: axis_box(None, 0, p["h"]), {"r": 25}),
    "wineglass": (lambda p: axis_box(p["r"], 0, p["h"]), {"h": 230, "r": 48}),
}

#: the default params of the application examples
PARAMS = {
    "bottle": dict(h=230, r=30, body_h=125, neck_r=13, ring_r=14.5, bore_r=9, wall=2.5, punt=8,
                   base=4),
    "bowl": dict(h=70, rim_r=80, wall=4, foot_r=35, foot_w=5, foot_h=7, base=5),
    "goblet": dict(h=160, r=40, bowl_h=75, wall=3, foot_r=36, stem_r=6, knop_r=10),
    "knob": dict(h=25, r=16, base_r=9, base_t=2, neck_r=6, head_t=10),
    "lampshade": dict(h=170, bot_r=110, top_r=55, flare=14),
    "pawn": dict(h=50, base_r=14, head_r=7.5, collar_r=9.5, waist_r=5, neck_r=4),
    "ring": dict(inner_d=18, width=5, thickness=2),
    "wineglass": dict(h=195, r=45, lip_r=34, bowl_h=105, stem_r=4, foot_r=38, foot_t=3,
                      wall=1.5),
}

MAX_TRIANGLES = 200_000


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = cli.main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def load_example(stem, overrides=None, levels=None):
    return load(Source.from_file(str(EXAMPLES / f"{stem}.rsub")), overrides, levels=levels)


def crossings(p: np.ndarray, closed: bool) -> int:
    """How many pairs of non-adjacent segments of the polyline ``p`` (n, 2) properly cross."""
    a = p if closed else p[:-1]
    b = np.roll(p, -1, axis=0) if closed else p[1:]
    m = a.shape[0]

    def orient(p0, p1, q):
        return (p1[..., 0] - p0[..., 0]) * (q[..., 1] - p0[..., 1]) - (
            p1[..., 1] - p0[..., 1]
        ) * (q[..., 0] - p0[..., 0])

    i, j = np.triu_indices(m, k=2)
    if closed:
        keep = ~((i == 0) & (j == m - 1))
        i, j = i[keep], j[keep]
    o1, o2 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
    o3, o4 = orient(a[j], b[j], a[i]), orient(a[j], b[j], b[i])
    return int(((o1 * o2 < 0) & (o3 * o4 < 0)).sum())


def assert_box(bbox, expected, where):
    radius, z0, z1 = expected
    (xlo, ylo, zlo), (xhi, yhi, zhi) = bbox
    scale = max(abs(z0), abs(z1), radius or 0)
    tol = 1e-9 * scale
    assert zlo == pytest.approx(z0, abs=tol), where
    assert zhi == pytest.approx(z1, abs=tol), where
    if radius is not None:
        # the meridians at 0, 90, 180 and 270 degrees are among the output's
        for v in (xhi, yhi, -xlo, -ylo):
            assert v == pytest.approx(radius, abs=tol), where


def test_every_example_is_listed():
    assert set(STEMS) == set(GENUS) == set(EXPECT)
    assert set(PARAMS) <= set(STEMS) and SURFACES <= set(STEMS)


@pytest.mark.parametrize("stem", STEMS)
def test_example_builds_and_passes_the_checks(stem):
    model = load_example(stem)
    assert model.shapes and model.units == "mm"
    for shape in model.shapes.values():
        assert shape.kind == ("surface" if stem in SURFACES else "solid")
        assert shape.size[1] < MAX_TRIANGLES, f"{shape.name}: {shape.size[1]:,} triangles"
        mesh = shape.mesh()
        tri = TriMesh.from_revolved(mesh)
        solid = shape.kind == "solid"
        rep = check_result(tri, solid=solid, genus=GENUS[stem] if solid else None,
                           size=shape.size)
        if solid:
            assert rep.watertight and rep.genus == GENUS[stem]
            assert rep.volume > 0
            man = to_manifold(tri, genus=GENUS[stem])
            assert man.volume() == pytest.approx(rep.volume, rel=1e-9)
        else:
            assert not rep.watertight and rep.boundary_edges > 0
            assert math.isnan(rep.volume) and rep.area > 0
        assert_box(rep.bbox, EXPECT[stem][0](model.description.params), stem)
        assert crossings(mesh.profile, shape.profile.kind == "closed") == 0


@pytest.mark.parametrize("stem", STEMS)
def test_params_are_listed(stem):
    text = (EXAMPLES / f"{stem}.rsub").read_text()
    names = re.findall(r"^\s*param\s+([A-Za-z_]\w*)", text, re.M)
    status, out, err = run("params", EXAMPLES / f"{stem}.rsub", "--json")
    assert status == 0, err
    listed = json.loads(out)
    assert list(listed) == names
    if stem in PARAMS:
        assert listed == pytest.approx(PARAMS[stem])
    status, out, err = run("params", EXAMPLES / f"{stem}.rsub")
    assert status == 0, err
    assert [line.split()[0] for line in out.splitlines()] == names


@pytest.mark.parametrize("stem", STEMS)
def test_overrides_change_the_size(stem):
    expect, overrides = EXPECT[stem]
    defines = [x for k, v in overrides.items() for x in ("-D", f"{k}={v}")]
    status, out, err = run("check", EXAMPLES / f"{stem}.rsub", *defines, "--levels", "3",
                           "--json")
    assert status == 0, err
    rows = [*json.loads(out)["solids"], *json.loads(out)["surfaces"]]
    # a param's default may use another param (the vase's h = 2.5 * r): revsub evaluates them
    params = load_example(stem, overrides).description.params
    assert {k: params[k] for k in overrides} == overrides
    default = expect(load_example(stem).description.params)
    for row in rows:
        assert_box(row["bbox"], expect(params), f"{stem} {overrides}")
        assert row["bbox"][1][2] - row["bbox"][0][2] != pytest.approx(default[2] - default[1])
    # the same overrides through the API, with the profile still simple
    model = load_example(stem, overrides, levels=3)
    for shape in model.shapes.values():
        assert crossings(shape.mesh().profile, shape.profile.kind == "closed") == 0


@pytest.mark.parametrize("stem", sorted(PARAMS))
def test_application_example_is_documented(stem):
    """Every param has a comment, the file starts with a header comment, units are mm, and
    every shape is exported to STL and STEP under its own name."""
    text = (EXAMPLES / f"{stem}.rsub").read_text()
    assert text.startswith("# ")
    for line in text.splitlines():
        if line.startswith("param "):
            assert "#" in line, line
    assert re.search(r"^units mm$", text, re.M)
    model = load_example(stem)
    exports = {(e.shape, os.path.basename(e.path)) for e in model.exports}
    for name in model.shapes:
        assert {(name, f"{name}.stl"), (name, f"{name}.step")} <= exports


def test_ring_is_an_exact_ellipse():
    p = PARAMS["ring"]
    a, b = p["thickness"] / 2, p["width"] / 2
    centre = p["inner_d"] / 2 + a
    v = load_example("ring").shapes["ring"].mesh().vertices
    rho = np.hypot(v[:, 0], v[:, 1])
    assert np.abs(((rho - centre) / a) ** 2 + ((v[:, 2] - b) / b) ** 2 - 1).max() < 1e-12
    assert rho.min() == pytest.approx(p["inner_d"] / 2, abs=1e-12)


def test_pawn_head_is_a_sphere():
    """Above 30 degrees below its equator, the head is made of n-gon points only."""
    p = PARAMS["pawn"]
    zc = p["h"] - p["head_r"]
    v = load_example("pawn").shapes["pawn"].mesh().vertices
    head = v[v[:, 2] >= zc - 0.5 * p["head_r"]]
    d = np.linalg.norm(head - [0, 0, zc], axis=1)
    assert head.shape[0] > 1000
    assert np.abs(d - p["head_r"]).max() < 1e-12


def test_lampshade_rims_are_exact_circles():
    p = PARAMS["lampshade"]
    v = load_example("lampshade").shapes["lampshade"].mesh().vertices
    rho = np.hypot(v[:, 0], v[:, 1])
    for z, r in ((0, p["bot_r"]), (p["h"], p["top_r"])):
        rim = np.abs(v[:, 2] - z) < 1e-9
        assert rim.sum() == 16 * 2**4
        assert np.abs(rho[rim] - r).max() < 1e-9


@pytest.mark.parametrize("stem", ["wineglass", "bottle", "bowl", "goblet"])
def test_hollow_walls_are_wall_thick(stem):
    """Where the profile is vertical (three control points on x = r outside, on x = r - wall
    inside, at the same heights), the wall is exactly `wall` thick."""
    model = load_example(stem)
    shape = next(iter(model.shapes.values()))
    prof = shape.mesh().profile
    params = model.description.params
    r, wall = params["rim_r" if stem == "bowl" else "r"], params["wall"]
    outer = np.abs(prof[:, 0] - r) < 1e-9
    inner = np.abs(prof[:, 0] - (r - wall)) < 1e-9
    assert outer.any() and inner.any()
    # the two vertical pieces face each other over a common range of heights
    z_out, z_in = prof[outer, 1], prof[inner, 1]
    assert max(z_out.min(), z_in.min()) <= min(z_out.max(), z_in.max()) + 1e-9
