"""Match two point sets that agree to rounding (no scipy: a quantised-grid search)."""

import itertools

import numpy as np


def nearest(a: np.ndarray, b: np.ndarray, cell: float):
    """For each point of a (N, 3) the nearest point of b (M, 3) within one grid cell.

    cell must exceed the largest expected mismatch and stay below half the smallest spacing of b.
    Returns (index (N,) int64 into b, distance (N,) float64; inf where nothing is near).
    """
    lo = np.minimum(a.min(axis=0), b.min(axis=0)) - 2 * cell
    qa = np.floor((a - lo) / cell).astype(np.int64)
    qb = np.floor((b - lo) / cell).astype(np.int64)
    span = int(max(qa.max(), qb.max())) + 3
    key = lambda q: (q[:, 0] * span + q[:, 1]) * span + q[:, 2]  # noqa: E731
    kb = key(qb)
    order = np.argsort(kb)
    kb_sorted = kb[order]
    best = np.full(a.shape[0], np.inf)
    idx = np.full(a.shape[0], -1, dtype=np.int64)
    for off in itertools.product((-1, 0, 1), repeat=3):
        k = key(qa + np.array(off))
        pos = np.searchsorted(kb_sorted, k)
        pos = np.minimum(pos, kb_sorted.shape[0] - 1)
        hit = kb_sorted[pos] == k
        # a cell may hold several points of b: scan the run
        while np.any(hit):
            cand = order[pos[hit]]
            d = np.linalg.norm(a[hit] - b[cand], axis=1)
            sel = np.flatnonzero(hit)
            better = d < best[sel]
            best[sel[better]] = d[better]
            idx[sel[better]] = cand[better]
            pos = pos + 1
            pos_ok = pos < kb_sorted.shape[0]
            hit = hit & pos_ok
            hit[hit] = kb_sorted[pos[hit]] == k[hit]
    return idx, best
