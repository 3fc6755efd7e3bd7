"""What a `.rsub` file describes: profiles as control polygons, shapes, exports.

`build_model` turns the evaluated `Description` of revsub.lang into arrays for the kernel and runs
the geometric checks (every diagnostic collected, each at the offending text): points on the
wrong side of the axis, axis profiles touching the axis between their ends, closed profiles with
too few points, self-crossing control polygons, options that do not fit the profile, the export
targets (known formats, inside the model's folder, never the model itself) and the triangle
budget of the whole run, estimated from topology before any geometry is computed.

The rules that more than one command needs live here once: which shape a command picks
(`Model.pick`), the genus a solid must have (`Shape.genus`), where an export may write
(`export_target`).
"""

from __future__ import annotations

import math
import os
import stat
from functools import cached_property
from typing import Literal

import numpy as np

from .errors import UsageError
from .kernel import revolve, revolve_size
from .kernel.arrays import sorted_unique
from .lang.compile import (
    ARC_DEGREES_PER_POINT,
    ARC_MIN_POINTS,
    ArcSpec,
    CombineSpec,
    CompositeSpec,
    Description,
    ExportSpec,
    PlacedSpec,
    PointSpec,
    ProfileSpec,
    RefSpec,
    ShapeSpec,
    SvgSpec,
    override_origins,
    point_columns,
)
from .lang.evaluate import cos_deg, sin_deg
from .lang.records import record, replace
from .lang.source import Diagnostics, Source, Span, suggest
from .lang.vocabulary import FORMATS, MAX_POINTS, MAX_TRIANGLES

ProfileKind = Literal["axis", "closed", "open"]
#: coordinates are bounded so that every output format (float32 STL and GLB included) holds them
MAX_COORDINATE = 1e12
#: the smallest profile, and the closest two distinct consecutive points may come relative to the
#: profile's size: closer ones make slivers that a mesh consumer's tolerance would collapse
MIN_SIZE = 1e-6
MIN_GAP = 1e-5


@record
class ProfileCurve:
    """A profile as the kernel takes it: the control polygon ``points`` (n, 2) float64 (x, z),
    sharp points repeated three times; ``tensions`` (n_seg,) float64 initial tensions
    (n_seg = n closed, n − 1 open); ``kind`` "axis" (both ends on the axis), "closed" or
    "open".

    A version-2 profile with arcs or rounded corners is a chain: ``pieces`` holds its
    `revsub.kernel.chain.Piece` list (free stretches and exact arcs, joined at corners), and
    ``points`` is then its polyline for pictures (`chain_polygon`), ``tensions`` all 1."""

    name: str
    kind: ProfileKind
    points: np.ndarray
    tensions: np.ndarray
    spec: ProfileSpec
    #: a shape's chain: `revsub.kernel.chain.Piece`s, through points solved for its poles
    pieces: tuple | None = None
    #: a chain profile's stretches (`_Stretch`) and arc pieces, before a shape solves them
    stretches: tuple | None = None
    #: the item each row of ``points`` came from (chains and through points), for messages
    sources: tuple | None = None
    #: (n,) bool: which rows of ``points`` are through points, not yet solved (v1 polygons)
    through: np.ndarray | None = None


@record
class Shape:
    """A ``solid`` or ``surface``: a profile revolved with its options."""

    name: str
    kind: Literal["solid", "surface"]
    profile: ProfileCurve
    segments: int
    levels: int
    poles: Literal["pi", "interpolate"]
    ends: Literal["interpolate", "extend"]
    limit: bool
    spec: ShapeSpec
    #: the distance (model units) the mesh keeps from the limit surface, instead of levels
    tolerance: float | None = None

    @property
    def genus(self) -> int | None:
        """The genus its mesh must have: 1 for the solid of a closed profile, 0 for an axis
        profile's; None for a surface (an open sheet)."""
        if self.kind != "solid":
            return None
        return 1 if self.profile.kind == "closed" else 0

    def _args(self):
        return dict(kind=self.profile.kind, poles=self.poles, ends=self.ends)

    def _chain_args(self):
        kind = self.profile.kind
        pts = self.profile.points
        return dict(closed=kind == "closed", first_pole=kind != "closed" and pts[0, 0] == 0,
                    last_pole=kind != "closed" and pts[-1, 0] == 0)

    @cached_property
    def _sampling(self):
        from .kernel.adaptive import adaptive_chain_sampling, adaptive_sampling

        segments = self.segments if "segments" in self.spec.spans else None
        if self.profile.pieces is not None:
            return adaptive_chain_sampling(self.profile.pieces, self.tolerance,
                                           segments=segments, **self._chain_args())
        return adaptive_sampling(self.profile.points, self.profile.tensions, self.tolerance,
                                 segments=segments, **self._args())

    @cached_property
    def size(self) -> tuple[int, int]:
        """(vertices, triangles), from topology only (equal to the built mesh's); with a
        tolerance, from the profile's own sampling (1-D work, bounded)."""
        if self.tolerance is not None:
            return self._sampling.size
        if self.profile.pieces is not None:
            from .kernel.chain import chain_size

            return chain_size(self.profile.pieces, self.segments, self.levels, limit=self.limit,
                              **self._chain_args())
        return revolve_size(self.profile.points, self.segments, self.levels, limit=self.limit,
                            **self._args())

    @cached_property
    def limit_measures(self) -> tuple[float | None, float]:
        """(volume or None for a surface, area) of the exact limit surface, not of a mesh, to
        about 1e-12 relative (`revsub.kernel.profile.limit_measures`; a circle's formulas)."""
        from .kernel.profile import limit_measures

        c = self._exact_circle
        if c is not None:  # the exact sphere or torus
            if self.profile.kind == "axis":
                return 4.0 / 3.0 * np.pi * c.radius**3, 4.0 * np.pi * c.radius**2
            return (2.0 * np.pi**2 * c.cx * c.radius**2, 4.0 * np.pi**2 * c.cx * c.radius)
        if self.profile.pieces is not None:
            from .kernel.chain import chain_measures

            return chain_measures(self.profile.pieces, closed=self.profile.kind == "closed",
                                  solid=self.profile.kind != "open")
        return limit_measures(self.profile.points, self.profile.tensions, **self._args())

    @property
    def _exact_circle(self):
        """The ``circle`` item when the limit profile is that exact circle, else None: a
        closed circle (a torus), or an axis circle mirrored and revolved through π
        (``poles pi``). With ``poles interpolate`` the half N-gon ends in the interpolating
        endpoint rule of section 2.3, whose limit is not a circle near the poles (the sphere
        of radius 10 and 8 points reaches z = ±11.107), so its measures are the quadrature's
        of the surface actually built."""
        c = self.profile.spec.circle
        if c is None or (self.profile.kind == "axis" and self.poles != "pi"):
            return None
        return c

    def limit_profile(self, levels: int) -> np.ndarray:
        """The exact limit profile curve at ``levels``, as the mesh samples it before any
        tolerance: (T, 2) float64 (x, z), coinciding samples welded — for v1 polygons and
        chains alike (``profile.points`` of a chain is only its polyline for pictures)."""
        if self.profile.pieces is not None:
            from .kernel.chain import chain_samples

            return chain_samples(self.profile.pieces, levels,
                                 closed=self.profile.kind == "closed")[0]
        from .kernel.profile import limit_profile

        return limit_profile(self.profile.points, self.profile.tensions, levels=levels,
                             **self._args())[0]

    def _repr_html_(self) -> str:
        """The shape in a notebook: the viewer of ``revsub view`` inline, offline, with its mesh
        and three.js in the HTML (`revsub.view.notebook.shape_shown`; imported here only, so
        loading a model costs nothing more)."""
        from .view.notebook import shape_shown

        return shape_shown(self)._repr_html_()

    def profile_frame(self, levels: int) -> tuple[np.ndarray, np.ndarray]:
        """The profile samples (T, 2) and unit outward normals (T, 2) float64 the revolve
        builds its rings on at ``levels`` (its mesh's profile and profile_normals, without
        the rings: `revsub.kernel.revolve_profile`, `revsub.kernel.chain.chain_profile`)."""
        if self.profile.pieces is not None:
            from .kernel.chain import chain_profile

            return chain_profile(self.profile.pieces, levels, limit=self.limit,
                                 **self._chain_args())
        from .kernel.revolve import revolve_profile

        return revolve_profile(self.profile.points, self.profile.tensions, levels,
                               limit=self.limit, **self._args())

    @property
    def limit_check_reads_mesh(self) -> bool:
        """Whether the self-crossing check of the limit curve (`Model.check_limit`) samples
        it exactly as `mesh` does (a plain revolve of a polygon at the check's level, limit
        points on): then it reads the built mesh's profile rather than computing it again."""
        return (type(self) is Shape and self.tolerance is None and self.profile.pieces is None
                and self.limit and self.profile.spec.circle is None
                and _limit_check_level(self) == self.levels)

    def mesh(self):
        """The subdivided surface, a `revsub.kernel.RevolvedMesh`."""
        if self.tolerance is not None:
            from .kernel.adaptive import sampled_mesh

            return sampled_mesh(self._sampling)
        if self.profile.pieces is not None:
            from .kernel.chain import chain_revolve

            return chain_revolve(self.profile.pieces, self.segments, self.levels,
                                 limit=self.limit, **self._chain_args())
        return revolve(self.profile.points, self.profile.tensions, self.segments, self.levels,
                       limit=self.limit, **self._args())


@record
class ExportTarget:
    """One file a run writes: the shape, the absolute path, the format, and where it was asked
    for (``span`` of the export statement; None for ``-o``); ``group``: every shape of an
    ``export (A, B, ...)`` (``shape`` is the first), empty for one shape."""

    shape: str
    path: str
    format: str
    span: Span | None = None
    group: tuple[str, ...] = ()

    @property
    def shapes(self) -> tuple[str, ...]:
        return self.group or (self.shape,)


@record
class Model:
    description: Description
    profiles: dict[str, ProfileCurve]
    shapes: dict[str, Shape]
    exports: tuple[ExportTarget, ...]

    @property
    def units(self) -> str:
        return self.description.units

    def _repr_html_(self) -> str:
        """Every shape in a notebook, in the viewer of ``revsub view`` inline and offline
        (`revsub.view.notebook.model_shown`; imported here only)."""
        from .view.notebook import model_shown

        return model_shown(self)._repr_html_()

    def check_limit(self, name: str, mesh=None) -> None:
        """Raise RsubError if the limit curve of shape ``name`` crosses itself. This check
        computes geometry (limit points), so the pipeline runs it when it builds the shape,
        after every budget holds, rather than with the checks of `build_model`. ``mesh``: the
        shape's built `RevolvedMesh` when `Shape.limit_check_reads_mesh`: its profile samples
        are the very ones the check needs, not computed again."""
        d = Diagnostics(self.description.source)
        shape = self.shapes[name]
        for s in shape.revolved.values() if isinstance(shape, Composite) else (shape,):
            _limit_simple(s, d, mesh if s is shape else None)
        d.raise_if_any()

    def pick(self, name: str | None, *, flag: str = "--solid", solids_only: bool = False) -> Shape:
        """The shape a command works on: ``name``, or the only one (the only solid with
        ``solids_only``). Raises UsageError naming ``flag`` (how the user picks one)."""
        return self.shapes[pick_name(self.description, name, flag=flag, solids_only=solids_only)]


def _fmt(v: float) -> str:
    return f"{v:.10g}"


def _circle_points(c, axis: bool) -> np.ndarray:
    """The eq. (16) N-gon of a ``circle`` item: radius c·r, c = β csc β, β = 2π/N, starting at
    the bottom (−90°) and running counter-clockwise; for an axis circle only the half from the
    bottom pole to the top pole (N/2 + 1 points)."""
    beta = 2 * np.pi / c.points
    scale = c.radius * beta / np.sin(beta)
    count = c.points // 2 + 1 if axis else c.points
    ang = -np.pi / 2 + beta * np.arange(count)
    pts = np.column_stack([c.cx + scale * np.cos(ang), c.cz + scale * np.sin(ang)])
    if axis:
        pts[0, 0] = pts[-1, 0] = c.cx  # exactly on the axis (cos(±90°) rounds to 6e-17)
    return pts


