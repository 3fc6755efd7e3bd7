"""`revsub fmt` (revsub/fmt.py): the canonical layout is idempotent, keeps the model (the same AST,
spans aside) and every comment at its place, on every example and on generated programs laid out
at random (the strategies of test_fuzz.py, with random white space, line breaks and comments);
and the command's --check / --write statuses, its atomic rewrite and its refusal of bad files.
"""

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fuzz import mutated, programs

from revsub.fmt import concrete, format_source, format_text, strip_spans
from revsub.lang.parser import parse
from revsub.lang.source import RsubError, Source

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.rsub"))
ERROR_CASES = sorted((ROOT / "tests" / "errors").glob("*.rsub"))
PUNCT = set("(),{}=+-*/^")


def _tokens(text):
    tree, comments = concrete(text)
    return [t for t in tree.scan_values(lambda v: True)], comments


def _places(text):
    """Each comment with how many tokens stand before it and whether it ends a line of code."""
    toks, comments = _tokens(text)
    out = []
    for c in comments:
        before = [t for t in toks if (t.line, t.column) < (c.line, c.column)]
        eol = bool(before) and before[-1].end_line == c.line
        out.append((str(c).rstrip(), len(before), eol))
    return out


def _same_model(a: str, b: str) -> None:
    assert strip_spans(parse(Source("a", a))) == strip_spans(parse(Source("b", b)))


def assert_formats_well(text: str) -> str:
    out = format_text(text)
    _same_model(text, out)
    assert format_text(out) == out, "fmt is not idempotent"
    assert _places(out) == _places(text), "a comment moved"
    assert [str(t) for t in _tokens(out)[0]] == [str(t) for t in _tokens(text)[0]]
    assert out == "" or (out.endswith("\n") and not out.endswith("\n\n"))
    assert all(line == line.rstrip() for line in out.split("\n"))
    assert "\n\n\n" not in out
    return out


@pytest.mark.parametrize("path", EXAMPLES + ERROR_CASES, ids=lambda p: p.name)
def test_repository_files(path):
    try:
        text = Source.from_file(str(path)).text
        parse(Source(path.name, text))
    except RsubError:
        with pytest.raises(RsubError):  # a syntax error: refused, located
            format_source(Source.from_file(str(path)))
        return
    assert_formats_well(text)


# -- random layouts of generated programs --------------------------------------------------------

SEPARATORS = [" ", " ", " ", "", "\n", "\n\n\n", "\t ", "  # a comment\n", "\n# own line\n",
              " #\n", "\n\n# after a blank line\n\n", " # two\n        # lines\n"]


@st.composite
def laid_out(draw, texts=programs):
    """A generated program that parses, its tokens joined by random white space and comments."""
    text = draw(texts)
    try:
        parse(Source("g", text))
    except RsubError:
        return text
    toks, _ = _tokens(text)
    out = [draw(st.sampled_from(["", "# head\n", "\n\n"]))]
    for i, t in enumerate(toks):
        if i:
            sep = draw(st.sampled_from(SEPARATORS))
            a, b = str(toks[i - 1]), str(t)
            if sep == "" and not (a[-1] in PUNCT or b[0] in PUNCT):
                sep = " "
            out.append(sep)
        out.append(str(t))
    out.append(draw(st.sampled_from(["", "\n", "  # tail", "\n# end\n\n"])))
    return "".join(out)


@settings(max_examples=400, deadline=None, suppress_health_check=list(HealthCheck))
@given(laid_out())
def test_generated_programs(text):
    try:
        parse(Source("g", text))
    except RsubError:
        with pytest.raises(RsubError):
            format_text(text)
        return
    assert_formats_well(text)


def _decoded(data: bytes):
    try:
        return Source.from_bytes(data, "m").text
    except RsubError:
        return ""


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(laid_out(mutated().map(_decoded)))
def test_mutated_files(text):
    try:
        parse(Source("m", text))
    except RsubError:
        return
    assert_formats_well(text)


# -- the layout ----------------------------------------------------------------------------------

