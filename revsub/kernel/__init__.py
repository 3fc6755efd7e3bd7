"""The subdivision kernel: pure numpy, imports nothing else of revsub.

Curves (sections 1–2), quad meshes (3.1), revolution (3.2) and exact limit points. Array
conventions: profiles (n, 2) float64 (x, z); points (N, 3) float64; indices int64; quads (F, 4)
with per-quad tensions (F, 2); triangles counter-clockwise seen from outside.

The general quad scheme (`quads`, `limit`, `topology`) is imported on first use: a revolve
(every ``revsub build``) needs none of it, and its import is a few milliseconds of start-up.
"""

from .curve import curve_vertices, limit_curve, round_steps, subdivide_curve, vertex_limit_masks
from .revolve import (
    RevolvedMesh,
    SampleLayout,
    profile_polygon,
    revolution_cage,
    revolve,
    revolve_size,
    sample_layout,
    weld_profile,
)
from .tension import limit_weight, tension_sequence, update_tension


def __getattr__(name):
    if name in ("limit_points", "ring_masks"):
        from . import limit as module
    elif name == "subdivide_quads":
        from . import quads as module
    elif name == "QuadTopology":
        from . import topology as module
    else:
        raise AttributeError(f"module 'revsub.kernel' has no attribute {name!r}")
    value = getattr(module, name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted({*globals(), "QuadTopology", "limit_points", "ring_masks", "subdivide_quads"})


__all__ = [
    "QuadTopology",
    "RevolvedMesh",
    "SampleLayout",
    "curve_vertices",
    "limit_curve",
    "limit_points",
    "limit_weight",
    "profile_polygon",
    "revolution_cage",
    "revolve",
    "revolve_size",
    "ring_masks",
    "round_steps",
    "sample_layout",
    "subdivide_curve",
    "subdivide_quads",
    "tension_sequence",
    "update_tension",
    "vertex_limit_masks",
    "weld_profile",
]
