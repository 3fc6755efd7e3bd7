"""The `.rsub` parser: a fast path (revsub/lang/fastparse.py) for well-formed files, and lark's
LALR(1) parser over grammar/revsub.lark, the specification, for everything else.

`parse` tries the fast path first; when it gives up (any syntax problem), lark parses the file
again and reports the error, so every syntax error is lark's, located and translated as below.
The fast path builds the same AST (tests/test_fastparse.py compares the two on every example,
error case and fuzzed file) about 10 times faster, and lark is only imported, and its parser
built or loaded from the cache, when the fast path gives up.

On lark's path the AST is built while the LALR parser reduces (lark's inline transformer): no
intermediate tree and no recursion, so deep input never meets Python's recursion limit.
Parentheses are bounded at MAX_NESTING while lexing and control points at MAX_POINTS as they are
parsed, so an oversized file is refused as soon as it crosses a limit (both paths).
lark's exceptions are translated into located `RsubError`s whose messages name what the user
can write ("an expression", "')'"), never internal terminal names.
"""

from __future__ import annotations

import threading
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

from . import ast, records
from .fastparse import (
    GiveUp,
    Signed,
    nesting_error,
    parse_fast,
    paused_gc,
    point_limit_error,
    unquote,
)
from .records import record
from .source import RsubError, Source, Span, suggest
from .vocabulary import FUNCTIONS, KEYWORDS, MAX_NESTING, MAX_POINTS, OPTIONS, STATEMENTS

if TYPE_CHECKING:
    from lark import Lark, Token
    from lark.exceptions import UnexpectedInput

__all__ = ["MAX_NESTING", "MAX_POINTS", "grammar_text", "parse", "parse_fast", "parse_lark"]


def grammar_text() -> str:
    """The grammar: the package data revsub/grammar/revsub.lark of an installed wheel, or
    grammar/revsub.lark of a source checkout (where the package is imported from the tree)."""
    try:
        from importlib import resources  # only lark's path reads the grammar

        return resources.files("revsub.grammar").joinpath("revsub.lark").read_text("utf-8")
    except (ModuleNotFoundError, FileNotFoundError):
        checkout = Path(__file__).resolve().parents[2] / "grammar" / "revsub.lark"
        return checkout.read_text("utf-8")


def _tok(t: Token) -> Span:
    return Span(t.line, t.column, t.end_line, t.end_column)


class _Nesting(threading.local):
    """Per-thread state of the parse in progress: parentheses open, control points so far."""

    depth = 0
    points = 0
    source: Source | None = None


_nesting = _Nesting()


def _open_paren(tok: Token) -> Token:
    _nesting.depth += 1
    if _nesting.depth > MAX_NESTING:
        raise nesting_error(_nesting.source, _tok(tok))
    return tok


def _close_paren(tok: Token) -> Token:
    _nesting.depth -= 1
    return tok


@record
class _Step:
    """``step S`` of a param, while its statement is reduced."""

    expr: ast.Expr
    span: Span


def _start(x) -> Span:
    return _tok(x) if isinstance(x, str) else x.span  # a lark Token is a str


def _join(first, last) -> Span:
    return _start(first).join(_start(last))


