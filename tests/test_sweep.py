"""`revsub sweep` (contract 7.5): lists and variants, the output template, the manifest, failures
that do not stop the others, shards, --resume, budgets, interrupts, and the same bytes from the
local pool, one process and a real Dask cluster."""

import contextlib
import csv
import hashlib
import io
import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from revsub import cli
from revsub.errors import UsageError
from revsub.sweep import COLUMNS, Template, parse_list, variants

ROOT = Path(__file__).resolve().parents[1]

MODEL = """\
units mm
param r = 20 range 5 to 40 "belly radius"
param h = 2.5 * r
param k = 4
profile body {
    (0, 0)
    (0.8*r, 0) sharp
    (1.3*r, 0.3*h) tension k
    (0.6*r, 0.7*h)
    (r, h) sharp
    (0, h)
}
solid vase = revolve body segments 8 levels 2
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


def rows_of(path) -> list[dict]:
    text = Path(path).read_text()
    if str(path).endswith(".jsonl"):
        return [json.loads(line) for line in text.splitlines()]
    return list(csv.DictReader(io.StringIO(text)))


def sha(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def no_partial_files(folder) -> bool:
    return not [p for p in Path(folder).rglob("*") if p.name.endswith(".part")]


@pytest.fixture
def model(tmp_path):
    path = tmp_path / "vase.rsub"
    path.write_text(MODEL)
    (tmp_path / "out").mkdir()
    return path


# -- lists, variants, templates ----------------------------------------------------------------


def test_lists():
    assert parse_list("5") == [5.0]
    assert parse_list("1, 2.5,-3") == [1.0, 2.5, -3.0]
    assert parse_list("10:5:30") == [10, 15, 20, 25, 30]
    assert parse_list("10:5:32") == [10, 15, 20, 25, 30]  # END is included only on the grid
    assert parse_list("3:-1:1") == [3, 2, 1]
    assert parse_list("1e1:2.5e0:15") == [10, 12.5, 15]


def test_a_floating_step_reaches_its_end_exactly():
    values = parse_list("0:0.1:1")
    assert len(values) == 11 and values[-1] == 1.0
    assert values[3] == 0.3  # decimal from the text: not 0.30000000000000004
    assert parse_list("0.1:0.1:0.3") == [0.1, 0.2, 0.3]
    assert len(parse_list("0:0.01:1")) == 101


@pytest.mark.parametrize("text, words", [
    ("", "the list of values is empty"),
    ("1,,2", "an empty value"),
    ("1:2", "a range is START:STEP:END"),
    ("1:0:5", "the step of a range cannot be 0"),
    ("5:1:1", "goes away from END"),
    ("a", "'a' is not a number"),
    ("nan", "not a finite number"),
    ("1:1:1e9", "over the limit"),
])
def test_bad_lists(text, words):
    with pytest.raises(UsageError) as info:
        parse_list(text, "-D r=" + text)
    assert words in str(info.value)


def test_variants_are_sets_outermost_then_lists_last_fastest():
    sets = [("a", {"r": 1.0, "k": 9.0}, {"r": "-P a r=1", "k": "-P a k=9"}),
            ("b", {"r": 2.0}, {"r": "-P b r=2"})]
    lists = [("h", [10.0, 20.0], "h=10,20"), ("k", [3.0, 4.0], "k=3,4")]
    vs = variants(sets, lists)
    assert [(v.set, v.overrides["h"], v.overrides["k"]) for v in vs] == [
        ("a", 10, 3), ("a", 10, 4), ("a", 20, 3), ("a", 20, 4),
        ("b", 10, 3), ("b", 10, 4), ("b", 20, 3), ("b", 20, 4)]
    assert [v.index for v in vs] == list(range(8))
    assert vs[0].overrides["r"] == 1 and vs[0].origins["k"] == "-D k=3"  # -D wins over the set
    assert vs[0].origins["r"] == "-P a r=1"


def test_template_fields():
    t = Template.parse("out/{set}/vase-{r}-{h:05.1f}-{index:03d}.stl")
    assert t.fields() == ["set", "r", "h", "index"]
    assert t.expand(7, "big", {"r": 20.0, "h": 2.5}) == "out/big/vase-20-002.5-007.stl"
    assert Template.parse("a-{r}.stl").expand(0, None, {"r": 0.1 + 0.2}) == \
        "a-0.30000000000000004.stl"
    assert Template.parse("{{x}}-{r}.stl").expand(0, None, {"r": 1.5}) == "{x}-1.5.stl"
    assert Template.parse("out/x-{r}.stl").folder() == "out"


@pytest.mark.parametrize("text, words", [
    ("a-{r!r}.stl", "'!r' is not allowed"),
    ("a-{}.stl", "is not a field"),
    ("a-{0}.stl", "is not a field"),
    ("a-{r.real}.stl", "is not a field"),
    ("a-{r.stl", "expected '}'"),
])
def test_bad_templates(text, words):
    with pytest.raises(UsageError) as info:
        Template.parse(text)
    assert words in str(info.value)


def test_a_set_name_that_is_no_file_name_is_refused():
    with pytest.raises(UsageError, match="cannot be part of a path"):
        Template.parse("{set}.stl").expand(0, "../up", {})


# -- the command -------------------------------------------------------------------------------


def test_a_sweep_writes_every_variant_and_one_row_each(model, tmp_path):
    status, out, err = run("sweep", model, "-o", "out/vase-{r}-{k}.stl", "-D", "r=10:5:20",
                           "-D", "k=2,4", "--jobs", "2", cwd=tmp_path)
    assert (status, err) == (0, "")
    assert "swept 6 variants" in out and "6 built" in out
    rows = rows_of(tmp_path / "out" / "vase.manifest.csv")
    assert list(rows[0]) == list(COLUMNS)
    assert [int(r["index"]) for r in rows] == list(range(6))
    assert [r["output"] for r in rows] == [f"out/vase-{r}-{k}.stl" for r in (10, 15, 20)
                                           for k in (2, 4)]
    for row in rows:
        params = json.loads(row["params"])
        assert params["h"] == 2.5 * params["r"]
        assert row["status"] == "ok" and row["message"] == ""
        assert int(row["triangles"]) > 0 and int(row["vertices"]) > 0
        assert float(row["volume"]) > 0 and float(row["area"]) > 0
        lo, hi = json.loads(row["bbox"])
        assert hi[2] == pytest.approx(params["h"], abs=1e-9) and lo[2] == 0
        assert float(row["seconds"]) > 0
        assert row["sha256"] == sha(tmp_path / row["output"])
    # the same pipeline as `revsub build`: the same bytes
    assert run("build", model, "-o", tmp_path / "one.stl", "-D", "r=15", "-D", "k=4")[0] == 0
    assert (tmp_path / "one.stl").read_bytes() == (tmp_path / "out/vase-15-4.stl").read_bytes()
    # the check's numbers are the build's
    _, js, _ = run("check", model, "-D", "r=15", "-D", "k=4", "--json")
    solid = json.loads(js)["solids"][0]
    row = rows[3]
    assert int(row["triangles"]) == solid["triangles"]
    assert float(row["volume"]) == solid["volume"]


def test_json_lines_manifest_and_sets(model, tmp_path):
    sets = tmp_path / "sets.json"
    sets.write_text(json.dumps({"fileFormatVersion": "1", "parameterSets": {
        "small": {"r": "12"}, "big": {"r": 30, "k": "3"}}}))
    status, _, _ = run("sweep", model, "-o", "out/{set}-{index}.obj", "-p", sets,
                       "--manifest", "m.jsonl", "--jobs", "1", cwd=tmp_path)
    assert status == 0
    rows = rows_of(tmp_path / "m.jsonl")
    assert [(r["index"], r["set"], r["output"]) for r in rows] == [
        (0, "small", "out/small-0.obj"), (1, "big", "out/big-1.obj")]
    assert rows[1]["params"] == {"r": 30.0, "h": 75.0, "k": 3.0}
    assert isinstance(rows[0]["bbox"], list) and isinstance(rows[0]["triangles"], int)
    # -P picks sets, in its order; with -D lists the product
    status, _, _ = run("sweep", model, "-o", "out/{set}-{k}.ply", "-p", sets, "-P", "big",
                       "-P", "small", "-D", "k=1,2", "--manifest", "n.csv", cwd=tmp_path)
    assert status == 0
    assert [r["output"] for r in rows_of(tmp_path / "n.csv")] == [
        "out/big-1.ply", "out/big-2.ply", "out/small-1.ply", "out/small-2.ply"]


def test_a_failing_variant_is_reported_and_the_others_go_on(model, tmp_path):
    status, _, err = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10,45,20",
                         "--jobs", "2", cwd=tmp_path)
    assert status == 2
    assert "variant 1 (r=45) failed" in err
    assert f"{model}:2:7: error: -D r=45: 'r' must be from 5 to 40 (got 45)" in err
    assert sorted(p.name for p in (tmp_path / "out").glob("*.stl")) == ["v-10.stl", "v-20.stl"]
    rows = rows_of(tmp_path / "out" / "vase.manifest.csv")
    assert [r["status"] for r in rows] == ["ok", "error", "ok"]
    assert "-D r=45: 'r' must be from 5 to 40" in rows[1]["message"]
    assert rows[1]["sha256"] == "" and rows[1]["triangles"] == ""
    # a variant that did not load: the values it was given, not the defaults' h = 2.5 · 20
    assert json.loads(rows[1]["params"]) == {"r": 45.0}
    assert json.loads(rows[0]["params"]) == {"r": 10.0, "h": 25.0, "k": 4.0}


def test_a_geometry_failure_of_one_variant_is_reported_too(model, tmp_path):
    # k = -3: a tension below -1 (an error found while the variant is loaded)
    status, _, err = run("sweep", model, "-o", "out/v-{k}.stl", "-D", "k=4,-3", cwd=tmp_path)
    assert status == 2 and "-D k=-3: tension must be at least -1" in err
    assert (tmp_path / "out/v-4.stl").exists() and not (tmp_path / "out/v--3.stl").exists()


def test_collisions_are_refused_before_any_work(model, tmp_path):
    status, _, err = run("sweep", model, "-o", "out/vase.stl", "-D", "r=10,20", cwd=tmp_path)
    assert status == 2 and "variants 0 and 1 would both write out/vase.stl" in err
    status, _, err = run("sweep", model, "-o", "out/vase-{k}.stl", "-D", "r=10,20",
                         cwd=tmp_path)
    assert status == 2 and "its fields ({k}) do not tell them apart" in err
    assert list((tmp_path / "out").iterdir()) == []  # no output, no manifest


def test_arguments_refused_before_any_work(model, tmp_path):
    cases = [
        (["-o", "out/v-{radius}.stl", "-D", "r=1,2"], "unknown field {radius}"),
        (["-o", "out/v-{set}.stl", "-D", "r=10,20"], "{set} needs parameter sets"),
        (["-o", "out/v-{r}.stl", "-D", "rr=10,20"], "-D rr: 'rr' is not a param of this model "
                                                   "(did you mean 'r'?)"),
        (["-o", "out/v-{r}.stl", "-D", "r=10", "-D", "r=20"], "-D r is given twice"),
        (["-o", "out/v-{r}.xyz", "-D", "r=10"], "unknown export format '.xyz'"),
        (["-o", "vase.rsub", "-D", "r=10"], "unknown export format '.rsub'"),
        (["-o", "out/v-{r}.stl", "-D", "r=10", "--shard", "3/2"], "I must be from 1 to N"),
        (["-o", "out/v-{r}.stl", "-D", "r=10", "--jobs", "2", "--scheduler", "x:1"],
         "give one"),
        (["-o", "out/v-{r}.stl", "-D", "r=10", "--manifest", "vase.rsub"], "overwrite the model"),
        (["-o", "out/v-{r}.stl", "-D", "r=10", "--manifest", "out/v-10.stl"],
         "overwrite the manifest"),
    ]
    for args, words in cases:
        status, _, err = run("sweep", model, *args, cwd=tmp_path)
        assert status == 2 and words in err, (args, err)
    assert list((tmp_path / "out").iterdir()) == []
    assert (tmp_path / "vase.rsub").read_text() == MODEL


def test_a_syntax_error_is_refused_before_any_work(model, tmp_path):
    model.write_text(MODEL.replace("segments 8", "segments"))
    status, _, err = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10,20", cwd=tmp_path)
    assert status == 2 and f"{model}:13:" in err and "variant" not in err
    assert list((tmp_path / "out").iterdir()) == []


def test_variants_may_repair_what_the_defaults_break(model, tmp_path):
    # the default r = 20 gives h = 50, above h's range; r = 10 and 15 are fine
    model.write_text(MODEL.replace("param h = 2.5 * r", "param h = 2.5 * r range 0 to 40"))
    status, _, err = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10,15,20",
                         cwd=tmp_path)
    assert status == 2 and "variant 2 (r=20) failed" in err
    assert [r["status"] for r in rows_of(tmp_path / "out/vase.manifest.csv")] == [
        "ok", "ok", "error"]


def test_the_shape_is_picked_once_for_every_variant(model, tmp_path):
    model.write_text(MODEL + "solid other = revolve body segments 8 levels 1\n")
    status, _, err = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10,20", cwd=tmp_path)
    assert status == 2 and "--solid" in err and "variant" not in err
    assert list((tmp_path / "out").iterdir()) == []
    status, _, _ = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10,20", "--solid",
                       "other", cwd=tmp_path)
    assert status == 0
    rows = rows_of(tmp_path / "out/vase.manifest.csv")
    assert int(rows[0]["triangles"]) < 1000  # levels 1: the other solid


def test_budgets_of_the_whole_sweep_are_checked_before_any_work(model, tmp_path):
    status, _, err = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=5:1:40",
                         "--max-files", "10", cwd=tmp_path)
    assert status == 2
    assert "this sweep would write 36 files (36 variants), over the sweep's budget of " \
           "10 (raise --max-files)" in err
    status, _, err = run("sweep", model, "-o", "out/v-{r}.obj", "-D", "r=5:1:40",
                         "--max-bytes", "1000000", cwd=tmp_path)
    assert status == 2 and "(raise --max-bytes)" in err
    status, _, err = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=5:1:40",
                         "--max-triangles", "20000", cwd=tmp_path)
    assert status == 2 and "(raise --max-triangles)" in err
    assert list((tmp_path / "out").iterdir()) == []


def test_shards_split_the_variants(model, tmp_path):
    outs = []
    for i in (1, 2, 3):
        status, _, _ = run("sweep", model, "-o", "out/v-{index}.stl", "-D", "r=10:2:26",
                           "--shard", f"{i}/3", cwd=tmp_path)
        assert status == 0
        rows = rows_of(tmp_path / "out" / f"vase.shard{i}of3.manifest.csv")
        assert [int(r["index"]) for r in rows] == list(range(i - 1, 9, 3))
        outs += [r["output"] for r in rows]
    assert sorted(outs) == sorted(f"out/v-{k}.stl" for k in range(9))


def test_resume_skips_what_is_done_and_redoes_what_is_not(model, tmp_path):
    args = ["sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10:5:30", "--jobs", "1"]
    assert run(*args, cwd=tmp_path)[0] == 0
    first = {r["output"]: r for r in rows_of(tmp_path / "out/vase.manifest.csv")}
    os.remove(tmp_path / "out/v-15.stl")
    (tmp_path / "out/v-20.stl").write_bytes(b"changed by hand")
    status, out, _ = run(*args, "--resume", cwd=tmp_path)
    assert status == 0 and "2 built, 3 kept (--resume)" in out
    rows = rows_of(tmp_path / "out/vase.manifest.csv")
    assert [int(r["index"]) for r in rows] == [0, 1, 2, 3, 4]
    assert rows[0]["seconds"] == first["out/v-10.stl"]["seconds"]  # kept as it was
    assert rows[2]["sha256"] == sha(tmp_path / "out/v-20.stl") == first["out/v-20.stl"]["sha256"]
    # a longer list: only the new variants are built
    status, out, _ = run(*args[:-4], "-D", "r=10:5:40", "--jobs", "1", "--resume", cwd=tmp_path)
    assert status == 0 and "2 built, 5 kept" in out
    # another model text: every variant is built again
    model.write_text(MODEL.replace("segments 8", "segments 10"))
    status, out, _ = run(*args, "--resume", cwd=tmp_path)
    assert status == 0 and "5 built" in out and "kept" not in out


def test_the_manifest_is_written_only_where_an_output_could_be(model, tmp_path):
    """A FIFO, a read-only file, the parameter-set file and a folder are refused as the
    manifest before any work, each left as it was (as `-o` refuses them)."""
    sets = tmp_path / "sets.json"
    sets_text = json.dumps({"fileFormatVersion": "1", "parameterSets": {"a": {"r": "12"}}})
    sets.write_text(sets_text)
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    locked = tmp_path / "locked.csv"
    locked.write_text("keep\n")
    locked.chmod(0o444)
    (tmp_path / "folder.csv").mkdir()
    cases = [(fifo, [], "not a regular file"), (locked, [], "read-only"),
             (sets, ["-p", sets], "parameter-set file"), (tmp_path / "folder.csv", [], "folder")]
    for target, extra, words in cases:
        status, _, err = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10,20",
                             "--jobs", "1", "--manifest", target, *extra, cwd=tmp_path)
        assert status == 2 and words in err and "--manifest" in err, (target, err)
        assert not list((tmp_path / "out").glob("*.stl"))
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert locked.read_text() == "keep\n" and sets.read_text() == sets_text


def test_resume_reads_a_manifest_cut_by_a_kill(model, tmp_path):
    args = ["sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10:5:30", "--jobs", "1"]
    assert run(*args, cwd=tmp_path)[0] == 0
    manifest = tmp_path / "out/vase.manifest.csv"
    text = manifest.read_text()
    manifest.write_text(text[: len(text) - 40])  # the last row cut in the middle
    status, out, _ = run(*args, "--resume", cwd=tmp_path)
    assert status == 0 and "1 built, 4 kept" in out


def test_nothing_on_stderr_when_not_a_terminal(model, tmp_path):
    r = subprocess.run([sys.executable, "-m", "revsub", "sweep", str(model), "-o",
                        "out/v-{r}.stl", "-D", "r=10,20", "--jobs", "2"], cwd=tmp_path,
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)},
                       check=False)
    assert r.returncode == 0 and r.stderr == ""
    assert r.stdout.startswith("swept 2 variants of vase.rsub: 2 built in ")


def test_progress_on_a_terminal(model, tmp_path):
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    # a terminal of 100 columns (a new pty has none, and a bar then has no room)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    p = subprocess.Popen([sys.executable, "-m", "revsub", "sweep", str(model), "-o",
                          "out/v-{r}.stl", "-D", "r=10:1:20", "--jobs", "1"], cwd=tmp_path,
                         stdout=subprocess.DEVNULL, stderr=slave,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    os.close(slave)
    seen = b""
    with contextlib.suppress(OSError):
        while chunk := os.read(master, 4096):
            seen += chunk
    os.close(master)
    assert p.wait(timeout=60) == 0
    text = seen.decode("utf-8", "replace")
    assert "/11" in text and "variant/s" in text and "<" in text  # done/total, rate, time left


# the second signal at several moments: a file renamed into place just before it must still get
# its row (one process, or the pool's parent and its workers); CI once met that moment
@pytest.mark.parametrize(("jobs", "gap"), [("2", 0.1), ("2", 0.0), ("2", 0.03), ("1", 0.03)])
def test_an_interrupt_keeps_every_finished_output_and_its_row(model, tmp_path, jobs, gap):
    p = subprocess.Popen([sys.executable, "-m", "revsub", "sweep", str(model), "-o",
                          "out/v-{r}.obj", "-D", "r=5:0.25:40", "--jobs", jobs], cwd=tmp_path,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    manifest = tmp_path / "out/vase.manifest.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # wait for a few rows
        if manifest.exists() and manifest.read_text().count("\n") >= 4:
            break
        time.sleep(0.02)
    p.send_signal(signal.SIGTERM)  # as Ctrl-C (the CLI unwinds both alike)
    time.sleep(gap)
    p.send_signal(signal.SIGTERM)  # again: the variants in progress stop too
    _, err = p.communicate(timeout=60)
    # 130: the command unwound; -SIGTERM: the variants in progress had all finished before the
    # second signal, which then met the interpreter's shutdown (default action restored) —
    # either way after every row was written, as the checks below show
    assert p.returncode in (130, -signal.SIGTERM), err
    assert b"interrupted" in err and b"Traceback" not in err
    rows = rows_of(manifest)
    files = sorted(p.name for p in (tmp_path / "out").glob("*.obj"))
    assert 3 <= len(rows) < 141
    assert sorted(Path(r["output"]).name for r in rows) == files
    for r in rows:
        assert r["status"] == "ok" and r["sha256"] == sha(tmp_path / r["output"])
    assert no_partial_files(tmp_path)


# -- engines: the local pool, one process and Dask give the same bytes -------------------------


def _outputs(folder) -> dict:
    return {p.name: p.read_bytes() for p in sorted(Path(folder).iterdir())
            if not p.name.endswith(".csv")}


def test_the_same_bytes_from_one_process_the_pool_and_a_dask_cluster(model, tmp_path):
    distributed = pytest.importorskip("distributed", reason="the [distributed] extra")
    template = "{}/v-{{r}}-{{k}}.{}"
    for folder in ("one", "pool", "dask"):
        (tmp_path / folder).mkdir()
    lists = ["-D", "r=10:10:30", "-D", "k=1,4"]
    for ext in ("stl", "obj", "3mf"):
        assert run("sweep", model, "-o", template.format("one", ext), *lists, "--jobs", "1",
                   cwd=tmp_path)[0] == 0
        assert run("sweep", model, "-o", template.format("pool", ext), *lists, "--jobs", "2",
                   cwd=tmp_path)[0] == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        for ext in ("stl", "obj", "3mf"):
            status, _, err = run("sweep", model, "-o", template.format("dask", ext), *lists,
                                   "--scheduler", cluster.scheduler_address, cwd=tmp_path)
            assert status == 0, err
    one, pool, dask = (_outputs(tmp_path / f) for f in ("one", "pool", "dask"))
    assert len(one) == 18 and one == pool == dask
    rows = {r["output"].split("/")[1]: r for r in rows_of(tmp_path / "dask/vase.manifest.csv")}
    assert rows["v-30-4.3mf"]["sha256"] == hashlib.sha256(dask["v-30-4.3mf"]).hexdigest()
    assert no_partial_files(tmp_path)


def test_dask_reports_failures_per_variant_too(model, tmp_path):
    distributed = pytest.importorskip("distributed", reason="the [distributed] extra")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        status, _, err = run("sweep", model, "-o", "out/v-{k}.stl", "-D", "k=4,-3",
                             "--scheduler", cluster.scheduler_address, cwd=tmp_path)
    assert status == 2 and "-D k=-3: tension must be at least -1" in err
    assert [r["status"] for r in rows_of(tmp_path / "out/vase.manifest.csv")] == ["ok", "error"]


def test_an_interrupt_of_a_dask_sweep_keeps_every_written_output_and_its_row(model, tmp_path):
    """SIGTERM while a Dask cluster builds: the sweep stops promptly (the loop looks at the
    interrupt between batches, none is raised inside Dask's client), and every file written
    has its row."""
    distributed = pytest.importorskip("distributed", reason="the [distributed] extra")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        p = subprocess.Popen([sys.executable, "-m", "revsub", "sweep", str(model), "-o",
                              "out/v-{r}.obj", "-D", "r=5:0.25:40", "--scheduler",
                              cluster.scheduler_address], cwd=tmp_path,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             env={**os.environ, "PYTHONPATH": str(ROOT)})
        manifest = tmp_path / "out/vase.manifest.csv"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if manifest.exists() and manifest.read_text().count("\n") >= 3:
                break
            time.sleep(0.02)
        p.send_signal(signal.SIGTERM)
        t = time.monotonic()
        _, err = p.communicate(timeout=30)
        assert time.monotonic() - t < 10
    assert p.returncode in (130, -signal.SIGTERM), err
    assert b"Traceback" not in err
    rows = rows_of(manifest)
    files = sorted(x.name for x in (tmp_path / "out").glob("*.obj"))
    assert 2 <= len(rows) < 141
    assert sorted(Path(r["output"]).name for r in rows) == files
    assert no_partial_files(tmp_path)


def test_an_unreachable_scheduler_is_a_clear_error_within_10_seconds(model, tmp_path):
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.monotonic()
    status, _, err = run("sweep", model, "-o", "out/v-{r}.stl", "-D", "r=10,20",
                         "--scheduler", f"tcp://127.0.0.1:{port}", cwd=tmp_path)
    assert time.monotonic() - start < 10
    assert status == 2 and "cannot reach the Dask scheduler" in err
    assert "nothing was written" in err
    assert list((tmp_path / "out").iterdir()) == []
