"""From the AST to a `Description`: named checking passes, then evaluation.

Each pass appends to one list of diagnostics and the compiler raises them together, in source
order, so a user sees every problem of a file at once. Passes:

- ``check_names``: reserved words, duplicate definitions, unknown names (with a "did you mean"),
  use before definition, a name of the wrong kind (a profile where a number is needed …);
- ``check_units``: at most one ``units``, before any geometry, one of mm cm m in;
- ``check_items``: repeated point modifiers, a ``circle`` that is not alone in its profile;
- ``check_options``: repeated or misspelt revolve options and values;
- evaluation: params (with ``-D`` overrides), lets, every item and option, with the value
  checks (finite numbers, tension ≥ −1, whole numbers and their ranges).

Every value remembers the overridden params it depends on (``causes``), so that a diagnostic
about it names the ``-D`` that caused it. Export paths are checked by revsub.model, which owns
the rules about files. The result is plain Python data (no numpy): revsub.model turns it into
geometry.
"""

from __future__ import annotations

import math
import re
from array import array
from typing import Literal

from . import ast
from .evaluate import EvalError, evaluate
from .fastparse import paused_gc
from .parser import parse
from .records import field, record
from .source import Diagnostic, Diagnostics, RsubError, Source, Span, closest, suggest
from .vocabulary import (
    FUNCTIONS,
    KEYWORDS,
    MAX_AROUND,
    MAX_CIRCLE_POINTS,
    MAX_LEVELS,
    MAX_SEGMENTS,
    OPTION_WORDS,
    RIMS,
    UNITS,
)

ShapeKind = Literal["solid", "surface"]
Poles = Literal["pi", "interpolate"]
Ends = Literal["interpolate", "extend"]


@record
class PointSpec:
    x: float
    z: float
    sharp: bool
    tension: float  # of the segment from this point to the next
    span: Span
    tension_span: Span | None = None  # where that tension was written (None: the default 1)
    explicit: bool = False  # the tension was written after this point (not a default)
    coords_span: Span | None = None  # "(X, Z)"
    causes: frozenset = frozenset()  # overridden params its coordinates depend on
    round: float | None = None  # version 2: the radius of the fillet at this corner
    round_span: Span | None = None
    through: bool = False  # version 2: the limit passes through it (not a control point)
    round_causes: frozenset = frozenset()  # the overridden params the radius depends on


@record
class ArcSpec:
    """An ``arc`` item: centre, radius, start and end angles (degrees), its polygon segments,
    and the tension of the segment that leaves its end (the default in effect)."""

    cx: float
    cz: float
    radius: float
    start: float
    end: float
    points: int
    span: Span
    tension: float = 1.0
    causes: frozenset = frozenset()


@record
class SvgSpec:
    """An ``svg`` item: the file as written, the path id, scale, move, tolerance (None: the
    default, 1e-3 of the path's size), and the tension of the segments it makes."""

    file: str
    file_span: Span
    path_id: str | None
    id_span: Span | None
    scale: float
    move: tuple[float, float]
    tolerance: float | None
    span: Span
    tension: float = 1.0
    causes: frozenset = frozenset()


@record
class CircleSpec:
    cx: float
    cz: float
    radius: float
    points: int
    span: Span
    causes: frozenset = frozenset()


@record
class ProfileSpec:
    name: str
    closed: bool
    points: tuple[PointSpec, ...]
    circle: CircleSpec | None
    span: Span
    name_span: Span
    complete: bool = True  # False: some value failed (reported); points keep the ones that did
    coords_complete: bool = True  # every point's coordinates evaluated (the kind is known)
    #: every item in order (PointSpec, ArcSpec, SvgSpec), through points as PointSpec
    parts: tuple = ()

    @property
    def chain(self) -> bool:
        """The profile has arcs, rounded corners or SVG items (version 2): it is built as a
        chain of pieces, not as one control polygon."""
        # a run's points are plain control points: never rounded
        return any(not isinstance(p, PointSpec | PointSpecRun) or
                   (type(p) is PointSpec and p.round is not None) for p in ast.chunks(self.parts))

    @property
    def through(self) -> bool:
        return any(isinstance(p, PointSpec) and p.through for p in ast.chunks(self.parts))


class PointSpecRun(ast.Run):
    """The PointSpecs of the points of an `ast.PointRun` (literal coordinates, no modifiers),
    each with the default ``tension`` in effect there (written at ``tension_span``, None: the
    default 1). Its items are the PointSpecs `_profile` makes for those points one by one."""

    __slots__ = ("run", "tension", "tension_span")

    def __init__(self, run: ast.PointRun, tension: float, tension_span: Span | None):
        self.run, self.tension, self.tension_span = run, tension, tension_span

    def __len__(self) -> int:
        return len(self.run)

    def item(self, i: int) -> PointSpec:
        p = self.run.item(i)
        return PointSpec(self.run.x[i], self.run.z[i], False, self.tension, p.span,
                         self.tension_span, False, p.coords_span, _NONE, None, None, False,
                         _NONE)

    def __repr__(self):
        return f"PointSpecRun({self.run!r}, tension {self.tension!r})"


def point_columns(points: tuple) -> tuple[array, array, array, bytes, bytes]:
    """The columns of a profile's points (a ProfileSpec's ``points``): x, z and tension as
    ``array('d')`` (float64, n), sharp and through as ``bytes`` (n, 0 or 1); a run's read
    whole, without making its PointSpecs (revsub.model takes them as numpy arrays)."""
    x, z, t = array("d"), array("d"), array("d")
    sharp, through = bytearray(), bytearray()
    for c in ast.chunks(points):
        if type(c) is PointSpecRun:
            n = len(c)
            x.extend(c.run.x)
            z.extend(c.run.z)
            t.extend(array("d", (c.tension,)) * n)
            sharp.extend(bytes(n))
            through.extend(bytes(n))
        else:
            x.append(c.x)
            z.append(c.z)
            t.append(c.tension)
            sharp.append(c.sharp)
            through.append(c.through)
    return x, z, t, bytes(sharp), bytes(through)


