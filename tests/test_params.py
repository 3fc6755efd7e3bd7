"""Parameters of version 2 (contract 7.4): ranges, steps, descriptions and groups; OpenSCAD's
parameter-export schema; OpenSCAD parameter sets with -p/-P; every error about an overridden
value names its override."""

import contextlib
import io
import json
import os
from pathlib import Path

import pytest

from revsub import cli
from revsub.lang import paramsets
from revsub.lang.compile import compile_source
from revsub.lang.fastparse import GiveUp, parse_fast
from revsub.lang.parser import parse, parse_lark
from revsub.lang.source import Diagnostics, RsubError, Source

ROOT = Path(__file__).resolve().parents[1]

MODEL = """\
units mm
param r = 20 range 10 to 30 step 0.5 "Radius of the belly"
group "Height"
param h = 2.5 * r range 20 to 80
param wall = 1.2 step 0.4
group "Look"
param k = 4 "Tension of the shoulder"
let foot = 0.8 * r
profile body {
    (0, 0)
    (foot, 0) sharp
    (1.3*r, 0.3*h) tension k
    (r, h) sharp
    (0, h)
}
solid vase = revolve body segments 12 levels 2
"""


def run(*argv, cwd=None):
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    if cwd:
        os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = cli.main([str(a) for a in argv])
    finally:
        os.chdir(old)
    return status, out.getvalue(), err.getvalue()


def compiled(text, overrides=None, origins=None):
    src = Source("m.rsub", text)
    d = Diagnostics(src, origins if origins is not None else
                    {k: f"-D {k}={v:g}" for k, v in (overrides or {}).items()})
    desc = compile_source(src, overrides or {}, diagnostics=d)
    d.raise_if_any()
    return desc


def error_of(text, overrides=None, origins=None) -> RsubError:
    with pytest.raises(RsubError) as info:
        compiled(text, overrides, origins)
    return info.value


@pytest.fixture
def model(tmp_path):
    path = tmp_path / "vase.rsub"
    path.write_text(MODEL)
    return path


# -- the grammar ---------------------------------------------------------------------------------


def test_param_with_range_step_and_description_parses():
    prog = parse(Source("m.rsub", MODEL))
    r = prog.statements[1]
    assert (r.name, r.description) == ("r", "Radius of the belly")
    assert (r.range.lo.value, r.range.hi.value, r.step.value) == (10, 30, 0.5)
    assert (r.range.span.line, r.range.span.column) == (2, 14)
    assert prog.statements[2].name == "Height"


def test_the_fast_path_gives_up_on_version_2_params_and_lark_decides():
    src = Source("m.rsub", MODEL)
    with pytest.raises(GiveUp):
        parse_fast(src)
    assert parse(src) == parse_lark(src)


@pytest.mark.parametrize("word", ["range", "to", "step", "group"])
def test_the_new_words_are_still_names(word):
    text = (f"param {word} = 3\nparam q = {word} + 3 range {word} to 2 * {word} step {word}\n"
            f"let z = {word} * 2\n")
    desc = compiled(text)
    assert desc.params == {word: 3.0, "q": 6.0}
    assert desc.param_info["q"].lo == 3 and desc.param_info["q"].hi == 6
    # the fast path still reads a v1 model that uses them as names
    v1 = Source("m.rsub", f"param {word} = 3\nlet z = {word} * 2\n")
    assert parse_fast(v1) == parse_lark(v1)


def test_step_may_come_before_range():
    a = parse(Source("m.rsub", "param r = 1 step 0.5 range 0 to 5 \"x\"\n")).statements[0]
    b = parse(Source("m.rsub", "param r = 1 range 0 to 5 step 0.5 \"x\"\n")).statements[0]
    assert (a.range.lo.value, a.range.hi.value, a.step.value, a.description) == (
        b.range.lo.value, b.range.hi.value, b.step.value, b.description) == (0, 5, 0.5, "x")
    with pytest.raises(RsubError) as info:
        parse(Source("m.rsub", "param r = 1 range 0 to 5 range 1 to 2\n"))
    assert "found 'range'" in info.value.message


def test_a_let_takes_no_range():
    with pytest.raises(RsubError) as info:
        parse(Source("m.rsub", "let a = 1 range 0 to 2\n"))
    assert "found 'range'" in info.value.message


# -- checks --------------------------------------------------------------------------------------


