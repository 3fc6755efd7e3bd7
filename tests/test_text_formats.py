"""revsub.export.text: OBJ and 3MF lines, exact line formats, lossless numbers (bit-identical
read-back with float()), chunking, errors."""

import re
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from revsub.export.text import (
    CHUNK_ROWS,
    obj_text_chunks,
    threemf_triangle_chunks,
    threemf_vertex_chunks,
)

#: 3MF core specification, appendix B (XSD), simple type ST_Number
ST_NUMBER = re.compile(rb"[+-]?(([0-9]+(\.[0-9]+)?)|(\.[0-9]+))([eE][+-]?[0-9]+)?")
VERTEX_3MF = re.compile(rb'<vertex x="([^"]*)" y="([^"]*)" z="([^"]*)"/>\n')
TRIANGLE_3MF = re.compile(rb'<triangle v1="([0-9]+)" v2="([0-9]+)" v3="([0-9]+)"/>\n')

ADVERSARIAL = [
    0.0, -0.0, 1.0, -1.0, 0.1, 0.2, 0.30000000000000004, 1 / 3, 2 / 3, 0.5,
    5e-324, -5e-324, 1e-323, 2.225073858507201e-308,  # subnormals: smallest, the largest
    2.2250738585072014e-308, 2.2250738585072009e-308, 1e-300, 1e-100, 1e-7, 1e-5, 1e-4,
    1.7976931348623157e308, -1.7976931348623157e308, 8.98846567431158e307, 1e308, 1e300,
    1e15, 1e16, 1e17, 1e21, 1e22, 1e23, 9007199254740992.0, 9007199254740994.0,
    9007199254740991.0, 4503599627370497.0, 123456789.0, 12345678901234567.0,
    39.999879521491124, 0.10000000000000002, 0.09999999999999999, 1.0000000000000002,
    0.9999999999999999, 2.718281828459045, 3.141592653589793, 1.2345678901234567e-45,
    9.999999999999999e22, 5.960464477539063e-08, 1e12, -1e12, 123.456, 100.0, 1e-6,
]


def vertices_3mf(v, **kw) -> bytes:
    return b"".join(threemf_vertex_chunks(v, **kw))


def parse_3mf_vertices(text: bytes) -> tuple[np.ndarray, list[bytes]]:
    rows = VERTEX_3MF.findall(text)
    assert b"".join(b'<vertex x="%b" y="%b" z="%b"/>\n' % r for r in rows) == text
    tokens = [x for r in rows for x in r]
    return np.array([float(x) for x in tokens], dtype=np.float64).reshape(-1, 3), tokens


def parse_obj(text: bytes) -> tuple[str, np.ndarray, np.ndarray, list[bytes]]:
    lines = text.split(b"\n")
    assert lines[-1] == b""
    head, lines = lines[:2], lines[2:-1]
    name = head[1][2:].decode()
    assert head == [f"# revsub {name}".encode(), f"o {name}".encode()]
    vs = [ln.split(b" ") for ln in lines if ln.startswith(b"v ")]
    fs = [ln.split(b" ") for ln in lines if ln.startswith(b"f ")]
    assert len(vs) + len(fs) == len(lines)
    assert all(len(x) == 4 for x in vs + fs)
    assert lines == [b" ".join(x) for x in vs + fs]  # vertices first, then faces
    tokens = [x for r in vs for x in r[1:]]
    v = np.array([float(x) for x in tokens], dtype=np.float64).reshape(-1, 3)
    f = np.array([[int(x) for x in r[1:]] for r in fs], dtype=np.int64).reshape(-1, 3)
    return name, v, f, tokens


