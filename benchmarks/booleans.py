"""Boolean time against mesh size (contract 7.3): a sphere minus a moved sphere, and a union,
meshed at growing tolerances from about 50k to 2.1M triangles in all, through the pipeline
(`revsub.build.Run.result`: placing, manifold3d's float64 Mesh64 construction, the boolean, the
read back and revsub's checks of the result).

    python benchmarks/booleans.py [--repeat N] [--max M] [--mug-repeat N]

Columns: input triangles (both operands), output triangles, seconds building the two revolved
meshes, seconds of the boolean stage (placing, Mesh64 → Manifold for each operand, the boolean,
`to_mesh64`, the weld of property seams, the checks), of that the Manifold construction alone,
and the boolean stage's µs per input triangle (wall clock, and CPU of all threads). CPU
seconds in parentheses: other processes may share the machine. Not a test: nothing here
asserts.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from revsub import solid as S
from revsub.build import Options, Run, load
from revsub.lang.source import Source

MODEL = """
profile ball { circle center (0, 0) radius 10 points 8 }
solid a = revolve ball tolerance TOL
solid b = revolve ball segments 12 tolerance TOL
solid cut = a - b move (9, 3, 4)
solid both = a + b rotate (20, 30, 0) move (12, 0, 0)
"""


def row(tol: float, name: str, repeat: int):
    best = None
    for _ in range(repeat):
        o = Options(max_triangles=50_000_000)
        run = Run(load(Source("b.rsub", MODEL.replace("TOL", repr(tol))), o), o)
        c0, t0 = time.process_time(), time.perf_counter()
        ra, rb = run.result("a"), run.result("b")
        c1, t1 = time.process_time(), time.perf_counter()
        r = run.result(name)
        c2, t2 = time.process_time(), time.perf_counter()
        t3 = time.perf_counter()
        S.solid_of(ra.mesh, ra.normals)
        S.solid_of(rb.mesh, rb.normals)
        construct = time.perf_counter() - t3
        sample = (ra.mesh.triangles.shape[0] + rb.mesh.triangles.shape[0],
                  r.mesh.triangles.shape[0], t1 - t0, c1 - c0, t2 - t1, c2 - c1, construct)
        if best is None or sample[4] < best[4]:
            best = sample
    return best


def whole_process(args: list[str], repeat: int) -> tuple[float, float]:
    """Best-of-``repeat`` (wall seconds, CPU seconds of the child and its threads) of
    ``python -m revsub ARGS`` in a fresh process."""
    best_wall = best_cpu = float("inf")
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "revsub", *args], check=True,
                       stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best_wall, best_cpu = min(best_wall, wall), min(best_cpu, cpu)
    return best_wall, best_cpu


def mug_rows(repeat: int) -> None:
    """The mug of examples/composed (a walled cup with a round rim and half a torus, united) to
    STL at its own tolerance and at about 240k triangles, and to STEP: whole processes, as
    `revsub build` runs them (issue 14's budget: 1.5 s to STL, 3 s to STEP)."""
    mug = str(Path(__file__).resolve().parents[1] / "examples" / "composed" / "mug.rsub")
    out = tempfile.mkdtemp(prefix="revsub-bench-")
    print(f"\nthe mug, whole process (best of {repeat}; CPU of all threads in parentheses)")
    for label, extra, name in (("STL, its tolerance (65k triangles)", [], "mug.stl"),
                               ("STL, --tolerance 0.007 (240k triangles)",
                                ["--tolerance", "0.007"], "mug.stl"),
                               ("STEP", [], "mug.step")):
        wall, cpu = whole_process(["build", mug, "--solid", "mug", "-o",
                                   os.path.join(out, name), *extra], repeat)
        print(f"  {label:<42} {wall:6.2f} s ({cpu:.2f})")
    shutil.rmtree(out, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--max", type=int, default=2_200_000, help="largest input triangles")
    ap.add_argument("--mug-repeat", type=int, default=5, help="runs of each mug build")
    args = ap.parse_args()
    print(f"revsub booleans ({platform.python_version()}, {os.cpu_count()} cores, "
          f"best of {args.repeat})")
    print(f"{'op':<6} {'input tris':>11} {'output':>10} {'meshes s':>14} {'boolean s':>14} "
          f"{'construct s':>12} {'us/tri':>7} {'cpu us/tri':>10}")
    for tol in (0.005, 0.002, 0.001, 0.0005, 0.00025, 0.00012):
        m = load(Source("b.rsub", MODEL.replace("TOL", repr(tol))),
                 Options(max_triangles=50_000_000))
        if m.shapes["a"].size[1] + m.shapes["b"].size[1] > args.max:
            break
        for name in ("cut", "both"):
            n_in, n_out, wm, cm, wb, cb, construct = row(tol, name, args.repeat)
            print(f"{name:<6} {n_in:>11,} {n_out:>10,} {wm:>7.2f} ({cm:.2f}) {wb:>7.2f} ({cb:.2f}) "
                  f"{construct:>12.2f} {1e6 * wb / n_in:>7.2f} {1e6 * cb / n_in:>10.2f}")
    mug_rows(args.mug_repeat)


if __name__ == "__main__":
    main()
