"""Fewest triangles for a tolerance, side by side (issue 19): revsub, OpenSCAD, build123d, Blender.

Not a test: nothing here asserts; it prints tables (or one JSON object with ``--json``).

    python benchmarks/peers.py [--repeat 7] [--json] [--skip PEER ...]

Peers: revsub (this checkout), OpenSCAD (``openscad`` on PATH), build123d (in this Python) and
Blender as the ``bpy`` module in its own venv (``$REVSUB_BPY_PYTHON``, else
``.peers/bpy-venv/bin/python``; ``benchmarks/peers/install.sh`` makes both). A missing peer is
reported and left out; the others still run.

Models: the sphere r = 10, the torus R = 30 / r = 10 and the vase (examples/vase.rsub, a
free-form profile), each at deviation bounds 1e-3 and 1e-4 of the model's size (the diagonal of
its bounding box). For each peer and bound the peer's resolution parameters are searched for
the fewest triangles whose measured deviation is within the bound (`search`):

- revsub: ``levels`` and ``segments`` (and the circle's ``points`` for the sphere and torus);
  `revsub_settings` is where a future ``--tolerance E`` will replace the search;
- OpenSCAD: ``rotate_extrude($fn = N) polygon(...)``: N and the profile polygon (a regular
  polygon of the circle; for the vase the fewest points of the exact limit profile whose chords
  stay within a profile tolerance, corners kept: `simplify`);
- build123d: ``export_stl(solid, tolerance, angular_tolerance)`` of the exact solid (``Sphere``,
  ``Torus``; the vase's profile as lines and an interpolating B-spline through its exact limit
  points, revolved);
- Blender: the UV sphere and torus primitives (segments and rings), and for the vase the same
  profile polygons as OpenSCAD spun about the axis (``bmesh.ops.spin``) in N steps.

Deviation (`deviation`), the same for every peer: the largest distance to the exact surface over
every vertex, every edge midpoint and every face centroid of the STL each peer wrote. For a
surface of revolution that is the distance in the (r, z) half-plane from (hypot(x, y), z) to the
profile curve: analytic for the sphere and torus; for the vase the distance to revsub's exact
limit profile at level `REFERENCE_LEVEL` as a dense polyline (`Polyline`), whose own chord error
is measured and printed. `verify` checks the measurement against a closed form first. The
chosen mesh of every peer is measured once more on a barycentric grid of `DENSE` steps a side
in every face ("dense dev"): a face's worst point need not be a vertex, an edge midpoint or its
centroid (where a profile chord's error peaks away from its middle, say), and a mesher that
placed its points for the first measure alone would pass it and fail this one.

Times: the whole process writing the binary STL (start-up and imports included), best of
``--repeat`` fresh runs (3 for a peer whose run takes more than `SLOW` seconds, 1 above
`VERY_SLOW`). The searches run
in persistent processes where a peer allows it (build123d, Blender) and are not timed.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent / "peers"
sys.path.insert(0, str(ROOT))  # this checkout's revsub, whatever else is installed

from revsub.kernel.profile import limit_profile  # noqa: E402
from revsub.lang.source import Source  # noqa: E402
from revsub.model import load  # noqa: E402

PY = sys.executable
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
BOUNDS = (1e-3, 1e-4)
REFERENCE_LEVEL = 12
#: the vase's mesh points that round to the same multiple of GRID × size are measured once
GRID = 5e-8
#: a peer whose single run takes longer than this many seconds is timed 3 times, not --repeat
SLOW = 5.0
#: ... and once if it takes longer than this
VERY_SLOW = 30.0
MILLION = 1_048_576
#: the dense check of each peer's chosen mesh: a barycentric grid of DENSE steps a side in every
#: face (45 points), for meshes of at most DENSE_MAX triangles
DENSE = 8
DENSE_MAX = 200_000
PEERS = ("revsub", "openscad", "build123d", "blender")


# ---------------------------------------------------------------- exact surfaces and models


class Polyline:
    """Distance in the plane from points to a polyline (n, 2), vectorised.

    The nearest point of the polyline lies on a segment with an end point within d₁ + L/2 of the
    query point (d₁: distance to the nearest vertex, L: the longest segment). The k nearest
    vertices (cKDTree) are taken, k doubled for the points where the k-th of them is still
    inside that radius, and the segments on both sides of each are measured: exact, not a guess.
    """

    def __init__(self, points: np.ndarray):
        self.p = np.ascontiguousarray(points, dtype=np.float64)
        self.tree = cKDTree(self.p)
        self.reach = 0.5 * np.linalg.norm(np.diff(self.p, axis=0), axis=1).max()

    def _segments(self, q: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Distance from each point q (P, 2) to the nearest of its segments starts (P, k)."""
        best = np.full(q.shape[0], np.inf)
        for s in starts.T:  # one candidate per point at a time: small arrays, no (P, k, 2) copies
            a = self.p[s]
            ab = self.p[s + 1] - a
            aq = q - a
            t = np.clip((aq * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-300), 0, 1)
            np.minimum(best, np.hypot(*(aq - t[:, None] * ab).T), out=best)
        return best

    def distance(self, q: np.ndarray, grid: float = 0.0) -> np.ndarray:
        """Distances (P,) of the points q (P, 2). With ``grid`` > 0, points that round to the
        same multiple of it are measured once, at one of them (an error up to grid/√2: meshes
        of revolution repeat each (r, z) all around a ring)."""
        if grid:
            key = np.round(q / grid).astype(np.int64)
            _, first, inverse = np.unique(key[:, 0] * (1 << 32) + key[:, 1], return_index=True,
                                          return_inverse=True)
            return self.distance(q[first])[inverse]
        n = self.p.shape[0]
        out = np.empty(q.shape[0])
        todo = np.arange(q.shape[0])
        d1 = None
        k = 8
        while todo.size:
            k = min(k, n)
            dk, ik = self.tree.query(q[todo], k=k, workers=-1)
            if d1 is None:
                d1 = dk[:, 0]
            starts = np.concatenate([np.clip(ik - 1, 0, n - 2), np.clip(ik, 0, n - 2)], axis=1)
            best = self._segments(q[todo], starts)
            done = (dk[:, -1] > d1[todo] + self.reach) | (k == n)
            out[todo[done]] = best[done]
            todo = todo[~done]
            k *= 2
        return out


