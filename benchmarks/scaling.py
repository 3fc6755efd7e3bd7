"""Time and peak memory of a whole ``revsub build`` from 64k to 4M triangles (issue 19).

Not a test: it prints a table. The torus R = 30 / r = 10 (a circle of 8 points, 16 segments) at
levels 4 to 7 — 65,536, 262,144, 1,048,576 and 4,194,304 triangles — written as binary STL:
the whole process (start-up and imports included), best of ``--repeat`` fresh runs, and its
peak resident memory (``ru_maxrss`` of that process alone, from ``os.wait4``), beside the
floor ``python -c "import numpy"`` and the size of the STL. Targets: 4M triangles in ≤ 2.5 s and
≤ 600 MiB.

    PYTHONPATH=. .venv/bin/python benchmarks/scaling.py [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
TORUS = """units mm
profile tube closed { circle center (30, 0) radius 10 points 8 }
solid torus = revolve tube segments 16 levels LEVEL
"""


def run_once(cmd: list[str], env: dict) -> tuple[float, float]:
    """(wall seconds, peak RSS MiB) of one fresh process."""
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise RuntimeError(f"{cmd}: exit {proc.returncode}: {proc.stderr.read().decode()[-300:]}")
    proc.stderr.close()
    return wall, usage.ru_maxrss / 1024.0  # Linux: KiB


def best(cmd, env, repeat) -> tuple[float, float]:
    runs = [run_once(cmd, env) for _ in range(repeat)]
    return min(r[0] for r in runs), min(r[1] for r in runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="fresh runs per row (best of)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # as a user runs it: revsub's modules compiled once
    rows = []
    floor = best([PY, "-c", "import numpy"], env, max(args.repeat, 5))
    with tempfile.TemporaryDirectory() as tmp:
        for level in (4, 5, 6, 7):
            model = Path(tmp) / f"torus{level}.rsub"
            model.write_text(TORUS.replace("LEVEL", str(level)))
            out = Path(tmp) / "torus.stl"
            cmd = [PY, "-m", "revsub", "build", str(model), "-o", str(out)]
            wall, rss = best(cmd, env, args.repeat)
            tris = (out.stat().st_size - 84) // 50
            rows.append({"level": level, "triangles": tris, "seconds": wall, "peak MiB": rss,
                         "STL MiB": out.stat().st_size / 2**20})
            out.unlink()
    if args.json:
        print(json.dumps({"floor": {"seconds": floor[0], "peak MiB": floor[1]}, "rows": rows}))
        return
    print(f"python -c 'import numpy': {floor[0]:.3f} s, {floor[1]:.0f} MiB peak")
    print(f"{'level':>5} {'triangles':>11} {'seconds':>8} {'peak MiB':>9} {'STL MiB':>8}")
    for r in rows:
        print(f"{r['level']:>5} {r['triangles']:>11,} {r['seconds']:>8.3f} {r['peak MiB']:>9.0f} "
              f"{r['STL MiB']:>8.1f}")
    print(f"whole process, best of {args.repeat} fresh runs; targets at 4M: <= 2.5 s, <= 600 MiB")


if __name__ == "__main__":
    main()
