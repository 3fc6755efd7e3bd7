"""Profile items from an SVG path (contract 7.1: ``svg "FILE.svg" [path "ID"] [scale E]
[move (X, Z)] [tolerance E]``). User-facing rules: docs/svg.md.

`read_svg_items` reads one path of an SVG file (a ``<path>``, ``<rect>``, ``<circle>``,
``<ellipse>``, ``<line>``, ``<polyline>`` or ``<polygon>``) with the transforms of the element and
of its ancestors, maps SVG (x, y) to the profile's (x, z) = (x, −y), then ``scale``, then
``move``, and returns it as profile items in path order:

- `SvgCorner` (x, z): a point the profile passes through with a corner: the ends of straight
  segments and arcs, and the ends of Bézier runs that do not join smoothly;
- `SvgArc` (cx, cz, r, start_deg, end_deg): an exact circular arc (an SVG ``A`` whose image is
  a circle, a ``<circle>``, a rounded ``<rect>``'s corners), always between two corners;
- `SvgThrough` (points): points the limit curve passes through, strictly between two corners
  (or, for a closed path made only of smoothly joined Béziers, all around it).

Béziers (quadratic ones raised to cubics, elliptical arcs converted to cubics first) become
through points whose *measured* deviation is within the tolerance. The geometry measured is the
one revsub builds for a free stretch between two corners: the control polygon
[C0, C0, C0, u1, …, uk, C1, C1, C1] with tension 1 and the interpolating end rule, where the
u_i come from `revsub.kernel.interpolate.solve_through` so that the limit passes through the
points (a closed stretch: the closed polygon of the u_i). Its limit is sampled exactly
(`subdivide_curve`, then the limit masks of `limit_curve`) at `MEASURE_LEVEL` and compared with
the Bézier both ways: every limit sample's closest point on its Bézier (Gauss–Newton from the
arc-length guess) and every dense Bézier sample's distance to the limit polyline. A span over
the tolerance gets a new point at its arc-length midpoint, and the stretch is solved again.

The file is read without following a symbolic link (O_NOFOLLOW), only if it is a regular file
within `MAX_FILE_BYTES`, and parsed by defusedxml with entities and external references
forbidden (no entity expansion, no DTD fetching).

Imports only numpy, the kernel and the language's vocabulary and messages.
"""

from __future__ import annotations

import errno
import itertools
import math
import os
import re
import stat
from dataclasses import dataclass, field

import numpy as np

from .kernel.curve import limit_masks, subdivide_curve
from .kernel.interpolate import solve_through
from .lang.source import printable, suggest
from .lang.vocabulary import MAX_FILE_BYTES, MAX_POINTS

#: the largest coordinate magnitude accepted, in the SVG file and in model units (as the model's)
MAX_COORDINATE = 1e12
#: most segments of one path (a corner costs three control points of MAX_POINTS)
MAX_SEGMENTS = MAX_POINTS // 3
#: most through points one path may need
MAX_THROUGH = 20_000
#: rounds of measuring and adding points before a Bézier is given up
MAX_ROUNDS = 40
#: the default tolerance, relative to the largest side of the path's bounding box
DEFAULT_RELATIVE_TOLERANCE = 1e-3
#: the smallest tolerance accepted, relative to the same size (the solver's residual is 1e-9)
MIN_RELATIVE_TOLERANCE = 1e-7
#: Béziers whose tangents at a join differ by at most this are one smooth (C2) stretch
SMOOTH_ANGLE_DEG = 0.1
#: an elliptical arc whose two semi-axes (after every transform) differ by at most this, relative,
#: is a circle
CIRCLE_RTOL = 1e-9
#: subdivision level at which the limit is sampled for measuring (32 samples a span)
MEASURE_LEVEL = 5
#: accept a span when its measured deviation is within this share of the tolerance (the samples
#: are 1/32 of a span apart: the margin covers what lies between them)
MARGIN = 0.99
#: Bézier samples per span for the distance from the Bézier to the limit
BEZIER_SAMPLES = 16
#: arc-length table of a Bézier: samples per segment
_TABLE = 64

SVG_NS = "http://www.w3.org/2000/svg"
SHAPES = ("path", "rect", "circle", "ellipse", "line", "polyline", "polygon")
#: containers whose content is not drawn (kept for selection by id)
_UNRENDERED = frozenset(("defs", "symbol", "clipPath", "mask", "marker", "pattern"))
#: elements whose content is never geometry
_SKIPPED = frozenset(("metadata", "title", "desc", "style", "script", "foreignObject", "text",
                      "image", "use", "switch_fallback"))


class SvgError(ValueError):
    """An SVG file that cannot become profile items; the message is plain English."""


@dataclass(frozen=True)
class SvgCorner:
    """A point (x, z) the profile passes through with a corner."""

    x: float
    z: float


@dataclass(frozen=True)
class SvgArc:
    """An exact circular arc: centre (cx, cz), radius r, from start_deg to end_deg (degrees,
    counter-clockwise from +x in the (x, z) plane; counter-clockwise if end_deg > start_deg),
    0 < |end_deg − start_deg| ≤ 360. Its ends are the corners before and after it."""

    cx: float
    cz: float
    r: float
    start_deg: float
    end_deg: float


@dataclass(frozen=True)
class SvgThrough:
    """Points ((x, z), ...) the limit curve passes through, in path order, strictly between the
    corners before and after the item (all around, for a closed path without corners)."""

    points: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class SvgProfile:
    """A path as profile items.

    items: SvgCorner / SvgArc / SvgThrough in path order; consecutive items share their end
    points (an arc's ends are the corners next to it). A closed profile lists its first corner
    once (it starts at a corner whenever it has one). closed: the path was closed (``Z``, or it
    ends where it starts). ids: the ids of every path of the file, in document order. bbox:
    (xmin, zmin, xmax, zmax) of the exact path in model units. tolerance: the one used (model
    units); deviation: the largest measured distance between a Bézier and the limit curve
    through its points (0.0 without Béziers). path_id: the id of the path read (None if it has
    none). mm_per_unit: millimetres per user unit that the document declares (its width or
    height in physical units over its viewBox), or None; revsub does not apply it.
    """

    items: tuple
    closed: bool
    ids: tuple[str, ...]
    bbox: tuple[float, float, float, float]
    tolerance: float
    deviation: float
    path_id: str | None = None
    mm_per_unit: float | None = None
    through_count: int = field(default=0)


# ---------------------------------------------------------------------------------------------
# Reading the file
# ---------------------------------------------------------------------------------------------