@dataclass
class Model:
    """A solid of revolution: its exact profile and what each peer is given of it."""

    name: str
    size: float  # bounding-box diagonal
    distance: Callable[[np.ndarray, np.ndarray], np.ndarray]  # (r, z) → distance to the surface
    rsub: str  # revsub model text with params m (segments) and, for circles, n (points)
    r_max: float  # largest distance from the axis: sets the ring resolution
    curve_radius: float  # smallest radius of curvature of a circle profile (0: free-form)
    profile_turn: float = math.pi  # the circle profile's angle: π (sphere), 2π (torus)
    pieces: list = field(default_factory=list)  # free-form: dense limit points between corners
    notes: list = field(default_factory=list)


SPHERE_RSUB = """units mm
param r = 10
param n = 8
param m = 8
profile half { circle center (0, 0) radius r points n }
solid sphere = revolve half segments m levels 4
"""
TORUS_RSUB = """units mm
param n = 8
param m = 16
profile tube closed { circle center (30, 0) radius 10 points n }
solid torus = revolve tube segments m levels 4
"""


def sphere_model() -> Model:
    R = 10.0
    return Model("sphere", 2 * R * math.sqrt(3), lambda r, z: np.abs(np.hypot(r, z) - R),
                 SPHERE_RSUB, R, R, math.pi)


def torus_model() -> Model:
    R, r0 = 30.0, 10.0
    return Model("torus", math.sqrt(2 * (2 * (R + r0)) ** 2 + (2 * r0) ** 2),
                 lambda r, z: np.abs(np.hypot(r - R, z) - r0), TORUS_RSUB, R + r0, r0,
                 2 * math.pi)


def vase_model() -> Model:
    """examples/vase.rsub; its exact limit profile at REFERENCE_LEVEL as the reference."""
    text = (ROOT / "examples" / "vase.rsub").read_text()
    text = re.sub(r"segments \d+", "segments m", text).replace("units mm", "units mm\nparam m = 12")
    shape = load(Source.from_bytes(text.encode(), "vase.rsub")).shapes["vase"]
    p = shape.profile

    def samples(level):
        return limit_profile(p.points, p.tensions, kind=p.kind, poles=shape.poles,
                             ends=shape.ends, levels=level)

    dense, _, corners = thin(*samples(REFERENCE_LEVEL)[::2])
    reference = Polyline(dense)
    # the reference's own chord error: the next level's new limit points, measured against it
    finer = samples(REFERENCE_LEVEL + 1)[0]
    chord = float(reference.distance(finer).max())
    lo, hi = dense.min(axis=0), dense.max(axis=0)
    size = math.hypot(2 * math.sqrt(2) * hi[0], hi[1] - lo[1])
    cuts = [0, *corners, dense.shape[0] - 1]
    pieces = [dense[a : b + 1] for a, b in itertools.pairwise(cuts)]
    grid = GRID * size
    m = Model("vase", size, lambda r, z: reference.distance(np.column_stack([r, z]), grid), text,
              float(hi[0]), 0.0, pieces=pieces)
    m.notes.append(f"vase reference: limit profile at level {REFERENCE_LEVEL}, {dense.shape[0]:,} "
                   f"points; its chord error (level-{REFERENCE_LEVEL + 1} points) {chord:.1e} mm "
                   f"= {chord / size:.1e} of the size; points of a mesh within {grid:.0e} mm "
                   "of each other measured once")
    return m


def thin(points: np.ndarray, corners: list[int]):
    """Drop the points closer than half the longest segment to the last one kept (the limit
    curve slows to a stop at a sharp corner, bunching its samples: a point near the corner would
    have thousands of vertices within reach). Ends and corners are kept.
    Returns (points (k, 2), None, corners as indices into them)."""
    h = 0.5 * np.linalg.norm(np.diff(points, axis=0), axis=1).max()
    must = {0, points.shape[0] - 1, *corners}
    keep, last = [], None
    for i, p in enumerate(points):
        if i in must or last is None or math.dist(p, last) >= h:
            if keep and i in must and i - 1 not in keep and math.dist(p, last) < h:
                keep.pop()  # the point just kept is too close to this corner or end
            keep.append(i)
            last = p
    where = {k: j for j, k in enumerate(keep)}
    return points[keep], None, [where[c] for c in corners]


# ---------------------------------------------------------------- measurement


def read_stl(path) -> np.ndarray:
    """Binary STL → triangles (F, 3, 3) float64."""
    data = Path(path).read_bytes()
    n = int(np.frombuffer(data, "<u4", 1, 80)[0])
    rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    return np.frombuffer(data, rec, n, 84)["v"].astype(np.float64)