def _profile(spec: ProfileSpec, d: Diagnostics) -> tuple[ProfileCurve | None, str | None]:
    """The ProfileCurve (None if it has a problem) and its kind (None if not even that is
    known). One cause gives one diagnostic: a point on the wrong side of the axis is not
    reported again by the checks of the polygon it breaks."""
    if spec.circle is not None:
        p = _circle_profile(spec, d)
        return p, (p.kind if p is not None else None)
    if spec.chain:
        return _chain_profile(spec, d)
    pts = spec.points
    if not pts:
        return None, None
    ok = spec.complete
    # one array of the coordinates (a run of literal points read whole, without its
    # PointSpecs), then Python only at the points a check reports
    x, z, t, sharp, through = point_columns(pts)
    xz = np.column_stack([np.frombuffer(x, dtype=np.float64), np.frombuffer(z, dtype=np.float64)])
    negative = False
    for i in np.flatnonzero(xz[:, 0] < 0):
        p = pts[i]
        d.add(
            p.coords_span,
            f"x must not be negative (got {_fmt(p.x)}): x is the distance from "
            "the axis, so a profile stays on one side of it",
            p.causes,
        )
        negative = True
    if not spec.coords_complete:
        return None, None
    # column by column: a reduction along rows of two is numpy's slow kind
    big = np.flatnonzero((np.abs(xz[:, 0]) > MAX_COORDINATE) | (np.abs(xz[:, 1]) > MAX_COORDINATE))
    if big.size:
        p = pts[big[0]]
        d.add(p.coords_span, f"coordinates are limited to {MAX_COORDINATE:g} in magnitude "
                             f"(got ({_fmt(p.x)}, {_fmt(p.z)}))", p.causes)
        return None, None
    if not spec.closed and pts[-1].explicit:
        d.add(pts[-1].tension_span,
              "the last point of an open profile starts no segment, so it takes no tension")
        ok = False
    if negative:  # the axis and crossing checks would report the same points again
        ends = pts[0].x <= 0 and pts[-1].x <= 0 and len(pts) > 1
        return None, ("closed" if spec.closed else "axis" if ends else "open")
    if not _scale_ok(spec, xz, pts, d):
        ok = False
        if _size(xz) < MIN_SIZE:  # a profile of no size: every other check would repeat it
            return None, ("closed" if spec.closed else "axis" if pts[0].x == pts[-1].x == 0
                          else "open")
    # points closer to the axis than MIN_GAP of the profile's size count as on it
    near = MIN_GAP * _size(xz)
    on_axis = xz[:, 0] <= near
    if spec.closed:
        kind = "closed"
        for i in np.flatnonzero(on_axis):
            p = pts[i]
            d.add(p.coords_span, "a closed profile must not touch the axis (x = 0)"
                  + _near_note(p.x), p.causes)
            ok = False
        distinct = _distinct_count(xz, 3)
        if distinct < 3:
            d.add(
                spec.name_span,
                f"closed profile '{spec.name}' needs at least 3 distinct "
                f"points (has {distinct})",
            )
            ok = False
    else:
        kind = "axis" if on_axis[0] and on_axis[-1] and len(pts) > 1 else "open"
        for i in np.flatnonzero(on_axis[1:-1]) + 1:
            p = pts[i]
            d.add(p.coords_span, "a profile touches the axis (x = 0) only at its ends"
                  + _near_note(p.x), p.causes)
            ok = False
        if len(pts) < 2:
            d.add(spec.name_span, f"profile '{spec.name}' needs at least 2 points")
            ok = False
        elif kind == "axis" and _distinct_count(xz, 3) < 3 and ok:
            d.add(spec.name_span, f"profile '{spec.name}' has no point off the axis")
            ok = False
    reps = np.where(np.frombuffer(sharp, dtype=np.uint8).astype(bool), 3, 1)
    if int(reps.sum()) > MAX_POINTS:
        d.add(
            spec.name_span,
            f"profile '{spec.name}' has {int(reps.sum()):,} control points, over "
            f"the limit of {MAX_POINTS:,}",
        )
        return None, kind
    crossing = _first_crossing(_distinct(xz, spec.closed), spec.closed)
    if crossing is not None:
        i, j = crossing
        order = _distinct_index(pts, spec.closed)
        a, b = pts[order[i]], pts[order[j]]
        d.add(
            b.span,
            f"the control polygon of '{spec.name}' crosses itself: the segment from "
            f"this point meets the segment from line {a.span.line}, column "
            f"{a.span.column}",
            a.causes | b.causes,
        )
        ok = False
    if not ok:
        return None, kind
    if kind == "axis":  # ends within MIN_GAP of the axis lie on it
        xz[0, 0] = xz[-1, 0] = 0.0
    xz = np.repeat(xz, reps, axis=0)
    tens = np.repeat(np.frombuffer(t, dtype=np.float64), reps)
    if kind != "closed":
        tens = tens[:-1]
    if not spec.through:
        return ProfileCurve(spec.name, kind, xz, tens, spec), kind
    through = np.repeat(np.frombuffer(through, dtype=np.uint8).astype(bool), reps)
    sources = tuple(p for p, k in zip(pts, reps, strict=True) for _ in range(k))
    return ProfileCurve(spec.name, kind, xz, tens, spec, sources=sources, through=through), kind


def _near_note(x: float) -> str:
    if x == 0:
        return ""
    return (f" (x = {_fmt(x)} is closer to the axis than {MIN_GAP:g} of the profile's size, "
            "so it counts as on it)")


def _size(xz) -> float:
    """The diagonal of the bounding box of the points (n, 2)."""
    a = np.asarray(xz, dtype=np.float64)
    return float(np.linalg.norm(_extent(a)))


def _extent(a: np.ndarray) -> np.ndarray:
    """``a.max(axis=0) - a.min(axis=0)`` of points (n, 2) float64, (2,): the same values, from
    one column at a time (faster than numpy's reduction over the rows of a C-order array)."""
    x, z = a[:, 0], a[:, 1]
    return np.array([x.max() - x.min(), z.max() - z.min()])


def _distinct_count(xz: np.ndarray, most: int) -> int:
    """How many distinct (x, z) the points (n, 2) float64 have, counted up to ``most`` (read
    from the array: a run's points are not made one by one for it)."""
    seen: set = set()
    for x, z in _rows(xz):
        seen.add((x, z))
        if len(seen) >= most:
            break
    return len(seen)


def _rows(xz: np.ndarray):
    """The rows of xz (n, 2) as pairs of floats, a block at a time (an early stop reads few)."""
    for s in range(0, xz.shape[0], 64):
        yield from xz[s : s + 64].tolist()


def _scale_ok(spec: ProfileSpec, xz, pts, d: Diagnostics) -> bool:
    """The profile is not too small, and distinct consecutive points are not too close.
    xz: the points (n, 2) float64."""
    a = np.asarray(xz, dtype=np.float64)
    size = float(np.linalg.norm(_extent(a)))
    if size < MIN_SIZE:
        d.add(spec.name_span, f"profile '{spec.name}' is {size:.3g} units across, below the "
                              f"smallest size revsub builds ({MIN_SIZE:g}); use other units",
              frozenset().union(*(p.causes for p in pts)))
        return False
    n = a.shape[0]
    step = (np.roll(a, -1, axis=0) - a) if spec.closed else (a[1:] - a[:-1])
    # distinct: any coordinate differs (a gap of 1e-184 squares to 0, and hypot keeps it)
    gaps = np.hypot(step[:, 0], step[:, 1])
    distinct = (step[:, 0] != 0) | (step[:, 1] != 0)
    close = np.flatnonzero(distinct & (gaps < MIN_GAP * size))
    if close.size:  # the first pair, as the walk along the profile meets it
        i = int(close[0])
        j = (i + 1) % n
        d.add(pts[j].coords_span, f"this point is {float(gaps[i]):.3g} from the previous one, "
              f"closer than {MIN_GAP:g} of the profile's size: make them the same point (sharp) "
              "or move them apart", pts[i].causes | pts[j].causes)
        return False
    return True


def _circle_profile(spec: ProfileSpec, d: Diagnostics) -> ProfileCurve | None:
    c = spec.circle

    def add(span, message):
        d.add(span, message, c.causes)

    if max(abs(c.cx), abs(c.cz), c.radius) > MAX_COORDINATE or c.radius < MIN_SIZE:
        add(c.span, f"a circle's centre and radius must lie within {MAX_COORDINATE:g} and "
                      f"its radius be at least {MIN_SIZE:g}")
        return None
    if c.cx < 0:
        add(
            c.span, f"the circle's center has x = {_fmt(c.cx)} < 0: x is the distance from the axis"
        )
        return None
    if c.cx == 0:
        if spec.closed:
            add(
                c.span,
                "a circle centred on the axis makes an open profile (a sphere); remove 'closed'",
            )
            return None
        if c.points % 2 or c.points < 4:
            add(
                c.span,
                f"a circle centred on the axis needs an even number of points, at "
                f"least 4 (got {c.points}), so that two of them are the poles",
            )
            return None
        pts = _circle_points(c, axis=True)
        kind = "axis"
    else:
        if not spec.closed:
            add(
                c.span, "a circle off the axis revolves into a torus: declare the profile 'closed'"
            )
            return None
        pts = _circle_points(c, axis=False)
        if pts[:, 0].min() <= 0:
            beta = 2 * np.pi / c.points
            limit = (
                c.cx
                / (beta / np.sin(beta))
                / np.abs(np.cos(-np.pi / 2 + beta * np.arange(c.points))).max()
            )
            add(
                c.span,
                f"the circle's control polygon reaches the axis: with center x = "
                f"{_fmt(c.cx)} and {c.points} points the radius must be below "
                f"{_fmt(limit)} (got {_fmt(c.radius)})",
            )
            return None
        kind = "closed"
    n_seg = pts.shape[0] if kind == "closed" else pts.shape[0] - 1
    alpha = cos_deg(360.0 / c.points)
    return ProfileCurve(spec.name, kind, pts, np.full(n_seg, alpha), spec)


def _distinct(p: np.ndarray, closed: bool) -> np.ndarray:
    keep = np.concatenate([[True], np.any(p[1:] != p[:-1], axis=1)])
    q = p[keep]
    if closed and q.shape[0] > 1 and np.array_equal(q[0], q[-1]):
        q = q[:-1]
    return q


def _distinct_index(pts, closed: bool) -> list[int]:
    idx = [0]
    for i in range(1, len(pts)):
        if (pts[i].x, pts[i].z) != (pts[idx[-1]].x, pts[idx[-1]].z):
            idx.append(i)
    if (
        closed
        and len(idx) > 1
        and (pts[idx[0]].x, pts[idx[0]].z) == (pts[idx[-1]].x, pts[idx[-1]].z)
    ):
        idx.pop()
    return idx


def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _first_crossing(p: np.ndarray, closed: bool, max_pairs: int = 20_000_000):
    """The first pair (i, j), i < j, of segments of the polygon ``p`` (n, 2) that meet although
    they are not neighbours, or neighbours that fold back onto each other; None if it is simple.

    Sweep along the longer extent: only segments whose intervals overlap there are tested,
    in vectorised blocks.
    """
    n = p.shape[0]
    m = n if closed else n - 1
    if m < 2:
        return None
    # segment i runs from a[i] to b[i]; coordinates as columns (1-D work is the fast kind)
    a, b = p[:m], (np.concatenate([p[1:], p[:1]]) if closed else p[1:])
    ax, az, bx, bz = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    # neighbours fold back: collinear and pointing against each other (segment j and
    # k = j + 1, and for a closed polygon the last and the first)
    dx, dz = bx - ax, bz - az
    if closed:
        ux, uz, vx, vz = dx, dz, np.roll(dx, -1), np.roll(dz, -1)
    else:
        ux, uz, vx, vz = dx[:-1], dz[:-1], dx[1:], dz[1:]
    cross = ux * vz - uz * vx
    dot = ux * vx + uz * vz
    fold = np.flatnonzero((cross == 0) & (dot < 0))
    if fold.size and m > 2:
        i = int(fold[0])
        return (i, (i + 1) % m)
    if m < 3:
        return None
    lox, hix = np.minimum(ax, bx), np.maximum(ax, bx)
    loz, hiz = np.minimum(az, bz), np.maximum(az, bz)
    # sweep along the longer extent (x on a tie)
    axis = 0 if hix.max() - lox.min() >= hiz.max() - loz.min() else 1
    lo = np.column_stack([lox, loz])
    hi = np.column_stack([hix, hiz])
    order = np.argsort(lo[:, axis], kind="stable")
    slo, shi = lo[order, axis], hi[order, axis]
    # the other axis, in sweep order, as contiguous columns (gathered once, not per pair)
    olo, ohi = lo[order, 1 - axis], hi[order, 1 - axis]
    # for each segment (in sweep order), the later ones that start before it ends
    stop = np.searchsorted(slo, shi, side="right")
    counts = stop - np.arange(m) - 1
    total = int(counts.sum())
    if total > max_pairs:
        raise ValueError("the control polygon is too entangled to check for self-crossing")
    first = None
    starts = np.arange(m)
    # blocks of about 2M candidate pairs each, cut by their running count (one segment
    # overlapping all the others, such as an axis profile's closing segment along the
    # axis, would otherwise shrink every block to a few segments: 5,000 blocks for 100,000)
    running = np.cumsum(np.maximum(counts, 0))
    cuts = np.searchsorted(running, np.arange(2_000_000, total, 2_000_000), side="right")
    edges = sorted_unique(np.concatenate([[0], cuts, [m]]))
    for s, e in zip(edges[:-1].tolist(), edges[1:].tolist(), strict=True):
        c = np.maximum(counts[s:e], 0)
        k = int(c.sum())
        if not k:
            continue
        # pairs (ii, jj) of sweep positions, jj > ii; they overlap along the sweep axis by
        # construction (slo[ii] <= slo[jj] <= shi[ii]), so only the other axis is tested
        ii = np.repeat(starts[s:e], c)
        jj = ii + np.arange(1, k + 1) - np.repeat(np.cumsum(c) - c, c)
        ov = (olo[ii] <= ohi[jj]) & (olo[jj] <= ohi[ii])
        si, sj = order[ii[ov]], order[jj[ov]]
        # not neighbours
        gap = np.abs(si - sj)
        ok = (gap != 1) & ~(closed & (gap == m - 1))
        si, sj = si[ok], sj[ok]
        if not si.size:
            continue
        A, B, C, D = a[si], b[si], a[sj], b[sj]
        o1 = _orient(*A.T, *B.T, *C.T)
        o2 = _orient(*A.T, *B.T, *D.T)
        o3 = _orient(*C.T, *D.T, *A.T)
        o4 = _orient(*C.T, *D.T, *B.T)
        hit = (o1 * o2 <= 0) & (o3 * o4 <= 0)
        if hit.any():
            pairs = np.stack([np.minimum(si[hit], sj[hit]), np.maximum(si[hit], sj[hit])], 1)
            best = pairs[np.lexsort((pairs[:, 0], pairs[:, 1]))[0]]
            cand = (int(best[0]), int(best[1]))
            first = cand if first is None or cand[::-1] < first[::-1] else first
    return first