def _read_bytes(path: str, name: str) -> bytes:
    """The file's bytes: never through a symbolic link, only a regular file within the limit."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    flags |= getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    try:
        if not hasattr(os, "O_NOFOLLOW") and os.path.islink(path):
            raise OSError(errno.ELOOP, "symbolic link")
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise SvgError(f"cannot find the SVG file {name}") from None
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise SvgError(f"the SVG file {name} is a symbolic link: revsub does not follow links "
                           "named by a model; name the file itself") from None
        raise SvgError(f"cannot open the SVG file {name}: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise SvgError(f"the SVG file {name} is a folder, not a file")
        if not stat.S_ISREG(st.st_mode):
            raise SvgError(f"the SVG file {name} is not a regular file")
        if st.st_size > MAX_FILE_BYTES:
            raise SvgError(f"the SVG file {name} has {st.st_size:,} bytes, over the limit of "
                           f"{MAX_FILE_BYTES:,}")
        chunks, total = [], 0
        while total <= MAX_FILE_BYTES:
            chunk = os.read(fd, min(1 << 20, MAX_FILE_BYTES + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > MAX_FILE_BYTES:
            raise SvgError(f"the SVG file {name} has more than {MAX_FILE_BYTES:,} bytes, the limit")
        return b"".join(chunks)
    except OSError as e:
        raise SvgError(f"cannot read the SVG file {name}: {e.strerror}") from None
    finally:
        os.close(fd)


def _parse_xml(data: bytes, name: str):
    """The root element, parsed with entities, DTD fetching and external references refused."""
    try:
        from defusedxml import ElementTree as defused
        from defusedxml.common import (
            DefusedXmlException,
            EntitiesForbidden,
            ExternalReferenceForbidden,
        )
    except ImportError:  # a core dependency; only a broken installation lacks it
        raise SvgError("reading SVG files needs the Python package defusedxml "
                       "(pip install defusedxml)") from None
    from xml.etree.ElementTree import ParseError

    try:
        root = defused.fromstring(data, forbid_dtd=False, forbid_entities=True,
                                  forbid_external=True)
    except EntitiesForbidden:
        raise SvgError(f"the SVG file {name} declares XML entities (<!ENTITY ...>); revsub does "
                       "not expand entities (they can grow without bound or read other files): "
                       "save it without them (for example as Inkscape's Plain SVG)") from None
    except ExternalReferenceForbidden:
        raise SvgError(f"the SVG file {name} refers to an external resource; revsub reads "
                       "nothing but the file itself") from None
    except DefusedXmlException as e:
        raise SvgError(f"the SVG file {name} uses an XML feature revsub refuses: {e}") from None
    except ParseError as e:
        line, col = getattr(e, "position", (0, 0))
        why = str(e).split(":")[0]
        raise SvgError(f"the SVG file {name} is not well-formed XML ({why}, line {line}, "
                       f"column {col + 1})") from None
    except (ValueError, RecursionError) as e:
        raise SvgError(f"the SVG file {name} cannot be read as XML: {e}") from None
    ns, local = _split_tag(root.tag)
    if local != "svg" or ns not in ("", SVG_NS):
        raise SvgError(f"{name} is not an SVG file: its root element is "
                       f"<{printable(local)}>, not <svg>")
    return root


def _split_tag(tag) -> tuple[str, str]:
    if not isinstance(tag, str):  # comments and processing instructions
        return "#", ""
    if tag.startswith("{"):
        ns, _, local = tag[1:].partition("}")
        return ns, local
    return "", tag


# ---------------------------------------------------------------------------------------------
# Numbers, lengths and transforms
# ---------------------------------------------------------------------------------------------

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_SEP = re.compile(r"[\s,]*")
#: CSS units in user units (px) at 96 per inch
_UNITS = {"": 1.0, "px": 1.0, "in": 96.0, "cm": 96.0 / 2.54, "mm": 96.0 / 25.4,
          "pt": 96.0 / 72.0, "pc": 16.0, "q": 96.0 / 101.6}
_LENGTH = re.compile(r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([a-zA-Z%]*)\s*")
_TRANSFORM = re.compile(r"\s*,?\s*(matrix|translate|scale|rotate|skewX|skewY)\s*\(([^()]*)\)")


def _finite(value: float, what: str) -> float:
    if not math.isfinite(value) or abs(value) > MAX_COORDINATE:
        raise SvgError(f"{what}: the number {value:g} is out of range (at most "
                       f"{MAX_COORDINATE:g} in magnitude)")
    return value


def _numbers(text: str, what: str) -> list[float]:
    out, pos, n = [], 0, len(text)
    while True:
        pos = _SEP.match(text, pos).end()
        if pos >= n:
            return out
        m = _NUMBER.match(text, pos)
        if not m:
            raise SvgError(f"{what}: cannot read a number at {printable(text[pos:pos + 12])!r}")
        out.append(_finite(float(m.group()), what))
        pos = m.end()


def _length(elem, attr: str, what: str, default: float | None = 0.0) -> float | None:
    """An attribute's length in user units (CSS units at 96 per inch)."""
    text = elem.get(attr)
    if text is None or not text.strip():
        return default
    m = _LENGTH.fullmatch(text)
    unit = m.group(2).lower() if m else None
    if not m or unit not in _UNITS:
        if m and unit == "%":
            raise SvgError(f"{what}: the {attr} {printable(text)!r} is a percentage, which "
                           "depends on the viewport: give it in user units")
        raise SvgError(f"{what}: cannot read the {attr} {printable(text)!r} as a length")
    return _finite(float(m.group(1)) * _UNITS[unit], what)


def _physical_mm(text: str | None) -> float | None:
    """A width or height in millimetres if it has a physical unit, else None."""
    if not text:
        return None
    m = _LENGTH.fullmatch(text)
    if not m or m.group(2).lower() not in ("mm", "cm", "in", "pt", "pc", "q"):
        return None
    return float(m.group(1)) * _UNITS[m.group(2).lower()] * 25.4 / 96.0


IDENTITY = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)


def _compose(m, n):
    """The SVG matrix (a, b, c, d, e, f) of applying n, then m."""
    a, b, c, d, e, f = m
    a2, b2, c2, d2, e2, f2 = n
    return (a * a2 + c * b2, b * a2 + d * b2, a * c2 + c * d2, b * c2 + d * d2,
            a * e2 + c * f2 + e, b * e2 + d * f2 + f)


def _transform(text: str | None, what: str):
    """The matrix of a transform attribute (its list applied right to left)."""
    if text is None or not text.strip():
        return IDENTITY
    out, pos = IDENTITY, 0
    text = text.strip()
    while pos < len(text):
        m = _TRANSFORM.match(text, pos)
        if not m:
            raise SvgError(f"{what}: cannot read the transform {printable(text)!r}")
        kind, args = m.group(1), _numbers(m.group(2), what)
        pos = m.end()
        counts = {"matrix": (6,), "translate": (1, 2), "scale": (1, 2), "rotate": (1, 3),
                  "skewX": (1,), "skewY": (1,)}[kind]
        if len(args) not in counts:
            raise SvgError(f"{what}: {kind}() takes {' or '.join(map(str, counts))} numbers, "
                           f"got {len(args)} in {printable(text)!r}")
        if kind == "matrix":
            step = tuple(args)
        elif kind == "translate":
            step = (1.0, 0.0, 0.0, 1.0, args[0], args[1] if len(args) > 1 else 0.0)
        elif kind == "scale":
            sy = args[1] if len(args) > 1 else args[0]
            step = (args[0], 0.0, 0.0, sy, 0.0, 0.0)
        elif kind == "rotate":
            c, s = _cos_sin_deg(args[0])
            step = (c, s, -s, c, 0.0, 0.0)
            if len(args) == 3:
                cx, cy = args[1], args[2]
                step = _compose(_compose((1.0, 0.0, 0.0, 1.0, cx, cy), step),
                                (1.0, 0.0, 0.0, 1.0, -cx, -cy))
        elif kind == "skewX":
            step = (1.0, 0.0, _tan_deg(args[0], what), 1.0, 0.0, 0.0)
        else:
            step = (1.0, _tan_deg(args[0], what), 0.0, 1.0, 0.0, 0.0)
        out = _compose(out, step)
    return out


def _cos_sin_deg(deg: float) -> tuple[float, float]:
    """cos and sin of an angle in degrees, exact at multiples of 90° (a rotate(90) stays exact)."""
    q, r = divmod(deg, 90.0)
    if r == 0.0:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(q) % 4]
    a = math.radians(deg)
    return math.cos(a), math.sin(a)


def _tan_deg(deg: float, what: str) -> float:
    if abs(math.remainder(deg, 180.0)) >= 89.999999:
        raise SvgError(f"{what}: a skew of {deg:g}° is degenerate")
    return math.tan(math.radians(deg))


# ---------------------------------------------------------------------------------------------
# Elements → SVG segments (user units, before any transform)
# ---------------------------------------------------------------------------------------------
# A segment is ("L", p0, p1), ("C", p0, p1, p2, p3) or ("A", p0, rx, ry, phi_deg, large, sweep,
# p1), each point a (x, y) tuple, with the command it came from for messages.


class _PathData:
    """The scanner of a ``d`` attribute (SVG 1.1 path grammar, flags without separators)."""

    def __init__(self, text: str, what: str):
        self.text, self.what, self.pos, self.n = text, what, 0, len(text)

    def skip(self):
        self.pos = _SEP.match(self.text, self.pos).end()

    def at_number(self) -> bool:
        self.skip()
        return self.pos < self.n and (self.text[self.pos] in "+-.0123456789")

    def number(self) -> float:
        self.skip()
        m = _NUMBER.match(self.text, self.pos)
        if not m:
            raise self.error("a number")
        self.pos = m.end()
        return _finite(float(m.group()), self.what)

    def flag(self) -> bool:
        self.skip()
        if self.pos < self.n and self.text[self.pos] in "01":
            self.pos += 1
            return self.text[self.pos - 1] == "1"
        raise self.error("an arc flag (0 or 1)")

    def error(self, wanted: str) -> SvgError:
        got = self.text[self.pos:self.pos + 12] or "the end"
        return SvgError(f"{self.what}: expected {wanted} at character {self.pos + 1} of its d "
                        f"attribute, found {printable(got)!r}")