def deviation(tris: np.ndarray, model: Model, chunk: int = 200_000, dense: int = 0) -> float:
    """Largest distance to the exact surface over every vertex, edge midpoint and face centroid
    of the triangles (F, 3, 3); with ``dense`` = k, over the points of a barycentric grid of k
    steps a side in every face instead ((k + 1)(k + 2)/2 points a face: the faces' worst points
    need not be among the first ones, e.g. where a profile chord's error peaks off its middle).
    """
    worst = 0.0
    if dense:
        w = np.array([(i / dense, j / dense, 1 - (i + j) / dense)
                      for i in range(dense + 1) for j in range(dense + 1 - i)])
        chunk = max(1, chunk // w.shape[0])
    for s in range(0, tris.shape[0], chunk):
        t = tris[s : s + chunk]
        if dense:
            pts = np.einsum("wk,fkd->fwd", w, t).reshape(-1, 3)
        else:
            pts = np.concatenate([
                t.reshape(-1, 3),
                (0.5 * (t + np.roll(t, -1, axis=1))).reshape(-1, 3),
                t.mean(axis=1),
            ])
        d = model.distance(np.hypot(pts[:, 0], pts[:, 1]), pts[:, 2])
        worst = max(worst, float(d.max()))
    return worst


def measure_file(path, model: Model) -> tuple[int, float]:
    tris = read_stl(path)
    return tris.shape[0], deviation(tris, model)


# ---------------------------------------------------------------- search


def search(evaluate, coarse_a, coarse_b, bound):
    """Fewest triangles within the bound over a grid of two resolution parameters.

    ``coarse_a``, ``coarse_b``: the values of each parameter from coarse to fine; the deviation
    falls and the triangle count rises along each. ``evaluate(a, b)`` → (triangles, deviation).
    A staircase walk (finest a, coarsest b; a step coarser in a after a success, finer in b after
    a failure) finds, for every a, the coarsest b within the bound: len(a) + len(b) evaluations.
    Returns (a, b, triangles, deviation) of the fewest triangles, or None.
    """
    best = None
    i, j = len(coarse_a) - 1, 0
    while i >= 0 and j < len(coarse_b):
        tris, dev = evaluate(coarse_a[i], coarse_b[j])
        if dev <= bound:
            if best is None or tris < best[2]:
                best = (coarse_a[i], coarse_b[j], tris, dev)
            i -= 1
        else:
            j += 1
    return best


def counts(lo: float, hi: float, ratio: float = 1.04, step: int = 1, least: int = 3) -> list[int]:
    """Whole numbers (multiples of ``step``, at least ``least``) from about lo to hi, each about
    ``ratio`` times the last."""
    out, x = [], max(lo, least)
    while x <= hi * ratio:
        v = max(least, step * math.ceil(x / step))
        if not out or v > out[-1]:
            out.append(v)
        x *= ratio
    return out


def chord_count(radius: float, angle: float, tol: float) -> float:
    """Segments of a circular arc of this radius and angle whose chords stay within tol."""
    return angle / (2 * math.acos(max(1 - tol / radius, -1.0)))


def simplify(points: np.ndarray, tol: float) -> np.ndarray:
    """The fewest of these points (greedily: each chord as long as it can be) whose chords stay
    within tol of every point between; the first and last kept. (n, 2) → (k, 2)."""

    def fits(i, j):
        a, d = points[i], points[j] - points[i]
        q = points[i + 1 : j] - a
        if not q.size:
            return True
        cross = np.abs(q[:, 0] * d[1] - q[:, 1] * d[0]) / max(np.hypot(*d), 1e-300)
        return cross.max() <= tol

    keep, i, n = [0], 0, points.shape[0]
    while i < n - 1:
        step = 1
        while i + 2 * step < n and fits(i, i + 2 * step):
            step *= 2
        lo, hi = i + step, min(i + 2 * step, n - 1)  # lo fits; find the last that fits
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if fits(i, mid) else (lo, mid)
        i = hi if fits(i, hi) else lo
        keep.append(i)
    return points[keep]


_POLYGONS: dict = {}


def profile_polygon(model: Model, b) -> np.ndarray:
    """The profile polygon OpenSCAD and Blender get: for a circle ``b`` segments (vertices on it),
    for the vase the simplified exact limit profile with chord tolerance ``b``."""
    key = (model.name, b)
    if key not in _POLYGONS:
        _POLYGONS[key] = _profile_polygon(model, b)
    return _POLYGONS[key]


def _profile_polygon(model: Model, b) -> np.ndarray:
    if model.name == "sphere":
        th = np.pi * np.arange(b + 1) / b
        pts = model.curve_radius * np.column_stack([np.sin(th), -np.cos(th)])
        pts[[0, -1], 0] = 0.0
        return pts
    if model.name == "torus":
        th = 2 * np.pi * np.arange(b) / b
        return np.column_stack([30.0 + 10.0 * np.cos(th), 10.0 * np.sin(th)])
    parts = [simplify(p, b) for p in model.pieces]
    return np.concatenate([parts[0], *[p[1:] for p in parts[1:]]])


def profile_grid(model: Model, bound: float):
    """Coarse-to-fine values of the profile resolution, and of the ring count, for a bound
    (a fraction of the size)."""
    tol = bound * model.size
    ring = chord_count(model.r_max, 2 * math.pi, tol)
    rings = counts(0.6 * ring, 3 * ring)
    if model.curve_radius:
        prof = chord_count(model.curve_radius, model.profile_turn, tol)
        return counts(0.6 * prof, 3 * prof), rings
    return [tol * 0.95**j for j in range(70)], rings


# ---------------------------------------------------------------- the peers


@dataclass
class Choice:
    """A peer's fewest-triangle setting for one model and bound: what to run and what it gave."""

    setting: dict
    command: list[str]
    out: Path
    triangles: int = 0
    deviation: float = math.nan
    seconds: float = math.nan
    runs: int = 0
    dense: float = math.nan


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def revsub_settings(model: Model, bound: float) -> dict:
    """revsub's settings for the bound: ``--tolerance E`` with E the bound in mm (revsub picks
    the profile samples and the ring count itself; the model's ``segments m`` is left out so
    that the ring count is free). ``REVSUB_PEERS_LEVELS=1`` searches uniform levels instead, as
    before ``--tolerance`` existed (`revsub_levels_settings`)."""
    if os.environ.get("REVSUB_PEERS_LEVELS") != "1":
        return {"tolerance": bound * model.size}
    return revsub_levels_settings(model, bound)


def revsub_levels_settings(model: Model, bound: float) -> dict:
    """The fewest triangles over levels K and segments m (and the circle's points n), each
    mesh measured in process: revsub with uniform refinement."""
    circle = bool(model.curve_radius)
    step = 1 if model.name == "torus" else 2  # the π-revolve needs even segments and points
    best = None
    for K in range(9):
        scale = 2**K
        ring = chord_count(model.r_max, 2 * math.pi, bound * model.size) / scale
        ms = counts(0.6 * ring, 3 * ring, step=step, least=4)
        if circle:
            prof = chord_count(model.curve_radius, model.profile_turn, bound * model.size) / scale
            if model.name == "sphere":
                prof *= 2  # n counts the points around the full circle
            ns = counts(0.6 * prof, 3 * prof, step=step, least=4)
        else:
            ns = [None]

        def evaluate(m, n, K=K):
            params = {"m": m} if n is None else {"m": m, "n": n}
            shape = load(Source.from_bytes(model.rsub.encode(), model.name), params,
                         levels=K).shapes[model.name]
            mesh = shape.mesh()
            tris = mesh.vertices[mesh.triangulate()]
            return tris.shape[0], deviation(tris, model)

        found = search(evaluate, ms, ns, bound * model.size)
        if found and (best is None or found[2] < best[2]):
            best = (*found[:3], K)
    if best is None:
        raise RuntimeError(f"revsub: no setting within {bound} for {model.name}")
    m, n, _, K = best
    return {"levels": K, "m": m, **({} if n is None else {"n": n})}


def revsub_command(model: Model, setting: dict, out: Path, tmp: Path) -> list[str]:
    text = model.rsub
    if "tolerance" in setting:  # the ring count is revsub's to choose
        text = re.sub(r" segments \w+", "", text)
    src = _write(tmp / f"{model.name}.rsub", text)
    cmd = [PY, "-m", "revsub", "build", str(src), "-o", str(out)]
    if "tolerance" in setting:
        return [*cmd, "--tolerance", repr(setting["tolerance"])]
    cmd += ["--levels", str(setting["levels"])]
    for k in ("m", "n"):
        if k in setting:
            cmd += ["-D", f"{k}={setting[k]}"]
    return cmd


def peer_revsub(model: Model, bound: float, tmp: Path, setting: dict | None = None) -> Choice:
    setting = setting or revsub_settings(model, bound)
    out = tmp / "revsub.stl"
    return Choice(setting, revsub_command(model, setting, out, tmp), out)


def openscad_command(model: Model, fn: int, b, out: Path, tmp: Path) -> list[str]:
    pts = ", ".join(f"[{x!r}, {z!r}]" for x, z in profile_polygon(model, b).tolist())
    scad = _write(tmp / f"{model.name}.scad", f"rotate_extrude($fn = {fn}) polygon([{pts}]);\n")
    return ["openscad", "-o", str(out), "--export-format", "binstl", str(scad)]


def peer_openscad(model: Model, bound: float, tmp: Path, setting: dict | None = None) -> Choice:
    out = tmp / "openscad.stl"

    def evaluate(fn, b):
        subprocess.run(openscad_command(model, fn, b, out, tmp), check=True,
                       capture_output=True)
        return measure_file(out, model)

    if setting is None:
        profiles, rings = profile_grid(model, bound)
        found = search(evaluate, rings, profiles, bound * model.size)
        if found is None:
            raise RuntimeError(f"openscad: no setting within {bound} for {model.name}")
        setting = {"fn": found[0], "profile": found[1],
                   "points": len(profile_polygon(model, found[1]))}
    return Choice(setting, openscad_command(model, setting["fn"], setting["profile"], out, tmp),
                  out)


class Worker:
    """A peer process answering JSON requests, one per line (the searches)."""

    def __init__(self, cmd):
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, env=ENV)

    def __call__(self, req: dict) -> None:
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        while True:  # Blender prints its own messages on stdout too
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError("the peer process ended")
            if line.startswith("{"):
                return

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def build123d_request(model: Model, tol: float, ang: float, out: Path) -> dict:
    req = {"out": str(out), "tolerance": tol, "angular_tolerance": ang}
    if model.name == "sphere":
        return {**req, "model": "sphere", "R": 10.0}
    if model.name == "torus":
        return {**req, "model": "torus", "R": 30.0, "r": 10.0}
    return {**req, "model": "pieces", "pieces": vase_pieces(model)}


