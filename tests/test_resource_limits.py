"""Limits that keep revsub responsive: each refused at once with its own message, never a
RecursionError, MemoryError or a hang."""

import time

import pytest

from revsub.lang.compile import compile_source
from revsub.lang.parser import MAX_NESTING, MAX_POINTS
from revsub.lang.source import MAX_FILE_BYTES, RsubError, Source
from revsub.model import load


def test_file_over_the_size_limit_is_refused_before_reading(tmp_path):
    p = tmp_path / "big.rsub"
    with open(p, "wb") as fh:
        fh.truncate(MAX_FILE_BYTES + 1)  # sparse: nothing to read, the size alone decides
    t = time.perf_counter()
    with pytest.raises(RsubError) as e:
        Source.from_file(str(p))
    assert time.perf_counter() - t < 1.0
    assert "over the limit of 2,097,152 bytes (2 MiB)" in e.value.message
    assert e.value.render().startswith(f"{p}: error: ")


def test_file_at_the_size_limit_is_read():
    data = b"#" * (MAX_FILE_BYTES - 1) + b"\n"
    assert Source.from_bytes(data, "x.rsub").text.startswith("##")


def test_nesting_limit():
    ok = "let x = " + "(" * MAX_NESTING + "1" + ")" * MAX_NESTING + "\n"
    assert compile_source(Source("t.rsub", ok)).values["x"] == 1
    deep = "let x = " + "(" * (MAX_NESTING + 1) + "1" + ")" * (MAX_NESTING + 1) + "\n"
    with pytest.raises(RsubError) as e:
        compile_source(Source("t.rsub", deep))
    assert e.value.message == "parentheses are nested deeper than 200 levels"
    assert e.value.span.column == 9 + MAX_NESTING


def test_unclosed_parentheses_do_not_hang():
    text = "let x = " + "(" * 1_000_000
    t = time.perf_counter()
    with pytest.raises(RsubError) as e:
        compile_source(Source("t.rsub", text))
    assert time.perf_counter() - t < 2.0
    assert "nested deeper" in e.value.message


@pytest.mark.parametrize(
    "expr",
    [
        "-" * 200_000 + "1",  # a long run of unary minus
        "+".join(["1"] * 100_000),  # a long sum
        "*".join(["1"] * 100_000),
        "^".join(["1"] * 50_000),  # a long power chain (right-associative)
    ],
)
def test_long_flat_expressions_need_no_recursion(expr):
    assert compile_source(Source("t.rsub", f"let x = {expr}\n")).values["x"] in (1.0, 1e5)


def test_overflowing_power_chain_is_located():
    with pytest.raises(RsubError) as e:
        compile_source(Source("t.rsub", "let x = " + "^".join(["10"] * 5000) + "\n"))
    assert "not a finite number" in e.value.message


def _points_file(n_plain: int, n_sharp: int = 0) -> str:
    lines = ["profile p {", "(0, 0)"]
    lines += [f"({1 + i % 7}, {i + 1}) sharp" for i in range(n_sharp)]
    lines += [f"({1 + i % 7}, {n_sharp + i + 1})" for i in range(n_plain)]
    lines += [f"(0, {n_sharp + n_plain + 1})", "}", "solid s = revolve p segments 4 levels 0"]
    return "\n".join(lines) + "\n"


def test_exactly_the_point_limit_is_accepted():
    # 2 poles + 33,332 sharp points (×3) + 2 plain = 100,000 control points
    text = _points_file(2, 33_332)
    model = load(Source("t.rsub", text))
    assert model.profiles["p"].points.shape[0] == MAX_POINTS


def test_one_point_over_the_limit_is_refused_while_parsing():
    text = _points_file(3, 33_332)
    with pytest.raises(RsubError) as e:
        load(Source("t.rsub", text))
    assert e.value.message.startswith("more than 100,000 control points")
    assert e.value.span.line == 2 + 33_332 + 3 + 1  # the closing pole is point 100,001


def test_budget_is_refused_before_any_geometry(monkeypatch):
    import revsub.model

    def no_geometry(*a, **k):
        raise AssertionError("geometry computed")

    monkeypatch.setattr(revsub.model, "revolve", no_geometry)
    text = "profile p { (0,0) (5,0) (5,5) (0,5) }\nsolid s = revolve p segments 100000 levels 12\n"
    t = time.perf_counter()
    with pytest.raises(RsubError) as e:
        load(Source("t.rsub", text))
    assert time.perf_counter() - t < 1.0
    R, T = 100_000 * 2**12, 3 * 2**12 + 1  # ring points; profile samples, two of them poles
    assert f"would have {2 * R * (T - 2):,} triangles, over the budget of 5,000,000" in (
        e.value.message
    )


@pytest.mark.parametrize(
    "data, where, what",
    [
        (b"let a = 1\nlet b = \xff\n", (2, 9), "not valid UTF-8"),
        (b"let a = 1\nlet b = 2\x00\n", (2, 10), "NUL byte"),
        (b"let a = 1\rlet b = 2\n", (1, 10), "carriage return"),
        (b"\xef\xbb\xbflet a = 1\r\nlet b = \x80\r\n", (2, 9), "not valid UTF-8"),
    ],
)
def test_bad_bytes_are_located(data, where, what):
    with pytest.raises(RsubError) as e:
        Source.from_bytes(data, "t.rsub")
    assert (e.value.span.line, e.value.span.column) == where
    assert what in e.value.message