def test_defaults_within_their_ranges_compile():
    desc = compiled(MODEL)
    info = desc.param_info
    assert list(info) == ["r", "h", "wall", "k"]
    assert (info["r"].lo, info["r"].hi, info["r"].step, info["r"].group) == (10, 30, 0.5, None)
    assert (info["h"].group, info["k"].group, info["k"].description) == (
        "Height", "Look", "Tension of the shoulder")
    assert info["wall"].step == 0.4 and info["wall"].lo is None


@pytest.mark.parametrize("value", [10, 30, 10.5, 29.5, 17])
def test_an_override_on_the_grid_and_in_range_is_taken(value):
    assert compiled(MODEL, {"r": value, "h": 50}).params["r"] == value


def test_an_override_out_of_range_names_the_flag_and_points_at_the_param():
    err = error_of(MODEL, {"r": 31}, {"r": "-D r=31"})
    (d,) = err.diagnostics
    assert d.message == "-D r=31: 'r' must be from 10 to 30 (got 31)"
    assert (d.span.line, d.span.column, d.span.end_column) == (2, 7, 8)


def test_an_override_off_the_grid_names_the_nearest_values():
    err = error_of(MODEL, {"r": 20.2})
    assert err.message == ("-D r=20.2: 'r' must be on its grid of step 0.5 from 10 (got 20.2; "
                           "the nearest are 20 and 20.5)")


def test_a_grid_without_a_range_starts_at_the_default():
    assert compiled(MODEL, {"wall": 2.0}).params["wall"] == 2.0  # 1.2 + 2 * 0.4
    assert compiled(MODEL, {"wall": 0.4}).params["wall"] == 0.4
    err = error_of(MODEL, {"wall": 1.0})
    assert "from its default 1.2" in err.message


def test_the_grid_forgives_rounding():
    text = "param z = 0.3 range 0 to 1 step 0.1\n"
    for v in (0.1 + 0.2, 0.7, 1.0, 0.30000000000000004):
        assert compiled(text, {"z": v}).params["z"] == v
    assert error_of(text, {"z": 0.3001}).diagnostics


def test_derived_param_names_its_cause():
    text = "param r = 20 range 10 to 30\nparam h = 2.5 * r range 20 to 60\n"
    err = error_of(text, {"r": 28})
    (d,) = err.diagnostics
    assert d.message == "-D r=28: 'h' must be from 20 to 60 (got 70)"
    assert (d.span.line, d.span.column) == (2, 11)  # at h's value


def test_the_limits_themselves_are_checked_and_every_error_reported():
    text = ("param a = 5 range 6 to 1\nparam b = 2 range 0 to 4 step -1\n"
            "param c = 12 range 0 to 10\nparam d = 1 range 0 to x\n")
    msgs = [d.message for d in error_of(text).diagnostics]
    assert msgs[0] == "the range of 'a' runs from 6 down to 1: write the low end first"
    assert msgs[1] == "the step of 'b' must be positive (got -1)"
    assert msgs[2] == "'c' must be from 0 to 10 (got 12)"
    assert msgs[3].startswith("unknown name 'x'")


def test_a_range_may_depend_on_an_earlier_param_and_its_override():
    text = "param r = 20\nparam t = 2 range 0.05 * r to 0.2 * r\n"
    assert compiled(text).params["t"] == 2
    err = error_of(text, {"r": 100})
    assert err.message == "-D r=100: 't' must be from 5 to 20 (got 2)"


def test_the_range_cannot_use_the_param_itself():
    err = error_of("param r = 2 range 0 to r\n")
    assert "used before it is defined" in err.message


# -- the commands --------------------------------------------------------------------------------


def test_params_and_params_json_keep_their_version_1_output(model):
    status, out, _ = run("params", model)
    assert status == 0
    assert out == "r     20\nh     50\nwall  1.2\nk     4\n"
    status, out, _ = run("params", model, "--json")
    assert json.loads(out) == {"r": 20, "h": 50, "wall": 1.2, "k": 4}
    status, out, _ = run("params", ROOT / "examples" / "vase.rsub")
    assert out == "r  20\nh  50\n"


