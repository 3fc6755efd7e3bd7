"""Property test: whatever the input, revsub answers with a result or a located error.

Programs are generated from the grammar (hypothesis) and valid files are mutated at random; for
each one `load` either succeeds — and then every shape builds, with the predicted size, and every
solid is watertight with the genus of its profile kind — or raises RsubError whose diagnostics
all carry a location inside the file. Any other exception fails. 2 × 1,000 cases.
"""

from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from revsub.lang.source import RsubError, Source
from revsub.model import load
from revsub.solid import TriMesh, measure, to_manifold

ROOT = Path(__file__).resolve().parents[1]
SEEDS = [p.read_text() for p in sorted((ROOT / "examples").glob("*.rsub"))] + [
    p.read_text() for p in sorted((ROOT / "tests" / "errors").glob("*.rsub"))[:12]
]

names = st.sampled_from(["r", "h", "a", "b", "k", "body", "p", "q", "sin", "pie", "levels", "x1"])
numbers = st.one_of(
    st.integers(-3, 40).map(str),
    st.floats(-50, 50, allow_nan=False).map(lambda v: f"{v:.3g}"),
    st.sampled_from([".5", "1e-3", "2.5E+2", "0", "1e400", "pi"]),
)
funcs = st.sampled_from(["sin", "cos", "sqrt", "log", "min", "max", "arc_tension", "atan2",
                         "round", "tan", "exp", "abs"])
exprs = st.recursive(
    st.one_of(numbers, names),
    lambda inner: st.one_of(
        st.tuples(inner, st.sampled_from(["+", "-", "*", "/", "^"]), inner).map(" ".join),
        inner.map(lambda e: f"-{e}"),
        inner.map(lambda e: f"({e})"),
        st.tuples(funcs, st.lists(inner, min_size=0, max_size=3)).map(
            lambda t: f"{t[0]}({', '.join(t[1])})"
        ),
    ),
    max_leaves=6,
)
point = st.tuples(exprs, exprs, st.sampled_from(["", " sharp", " tension 2", " tension -3",
                                                 " sharp tension 0", " round 1",
                                                 " round 0.5 tension 2", " sharp round 1"]))
items = st.one_of(
    point.map(lambda p: f"({p[0]}, {p[1]}){p[2]}"),
    exprs.map(lambda e: f"default tension {e}"),
    st.tuples(exprs, exprs, exprs, st.integers(2, 12)).map(
        lambda c: f"circle center ({c[0]}, {c[1]}) radius {c[2]} points {c[3]}"
    ),
    # version 2
    st.tuples(exprs, exprs, exprs, exprs, exprs, st.sampled_from(["", " points 3"])).map(
        lambda c: f"arc center ({c[0]}, {c[1]}) radius {c[2]} from {c[3]} to {c[4]}{c[5]}"
    ),
    st.lists(point, max_size=3).map(
        lambda ps: "through { " + " ".join(f"({p[0]}, {p[1]})" for p in ps) + " }"
    ),
    st.sampled_from(['svg "p.svg"', 'svg "p.svg" path "a" scale 2 move (1, 2)',
                     'svg "../p.svg"', 'svg "p.svg" tolerance 0']),
)
#: the pieces of an axis profile between its poles, bottom to top: a point (with a modifier)
#: or an exact arc around it
_axis_piece = st.tuples(
    st.floats(0.5, 20), st.floats(-20, 20),
    st.sampled_from(["", " sharp", " tension 3", " round 0.3", "arc", "through"]),
)


def _axis_item(x: float, z: float, m: str) -> str:
    if m == "arc":
        return f"arc center ({x:.4g}, {z:.4g}) radius 0.4 from -90 to 90"
    if m == "through":
        return f"through {{ ({x:.4g}, {z:.4g}) }}"
    return f"({x:.4g}, {z:.4g}){m}"


axis_profile = st.lists(_axis_piece, min_size=1, max_size=6).map(
    lambda pts: "(0, -21) " + " ".join(_axis_item(*p) for p in sorted(pts, key=lambda t: t[1]))
    + " (0, 21)")
