"""The fast path of the `.rsub` parser: a regular-expression scanner and a hand-written
recursive-descent parser for exactly the language of grammar/revsub.lark.

It builds the very AST that lark's path (revsub/lang/parser.py) builds — the same node classes,
the same spans, the same flattening — 7 to 12 times faster (CPU). It decides only what it is sure
of: on any syntax problem (a character no token starts with, a token the grammar does not allow
where it stands, a reserved word where a name is expected, …) it raises `GiveUp`, and `parse()`
parses the file again with lark, which reports the located error it always has. The errors that
are not syntax errors but are raised while parsing — parentheses nested deeper than
MAX_NESTING, more than MAX_POINTS control points, a bad string escape — come from the functions
below, which lark's path calls too, at the same point of the parse as lark would raise them
(that is, only when every token before them is one the grammar allows there).

Why the token streams agree: lark's contextual lexer matches, in each parser state, only the
terminals that state accepts; this scanner matches all of them with the same patterns, which
start with disjoint characters (punctuation, words, numbers, strings), a whole word being a
reserved word when it is one, a function when it is one, else a name. Where the scanner's token
is one the state accepts, the contextual lexer yields the same token with the same extent; where
it is not, the fast path gives up, so the contextual lexer's quirks (``let sin = 1`` and
``revolvexp`` are read as a name and as ``revolve xp`` there) are always lark's to decide.

Two shortcuts read the commonest input in one match each: a point ``(x, z)`` of numbers on one
line (_SIMPLE_POINT), and an operator with a lone number or name as its operand (_SUM_STEP,
_PRODUCT_STEP, whose lookahead makes sure nothing binding tighter follows).

The tree is only as deep as the parentheses (bounded by MAX_NESTING), and every parenthesis
level costs two Python frames here; a RecursionError still only makes the fast path give up.
"""

from __future__ import annotations

import gc
import re
from array import array
from bisect import bisect_right
from itertools import accumulate

from . import ast, records
from .source import RsubError, Source, Span
from .vocabulary import FUNCTIONS, KEYWORDS, MAX_NESTING, MAX_POINTS


class GiveUp(Exception):
    """The fast path does not decide this file: lark's path parses it and reports the error."""


class Signed(ast.Negate):
    """Leading minus signs of a power-chain item, kept apart from a parenthesised negation:
    ``-2^2`` is −(2^2) but ``(-2)^2`` is 4. Outside a power chain it is an ordinary Negate."""

    __slots__ = ()


# -- the errors raised while parsing (both paths) ----------------------------------------------


def nesting_error(source: Source | None, span: Span) -> RsubError:
    return RsubError.at(source, span, f"parentheses are nested deeper than {MAX_NESTING} levels")


def point_limit_error(source: Source | None, span: Span) -> RsubError:
    return RsubError.at(
        source,
        span,
        f"more than {MAX_POINTS:,} control points in one file (sharp points count three times)",
    )


def unquote(token: str, line: int, column: int, source: Source | None) -> str:
    """The text of a string token (at ``line``, ``column``): ``\\"`` and ``\\\\`` are its only
    escapes; any other backslash, and any control character, is an error at that character."""
    body = token[1:-1]
    if "\\" not in body and body.isprintable():
        return body
    out, i = [], 0
    while i < len(body):
        ch = body[i]
        if ch == "\\":
            nxt = body[i + 1]  # the token's pattern guarantees a character after a backslash
            if nxt not in "\"\\":
                col = column + 1 + i
                shown = repr(nxt)[1:-1] if not nxt.isprintable() else nxt
                raise RsubError.at(
                    source, Span(line, col, line, col + 2),
                    f"unknown escape '\\{shown}' in a string: only \\\" and \\\\ are escapes",
                )
            out.append(nxt)
            i += 2
            continue
        if not ch.isprintable():
            col = column + 1 + i
            raise RsubError.at(source, Span(line, col, line, col + 1),
                               f"a string cannot hold the control character U+{ord(ch):04X}")
        out.append(ch)
        i += 1
    return "".join(out)


# -- the scanner ---------------------------------------------------------------------------------