def test_schema_is_openscads_parameter_export(model):
    status, out, _ = run("params", model, "--schema")
    assert status == 0
    # OpenSCAD (nlohmann::json) writes its keys sorted and no spaces
    assert out.startswith('{"parameters":[{"caption":"Radius of the belly","group":"Parameters",')
    data = json.loads(out)
    assert data["title"] == "vase"
    assert data["parameters"] == [
        {"name": "r", "caption": "Radius of the belly", "group": "Parameters", "type": "number",
         "initial": 20.0, "min": 10.0, "max": 30.0, "step": 0.5},
        {"name": "h", "group": "Height", "type": "number", "initial": 50.0, "min": 20.0,
         "max": 80.0},
        {"name": "wall", "group": "Height", "type": "number", "initial": 1.2, "step": 0.4},
        {"name": "k", "caption": "Tension of the shoulder", "group": "Look", "type": "number",
         "initial": 4.0},
    ]


def test_schema_of_a_model_without_params_has_only_its_title(tmp_path):
    m = tmp_path / "ball.rsub"
    m.write_text("profile p { circle center (0, 0) radius 5 points 8 }\nsolid b = revolve p\n")
    status, out, _ = run("params", m, "--schema")
    assert (status, out) == (0, '{"title":"ball"}\n')


def test_schema_initial_follows_the_overrides(model):
    status, out, _ = run("params", model, "--schema", "-D", "r=25")
    assert status == 0
    initial = {p["name"]: p["initial"] for p in json.loads(out)["parameters"]}
    assert initial == {"r": 25, "h": 62.5, "wall": 1.2, "k": 4}


def test_check_reports_a_range_error_of_a_flag(model):
    status, _, err = run("check", model, "-D", "r=40")
    assert status == 2
    assert f"{model}:2:7: error: -D r=40: 'r' must be from 10 to 30 (got 40)" in err


# -- parameter sets ------------------------------------------------------------------------------


def sets_file(tmp_path, sets, name="sets.json", version="1"):
    path = tmp_path / name
    data = {"parameterSets": sets}
    if version is not None:
        data = {"fileFormatVersion": version, **data}
    path.write_text(json.dumps(data, indent=2))
    return path


def test_a_set_is_applied_and_minus_d_wins(model, tmp_path):
    sets = sets_file(tmp_path, {"big": {"r": "25", "h": 70, "k": " 2 "}, "small": {"r": "12"}})
    status, out, _ = run("params", model, "-p", sets, "-P", "big", "--json")
    assert status == 0 and json.loads(out) == {"r": 25, "h": 70, "wall": 1.2, "k": 2}
    status, out, _ = run("params", model, "-p", sets, "-P", "big", "-D", "r=26", "--json")
    assert json.loads(out)["r"] == 26
    status, out, _ = run("check", model, "-p", sets, "-P", "small", "--json")
    assert status == 0
    assert json.loads(out)["solids"][0]["bbox"][1][2] == pytest.approx(30, abs=1e-12)  # h


def test_build_with_a_set_writes_what_the_values_say(model, tmp_path):
    sets = sets_file(tmp_path, {"big": {"r": "25"}})
    a, b = tmp_path / "a.stl", tmp_path / "b.stl"
    assert run("build", model, "-o", a, "-p", sets, "-P", "big")[0] == 0
    assert run("build", model, "-o", b, "-D", "r=25")[0] == 0
    assert a.read_bytes() == b.read_bytes()


def test_an_error_about_a_set_value_names_the_set_and_the_file(model, tmp_path):
    sets = sets_file(tmp_path, {"big": {"r": "35"}})
    status, _, err = run("check", model, "-p", sets, "-P", "big")
    assert status == 2
    assert f"-P big ({sets}) r=35: 'r' must be from 10 to 30 (got 35)" in err


def test_unknown_set_and_unknown_name_are_errors_with_suggestions(model, tmp_path):
    sets = sets_file(tmp_path, {"large": {"r": "25"}, "odd": {"radius": "20"}})
    status, _, err = run("check", model, "-p", sets, "-P", "lrage")
    assert status == 2 and "no parameter set 'lrage'" in err and "did you mean 'large'" in err
    status, _, err = run("check", model, "-p", sets, "-P", "odd")
    assert status == 2 and "-P odd" in err and "'radius' is not a param of this model" in err
    sets2 = sets_file(tmp_path, {"x": {"wal": "2"}}, "s2.json")
    status, _, err = run("check", model, "-p", sets2, "-P", "x")
    assert "did you mean 'wall'" in err


