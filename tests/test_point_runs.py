"""Runs of plain points (issue 18): the fast parser reads a run of points ``(x, z)`` of plain
numbers in one match into an `ast.PointRun`, and compile and model read it whole, as arrays.

The rule is "same AST, spans and errors": with runs taken from the first point
(POINT_RUN_MIN = 1) and with no runs at all, every file gives the same AST (equal to lark's), the
same Description, the same model arrays and the very same errors, located alike. Checked on the
examples, every error file, the generated and mutated files of test_fuzz.py, and point-heavy
files with bad points in them.
"""

import math
import pickle
import random
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fuzz import mutated, programs

from revsub.lang import ast, fastparse
from revsub.lang.compile import PointSpecRun, compile_source, point_columns
from revsub.lang.fastparse import GiveUp, parse_fast
from revsub.lang.parser import parse_lark
from revsub.lang.source import RsubError, Source
from revsub.model import load

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "examples").glob("*.rsub")) + sorted((ROOT / "tests" / "errors").glob(
    "*.rsub"))
NEVER = 10**9


def _outcome(src: Source):
    """What loading a source gives: its AST (or error), Description and model (or error), and
    for each shape the outcome of its limit check."""
    try:
        prog = parse_fast(src)
    except GiveUp:
        prog = "gave up"
    except RsubError as exc:
        prog = ("error", str(exc), exc.diagnostics)
    try:
        desc = compile_source(src)
    except RsubError as exc:
        desc = ("error", str(exc), exc.diagnostics)
    try:
        model = load(src, max_triangles=30_000)
    except RsubError as exc:
        return prog, desc, ("error", str(exc), exc.diagnostics)
    arrays = {n: (p.kind, p.points.tolist(), p.tensions.tolist(), p.spec)
              for n, p in model.profiles.items()}
    limits = {}
    for name in model.shapes:
        try:
            model.check_limit(name)
            limits[name] = "simple"
        except RsubError as exc:
            limits[name] = str(exc)
    return prog, desc, (arrays, limits)


def same_with_and_without_runs(src: Source, monkeypatch, least: int = 1) -> None:
    monkeypatch.setattr(fastparse, "POINT_RUN_MIN", least)
    runs = _outcome(src)
    monkeypatch.setattr(fastparse, "POINT_RUN_MIN", NEVER)
    plain = _outcome(src)
    assert runs == plain
    # bit for bit: -0.0 stays -0.0
    if isinstance(runs[2][0], dict):
        for n, (_, pts, _, _) in runs[2][0].items():
            assert [math.copysign(1, v) for r in pts for v in r] == \
                [math.copysign(1, v) for r in plain[2][0][n][1] for v in r]


def _read(path: Path) -> Source | None:
    try:
        return Source.from_file(str(path))
    except RsubError:  # not even text (tests/errors/invalid_utf8.rsub …)
        return None


def _text_with_runs(src: Source | None, monkeypatch) -> bool:
    if src is None:
        return False
    monkeypatch.setattr(fastparse, "POINT_RUN_MIN", 1)
    try:
        prog = parse_fast(src)
    except (GiveUp, RsubError):
        return False
    return any(type(st) is ast.ProfileDef and type(st.items) is ast.RunTuple
               for st in prog.statements)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_repository_files(path, monkeypatch):
    src = _read(path)
    if src is not None:
        same_with_and_without_runs(src, monkeypatch)


def test_the_examples_have_runs(monkeypatch):
    """(so that the comparisons above compare something)"""
    with_runs = [p for p in FILES if _text_with_runs(_read(p), monkeypatch)]
    assert len(with_runs) > len(FILES) // 3


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(programs)
def test_generated_programs(monkeypatch, text):
    same_with_and_without_runs(Source("t.rsub", text), monkeypatch)


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated())
def test_mutated_files(monkeypatch, data):
    try:
        src = Source.from_bytes(data, "t.rsub")
    except RsubError:
        return
    same_with_and_without_runs(src, monkeypatch)


# -- point-heavy files with bad points ------------------------------------------------------------


def heavy(n: int, seed: int, bad: list[str]) -> str:
    """An axis profile of n points, with each line of ``bad`` put at a random place."""
    rng = random.Random(seed)
    lines = ["(0, 0)"] + [f"({1 + i % 7}.25, {i + 1})" for i in range(n - 2)] + [f"(0, {n - 1})"]
    for b in bad:
        lines.insert(rng.randrange(1, len(lines)), b)
    return "profile p {\n" + "\n".join(lines) + "\n}\nsolid s = revolve p segments 4 levels 0\n"


