"""The command line: commands, flags, JSON fields, exit statuses, imports it must not pay for."""

import contextlib
import io
import json
import os
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from revsub import cli
from revsub.lang.source import Source
from revsub.model import load

ROOT = Path(__file__).resolve().parents[1]
VASE = ROOT / "examples" / "vase.rsub"
TWO = """
units mm
param r = 10
profile ball { circle center (0, 0) radius r points 8 }
profile lip { (10, 0) (12, 5) (11, 10) }
solid ball = revolve ball levels 2
surface lip = revolve lip levels 2
export ball "ball.stl"
export lip "lip.ply"
"""


def run(*argv, cwd=None):
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    if cwd:
        os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = cli.main(list(argv))
            except SystemExit as e:  # argparse's --help/--version/usage errors
                status = e.code
    finally:
        os.chdir(old)
    return status, out.getvalue(), err.getvalue()


@pytest.fixture
def two(tmp_path):
    p = tmp_path / "two.rsub"
    p.write_text(TWO)
    return p


def test_check_json_has_exactly_the_contract_fields(two):
    status, out, err = run("check", str(two), "--json")
    assert status == 0, err
    data = json.loads(out)
    assert set(data) == {"solids", "surfaces"}
    fields = {"name", "kind", "vertices", "triangles", "watertight", "genus", "volume", "area",
              "bbox", "limit_volume", "limit_area", "bodies"}  # the last three: contract 7.7
    (ball,), (lip,) = data["solids"], data["surfaces"]
    assert set(ball) == fields and set(lip) == fields
    assert ball["name"] == "ball" and ball["watertight"] is True and ball["genus"] == 0
    assert lip["watertight"] is False and lip["genus"] is None and lip["volume"] is None
    # the sphere: vertices on the exact surface, so the polyhedral volume is a bit smaller
    assert ball["volume"] == pytest.approx(4 / 3 * np.pi * 1000, rel=2e-2)
    assert ball["volume"] < 4 / 3 * np.pi * 1000
    # the exact surface's own measures (contract 7.7)
    assert ball["limit_volume"] == pytest.approx(4 / 3 * np.pi * 1000, rel=1e-12)
    assert ball["limit_area"] == pytest.approx(4 * np.pi * 100, rel=1e-12)
    assert lip["limit_volume"] is None and lip["limit_area"] > 0
    lo, hi = ball["bbox"]
    assert hi[2] == pytest.approx(10, abs=1e-12) and lo[2] == pytest.approx(-10, abs=1e-12)
    model = load(Source.from_file(str(two)))
    assert (ball["vertices"], ball["triangles"]) == model.shapes["ball"].size


def test_check_text_reports_every_item(two):
    status, out, _ = run("check", str(two))
    assert status == 0
    for word in ("ball:", "lip:", "profile points", "segments", "levels", "vertices",
                 "triangles", "watertight", "genus", "volume", "area", "bounding box"):
        assert word in out


def test_params(two):
    status, out, _ = run("params", str(two), "--json")
    assert status == 0 and json.loads(out) == {"r": 10.0}
    status, out, _ = run("params", str(VASE))
    assert status == 0 and out.split() == ["r", "20", "h", "50"]


def test_overrides_change_the_result(two):
    _, a, _ = run("check", str(two), "--json")
    status, b, _ = run("check", str(two), "--json", "-D", "r=20")
    assert status == 0
    va, vb = json.loads(a)["solids"][0]["volume"], json.loads(b)["solids"][0]["volume"]
    assert vb == pytest.approx(8 * va, rel=1e-12)


def test_build_runs_the_exports(two, tmp_path):
    status, out, err = run("build", str(two), cwd=tmp_path)
    assert status == 0, err
    assert (tmp_path / "ball.stl").exists() and (tmp_path / "lip.ply").exists()
    assert "wrote" in out


def test_build_o_picks_one(two, tmp_path):
    status, _, err = run("build", str(two), "-o", str(tmp_path / "x.obj"))
    assert status == 2 and "--solid" in err
    status, _, err = run("build", str(two), "-o", str(tmp_path / "x.obj"), "--solid", "bal")
    assert status == 2 and "did you mean 'ball'" in err
    status, _, err = run("build", str(two), "-o", str(tmp_path / "x.obj"), "--solid", "ball")
    assert status == 0, err
    text = (tmp_path / "x.obj").read_text()
    assert text.count("\nv ") > 0 and not (tmp_path / "ball.stl").exists()


def test_levels_flag_overrides_every_revolve(two):
    _, a, _ = run("check", str(two), "--json", "--levels", "1")
    data = json.loads(a)
    model = load(Source.from_file(str(two)), levels=1)
    assert data["solids"][0]["triangles"] == model.shapes["ball"].size[1]
    assert run("check", str(two), "--levels", "13")[0] == 2


def test_max_triangles(two):
    status, _, err = run("check", str(two), "--max-triangles", "100")
    assert status == 2 and "budget of 100" in err