def test_a_let_in_a_set_is_refused(model, tmp_path):
    sets = sets_file(tmp_path, {"x": {"foot": "2"}})
    status, _, err = run("check", model, "-p", sets, "-P", "x")
    assert status == 2 and "'foot' is a let (a constant)" in err


@pytest.mark.parametrize("value, words", [
    ("abc", 'the value "abc" is not a number'),
    (True, "the value is a boolean"),
    ([1, 2], "the value is a list"),
    ("inf", 'the value "inf" is not a number'),
    (None, "the value is null"),
])
def test_set_values_that_are_not_numbers(model, tmp_path, value, words):
    sets = sets_file(tmp_path, {"x": {"r": value}})
    status, _, err = run("check", model, "-p", sets, "-P", "x")
    assert status == 2 and words in err and "set 'x', 'r'" in err


def test_a_broken_set_does_not_stop_another(model, tmp_path):
    sets = sets_file(tmp_path, {"bad": {"r": "wide"}, "good": {"r": "15"}})
    assert run("check", model, "-p", sets, "-P", "good")[0] == 0


def test_malformed_json_is_located(model, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"fileFormatVersion": "1",\n  "parameterSets": {"a": {"r": 1,,}}}\n')
    status, _, err = run("check", model, "-p", bad, "-P", "a")
    assert status == 2
    assert err.startswith(f"{bad}:2:34: error: not valid JSON: ")  # the second comma
    assert "^" in err and "Traceback" not in err


@pytest.mark.parametrize("text, words", [
    ("[1, 2]", "a parameter-set file is a JSON object"),
    ('{"fileFormatVersion": "1"}', "the key 'parameterSets' is missing"),
    ('{"fileFormatVersion": "2", "parameterSets": {}}', "'fileFormatVersion' is \"2\""),
    ('{"parameterSets": []}', "'parameterSets' must be an object"),
    ('{"parameterSets": {"a": 3}}', "'parameterSets' / 'a' must be an object"),
    ('{"parameterSets": {"a": {"r": 1}, "a": {"r": 2}}}', "the key 'a' is given twice"),
])
def test_json_that_is_not_the_format_names_the_key(model, tmp_path, text, words):
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    status, _, err = run("check", model, "-p", bad, "-P", "a")
    assert status == 2 and words in err, err


def test_the_file_format_version_may_be_left_out(model, tmp_path):
    sets = sets_file(tmp_path, {"a": {"r": 12}}, version=None)
    assert run("check", model, "-p", sets, "-P", "a")[0] == 0


def test_a_set_file_is_bounded_before_it_is_read(model, tmp_path, monkeypatch):
    monkeypatch.setattr(paramsets, "MAX_SET_FILE_BYTES", 100)
    sets = sets_file(tmp_path, {"a": {"r": "12" * 100}})
    status, _, err = run("check", model, "-p", sets, "-P", "a")
    assert status == 2 and "over the limit of 100 bytes" in err


def test_flag_combinations(model, tmp_path):
    sets = sets_file(tmp_path, {"a": {"r": 12}, "b": {"r": 14}})
    status, _, err = run("check", model, "-P", "a")
    assert status == 2 and "needs its file: -p FILE.json" in err
    status, _, err = run("check", model, "-p", sets)
    assert status == 2 and "holds 2 parameter sets (a, b): pick one with -P SET" in err
    status, _, err = run("check", model, "-p", sets, "-P", "a", "-P", "b")
    assert status == 2 and "one parameter set at a time" in err
    one = sets_file(tmp_path, {"only": {"r": 12}}, "one.json")
    assert run("check", model, "-p", one)[0] == 0  # the only set
    status, _, err = run("check", model, "-p", tmp_path / "missing.json", "-P", "a")
    assert status == 2 and "cannot read the parameter-set file" in err


def test_an_openscad_written_file_is_read(model, tmp_path):
    # as OpenSCAD's customizer saves it: every value a string, booleans and vectors included
    # for other models' params; this model's params only
    text = ('{\n    "parameterSets": {\n        "design default values": {\n'
            '            "r": "20",\n            "h": "50"\n        },\n'
            '        "tall": {\n            "r": "18.5",\n            "h": "70"\n        }\n'
            '    },\n    "fileFormatVersion": "1"\n}\n')
    path = tmp_path / "vase.json"
    path.write_text(text)
    status, out, _ = run("params", model, "-p", path, "-P", "tall", "--json")
    assert status == 0 and json.loads(out)["r"] == 18.5