def vase_pieces(model: Model) -> list[dict]:
    """The vase profile for build123d: straight pieces as lines, the curve as the points a
    B-spline interpolates (every 8th exact limit point, the ends kept)."""
    pieces = []
    for p in model.pieces:
        d = p[-1] - p[0]
        off = np.abs((p[:, 0] - p[0, 0]) * d[1] - (p[:, 1] - p[0, 1]) * d[0]) / np.hypot(*d)
        if off.max() <= 1e-12 * model.size:
            pieces.append({"line": [p[0].tolist(), p[-1].tolist()]})
        else:
            idx = np.r_[np.arange(0, p.shape[0] - 1, 8), p.shape[0] - 1]
            pieces.append({"spline": p[idx].tolist()})
    return pieces


def _json_command(python: str, script: str, req: dict, tmp: Path, name: str) -> list[str]:
    path = _write(tmp / f"{name}.json", json.dumps(req))
    return [python, str(HERE / script), str(path)]


def peer_build123d(model: Model, bound: float, tmp: Path, setting: dict | None = None,
                   worker: Worker | None = None) -> Choice:
    out = tmp / "build123d.stl"
    if setting is None:
        angles = [1.0, 0.5, 0.3, 0.2, 0.1, 0.05]  # coarse → fine
        tols = [0.5 * 0.85**j for j in range(100)]

        def evaluate(ang, tol):
            worker(build123d_request(model, tol, ang, out))
            return measure_file(out, model)

        found = search(evaluate, angles, tols, bound * model.size)
        if found is None:
            raise RuntimeError(f"build123d: no setting within {bound} for {model.name}")
        setting = {"tolerance": found[1], "angular_tolerance": found[0]}
    req = build123d_request(model, setting["tolerance"], setting["angular_tolerance"], out)
    return Choice(setting, _json_command(PY, "build123d_peer.py", req, tmp, "build123d"), out)