_OPTION_FOR = {"poles": "axis", "ends": "open"}


def _shape(spec: ShapeSpec, prof: ProfileCurve | None, kind: str, d: Diagnostics,
           tolerance: float | None = None) -> Shape | None:
    """Check a shape against its profile's kind; with the ProfileCurve, also its size."""
    causes = spec.causes

    def add(span, message):
        d.add(span, message, causes)

    if spec.kind == "solid" and kind == "open" and spec.shell is None:
        add(spec.span, f"solid '{spec.name}' needs a closed profile or one that starts and "
                       f"ends on the axis; profile '{spec.profile}' is open (use surface)")
        return None
    if spec.kind == "surface" and kind != "open":
        add(spec.span, f"surface '{spec.name}' needs an open profile (ends off the axis); "
                       f"profile '{spec.profile}' is {'an' if kind == 'axis' else 'a'} {kind} "
                       "profile, which revolves into a closed solid (use solid)")
        return None
    ok = True
    for opt, needs in _OPTION_FOR.items():
        if opt in spec.spans and kind != needs:
            what = "axis profiles (both ends on the axis)" if needs == "axis" else "open profiles"
            add(spec.spans[opt], f"'{opt}' applies to {what} only; profile '{spec.profile}' is "
                                 f"{'an' if kind in ('axis', 'open') else 'a'} {kind} profile")
            ok = False
    M = spec.segments
    if kind == "axis" and spec.angle is None and (M % 2 or M < 4):
        where = spec.spans.get("segments", spec.span)
        add(where, f"segments must be even and at least 4 for an axis profile (got {M})")
        ok = False
    if prof is not None and prof.stretches is not None and spec.ends == "extend":
        add(spec.spans.get("ends", spec.span), "ends extend applies to profiles of control "
            "points only: this profile has arcs, whose ends are exact already")
        return None
    if prof is not None and kind == "open" and spec.ends == "extend":
        for end in (prof.spec.points[0], prof.spec.points[-1]) if prof.spec.points else ():
            if end.sharp:
                add(end.span, "with ends extend an end point only extends the polygon (the "
                              "surface does not reach it), so it cannot be sharp")
                ok = False
            elif end.through:  # section 2.3: the extended polygon's end is not interpolated
                add(end.coords_span or end.span,
                    "with ends extend an end point only extends the polygon (the surface does "
                    "not reach it), so the curve cannot pass through it: use ends interpolate, "
                    "or write the end point as a control point outside the through { }")
                ok = False
    if prof is not None and kind == "open" and spec.ends == "extend" and prof.points.shape[0] < 4:
        add(spec.spans.get("ends", spec.span), "ends extend needs at least 4 control points")
        ok = False
    if not ok or prof is None:
        return None
    prof = _resolve(prof, spec.poles, d, causes)
    if prof is None:
        return None
    shape = Shape(
        spec.name, spec.kind, prof, M, spec.levels, spec.poles, spec.ends, spec.limit, spec,
        tolerance if tolerance is not None else spec.tolerance,  # --tolerance overrides
    )
    if spec.shell is not None:  # a wall (contract 7.2)
        if spec.kind != "solid" or not spec.limit:
            add(spec.spans["shell"], "shell makes a solid wall from the exact limit surface: use "
                                     "it with solid and limit on")
            return None
        shape = ShellShape(*(getattr(shape, f) for f in (
            "name", "kind", "profile", "segments", "levels", "poles", "ends", "limit", "spec",
            "tolerance")), shell=spec.shell, rim=spec.rim)
        if not _shell_ok(shape, d):  # 1-D work on the profile, before any budget is counted
            return None
    if spec.angle is not None:  # a partial revolve (contract 7.2)
        shape = PartialShape(*(getattr(shape, f) for f in (
            "name", "kind", "profile", "segments", "levels", "poles", "ends", "limit", "spec",
            "tolerance")), angle=spec.angle)
    try:
        shape.size  # noqa: B018 (computed from topology; cached)
    except ValueError as exc:  # what the kernel refuses that the checks above do not name
        add(spec.span, str(exc))
        return None
    return shape


#: the most limit samples the self-crossing check of a limit curve looks at (about 0.1 s)
LIMIT_CHECK_SAMPLES = 1 << 16


def _limit_check_level(shape: Shape) -> int:
    """The level `_limit_simple` samples the shape's limit curve at: its levels, at least 4,
    as far as LIMIT_CHECK_SAMPLES allow."""
    n = shape.profile.points.shape[0]
    level = max(shape.levels, 4)
    while level > 0 and n * 2**level > LIMIT_CHECK_SAMPLES:
        level -= 1
    return level


def _limit_simple(shape: Shape, d: Diagnostics, mesh=None) -> bool:
    """The limit curve of the shape's profile does not cross itself (nor, for an axis
    profile, the axis between its poles): a control polygon can be simple while its limit
    is not (a thin slot to a sharp tip). Checked on the exact limit points at
    `_limit_check_level`; a crossing is reported at the control point nearest to it.
    ``mesh``: the shape's `RevolvedMesh`, whose profile is those samples
    (`Shape.limit_check_reads_mesh`), or None."""
    from .kernel.profile import limit_profile

    prof = shape.profile
    if prof.spec.circle is not None:
        return True  # an exact circle
    level = _limit_check_level(shape)
    if mesh is not None:
        samples = mesh.profile
    elif prof.pieces is not None:
        from .kernel.chain import chain_samples

        samples, _, _ = chain_samples(prof.pieces, level, closed=prof.kind == "closed")
    else:
        samples, _, _ = limit_profile(prof.points, prof.tensions, kind=prof.kind,
                                      poles=shape.poles, ends=shape.ends, levels=level)
    closed = prof.kind != "open"  # an axis profile is closed along the axis
    crossing = _first_crossing(samples, closed)
    if crossing is None:
        return True
    i, j = crossing
    where = _crossing_point(samples, i, j)
    near = _point_near(prof, where)
    d.add(near.span, f"the limit curve of '{prof.name}' crosses itself near "
                     f"({_fmt(where[0])}, {_fmt(where[1])}) (segments {i} and {j} of its "
                     f"{samples.shape[0]} samples at level {level}), although its control "
                     "polygon does not: move the points apart there, or raise the tensions",
          near.causes | shape.spec.causes)
    return False


def _crossing_point(p: np.ndarray, i: int, j: int) -> np.ndarray:
    """Where segments i and j of the polygon p meet (their nearest ends if parallel)."""
    n = p.shape[0]
    a, b = p[i], p[(i + 1) % n]
    c, e = p[j], p[(j + 1) % n]
    r, s = b - a, e - c
    den = r[0] * s[1] - r[1] * s[0]
    if den == 0:
        return 0.5 * (b + c)
    t = ((c - a)[0] * s[1] - (c - a)[1] * s[0]) / den
    return a + t * r


def _point_near(prof: ProfileCurve, where) -> object:
    """The item (a PointSpec …) of the control point nearest to ``where`` (x, z)."""
    if prof.sources is not None:
        i = int(np.argmin(np.hypot(*(prof.points - np.asarray(where)).T)))
        return prof.sources[i]
    pts = prof.spec.points
    xz = np.array([(p.x, p.z) for p in pts])
    return pts[int(np.argmin(np.hypot(*(xz - np.asarray(where)).T)))]


def _composites(desc: Description, shapes: dict, d: Diagnostics, budget: int) -> None:
    """Add the file's composites to ``shapes`` and put every shape in the file's order. A
    composite over the triangle budget on its own is refused here, before any tree is built
    (nested ``around``s multiply their copies)."""
    for name, spec in desc.composites.items():
        c = _composite(spec, shapes, desc.source)
        if c is None:
            continue
        copies, _, _, tris = c.counts
        if tris * (BOOLEAN_GROWTH if c.counts[1] else 1) > budget:
            d.add(spec.span, f"{spec.kind} '{name}' would be made of {copies:,} placed shapes "
                             f"with {tris:,} triangles before its booleans (budgeted at "
                             f"{c.size[1]:,}), over the budget of {budget:,} (lower the levels "
                             "or segments of its shapes, fewer copies, or raise "
                             "--max-triangles)", spec.causes)
            continue
        c.tree  # noqa: B018 (built in file order, so a composite's parts' trees are ready)
        shapes[name] = c
    order = {n: i for i, n in enumerate(desc.declared)}
    ordered = sorted(shapes.items(), key=lambda kv: order.get(kv[0], len(order)))
    shapes.clear()
    shapes.update(ordered)


def _check_budget(shapes: dict[str, Shape], names, budget: int, d: Diagnostics) -> bool:
    """The triangles of every result the run builds, summed, against the budget: a shape over
    it alone is named; otherwise the shape where the total crosses it, with the total.
    Returns whether the run is within the budget."""
    total, parts = 0, []
    for name in names:
        shape = shapes.get(name)
        if shape is None:
            continue
        tris = shape.size[1]
        total += tris
        parts.append(f"{shape.kind} {name}: {tris:,}")
        if tris > budget:
            d.add(shape.spec.span, f"{shape.kind} '{name}' would have {tris:,} triangles, over "
                                   f"the budget of {budget:,} (lower its levels or segments, or "
                                   "raise --max-triangles)", shape.spec.causes)
            return False
        if total > budget:
            d.add(shape.spec.span, f"this run would build {total:,} triangles in all "
                                   f"({'; '.join(parts)}), over the budget of {budget:,} "
                                   "(build fewer results, lower their levels or segments, or "
                                   "raise --max-triangles)", shape.spec.causes)
            return False
    return True


def build_model(
    desc: Description,
    *,
    max_triangles: int = MAX_TRIANGLES,
    only=None,
    diagnostics: Diagnostics | None = None,
    out_dir: str | None = None,
    tolerance: float | None = None,
) -> Model:
    """Arrays and geometric checks for a Description; raises RsubError with every problem
    (those already in ``diagnostics``, from the language's passes, included).

    ``only``: the names of the shapes the run builds (None: every shape), whose triangles
    together must stay within ``max_triangles``; the others are checked but not budgeted.
    ``out_dir``: the folder exports write into instead of the model's (``--out-dir``).
    ``tolerance``: mesh every shape within this distance of its limit surface, its levels along
    the profile and around the axis chosen separately (``--tolerance``), instead of its levels.
    """
    d = diagnostics if diagnostics is not None else Diagnostics(desc.source)
    profiles: dict[str, ProfileCurve] = {}
    kinds: dict[str, str] = {}
    for name, spec in desc.profiles.items():
        try:
            p, kind = _profile(spec, d)
        except ValueError as exc:
            d.add(spec.name_span, str(exc))
            p, kind = None, None
        if kind is not None:
            kinds[name] = kind
        if p is not None:
            profiles[name] = p
    total = sum(p.points.shape[0] for p in profiles.values())
    if total > MAX_POINTS:
        d.add(None, f"the model has {total:,} control points, over the limit of {MAX_POINTS:,}")
    shapes: dict[str, Shape] = {}
    for name, spec in desc.shapes.items():
        if spec.profile not in kinds:
            if spec.profile in desc.profiles and not d:
                d.add(spec.span, f"profile '{spec.profile}' cannot be revolved")
            continue  # its profile's problem is reported already
        s = _shape(spec, profiles.get(spec.profile), kinds[spec.profile], d, tolerance)
        if s is not None:
            shapes[name] = s
    _composites(desc, shapes, d, max_triangles)
    exports = export_targets(desc, d, out_dir=out_dir)
    _check_budget(shapes, shapes if only is None else only, max_triangles, d)
    d.raise_if_any()
    return Model(desc, profiles, shapes, exports)