@record
class ShapeSpec:
    kind: ShapeKind
    name: str
    profile: str
    segments: int
    levels: int
    poles: Poles
    ends: Ends
    limit: bool
    span: Span
    spans: dict = field(default_factory=dict, compare=False)  # option name → value span
    causes: frozenset = frozenset()  # overridden params its options depend on
    tolerance: float | None = None  # instead of levels: the mesh's distance from the surface
    angle: float | None = None  # a partial revolve through this many degrees (contract 7.2)
    shell: float | None = None  # a wall of this thickness (contract 7.2)
    rim: str = "flat"  # the wall's free ends: "flat" or "round"


@record
class ExportSpec:
    """An ``export`` statement: the shape's name and the path as written."""

    shape: str
    path: str
    path_span: Span
    span: Span
    #: ``export (A, B, ...)``: every shape of the file, in order (``shape`` is the first);
    #: empty for ``export NAME``
    group: tuple[str, ...] = ()

    @property
    def shapes(self) -> tuple[str, ...]:
        return self.group or (self.shape,)


@record
class Declared:
    """A ``solid`` or ``surface`` statement, whatever became of its values."""

    kind: ShapeKind
    name: str
    span: Span


@record
class ParamInfo:
    """A ``param``'s declaration for the schema and the viewer (contract 7.4): its default
    value (its expression's value, before its own override; None if that failed), its range
    and step (None: not given or failed), its description and group (the last ``group``
    before it; None before any)."""

    name: str
    default: float | None
    lo: float | None
    hi: float | None
    step: float | None
    description: str | None
    group: str | None
    span: Span


@record
class Description:
    """What a `.rsub` file says, evaluated: plain data for revsub.model."""

    source: Source
    units: str
    params: dict[str, float]  # every param's value (after -D overrides), in file order
    values: dict[str, float]  # every param and let after -D overrides
    profiles: dict[str, ProfileSpec]
    shapes: dict[str, ShapeSpec]  # the shapes whose values all evaluated
    exports: tuple[ExportSpec, ...]
    declared: dict[str, Declared] = field(default_factory=dict)  # every shape statement
    param_info: dict[str, ParamInfo] = field(default_factory=dict)  # every param, file order
    #: the shapes made of shapes (contract 7.3) whose values all evaluated
    composites: dict[str, CompositeSpec] = field(default_factory=dict)

    @property
    def files(self) -> tuple[str, ...]:
        """The files besides the model that its items read (``svg``), as the absolute paths
        they name beside the model (revsub.model checks that they stay inside its folder)."""
        import os

        if self.source.path is None:
            return ()
        folder = os.path.dirname(os.path.realpath(self.source.path))
        names = {p.file for prof in self.profiles.values() for p in prof.parts
                 if isinstance(p, SvgSpec)}
        return tuple(sorted(os.path.normpath(os.path.join(folder, n)) for n in names))


def _literal(expr) -> bool:
    """A number, or minus signs before one: an expression without names (the common case of
    point-heavy files, taken without a walk)."""
    return type(expr) is ast.Number or (isinstance(expr, ast.Negate)
                                        and type(expr.operand) is ast.Number)


def _literal_value(expr) -> float | None:
    """The value of a literal (`_literal`) when it is finite (what evaluate gives), else None."""
    if type(expr) is ast.Number:
        v = expr.value
    elif isinstance(expr, ast.Negate) and type(expr.operand) is ast.Number:
        v = -expr.operand.value if expr.count % 2 else expr.operand.value
    else:
        return None
    return v if math.isfinite(v) else None


def _names_in(expr: ast.Expr):
    """Every Name node in an expression (iteratively): an iterable of ast.Name."""
    if _literal(expr):
        return ()
    return _walk_names(expr)


def _walk_names(expr: ast.Expr):
    stack = [expr]
    while stack:
        e = stack.pop()
        if isinstance(e, ast.Name):
            yield e
        elif isinstance(e, ast.Negate):
            stack.append(e.operand)
        elif isinstance(e, ast.Chain):
            stack.append(e.first)
            stack.extend(x for _, x in e.rest)
        elif isinstance(e, ast.Power):
            stack.extend(x for _, x in e.items)
        elif isinstance(e, ast.Call):
            stack.extend(e.args)


def _item_exprs(item):
    if isinstance(item, ast.Point):
        yield item.x
        yield item.z
        for m in item.modifiers:
            if m.expr is not None:
                yield m.expr
    elif isinstance(item, ast.DefaultTension):
        yield item.expr
    elif isinstance(item, ast.Circle):
        yield from (item.cx, item.cz, item.radius, item.points)
    elif isinstance(item, ast.Arc):
        yield from (item.cx, item.cz, item.radius, item.start, item.end)
        if item.points is not None:
            yield item.points
    elif isinstance(item, ast.Through):
        for tp in item.points:
            yield tp.x
            yield tp.z
            if tp.tension is not None:
                yield tp.tension.expr
    elif isinstance(item, ast.Svg):
        for o in item.options:
            yield from o.exprs


def _statement_exprs(st):
    if isinstance(st, ast.Param):
        yield st.expr
        if st.range is not None:
            yield st.range.lo
            yield st.range.hi
        if st.step is not None:
            yield st.step
    elif isinstance(st, ast.ProfileDef):
        for it in st.items:
            yield from _item_exprs(it)
    elif isinstance(st, ast.ShapeDef):
        for o in st.options:
            if o.expr is not None:
                yield o.expr
    elif isinstance(st, ast.ComposeDef):
        for node in _shape_nodes(st.expr):
            if isinstance(node, ast.Placed):
                for pl in node.placements:
                    yield from pl.args


