"""Version-2 profile items benchmark (issue 13): what `through`, arcs and rounds cost where users
wait. Not a test: it prints a table.

- ``revsub check`` of a model with 1,000 (and 5,000) through points, in a fresh process, against
  ``python -c "import numpy"``: the budget is 0.5 s for 1,000;
- `solve_through` alone for 1,000, 10,000 and 100,000 points (the Thomas solve is O(n));
- building the mesh of examples/knob.rsub (a chain of lines and 7 rounds) beside its version-1
  spelling (tests/v1_models/knob.rsub) at levels 4, and the STEP B-rep of examples/teacup.rsub.

Seconds are the best of several runs, wall and CPU (the machine may be shared: CPU is steadier).

    PYTHONPATH=. .venv/bin/python benchmarks/profile_items.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def through_file(n: int) -> str:
    pts = " ".join(f"({10 + 3 * math.sin(i * 0.05):.6f}, {i * 0.1:.4f})" for i in range(1, n + 1))
    return (f"profile p {{ (0, 0) through {{ {pts} }} (0, {(n + 1) * 0.1:.4f}) }}\n"
            "solid s = revolve p segments 8 levels 1\n")


def process(argv, runs: int) -> tuple[float, float]:
    """(best wall, best CPU of the child) seconds of a fresh process."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    best_wall = best_cpu = math.inf
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True, env=env)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best_wall, best_cpu = min(best_wall, wall), min(best_cpu, cpu)
    return best_wall, best_cpu


def inproc(fn, runs: int) -> tuple[float, float]:
    best_wall = best_cpu = math.inf
    for _ in range(runs):
        c, t = time.process_time(), time.perf_counter()
        fn()
        best_wall = min(best_wall, time.perf_counter() - t)
        best_cpu = min(best_cpu, time.process_time() - c)
    return best_wall, best_cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer runs")
    args = ap.parse_args()
    runs = 2 if args.quick else 5
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (1000, 5000):
            path = Path(tmp) / f"through{n}.rsub"
            path.write_text(through_file(n))
            rows.append((f"revsub check, {n:,} through points",
                         *process([sys.executable, "-m", "revsub", "check", str(path)], runs)))
        rows.append(("python -c 'import numpy' (the floor)",
                     *process([sys.executable, "-c", "import numpy"], runs)))

    from revsub.kernel.interpolate import solve_through

    for n in (1000, 10_000, 100_000):
        pts = np.column_stack([10 + 3 * np.sin(np.arange(n) * 0.05), np.arange(n) * 0.1])
        unknown = np.ones(n, dtype=bool)
        unknown[[0, -1]] = False
        t = np.ones(n - 1)
        rows.append((f"solve_through, {n:,} points",
                     *inproc(lambda pts=pts, t=t, u=unknown: solve_through(pts, t, u,
                                                                           closed=False), runs)))

    from revsub.lang.source import Source
    from revsub.model import load

    knob = load(Source.from_file(str(ROOT / "examples" / "knob.rsub"))).shapes["knob"]
    old = load(Source.from_file(str(ROOT / "tests" / "v1_models" / "knob.rsub"))).shapes["knob"]
    for label, shape in (("knob mesh, chain (lines + 7 rounds), levels 4", knob),
                         ("knob mesh, v1 polygon, levels 4", old)):
        rows.append((f"{label} ({shape.size[1]:,} triangles)",
                     *inproc(shape.mesh, runs)))
    try:
        from revsub.export.brep import occ_shape

        cup = load(Source.from_file(str(ROOT / "examples" / "teacup.rsub"))).shapes["teacup"]
        occ_shape(cup)  # OCC's own start-up
        rows.append(("teacup STEP B-rep (5 arcs, 3 rounds)", *inproc(lambda: occ_shape(cup),
                                                                     runs)))
    except ImportError:
        rows.append(("teacup STEP B-rep: OCP not installed", math.nan, math.nan))

    width = max(len(r[0]) for r in rows)
    print(f"{'what':<{width}}  {'wall s':>8}  {'CPU s':>8}")
    for label, wall, cpu in rows:
        print(f"{label:<{width}}  {wall:8.3f}  {cpu:8.3f}")


if __name__ == "__main__":
    main()