@pytest.mark.parametrize(
    "argv",
    [
        ("build",),
        ("frobnicate", "x.rsub"),
        ("check", "missing.rsub"),
        ("check", "{two}", "-D", "nope=1"),
        ("check", "{two}", "-D", "r=x"),
        ("build", "{two}", "-o", "out.xyz"),
        ("build", "{two}", "-o", "{two}"),
        ("build", "{two}", "-o", "no/such/folder/x.stl", "--solid", "ball"),
        ("build", "{two}", "--solid", "ball"),
    ],
)
def test_bad_arguments_exit_2_without_traceback(argv, two, tmp_path):
    argv = [a.replace("{two}", str(two)) for a in argv]
    status, _, err = run(*argv, cwd=tmp_path)
    assert status == 2
    assert "Traceback" not in err and err.strip()


def test_output_through_a_link_to_the_model_is_refused(two, tmp_path):
    link = tmp_path / "link.stl"
    link.symlink_to(two)
    status, _, err = run("build", str(two), "-o", str(link), "--solid", "ball")
    assert status == 2 and "overwrite the model" in err
    assert two.read_text() == TWO


def test_output_through_a_hard_link_or_another_spelling_is_refused(two, tmp_path):
    hard = tmp_path / "hard.stl"
    os.link(two, hard)
    for out in (hard, tmp_path / "." / "sub" / ".." / two.name):
        (tmp_path / "sub").mkdir(exist_ok=True)
        status, _, err = run("build", str(two), "-o", str(out), "--solid", "ball")
        assert status == 2 and "overwrite the model" in err
    assert two.read_text() == TWO


def test_export_through_a_link_to_the_model_is_refused(tmp_path):
    model = tmp_path / "m.rsub"
    (tmp_path / "m.stl").symlink_to(model)
    model.write_text('profile p { (0,0) (5,0) (0,5) }\nsolid s = revolve p\nexport s "m.stl"\n')
    before = model.read_text()
    status, _, err = run("build", str(model))
    assert status == 2 and "overwrite the model file itself" in err
    assert model.read_text() == before


def test_internal_error_exits_1(two, monkeypatch):
    import revsub.solid

    def boom(mesh):
        raise RuntimeError("boom")

    monkeypatch.setattr(revsub.solid, "measure", boom)
    status, _, err = run("check", str(two))
    assert status == 1 and "internal error" in err and "Traceback" not in err
    with pytest.raises(RuntimeError):
        run("--debug", "check", str(two))


def test_version_and_help():
    status, out, _ = run("--version")
    assert status == 0 and out.startswith("revsub ")
    status, out, _ = run("--help")
    assert status == 0 and "build" in out and "check" in out and "params" in out


def test_python_m_and_console_script(two):
    r = subprocess.run([sys.executable, "-m", "revsub", "check", str(two), "--json"],
                       capture_output=True, text=True, check=False)
    assert r.returncode == 0 and json.loads(r.stdout)["solids"]
    script = shutil.which("revsub", path=str(Path(sys.executable).parent))
    assert script is not None
    r = subprocess.run([script, "params", str(two)], capture_output=True, text=True, check=False)
    assert r.returncode == 0 and "r" in r.stdout


HEAVY = ("OCP", "build123d", "cadquery")


def _modules_after(code: str) -> set[str]:
    r = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sys.modules))"],
                       capture_output=True, text=True, check=True)
    return set(r.stdout.split())


def test_help_imports_neither_numpy_nor_lark():
    mods = _modules_after("from revsub.cli import main\ntry:\n    main(['--help'])\n"
                          "except SystemExit:\n    pass")
    assert not {m for m in mods if m.split(".")[0] in ("numpy", "lark", *HEAVY)}


def test_check_and_mesh_builds_never_import_ocp(two, tmp_path):
    code = (
        "from revsub.cli import main\n"
        f"assert main(['check', {str(two)!r}]) == 0\n"
        f"assert main(['build', {str(two)!r}, '-o', {str(tmp_path / 'a.stl')!r}, '--solid', "
        "'ball']) == 0\n"
        f"assert main(['build', {str(two)!r}, '-o', {str(tmp_path / 'a.obj')!r}, '--solid', "
        "'ball']) == 0\n"
        f"assert main(['build', {str(two)!r}, '-o', {str(tmp_path / 'a.ply')!r}, '--solid', "
        "'ball']) == 0"
    )
    mods = _modules_after(code)
    assert not {m for m in mods if m.split(".")[0] in HEAVY}
    assert "numpy" in mods  # the test did run the commands


