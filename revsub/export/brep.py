"""A smooth B-rep of a solid or surface of revolution (OCC, through OCP).

The limit surface is the revolve of its limit profile curve about the z axis, and every
cross-section is an exact circle, so the B-rep is the profile curve as edges in the (x, z) plane
(y = 0), revolved through 2π by `BRepPrimAPI_MakeRevol`. The profile curve is split into pieces
at its sharp corners, and each piece into runs of level-0 spans (parameter intervals between
consecutive control points):

- a span whose whole stencil (the four control points it depends on, whatever the tensions) is
  collinear lies exactly on that line: consecutive such spans are one straight edge, which OCC
  revolves into a plane, cylinder or cone. Next to a sharp point p with neighbour a (control
  points …, a, p, p, p, …) the span from the first copy of p to the middle one is such a span:
  the curve reaches the corner along a straight edge, and the curved edge before it ends where
  the curve is regular (its tangent there points along a → p), not at the corner, where the
  speed of the limit curve goes to 0. So every crease circle lies between a line-generated face
  and its neighbour, and OCC can fillet it. A sharp pole is reached the same way (a cone apex);
- every other run is one cubic B-spline, by one of
  - ``"bspline"``: with every initial tension 1 the scheme is the uniform cubic B-spline of the
    control polygon (open ``interpolate`` ends: phantom end points 2p₀ − p₁ and 2pₙ − pₙ₋₁; the
    π-revolve: the mirrored polygon), so the run is that B-spline, exactly;
  - ``"fit"``: otherwise the least-squares cubic B-spline of the exact limit points at level
    ``FIT_LEVEL`` (at their uniform parameters), through the run's end points, with the end
    tangents of the neighbouring straight edges (and a square end at a smooth pole of a
    ``poles pi`` solid). It starts with a knot at every control point and halves every knot
    span whose measured deviation — at the level-``CHECK_LEVEL`` limit points, from the point
    of the B-spline at the same parameter — is more than ``FIT_TOLERANCE`` × the model size
    (bounding-box diagonal): knots go where the curve needs them (stretches of tension 1 are
    cubic between control points), not at every limit point of some level;
- ``"circle"``: a ``circle`` profile (the torus, or the sphere with ``poles pi``) is an exact
  circle: a `Geom_Circle` arc, which OCC revolves into a spherical or toroidal surface.

OCC gets the B-splines in a parameter about proportional to arc length (0 at the start of the
run), the usual choice for OCC's tolerances, which compare parameter steps with lengths.

OCC's default volume (``BRepGProp.VolumeProperties_s``, what build123d's ``volume`` and
CadQuery's ``Volume()`` call) integrates each face of revolution with a single 18-point
Gauss–Legendre rule along its whole profile edge, whatever its knots. That is exact on an edge
of one cubic knot span and can be off by per cents on a long one, fitted or exact. So for solids
the B-spline of a curved run is cut at knots into edges (the same curve: C² across the cuts,
faces meeting tangent) where the error of that rule, which is known here, needs it: the fewest
edges that keep the volume within ``VOLUME_TOLERANCE`` (about one face per control-polygon
segment where the curve bends; booleans keep the faces, and cut pieces of them). The price: a
fillet whose band crosses one of those tangent seams can fail in OCC.
``occ_shape(shape, volume_tolerance=None)`` makes one edge of every run instead.

Every step costs time linear in the profile's points (benchmarks/brep_speed.py: 10 to 10,000):
the least squares are banded (each refinement one block-tridiagonal solve), every run and edge
takes its own stretch of the samples by bisection, coarser levels are taken from the finest
one sampled, the volume rule's candidate edges are a band of at most ``MAX_EDGE_SPANS`` knots,
each edge's OCC curve is made from its own poles, and the deviation is measured on the
B-splines read back from OCC with numpy (`revsub.export.brep_fit`).

Axis profiles give a face bounded by the profile and the axis segment between the poles (their x
snapped to 0), revolved into a solid; closed profiles a face bounded by the closed profile,
revolved into a solid of genus 1; open profiles (surfaces) the revolved wire, a shell.

OCP is imported inside the functions: importing this module costs nothing.
"""

from __future__ import annotations

import functools
import itertools
import math
import time

import numpy as np

from .brep_fit import (
    CHECK_LEVEL,
    FIT_LEVEL,
    FIT_TOLERANCE,
    VOLUME_TOLERANCE,
    BrepError,
    Curve,
    EdgeErrors,
    PieceCurve,
    Spline,
    exact_run,
    find_runs,
    fit_run,
    volume_cuts,
)

__all__ = ["FIT_TOLERANCE", "VOLUME_TOLERANCE", "BrepError", "occ_shape"]


@functools.cache
def _gp_pnt():
    from OCP.gp import gp_Pnt

    return gp_Pnt


def _pnt(p):
    """The gp_Pnt of (x, z) in the plane y = 0 (gp_Pnt imported once: this runs per pole)."""
    return _gp_pnt()(float(p[0]), 0.0, float(p[1]))


