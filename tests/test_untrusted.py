"""A model from anyone is safe to build (contract section 7.6): confined files, bounded work,
clean terminals, a private grammar cache, honest geometry.

The hostile property test runs the real command line in a subprocess on generated models (huge
counts, long lines, many exports, deep expressions, paths out of the folder, control
characters) and asserts: exit status 0 or 2 only, under 5 s and 1 GiB each, nothing written
outside the model's folder.
"""

import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_cli import run  # the command line in-process, its output captured

ROOT = Path(__file__).resolve().parents[1]
ONE = "profile p { (0,0) (5,0) (0,5) }\nsolid a = revolve p levels 1\n"
CONTROL = [chr(c) for c in (*range(0, 9), *range(11, 32), 0x7F, 0x9B)] + [
    "\u202e", "\u2066", "\u200b", "\u2028"]


def assert_clean(text):
    bad = [c for c in text if c in CONTROL or (c != "\n" and not c.isprintable())]
    assert not bad, f"raw control characters reached the terminal: {bad!r}"


def test_model_text_and_paths_reach_the_terminal_escaped(tmp_path):
    """A comment that would set the title, clear the screen and write the clipboard (OSC 52),
    a bidi override, and a file name with an escape: all shown escaped."""
    name = tmp_path / "evil\x1b[2J\u202e.rsub"
    name.write_text(ONE + "let x = 1 + # \x1b]0;owned\x07 \x1b]52;c;aGk=\x07 \u202eabc\n")
    status, out, err = run("check", str(name))
    assert status == 2 and "expected an expression" in err
    assert_clean(out + err)
    assert "\\x1b" in err
    good = tmp_path / "good.rsub"
    good.write_text(ONE)
    target = tmp_path / "out\x1b]0;t\x07.stl"
    status, out, err = run("build", str(good), "-o", str(target))
    assert status == 0 and target.exists()
    assert_clean(out + err)


def test_strings_take_no_control_characters_or_unknown_escapes(tmp_path):
    for body, what in (('a\\0b.stl', "unknown escape '\\0'"), ('a\\nb.stl', "unknown escape"),
                       ('a\x1bb.stl', "control character U+001B"),
                       ('a\u202eb.stl', "control character U+202E")):
        m = tmp_path / "m.rsub"
        m.write_text(ONE + f'export a "{body}"\n')
        status, out, err = run("check", str(m))
        assert status == 2 and what in err, err
        assert_clean(out + err)


