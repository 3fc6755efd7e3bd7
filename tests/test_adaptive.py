"""Meshes for a tolerance (revsub.kernel.adaptive): every vertex on the exact limit surface,
every face within the tolerance of it, and fewer triangles than uniform levels need.

The deviation is measured here independently of the kernel's own bound: at every vertex,
every edge midpoint and every face centroid, as the distance in the (r, z) half-plane to the
exact profile (analytic for the sphere and torus; for free-form profiles the limit points at
level 12, whose own chords are far finer than the tolerances tested).
"""

import numpy as np
import pytest
import shapes

from revsub.kernel import revolve
from revsub.kernel.adaptive import adaptive_revolve, adaptive_sampling
from revsub.kernel.profile import limit_profile


def _points(mesh):
    v = mesh.vertices
    t = mesh.triangulate()
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    return np.concatenate([v, 0.5 * (v[edges[:, 0]] + v[edges[:, 1]]), v[t].mean(axis=1)])


def _to_profile(p):
    return np.c_[np.hypot(p[:, 0], p[:, 1]), p[:, 2]]


def _distance_to_polyline(q, line, closed):
    """Distance (Q,) of points q (Q, 2) to the polyline ``line`` (L, 2): to the segments on
    either side of the 4 nearest vertices (a KD-tree), exact for a fine polyline."""
    from scipy.spatial import cKDTree

    L = line.shape[0]
    _, near = cKDTree(line).query(q, k=4)
    out = np.full(q.shape[0], np.inf)
    for j in range(near.shape[1]):
        for step in (-1, 1):
            i0 = near[:, j]
            i1 = (i0 + step) % L if closed else np.clip(i0 + step, 0, L - 1)
            a, b = line[i0], line[i1]
            d = b - a
            t = np.clip(((q - a) * d).sum(1) / np.maximum((d * d).sum(1), 1e-300), 0, 1)
            out = np.minimum(out, np.linalg.norm(q - (a + t[:, None] * d), axis=1))
    return out


def _vase():
    """The vase of Fig. 8 (examples/vase.rsub at r = 20): sharp points repeated three times."""
    pts = [(0, 0), (16, 0), (16, 0), (16, 0), (26, 15), (12, 35), (20, 50), (20, 50), (20, 50),
           (0, 50)]
    tens = np.ones(len(pts) - 1)
    tens[3] = 4.0
    return np.array(pts, float), tens


