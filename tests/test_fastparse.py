"""The fast path of the parser (revsub/lang/fastparse.py) against lark's path, the specification.

On every example, every error case, generated and mutated files (the strategies of test_fuzz.py)
and targeted cases, the fast path must build the very AST lark builds — dataclass equality, so
every node's class and every span — or raise the very error lark raises (the limits, string
escapes), or give up (GiveUp) and leave the file to lark. It may never build a different AST.
"""

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from test_fuzz import SEEDS, mutated, programs

from revsub.lang import ast, fastparse, parser, records
from revsub.lang.fastparse import GiveUp, Signed, parse_fast
from revsub.lang.parser import parse, parse_lark
from revsub.lang.source import RsubError, Source, Span
from revsub.lang.vocabulary import FUNCTIONS, KEYWORDS

ROOT = Path(__file__).resolve().parents[1]
RESERVED = KEYWORDS | FUNCTIONS


def _lark(src: Source):
    try:
        return parse_lark(src)
    except RsubError as exc:
        return exc


def _fast(src: Source):
    try:
        return parse_fast(src)
    except GiveUp:
        return None
    except RsubError as exc:
        return exc


def _same_error(a: RsubError, b: RsubError) -> bool:
    return a.diagnostics == b.diagnostics and str(a) == str(b)


def compare(src: Source) -> str:
    """Check the two paths on one source; say what the fast path did ("same", "same error",
    "gave up"). A different AST or a different error fails."""
    slow, fast = _lark(src), _fast(src)
    if fast is None:
        return "gave up"
    if isinstance(fast, RsubError):
        assert isinstance(slow, RsubError), f"fast path refused what lark accepts: {fast}"
        assert _same_error(fast, slow), f"fast:\n{fast}\nlark:\n{slow}"
        return "same error"
    assert not isinstance(slow, RsubError), f"fast path accepted what lark refuses:\n{slow}"
    assert fast == slow
    return "same"


def check(text: str) -> str:
    return compare(Source("t.rsub", text))


def _names(node):
    """Every name-like word of a program (where a reserved word makes the fast path give up)."""
    if isinstance(node, ast.Name):
        yield node.id
    if isinstance(node, ast.Param | ast.ProfileDef | ast.Export):
        yield node.name
    if isinstance(node, ast.ShapeDef):
        yield node.name
        yield node.profile
    if isinstance(node, ast.Units):
        yield node.unit
    if isinstance(node, ast.Option) and node.word is not None and node.name != "poles":
        yield node.word
    if records.is_record(node):
        for f in records.fields(node):
            yield from _names(getattr(node, f.name))
    elif isinstance(node, tuple):
        for x in node:
            yield from _names(x)


# -- the files of the repository -----------------------------------------------------------------

FILES = sorted((ROOT / "examples").glob("*.rsub")) + sorted(
    (ROOT / "tests" / "errors").glob("*.rsub")
)


