"""Small array helpers of the kernel."""

from __future__ import annotations

import numpy as np


def sorted_unique(a: np.ndarray) -> np.ndarray:
    """The sorted distinct values of a 1-D integer array (n,) → (k,), as ``np.unique(a)``
    without its import of numpy.ma: numpy 2.4's plain np.unique asks ``np.ma.is_masked``, and
    that import is some 25 ms of a whole ``revsub build``."""
    a = np.sort(a)
    return a[np.r_[True, a[1:] != a[:-1]]] if a.size else a