def test_the_layout():
    src = (
        "# head\n\n\nunits   mm\nparam r=20 # r\nparam  h = 2.5*r\n"
        "let foot = -0.8*r-- 2^-1   # f\n                           # continued\n\n\n"
        "profile body { # opener\n\n  default tension 1 # d\n(0,0)\n ( foot , 0 )sharp\n"
        "  # own line\n (1.3*r, 0.3*h) tension 4\n (0.6*r, sin( 0.7*h , max(1,2)))\n\n"
        " (r, h) sharp\n # last\n\n}\nprofile e {  }\nprofile t closed { circle center (1,2)"
        " radius 3 points 8 }\nsolid vase = revolve body segments 12 levels 4\n"
        'export vase "vase.stl" # t\nlet x = 1 + # mid\n  2\n# end\n\n\n'
    )
    assert assert_formats_well(src) == (
        "# head\n"
        "\n"
        "units mm\n"
        "param r = 20                    # r\n"
        "param h = 2.5 * r\n"
        "let foot = -0.8 * r - -2 ^ -1   # f\n"
        "                                # continued\n"
        "\n"
        "profile body {          # opener\n"
        "    default tension 1   # d\n"
        "    (0, 0)\n"
        "    (foot, 0) sharp\n"
        "    # own line\n"
        "    (1.3 * r, 0.3 * h) tension 4\n"
        "    (0.6 * r, sin(0.7 * h, max(1, 2)))\n"
        "\n"
        "    (r, h) sharp\n"
        "    # last\n"
        "}\n"
        "profile e {}\n"
        "profile t closed {\n"
        "    circle center (1, 2) radius 3 points 8\n"
        "}\n"
        "solid vase = revolve body segments 12 levels 4\n"
        'export vase "vase.stl"  # t\n'
        "let x = 1 +             # mid\n"
        "    2\n"
        "# end\n"
    )


def test_an_empty_block_with_a_comment_and_empty_files():
    assert assert_formats_well("profile p { # c\n}\n") == "profile p {             # c\n}\n"
    assert assert_formats_well("profile p {\n# inside\n}") == "profile p {\n    # inside\n}\n"
    assert format_text("") == ""
    assert format_text("\n\n  \n") == ""
    assert format_text("# only\n\n\n") == "# only\n"


def test_deep_parentheses_and_long_lines():
    deep = "let x = " + "(" * 200 + "1" + ")" * 200 + "\n"
    assert format_text(deep) == deep
    long = "let x = " + " + ".join(["1"] * 2000) + "\n"
    assert format_text(long.replace(" + ", "+")) == long  # no wrapping


# -- the command ---------------------------------------------------------------------------------

def _revsub(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "revsub", *args], capture_output=True,
                          text=True, env=env, cwd=cwd)


def test_stdout_check_and_write(tmp_path):
    messy = tmp_path / "messy.rsub"
    messy.write_text("param r=20 # r\nprofile p {(0,0) (r,1) (0,2)}\n")
    messy.chmod(0o640)
    tidy = tmp_path / "tidy.rsub"
    tidy.write_text(format_text(messy.read_text()))
    before = messy.read_bytes()

    r = _revsub("fmt", str(messy))
    assert r.returncode == 0 and r.stdout == tidy.read_text()
    assert messy.read_bytes() == before  # printing never writes

    r = _revsub("fmt", "--check", str(messy), str(tidy))
    assert r.returncode == 1 and r.stdout == f"would reformat {messy}\n"
    assert messy.read_bytes() == before
    r = _revsub("fmt", "--check", str(tidy))
    assert r.returncode == 0 and r.stdout == ""

    mtime = tidy.stat().st_mtime_ns
    r = _revsub("fmt", "--write", str(messy), str(tidy))
    assert r.returncode == 0, r.stderr
    assert messy.read_text() == tidy.read_text()
    assert stat.S_IMODE(messy.stat().st_mode) == 0o640  # the mode is kept
    assert tidy.stat().st_mtime_ns == mtime  # an unchanged file is not rewritten
    assert sorted(p.name for p in tmp_path.iterdir()) == ["messy.rsub", "tidy.rsub"]
    assert _revsub("fmt", "--check", str(messy)).returncode == 0

    r = _revsub("fmt", "--check", "--write", str(messy))
    assert r.returncode == 2  # one or the other


