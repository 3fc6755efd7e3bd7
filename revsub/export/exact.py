"""Exact solids and their measures through OpenCASCADE (OCP), for `revsub compare`.

build123d's exact ``Sphere``, ``Cylinder`` and ``Torus`` (and any OCC shape) queried through
OCP: volume (Gauss–Kronrod integration, ``BRepGProp.VolumePropertiesGK_s``; the default
``VolumeProperties_s`` is off by up to 7e-5 on B-spline solids), area, bounding-box diagonal and
point-to-surface distances (``BRepExtrema_DistShapeShape`` against the solid's faces, so that a
point inside the solid is not at distance 0). OCP and build123d are imported when called.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MissingDependency

_MISSING = "revsub compare needs build123d: pip install 'revsub[cad]' (or revsub[build123d])"


@dataclass(frozen=True)
class Exact:
    """An exact solid: the OCC shape and its measures."""

    shape: object  # TopoDS_Shape
    volume: float
    area: float
    size: float  # bounding-box diagonal


def _measure(occ) -> Exact:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    p = GProp_GProps()
    BRepGProp.VolumePropertiesGK_s(occ, p, 1e-10, True)
    volume = p.Mass()
    q = GProp_GProps()
    BRepGProp.SurfaceProperties_s(occ, q, 1e-10)
    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(occ, box, False, False)
    x0, y0, z0, x1, y1, z1 = box.Get()
    return Exact(occ, volume, q.Mass(), math.dist((x0, y0, z0), (x1, y1, z1)))


def exact_solid(kind: str, **dims) -> Exact:
    """build123d's exact solid: ``sphere`` (r, centred at the origin), ``cylinder`` (r, h, base
    at z = 0) or ``torus`` (R, r, in the xy plane); as built and queried through OCP."""
    try:
        from build123d import Align, Cylinder, Sphere, Torus
    except ImportError as exc:
        raise MissingDependency(_MISSING) from exc
    if kind == "sphere":
        part = Sphere(dims["r"])
    elif kind == "cylinder":
        part = Cylinder(dims["r"], dims["h"], align=(Align.CENTER, Align.CENTER, Align.MIN))
    elif kind == "torus":
        part = Torus(dims["R"], dims["r"])
    else:
        raise ValueError(f"no exact solid {kind!r}")
    return _measure(part.wrapped)


def measure(occ) -> Exact:
    """The measures of any OCC solid (for example revsub's own smooth B-rep)."""
    return _measure(occ)


def distances(exact: Exact, points: np.ndarray) -> np.ndarray:
    """Distance (N,) float64 from each point (N, 3) to the solid's boundary, by OCC."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt
    from OCP.TopAbs import TopAbs_SHELL
    from OCP.TopExp import TopExp_Explorer

    ex = TopExp_Explorer(exact.shape, TopAbs_SHELL)
    target = ex.Current() if ex.More() else exact.shape
    out = np.empty(points.shape[0])
    dist = BRepExtrema_DistShapeShape()
    dist.LoadS2(target)
    for i, (x, y, z) in enumerate(points.tolist()):
        dist.LoadS1(BRepBuilderAPI_MakeVertex(gp_Pnt(x, y, z)).Vertex())
        if not dist.Perform() or not dist.IsDone():
            raise RuntimeError("OCC's distance computation failed")
        out[i] = dist.Value()
    return out


def ellipsoid(a: float, c: float) -> Exact:
    """The exact ellipsoid of revolution x²/a² + y²/a² + z²/c² = 1: OCC's revolve of a half
    ellipse (Geom_Ellipse) closed along the axis."""
    from OCP.BRepBuilderAPI import (
        BRepBuilderAPI_MakeEdge,
        BRepBuilderAPI_MakeFace,
        BRepBuilderAPI_MakeWire,
    )
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeRevol
    from OCP.GC import GC_MakeArcOfEllipse
    from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Elips, gp_Pnt

    major, minor = max(a, c), min(a, c)
    # the ellipse in the xz plane; its major axis along x (a > c) or z (c > a)
    xdir = gp_Dir(1, 0, 0) if a >= c else gp_Dir(0, 0, 1)
    el = gp_Elips(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, -1, 0) if a >= c else gp_Dir(0, 1, 0),
                         xdir), major, minor)
    arc = GC_MakeArcOfEllipse(el, gp_Pnt(0, 0, -c), gp_Pnt(0, 0, c), True).Value()
    edge = BRepBuilderAPI_MakeEdge(arc).Edge()
    axis = BRepBuilderAPI_MakeEdge(gp_Pnt(0, 0, c), gp_Pnt(0, 0, -c)).Edge()
    wire = BRepBuilderAPI_MakeWire(edge, axis).Wire()
    face = BRepBuilderAPI_MakeFace(wire, True).Face()
    solid = BRepPrimAPI_MakeRevol(face, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)),
                                  2 * math.pi).Shape()
    ex = _measure(solid)
    if ex.volume < 0:
        ex = _measure(solid.Reversed())
    return ex


def cone(r: float, h: float) -> Exact:
    """build123d's exact ``Cone``: base radius r at z = 0, apex at z = h."""
    try:
        from build123d import Align, Cone
    except ImportError as exc:
        raise MissingDependency(_MISSING) from exc
    return _measure(Cone(r, 0, h, align=(Align.CENTER, Align.CENTER, Align.MIN)).wrapped)