# -- version-2 chain profiles: arcs, rounded corners, through points, SVG items ----------------


@record
class _Node:
    """A point of a version-2 profile before it is cut into pieces: a control point (a corner
    when ``sharp``) or, with ``through``, a point the limit passes through; ``round`` the
    radius of its fillet; ``src`` the item it came from (its span and causes, for messages)."""

    x: float
    z: float
    sharp: bool
    tension: float
    through: bool
    round: float | None
    src: object


@record
class _ArcNode:
    """An exact arc: centre, radius, start and end angles (degrees), its polygon segments, the
    tension of the segment that leaves its end, and the item it came from."""

    cx: float
    cz: float
    r: float
    a0: float
    a1: float
    count: int
    tension: float
    src: object

    @property
    def start(self) -> tuple[float, float]:
        return _arc_point(self.cx, self.cz, self.r, self.a0)

    @property
    def end(self) -> tuple[float, float]:
        return _arc_point(self.cx, self.cz, self.r, self.a1)

    def vertices(self) -> np.ndarray:
        """(count + 1, 2) float64: the arc's points at its polygon's angles (on the circle)."""
        ang = np.linspace(self.a0, self.a1, self.count + 1)
        pts = [_arc_point(self.cx, self.cz, self.r, a) for a in ang]
        pts[0], pts[-1] = self.start, self.end
        return np.array(pts, dtype=np.float64)

    def min_x(self) -> float:
        """The smallest x on the arc."""
        lo, hi = sorted((self.a0, self.a1))
        k = np.ceil((lo - 180.0) / 360.0)  # the first angle ≡ 180° (mod 360) from lo on
        if 180.0 + 360.0 * k <= hi:
            return self.cx - self.r
        return min(self.start[0], self.end[0])


@record
class _Stretch:
    """A free piece of a chain before a shape solves it: control points (n, 2) float64 with
    tensions (n − 1,), which rows are through points (n,) bool, each row's item, and the end
    at which a π-revolve mirrors it ("first", "last" or None)."""

    points: np.ndarray
    tensions: np.ndarray
    through: np.ndarray
    sources: tuple
    pole: str | None


def _arc_point(cx: float, cz: float, r: float, deg: float) -> tuple[float, float]:
    """The point of a circle at ``deg`` degrees, by revsub's degree functions (exact at the
    multiples of 90°: an arc to 90° ends exactly above its centre)."""
    from .lang.evaluate import sin_deg

    return (cx + r * cos_deg(deg), cz + r * sin_deg(deg))


def _end(node, last: bool) -> tuple[float, float]:
    if isinstance(node, _ArcNode):
        return node.end if last else node.start
    return (node.x, node.z)


def _chain_nodes(spec: ProfileSpec, d: Diagnostics) -> list | None:
    """The items of a version-2 profile as nodes (SVG items read and converted); None after a
    reported problem."""
    nodes: list = []
    for part in spec.parts:
        if isinstance(part, PointSpec):
            nodes.append(_Node(part.x, part.z, part.sharp, part.tension, part.through,
                               part.round, part))
        elif isinstance(part, ArcSpec):
            nodes.append(_ArcNode(part.cx, part.cz, part.radius, part.start, part.end,
                                  part.points, part.tension, part))
        elif isinstance(part, SvgSpec):
            got = _svg_nodes(part, d, spec.closed)
            if got is None:
                return None
            nodes.extend(got)
    return nodes


def _svg_nodes(part: SvgSpec, d: Diagnostics, closed: bool) -> list | None:
    """The nodes of an ``svg`` item: the file found inside the model's folder (contract 7.6),
    read by `revsub.svgimport`: corners, exact arcs, and through points (with tension 1, the
    tension the importer measured its tolerance with). A closed SVG path in a profile that is
    not ``closed`` is opened at its straight segment on the axis (a half-profile drawn as a
    closed shape, as CAD sketches are): the profile runs from the axis to the axis."""
    from .svgimport import SvgArc, SvgCorner, SvgError, SvgThrough, read_svg_items

    root, problem = export_root(d.source, None) if d.source is not None else (os.getcwd(), None)
    path = None
    if problem is not None:  # an SVG file is read from the model's own folder (--out-dir or not)
        problem = ("the model is not read from a regular file, so it has no folder to read "
                   f"'{part.file}' from: save the model as a file beside its SVG files")
    else:
        path, problem = confined_input(root, part.file)
    if problem is not None:
        d.add(part.file_span, problem, part.causes)
        return None
    try:
        svg = read_svg_items(path, path_id=part.path_id, scale=part.scale, move=part.move,
                             tolerance=part.tolerance, display_name=part.file)
    except SvgError as exc:
        about_id = part.path_id is not None and part.id_span is not None and (
            repr(part.path_id) in str(exc) or f'"{part.path_id}"' in str(exc))
        d.add(part.id_span if about_id else part.file_span, str(exc), part.causes)
        return None
    items = list(svg.items)
    if svg.closed and not closed:
        items = _open_at_axis(items, svg)
        if items is None:
            d.add(part.span, "the SVG path is closed, but the profile is not: declare the "
                  "profile closed for a ring, or draw the half-profile from the axis to the axis "
                  "(a closed path may include its segment on the axis, x = 0, where revsub "
                  "opens it)", part.causes)
            return None
    out: list = []
    for it in items:
        if isinstance(it, SvgCorner):
            out.append(_Node(float(it.x), float(it.z), True, 1.0, False, None, part))
        elif isinstance(it, SvgArc):
            sweep = abs(it.end_deg - it.start_deg)
            count = max(ARC_MIN_POINTS, int(np.ceil(sweep / ARC_DEGREES_PER_POINT - 1e-9)))
            out.append(_ArcNode(float(it.cx), float(it.cz), float(it.r), float(it.start_deg),
                                float(it.end_deg), count, 1.0, part))
        elif isinstance(it, SvgThrough):
            out.extend(_Node(float(x), float(z), False, 1.0, True, None, part)
                       for x, z in it.points)
    return out


def _open_at_axis(items: list, svg) -> list | None:
    """The items of a closed SVG path opened at a straight segment between two corners on the
    axis (x within MIN_GAP of the path's size of 0): the profile starts at the second of them
    and ends at the first. None when the path has no such segment."""
    from .svgimport import SvgCorner

    x0, z0, x1, z1 = svg.bbox
    near = MIN_GAP * max(float(np.hypot(x1 - x0, z1 - z0)), MIN_SIZE)
    n = len(items)
    for k in range(n):
        a, b = items[k], items[(k + 1) % n]
        if (isinstance(a, SvgCorner) and isinstance(b, SvgCorner) and abs(a.x) <= near
                and abs(b.x) <= near and (a.x, a.z) != (b.x, b.z)):
            return items[k + 1:] + items[: k + 1]
    return None


def confined_input(root: str, written: str) -> tuple[str | None, str | None]:
    """(absolute path, None), or (None, problem) for a file a model reads (an ``svg`` file):
    inside the model's folder (contract 7.6: no absolute path, no ``..`` or link out), an
    existing regular file."""
    target, problem = _confined(root, written, "a file a model reads must be named",
                                "reads", "")
    if problem is not None:
        return None, problem
    real = os.path.realpath(target)
    try:
        st = os.stat(real)
    except FileNotFoundError:
        return None, f"'{written}' does not exist in the model's folder"
    except OSError as exc:
        return None, f"'{written}' cannot be read ({exc.strerror})"
    if not stat.S_ISREG(st.st_mode):
        return None, f"'{written}' is not a regular file"
    return real, None


def _merge_arc_ends(nodes: list, closed: bool, eps: float) -> list:
    """A point equal to the end of a neighbouring arc is that end (contract 7.1: no
    zero-length span); a point after an arc gives the arc's end its tension."""
    out: list = []
    n = len(nodes)
    for i, nd in enumerate(nodes):
        if isinstance(nd, _Node) and not nd.through and nd.round is None:
            prev = nodes[i - 1] if (i > 0 or closed) else None
            nxt = nodes[(i + 1) % n] if (i + 1 < n or closed) else None
            if isinstance(prev, _ArcNode) and _near(prev.end, nd, eps):
                if i > 0 and out and isinstance(out[-1], _ArcNode):
                    out[-1] = replace(out[-1], tension=nd.tension)  # the span leaving the arc
                continue
            if isinstance(nxt, _ArcNode) and _near(nxt.start, nd, eps):
                continue
        out.append(nd)
    return out


def _near(p, nd, eps: float) -> bool:
    return abs(p[0] - nd.x) <= eps and abs(p[1] - nd.z) <= eps


def _rounds(nodes: list, closed: bool, d: Diagnostics) -> list | None:
    """Each ``round R`` corner replaced by its exact tangent fillet arc; None after an error."""
    n = len(nodes)
    plan = {}
    ok = True
    for i, nd in enumerate(nodes):
        if not (isinstance(nd, _Node) and nd.round is not None):
            continue
        src = nd.src
        if not closed and i in (0, n - 1):
            d.add(src.round_span, "an end of an open profile has one edge only: there is no "
                  "corner to round", src.causes | src.round_causes)
            ok = False
            continue
        u = np.array(_end(nodes[i - 1], last=True))
        w = np.array(_end(nodes[(i + 1) % n], last=False))
        v = np.array((nd.x, nd.z))
        lu, lw = float(np.hypot(*(u - v))), float(np.hypot(*(w - v)))
        if lu == 0 or lw == 0:
            d.add(src.round_span, "a rounded corner needs an edge on each side (a neighbour "
                  "is the same point)", src.causes | src.round_causes)
            ok = False
            continue
        e1, e2 = (u - v) / lu, (w - v) / lw
        theta = float(np.arctan2(abs(e1[0] * e2[1] - e1[1] * e2[0]), float(e1 @ e2)))
        if theta < 1e-6 or np.pi - theta < 1e-6:
            d.add(src.round_span, "the two edges at this corner are in line: there is no corner "
                  "to round", src.causes | src.round_causes)
            ok = False
            continue
        plan[i] = (v, e1, e2, theta, nd.round / np.tan(theta / 2), lu, lw)
    # each edge must hold the tangent lengths of both of its corners
    for i, (_v, _e1, _e2, theta, t, lu, lw) in plan.items():
        before = plan[(i - 1) % n][4] if (i - 1) % n in plan else 0.0
        after = plan[(i + 1) % n][4] if (i + 1) % n in plan else 0.0
        if t + before > lu * (1 + 1e-12) or t + after > lw * (1 + 1e-12):
            room = min(lu - before, lw - after)
            biggest = max(room, 0.0) * np.tan(theta / 2)
            nd = nodes[i]
            d.add(nd.src.round_span, f"round {_fmt(nd.round)} is too large for the edges at this "
                  f"corner: its tangent points would lie {_fmt(t)} from the corner, but the "
                  f"{'edge before it' if t + before > lu * (1 + 1e-12) else 'edge after it'} "
                  f"leaves room for {_fmt(max(room, 0.0))} (the largest radius that fits here "
                  f"is {_fmt(biggest)})", nd.src.causes | nd.src.round_causes)
            ok = False
    if not ok:
        return None
    out: list = []
    for i, nd in enumerate(nodes):
        if i not in plan:
            out.append(nd)
            continue
        v, e1, e2, theta, t, _, _ = plan[i]
        r = nd.round
        bis = (e1 + e2) / np.linalg.norm(e1 + e2)
        c = v + bis * (r / np.sin(theta / 2))
        t1, t2 = v + t * e1, v + t * e2
        a0 = float(np.degrees(np.arctan2(t1[1] - c[1], t1[0] - c[0])))
        sweep = 180.0 - float(np.degrees(theta))
        turn = (t1 - c)[0] * (t2 - c)[1] - (t1 - c)[1] * (t2 - c)[0]  # > 0: counter-clockwise
        a1 = a0 + (sweep if turn > 0 else -sweep)
        count = max(ARC_MIN_POINTS, int(np.ceil(sweep / ARC_DEGREES_PER_POINT - 1e-9)))
        out.append(_ArcNode(float(c[0]), float(c[1]), float(r), a0, a1, count, nd.tension,
                            nd.src))
    return out


def _display(nodes: list) -> tuple[np.ndarray, list]:
    """The chain's polyline through its points and its arcs' polygon points on the circle,
    consecutive duplicates dropped: ((m, 2) float64, the item of each point)."""
    pts, srcs = [], []
    for nd in nodes:
        if isinstance(nd, _ArcNode):
            v = nd.vertices()
            pts.extend(map(tuple, v))
            srcs.extend([nd.src] * v.shape[0])
        else:
            pts.append((nd.x, nd.z))
            srcs.append(nd.src)
    keep = [0] + [i for i in range(1, len(pts)) if pts[i] != pts[i - 1]]
    return np.array([pts[i] for i in keep], dtype=np.float64), [srcs[i] for i in keep]


