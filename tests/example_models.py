"""The models in examples/, for tests: one shape by name, and every (file, solid) pair."""

import pathlib

from revsub.lang.source import Source
from revsub.model import load

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"
#: the examples as they were in version 1 (control polygons only), for the tests of the v1
#: machinery (sharp points, runs, fits) that the version-2 examples no longer exercise
V1_MODELS = pathlib.Path(__file__).resolve().parent / "v1_models"


def example(name, **kw):
    """The shape NAME of examples/NAME.rsub (``kw``: `revsub.model.load`'s options)."""
    model = load(Source.from_file(str(EXAMPLES / f"{name}.rsub")), **kw)
    return model.shapes[name]


def v1_example(name, **kw):
    """The shape NAME of tests/v1_models/NAME.rsub (the example as version 1 wrote it)."""
    model = load(Source.from_file(str(V1_MODELS / f"{name}.rsub")), **kw)
    return model.shapes[name]


def example_solids():
    """[(file stem, solid name)] of every solid in examples/."""
    out = []
    for path in sorted(EXAMPLES.glob("*.rsub")):
        model = load(Source.from_file(str(path)))
        out += [(path.stem, n) for n, s in model.shapes.items() if s.kind == "solid"]
    return out
