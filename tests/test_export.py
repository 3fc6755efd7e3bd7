"""Exports: every mesh format read back by a well-kept reader gives the same mesh; the volume
cross-check against the exact revolve of the output profile; atomic writes under kills."""

import os
import random
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

from revsub.export import write_result
from revsub.lang.source import Source
from revsub.model import load
from revsub.solid import TriMesh, check_result, measure, to_manifold

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.rsub"))
SURFACE = "units cm\nprofile lip { (10, 0) (12, 5) (11, 10) (13, 14) }\n" \
          "surface lip = revolve lip ends extend levels 3\n"


def shapes():
    for path in EXAMPLES:
        model = load(Source.from_file(str(path)))
        for shape in model.shapes.values():
            yield path.stem, model, shape


ALL = list(shapes())
SOLIDS = [c for c in ALL if c[2].kind == "solid"]


@pytest.mark.parametrize("stem, model, shape", ALL, ids=[f"{s}-{sh.name}" for s, _, sh in ALL])
def test_every_example_passes_the_checks(stem, model, shape):
    mesh = TriMesh.from_revolved(shape.mesh())
    if shape.kind == "surface":  # an open sheet: its boundary edges are unpaired
        rep = check_result(mesh, solid=False, genus=None, size=shape.size)
        assert not rep.watertight and rep.boundary_edges > 0
        return
    genus = 1 if shape.profile.kind == "closed" else 0
    rep = check_result(mesh, solid=True, genus=genus, size=shape.size)
    man = to_manifold(mesh, genus=genus)
    assert man.volume() == pytest.approx(rep.volume, rel=1e-12)


def revolved_polyline_volume(profile: np.ndarray) -> float:
    """Exact volume of revolving the polyline (x, z) about z, closed along the axis: the sum of
    frustums π/3 Δz (r0² + r0 r1 + r1²), signed."""
    r, z = profile[:, 0], profile[:, 1]
    closed = np.vstack([profile, profile[:1]]) if r[0] != 0 or r[-1] != 0 else profile
    r, z = closed[:, 0], closed[:, 1]
    return float(np.sum(np.pi / 3 * (z[1:] - z[:-1]) * (r[:-1] ** 2 + r[:-1] * r[1:] +
                                                        r[1:] ** 2)))


@pytest.mark.parametrize("stem, model, shape", SOLIDS,
                         ids=[f"{s}-{sh.name}" for s, _, sh in SOLIDS])
def test_volume_is_the_ring_factor_times_the_revolved_profile(stem, model, shape):
    """With limit points on, every ring is a regular M-gon, so the mesh volume is
    M sin(2π/M) / (2π) times the exact volume of revolving the output's profile polyline."""
    rm = shape.mesh()
    M = rm.ring.shape[0]
    exact = abs(revolved_polyline_volume(rm.profile))
    factor = M * np.sin(2 * np.pi / M) / (2 * np.pi)
    vol = measure(TriMesh.from_revolved(rm)).volume
    assert vol == pytest.approx(factor * exact, rel=1e-9)


def _read(path: Path):
    m = trimesh.load(str(path), force="mesh", process=path.suffix == ".stl")
    return m


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("exports")
    # the sphere first (convex: the normals test below relies on it), then the other models
    wanted = ["sphere", "torus", "cylinder", "vase", "wineglass"]
    cases = [c for name in wanted for c in ALL if c[0] == name]
    m = load(Source("lip.rsub", SURFACE))
    cases.append(("lip", m, m.shapes["lip"]))
    return out, cases


@pytest.mark.parametrize("fmt, rel", [("stl", 1e-6), ("obj", 1e-12), ("ply", 1e-12),
                                      ("glb", 1e-6)])
def test_mesh_formats_read_back(results, fmt, rel):
    out, cases = results
    for stem, model, shape in cases:
        rm = shape.mesh()
        mine = measure(TriMesh.from_revolved(rm))
        path = out / f"{stem}-{shape.name}.{fmt}"
        n = write_result(str(path), shape, rm, fmt, units=model.units)
        assert n == mine.triangles
        got = _read(path)
        assert got.faces.shape[0] == mine.triangles
        scale = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}[model.units] if fmt == "glb" \
            else 1.0
        if shape.kind == "solid":
            assert got.is_watertight
            assert got.volume == pytest.approx(mine.volume * scale**3, rel=rel)
        else:
            assert not got.is_watertight
            assert got.area == pytest.approx(mine.area * scale**2, rel=10 * rel)
        if fmt in ("obj", "ply"):  # lossless: bit-identical coordinates
            assert np.array_equal(np.asarray(got.vertices), rm.vertices)


