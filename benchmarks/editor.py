"""Speed where an editor waits: `revsub lsp`'s analysis, hover and completion, and `revsub fmt`.

    python benchmarks/editor.py [--repeat N]

Rows: every example; a model of 1,000 control points (one profile, a sine-wave wall); the
100,000-line paste of tests/test_lsp.py (duplicate params: 100 diagnostics shown). Columns: the
analysis behind the diagnostics of one change (`revsub.lsp.analyse`: parse, the language's
passes, the model's checks and budgets; what the server runs 50 ms after the last keystroke),
a hover on the last solid (`hover_text`, the analysis made), a completion after `revolve P `
(`completions`, lark's parser on the statement before the cursor), and `format_source`. Wall
seconds, best of N (the machine is shared: the best is the least disturbed). The issue's targets:
diagnostics within 100 ms for the examples and 500 ms for 1,000 points, hover and completion
within 50 ms. Not a test: nothing here asserts.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from revsub.fmt import format_source
from revsub.lang.source import Source
from revsub.lsp import analyse, completions, hover_text

ROOT = Path(__file__).resolve().parents[1]


def thousand_points() -> str:
    pts = "\n".join(f"    ({20 + 2 * math.sin(i / 15):.6g}, {0.1 * i:.6g})" for i in range(1, 999))
    return ("units mm\nprofile wall {\n    (0, 0)\n" + pts + "\n    (0, 99.9)\n}\n"
            "solid s = revolve wall segments 16 levels 2\n")


def best(f, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    cases = [(p.name, p.read_text()) for p in sorted((ROOT / "examples").glob("*.rsub"))]
    cases.append(("1,000 points", thousand_points()))
    cases.append(("100,000-line paste", "param x = 1\n" * 100_000))
    analyse("param x = 1\n")  # imports
    completions(analyse(cases[0][1]), "solid s = revolve ", 1, 19)  # lark's parser, once
    print(f"{'model':<20} {'lines':>7} {'diagnostics':>12} {'hover':>9} {'completion':>11} "
          f"{'fmt':>9}")
    for name, text in cases:
        print(row(name, text, 1 if len(text) > 200_000 else args.repeat, args.repeat))


def row(name: str, text: str, repeat: int, quick_repeat: int) -> str:
    t_an = best(lambda: analyse(text), repeat)
    an = analyse(text)
    lines = text.split("\n")
    where = next((i for i in range(len(lines) - 1, -1, -1)
                  if lines[i].startswith(("solid ", "surface "))), None)
    hover_s = comp_s = "-"
    if where is not None and an.model is not None:
        col = lines[where].index(" ") + 2
        t_hover = best(lambda: hover_text(an, where + 1, col), quick_repeat)
        typed_line = f"solid t = revolve {lines[where].split()[4]} "
        typed = text + "\n" + typed_line
        t_comp = best(lambda: completions(an, typed, len(lines) + 1, len(typed_line) + 1),
                      quick_repeat)
        hover_s, comp_s = f"{t_hover * 1e3:7.2f}ms", f"{t_comp * 1e3:8.2f}ms"
    try:
        fmt_s = f"{best(lambda: format_source(Source(name, text)), repeat) * 1e3:7.1f}ms"
    except Exception:
        fmt_s = "error"
    return (f"{name:<20} {len(lines):>7} {t_an * 1e3:10.1f}ms {hover_s:>9} {comp_s:>11} "
            f"{fmt_s:>9}")

if __name__ == "__main__":
    main()