# the terminals of grammar/revsub.lark; white space and comments (%ignore) are skipped first
_SKIP = r"[ \t\n]*+(?:#[^\n]*+[ \t\n]*+)*+"
_NUMBER = r"(?>(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)"
_WORD = r"[A-Za-z_][A-Za-z0-9_]*+"
_STRING = r'"(?:[^"\\\n]|\\.)*+"'
#: one token after the skipped text: group 1 punctuation, 2 a word, 3 a number, 4 a string;
#: none (the end of the text); no match: a character that starts no token
_TOKEN = re.compile(
    _SKIP + rf"(?:([(){{}},=+\-*/^])|({_WORD})|({_NUMBER})|({_STRING})|\Z)"
)
#: a point ``(x, z)`` on one line whose coordinates are numbers, each with at most one minus
#: sign: the common case, read in one match, with the next token when it is '(' or '}' (groups:
#: 1 minus, 2 x, 3 minus, 4 z, 5 the closing parenthesis, 6 the next token)
_SIMPLE_POINT = re.compile(
    rf"\([ \t]*+(?:(-)[ \t]*+)?({_NUMBER})[ \t]*+,[ \t]*+(?:(-)[ \t]*+)?({_NUMBER})[ \t]*+(\))"
    rf"(?:{_SKIP}([(}}]))?"
)

#: a run of points ``(x, z)``, each on one line, of numbers with at most a minus sign right before
#: each (no space after it), no modifiers, only white space between them and each followed by
#: '(' or '}' (where lark reduces a point without modifiers): read in one match, into a PointRun
_RUN_POINT = rf"\([ \t]*+-?{_NUMBER}[ \t]*+,[ \t]*+-?{_NUMBER}[ \t]*+\)"
_POINT_RUN = re.compile(rf"(?:{_RUN_POINT}[ \t\n]*+(?=[(}}]))++")
#: the fewest points a PointRun holds: shorter runs are read point by point (small files keep
#: their plain tuples of nodes)
POINT_RUN_MIN = 32
#: the punctuation of a run, made spaces: what is left is its numbers (with their signs)
_RUN_BLANKS = str.maketrans("(),", "   ")
#: the characters a run of plain points is made of, and the next character after white space
_RUN_CHARS = re.compile(r"[-+0-9.eE(), \t\n]*+").match
_NEXT = re.compile(r"[ \t\n]*+(.?)", re.S).match
#: a run without its numbers' characters (their minus signs kept), spaces and tabs: "(,)" per
#: point, each coordinate's "-" before its ",", ")", newlines between the points
_RUN_SHAPE = str.maketrans("", "", "0123456789.eE+ \t")
#: a run as the JSON list of its numbers: x0, z0, x1, z1 … ('(' made a space, so that nothing
#: between two points can join the next point's first number: "(1, 2)1(3, 4)" is no list)
_RUN_JSON = str.maketrans("()", " ,")
#: "-0" without a fraction or exponent: JSON's integer 0, which would lose its sign
_NEGATIVE_ZERO = re.compile(r"-0[,) \t]").search

#: a step of a sum: an operator (group 1), then a number (2) or a word (3) that is the whole
#: operand (no '*', '/' or '^' follows it); and the same for a product (no '^' follows)
_SUM_STEP = re.compile(rf"([-+]){_SKIP}(?:({_NUMBER})|({_WORD})){_SKIP}(?![*/^])").match
_PRODUCT_STEP = re.compile(rf"([*/]){_SKIP}(?:({_NUMBER})|({_WORD})){_SKIP}(?!\^)").match

# token kinds: a reserved word is its own kind, a function "F", a name "N", a number "0", a
# string '"', punctuation its character, the end of the text ""
_GROUP_KIND = (None, None, None, "0", '"')
_WORD_KIND = {**{w: w for w in KEYWORDS}, **{f: "F" for f in FUNCTIONS}}
_STATEMENT_OR_END = frozenset(("units", "param", "let", "profile", "solid", "surface", "export",
                               ""))
_AFTER_POINT = frozenset(("(", "}", "default", "circle"))
_OPTIONS = frozenset(("segments", "levels", "poles", "ends", "limit"))
#: options that are words of version 2, read as names by the scanner (contextual keywords)
_CONTEXTUAL_OPTIONS = frozenset(("tolerance", "angle", "shell"))
#: profile items of version 2 (contextual keywords too), each read by the method of its name
_V2_ITEMS = frozenset(("arc", "through", "svg"))
_SVG_OPTIONS = frozenset(("path", "scale", "move", "tolerance"))

# Frozen dataclasses are built through their slots: the same objects as their __init__ makes
# (no class here has a __post_init__; tests/test_fastparse.py checks), twice as fast.
_new = object.__new__
_SPAN_SET = tuple(getattr(Span, f).__set__ for f in ("line", "column", "end_line", "end_column"))
_NUM_SET = tuple(getattr(ast.Number, f).__set__ for f in ("value", "text", "span"))
_NAME_SET = tuple(getattr(ast.Name, f).__set__ for f in ("id", "span"))
_POINT_SET = tuple(
    getattr(ast.Point, f).__set__ for f in ("x", "z", "modifiers", "span", "coords_span")
)