class _Build:
    """Rule callbacks, run by the LALR parser as it reduces (lark's inline transformer, with
    every token kept so that spans include punctuation): children → ast node. (lark looks the
    callbacks up by name, so this needs no lark base class and the module no lark import.)"""

    def start(self, c):
        return ast.Program(tuple(c))

    def units_stmt(self, c):
        return ast.Units(str(c[1]), _tok(c[1]), _join(c[0], c[-1]))

    def param_stmt(self, c):
        rng = step = step_span = description = None
        for x in c[4:]:  # version 2: range and step (either first), then "DESCRIPTION"
            if isinstance(x, ast.ParamRange):
                rng = x
            elif isinstance(x, _Step):
                step, step_span = x.expr, x.span
            else:
                description = unquote(str(x), x.line, x.column, _nesting.source)
        return ast.Param(str(c[1]), _tok(c[1]), c[3], True, _join(c[0], c[-1]), rng, step,
                         step_span, description)

    def param_range(self, c):
        return ast.ParamRange(c[1], c[3], _join(c[0], c[3]))

    def param_step(self, c):
        return _Step(c[1], _join(c[0], c[1]))

    def group_stmt(self, c):
        text = unquote(str(c[1]), c[1].line, c[1].column, _nesting.source)
        return ast.Group(text, _tok(c[1]), _join(c[0], c[1]))

    def let_stmt(self, c):
        return ast.Param(str(c[1]), _tok(c[1]), c[3], False, _join(c[0], c[-1]))

    def profile_stmt(self, c):
        name = c[1]
        closed = isinstance(c[2], str) and c[2].type == "CLOSED"
        items = tuple(x for x in c[3:-1] if not isinstance(x, str))
        return ast.ProfileDef(str(name), _tok(name), closed, items, _join(c[0], c[-1]))

    def shape_stmt(self, c):
        kind, name, _eq, _rev, prof, *opts = c
        return ast.ShapeDef(
            str(kind), str(name), _tok(name), str(prof), _tok(prof), tuple(opts), _join(kind, c[-1])
        )

    def export_stmt(self, c):
        _kw, name, path = c
        text = unquote(str(path), path.line, path.column, _nesting.source)
        return ast.Export(str(name), _tok(name), text, _tok(path), _join(_kw, path))

    # -- shapes from shapes (contract 7.3)
    def compose_stmt(self, c):
        kind, name, _eq, expr = c
        return ast.ComposeDef(str(kind), str(name), _tok(name), expr, _join(kind, expr))

    def export_many_stmt(self, c):
        # "export" "(" NAME ("," NAME)* ")" STRING
        names = [t for t in c[2:-2] if t.type == "NAME"]
        path = c[-1]
        text = unquote(str(path), path.line, path.column, _nesting.source)
        return ast.ExportMany(tuple(str(n) for n in names), tuple(_tok(n) for n in names),
                              text, _tok(path), _join(c[0], path))

    def shape_expr(self, c):
        if len(c) == 1:
            return c[0]
        rest = tuple((str(c[i]), _tok(c[i]), c[i + 1]) for i in range(1, len(c), 2))
        return ast.Combine(c[0], rest, _join(c[0], c[-1]))

    def shape_term(self, c):
        if len(c) == 1:
            return c[0]
        return ast.Placed(c[0], tuple(c[1:]), _join(c[0], c[-1]))

    def shape_ref(self, c):
        return ast.ShapeRef(str(c[0]), _tok(c[0]))

    def shape_group(self, c):
        return records.replace(c[1], span=_join(c[0], c[2]))

    def vec3(self, c):
        return (c[1], c[3], c[5], _join(c[0], c[6]))

    def _placement(self, kind, c):
        key, value = c
        if isinstance(value, tuple):
            *args, span = value
            return ast.Placement(kind, tuple(args), _tok(key), _tok(key).join(span))
        if isinstance(value, Signed):
            value = ast.Negate(value.count, value.operand, value.span)
        return ast.Placement(kind, (value,), _tok(key), _join(key, value))

    def move_pl(self, c):
        return self._placement("move", c)

    def rotate_pl(self, c):
        return self._placement("rotate", c)

    def scale3_pl(self, c):
        return self._placement("scale", c)

    def scale_pl(self, c):
        return self._placement("scale", c)

    def mirror_pl(self, c):
        return self._placement("mirror", c)

    def around_pl(self, c):
        return self._placement("around", c)

    def point(self, c):
        # "(" x "," z ")" modifier*
        x, z, close = c[1], c[3], c[4]
        mods = tuple(c[5:])
        coords = _join(c[0], close)
        n = 3 if any(m.kind == "sharp" for m in mods) else 1
        _nesting.points += n
        if _nesting.points > MAX_POINTS:
            raise point_limit_error(_nesting.source, coords)
        return ast.Point(x, z, mods, _join(c[0], c[-1]), coords)

    def sharp(self, c):
        return ast.Modifier("sharp", None, _tok(c[0]))

    def tension(self, c):
        return ast.Modifier("tension", c[1], _join(c[0], c[1]))

    def round(self, c):
        return ast.Modifier("round", c[1], _join(c[0], c[1]))

    def arc(self, c):
        # arc center ( cx , cz ) radius r from a to b [points n]
        points = c[13] if len(c) > 13 else None
        return ast.Arc(c[3], c[5], c[8], c[10], c[12], points, _join(c[0], c[-1]))

    def arc_points(self, c):
        return c[1]

    def through(self, c):
        # through { point* }
        return ast.Through(tuple(c[2:-1]), _join(c[0], c[-1]))

    def through_point(self, c):
        x, z, close = c[1], c[3], c[4]
        tension = c[5] if len(c) > 5 else None
        _nesting.points += 1
        coords = _join(c[0], close)
        if _nesting.points > MAX_POINTS:
            raise point_limit_error(_nesting.source, coords)
        return ast.ThroughPoint(x, z, tension, _join(c[0], c[-1]), coords)

    def svg(self, c):
        _kw, path = c[0], c[1]
        text = unquote(str(path), path.line, path.column, _nesting.source)
        return ast.Svg(text, _tok(path), tuple(c[2:]), _join(_kw, c[-1]))

    def svg_path(self, c):
        text = unquote(str(c[1]), c[1].line, c[1].column, _nesting.source)
        return ast.SvgOption("path", text, (), _tok(c[1]), _join(c[0], c[1]))

    def svg_scale(self, c):
        return ast.SvgOption("scale", None, (c[1],), c[1].span, _join(c[0], c[1]))

    def svg_move(self, c):
        # move ( x , z )
        return ast.SvgOption("move", None, (c[2], c[4]), _join(c[1], c[5]), _join(c[0], c[5]))

    def svg_tolerance(self, c):
        return ast.SvgOption("tolerance", None, (c[1],), c[1].span, _join(c[0], c[1]))

    def default_tension(self, c):
        return ast.DefaultTension(c[2], _join(c[0], c[2]))

    def circle(self, c):
        # circle center ( cx , cz ) radius r points n
        return ast.Circle(c[3], c[5], c[8], c[10], _join(c[0], c[10]))

    def _option(self, c, *, word: bool):
        key, value = c
        if word:
            return ast.Option(str(key), None, str(value), _tok(value), _join(key, value))
        return ast.Option(str(key), value, None, value.span, _join(key, value))

    def segments_opt(self, c):
        return self._option(c, word=False)

    def tolerance_opt(self, c):
        return self._option(c, word=False)

    def shell_opt(self, c):
        # SHELL expr (RIM NAME)?: the thickness, and the rim's word (None: the default)
        if len(c) == 2:
            return self._option(c, word=False)
        key, value, _rim, word = c
        return ast.Option(str(key), value, str(word), _tok(word), _join(key, word))

    def angle_opt(self, c):
        return self._option(c, word=False)

    def levels_opt(self, c):
        return self._option(c, word=False)

    def poles_opt(self, c):
        return self._option(c, word=True)

    def ends_opt(self, c):
        return self._option(c, word=True)

    def limit_opt(self, c):
        return self._option(c, word=True)

    # -- expressions (sum, product, power and signed are only called with operators)
    def sum(self, c):
        return self._chain(c)

    def product(self, c):
        return self._chain(c)

    @staticmethod
    def _chain(c):
        rest = tuple((str(c[i]), c[i + 1]) for i in range(1, len(c), 2))
        return ast.Chain(c[0], rest, _join(c[0], c[-1]))

    def power(self, c):
        operands = c[0::2]  # every other child is the "^" token
        items = tuple(
            (e.count, e.operand) if isinstance(e, Signed) else (0, e) for e in operands
        )
        return ast.Power(items, _join(c[0], c[-1]))

    def signed(self, c):
        return Signed(len(c) - 1, c[-1], _join(c[0], c[-1]))

    def number(self, c):
        return ast.Number(float(c[0]), str(c[0]), _tok(c[0]))

    def name(self, c):
        return ast.Name(str(c[0]), _tok(c[0]))

    def pi(self, c):
        return ast.Pi(_tok(c[0]))

    def call(self, c):
        func = c[0]
        args = tuple(x for x in c[2:-1] if x is not None and not isinstance(x, str))
        return ast.Call(str(func), args, _join(func, c[-1]), _tok(func))

    def group(self, c):
        inner = c[1]
        if isinstance(inner, Signed):  # a parenthesised negation is an ordinary operand
            inner = ast.Negate(inner.count, inner.operand, inner.span)
        # the parenthesised expression is located at its parentheses
        return records.replace(inner, span=_join(c[0], c[2]))


