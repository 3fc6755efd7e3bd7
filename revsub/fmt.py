"""`revsub fmt`: the one canonical layout of a `.rsub` file (docs/editors.md, "Formatting").

The layout is decided by generic rules over lark's concrete syntax tree (the grammar's own
rules, every token kept) and the comments lark's lexer sees, so that syntax added to the
grammar later is formatted sensibly without a rule of its own:

- each statement (a child of ``start``) on its own line; each child of a rule between ``{`` and
  ``}`` on its own line, indented by four spaces per block; ``}`` on its own line (``{}`` when
  the block is empty);
- one space between tokens, except: none after ``(`` and before ``)`` or ``,``; none between a
  function and its ``(``; none after a prefix operator (an operator with no operand before it
  in its rule: unary ``-``); so binary operators and ``=`` have a space on each side;
- no wrapping: a statement is on one line however long (a block's items are on lines of their
  own); a line is broken inside a statement only where a comment stands, and the rest of the
  statement continues one level deeper;
- comments stay where they are: an end-of-line comment after the same token, an own-line comment
  on its own line before the same token, at the indentation of what follows; the trailing
  comments of consecutive lines of one block start in one column: the first multiple of 8 at
  least two spaces after the longest of those lines, and at least column 25; an own-line
  comment that continues an end-of-line comment (the next line, in its column) stays in that
  column;
- blank lines between statements, items and comments are kept, at most one in a row, none at the
  start or end of the file or of a block; the file ends with one line end.

The formatted text is checked before it is returned: it must parse into the same AST as the
input (spans aside), or `format_source` raises InternalError instead of changing the model.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from functools import cache
from typing import TYPE_CHECKING

from .errors import InternalError
from .lang import records
from .lang.fastparse import paused_gc
from .lang.parser import grammar_text, parse
from .lang.source import Source, Span

if TYPE_CHECKING:
    from lark import Lark, Token

__all__ = ["INDENT", "concrete", "format_source", "format_text", "layout", "run", "strip_spans"]

INDENT = "    "
#: trailing comments start at a multiple of this column (0-based), so that one longer line
#: seldom moves the comments of its neighbours, and never before COMMENT_COLUMN
COMMENT_STOP = 8
COMMENT_COLUMN = 24
#: brackets and separators that have their own spacing rules; other punctuation is an operator
_OPEN, _CLOSE = {"LPAR", "LSQB"}, {"RPAR", "RSQB"}
_OPERATOR_CHARS = set("+-*/^&|<>=!%~@")


class _Comments(threading.local):
    sink: list | None = None


_comments = _Comments()


def _collect(tok: Token) -> Token:
    if _comments.sink is not None:
        _comments.sink.append(tok)
    return tok


@cache
def _cst() -> Lark:
    """lark's parser of the grammar that builds the concrete tree (no transformer) and hands
    every comment to `_collect`."""
    from lark import Lark

    return Lark(grammar_text(), parser="lalr", lexer="contextual", keep_all_tokens=True,
                maybe_placeholders=False, lexer_callbacks={"COMMENT": _collect})


@dataclass(eq=False)
class _Tok:
    tok: Token
    #: depth of the structural line this token starts, or None (it continues a line)
    brk: int | None = None
    close: bool = False  # the ``}`` of a block
    empty: bool = False  # the ``}`` right after its ``{``
    prefix: bool = False  # a prefix operator
    blank: bool = False  # a blank line before it in the source
    leading: list = field(default_factory=list)  # [(text, blank before)]
    trailing: list = field(default_factory=list)  # [text, continuation texts...]


@dataclass(eq=False)
class _Line:
    depth: int
    text: str
    group: int
    comments: list = field(default_factory=list)
    own_comment: bool = False  # a line that is only a comment
    blank_before: bool = False
    opener: bool = False  # ends with '{'


def _is_operator(tok: Token) -> bool:
    return tok.type not in ("STRING", "COMMENT") and bool(tok) and set(tok) <= _OPERATOR_CHARS


def _flatten(tree) -> list[_Tok]:
    """The tokens in order, each with its structural line break and prefix flag (iterative:
    the tree is as deep as the parentheses)."""
    from lark import Token

    out: list[_Tok] = []
    stack = [(tree, 0, None, False, False)]  # node, depth, break, close, prefix
    while stack:
        node, depth, brk, close, prefix = stack.pop()
        if isinstance(node, Token):
            out.append(_Tok(node, brk, close, prefix=prefix and not close,
                            empty=close and prefix))
            continue
        kids = node.children
        plan = []
        if node.data == "start":
            plan = [(k, 0, 0, False, False) for k in kids]
        else:
            inside = False
            operand_seen = False
            for i, k in enumerate(kids):
                first = brk if i == 0 else None
                is_tok = isinstance(k, Token)
                op = is_tok and _is_operator(k)
                if is_tok and k.type == "LBRACE":
                    inside = True
                    plan.append((k, depth, first, False, False))
                elif is_tok and k.type == "RBRACE":
                    inside = False
                    before = kids[i - 1] if i else None
                    empty = isinstance(before, Token) and before.type == "LBRACE"
                    plan.append((k, depth, depth, True, empty))  # (prefix slot: empty)
                elif inside:
                    plan.append((k, depth + 1, depth + 1, False, False))
                else:
                    plan.append((k, depth, first, False, op and not operand_seen))
                if not op:
                    operand_seen = True
        stack.extend(reversed(plan))
    return out


def _attach(toks: list[_Tok], comments: list) -> list:
    """Hang every comment on a token (end-of-line: the last token before it on its line;
    own-line: the next token) and note blank lines; returns the comments after the last token."""
    starts = [(t.tok.line, t.tok.column) for t in toks]
    end_of_file: list = []
    prev_line = 0  # last source line of the element before (token or comment)
    last_trailing = None  # (token index, line, column) of the last end-of-line comment
    ci = 0
    for i in range(len(toks) + 1):
        # the comments before token i
        limit = starts[i] if i < len(toks) else (float("inf"), 0)
        while ci < len(comments) and (comments[ci].line, comments[ci].column) < limit:
            c = comments[ci]
            ci += 1
            text = str(c).rstrip()
            if i > 0 and toks[i - 1].tok.end_line == c.line:
                toks[i - 1].trailing.append(text)
                last_trailing = (i, c.line, c.column)
            elif last_trailing and last_trailing[0] == i and last_trailing[1] == c.line - 1 \
                    and last_trailing[2] == c.column and c.column > 1:
                toks[i - 1].trailing.append(text)  # continues the comment above, in its column
                last_trailing = (i, c.line, c.column)
            else:
                blank = prev_line > 0 and c.line - prev_line >= 2
                (toks[i].leading if i < len(toks) else end_of_file).append((text, blank))
                last_trailing = None
            prev_line = c.line
        if i < len(toks):
            t = toks[i]
            t.blank = prev_line > 0 and t.tok.line - prev_line >= 2
            prev_line = t.tok.end_line
    return end_of_file


def _gap(a: _Tok, b: _Tok) -> str:
    ta, tb = a.tok.type, b.tok.type
    if ta in _OPEN or tb in _CLOSE or tb == "COMMA" or a.prefix:
        return ""
    if tb in _OPEN and ta == "FUNC":
        return ""
    if ta == "LBRACE" and tb == "RBRACE":
        return ""
    return " "


def _lines(toks: list[_Tok], end_comments: list) -> list[_Line]:
    lines: list[_Line] = []
    group = 0
    cur: _Line | None = None
    stmt_depth = 0
    prev: _Tok | None = None
    force = False  # the current line ended with a comment: the next token starts a new line

    def blank_ok() -> bool:
        return bool(lines) and not lines[-1].opener

    def new_line(depth: int, blank: bool) -> _Line:
        nonlocal cur, group
        blank = blank and blank_ok()
        group += blank  # a blank line ends a run of aligned comments
        cur = _Line(depth, "", group, blank_before=blank)
        lines.append(cur)
        return cur

    def comment_lines(items, depth: int, blanks: bool) -> None:
        nonlocal group
        for text, blank in items:
            group += 1  # an own-line comment ends a run of aligned comments
            line = new_line(depth, blanks and blank)
            line.text, line.own_comment = text, True
            group += 1

    for t in toks:
        # an empty block stays '{}' unless a comment stands inside it
        structural = t.brk is not None and not (t.empty and not force and not t.leading)
        if t.leading:
            if structural:
                depth = t.brk + 1 if t.close else t.brk
            else:
                depth = stmt_depth + 1
            comment_lines(t.leading, depth, structural)
        if structural:
            if t.close:
                group += 1
            new_line(t.brk, t.blank and not t.close)
            stmt_depth = t.brk
        elif cur is None or force or t.leading:
            new_line(stmt_depth + 1, False)  # a statement continued after a comment
        elif prev is not None:
            cur.text += _gap(prev, t)
        cur.text += str(t.tok)
        force = False
        if t.tok.type == "LBRACE" and t is not toks[-1]:
            cur.opener = True
            group += 1
        if t.trailing:
            cur.comments = list(t.trailing)
            force = True
        prev = t
    if end_comments:
        comment_lines(end_comments, 0, True)
    return lines


def _render(lines: list[_Line]) -> str:
    width = {}
    for ln in lines:
        if ln.comments:
            w = len(INDENT) * ln.depth + len(ln.text) + 2
            width[ln.group] = max(width.get(ln.group, 0), w)
    out: list[str] = []
    for ln in lines:
        if ln.blank_before:
            out.append("")
        code = INDENT * ln.depth + ln.text
        if ln.comments:
            col = max(COMMENT_COLUMN, -(-width[ln.group] // COMMENT_STOP) * COMMENT_STOP)
            out.append(code + " " * (col - len(code)) + ln.comments[0])
            out.extend(" " * col + c for c in ln.comments[1:])
        else:
            out.append(code)
    return "\n".join(out) + "\n" if out else ""


def concrete(text: str):
    """lark's concrete tree of a text that parses (every token kept) and its comments
    (lark Tokens of type COMMENT, in order)."""
    sink: list = []
    _comments.sink = sink
    try:
        tree = _cst().parse(text)
    finally:
        _comments.sink = None
    return tree, sorted(sink, key=lambda c: (c.line, c.column))


def layout(tree, comments) -> str:
    """The canonical text of a lark concrete tree (every token kept) and its comments in order:
    the generic rules alone, for this grammar or any grammar that extends it."""
    toks = _flatten(tree)
    end_comments = _attach(toks, comments)
    return _render(_lines(toks, end_comments))


def format_source(source: Source) -> str:
    """The canonical text of ``source``. Raises RsubError (located) for a syntax error, and
    InternalError if the formatted text would not parse into the same AST."""
    program = parse(source)  # the user's errors, in the user's words, and the limits
    with paused_gc():  # many small objects, no cycles: the collector would only slow it down
        tree, comments = concrete(source.text)
        text = layout(tree, comments)
        del tree
    try:
        again = parse(Source(source.name, text, source.path))
    except Exception as exc:  # a formatter bug must never hand on a broken model
        raise InternalError(f"fmt: the formatted text of {source.name} does not parse: {exc}"
                            ) from exc
    if strip_spans(again) != strip_spans(program):
        raise InternalError(f"fmt: the formatted text of {source.name} is a different model")
    return text


def format_text(text: str, name: str = "<text>") -> str:
    """`format_source` of a text."""
    return format_source(Source(name, text))


def strip_spans(node):
    """``node`` (an AST) as nested tuples without its spans: equal for the same program
    (iterative: the tree is as deep as the parentheses)."""
    done: list = []
    stack: list = [(node, False)]
    while stack:
        x, built = stack.pop()
        if built:  # x = (tag, number of children): fold the last children into a tuple
            tag, n = x
            kids = done[len(done) - n:] if n else []
            del done[len(done) - n:]
            done.append((*tag, *kids))
        elif isinstance(x, Span):  # a span held in a tuple (an operator's, say)
            done.append(None)
        elif records.is_record(x) and not isinstance(x, type):
            kept = [f.name for f in records.fields(x) if not f.name.endswith("span")]
            stack.append(((("node", type(x).__name__, *kept), len(kept)), True))
            stack.extend((getattr(x, k), False) for k in reversed(kept))
        elif isinstance(x, tuple | list):
            stack.append(((("seq",), len(x)), True))
            stack.extend((v, False) for v in reversed(x))
        else:
            done.append(x)
    return done[0]


def run(files, *, check: bool = False, write: bool = False, out=None, err=None) -> int:
    """`revsub fmt FILE... [--check | --write]`: exit status 0 (all formatted, or written), 1
    (``check``: some file would change; each is named), 2 (some file could not be read or has a
    syntax error: its located error is printed and the file left as it is; the others are
    still formatted)."""
    import os
    import sys

    from .export.files import write_atomic
    from .lang.source import RsubError, printable

    out = out or sys.stdout
    err = err or sys.stderr
    status = 0
    for path in files:
        try:
            source = Source.from_file(path)
            text = format_source(source)
        except RsubError as exc:
            print(exc.render(), file=err)
            status = 2
            continue
        if check:
            if text != source.text:
                print(f"would reformat {printable(path)}", file=out)
                status = max(status, 1)
        elif write:
            if text != source.text:
                data = text.encode("utf-8")
                # through a symbolic link to the file itself, which keeps its mode
                write_atomic(os.path.realpath(path), lambda fh, data=data: fh.write(data))
                print(f"reformatted {printable(path)}", file=err)
        else:
            out.write(text)
    return status
