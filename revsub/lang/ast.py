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


# -- runs of alike items, held compactly (issue 18) --------------------------------------------


class Run:
    """A run of ``len(run)`` consecutive alike items held compactly (e.g. a `PointRun`): it
    stands for ``run.item(0) … run.item(len(run) - 1)``, each made only when asked for."""

    __slots__ = ()

    def __len__(self) -> int:
        raise NotImplementedError

    def item(self, i: int):
        """The i-th item (0 ≤ i < len), made now."""
        raise NotImplementedError

    def __iter__(self):
        return map(self.item, range(len(self)))


class RunTuple(tuple):
    """A tuple of items, some runs of them held compactly as `Run` chunks: to every reader it
    is the tuple of the items (len, iteration, indexing, slicing, ==, hash and repr are the
    expanded tuple's), while a reader that knows runs takes ``chunks`` (each an item, or a Run
    it may read whole, as arrays) and never makes the run's items. Equal to a plain tuple of
    the same items, so an AST or a spec with runs equals one without.

    Every operation of a tuple is the expanded tuple's here: the ones above, ``in``, ``+`` and
    ``*``, ``index``, ``count`` and the orderings (``tests/test_point_runs.py`` holds each to a
    plain tuple's); ``list()``, ``tuple()``, unpacking, ``json`` and numpy iterate it, because
    CPython takes a tuple's storage directly only for an exact tuple. Its storage is the chunks
    (what pickling and copying keep, as a RunTuple): C code that reads a subclass's storage
    anyway (``"%s" % t``) would see them, so none is handed a RunTuple."""

    def __new__(cls, chunks):
        self = super().__new__(cls, chunks)
        ends, n = [], 0
        for c in self.chunks:
            n += len(c) if isinstance(c, Run) else 1
            ends.append(n)
        self._ends = ends  # the index after each chunk's last item
        return self

    @property
    def chunks(self) -> tuple:
        return tuple.__getitem__(self, slice(None))

    def __len__(self) -> int:
        return self._ends[-1] if self._ends else 0

    def __bool__(self) -> bool:
        return len(self) > 0

    def __iter__(self):
        for c in tuple.__iter__(self):
            if isinstance(c, Run):
                yield from c
            else:
                yield c

    def __reversed__(self):
        return (self[i] for i in range(len(self) - 1, -1, -1))

    def __getitem__(self, i):
        if isinstance(i, slice):
            return tuple(self[k] for k in range(*i.indices(len(self))))
        n = len(self)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError("tuple index out of range")
        from bisect import bisect_right

        k = bisect_right(self._ends, i)
        c = tuple.__getitem__(self, k)
        if isinstance(c, Run):
            return c.item(i - (self._ends[k - 1] if k else 0))
        return c

    def __contains__(self, x) -> bool:
        return any(y is x or y == x for y in self)

    def __eq__(self, other):
        if not isinstance(other, tuple):
            return NotImplemented
        if len(self) != len(other):
            return False
        return all(a is b or a == b for a, b in zip(self, other, strict=True))

    def __ne__(self, other):
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    def __hash__(self):
        return hash(tuple(iter(self)))

    def __repr__(self):
        return repr(tuple(iter(self)))

    def __reduce__(self):
        return (RunTuple, (self.chunks,))

    def _items(self) -> tuple:
        return tuple(iter(self))

    def __add__(self, other):
        if not isinstance(other, tuple):
            return NotImplemented
        return self._items() + tuple(other)

    def __radd__(self, other):
        if not isinstance(other, tuple):
            return NotImplemented
        return tuple(other) + self._items()

    def __mul__(self, n):
        return self._items() * n

    __rmul__ = __mul__

    def index(self, x, start=0, stop=None):
        return self._items().index(x, start, len(self) if stop is None else stop)

    def count(self, x) -> int:
        return self._items().count(x)

    def __lt__(self, other):
        return self._items() < (other._items() if type(other) is RunTuple else other)

    def __le__(self, other):
        return self._items() <= (other._items() if type(other) is RunTuple else other)

    def __gt__(self, other):
        return self._items() > (other._items() if type(other) is RunTuple else other)

    def __ge__(self, other):
        return self._items() >= (other._items() if type(other) is RunTuple else other)


def chunks(items: tuple) -> tuple:
    """The chunks of a tuple of items: a RunTuple's (items and Runs), else the items."""
    return items.chunks if type(items) is RunTuple else items


class PointRun(Run):
    """A run of consecutive points ``(X, Z)`` of a profile, each on one line, written with plain
    numbers (at most a minus sign before each), no modifiers: the common body of point-heavy
    files, read by the fast parser in one match. ``x``, ``z``: the coordinates as
    ``array('d')`` (float64, what the Number nodes hold, minus signs applied); the text from
    ``start`` to ``end`` (offsets into ``text``) holds exactly these points; ``starts`` the
    offset where each line of the text starts (the parser's table). Each `item` is the
    ``Point`` the fast parser would build for it (same nodes, same spans), made on demand."""

    __slots__ = ("_offsets", "end", "start", "starts", "text", "x", "z")

    def __init__(self, text: str, start: int, end: int, starts: list, x, z):
        self.text, self.start, self.end, self.starts = text, start, end, starts
        self.x, self.z = x, z
        self._offsets = None

    def __len__(self) -> int:
        return len(self.x)

    def offsets(self) -> list[int]:
        """The offset of each point's '(' in the text (counted in C, once)."""
        if self._offsets is None:
            from itertools import accumulate

            # the run starts with '(' and no other character of it is one
            pieces = self.text[self.start:self.end].split("(")[1:]
            self._offsets = list(accumulate(map((1).__add__, map(len, pieces)),
                                            initial=self.start))[:-1]
        return self._offsets

    def offset(self, i: int) -> int:
        """The offset of point i's '(' (the first and the last without counting the others)."""
        if i == 0:
            return self.start
        if i == len(self) - 1 and self._offsets is None:
            return self.text.rindex("(", self.start, self.end)
        return self.offsets()[i]

    def item(self, i: int) -> Point:
        from .fastparse import run_point

        return run_point(self, i)

    def __repr__(self):
        return f"PointRun({len(self)} points at offset {self.start})"
