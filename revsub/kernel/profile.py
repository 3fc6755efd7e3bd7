"""The limit profile curve on its own: what a smooth (B-rep) export fits.

A surface of revolution is the revolve of its limit profile about the z axis, so a smooth export
needs only the profile direction of `revolve`: the same polygon (`profile_polygon`: the mirrored
half for ``poles="pi"``), the same subdivision and limit projection, and the same welding of runs
of coinciding samples (`sample_layout`, `weld_profile`). The ring direction is an exact circle and
is left to the CAD kernel.

Parameters are uniform: sample i at level K has the parameter i/2^K in units of level-0 segments
of that polygon (for ``ends="extend"`` parameter 0 is the limit point of ``points[1]``). A welded
run keeps the parameter of the sample `revolve` keeps (its middle one, or the end one at an end).
"""

from __future__ import annotations

import numpy as np

from .curve import limit_curve, subdivide_curve
from .revolve import profile_polygon, sample_layout, weld_profile
from .tension import check_levels


def limit_profile(points, tensions, *, kind: str, poles: str, ends: str, levels: int):
    """The limit profile curve sampled at level ``levels``, exactly as `revolve` samples it.

    points (n, 2) float64 (x, z), tensions (n_seg,) float64 initial tensions (or a scalar), kind
    ``"axis" | "closed" | "open"``, poles and ends as for `revolve`. Returns

    - samples (T, 2) float64: limit points, runs of coinciding samples welded, pole x exactly 0
      (equal to ``revolve(..., limit=True).profile``);
    - params (T,) float64: each sample's parameter, index/2^levels before welding;
    - corners: list of int, indices into samples of the sharp corners (C0 points: a run of three
      or more equal control points at that level), the two ends of an open curve excluded. For a
      closed profile the curve is periodic with period ``n_seg`` in the parameter.
    """
    levels = check_levels(levels)
    poly, ptens, closed, rule = profile_polygon(points, tensions, kind, poles, ends)
    layout = sample_layout(poly, closed, rule, levels, True, kind, poles)
    pK, tK = subdivide_curve(poly, ptens, levels, closed=closed, ends=rule)
    lp, tangent = limit_curve(pK, tK, closed=closed, ends=rule)
    T = layout.samples
    samples, _ = weld_profile(lp[:T], tangent[:T], layout)
    keep = layout.keep
    params = (np.arange(T) * 0.5**levels)[keep]
    index = np.cumsum(keep) - 1  # each sample's index after welding
    last = samples.shape[0] - 1
    corners = [int(index[c]) for c in layout.corners if keep[c]]
    corners = [i for i in corners if kind == "closed" or 0 < i < last]
    return samples, params, sorted(set(corners))


def polygon_measures(samples: np.ndarray, *, closed: bool) -> tuple[float, float]:
    """(volume, area) of the solid and surface swept by revolving a polygon of (x, z) points
    (T, 2) float64 about the z axis: each segment sweeps a frustum, V = π Σ (x₀² + x₀x₁ + x₁²)/3
    · Δz (closed along the axis for an open polygon, whose ends are then on it) and
    A = π Σ (x₀ + x₁) · |Δ|. The volume's sign follows the polygon's orientation; it is returned
    positive."""
    a = samples
    b = np.roll(a, -1, axis=0) if closed else a[1:]
    a = a if closed else a[:-1]
    x0, z0, x1, z1 = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    volume = np.pi * float(np.sum((x0 * x0 + x0 * x1 + x1 * x1) * (z1 - z0))) / 3.0
    area = np.pi * float(np.sum((x0 + x1) * np.hypot(x1 - x0, z1 - z0)))
    return abs(volume), area


#: exact limit points the measures of `limit_measures` are extrapolated from, at most
MEASURE_POINTS = 1 << 16


def limit_measures(points, tensions, *, kind: str, poles: str, ends: str):
    """(volume or None, area) of the exact limit surface of a revolved profile — not of a mesh.

    The revolves of the limit polygons at two fine levels K and K + 1 (exact limit points,
    inscribed in the curve) miss the curve's measures by c·h² + O(h⁴), h = 2^-K, so Richardson
    extrapolation (4·M_{K+1} − M_K)/3 removes the h² term: the result is within about 1e-12
    of the exact measures at the levels used (tests/test_limit_profile.py: sphere, torus,
    cylinder, cone against their formulas). The level-K samples are every other level-(K + 1)
    sample (a vertex keeps its limit point when the polygon is refined), so one subdivision
    serves both; coinciding samples need no welding (their segments measure nothing). The
    volume is None for an open profile (a surface).
    """
    n = np.asarray(points).shape[0]
    level = 10
    while level > 3 and n * 2 ** (level + 1) > MEASURE_POINTS:
        level -= 1
    poly, ptens, closed, rule = profile_polygon(points, tensions, kind, poles, ends)
    layout = sample_layout(poly, closed, rule, level + 1, True, kind, poles)
    pK, tK = subdivide_curve(poly, ptens, level + 1, closed=closed, ends=rule)
    lp, _ = limit_curve(pK, tK, closed=closed, ends=rule)
    s = lp[: layout.samples]
    if kind == "axis" and poles == "pi":  # the half from pole to pole
        s = s.copy()
        s[0, 0] = s[-1, 0] = 0.0
    shut = kind != "open"
    fine = polygon_measures(s, closed=shut)
    coarse = polygon_measures(s[::2], closed=shut)
    volume = (4.0 * fine[0] - coarse[0]) / 3.0
    area = (4.0 * fine[1] - coarse[1]) / 3.0
    return (volume if kind != "open" else None), area
