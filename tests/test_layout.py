"""The shape of the code: the kernel is pure numpy and stands alone."""

import ast
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_kernel_imports_only_numpy_and_itself():
    allowed = {"numpy", "__future__", "dataclasses", "functools", "math"}
    for path in (ROOT / "revsub" / "kernel").glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: within the kernel package only
                    assert node.level == 1, f"{path.name} reaches outside the kernel"
                    continue
                names = [node.module.split(".")[0]]
            else:
                continue
            for name in names:
                assert name in allowed, f"{path.name} imports {name}"


def test_importing_the_kernel_loads_no_heavy_library():
    code = (
        "import sys, revsub.kernel\n"
        "bad = [m for m in ('lark', 'manifold3d', 'OCP', 'build123d', 'cadquery', 'matplotlib')"
        " if m in sys.modules]\n"
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