BAD = [
    "(-3, 5.5)",            # x < 0
    "(1e400, 2)",           # not a finite number
    "(2, -1e999)",
    "(0, 17.5)",            # on the axis between the poles
    "(1e-9, 4.5)",          # near it
    "(3, 2.000000000001)",  # closer than MIN_GAP to a neighbour, or crossing
    "(9, 40.5) sharp",      # a modifier: the run stops there
    "(- 4, 8)",             # a minus with a space: read point by point
    "(4,8) tension 0.5",
    "default tension 2",
    "# a comment",
    "(2, 3) (4, 5)\t(6,7)",  # several on one line
    "(007, 1.)",            # number forms
    "(.5, 2e3)",
    "(-0, -0.0)",
    "(r, 2)",               # a name: unknown
    "(2e13, 5)",            # over MAX_COORDINATE
    "(3, 20.5)",            # crosses the polygon
    # what the quick reading of a run leaves to the regular expression
    "(1 + 2, 3)",
    "(1,\n2.5)",
    "(1, 2) 5",             # a syntax error
    "(9007199254740993, 5)",
    "(" + "1" * 400 + ", 2)",
    "(1e+2, 3E-1)",
    "(2, 3)(4, 5.5)",
    "(3, 4) (5, 6",         # unclosed
    "(3, 4) round 1",
    "-(0, 10)",             # minus signs where no coordinate starts
    "-(3, 10)",
    "(3, 4)-(5, 6)",
    "(3-, 4)",
    "(--3, 4)",
    "(3, 4-)",
    "(1,2)1(3,4)",          # stray numbers between points
    "(1,2)(3,4)5",
    "(1,2)0(3,4)",
    "(1,2)1.5(3,4)",
    "(1, 2)e5(3, 4)",
    "(1, 2)\t7\n(3, 4)",
]


@pytest.mark.parametrize("seed", range(12))
def test_heavy_files_with_bad_points(seed, monkeypatch):
    rng = random.Random(seed)
    bad = rng.sample(BAD, rng.randrange(0, 5))
    src = Source("t.rsub", heavy(400, seed, bad))
    for least in (1, 2, 32):
        same_with_and_without_runs(src, monkeypatch, least)


@pytest.mark.parametrize("bad", BAD)
def test_each_bad_point_in_a_heavy_file(bad, monkeypatch):
    src = Source("t.rsub", heavy(300, 7, [bad]))
    same_with_and_without_runs(src, monkeypatch, 32)


def test_closed_and_open_heavy_profiles(monkeypatch):
    ring = " ".join(f"({20 + 5 * math.cos(2 * math.pi * i / 200):.6g}, "
                    f"{5 * math.sin(2 * math.pi * i / 200):.6g})" for i in range(200))
    for text in (f"profile p closed {{ {ring} }}\nsolid s = revolve p\n",
                 f"profile p {{ {ring} }}\nsurface s = revolve p\n",
                 f"profile p closed {{ {ring} (0, 0) }}\nsolid s = revolve p\n",
                 f"profile p closed {{ {ring} {ring} }}\nsolid s = revolve p\n",
                 "profile p { " + "(1, 1) " * 100 + "}\nsolid s = revolve p\n"):
        same_with_and_without_runs(Source("t.rsub", text), monkeypatch, 32)


def test_the_point_limit_with_runs(monkeypatch):
    monkeypatch.setattr(fastparse, "MAX_POINTS", 100)
    for n in (99, 100, 101, 150):
        text = "profile p {\n" + "\n".join(f"({1 + i % 7}, {i})" for i in range(n)) + "\n}\n"
        src = Source("t.rsub", text)
        monkeypatch.setattr(fastparse, "POINT_RUN_MIN", 1)
        a = _outcome(src)[0]
        monkeypatch.setattr(fastparse, "POINT_RUN_MIN", NEVER)
        b = _outcome(src)[0]
        assert a == b
        assert (type(a) is tuple) == (n > 100)


# -- the pieces --------------------------------------------------------------------------------