def assert_same_bits(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


def significant_digits(token: str) -> int:
    mantissa = token.lower().lstrip("+-").split("e")[0].replace(".", "")
    return len(mantissa.strip("0")) or 1


def random_bits(n: int, seed: int) -> np.ndarray:
    """(n, 3) float64 of uniformly random bit patterns, the non-finite ones replaced."""
    rng = np.random.default_rng(seed)
    v = rng.integers(0, 2**64, size=(n, 3), dtype=np.uint64, endpoint=False).view(np.float64)
    v[~np.isfinite(v)] = 1.5
    return v


@pytest.fixture(scope="module")
def adversarial() -> np.ndarray:
    values = np.array(ADVERSARIAL, dtype=np.float64)
    with np.errstate(over="ignore"):  # the largest float's neighbour is inf: dropped below
        near = np.concatenate([np.nextafter(values, np.inf), np.nextafter(values, -np.inf)])
    values = np.concatenate([values, -values, near])
    values = values[np.isfinite(values)]
    values = np.concatenate([values, np.zeros(-values.size % 3)])
    return values.reshape(-1, 3)


def test_line_formats_exactly():
    v = np.array([[1.0, -0.0, 0.1], [1e-7, 5e-324, 1.7976931348623157e308], [2.0, 3.5, -4.25]])
    t = np.array([[0, 1, 2], [2, 1, 0]], dtype=np.int64)
    assert vertices_3mf(v) == (
        b'<vertex x="1.0" y="-0.0" z="0.1"/>\n'
        b'<vertex x="1e-7" y="5e-324" z="1.7976931348623157e+308"/>\n'
        b'<vertex x="2.0" y="3.5" z="-4.25"/>\n'
    )
    assert b"".join(threemf_triangle_chunks(t)) == (
        b'<triangle v1="0" v2="1" v3="2"/>\n<triangle v1="2" v2="1" v3="0"/>\n'
    )
    assert b"".join(obj_text_chunks(v, t, "cup")) == (
        b"# revsub cup\no cup\n"
        b"v 1.0 -0.0 0.1\nv 1e-7 5e-324 1.7976931348623157e+308\nv 2.0 3.5 -4.25\n"
        b"f 1 2 3\nf 3 2 1\n"
    )


def test_adversarial_values_read_back_bit_identical(adversarial):
    back, tokens = parse_3mf_vertices(vertices_3mf(adversarial))
    assert_same_bits(back, adversarial)
    assert all(ST_NUMBER.fullmatch(x) for x in tokens)
    t = np.zeros((1, 3), dtype=np.int64)
    _, back, _, tokens = parse_obj(b"".join(obj_text_chunks(adversarial, t, "x")))
    assert_same_bits(back, adversarial)
    assert all(ST_NUMBER.fullmatch(x) for x in tokens)
    assert b"-0.0" in tokens


def test_random_bit_patterns_read_back_bit_identical():
    v = random_bits(50_000, seed=18)
    back, tokens = parse_3mf_vertices(vertices_3mf(v))
    assert_same_bits(back, v)
    assert all(ST_NUMBER.fullmatch(x) for x in tokens)
    _, back, _, _ = parse_obj(b"".join(obj_text_chunks(v, np.zeros((0, 3), np.int64), "r")))
    assert_same_bits(back, v)


def test_numbers_are_shortest_round_trip():
    """As few significant digits as Python's repr (the shortest that reads back): never the 17
    of '%.17g' where fewer do."""
    v = np.concatenate([random_bits(3000, seed=1),
                        np.random.default_rng(2).uniform(-50, 50, (3000, 3)),
                        np.round(np.random.default_rng(3).uniform(-50, 50, (3000, 3)), 3)])
    _, tokens = parse_3mf_vertices(vertices_3mf(v))
    for x, token in zip(v.reshape(-1).tolist(), tokens, strict=True):
        assert significant_digits(token.decode()) == significant_digits(repr(x)), (x, token)


def test_float_types_float64_holds_are_exact():
    v32 = np.random.default_rng(4).standard_normal((100, 3)).astype(np.float32)
    back, _ = parse_3mf_vertices(vertices_3mf(v32))
    assert_same_bits(back, v32.astype(np.float64))
    assert np.array_equal(back.astype(np.float32), v32)


def test_triangles_zero_based_in_3mf_one_based_in_obj():
    rng = np.random.default_rng(5)
    t = rng.integers(0, 2**31 - 1, size=(1000, 3), dtype=np.int64)
    t[0] = [0, 9, 10]
    text = b"".join(threemf_triangle_chunks(t))
    rows = TRIANGLE_3MF.findall(text)
    assert b"".join(b'<triangle v1="%b" v2="%b" v3="%b"/>\n' % r for r in rows) == text
    assert np.array_equal(np.array([[int(x) for x in r] for r in rows]), t)
    v = np.zeros((3, 3))
    _, _, f, _ = parse_obj(b"".join(obj_text_chunks(v, t, "t")))
    assert np.array_equal(f, t + 1)
    for dtype in (np.int32, np.uint32, np.uint16):
        small = (t % 60000).astype(dtype)
        assert b"".join(threemf_triangle_chunks(small)) == b"".join(
            threemf_triangle_chunks(small.astype(np.int64)))


@pytest.mark.parametrize("rows", [1, 2, 3, 7, 64, CHUNK_ROWS])
def test_chunk_boundaries_do_not_change_the_output(rows, adversarial):
    v = np.concatenate([adversarial, random_bits(200, seed=6)])
    t = np.random.default_rng(7).integers(0, v.shape[0], size=(301, 3))
    one = {
        "v": b"".join(threemf_vertex_chunks(v, rows=v.shape[0])),
        "t": b"".join(threemf_triangle_chunks(t, rows=t.shape[0])),
        "obj": b"".join(obj_text_chunks(v, t, "c", rows=max(v.shape[0], t.shape[0]))),
    }
    chunked = {
        "v": list(threemf_vertex_chunks(v, rows=rows)),
        "t": list(threemf_triangle_chunks(t, rows=rows)),
        "obj": list(obj_text_chunks(v, t, "c", rows=rows)),
    }
    for key, chunks in chunked.items():
        assert b"".join(chunks) == one[key]
        body = chunks[1:] if key == "obj" else chunks
        assert all(0 < c.count(b"\n") <= rows for c in body)
        assert all(c.endswith(b"\n") for c in chunks)
    assert chunked["obj"][0] == b"# revsub c\no c\n"
    assert len(chunked["v"]) == -(-v.shape[0] // rows)


def test_non_contiguous_and_big_endian_input():
    v = random_bits(500, seed=8)
    expected = vertices_3mf(v)
    assert vertices_3mf(np.asfortranarray(v)) == expected
    assert vertices_3mf(v.astype(">f8")) == expected
    wide = np.zeros((500, 6))
    wide[:, ::2] = v
    assert vertices_3mf(wide[:, ::2]) == expected


def test_empty_arrays():
    v, t = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    assert list(threemf_vertex_chunks(v)) == []
    assert list(threemf_triangle_chunks(t)) == []
    assert b"".join(obj_text_chunks(v, t, "e")) == b"# revsub e\no e\n"


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_refused_at_the_call(bad):
    v = np.ones((CHUNK_ROWS + 10, 3))
    v[CHUNK_ROWS + 5, 1] = bad
    with pytest.raises(ValueError, match=f"vertex {CHUNK_ROWS + 5} is not finite"):
        threemf_vertex_chunks(v)
    with pytest.raises(ValueError, match="not finite"):
        obj_text_chunks(v, np.zeros((1, 3), np.int64), "n")


def test_shapes_dtypes_and_rows_checked():
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        threemf_vertex_chunks(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"shape \(F, 3\)"):
        threemf_triangle_chunks(np.zeros(6, dtype=np.int64))
    with pytest.raises(TypeError, match="float64"):
        threemf_vertex_chunks(np.zeros((4, 3), dtype=np.int64))
    with pytest.raises(TypeError, match="float64"):
        threemf_vertex_chunks(np.zeros((4, 3), dtype=np.complex128))
    with pytest.raises(TypeError, match="int64"):
        threemf_triangle_chunks(np.zeros((4, 3)))
    with pytest.raises(TypeError, match="int64"):
        threemf_triangle_chunks(np.zeros((4, 3), dtype=np.uint64))
    with pytest.raises(ValueError, match="rows"):
        threemf_vertex_chunks(np.zeros((4, 3)), rows=0)


def test_importing_the_module_does_not_import_orjson():
    code = ("import sys, revsub.export.text\n"
            "assert 'orjson' not in sys.modules, 'orjson imported eagerly'\n")
    subprocess.run([sys.executable, "-c", code], check=True)


#: a process whose SIGTERM handler raises KeyboardInterrupt (as revsub's command line sets it)
#: and that is sent SIGTERM while orjson's initialisation imports the module argv[1]
INTERRUPTED_IMPORT = """
import os, signal, sys
import numpy as np

def handler(signum, frame):
    raise KeyboardInterrupt

signal.signal(signal.SIGTERM, handler)

class KillOnImport:
    def find_spec(self, name, path=None, target=None):
        if name == sys.argv[1]:
            os.kill(os.getpid(), signal.SIGTERM)
        return None

sys.meta_path.insert(0, KillOnImport())
from revsub.export.text import obj_text_chunks
try:
    b"".join(obj_text_chunks(np.zeros((2, 3)), np.zeros((1, 3), np.int64), "x"))
except KeyboardInterrupt:
    sys.exit(3 if "orjson" in sys.modules else 4)
sys.exit(5)
"""


@pytest.mark.parametrize("module", ["uuid", "json"])
def test_an_interrupt_while_orjson_loads_unwinds_instead_of_crashing(module):
    # orjson 3.13's module init crashes (SIGSEGV) when an import it makes raises; the signal
    # is held back while it loads and raised just after (exit 3: interrupted, orjson loaded)
    run = subprocess.run([sys.executable, "-c", INTERRUPTED_IMPORT, module],
                         capture_output=True, text=True)
    assert run.returncode == 3, (run.returncode, run.stderr[-2000:])


finite_floats = st.floats(allow_nan=False, allow_infinity=False, allow_subnormal=True, width=64)


@settings(max_examples=200, deadline=None)
@given(v=hnp.arrays(np.float64, hnp.array_shapes(min_dims=2, max_dims=2, max_side=40).map(
           lambda s: (s[0], 3)), elements=finite_floats),
       rows=st.integers(1, 50))
def test_property_lossless_and_well_formed(v, rows):
    back, tokens = parse_3mf_vertices(vertices_3mf(v, rows=rows))
    assert_same_bits(back, v)
    assert all(ST_NUMBER.fullmatch(x) for x in tokens)
    n = v.shape[0]
    t = np.arange(3 * n, dtype=np.int64).reshape(n, 3) % max(n, 1)
    name, back, f, _ = parse_obj(b"".join(obj_text_chunks(v, t, "p", rows=rows)))
    assert name == "p"
    assert_same_bits(back, v)
    assert np.array_equal(f, t + 1)


@pytest.mark.parametrize("compression", [zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED])
def test_lib3mf_reads_the_numbers(tmp_path, compression):
    """The 3MF consortium's library (the [cad] extra) reads exponents, -0.0 and subnormals as
    written; the package read back with zipfile gives the float64 values bit for bit."""
    import lib3mf

    v = np.array([[-0.0, 0.0, 5e-324], [1e-7, 0.0, 0.0], [0.0, 1e-7, 0.0], [0.0, 0.0, 1e-7]])
    v[1:] += np.array([1e-300, 2.2250738585072014e-308, 0.0])
    t = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], dtype=np.int64)
    ns = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
    model = (b'<?xml version="1.0" encoding="UTF-8"?>\n'
             b'<model unit="millimeter" xml:lang="en-US" xmlns="%b"><resources>'
             b'<object id="1" type="model"><mesh><vertices>\n%b</vertices><triangles>\n%b'
             b'</triangles></mesh></object></resources><build><item objectid="1"/></build>'
             b"</model>\n") % (ns.encode(), b"".join(threemf_vertex_chunks(v)),
                               b"".join(threemf_triangle_chunks(t)))
    assert b'x="1e-7"' in model and b'z="5e-324"' in model and b'x="-0.0"' in model
    path = tmp_path / "t.3mf"
    with zipfile.ZipFile(path, "w", compression=compression) as z:
        z.writestr("[Content_Types].xml",
                   '<?xml version="1.0" encoding="UTF-8"?>\n<Types xmlns="http://schemas.'
                   'openxmlformats.org/package/2006/content-types"><Default Extension="rels" '
                   'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
                   '<Default Extension="model" ContentType="application/vnd.ms-package.'
                   '3dmanufacturing-3dmodel+xml"/></Types>')
        z.writestr("_rels/.rels",
                   '<?xml version="1.0" encoding="UTF-8"?>\n<Relationships xmlns="http://'
                   'schemas.openxmlformats.org/package/2006/relationships"><Relationship '
                   'Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/'
                   '3dmanufacturing/2013/01/3dmodel"/></Relationships>')
        z.writestr("3D/3dmodel.model", model)
    m = lib3mf.get_wrapper().CreateModel()
    m.QueryReader("3mf").ReadFromFile(str(path))
    it = m.GetMeshObjects()
    assert it.MoveNext()
    obj = it.GetCurrentMeshObject()
    assert obj.GetTriangleCount() == 4
    got = np.array([p.Coordinates[0:3] for p in obj.GetVertices()])
    assert np.array_equal(got, v.astype(np.float32))  # lib3mf keeps float32
    with zipfile.ZipFile(path) as z:
        back, _ = parse_3mf_vertices(z.read("3D/3dmodel.model").split(b"<vertices>\n")[1]
                                     .split(b"</vertices>")[0])
    assert_same_bits(back, v)