def _maker(cls):
    """A constructor of the frozen slots dataclass ``cls`` (positional, its fields in order) that
    sets the slots directly: the object its __init__ would make, in half the time."""
    sets = [getattr(cls, f.name).__set__ for f in records.fields(cls)]
    new = _new
    if len(sets) == 1:
        (a,) = sets

        def make(x):
            o = new(cls)
            a(o, x)
            return o
    elif len(sets) == 2:
        a, b = sets

        def make(x, y):
            o = new(cls)
            a(o, x)
            b(o, y)
            return o
    elif len(sets) == 3:
        a, b, c = sets

        def make(x, y, z):
            o = new(cls)
            a(o, x)
            b(o, y)
            c(o, z)
            return o
    elif len(sets) == 4:
        a, b, c, d = sets

        def make(x, y, z, w):
            o = new(cls)
            a(o, x)
            b(o, y)
            c(o, z)
            d(o, w)
            return o
    else:
        a, b, c, d, e = sets

        def make(x, y, z, w, v):
            o = new(cls)
            a(o, x)
            b(o, y)
            c(o, z)
            d(o, w)
            e(o, v)
            return o
    return make


#: the classes built through their slots (tests/test_fastparse.py checks they have no
#: __post_init__, which this would skip)
FAST_BUILT = (Span, ast.Number, ast.Name, ast.Pi, ast.Negate, Signed, ast.Chain, ast.Power,
              ast.Call, ast.Modifier, ast.Point)
_Number, _Name, _Pi, _Negate, _Signed, _Chain, _Power, _Call, _Modifier = map(
    _maker, FAST_BUILT[1:-1]
)
# a Param has optional fields (range, step, description: version 2), filled by its __init__;
# the fast path reads only the v1 form and gives up on the rest
_Param = ast.Param


def parse_fast(source: Source) -> ast.Program:
    """Parse a whole file the fast way. Raises RsubError for the limits and string escapes
    (exactly as lark's path), GiveUp for anything else that is not a well-formed file."""
    with paused_gc():
        try:
            return _Parser(source).program()
        except RecursionError:
            raise GiveUp from None


class paused_gc:
    """``with paused_gc():`` — Python's cyclic garbage collector paused, for a parse: it makes
    hundreds of thousands of small acyclic nodes, and each collection would walk all of them
    again (about half of the parse time). Restored afterwards, as it was."""

    __slots__ = ("enabled",)

    def __enter__(self):
        self.enabled = gc.isenabled()
        gc.disable()

    def __exit__(self, *exc):
        if self.enabled:
            gc.enable()