def _bspline_curve(sp: Spline, scale: float = 1.0, shift: float = 0.0, span=None):
    """The Geom_BSplineCurve of ``sp`` (clamped to the range; periodic stays periodic), of parameter
    scale × u + shift; span (a, b), two of its breaks: only the curve from a to b, from the
    poles it needs (`Spline.local`: an edge costs its own knots, not the whole run's)."""
    from OCP.Geom import Geom_BSplineCurve
    from OCP.TColgp import TColgp_Array1OfPnt
    from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal

    t, P, periodic = sp.t, sp.P, sp.periodic
    if span is not None:
        (t, P), periodic = sp.local(*span), False
    gp_Pnt = _gp_pnt()
    poles = TColgp_Array1OfPnt(1, P.shape[0])
    for i, (x, z) in enumerate(P.tolist(), 1):
        poles.SetValue(i, gp_Pnt(x, 0.0, z))
    knots, mults = np.unique(t, return_counts=True)
    kk = TColStd_Array1OfReal(1, knots.shape[0])
    mm = TColStd_Array1OfInteger(1, knots.shape[0])
    for i, (k, m) in enumerate(zip((scale * knots + shift).tolist(), mults.tolist(),
                                   strict=True), 1):
        kk.SetValue(i, k)
        mm.SetValue(i, m)
    c = Geom_BSplineCurve(poles, kk, mm, 3, periodic)
    if not periodic and (mults[0] < 4 or mults[-1] < 4):
        c.Segment(float(scale * t[3] + shift), float(scale * t[-4] + shift))
    return c


def _occ_spline(c) -> Spline:
    """A non-periodic Geom_BSplineCurve of degree 3 read back as a `Spline` of its own
    parameter (its poles' x and z): to measure the curve OCC has, with numpy."""
    n = c.NbPoles()
    P = np.empty((n, 2))
    for i in range(1, n + 1):
        q = c.Pole(i)
        P[i - 1] = (q.X(), q.Z())
    seq = c.KnotSequence()
    t = np.array([seq.Value(i) for i in range(seq.Lower(), seq.Upper() + 1)])
    return Spline(t, P)


def _snap_ends(c, first, last, *, level_first: bool = False, level_last: bool = False) -> None:
    """Put a clamped B-spline's end poles exactly on the shared end points (moves of rounding
    size); level_*: make the end tangent horizontal (a smooth pole of a π-revolve)."""
    from OCP.gp import gp_Pnt

    n = c.NbPoles()
    c.SetPole(1, _pnt(first))
    c.SetPole(n, _pnt(last))
    if level_first:
        q = c.Pole(2)
        c.SetPole(2, gp_Pnt(q.X(), 0.0, float(first[1])))
    if level_last:
        q = c.Pole(n - 1)
        c.SetPole(n - 1, gp_Pnt(q.X(), 0.0, float(last[1])))


class _Piece:
    """One edge of the profile: its OCC curve, its stretch [a, b] of piece j of the curve and
    its end points."""

    def __init__(self, kind, occ, first, last, j, a, b, scale=1.0, shift=0.0):
        self.kind, self.occ, self.first, self.last = kind, occ, first, last
        self.j, self.a, self.b = j, a, b
        self.scale, self.shift = scale, shift  # the OCC parameter of the curve's parameter u

    def deviation(self, samples, params) -> float:
        """The largest distance (model units) of samples (m, 2) at the curve's parameters
        (m,) from this edge: from a straight edge, or from the edge's point at the same
        parameter (the B-spline OCC holds, read back: `_occ_spline`)."""
        if self.kind == "line":
            d = self.last - self.first
            unit = d / np.linalg.norm(d)
            rel = samples - self.first
            along = np.clip(rel @ unit, 0.0, float(np.linalg.norm(d)))
            return float(np.linalg.norm(rel - along[:, None] * unit, axis=1).max())
        occ_params = self.scale * np.asarray(params) + self.shift
        occ = self.occ
        if occ.IsPeriodic():
            occ = occ.Copy()
            occ.SetNotPeriodic()
        points = _occ_spline(occ).de_boor(occ_params)
        return float(np.linalg.norm(points - samples, axis=1).max())


def _line(first, last):
    from OCP.GC import GC_MakeSegment

    return GC_MakeSegment(_pnt(first), _pnt(last)).Value()