def _private(path: str, *, folder: bool) -> bool:
    """Whether ``path`` is a real (not linked) folder or regular file owned by this user that
    no one else can write (and, for the folder, no one else can enter)."""
    import os
    import stat

    try:
        st = os.lstat(path)
    except OSError:
        return False
    kind = stat.S_ISDIR if folder else stat.S_ISREG
    others = 0o077 if folder else 0o022
    return kind(st.st_mode) and st.st_uid == os.getuid() and not st.st_mode & others


def _cache_file(text: str) -> str | bool:
    """lark's analysis of the grammar, cached per user (it takes ~0.15 s to redo): a file in
    $XDG_CACHE_HOME/revsub named by the lark version and the grammar's hash; False (no cache)
    when that folder cannot be made private.

    lark's cache is a pickle, which lark loads before it checks anything, so loading one that
    someone else wrote would run their code: the folder must be this user's own with mode 0700
    (it is created so; an existing one is checked, never trusted), and a cache file that is not
    a private regular file of this user's is removed and rebuilt, never loaded.
    """
    import hashlib
    import os

    import lark

    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = os.path.join(base, "revsub")
    try:
        os.makedirs(base, mode=0o700, exist_ok=True)
        os.mkdir(folder, mode=0o700)
    except FileExistsError:
        pass
    except OSError:
        return False
    if not _private(folder, folder=True):
        return False
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    path = os.path.join(folder, f"grammar-lark{lark.__version__}-{digest}.cache")
    if os.path.lexists(path) and not _private(path, folder=False):
        try:
            os.unlink(path)
        except OSError:
            return False
    return path


