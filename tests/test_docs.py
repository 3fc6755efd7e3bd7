"""Every ```rsub block in the README and docs/ is a complete model: it loads and every solid
and surface in it builds and passes revsub's checks."""

import re
from pathlib import Path

import pytest

from revsub.build import Run
from revsub.lang.source import Source
from revsub.model import load
from revsub.solid import TriMesh, check_result

ROOT = Path(__file__).resolve().parents[1]
FILES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCKS = [
    (f"{path.name}:{text[: m.start()].count(chr(10)) + 2}", m.group(1))
    for path in FILES
    for text in [path.read_text()]
    for m in re.finditer(r"```rsub\n(.*?)```", text, re.S)
]


def test_there_are_documented_models():
    assert len(BLOCKS) >= 4


@pytest.mark.parametrize("where, text", BLOCKS, ids=[w for w, _ in BLOCKS])
def test_documented_model_builds(where, text):
    model = load(Source(where, text))
    assert model.shapes
    run = Run(model, manifold=True)
    for shape in model.shapes.values():
        if not hasattr(shape, "profile"):  # a shape expression: built and checked by the run
            assert run.result(shape.name).report.watertight
            continue
        mesh = TriMesh.from_revolved(shape.mesh())
        solid = shape.kind == "solid"
        check_result(mesh, solid=solid, genus=shape.genus, size=shape.size)
