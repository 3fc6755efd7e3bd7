"""Walls on profiles of many sharp corners: whole-process seconds of ``revsub check`` and
``revsub build -o x.stl`` (the revolve option ``shell``, contract 7.2).

    python benchmarks/shell_speed.py [--repo PATH] [--sizes 300,3000,30000] [--repeat N]
                                     [--timeout S]

The profile is a zigzag of N sharp points, (20 + 2·(i mod 2), 2i) for i < N, alternately
turning left (the wall inside the turn: its two offset sides are cut where they meet) and
right (outside: an arc round the corner), with ``shell 0.3 levels 1 segments 3``: a valid wall
whose work is the offset of the profile, not the mesh. ``check`` also computes the wall's limit
volume from two finer offsets (levels 3 and 4 for these sizes), so it offsets three profiles.

Each figure is a fresh process (``python -m revsub``, with the revsub of ``--repo`` first on
PYTHONPATH; default: this checkout), the best of N wall-clock runs, the others in parentheses;
a run over ``--timeout`` seconds is killed and reported as such. ``--repo /work/main`` (or any
other checkout) measures another version on the same files. Not a test: nothing here asserts.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def zigzag(n: int) -> str:
    """The model text: a zigzag profile of n sharp points and its wall."""
    pts = " ".join(f"({20 + (i % 2) * 2},{2 * i}) sharp" for i in range(n))
    return f"profile p {{ {pts} }}\nsolid s = revolve p shell 0.3 levels 1 segments 3\n"


def timed(cmd: list[str], cwd: Path, env: dict, timeout: float) -> tuple[float | None, str]:
    """Wall-clock seconds of one run (None if it timed out) and its last line of output."""
    t0 = time.perf_counter()
    try:
        out = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                             timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, f"killed after {timeout:g} s"
    dt = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr}")
    lines = (out.stdout or out.stderr).strip().splitlines()
    return dt, lines[-1] if lines else ""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repo", type=Path, default=ROOT, help="the checkout to run")
    ap.add_argument("--sizes", default="300,3000,30000")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--commands", default="check,build")
    args = ap.parse_args()
    env = dict(os.environ, PYTHONPATH=str(args.repo.resolve()))
    sizes = [int(s) for s in args.sizes.split(",")]
    commands = args.commands.split(",")
    print(f"revsub of {args.repo.resolve()}; best of {args.repeat}; {os.cpu_count()} cores "
          "(shared: other processes may run)")
    print("| sharp points | command | best s | all runs s |")
    print("|---:|---|---:|---|")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for n in sizes:
            model = tmp / f"zigzag{n}.rsub"
            model.write_text(zigzag(n))
            for what in commands:
                cmd = [sys.executable, "-m", "revsub", what, model.name]
                if what == "build":
                    cmd += ["-o", "x.stl"]
                runs = []
                for _ in range(args.repeat):
                    dt, _last = timed(cmd, tmp, env, args.timeout)
                    runs.append(dt)
                    if dt is None:
                        break  # a second run over the timeout tells nothing more
                done = [r for r in runs if r is not None]
                best = f"{min(done):.2f}" if done else f"> {args.timeout:g}"
                shown = ", ".join("timeout" if r is None else f"{r:.2f}" for r in runs)
                label = "build -o x.stl" if what == "build" else what
                print(f"| {n:,} | {label} | {best} | {shown} |", flush=True)


if __name__ == "__main__":
    main()
