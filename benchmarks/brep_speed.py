"""Speed of the smooth B-rep (`revsub.export.brep.occ_shape`) and of its STEP file, in one run.

    python benchmarks/brep_speed.py [--repeat N] [--points 10,100,1000,10000] [--no-part]

Rows: the examples vase, goblet, bottle and pawn, then generated profiles of N control points
(a wavy wall from the axis to the axis, mixed tensions 2 and 0.5: the ``fit`` method, and the
same with every tension 1: the exact ``bspline`` method), so that the cost per point shows.

Columns: control points of the profile; seconds (best of N, wall clock, OCP imported and the
model loaded beforehand) of the fit (the numpy half: runs, B-spline fits, the volume cuts, the
deviation measured against the exact level-9 limit points, and the OCC curves of the edges),
of the OCC build (wire, face, revolve), of OCC's check (BRepCheck_Analyzer) and of the STEP
write (`write_occ_step`, the translator and the file); the B-rep's whole seconds (fit + OCC +
check) and its CPU seconds (of this process: what other processes on a busy machine do not
inflate); faces; the measured deviation relative
to the size; the bound on OCC's default volume integration error (relative). Then the seconds
of a build123d `RevsubPart` per variant (a new param value each time: nothing cached), if
build123d is installed. Not a test: nothing here asserts.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ("vase", "goblet", "bottle", "pawn")


def wavy(n: int, tension: str) -> str:
    """An axis profile of n control points: (0, 0), a wavy wall of n − 2 points, (0, h)."""
    lines = ["units mm", "profile wall {", "    (0, 0)"]
    h = 200.0
    for i in range(n - 2):
        z = h * (i + 0.5) / (n - 2)
        x = 30.0 + 6.0 * math.sin(2.0 * math.pi * 7.0 * z / h) + 4.0 * math.sin(z / 17.0)
        t = "" if tension == "1" else f" tension {2 if i % 2 else 0.5}"
        lines.append(f"    ({x:.6f}, {z:.6f}){t}")
    lines += [f"    (0, {h})", "}", "solid wall = revolve wall", ""]
    return "\n".join(lines)


def best(fn, repeat: int):
    """(best seconds, last result) of fn() over repeat runs."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def row(label, shape, units, repeat, folder):
    from revsub.export.brep import occ_shape
    from revsub.export.step import write_occ_step

    runs = []
    for _ in range(repeat):
        timings = {}
        cpu = time.process_time()
        occ, info = occ_shape(shape, timings=timings)
        timings["cpu"] = time.process_time() - cpu
        runs.append(timings)
    fit, build, check, cpu = (min(t[k] for t in runs) for k in ("fit", "build", "check", "cpu"))
    path = str(Path(folder) / "b.step")
    write, _ = best(lambda: write_occ_step(path, occ, units=units, name=shape.name), repeat)
    points = shape.profile.points.shape[0]
    print(f"{label:<14} {points:>7,} {fit:>8.3f} {build:>8.3f} {check:>8.3f} {write:>8.3f} "
          f"{fit + build + check:>8.3f} {cpu:>8.3f} {info['faces']:>6} "
          f"{info['max_deviation'] / info['size']:>9.2e} {info['volume_error']:>9.2e}",
          flush=True)


def part_per_variant(repeat: int) -> None:
    try:
        from revsub.build123d import RevsubPart
    except ImportError:
        print("RevsubPart: build123d is not installed (pip install 'revsub[build123d]')")
        return
    for name, param, base in (("vase", "r", 20.0), ("goblet", "h", 160.0)):
        path = ROOT / "examples" / f"{name}.rsub"
        RevsubPart(path)  # imports and first-call costs out of the way
        times = []
        for i in range(repeat):
            t0 = time.perf_counter()
            RevsubPart(path, params={param: base + 0.5 * (i + 1)})
            times.append(time.perf_counter() - t0)
        print(f"RevsubPart {name} per variant ({param} changed each time): best {min(times):.3f} s,"
              f" median {sorted(times)[len(times) // 2]:.3f} s of {repeat}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--points", default="10,100,1000,10000",
                    help="control points of the generated profiles (comma-separated)")
    ap.add_argument("--no-part", action="store_true", help="skip the RevsubPart rows")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    import OCP.BRepBuilderAPI  # (its import cost is not in the rows)
    import OCP.STEPControl  # noqa: F401 (its import cost is not in the rows)

    from revsub.export.step import check_occ
    from revsub.lang.source import Source
    from revsub.model import load

    check_occ()
    print(f"import OCP: {time.perf_counter() - t0:.2f} s (not in the rows); best of "
          f"{args.repeat}, wall clock; python {sys.version.split()[0]}")
    print(f"{'model':<14} {'points':>7} {'fit s':>8} {'OCC s':>8} {'check s':>8} {'STEP s':>8} "
          f"{'B-rep s':>8} {'CPU s':>8} {'faces':>6} {'dev/size':>9} {'vol err':>9}")
    with tempfile.TemporaryDirectory() as folder:
        for name in EXAMPLES:
            model = load(Source.from_file(str(ROOT / "examples" / f"{name}.rsub")))
            shape = next(s for s in model.shapes.values() if s.kind == "solid")
            row(name, shape, model.units, args.repeat, folder)
        for n in (int(p) for p in args.points.split(",") if p):
            for tension in ("mixed", "1"):
                # (the mesh budget does not bind a B-rep: no mesh is made)
                model = load(Source(f"wavy{n}.rsub", wavy(n, tension)), max_triangles=10**12)
                row(f"wavy t={tension}", model.shapes["wall"], model.units,
                    args.repeat if n <= 1000 else 1, folder)
    if not args.no_part:
        part_per_variant(max(args.repeat, 3))
    return 0


if __name__ == "__main__":
    sys.exit(main())