def blender_request(model: Model, a: int, b, out: Path, spin: bool = False) -> dict:
    if spin:  # a closed profile polygon spun (the torus primitive stops at 256 × 256)
        return {"model": "polygon", "points": profile_polygon(model, b).tolist(), "steps": a,
                "closed": True, "out": str(out)}
    if model.name == "sphere":
        return {"model": "sphere", "R": 10.0, "u": a, "v": b, "out": str(out)}
    if model.name == "torus":
        return {"model": "torus", "R": 30.0, "r": 10.0, "major": a, "minor": b, "out": str(out)}
    return {"model": "polygon", "points": profile_polygon(model, b).tolist(), "steps": a,
            "out": str(out)}


def peer_blender(model: Model, bound: float, tmp: Path, setting: dict | None = None,
                 worker: Worker | None = None, python: str = "") -> Choice:
    out = tmp / "blender.stl"
    if setting is None:
        profiles, rings = profile_grid(model, bound)

        def evaluate(a, b):
            worker(blender_request(model, a, b, out))
            return measure_file(out, model)

        found = search(evaluate, rings, profiles, bound * model.size)
        if found is None:
            raise RuntimeError(f"blender: no setting within {bound} for {model.name}")
        setting = {"segments": found[0], "profile": found[1]}
        if model.name == "vase":
            setting["points"] = len(profile_polygon(model, found[1]))
    req = blender_request(model, setting["segments"], setting["profile"], out,
                          setting.get("spin", False))
    return Choice(setting, _json_command(python, "blender_peer.py", req, tmp, "blender"), out)


def million_build123d(model: Model, tmp: Path, worker: Worker) -> dict:
    """The build123d tolerance whose torus comes nearest 1,048,576 triangles. The count goes
    about as 1/tolerance: from a small mesh, one step to the million, one more if needed (each
    million-triangle try takes minutes)."""
    out = tmp / "build123d.stl"
    worker(build123d_request(model, 1e-3, 0.5, out))
    n = int(np.frombuffer(out.read_bytes()[80:84], "<u4")[0])
    tol, best = 1e-3 * n / MILLION, None
    for _ in range(2):
        worker(build123d_request(model, tol, 0.5, out))
        n = int(np.frombuffer(out.read_bytes()[80:84], "<u4")[0])
        if best is None or abs(n - MILLION) < abs(best[1] - MILLION):
            best = (tol, n)
        if abs(n - MILLION) < 0.05 * MILLION:
            break
        tol *= n / MILLION
    return {"tolerance": best[0], "angular_tolerance": 0.5}


# ---------------------------------------------------------------- timing and start-up


def timed(choice: Choice, model: Model, repeat: int) -> Choice:
    """Run the choice's whole process best-of-repeat (3 if slow, 1 if very slow), then measure
    what it wrote."""
    times = []

    def runs():
        if not times or times[0] <= SLOW:
            return repeat
        return 1 if times[0] > VERY_SLOW else min(repeat, 3)

    while len(times) < runs():
        t = time.perf_counter()
        subprocess.run(choice.command, check=True, capture_output=True, env=ENV)
        times.append(time.perf_counter() - t)
    choice.seconds, choice.runs = min(times), len(times)
    choice.triangles, choice.deviation = measure_file(choice.out, model)
    if choice.triangles <= DENSE_MAX:
        choice.dense = deviation(read_stl(choice.out), model, dense=DENSE)
    return choice


def wall(cmd, repeat) -> float:
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=ENV)
        best = min(best, time.perf_counter() - t)
    return best


