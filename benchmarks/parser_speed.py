"""Parser benchmark (issue 18): lark's path against the fast path. Not a test: it prints a table.

For files of 1k, 10k and 100k control points, a 200 KB expression ``1+1+...`` and a file of 30k
``let`` statements: seconds (wall and CPU, best of several runs) and µs per token of

- lark as it was before the fast path (the garbage collector running),
- lark as the fallback runs it now (the collector paused during the parse),
- the fast path (`parse`, which decides all of these files itself),

and whether the ASTs are equal (every node and span). Then the stages of ``revsub check`` of
the 100k-point file in one process (parse, compile, model, mesh and checks, limit measures),
and ``revsub check`` and ``revsub build`` (an STL) of it and of the vase example in fresh
processes, against ``python -c pass`` and ``import numpy``, with issue 18's target for the
100k-point check (and, with ``--before DIR``, the same commands run from another checkout,
e.g. one without the fast path). The machine may be shared: the CPU seconds
(time.process_time) are the steadier figure, and the load average is printed with them.

    PYTHONPATH=. .venv/bin/python benchmarks/parser_speed.py [--quick] [--before DIR]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from revsub.lang import parser
from revsub.lang.fastparse import token_count
from revsub.lang.parser import parse, parse_lark
from revsub.lang.source import Source

ROOT = Path(__file__).resolve().parents[1]


def points_file(n: int) -> str:
    """A valid model of n control points (two of them poles)."""
    lines = ["profile p {", "(0, 0)"]
    lines += [f"({1 + i % 7}.25, {i + 1})" for i in range(n - 2)]
    lines += [f"(0, {n - 1})", "}", "solid s = revolve p segments 4 levels 0"]
    return "\n".join(lines) + "\n"


def expression_file(size: int = 200_000) -> str:
    return "let x = " + "+".join(["1"] * (size // 2)) + "\n"


def lets_file(n: int = 30_000) -> str:
    lines = ["param r = 2"]
    lines += [f"let a{i} = {i} * r + sin(a{max(i - 1, 0)}) ^ 2 - (r / 3)" for i in range(n)]
    return "\n".join(lines) + "\n"


@contextlib.contextmanager
def collector_running():
    """lark's path as it was before the fast path: no pause of the garbage collector."""
    saved = parser.paused_gc
    parser.paused_gc = contextlib.nullcontext
    try:
        yield
    finally:
        parser.paused_gc = saved


def timed(fn, src, runs):
    walls, cpus, result = [], [], None
    for _ in range(runs):
        w, c = time.perf_counter(), time.process_time()
        result = fn(src)
        cpus.append(time.process_time() - c)
        walls.append(time.perf_counter() - w)
        del result
    result = fn(src)
    return min(walls), min(cpus), result


def lark_before(src):
    with collector_running():
        return parse_lark(src)


def in_fresh_process(args, runs, env, cwd):
    """Best and median wall seconds, and best CPU seconds, of a command in fresh processes."""
    walls, cpus = [], []
    for _ in range(runs):
        before, t = os.times(), time.perf_counter()
        subprocess.run(args, check=True, capture_output=True, env=env, cwd=cwd)
        walls.append(time.perf_counter() - t)
        after = os.times()
        cpus.append(after.children_user - before.children_user
                    + after.children_system - before.children_system)
    return min(walls), statistics.median(walls), min(cpus)


#: issue 18: ``revsub check`` of a model of 100,000 control points, whole process
CHECK_100K_TARGET = 0.6


