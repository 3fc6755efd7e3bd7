"""`revsub.model._first_crossing` (the self-crossing check of control polygons and limit
curves, vectorised over 1-D columns for issue 18) against its previous form, kept here as the
reference: the same pair, or None, on random, folded, touching, collinear and big polygons."""

import numpy as np
import pytest

from revsub.model import _first_crossing


def _ref_orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def reference(p: np.ndarray, closed: bool, max_pairs: int = 20_000_000):
    """The first pair (i, j), i < j, of segments of the polygon ``p`` (n, 2) that meet although
    they are not neighbours, or neighbours that fold back onto each other; None if it is simple.

    Sweep along the longer extent: only segments whose intervals overlap there are tested,
    in vectorised blocks.
    """
    n = p.shape[0]
    m = n if closed else n - 1
    if m < 2:
        return None
    a, b = p[:m], p[(np.arange(m) + 1) % n]
    # neighbours fold back: collinear and pointing against each other
    j = np.arange(m - 1) if not closed else np.arange(m)
    k = (j + 1) % m
    u, v = b[j] - a[j], b[k] - a[k]
    cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    dot = (u * v).sum(axis=1)
    fold = np.flatnonzero((cross == 0) & (dot < 0))
    if fold.size and m > 2:
        i = int(fold[0])
        return (i, int(k[fold[0]]))
    if m < 3:
        return None
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    axis = int(np.argmax(hi.max(axis=0) - lo.min(axis=0)))
    order = np.argsort(lo[:, axis], kind="stable")
    slo, shi = lo[order, axis], hi[order, axis]
    # for each segment (in sweep order), the later ones that start before it ends
    stop = np.searchsorted(slo, shi, side="right")
    counts = stop - np.arange(m) - 1
    total = int(counts.sum())
    if total > max_pairs:
        raise ValueError("the control polygon is too entangled to check for self-crossing")
    first = None
    starts = np.arange(m)
    # blocks of about 2M candidate pairs each, cut by their running count (one segment
    # overlapping all the others, such as an axis profile's closing segment along the
    # axis, would otherwise shrink every block to a few segments: 5,000 blocks for 100,000)
    running = np.cumsum(np.maximum(counts, 0))
    cuts = np.searchsorted(running, np.arange(2_000_000, total, 2_000_000), side="right")
    edges = np.unique(np.concatenate([[0], cuts, [m]]))
    for s, e in zip(edges[:-1].tolist(), edges[1:].tolist(), strict=True):
        c = np.maximum(counts[s:e], 0)
        if not c.sum():
            continue
        ii = np.repeat(starts[s:e], c)
        offs = np.arange(c.sum()) - np.repeat(np.cumsum(c) - c, c)
        jj = ii + 1 + offs
        si, sj = order[ii], order[jj]
        # not neighbours
        gap = np.abs(si - sj)
        ok = (gap != 1) & ~(closed & (gap == m - 1))
        si, sj = si[ok], sj[ok]
        # bounding boxes overlap in the other axis too
        ov = np.all((lo[si] <= hi[sj]) & (lo[sj] <= hi[si]), axis=1)
        si, sj = si[ov], sj[ov]
        if not si.size:
            continue
        A, B, C, D = a[si], b[si], a[sj], b[sj]
        o1 = _ref_orient(*A.T, *B.T, *C.T)
        o2 = _ref_orient(*A.T, *B.T, *D.T)
        o3 = _ref_orient(*C.T, *D.T, *A.T)
        o4 = _ref_orient(*C.T, *D.T, *B.T)
        hit = (o1 * o2 <= 0) & (o3 * o4 <= 0)
        if hit.any():
            pairs = np.stack([np.minimum(si[hit], sj[hit]), np.maximum(si[hit], sj[hit])], 1)
            best = pairs[np.lexsort((pairs[:, 0], pairs[:, 1]))[0]]
            cand = (int(best[0]), int(best[1]))
            first = cand if first is None or cand[::-1] < first[::-1] else first
    return first



def _polygons(rng):
    for n in (2, 3, 4, 5, 7, 12, 40, 300):
        yield rng.normal(size=(n, 2))  # random: crossing most often
        yield np.round(rng.normal(size=(n, 2)) * 2) / 2  # on a grid: touching, collinear
        t = np.sort(rng.uniform(0, 2 * np.pi, n))
        ring = np.column_stack([np.cos(t), np.sin(t)]) * rng.uniform(0.5, 2, (n, 1))
        yield ring + np.array([3.0, 0.0])
        zig = np.column_stack([1 + (np.arange(n) % 7) * 0.25, np.arange(n, dtype=float)])
        yield zig
        bad = zig.copy()
        bad[n // 2] = [0.5, n / 3]  # a spike back across
        yield bad
        fold = zig.copy()
        if n > 3:
            fold[n // 2] = fold[n // 2 - 2]  # folds back onto its neighbour
        yield fold
        yield np.column_stack([np.arange(n, dtype=float), np.zeros(n)])  # collinear


@pytest.mark.parametrize("seed", range(20))
def test_the_same_pair_as_the_reference(seed):
    rng = np.random.default_rng(seed)
    for p in _polygons(rng):
        for closed in (False, True):
            got = _first_crossing(p, closed)
            assert got == reference(p, closed), (p.tolist(), closed)


def test_big_profiles_and_the_block_cuts():
    n = 30_000
    z = np.arange(n, dtype=float)
    p = np.column_stack([1 + (np.arange(n) % 7) * 0.25, z])
    p[0, 0] = p[-1, 0] = 0
    for closed in (False, True):
        assert _first_crossing(p, closed) == reference(p, closed)
        q = p.copy()
        q[n - 5] = [3, 10.5]
        assert _first_crossing(q, closed) == reference(q, closed) is not None
    # many candidate pairs (several blocks of 2M): a dense zig-zag across a long axis
    w = np.column_stack([np.arange(4000) % 2 * 100.0, np.arange(4000) * 1e-3])
    w[2000] = [50, 5]
    assert _first_crossing(w, True) == reference(w, True)
    with pytest.raises(ValueError):
        _first_crossing(w, True, max_pairs=1000)


@pytest.mark.parametrize("levels", [3, 4, 5])
def test_the_limit_check_reading_the_mesh_finds_what_it_computes(levels):
    """When the shape's levels are the check's (at least 4) the build reads the mesh's profile
    samples for the self-crossing check of the limit curve instead of computing them again:
    the same error, word for word, as the check computing its samples; below 4 the samples
    are computed (the mesh's are coarser)."""
    from pathlib import Path

    from revsub.build import Run
    from revsub.lang.source import RsubError, Source
    from revsub.model import load

    text = (Path(__file__).parent / "errors" / "limit_crosses_itself.rsub").read_text()
    text = text.replace("levels 3", f"levels {levels}")
    src = Source("slot.rsub", text)
    model = load(src)
    shape = model.shapes["ring"]
    assert shape.limit_check_reads_mesh == (levels >= 4)
    with pytest.raises(RsubError) as computed:
        model.check_limit("ring")
    with pytest.raises(RsubError) as built:
        Run(load(src)).result("ring")
    assert built.value.render() == computed.value.render()
    assert f"samples at level {max(levels, 4)}" in built.value.render()
