"""revsub solids as build123d parts: ``RevsubPart`` and ``revolve_points``.

    from build123d import *
    from revsub.build123d import RevsubPart

    with BuildPart() as knob:
        RevsubPart("knob.rsub", params={"r": 12})
        Box(4, 40, 40, mode=Mode.SUBTRACT)

A `RevsubPart` is the smooth B-rep of a revsub solid (`revsub.export.brep.occ_shape`: the exact
revolve of the limit profile curve, no triangles) as a build123d `BasePartObject`, written like
build123d's own `Box` or `Torus`: inside ``with BuildPart():`` it is combined with the part by
its ``mode`` at every active location; outside it is a `Part` for algebra mode
(``Box(30, 30, 5) + RevsubPart(...)``).

Units: build123d is unitless (millimetres by convention), so a model's lengths are converted to
millimetres: a ``units cm`` model is scaled by 10, ``m`` by 1000, ``in`` by 25.4 (`MM_PER_UNIT`).

Only users of this module import build123d; ``import revsub`` and the ``revsub`` command never
do. See docs/plugins.md.
"""

from __future__ import annotations

import math
import numbers
import os
import re
from collections.abc import Iterable, Mapping
from typing import ClassVar

try:
    from build123d import (
        Align,
        BasePartObject,
        BuildPart,
        Edge,
        GeomType,
        Mode,
        RotationLike,
        Shape,
        Solid,
        Vector,
        Wire,
        tuplify,
    )
except ImportError as exc:  # say which extra brings it
    raise ImportError(
        "revsub.build123d needs build123d: pip install 'revsub[build123d]' (or revsub[cad])"
    ) from exc

from .plugin import MM_PER_UNIT, check_flag
from .plugin import load_solid as _load_solid
from .plugin import occ_solid_mm as _occ_solid_mm

__all__ = ["MM_PER_UNIT", "RevsubPart", "revolve_points", "rsub_text"]

# ---------------------------------------------------------------------------------------------
# build123d
# ---------------------------------------------------------------------------------------------


class RevsubPart(BasePartObject):
    """Part Object: a revsub solid (the smooth B-rep of a ``solid`` of a ``.rsub`` model).

    Args:
        source (str | os.PathLike): a ``.rsub`` file (a path-like, or a one-line str that ends
            in ``.rsub`` or names a file), or the text of a model
        solid (str, optional): the solid to use when the model defines several. Defaults to
            the only one
        params (dict[str, float], optional): values for the model's ``param``s, as ``-D``
            does on the command line. Defaults to None
        rotation (RotationLike, optional): angles to rotate about axes. Defaults to (0, 0, 0)
        align (Align | tuple[Align, Align, Align] | None, optional): align MIN, CENTER, or
            MAX of object. Defaults to None: the model's own coordinates (the axis of
            revolution is the z axis)
        mode (Mode, optional): combine mode. Defaults to Mode.ADD
        fewest_faces (bool, optional): one face per smooth stretch of the profile, so that
            fillets never meet a seam. Defaults to False: curved faces are cut at knots so
            that ``volume`` (OCC's default integration) is right to 5e-7

    Raises:
        RsubError: any problem with the model, the params or the choice of solid, located in
            the source (``.render()`` gives ``FILE:LINE:COL: error: ...`` and a caret)

    Lengths are millimetres: a model in cm, m or in is scaled (`MM_PER_UNIT`). Attributes:
    ``source``, ``solid_name``, ``params``, ``rotation``, ``align``, ``mode``, ``fewest_faces``,
    ``units`` (the
    model's), ``mm_per_unit`` and ``brep`` (the info of `revsub.export.brep.occ_shape`:
    ``method``, ``max_deviation`` in model units, ...).
    """

    _applies_to: ClassVar[list[str]] = [BuildPart._tag]

    def __init__(
        self,
        source: str | os.PathLike,
        *,
        solid: str | None = None,
        params: Mapping[str, float] | None = None,
        rotation: RotationLike = (0, 0, 0),
        align: Align | tuple[Align, Align, Align] | None = None,
        mode: Mode = Mode.ADD,
        fewest_faces: bool = False,
    ):
        check_flag("fewest_faces", fewest_faces)
        if not isinstance(mode, Mode):
            raise TypeError(f"mode must be a build123d Mode (e.g. Mode.ADD), not {mode!r}")
        if align is not None and not isinstance(align, Align) and not (
            isinstance(align, tuple) and len(align) == 3
            and all(isinstance(a, Align) for a in align)
        ):
            raise TypeError(f"align must be None, an Align or a tuple of three, not {align!r}")
        self.source = source
        self.params = dict(params) if params is not None else {}
        self.align = align
        self.fewest_faces = fewest_faces

        _, model, shape = _load_solid(source, solid, params)
        occ, info = _occ_solid_mm(model, shape, fewest_faces=fewest_faces)
        self.solid_name = shape.name
        self.units = model.units
        self.mm_per_unit = info["mm_per_unit"]
        self.brep = info

        part = Solid(occ)
        part.label = shape.name
        super().__init__(part=part, rotation=rotation, align=tuplify(align, 3), mode=mode)