class _Parser:
    __slots__ = (
        "depth",
        "hi",
        "k",
        "line",
        "lo",
        "match",
        "points",
        "quick_end",
        "run_end",
        "source",
        "starts",
        "te",
        "text",
        "ts",
        "tv",
    )

    def __init__(self, source: Source):
        self.source = source
        self.text = source.text
        # the offset where each line starts, and a sentinel: the start of a line past the end
        # (len(text) + 1); summed in C over the source's lines
        self.starts = list(accumulate(map((1).__add__, map(len, source.lines)), initial=0))
        self.match = _TOKEN.match
        self.k, self.ts, self.te, self.tv = "", 0, 0, ""
        self.depth = 0
        self.points = 0
        self.run_end = -1  # the end of the last run of plain points not taken as a PointRun
        self.quick_end = -1  # the end of the last stretch _quick_run could not take
        self.line, self.lo, self.hi = 1, 0, self.starts[1]

    # -- tokens
    def advance(self) -> None:
        """Read the next token into k (kind), ts..te (offsets) and tv (text)."""
        m = self.match(self.text, self.te)
        if m is None:
            raise GiveUp
        g = m.lastindex
        if g is None:
            self.k, self.ts, self.te, self.tv = "", m.end(), m.end(), ""
            return
        self.ts, self.te = m.span(g)
        self.tv = v = m.group(g)
        self.k = v if g == 1 else _WORD_KIND.get(v, "N") if g == 2 else _GROUP_KIND[g]

    def tspan(self) -> Span:
        """The span of the current token (span(), inlined)."""
        start = self.ts
        if not self.lo <= start < self.hi:
            self.line = line = bisect_right(self.starts, start)
            self.lo, self.hi = self.starts[line - 1], self.starts[line]
        line = self.line
        col = start - self.lo + 1
        s = _new(Span)
        a, b, c, d = _SPAN_SET
        a(s, line)
        b(s, col)
        c(s, line)
        d(s, col + self.te - start)
        return s

    def expect(self, kind: str) -> None:
        if self.k != kind:
            raise GiveUp
        self.advance()

    def name(self) -> tuple[str, Span]:
        if self.k != "N":
            raise GiveUp
        v, sp = self.tv, self.tspan()
        self.advance()
        return v, sp

    def open_paren(self) -> Span:
        """The current '(' (lark counts it as it lexes it, whether or not it fits there)."""
        sp = self.tspan()
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise nesting_error(self.source, sp)
        self.advance()
        return sp

    def close_paren(self) -> Span:
        if self.k != ")":
            raise GiveUp
        sp = self.tspan()
        self.depth -= 1
        self.advance()
        return sp

    # -- statements
    def program(self) -> ast.Program:
        out = []
        add = out.append
        self.advance()
        while True:
            k = self.k
            if k == "":
                return ast.Program(tuple(out))
            start = self.tspan()
            if k == "let" or k == "param":
                self.advance()
                name, nsp = self.name()
                self.expect("=")
                e = self.expr()
                add(_Param(name, nsp, e, k == "param", _join(start, e.span)))
            elif k == "profile":
                add(self.profile(start))
            elif k == "solid" or k == "surface":
                add(self.shape(k, start))
            elif k == "units":
                self.advance()
                unit, usp = self.name()
                add(ast.Units(unit, usp, _join(start, usp)))
            elif k == "export":
                self.advance()
                name, nsp = self.name()
                if self.k != '"':
                    raise GiveUp
                tok, psp = self.tv, self.tspan()
                self.advance()
                if self.k not in _STATEMENT_OR_END:  # lark reduces only on a valid lookahead
                    raise GiveUp
                path = unquote(tok, psp.line, psp.column, self.source)
                add(ast.Export(name, nsp, path, psp, _join(start, psp)))
            else:
                raise GiveUp

    def shape(self, kind: str, start: Span) -> ast.ShapeDef:
        self.advance()
        name, nsp = self.name()
        self.expect("=")
        self.expect("revolve")
        prof, psp = self.name()
        opts = []
        last = psp
        while self.k in _OPTIONS or (self.k == "N" and self.tv in _CONTEXTUAL_OPTIONS):
            key, ksp = (self.tv if self.k == "N" else self.k), self.tspan()
            self.advance()
            if key == "shell":  # shell T, then rim WORD or not
                e = self.expr()
                if self.k == "N" and self.tv == "rim":
                    self.advance()
                    # the rim's word: a name ("round" is a function's word to the scanner)
                    if not (self.k == "N" or (self.k == "F" and self.tv == "round")):
                        raise GiveUp
                    word, wsp = self.tv, self.tspan()
                    self.advance()
                    opt = ast.Option(key, e, word, wsp, _join(ksp, wsp))
                else:
                    opt = ast.Option(key, e, None, e.span, _join(ksp, e.span))
            elif key in ("segments", "levels", "tolerance", "angle"):
                e = self.expr()
                opt = ast.Option(key, e, None, e.span, _join(ksp, e.span))
            else:
                if not (self.k == "N" or (key == "poles" and self.k == "pi")):
                    raise GiveUp
                word, wsp = self.tv, self.tspan()
                self.advance()
                opt = ast.Option(key, None, word, wsp, _join(ksp, wsp))
            opts.append(opt)
            last = opt.span
        return ast.ShapeDef(kind, name, nsp, prof, psp, tuple(opts), _join(start, last))

    def profile(self, start: Span) -> ast.ProfileDef:
        self.advance()
        name, nsp = self.name()
        closed = self.k == "closed"
        if closed:
            self.advance()
        self.expect("{")
        items = []
        add = items.append
        simple = _SIMPLE_POINT.match
        text = self.text
        runs = False
        while True:
            k = self.k
            if k == "(":
                run = self.point_run()
                if run is not None:
                    add(run)
                    runs = True
                    continue
                m = simple(text, self.ts)
                add(self.simple_point(m) if m is not None else self.point())
            elif k == "}":
                end = self.tspan()
                self.advance()
                return ast.ProfileDef(name, nsp, closed,
                                      ast.RunTuple(items) if runs else tuple(items),
                                      _join(start, end))
            elif k == "default":
                dsp = self.tspan()
                self.advance()
                self.expect("tension")
                e = self.expr()
                add(ast.DefaultTension(e, _join(dsp, e.span)))
            elif k == "circle":
                add(self.circle())
            elif k == "N" and self.tv in _V2_ITEMS:
                add(getattr(self, self.tv)())
            else:
                raise GiveUp

    def point_run(self) -> ast.PointRun | None:
        """The run of plain points (_POINT_RUN) from the current '(', as a PointRun; None when
        it is shorter than POINT_RUN_MIN or would pass the point limit (then the points are
        read one by one, which raise the limit's error at the point where lark does)."""
        s = self.ts
        if s < self.run_end:  # inside a run refused already: not matched again for each point
            return None
        text = self.text
        body, xz = "", None
        if s >= self.quick_end:
            body = _quick_run(text, s)
            if body and not self.takes(body):
                return None
            xz = _json_numbers(body) if body else None
            if xz is None:  # the quick way is not tried again within this stretch
                self.quick_end = _RUN_CHARS(text, s).end()
        if xz is None:  # not all plain: the run the regular expression finds
            m = _POINT_RUN.match(text, s)
            if m is None:
                return None
            body = text[s:m.end()].rstrip()
            if not self.takes(body):
                return None
            xz = array("d", map(float, body.translate(_RUN_BLANKS).split()))
        n = len(xz) // 2
        run = ast.PointRun(text, s, s + len(body), self.starts, xz[0::2], xz[1::2])
        self.points += n
        self.te = run.end
        self.advance()  # '(' or '}' (the run's lookahead)
        return run

    def takes(self, body: str) -> bool:
        """Whether the run of ``body`` (at the current token) is long enough for a PointRun
        and within the point limit; if not, its points are read one by one."""
        n = body.count("(")
        if n < POINT_RUN_MIN or self.points + n > MAX_POINTS:
            self.run_end = self.ts + len(body)
            return False
        return True

    def simple_point(self, m: re.Match) -> ast.Point:
        """The point matched by _SIMPLE_POINT (on one line), its modifiers if any."""
        # every group's extent in one call (m.regs), the texts sliced from them
        (s, _), (ms, _), (xs, xe), (ns_, _), (zs, ze), (_, e), (ns, ne) = m.regs
        if not self.lo <= s < self.hi:
            starts = self.starts
            line = self.line + 1  # most often the next line: a point a line
            if not (s >= self.hi and line < len(starts) and s < starts[line]):
                line = bisect_right(starts, s)
            self.line = line
            self.lo, self.hi = starts[line - 1], starts[line]
        lo, line = self.lo, self.line
        text = self.text
        new, number, a, b, c, d = _new, ast.Number, *_SPAN_SET
        na, nb, nc = _NUM_SET
        coords = new(Span)
        a(coords, line)
        b(coords, s - lo + 1)
        c(coords, line)
        d(coords, e - lo + 1)
        xt, zt = text[xs:xe], text[zs:ze]
        sp = new(Span)
        a(sp, line)
        b(sp, xs - lo + 1)
        c(sp, line)
        d(sp, xe - lo + 1)
        x = new(number)
        na(x, float(xt))
        nb(x, xt)
        nc(x, sp)
        sp = new(Span)
        a(sp, line)
        b(sp, zs - lo + 1)
        c(sp, line)
        d(sp, ze - lo + 1)
        z = new(number)
        na(z, float(zt))
        nb(z, zt)
        nc(z, sp)
        if ms >= 0:
            x = _Signed(1, x, _mk(line, ms - lo + 1, line, xe - lo + 1))
        if ns_ >= 0:
            z = _Signed(1, z, _mk(line, ns_ - lo + 1, line, ze - lo + 1))
        if ns < 0:
            self.te = e
            self.advance()
            return self.finish_point(x, z, coords, coords)
        # the next token, read with the point, is '(' or '}': no modifiers, a valid lookahead
        self.ts, self.te = ns, ne
        self.k = self.tv = text[ns:ne]
        self.points += 1
        if self.points > MAX_POINTS:
            raise point_limit_error(self.source, coords)
        return _plain_point(x, z, coords)

    # -- version-2 items (their words are names to the scanner: contextual keywords)
    def word(self, w: str) -> Span:
        if self.k != "N" or self.tv != w:
            raise GiveUp
        sp = self.tspan()
        self.advance()
        return sp

    def arc(self) -> ast.Arc:
        start = self.word("arc")
        self.expect("center")
        self.open_paren()
        cx = self.expr()
        self.expect(",")
        cz = self.expr()
        self.close_paren()
        self.expect("radius")
        r = self.expr()
        self.word("from")
        a = self.expr()
        self.word("to")
        b = self.expr()
        points = None
        if self.k == "points":
            self.advance()
            points = self.expr()
        return ast.Arc(cx, cz, r, a, b, points, _join(start, (points or b).span))

    def through(self) -> ast.Through:
        start = self.word("through")
        self.expect("{")
        pts = []
        while self.k == "(":
            first = self.open_paren()
            x = self.expr()
            self.expect(",")
            z = self.expr()
            close = self.close_paren()
            coords = _join(first, close)
            tension = None
            if self.k == "tension":
                sp = self.tspan()
                self.advance()
                e = self.expr()
                tension = _Modifier("tension", e, _join(sp, e.span))
            self.points += 1
            if self.points > MAX_POINTS:
                raise point_limit_error(self.source, coords)
            pts.append(ast.ThroughPoint(x, z, tension, _join(first, (tension or close).span)
                                        if tension else coords, coords))
        if self.k != "}":
            raise GiveUp
        end = self.tspan()
        self.advance()
        return ast.Through(tuple(pts), _join(start, end))

    def string(self) -> tuple[str, Span]:
        """A string token with no escapes or control characters (lark decides the others:
        where their errors come relative to a syntax error is its to say)."""
        if self.k != '"' or "\\" in self.tv or not self.tv.isprintable():
            raise GiveUp
        text, sp = self.tv[1:-1], self.tspan()
        self.advance()
        return text, sp

    def svg(self) -> ast.Svg:
        start = self.word("svg")
        file, fsp = self.string()
        opts = []
        last = fsp
        while self.k == "N" and self.tv in _SVG_OPTIONS:
            key, ksp = self.tv, self.tspan()
            self.advance()
            if key == "path":
                text, vsp = self.string()
                opt = ast.SvgOption("path", text, (), vsp, _join(ksp, vsp))
            elif key == "move":
                first = self.open_paren()
                x = self.expr()
                self.expect(",")
                z = self.expr()
                close = self.close_paren()
                opt = ast.SvgOption("move", None, (x, z), _join(first, close), _join(ksp, close))
            else:
                e = self.expr()
                opt = ast.SvgOption(key, None, (e,), e.span, _join(ksp, e.span))
            opts.append(opt)
            last = opt.span
        return ast.Svg(file, fsp, tuple(opts), _join(start, last))

    def point(self) -> ast.Point:
        first = self.open_paren()
        x = self.expr()
        self.expect(",")
        z = self.expr()
        close = self.close_paren()
        coords = _join(first, close)
        return self.finish_point(x, z, coords, first)

    def finish_point(self, x, z, coords: Span, first: Span) -> ast.Point:
        mods = ()
        sharp = False
        while True:
            k = self.k
            if k == "sharp":
                sp = self.tspan()
                mods += (_Modifier("sharp", None, sp),)
                sharp = True
                self.advance()
            elif k == "tension":
                sp = self.tspan()
                self.advance()
                e = self.expr()
                mods += (_Modifier("tension", e, _join(sp, e.span)),)
            elif k == "F" and self.tv == "round":
                sp = self.tspan()
                self.advance()
                e = self.expr()
                mods += (_Modifier("round", e, _join(sp, e.span)),)
            else:
                break
        # lark reduces the point only on a valid lookahead
        if k not in _AFTER_POINT and not (k == "N" and self.tv in _V2_ITEMS):
            raise GiveUp
        self.points += 3 if sharp else 1
        if self.points > MAX_POINTS:
            raise point_limit_error(self.source, coords)
        span = _join(first, mods[-1].span) if mods else coords
        p = _new(ast.Point)
        a, b, c, d, e = _POINT_SET
        a(p, x)
        b(p, z)
        c(p, mods)
        d(p, span)
        e(p, coords)
        return p

    def circle(self) -> ast.Circle:
        start = self.tspan()
        self.advance()
        self.expect("center")
        if self.k != "(":
            raise GiveUp
        self.open_paren()
        cx = self.expr()
        self.expect(",")
        cz = self.expr()
        self.close_paren()
        self.expect("radius")
        r = self.expr()
        self.expect("points")
        n = self.expr()
        return ast.Circle(cx, cz, r, n, _join(start, n.span))

    # -- expressions: a sum of products of power chains of signed atoms, kept flat
    def expr(self):
        """``sum: product ((+|-) product)*``, ``product: power ((*|/) power)*``, ``power: signed
        (^ signed)*``, ``signed: -* atom``, in one frame (a parenthesis costs two: this and
        atom), each level a Chain, a Power or a Signed only when it has operators."""
        sfirst = srest = sop = None
        while True:
            pfirst = prest = pop = None
            while True:
                items = None
                while True:
                    if self.k == "-":
                        start = self.tspan()
                        count = 0
                        while self.k == "-":
                            count += 1
                            self.advance()
                        a = self.atom()
                        x = _Signed(count, a, _join(start, a.span))
                    else:
                        x = self.atom()
                    if self.k != "^":
                        break
                    self.advance()
                    if items is None:
                        items = [x]
                    else:
                        items.append(x)
                if items is not None:
                    items.append(x)
                    x = _Power(
                        tuple((e.count, e.operand) if type(e) is Signed else (0, e)
                              for e in items),
                        _join(items[0].span, x.span),
                    )
                if pfirst is None:
                    pfirst = x
                else:
                    prest.append((pop, x))
                k = self.k
                if k != "*" and k != "/":
                    break
                if prest is None:
                    prest = []
                k = self.steps(_PRODUCT_STEP, prest)
                if k != "*" and k != "/":
                    break
                pop = k
                self.advance()
            if prest:
                x = _Chain(pfirst, tuple(prest), _join(pfirst.span, prest[-1][1].span))
            else:
                x = pfirst
            if sfirst is None:
                sfirst = x
            else:
                srest.append((sop, x))
            k = self.k
            if k != "+" and k != "-":
                break
            if srest is None:
                srest = []
            k = self.steps(_SUM_STEP, srest)
            if k != "+" and k != "-":
                break
            sop = k
            self.advance()
        if srest:
            return _Chain(sfirst, tuple(srest), _join(sfirst.span, srest[-1][1].span))
        return sfirst

    def steps(self, step, rest: list) -> str:
        """From the current token, an operator: the run of ``operator operand`` steps whose
        operand is a lone number or name, each read in one match (`step` is _SUM_STEP or
        _PRODUCT_STEP), appended to ``rest``; returns the kind of the token after them."""
        text, pos, end = self.text, self.ts, -1
        lo, hi, line = self.lo, self.hi, self.line
        new, number, name, add = _new, ast.Number, ast.Name, rest.append
        a, b, c, d = _SPAN_SET
        na, nb, nc = _NUM_SET
        ma, mb = _NAME_SET
        while (m := step(text, pos)) is not None:
            op, num, word = m.groups()
            if num is None:
                if word in _WORD_KIND:
                    break
                s = m.start(3)
                e = s + len(word)
            else:
                s = m.start(2)
                e = s + len(num)
            if not lo <= s < hi:
                line = bisect_right(self.starts, s)
                lo, hi = self.starts[line - 1], self.starts[line]
            col = s - lo + 1
            sp = new(Span)
            a(sp, line)
            b(sp, col)
            c(sp, line)
            d(sp, col + e - s)
            if num is None:
                n = new(name)
                ma(n, word)
                mb(n, sp)
            else:
                n = new(number)
                na(n, float(num))
                nb(n, num)
                nc(n, sp)
            add((op, n))
            pos, end = m.end(), e
        self.lo, self.hi, self.line = lo, hi, line
        if end >= 0:
            self.te = end
            self.advance()
        return self.k

    def atom(self):
        k = self.k
        if k == "0" or k == "N":  # the common case, inlined: a number or a name
            s, t = self.ts, self.tv
            if not self.lo <= s < self.hi:
                self.line = line = bisect_right(self.starts, s)
                self.lo, self.hi = self.starts[line - 1], self.starts[line]
            line = self.line
            col = s - self.lo + 1
            sp = _new(Span)
            a, b, c, d = _SPAN_SET
            a(sp, line)
            b(sp, col)
            c(sp, line)
            d(sp, col + self.te - s)
            self.advance()
            if k == "N":
                n = _new(ast.Name)
                a, b = _NAME_SET
                a(n, t)
                b(n, sp)
                return n
            n = _new(ast.Number)
            a, b, c = _NUM_SET
            a(n, float(t))
            b(n, t)
            c(n, sp)
            return n
        if k == "(":
            first = self.open_paren()
            inner = self.expr()
            close = self.close_paren()
            span = _join(first, close)
            if type(inner) is Signed:  # a parenthesised negation is an ordinary operand
                return _Negate(inner.count, inner.operand, span)
            return _relocated(inner, span)  # located at its parentheses
        if k == "pi":
            sp = self.tspan()
            self.advance()
            return _Pi(sp)
        if k == "F":
            func, fsp = self.tv, self.tspan()
            self.advance()
            if self.k != "(":
                raise GiveUp
            self.open_paren()
            args = []
            if self.k != ")":
                args.append(self.expr())
                while self.k == ",":
                    self.advance()
                    args.append(self.expr())
            close = self.close_paren()
            return _Call(func, tuple(args), _join(fsp, close), fsp)
        raise GiveUp


