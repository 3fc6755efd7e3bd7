"""revsub.model: what a file describes, and the rules that live there once — which shape a
command picks, the genus a solid must have, where an export may write, the run's budgets."""

import os
import stat

import pytest

from revsub.errors import UsageError
from revsub.lang.source import RsubError, Source
from revsub.model import PickError, load, output_target, pick_name

TWO = """
profile ball { circle center (0, 0) radius 10 points 8 }
profile ring closed { circle center (30, 0) radius 5 points 8 }
profile lip { (10, 0) (12, 5) (11, 10) }
solid ball = revolve ball levels 2
solid ring = revolve ring levels 2
surface lip = revolve lip levels 2
"""


def model_in(tmp_path, text, name="m.rsub", **kw):
    p = tmp_path / name
    p.write_text(text)
    return load(Source.from_file(str(p)), **kw)


def test_genus_rule():
    m = load(Source("<t>", TWO))
    assert m.shapes["ball"].genus == 0
    assert m.shapes["ring"].genus == 1
    assert m.shapes["lip"].genus is None


def test_pick_by_name_only_and_errors():
    m = load(Source("<t>", TWO))
    assert pick_name(m.description, "ring") == "ring"
    with pytest.raises(UsageError, match=r"--solid rng: no solid or surface of that name "
                                         r"\(did you mean 'ring'\?\)"):
        pick_name(m.description, "rng")
    with pytest.raises(UsageError, match="several solids and surfaces"):
        pick_name(m.description, None)
    with pytest.raises(PickError, match=r"several solids .*solid='ball'"):
        pick_name(m.description, None, flag="solid=", solids_only=True)
    with pytest.raises(PickError, match="'lip' is a surface") as e:
        pick_name(m.description, "lip", flag="solid=", solids_only=True)
    assert e.value.span.line == 7
    one = load(Source("<t>", "profile p { (0,0) (5,0) (0,5) }\nsolid a = revolve p\n"))
    assert one.pick(None).name == "a"


def test_a_shape_with_errors_is_still_picked_and_its_diagnostic_shown():
    text = "profile p { (0,0) (5,0) (0,5) }\nsolid a = revolve p levels 13\n"
    with pytest.raises(RsubError, match="2:28: error: levels must be a whole number"):
        load(Source("<t>", text), only=lambda d: {pick_name(d, None)})


def test_budget_is_for_the_whole_run():
    text = ("profile p { (0,0) (5,0) (0,5) }\n"
            "solid a = revolve p segments 64 levels 5\nsolid b = revolve p segments 64 levels 5\n")
    one = load(Source("<t>", text), only={"a"}, max_triangles=300_000)
    tris = one.shapes["a"].size[1]
    assert tris < 300_000 < 2 * tris
    with pytest.raises(RsubError, match=r"3:1: error: this run would build [\d,]+ triangles in "
                                        r"all \(solid a: [\d,]+; solid b: [\d,]+\), over"):
        load(Source("<t>", text), max_triangles=300_000)
    with pytest.raises(RsubError, match="solid 'a' would have"):
        load(Source("<t>", text), only={"a"}, max_triangles=1000)


ONE = "profile p { (0,0) (5,0) (0,5) }\nsolid a = revolve p levels 1\n"


@pytest.mark.parametrize("path, why", [
    ("/tmp/x.stl", "must be relative to the model's folder"),
    ("../x.stl", "leaves the model's folder"),
    ("sub/../../x.stl", "leaves the model's folder"),
])
def test_exports_stay_in_the_model_folder(tmp_path, path, why):
    (tmp_path / "sub").mkdir()
    with pytest.raises(RsubError, match=why):
        model_in(tmp_path, ONE + f'export a "{path}"\n')


def test_an_export_through_a_link_out_of_the_folder_is_refused(tmp_path):
    outside = tmp_path / "outside"
    inside = tmp_path / "model"
    outside.mkdir()
    inside.mkdir()
    (inside / "out").symlink_to(outside)
    (inside / "x.stl").symlink_to(outside / "x.stl")
    for path in ("out/a.stl", "x.stl"):
        with pytest.raises(RsubError, match="through a symbolic link"):
            model_in(inside, ONE + f'export a "{path}"\n')
    # a link that stays inside is fine
    (inside / "here").symlink_to(inside / "out2", target_is_directory=True)
    (inside / "out2").mkdir()
    m = model_in(inside, ONE + 'export a "here/a.stl"\n')
    assert m.exports[0].path == str(inside / "here" / "a.stl")


def test_out_dir_moves_the_root(tmp_path):
    out = tmp_path / "elsewhere"
    out.mkdir()
    m = model_in(tmp_path, ONE + 'export a "a.stl"\n', out_dir=str(out))
    assert m.exports[0].path == str(out / "a.stl")


def test_only_regular_writable_files_are_replaced(tmp_path):
    ro = tmp_path / "ro.stl"
    ro.write_bytes(b"old")
    ro.chmod(stat.S_IRUSR | stat.S_IRGRP)
    with pytest.raises(RsubError, match="read-only: revsub does not replace it"):
        model_in(tmp_path, ONE + 'export a "ro.stl"\n')
    os.mkfifo(tmp_path / "fifo.stl")
    with pytest.raises(RsubError, match="not a regular file"):
        model_in(tmp_path, ONE + 'export a "fifo.stl"\n')
    assert ro.read_bytes() == b"old"
    with pytest.raises(UsageError, match="read-only"):
        output_target(str(ro), None)


def test_a_model_that_is_not_a_regular_file_has_no_folder(tmp_path):
    fifo = tmp_path / "m.rsub"
    os.mkfifo(fifo)
    src = Source("m.rsub", ONE + 'export a "a.stl"\n', str(fifo))
    with pytest.raises(RsubError, match=r"not read from a regular file.*--out-dir"):
        load(src)
    m = load(src, out_dir=str(tmp_path))
    assert m.exports[0].path == str(tmp_path / "a.stl")


def test_dev_stdin_writes_beside_the_real_file_or_nowhere(tmp_path):
    """`revsub build /dev/stdin < m.rsub` writes beside m.rsub (never into /dev); from a pipe
    the model has no folder, so its exports need --out-dir."""
    import subprocess
    import sys

    m = tmp_path / "m.rsub"
    m.write_text(ONE + 'export a "stdin_probe.stl"\n')
    cmd = [sys.executable, "-m", "revsub", "build", "/dev/stdin"]
    with open(m) as fh:
        p = subprocess.run(cmd, stdin=fh, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "stdin_probe.stl").exists() and not os.path.exists("/dev/stdin_probe.stl")
    (tmp_path / "stdin_probe.stl").unlink()
    p = subprocess.run(cmd, input=m.read_text(), capture_output=True, text=True)
    assert p.returncode == 2 and "--out-dir" in p.stderr
    assert not os.path.exists("/dev/stdin_probe.stl")
