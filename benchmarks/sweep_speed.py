"""`revsub sweep` speed (run by `make bench`): 200 variants of the vase example to STL with
``--jobs 1``, ``--jobs 2`` and a local two-worker Dask cluster.

Not a test: nothing here asserts; it prints a table. Each engine runs the whole command in a
fresh process (start-up, planning and the manifest included), best of ``--repeat`` runs. The
per-variant overhead is the wall time per variant times the workers, less the mean build time
the manifest rows record (the load, build and write of one variant inside its worker): what
the engine costs beyond the builds themselves. The issue's targets: ``--jobs 2`` at least
1.7 times ``--jobs 1``, overhead at most 20 ms a variant, Dask within 1.3 times the pool.

    python benchmarks/sweep_speed.py [--variants 200] [--repeat 2]
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VASE = ROOT / "examples" / "vase.rsub"


def sweep(folder: Path, n: int, engine: list[str]) -> tuple[float, list[float]]:
    """(wall seconds of the whole command, the build seconds of each variant)."""
    out = folder / "out"
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    # r from 15 by 0.05: n distinct variants of the vase (55k triangles each)
    end = 15 + 0.05 * (n - 1)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "revsub", "sweep", str(VASE), "-o",
                    str(out / "vase-{index:04d}.stl"), "-D", f"r=15:0.05:{end:.2f}", *engine],
                   check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    with open(out / "vase.manifest.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == n and all(r["status"] == "ok" for r in rows)
    return wall, [float(r["seconds"]) for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    n = args.variants
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        engines = [("--jobs 1", ["--jobs", "1"], 1), ("--jobs 2", ["--jobs", "2"], 2)]
        cluster = None
        try:
            from distributed import LocalCluster

            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None)
            engines.append(("Dask, 2 local workers",
                            ["--scheduler", cluster.scheduler_address], 2))
        except ImportError:
            print("(Dask is not installed: pip install 'revsub[distributed]')")
        try:
            for label, flags, workers in engines:
                runs = [sweep(folder, n, flags) for _ in range(args.repeat)]
                wall, builds = min(runs, key=lambda r: r[0])
                build = statistics.mean(builds)
                overhead = wall * workers / n - build
                results.append((label, wall, n / wall, build, overhead))
        finally:
            if cluster is not None:
                cluster.close()
    base = results[0][1]
    pool = results[1][1] if len(results) > 1 else base
    print(f"revsub sweep: {n} variants of examples/vase.rsub to STL "
          f"(best of {args.repeat}; {os.cpu_count()} cores)")
    print(f"{'engine':<24}{'seconds':>9}{'variants/s':>12}{'vs --jobs 1':>13}"
          f"{'build ms':>10}{'overhead ms':>13}{'vs pool':>9}")
    for label, wall, rate, build, overhead in results:
        print(f"{label:<24}{wall:>9.2f}{rate:>12.1f}{base / wall:>12.2f}x"
              f"{build * 1000:>10.1f}{overhead * 1000:>13.1f}{wall / pool:>8.2f}x")
    print("overhead: wall time per variant x workers, less the mean build time inside a "
          "worker; vs pool: time / the --jobs 2 time (the issue asks <= 1.3x for Dask)")


if __name__ == "__main__":
    main()