def _quick_run(text: str, s: int) -> str:
    """A run of points from offset s (a '('), found without a regular expression's step per
    point: the longest stretch of the characters runs are made of, up to its last ')' whose
    point is followed by '(' or '}', if it has the shape of a run — "(,)" per point once
    its numbers' characters, spaces and tabs are taken out, a minus sign only first in a
    coordinate ("(-," and ",-)"), only newlines between the points (so none within one).
    Its numbers are still to be checked (`_json_numbers`); empty if it has not that shape."""
    body = text[s:_RUN_CHARS(text, s).end()]
    body = body[:body.rfind(")") + 1]
    if body and _NEXT(text, s + len(body)).group(1) not in ("(", "}"):
        body = body[:body.rfind("(")].rstrip()  # the last point is followed by more
    if not body:
        return ""
    shape = body.translate(_RUN_SHAPE).replace("(-,", "(,").replace(",-)", ",)")
    return "" if shape.replace("(,)", "").strip("\n") else body


def _json_numbers(body: str) -> array | None:
    """The numbers of a run of `_quick_run`'s shape, x0 z0 x1 z1 …, as ``array('d')``, if
    every text between its punctuation is one JSON number (JSON's are a subset of the
    language's, and int and float alike convert to the float64 float() makes of the text);
    None if not (a sum, "1.", ".5", "007", "- 3", "-0" (JSON's int 0, without the sign), an
    int past float64): then _POINT_RUN decides."""
    if _NEGATIVE_ZERO(body):
        return None
    import json

    try:
        xz = array("d", json.loads("[" + body.translate(_RUN_JSON)[:-1] + "]"))
    except (ValueError, OverflowError, TypeError):
        return None
    return xz if len(xz) == 2 * body.count("(") else None


