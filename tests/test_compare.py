"""`revsub compare` at levels 0..4: revsub's vertices are on the exact sphere, cylinder and torus;
its volume and area errors are those of a polyhedral approximation (order 2); Catmull–Clark on
the same cages is not exact."""

import json

import numpy as np
import pytest

from revsub.cli import main
from revsub.compare import FIELDS, SHAPES, compare, convergence_order, parse_levels


@pytest.fixture(scope="module")
def measured():
    return compare(range(5))


def test_revsub_vertices_lie_on_the_exact_surfaces(measured):
    rows, gap = measured
    assert gap < 1e-9  # the analytic distance agrees with OCC's
    ours = [r for r in rows if r["scheme"] == "revsub"]
    assert {(r["shape"], r["level"]) for r in ours} == {(s, k) for s in SHAPES for k in range(5)}
    for r in ours:
        assert r["max_deviation"] / r["size"] <= 1e-12, r


def test_revsub_errors_shrink_as_a_polyhedral_approximation(measured):
    rows, _ = measured
    for shape in SHAPES:
        sel = [r for r in rows if r["shape"] == shape and r["scheme"] == "revsub"]
        vol = np.array([r["volume_error"] for r in sel])
        area = np.array([r["area_error"] for r in sel])
        assert np.all(vol < 0) and np.all(area < 0)  # inscribed: vertices on the surface
        ratios = vol[1:-1] / vol[2:]  # levels 1..4
        assert np.all((ratios > 3.8) & (ratios < 4.2)), ratios
        for field in ("volume_error", "area_error"):
            assert convergence_order(rows, shape, "revsub", field) == pytest.approx(2, abs=0.05)


def test_catmull_clark_on_the_same_cage_is_not_exact(measured):
    rows, _ = measured
    for shape in SHAPES:
        cc = [r for r in rows if r["shape"] == shape and r["scheme"] == "catmull-clark"]
        ours = [r for r in rows if r["shape"] == shape and r["scheme"] == "revsub"]
        for a, b in zip(cc, ours, strict=True):
            assert (a["vertices"], a["triangles"]) == (b["vertices"], b["triangles"])
            assert a["max_deviation"] / a["size"] > 1e-4
        # at level 4 its volume error is larger than revsub's and does not go to zero
        assert abs(cc[-1]["volume_error"]) > abs(ours[-1]["volume_error"])
        assert abs(cc[-1]["volume_error"]) > 1e-3


def test_levels_beyond_the_budget_are_refused_at_once():
    assert parse_levels("0..7") == range(8)
    with pytest.raises(ValueError, match="levels from 0 to 7"):
        parse_levels("0..10")


def test_json_rows_have_exactly_the_fields(capsys):
    assert main(["compare", "--levels", "0..1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"rows"}
    assert len(data["rows"]) == 3 * 2 * 2
    for r in data["rows"]:
        assert tuple(r) == FIELDS
        assert r["scheme"] in ("revsub", "catmull-clark") and r["shape"] in SHAPES


def test_plot_and_table(tmp_path, capsys):
    out = tmp_path / "conv.png"
    assert main(["compare", "--levels", "1..2", "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = capsys.readouterr().out
    assert "max dev / size" in text and "catmull-clark" in text


@pytest.mark.parametrize("text, ok", [("0..6", range(7)), ("3", range(3, 4)), ("2..1", None),
                                      ("a..b", None), ("0..11", None)])
def test_parse_levels(text, ok):
    if ok is None:
        with pytest.raises(ValueError):
            parse_levels(text)
        assert main(["compare", "--levels", text]) == 2
    else:
        assert parse_levels(text) == ok
