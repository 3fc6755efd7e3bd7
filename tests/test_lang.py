"""The language: every construct parses and evaluates as the contract says."""

import math

import pytest

from revsub.lang import ast
from revsub.lang.compile import compile_source, parse_override
from revsub.lang.parser import parse
from revsub.lang.source import RsubError, Source
from revsub.model import load


def value(expr: str) -> float:
    desc = compile_source(Source("t.rsub", f"let v = {expr}\n"))
    return desc.values["v"]


@pytest.mark.parametrize(
    "expr, want",
    [
        ("1 + 2 * 3", 7),
        ("(1 + 2) * 3", 9),
        ("1 - 2 - 3", -4),
        ("8 / 2 / 2", 2),
        ("2 ^ 3 ^ 2", 512),  # right-associative
        ("-2 ^ 2", -4),  # ^ binds tighter than unary minus
        ("(-2) ^ 2", 4),
        ("2 ^ -1", 0.5),
        ("2 ^ -2 ^ 2", 2 ** -(2**2)),
        ("--2", 2),
        ("-(-(3))", 3),
        ("12", 12),
        ("1.5", 1.5),
        (".5", 0.5),
        ("1e-3", 1e-3),
        ("2.5E+2", 250),
        ("pi", math.pi),
        ("sin(30)", 0.5),
        ("sin(180)", 0.0),
        ("cos(90)", 0.0),
        ("cos(60)", 0.5),
        ("cos(-60)", 0.5),
        ("sin(390)", 0.5),
        ("tan(45)", 1.0),
        ("asin(1)", 90.0),
        ("acos(0)", 90.0),
        ("atan(1)", 45.0),
        ("atan2(1, 1)", 45.0),
        ("atan2(0, -1)", 180.0),
        ("sqrt(16)", 4.0),
        ("abs(-3)", 3.0),
        ("min(3, 1, 2)", 1.0),
        ("max(3, 1, 2)", 3.0),
        ("floor(-1.5)", -2.0),
        ("ceil(1.2)", 2.0),
        ("round(2.5)", 3.0),
        ("round(-2.5)", -3.0),
        ("round(2.4)", 2.0),
        ("exp(0)", 1.0),
        ("log(exp(2))", 2.0),
        ("arc_tension(4)", 0.0),
        ("arc_tension(6)", 0.5),
        ("arc_tension(3)", -0.5),
        ("arc_tension(8)", math.cos(math.pi / 4)),
        ("arc_tension(12)", math.cos(math.pi / 6)),
    ],
)
def test_expressions(expr, want):
    assert value(expr) == pytest.approx(want, rel=1e-15, abs=1e-15)


def test_exact_degree_values():
    # exact, not merely close: tensions of 0 and 0.5 matter to the scheme's closed forms
    assert value("arc_tension(4)") == 0.0
    assert value("arc_tension(6)") == 0.5
    assert value("sin(180)") == 0.0


@pytest.mark.parametrize(
    "expr, message",
    [
        ("1 / 0", "division by zero"),
        ("log(0)", "log(0): the argument must be positive"),
        ("sqrt(-1)", "sqrt(-1): the argument must not be negative"),
        ("10 ^ 400", "not a finite number"),
        ("(-8) ^ (1/3)", "is not a real number"),
        ("tan(90)", "tan(90) is infinite"),
        ("asin(2)", "between -1 and 1"),
        ("exp(1000)", "not a finite number"),
        ("1e308 * 10", "not a finite number"),
        ("0 ^ -1", "division by zero"),
        ("arc_tension(0)", "division by zero"),
    ],
)
def test_non_finite_is_a_located_error(expr, message):
    with pytest.raises(RsubError) as e:
        value(expr)
    assert message in e.value.message
    assert e.value.span.line == 1 and e.value.span.column >= 9


def test_every_construct():
    text = """
# every statement, item and option
units cm
param r = 20
param h = 2.5 * r
let foot = 0.8 * r
let k = arc_tension(8)
profile body {
    default tension 1
    (0, 0)
    (foot, 0) sharp
    (1.3*r, 0.3*h) tension 4
    (0.6*r, 0.7*h) sharp tension 2
    (r, h) tension 0 sharp
    default tension -1
    (0, h)
}
profile ring closed { circle center (30, 0) radius 5 points 8 }
profile ball { circle center (0, 0) radius 10 points 8 }
profile lip { (10, 0) (12, 5) (11, 10) (14, 15) }
profile poly closed { (5, 0) (8, 0) tension k (8, 3) (5, 3) }
solid vase = revolve body segments 12 levels 2 poles pi limit on
solid vase2 = revolve body poles interpolate levels 1 limit off
solid torus = revolve ring segments 16 levels 2
solid sphere = revolve ball levels 2
surface shade = revolve lip ends extend levels 2
surface shade2 = revolve lip ends interpolate levels 1
solid box = revolve poly segments 3 levels 1
export vase "vase.stl"
export vase "sub dir/vase \\"q\\".obj"
"""
    model = load(Source("all.rsub", text))
    assert model.units == "cm"
    assert set(model.shapes) == {"vase", "vase2", "torus", "sphere", "shade", "shade2", "box"}
    assert [e.path for e in model.description.exports] == ["vase.stl", 'sub dir/vase "q".obj']
    body = model.profiles["body"]
    assert body.points.shape == (1 + 3 + 1 + 3 + 3 + 1, 2)
    # the tension after a point belongs to that point's segment, sharp copies included
    assert list(body.tensions) == [1, 1, 1, 1, 4, 2, 2, 2, 0, 0, 0]
    assert model.profiles["poly"].tensions[1] == pytest.approx(math.cos(math.pi / 4))
    for shape in model.shapes.values():
        mesh = shape.mesh()
        assert (mesh.vertices.shape[0], mesh.triangulate().shape[0]) == shape.size