def run_point(run: ast.PointRun, i: int) -> ast.Point:
    """Point i of a PointRun: the nodes `_Parser.simple_point` builds for it (the same
    classes, values, texts and spans)."""
    s = run.offset(i)
    m = _SIMPLE_POINT.match(run.text, s)
    (s, _), (ms, _), (xs, xe), (ns_, _), (zs, ze), (_, e) = m.regs[:6]
    line = bisect_right(run.starts, s)
    lo = run.starts[line - 1]
    text = run.text
    coords = _mk(line, s - lo + 1, line, e - lo + 1)
    xt, zt = text[xs:xe], text[zs:ze]
    x = _Number(float(xt), xt, _mk(line, xs - lo + 1, line, xe - lo + 1))
    z = _Number(float(zt), zt, _mk(line, zs - lo + 1, line, ze - lo + 1))
    if ms >= 0:
        x = _Signed(1, x, _mk(line, ms - lo + 1, line, xe - lo + 1))
    if ns_ >= 0:
        z = _Signed(1, z, _mk(line, ns_ - lo + 1, line, ze - lo + 1))
    return _plain_point(x, z, coords)


def _plain_point(x, z, coords: Span) -> ast.Point:
    """``ast.Point(x, z, (), coords, coords)`` (a point with no modifiers), its slots set
    directly."""
    p = _new(ast.Point)
    a, b, c, d, e = _POINT_SET
    a(p, x)
    b(p, z)
    c(p, ())
    d(p, coords)
    e(p, coords)
    return p


