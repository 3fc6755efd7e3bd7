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


def limit_measures(points, tensions, *, kind: str, poles: str, ends: str,
                   with_error: bool = False):
    """(volume or None, area) of the exact limit surface of a revolved profile — not of a mesh.

    The limit profile in closed form, span by span, integrated by adaptive Gauss–Legendre
    quadrature whose own error estimate is held below 1e-12 of the integrals' magnitudes
    (`revsub.kernel.pieces.limit_integrals`): V = π ∫ x² dz along the profile (from pole to
    pole for an axis profile, around a closed one), A = 2π ∫ x |p'| ds.
    tests/test_limit_profile.py holds it to the sphere's, torus's, cylinder's and cone's
    formulas, tests/test_limit_measures.py on zigzag profiles of many points and on mixed
    tensions to a Romberg extrapolation of dense exact limit points (a few 1e-15 measured).
    The volume is None for an open profile (a surface). ``with_error``: also the quadrature's
    estimate of its own error, (2,) float64 (absolute, volume and area)."""
    from .pieces import limit_integrals

    poly, ptens, closed, rule = profile_polygon(points, tensions, kind, poles, ends)
    if kind == "axis" and poles == "pi":  # the half from pole to pole
        n = np.asarray(points).shape[0]
        v, a, err = limit_integrals(poly, ptens, closed=True, rule=rule, first=0, stop=n - 1)
    else:
        v, a, err = limit_integrals(poly, ptens, closed=closed, rule=rule)
    out = (abs(float(v)) if kind != "open" else None), float(a)
    return (*out, err) if with_error else out


def limit_region_area(points, tensions, *, kind: str, poles: str, ends: str) -> float:
    """The area of the region in the (x, z) plane that the exact limit profile of an axis or
    closed profile bounds (with the axis between the poles): |∮ x dz|, by the quadrature of
    `limit_measures` (a partial revolve's flat faces)."""
    from .pieces import limit_integrals

    poly, ptens, closed, rule = profile_polygon(points, tensions, kind, poles, ends)
    if kind == "axis" and poles == "pi":
        n = np.asarray(points).shape[0]
        out = limit_integrals(poly, ptens, closed=True, rule=rule, first=0, stop=n - 1,
                              region=True)
    else:
        out = limit_integrals(poly, ptens, closed=closed, rule=rule, region=True)
    return abs(float(out[2]))