def _chain_profile(spec: ProfileSpec, d: Diagnostics):
    """(ProfileCurve or None, kind or None) of a version-2 profile (arcs, rounds, SVG items):
    the chain of pieces, with the v1 checks applied to its polyline and arcs."""
    if not spec.complete or not spec.coords_complete:
        return None, None
    nodes = _chain_nodes(spec, d)
    if not nodes:
        if nodes is not None:
            d.add(spec.name_span, f"profile '{spec.name}' has no points")
        return None, None
    ok = True
    for nd in nodes:
        vals = (nd.x, nd.z) if isinstance(nd, _Node) else (nd.cx, nd.cz, nd.r)
        if max(abs(v) for v in vals) > MAX_COORDINATE:
            d.add(nd.src.span, f"coordinates are limited to {MAX_COORDINATE:g} in magnitude",
                  nd.src.causes)
            return None, None
        if isinstance(nd, _ArcNode) and nd.r < MIN_SIZE:
            d.add(nd.src.span, f"an arc's radius must be at least {MIN_SIZE:g}", nd.src.causes)
            ok = False
    if not ok:
        return None, None
    poly0, _ = _display(nodes)
    size = float(np.linalg.norm(poly0.max(axis=0) - poly0.min(axis=0)))
    if size < MIN_SIZE:
        d.add(spec.name_span, f"profile '{spec.name}' is {size:.3g} units across, below the "
              f"smallest size revsub builds ({MIN_SIZE:g}); use other units")
        return None, None
    nodes = _merge_arc_ends(nodes, spec.closed, 1e-9 * size)
    nodes = _rounds(nodes, spec.closed, d)
    if nodes is None:
        return None, None
    if not any(isinstance(nd, _ArcNode) for nd in nodes):
        return _profile(_as_points(spec, nodes), d)  # an SVG of lines and curves only: v1
    poly, srcs = _display(nodes)
    if spec.closed and poly.shape[0] > 1 and np.array_equal(poly[0], poly[-1]):
        poly, srcs = poly[:-1], srcs[:-1]  # the end of the last arc is the start again
    near = MIN_GAP * size
    first, last = _end(nodes[0], last=False), _end(nodes[-1], last=True)
    if spec.closed:
        kind = "closed"
    else:
        kind = "axis" if first[0] <= near and last[0] <= near else "open"
    for i, nd in enumerate(nodes):
        at_end = not spec.closed and i in (0, len(nodes) - 1)
        if isinstance(nd, _Node):
            if nd.x < 0:
                d.add(nd.src.coords_span if isinstance(nd.src, PointSpec) else nd.src.span,
                      f"x must not be negative (got {_fmt(nd.x)}): x is the distance from the "
                      "axis, so a profile stays on one side of it", nd.src.causes)
                ok = False
            elif nd.x <= near and not at_end:  # an open profile may end on the axis too
                d.add(nd.src.coords_span if isinstance(nd.src, PointSpec) else nd.src.span,
                      "a closed profile must not touch the axis (x = 0)" if spec.closed else
                      "a profile touches the axis (x = 0) only at its ends", nd.src.causes)
                ok = False
        else:
            lo = nd.min_x()
            # the ends of the profile that this arc makes (an open profile's too: a bowl)
            ends_on_axis = [e[0] <= near for j, e in ((0, nd.start), (len(nodes) - 1, nd.end))
                            if j == i]
            if lo < -near:
                d.add(nd.src.span, f"this arc crosses the axis (it reaches x = {_fmt(lo)}): x is "
                      "the distance from the axis, so a profile stays on one side of it",
                      nd.src.causes)
                ok = False
            elif lo <= near and not (at_end and any(ends_on_axis)):
                d.add(nd.src.span, "this arc touches the axis (x = 0), which a profile may "
                      "only do at its ends", nd.src.causes)
                ok = False
    if not ok:
        return None, kind
    gaps = np.hypot(*np.diff(np.vstack([poly, poly[:1]]) if spec.closed else poly, axis=0).T)
    for i, g in enumerate(gaps):
        if 0 < g < MIN_GAP * size:  # hypot: no gap underflows to 0
            src = srcs[(i + 1) % len(srcs)]
            d.add(src.span, f"two points of this profile are {g:.3g} apart, closer than "
                  f"{MIN_GAP:g} of the profile's size: make them the same point or move them "
                  "apart", src.causes)
            return None, kind
    crossing = _first_crossing(poly, spec.closed)
    if crossing is not None:
        i, j = crossing
        a, b = srcs[i], srcs[j]
        d.add(b.span, f"the profile '{spec.name}' crosses itself: its polyline from here meets "
              f"the one from line {a.span.line}, column {a.span.column}", a.causes | b.causes)
        return None, kind
    if kind == "axis":  # ends within MIN_GAP of the axis lie on it
        nodes = _snap_ends(nodes)
        poly[0, 0] = poly[-1, 0] = 0.0
    stretches = _stretches(nodes, spec.closed, kind)
    if sum(s.points.shape[0] for s in stretches) > MAX_POINTS:
        d.add(spec.name_span, f"profile '{spec.name}' has over {MAX_POINTS:,} control points")
        return None, kind
    n_seg = poly.shape[0] if spec.closed else poly.shape[0] - 1
    return ProfileCurve(spec.name, kind, poly, np.ones(n_seg), spec, None, tuple(stretches),
                        tuple(srcs)), kind


def _as_points(spec: ProfileSpec, nodes: list) -> ProfileSpec:
    """A chain without arcs as a v1 profile of PointSpecs (an SVG item's points located at
    the item)."""
    pts = []
    for nd in nodes:
        src = nd.src
        if isinstance(src, PointSpec) and (src.x, src.z) == (nd.x, nd.z):
            pts.append(replace(src, round=None))
        else:
            pts.append(PointSpec(nd.x, nd.z, nd.sharp, nd.tension, src.span, None, False,
                                 src.span, src.causes, None, None, nd.through))
    return replace(spec, points=tuple(pts), parts=tuple(pts))


def _snap_ends(nodes: list) -> list:
    out = list(nodes)
    for i in (0, -1):
        nd = out[i]
        if isinstance(nd, _Node):
            out[i] = replace(nd, x=0.0)
    return out


def _stretches(nodes: list, closed: bool, kind: str) -> list:
    """The chain cut at its arcs: kernel arc pieces and free `_Stretch`es (corner ends repeated
    three times, as v1's sharp), in order; closed: starting with an arc."""
    from .kernel.chain import arc_piece

    if closed:
        k = next(i for i, nd in enumerate(nodes) if isinstance(nd, _ArcNode))
        nodes = nodes[k:] + nodes[:k]
    out: list = []
    run: list = []
    prev_arc = None

    def flush(next_arc):
        if not run and (prev_arc is None or next_arc is None):
            return  # the profile starts or ends with an arc
        rows, tens, thr, srcs = [], [], [], []
        if prev_arc is not None:
            rows += [prev_arc.end] * 3
            tens += [prev_arc.tension] * 3
            thr += [False] * 3
            srcs += [prev_arc.src] * 3
        for nd in run:
            reps = 3 if nd.sharp else 1
            rows += [(nd.x, nd.z)] * reps
            tens += [nd.tension] * reps
            thr += [nd.through] * reps
            srcs += [nd.src] * reps
        if next_arc is not None:
            rows += [next_arc.start] * 3
            tens += [tens[-1] if tens else 1.0] * 3
            thr += [False] * 3
            srcs += [next_arc.src] * 3
        if not run and prev_arc is not None and next_arc is not None:
            if prev_arc.end == next_arc.start:
                return  # arc to arc, no span between
            rows, tens, thr, srcs = rows[2:4], tens[2:3], thr[2:4], srcs[2:4]  # a straight span
        else:
            tens = tens[:-1]
        pole = None
        if kind == "axis" and run:
            if prev_arc is None and not run[0].sharp:
                pole = "first"
            elif next_arc is None and not run[-1].sharp:
                pole = "last"
        if len(rows) >= 2:
            out.append(_Stretch(np.array(rows, dtype=np.float64), np.array(tens),
                                np.array(thr, dtype=bool), tuple(srcs), pole))

    for nd in nodes:
        if isinstance(nd, _ArcNode):
            flush(nd)
            out.append(arc_piece(nd.cx, nd.cz, nd.r, np.radians(nd.a0), np.radians(nd.a1),
                                 nd.count, (nd.start, nd.end)))
            prev_arc, run = nd, []
        else:
            run.append(nd)
    if closed:
        first = nodes[0]
        flush(first)
    else:
        flush(None)
    return out


def resolve_profile(prof: ProfileCurve, poles: str, source: Source) -> ProfileCurve:
    """The profile as a shape with pole rule ``poles`` builds it (through points solved, a
    chain's pieces made); raises RsubError (located in ``source``) where that fails."""
    d = Diagnostics(source)
    out = _resolve(prof, poles, d, frozenset())
    d.raise_if_any()
    return out


def _resolve(prof: ProfileCurve, poles: str, d: Diagnostics, causes) -> ProfileCurve | None:
    """The profile as one shape builds it: through points solved (`solve_through`) with that
    shape's pole rule, and a chain's stretches made kernel pieces. None after a located
    error."""
    from .kernel.interpolate import ThroughError, solve_through

    def fail(exc: ThroughError, sources):
        src = sources[exc.index] if 0 <= exc.index < len(sources) else prof.spec
        d.add(getattr(src, "coords_span", None) or src.span, str(exc),
              getattr(src, "causes", frozenset()) | causes)

    def crosses(pts: np.ndarray, unknown: np.ndarray, sources, closed: bool) -> bool:
        """A solved control point on or across the axis (x ≤ 0; an end of an open run may be
        on it): reported at the through point it was solved for (the most negative one), in
        words that do not depend on the shape, so every shape of the profile adds the same
        diagnostic once — not the kernel's "x >= 0" at every shape's statement (every written
        point has x ≥ 0; the solve moved it)."""
        x = pts[:, 0]
        bad = unknown & (x <= 0)
        if not closed:  # an end solved onto the axis is a pole, not a crossing
            bad[[0, -1]] &= x[[0, -1]] < 0
        if not bad.any():
            return False
        i = int(np.flatnonzero(bad)[np.argmin(x[bad])])
        src = sources[i] if i < len(sources) else prof.spec
        d.add(getattr(src, "coords_span", None) or src.span,
              "the solved control points would cross the axis: the curve through these "
              "points needs a control point at x < 0 for this one (x is the distance from the "
              "axis); move this point away from the axis or soften the bend at it",
              getattr(src, "causes", frozenset()) | causes)
        return True

    pi = poles == "pi"
    if prof.stretches is None:
        if prof.through is None:
            return prof
        axis = prof.kind == "axis"
        closed = prof.kind == "closed"
        try:
            pts = solve_through(prof.points, prof.tensions, prof.through, closed=closed,
                                mirror_first=axis and pi, mirror_last=axis and pi)
        except ThroughError as exc:
            fail(exc, prof.sources)
            return None
        if crosses(pts, prof.through, prof.sources, closed):
            return None
        return replace(prof, points=pts)
    from .kernel.chain import Piece

    pieces = []
    for st in prof.stretches:
        if not isinstance(st, _Stretch):
            pieces.append(st)
            continue
        mirror = st.pole if pi else None
        pts = st.points
        if st.through.any():
            try:
                pts = solve_through(pts, st.tensions, st.through, closed=False,
                                    mirror_first=mirror == "first", mirror_last=mirror == "last")
            except ThroughError as exc:
                fail(exc, st.sources)
                return None
            if crosses(pts, st.through, st.sources, False):
                return None
        pieces.append(Piece(pts, st.tensions, "interpolate", mirror))
    return replace(prof, pieces=tuple(pieces))


# -- picking a shape ---------------------------------------------------------------------------


class PickError(UsageError):
    """A shape cannot be picked; ``span``: the statement it is about, if there is one."""

    def __init__(self, message: str, span: Span | None = None):
        super().__init__(message)
        self.span = span


def _flagged(flag: str, name: str) -> str:
    return f"{flag}{name!r}" if flag.endswith("=") else f"{flag} {name}"


def pick_name(
    desc: Description, name: str | None, *, flag: str = "--solid", solids_only: bool = False
) -> str:
    """The shape a command works on: ``name`` (which must be declared), or the only shape (the
    only solid with ``solids_only``) of the file. Works from the statements, so a shape whose
    values failed is still picked and its own diagnostics are what the user sees.

    Raises UsageError naming ``flag``, the way the user picks one (``--solid``, ``solid=``).
    """
    declared = desc.declared
    solids = [n for n, s in declared.items() if s.kind == "solid"]
    if name is not None:
        if name not in declared:
            names = solids if solids_only else list(declared)
            what = "solid" if solids_only else "solid or surface"
            raise PickError(f"{_flagged(flag, name)}: no {what} of that name"
                             f"{suggest(name, names)}; the model has {', '.join(names) or 'none'}")
        if solids_only and declared[name].kind != "solid":
            raise PickError(f"{_flagged(flag, name)}: '{name}' is a surface (an open sheet), "
                            "not a solid; a part must be a closed solid", declared[name].span)
        return name
    names = solids if solids_only else list(declared)
    if len(names) == 1:
        return names[0]
    if names:
        kind = "solids" if solids_only else "solids and surfaces"
        raise PickError(f"the model defines several {kind} ({', '.join(names)}); pick one "
                         f"with {_flagged(flag, names[0]) if flag.endswith('=') else flag}")
    if solids_only:
        surfaces = [n for n, s in declared.items() if s.kind == "surface"]
        only = (f" (only the surface{'s' if len(surfaces) > 1 else ''} {', '.join(surfaces)}; "
                "a part must be a closed solid)") if surfaces else ""
        raise PickError(f"the model defines no solid{only}")
    raise PickError("the model defines no solid or surface")


