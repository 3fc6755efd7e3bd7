"""Whole-program benchmarks: the command line and the build pipeline (run by `make bench`).

Not a test: nothing here asserts; it prints tables. Every figure is measured in fresh processes
(best and median of several), because start-up, imports and first-touch page faults are part of
what a user waits for.

- Start-up: ``revsub --help``, ``revsub check`` of the vase and a 100k-triangle STL build, each
  against ``python -c "import numpy"``.
- A 1M-triangle watertight STL of the torus: seconds per stage, peak memory, and the whole
  ``revsub build`` process against its floor (a process that imports numpy and writes the same
  bytes, fsync and rename as revsub's atomic write does) and against build123d's tessellation
  of its exact ``Torus`` at tolerance 1e-4, in the same run.

The package's modules are byte-compiled first (as an installed package's are), and the child
processes run without PYTHONDONTWRITEBYTECODE, so that no figure includes compiling them.
- The STEP file of the vase example.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable

HUNDRED_K = """
profile tube closed { circle center (30, 0) radius 10 points 8 }
solid torus = revolve tube segments 24 levels 4
"""
MILLION = """
profile tube closed { circle center (30, 0) radius 10 points 8 }
solid torus = revolve tube segments 16 levels 6
"""

STAGES = r"""
import json, resource, sys, time
T = time.perf_counter
t0 = T()
from revsub.lang.source import Source
from revsub.model import load
from revsub.solid import TriMesh, check_result, float32_collapse, to_manifold
from revsub.export import write_result
t1 = T(); model = load(Source.from_file(sys.argv[1])); shape = model.shapes["torus"]
t2 = T(); rm = shape.mesh()
t3 = T(); tri = TriMesh.from_revolved(rm); tri.triangles
t4 = T(); check_result(tri, solid=True, genus=1, size=shape.size)
t5 = T(); float32_collapse(tri)
t6 = T(); to_manifold(tri, genus=1)
t7 = T(); write_result(sys.argv[2], shape, rm, "stl")
t8 = T()
print(json.dumps({"imports": t1 - t0, "parse + checks": t2 - t1, "kernel": t3 - t2,
                  "mesh": t4 - t3, "revsub checks": t5 - t4, "float32 check": t6 - t5,
                  "manifold3d": t7 - t6, "write": t8 - t7, "triangles": int(tri.triangles.shape[0]),
                  "peak MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""

#: the floor of a whole `revsub build -o torus.stl`: start Python, import numpy, write the
#: same bytes (one array) to a temporary file, fsync it, rename it over the target, fsync the
#: folder — revsub's atomic write without anything revsub computes
FLOOR = r"""
import os, sys
import numpy as np
data = np.fromfile(sys.argv[1], dtype=np.uint8)
tmp = sys.argv[2] + ".part"
with open(tmp, "wb") as fh:
    fh.write(data)
    fh.flush()
    os.fsync(fh.fileno())
os.replace(tmp, sys.argv[2])
fd = os.open(os.path.dirname(os.path.abspath(sys.argv[2])), os.O_RDONLY)
os.fsync(fd)
os.close(fd)
"""

BUILD123D = r"""
import json, time
t0 = time.perf_counter()
from build123d import Torus
t1 = time.perf_counter()
torus = Torus(30, 10)
verts, tris = torus.tessellate(1e-4)
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "tessellate": t2 - t1, "triangles": len(tris)}))
"""


#: the child processes' environment: bytecode written and read, as for an installed package
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def wall(cmd, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       env=ENV)
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


def json_runs(code, args, repeat):
    runs = []
    for _ in range(repeat):
        out = subprocess.run([PY, "-c", code, *args], check=True, capture_output=True, text=True,
                             env=ENV)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--no-build123d", action="store_true", help="skip the build123d comparison")
    args = ap.parse_args()
    r = args.repeat
    subprocess.run([PY, "-m", "compileall", "-q", str(ROOT / "revsub")], check=True,
                   stdout=subprocess.DEVNULL, env=ENV)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "100k.rsub").write_text(HUNDRED_K)
        (tmp / "1m.rsub").write_text(MILLION)
        revsub = [PY, "-m", "revsub"]
        numpy = wall([PY, "-c", "import numpy"], r)
        rows = [
            ('python -c "import numpy"', numpy),
            ("revsub --help", wall([*revsub, "--help"], r)),
            ("revsub check examples/vase.rsub", wall([*revsub, "check", str(ROOT / "examples" /
                                                                           "vase.rsub")], r)),
            ("revsub build, 98,304-triangle STL", wall([*revsub, "build", str(tmp / "100k.rsub"),
                                                       "-o", str(tmp / "100k.stl")], r)),
        ]
        print("Start-up (fresh processes; ratio of the medians to numpy's import)")
        print()
        print(f"| {'command':<36} | {'best s':>7} | {'median s':>8} | {'x numpy':>7} |")
        print(f"|{'-' * 38}|{'-' * 9}|{'-' * 10}|{'-' * 9}|")
        for name, (best, med) in rows:
            print(f"| {name:<36} | {best:7.3f} | {med:8.3f} | {med / numpy[1]:7.2f} |")
        print()

        stages = json_runs(STAGES, [str(tmp / "1m.rsub"), str(tmp / "1m.stl")], max(3, r // 2))
        tris = stages[0]["triangles"]
        print(f"1M-triangle torus STL ({tris:,} triangles), seconds per stage in a fresh process")
        print()
        keys = [k for k in stages[0] if k not in ("triangles", "peak MiB")]
        print(f"| {'stage':<16} | {'best s':>7} | {'median s':>8} |")
        print(f"|{'-' * 18}|{'-' * 9}|{'-' * 10}|")
        for k in keys:
            xs = [s[k] for s in stages]
            print(f"| {k:<16} | {min(xs):7.3f} | {statistics.median(xs):8.3f} |")
        peak = statistics.median(s["peak MiB"] for s in stages)
        print(f"| {'peak memory':<16} | {peak:6.0f}M |          |")
        print()
        build = wall([*revsub, "build", str(tmp / "1m.rsub"), "-o", str(tmp / "1m.stl")], r)
        floor = wall([PY, "-c", FLOOR, str(tmp / "1m.stl"), str(tmp / "floor.stl")], r)
        rate = tris / build[1]
        print(f"whole `revsub build -o torus.stl` process: best {build[0]:.3f} s, median "
              f"{build[1]:.3f} s = {rate / 1e6:.2f} M triangles/s (revsub's own checks; the "
              "Manifold is built by `check` and the tests)")
        print(f"its floor (python, import numpy, write the same {(tmp / '1m.stl').stat().st_size:,}"
              f" bytes atomically): best {floor[0]:.3f} s, median {floor[1]:.3f} s")
        if not args.no_build123d:
            b = json_runs(BUILD123D, [], 3)
            tess = statistics.median(x["tessellate"] for x in b)
            b_rate = b[0]["triangles"] / tess
            print(f"build123d Torus(30, 10).tessellate(1e-4): {b[0]['triangles']:,} triangles in "
                  f"{tess:.2f} s (import {statistics.median(x['import'] for x in b):.2f} s) = "
                  f"{b_rate / 1e3:.1f} k triangles/s")
            print(f"revsub / build123d: {rate / b_rate:.1f}x triangles per second "
                  "(bar 10x, goal 30x)")
        print()
        step = tmp / "vase.step"
        code = ("import sys, time\nfrom revsub.lang.source import Source\n"
                "from revsub.model import load\nfrom revsub.export.step import write_step\n"
                f"m = load(Source.from_file({str(ROOT / 'examples' / 'vase.rsub')!r}))\n"
                "t = time.perf_counter()\n"
                f"write_step({str(step)!r}, m.shapes['vase'], units=m.units)\n"
                "t1 = time.perf_counter()\n"
                f"write_step({str(step)!r}, m.shapes['vase'], units=m.units)\n"
                "print(t1 - t, time.perf_counter() - t1)\n")
        try:
            runs = [subprocess.run([PY, "-c", code], check=True, capture_output=True,
                                   text=True).stdout.split()[-2:] for _ in range(3)]
            first = [float(a) for a, _ in runs]
            again = [float(b) for _, b in runs]
            print(f"STEP of examples/vase.rsub: first write in a process {min(first):.3f} s best, "
                  f"{statistics.median(first):.3f} s median (importing OCP included); a second "
                  f"write {statistics.median(again):.3f} s")
        except subprocess.CalledProcessError as exc:
            print(f"STEP of examples/vase.rsub: not measured ({exc.stderr.strip()[-200:]})")


if __name__ == "__main__":
    main()
