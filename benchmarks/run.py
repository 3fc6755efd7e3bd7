"""Kernel benchmarks: prints a table (run by `make bench`). Not a test: nothing here asserts.

Times are wall-clock seconds, best and median of several runs (first-touch page faults of fresh
memory make single runs noisy on these virtual machines). Peak memory is measured with
tracemalloc, which numpy reports its array allocations to.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
import tracemalloc

import numpy as np

from revsub.kernel import RevolvedMesh, limit_points, revolve, subdivide_quads


def torus_cage(m: int = 32, n: int = 16, seed: int = 0):
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    u, v = 2 * np.pi * i / m, 2 * np.pi * j / n
    verts = np.stack([np.cos(u) * (3 + np.cos(v)), np.sin(u) * (3 + np.cos(v)), np.sin(v)], -1)
    idx = lambda a, b: (a % m) * n + (b % n)  # noqa: E731
    a, b = i.ravel(), j.ravel()
    quads = np.stack([idx(a, b), idx(a + 1, b), idx(a + 1, b + 1), idx(a, b + 1)], axis=1)
    tens = np.random.default_rng(seed).uniform(-1.0, 5.0, (quads.shape[0], 2))
    return verts.reshape(-1, 3), quads.astype(np.int64), tens


def timed(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), out


def peak_memory(fn) -> int:
    tracemalloc.start()
    tracemalloc.reset_peak()
    out = fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak, out


def nbytes(*arrays) -> int:
    return sum(a.nbytes for a in arrays)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=9)
    args = ap.parse_args()
    rows = []
    V, Q, T = torus_cage()
    for level in (4, 5, 6):
        best, med, out = timed(lambda lv=level: subdivide_quads(V, Q, T, lv), args.repeat)
        n = out[0].shape[0]
        rows.append((f"subdivide_quads 32x16 torus, random tensions, level {level}", n, best, med))
    mesh6 = subdivide_quads(V, Q, T, 6)
    best, med, _ = timed(lambda m=mesh6: limit_points(*m), max(1, args.repeat // 2))
    rows.append(("limit_points on that level-6 mesh", mesh6[0].shape[0], best, med))
    del mesh6
    # Separable revolution path: the vase-like profile of the contract, 12 segments.
    prof = np.array(
        [
            (0, 0),
            (16, 0),
            (16, 0),
            (16, 0),
            (26, 15),
            (12, 35),
            (20, 50),
            (20, 50),
            (20, 50),
            (0, 50),
        ],
        float,
    )
    tens = np.array([1, 1, 1, 4, 1, 1, 1, 1, 1], float)
    for level in (6, 7, 8):
        best, med, out = timed(lambda lv=level: revolve(prof, tens, 12, lv), args.repeat)
        n = out.vertices.shape[0]
        rows.append((f"revolve: vertex positions, 12 segments, level {level}", n, best, med))
        best, med, _ = timed(lambda m=out: RevolvedMesh.normals.func(m), args.repeat)
        rows.append(("  its limit normals (on demand)", n, best, med))
        best, med, _ = timed(
            lambda m=out: (RevolvedMesh.quads.func(m), RevolvedMesh.pole_fans.func(m)), args.repeat
        )
        rows.append(("  its faces: quads + pole fans, int64 (on demand)", n, best, med))
    py = platform.python_version()
    print(f"revsub kernel benchmarks — numpy {np.__version__}, Python {py}, {platform.machine()}")
    print()
    head = f"| {'case':<62} | {'vertices':>10} | {'best s':>8} | {'median s':>8} |"
    print(head + f" {'M vert/s (best)':>15} |")
    print(f"|{'-' * 64}|{'-' * 12}|{'-' * 10}|{'-' * 10}|{'-' * 17}|")
    for name, n, best, med in rows:
        print(f"| {name:<62} | {n:>10,} | {best:>8.3f} | {med:>8.3f} | {n / best / 1e6:>15.1f} |")
    print()
    peak, out = peak_memory(lambda: subdivide_quads(V, Q, T, 7))
    size = nbytes(*out)
    print(
        f"Peak memory of subdivide_quads to level 7 ({out[0].shape[0]:,} vertices): "
        f"{peak / 2**20:,.0f} MiB = {peak / size:.2f} x its output arrays ({size / 2**20:,.0f} MiB)"
    )


if __name__ == "__main__":
    main()
