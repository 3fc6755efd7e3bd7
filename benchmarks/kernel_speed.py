"""Speed where users wait: the quad kernel against Blender's OpenSubdiv, in one run.

    python benchmarks/kernel_speed.py [--repeat N] [--levels K]

Rows: revsub `subdivide_quads` of the 32 × 16 torus cage (`revolution_cage` of a 16-gon,
32 segments) to level K = 6 (2,097,152 vertices); revsub `limit_points` on that mesh; Blender's
Subdivision Surface modifier (Catmull–Clark, levels and render levels K) on the same cage, with
its default "use limit surface" (vertices on the limit surface, i.e. the counterpart of both revsub
rows together) and without. The same two revsub rows follow for random tensions in [−1, 5] on the
cage (every input edge then has its own ring mask in `limit_points`).

Columns: vertices of the result, wall-clock seconds (best of N; the CPU seconds of that run in
parentheses for revsub, where other processes share the machine), M vertices per second, and peak
memory: for revsub tracemalloc's peak during one call (numpy reports its arrays to it) and its
ratio to the output arrays; for Blender the growth of the process's peak resident memory.

Blender runs as the `bpy` module in its own virtual environment (it pins its own numpy), as a
subprocess: `benchmarks/peers/bpy_subdivide.py`. Its Python is $REVSUB_BPY_PYTHON or else
.peers/bpy-venv/bin/python under the repository root, made with
``python3.11 -m venv .peers/bpy-venv && .peers/bpy-venv/bin/pip install bpy``. Without it the
Blender rows say so. Not a test: nothing here asserts.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from revsub.kernel import limit_points, revolution_cage, subdivide_quads

ROOT = Path(__file__).resolve().parent.parent
PEER_SCRIPT = ROOT / "benchmarks" / "peers" / "bpy_subdivide.py"


def torus_cage(m: int = 32, n: int = 16, random_tensions: bool = False):
    """The m × n torus cage of eq. (16): a regular n-gon (limit: a circle of radius 1 about
    x = 3) revolved with m segments. Returns (vertices (m·n, 3), quads (m·n, 4), tensions)."""
    beta = 2.0 * np.pi / n
    th = beta * np.arange(n)
    c = beta / np.sin(beta)  # puts the limit of the n-gon on its circle
    profile = np.stack([3.0 + c * np.cos(th), c * np.sin(th)], axis=1)
    V, Q, T = revolution_cage(profile, np.cos(beta), m, kind="closed")
    if random_tensions:
        T = np.random.default_rng(0).uniform(-1.0, 5.0, T.shape)
    return V, Q, T


def bpy_python() -> Path | None:
    env = os.environ.get("REVSUB_BPY_PYTHON")
    path = Path(env) if env else ROOT / ".peers" / "bpy-venv" / "bin" / "python"
    return path if path.exists() else None


def timed(fn, repeat: int):
    """(best wall seconds, CPU seconds of that run, result of the last run)."""
    best, out = (float("inf"), 0.0), None
    for _ in range(repeat):
        out = None  # free the previous result first: runs reuse the same memory
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best[0], best[1], out


def traced_peak(fn) -> int:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def revsub_rows(V, Q, T, levels: int, repeat: int, label: str):
    rows = []
    wall, cpu, mesh = timed(lambda: subdivide_quads(V, Q, T, levels), repeat)
    size = sum(a.nbytes for a in mesh)
    n = mesh[0].shape[0]
    peak = traced_peak(lambda: subdivide_quads(V, Q, T, levels))
    rows.append((f"revsub subdivide_quads, level {levels}{label}", n, wall, cpu, peak, size))
    wall, cpu, res = timed(lambda: limit_points(*mesh), repeat)
    size = sum(a.nbytes for a in res)
    del res
    peak = traced_peak(lambda: limit_points(*mesh))
    rows.append((f"revsub limit_points on that mesh{label}", n, wall, cpu, peak, size))
    return rows


def blender_rows(V, Q, levels: int, repeat: int):
    python = bpy_python()
    if python is None:
        where = os.environ.get("REVSUB_BPY_PYTHON") or ROOT / ".peers" / "bpy-venv" / "bin/python"
        return [], f"Blender rows skipped: no bpy Python at {where} (set REVSUB_BPY_PYTHON)."
    rows, notes = [], []
    with tempfile.TemporaryDirectory() as tmp:
        cage = Path(tmp) / "cage.npz"
        np.savez(cage, vertices=V, quads=Q)
        for mode, label in (("limit", "limit surface on (default)"), ("no-limit", "limit off")):
            cmd = [str(python), str(PEER_SCRIPT), str(cage), str(levels), str(repeat), mode]
            run = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
            lines = [ln for ln in run.stdout.splitlines() if ln.startswith("{")]
            if run.returncode or not lines:
                tail = (run.stderr or run.stdout).strip().splitlines()[-3:]
                notes.append(f"Blender ({label}) failed: " + " | ".join(tail))
                continue
            r = json.loads(lines[-1])
            name = f"Blender {r['blender']} subsurf level {levels}, {label}"
            rows.append((name, r["vertices"], min(r["seconds"]), None, r["peak_rss_growth"], None))
            notes.append(f"Blender used {r['threads']} threads ({label}).")
    return rows, " ".join(notes)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="runs per row; the best counts")
    ap.add_argument("--levels", type=int, default=6)
    args = ap.parse_args()
    V, Q, T = torus_cage()
    rows = revsub_rows(V, Q, T, args.levels, args.repeat, "")
    brows, note = blender_rows(V, Q, args.levels, args.repeat)
    rows += brows
    rows += revsub_rows(*torus_cage(random_tensions=True), args.levels, args.repeat, ", random α")
    print(
        f"32 x 16 torus cage, level {args.levels} — numpy {np.__version__}, Python "
        f"{platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs, "
        f"best of {args.repeat}"
    )
    print()
    print(
        f"| {'case':<58} | {'vertices':>10} | {'seconds (cpu)':>15} | {'M vert/s':>8} "
        f"| {'peak memory':>22} |"
    )
    print(f"|{'-' * 60}|{'-' * 12}|{'-' * 17}|{'-' * 10}|{'-' * 24}|")
    for name, n, wall, cpu, peak, size in rows:
        secs = f"{wall:.3f}" + (f" ({cpu:.3f})" if cpu is not None else "")
        mem = f"{peak / 2**20:,.0f} MiB"
        if size:
            mem += f" = {peak / size:.2f} x out"
        else:
            mem += " (RSS growth)"
        print(f"| {name:<58} | {n:>10,} | {secs:>15} | {n / wall / 1e6:>8.1f} | {mem:>22} |")
    if note:
        print()
        print(note)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