# -- export targets ----------------------------------------------------------------------------


def same_file(a: str, b: str) -> bool:
    """Whether two paths name one file: the same real path (links and ``..`` resolved) or the
    same inode (hard links)."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def target_problem(path: str, shown: str, model_path: str | None, *,
                   disk: bool = True) -> str | None:
    """What is wrong with writing a result to ``path`` (absolute), or None; ``shown``: the path
    as the user wrote it. The rules of every output, ``-o`` included: a known extension, a file
    name, an existing folder, not the model itself, and never anything but a regular file that
    revsub may replace (no device, FIFO or folder; nothing read-only). ``disk`` False: only the
    rules of the path's text (a model given as text, which writes nothing)."""
    base = os.path.basename(shown)
    ext = os.path.splitext(shown)[1].lower()
    if not shown or shown.endswith(("/", os.sep)) or (disk and os.path.isdir(path)):
        return "an export path names a file, not a folder"
    if base.startswith(".") and base.count(".") == 1:
        return f"'{shown}' has no file name before its extension"
    if disk and not os.path.isdir(os.path.dirname(path)):
        return f"the folder of '{shown}' does not exist"
    if disk and model_path and same_file(path, model_path):
        return "this export would overwrite the model file itself"
    if ext not in FORMATS:
        return f"unknown export format '{ext or shown}': use one of {', '.join(sorted(FORMATS))}"
    if not disk:
        return None
    return replace_problem(path, shown)