CASES = {
    "sphere": (lambda: shapes.half_circle(8, 10.0), "axis", "pi"),
    "torus": (lambda: shapes.circle(8, 30.0, 10.0), "closed", "pi"),
    "vase": (_vase, "axis", "pi"),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    make, kind, poles = CASES[request.param]
    p, t = make()
    return request.param, np.asarray(p, float), t, kind, poles


@pytest.mark.parametrize("rel", [1e-3, 1e-4])
def test_within_the_tolerance_at_vertices_edges_and_faces(case, rel):
    name, p, t, kind, poles = case
    exact, _, _ = limit_profile(p, t, kind=kind, poles=poles, ends="interpolate", levels=12)
    size = float(np.linalg.norm(exact.max(axis=0) - exact.min(axis=0)))
    tol = rel * size
    mesh = adaptive_revolve(p, t, tol, kind=kind, poles=poles)
    q = _to_profile(_points(mesh))
    if name == "sphere":
        dev = np.abs(np.hypot(q[:, 0], q[:, 1]) - 10.0)
    elif name == "torus":
        dev = np.abs(np.hypot(q[:, 0] - 30.0, q[:, 1]) - 10.0)
    else:
        dev = _distance_to_polyline(q, exact, closed=False)
    assert dev.max() <= tol, (dev.max(), tol)
    # vertices lie on the exact surface
    vq = _to_profile(mesh.vertices)
    if name == "sphere":
        assert np.abs(np.hypot(*vq.T) - 10.0).max() <= 1e-12 * size
    # fewer triangles than the uniform levels that meet the same bound
    uniform = None
    for level in range(0, 7):
        m = revolve(p, t, 8, level, kind=kind, poles=poles)
        qq = _to_profile(_points(m))
        if name == "vase":
            d = _distance_to_polyline(qq, exact, closed=False)
        elif name == "sphere":
            d = np.abs(np.hypot(*qq.T) - 10.0)
        else:
            d = np.abs(np.hypot(qq[:, 0] - 30.0, qq[:, 1]) - 10.0)
        if d.max() <= tol:
            uniform = m.triangulate().shape[0]
            break
    ours = mesh.triangulate().shape[0]
    assert uniform is None or ours <= uniform, (ours, uniform)


def test_straight_spans_get_no_inner_samples():
    # a cylinder: the side and the two caps are straight
    p = np.array([(0, 0), (5, 0), (5, 0), (5, 0), (5, 10), (5, 10), (5, 10), (0, 10)], float)
    sm = adaptive_sampling(p, 1.0, 1e-3, kind="axis", poles="pi")
    assert sm.samples.shape[0] <= 6, sm.samples


def test_tolerance_must_be_positive():
    p, t = shapes.half_circle(8, 1.0)
    for bad in (0, -1, float("nan")):
        with pytest.raises(ValueError, match="positive"):
            adaptive_sampling(p, t, bad)


def test_the_command_line_tolerance(tmp_path):
    import json
    import subprocess
    import sys

    from revsub.lang.source import Source
    from revsub.model import load

    vase = tmp_path / "vase.rsub"
    vase.write_text(
        "profile body { (0, 0) (16, 0) sharp (26, 15) tension 4 (12, 35) (20, 50) sharp (0, 50) }\n"
        "solid vase = revolve body\n")
    run = [sys.executable, "-m", "revsub"]
    out = subprocess.run([*run, "check", str(vase), "--tolerance", "0.01", "--json"],
                         capture_output=True, text=True, check=True)
    (row,) = json.loads(out.stdout)["solids"]
    shape = load(Source.from_file(str(vase)), tolerance=0.01).shapes["vase"]
    assert (row["vertices"], row["triangles"]) == shape.size
    assert row["watertight"] and row["genus"] == 0
    uniform = load(Source.from_file(str(vase))).shapes["vase"].size
    assert row["triangles"] < uniform[1]
    p = subprocess.run([*run, "check", str(vase), "--tolerance", "0.01", "--levels", "2"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "give one" in p.stderr
    p = subprocess.run([*run, "build", str(vase), "--tolerance", "1e-300", "-o",
                        str(tmp_path / "v.stl")], capture_output=True, text=True)
    assert p.returncode == 2 and "tolerance is too small" in p.stderr


def test_the_tolerance_option_of_the_language():
    """`tolerance E` is a revolve option; `tolerance` stays a name everywhere else (a v1 model
    may call a param so); --tolerance on the command line overrides it, --levels too."""
    from revsub.lang.source import Source
    from revsub.model import load

    text = ("param tolerance = 0.02\n"
            "profile body { (0, 0) (16, 0) sharp (26, 15) tension 4 (12, 35) (20, 50) sharp "
            "(0, 50) }\nsolid vase = revolve body tolerance tolerance\n")
    shape = load(Source("<t>", text)).shapes["vase"]
    assert shape.tolerance == 0.02
    finer = load(Source("<t>", text), tolerance=0.002).shapes["vase"]
    assert finer.tolerance == 0.002 and finer.size[1] > shape.size[1]
    levels = load(Source("<t>", text), levels=2).shapes["vase"]
    assert levels.tolerance is None and levels.levels == 2
    assert load(Source("<t>", text), overrides={"tolerance": 0.05}).shapes["vase"].size[1] < \
        shape.size[1]


@pytest.mark.parametrize("rel", [1e-3, 1e-4])
def test_within_the_tolerance_inside_the_faces(rel):
    """The faces' worst points need not be vertices, edge midpoints or centroids: where the
    profile bends unevenly (the vase's tension-4 turn) a chord's error peaks away from its
    middle. Measured on a barycentric grid of 8 steps a side in every face."""
    p, t = _vase()
    exact, _, _ = limit_profile(p, t, kind="axis", poles="pi", ends="interpolate", levels=12)
    size = float(np.linalg.norm(exact.max(axis=0) - exact.min(axis=0)))
    tol = rel * size
    mesh = adaptive_revolve(p, t, tol, kind="axis", poles="pi")
    tris = mesh.vertices[mesh.triangulate()]
    k = 8
    w = np.array([(i / k, j / k, 1 - (i + j) / k) for i in range(k + 1) for j in range(k + 1 - i)])
    q = _to_profile(np.einsum("wk,fkd->fwd", w, tris).reshape(-1, 3))
    # a mesh of revolution repeats each (r, z) around its rings: measure each once
    q = np.unique(np.round(q, 12), axis=0)
    dev = _distance_to_polyline(q, exact, closed=False)
    assert dev.max() <= tol, (dev.max(), tol)