def test_name_then_parenthesis_is_not_a_call():
    # `tension k` at the end of one line and a point on the next
    text = "let k = 2\nprofile p {\n (0, 0) tension k\n (5, 0)\n (0, 5)\n}\n"
    prog = parse(Source("t.rsub", text))
    prof = prog.statements[1]
    assert isinstance(prof, ast.ProfileDef) and len(prof.items) == 3


def test_names_that_start_like_keywords():
    text = "let sinus = 1\nlet pie = 2\nlet tensions = sinus + pie\n"
    desc = compile_source(Source("t.rsub", text))
    assert desc.values["tensions"] == 3


def test_overrides_flow_into_later_params():
    src = Source("t.rsub", "param r = 20\nparam h = 2.5 * r\nlet foot = 0.8 * r\n")
    desc = compile_source(src, {"r": 25.0})
    assert desc.values == {"r": 25.0, "h": 62.5, "foot": 20.0}
    assert desc.params == {"r": 25.0, "h": 62.5}  # the params, not the lets
    assert compile_source(src).params == {"r": 20.0, "h": 50.0}


@pytest.mark.parametrize("text", ["r=25", " r = 25 ", "r=2.5e1", "r=-3"])
def test_parse_override(text):
    name, v = parse_override(text)
    assert name == "r" and v == float(text.split("=")[1])


@pytest.mark.parametrize("text", ["r", "=3", "r=abc", "r=nan", "r=inf", "r=", "r=1_0", "r=\u0663",
                                  "r=1e400", "r=0x10"])
def test_parse_override_refuses(text):
    with pytest.raises(ValueError):
        parse_override(text)


def test_comments_whitespace_crlf_tabs_bom():
    base = "param r = 20 # c\nprofile p {\n\t(0, 0)\t(r, 0)\n  (0, r)\n}\nsolid s = revolve p\n"
    variants = [
        base,
        base.replace("\n", "\r\n"),
        "\ufeff" + base,
        base.replace("  ", "\t\t"),
    ]
    sizes = set()
    for text in variants:
        src = Source.from_bytes(text.encode("utf-8"), "t.rsub")
        model = load(src)
        sizes.add(model.shapes["s"].size)
    assert len(sizes) == 1


def test_crlf_error_columns_match_lf():
    text = "param r = 20\nlet q = r *\n"
    msgs = []
    for t in (text, text.replace("\n", "\r\n")):
        with pytest.raises(RsubError) as e:
            compile_source(Source.from_bytes(t.encode(), "t.rsub"))
        msgs.append(e.value.render())
    assert msgs[0] == msgs[1]


def test_error_at_end_of_file_points_at_last_line():
    text = "profile p {\n  (0, 0)\n  (5, 0)\n\n\n   \n"
    with pytest.raises(RsubError) as e:
        parse(Source("t.rsub", text))
    assert e.value.span.line == 3
    assert "end of file" in e.value.message


def test_caret_under_tabbed_text():
    text = "profile p {\n\t(0, 0)\t(5,\t0)\ttension -2\n\t(0, 5)\n}\n"
    with pytest.raises(RsubError) as e:
        load(Source("t.rsub", text))
    _, line, caret = e.value.render().split("\n")
    col = caret.index("^")
    assert line[col:].startswith("tension -2")
    assert caret.count("~") == len("tension -2") - 1


def test_semantic_errors_are_all_reported():
    text = (
        "profile p {\n (0, 0)\n (-1, 0)\n (1, 1) tension -5\n (0, 2)\n}\n"
        "solid a = revolve p segments 5\nsolid b = revolve q\nexport a \"a.xyz\"\n"
    )
    with pytest.raises(RsubError) as e:
        load(Source("t.rsub", text))
    lines = [d.span.line for d in e.value.diagnostics]
    assert lines == sorted(lines)
    assert {3, 4, 8, 9} <= set(lines)


def test_the_grammar_agrees_with_the_vocabulary():
    """The words of revsub.lang.vocabulary are the grammar's: every keyword is a literal of
    grammar/revsub.lark, every function is in its FUNC terminal, every option and statement a
    literal; and the grammar has no literal word the vocabulary does not name (the modifier
    round is the function's name)."""
    import re as _re

    from revsub.lang import vocabulary as v
    from revsub.lang.parser import grammar_text

    text = grammar_text()
    literals = set(_re.findall(r'"([a-z_]+)"', text))
    func = _re.search(r"FUNC[.\d]*:\s*/\(([^)]*)\)", text).group(1).split("|")
    assert set(func) == v.FUNCTIONS
    assert v.KEYWORDS <= literals
    assert set(v.OPTIONS) <= literals and set(v.STATEMENTS) <= literals
    # `(X, Z) round R` (version 2) spells the function name round after a point, where no
    # call can stand
    words = v.KEYWORDS | v.CONTEXTUAL | {"round"}
    assert literals <= words, literals - words
    assert not v.CONTEXTUAL & v.KEYWORDS