def importtime(cmd: list[str]) -> dict:
    """``python -X importtime``: total import seconds, by top-level package (self times), and
    the costliest modules (cumulative)."""
    err = subprocess.run([PY, "-X", "importtime", *cmd], capture_output=True, text=True,
                         env=ENV, check=True).stderr
    rows = []
    for line in err.splitlines():
        m = re.match(r"import time:\s+(\d+) \|\s+(\d+) \|(\s*)(\S+)", line)
        if m:
            rows.append((int(m[1]) * 1e-6, int(m[2]) * 1e-6, len(m[3]), m[4]))
    packages: dict[str, float] = {}
    for self_s, _, _, name in rows:
        top = name.split(".")[0]
        packages[top] = packages.get(top, 0.0) + self_s
    top_level = min(r[2] for r in rows)
    total = sum(r[1] for r in rows if r[2] == top_level)
    heavy = sorted((r for r in rows if r[3].startswith("revsub")), key=lambda r: -r[1])[:8]
    return {"total": total, "packages": dict(sorted(packages.items(), key=lambda kv: -kv[1])),
            "revsub modules": {r[3]: r[1] for r in heavy}}


def startup(tmp: Path, sphere: Model, setting: dict, repeat: int) -> dict:
    """The floor (``python -c "import numpy"``) and where revsub's own process spends its time."""
    out = tmp / "startup.stl"
    build = revsub_command(sphere, setting, out, tmp)
    res = {
        "python -c pass": wall([PY, "-c", "pass"], repeat),
        'python -c "import numpy"': wall([PY, "-c", "import numpy"], repeat),
        'python -c "import revsub"': wall([PY, "-c", "import revsub"], repeat),
        "revsub --help": wall([PY, "-m", "revsub", "--help"], repeat),
        "revsub build sphere (1e-3)": wall(build, repeat),
    }
    runs = [importtime(["-c", "import revsub"]) for _ in range(3)]
    res["import revsub (importtime)"] = min(r["total"] for r in runs)
    build_runs = [importtime(build[1:]) for _ in range(3)]
    res["build: imports"] = min(build_runs, key=lambda r: r["total"])
    return res


# ---------------------------------------------------------------- verification


def verify(tmp: Path, have_openscad: bool) -> list[str]:
    """The measurement against a closed form: OpenSCAD's ``rotate_extrude($fn = N)`` of a
    regular half K-gon (K even, a vertex on the equator) of the sphere r = 10. Its deepest
    sampled point is the midpoint of the diagonal of an equatorial quad (the circumcentre of a
    right triangle is the midpoint of its hypotenuse): with α = 2π/N, β = π/K, the diagonal's
    angle γ has cos γ = cos α cos β and the deviation is r (1 − cos(γ/2)). The same mesh is
    measured against the sphere's profile as a dense polyline too (the vase's method)."""
    sphere = sphere_model()
    lines = []
    th = np.linspace(0.0, np.pi, 2**14 + 1)
    poly = Polyline(10.0 * np.column_stack([np.sin(th), -np.cos(th)]))
    as_poly = Model("sphere", sphere.size, lambda r, z: poly.distance(np.column_stack([r, z])),
                    "", 10.0, 10.0)
    for N, K in ((24, 12), (60, 40), (200, 64)):
        a, b = 2 * np.pi / N, np.pi / K
        exact = 10.0 * (1 - math.sqrt((1 + math.cos(a) * math.cos(b)) / 2))
        meshes = [("numpy, float64", _uv_mesh(N, K))]
        if have_openscad:
            out = tmp / "verify.stl"
            subprocess.run(openscad_command(sphere, N, K, out, tmp), check=True,
                           capture_output=True)
            meshes.append(("OpenSCAD", read_stl(out)))
        for source, tris in meshes:
            got, got_poly = deviation(tris, sphere), deviation(tris, as_poly)
            on = np.abs(np.linalg.norm(tris.reshape(-1, 3), axis=1) - 10.0).max()
            lines.append(f"check $fn={N}, half {K}-gon ({source}): closed form {exact:.9f}, "
                         f"measured {got:.9f}, via a 16,385-point polyline {got_poly:.9f} mm "
                         f"(vertices off the sphere by <= {on:.1e})")
    return lines


def _uv_mesh(N: int, K: int) -> np.ndarray:
    """rotate_extrude of the half K-gon as OpenSCAD makes it, in float64, built here."""
    th, ph = np.pi * np.arange(K + 1) / K, 2 * np.pi * np.arange(N + 1) / N
    P = 10.0 * np.stack([np.sin(th)[:, None] * np.cos(ph), np.sin(th)[:, None] * np.sin(ph),
                         -np.cos(th)[:, None] + 0 * ph], axis=-1)
    a, b, c, d = P[:-1, :-1], P[:-1, 1:], P[1:, 1:], P[1:, :-1]
    return np.concatenate([np.stack([a, b, c], -2), np.stack([a, c, d], -2)]).reshape(-1, 3, 3)


# ---------------------------------------------------------------- the run


def bpy_python() -> str | None:
    cand = os.environ.get("REVSUB_BPY_PYTHON") or str(ROOT / ".peers" / "bpy-venv" / "bin" /
                                                      "python")
    if not Path(cand).exists():
        return None
    ok = subprocess.run([cand, "-c", "import bpy"], capture_output=True).returncode == 0
    return cand if ok else None


