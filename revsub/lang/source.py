"""Source text, locations and the one error type of revsub.

A `Span` is a half-open range of a `Source`: 1-based line and column of its first character and
of the character after its last one. Columns count characters (a tab is one column); the caret
display expands tabs to 8-column stops so it lines up with the printed line.
"""

from __future__ import annotations

import os
import unicodedata

from ..errors import RevsubError
from .records import field, record
from .vocabulary import MAX_FILE_BYTES

#: most diagnostics reported for one file: past it, one line says how many more there are
MAX_DIAGNOSTICS = 100
#: characters of a source line shown around the column of a diagnostic
ECHO_WIDTH = 100


@record(slots=True)
class Span:
    line: int
    column: int
    end_line: int
    end_column: int

    def join(self, other: Span) -> Span:
        """The smallest span covering self and other (other starts after self)."""
        return Span(self.line, self.column, other.end_line, other.end_column)


@record
class Source:
    """A decoded model: ``name`` as shown in messages, ``text`` with LF line ends, no BOM."""

    name: str
    text: str
    path: str | None = None
    lines: tuple[str, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "lines", tuple(self.text.split("\n")))

    def end_span(self) -> Span:
        """Where 'the end of the file' is shown: just after its last non-blank character."""
        for i in range(len(self.lines) - 1, -1, -1):
            stripped = self.lines[i].rstrip()
            if stripped:
                col = len(stripped) + 1
                return Span(i + 1, col, i + 1, col + 1)
        return Span(1, 1, 1, 2)

    @classmethod
    def from_bytes(cls, data: bytes, name: str, path: str | None = None) -> Source:
        """Decode a file's bytes: UTF-8, a leading byte-order mark dropped, CRLF read as LF.

        Raises RsubError (located) for a file over MAX_FILE_BYTES, invalid UTF-8, a NUL byte or
        a carriage return that does not end a line.
        """
        if len(data) > MAX_FILE_BYTES:
            raise _too_big(name, path, len(data))
        if data.startswith(b"\xef\xbb\xbf"):
            data = data[3:]
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            good = data[: exc.start].decode("utf-8", errors="replace")
            src = cls(name, good.replace("\r\n", "\n") + "?", path)
            span = _span_at(src, len(src.text) - 1)
            raise RsubError.at(
                src, span, f"the file is not valid UTF-8 text (byte 0x{data[exc.start]:02x})"
            ) from None
        text = text.replace("\r\n", "\n")
        src = cls(name, text, path)
        for bad, what in (("\x00", "a NUL byte"), ("\r", "a carriage return that ends no line")):
            i = text.find(bad)
            if i >= 0:
                raise RsubError.at(src, _span_at(src, i), f"{what} is not allowed in a model")
        return src

    @classmethod
    def from_file(cls, path: str) -> Source:
        """Read a model file (refusing one over the size limit before reading it)."""
        try:
            size = os.stat(path).st_size
            if size > MAX_FILE_BYTES:
                raise _too_big(path, path, size)
            with open(path, "rb") as fh:
                data = fh.read(MAX_FILE_BYTES + 1)
        except OSError as exc:
            raise RsubError.at(cls(path, "", path), None, f"cannot read: {exc.strerror}") from None
        return cls.from_bytes(data, path, path)


def _too_big(name: str, path: str | None, size: int) -> RsubError:
    return RsubError.at(
        Source(name, "", path),
        None,
        f"the file is {size:,} bytes, over the limit of {MAX_FILE_BYTES:,} bytes "
        f"({MAX_FILE_BYTES // 2**20} MiB)",
    )


def _span_at(src: Source, offset: int) -> Span:
    line = src.text.count("\n", 0, offset) + 1
    col = offset - (src.text.rfind("\n", 0, offset) + 1) + 1
    return Span(line, col, line, col + 1)