def test_grammar_cache_in_a_folder_others_can_write_is_never_loaded(tmp_path):
    """A pickle planted in a world-writable cache folder would run code when lark loads it."""
    cache = tmp_path / "cache"
    (cache / "revsub").mkdir(parents=True)
    os.chmod(cache / "revsub", 0o777)
    marker = tmp_path / "pwned"
    code = (
        "import os, pickle, lark\n"
        "from revsub.lang.parser import grammar_text\n"
        "import hashlib\n"
        "d = hashlib.sha256(grammar_text().encode()).hexdigest()[:16]\n"
        f"path = os.path.join({str(cache / 'revsub')!r}, f'grammar-lark{{lark.__version__}}-{{d}}.cache')\n"  # noqa: E501
        "class P:\n"
        f"    def __reduce__(self): return (open, ({str(marker)!r}, 'w'))\n"
        "open(path, 'wb').write(pickle.dumps(P()))\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    env = dict(os.environ, XDG_CACHE_HOME=str(cache))
    m = tmp_path / "m.rsub"
    m.write_text(ONE + "let x = 1 @\n")  # a syntax error: lark's parser (and its cache) is used
    out = subprocess.run([sys.executable, "-m", "revsub", "check", str(m)], env=env,
                         capture_output=True, text=True)
    assert out.returncode == 2 and "unexpected character '@'" in out.stderr, out.stderr
    assert not marker.exists()
    # a private folder of the user's own is used, and a planted file in it is replaced
    os.chmod(cache / "revsub", 0o700)
    planted = next((cache / "revsub").glob("grammar-*.cache"))
    os.chmod(planted, 0o666)
    out = subprocess.run([sys.executable, "-m", "revsub", "check", str(m)], env=env,
                         capture_output=True, text=True)
    assert out.returncode == 2 and not marker.exists()
    assert not planted.stat().st_mode & 0o022


@pytest.mark.parametrize("text, flag, what", [
    (ONE.replace("levels 1", "segments 4096 levels 8") + 'export a "a.stl"\n', [],
     "triangles"),
    (ONE + "".join(f'export a "a{i}.stl"\n' for i in range(65)), [], "files"),
    (ONE.replace("levels 1", "segments 64 levels 6") + 'export a "a.obj"\nexport a "b.obj"\n',
     ["--max-bytes", "10000000"], "bytes"),
    (ONE.replace("levels 1", "segments 256 levels 5")
     + "".join(f'export a "a{i}.obj"\n' for i in range(20)), [], "over the budget of "
     "1,073,741,824"),
    ("profile p { (0,0) " + " ".join(f"({5 + i % 2}, {i})" for i in range(1, 40))
     + " (0,40) }\nsolid a = revolve p\nexport a \"a.step\"\n",
     ["--max-step-points", "20"], "STEP budget"),
])
def test_every_budget_refuses_at_once_before_any_geometry(tmp_path, monkeypatch, text, flag, what):
    import revsub.kernel.curve

    def no_geometry(*a, **k):
        raise AssertionError("geometry was computed")

    monkeypatch.setattr(revsub.kernel.curve, "subdivide_once", no_geometry)
    m = tmp_path / "m.rsub"
    m.write_text(text)
    t = time.perf_counter()
    status, _, err = run("build", str(m), *flag)
    assert time.perf_counter() - t < 1.0
    assert status == 2 and what in err and "raise --max-" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.rsub"]


def test_a_stale_temporary_file_is_removed_on_the_next_write(tmp_path):
    m = tmp_path / "m.rsub"
    m.write_text(ONE + 'export a "a.stl"\n')
    stale = tmp_path / ".revsub-abc.part"
    stale.write_bytes(b"left by a killed run")
    fresh = tmp_path / ".revsub-def.part"
    fresh.write_bytes(b"a run in progress")
    os.utime(stale, (time.time() - 7200, time.time() - 7200))
    status, _, err = run("build", str(m))
    assert status == 0, err
    assert not stale.exists() and fresh.exists()


def test_environment_failures_exit_2_with_a_clear_message(tmp_path):
    m = tmp_path / "m.rsub"
    m.write_text(ONE)
    with open("/dev/full", "w") as full:
        p = subprocess.run([sys.executable, "-m", "revsub", "check", str(m)], stdout=full,
                           stderr=subprocess.PIPE, text=True)
    assert p.returncode == 2 and "No space left" in p.stderr and "Traceback" not in p.stderr
    gone = tmp_path / "gone"
    gone.mkdir()
    p = subprocess.run([sys.executable, "-c", "import os, sys; os.chdir(sys.argv[1]); "
                        "os.rmdir(sys.argv[1]); from revsub.cli import main; "
                        "sys.exit(main(['build', sys.argv[2], '-o', 'x.stl']))",
                        str(gone), str(m)], capture_output=True, text=True)
    assert p.returncode == 2 and "internal error" not in p.stderr, p.stderr


# -- the hostile property test -------------------------------------------------------------------

hostile = st.one_of(
    st.integers(1, 10**12).map(lambda n: ONE.replace("levels 1", f"segments {n}")),
    st.integers(13, 10**6).map(lambda n: ONE.replace("levels 1", f"levels {n}")),
    st.integers(3, 10**7).map(
        lambda n: f"profile c closed {{ circle center (10, 0) radius 1 points {n} }}\n"
                  "solid t = revolve c\nexport t \"t.step\"\n"),
    st.integers(100, 30_000).map(lambda n: "let x = " + "+".join(["1"] * n) + "\n" + ONE),
    st.integers(100, 1000).map(lambda n: "let x = " + "(" * n + "1" + ")" * n + "\n" + ONE),
    st.integers(1, 200).map(lambda n: ONE + "".join(f'export a "f{i}.stl"\n' for i in range(n))),
    st.integers(1, 40).map(lambda n: ONE.replace("levels 1", "segments 256 levels 5")
                           + "".join(f'export a "f{i}.obj"\n' for i in range(n))),
    st.sampled_from(["/tmp/x.stl", "../x.stl", "a/../../x.stl", "/dev/stdout.stl", "..\\x.stl",
                     "sub/..", "", ".stl", "a\\\\b.stl"]).map(
        lambda p: ONE + f'export a "{p}"\n'),
    st.text(st.sampled_from(CONTROL + list("abc(){}# \n\"\\")), max_size=200).map(
        lambda t: ONE + "# " + t + "\n" + t),
    st.integers(10_000, 500_000).map(lambda n: ONE + "let x" + "x" * n + " = 1\n"),
    st.integers(1, 10_000).map(lambda n: ONE + "".join(f"let v{i} = w{i}\n" for i in range(n))),
)


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))


@settings(max_examples=60 if os.environ.get("CI") else 20, deadline=None,
          suppress_health_check=list(HealthCheck))
@given(hostile)
def test_hostile_models(tmp_path_factory, text):
    root = tmp_path_factory.mktemp("hostile")
    folder = root / "model"
    folder.mkdir()
    (folder / "m.rsub").write_text(text, encoding="utf-8", errors="surrogatepass")
    t = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    # 256 MB of writing, not the default gigabyte: writing 1 GiB takes longer than the 5 s
    # bound on two cores (the default is tested in test_every_budget_refuses_...)
    p = subprocess.run([sys.executable, "-m", "revsub", "build", "m.rsub",
                        "--max-bytes", str(256 * 2**20)], cwd=folder,
                       capture_output=True, text=True, preexec_fn=_limit_memory, timeout=60)
    elapsed = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    assert p.returncode in (0, 2), p.stderr[-2000:]
    # the work a model can cause is bounded in CPU seconds; the wall clock also counts whatever
    # else the machine runs (the suite runs on two cores, two tests at a time), so it only
    # guards against a hang
    assert cpu < 5.0, f"{cpu:.1f} s of CPU"
    assert elapsed < 30.0, f"{elapsed:.1f} s"
    assert_clean(p.stdout + p.stderr)
    assert sorted(x.name for x in root.iterdir()) == ["model"], "wrote outside the folder"


def test_a_full_disk_while_writing_exits_2_and_writes_nothing(tmp_path, monkeypatch):
    import errno

    import revsub.export.formats as formats

    m = tmp_path / "m.rsub"
    m.write_text(ONE + 'export a "a.stl"\nexport a "a.ply"\n')
    real = formats.mesh_writer

    def full(fmt):
        writer = real(fmt)
        if fmt != "ply":
            return writer

        def broken(items, units):
            def fill(fh):
                raise OSError(errno.ENOSPC, "No space left on device")
            return fill
        return broken

    monkeypatch.setattr(formats, "mesh_writer", full)
    status, _, err = run("build", str(m))
    assert status == 2 and "No space left on device" in err and "free some space" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.rsub"]