@cache
def _lark() -> Lark:
    from lark import Lark

    text = grammar_text()
    return Lark(
        text,
        parser="lalr",
        lexer="contextual",
        keep_all_tokens=True,
        maybe_placeholders=False,
        cache=_cache_file(text),
        transformer=_Build(),
        lexer_callbacks={"LPAR": _open_paren, "RPAR": _close_paren},
    )


def parse(source: Source) -> ast.Program:
    """Parse a whole file. Raises RsubError (located) for any syntax error.

    The fast path parses it; when it gives up, lark's path decides (and reports the error)."""
    try:
        return parse_fast(source)
    except GiveUp:
        return parse_lark(source)


def parse_lark(source: Source) -> ast.Program:
    """Parse a whole file with lark (the specification; what `parse` falls back to)."""
    from lark.exceptions import UnexpectedInput

    parser = _lark()
    _nesting.depth, _nesting.points, _nesting.source = 0, 0, source
    try:
        with paused_gc():
            return parser.parse(source.text)
    except RsubError:
        raise
    except UnexpectedInput as exc:
        raise _translate(exc, source, parser) from None
    finally:
        _nesting.source = None


# -- translation of lark's errors --------------------------------------------------------------

_DESCRIBE = {
    "NAME": "a name",
    "NUMBER": "a number",
    "STRING": 'a quoted string ("...")',
    "FUNC": "a function",
    "$END": "the end of the file",
}
_EXPRESSION_START = {"NUMBER", "NAME", "PI", "FUNC", "LPAR", "MINUS"}
_STATEMENT_START = {w.upper() for w in STATEMENTS}
_OPTIONS = {w.upper() for w in OPTIONS}
_ITEM_START = {"LPAR", "DEFAULT", "CIRCLE"}
_OPERATORS = {"PLUS", "MINUS", "MULOP", "CIRCUMFLEX"}
_GROUPS = (
    (_STATEMENT_START, f"a statement ({', '.join(STATEMENTS)})"),
    (_ITEM_START, "a point '(x, z)', 'default tension' or 'circle'"),
    (_EXPRESSION_START, "an expression"),
    (_OPTIONS, f"a revolve option ({', '.join(OPTIONS)})"),
    (_OPERATORS, "an operator"),
)