def _shape_nodes(expr):
    """Every node of a shape expression (iteratively)."""
    stack = [expr]
    while stack:
        e = stack.pop()
        yield e
        if isinstance(e, ast.Placed):
            stack.append(e.operand)
        elif isinstance(e, ast.Combine):
            stack.append(e.first)
            stack.extend(x for _, _, x in e.rest)


def _what(st) -> str:
    if isinstance(st, ast.Param):
        return "a param" if st.overridable else "a let"
    if isinstance(st, ast.ProfileDef):
        return "a profile"
    if isinstance(st, ast.Export | ast.ExportMany):
        return "an export"
    return f"a {st.kind}"


# -- passes ------------------------------------------------------------------------------------


def _space(st) -> str:
    """Numbers, profiles and shapes are three namespaces (each used in its own place), so a
    solid may share its profile's name."""
    if isinstance(st, ast.Param):
        return "number"
    return "profile" if isinstance(st, ast.ProfileDef) else "shape"


def check_names(prog: ast.Program, d: Diagnostics) -> None:
    spaces = ("number", "profile", "shape")
    defined: dict[str, dict[str, object]] = {k: {} for k in spaces}
    everything: dict[str, dict[str, object]] = {k: {} for k in spaces}
    for st in prog.statements:
        if isinstance(st, _DEFINITIONS):
            everything[_space(st)].setdefault(st.name, st)

    def other(name, space):
        for k in spaces:
            if k != space and name in everything[k]:
                return everything[k][name]
        return None

    rejected: dict[str, set] = {k: set() for k in spaces}  # names refused where defined

    def use(name, span, space, what):
        if name in defined[space] or name in rejected[space]:
            return  # a refused definition has its error already: none at each use
        later = everything[space].get(name)
        if later is not None:
            d.add(span, f"{what} '{name}' is used before it is defined (line {later.span.line})")
            return
        wrong = other(name, space)
        if wrong is not None:
            d.add(span, f"'{name}' is {_what(wrong)}, not {_A[space]}")
            return
        hint = "" if d.full else suggest(name, defined[space])  # only for what is shown
        d.add(span, f"unknown {what} '{name}'{hint}")

    for st in prog.statements:
        # uses first (a definition cannot refer to itself)
        if isinstance(st, ast.ProfileDef):  # item by item: most are points of numbers
            for it in ast.chunks(st.items):
                if type(it) is ast.PointRun or (type(it) is ast.Point and not it.modifiers
                                                and _literal(it.x) and _literal(it.z)):
                    continue
                for e in _item_exprs(it):
                    for n in _names_in(e):
                        use(n.id, n.span, "number", "name")
        else:
            for e in _statement_exprs(st):
                for n in _names_in(e):
                    use(n.id, n.span, "number", "name")
        if isinstance(st, ast.ShapeDef):
            use(st.profile, st.profile_span, "profile", "profile")
        if isinstance(st, ast.ComposeDef):
            for node in _shape_nodes(st.expr):
                if isinstance(node, ast.ShapeRef):
                    use(node.name, node.span, "shape", "solid or surface")
        exported = ()
        if isinstance(st, ast.Export):
            exported = ((st.name, st.name_span),)
        elif isinstance(st, ast.ExportMany):
            exported = tuple(zip(st.names, st.name_spans, strict=True))
        for name, span in exported:
            # an export may name a shape defined anywhere in the file
            if name not in everything["shape"]:
                wrong = other(name, "shape")
                if wrong is not None:
                    d.add(span, f"'{name}' is {_what(wrong)}, not a solid or surface")
                else:
                    d.add(span, f"unknown solid or surface '{name}'"
                          f"{'' if d.full else suggest(name, everything['shape'])}")
        # then the definition
        if isinstance(st, _DEFINITIONS):
            space = defined[_space(st)]
            if st.name in KEYWORDS or st.name in FUNCTIONS:
                d.add(st.name_span, f"'{st.name}' is a reserved word and cannot be used as a name")
                rejected[_space(st)].add(st.name)
            elif st.name in space:
                first = space[st.name]
                d.add(st.name_span, f"'{st.name}' is already defined (as {_what(first)} on line "
                                    f"{first.span.line})")
            else:
                space[st.name] = st


_DEFINITIONS = (ast.Param, ast.ProfileDef, ast.ShapeDef, ast.ComposeDef)
_A = {"number": "a number", "profile": "a profile", "shape": "a solid or surface"}


def check_units(prog: ast.Program, d: Diagnostics) -> None:
    seen = None
    geometry = None
    for st in prog.statements:
        if isinstance(st, ast.Units):
            if seen is not None:
                d.add(st.span, f"units is given twice (first on line {seen.span.line})")
            elif geometry is not None:
                d.add(
                    st.span,
                    f"units must come before any geometry (line {geometry.span.line} "
                    f"defines {_what(geometry)})",
                )
            if st.unit not in UNITS:
                d.add(
                    st.unit_span,
                    f"unknown unit '{st.unit}': use mm, cm, m or in{suggest(st.unit, UNITS)}",
                )
            seen = seen or st
        elif isinstance(st, ast.ProfileDef | ast.ShapeDef | ast.ComposeDef | ast.Export
                        | ast.ExportMany) and geometry is None:
            geometry = st


