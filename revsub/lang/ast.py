"""The syntax tree of a `.rsub` file: frozen dataclasses, every node with its `Span`.

Expressions are kept flat where the grammar is iterative (sums, products, power chains, runs of
unary minus), so the tree is only as deep as the parentheses, which the parser bounds.
"""

from __future__ import annotations

from .records import record
from .source import Span

# -- expressions -------------------------------------------------------------------------------


@record(slots=True)
class Number:
    value: float
    text: str
    span: Span


@record(slots=True)
class Name:
    id: str
    span: Span


@record(slots=True)
class Pi:
    span: Span


@record(slots=True)
class Negate:
    """``count`` unary minus signs before ``operand``."""

    count: int
    operand: Expr
    span: Span


@record(slots=True)
class Chain:
    """A left-associative run ``first op1 e1 op2 e2 …`` of one precedence (+ - or * /)."""

    first: Expr
    rest: tuple[tuple[str, Expr], ...]
    span: Span


@record(slots=True)
class Power:
    """``b0 ^ b1 ^ … ^ bn``, right-associative. Each item is (minus signs, base): the signs of
    item i apply to ``b_i ^ (rest)``, so ``-2^2`` = −4 and ``2^-1^2`` = 2^(−(1^2))."""

    items: tuple[tuple[int, Expr], ...]
    span: Span


@record(slots=True)
class Call:
    func: str
    args: tuple[Expr, ...]
    span: Span
    func_span: Span


Expr = Number | Name | Pi | Negate | Chain | Power | Call

# -- statements --------------------------------------------------------------------------------


@record(slots=True)
class Units:
    unit: str
    unit_span: Span
    span: Span


@record(slots=True)
class Param:
    """``param`` (overridable, ``overridable=True``) or ``let``; a param may carry its
    ``range LO to HI``, ``step S`` and ``"DESCRIPTION"`` (contract 7.4)."""

    name: str
    name_span: Span
    expr: Expr
    overridable: bool
    span: Span
    range: ParamRange | None = None
    step: Expr | None = None
    step_span: Span | None = None  # "step S"
    description: str | None = None


@record(slots=True)
class ParamRange:
    """``range LO to HI`` of a param."""

    lo: Expr
    hi: Expr
    span: Span


@record(slots=True)
class Group:
    """``group "NAME"``: the params after it belong to that group (for the schema)."""

    name: str
    name_span: Span
    span: Span


@record(slots=True)
class Modifier:
    """A point's ``sharp`` (expr None), ``tension EXPR`` or ``round EXPR`` (version 2)."""

    kind: str
    expr: Expr | None
    span: Span


@record(slots=True)
class Point:
    x: Expr
    z: Expr
    modifiers: tuple[Modifier, ...]
    span: Span
    coords_span: Span


@record(slots=True)
class DefaultTension:
    expr: Expr
    span: Span


@record(slots=True)
class Circle:
    cx: Expr
    cz: Expr
    radius: Expr
    points: Expr
    span: Span


@record(slots=True)
class Arc:
    """``arc center (CX, CZ) radius R from A to B [points N]`` (version 2); points None when
    not given."""

    cx: Expr
    cz: Expr
    radius: Expr
    start: Expr
    end: Expr
    points: Expr | None
    span: Span


@record(slots=True)
class ThroughPoint:
    """A point of a ``through`` block: the limit passes through it; ``tension`` of the
    segment from it to the next (None: the default in effect)."""

    x: Expr
    z: Expr
    tension: Modifier | None
    span: Span
    coords_span: Span


@record(slots=True)
class Through:
    points: tuple[ThroughPoint, ...]
    span: Span


@record(slots=True)
class SvgOption:
    """An option of an ``svg`` item: ``path "ID"`` (text), ``scale E``, ``move (X, Z)`` or
    ``tolerance E`` (exprs)."""

    name: str
    text: str | None
    exprs: tuple[Expr, ...]
    value_span: Span
    span: Span


@record(slots=True)
class Svg:
    """``svg "FILE.svg" [path "ID"] [scale E] [move (X, Z)] [tolerance E]`` (version 2)."""

    file: str
    file_span: Span
    options: tuple[SvgOption, ...]
    span: Span


Item = Point | DefaultTension | Circle | Arc | Through | Svg


@record(slots=True)
class ProfileDef:
    name: str
    name_span: Span
    closed: bool
    items: tuple[Item, ...]
    span: Span


@record(slots=True)
class Option:
    """A revolve option: ``segments``/``levels`` with an expression, ``poles``/``ends``/``limit``
    with a word."""

    name: str
    expr: Expr | None
    word: str | None
    value_span: Span
    span: Span


@record(slots=True)
class ShapeDef:
    """``solid NAME = revolve PROFILE OPTIONS`` (kind "solid") or the ``surface`` form."""

    kind: str
    name: str
    name_span: Span
    profile: str
    profile_span: Span
    options: tuple[Option, ...]
    span: Span


@record(slots=True)
class Export:
    name: str
    name_span: Span
    path: str
    path_span: Span
    span: Span


# (and ComposeDef | ExportMany, below)
Statement = Units | Param | Group | ProfileDef | ShapeDef | Export


@record(slots=True)
class Program:
    statements: tuple[Statement, ...]


# -- shapes from shapes (contract 7.3) ---------------------------------------------------------


@record(slots=True)
class ShapeRef:
    """A shape named in a shape expression."""

    name: str
    span: Span


@record(slots=True)
class Placement:
    """``move``/``rotate``/``mirror`` (three expressions), ``scale`` (one or three), ``around``
    (one); ``span`` from the keyword to the last value."""

    kind: str
    args: tuple[Expr, ...]
    keyword_span: Span
    span: Span


@record(slots=True)
class Placed:
    """A shape or a parenthesised shape expression followed by placements, applied left to
    right."""

    operand: ShapeExpr
    placements: tuple[Placement, ...]
    span: Span


@record(slots=True)
class Combine:
    """``first op1 e1 op2 e2 …`` with ops ``+ - &``, one precedence, left to right; each rest
    item is (op, the operator's span, operand)."""

    first: ShapeExpr
    rest: tuple[tuple[str, Span, ShapeExpr], ...]
    span: Span


ShapeExpr = ShapeRef | Placed | Combine


@record(slots=True)
class ComposeDef:
    """``solid NAME = SHAPE-EXPRESSION`` (or ``surface``: one surface, placed)."""

    kind: str
    name: str
    name_span: Span
    expr: ShapeExpr
    span: Span


@record(slots=True)
class ExportMany:
    """``export (A, B, ...) "PATH"``: several shapes in one file."""

    names: tuple[str, ...]
    name_spans: tuple[Span, ...]
    path: str
    path_span: Span
    span: Span