def _pieces(curve: Curve, method: str, tol: float, volume_tolerance):
    """The edges of the ``"bspline"`` and ``"fit"`` methods, and the bound on OCC's default
    volume integration error that they leave (relative to the volume; volume_tolerance None:
    one edge per run, the error not bounded)."""
    runs = find_runs(curve)
    splines = {
        id(r): (fit_run(curve, r, tol) if method == "fit" else exact_run(curve, r))
        for r in runs
        if not r.straight
    }
    curved = [r for r in runs if not r.straight]
    if volume_tolerance is None or not curved:
        cuts = {id(r): np.array([r.a, r.b]) for r in curved}
        volume_error = math.nan if curved else 0.0
    else:
        volume = curve.volume()
        budget = volume_tolerance * volume
        tables = [
            EdgeErrors(splines[id(r)], r.a, r.b, curve.zc, curve.size, budget) for r in curved
        ]
        found, err = volume_cuts(tables, budget)
        cuts = {id(r): c for r, c in zip(curved, found, strict=True)}
        volume_error = err / volume
    pieces = []
    for run in runs:
        if run.straight:
            pieces.append(
                _Piece("line", _line(run.first, run.last), run.first, run.last, run.j, run.a, run.b)
            )
            continue
        sp, cut = splines[id(run)], cuts[id(run)]
        ends = sp(cut)
        ends[0], ends[-1] = run.first, run.last
        whole = len(cut) == 2
        # OCC's parameter: about the arc length from the run's start
        s, _ = curve.samples(run.j, FIT_LEVEL, run.a, run.b)
        scale = float(np.hypot(*np.diff(s, axis=0).T).sum()) / (run.b - run.a)
        shift = -scale * run.a
        for k, (a, b) in enumerate(itertools.pairwise(cut)):
            if sp.periodic and whole:
                c = _bspline_curve(sp, scale, shift)
                pieces.append(_Piece(method, c, ends[0], ends[0], run.j, a, b, scale, shift))
                continue
            c = _bspline_curve(sp, scale, shift, span=(a, b))
            pole_first = k == 0 and curve.pole_start(run.a)
            pole_last = k == len(cut) - 2 and curve.pole_end(run.b)
            _snap_ends(c, ends[k], ends[k + 1], level_first=pole_first, level_last=pole_last)
            pieces.append(_Piece(method, c, ends[k], ends[k + 1], run.j, a, b, scale, shift))
    return pieces, volume_error


def _circle_pieces(curve: Curve, circle):
    """The ``"circle"`` method: the exact circle (sphere: the half from pole to pole)."""
    from OCP.GC import GC_MakeArcOfCircle
    from OCP.Geom import Geom_Circle
    from OCP.gp import gp_Ax2, gp_Dir

    cx, cz, r = float(circle.cx), float(circle.cz), float(circle.radius)
    if curve.kind == "axis":
        lo, mid, hi = np.array([0.0, cz - r]), np.array([r, cz]), np.array([0.0, cz + r])
        arc = GC_MakeArcOfCircle(_pnt(lo), _pnt(mid), _pnt(hi)).Value()
        return [_Piece("circle", arc, lo, hi, 0, 0.0, 0.0)], (cx, cz, r)
    full = Geom_Circle(gp_Ax2(_pnt((cx, cz)), gp_Dir(0.0, -1.0, 0.0), gp_Dir(1.0, 0.0, 0.0)), r)
    start = np.array([cx + r, cz])
    return [_Piece("circle", full, start, start, 0, 0.0, 0.0)], (cx, cz, r)


class _ChainCurve:
    """What `_wire` and the info need of a chain profile: its kind and size."""

    def __init__(self, kind: str, size: float):
        self.kind, self.size = kind, size


def _arc_edge(piece, j: int) -> _Piece:
    """The exact circular arc of an arc piece (`revsub.kernel.chain.arc_piece`): a trimmed
    `Geom_Circle` in the (x, z) plane, from its start angle to its end angle, which OCC
    revolves into a toroidal or spherical face."""
    from OCP.Geom import Geom_Circle, Geom_TrimmedCurve
    from OCP.gp import gp_Ax2, gp_Dir

    cx, cz, r, a0, a1 = piece.arc
    # normal -y and x direction +x: the circle's parameter is the angle from +x towards +z
    circle = Geom_Circle(gp_Ax2(_pnt((cx, cz)), gp_Dir(0.0, -1.0, 0.0), gp_Dir(1.0, 0.0, 0.0)),
                         r)
    if a1 > a0:
        occ = Geom_TrimmedCurve(circle, a0, a1)
    else:  # clockwise: the counter-clockwise arc from a1 to a0, reversed
        occ = Geom_TrimmedCurve(circle, a1, a0)
        occ.Reverse()
    first, last = (np.asarray(e, dtype=np.float64) for e in piece.ends)
    return _Piece("arc", occ, first, last, j, 0.0, 0.0)


