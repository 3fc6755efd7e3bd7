"""Runs of coinciding points: topology that predicts which profile samples weld.

A sharp point is the same control point three times (and a user may repeat a point). Such a run
of equal consecutive points stays a run of equal points through subdivision, because every rule
of the scheme (eq. 13 and the midpoints) averages neighbours with positive weights: a new point is
a copy of the run's point exactly when its whole stencil lies inside the run. This module follows
the runs through the rounds by index arithmetic alone, without positions (OpenSubdiv's split of
topology from evaluation), so the mesh size is known before any geometry is computed and the
welding in `revolve` is decided by the same rule.

A run is (start, length) in index space, length ≥ 2. One round maps a run of length L:

- an interior run [a, a+L−1] (closed polygons and ``interpolate``): vertex i → 2i, edge i → 2i+1,
  so the copies are [2a+1, 2a+2L−3], length 2L−3 (a sharp point's run of 3 stays 3);
- a run holding a fixed end point (``interpolate``): [0, 2L−3], length 2L−2 (and mirrored);
- ``extend``: edge i → 2i, vertex i+1 → 2i+1: [2a, 2a+2L−4], length 2L−3.

Limit points use the 3-point stencil (i−1, i, i+1): the copies among them are the run without
its two outer points, except that a fixed end point is its own limit.
"""

from __future__ import annotations

import numpy as np


def polygon_runs(points: np.ndarray, *, closed: bool) -> list[tuple[int, int]]:
    """Maximal runs of bitwise-equal consecutive points, [(start, length)], length ≥ 2.

    points (n, d) float64. For a closed polygon a run may wrap past the last index (start + length
    > n); a polygon of one repeated point is one run of length n.
    """
    p = np.asarray(points)
    n = p.shape[0]
    if n < 2:
        return []
    same = np.all(p[1:] == p[:-1], axis=1)  # same[i]: point i+1 equals point i
    if closed:
        same = np.concatenate([same, [bool(np.all(p[0] == p[-1]))]])
        if same.all():
            return [(0, n)]
        # rotate so that index 0 starts a run or a single point (same[-1] False after rotation)
        shift = int(np.flatnonzero(~same)[-1]) + 1
        same = np.roll(same, -shift)
    else:
        shift = 0
    # each stretch same[i:j] of True is the run of points i .. j (length j − i + 1)
    edge = np.diff(np.concatenate([[0], same.view(np.int8), [0]]))
    first, past = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1)
    starts = (first + shift) % n if closed else first
    return list(zip(starts.tolist(), (past - first + 1).tolist(), strict=True))


def refine_runs(runs, n: int, levels: int, *, closed: bool, ends: str = "interpolate"):
    """Follow runs through ``levels`` rounds of a polygon of n points.

    Returns (runs at the finest level, n at the finest level). ``ends`` only matters for open
    polygons.
    """
    runs = list(runs)
    for _ in range(levels):
        out = []
        if closed:
            for a, L in runs:
                if L >= n:  # everything equal
                    out.append((0, 2 * n))
                elif 2 * L - 3 >= 2:
                    out.append(((2 * a + 1) % (2 * n), 2 * L - 3))
            n = 2 * n
        elif ends == "extend":
            for a, L in runs:
                if 2 * L - 3 >= 2:
                    out.append((2 * a, 2 * L - 3))
            n = 2 * n - 3
        else:
            for a, L in runs:
                at_start, at_end = a == 0, a + L == n
                if at_start and at_end:
                    out.append((0, 2 * n - 1))
                elif at_start:
                    out.append((0, 2 * L - 2))
                elif at_end:
                    out.append((2 * (n - 1) - (2 * L - 2) + 1, 2 * L - 2))
                elif 2 * L - 3 >= 2:
                    out.append((2 * a + 1, 2 * L - 3))
            n = 2 * n - 1
        runs = out
    return runs, n


def limit_runs(runs, n: int, *, closed: bool, ends: str = "interpolate"):
    """The runs among the limit points of a polygon's vertices (stencil i−1, i, i+1)."""
    out = []
    for a, L in runs:
        if closed and L >= n:
            out.append((0, n))
            continue
        lo, hi = a + 1, a + L - 2  # inclusive
        if not closed and ends == "interpolate":
            if a == 0:
                lo = 0
            if a + L == n:
                hi = n - 1
        if hi - lo + 1 >= 2:
            out.append((lo % n if closed else lo, hi - lo + 1))
    return out
