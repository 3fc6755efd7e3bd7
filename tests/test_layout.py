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


def _imports(path):
    """(module, names) of every ``from X import names`` in a file, relative ones resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    rel = path.relative_to(ROOT).with_suffix("")
    package = list(rel.parts[:-1])  # a module's package (for __init__, the package itself)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join([*base, *([node.module] if node.module else [])])
            else:
                module = node.module or ""
            yield module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, []


def test_no_module_imports_a_private_name_of_another():
    bad = []
    for path in (ROOT / "revsub").rglob("*.py"):
        for module, names in _imports(path):
            if module.startswith("revsub"):
                bad += [f"{path.relative_to(ROOT)}: {module}.{n}" for n in names
                        if n.startswith("_") and n != "__version__"]
    assert not bad, bad


def test_the_language_imports_nothing_of_the_geometry():
    allowed_revsub = {"revsub.lang", "revsub.errors"}
    for path in (ROOT / "revsub" / "lang").glob("*.py"):
        for module, _ in _imports(path):
            if module.startswith("revsub"):
                assert any(module == a or module.startswith(a + ".") for a in allowed_revsub), (
                    f"{path.name} imports {module}")
            else:
                assert module.split(".")[0] not in ("numpy", "manifold3d", "OCP"), (
                    f"{path.name} imports {module}")


def test_only_revsub_solid_imports_manifold3d_and_only_export_and_plugins_import_ocp():
    for path in (ROOT / "revsub").rglob("*.py"):
        rel = path.relative_to(ROOT).as_posix()
        for module, _ in _imports(path):
            top = module.split(".")[0]
            if top == "manifold3d":
                assert rel.startswith("revsub/solid/"), rel
            if top in ("OCP", "build123d", "cadquery"):
                assert rel.startswith(("revsub/export/", "revsub/build123d.py",
                                       "revsub/cadquery.py", "revsub/plugin.py")), rel