@pytest.mark.parametrize("path", FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_repository_files(path):
    try:
        src = Source.from_file(str(path))
    except RsubError:
        return  # refused before parsing (invalid UTF-8)
    what = compare(src)
    if path.parent.name == "examples":
        assert what == "same"


def test_every_example_is_parsed_by_the_fast_path():
    decided = [compare(Source.from_file(str(p))) for p in FILES if p.parent.name == "examples"]
    assert decided and set(decided) == {"same"}


# -- generated and mutated files -------------------------------------------------------------


@settings(max_examples=600, deadline=None, suppress_health_check=list(HealthCheck))
@given(programs)
def test_generated_programs(text):
    src = Source("t.rsub", text)
    what = compare(src)
    event(what)
    if what == "gave up":
        slow = _lark(src)
        if not isinstance(slow, RsubError):
            # lark's contextual lexer reads a reserved word as a name where only a name fits
            # (``let sin = 1``): the fast path leaves that to lark, and nothing else
            assert set(_names(slow)) & RESERVED, text


@settings(max_examples=600, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated())
def test_mutated_files(data):
    try:
        src = Source.from_bytes(data, "t.rsub")
    except RsubError:
        return
    event(compare(src))


def test_the_seeds_are_decided_by_the_fast_path():
    decided = [check(text) for text in SEEDS]
    assert decided.count("same") >= len(SEEDS) - 4


# -- targeted cases ---------------------------------------------------------------------------

EXPRESSIONS = [
    "1", "-1", "--1", "- - 1", "-2^2", "2^-1^2", "(-2)^2", "-(2)^2", "(-2^2)", "-(-2)", "((1))",
    "(((-1)))", "a - -b", "a--b", "a- -b^2", "1-2-3", "1+2*3", "(1+2)*3", "2*3/4", "2/3*4",
    "a^b^c", "-a^-b^-c", "2^(1+1)", "(2^3)^2", "1*-2", "1+-2*-3^-4", "pi", "-pi", "2*pi*r",
    "min(max(1, 2), sin(pi))", "sqrt()", "arc_tension(1, 2, 3)", "atan2(-1, -(1))",
    "sin(-(a+b)*c)", "abs(-1)^2", "-abs(1)^2", "(sin(1))", "1e400", ".5", "5.", "1.e3",
    "2.5E+2", "1e-3", "007", "sinus + pie * x1", "levels_1 + _a", "(((((((((1)))))))))",
    "a*(b+c)-(d/e)^f", "r\t*\th", "1 # a comment\n + 2", "(\n1\n+\n2\n)",
    # runs of operators with lone operands (read a step at a time) and what ends them
    "1 + 2 ^ 3", "1 + 2 * 3 - 4 / 5 ^ 6", "a + b # c\n * d", "1 + sin(2) + pi + 3 - levels_1",
    "2 * 3 * 4 ^ 5 * 6", "1 +\n2 -\n3", "x*y*z+1-2", "1-2+3-4+5*6*7/8-9^2", "a/b/c/d+e",
    "1 + -2 + 3", "1 * -2 * 3", "1+2+3+(4)+5", "2*3*(4)*5", "1 + 2 *sqrt(3)",
    "+".join(["1"] * 500), "*".join(["r"] * 300) + "-" + "-".join(["1.5"] * 300),
]


@pytest.mark.parametrize("expr", EXPRESSIONS)
def test_expressions(expr):
    assert check(f"let x = {expr}\n") == "same"
    assert check(f"profile p {{ ({expr}, {expr}) tension {expr} }}\n") == "same"


POINTS = [
    "(1, 2)", "(-1, -2)", "( - 1 , 2 )", "(1,2)sharp", "(1, 2) sharp tension 3",
    "(1, 2) tension -3 sharp", "(1, 2) tension 2 tension 3", "(1,\n2)", "(1, 2 # c\n)",
    "(\t1,\t2\t)", "(1.5e3, .5)", "(r, h)", "(-r, 2*h)", "(1, 2)\n\n\n(3, 4)",
    "(1, 2)(3, 4)", "(1, 2) default tension 2 (3, 4)", "(1, 2) circle center (1, 2) radius 3 "
    "points 4", "(--1, 2)", "(1, -(2))", "((1), 2)", "(1, 2) sharp sharp",
]


@pytest.mark.parametrize("body", POINTS)
def test_points(body):
    assert check(f"profile p {{ {body} }}\n") == "same"
    assert check(f"profile p closed {{\n  {body}\n  (0, 0)\n}}\n") == "same"


STATEMENTS = [
    "", "\n\n", "# only a comment", "# a comment at the end without a line end\nlet a = 1 # x",
    "units mm", "units in", "param r = 20\nlet h = 2.5 * r", "profile p { }", "profile p closed {}",
    "solid s = revolve p", "surface s = revolve p segments 4 levels 2 poles pi",
    "solid s = revolve p poles interpolate ends extend limit off segments -4 levels 2^2",
    'export s "s.stl"', 'export s "a \\"quoted\\" \\\\ path.stl"', 'export s ""',
    'export s "é ü.stl"', "let default_x = 1 let lets = 2 let sharpen = pointsx",
    "let a = 1 let b = 2", "\tlet\ta\t=\t1\t",
    "let a = 1\n# \u2028 a line separator is not a line end\nlet b = 2",
    "profile p { default tension 1 circle center (1, 2) radius 3 points 8 }",
    "solid s = revolve p shell 2", "solid s = revolve p shell 2 rim round",
    "solid s = revolve p shell -0.5 rim flat segments 8",
    "param t = 1\nsolid s = revolve p levels 3 shell t * 2 rim round angle 90 tolerance 0.1",
    "solid s = revolve p shell 1 rim sideways", "solid s = revolve p shell (1) rim rim",
]


@pytest.mark.parametrize("text", STATEMENTS)
def test_statements(text):
    assert check(text) == "same"
    assert check(text + "\n") == "same"


def test_byte_order_mark_crlf_and_tabs_from_bytes():
    data = b"\xef\xbb\xbfparam r = 2\r\nprofile p {\r\n\t(0, 0)\t(r,\t1) sharp\r\n}\r\n"
    assert compare(Source.from_bytes(data, "t.rsub")) == "same"


@pytest.mark.parametrize("text", [
    "\ufefflet a = 1", "let a = 1\r\nlet b = 2", "let a = 1\rlet b = 2", "let é = 1",
    "let a = 1 @", "let a = (1", "let a = 1)", 'export a "x', "profile p { (1, 2) ) }",
    "let a = 1 2", "solid s = revolve p levels", "let a = sin", "let a = sin 1",
    "solid s = revolve p shell", "solid s = revolve p shell 2 rim", "solid s = revolve p rim x",
    "solid s = revolve p shell 2 rim 3",
])
def test_what_lark_refuses_the_fast_path_gives_up_on(text):
    assert isinstance(_lark(Source("t.rsub", text)), RsubError)
    assert check(text) == "gave up"


@pytest.mark.parametrize("text", [
    "let sin = 1", "param profile = 3", "let x = levels", "solid s = revolvexp",
    "profile p { default tensionx }", "solid s = revolve p ends sharp",
    "solid s = revolve p shell 2 rim sharp", "solid s = revolve p shell 2 rim sin",
])
def test_lark_quirks_are_left_to_lark(text):
    # lark's contextual lexer reads these; the fast path leaves them to lark
    assert not isinstance(_lark(Source("t.rsub", text)), RsubError)
    assert check(text) == "gave up"
    assert parse(Source("t.rsub", text)) == parse_lark(Source("t.rsub", text))


# -- the errors raised while parsing --------------------------------------------------------


@pytest.mark.parametrize("path", [
    'export a "a\\qb.stl"', 'export a "a\\nb.stl"', 'export a "a\x1bb.stl"',
    'export a "a\u202eb.stl"', 'export a "ok.stl"\nexport b "\\t"\nlet x = 1',
])
def test_string_errors_are_lark_s(path):
    assert check(path) == "same error"


def test_a_bad_string_before_a_syntax_error_is_the_syntax_error():
    assert check('export a "a\\qb.stl" )') == "gave up"
    assert check('export a "a\\qb.stl" @') == "gave up"


@pytest.mark.parametrize("text", [
    "let x = " + "(" * 201 + "1" + ")" * 201,
    "let x = " + "(" * 5000,
    "let x = " + "(" * 200 + "-(1)" + ")" * 200,
    "let x = " + "sin(" * 201 + "1" + ")" * 201,
    "profile p { (" + "(" * 200 + "1" + ")" * 200 + ", 0) }",
    "profile p { circle center (0, " + "(" * 200 + "1" + ")" * 200 + ") radius 1 points 3 }",
])
def test_nesting_errors_are_lark_s(text):
    assert check(text) == "same error"


def test_nesting_at_the_limit_is_parsed():
    assert check("let x = " + "(" * 200 + "1" + ")" * 200) == "same"
    assert check("let x = " + "min(" * 100 + "(" * 100 + "1" + ")" * 200) == "same"


def test_nesting_where_a_parenthesis_cannot_stand_is_lark_s():
    # lark counts the 201st '(' as it lexes it, before it sees that it cannot stand there
    text = "let x = " + "(" * 200 + "1 ("
    assert "nested deeper" in str(_lark(Source("t.rsub", text)))
    assert check(text) == "gave up"


@pytest.fixture
def few_points(monkeypatch):
    monkeypatch.setattr(fastparse, "MAX_POINTS", 10)
    monkeypatch.setattr(parser, "MAX_POINTS", 10)


@pytest.mark.parametrize("text", [
    "profile p { " + " ".join(f"({i}, {i})" for i in range(11)) + " }",
    "profile p { " + " ".join(f"({i}, {i})" for i in range(20)) + " }",
    "profile p { (0, 0) sharp (1, 1) sharp (2, 2) sharp (3, 3) (4, 4) sharp }",
    "profile p { " + " ".join(f"({i}, {i}) tension 2" for i in range(10)) + " (1, 1) (2, 2) }",
    "profile p { " + " ".join(f"(r*{i}, -{i})" for i in range(11)) + " }",
    "profile p { " + " ".join(f"({i}, {i})" for i in range(10)) + " }\nprofile q { (1, 2) }",
    "profile p { " + " ".join(f"({i}, {i})" for i in range(10)) + " (1, 1) default tension 1 }",
    "profile p { " + " ".join(f"({i}, {i})" for i in range(10)) + " (1, 1) circle center (1, 1)"
    " radius 1 points 3 }",
])
def test_the_point_limit_is_lark_s(few_points, text):
    assert check(text) == "same error"


@pytest.mark.parametrize("after", ["", " )", " @", " let", " (1, 2", " sharp ("])
def test_the_point_limit_is_only_raised_where_lark_reduces(few_points, after):
    text = "profile p { " + " ".join(f"({i}, {i})" for i in range(11)) + after
    assert check(text) in ("same error", "gave up")
    if after in (" )", " @", " let"):
        assert check(text) == "gave up"
        assert "control points" not in str(_lark(Source("t.rsub", text)))


def test_the_point_limit_of_the_real_file():
    text = "profile p {\n" + "\n".join(f"({1 + i % 7}, {i})" for i in range(100_001)) + "\n}\n"
    with pytest.raises(RsubError) as e:
        parse_fast(Source("t.rsub", text))
    assert e.value.message.startswith("more than 100,000 control points")
    assert e.value.span == Span(100_002, 1, 100_002, 1 + len("(6, 100000)"))


# -- construction ----------------------------------------------------------------------------


def test_the_nodes_built_through_their_slots_have_no_post_init():
    assert Span in fastparse.FAST_BUILT and ast.Point in fastparse.FAST_BUILT
    for cls in fastparse.FAST_BUILT:
        assert not hasattr(cls, "__post_init__")
        assert records.fields(cls) and "__dict__" not in dir(cls)


def test_both_paths_build_the_same_signed_class():
    slow = parse_lark(Source("t.rsub", "let x = -1"))
    assert type(slow.statements[0].expr) is Signed
    assert type(parse(Source("t.rsub", "let x = (-1)")).statements[0].expr) is ast.Negate


def test_the_garbage_collector_is_restored():
    import gc

    assert gc.isenabled()
    parse(Source("t.rsub", "let x = 1"))
    with pytest.raises(RsubError):
        parse(Source("t.rsub", "let x = 1 @"))
    assert gc.isenabled()
    gc.disable()
    try:
        parse(Source("t.rsub", "let x = 1"))
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_a_valid_model_never_imports_lark(tmp_path):
    m = tmp_path / "m.rsub"
    m.write_text((ROOT / "examples" / "vase.rsub").read_text())
    bad = tmp_path / "bad.rsub"
    bad.write_text("let x = 1 @\n")
    code = (
        "import sys\nfrom revsub.cli import main\n"
        f"assert main(['check', {str(m)!r}]) == 0\n"
        "print('LARK', 'lark' in sys.modules)\n"
        f"assert main(['check', {str(bad)!r}]) == 2\n"
        "print('LARK', 'lark' in sys.modules)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert [w for line in r.stdout.splitlines() if line.startswith("LARK ")
            for w in line.split()[1:]] == ["False", "True"]
    assert "bad.rsub:1:11: error: unexpected character '@'" in r.stderr
