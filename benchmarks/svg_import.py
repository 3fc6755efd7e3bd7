"""SVG import benchmark (issue 13: an SVG of 200 segments imports in ≤ 0.2 s). Not a test: it
prints a table.

Each file is one closed profile, as a drawing program writes it: a flat base, then a side of N
segments in groups of five: three smooth cubics (S), a quadratic, a line and a circular arc,
and a line back to the axis. Seconds are wall time of `read_svg_items` (reading, parsing,
transforms and placing and measuring the through points at the default tolerance), best of
several runs, and the best CPU seconds (the machine may be shared), in this process (imports
already paid).

    PYTHONPATH=. .venv/bin/python benchmarks/svg_import.py
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

from revsub.svgimport import SvgArc, SvgThrough, read_svg_items

ROOT = Path(__file__).resolve().parents[1]


def profile_svg(segments: int) -> str:
    """A closed profile of about ``segments`` segments (a base, a side, a top back to the axis)."""
    d = ["M 0,0 H 30"]
    y, x = 0.0, 30.0
    drawn = 1
    k = 0
    while drawn < segments - 2:
        step = 4.0
        sway = 3.0 if k % 2 else -3.0
        d.append(f"C {x + sway:.3f},{y - 1.5:.3f} {x + sway:.3f},{y - 2.5:.3f} "
                 f"{x:.3f},{y - step:.3f}")
        y -= step
        d.append(f"S {x - sway:.3f},{y - 2.5:.3f} {x:.3f},{y - step:.3f}")
        y -= step
        d.append(f"S {x + sway:.3f},{y - 2.5:.3f} {x - 1:.3f},{y - step:.3f}")
        y -= step
        x -= 1
        d.append(f"Q {x + 2:.3f},{y - 2:.3f} {x:.3f},{y - step:.3f}")
        y -= step
        d.append(f"L {x + 1:.3f},{y - 1:.3f}")
        x += 1
        y -= 1
        d.append(f"A 2,2 0 0 0 {x + 2:.3f},{y - 2:.3f}")
        x += 2
        y -= 2
        drawn += 6
        k += 1
    d.append("H 0 Z")
    return ('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" '
            f'viewBox="0 0 100 100"><g transform="translate(0, 0)"><path id="side" '
            f'd="{" ".join(d)}"/></g></svg>')


def count_segments(svg: str) -> int:
    d = svg.split(' d="')[1].split('"')[0]
    return sum(ch.isalpha() and ch not in "MZe" for ch in d)


def main() -> int:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (50, 200, 1000):
            text = profile_svg(n)
            path = Path(tmp) / f"p{n}.svg"
            path.write_text(text, encoding="utf-8")
            read_svg_items(str(path))  # warm
            times, cpu = [], []
            for _ in range(7):
                t0, c0 = time.perf_counter(), time.process_time()
                r = read_svg_items(str(path))
                times.append(time.perf_counter() - t0)
                cpu.append(time.process_time() - c0)
            through = sum(len(i.points) for i in r.items if isinstance(i, SvgThrough))
            arcs = sum(isinstance(i, SvgArc) for i in r.items)
            rows.append((count_segments(text), len(r.items), arcs, through, r.tolerance,
                         r.deviation, min(times), statistics.median(times), min(cpu)))
    print("SVG import (read_svg_items, default tolerance 1e-3 of the size)")
    print(f"{'segments':>9} {'items':>6} {'arcs':>5} {'through':>8} {'tolerance':>10} "
          f"{'deviation':>10} {'best s':>8} {'median s':>9} {'cpu s':>7}")
    for seg, items, arcs, through, tol, dev, best, med, c in rows:
        print(f"{seg:>9} {items:>6} {arcs:>5} {through:>8} {tol:>10.4g} {dev:>10.4g} "
              f"{best:>8.3f} {med:>9.3f} {c:>7.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