def test_stl_is_binary_with_unit_outward_normals(results):
    out, cases = results
    shape = cases[0][2]
    rm = shape.mesh()
    path = out / "normals.stl"
    write_result(str(path), shape, rm, "stl")
    data = path.read_bytes()
    (count,) = struct.unpack("<I", data[80:84])
    assert len(data) == 84 + 50 * count
    rec = np.frombuffer(data[84:], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    n = rec["n"].astype(np.float64)
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-6)
    v = rec["v"].astype(np.float64)
    centre = v.reshape(-1, 3).mean(axis=0)
    outward = np.einsum("ij,ij->i", n, v.mean(axis=1) - centre)
    assert (outward > 0).mean() > 0.99  # a convex-ish example: almost all face away from it


def test_3mf_carries_units_and_the_mesh(results):
    import lib3mf  # the 3MF consortium's own library (installed with the [cad] extra)

    out = results[0]
    for units in ("mm", "cm", "m", "in"):
        text = f"units {units}\nprofile b {{ circle center (0, 0) radius 3 points 8 }}\n" \
               "solid b = revolve b levels 2\n"
        model = load(Source("b.rsub", text))
        shape = model.shapes["b"]
        rm = shape.mesh()
        path = out / f"b-{units}.3mf"
        write_result(str(path), shape, rm, "3mf", units=units)
        w = lib3mf.get_wrapper()
        m = w.CreateModel()
        m.QueryReader("3mf").ReadFromFile(str(path))
        want = {"mm": lib3mf.ModelUnit.MilliMeter, "cm": lib3mf.ModelUnit.CentiMeter,
                "m": lib3mf.ModelUnit.Meter, "in": lib3mf.ModelUnit.Inch}[units]
        assert m.GetUnit() == want
        it = m.GetMeshObjects()
        assert it.MoveNext()
        obj = it.GetCurrentMeshObject()
        assert obj.IsManifoldAndOriented()
        assert obj.GetTriangleCount() == rm.triangulate().shape[0]
        v = np.array([p.Coordinates[0:3] for p in obj.GetVertices()])
        # lib3mf keeps positions in float32; the file itself holds 17 significant digits
        assert np.allclose(v, rm.vertices, rtol=1e-6, atol=1e-6 * 3)
        import zipfile
        from xml.etree import ElementTree

        with zipfile.ZipFile(path) as z:
            root = ElementTree.fromstring(z.read("3D/3dmodel.model"))
        ns = "{http://schemas.microsoft.com/3dmanufacturing/core/2015/02}"
        exact = np.array([[float(e.get(k)) for k in "xyz"] for e in root.iter(f"{ns}vertex")])
        assert np.array_equal(exact, rm.vertices)


# -- atomic writes under kills ----------------------------------------------------------------

BIG = """
profile tube closed { circle center (30, 0) radius 10 points 8 }
solid torus = revolve tube segments 16 levels 6
"""