def test_profile_either_way_round_gives_the_same_solid(tmp_path):
    pts = ["(0, 0)", "(8, 0) sharp", "(12, 9)", "(5, 16)", "(9, 24) sharp", "(0, 24)"]
    tens = ["", "", " tension 3", "", "", ""]
    fwd = " ".join(p + t for p, t in zip(pts, tens, strict=True))
    # reversed: the tension of segment i (point i → i+1) moves to point i+1
    rev_t = ["", "", "", " tension 3", "", ""][::-1]
    rev = " ".join(p + t for p, t in zip(pts[::-1], rev_t, strict=True))
    meshes = []
    for body in (fwd, rev):
        model = load(Source("t.rsub", f"profile p {{ {body} }}\nsolid s = revolve p levels 3\n"))
        m = model.shapes["s"].mesh()
        meshes.append(m)
    from revsub.solid import TriMesh, measure

    reports = [measure(TriMesh.from_revolved(m)) for m in meshes]
    assert reports[0].volume > 0 and reports[1].volume > 0
    assert reports[0].volume == pytest.approx(reports[1].volume, rel=1e-12)
    a = np.unique(np.round(meshes[0].vertices, 9), axis=0)
    b = np.unique(np.round(meshes[1].vertices, 9), axis=0)
    assert np.array_equal(a, b)
    for m in meshes:  # normals point outward: away from the axis at the widest ring
        v, n = m.vertices, m.normals
        r = np.hypot(v[:, 0], v[:, 1])
        i = np.argmax(r)
        assert np.dot(n[i, :2], v[i, :2]) > 0
        tri = m.triangulate()
        face_n = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
        vert_n = n[tri].mean(axis=1)
        assert np.all(np.einsum("ij,ij->i", face_n, vert_n) > 0)


def test_render_and_plot_profile(two, tmp_path):
    out = tmp_path / "ball.png"
    status, _, err = run("render", str(two), "-o", str(out), "--solid", "ball", "--view", "front",
                         "--size", "320x240", "--cage")
    assert status == 0, err
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", data[16:24]) == (320, 240)
    status, _, err = run("plot-profile", str(two), "-o", str(tmp_path / "p.png"))
    assert status == 0, err
    for argv in (("render", str(two), "-o", str(out)),  # two results, no --solid
                 ("render", str(two), "-o", str(out), "--solid", "ball", "--size", "10x"),
                 ("render", str(two), "-o", str(tmp_path / "x.jpg"), "--solid", "ball"),
                 ("render", str(two), "-o", str(two), "--solid", "ball"),
                 ("plot-profile", str(two), "-o", str(out), "--profile", "nope")):
        status, _, err = run(*argv)
        assert status == 2 and "Traceback" not in err, argv
    assert two.read_text() == TWO


def test_the_contract_example_builds_with_its_exports(tmp_path):
    """Section 1 of the contract, as examples/vase.rsub holds it: both exports are written."""
    from revsub.export.step import read_step, step_stats

    model = tmp_path / "vase.rsub"
    model.write_text(VASE.read_text())
    status, _, err = run("build", str(model), cwd=tmp_path)
    assert status == 0, err
    stl, step = tmp_path / "vase.stl", tmp_path / "vase.step"
    mesh = trimesh.load(str(stl), force="mesh")
    assert mesh.is_watertight and mesh.volume > 0
    stats = step_stats(read_step(str(step)))
    assert stats["solids"] == 1 and stats["valid"] and stats["faces"] <= 10
    assert stats["volume"] == pytest.approx(mesh.volume, rel=2e-3)  # mesh inscribed, level 4


def test_a_failing_result_writes_nothing(tmp_path, monkeypatch):
    """Every result is built and checked before the first file is written."""
    import revsub.solid

    model = tmp_path / "m.rsub"
    model.write_text('profile p { (0,0) (5,0) (0,5) }\nprofile q { (0,0) (3,0) (0,3) }\n'
                     'solid a = revolve p\nsolid b = revolve q\n'
                     'export a "a.stl"\nexport b "b.stl"\n')
    real = revsub.solid.check_result
    calls = []

    def failing(mesh, **kw):
        calls.append(mesh.vertices.shape[0])
        if len(calls) == 2:
            raise revsub.solid.InvalidMesh("(simulated)")
        return real(mesh, **kw)

    monkeypatch.setattr(revsub.solid, "check_result", failing)
    status, _, err = run("build", str(model))
    assert status == 1 and "simulated" in err and len(calls) == 2
    assert not (tmp_path / "a.stl").exists() and not (tmp_path / "b.stl").exists()
    assert not list(tmp_path.glob(".revsub-*"))


def test_a_failing_step_after_a_mesh_writes_nothing(tmp_path, monkeypatch):
    """The B-rep is built and validated before any file is written: a STEP export that fails
    after an STL export of the same run leaves neither (it used to leave the STL)."""
    import revsub.export.brep as brep

    model = tmp_path / "m.rsub"
    model.write_text('profile p { (0,0) (5,0) (0,5) }\nsolid a = revolve p\n'
                     'export a "a.stl"\nexport a "a.step"\n')

    def refuse(shape, **kw):
        raise brep.BrepError("OCC could not make the profile's face (simulated)")

    monkeypatch.setattr(brep, "occ_shape", refuse)
    status, _, err = run("build", str(model))
    assert status == 2 and "simulated" in err and "Traceback" not in err
    assert not (tmp_path / "a.stl").exists() and not (tmp_path / "a.step").exists()
    assert not list(tmp_path.glob(".revsub-*"))