def stages(text: str, runs: int = 3) -> list[tuple[str, float]]:
    """Best-of-``runs`` wall seconds of each stage of ``revsub check`` of ``text`` in this
    process: parse, compile (parse included), load (compile and model), the mesh and its checks
    (`Run.result`), the limit measures."""
    from revsub.build import Options, Run, load
    from revsub.lang.compile import compile_source

    src = Source("points.rsub", text)
    best: dict[str, float] = {}

    def t(name, fn):
        w = time.perf_counter()
        out = fn()
        best[name] = min(best.get(name, float("inf")), time.perf_counter() - w)
        return out

    for _ in range(runs):
        t("parse", lambda: parse(src))
        t("compile (with parse)", lambda: compile_source(src))
        model = t("load (compile, model)", lambda: load(src, Options()))
        run = Run(model, Options())
        results = t("mesh and its checks",
                    lambda run=run, model=model: [run.result(n) for n in model.shapes])
        t("limit measures", lambda results=results: [r.shape.limit_measures for r in results])
        del model, run, results
    return list(best.items())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one run of each lark parse")
    ap.add_argument("--before", metavar="DIR",
                    help="also run the commands with PYTHONPATH=DIR (another checkout)")
    args = ap.parse_args()
    cases = [
        ("1k points", points_file(1_000)),
        ("10k points", points_file(10_000)),
        ("100k points", points_file(100_000)),
        ("200 KB expression", expression_file()),
        ("30k lets", lets_file()),
    ]
    head = (f"{'file':<18} {'tokens':>8} | {'lark before':>19} | {'lark now (no gc)':>19} | "
            f"{'fast path':>19} | {'µs/token':>17} | {'speed-up':>13} | same AST")
    print(head)
    print(f"{'':<18} {'':>8} | {'wall s':>9} {'cpu s':>9} | {'wall s':>9} {'cpu s':>9} | "
          f"{'wall s':>9} {'cpu s':>9} | {'lark':>8} {'fast':>8} | {'cpu':>6} {'vs now':>6} |")
    print("-" * len(head))
    for name, text in cases:
        src = Source(name, text)
        n = token_count(text)
        big = len(text) > 500_000
        slow_runs = 1 if args.quick or big else 3
        lw, lc, before = timed(lark_before, src, slow_runs)
        nw, nc, now = timed(parse_lark, src, slow_runs)
        fw, fc, fast = timed(parse, src, 5)
        same = fast == before == now
        print(f"{name:<18} {n:>8,} | {lw:>9.3f} {lc:>9.3f} | {nw:>9.3f} {nc:>9.3f} | "
              f"{fw:>9.3f} {fc:>9.3f} | {1e6 * lc / n:>8.2f} {1e6 * fc / n:>8.2f} | "
              f"{lc / fc:>5.1f}× {nc / fc:>5.1f}× | {'yes' if same else 'NO'}")
        del before, now, fast

    print("\nrevsub check of 100k points in this process: best wall seconds (of 3) per stage")
    for name, sec in stages(points_file(100_000)):
        print(f"  {name:<26} {sec:7.3f}")

    print(f"\nin fresh processes: best and median wall seconds, best CPU seconds (of 7); load "
          f"average {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        big = Path(tmp) / "points100k.rsub"
        big.write_text(points_file(100_000))
        py, vase = sys.executable, str(ROOT / "examples" / "vase.rsub")
        out = str(Path(tmp) / "out.stl")
        rows = [
            ("python -c pass", [py, "-c", "pass"]),
            ("python -c 'import numpy'", [py, "-c", "import numpy"]),
            ("revsub --help", [py, "-m", "revsub", "--help"]),
            ("revsub check vase", [py, "-m", "revsub", "check", vase]),
            ("revsub check 100k points", [py, "-m", "revsub", "check", str(big)]),
            ("revsub build 100k points", [py, "-m", "revsub", "build", str(big), "-o", out]),
        ]
        here = str(Path(parser.__file__).resolve().parents[2])
        trees = [("this", here)] + ([("before", args.before)] if args.before else [])
        for label, cmd in rows:
            for tree, path in trees:
                env = dict(os.environ, PYTHONPATH=path)
                # run elsewhere: `python -m` would import the package of the current folder
                best, med, cpu = in_fresh_process(cmd, 7, env, tmp)
                target = (f"   target {CHECK_100K_TARGET:.1f}: "
                          f"{'met' if best <= CHECK_100K_TARGET else 'NOT met'}"
                          if label == "revsub check 100k points" else "")
                print(f"  {label:<26} {tree:<7} {best:7.3f} {med:7.3f}   cpu {cpu:7.3f}"
                      f"{target}")


if __name__ == "__main__":
    main()
