"""build123d peer of benchmarks/peers.py: an exact solid, tessellated and written as binary STL.

    python build123d_peer.py REQUEST.json    # one request: the whole process is what is timed
    python build123d_peer.py --serve         # JSON requests on stdin, one per line (the search)

A request is ``{"model": ..., "out": PATH, "tolerance": T, "angular_tolerance": A, ...}``:

- ``"sphere"``, ``R``: ``Sphere(R)``; ``"torus"``, ``R``, ``r``: ``Torus(R, r)`` (OCC's exact
  spherical and toroidal surfaces);
- ``"pieces"``, ``pieces``: a profile in the (x, z) plane from axis to axis, a list of
  ``{"line": [[x, z], [x, z]]}`` and ``{"spline": [[x, z], ...]}`` (an interpolating B-spline
  through the points: the exact limit curve to the accuracy benchmarks/peers.py reports), closed
  along the axis and revolved about it.

``export_stl(solid, out, tolerance, angular_tolerance)`` meshes it (OCC's BRepMesh, linear
deflection relative to the size of each edge and face) and writes it. In ``--serve`` mode the
triangulation is removed before each request, so every request meshes afresh.
"""

import json
import sys

from build123d import Axis, Edge, Face, Sphere, Torus, Vector, Wire, export_stl, revolve
from OCP.BRepTools import BRepTools

_SOLIDS: dict = {}


def _xz(p) -> Vector:
    return Vector(p[0], 0.0, p[1])


def solid(req: dict):
    model = req["model"]
    if model == "sphere":
        return Sphere(req["R"])
    if model == "torus":
        return Torus(req["R"], req["r"])
    if model == "pieces":
        edges = []
        for piece in req["pieces"]:
            if "line" in piece:
                edges.append(Edge.make_line(*map(_xz, piece["line"])))
            else:
                edges.append(Edge.make_spline([_xz(p) for p in piece["spline"]]))
        start, end = edges[0].start_point(), edges[-1].end_point()
        edges.append(Edge.make_line(end, start))  # along the axis
        return revolve(Face(Wire(edges)), Axis.Z)
    raise ValueError(f"unknown model {model!r}")


def write(req: dict, cache: bool = False) -> None:
    key = json.dumps({k: v for k, v in req.items() if k in ("model", "R", "r", "pieces")})
    shape = _SOLIDS.get(key) if cache else None
    if shape is None:
        shape = solid(req)
        if cache:
            _SOLIDS[key] = shape
    BRepTools.Clean_s(shape.wrapped)
    export_stl(shape, req["out"], tolerance=req["tolerance"],
               angular_tolerance=req["angular_tolerance"])


def main() -> None:
    if sys.argv[1:] == ["--serve"]:
        for line in sys.stdin:
            write(json.loads(line), cache=True)
            print("{}", flush=True)
    else:
        with open(sys.argv[1]) as f:
            write(json.load(f))


if __name__ == "__main__":
    main()