def replace_problem(path: str, shown: str) -> str | None:
    """What forbids revsub to write ``path`` (``shown`` as the user wrote it) by replacing it,
    or None: anything that exists but a regular file (a device, a FIFO, a folder), and a
    read-only file. The rule of every file revsub writes (outputs, sweep manifests)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"'{shown}' cannot be examined ({exc.strerror})"
    if not stat.S_ISREG(st.st_mode):
        return f"'{shown}' exists and is not a regular file (revsub writes only regular files)"
    if not os.access(path, os.W_OK) or not st.st_mode & 0o222:
        return f"'{shown}' exists and is read-only: revsub does not replace it"
    return None


def export_root(source: Source, out_dir: str | None) -> tuple[str | None, str | None]:
    """The folder a model's exports write into, and the reason there is none: ``out_dir`` if
    given, else the folder where the model file really is (links resolved: ``revsub build
    /dev/stdin < m.rsub`` writes beside ``m.rsub``, never into ``/dev``), or the working folder
    for a model with no file. A model read from something other than a regular file (a pipe, a
    terminal) has no folder."""
    if out_dir is not None:
        return os.path.realpath(out_dir), None
    if source.path is None:
        return os.path.realpath(os.getcwd()), None
    real = os.path.realpath(source.path)
    try:
        regular = stat.S_ISREG(os.stat(real).st_mode) and os.path.isabs(real)
    except OSError:
        regular = False
    if not regular:
        return None, ("the model is not read from a regular file, so it has no folder to "
                      "export into: give --out-dir DIR")
    return os.path.dirname(real), None


def confined_target(root: str, written: str) -> tuple[str | None, str | None]:
    """(absolute path, None), or (None, problem) for an export path that is absolute or that
    leaves ``root`` (by ``..`` or through a symbolic link): contract section 7.6."""
    return _confined(root, written, "an export path must be", "writes",
                     " (use -o or --out-dir to write elsewhere)")


def _confined(root: str, written: str, what: str, verb: str, hint: str):
    """(root/written normalised, None), or (None, problem) when ``written`` is absolute or
    leaves ``root`` by ``..`` or through a symbolic link."""
    if os.path.isabs(written) or (os.sep != "/" and os.path.splitdrive(written)[0]):
        return None, (f"{what} relative to the model's folder: a model {verb} only inside its "
                      f"own folder{hint}")
    target = os.path.normpath(os.path.join(root, written))
    real = os.path.realpath(target)
    for p, how in ((target, "leaves the model's folder"),
                   (real, "leads out of the model's folder through a symbolic link")):
        if os.path.commonpath([root, p]) != root:
            return None, f"'{written}' {how}: a model {verb} only inside its own folder"
    return target, None


def export_targets(desc: Description, d: Diagnostics, *, out_dir=None) -> tuple:
    """The files of the model's ``export`` statements, each checked (`confined_target`,
    `target_problem`, and no two exports to one file); problems are diagnostics at the path."""
    out: list[ExportTarget] = []
    if not desc.exports:
        return ()
    root, why = export_root(desc.source, out_dir)
    seen: dict[str, ExportSpec] = {}
    for e in desc.exports:
        if root is None:
            d.add(e.path_span, why)
            continue
        target, problem = confined_target(root, e.path)
        if problem is None:
            problem = target_problem(target, e.path, desc.source.path,
                                     disk=desc.source.path is not None)
        if problem is not None:
            d.add(e.path_span, problem)
            continue
        key = os.path.realpath(target)
        if key in seen:
            d.add(e.path_span, f"'{e.path}' is already written by the export on line "
                               f"{seen[key].span.line}")
            continue
        seen[key] = e
        ext = os.path.splitext(e.path)[1].lower()
        out.append(ExportTarget(e.shape, target, FORMATS[ext], e.span, e.group))
    return tuple(out)


def output_target(path: str, model_path: str | None) -> ExportTarget:
    """The ``-o`` file (the user's own choice: it may be anywhere), checked by
    `target_problem`; raises UsageError."""
    full = os.path.abspath(path)
    problem = target_problem(full, path, model_path)
    if problem is not None:
        raise UsageError(f"-o {path}: {problem}")
    return ExportTarget("", full, FORMATS[os.path.splitext(path)[1].lower()], None)


def load(
    source: Source,
    overrides=None,
    *,
    levels=None,
    max_triangles: int = MAX_TRIANGLES,
    only=None,
    out_dir: str | None = None,
    origins: dict[str, str] | None = None,
    tolerance: float | None = None,
) -> Model:
    """Source → Model: the language's passes and the model's checks, every diagnostic of both
    raised together as one RsubError. ``only``: the names of the shapes the run builds (None:
    all), or a function of the Description returning them (it may raise UsageError).
    ``origins``: how each override is named in messages (default ``-D NAME=VALUE``)."""
    from .lang.compile import compile_source

    overrides = dict(overrides or {})
    d = Diagnostics(source, origins if origins is not None else override_origins(overrides))
    desc = compile_source(source, overrides, levels=levels, diagnostics=d)
    if callable(only):
        only = only(desc)
    return build_model(desc, max_triangles=max_triangles, only=only, diagnostics=d,
                       out_dir=out_dir, tolerance=tolerance)


# ---------------------------------------------------------------------------------------------
# Version 2 shapes (contract 7.2, 7.3): kept at the end of the module, apart from the profiles' code
# ---------------------------------------------------------------------------------------------


# -- partial revolves (the revolve option angle, contract 7.2) ---------------------------------


@record
class PartialShape(Shape):
    """A ``solid`` or ``surface`` revolved through ``angle`` degrees (0 < angle < 360) from +x
    counter-clockwise about +z; a solid is closed by the two flat faces of the profile's region.

    Built on the whole revolve of the same profile (`Shape`'s own profile samples, welding,
    poles and orientation, whatever its profile items): the profile samples of its mesh are
    revolved through the exact arc of `revsub.kernel.partial.arc_ring`. Around the axis: with
    levels, ``segments`` polygon segments over the arc, subdivided ``levels`` times (tension
    cos(A/M), the extending end rule); with a tolerance, as many arc segments as the whole
    revolve's ring has over the same angle, so the deviation stays within its share."""

    angle: float = 360.0

    @property
    def genus(self) -> int | None:
        """A partial revolve of an axis or closed profile is a ball (genus 0)."""
        return 0 if self.kind == "solid" else None

    @cached_property
    def whole(self) -> Shape:
        """The whole revolve whose profile samples it turns (4 copies around the axis in
        levels mode: only the profile direction is used)."""
        fields = {f: getattr(self, f) for f in ("name", "kind", "profile", "segments",
                                                 "levels", "poles", "ends", "limit", "spec",
                                                 "tolerance")}
        if self.tolerance is None:
            fields["segments"] = 4
        return Shape(**fields)

    def _whole_ring(self) -> int:
        if self.tolerance is None:
            return 4 * 2**self.levels
        return int(self.whole._sampling.ring)

    @cached_property
    def arc_segments(self) -> tuple[int, int]:
        """(polygon segments M over the arc, levels k): R = M·2^k arc segments."""
        if self.tolerance is None:
            return self.segments, self.levels
        # as many segments as the whole ring has over the same angle (rounded up)
        return max(1, math.ceil(self._whole_ring() * self.angle / 360.0 - 1e-9)), 0

    @cached_property
    def _rows(self) -> tuple[int, int]:
        """(profile samples off the axis, poles), from the whole revolve's counts."""
        v, _ = self.whole.size
        R = self._whole_ring()
        return v // R, v % R

    @cached_property
    def size(self) -> tuple[int, int]:
        from .kernel.partial import partial_size

        rows, poles = self._rows
        M, k = self.arc_segments
        return partial_size(rows, poles, self.profile.kind == "closed", M * 2**k,
                            self.kind == "solid")

    @cached_property
    def limit_measures(self) -> tuple[float | None, float]:
        """The whole revolve's measures × A/360, plus for a solid the two flat faces: the
        region's area (a circle's by formula, else |∮ x dz| over the exact limit profile by
        the quadrature of `revsub.kernel.profile.limit_measures`)."""
        volume, area = self.whole.limit_measures
        f = self.angle / 360.0
        if volume is None:
            return None, area * f
        return volume * f, area * f + 2.0 * self._region_area

    @cached_property
    def _region_area(self) -> float:

        c = self._exact_circle
        if c is not None:
            whole = np.pi * c.radius**2
            return whole / 2 if self.profile.kind == "axis" else whole
        if self.profile.pieces is not None:
            from .kernel.chain import chain_region_area

            return chain_region_area(self.profile.pieces)
        from .kernel.profile import limit_region_area

        return limit_region_area(self.profile.points, self.profile.tensions, **self._args())

    def mesh(self):
        """The partial revolve, a `revsub.kernel.partial.PartialMesh`."""
        from .kernel.partial import arc_ring, partial_revolve

        M, k = self.arc_segments
        ring = arc_ring(self.angle, M, k)
        pos = None if self.limit else arc_ring(self.angle, M, k, limit=False)
        return partial_revolve(self.whole.mesh(), ring, solid=self.kind == "solid",
                               pos_ring=pos)


# -- walls (the revolve option shell, contract 7.2) --------------------------------------------


@record
class ShellMesh:
    """A hollow solid: the outer surface and the cavity's, turned inside out. vertices (N, 3)
    and normals (N, 3) float64 (outward from the material: the cavity's point into it),
    ``profile`` (T, 2) and ``ring`` (R, 2) the outer surface's."""

    vertices: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    profile: np.ndarray
    ring: np.ndarray

    def triangulate(self) -> np.ndarray:
        return self.triangles


@record
class ShellShape(Shape):
    """A ``solid`` with a wall of thickness ``shell`` (contract 7.2), built on the whole
    revolve's exact profile samples and normals (`Shape.mesh`, whatever its profile items) by
    `revsub.kernel.shell.shell_profile` and revolved on the same ring, so every offset vertex
    lies on the exact offset surface. Open profile: one closed wall (genus 1, or 0 when one end
    is on the axis) with flat or round rims; axis or closed profile: a hollow solid, the outer
    surface and a cavity offset inward by T (two shells: genus −1 or 1 by Euler, one body)."""

    shell: float = 0.0
    rim: str = "flat"

    @property
    def genus(self) -> int | None:
        if self.profile.kind == "open":
            return 1 if self._items[0][2] else 0  # a closed wall profile revolves into a ring
        return -1 if self.profile.kind == "axis" else 1  # two spheres; two tori (χ = 0)

    @cached_property
    def whole(self) -> Shape:
        """The revolve whose surface the wall is made from (the outer surface)."""
        return Shape(*(getattr(self, f) for f in ("name", "kind", "profile", "segments",
                                                   "levels", "poles", "ends", "limit", "spec",
                                                   "tolerance")))

    @cached_property
    def _base(self):
        """(profile samples (T, 2), their unit outward normals (T, 2), ring count R): in levels
        mode from a 4-copy revolve (the profile direction does not depend on the copies), with a
        tolerance from the whole revolve's sampling."""
        if self.tolerance is None:
            return (*self.whole.profile_frame(self.levels), self.segments * 2**self.levels)
        m = self.whole.mesh()
        return m.profile, m.profile_normals, m.ring.shape[0]

    @cached_property
    def _profile_corners(self) -> list:
        """The profile's sharp corners and their sides (`_profile_corners`), found once for
        every sampling of it."""
        return _profile_corners(self.profile)

    @cached_property
    def _corner_sides(self) -> tuple[np.ndarray, np.ndarray]:
        return _corner_sides(self._base[0], self.profile, self._profile_corners)

    @cached_property
    def corners(self) -> np.ndarray:
        """(T,) bool: the profile samples that are sharp corners (the limit passes through a
        run of three or more equal control points there, or a chain's join where its sides are
        not tangent), the ends of an open profile not."""
        return self._corner_sides[0]

    @cached_property
    def rims(self) -> list:
        """An open profile's round rims (`revsub.kernel.shell.rim_ends`): (surface end, offset
        end, bulge), each (2,) float64 in (x, z), for each end off the axis; [] otherwise."""
        if self.profile.kind != "open" or self.rim != "round":
            return []
        from .kernel.shell import rim_ends

        samples, normals, _ = self._base
        return rim_ends(samples, normals, self.shell)

    @cached_property
    def _items(self):
        from .kernel.shell import shell_profile

        samples, normals, R = self._base
        return shell_profile(samples, normals, self.corners, self.shell, kind=self.profile.kind,
                             rim=self.rim, arc_step=2 * np.pi / R, sides=self._corner_sides[1])

    @cached_property
    def size(self) -> tuple[int, int]:
        """(vertices, triangles) from the wall's profile samples (1-D work) and the ring
        count: equal to the built mesh's."""
        R = self._base[2]
        v = t = 0
        if self.profile.kind != "open":
            v, t = self.whole.size
        for pts, _, closed, first, last in self._items:
            n = pts.shape[0]
            if closed:
                v, t = v + R * n, t + 2 * R * n
            else:
                nb = n - int(first) - int(last)
                v += R * nb + int(first) + int(last)
                t += 2 * R * (nb - 1) + R * (int(first) + int(last))
        return v, t

    @cached_property
    def limit_measures(self) -> tuple[float | None, float]:
        """(volume, area) of the exact wall: the revolves of its exact profile samples (offset
        limit points, corner arcs and rims inscribed) at two fine levels L and L + 1, the arcs'
        steps halved with the level, extrapolated as (4·M_{L+1} − M_L)/3 (the offset curve has
        no closed form here: this is the two-level Richardson extrapolation that
        `revsub.kernel.profile.limit_measures` no longer uses, accurate to about 1e-9 on the
        walls of tests/test_shell.py, less on profiles of many sharp turns); a hollow solid's
        outer surface by `revsub.kernel.profile.limit_measures`."""
        from .kernel.profile import polygon_measures
        from .kernel.shell import shell_profile
        from .kernel.tension import MAX_OUTPUT_POINTS

        n = self.profile.points.shape[0]
        level = 8
        while level > 3 and n * 2 ** (level + 1) > 1 << 16:
            level -= 1
        # the finer profile within the kernel's limit (its polygon up to 2n points, an axis
        # profile mirrored)
        while level > 0 and 2 * n * 2 ** (level + 1) > MAX_OUTPUT_POINTS:
            level -= 1
        out = []
        for k in (level, level + 1):
            samples, normals = self.whole.profile_frame(k)
            corners, sides = _corner_sides(samples, self.profile, self._profile_corners)
            items = shell_profile(samples, normals, corners, self.shell,
                                  kind=self.profile.kind, rim=self.rim,
                                  arc_step=2 * np.pi / (4 * 2**k), sides=sides)
            pts, _, closed, _, _ = items[0]
            out.append(polygon_measures(pts, closed=closed))
        (v0, a0), (v1, a1) = out
        volume, area = (4.0 * v1 - v0) / 3.0, (4.0 * a1 - a0) / 3.0
        if self.profile.kind == "open":
            return volume, area
        outer_v, outer_a = self.whole.limit_measures
        return outer_v - volume, outer_a + area

    def mesh(self):
        """The wall: a `revsub.kernel.RevolvedMesh` (an open profile's closed wall) or a
        `ShellMesh` (a hollow solid)."""
        from .kernel.revolve import SampleLayout, tensor_mesh

        outer = self.whole.mesh()
        ring = outer.ring
        meshes = []
        for pts, tan, closed, first, last in self._items:
            layout = SampleLayout(pts.shape[0], (), closed, first, last)
            meshes.append(tensor_mesh(pts, tan, ring, ring, layout))
        if self.profile.kind == "open":
            return meshes[0]
        inner = meshes[0]
        n = outer.vertices.shape[0]
        tris = np.concatenate([outer.triangulate(), inner.triangulate()[:, ::-1] + n])
        return ShellMesh(np.concatenate([outer.vertices, inner.vertices]),
                         np.concatenate([outer.normals, -inner.normals]), tris,
                         outer.profile, ring)


def _unit_or_nan(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else np.full(2, np.nan)


def _run_sides(pts: np.ndarray, i: int, closed: bool):
    """The unit directions (2,) along the control polygon ``pts`` (n, 2) into and out of the
    run of equal points through index i: the limit of a free stretch leaves a sharp corner
    (three or more equal points) along its polygon's edge (`revsub.kernel.chain`), exactly.
    NaN where the polygon has no other point on that side."""
    n = pts.shape[0]
    c = pts[i]
    out = []
    for step in (-1, 1):
        j, other = i, None
        for _ in range(n - 1):
            j += step
            if not closed and not 0 <= j < n:
                break
            if np.any(pts[j % n] != c):
                other = pts[j % n]
                break
        d = np.full(2, np.nan) if other is None else _unit_or_nan(
            c - other if step < 0 else other - c)
        out.append(d)
    return out[0], out[1]


def _piece_end_tangents(pc) -> tuple[np.ndarray, np.ndarray]:
    """The exact unit tangents (2,) of a chain piece's limit at its start and at its end,
    along the piece: an arc's from its circle, a free piece's along its first and last
    polygon edges (its ends are sharp)."""
    if pc.arc is not None:
        _, _, _, a0, a1 = pc.arc
        sgn = 1.0 if a1 > a0 else -1.0
        return (sgn * np.array([-math.sin(a0), math.cos(a0)]),
                sgn * np.array([-math.sin(a1), math.cos(a1)]))
    pts = np.asarray(pc.points, dtype=np.float64)
    return _run_sides(pts, 0, False)[1], _run_sides(pts, pts.shape[0] - 1, False)[0]


#: the largest angle (radians) between a join's two sides that is no corner: leaving it out
#: of the corners moves its offset point by at most |T| times this, within 1e-12 of the size
TANGENT_JOIN = 1e-12


def _profile_corners(profile: ProfileCurve) -> list:
    """The candidate sharp corners of ``profile``: [(point (2,), incoming (2,), outgoing (2,))]
    float64, the unit tangents of its two sides along the profile's order (NaN where a side
    has no other point): the points of runs of three or more equal control points (the limit
    passes through them) and a chain's joins, tangent ones included (`_corner_sides` leaves
    those out)."""
    found = []
    closed = profile.kind == "closed"
    if profile.pieces is not None:  # a chain: its joins and its pieces' own corners
        pieces = profile.pieces
        ends = [_piece_end_tangents(pc) for pc in pieces]
        for i, pc in enumerate(pieces):
            if i or closed:  # the join of the previous piece's end with this one's start
                start = (pc.ends[0] if pc.ends is not None else
                         np.asarray(pc.points, dtype=np.float64)[0] if pc.arc is None else
                         (pc.arc[0] + pc.arc[2] * math.cos(pc.arc[3]),
                          pc.arc[1] + pc.arc[2] * math.sin(pc.arc[3])))
                found.append((np.asarray(start, dtype=np.float64), ends[i - 1][1], ends[i][0]))
            if pc.arc is None:
                found += _run_corners(np.asarray(pc.points, dtype=np.float64), False)
    else:
        found = _run_corners(profile.points, closed)
    return found


def _corner_sides(samples: np.ndarray, profile: ProfileCurve, found: list | None = None):
    """Which profile samples (T, 2) are the sharp corners of ``profile`` and the exact unit
    tangents of their two sides: (corners (T,) bool, sides (T, 2, 2) float64, (incoming,
    outgoing) along the profile's order, NaN away from the corners). The corners are the
    points of runs of three or more equal control points (the limit passes through them) and
    a chain's joins, less the joins (and runs) whose two sides are tangent (a fillet's tangent
    points: the offset of the one normal there is the offset of both sides); an open
    profile's ends are none. ``found``: `_profile_corners` of the profile, if known.

    A corner's samples are those within 1e-12 of the size of it, looked for among the samples
    whose x, or whose z, is within twice that of its own, whichever are fewer (both sorted
    once): a profile of thousands of sharp points is no scan of every sample per corner, nor
    of every sample on a line through it (a zigzag's corners share two values of x)."""
    if found is None:
        found = _profile_corners(profile)
    T = samples.shape[0]
    out = np.zeros(T, dtype=bool)
    sides = np.full((T, 2, 2), np.nan)
    if found:
        c = np.array([f[0] for f in found], dtype=np.float64).reshape(-1, 2)
        t_in = np.array([f[1] for f in found], dtype=np.float64).reshape(-1, 2)
        t_out = np.array([f[2] for f in found], dtype=np.float64).reshape(-1, 2)
        finite = np.all(np.isfinite(t_in), axis=1) & np.all(np.isfinite(t_out), axis=1)
        with np.errstate(invalid="ignore"):
            cross = t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0]
            tangent = finite & (np.abs(cross) <= TANGENT_JOIN) & (
                np.sum(t_in * t_out, axis=1) > 0)
        keep = np.flatnonzero(~tangent)
        c, t_in, t_out = c[keep], t_in[keep], t_out[keep]
        size = _size(samples)
        tol = 1e-12 * size
        windows = []  # per axis: (order, first, count) of each corner's window
        for axis in (0, 1):
            order = np.argsort(samples[:, axis], kind="stable")
            vs = samples[order, axis]
            lo = np.searchsorted(vs, c[:, axis] - 2 * tol, "left")
            hi = np.searchsorted(vs, c[:, axis] + 2 * tol, "right")
            windows.append((order, lo, np.maximum(hi - lo, 0)))
        by_z = windows[1][2] < windows[0][2]
        cid, idx = [], []
        for axis, mine in ((0, ~by_z), (1, by_z)):
            order, lo, cnt = windows[axis]
            k = np.flatnonzero(mine)
            n = cnt[k]
            rep = np.repeat(k, n)
            pos = np.repeat(lo[k] - (np.cumsum(n) - n), n) + np.arange(int(n.sum()))
            cid.append(rep)
            idx.append(order[pos])
        cid, idx = np.concatenate(cid), np.concatenate(idx)
        hit = np.linalg.norm(samples[idx] - c[cid], axis=1) <= tol
        cid, idx = cid[hit], idx[hit]
        # a sample near two corners takes the later corner's sides, as one pass in order would
        last = np.lexsort((np.arange(cid.size), cid))  # by corner, then as found
        cid, idx = cid[last], idx[last]
        _, first_rev = np.unique(idx[::-1], return_index=True)
        pick = cid.size - 1 - first_rev
        out[idx[pick]] = True
        sides[idx[pick], 0], sides[idx[pick], 1] = t_in[cid[pick]], t_out[cid[pick]]
    if profile.kind == "open":
        out[0] = out[-1] = False
    return out, sides


def _run_corners(pts: np.ndarray, closed: bool) -> list:
    """The sharp corners of a control polygon (n, 2), the middle points of its runs of three
    or more equal points (not wrapping round), with their sides: the unit directions along
    the polygon into and out of the run (as `_run_sides` walks them, round the loop when
    closed; NaN where there is no other point). Open: a run at an end is that end (a chain
    piece's join, an open profile's end), no corner."""
    n = pts.shape[0]
    same = np.all(pts[1:] == pts[:-1], axis=1)
    middles = np.flatnonzero(same[:-1] & same[1:]) + 1  # i with same[i - 1] and same[i]
    differ = np.flatnonzero(~same)
    if not closed:  # not in a run that reaches an end (same[:i] or same[i:] all equal)
        if not differ.size:
            return []
        middles = middles[(middles > differ[0]) & (middles <= differ[-1])]
    if not middles.size:
        return []
    if not differ.size:  # one run (closed): no other point on either side
        return [(pts[i], np.full(2, np.nan), np.full(2, np.nan)) for i in middles.tolist()]
    starts = np.r_[0, differ + 1]  # the maximal runs of equal consecutive points
    ends = np.r_[differ, n - 1]
    run = np.searchsorted(starts, middles, "right") - 1
    before, after = starts[run] - 1, ends[run] + 1
    if closed:  # round the loop: past the end of the polygon, through a run that wraps
        wraps = np.all(pts[-1] == pts[0])  # the last run and the first are one
        before = np.where(before >= 0, before, (starts[-1] - 1) if wraps else n - 1)
        after = np.where(after <= n - 1, after, (ends[0] + 1) if wraps else 0)
    out = []
    for i, b, a in zip(middles.tolist(), before.tolist(), after.tolist(), strict=True):
        c = pts[i]
        t_in = np.full(2, np.nan) if b < 0 else _unit_or_nan(c - pts[b])
        t_out = np.full(2, np.nan) if a > n - 1 else _unit_or_nan(pts[a] - c)
        out.append((c, t_in, t_out))
    return out


def _shell_ok(shape: ShellShape, d: Diagnostics) -> bool:
    """The wall can be made: T below every radius of curvature on the offset side (of the
    profile, and around the axis), checked on dense exact limit samples; its profile does not
    cross itself (nor the cavity the outer surface). A problem is reported at the thickness,
    naming where."""
    from .kernel.profile import limit_profile
    from .kernel.shell import ShellError, curvature_problem

    prof = shape.profile
    span = shape.spec.spans.get("shell", shape.spec.span)
    n = prof.points.shape[0]
    level = max(shape.levels, 6)
    while level > 0 and n * 2**level > LIMIT_CHECK_SAMPLES:
        level -= 1
    if prof.pieces is not None:  # a chain: its exact samples, joins as corners
        from .kernel.chain import chain_samples

        dense, _, corners = chain_samples(prof.pieces, level, closed=prof.kind == "closed")
    else:
        dense, _, corners = limit_profile(prof.points, prof.tensions, kind=prof.kind,
                                          poles=shape.poles, ends=shape.ends, levels=level)
    mask = np.zeros(dense.shape[0], dtype=bool)
    mask[list(corners)] = True
    T = shape.shell
    if prof.kind == "open":
        if dense[-1, 0] == 0.0 and dense[0, 0] != 0.0:
            dense, mask = dense[::-1], mask[::-1]
        signed = T
    else:  # inward: the left of travel when the profile (closed along the axis) runs
        # counter-clockwise, its inside on the left
        x, z = dense[:, 0], dense[:, 1]
        area = float(np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1)))
        signed = T if area > 0 else -T
    problem = curvature_problem(dense, mask, signed, kind=prof.kind)
    if problem is not None:
        where, radius, what = problem
        near = _point_near(prof, where) if prof.spec.points else None
        at = (f" (the profile near line {near.span.line}, column {near.span.column})"
              if near is not None else "")
        kind = ("the radius of curvature of the profile" if what == "profile" else
                "the distance to the axis along the offset (the radius of curvature around "
                "the axis)")
        d.add(span, f"shell {_fmt(T)} is too thick: {kind} on the offset side is "
                    f"{_fmt(radius)} at ({_fmt(where[0])}, {_fmt(where[1])}){at}, and the "
                    "wall would fold there: use a thickness below it", shape.spec.causes)
        return False
    try:
        items = shape._items
    except ShellError as exc:
        at = "" if exc.where is None else \
            f" at the profile point ({_fmt(exc.where[0])}, {_fmt(exc.where[1])})"
        d.add(span, f"shell {_fmt(T)}: {exc}{at}", shape.spec.causes)
        return False
    for pts, _, _closed, _first, _last in items:
        crossing = _first_crossing(pts, True)  # an axis wall is closed along the axis
        if crossing is not None:
            where = _crossing_point(pts, *crossing)
            d.add(span, f"shell {_fmt(T)}: the wall crosses itself near "
                        f"({_fmt(where[0])}, {_fmt(where[1])}): use a thinner wall",
                  shape.spec.causes)
            return False
    return True