def available(skip) -> tuple[dict, list[str]]:
    found, missing = {}, []
    found["revsub"] = PY
    if "openscad" not in skip:
        if shutil.which("openscad"):
            found["openscad"] = shutil.which("openscad")
        else:
            missing.append("openscad: not on PATH (benchmarks/peers/install.sh installs it)")
    if "build123d" not in skip:
        if subprocess.run([PY, "-c", "import build123d"], capture_output=True).returncode == 0:
            found["build123d"] = PY
        else:
            missing.append(f"build123d: not importable by {PY}")
    if "blender" not in skip:
        bpy = bpy_python()
        if bpy:
            found["blender"] = bpy
        else:
            missing.append("blender: no bpy (set REVSUB_BPY_PYTHON or run "
                           "benchmarks/peers/install.sh for .peers/bpy-venv)")
    return found, missing


def run(args) -> dict:
    found, missing = available(set(args.skip))
    peers = [p for p in PEERS if p in found]
    t_start = time.perf_counter()
    result = {"peers": peers, "missing": missing, "rows": [], "notes": []}
    reused: dict = {}
    if args.reuse:  # the other peers' rows of an earlier run (their searches take minutes)
        for row in json.loads(Path(args.reuse).read_text())["rows"]:
            for peer, cell in row["peers"].items():
                if peer != "revsub" and "triangles" in cell:
                    reused.setdefault(peer, {})[row["model"], row["bound"]] = cell
        result["notes"].append(f"OpenSCAD, build123d and Blender rows reused from {args.reuse}")
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        result["notes"] += verify(tmp, "openscad" in found)
        models = [sphere_model(), torus_model(), vase_model()]
        for m in models:
            result["notes"] += m.notes
        b123 = Worker([PY, str(HERE / "build123d_peer.py"), "--serve"]) \
            if "build123d" in found else None
        blend = Worker([found["blender"], str(HERE / "blender_peer.py"), "--serve"]) \
            if "blender" in found else None
        if b123 and "vase" in [m.name for m in models] and "build123d" not in reused:
            result["notes"].append(_spline_error(models[2], tmp))
        jobs = [(m, b, None) for m in models for b in BOUNDS if m.name in args.models]
        if not args.no_million:
            jobs.append((models[1], None, MILLION))
        for model, bound, million in jobs:
            row = {"model": model.name, "bound": bound, "size": model.size, "peers": {}}
            if million:
                row["bound"] = "1M"
            for peer in peers:
                sub = tmp / peer
                sub.mkdir(exist_ok=True)
                if peer in reused and (model.name, row["bound"]) in reused[peer]:
                    cell = {**reused[peer][model.name, row["bound"]], "reused": args.reuse}
                    if "dense deviation" not in cell and cell["triangles"] <= DENSE_MAX:
                        cell["dense deviation"] = _dense_again(peer, model, bound, cell, sub,
                                                               b123, blend, found)
                    row["peers"][peer] = cell
                    continue
                t0 = time.perf_counter()
                try:
                    choice = _choose(peer, model, bound, million, sub, b123, blend, found)
                    timed(choice, model, args.repeat)
                except (RuntimeError, subprocess.CalledProcessError) as exc:
                    row["peers"][peer] = {"error": str(exc)[-300:]}
                    continue
                row["peers"][peer] = {
                    "triangles": choice.triangles, "seconds": choice.seconds,
                    "deviation": choice.deviation, "dense deviation": choice.dense,
                    "runs": choice.runs,
                    "setting": choice.setting, "search seconds": time.perf_counter() - t0,
                }
            result["rows"].append(row)
            if args.save:
                Path(args.save).write_text(json.dumps(result, indent=1, default=float))
            if not args.json:
                print(f"  ... {model.name} {row['bound']} done", file=sys.stderr, flush=True)
        for w in (b123, blend):
            if w:
                w.close()
        sphere_setting = {"levels": 0, "m": 56, "n": 52}  # the sphere at 1e-3 (as found)
        for row in result["rows"]:
            if row["model"] == "sphere" and row["bound"] == BOUNDS[0]:
                sphere_setting = row["peers"]["revsub"].get("setting", sphere_setting)
        result["startup"] = startup(tmp, models[0], sphere_setting, args.repeat)
    result["benchmark seconds"] = time.perf_counter() - t_start
    return result


def _choose(peer, model, bound, million, sub, b123, blend, found) -> Choice:
    if million:  # the 1,048,576-triangle torus
        setting = {
            "revsub": {"levels": 6, "m": 16, "n": 8},
            "openscad": {"fn": 1024, "profile": 512, "points": 512},
            "blender": {"segments": 1024, "profile": 512, "spin": True},
        }.get(peer)
        if peer == "build123d":
            setting = million_build123d(model, sub, b123)
    else:
        setting = None
    if peer == "revsub":
        return peer_revsub(model, bound, sub, setting)
    if peer == "openscad":
        return peer_openscad(model, bound, sub, setting)
    if peer == "build123d":
        return peer_build123d(model, bound, sub, setting, b123)
    return peer_blender(model, bound, sub, setting, blend, found["blender"])


def _dense_again(peer, model, bound, cell, sub, b123, blend, found) -> float:
    """The dense deviation of a reused row: its setting built once more (not timed)."""
    if peer == "openscad":
        choice = peer_openscad(model, bound, sub, cell["setting"])
    elif peer == "build123d":
        choice = peer_build123d(model, bound, sub, cell["setting"], b123)
    else:
        choice = peer_blender(model, bound, sub, cell["setting"], blend, found["blender"])
    subprocess.run(choice.command, check=True, capture_output=True, env=ENV)
    tris = read_stl(choice.out)
    if tris.shape[0] != cell["triangles"]:
        raise RuntimeError(f"{peer}: the reused setting gave {tris.shape[0]} triangles, "
                           f"not {cell['triangles']}")
    return deviation(tris, model, dense=DENSE)