def _chain_edges(shape, volume_tolerance):
    """The edges of a chain profile: an exact circle arc for every arc piece, and for every
    free piece the edges of `_pieces` on its `PieceCurve` (its method: ``"bspline"`` when its
    tensions are all 1, else ``"fit"``). Returns (curve, edges, max deviation, volume error
    bound, method: "chain")."""
    from ..kernel.chain import chain_samples

    prof = shape.profile
    # every piece's level-CHECK_LEVEL samples, once: an arc's to measure it, a free piece's
    # (its `PieceCurve`'s own) to measure its edges; joined, they are the chain's samples (a
    # join twice: nothing to the size, a segment of length 0 to the volume)
    parts = []
    for pc in prof.pieces:
        if pc.arc is not None:
            parts.append((None, chain_samples([pc], CHECK_LEVEL, closed=False)[0]))
        else:
            curve = PieceCurve(pc, size=math.nan, zc=math.nan, volume=math.nan)
            parts.append((curve, curve.level(CHECK_LEVEL)[0]))
    s = np.concatenate([p for _, p in parts])
    xmax = float(np.abs(s[:, 0]).max())
    dz = float(s[:, 1].max() - s[:, 1].min())
    size = math.sqrt(8.0 * xmax * xmax + dz * dz)
    zc = 0.5 * float(s[:, 1].max() + s[:, 1].min())
    b = np.roll(s, -1, axis=0)
    volume = abs(math.pi * float(np.sum((s[:, 0] ** 2 + s[:, 0] * b[:, 0] + b[:, 0] ** 2)
                                        / 3.0 * (b[:, 1] - s[:, 1]))))
    free = [pc for pc in prof.pieces if pc.arc is None]
    share = None if volume_tolerance is None else volume_tolerance / max(len(free), 1)
    edges, worst, volume_error = [], 0.0, 0.0
    for j, (pc, (curve, samples)) in enumerate(zip(prof.pieces, parts, strict=True)):
        if curve is None:
            edges.append(_arc_edge(pc, j))
            cx, cz, r = pc.arc[:3]
            worst = max(worst, float(np.abs(np.hypot(samples[:, 0] - cx, samples[:, 1] - cz)
                                            - r).max()))
            continue
        curve.set_scales(size=size, zc=zc, volume=volume)
        method = "bspline" if np.all(np.asarray(pc.tensions) == 1.0) else "fit"
        pieces, err = _pieces(curve, method, FIT_TOLERANCE * size, share)
        worst = max(worst, _measure(curve, pieces, method))
        volume_error += err
        edges.extend(pieces)
    return _ChainCurve(prof.kind, size), edges, worst, volume_error, "chain"


def _method(shape) -> str:
    prof = shape.profile
    circle = getattr(prof.spec, "circle", None)
    if circle is not None and (prof.kind == "closed" or shape.poles == "pi"):
        return "circle"
    if np.all(np.asarray(prof.tensions) == 1.0):
        return "bspline"
    return "fit"


def _measure(curve: Curve, pieces, method, circle=None) -> float:
    """Max distance of the B-rep's profile from the level-CHECK_LEVEL limit points: from each
    point to its straight edge, or to the point of its curved edge at the same parameter."""
    if method == "circle":
        s, _, _ = curve.level(CHECK_LEVEL)
        cx, cz, r = circle
        return float(np.abs(np.hypot(s[:, 0] - cx, s[:, 1] - cz) - r).max())
    worst = 0.0
    for piece in pieces:
        s, u = curve.samples(piece.j, CHECK_LEVEL, piece.a, piece.b)
        worst = max(worst, piece.deviation(s, u))
    return worst


# ---------------------------------------------------------------------------------------------
# Topology
# ---------------------------------------------------------------------------------------------


def _wire(curve: Curve, pieces):
    """The profile's wire in the (x, z) plane; for an axis profile closed along the axis."""
    from OCP.BRepBuilderAPI import (
        BRepBuilderAPI_MakeEdge,
        BRepBuilderAPI_MakeVertex,
        BRepBuilderAPI_MakeWire,
    )

    closed = curve.kind == "closed"
    verts = [BRepBuilderAPI_MakeVertex(_pnt(p.first)).Vertex() for p in pieces]
    if not closed:
        verts.append(BRepBuilderAPI_MakeVertex(_pnt(pieces[-1].last)).Vertex())
    wire = BRepBuilderAPI_MakeWire()
    edges = []
    for i, p in enumerate(pieces):
        v0, v1 = verts[i], verts[(i + 1) % len(verts)]
        mk = BRepBuilderAPI_MakeEdge(p.occ, v0, v1, p.occ.FirstParameter(), p.occ.LastParameter())
        if not mk.IsDone():
            raise BrepError(f"OCC could not make an edge of the profile ({mk.Error()})")
        edges.append(mk.Edge())
    if curve.kind == "axis":
        axis = _line(pieces[-1].last, pieces[0].first)
        mk = BRepBuilderAPI_MakeEdge(axis, verts[-1], verts[0])
        if not mk.IsDone():
            raise BrepError("OCC could not make the axis edge")
        edges.append(mk.Edge())
    for e in edges:
        wire.Add(e)
        if not wire.IsDone():
            raise BrepError(f"OCC could not join the profile's edges ({wire.Error()})")
    return wire.Wire()