def test_a_file_with_a_syntax_error_is_left_untouched(tmp_path):
    bad = tmp_path / "bad.rsub"
    bad.write_text("param  x = (1 +\n")
    good = tmp_path / "good.rsub"
    good.write_text("param x=1\n")
    before = bad.read_bytes()
    for flags in ([], ["--check"], ["--write"]):
        r = _revsub("fmt", *flags, str(bad), str(good))
        assert r.returncode == 2
        assert f"{bad}:2:1: error: unexpected end of file" in r.stderr or \
            f"{bad}:1:" in r.stderr, r.stderr
        assert "Traceback" not in r.stderr
        assert bad.read_bytes() == before
    assert good.read_text() == "param x = 1\n"  # the other file was still written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.rsub", "good.rsub"]
    r = _revsub("fmt", str(tmp_path / "missing.rsub"))
    assert r.returncode == 2 and "cannot read" in r.stderr


def test_write_is_atomic(tmp_path, monkeypatch):
    """A failure while the new text is written leaves the old file whole and no temporary."""
    from revsub import fmt
    from revsub.export import files

    path = tmp_path / "m.rsub"
    path.write_text("param x=1\n")

    def failing_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", failing_replace)
    with pytest.raises(OSError):
        fmt.run([str(path)], write=True)
    assert path.read_text() == "param x=1\n"
    assert [p.name for p in tmp_path.iterdir()] == ["m.rsub"]


def test_write_follows_a_symbolic_link(tmp_path):
    real = tmp_path / "real.rsub"
    real.write_text("param x=1\n")
    link = tmp_path / "link.rsub"
    link.symlink_to(real)
    assert _revsub("fmt", "--write", str(link)).returncode == 0
    assert link.is_symlink() and real.read_text() == "param x = 1\n"


def test_the_formatter_refuses_to_change_a_model(monkeypatch):
    from revsub import fmt
    from revsub.errors import InternalError

    monkeypatch.setattr(fmt, "_render", lambda lines: "param x = 2\n")
    with pytest.raises(InternalError):
        format_source(Source("m", "param x = 1\n"))


def test_the_documented_example():
    """docs/editors.md shows a model before and after `revsub fmt`: they agree."""
    import re

    text = (ROOT / "docs" / "editors.md").read_text()
    part = text[text.index("## Formatting"):]
    before = re.search(r"Before:\n\n```text\n(.*?)```", part, re.S).group(1)
    after = re.search(r"After `revsub fmt`:\n\n```rsub\n(.*?)```", part, re.S).group(1)
    assert format_text(before) == after
    assert assert_formats_well(after) == after


def test_version_2_syntax_is_laid_out_by_the_generic_rules():
    """Version 2's syntax, laid out by the generic rules alone: a block inside a profile item,
    arcs and rounds, shape expressions with placements, an export of several shapes, a param
    with a range and a description."""
    from revsub.fmt import format_source

    src = ('param r = 2 range 1 to 5 step 1 "radius"\n'
           "profile p { (0,0) through { (1,2) (3,4) # mid\n } (5,5) round r "
           "arc center (3, 8) radius 2 from 0 to 90 (0,10) }\nsolid a = revolve p\n"
           'solid c = a+b &d move(1,-2, 0) rotate (0,0,-30) # placed\nexport (a,c) "x.stl"\n')
    out = format_source(Source("t.rsub", src))
    assert out == (
        'param r = 2 range 1 to 5 step 1 "radius"\n'
        "profile p {\n"
        "    (0, 0)\n"
        "    through {\n"
        "        (1, 2)\n"
        "        (3, 4)          # mid\n"
        "    }\n"
        "    (5, 5) round r\n"
        "    arc center (3, 8) radius 2 from 0 to 90\n"
        "    (0, 10)\n"
        "}\n"
        "solid a = revolve p\n"
        "solid c = a + b & d move (1, -2, 0) rotate (0, 0, -30)  # placed\n"
        'export (a, c) "x.stl"\n'
    )
    assert format_source(Source("t.rsub", out)) == out