options = st.lists(
    st.sampled_from(["segments 4", "segments 6", "segments 7", "levels 0", "levels 2",
                     "levels 3", "poles pi", "poles interpolate", "ends extend",
                     "ends interpolate", "limit off", "limit on", "segments 3", "levels 13"]),
    max_size=3,
).map(" ".join)
statements = st.one_of(
    st.tuples(names, exprs).map(lambda t: f"param {t[0]} = {t[1]}"),
    st.tuples(names, exprs).map(lambda t: f"let {t[0]} = {t[1]}"),
    st.tuples(names, st.booleans(), st.lists(items, max_size=5)).map(
        lambda t: f"profile {t[0]} {'closed ' if t[1] else ''}{{ {' '.join(t[2])} }}"
    ),
    st.tuples(names, axis_profile).map(lambda t: f"profile {t[0]} {{ {t[1]} }}"),
    st.tuples(st.sampled_from(["solid", "surface"]), names, names, options).map(
        lambda t: f"{t[0]} {t[1]} = revolve {t[2]} {t[3]}"
    ),
    st.tuples(names, st.sampled_from(["a.stl", "b.obj", "c.xyz", "", "t.rsub"])).map(
        lambda t: f'export {t[0]} "{t[1]}"'
    ),
    st.sampled_from(["units mm", "units in", "units furlong"]),
)
closed_profile = st.one_of(
    st.tuples(st.floats(8, 30), st.floats(-5, 5), st.floats(0.5, 4), st.integers(3, 12)).map(
        lambda c: f"circle center ({c[0]:.4g}, {c[1]:.4g}) radius {c[2]:.4g} points {c[3]}"
    ),
    st.lists(st.tuples(st.floats(1, 20), st.floats(-20, 20), st.sampled_from(["", " sharp"])),
             min_size=3, max_size=6).map(
        lambda pts: " ".join(f"({x:.4g}, {z:.4g}){m}" for x, z, m in pts)
    ),
)
open_profile = st.lists(
    st.tuples(st.floats(0, 20), st.floats(-20, 20), st.sampled_from(["", " sharp",
                                                                     " tension 0.5"])),
    min_size=2, max_size=6,
).map(lambda pts: " ".join(f"({x:.4g}, {z:.4g}){m}" for x, z, m in pts))
# mostly well-formed models, so that the geometry is exercised too
structured = st.tuples(
    st.lists(st.tuples(names, exprs).map(lambda t: f"param {t[0]} = {t[1]}"), max_size=2),
    st.one_of(
        axis_profile.map(lambda b: ("", b)),
        closed_profile.map(lambda b: ("closed ", b)),
        open_profile.map(lambda b: ("", b)),
    ),
    st.sampled_from(["solid", "surface"]),
    options,
).map(lambda t: "\n".join([*t[0], f"profile body {t[1][0]}{{ {t[1][1]} }}",
                             f"{t[2]} s = revolve body {t[3]}", 'export s "s.stl"']))
programs = st.one_of(st.lists(statements, max_size=8).map("\n".join), structured)




def _answer(src: Source) -> None:
    try:
        model = load(src, max_triangles=30_000)
    except RsubError as exc:
        event("located error")
        assert exc.diagnostics
        n_lines = len(src.lines)
        for d in exc.diagnostics:
            assert d.message and "__ANON" not in d.message and "$END" not in d.message
            if d.span is not None:
                assert 1 <= d.span.line <= n_lines and d.span.column >= 1
        return
    event(f"built {min(len(model.shapes), 2)} shapes")
    for shape in model.shapes.values():
        if not hasattr(shape, "mesh"):  # a shape expression: built by a Run (test_compose.py)
            continue
        mesh = shape.mesh()
        tri = TriMesh.from_revolved(mesh)
        assert (tri.vertices.shape[0], tri.triangles.shape[0]) == shape.size
        rep = measure(tri)
        assert rep.finite
        if shape.kind == "solid":
            genus = shape.genus  # a partial revolve or a wall has its own (contract 7.2)
            assert genus == (1 if shape.profile.kind == "closed" else 0) or shape.spec.angle \
                or shape.spec.shell
            assert rep.watertight and rep.genus == genus
            assert rep.volume > 0
            to_manifold(tri, genus=genus)  # manifold3d accepts it (raises otherwise)


def _bytes_answer(data: bytes) -> None:
    try:
        src = Source.from_bytes(data, "t.rsub")
    except RsubError as exc:
        assert exc.diagnostics
        return
    _answer(src)


@settings(max_examples=1000, deadline=None, suppress_health_check=list(HealthCheck))
@given(programs)
def test_generated_programs(text):
    _bytes_answer(text.encode("utf-8"))


@st.composite
def mutated(draw):
    data = bytearray(draw(st.sampled_from(SEEDS)).encode("utf-8"))
    for _ in range(draw(st.integers(1, 4))):
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        op = draw(st.sampled_from(["delete", "insert", "replace", "duplicate", "bytes"]))
        if op == "delete":
            j = draw(st.integers(i, min(len(data), i + 12)))
            del data[i:j]
        elif op == "insert":
            tok = draw(st.sampled_from(["(", ")", "{", "}", ",", "-", "^", " sharp", " tension",
                                        "\n", "\t", "#", '"', "1e999", " closed", "0", "pi",
                                        "\r\n", "é", "revolve", "=", "levels 12"]))
            data[i:i] = tok.encode("utf-8")
        elif op == "replace":
            data[i] = draw(st.integers(32, 126))
        elif op == "duplicate":
            j = draw(st.integers(i, min(len(data), i + 40)))
            data[i:i] = data[i:j]
        else:
            data[i:i] = draw(st.binary(min_size=1, max_size=3))
    return bytes(data)


@settings(max_examples=1000, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated())
def test_mutated_files(data):
    _bytes_answer(data)