# -- shapes from shapes (contract 7.3) ---------------------------------------------------------


@record
class Leaf:
    """A revolved shape under one affine map: ``matrix`` (4, 4) float64 acting on column
    vectors (x, y, z, 1); ``span`` where the shape is named."""

    shape: Shape
    matrix: np.ndarray
    span: Span


@record
class Boolean:
    """``op`` ("union" | "difference" | "intersection") of ``parts`` (nodes: Leaf or Boolean),
    left to right: a − b − c is (a − b) − c. ``span``: the operator (or the ``around``);
    ``texts``: each part as the model writes it, for messages."""

    op: str
    parts: tuple
    span: Span
    texts: tuple[str, ...]


_OPS = {"+": "union", "-": "difference", "&": "intersection"}
#: the triangles a boolean's output is budgeted at, per input triangle. manifold3d keeps the
#: triangles away from the intersection curves and retriangulates those the curves cross, so the
#: output is the inputs' triangles plus about one per crossing (a curve crossing k edges adds
#: O(k)); that is not bounded by the inputs' sum, and twice it holds the cases measured (see
#: docs/language.md): the budget is checked on this estimate before any geometry and the actual
#: result is checked against the budget again once built.
BOOLEAN_GROWTH = 2


def _rotation(axis: int, degrees: float) -> np.ndarray:
    c, s = cos_deg(degrees), sin_deg(degrees)  # exact at multiples of 90° (and 30°, 45°)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def placement_matrix(kind: str, values: tuple[float, ...]) -> np.ndarray:
    """The (4, 4) float64 affine map of ``move``, ``rotate`` (about x, then y, then z, as
    OpenSCAD: Rz·Ry·Rx), ``scale`` or ``mirror`` (I − 2 n nᵀ / |n|²)."""
    m = np.eye(4)
    if kind == "move":
        m[:3, 3] = values
    elif kind == "rotate":
        m = _rotation(2, values[2]) @ _rotation(1, values[1]) @ _rotation(0, values[0])
    elif kind == "scale":
        f = values * 3 if len(values) == 1 else values
        m[0, 0], m[1, 1], m[2, 2] = f
    elif kind == "mirror":
        n = np.asarray(values, dtype=np.float64)
        m[:3, :3] -= 2.0 * np.outer(n, n) / float(n @ n)
    else:
        raise ValueError(kind)
    return m


@record
class Composite:
    """``solid NAME = EXPRESSION`` (or a placed ``surface``): shapes defined before it,
    placed and combined. Its `tree` has every placement pushed down to the revolved shapes
    (booleans commute with affine maps, and ``around N`` is the union of N turned copies), so
    every revolved vertex is mapped once, in float64, from its exact limit position."""

    name: str
    kind: Literal["solid", "surface"]
    spec: CompositeSpec
    shapes: dict  # the shapes before it, by name (Shape or Composite)
    source: Source
    tolerance = None
    genus = None  # whatever manifold3d reports of the result (contract 7.7)

    def _repr_html_(self) -> str:
        """The shape in a notebook, as `Shape._repr_html_` shows one: its booleans built by
        manifold3d (`revsub.view.notebook.shape_shown`; imported here only)."""
        from .view.notebook import shape_shown

        return shape_shown(self)._repr_html_()

    @cached_property
    def counts(self) -> tuple[int, int, int, int]:
        """(leaf copies, booleans, vertices, triangles) of every placed revolved shape, from
        topology alone, without building the tree (nested ``around``s multiply)."""
        return _count(self.spec.expr, self.shapes)

    @cached_property
    def size(self) -> tuple[int, int]:
        """(vertices, triangles) budgeted for the result, from its inputs alone: the revolved
        shapes' counts (every copy counted), times BOOLEAN_GROWTH when there is a boolean."""
        _, booleans, v, t = self.counts
        grow = BOOLEAN_GROWTH if booleans else 1
        return v * grow, t * grow

    @cached_property
    def step_points(self) -> int:
        """Profile control points of the distinct revolved shapes (each B-rep is fitted once
        and its copies placed)."""
        return sum(s.profile.points.shape[0] for s in self.revolved.values())

    @cached_property
    def revolved(self) -> dict:
        """The distinct revolved shapes it is made of, by name."""
        return {leaf.shape.name: leaf.shape for leaf in self.leaves}

    @cached_property
    def leaves(self) -> list[Leaf]:
        out, stack = [], [self.tree]
        while stack:
            n = stack.pop()
            if isinstance(n, Leaf):
                out.append(n)
            else:
                stack.extend(reversed(n.parts))
        return out

    @cached_property
    def tree(self):
        """Leaf | Boolean: the expression with placements pushed down to the leaves."""
        return _tree(self.spec.expr, np.eye(4), self.shapes, self.source)


def _count(e, shapes) -> tuple[int, int, int, int]:
    if isinstance(e, RefSpec):
        s = shapes[e.name]
        if isinstance(s, Composite):
            return s.counts
        return (1, 0, *s.size)
    if isinstance(e, PlacedSpec):
        copies, booleans, v, t = _count(e.operand, shapes)
        for p in e.placements:
            if p.kind == "around":
                n = int(p.values[0])
                copies, booleans, v, t = copies * n, booleans * n + (n > 1), v * n, t * n
        return copies, booleans, v, t
    parts = [_count(e.first, shapes), *(_count(x, shapes) for _, _, x in e.rest)]
    return (sum(p[0] for p in parts), sum(p[1] for p in parts) + len(e.rest),
            sum(p[2] for p in parts), sum(p[3] for p in parts))


def post_order(node, leaf, boolean):
    """Fold a tree of Leaf and Boolean nodes bottom-up without recursion (an expression may
    chain thousands of operators): ``leaf(Leaf)`` and ``boolean(Boolean, results of its
    parts)``."""
    done: dict[int, object] = {}
    stack = [(node, False)]
    while stack:
        n, ready = stack.pop()
        if isinstance(n, Leaf):
            done[id(n)] = leaf(n)
        elif ready:
            done[id(n)] = boolean(n, [done[id(p)] for p in n.parts])
        elif id(n) not in done:
            stack.append((n, True))
            stack.extend((p, False) for p in reversed(n.parts))
    return done[id(node)]


def _moved(node, m: np.ndarray):
    return post_order(node, lambda leaf: Leaf(leaf.shape, m @ leaf.matrix, leaf.span),
                      lambda b, parts: Boolean(b.op, tuple(parts), b.span, b.texts))


def _text(source: Source, span: Span) -> str:
    if span.line != span.end_line:
        return "the expression on line " + str(span.line)
    return source.lines[span.line - 1][span.column - 1 : span.end_column - 1]


def _tree(e, m: np.ndarray, shapes, source: Source):
    if isinstance(e, RefSpec):
        s = shapes[e.name]
        if isinstance(s, Composite):
            return _moved(s.tree, m)
        return Leaf(s, m.copy(), e.span)
    if isinstance(e, PlacedSpec):
        return _placed(e.operand, e.placements, m, shapes, source)
    acc = _tree(e.first, m, shapes, source)
    acc_span = e.first.span
    chained = False  # acc is this chain's own boolean: a run of one operator stays one node
    for op, sp, x in e.rest:
        part = _tree(x, m, shapes, source)
        if chained and acc.op == _OPS[op]:  # a - b - c = a - (b + c): one n-ary boolean
            acc = Boolean(acc.op, (*acc.parts, part), acc.span, (*acc.texts,
                                                                 _text(source, x.span)))
        else:
            texts = (_text(source, acc_span), _text(source, x.span))
            acc = Boolean(_OPS[op], (acc, part), sp, texts)
        chained = True
        acc_span = acc_span.join(x.span)
    return acc


def _placed(operand, placements, m: np.ndarray, shapes, source: Source):
    """``operand p1 … pn`` under ``m``, left to right (p1 first, ``m`` last), in one pass: the
    maps between two ``around``s are multiplied into one."""
    tree = _tree(operand, np.eye(4), shapes, source)
    what = _text(source, operand.span)
    acc = np.eye(4)
    for p in placements:
        if p.kind != "around":
            acc = placement_matrix(p.kind, p.values) @ acc
            continue
        n = int(p.values[0])
        tree = _moved(tree, acc)
        acc = np.eye(4)
        if n > 1:
            copies = tuple(_moved(tree, _rotation(2, 360.0 * k / n)) for k in range(n))
            tree = Boolean("union", copies, p.span,
                           tuple(f"{what} (copy {k + 1})" for k in range(n)))
    return _moved(tree, m @ acc)


def _composite(spec: CompositeSpec, shapes: dict, source: Source) -> Composite | None:
    """A Composite when every shape it names was built (the others' problems are reported)."""
    stack = [spec.expr]
    while stack:
        e = stack.pop()
        if isinstance(e, RefSpec):
            if e.name not in shapes:
                return None
        elif isinstance(e, PlacedSpec):
            stack.append(e.operand)
        elif isinstance(e, CombineSpec):
            stack.append(e.first)
            stack.extend(x for _, _, x in e.rest)
    return Composite(spec.name, spec.kind, spec, dict(shapes), source)
