"""Tension parameters of the Morin–Warren–Weimer scheme (section 1.3 of the paper).

A segment (curve) or a quad direction (surface) carries a tension α. Before every round of
subdivision the tension is updated by eq. (8), α_k = sqrt((1 + α_{k-1}) / 2), and the round then
uses the mask of eq. (7) with the *updated* α_k.

α = cos θ (−1 ≤ α < 1) is the trigonometric case, α = 1 the cubic B-spline, α = cosh θ (α > 1) the
spline in tension. Eq. (8) halves θ each round, so α_k → 1 (Theorem 2 bounds the rate).
"""

from __future__ import annotations

import numpy as np

# Series of N(s) = (θ − sin θ)/θ³ and D(s) = 2(1 − cos θ)/θ² in s = θ² (with s = −θ² for the
# hyperbolic case, since cosh θ = cos iθ). Twelve terms: the remainder at |s| ≤ 1 is below 1e-25.
_N = [
    ((-1) ** (k + 1)) / float(np.prod(np.arange(1, 2 * k + 2, dtype=float))) for k in range(1, 13)
]
_D = [
    2.0 * ((-1) ** (k + 1)) / float(np.prod(np.arange(1, 2 * k + 1, dtype=float)))
    for k in range(1, 13)
]


def update_tension(alpha):
    """Eq. (8): the tension of the next level, α_k = sqrt((1 + α_{k-1}) / 2).

    alpha: float or float64 array of any shape, every entry ≥ −1. Returns the same shape.
    """
    return np.sqrt((1.0 + np.asarray(alpha, dtype=np.float64)) * 0.5)


def tension_sequence(alpha0: float, levels: int) -> np.ndarray:
    """The tensions α_0, α_1, …, α_levels of eq. (8). Shape (levels + 1,) float64."""
    out = np.empty(levels + 1)
    out[0] = alpha0
    for k in range(1, levels + 1):
        out[k] = np.sqrt((1.0 + out[k - 1]) * 0.5)
    return out


def _series(coeffs, s):
    acc = np.zeros_like(s)
    for c in reversed(coeffs):
        acc = acc * s + c
    return acc


def limit_weight(alpha):
    """Exact limit mask (w, 1 − 2w, w) of a vertex whose two segments both have tension α.

    These are the values of the basis function of tension α at its interior knots: eq. (17)
    generalised to every α ≥ −1:

    - α = cos θ:  w = (θ − sin θ) / (4 θ sin²(θ/2)),
    - α = cosh θ: w = (sinh θ − θ) / (4 θ sinh²(θ/2)),
    - α = 1:      w = 1/6 (the cubic B-spline's (1, 4, 1)/6).

    Near α = 1 the quotient is evaluated by its power series in θ² so that no digits cancel.
    alpha: float or float64 array, entries ≥ −1. Returns float64 of the same shape.
    """
    a = np.asarray(alpha, dtype=np.float64)
    one_minus = 1.0 - a
    # θ² with the sign of the case: s = θ² (trigonometric), s = −θ² (hyperbolic). Computed through
    # half-angle forms, which stay accurate near α = 1 where acos/acosh lose digits.
    half = np.sqrt(np.abs(one_minus) * 0.5)
    theta = np.where(one_minus >= 0, 2.0 * np.arcsin(np.minimum(half, 1.0)), 2.0 * np.arcsinh(half))
    s = np.where(one_minus >= 0, theta * theta, -theta * theta)
    small = np.abs(s) <= 1.0
    # every branch is evaluated everywhere and the unused ones discarded: silence them
    with np.errstate(all="ignore"):
        w_series = _series(_N, s) / _series(_D, s)
        # 4θ sin²(θ/2) = 2θ(1 − α); sin θ = sqrt(1 − α) sqrt(1 + α): no overflow for large α.
        sin_or_sinh = np.sqrt(np.abs(one_minus)) * np.sqrt(1.0 + a)
        w_trig = (theta - sin_or_sinh) / (2.0 * theta * one_minus)
        # (sinh θ − θ)/(2θ(α − 1)) with sinh θ/(α − 1) = sqrt((α + 1)/(α − 1)): no overflow.
        w_hyp = (np.sqrt((1.0 + a) / np.abs(one_minus)) - theta / np.abs(one_minus)) / (2.0 * theta)
    w = np.where(small, w_series, np.where(one_minus > 0, w_trig, w_hyp))
    return w if w.ndim else float(w)


def check_whole(value, name: str, minimum: int) -> int:
    """Validate a count: a whole number ≥ minimum (2.0 is accepted as 2)."""
    try:
        k = int(value)
    except (TypeError, ValueError):
        k = None
    if k is None or k != value or k < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return k


#: the most points (vertices, curve samples) a kernel function builds: 50 million float64
#: points of 3 coordinates are 1.2 GB, so a call asking for more is refused before it starts
MAX_OUTPUT_POINTS = 50_000_000
#: the most rounds of subdivision a kernel function runs (the output grows 2^K or 4^K)
MAX_KERNEL_LEVELS = 24


def check_levels(levels) -> int:
    """Validate a number of rounds: a whole number from 0 to MAX_KERNEL_LEVELS."""
    k = check_whole(levels, "levels", 0)
    if k > MAX_KERNEL_LEVELS:
        raise ValueError(f"levels must be at most {MAX_KERNEL_LEVELS}, got {k}")
    return k


def check_output(points: int, what: str) -> None:
    """Refuse a result of more than MAX_OUTPUT_POINTS points before any of it is built."""
    if points > MAX_OUTPUT_POINTS:
        raise ValueError(f"{what} would have {points:,} points, over the kernel's limit of "
                         f"{MAX_OUTPUT_POINTS:,}: use fewer levels")


def check_tensions(tensions, name: str = "tensions") -> np.ndarray:
    """Validate initial tensions (finite, ≥ −1) and return them as float64."""
    t = np.asarray(tensions, dtype=np.float64)
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{name} must be finite")
    if t.size and t.min() < -1.0:
        raise ValueError(f"{name} must be at least -1 (got {t.min()!r})")
    return t