def _parse_d(text: str, what: str):
    """(segments, closed) of one ``d`` attribute; refuses a second subpath."""
    sc = _PathData(text, what)
    segs: list[tuple] = []
    closed = False
    start = cur = None
    last_ctrl = None  # (kind, point): the previous C/S or Q/T control point, for S and T
    subpath_at = None  # character where the drawn subpath began
    cmd = None
    while True:
        sc.skip()
        if sc.pos >= sc.n:
            break
        ch = sc.text[sc.pos]
        if ch.isalpha():
            cmd = ch
            cmd_pos = sc.pos
            sc.pos += 1
            if cmd not in "MmZzLlHhVvCcSsQqTtAa":
                raise SvgError(f"{what}: unknown path command {printable(cmd)!r} at character "
                               f"{cmd_pos + 1} of its d attribute")
        elif cmd is None:
            raise sc.error("a command (M)")
        elif cmd in "Zz":
            raise sc.error("a command")
        else:
            cmd_pos = sc.pos  # an implicit repetition of the command
        rel = cmd.islower()
        up = cmd.upper()
        if up == "M":
            p = (sc.number(), sc.number())
            if rel and cur is not None:
                p = (cur[0] + p[0], cur[1] + p[1])
            if segs and subpath_at is not None:
                _second_subpath(what, cmd_pos)
            start = cur = p
            subpath_at = None
            closed = False
            cmd = "l" if rel else "L"  # further pairs are line-tos
            last_ctrl = None
            continue
        if cur is None:
            raise SvgError(f"{what}: its d attribute must begin with M, not "
                           f"{printable(ch)!r}")
        if up == "Z":
            if subpath_at is None and not segs:
                continue  # "M x y Z": nothing drawn
            if closed:
                continue
            segs.append(("L", cur, start, cmd_pos))
            cur = start
            closed = True
            last_ctrl = None
            continue
        if closed:  # drawing after Z: a new subpath from the start point
            _second_subpath(what, cmd_pos)
        if subpath_at is None:
            if segs:
                _second_subpath(what, cmd_pos)
            subpath_at = cmd_pos

        if up == "L":
            p = _at(cur, rel, sc.number(), sc.number())
            segs.append(("L", cur, p, cmd_pos))
            cur, last_ctrl = p, None
        elif up == "H":
            x = sc.number()
            p = (cur[0] + x if rel else x, cur[1])
            segs.append(("L", cur, p, cmd_pos))
            cur, last_ctrl = p, None
        elif up == "V":
            y = sc.number()
            p = (cur[0], cur[1] + y if rel else y)
            segs.append(("L", cur, p, cmd_pos))
            cur, last_ctrl = p, None
        elif up == "C":
            c1 = _at(cur, rel, sc.number(), sc.number())
            c2 = _at(cur, rel, sc.number(), sc.number())
            p = _at(cur, rel, sc.number(), sc.number())
            segs.append(("C", cur, c1, c2, p, cmd_pos))
            cur, last_ctrl = p, ("C", c2)
        elif up == "S":
            c1 = _reflect(cur, last_ctrl, "C")
            c2 = _at(cur, rel, sc.number(), sc.number())
            p = _at(cur, rel, sc.number(), sc.number())
            segs.append(("C", cur, c1, c2, p, cmd_pos))
            cur, last_ctrl = p, ("C", c2)
        elif up in "QT":
            if up == "Q":
                q = _at(cur, rel, sc.number(), sc.number())
            else:
                q = _reflect(cur, last_ctrl, "Q")
            p = _at(cur, rel, sc.number(), sc.number())
            c1 = (cur[0] + 2.0 / 3.0 * (q[0] - cur[0]), cur[1] + 2.0 / 3.0 * (q[1] - cur[1]))
            c2 = (p[0] + 2.0 / 3.0 * (q[0] - p[0]), p[1] + 2.0 / 3.0 * (q[1] - p[1]))
            segs.append(("C", cur, c1, c2, p, cmd_pos))
            cur, last_ctrl = p, ("Q", q)
        else:  # A
            rx, ry, phi = sc.number(), sc.number(), sc.number()
            large, sweep = sc.flag(), sc.flag()
            p = _at(cur, rel, sc.number(), sc.number())
            segs.append(("A", cur, rx, ry, phi, large, sweep, p, cmd_pos))
            cur, last_ctrl = p, None
        if len(segs) > MAX_SEGMENTS:
            raise SvgError(f"{what} has more than {MAX_SEGMENTS:,} segments, the limit")
    return segs, closed


def _at(cur, rel: bool, x: float, y: float):
    return (cur[0] + x, cur[1] + y) if rel else (x, y)


def _reflect(cur, last_ctrl, kind):
    if last_ctrl is None or last_ctrl[0] != kind:
        return cur
    c = last_ctrl[1]
    return (2.0 * cur[0] - c[0], 2.0 * cur[1] - c[1])


def _second_subpath(what: str, at: int):
    raise SvgError(f"{what} has more than one subpath (a new one begins at character {at + 1} "
                   "of its d attribute); a profile is one curve: split the path (Inkscape: "
                   "Path > Break Apart) and choose one with path \"ID\"")