@record
class Diagnostic:
    """One problem: a message, and where it is (``span`` None: the whole file or no file)."""

    message: str
    source: Source | None = None
    span: Span | None = None

    def render(self) -> str:
        """``FILE:LINE:COL: error: MESSAGE``, the source line and a caret under the span.

        Everything that came from the model (the file name, names and paths quoted in the
        message, the source line) is shown with control and bidi characters escaped, so a model
        cannot drive the terminal; a long line is cut to a window around the column.
        """
        message = printable(self.message)
        if self.source is None:
            return f"error: {message}"
        name = printable(self.source.name)
        if self.span is None:
            return f"{name}: error: {message}"
        s = self.span
        head = f"{name}:{s.line}:{s.column}: error: {message}"
        if not 1 <= s.line <= len(self.source.lines):
            return head
        line = self.source.lines[s.line - 1]
        stop_col = s.end_column if s.end_line == s.line else len(line) + 1
        stop_col = max(stop_col, s.column + 1)
        # a window of the line around the span (an 80 KB line must not be echoed whole)
        lo = max(0, s.column - 1 - ECHO_WIDTH // 2)
        hi = min(len(line), max(stop_col - 1, s.column) + ECHO_WIDTH // 2)
        # control characters (a NUL, a stray CR, bidi overrides) are shown as '?' so the caret
        # stays aligned and the terminal is not driven by the model
        raw = "".join(ch if ch == "\t" or _shows(ch) else "?" for ch in line[lo:hi])
        pre, post = ("..." if lo > 0 else ""), ("..." if hi < len(line) else "")
        shown = pre + raw.expandtabs(8) + post
        start = len(pre) + len(raw[: s.column - 1 - lo].expandtabs(8))
        stop = len(pre) + len(raw[: min(stop_col - 1, hi) - lo].expandtabs(8))
        width = max(stop - start, 1)
        return f"{head}\n{shown}\n{' ' * start}^{'~' * (width - 1)}"


def _shows(ch: str) -> bool:
    """Whether a character is shown as itself: printable and not a format (bidi) character."""
    return ch.isprintable() and unicodedata.category(ch) != "Cf"


def printable(text: str) -> str:
    """``text`` with every control, format (bidi override, zero-width) and separator character
    other than a space escaped as ``\\xNN`` or ``\\uNNNN``: safe to print on a terminal."""
    if text.isascii() and text.isprintable():
        return text
    out = []
    for ch in text:
        if ch == " " or _shows(ch):
            out.append(ch)
        elif ord(ch) < 0x100:
            out.append(f"\\x{ord(ch):02x}")
        elif ord(ch) < 0x10000:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(f"\\U{ord(ch):08x}")
    return "".join(out)


class RsubError(RevsubError):
    """A problem with a model: one or more located diagnostics.

    ``diagnostics`` keeps them in source order; ``str()`` renders them all, one block each
    (at most MAX_DIAGNOSTICS, then a line saying how many more there are).
    """

    def __init__(self, diagnostics, *, more: int = 0):
        self.diagnostics: tuple[Diagnostic, ...] = tuple(diagnostics)
        self.more = more
        super().__init__(self.render())

    @classmethod
    def at(cls, source: Source | None, span: Span | None, message: str) -> RsubError:
        return cls([Diagnostic(message, source, span)])

    @property
    def message(self) -> str:
        return self.diagnostics[0].message

    @property
    def span(self) -> Span | None:
        return self.diagnostics[0].span

    def render(self) -> str:
        text = "\n".join(d.render() for d in self.diagnostics)
        if self.more:
            text += f"\n... and {self.more:,} more error{'s' if self.more > 1 else ''}"
        return text


class Diagnostics:
    """The collector of one run's diagnostics: every pass adds to it, `raise_if_any` raises
    them together in source order (at most MAX_DIAGNOSTICS of them rendered).

    ``origins``: for each overridden param, how the user gave its value (``"-D r=-5"``); a
    diagnostic added with ``causes`` (the overridden params its value depends on) starts with
    those origins, so that the user sees which override caused it.
    """

    def __init__(self, source: Source, origins: dict[str, str] | None = None):
        self.source = source
        self.items: list[Diagnostic] = []
        self.origins = dict(origins or {})
        self._seen: set[tuple] = set()

    def add(self, span: Span | None, message: str, causes=()) -> None:
        named = [self.origins[c] for c in sorted(causes) if c in self.origins]
        if named:
            message = f"{', '.join(named)}: {message}"
        key = (span, message)
        if key in self._seen:  # one cause, one diagnostic
            return
        self._seen.add(key)
        self.items.append(Diagnostic(message, self.source, span))

    def __bool__(self) -> bool:
        return bool(self.items)

    @property
    def full(self) -> bool:
        """Whether as many diagnostics as are shown are in: work that only improves a message
        (a "did you mean") can be skipped for the rest."""
        return len(self.items) >= MAX_DIAGNOSTICS

    def raise_if_any(self) -> None:
        if self.items:
            key = lambda d: (d.span.line, d.span.column) if d.span else (0, 0)  # noqa: E731
            ordered = sorted(self.items, key=key)
            shown = ordered[:MAX_DIAGNOSTICS]
            raise RsubError(shown, more=len(ordered) - len(shown))


#: longest name for which "did you mean" looks for a close match
_SUGGEST_LENGTH = 64
#: most candidates compared in full for one suggestion
_SUGGEST_CANDIDATES = 2000


def suggest(name: str, candidates) -> str:
    """A `` (did you mean 'x'?)`` suffix (x: `closest`), or ""."""
    best = closest(name, candidates)
    return f" (did you mean '{printable(best)}'?)" if best is not None else ""


def closest(name: str, candidates) -> str | None:
    """The candidate most like ``name``, or None.

    The same choice as ``difflib.get_close_matches(name, candidates, n=1, cutoff=0.6)``, at
    O(number of candidates) for a name of bounded length: difflib's O(1) and O(length) upper
    bounds discard most candidates before its ratio, and at most _SUGGEST_CANDIDATES are
    compared in full.
    """
    import difflib

    if not name or len(name) > _SUGGEST_LENGTH:
        return ""
    best = None  # (score, candidate): the highest score, ties to the larger name, as difflib
    matcher = difflib.SequenceMatcher()
    matcher.set_seq2(name)
    compared = 0
    for cand in candidates:
        if not isinstance(cand, str):
            continue
        matcher.set_seq1(cand)
        floor = 0.6 if best is None else best[0]
        if matcher.real_quick_ratio() < floor or matcher.quick_ratio() < floor:
            continue
        score = matcher.ratio()
        if score >= 0.6 and (best is None or (score, cand) > best):
            best = (score, cand)
        compared += 1
        if compared >= _SUGGEST_CANDIDATES:
            break
    return best[1] if best else None
