"""The VS Code extension (editors/vscode): its node tests pass (the TextMate grammar on every
example model and on a version 2 sample, the client's wiring, the manifest), and its sample of
version 2 words used as names is a valid version 1 model.

Needs Node.js >= 20 and npm on PATH; the first run installs the pinned tools with `npm ci`. Without
node or npm the test fails (it is not skipped)."""

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from revsub.lang.source import Source
from revsub.model import load

ROOT = Path(__file__).resolve().parents[1]
EXT = ROOT / "editors" / "vscode"


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.fail(
            f"`{name}` is not on PATH: the VS Code extension's tests (editors/vscode) need "
            "Node.js >= 20 and npm; install them (https://nodejs.org) to run this test"
        )
    return path


def test_extension_node_tests_pass():
    node, npm = _tool("node"), _tool("npm")
    version = subprocess.run([node, "--version"], capture_output=True, text=True).stdout.strip()
    assert int(re.match(r"v(\d+)", version).group(1)) >= 20, f"Node.js {version}; need >= 20"
    if not (EXT / "node_modules").is_dir():
        ci = subprocess.run(
            [npm, "ci", "--no-audit", "--no-fund"], cwd=EXT, capture_output=True, text=True,
            timeout=900,
        )
        assert ci.returncode == 0, f"`npm ci` failed in {EXT}:\n{ci.stdout}\n{ci.stderr}"
    # the test files by name (what `node --test test/` finds), so newer Node versions, which
    # read the arguments as globs, run the same files
    tests = sorted(p.relative_to(EXT).as_posix() for p in (EXT / "test").glob("*.test.js"))
    assert len(tests) >= 3, tests
    run = subprocess.run(
        [node, "--test", "--test-reporter=tap", *tests], cwd=EXT, capture_output=True, text=True,
        timeout=300,
    )
    output = f"{run.stdout}\n{run.stderr}"
    assert run.returncode == 0, f"`node --test` failed in {EXT}:\n{output}"
    passed = re.search(r"^# pass (\d+)$", output, re.M)
    assert passed and int(passed.group(1)) >= 10, output
    assert re.search(r"^# fail 0$", output, re.M), output


def test_the_sample_of_v2_words_as_names_is_a_valid_v1_model():
    path = EXT / "test" / "fixtures" / "v1-names.rsub"
    model = load(Source(str(path), path.read_text(encoding="utf-8")))
    assert list(model.shapes) == ["shell"]