def _mk(line: int, col: int, end_line: int, end_col: int) -> Span:
    s = _new(Span)
    a, b, c, d = _SPAN_SET
    a(s, line)
    b(s, col)
    c(s, end_line)
    d(s, end_col)
    return s


def _join(first: Span, last: Span) -> Span:
    s = _new(Span)
    a, b, c, d = _SPAN_SET
    a(s, first.line)
    b(s, first.column)
    c(s, last.end_line)
    d(s, last.end_column)
    return s


def token_count(text: str) -> int:
    """How many tokens the text holds, up to the first character that starts none (for the
    benchmark's µs per token)."""
    n, pos, match = 0, 0, _TOKEN.match
    while (m := match(text, pos)) is not None and m.lastindex is not None:
        n += 1
        pos = m.end()
    return n


def _relocated(node, span: Span):
    """``replace(node, span=span)``, as lark's path does for a group, without its
    cost (a parenthesised number or name is common)."""
    cls = type(node)
    if cls is ast.Number:
        return _Number(node.value, node.text, span)
    if cls is ast.Name:
        return _Name(node.id, span)
    if cls is ast.Chain:
        return _Chain(node.first, node.rest, span)
    if cls is ast.Power:
        return _Power(node.items, span)
    if cls is ast.Call:
        return _Call(node.func, node.args, span, node.func_span)
    return records.replace(node, span=span)