def _revolve(profile_shape, turn: float = 2.0 * math.pi):
    """Revolve through ``turn`` radians (2π: a whole revolve; less for ``angle``, contract 7.2)
    about the z axis.

    `BRepPrimAPI_MakeRevol` refuses a profile that it finds touching the axis anywhere but at a
    vertex. A curve leaving a sharp pole does so with zero speed (the limit curve moves like
    (t − t₀)³ off a triple point), so a stretch of parameters lies within OCC's tolerance of the
    axis although the curve meets it only at its end. (The curve reaches a sharp pole along a
    straight edge now.) For a profile MakeRevol refuses, the sweep itself (`BRepSweep_Revol`,
    which MakeRevol wraps) is used; the result is checked by BRepCheck_Analyzer like any other.
    """
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeRevol
    from OCP.BRepSweep import BRepSweep_Revol
    from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt

    axis = gp_Ax1(gp_Pnt(0.0, 0.0, 0.0), gp_Dir(0.0, 0.0, 1.0))
    mk = BRepPrimAPI_MakeRevol(profile_shape, axis, turn)
    mk.Build()
    if mk.IsDone():
        return mk.Shape()
    return BRepSweep_Revol(profile_shape, axis, turn, False).Shape()


def _volume(s) -> float:
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumePropertiesGK_s(s, props, 1e-9, True)
    return props.Mass()


def _rough_volume(s) -> float:
    """OCC's default volume (one Gauss rule per face: a few ms where Gauss–Kronrod to 1e-9
    takes a tenth of a second), for its sign only: a face revolved against its normal gives
    minus the volume, off by per cents at most."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(s, props)
    return props.Mass()


def occ_volume(s) -> float:
    """The volume of a B-rep (Gauss–Kronrod integration to 1e-9)."""
    return _volume(s)


def _first_solid(s):
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    ex = TopExp_Explorer(s, TopAbs_SOLID)
    return TopoDS.Solid_s(ex.Current()) if ex.More() else None


def occ_failure(exc: Exception, what: str) -> BrepError:
    """An English message for an exception OCC raised (its own text may be in French): what
    failed, OCC's exception type, and what to try."""
    return BrepError(f"OpenCASCADE failed {what} ({type(exc).__name__}); the model is valid: "
                     "try other levels or tensions there, or export a mesh format")


def occ_shape(shape, *, volume_tolerance=VOLUME_TOLERANCE, timings: dict | None = None):
    """`_occ_shape`, with OCC's own exceptions turned into a BrepError (exit status 2).
    timings: a dict that gets the seconds of the stages "fit" (the profile's edges, measured),
    "build" (wire, face, revolve) and "check" (BRepCheck_Analyzer), for benchmarks."""
    try:
        from OCP.Standard import Standard_Failure
    except ImportError:  # raises MissingDependency
        return _occ_shape(shape, volume_tolerance=volume_tolerance, timings=timings)
    try:
        return _occ_shape(shape, volume_tolerance=volume_tolerance, timings=timings)
    except Standard_Failure as exc:
        raise occ_failure(exc, f"building the B-rep of '{shape.name}'") from exc


def _occ_shape(shape, *, volume_tolerance=VOLUME_TOLERANCE, timings: dict | None = None):
    """The smooth B-rep of a `revsub.model.Shape`: (TopoDS_Shape, info).

    A solid (TopoDS_Solid) for axis and closed profiles, a shell for open ones. info: "method"
    ("circle" | "bspline" | "fit"), "max_deviation" (measured distance of the B-rep's profile
    from the exact limit points, model units), "size" (bounding-box diagonal), "edges" (profile
    edges), "lines" (of them straight), "knots" (of the B-spline edges, all told), "faces",
    "volume_error" (bound on the error of OCC's default volume integration, relative; NaN if
    not bounded).

    volume_tolerance: the bound on that error for solids; None makes one edge of every curved
    run (the fewest faces) and leaves OCC's default volume as it comes.
    """
    try:
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    except ImportError as exc:
        from ..errors import MissingDependency

        raise MissingDependency(
            "the smooth B-rep needs OCP: pip install 'revsub[cad]' (or revsub[build123d] / "
            "revsub[cadquery])"
        ) from exc
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    clock = [time.perf_counter()]

    def lap(stage: str) -> None:
        now = time.perf_counter()
        if timings is not None:
            timings[stage] = now - clock[0]
        clock[0] = now

    if shape.profile.pieces is not None:
        curve, pieces, deviation, volume_error, method = _chain_edges(
            shape, volume_tolerance if shape.profile.kind != "open" else None)
    else:
        curve = Curve(shape)
        method = _method(shape)
        circle = None
        volume_error = 0.0
        if method == "circle":
            pieces, circle = _circle_pieces(curve, shape.profile.spec.circle)
        else:
            tolerance = volume_tolerance if curve.kind != "open" else None
            pieces, volume_error = _pieces(curve, method, FIT_TOLERANCE * curve.size, tolerance)
        deviation = _measure(curve, pieces, method, circle)
    lap("fit")
    wire = _wire(curve, pieces)
    angle = getattr(shape, "angle", None)  # a partial revolve (revsub.model.PartialShape)
    turn = math.radians(angle) if angle is not None else 2.0 * math.pi
    if curve.kind == "open":
        result = _revolve(wire, turn)
    else:
        mk = BRepBuilderAPI_MakeFace(wire, True)
        if not mk.IsDone():
            raise BrepError(f"OCC could not make the profile's face ({mk.Error()})")
        face = mk.Face()
        result = _revolve(face, turn)
        solid = _first_solid(result)
        if solid is None:
            raise BrepError("revolving the profile did not give a solid")
        if _rough_volume(solid) < 0:  # the face's normal ran against the revolution
            result = _first_solid(_revolve(face.Reversed(), turn))
        else:
            result = solid
    lap("build")
    if not BRepCheck_Analyzer(result).IsValid():
        raise BrepError(f"the B-rep of '{shape.name}' is not valid")
    lap("check")
    faces = 0
    ex = TopExp_Explorer(result, TopAbs_FACE)
    while ex.More():
        faces += 1
        ex.Next()
    info = {
        "method": method,
        "max_deviation": deviation,
        "size": curve.size,
        "edges": len(pieces),
        "lines": sum(p.kind == "line" for p in pieces),
        "knots": sum(p.occ.NbKnots() for p in pieces if p.kind in ("fit", "bspline")),
        "arcs": sum(p.kind == "arc" for p in pieces),
        "faces": faces,
        "volume_error": volume_error,
    }
    return result, info


