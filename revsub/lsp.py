"""`revsub lsp`: the `.rsub` language server (LSP over stdio, built on pygls; docs/editors.md).

The analysis of a document (`analyse`) is plain Python and knows nothing of LSP: the located
diagnostics `revsub check` gives before it builds any mesh (syntax, the language's passes, the
model's checks and budgets, through `revsub.lang.compile` and `revsub.model.build_model`), and
every name with the places it is declared and used. The server (`serve`) keeps one analysis per
open document, re-made (debounced) as the user types, and answers hover, completion,
definition, references, rename, symbols and formatting from it.

Untrusted text: a document over the file-size limit is refused with one diagnostic, the
language's limits and the triangle budget bound the work as they do for `check`, and no mesh is
ever built here (a shape's counts come from `Shape.size`, topology only). Any failure of the
server's own is reported as a diagnostic, and the server keeps running. pygls is imported only
by `serve`, so the rest of revsub never pays for it.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from functools import cache

from .lang import ast, records
from .lang.source import Diagnostic, RsubError, Source, Span
from .lang.vocabulary import (
    FUNCTIONS,
    KEYWORDS,
    MAX_FILE_BYTES,
    NUMBER_OPTIONS,
    OPTION_WORDS,
    OPTIONS,
    STATEMENTS,
    UNITS,
)

__all__ = ["Analysis", "Occurrence", "analyse", "completions", "hover_text", "serve"]

#: seconds the server waits after a change before it analyses the text again
DEBOUNCE = 0.05
#: most characters before the cursor lark's interactive parser reads for a completion (more of
#: a long block is cut to its header and last lines)
COMPLETION_WINDOW = 2048

SIGNATURES = {
    "sin": ("sin(a)", "the sine of an angle in degrees"),
    "cos": ("cos(a)", "the cosine of an angle in degrees"),
    "tan": ("tan(a)", "the tangent of an angle in degrees"),
    "asin": ("asin(x)", "the arc sine, in degrees"),
    "acos": ("acos(x)", "the arc cosine, in degrees"),
    "atan": ("atan(x)", "the arc tangent, in degrees"),
    "atan2": ("atan2(y, x)", "the angle of the point (x, y), in degrees"),
    "sqrt": ("sqrt(x)", "the square root"),
    "abs": ("abs(x)", "the absolute value"),
    "min": ("min(a, ...)", "the smallest of one or more arguments"),
    "max": ("max(a, ...)", "the largest of one or more arguments"),
    "floor": ("floor(x)", "the largest whole number not above x"),
    "ceil": ("ceil(x)", "the smallest whole number not below x"),
    "round": ("round(x)", "the nearest whole number, halves away from zero"),
    "exp": ("exp(x)", "e to the power x"),
    "log": ("log(x)", "the natural logarithm"),
    "arc_tension": ("arc_tension(n)", "cos(360°/n): the tension with which n equal segments "
                    "trace a circle"),
}
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_WORD_BEFORE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_STATEMENT_WORD = re.compile(r"\b(" + "|".join(STATEMENTS) + r")\b")


@dataclass(frozen=True)
class Occurrence:
    """A name in the text: its namespace ("number", "profile" or "shape"), whether this is its
    declaration, and the statement it is in."""

    space: str
    name: str
    span: Span
    declaration: bool
    statement: object


@dataclass
class Analysis:
    """What the server knows of one text: ``diagnostics`` (revsub's, in source order), the
    ``program`` (None: a syntax error), the evaluated Description and the checked Model when
    they could be made, and every name's ``occurrences``."""

    text: str
    diagnostics: list[Diagnostic] = field(default_factory=list)
    more: int = 0
    program: ast.Program | None = None
    description: object = None
    model: object = None
    _occurrences: list[Occurrence] | None = field(default=None, repr=False)

    @property
    def occurrences(self) -> list[Occurrence]:
        """Every name's declarations and uses, in source order (made when first asked for)."""
        if self._occurrences is None:
            self._occurrences = [] if self.program is None else _occurrences(self.program)
        return self._occurrences

    def at(self, line: int, column: int) -> Occurrence | None:
        """The occurrence under a 1-based position (its end counts: the cursor after a name)."""
        for occ in self.occurrences:
            s = occ.span
            if s.line == line and s.column <= column <= s.end_column:
                return occ
        return None

    def same(self, occ: Occurrence) -> list[Occurrence]:
        return [o for o in self.occurrences if o.space == occ.space and o.name == occ.name]

    def declaration(self, space: str, name: str) -> Occurrence | None:
        return next((o for o in self.occurrences
                     if o.declaration and o.space == space and o.name == name), None)


def analyse(text: str, path: str | None = None, name: str = "<untitled>") -> Analysis:
    """Every diagnostic `check` gives before building meshes, and the names of ``text``."""
    an = Analysis(text)
    try:
        _analyse(an, text, path, name)
    except RsubError as exc:
        an.diagnostics.extend(exc.diagnostics)
        an.more = exc.more
    except RecursionError:  # bounded by the parser's limits; never let it reach the client
        an.diagnostics.append(Diagnostic("revsub: the model is nested too deeply to analyse"))
    except Exception as exc:  # a bug of revsub's: say so, keep serving
        an.diagnostics.append(Diagnostic(f"revsub internal error: {type(exc).__name__}: {exc}"))
    return an


def _analyse(an: Analysis, text: str, path: str | None, name: str) -> None:
    from .lang.compile import compile_source, override_origins
    from .lang.parser import parse
    from .lang.source import Diagnostics
    from .model import build_model

    # the bytes a file of this text would have: the size limit, invalid UTF-8 (a lone
    # surrogate sent by the client), NUL and stray carriage returns are refused as for a file
    data = text.encode("utf-8", "surrogatepass")
    if len(data) > MAX_FILE_BYTES:
        raise RsubError.at(Source(name, "", path), None,
                           f"the file is {len(data):,} bytes, over the limit of "
                           f"{MAX_FILE_BYTES:,} bytes ({MAX_FILE_BYTES // 2**20} MiB)")
    out_dir = None
    if path is not None and not os.path.isfile(path):
        # a new file not saved yet: its exports go into the folder it will be saved in
        folder = os.path.dirname(path)
        path, out_dir = None, (folder if os.path.isdir(folder) else None)
    source = Source.from_bytes(data, name, path)
    an.program = parse(source)
    d = Diagnostics(source, override_origins({}))
    an.description = compile_source(source, {}, diagnostics=d)
    an.model = build_model(an.description, diagnostics=d, out_dir=out_dir)


#: the fields of each AST class that may hold expressions (spans and plain values left out)
_FIELDS: dict[type, tuple[str, ...]] = {}


def _fields(cls: type) -> tuple[str, ...]:
    names = _FIELDS.get(cls)
    if names is None:

        names = tuple(f.name for f in records.fields(cls) if not f.name.endswith("span"))
        _FIELDS[cls] = names
    return names


def _nodes_of(node, cls) -> list:
    """Every node of class ``cls`` under ``node`` (iterative: the tree is as deep as the
    parentheses)."""
    out, stack = [], [node]
    while stack:
        x = stack.pop()
        if isinstance(x, cls):
            out.append(x)
        elif isinstance(x, tuple | list):
            stack.extend(x)
        elif records.is_record(x) and not isinstance(x, Span):
            stack.extend(getattr(x, f) for f in _fields(type(x)))
    return out


def _names_inside(node) -> list[ast.Name]:
    """Every ast.Name under ``node``: the uses of numbers."""
    return _nodes_of(node, ast.Name)


def _shape_refs(node) -> list[ast.ShapeRef]:
    """Every shape named in a shape expression."""
    return _nodes_of(node, ast.ShapeRef)


def _occurrences(program: ast.Program) -> list[Occurrence]:
    out: list[Occurrence] = []
    for st in program.statements:
        # the uses of numbers: every name in its expressions (statements added later too)
        out.extend(Occurrence("number", n.id, n.span, False, st) for n in _names_inside(st))
        if isinstance(st, ast.Param):
            out.append(Occurrence("number", st.name, st.name_span, True, st))
        elif isinstance(st, ast.ProfileDef):
            out.append(Occurrence("profile", st.name, st.name_span, True, st))
        elif isinstance(st, ast.ShapeDef):
            out.append(Occurrence("shape", st.name, st.name_span, True, st))
            out.append(Occurrence("profile", st.profile, st.profile_span, False, st))
        elif isinstance(st, ast.Export):
            out.append(Occurrence("shape", st.name, st.name_span, False, st))
        elif isinstance(st, ast.ComposeDef):  # version 2: a shape made of shapes
            out.append(Occurrence("shape", st.name, st.name_span, True, st))
            out.extend(Occurrence("shape", r.name, r.span, False, st) for r in _shape_refs(st))
        elif isinstance(st, ast.ExportMany):
            out.extend(Occurrence("shape", n, sp, False, st)
                       for n, sp in zip(st.names, st.name_spans, strict=True))
    out.sort(key=lambda o: (o.span.line, o.span.column))
    return out


# -- hover ---------------------------------------------------------------------------------------

def _num(v: float) -> str:
    return f"{v:.10g}"


def hover_text(an: Analysis, line: int, column: int) -> tuple[str, Span] | None:
    """Markdown about what is under a 1-based position, and the span it is about."""
    occ = an.at(line, column)
    if occ is None:
        return _word_hover(an, line, column)
    decl = an.declaration(occ.space, occ.name)
    if occ.space == "number":
        return _param_hover(an, occ, decl), occ.span
    if occ.space == "profile":
        return _profile_hover(an, occ), occ.span
    return _shape_hover(an, occ, decl), occ.span


def _word_hover(an: Analysis, line: int, column: int):
    lines = an.text.split("\n")
    if not 1 <= line <= len(lines):
        return None
    for m in _WORD.finditer(lines[line - 1]):
        if m.start() + 1 <= column <= m.end() + 1:
            word = m.group()
            span = Span(line, m.start() + 1, line, m.end() + 1)
            if word in SIGNATURES:
                sig, what = SIGNATURES[word]
                return f"```rsub\n{sig}\n```\n{what}", span
            if word in OPTIONS:
                words = OPTION_WORDS.get(word)
                more = f": {' or '.join(words)} (default {words[0]})" if words else ""
                return f"revolve option `{word}`{more}", span
            return None
    return None


def _statement_text(an: Analysis, st) -> str:
    s = st.span
    lines = an.text.split("\n")
    if s.line == s.end_line:
        return lines[s.line - 1][s.column - 1:s.end_column - 1]
    return lines[s.line - 1][s.column - 1:] + " ..."


def _param_hover(an: Analysis, occ: Occurrence, decl: Occurrence | None) -> str:
    if decl is None:
        return f"`{occ.name}`: not defined"
    st = decl.statement
    word = "param" if st.overridable else "let"
    parts = [f"```rsub\n{_statement_text(an, st)}\n```"]
    values = getattr(an.description, "values", None) or {}
    if occ.name in values:
        parts.append(f"**{word}** `{occ.name}` = {_num(values[occ.name])}")
    rng = getattr(st, "range", None)
    if rng is not None:
        if isinstance(rng, tuple | list):
            lo, hi = (*rng, None, None)[:2]
        else:
            lo, hi = getattr(rng, "lo", None), getattr(rng, "hi", None)
        step = getattr(st, "step", None)
        parts.append(f"range {_expr_text(an, lo)} to {_expr_text(an, hi)}"
                     + (f" step {_expr_text(an, step)}" if step is not None else ""))
    desc = getattr(st, "description", None)
    if desc:
        parts.append(str(desc))
    if st.overridable:
        parts.append(f"overridable: `-D {occ.name}=VALUE`")
    return "\n\n".join(parts)


def _expr_text(an: Analysis, e) -> str:
    if e is None:
        return "?"
    if isinstance(e, int | float):
        return _num(e)
    span = getattr(e, "span", None)
    if span is not None and span.line == span.end_line:
        return an.text.split("\n")[span.line - 1][span.column - 1:span.end_column - 1]
    return "..."


def _profile_hover(an: Analysis, occ: Occurrence) -> str:
    model_profiles = getattr(an.model, "profiles", None) or {}
    specs = getattr(an.description, "profiles", None) or {}
    head = f"**profile** `{occ.name}`"
    curve = model_profiles.get(occ.name)
    if curve is not None:
        n = curve.points.shape[0]
        return f"{head}: {curve.kind} profile, {n} control point{'s' * (n != 1)} " \
               "(sharp points counted three times)"
    spec = specs.get(occ.name)
    if spec is not None:
        n = len(spec.points)
        kind = "closed" if spec.closed else "open or axis"
        return f"{head}: {kind} profile, {n} point{'s' * (n != 1)} (the model has errors)"
    return head


def _shape_hover(an: Analysis, occ: Occurrence, decl: Occurrence | None) -> str:
    kind = decl.statement.kind if decl is not None else "shape"
    head = f"**{kind}** `{occ.name}`"
    if decl is None:
        return f"{head}: not defined"
    st = decl.statement
    composed = isinstance(st, ast.ComposeDef)
    shape = (getattr(an.model, "shapes", None) or {}).get(occ.name)
    if shape is None:
        what = "a shape expression" if composed else f"revolve `{st.profile}`"
        return f"{head} = {what}\n\n(counts: not known while the model has errors)"
    vertices, triangles = shape.size  # topology only: no mesh is built
    if composed:  # its bounding box needs the booleans: only what topology tells
        leaves, booleans, _, _ = shape.counts
        return (f"{head} = a shape expression of {leaves:,} revolved "
                f"cop{'y' if leaves == 1 else 'ies'} and {booleans:,} boolean"
                f"{'' if booleans == 1 else 's'}\n\n"
                f"- at most {vertices:,} vertices, {triangles:,} triangles (the budget's "
                "estimate)")
    pts = shape.profile.points
    r = float(abs(pts[:, 0]).max())
    z0, z1 = float(pts[:, 1].min()), float(pts[:, 1].max())
    how = (f"tolerance {_num(shape.tolerance)}" if shape.tolerance is not None
           else f"levels {shape.levels}")
    units = getattr(an.model, "units", "mm")
    return (f"{head} = revolve `{shape.profile.name}` ({shape.profile.kind} profile), "
            f"segments {shape.segments}, {how}\n\n"
            f"- {vertices:,} vertices, {triangles:,} triangles\n"
            f"- bounding box of the revolved control polygon ({units}): "
            f"x, y in [{_num(-r)}, {_num(r)}], z in [{_num(z0)}, {_num(z1)}]")


# -- completion ----------------------------------------------------------------------------------

@cache
def _interactive():
    """lark's parser of the grammar for `accepts` (no callbacks, no tree kept)."""
    from lark import Lark

    from .lang.parser import grammar_text

    return Lark(grammar_text(), parser="lalr", lexer="contextual", maybe_placeholders=False)


def _code_part(line: str) -> str:
    """A line without its comment (a '#' outside a quoted path)."""
    quoted = False
    for i, ch in enumerate(line):
        if ch == '"':
            quoted = not quoted
        elif ch == "#" and not quoted:
            return line[:i]
    return line


def _code(line: str) -> str:
    """`_code_part`, quick for the usual line without a comment or a path."""
    return line if "#" not in line and '"' not in line else _code_part(line)


def _expected(window: str) -> set[str] | None:
    from lark.exceptions import LarkError

    try:
        ip = _interactive().parse_interactive(window)
        ip.exhaust_lexer()
        return set(ip.accepts())
    except LarkError:
        return None


def _literal(terminal: str) -> str | None:
    try:
        t = _interactive().get_terminal(terminal)
    except KeyError:
        return None
    if t.pattern.type == "str" and _WORD.fullmatch(t.pattern.value):
        return t.pattern.value
    return None


def completions(an: Analysis, text: str, line: int, column: int) -> list[tuple[str, str, str]]:
    """(label, kind, detail) of what may be typed at a 1-based position of ``text``: the
    keywords lark's parser accepts there, the names in scope, revolve option words, functions.
    ``an``: the latest analysis (for the names)."""
    lines = text.split("\n")
    if not 1 <= line <= len(lines):
        return []
    here = lines[line - 1][:column - 1]
    code = _code_part(here)
    if code != here or code.count('"') % 2:
        return []  # in a comment or a quoted path
    partial = _WORD_BEFORE.search(code)
    cut = code[:partial.start()] if partial else code
    # from the last statement word before the cursor: statements start only with those words
    first = None  # the line where that statement starts (0-based) and its text from the word
    size = len(cut)
    for i in range(line - 1, -1, -1):
        part = cut if i == line - 1 else _code(lines[i])
        # (the substring test first: most lines of a long block have no statement word)
        found = any(w in part for w in STATEMENTS) and list(_STATEMENT_WORD.finditer(part))
        if found:
            first = (i, part[found[-1].start():])
            break
        size += len(part) + 1
    expected = None
    if first is None:
        if not cut.strip() and all(not _code(x).strip() for x in lines[:line - 1]):
            expected = _expected("")  # the start of the file
    else:
        i, head = first
        if i == line - 1:
            window = head
        elif size <= COMPLETION_WINDOW or "{" not in head:
            window = "\n".join([head, *(_code(x) for x in lines[i + 1:line - 1]), cut])
        else:  # a long block: its header and the items on its last lines (each independent)
            tail, got = [], 0
            for j in range(line - 2, i, -1):
                if got > COMPLETION_WINDOW:
                    break
                tail.append(_code(lines[j]))
                got += len(lines[j]) + 1
            window = "\n".join([head[:head.index("{") + 1], *reversed(tail), cut])
        expected = _expected(window)
    earlier = reversed(lines[max(0, line - 200):line - 1])  # the word before, if not on this line
    before = cut.split()[-1] if cut.strip() else next(
        (w for x in earlier for w in reversed(_code(x).split())), "")
    if expected is None:  # the text before the cursor does not parse: offer what is usual
        expected = {w.upper() for w in STATEMENTS} | {"NAME", "FUNC", "PI"}
    return _items(an, expected, before, line)


def _items(an: Analysis, expected: set[str], before: str, line: int):
    out: list[tuple[str, str, str]] = []
    seen = set()

    def add(label, kind, detail):
        if label not in seen:
            seen.add(label)
            out.append((label, kind, detail))

    word_context = before in OPTION_WORDS
    if word_context:
        for w in OPTION_WORDS[before]:
            add(w, "value", f"{before} {w}")
        return out
    if before == "units":
        for u in UNITS:
            add(u, "value", "units")
        return out
    words = sorted(filter(None, map(_literal, expected)), key=lambda w: (w not in OPTIONS, w))
    for w in words:  # the revolve options first: they continue the statement
        add(w, "option" if w in OPTIONS else "keyword",
            "revolve option" if w in NUMBER_OPTIONS or w in OPTION_WORDS else "keyword")
    if "NAME" in expected:
        if before in ("param", "let", "profile", "solid", "surface"):
            pass  # a new name
        elif before == "revolve":
            for o in an.occurrences:
                if o.declaration and o.space == "profile":
                    add(o.name, "profile", "profile")
        elif before == "export":
            for o in an.occurrences:
                if o.declaration and o.space == "shape":
                    add(o.name, "shape", o.statement.kind)
        else:
            for o in an.occurrences:
                if o.declaration and o.space == "number" and o.span.line < line:
                    add(o.name, "variable", "param" if o.statement.overridable else "let")
    if "PI" in expected:
        add("pi", "constant", "π")
    if "FUNC" in expected:
        for f in sorted(FUNCTIONS):
            add(f, "function", SIGNATURES[f][0] if f in SIGNATURES else f)
    return out


# -- rename ---------------------------------------------------------------------------------------

def rename_problem(an: Analysis, occ: Occurrence, new: str) -> str | None:
    """Why ``occ`` cannot be renamed to ``new`` (None: it can)."""
    if not _WORD.fullmatch(new):
        return f"'{new}' is not a name (letters, digits and _, not starting with a digit)"
    if new in KEYWORDS or new in FUNCTIONS:
        return f"'{new}' is a reserved word and cannot be used as a name"
    if new != occ.name and an.declaration(occ.space, new) is not None:
        return f"'{new}' is already defined"
    return None


# -- the server ------------------------------------------------------------------------------------

def serve() -> int:
    """Run the language server on stdin/stdout until the client stops it."""
    try:
        import lsprotocol.types  # noqa: F401
        import pygls.lsp.server  # noqa: F401
    except ImportError:
        from .errors import MissingDependency

        raise MissingDependency("revsub lsp needs pygls: pip install 'revsub[lsp]'") from None
    make_server().start_io()
    return 0


def _units(line: str, chars: int, encoding: str) -> int:
    """Code points → the client's units (UTF-16 unless it chose otherwise)."""
    head = line[:chars]
    if encoding == "utf-8":
        return len(head.encode("utf-8", "surrogatepass"))
    if encoding == "utf-32":
        return len(head)
    return len(head.encode("utf-16-le", "surrogatepass")) // 2


def _chars(line: str, units: int, encoding: str) -> int:
    """The client's units → code points."""
    if encoding == "utf-32":
        return min(units, len(line))
    n = 0
    for i, ch in enumerate(line):
        if n >= units:
            return i
        n += len(ch.encode("utf-8", "surrogatepass")) if encoding == "utf-8" else (
            2 if ord(ch) > 0xFFFF else 1)
    return len(line)


@dataclass
class _Doc:
    uri: str
    text: str
    version: int | None
    path: str | None
    analysis: Analysis | None = None
    good: Analysis | None = None  # the latest analysis of a text that parsed: its names
    task: object = None

    def keep(self, an: Analysis) -> None:
        self.analysis = an
        if an.program is not None:
            self.good = an


def make_server():
    """The pygls server (pygls and lsprotocol are imported here only)."""
    import asyncio
    import logging

    from lsprotocol import types as T
    from pygls.exceptions import JsonRpcInvalidParams
    from pygls.lsp.server import LanguageServer

    from . import __version__

    log = logging.getLogger("revsub.lsp")
    server = LanguageServer("revsub", __version__,
                            text_document_sync_kind=T.TextDocumentSyncKind.Full)
    docs: dict[str, _Doc] = {}
    background: set = set()  # tasks kept referenced until they end

    def encoding() -> str:
        enc = server.workspace.position_encoding
        return str(getattr(enc, "value", enc) or "utf-16")

    def lines_of(doc: _Doc) -> list[str]:
        return doc.text.replace("\r\n", "\n").split("\n")

    def pos(doc: _Doc, line: int, column: int, lines=None) -> T.Position:
        """A 1-based revsub position → an LSP Position."""
        lines = lines if lines is not None else lines_of(doc)
        if line > len(lines):
            line, column = len(lines), len(lines[-1]) + 1
        text = lines[line - 1] if line >= 1 else ""
        return T.Position(max(line - 1, 0), _units(text, max(column - 1, 0), encoding()))

    def rng(doc: _Doc, span: Span | None, lines=None) -> T.Range:
        if span is None:
            return T.Range(T.Position(0, 0), T.Position(0, 0))
        lines = lines if lines is not None else lines_of(doc)
        return T.Range(pos(doc, span.line, span.column, lines),
                       pos(doc, span.end_line, span.end_column, lines))

    def where(doc: _Doc, p: T.Position) -> tuple[int, int]:
        """An LSP Position → 1-based (line, column) in code points."""
        lines = lines_of(doc)
        if p.line >= len(lines):
            return len(lines) + 1, 1
        return p.line + 1, _chars(lines[p.line], p.character, encoding()) + 1

    def current(uri: str) -> tuple[_Doc, Analysis] | None:
        doc = docs.get(uri)
        if doc is None:
            return None
        if doc.analysis is None or doc.analysis.text != doc.text:
            doc.keep(analyse(doc.text, doc.path, doc.path or uri))
        return doc, doc.analysis

    def publish(doc: _Doc, an: Analysis) -> None:
        lines = lines_of(doc)
        out = []
        for d in an.diagnostics:
            message = d.message
            out.append(T.Diagnostic(range=rng(doc, d.span, lines), message=message,
                                    severity=T.DiagnosticSeverity.Error, source="revsub"))
        if an.more:
            out.append(T.Diagnostic(range=rng(doc, None), message=f"... and {an.more:,} more "
                                    f"error{'s' * (an.more > 1)}",
                                    severity=T.DiagnosticSeverity.Error, source="revsub"))
        server.text_document_publish_diagnostics(
            T.PublishDiagnosticsParams(uri=doc.uri, diagnostics=out, version=doc.version))

    async def refresh(doc: _Doc, delay: float) -> None:
        try:
            if delay:
                await asyncio.sleep(delay)
            text = doc.text
            an = await asyncio.to_thread(analyse, text, doc.path, doc.path or doc.uri)
            if docs.get(doc.uri) is doc and doc.text == text:  # not outdated meanwhile
                doc.keep(an)
                publish(doc, an)
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # never let a failure stop the server
            log.exception("analysis failed")
            an = Analysis(doc.text, [Diagnostic(f"revsub internal error: {exc!r}")])
            publish(doc, an)

    def schedule(doc: _Doc, delay: float) -> None:
        if doc.task is not None:
            doc.task.cancel()
        doc.task = asyncio.ensure_future(refresh(doc, delay))

    def path_of(uri: str) -> str | None:
        from pygls.uris import to_fs_path

        try:
            return to_fs_path(uri) if uri.startswith("file:") else None
        except Exception:
            return None

    @server.feature(T.INITIALIZED)
    def initialized(ls, params):
        # lark's parser for completion is built once, off the critical path
        task = asyncio.ensure_future(asyncio.to_thread(_interactive))
        background.add(task)
        task.add_done_callback(background.discard)

    @server.feature(T.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls, params: T.DidOpenTextDocumentParams):
        td = params.text_document
        doc = _Doc(td.uri, td.text, td.version, path_of(td.uri))
        old = docs.get(td.uri)
        if old is not None and old.task is not None:
            old.task.cancel()
        docs[td.uri] = doc
        schedule(doc, 0)

    @server.feature(T.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls, params: T.DidChangeTextDocumentParams):
        doc = docs.get(params.text_document.uri)
        if doc is None or not params.content_changes:
            return
        doc.text = params.content_changes[-1].text  # full synchronisation
        doc.version = params.text_document.version
        schedule(doc, DEBOUNCE)

    @server.feature(T.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls, params: T.DidCloseTextDocumentParams):
        doc = docs.pop(params.text_document.uri, None)
        if doc is not None and doc.task is not None:
            doc.task.cancel()
        ls.text_document_publish_diagnostics(
            T.PublishDiagnosticsParams(uri=params.text_document.uri, diagnostics=[]))

    @server.feature(T.TEXT_DOCUMENT_HOVER)
    def hover(ls, params: T.HoverParams):
        got = current(params.text_document.uri)
        if got is None:
            return None
        doc, an = got
        found = hover_text(an, *where(doc, params.position))
        if found is None:
            return None
        text, span = found
        return T.Hover(contents=T.MarkupContent(kind=T.MarkupKind.Markdown, value=text),
                       range=rng(doc, span))

    kinds = {"keyword": T.CompletionItemKind.Keyword, "option": T.CompletionItemKind.Property,
             "value": T.CompletionItemKind.EnumMember, "profile": T.CompletionItemKind.Struct,
             "shape": T.CompletionItemKind.Class, "variable": T.CompletionItemKind.Variable,
             "constant": T.CompletionItemKind.Constant,
             "function": T.CompletionItemKind.Function}

    @server.feature(T.TEXT_DOCUMENT_COMPLETION,
                    T.CompletionOptions(trigger_characters=[" ", "("]))
    def completion(ls, params: T.CompletionParams):
        got = current(params.text_document.uri)
        if got is None:
            return None
        doc, an = got
        line, column = where(doc, params.position)
        names = an if an.program is not None or doc.good is None else doc.good  # mid-edit
        items = []
        for i, (label, kind, detail) in enumerate(completions(names, doc.text, line, column)):
            item = T.CompletionItem(label=label, kind=kinds[kind], detail=detail,
                                    sort_text=f"{i:04d}")
            if kind == "function" and label in SIGNATURES:
                item.documentation = SIGNATURES[label][1]
            items.append(item)
        return T.CompletionList(is_incomplete=False, items=items)

    def location(doc: _Doc, occ: Occurrence) -> T.Location:
        return T.Location(uri=doc.uri, range=rng(doc, occ.span))

    @server.feature(T.TEXT_DOCUMENT_DEFINITION)
    def definition(ls, params: T.DefinitionParams):
        got = current(params.text_document.uri)
        if got is None:
            return None
        doc, an = got
        occ = an.at(*where(doc, params.position))
        decl = occ and an.declaration(occ.space, occ.name)
        return [location(doc, decl)] if decl else None

    @server.feature(T.TEXT_DOCUMENT_REFERENCES)
    def references(ls, params: T.ReferenceParams):
        got = current(params.text_document.uri)
        if got is None:
            return None
        doc, an = got
        occ = an.at(*where(doc, params.position))
        if occ is None:
            return None
        keep = params.context.include_declaration
        return [location(doc, o) for o in an.same(occ) if keep or not o.declaration]

    @server.feature(T.TEXT_DOCUMENT_PREPARE_RENAME)
    def prepare_rename(ls, params: T.PrepareRenameParams):
        got = current(params.text_document.uri)
        if got is None:
            return None
        doc, an = got
        occ = an.at(*where(doc, params.position))
        if occ is None:  # a keyword, a function, a number, white space: nothing to rename
            return None
        return T.PrepareRenamePlaceholder(range=rng(doc, occ.span), placeholder=occ.name)

    @server.feature(T.TEXT_DOCUMENT_RENAME, T.RenameOptions(prepare_provider=True))
    def rename(ls, params: T.RenameParams):
        got = current(params.text_document.uri)
        if got is None:
            return None
        doc, an = got
        occ = an.at(*where(doc, params.position))
        if occ is None:
            raise JsonRpcInvalidParams("only a param, let, profile, solid or surface name "
                                       "can be renamed")
        problem = rename_problem(an, occ, params.new_name)
        if problem:
            raise JsonRpcInvalidParams(problem)
        lines = lines_of(doc)
        edits = [T.TextEdit(range=rng(doc, o.span, lines), new_text=params.new_name)
                 for o in an.same(occ)]
        return T.WorkspaceEdit(changes={doc.uri: edits})

    symbol_kinds = {"param": T.SymbolKind.Variable, "let": T.SymbolKind.Constant,
                    "profile": T.SymbolKind.Struct, "solid": T.SymbolKind.Class,
                    "surface": T.SymbolKind.Class, "export": T.SymbolKind.File}

    @server.feature(T.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    def symbols(ls, params: T.DocumentSymbolParams):
        got = current(params.text_document.uri)
        if got is None or got[1].program is None:
            return None
        doc, an = got
        lines = lines_of(doc)
        out = []
        for st in an.program.statements:
            if isinstance(st, ast.Param):
                kind, detail = ("param" if st.overridable else "let"), _statement_text(an, st)
            elif isinstance(st, ast.ProfileDef):
                kind, detail = "profile", "closed" if st.closed else ""
            elif isinstance(st, ast.ShapeDef):
                kind, detail = st.kind, f"revolve {st.profile}"
            elif isinstance(st, ast.Export):
                kind, detail = "export", st.path
            else:
                continue
            name = st.name if kind != "export" else f"{st.name} → {st.path}"
            out.append(T.DocumentSymbol(
                name=name, kind=symbol_kinds[kind], detail=detail,
                range=rng(doc, st.span, lines), selection_range=rng(doc, st.name_span, lines)))
        return out

    @server.feature(T.TEXT_DOCUMENT_FORMATTING)
    async def formatting(ls, params: T.DocumentFormattingParams):
        from .fmt import format_source

        doc = docs.get(params.text_document.uri)
        if doc is None:
            return None
        try:
            source = Source.from_bytes(doc.text.encode("utf-8", "surrogatepass"),
                                       doc.path or doc.uri, doc.path)
            # off the request loop: a very long file takes seconds
            text = await asyncio.to_thread(format_source, source)
        except RsubError:
            return None  # a syntax error (shown as a diagnostic): nothing to format
        if text == source.text:
            return []
        lines = lines_of(doc)
        end = T.Position(len(lines) - 1, _units(lines[-1], len(lines[-1]), encoding()))
        return [T.TextEdit(range=T.Range(T.Position(0, 0), end), new_text=text)]

    return server