def test_killed_exports_leave_the_old_file_or_the_new_one(tmp_path):
    model = tmp_path / "big.rsub"
    model.write_text(BIG)
    target = tmp_path / "torus.obj"
    old = b"the previous file\n"
    # the complete new file, for comparison, and how long a whole run takes
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "revsub", "build", str(model), "-o", str(target)],
                   check=True, capture_output=True)
    full = time.perf_counter() - t
    new = target.read_bytes()
    rng = random.Random(4)
    outcomes = {"old": 0, "new": 0, "mid-write": 0}
    for trial in range(24):
        target.write_bytes(old)
        p = subprocess.Popen([sys.executable, "-m", "revsub", "build", str(model), "-o",
                              str(target)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if trial % 3 == 0:  # at a random moment of the whole run
            time.sleep(rng.uniform(0.05, full * 1.1))
        else:  # while the temporary file is being written
            deadline = time.perf_counter() + 30
            while not any(f.startswith(".revsub-") for f in os.listdir(tmp_path)):
                if p.poll() is not None or time.perf_counter() > deadline:
                    break
                time.sleep(0.002)
            else:
                outcomes["mid-write"] += 1
            time.sleep(rng.uniform(0.0, 0.15))
        p.send_signal(signal.SIGTERM if trial % 2 else signal.SIGINT)
        p.wait(timeout=60)
        data = target.read_bytes()
        assert data in (old, new), f"trial {trial}: a partial file of {len(data)} bytes"
        outcomes["old" if data == old else "new"] += 1
        left = [f for f in os.listdir(tmp_path) if f.startswith(".revsub-")]
        assert not left, f"trial {trial}: temporary files left: {left}"
    # the kills did land during the writing, and some runs finished first
    assert outcomes["mid-write"] >= 10 and outcomes["old"] >= 5, outcomes


def same_report(a, b):
    """Two MeshReports agree: counts and flags exactly, area and volume to rounding."""
    for f in ("vertices", "triangles", "watertight", "boundary_edges", "nonmanifold_edges",
              "zero_area", "finite", "genus"):
        assert getattr(a, f) == getattr(b, f), f
    assert np.array_equal(a.bbox, b.bbox, equal_nan=True)
    if not a.finite:  # no area to compare: NaN both
        assert np.isnan(a.area) and np.isnan(b.area)
        return
    assert a.area == pytest.approx(b.area, rel=1e-12, abs=0)
    if a.watertight:
        assert a.volume == pytest.approx(b.volume, rel=1e-12, abs=1e-300)


def fast_and_general(rm):
    """The TriMesh of a revolved mesh (checked from its layout) and a copy of it that is not
    (its triangles a fresh array): the general passes."""
    from revsub.solid import revolved_layout

    fast = TriMesh.from_revolved(rm)
    assert revolved_layout(fast) is rm
    general = TriMesh(fast.vertices, np.array(fast.triangles))
    assert revolved_layout(general) is None
    return fast, general


def stl_bytes(mesh):
    import io

    from revsub.export.mesh import MeshItem, stl_writer

    out = io.BytesIO()
    stl_writer([MeshItem("x", mesh)])(out)
    return out.getvalue()


@pytest.mark.parametrize("stem, model, shape", ALL, ids=[f"{s}-{sh.name}" for s, _, sh in ALL])
def test_layout_checks_and_stl_equal_the_general_ones(stem, model, shape):
    from revsub.kernel.revolve import RevolvedMesh
    from revsub.solid import float32_collapse

    rm = shape.mesh()
    if type(rm) is not RevolvedMesh:
        assert TriMesh.from_revolved(rm).layout is None
        return
    fast, general = fast_and_general(rm)
    same_report(measure(fast), measure(general))
    assert float32_collapse(fast) == float32_collapse(general)
    assert stl_bytes(fast) == stl_bytes(general)


def test_layout_checks_find_degenerate_and_float32_breaking_triangles():
    from test_revolve import layout_mesh

    from revsub.solid import float32_collapse

    R, nb = 24, 12
    phi = 2 * np.pi * np.arange(R) / R
    z = np.linspace(-1.0, 1.0, nb + 2)[1:-1]
    rad = np.sqrt(1 - z * z)
    sphere = np.concatenate([[[0, 0, -1.0]],
                             np.stack([rad[:, None] * np.cos(phi), rad[:, None] * np.sin(phi),
                                       np.broadcast_to(z[:, None], (nb, R))], axis=2)
                             .reshape(-1, 3), [[0, 0, 1.0]]])
    cases = {"sphere": sphere}
    flat = sphere.copy()  # two rows the same: a band of zero-area triangles
    flat[1 + 5 * R : 1 + 6 * R] = flat[1 + 4 * R : 1 + 5 * R]
    cases["zero-area band"] = flat
    far = sphere * 1e-3 + [3e4, 0, 0]  # float32 steps of 2e-3 at x = 3e4: triangles collapse
    cases["far"] = far
    near = sphere * 0.05 + [3e4, 0, 0]  # some rounding, no collapse: bound left undecided
    cases["near the limit"] = near
    nan = sphere.copy()
    nan[7, 1] = np.nan
    cases["non-finite"] = nan
    found = {}
    for name, v in cases.items():
        for sign in (1.0, -1.0):
            rm = layout_mesh(R, nb, False, True, True, sign, vertices=v)
            fast, general = fast_and_general(rm)
            a, b = measure(fast), measure(general)
            same_report(a, b)
            f32 = float32_collapse(fast)
            assert f32 == float32_collapse(general), name
            found[name] = (a.zero_area, f32, a.finite)
    assert found["sphere"] == (0, 0, True)
    assert found["zero-area band"][0] > 0
    assert found["far"][1] > 0
    assert found["near the limit"][:2] == (0, 0)
    assert found["non-finite"][2] is False


@pytest.mark.parametrize("R, nb", [(3, 5000), (4, 2100), (24, 700), (90, 30), (91, 30),
                                   (128, 70), (300, 9)])
def test_layout_checks_equal_the_general_ones_for_narrow_and_wide_rings(R, nb):
    """The grid pass reads narrow rings column by column and wide ones row by row (the
    threshold about R = 90): both equal the general passes, on closed and open layouts of
    both windings and row counts over several of its blocks."""
    from test_revolve import layout_mesh

    from revsub.solid import float32_collapse

    for closed, first, last in ((True, False, False), (False, True, True),
                                (False, False, True), (False, False, False)):
        for sign in (1.0, -1.0):
            rm = layout_mesh(R, nb, closed, first, last, sign)
            fast, general = fast_and_general(rm)
            a = measure(fast)
            same_report(a, measure(general))
            assert a.triangles == 2 * R * (nb if closed else nb - 1) + R * (first + last)
            assert float32_collapse(fast) == float32_collapse(general)
            assert stl_bytes(fast) == stl_bytes(general)


def test_writer_thread_keeps_order_and_hands_errors_back():
    from revsub.export.mesh import _WriterThread

    got = []
    with _WriterThread(got.append) as put:
        for i in range(100):
            put(i)
    assert got == list(range(100))

    def full_disk(data):
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space"), _WriterThread(full_disk) as put:
        for i in range(100):
            put(i)
    # leaving the block by an exception: the thread is stopped and waited for
    written = []
    with pytest.raises(KeyboardInterrupt), _WriterThread(written.append) as put:
        put(1)
        raise KeyboardInterrupt
    n = len(written)
    time.sleep(0.05)
    assert len(written) == n <= 1


@pytest.mark.parametrize("isal", [True, False])
def test_3mf_deflate_with_and_without_isal(tmp_path, monkeypatch, isal):
    import zipfile

    from revsub.export.mesh import MeshItem, threemf_writer
    from revsub.export.text import threemf_vertex_chunks

    if not isal:
        monkeypatch.setitem(sys.modules, "isal", None)  # import isal raises ImportError
    rm = load(Source.from_file(str(ROOT / "examples" / "vase.rsub"))).shapes["vase"].mesh()
    mesh = TriMesh.from_revolved(rm)
    path = tmp_path / "v.3mf"
    with open(path, "wb") as fh:
        threemf_writer([MeshItem("vase", mesh)])(fh)
    with zipfile.ZipFile(path) as z:
        assert z.testzip() is None
        model = z.read("3D/3dmodel.model")
    assert b"".join(threemf_vertex_chunks(mesh.vertices)) in model


def test_early_writeback_asks_for_every_written_range_and_keeps_the_bytes(tmp_path, monkeypatch):
    import itertools
    import os

    from revsub.export import files

    if not hasattr(os, "posix_fadvise"):
        pytest.skip("no posix_fadvise on this system: files are written as they are")
    asked = []
    real = os.posix_fadvise
    monkeypatch.setattr(files, "WRITEBACK_BYTES", 1000)
    monkeypatch.setattr(os, "posix_fadvise",
                        lambda fd, off, n, advice: (asked.append((off, n, advice)),
                                                    real(fd, off, n, advice))[1])
    chunks = [bytes([i % 251]) * (137 * i + 11) for i in range(40)]
    path = tmp_path / "out.bin"
    files.write_atomic(str(path), lambda fh: [fh.write(c) for c in chunks])
    assert path.read_bytes() == b"".join(chunks)
    # contiguous ranges from 0, each at least WRITEBACK_BYTES long, within the file
    assert asked and asked[0][0] == 0
    for (o1, n1, a), (o2, _, _) in itertools.pairwise(asked):
        assert a == os.POSIX_FADV_DONTNEED and n1 >= 1000 and o1 + n1 == o2
    assert asked[-1][0] + asked[-1][1] <= path.stat().st_size