def _element_segments(elem, local: str, what: str):
    """(segments, closed) of one shape element, in its own user units."""
    if local == "path":
        d = elem.get("d")
        if d is None or not d.strip():
            raise SvgError(f"{what} has no d attribute: it draws nothing")
        return _parse_d(d, what)
    if local in ("polyline", "polygon"):
        v = _numbers(elem.get("points", ""), what)
        if len(v) % 2:
            raise SvgError(f"{what}: its points attribute has an odd count of numbers ({len(v)})")
        pts = list(zip(v[0::2], v[1::2], strict=True))
        if len(pts) < 2:
            raise SvgError(f"{what} has fewer than two points: it draws nothing")
        if len(pts) > MAX_SEGMENTS:
            raise SvgError(f"{what} has more than {MAX_SEGMENTS:,} segments, the limit")
        segs = [("L", a, b, 0) for a, b in itertools.pairwise(pts)]
        if local == "polygon":
            segs.append(("L", pts[-1], pts[0], 0))
        return segs, local == "polygon"
    if local == "line":
        a = (_length(elem, "x1", what), _length(elem, "y1", what))
        b = (_length(elem, "x2", what), _length(elem, "y2", what))
        return [("L", a, b, 0)], False
    if local == "rect":
        x, y = _length(elem, "x", what), _length(elem, "y", what)
        w, h = _length(elem, "width", what), _length(elem, "height", what)
        if not (w > 0 and h > 0):
            raise SvgError(f"{what} has a width or height that is not positive: it draws nothing")
        rx = _length(elem, "rx", what, None)
        ry = _length(elem, "ry", what, None)
        if rx is None or rx < 0:
            rx = ry if ry is not None and ry >= 0 else 0.0
        if ry is None or ry < 0:
            ry = rx
        rx, ry = min(rx, w / 2), min(ry, h / 2)
        if rx == 0 or ry == 0:
            c = [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
            return [("L", c[i], c[(i + 1) % 4], 0) for i in range(4)], True
        pts = [(x + rx, y), (x + w - rx, y), (x + w, y + ry), (x + w, y + h - ry),
               (x + w - rx, y + h), (x + rx, y + h), (x, y + h - ry), (x, y + ry)]
        segs = []
        for i in range(4):
            a, b, c = pts[2 * i], pts[2 * i + 1], pts[(2 * i + 2) % 8]
            segs.append(("L", a, b, 0))
            segs.append(("A", b, rx, ry, 0.0, False, True, c, 0))
        return [s for s in segs if s[1] != s[2] or s[0] == "A"], True
    if local in ("circle", "ellipse"):
        cx, cy = _length(elem, "cx", what), _length(elem, "cy", what)
        if local == "circle":
            rx = ry = _length(elem, "r", what)
        else:
            rx, ry = _length(elem, "rx", what, None), _length(elem, "ry", what, None)
            rx = ry if rx is None else rx
            ry = rx if ry is None else ry
        if rx is None or not (rx > 0 and ry > 0):
            raise SvgError(f"{what} has a radius that is not positive: it draws nothing")
        pts = [(cx + rx, cy), (cx, cy + ry), (cx - rx, cy), (cx, cy - ry)]
        return [("A", pts[i], rx, ry, 0.0, False, True, pts[(i + 1) % 4], 0)
                for i in range(4)], True
    raise AssertionError(local)


# ---------------------------------------------------------------------------------------------
# Finding the path
# ---------------------------------------------------------------------------------------------


@dataclass
class _Found:
    elem: object
    local: str
    ctm: tuple
    rendered: bool
    index: int  # among the shapes of the file, for elements without an id


def _shapes(root):
    """Every shape element, with its current transformation matrix, in document order, and
    every element by id (for messages about ids that are not shapes)."""
    found: list[_Found] = []
    by_id: dict[str, tuple[object, str, tuple, bool]] = {}
    stack = [(root, IDENTITY, True)]
    while stack:
        elem, ctm, rendered = stack.pop()
        ns, local = _split_tag(elem.tag)
        if ns not in ("", SVG_NS) or local in _SKIPPED:
            continue
        what = _describe(elem, local, len(found))
        if elem is root:
            here = ctm
        else:
            here = _compose(ctm, _transform(elem.get("transform"), what))
            if local == "svg":  # a nested viewport: its position (its viewBox is ignored)
                here = _compose(here, (1.0, 0.0, 0.0, 1.0, _length(elem, "x", what),
                                       _length(elem, "y", what)))
        eid = elem.get("id")
        if eid is not None and eid not in by_id:
            by_id[eid] = (elem, local, here, rendered)
        if local in SHAPES:
            found.append(_Found(elem, local, here, rendered, len(found)))
            continue
        inner = rendered and local not in _UNRENDERED
        stack.extend((child, here, inner) for child in reversed(list(elem)))
    return found, by_id


def _describe(elem, local: str, index: int) -> str:
    eid = elem.get("id")
    if eid is not None:
        return f"the {local} {printable(eid)!r}"
    return f"the {local} without an id (shape {index + 1} of the file)"


def _choose(found: list[_Found], by_id: dict, path_id: str | None, name: str) -> _Found:
    ids = [f.elem.get("id") for f in found if f.elem.get("id") is not None]
    if path_id is not None:
        for f in found:
            if f.elem.get("id") == path_id:
                return f
        if path_id in by_id:
            elem, local, _, _ = by_id[path_id]
            inside = [f for f in found if _within(f.elem, elem)]
            if len(inside) == 1:
                return inside[0]
            listed = _list_ids([f.elem.get("id") for f in inside])
            raise SvgError(f"{printable(path_id)!r} in {name} is a <{printable(local)}>, not a "
                           f"path" + (f"; it holds {len(inside)} paths: {listed}" if inside
                                      else ", and holds no path"))
        hint = suggest(path_id, ids)
        listed = f"; its paths: {_list_ids(ids)}" if ids else "; none of its paths has an id"
        raise SvgError(f"no path with the id {printable(path_id)!r} in {name}{hint}{listed}")
    rendered = [f for f in found if f.rendered]
    if not rendered:
        raise SvgError(f"the SVG file {name} has no path (path, rect, circle, ellipse, line, "
                       "polyline or polygon)")
    if len(rendered) > 1:
        named = [f.elem.get("id") for f in rendered if f.elem.get("id") is not None]
        unnamed = len(rendered) - len(named)
        listed = _list_ids(named) if named else "none has an id"
        extra = f" and {unnamed} without an id" if named and unnamed else ""
        raise SvgError(f"the SVG file {name} has {len(rendered)} paths: choose one with "
                       f"path \"ID\" (ids: {listed}{extra})")
    return rendered[0]


def _within(elem, ancestor) -> bool:
    return any(e is elem for e in ancestor.iter())


def _list_ids(ids, limit: int = 12) -> str:
    shown = ", ".join(repr(printable(i)) for i in ids[:limit])
    return shown + (f" and {len(ids) - limit} more" if len(ids) > limit else "")


# ---------------------------------------------------------------------------------------------
# Segments in model coordinates
# ---------------------------------------------------------------------------------------------


@dataclass
class _Seg:
    """A segment in model (x, z) coordinates.

    kind "L" (pts (2, 2)), "C" (pts (4, 2) cubic Bézier), "O" (circular arc: pts (2, 2) its
    ends, circle (cx, cz, r, a0, a1) radians) or "E" (elliptical arc: pts (2, 2) its ends,
    ellipse (centre (2,), J (2, 2), θ0, Δθ): E(θ) = centre + J (cos θ, sin θ)). where: words
    for messages.
    """

    kind: str
    pts: np.ndarray
    where: str
    circle: tuple | None = None
    ellipse: tuple | None = None


def _to_model(segs, closed, ctm, scale, move, what, d_text):
    """SVG segments → model segments: the element's matrix, y → −z, scale, move."""
    a, b, c, d, e, f = ctm
    lin = np.array([[a, c], [-b, -d]]) * scale
    off = np.array([e, -f]) * scale + np.asarray(move, dtype=np.float64)

    l00, l01, l10, l11 = (float(v) for v in lin.ravel())
    o0, o1 = float(off[0]), float(off[1])

    def tr(p):
        return (l00 * p[0] + l01 * p[1] + o0, l10 * p[0] + l11 * p[1] + o1)

    out = []
    for i, s in enumerate(segs):
        pos = s[-1]
        where = f"segment {i + 1} of {what}"
        if d_text is not None:
            where += f" ({printable(d_text[pos])} at character {pos + 1} of its d attribute)"
        if s[0] == "L":
            out.append(_Seg("L", np.array([tr(s[1]), tr(s[2])]), where))
        elif s[0] == "C":
            out.append(_Seg("C", np.array([tr(p) for p in s[1:5]]), where))
        else:
            out.extend(_arc(s, lin, tr, where))
    pts = np.concatenate([sg.pts for sg in out]) if out else np.zeros((0, 2))
    if pts.size and (not np.all(np.isfinite(pts)) or np.abs(pts).max() > MAX_COORDINATE):
        raise SvgError(f"{what} reaches coordinates over {MAX_COORDINATE:g} in magnitude after "
                       "its transforms, scale and move")
    return out


def _arc(s, lin, tr, where):
    """An SVG arc (endpoint form) in model coordinates: a circle arc where its image is a
    circle, else an elliptical arc; a line for a zero radius; nothing for equal ends."""
    _, p0, rx, ry, phi, large, sweep, p1, _ = s
    if p0 == p1:
        return []
    if rx == 0 or ry == 0:
        return [_Seg("L", np.array([tr(p0), tr(p1)]), where)]
    rx, ry = abs(rx), abs(ry)
    cphi, sphi = _cos_sin_deg(phi % 360.0)
    dx2, dy2 = (p0[0] - p1[0]) / 2.0, (p0[1] - p1[1]) / 2.0
    x1 = cphi * dx2 + sphi * dy2
    y1 = -sphi * dx2 + cphi * dy2
    lam = (x1 / rx) ** 2 + (y1 / ry) ** 2
    if lam > 1.0:  # radii too small: scaled up until the ellipse just reaches (F.6.6)
        rx, ry = rx * math.sqrt(lam), ry * math.sqrt(lam)
        coef = 0.0
    else:
        num = (rx * ry) ** 2 - (rx * y1) ** 2 - (ry * x1) ** 2
        den = (rx * y1) ** 2 + (ry * x1) ** 2
        coef = math.sqrt(max(0.0, num / den))
        if large == sweep:
            coef = -coef
    cxp, cyp = coef * rx * y1 / ry, -coef * ry * x1 / rx
    cx = cphi * cxp - sphi * cyp + (p0[0] + p1[0]) / 2.0
    cy = sphi * cxp + cphi * cyp + (p0[1] + p1[1]) / 2.0
    th0 = math.atan2((y1 - cyp) / ry, (x1 - cxp) / rx)
    th1 = math.atan2((-y1 - cyp) / ry, (-x1 - cxp) / rx)
    dth = (th1 - th0) % (2 * math.pi)
    if not sweep and dth > 0:
        dth -= 2 * math.pi
    if dth == 0.0:
        return []
    jac = lin @ np.array([[cphi, -sphi], [sphi, cphi]]) @ np.diag([rx, ry])
    centre = np.array(tr((cx, cy)))
    ends = np.array([tr(p0), tr(p1)])
    sig = np.linalg.svd(jac, compute_uv=False)
    if sig[1] <= 0:
        raise SvgError(f"{where}: its transform flattens the arc to a line")
    if sig[0] - sig[1] <= CIRCLE_RTOL * sig[0]:
        r = float(sig.mean())
        a0 = math.atan2(ends[0, 1] - centre[1], ends[0, 0] - centre[0])
        turn = dth * (1.0 if np.linalg.det(jac) > 0 else -1.0)
        a1e = math.atan2(ends[1, 1] - centre[1], ends[1, 0] - centre[0])
        a1 = a1e + 2 * math.pi * round((a0 + turn - a1e) / (2 * math.pi))
        if not 0 < abs(a1 - a0) <= 2 * math.pi + 1e-12:
            a1 = a0 + turn
        return [_Seg("O", ends, where, circle=(float(centre[0]), float(centre[1]), r, a0, a1))]
    return [_Seg("E", ends, where, ellipse=(centre, jac, th0, dth))]


# ---------------------------------------------------------------------------------------------
# Cleaning: zero-length segments, straight Béziers, cusps, closing
# ---------------------------------------------------------------------------------------------


def _clean(segs: list[_Seg], closed: bool, size: float):
    """Drop zero-length segments (joining their neighbours), make straight Béziers lines and
    split Béziers at cusps. Returns (segments, closed)."""
    eps = 1e-12 * size
    out: list[_Seg] = []
    for s in segs:
        if out:
            _move_start(s, out[-1].pts[-1])
        length = float(np.abs(s.pts[1:] - s.pts[:-1]).max()) if s.kind in "LC" else 1.0
        if s.kind == "L" and length <= eps:
            continue
        if s.kind == "C":
            if length <= eps:
                continue
            if _straight(s.pts, eps):
                out.append(_Seg("L", s.pts[[0, 3]].copy(), s.where))
                continue
            out.extend(_split_cusps(s))
            continue
        out.append(s)
    if not out:
        return out, closed
    first, last = out[0].pts[0], out[-1].pts[-1]
    if not closed and np.abs(last - first).max() <= 1e-10 * size and len(out) > 1:
        closed = True  # ends where it starts: closed, as a filled SVG path is drawn
    if closed:
        _move_end(out[-1], first)
        if out[-1].kind == "L" and np.abs(out[-1].pts[1] - out[-1].pts[0]).max() <= eps:
            out.pop()
    return out, closed


def _move_start(s: _Seg, p: np.ndarray):
    if s.pts[0, 0] == p[0] and s.pts[0, 1] == p[1]:
        return
    s.pts = s.pts.copy()
    s.pts[0] = p
    if s.kind == "O":
        cx, cz, r, a0, a1 = s.circle
        b0 = math.atan2(p[1] - cz, p[0] - cx)
        s.circle = (cx, cz, r, b0, a1 + (b0 - a0))
        s.circle = (cx, cz, r, b0, _snap_angle(b0, s.circle[4], s.pts[1], cx, cz))


def _move_end(s: _Seg, p: np.ndarray):
    if s.pts[-1, 0] == p[0] and s.pts[-1, 1] == p[1]:
        return
    s.pts = s.pts.copy()
    s.pts[-1] = p
    if s.kind == "O":
        cx, cz, r, a0, a1 = s.circle
        s.circle = (cx, cz, r, a0, _snap_angle(a0, a1, p, cx, cz))


def _snap_angle(a0, a1, end, cx, cz):
    """The angle of ``end`` about (cx, cz), within a turn of a1 (the end of an arc from a0)."""
    e = math.atan2(end[1] - cz, end[0] - cx)
    out = e + 2 * math.pi * round((a1 - e) / (2 * math.pi))
    return out if 0 < abs(out - a0) <= 2 * math.pi + 1e-12 else a1


def _straight(p: np.ndarray, eps: float) -> bool:
    """A cubic whose control points lie on its chord, in order: a straight segment."""
    chord = p[3] - p[0]
    length = float(np.hypot(*chord))
    if length <= eps:
        return False
    u = chord / length
    rel = p[1:3] - p[0]
    off = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
    along = rel @ u
    tol = 1e-9 * max(length, eps)
    return bool(np.all(off <= tol) and np.all(along >= -tol) and np.all(along <= length + tol)
                and along[0] <= along[1] + tol)


def _split_cusps(s: _Seg) -> list[_Seg]:
    """A cubic split where its derivative vanishes inside (a cusp: a corner of the curve).

    B'(t)/3 = A t² + B t + C per coordinate: a cusp is a root of one coordinate's quadratic where
    the other's vanishes too (to 1e-7 of the control polygon's length)."""
    p = s.pts
    qa = -p[0] + 3 * p[1] - 3 * p[2] + p[3]
    qb = 2 * (p[0] - 2 * p[1] + p[2])
    qc = p[1] - p[0]
    poly = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    cands = _quadratic_roots(*(float(v) for v in (qa[0], qb[0], qc[0])))
    cands += _quadratic_roots(*(float(v) for v in (qa[1], qb[1], qc[1])))
    for tk in sorted(cands):
        if not 1e-6 < tk < 1 - 1e-6:
            continue
        d = qa * tk * tk + qb * tk + qc
        if math.hypot(float(d[0]), float(d[1])) <= 1e-7 * poly:
            left, right = _de_casteljau(p, tk)
            return [_Seg("C", left, s.where), _Seg("C", right, s.where)]
    return [s]


def _de_casteljau(p: np.ndarray, t: float):
    a = p[:-1] + t * (p[1:] - p[:-1])
    b = a[:-1] + t * (a[1:] - a[:-1])
    c = b[0] + t * (b[1] - b[0])
    return np.array([p[0], a[0], b[0], c]), np.array([c, b[1], a[2], p[3]])


# ---------------------------------------------------------------------------------------------
# Bounding box, ellipses → cubics
# ---------------------------------------------------------------------------------------------


def _in_sweep(angle: np.ndarray, a0: float, turn: float) -> np.ndarray:
    if turn >= 0:
        return np.mod(angle - a0, 2 * np.pi) <= turn
    return np.mod(a0 - angle, 2 * np.pi) <= -turn


def _bbox(segs: list[_Seg]) -> tuple[float, float, float, float]:
    """The exact bounding box: ends, arc extremes inside their sweeps, Bézier extremes."""
    pts = [s.pts[[0, -1]] for s in segs]
    for s in segs:
        if s.kind == "O":
            cx, cz, r, a0, a1 = s.circle
            ang = np.arange(4) * (np.pi / 2)
            ang = ang[_in_sweep(ang, a0, a1 - a0)]
            pts.append(np.column_stack([cx + r * np.cos(ang), cz + r * np.sin(ang)]))
        elif s.kind == "E":
            c, j, th0, dth = s.ellipse
            base = np.array([math.atan2(j[0, 1], j[0, 0]), math.atan2(j[1, 1], j[1, 0])])
            ang = np.concatenate([base, base + np.pi])
            ang = ang[_in_sweep(ang, th0, dth)]
            pts.append(c + np.column_stack([np.cos(ang), np.sin(ang)]) @ j.T)
    cub = [s.pts for s in segs if s.kind == "C"]
    if cub:
        p = np.array(cub)  # (N, 4, 2); B'(t)/3 = A t² + B t + C per coordinate
        qa = -p[:, 0] + 3 * p[:, 1] - 3 * p[:, 2] + p[:, 3]
        qb = 2 * (p[:, 0] - 2 * p[:, 1] + p[:, 2])
        qc = p[:, 1] - p[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            root = np.sqrt(np.maximum(qb * qb - 4 * qa * qc, 0.0))
            lin = np.abs(qa) <= 1e-12 * np.maximum(np.abs(qb), np.abs(qc))
            ts = np.stack([np.where(lin, -qc / qb, (-qb + root) / (2 * qa)),
                           np.where(lin, -qc / qb, (-qb - root) / (2 * qa))], axis=2)
        ts = np.where(np.isfinite(ts) & (ts > 0) & (ts < 1), ts, 0.0).reshape(len(cub), 4)
        pts.append(_cubic_eval(p, ts).reshape(-1, 2))
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _quadratic_roots(a: float, b: float, c: float) -> list[float]:
    scale = max(abs(a), abs(b), abs(c))
    if scale == 0:
        return []
    if abs(a) <= 1e-12 * scale:
        return [-c / b] if b != 0 else []
    disc = b * b - 4 * a * c
    if disc < 0:
        return []
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    out = [q / a]
    if q != 0:
        out.append(c / q)
    return out


def _ellipse_cubics(s: _Seg, tol: float) -> list[_Seg]:
    """An elliptical arc as cubic Béziers within tol/100 of it (standard tangent-length
    construction k = 4/3 tan(δ/4) on the unit circle, mapped by the arc's affine map: its
    radial error 2.7e-4 (δ/90°)^6 of the unit circle, at most σ_max times that here)."""
    c, j, th0, dth = s.ellipse
    smax = float(np.linalg.svd(j, compute_uv=False)[0])
    step = (math.pi / 2) * min(1.0, (tol / 100.0 / (2.7e-4 * smax)) ** (1.0 / 6.0))
    n = max(1, math.ceil(abs(dth) / step - 1e-9))
    d = dth / n
    k = 4.0 / 3.0 * math.tan(d / 4.0)
    out = []
    for i in range(n):
        ta, tb = th0 + i * d, th0 + (i + 1) * d
        ca, sa, cb, sb = math.cos(ta), math.sin(ta), math.cos(tb), math.sin(tb)
        unit = np.array([[ca, sa], [ca - k * sa, sa + k * ca], [cb + k * sb, sb - k * cb],
                         [cb, sb]])
        pts = c + unit @ j.T
        if i == 0:
            pts[0] = s.pts[0]
        if i == n - 1:
            pts[3] = s.pts[1]
        if i:
            pts[0] = out[-1].pts[3]
        out.append(_Seg("C", pts, s.where))
    return out


# ---------------------------------------------------------------------------------------------
# Cubic Bézier evaluation (vectorised: control points (N, 4, 2), parameters (N, M))
# ---------------------------------------------------------------------------------------------


def _cubic_eval(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    t = t[..., None]
    u = 1.0 - t
    return (u * u * u * p[:, None, 0] + 3 * u * u * t * p[:, None, 1]
            + 3 * u * t * t * p[:, None, 2] + t * t * t * p[:, None, 3])


def _cubic_d1(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    t = t[..., None]
    u = 1.0 - t
    return 3 * (u * u * (p[:, None, 1] - p[:, None, 0])
                + 2 * u * t * (p[:, None, 2] - p[:, None, 1])
                + t * t * (p[:, None, 3] - p[:, None, 2]))


def _cubic_d2(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    t = t[..., None]
    return 6 * ((1.0 - t) * (p[:, None, 2] - 2 * p[:, None, 1] + p[:, None, 0])
                + t * (p[:, None, 3] - 2 * p[:, None, 2] + p[:, None, 1]))


# ---------------------------------------------------------------------------------------------
# Joins and items
# ---------------------------------------------------------------------------------------------


def _tangent(s: _Seg, at_end: bool) -> tuple[float, float]:
    """The unit direction of travel at a segment's start or end (the first non-zero one of the
    Bézier's handle, its other handle, its chord)."""
    p = s.pts.tolist()
    if s.kind == "C":
        order = ((3, 2), (3, 1), (3, 0)) if at_end else ((1, 0), (2, 0), (3, 0))
        scale = max(abs(v - w) for q in p for v, w in zip(q, p[0], strict=True))
    else:
        order, scale = ((len(p) - 1, 0),), 0.0
    for i, j in order:
        vx, vy = p[i][0] - p[j][0], p[i][1] - p[j][1]
        n = math.hypot(vx, vy)
        if n > 1e-12 * scale:
            return vx / n, vy / n
    return 0.0, 0.0


def _smooth(a: _Seg, b: _Seg) -> bool:
    """A join inside one free stretch: two Béziers with the same tangent direction there."""
    if a.kind != "C" or b.kind != "C":
        return False
    ta, tb = _tangent(a, True), _tangent(b, False)
    return ta[0] * tb[0] + ta[1] * tb[1] > 0 and abs(ta[0] * tb[1] - ta[1] * tb[0]) <= math.sin(
        math.radians(SMOOTH_ANGLE_DEG))


def _same_circle(a: _Seg, b: _Seg) -> bool:
    """Two arcs of one circle turning the same way, together at most a full turn."""
    if a.kind != "O" or b.kind != "O":
        return False
    ca, cb = a.circle, b.circle
    r = max(ca[2], cb[2])
    return (math.hypot(ca[0] - cb[0], ca[1] - cb[1]) <= CIRCLE_RTOL * r
            and abs(ca[2] - cb[2]) <= CIRCLE_RTOL * r
            and (ca[4] - ca[3]) * (cb[4] - cb[3]) > 0
            and abs(ca[4] - ca[3]) + abs(cb[4] - cb[3]) <= 2 * math.pi + 1e-9)


def _groups(segs: list[_Seg], closed: bool):
    """The segments as pieces: ("L", seg), ("O", [arcs of one circle]), ("C", [smooth run]);
    for a closed path rotated to begin at a corner when it has one. Returns (pieces, loop):
    loop is True for a closed path of smoothly joined Béziers only."""
    n = len(segs)
    if closed:
        joins = [_smooth(segs[i], segs[(i + 1) % n]) or _same_circle(segs[i], segs[(i + 1) % n])
                 for i in range(n)]
        if all(joins):
            if all(s.kind == "C" for s in segs):
                return [("C", segs)], True
            start = 0  # one circle, drawn as several arcs
        elif not joins[-1]:
            start = 0  # the path's own start is a corner: keep it first
        else:
            start = (joins.index(False) + 1) % n
        segs = segs[start:] + segs[:start]
    pieces: list[tuple] = []
    for s in segs:
        if pieces:
            kind, last = pieces[-1]
            if kind == "C" and s.kind == "C" and _smooth(last[-1], s):
                last.append(s)
                continue
            if kind == "O" and s.kind == "O" and _same_circle_run(last, s):
                last.append(s)
                continue
        pieces.append((s.kind if s.kind != "L" else "L", [s]))
    return pieces, False


def _same_circle_run(run: list[_Seg], s: _Seg) -> bool:
    total = sum(abs(a.circle[4] - a.circle[3]) for a in run)
    return _same_circle(run[-1], s) and total + abs(s.circle[4] - s.circle[3]) <= (
        2 * math.pi + 1e-9)


def _merged_arc(run: list[_Seg]) -> SvgArc:
    cx, cz, r, a0, _ = run[0].circle
    turn = sum(a.circle[4] - a.circle[3] for a in run)
    a1 = _snap_angle(a0, a0 + turn, run[-1].pts[1], cx, cz)
    return SvgArc(float(cx), float(cz), float(r), math.degrees(a0), math.degrees(a1))


# ---------------------------------------------------------------------------------------------
# Béziers → through points, measured
# ---------------------------------------------------------------------------------------------


@dataclass
class _Stretch:
    """A free stretch: cubics (m, 4, 2) from corner to corner, or a closed loop of them.

    The stretch is one curve in its arc length s ∈ [0, length]: grid (G,) the arc lengths of
    each cubic's table samples (joins once), with cubic (G,) and t (G,) there; spacing (G,)
    the wanted knot spacing along it; knots (K,) their arc lengths (open: the two corners
    first and last; loop: from 0, the last span closing to the first knot)."""

    cubics: np.ndarray
    loop: bool
    wheres: list[str]
    table: np.ndarray = field(init=False)
    starts: np.ndarray = field(init=False)
    length: float = field(init=False)
    grid: np.ndarray = field(init=False)
    spacing: np.ndarray = field(init=False)
    knots: np.ndarray = field(init=False)

    table_in: np.ndarray | None = None  # its arc-length table when already known

    def __post_init__(self):
        self.table = _arc_tables(self.cubics) if self.table_in is None else self.table_in
        self.starts = np.concatenate([[0.0], np.cumsum(self.table[:, -1])])
        self.length = float(self.starts[-1])
        grid = (self.table[:, :-1] + self.starts[:-1, None]).ravel()
        self.grid = np.append(grid, self.length)

    def locate(self, s: np.ndarray, lo=0, hi=None):
        """(cubic (N,) int64, t (N,) float64) at arc lengths s along the stretch, the cubic kept
        within [lo, hi] (arrays or numbers: the cubics of one stretch of a joined one)."""
        s = np.mod(s, self.length) if self.loop else np.clip(s, 0.0, self.length)
        hi = self.cubics.shape[0] - 1 if hi is None else hi
        j = np.clip(np.searchsorted(self.starts, s, side="right") - 1, lo, hi)
        return j, _t_of_s(self.table, j, s - self.starts[j])

    def points(self, s: np.ndarray, lo=0, hi=None) -> np.ndarray:
        j, t = self.locate(s, lo, hi)
        return _cubic_eval(self.cubics[j], t[:, None])[:, 0]


_T = np.linspace(0.0, 1.0, _TABLE + 1)


def _arc_tables(cubics: np.ndarray) -> np.ndarray:
    """Cumulative arc length (m, T+1) at the parameters _T (Simpson on each sub-interval)."""
    mid = (_T[:-1] + _T[1:]) / 2
    sp = np.linalg.norm(_cubic_d1(cubics, np.broadcast_to(_T, (cubics.shape[0], _T.size))), axis=2)
    sm = np.linalg.norm(_cubic_d1(cubics, np.broadcast_to(mid, (cubics.shape[0], mid.size))),
                        axis=2)
    pieces = (sp[:, :-1] + 4 * sm + sp[:, 1:]) / 6 * (1.0 / _TABLE)
    return np.concatenate([np.zeros((cubics.shape[0], 1)), np.cumsum(pieces, axis=1)], axis=1)


def _t_of_s(table: np.ndarray, seg: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Parameters at arc lengths s along cubics seg, from the tables: (N,) float64."""
    total = table[:, -1]
    frac = s / np.maximum(total[seg], 1e-300)
    # one monotone table for all cubics: cubic j occupies [2j, 2j + 1]
    xp = table / np.maximum(total, 1e-300)[:, None] + 2 * np.arange(table.shape[0])[:, None]
    return np.interp(2 * seg + np.clip(frac, 0.0, 1.0), xp.ravel(),
                     np.broadcast_to(_T, table.shape).ravel())


#: the limit through points of a circle of radius 1 at arc step h is off by about
#: INTERIOR_ERROR h⁴ away from the corners, and by about END_ERROR κ h² next to a tripled corner
#: (the limit leaves a corner straight, with zero curvature): only the first guess of the
#: spacing, which measuring then corrects
INTERIOR_ERROR = 1.0 / 400.0
END_ERROR = 1.0 / 20.0
#: the wanted spacing changes by at most this much per unit length (neighbouring spans differ by
#: about 5 % at most: the limit's parameter is uniform, so unevenly spaced points make it bulge by
#: about κ h² times the square of this; measured on a vase side: 0.05 needs the fewest points)
SLOPE = 0.05


def _curvature(cubics: np.ndarray) -> np.ndarray:
    """Curvature (m, T+1) of each cubic at the table's parameters (0 where the speed is 0)."""
    tt = np.broadcast_to(_T, (cubics.shape[0], _T.size))
    d1, d2 = _cubic_d1(cubics, tt), _cubic_d2(cubics, tt)
    speed = np.linalg.norm(d1, axis=2)
    cross = np.abs(d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0])
    with np.errstate(over="ignore", invalid="ignore"):
        return np.where(speed > 0, cross / np.maximum(speed, 1e-300) ** 3, 0.0)


def _initial_spacing(st: _Stretch, tol: float, kappa: np.ndarray):
    """Spacing from the curvature kappa (m, T+1): (tol/(INTERIOR_ERROR κ³))^(1/4) inside,
    sqrt(tol/(END_ERROR κ)) at a corner, then made SLOPE-Lipschitz."""
    kappa = np.append(kappa[:, :-1].ravel(), kappa[-1, -1])
    kappa = np.maximum(kappa, 1e-300)
    with np.errstate(divide="ignore", over="ignore"):
        h = np.minimum((tol / (INTERIOR_ERROR * kappa**3)) ** 0.25, st.length / 2)
    if not st.loop:
        for end in (0, -1):
            h[end] = min(h[end], math.sqrt(tol / (END_ERROR * kappa[end])))
    h = np.maximum(h, st.length * 1e-7)
    st.spacing = _lipschitz(st.grid, h, st.loop, st.length)


def _lipschitz(s: np.ndarray, h: np.ndarray, loop: bool, length: float) -> np.ndarray:
    """The largest function ≤ h whose slope is at most SLOPE: min_j h_j + SLOPE |s − s_j|."""
    if loop:  # three turns, the middle one kept
        s3 = np.concatenate([s[:-1] - length, s[:-1], s[:-1] + length])
        h3 = np.tile(h[:-1], 3)
        out = _lipschitz(s3, h3, False, 0.0)[s.size - 1:2 * (s.size - 1)]
        return np.append(out, out[0])
    fwd = np.minimum.accumulate(h - SLOPE * s) + SLOPE * s
    bwd = (np.minimum.accumulate((h + SLOPE * s)[::-1]) - SLOPE * s[::-1])[::-1]
    return np.minimum(fwd, bwd)


def _place(st: _Stretch):
    """Knots equidistributed in G(s) = ∫ ds / spacing(s), the spacing linear between grid points
    (each cell's integral and its inverse in closed form, so a fine spacing inside a coarse cell
    is followed exactly): open, the two corners and N ≥ 1 knots between; loop, N ≥ 3 knots
    from s = 0."""
    s0, ds = st.grid[:-1], np.diff(st.grid)
    h0, h1 = st.spacing[:-1], st.spacing[1:]
    slope = (h1 - h0) / np.maximum(ds, 1e-300)
    flat = np.abs(h1 - h0) <= 1e-9 * h0
    with np.errstate(divide="ignore", invalid="ignore"):
        cell = np.where(flat, ds / h0, np.log(h1 / h0) / np.where(flat, 1.0, slope))
    g = np.concatenate([[0.0], np.cumsum(cell)])
    total = float(g[-1])
    if st.loop:
        n = max(3, math.ceil(total - 1e-9))
        targets = np.arange(n) * (total / n)
    else:
        n = max(2, math.ceil(total - 1e-9))  # spans
        targets = np.arange(1, n) * (total / n)
    c = np.clip(np.searchsorted(g, targets, side="right") - 1, 0, cell.size - 1)
    r = targets - g[c]
    with np.errstate(over="ignore", invalid="ignore"):
        curved = s0[c] + h0[c] * np.expm1(slope[c] * r) / np.where(flat[c], 1.0, slope[c])
    knots = np.where(flat[c], s0[c] + h0[c] * r, curved)
    knots = np.clip(knots, s0[c], s0[c] + ds[c])
    st.knots = knots if st.loop else np.concatenate([[0.0], knots, [st.length]])


def _count(stretches) -> int:
    return sum(st.knots.size - (0 if st.loop else 2) for st in stretches)


def _fit(stretches: list[_Stretch], tol: float) -> float:
    """Place knots on every stretch until the measured deviation is within tol; returns it."""
    joined = _Stretch(np.concatenate([st.cubics for st in stretches]), False,
                      [w for st in stretches for w in st.wheres])
    kappa = _curvature(joined.cubics)
    first = 0
    for st in stretches:
        m = st.cubics.shape[0]
        _initial_spacing(st, tol, kappa[first:first + m])
        first += m
        _place(st)
    worst, bad = 0.0, []
    for _ in range(MAX_ROUNDS):
        if _count(stretches) > MAX_THROUGH:
            if not bad:  # the first guess already: the stretch with the most points
                st = max(stretches, key=lambda x: x.knots.size)
                bad = [(st, int(st.locate(st.knots[st.knots.size // 2:][:1])[0][0]))]
            where = bad[0][0].wheres[bad[0][1]]
            raise SvgError(f"{where}: following the Béziers within the tolerance {tol:.3g} "
                           f"would need more than {MAX_THROUGH:,} through points: give a "
                           "larger tolerance")
        dev = _measure(stretches, tol, joined)
        worst = max(float(d.max()) for d in dev)
        bad = []
        for st, d in zip(stretches, dev, strict=True):
            over = np.flatnonzero(d > MARGIN * tol)
            if over.size:
                bad.append((st, int(st.locate(st.knots[over[:1]])[0][0])))
                _refine(st, over, d[over], tol)
        if not bad:
            return worst
    st, j = bad[0]
    raise SvgError(f"{st.wheres[j]}: the Bézier cannot be followed within the tolerance "
                   f"{tol:.3g} (still {worst:.3g} off after {MAX_ROUNDS} rounds of adding "
                   "through points): give a larger tolerance")


def _refine(st: _Stretch, over: np.ndarray, err: np.ndarray, tol: float):
    """Shrink the wanted spacing on the spans over the tolerance (by the error's square root:
    the error falls at least as h² next to a corner, as h⁴ elsewhere), then place again. The
    knots join the grid first, so the spacing can change span by span."""
    knots = np.append(st.knots, st.length) if st.loop else st.knots
    grid = np.union1d(st.grid, knots)
    h = np.interp(grid, st.grid, st.spacing)
    a, b = knots[over], knots[over + 1]
    factor = np.clip(np.sqrt(0.8 * tol / err), 0.25, 0.8)
    lo = np.searchsorted(grid, a, side="left")
    hi = np.searchsorted(grid, b, side="right")
    for i0, i1, f, length in zip(lo, hi, factor, b - a, strict=True):
        h[i0:i1] = np.minimum(h[i0:i1], f * length)
    st.grid = grid
    st.spacing = _lipschitz(grid, np.maximum(h, st.length * 1e-9), st.loop, st.length)
    _place(st)


def _solve(stretches: list[_Stretch]):
    """The limit samples at MEASURE_LEVEL of every stretch's curve through its knots.

    The open stretches share one polygon, each [C0, C0, C0, u…, C1, C1, C1] after the other
    (the tripled corners decouple them: the limit and the through equations of a stretch are
    those of its own piece, as revsub builds it). Returns, per stretch, (limit samples (F, 2),
    fine index of every knot (K,) and of the span end after the last)."""
    lev = MEASURE_LEVEL
    out: list = [None] * len(stretches)
    open_ids = [i for i, st in enumerate(stretches) if not st.loop]
    for i, st in enumerate(stretches):
        if st.loop:
            q = st.points(st.knots)
            n = q.shape[0]
            u = solve_through(q, np.ones(n), np.ones(n, bool), closed=True)
            pk, tk = subdivide_curve(u, np.ones(n), lev, closed=True)
            lim = _limit(pk, tk, True)
            out[i] = (np.concatenate([lim, lim[:1]]), np.arange(n + 1) * 2**lev)
    if open_ids:
        polys, unknown, info = [], [], []
        offset = 0
        for i in open_ids:
            st = stretches[i]
            q = st.points(st.knots)
            k = q.shape[0] - 2
            c0, c1 = st.cubics[0, 0], st.cubics[-1, 3]
            q[0], q[-1] = c0, c1
            polys.append(np.concatenate([[c0, c0], q, [c1, c1]]))
            mask = np.zeros(k + 6, bool)
            mask[3:3 + k] = True
            unknown.append(mask)
            # the limit is at C0 from the middle copy on, through u_j's limit, to C1's middle copy
            info.append((i, np.concatenate([[offset + 1], offset + 3 + np.arange(k),
                                            [offset + k + 4]])))
            offset += k + 6
        poly = np.concatenate(polys)
        ones = np.ones(poly.shape[0] - 1)
        u = solve_through(poly, ones, np.concatenate(unknown), closed=False)
        pk, tk = subdivide_curve(u, ones, lev, closed=False)
        lim = _limit(pk, tk, False)
        for i, coarse in info:
            out[i] = (lim, coarse * 2**lev)
    return out


def _limit(pk: np.ndarray, tk: np.ndarray, closed: bool) -> np.ndarray:
    """The limit points of a subdivided polygon: `limit_curve`'s points (its exact masks), without
    its tangents."""
    if closed:
        lim, _ = limit_masks(np.roll(tk, 1), tk)
        return (lim[:, :1] * np.roll(pk, 1, axis=0) + lim[:, 1:2] * pk
                + lim[:, 2:] * np.roll(pk, -1, axis=0))
    lim, _ = limit_masks(tk[:-1], tk[1:])
    out = pk.copy()
    out[1:-1] = lim[:, :1] * pk[:-2] + lim[:, 1:2] * pk[1:-1] + lim[:, 2:] * pk[2:]
    return out


def _measure(stretches: list[_Stretch], tol: float, joined: _Stretch | None = None):
    """Per stretch, the deviation (S,) of every span between consecutive knots: the larger of
    the limit's distance to the Bézier (each limit sample's closest point) and the Bézier's to
    the limit (dense samples against the limit polyline; computed once the first passes).

    The open stretches are measured together, as one stretch ``joined`` of all their cubics
    (their arc lengths laid end to end; no span crosses from one to the next)."""
    solved = _solve(stretches)
    if stretches[0].loop:
        (st,), ((lim, fine),) = stretches, solved
        knots = np.append(st.knots, st.length)
        lo = np.zeros(st.knots.size, np.int64)
        groups = [(st, knots[:-1], knots[1:], lim, fine[:-1], fine[1:], lo,
                   lo + st.cubics.shape[0] - 1)]
    else:
        offsets = np.concatenate([[0.0], np.cumsum([st.length for st in stretches])])
        sa = np.concatenate([st.knots[:-1] + o for st, o in zip(stretches, offsets, strict=False)])
        sb = np.concatenate([st.knots[1:] + o for st, o in zip(stretches, offsets, strict=False)])
        fa = np.concatenate([fine[:-1] for _, fine in solved])
        fb = np.concatenate([fine[1:] for _, fine in solved])
        first = np.concatenate([[0], np.cumsum([x.cubics.shape[0] for x in stretches])])
        lo = np.concatenate([np.full(x.knots.size - 1, first[i]) for i, x in enumerate(stretches)])
        hi = np.concatenate([np.full(x.knots.size - 1, first[i + 1] - 1)
                             for i, x in enumerate(stretches)])
        groups = [(joined, sa, sb, solved[0][0], fa, fb, lo, hi)]
    st, sa, sb, lim, fa, fb, lo, hi = groups[0]
    dev = _limit_to_bezier(st, sa, sb, lim, fa, fb, lo, hi)
    if np.all(dev <= MARGIN * tol):
        dev = np.maximum(dev, _bezier_to_limit(st, sa, sb, lim, fa, fb, lo, hi))
    cuts = np.cumsum([x.knots.size - (0 if x.loop else 1) for x in stretches])[:-1]
    return np.split(dev, cuts)


def _limit_to_bezier(st, sa, sb, lim, fa, fb, lo, hi) -> np.ndarray:
    """(S,) the largest distance of each span's limit samples to the Bézier: Gauss–Newton from
    the arc-length guess on the cubic of the guess (an upper bound of the true distance)."""
    counts = fb - fa + 1
    first = np.cumsum(counts) - counts
    span = np.repeat(np.arange(fa.size), counts)
    idx = np.repeat(fa, counts) + (np.arange(span.size) - first[span])
    frac = (idx - fa[span]) / (fb - fa)[span]
    s = sa[span] + frac * (sb - sa)[span]
    seg, t = st.locate(s, lo[span], hi[span])
    p = lim[idx]
    ctrl = st.cubics[seg]
    for _ in range(4):  # Gauss–Newton on |B(t) − p|²
        b = _cubic_eval(ctrl, t[:, None])[:, 0]
        d = _cubic_d1(ctrl, t[:, None])[:, 0]
        step = np.einsum("ij,ij->i", b - p, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        t = np.clip(t - step, 0.0, 1.0)
    dist = np.linalg.norm(_cubic_eval(ctrl, t[:, None])[:, 0] - p, axis=1)
    return np.maximum.reduceat(dist, first)


def _bezier_to_limit(st, sa, sb, lim, fa, fb, lo, hi) -> np.ndarray:
    """(S,) the largest distance of each span's Bézier samples to the span's limit polyline."""
    out = np.zeros(fa.size)
    lengths = fb - fa
    m = BEZIER_SAMPLES
    frac = (np.arange(m) + 0.5) / m
    for L in sorted(set(lengths.tolist())):
        sel = np.flatnonzero(lengths == L)
        poly = lim[fa[sel][:, None] + np.arange(L + 1)]  # (S, L+1, 2)
        s = sa[sel][:, None] + frac * (sb - sa)[sel][:, None]
        q = st.points(s.ravel(), np.repeat(lo[sel], m), np.repeat(hi[sel], m))
        q = q.reshape(sel.size, m, 2)
        a, ab = poly[:, None, :-1], np.diff(poly, axis=1)[:, None]
        rel = q[:, :, None] - a
        w = np.einsum("smlk,smlk->sml", rel, np.broadcast_to(ab, rel.shape)) / np.maximum(
            np.einsum("smlk,smlk->sml", ab, ab), 1e-300)
        dist = np.linalg.norm(rel - np.clip(w, 0.0, 1.0)[..., None] * ab, axis=3).min(axis=2)
        out[sel] = dist.max(axis=1)
    return out


# ---------------------------------------------------------------------------------------------
# The entry point
# ---------------------------------------------------------------------------------------------


def read_svg_items(path: str, *, path_id: str | None = None, scale: float = 1.0,
                   move=(0.0, 0.0), tolerance: float | None = None,
                   display_name: str | None = None) -> SvgProfile:
    """The profile items of one path of an SVG file.

    path: the file, already resolved and confined to the model's folder by the caller (it is
    opened without following a final symbolic link). path_id: the id of the path (None: the
    file's only path). scale (non-zero), move (X, Z): applied after SVG y → −z. tolerance: the
    largest distance of the limit curve from a Bézier, in model units (default 1e-3 of the
    largest side of the path's bounding box). display_name: how messages name the file (default
    its base name). Raises `SvgError`.
    """
    name = repr(printable(display_name if display_name is not None else os.path.basename(path)))
    scale = float(scale)
    mx, mz = (float(v) for v in move)
    if not (math.isfinite(scale) and scale != 0 and abs(scale) <= MAX_COORDINATE):
        raise SvgError(f"the scale of an SVG path must be a non-zero number, got {scale:g}")
    if not (math.isfinite(mx) and math.isfinite(mz)):
        raise SvgError("the move of an SVG path must be finite")
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance > 0):
        raise SvgError(f"the tolerance must be a positive number, got {tolerance:g}")
    root = _parse_xml(_read_bytes(path, name), name)
    mm = _document_mm(root)
    found, by_id = _shapes(root)
    chosen = _choose(found, by_id, path_id, name)
    what = _describe(chosen.elem, chosen.local, chosen.index)
    segs, closed = _element_segments(chosen.elem, chosen.local, what)
    model = _to_model(segs, closed, chosen.ctm, scale, (mx, mz), what,
                      chosen.elem.get("d") if chosen.local == "path" else None)
    if not model:
        raise SvgError(f"{what} draws nothing (no segment of non-zero length)")
    allp = np.concatenate([s.pts for s in model])
    size = float(np.ptp(allp, axis=0).max())
    if size <= 0:
        raise SvgError(f"{what} has no extent: all its points coincide")
    model, closed = _clean(model, closed, size)
    if not model:
        raise SvgError(f"{what} draws nothing (no segment of non-zero length)")
    bbox = _bbox(model)
    size = max(bbox[2] - bbox[0], bbox[3] - bbox[1])
    tol = DEFAULT_RELATIVE_TOLERANCE * size if tolerance is None else float(tolerance)
    if tol < MIN_RELATIVE_TOLERANCE * size:
        raise SvgError(f"the tolerance {tol:.3g} is below {MIN_RELATIVE_TOLERANCE:g} of the "
                       f"path's size ({size:.6g}), which floating point cannot promise")
    flat: list[_Seg] = []
    for s in model:
        flat.extend(_ellipse_cubics(s, tol) if s.kind == "E" else [s])
    pieces, loop = _groups(flat, closed)
    runs = [np.array([s.pts for s in run]) for kind, run in pieces if kind == "C"]
    tables = np.split(_arc_tables(np.concatenate(runs)), np.cumsum([len(r) for r in runs])[:-1]) \
        if runs else []
    stretches = [_Stretch(c, loop, [s.where for s in run], t) for c, t, (_, run)
                 in zip(runs, tables, [p for p in pieces if p[0] == "C"], strict=True)]
    deviation = _fit(stretches, tol) if stretches else 0.0
    items = _items(pieces, stretches, closed, loop)
    ids = tuple(f.elem.get("id") for f in found if f.elem.get("id") is not None)
    count = sum(len(it.points) for it in items if isinstance(it, SvgThrough))
    return SvgProfile(tuple(items), closed, ids, bbox, tol, deviation,
                      chosen.elem.get("id"), mm, count)


def _items(pieces, stretches, closed: bool, loop: bool) -> list:
    def corner(p):
        return SvgCorner(float(p[0]), float(p[1]))

    def through(st, q):
        return SvgThrough(tuple((float(x), float(z)) for x, z in q))

    if loop:
        st = stretches[0]
        return [through(st, st.points(st.knots))]
    items: list = [corner(pieces[0][1][0].pts[0])]
    it = iter(stretches)
    for kind, run in pieces:
        if kind == "O":
            items.append(_merged_arc(run))
        elif kind == "C":
            st = next(it)
            items.append(through(st, st.points(st.knots[1:-1])))
        items.append(corner(run[-1].pts[-1]))
    if closed:
        items.pop()  # the last corner is the first
    return items


def _document_mm(root) -> float | None:
    """Millimetres per user unit that the root's width (or height) and viewBox declare: a
    physical width over the viewBox's width (without a viewBox a user unit is a CSS pixel)."""
    vb = root.get("viewBox")
    try:
        box = _numbers(vb, "the viewBox") if vb else None
    except SvgError:
        box = None
    for attr, k in (("width", 2), ("height", 3)):
        mm = _physical_mm(root.get(attr))
        if mm is None:
            continue
        if box is None:
            return 25.4 / 96.0
        if len(box) == 4 and box[k] > 0:
            return mm / box[k]
    return None