def _literal(parser: Lark, name: str) -> str | None:
    try:
        term = parser.get_terminal(name)
    except KeyError:
        return None
    if term.pattern.type == "str":
        return term.pattern.value
    return None


def _describe_expected(expected: set[str], parser: Lark) -> str:
    exp = set(expected)
    parts: list[str] = []
    for group, words in _GROUPS:  # a whole group of terminals is named as one thing
        if group <= exp:
            parts.append(words)
            exp -= group
    for name in sorted(exp, key=lambda n: (n not in _DESCRIBE, n)):
        if name in _DESCRIBE:
            parts.append(_DESCRIBE[name])
        else:
            lit = _literal(parser, name)
            parts.append(f"'{lit}'" if lit is not None else name.lower())
    if not parts:
        return "something else"
    if len(parts) == 1:
        return parts[0]
    return ", ".join(parts[:-1]) + " or " + parts[-1]


def _found(tok: Token) -> str:
    if tok.type == "$END":
        return "the end of the file"
    text = str(tok)
    if len(text) > 30:
        text = text[:27] + "..."
    return f"'{text}'"


def _translate(exc: UnexpectedInput, source: Source, parser: Lark) -> RsubError:
    from lark.exceptions import UnexpectedCharacters, UnexpectedToken

    if isinstance(exc, UnexpectedCharacters):
        line, col = exc.line, exc.column
        span = Span(line, col, line, col + 1)
        ch = source.lines[line - 1][col - 1] if line - 1 < len(source.lines) else "?"
        if ch == '"':
            msg = "unterminated string: a path ends with '\"' on the same line"
        elif ch.isprintable() and ch.isascii():
            msg = f"unexpected character '{ch}'"
        else:
            msg = f"unexpected character {ch!r} (U+{ord(ch):04X})"
        return RsubError.at(source, span, msg)
    if isinstance(exc, UnexpectedToken):
        tok = exc.token
        expected = set(exc.accepts or exc.expected)
        if tok.type == "$END":
            span = source.end_span()
            want = _describe_expected(expected, parser)
            return RsubError.at(source, span, f"unexpected end of file; expected {want}")
        span = _tok(tok)
        word = str(tok)
        if tok.type == "NAME" and _OPTIONS <= expected:
            options = sorted(OPTIONS)
            return RsubError.at(
                source,
                span,
                f"unknown revolve option '{word}'{suggest(word, options)}; the options are "
                f"{', '.join(OPTIONS[:-1])} and {OPTIONS[-1]}",
            )
        if "NAME" in expected and (word in KEYWORDS or word in FUNCTIONS):
            return RsubError.at(
                source, span, f"'{word}' is a reserved word and cannot be used as a name"
            )
        want = _describe_expected(expected, parser)
        return RsubError.at(source, span, f"expected {want}, found {_found(tok)}")
    # any other lark input error (not expected from LALR): still located
    line = getattr(exc, "line", 1) or 1
    col = getattr(exc, "column", 1) or 1
    return RsubError.at(source, Span(line, col, line, col + 1), "syntax error")
