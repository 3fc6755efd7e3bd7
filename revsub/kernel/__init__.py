"""The subdivision kernel: pure numpy, imports nothing else of revsub.

Curves (sections 1–2), quad meshes (3.1), revolution (3.2) and exact limit points. Array
conventions: profiles (n, 2) float64 (x, z); points (N, 3) float64; indices int64; quads (F, 4)
with per-quad tensions (F, 2); triangles counter-clockwise seen from outside.
"""

from .curve import curve_vertices, limit_curve, round_steps, subdivide_curve, vertex_limit_masks
from .limit import limit_points, ring_masks
from .quads import subdivide_quads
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
from .topology import QuadTopology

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