def check_items(prog: ast.Program, d: Diagnostics) -> None:
    for st in prog.statements:
        if not isinstance(st, ast.ProfileDef):
            continue
        items = ast.chunks(st.items)  # a run of plain points has nothing to report
        circles = [it for it in items if isinstance(it, ast.Circle)]
        if circles and len(st.items) > 1:
            d.add(circles[0].span, "a circle must be the only item of its profile")
        geometric = ast.Point | ast.Circle | ast.Arc | ast.Through | ast.Svg | ast.PointRun
        if not any(isinstance(it, geometric) for it in items):
            d.add(st.name_span, f"profile '{st.name}' has no points")
        for it in items:
            if isinstance(it, ast.Point):
                seen: dict[str, ast.Modifier] = {}
                for m in it.modifiers:
                    if m.kind in seen:
                        d.add(m.span, f"'{m.kind}' is given twice for this point")
                    seen.setdefault(m.kind, m)
                if "round" in seen and "sharp" in seen:
                    d.add(seen["round"].span, "a rounded corner is not sharp: give either "
                          "'sharp' or 'round'")
            elif isinstance(it, ast.Through) and not it.points:
                d.add(it.span, "a through block needs at least one point")
            elif isinstance(it, ast.Svg):
                opts: dict[str, ast.SvgOption] = {}
                for o in it.options:
                    if o.name in opts:
                        d.add(o.span, f"svg option '{o.name}' is given twice")
                    opts.setdefault(o.name, o)


def check_options(prog: ast.Program, d: Diagnostics) -> None:
    for st in prog.statements:
        if not isinstance(st, ast.ShapeDef):
            continue
        seen: dict[str, ast.Option] = {}
        for o in st.options:
            if o.name in seen:
                d.add(o.span, f"option '{o.name}' is given twice")
            seen.setdefault(o.name, o)
            if o.word is not None and o.name == "shell":
                if o.word not in RIMS:
                    d.add(o.value_span, f"rim must be flat or round (got '{o.word}')"
                                        f"{suggest(o.word, RIMS)}")
            elif o.word is not None:
                allowed = OPTION_WORDS[o.name]
                if o.word not in allowed:
                    d.add(
                        o.value_span,
                        f"{o.name} must be {allowed[0]} or {allowed[1]} (got "
                        f"'{o.word}'){suggest(o.word, allowed)}",
                    )


# -- evaluation --------------------------------------------------------------------------------


_NONE: frozenset = frozenset()


class _Env:
    """Values of the names defined so far, and for each the overridden params it depends on."""

    def __init__(self):
        self.values: dict[str, float] = {}
        self.causes: dict[str, frozenset] = {}

    def __contains__(self, name: str) -> bool:
        return name in self.values

    def causes_of(self, *exprs) -> frozenset:
        out: set = set()
        for e in exprs:
            if e is not None:
                for n in _names_in(e):
                    out |= self.causes.get(n.id, _NONE)
        return frozenset(out) if out else _NONE


def _value(expr: ast.Expr, env: _Env, d: Diagnostics) -> float | None:
    v = _literal_value(expr)  # a literal: evaluate's value without the walk
    if v is not None:
        return v
    for n in _names_in(expr):
        if n.id not in env:
            return None  # unknown or failed: already reported
    try:
        return evaluate(expr, env.values)
    except EvalError as exc:
        d.add(exc.span, exc.message, env.causes_of(expr))
        return None


def _whole(expr, env, d, what: str, lo: int, hi: int) -> int | None:
    v = _value(expr, env, d)
    if v is None:
        return None
    if not float(v).is_integer() or not lo <= v <= hi:
        d.add(expr.span, f"{what} must be a whole number from {lo} to {hi} (got {_fmt(v)})",
              env.causes_of(expr))
        return None
    return int(v)