# ---------------------------------------------------------------------------------------------
# A part from a control polygon, without a file
# ---------------------------------------------------------------------------------------------

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
#: how far off the XZ plane (y = 0) a 3-D point may be, relative to the polygon's size
_PLANE_TOLERANCE = 1e-9


def _num(v: float) -> str:
    """The shortest text that reads back as exactly v."""
    text = repr(float(v))
    return "0.0" if text == "-0.0" else text


def _wire_points(wire) -> tuple[list[tuple[float, float, float]], bool]:
    """The vertices of a Wire of straight edges in the wire's order, and whether it is closed."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools_WireExplorer
    from OCP.TopExp import TopExp

    pts = []
    ex = BRepTools_WireExplorer(wire.wrapped)
    last = None
    while ex.More():
        edge = Edge(ex.Current())
        if edge.geom_type != GeomType.LINE:
            raise ValueError(
                "revolve_points takes a control polygon: a Wire of straight edges only "
                f"(this one has a {edge.geom_type.name} edge)"
            )
        p = BRep_Tool.Pnt_s(ex.CurrentVertex())
        pts.append((p.X(), p.Y(), p.Z()))
        last = TopExp.LastVertex_s(ex.Current(), True)
        ex.Next()
    if last is None:
        raise ValueError("revolve_points: the wire has no edges")
    q = BRep_Tool.Pnt_s(last)
    end = (q.X(), q.Y(), q.Z())
    closed = math.dist(end, pts[0]) <= 1e-7 * max(1.0, *(abs(c) for c in end))
    if not closed:
        pts.append(end)
    return pts, closed


def _polygon(points) -> tuple[list[tuple[float, float]], bool | None]:
    """(x, z) control points and, for a Wire, whether it is closed; raises ValueError."""
    closed = None
    if isinstance(points, Edge):
        points = Wire([points])
    elif isinstance(points, Shape) and not isinstance(points, Wire):  # a Curve of BuildLine
        wires = points.wires()
        if len(wires) != 1:
            raise ValueError(f"revolve_points takes one wire, not {len(wires)}")
        points = wires[0]
    if isinstance(points, Wire):
        points, closed = _wire_points(points)
    raw = []
    for p in points:
        if isinstance(p, Vector):
            raw.append((p.X, p.Y, p.Z))
            continue
        try:
            coords = tuple(float(c) for c in p)
        except TypeError:
            raise TypeError(f"a point must be (x, z), (x, y, z) or a Vector, not {p!r}") from None
        if len(coords) == 2:
            raw.append((coords[0], 0.0, coords[1]))
        elif len(coords) == 3:
            raw.append(coords)
        else:
            raise ValueError(f"a point must be (x, z), (x, y, z) or a Vector, not {p!r}")
    if not raw:
        raise ValueError("revolve_points needs at least two points")
    for p in raw:
        if not all(math.isfinite(c) for c in p):
            raise ValueError(f"the point {p} is not finite")
    size = max(max(abs(c) for c in p) for p in raw)
    for i, p in enumerate(raw):
        if abs(p[1]) > _PLANE_TOLERANCE * max(size, 1.0):
            raise ValueError(
                f"point {i} {p} is off the XZ plane (y = {p[1]:g}): the profile is drawn in "
                "the XZ plane (x = distance from the z axis, the axis of revolution); use "
                "Plane.XZ or (x, z) pairs"
            )
    snap = _PLANE_TOLERANCE * max(size, 1.0)  # a wire's points on the axis may be 1e-16 off
    return [(0.0 if abs(p[0]) <= snap else p[0], p[2]) for p in raw], closed


def _axis_closure(pts):
    """A closed wire that runs back along the axis (the boundary of a half-section) as the open
    axis profile without its axis edge: (points, True); otherwise (points, False)."""
    n = len(pts)
    on_axis = [i for i in range(n) if pts[i][0] == 0 and pts[(i + 1) % n][0] == 0]
    if len(on_axis) == 1:
        i = on_axis[0]
        return [pts[(i + 1 + k) % n] for k in range(n)], True
    return pts, False


def rsub_text(
    points,
    *,
    tensions: float | Iterable[float] = 1.0,
    sharp: Iterable[int] = (),
    closed: bool | None = None,
    poles: str = "pi",
    name: str = "revolved",
) -> str:
    """The ``.rsub`` text of the solid that `revolve_points` builds (lengths in mm).

    One control point per line, each commented with its index, so that revsub's errors (shown
    with their source line) name the point: ``(5.0, 12.0) tension -3  # points[2]``.
    """
    if closed is not None:
        check_flag("closed", closed)
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, not {name!r}")
    if not isinstance(poles, str):
        raise TypeError(f"poles must be 'pi' or 'interpolate', not {poles!r}")
    pts, wire_closed = _polygon(points)
    if wire_closed and not closed:
        pts, along_axis = _axis_closure(pts)
        if along_axis:
            closed = False
    if closed is None:  # a solid's profile is closed or runs from the axis to the axis
        closed = all(x != 0 for x, _ in pts)
    n = len(pts)
    if not _NAME.match(name):
        raise ValueError(f"name must be a revsub name ([A-Za-z_][A-Za-z0-9_]*), not {name!r}")
    if poles not in ("pi", "interpolate"):
        raise ValueError(f"poles must be 'pi' or 'interpolate', not {poles!r}")
    segs = n if closed else n - 1
    if isinstance(tensions, numbers.Real):
        tens = [float(tensions)] * max(segs, 0)
    else:
        tens = [float(t) for t in tensions]
        if len(tens) != segs:
            raise ValueError(
                f"tensions: {len(tens)} given for {segs} segments ({n} points, "
                f"{'closed' if closed else 'open'}); give one per segment, from each point to "
                "the next, or one number for all"
            )
    if not all(math.isfinite(t) for t in tens):
        raise ValueError("tensions must be finite numbers")
    sharp_set = set()
    for i in sharp:
        if isinstance(i, bool) or not isinstance(i, numbers.Integral):
            raise TypeError(f"sharp takes point indices, not {i!r}")
        if not -n <= i < n:
            raise ValueError(f"sharp: no point {i} (there are {n})")
        sharp_set.add(int(i) % n)
    lines = [
        "# generated by revsub.build123d.revolve_points",
        "units mm",
        f"profile {name}{' closed' if closed else ''} {{",
    ]
    for i, (x, z) in enumerate(pts):
        item = f"    ({_num(x)}, {_num(z)})"
        if i < len(tens) and tens[i] != 1.0:
            item += f" tension {_num(tens[i])}"
        if i in sharp_set:
            item += " sharp"
        lines.append(f"{item}  # points[{i}]")
    options = "" if poles == "pi" else f" poles {poles}"
    lines += ["}", f"solid {name} = revolve {name}{options}", ""]
    return "\n".join(lines)


def revolve_points(
    points,
    *,
    tensions: float | Iterable[float] = 1.0,
    sharp: Iterable[int] = (),
    closed: bool | None = None,
    poles: str = "pi",
    name: str = "revolved",
    rotation: RotationLike = (0, 0, 0),
    align: Align | tuple[Align, Align, Align] | None = None,
    mode: Mode = Mode.ADD,
) -> RevsubPart:
    """A `RevsubPart` revolved about the z axis from a control polygon, without a file.

    Args:
        points: the control polygon in the XZ plane (x = distance from the z axis): (x, z)
            pairs, 3-D points or Vectors with y = 0, or a Wire / Edge / Polyline of straight
            edges (e.g. drawn on Plane.XZ). Lengths in mm
        tensions: the initial tension of every segment (1: cubic B-spline; > 1 tighter;
            -1 … 1 trigonometric), or one per segment, from each point to the next
        sharp: indices of points the surface passes through with a crease
        closed: True: a closed profile (off the axis; a ring of genus 1); False: an axis
            profile (first and last point on the axis); None (default): closed if no point is
            on the axis. A closed Wire with one edge along the axis (the boundary of a
            half-section) is the axis profile without that edge
        poles: "pi" (smooth poles) or "interpolate", for axis profiles
        name: the solid's name and label
        rotation, align, mode: as for `RevsubPart`

    The model is generated as ``.rsub`` text (`rsub_text`; kept as the part's ``source``) and
    goes through every check of revsub, so a bad polygon raises a located RsubError.
    """
    text = rsub_text(points, tensions=tensions, sharp=sharp, closed=closed, poles=poles, name=name)
    return RevsubPart(text, rotation=rotation, align=align, mode=mode)
