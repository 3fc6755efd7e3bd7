"""The grammar ships inside the wheel: build it, install it into a fresh virtual environment and
parse a model there, far from the source tree."""

import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_carries_the_grammar_and_parses(tmp_path):
    dist = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
         "-w", str(dist), str(ROOT)],
        check=True, cwd=tmp_path,
    )
    (wheel,) = dist.glob("revsub-*.whl")
    import zipfile

    with zipfile.ZipFile(wheel) as z:
        shipped = z.read("revsub/grammar/revsub.lark")
        names = set(z.namelist())
        # `revsub view` serves its page and three.js from the package (no Node, no network)
        static = ROOT / "revsub" / "view" / "static"
        files = sorted(p for p in static.rglob("*") if p.is_file())
        assert any(p.name == "LICENSE" for p in files) and len(files) >= 9, files
        for p in files:
            inside = "revsub/view/" + p.relative_to(ROOT / "revsub" / "view").as_posix()
            assert inside in names, inside
            assert z.read(inside) == p.read_bytes(), inside
    assert shipped == (ROOT / "grammar" / "revsub.lark").read_bytes()

    env = tmp_path / "env"
    venv.EnvBuilder(with_pip=True).create(env)
    py = env / "bin" / "python"
    lark_version = next(
        line.split("==")[1].strip()
        for line in (ROOT / "constraints.txt").read_text().splitlines()
        if line.startswith("lark==")
    )
    # revsub without its geometry dependencies: parsing needs lark alone
    subprocess.run([py, "-m", "pip", "install", "-q", "--no-deps", str(wheel),
                    f"lark=={lark_version}"], check=True, cwd=tmp_path)
    code = (
        "import revsub, revsub.lang.parser as p\n"
        "from revsub.lang.source import Source\n"
        "from revsub.lang.compile import compile_source\n"
        "assert 'site-packages' in revsub.__file__, revsub.__file__\n"
        "src = Source('v.rsub', open('v.rsub').read())\n"
        "d = compile_source(src)\n"
        "print(sorted(d.shapes), d.params)\n"
    )
    (tmp_path / "v.rsub").write_text((ROOT / "examples" / "vase.rsub").read_text())
    r = subprocess.run([py, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                       check=False)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "['vase'] {'r': 20.0, 'h': 50.0}"