def _spline_error(vase: Model, tmp: Path) -> str:
    """How far build123d's vase profile (lines and an interpolating B-spline) is from the exact
    limit profile: both ways, at 20,001 points per B-spline and at every reference point."""
    code = (
        "import json, sys\n"
        f"sys.path.insert(0, {str(HERE)!r})\n"
        "import build123d_peer as p\n"
        "req = json.load(open(sys.argv[1]))\n"
        "s = p.solid(req)\n"
        "edges = [e for e in s.edges() if e.geom_type.name == 'BSPLINE']\n"
        "pts = [[v.X, v.Z] for e in edges for v in (e @ (i / 20000) for i in range(20001))]\n"
        "print(json.dumps(pts))\n"
    )
    req = _write(tmp / "spline.json", json.dumps(build123d_request(vase, 1e-3, 0.5, tmp / "x")))
    out = subprocess.run([PY, "-c", code, str(req)], capture_output=True, text=True, env=ENV)
    if out.returncode:
        return f"build123d vase B-spline: not checked ({out.stderr.strip()[-200:]})"
    on_curve = np.array(json.loads(out.stdout))
    r = np.hypot(on_curve[:, 0], 0.0)
    spline_to_exact = float(vase.distance(r, on_curve[:, 1]).max())
    curve = vase.pieces[1]
    exact_to_spline = float(Polyline(on_curve).distance(curve).max())
    return (f"build123d vase B-spline: {spline_to_exact:.1e} mm from the exact profile at 20,001 "
            f"points; exact points {exact_to_spline:.1e} mm from it (a 20,001-point polyline of "
            "it: includes that polyline's chord error)")


# ---------------------------------------------------------------- printing


def _fmt_row(row, peers) -> str:
    bound = row["bound"]
    label = "1M tris" if bound == "1M" else f"{bound:.0e} = {bound * row['size']:.4f}"
    cells = [f"{row['model']:<6}", f"{label:<20}"]
    for p in peers:
        c = row["peers"].get(p, {})
        if "triangles" in c:
            slow = "*" if c["runs"] < 7 else " "
            dense = c.get("dense deviation", math.nan)
            cells.append(f"{c['triangles']:>11,} {c['seconds']:7.3f}{slow} {c['deviation']:.2e}"
                         f" {dense:.2e}")
        else:
            cells.append(f"{'failed' if c else 'missing':>37}")
    return "| " + " | ".join(cells) + " |"


def print_tables(res) -> None:
    peers = res["peers"]
    for m in res["missing"]:
        print(f"MISSING peer {m}")
    print()
    head = ["model ", f"{'bound (of size = mm)':<20}"] + [
        f"{p + ': triangles, s, dev, dense dev mm':>37}" for p in peers]
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join("-" * (len(h) + 2) for h in head) + "|")
    for row in res["rows"]:
        print(_fmt_row(row, peers))
    print()
    print("s: whole process writing the binary STL, best of 7 fresh runs (* best of 3: slow). dev:"
          " largest distance to the exact surface over vertices, edge midpoints and centroids;"
          f" dense dev: over a barycentric grid of {DENSE} steps a side in every face.")
    print()
    print("Settings found (fewest triangles within the bound):")
    for row in res["rows"]:
        for p in peers:
            c = row["peers"].get(p, {})
            what = c.get("setting", c.get("error"))
            if isinstance(what, dict):
                what = ", ".join(f"{k}={_short(v)}" for k, v in what.items())
            print(f"  {row['model']:<6} {row['bound']!s:<6} {p:<9} {what}")
    print()
    for n in res["notes"]:
        print(n)
    print()
    s = res["startup"]
    print("Start-up (fresh processes, best of the runs):")
    for k, v in s.items():
        if isinstance(v, float):
            print(f"  {k:<32} {v:7.3f} s")
    b = s["build: imports"]
    print(f"  imports of `revsub build` (python -X importtime): {b['total']:.3f} s; self time by "
          "package:")
    print("    " + ", ".join(f"{k} {v:.3f}" for k, v in list(b["packages"].items())[:10]))
    print("  costliest revsub modules (cumulative, their imports included):")
    print("    " + ", ".join(f"{k} {v:.3f}" for k, v in b["revsub modules"].items()))
    print()
    print(f"benchmark: {res['benchmark seconds']:.0f} s")


def _short(v):
    return f"{v:.3g}" if isinstance(v, float) else v


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=7, help="fresh runs timed per row (best of)")
    ap.add_argument("--json", action="store_true", help="print one JSON object, no tables")
    ap.add_argument("--skip", nargs="*", default=[], choices=PEERS[1:], help="peers to leave out")
    ap.add_argument("--models", nargs="*", default=["sphere", "torus", "vase"],
                    choices=["sphere", "torus", "vase"], help="models to run (all by default)")
    ap.add_argument("--no-million", action="store_true", help="leave out the 1M-torus row")
    ap.add_argument("--save", metavar="FILE", help="write the JSON after every row")
    ap.add_argument("--reuse", metavar="FILE",
                    help="take the other peers' rows from an earlier --save (revsub is run)")
    args = ap.parse_args()
    res = run(args)
    if args.json:
        print(json.dumps(res, indent=1, default=float))
    else:
        print_tables(res)


if __name__ == "__main__":
    main()