# ---------------------------------------------------------------------------------------------
# Shapes from shapes (contract 7.3): the same expression on the smooth B-reps
# ---------------------------------------------------------------------------------------------


def _placed_occ(occ, matrix: np.ndarray):
    """``occ`` under the affine map ``matrix`` (4, 4): a gp_Trsf for a similarity (rotations,
    mirrors, moves and uniform scales keep every surface exact: a sphere stays a sphere), a
    gp_GTrsf (surfaces turned into B-splines by OCC) for a non-uniform scale."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_GTransform, BRepBuilderAPI_Transform
    from OCP.gp import gp_GTrsf, gp_Mat, gp_Trsf, gp_XYZ

    a = matrix[:3, :3]
    if np.array_equal(matrix, np.eye(4)):
        return occ
    s2 = abs(float(np.linalg.det(a))) ** (2.0 / 3.0)
    m = [float(x) for x in matrix[:3, :].reshape(-1)]
    if np.allclose(a.T @ a, s2 * np.eye(3), rtol=0, atol=1e-12 * s2):
        trsf = gp_Trsf()
        trsf.SetValues(*m)
        return BRepBuilderAPI_Transform(occ, trsf, True).Shape()
    g = gp_GTrsf(gp_Mat(*m[0:3], *m[4:7], *m[8:11]), gp_XYZ(m[3], m[7], m[11]))
    return BRepBuilderAPI_GTransform(occ, g, True).Shape()


def _solids(s) -> int:
    from OCP.TopAbs import TopAbs_SOLID

    return _count_of(s, TopAbs_SOLID)


def _count_of(s, kind) -> int:
    from OCP.TopExp import TopExp_Explorer

    n, ex = 0, TopExp_Explorer(s, kind)
    while ex.More():
        n += 1
        ex.Next()
    return n


def occ_composite(shape, leaf_brep, on_empty, fold):
    """(TopoDS_Shape, info) of a `revsub.model.Composite`: each leaf's B-rep
    (``leaf_brep(leaf)`` → (TopoDS_Shape, info)) placed (`_placed_occ`), then
    BRepAlgoAPI_Fuse / Cut / Common left to right; ``on_empty(node)`` raises for a boolean
    whose result has no solid; ``fold(tree, leaf, boolean)`` walks the tree bottom-up
    (`revsub.model.post_order`). Validated by BRepCheck_Analyzer. info: "method" "boolean",
    "max_deviation" (the largest of the leaves'), "size" (the largest leaf's), "faces",
    "bodies" (solids), "volume_error" (the largest of the leaves')."""
    try:
        from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
        from OCP.Standard import Standard_Failure
    except ImportError as exc:
        from ..errors import MissingDependency

        raise MissingDependency(
            "the smooth B-rep needs OCP: pip install 'revsub[cad]' (or revsub[build123d] / "
            "revsub[cadquery])"
        ) from exc
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_FACE

    infos = []
    ops = {"union": BRepAlgoAPI_Fuse, "difference": BRepAlgoAPI_Cut,
           "intersection": BRepAlgoAPI_Common}

    def leaf(node):
        occ, info = leaf_brep(node)
        infos.append(info)
        return _placed_occ(occ, node.matrix)

    def combine(node, parts):
        acc = parts[0]
        for part in parts[1:]:
            mk = ops[node.op](acc, part)  # the two-shape constructor computes it (no Build)
            if not mk.IsDone():
                raise BrepError(f"OpenCASCADE could not compute the {node.op} at line "
                                f"{node.span.line}, column {node.span.column} of '{shape.name}'; "
                                "export a mesh format")
            acc = mk.Shape()
        if node.op != "union" and _solids(acc) == 0:
            on_empty(node)
        return acc

    try:
        result = fold(shape.tree, leaf, combine)
    except Standard_Failure as exc:
        raise occ_failure(exc, f"the booleans of '{shape.name}'") from exc
    if shape.kind == "solid" and not BRepCheck_Analyzer(result).IsValid():
        raise BrepError(f"the B-rep of '{shape.name}' is not valid")
    info = {
        "method": "boolean",
        "max_deviation": max(i["max_deviation"] for i in infos),
        "size": max(i["size"] for i in infos),
        "faces": _count_of(result, TopAbs_FACE),
        "bodies": _solids(result),
        "volume_error": max(i["volume_error"] for i in infos),
    }
    return result, info


def occ_compound(shapes):
    """One TopoDS_Compound of several B-reps (``export (A, B, ...)`` to STEP)."""
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    builder, compound = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(compound)
    for s in shapes:
        builder.Add(compound, s)
    return compound


def occ_hollow(outer, thickness: float, name: str):
    """The B-rep of a hollow solid (``shell T`` on an axis or closed profile, contract 7.2):
    the solid ``outer`` (TopoDS_Shape of its whole revolve) less its own offset by −T
    (`BRepOffsetAPI_MakeOffsetShape`, by join with arcs: OpenCASCADE's exact offset surfaces of
    the B-rep's faces), validated by BRepCheck_Analyzer."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepOffset import BRepOffset_Skin
    from OCP.BRepOffsetAPI import BRepOffsetAPI_MakeOffsetShape
    from OCP.GeomAbs import GeomAbs_Arc
    from OCP.Standard import Standard_Failure

    try:
        mk = BRepOffsetAPI_MakeOffsetShape()
        mk.PerformByJoin(outer, -float(thickness), 1e-7, BRepOffset_Skin, False, False,
                         GeomAbs_Arc)
        if not mk.IsDone():
            raise BrepError(f"OpenCASCADE could not offset the B-rep of '{name}' for its wall; "
                            "export a mesh format")
        cut = BRepAlgoAPI_Cut(outer, mk.Shape())  # computed by the constructor
        if not cut.IsDone():
            raise BrepError(f"OpenCASCADE could not hollow the B-rep of '{name}'; export a mesh "
                            "format")
        result = cut.Shape()
    except Standard_Failure as exc:
        raise occ_failure(exc, f"the wall of '{name}'") from exc
    if not BRepCheck_Analyzer(result).IsValid():
        raise BrepError(f"the hollow B-rep of '{name}' is not valid")
    return result


def occ_thick(sheet, offset: float, name: str):
    """The B-rep of an open profile's wall with flat rims (``shell T``, contract 7.2): the
    revolved sheet ``sheet`` thickened by ``offset`` along OpenCASCADE's face normals
    (`BRepOffset_MakeOffset` with thickening, by join with arcs): its offset surfaces exact,
    its free boundaries closed by ruled faces along the normals (the flat rims). Validated by
    BRepCheck_Analyzer."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepOffset import BRepOffset_MakeOffset, BRepOffset_Skin
    from OCP.GeomAbs import GeomAbs_Arc
    from OCP.Standard import Standard_Failure

    try:
        mk = BRepOffset_MakeOffset()
        mk.Initialize(sheet, float(offset), 1e-7, BRepOffset_Skin, False, False, GeomAbs_Arc,
                      True, False)
        mk.MakeOffsetShape()
        if not mk.IsDone():
            raise BrepError(f"OpenCASCADE could not thicken the B-rep of '{name}' into its wall; "
                            "export a mesh format")
        result = mk.Shape()
    except Standard_Failure as exc:
        raise occ_failure(exc, f"the wall of '{name}'") from exc
    if not BRepCheck_Analyzer(result).IsValid():
        raise BrepError(f"the B-rep of the wall of '{name}' is not valid")
    return result


def _free_points(s) -> np.ndarray:
    """(k, 2) float64: (x, z) of the vertices on the free boundary of ``s`` (the circles about
    z where a revolved sheet ends; each circle's one vertex sits at angle 0, y = 0)."""
    from OCP.BRep import BRep_Tool
    from OCP.ShapeAnalysis import ShapeAnalysis_FreeBounds
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    wires = ShapeAnalysis_FreeBounds(s, 1e-7, False, False).GetClosedWires()
    out = []
    ex = TopExp_Explorer(wires, TopAbs_VERTEX)
    while ex.More():
        p = BRep_Tool.Pnt_s(TopoDS.Vertex_s(ex.Current()))
        out.append((p.X(), p.Z()))
        ex.Next()
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _nearest(points: np.ndarray, p) -> tuple[np.ndarray, float]:
    """The row of ``points`` (k, 2) nearest ``p`` (2,), and its distance."""
    d = np.hypot(points[:, 0] - p[0], points[:, 1] - p[1])
    i = int(np.argmin(d))
    return points[i], float(d[i])


def _rim_face(a, b, bulge):
    """The torus face of a round rim: the half circle with diameter a → b (points (2,) of the
    (x, z) plane), on the side of ``bulge`` (2,), an exact trimmed Geom_Circle revolved about
    z (OCC makes it a Geom_ToroidalSurface)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeRevol
    from OCP.Geom import Geom_Circle, Geom_TrimmedCurve
    from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt

    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    c = 0.5 * (a + b)
    rad = 0.5 * float(np.hypot(*(b - a)))
    u = (a - c) / rad
    v = np.array([-u[1], u[0]])  # the diameter turned a quarter: exactly perpendicular to it
    if float(v @ bulge) < 0:
        v = -v
    # in 3-D (x, y, z) with y = 0: the circle's normal u × v is ±y, so it starts at a (angle
    # 0), passes c + rad·v (angle π/2) and ends at b (angle π)
    n = np.cross([u[0], 0.0, u[1]], [v[0], 0.0, v[1]])
    circle = Geom_Circle(gp_Ax2(gp_Pnt(float(c[0]), 0.0, float(c[1])), gp_Dir(*map(float, n)),
                                gp_Dir(float(u[0]), 0.0, float(u[1]))), rad)
    edge = BRepBuilderAPI_MakeEdge(Geom_TrimmedCurve(circle, 0.0, math.pi)).Edge()
    mk = BRepPrimAPI_MakeRevol(edge, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2.0 * math.pi)
    return mk.Shape()


def occ_round_wall(sheet, thickness: float, rims, size: float, name: str):
    """The B-rep of an open profile's wall with round rims (``shell T rim round``, contract
    7.2): the revolved sheet ``sheet``, OpenCASCADE's offset of it (`BRepOffsetAPI_
    MakeOffsetShape` by join with arcs: exact offset surfaces) on the side the mesh's wall is,
    and at each free end a torus face (`_rim_face`: the exact half circle of diameter T from
    the sheet's boundary circle to the offset's, revolved), sewn (BRepBuilderAPI_Sewing) into
    one closed shell and made a solid, outward. ``rims``: `revsub.model.ShellShape.rims`
    ((surface end, offset end, bulge) (2,) each); size: the model's size (for the tolerance of
    matching the ends). Validated by BRepCheck_Analyzer."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.BRepOffset import BRepOffset_Skin
    from OCP.BRepOffsetAPI import BRepOffsetAPI_MakeOffsetShape
    from OCP.GeomAbs import GeomAbs_Arc
    from OCP.GProp import GProp_GProps
    from OCP.Standard import Standard_Failure
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    near = 1e-6 * size  # the B-rep's ends are the exact ends to its fit (1e-9 of the size)

    def faces(s):
        ex = TopExp_Explorer(s, TopAbs_FACE)
        while ex.More():
            yield ex.Current()
            ex.Next()

    try:
        sheet_ends = _free_points(sheet)
        offset = None
        for t in (float(thickness), -float(thickness)):  # OCC's normals: either side
            mk = BRepOffsetAPI_MakeOffsetShape()
            mk.PerformByJoin(sheet, t, 1e-7, BRepOffset_Skin, False, False, GeomAbs_Arc)
            if not mk.IsDone():
                continue
            ends = _free_points(mk.Shape())
            if ends.shape[0] and all(_nearest(ends, b)[1] <= near for _, b, _ in rims):
                offset = mk.Shape()
                break
        if offset is None:
            raise BrepError(f"OpenCASCADE could not offset the B-rep of '{name}' for its wall; "
                            "export a mesh format")
        sew = BRepBuilderAPI_Sewing(1e-7 * size)
        for f in (*faces(sheet), *faces(offset)):
            sew.Add(f)
        for a, b, bulge in rims:
            a_occ, da = _nearest(sheet_ends, a)
            b_occ, db = _nearest(ends, b)
            if da > near or db > near:
                raise BrepError(f"the B-rep of '{name}' does not end where its wall's rim is; "
                                "export a mesh format")
            for f in faces(_rim_face(a_occ, b_occ, np.asarray(bulge, dtype=np.float64))):
                sew.Add(f)
        sew.Perform()
        sewn = sew.SewedShape()
        ex = TopExp_Explorer(sewn, TopAbs_SHELL)
        if sew.NbFreeEdges() or sew.NbMultipleEdges() or not ex.More():
            raise BrepError(f"OpenCASCADE could not close the wall of '{name}' at its round "
                            "rims; export a mesh format")
        result = BRepBuilderAPI_MakeSolid(TopoDS.Shell_s(ex.Current())).Solid()
        props = GProp_GProps()
        BRepGProp.VolumeProperties_s(result, props)  # its sign only: OCC's quick rule
        if props.Mass() < 0:  # the sewn shell faced inward
            result.Reverse()
    except Standard_Failure as exc:
        raise occ_failure(exc, f"the wall of '{name}'") from exc
    if not BRepCheck_Analyzer(result).IsValid():
        raise BrepError(f"the B-rep of the wall of '{name}' is not valid")
    return result
