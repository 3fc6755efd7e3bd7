"""Control polygons of the paper's exact shapes (used by several tests)."""

import numpy as np


def arc_scale(n: int) -> float:
    """c = β csc β, β = 2π/n: the scale that puts the limit of a regular n-gon on its circle."""
    beta = 2.0 * np.pi / n
    return beta / np.sin(beta)


def half_circle(n: int, r: float = 1.0, zc: float = 0.0, z_scale: float = 1.0):
    """Axis profile whose mirror is a regular n-gon: the sphere (ellipsoid with z_scale)."""
    beta = 2.0 * np.pi / n
    th = -np.pi / 2 + beta * np.arange(n // 2 + 1)
    c = arc_scale(n) * r
    p = np.stack([c * np.cos(th), zc + z_scale * c * np.sin(th)], axis=1)
    p[0, 0] = p[-1, 0] = 0.0
    return p, np.cos(beta)


def circle(n: int, xc: float, r: float, phase: float = 0.0):
    """Closed regular n-gon whose limit is the circle of radius r about (xc, 0): the torus."""
    beta = 2.0 * np.pi / n
    th = phase + beta * np.arange(n)
    c = arc_scale(n) * r
    return np.stack([xc + c * np.cos(th), c * np.sin(th)], axis=1), np.cos(beta)


def cylinder(r: float = 1.5, h: float = 2.0):
    """The paper's cylinder: the generating square's corners repeated three times (sharp)."""
    b, c = (r, 0.0), (r, h)
    return np.array([(0.0, 0.0), b, b, b, c, c, c, (0.0, h)]), 1.0


def cone(r: float = 1.0, h: float = 2.0):
    """A cone: sharp rim and sharp apex (the apex repeated on the axis)."""
    b, a = (r, 0.0), (0.0, h)
    return np.array([(0.0, 0.0), b, b, b, a, a, a]), 1.0


def distance_to_sphere(v, r, zc=0.0):
    return np.abs(np.linalg.norm(v - np.array([0, 0, zc]), axis=1) - r)


def distance_to_torus(v, big, small):
    rho = np.hypot(v[:, 0], v[:, 1])
    return np.abs(np.hypot(rho - big, v[:, 2]) - small)


def distance_to_ellipsoid_level(v, a, c):
    """|(ρ/a)² + (z/c)² − 1|: zero exactly on the ellipsoid of revolution."""
    rho = np.hypot(v[:, 0], v[:, 1])
    return np.abs((rho / a) ** 2 + (v[:, 2] / c) ** 2 - 1.0)


def distance_to_cylinder(v, r, h):
    rho = np.hypot(v[:, 0], v[:, 1])
    side = np.where((v[:, 2] >= -1e-12) & (v[:, 2] <= h + 1e-12), np.abs(rho - r), np.inf)
    caps = np.where(rho <= r + 1e-12, np.minimum(np.abs(v[:, 2]), np.abs(v[:, 2] - h)), np.inf)
    return np.minimum(side, caps)


def distance_to_cone(v, r, h):
    rho = np.hypot(v[:, 0], v[:, 1])
    # side: the line from (r, 0) to (0, h) in the (ρ, z) plane; base: z = 0, ρ ≤ r.
    d = np.array([-r, h]) / np.hypot(r, h)
    rel = np.stack([rho - r, v[:, 2]], axis=1)
    along = rel @ d
    side = np.where(
        (along >= -1e-12) & (along <= np.hypot(r, h) + 1e-12),
        np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]),
        np.inf,
    )
    base = np.where(rho <= r + 1e-12, np.abs(v[:, 2]), np.inf)
    return np.minimum(side, base)