def _fmt(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e16 else repr(v)


def _tension(expr, env, d, span) -> float | None:
    v = _value(expr, env, d)
    if v is not None and v < -1:
        d.add(span, f"tension must be at least -1 (got {_fmt(v)})", env.causes_of(expr))
        return None
    return v


#: a -D value: the language's number syntax with an optional sign
_NUMBER = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")


def parse_override(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` of a ``-D`` flag: a name and a finite number. Raises ValueError."""
    name, sep, value = text.partition("=")
    name, value = name.strip(), value.strip()
    if not sep or not name:
        raise ValueError(f"-D {text}: expected NAME=VALUE")
    if not _NUMBER.fullmatch(value):
        raise ValueError(f"-D {text}: the value '{value}' is not a number")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"-D {text}: the value must be a finite number")
    return name, v


def _on_grid(v: float, lo: float, step: float) -> bool:
    """Whether ``v`` is ``lo + k * step`` for a whole k, to rounding: a relative 1e-9 of the
    step and of the magnitudes (0.1 + 0.2 is on the grid of 0.1 from 0)."""
    k = round((v - lo) / step)
    slack = 1e-9 * max(step, abs(v), abs(lo))
    return abs(v - (lo + k * step)) <= slack


def _param_limits(st: ast.Param, env: _Env, d: Diagnostics):
    """(lo, hi, step) of a param's range and step (None where not given or where its value
    failed, reported), with the checks of their own values."""
    lo = hi = step = None
    if st.range is not None:
        lo, hi = _value(st.range.lo, env, d), _value(st.range.hi, env, d)
        if lo is not None and hi is not None and lo > hi:
            d.add(st.range.span, f"the range of '{st.name}' runs from {_fmt(lo)} down to "
                                 f"{_fmt(hi)}: write the low end first",
                  env.causes_of(st.range.lo, st.range.hi))
            lo = hi = None
    if st.step is not None:
        step = _value(st.step, env, d)
        if step is not None and not step > 0:
            d.add(st.step_span, f"the step of '{st.name}' must be positive (got {_fmt(step)})",
                  env.causes_of(st.step))
            step = None
    return lo, hi, step


def _check_param_value(st, v, limits, origin, span, causes, d: Diagnostics) -> bool:
    """A param's value against its range and its step grid (from ``origin``: LO, or the
    default for a param without a range): a diagnostic at ``span`` naming the override that
    caused it. Returns whether the value is good."""
    lo, hi, step = limits
    if lo is not None and hi is not None and not lo <= v <= hi:
        d.add(span, f"'{st.name}' must be from {_fmt(lo)} to {_fmt(hi)} (got {_fmt(v)})", causes)
        return False
    if step is not None and origin is not None and not _on_grid(v, origin, step):
        k = math.floor((v - origin) / step)
        # shown to 12 digits: 0.3, not 0.30000000000000004
        below, above = (float(f"{origin + j * step:.12g}") for j in (k, k + 1))
        start = f"from {_fmt(origin)}" if st.range is not None else \
            f"from its default {_fmt(origin)}"
        d.add(span, f"'{st.name}' must be on its grid of step {_fmt(step)} {start} (got "
                    f"{_fmt(v)}; the nearest are {_fmt(below)} and {_fmt(above)})", causes)
        return False
    return True


def override_origins(overrides: dict[str, float]) -> dict[str, str]:
    """How each override is named in messages when the caller has no text of its own:
    ``{"r": "-D r=-5"}``."""
    return {k: f"-D {k}={_fmt(v)}" for k, v in overrides.items()}


def compile_source(
    source: Source,
    overrides: dict[str, float] | None = None,
    *,
    levels: int | None = None,
    diagnostics: Diagnostics | None = None,
) -> Description:
    """Parse, check and evaluate a model. ``overrides``: ``-D`` values for params; ``levels``:
    the ``--levels`` override of every revolve. Raises RsubError with every diagnostic, unless
    ``diagnostics`` is given: then they are added to it (for the model's checks to follow) and
    the Description holds what could be evaluated."""
    with paused_gc():  # a node or two per number of the file, none of them in a cycle
        return _compile(source, overrides, levels, diagnostics)


def _compile(source, overrides, levels, diagnostics) -> Description:
    prog = parse(source)
    overrides = dict(overrides or {})
    d = diagnostics
    if d is None:
        d = Diagnostics(source, override_origins(overrides))
    check_names(prog, d)
    check_units(prog, d)
    check_items(prog, d)
    check_options(prog, d)
    _check_overrides(prog, overrides, source, d.origins)
    units = next((st.unit for st in prog.statements if isinstance(st, ast.Units)), "mm")

    env = _Env()
    params: dict[str, float] = {}
    profiles: dict[str, ProfileSpec] = {}
    shapes: dict[str, ShapeSpec] = {}
    declared: dict[str, Declared] = {}
    info: dict[str, ParamInfo] = {}
    group = None
    composites: dict[str, CompositeSpec] = {}
    exports = []
    for st in prog.statements:
        if isinstance(st, ast.Group):
            group = st.name
        elif isinstance(st, ast.Param):
            v = _value(st.expr, env, d)  # evaluated even when overridden: it must be valid
            causes = env.causes_of(st.expr)
            if st.overridable:
                limits = _param_limits(st, env, d)
                info.setdefault(st.name, ParamInfo(st.name, v, *limits, st.description, group,
                                                   st.span))
                # the default must satisfy its own range and grid; the grid of a param without
                # a range starts at its default
                origin = limits[0] if st.range is not None else v
                limit_causes = env.causes_of(*(st.range.lo, st.range.hi) if st.range else (),
                                             st.step)
                if v is not None and not _check_param_value(st, v, limits, origin, st.expr.span,
                                                            causes | limit_causes, d):
                    v = None
                if st.name in overrides:
                    v, causes = overrides[st.name], frozenset([st.name])
                    if not _check_param_value(st, v, limits, origin, st.name_span,
                                              causes | limit_causes, d):
                        v = None
            if st.overridable and v is not None:
                params.setdefault(st.name, v)
            if v is not None and st.name not in env:
                env.values[st.name] = v
                env.causes[st.name] = causes
        elif isinstance(st, ast.ProfileDef):
            p = _profile(st, env, d)
            if p is not None:
                profiles.setdefault(st.name, p)
        elif isinstance(st, ast.ShapeDef):
            declared.setdefault(st.name, Declared(st.kind, st.name, st.span))
            s = _shape(st, env, d, levels)
            if s is not None:
                shapes.setdefault(st.name, s)
        elif isinstance(st, ast.ComposeDef):
            c = _composite(st, env, d, declared)
            declared.setdefault(st.name, Declared(st.kind, st.name, st.span))
            if c is not None:
                composites.setdefault(st.name, c)
        elif isinstance(st, ast.Export):
            exports.append(ExportSpec(st.name, st.path, st.path_span, st.span))
        elif isinstance(st, ast.ExportMany):
            exports.append(ExportSpec(st.names[0], st.path, st.path_span, st.span, st.names))
    if diagnostics is None:
        d.raise_if_any()
    return Description(
        source, units, params, dict(env.values), profiles, shapes, tuple(exports), declared,
        info,
        composites,
    )


def _flag(name: str, origins) -> str:
    """How the override of ``name`` is named before the '=': ``-D r``, or the origin's own
    words for a value from a parameter set (``-P large r``)."""
    origin = (origins or {}).get(name, "")
    if origin.startswith("-P "):
        return origin.rpartition("=")[0] or origin
    return f"-D {name}"


def _check_overrides(prog, overrides, source, origins=None):
    params = {st.name: st for st in prog.statements if isinstance(st, ast.Param)}
    problems = []  # (message, the span in the file it is about: the let, the param meant)
    for name in overrides:
        st = params.get(name)
        if st is None:
            known = [k for k, v in params.items() if v.overridable]
            meant = closest(name, known)
            problems.append((
                f"{_flag(name, origins)}: '{name}' is not a param of this model"
                f"{suggest(name, known)}", None if meant is None else params[meant].name_span))
        elif not st.overridable:
            problems.append((
                f"{_flag(name, origins)}: '{name}' is a let (a constant); only params can be "
                "overridden", st.name_span))
    if problems:
        raise RsubError([Diagnostic(m, source, span) for m, span in problems])


def _profile(st: ast.ProfileDef, env: _Env, d: Diagnostics) -> ProfileSpec | None:
    default, default_span = 1.0, None
    points: list[PointSpec] = []
    parts: list = []
    circle = None
    ok = coords_ok = True
    runs = False
    for it in _profile_items(st.items):
        if type(it) is ast.PointRun:  # the commonest case: literal points, their values read
            spec = PointSpecRun(it, default, default_span)
            points.append(spec)
            parts.append(spec)
            runs = True
            continue
        if type(it) is ast.Point and not it.modifiers:  # the common case, taken first
            x, z = _literal_value(it.x), _literal_value(it.z)
            if x is not None and z is not None:  # as _point makes it
                spec = PointSpec(x, z, False, default, it.span, default_span, False,
                                 it.coords_span, _NONE, None, None, False, _NONE)
                points.append(spec)
                parts.append(spec)
                continue
        if isinstance(it, ast.DefaultTension):
            v = _tension(it.expr, env, d, it.span)
            if v is None:
                ok = False
            else:
                default, default_span = v, it.span
        elif isinstance(it, ast.Point | ast.Through):
            for pt in it.points if isinstance(it, ast.Through) else (it,):
                spec, good = _point(pt, env, d, default, default_span)
                ok = ok and good
                if spec is None:
                    ok = coords_ok = False
                    continue
                points.append(spec)
                parts.append(spec)
        elif isinstance(it, ast.Arc):
            a = _arc(it, env, d, default)
            if a is None:
                ok = coords_ok = False
            else:
                parts.append(a)
        elif isinstance(it, ast.Svg):
            v = _svg(it, env, d, default)
            if v is None:
                ok = coords_ok = False
            else:
                parts.append(v)
        elif isinstance(it, ast.Circle):
            cx, cz = _value(it.cx, env, d), _value(it.cz, env, d)
            r = _value(it.radius, env, d)
            n = _whole(it.points, env, d, "the number of circle points", 3, MAX_CIRCLE_POINTS)
            causes = env.causes_of(it.cx, it.cz, it.radius, it.points)
            if r is not None and r <= 0:
                d.add(it.radius.span, f"a circle's radius must be positive (got {_fmt(r)})",
                      causes)
                r = None
            if None in (cx, cz, r, n):
                return ProfileSpec(
                    st.name, st.closed, (), None, st.span, st.name_span, False, False
                )
            circle = CircleSpec(cx, cz, r, n, it.span, causes)
    wrap = ast.RunTuple if runs else tuple
    return ProfileSpec(
        st.name, st.closed, wrap(points), circle, st.span, st.name_span, ok, coords_ok,
        wrap(parts),
    )


def _profile_items(items: tuple):
    """A profile's items for `_profile`: its chunks, with a run that holds a number too large
    for float64 (±inf: the only literal values that are not finite) taken point by point, so
    that each is reported as evaluation reports it."""
    for c in ast.chunks(items):
        # a finite sum proves every term finite (a sum that overflows only costs the fast way)
        if type(c) is ast.PointRun and not (math.isfinite(sum(c.x)) and math.isfinite(sum(c.z))):
            yield from c
        else:
            yield c


def _point(it, env: _Env, d: Diagnostics, default: float, default_span):
    """(PointSpec or None if its coordinates failed, whether every value evaluated) of a point
    or of a through point (``ast.ThroughPoint``)."""
    x, z = _value(it.x, env, d), _value(it.z, env, d)
    through = isinstance(it, ast.ThroughPoint)
    if through:
        mods = () if it.tension is None else (it.tension,)
    else:
        mods = it.modifiers
    good = True
    sharp = bool(mods) and any(m.kind == "sharp" for m in mods)
    t, t_span, explicit = default, default_span, False
    rnd = rnd_span = None
    rnd_causes = frozenset()
    for m in mods:  # the first of a repeated modifier (reported by check_items)
        if m.kind == "tension" and not explicit:
            t, t_span, explicit = _tension(m.expr, env, d, m.span), m.span, True
        elif m.kind == "round" and rnd_span is None:
            rnd, rnd_span, rnd_causes = _value(m.expr, env, d), m.span, env.causes_of(m.expr)
            if rnd is not None and rnd <= 0:
                d.add(m.span, f"a round's radius must be positive (got {_fmt(rnd)})",
                      env.causes_of(m.expr))
                rnd = None
            good = good and rnd is not None
    if x is None or z is None:
        return None, False
    if t is None:
        good, t = False, 1.0  # reported; the point still takes part in the checks
    causes = env.causes_of(it.x, it.z)
    return PointSpec(x, z, sharp, t, it.span, t_span, explicit, it.coords_span, causes, rnd,
                     rnd_span, through, rnd_causes), good


#: an arc's default polygon: one segment per this many degrees, at least ARC_MIN_POINTS
ARC_DEGREES_PER_POINT = 30.0
ARC_MIN_POINTS = 2
#: the longest polygon step of an arc (the scheme needs |step| < 180°; 120° keeps c = δ csc δ
#: and the tension cos δ well away from the degenerate half turn)
ARC_MAX_STEP = 120.0


def _arc(it: ast.Arc, env: _Env, d: Diagnostics, tension: float) -> ArcSpec | None:
    cx, cz = _value(it.cx, env, d), _value(it.cz, env, d)
    r = _value(it.radius, env, d)
    a0, a1 = _value(it.start, env, d), _value(it.end, env, d)
    causes = env.causes_of(it.cx, it.cz, it.radius, it.start, it.end, it.points)
    if r is not None and r <= 0:
        d.add(it.radius.span, f"an arc's radius must be positive (got {_fmt(r)})", causes)
        r = None
    sweep = None
    if a0 is not None and a1 is not None:
        sweep = abs(a1 - a0)
        if not 0 < sweep <= 360:
            d.add(it.end.span, "an arc runs from its start angle to a different end angle at "
                  f"most 360 degrees away (from {_fmt(a0)} to {_fmt(a1)} is {_fmt(sweep)})",
                  causes)
            sweep = None
    n = None
    if it.points is not None:
        n = _whole(it.points, env, d, "the number of arc points", 1, MAX_CIRCLE_POINTS)
        if n is not None and sweep is not None and sweep / n > ARC_MAX_STEP:
            least = math.ceil(sweep / ARC_MAX_STEP)
            d.add(it.points.span, f"an arc of {_fmt(sweep)} degrees needs at least {least} "
                  f"points (at most {ARC_MAX_STEP:g} degrees each)", causes)
            n = None
        if n is None:
            return None
    elif sweep is not None:
        n = max(ARC_MIN_POINTS, math.ceil(sweep / ARC_DEGREES_PER_POINT - 1e-9))
    if None in (cx, cz, r, a0, a1, n) or sweep is None:
        return None
    return ArcSpec(cx, cz, r, a0, a1, n, it.span, tension, causes)


def _svg(it: ast.Svg, env: _Env, d: Diagnostics, tension: float) -> SvgSpec | None:
    opts = {o.name: o for o in reversed(it.options)}  # the first of a repeated one (reported)
    causes = env.causes_of(*(e for o in it.options for e in o.exprs))
    good = True
    scale, move, tol = 1.0, (0.0, 0.0), None
    if "scale" in opts:
        scale = _value(opts["scale"].exprs[0], env, d)
        if scale is not None and scale == 0:
            d.add(opts["scale"].value_span, "an svg scale must not be 0", causes)
            scale = None
        good = good and scale is not None
    if "move" in opts:
        mx, mz = (_value(e, env, d) for e in opts["move"].exprs)
        move = (mx, mz)
        good = good and None not in move
    if "tolerance" in opts:
        tol = _value(opts["tolerance"].exprs[0], env, d)
        if tol is not None and tol <= 0:
            d.add(opts["tolerance"].value_span, f"an svg tolerance must be positive (got "
                  f"{_fmt(tol)})", causes)
            tol = None
        good = good and tol is not None
    if not good:
        return None
    pid = opts["path"].text if "path" in opts else None
    id_span = opts["path"].value_span if "path" in opts else None
    return SvgSpec(it.file, it.file_span, pid, id_span, scale, move, tol, it.span, tension,
                   causes)


def _shape(st: ast.ShapeDef, env: _Env, d: Diagnostics, levels_override) -> ShapeSpec | None:
    opts = {o.name: o for o in reversed(st.options)}  # the first of a repeated one (reported)
    # a shell is located at its thickness (its value_span is its rim's word, when written)
    spans = {o.name: o.expr.span if o.name == "shell" else o.value_span for o in st.options}
    segments, levels = 8, 4
    ok = True
    if "segments" in opts:
        segments = _whole(opts["segments"].expr, env, d, "segments", 3, MAX_SEGMENTS)
        ok &= segments is not None
    if "levels" in opts:
        levels = _whole(opts["levels"].expr, env, d, "levels", 0, MAX_LEVELS)
        ok &= levels is not None
    tolerance = None
    if "tolerance" in opts:
        o = opts["tolerance"]
        tolerance = _value(o.expr, env, d)
        if tolerance is not None and not tolerance > 0:
            d.add(o.value_span, f"tolerance must be a positive length (got {_fmt(tolerance)})",
                  env.causes_of(o.expr))
            tolerance = None
        ok &= tolerance is not None
        if "levels" in opts:
            first, second = sorted((opts["levels"], o), key=lambda x: (x.span.line,
                                                                        x.span.column))
            d.add(second.span, f"'{second.name}' and '{first.name}' ask for the mesh in two ways: "
                               "give levels (rounds of subdivision) or tolerance (the largest "
                               "distance from the exact surface)")
            ok = False
    angle = None
    if "angle" in opts:
        o = opts["angle"]
        angle = _value(o.expr, env, d)
        if angle is not None and not 0 < angle < 360:
            d.add(o.value_span, f"angle must lie between 0 and 360 degrees, both excluded (got "
                                f"{_fmt(angle)}): leave it out for a whole revolve",
                  env.causes_of(o.expr))
            angle = None
        ok &= angle is not None
    shell, rim = None, RIMS[0]
    if "shell" in opts:
        o = opts["shell"]
        shell = _value(o.expr, env, d)
        if shell is not None and shell == 0:
            d.add(o.expr.span, "a shell's thickness must not be 0", env.causes_of(o.expr))
            shell = None
        ok &= shell is not None
        rim = o.word or RIMS[0]
        ok &= rim in RIMS
        if "angle" in opts:
            d.add(o.span, "shell and angle together are not supported yet: make the wall of "
                          "the whole revolve, or cut it with a shape expression")
            ok = False
    if levels_override is not None:
        levels, tolerance = levels_override, None  # --levels asks for levels
    words = {k: opts[k].word if k in opts else OPTION_WORDS[k][0] for k in OPTION_WORDS}
    if not ok or any(w not in OPTION_WORDS[k] for k, w in words.items()):
        return None
    causes = env.causes_of(*(o.expr for o in st.options))
    return ShapeSpec(
        st.kind,
        st.name,
        st.profile,
        segments,
        levels,
        words["poles"],
        words["ends"],
        words["limit"] == "on",
        st.span,
        spans,
        causes,
        tolerance,
        angle,
        shell,
        rim,
    )


# -- shapes from shapes (contract 7.3) ---------------------------------------------------------


@record
class RefSpec:
    """A shape named in a shape expression."""

    name: str
    span: Span


@record
class PlacementSpec:
    """An evaluated placement: ``move``/``rotate``/``mirror`` (3 values), ``scale`` (1 or 3),
    ``around`` (1, a whole number)."""

    kind: str
    values: tuple[float, ...]
    span: Span


@record
class PlacedSpec:
    operand: ShapeExprSpec
    placements: tuple[PlacementSpec, ...]
    span: Span


@record
class CombineSpec:
    """``first op e …`` left to right; rest items (op "+" | "-" | "&", operator span, operand)."""

    first: ShapeExprSpec
    rest: tuple[tuple[str, Span, ShapeExprSpec], ...]
    span: Span


ShapeExprSpec = RefSpec | PlacedSpec | CombineSpec


@record
class CompositeSpec:
    """``solid NAME = EXPRESSION`` (or a placed ``surface``), evaluated."""

    kind: ShapeKind
    name: str
    expr: ShapeExprSpec
    span: Span
    name_span: Span
    causes: frozenset = frozenset()  # overridden params its placements depend on


_PLACEMENT_ARITY = {"move": (3,), "rotate": (3,), "mirror": (3,), "scale": (1, 3), "around": (1,)}


def _placement(pl: ast.Placement, env: _Env, d: Diagnostics) -> PlacementSpec | None:
    causes = env.causes_of(*pl.args)
    if pl.kind == "around":
        n = _whole(pl.args[0], env, d, "around (the number of copies)", 1, MAX_AROUND)
        return None if n is None else PlacementSpec("around", (float(n),), pl.span)
    values = [_value(a, env, d) for a in pl.args]
    if None in values:
        return None
    if pl.kind == "scale":
        for a, v in zip(pl.args, values, strict=True):
            if v == 0:
                d.add(a.span, "a scale factor must not be 0 (it would flatten the shape)", causes)
                return None
    if pl.kind == "mirror" and not any(values):
        d.add(pl.span, "mirror needs a normal (NX, NY, NZ) that is not (0, 0, 0): the mirror "
                       "plane goes through the origin with that normal", causes)
        return None
    return PlacementSpec(pl.kind, tuple(float(v) for v in values), pl.span)


def _composite(st: ast.ComposeDef, env: _Env, d: Diagnostics,
               declared: dict[str, Declared]) -> CompositeSpec | None:
    """Evaluate a shape expression: placements' values, and the kinds (a surface may be placed
    but neither combined nor repeated by ``around``; the statement's kind is its shapes')."""
    ok = True

    def kind_of(e) -> str | None:
        if isinstance(e, ast.ShapeRef):
            dec = declared.get(e.name)
            return dec.kind if dec is not None else None
        if isinstance(e, ast.Placed):
            inner = kind_of(e.operand)
            return "solid" if any(p.kind == "around" for p in e.placements) else inner
        return "solid"

    def surface_name(e) -> str:
        while not isinstance(e, ast.ShapeRef):
            e = e.operand
        return e.name

    def conv(e):
        nonlocal ok
        if isinstance(e, ast.ShapeRef):
            if e.name not in declared:
                ok = False  # unknown: reported by check_names
            return RefSpec(e.name, e.span)
        if isinstance(e, ast.Placed):
            inner = conv(e.operand)
            pls = []
            for pl in e.placements:
                if pl.kind == "around" and kind_of(e.operand) == "surface":
                    d.add(pl.keyword_span, f"around unites its copies, so it needs a solid; "
                                           f"'{surface_name(e.operand)}' is a surface (an open "
                                           "sheet)")
                    ok = False
                p = _placement(pl, env, d)
                ok &= p is not None
                pls.append(p)
            return PlacedSpec(inner, tuple(pls), e.span)
        first = conv(e.first)
        rest = []
        operands = [e.first, *(x for _, _, x in e.rest)]
        ops = [(op, sp) for op, sp, _ in e.rest]
        for i, x in enumerate(operands):
            if kind_of(x) == "surface":
                op, sp = ops[max(0, i - 1)]
                d.add(sp, f"a surface cannot be combined: '{surface_name(x)}' is an open sheet, "
                          f"and '{op}' needs solids on both sides (a surface can only be placed)")
                ok = False
        for op, sp, x in e.rest:
            rest.append((op, sp, conv(x)))
        return CombineSpec(first, tuple(rest), e.span)

    expr = conv(st.expr)
    kind = kind_of(st.expr)
    if ok and kind is not None and kind != st.kind:
        if st.kind == "solid":
            d.add(st.expr.span, f"solid '{st.name}' is made of solids; "
                                f"'{surface_name(st.expr)}' is a surface (an open sheet): "
                                "use surface to place it")
        else:
            d.add(st.expr.span, f"surface '{st.name}' places one surface; this expression is a "
                                "solid (use solid)")
        ok = False
    if not ok:
        return None
    causes = env.causes_of(*_statement_exprs(st))
    return CompositeSpec(st.kind, st.name, expr, st.span, st.name_span, causes)


def compile_file(path: str, overrides=None, *, levels=None) -> Description:
    """`compile_source` of a file read from disk."""
    return compile_source(Source.from_file(path), overrides, levels=levels)
