"""Golden error output: every file in tests/errors/ is checked with `revsub check` and its whole
standard error and exit status must equal the golden file next to it (NAME.err).

Regenerate the golden files, after reading every difference, with

    REVSUB_REGEN_GOLDEN=1 .venv/bin/python -m pytest tests/test_errors_golden.py

A case without its golden file fails. NAME.args holds extra command-line arguments; when they
start with a command (``build ...``), that command runs instead of ``check``.
"""

import contextlib
import io
import os
import shlex
from pathlib import Path

import pytest

from revsub.cli import main

HERE = Path(__file__).parent / "errors"
CASES = sorted(p.stem for p in HERE.glob("*.rsub"))
REGEN = os.environ.get("REVSUB_REGEN_GOLDEN") == "1"
COMMANDS = ("check", "build", "params", "render", "sweep")

#: the errors that section 4 of the contract lists, and the cases that hold them
CONTRACT = {
    "unknown name, with a suggestion": "unknown_name",
    "duplicate name": "duplicate_name",
    "-D for a name that is not a param": "override_not_param",
    "a non-finite value": "non_finite_log",
    "a tension below -1": "tension_below_minus_one",
    "a point with x < 0": "negative_x",
    "an axis profile whose interior touches the axis": "axis_interior_touches",
    "a closed profile with fewer than 3 distinct points": "closed_too_few",
    "a control polygon that crosses itself": "self_crossing",
    "segments out of range or odd for an axis profile": "segments_odd",
    "levels out of range": "levels_out_of_range",
    "a result over the triangle budget": "over_budget",
    "solid on an open profile": "solid_open_profile",
    "an export path whose extension is unknown": "unknown_extension",
    "an export that would overwrite the .rsub file": "export_overwrites_model",
}


def run_case(name: str) -> str:
    command, args = "check", []
    extra = HERE / f"{name}.args"
    if extra.exists():
        args = shlex.split(extra.read_text())
        if args and args[0] in COMMANDS:
            command, args = args[0], args[1:]
    err, out = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    os.chdir(HERE)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            status = main([command, f"{name}.rsub", *args])
    finally:
        os.chdir(cwd)
    return f"{err.getvalue()}exit status {status}\n"


@pytest.mark.parametrize("name", CASES)
def test_golden(name):
    got = run_case(name)
    golden = HERE / f"{name}.err"
    if REGEN:
        golden.write_text(got, encoding="utf-8")
    assert golden.exists(), f"no golden file {golden.name}; run with REVSUB_REGEN_GOLDEN=1"
    assert got == golden.read_text(encoding="utf-8")
    assert got.endswith("exit status 2\n")
    assert not list(HERE.glob("*never*")), "a refused run wrote a file"
    for internal in ("__ANON", "RPAR", "LPAR", "$END", "Traceback", "Token(", "NAME"):
        assert internal not in got


def test_every_contract_error_has_a_case():
    for what, case in CONTRACT.items():
        assert case in CASES, what
        assert (HERE / f"{case}.err").exists(), what


def test_no_orphan_golden_files():
    for err in HERE.glob("*.err"):
        assert (HERE / f"{err.stem}.rsub").exists(), err.name