def test_a_run_is_its_points(monkeypatch):
    monkeypatch.setattr(fastparse, "POINT_RUN_MIN", 3)
    text = "profile p {\n  (0, 0) (1.5, -2)\n\t(-3,4e1)\n(0, 9) sharp (5, 5) }\n"
    src = Source("t.rsub", text)
    fast, slow = parse_fast(src), parse_lark(src)
    items = fast.statements[0].items
    assert type(items) is ast.RunTuple and fast == slow
    run = items.chunks[0]
    assert type(run) is ast.PointRun and len(run) == 3 and len(items.chunks) == 3
    assert list(run.x) == [0.0, 1.5, -3.0] and list(run.z) == [0.0, -2.0, 40.0]
    want = slow.statements[0].items
    assert len(items) == len(want) == 5
    assert [items[i] for i in range(-5, 5)] == list(want) * 2
    assert items[1:4] == want[1:4] and items[::-2] == want[::-2]
    assert tuple(reversed(items)) == tuple(reversed(want))
    assert items == want and want == items and not items != want
    assert items != want[:4] and items != list(want)
    assert hash(items) == hash(want) and repr(items) == repr(want)
    assert want[2] in items
    assert items[1].z.span == want[1].z.span and type(items[1].z) is fastparse.Signed
    with pytest.raises(IndexError):
        items[5]
    back = pickle.loads(pickle.dumps(fast))
    assert back == slow and type(back.statements[0].items) is ast.RunTuple
    # every other operation of a tuple: the expanded tuple's
    w = tuple(want)
    assert items + (1,) == w + (1,) and (1,) + items == (1,) + w and items + items == w + w  # noqa: RUF005  (concatenation is what is tested)
    assert items * 2 == w * 2 and 2 * items == 2 * w and items * 0 == ()
    for x in (w[0], w[3], w[4]):
        assert items.index(x) == w.index(x) and items.count(x) == w.count(x)
    assert items.index(w[4], 1) == w.index(w[4], 1)
    with pytest.raises(ValueError):
        items.index(w[0], 1, 3)
    assert list(items) == list(w) and tuple(items) == w and [*items] == [*w]
    a, b, *rest = items
    assert (a, b, *rest) == w
    for other in (w, w[:4], (*w, w[0])):
        for op in ("__lt__", "__le__", "__gt__", "__ge__"):
            try:
                expected = getattr(w, op)(other)
            except TypeError:  # nodes are not ordered: the same error
                with pytest.raises(TypeError):
                    getattr(items, op)(other)
            else:
                assert getattr(items, op)(other) == expected


def test_the_columns_of_a_run(monkeypatch):
    monkeypatch.setattr(fastparse, "POINT_RUN_MIN", 2)
    text = "profile p {\n(0, 0) (1, 1) (2, 2)\ndefault tension 3\n(3, 3) (4, 4) (5, 5) sharp\n}\n"
    desc = compile_source(Source("t.rsub", text))
    pts = desc.profiles["p"].points
    runs = [c for c in ast.chunks(pts) if type(c) is PointSpecRun]
    # a run ends before a point followed by anything but '(' or '}'
    assert [len(r) for r in runs] == [2, 2] and [r.tension for r in runs] == [1.0, 3.0]
    x, z, t, sharp, through = point_columns(pts)
    assert list(x) == list(z) == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert list(t) == [1.0] * 3 + [3.0] * 3
    assert list(sharp) == [0] * 5 + [1] and list(through) == [0] * 6
    assert np.array_equal(np.frombuffer(x), [p.x for p in pts])


def test_a_big_file_reads_as_runs():
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from parser_speed import points_file

    prog = parse_fast(Source("t.rsub", points_file(10_000)))
    items = prog.statements[0].items
    assert type(items) is ast.RunTuple and len(items) == 10_000
    assert [type(c) for c in items.chunks] == [ast.PointRun]
    assert items[-1].coords_span.line == 10_001


def test_each_stretch_is_scanned_a_bounded_number_of_times(monkeypatch):
    """A long stretch of run characters that is not one run (a point the quick reading leaves
    to the regular expression, every few points) is not scanned again for each point."""
    scanned = []
    real = fastparse._RUN_CHARS

    def counting(text, pos):
        m = real(text, pos)
        scanned.append(m.end() - pos)
        return m

    monkeypatch.setattr(fastparse, "_RUN_CHARS", counting)
    for body in ["(1,2) (3,4) (- 5, 6) " * 3000, "(1,2) (3,4)\n(1.,2)\n" * 3000,
                 "(1, 2) # c\n" * 3000, "(1, 2)\n" * 3000 + "(1,\n2)\n" + "(1, 2)\n" * 50]:
        text = "profile p {" + body + "}"
        scanned.clear()
        parse_fast(Source("t.rsub", text))
        assert sum(scanned) <= 3 * len(text)


_pieces = st.lists(st.sampled_from(["(", ")", ",", " ", "\t", "\n", "-", "+", "0", "1", "7",
                                    ".", "e", "E", "(1, 2)", "(-3,4.5)", "(0, -0)", "(1e3, 2)",
                                    ") (", "}", "#", "sharp", "x"]), max_size=40).map("".join)


@settings(max_examples=1500, deadline=None, suppress_health_check=list(HealthCheck))
@given(_pieces)
def test_any_text_of_run_characters(monkeypatch, text):
    """Texts made mostly of the characters of runs, after a few plain points: the quick
    reading of a run takes only what the regular expression and the point-by-point reading
    take, with the same AST (or both give up, or raise the same error)."""
    src = Source("t.rsub", "profile p {\n(0, 0) (1, 2) (3, 4) " + text + "\n}\n")
    outcomes = []
    for least in (1, NEVER):
        monkeypatch.setattr(fastparse, "POINT_RUN_MIN", least)
        try:
            outcomes.append(parse_fast(src))
        except GiveUp:
            outcomes.append("gave up")
        except RsubError as exc:
            outcomes.append(str(exc))
    assert outcomes[0] == outcomes[1]
