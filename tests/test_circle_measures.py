"""The measures `revsub check` reports of a ``circle`` profile are those of the surface actually
built (contract 7.7): the exact sphere or torus only where the limit profile is that circle (a
closed circle, or an axis circle with ``poles pi``); with ``poles interpolate`` the half N-gon
ends in the interpolating endpoint rule of section 2.3, whose limit is not a circle, and the
measures are held to the mesh's own convergence."""

import numpy as np
import pytest

from revsub.build import Run, load
from revsub.kernel.profile import polygon_measures
from revsub.lang.source import Source


def _shape(options: str, profile: str = "{ circle center (0,0) radius 10 points 8 }"):
    m = load(Source("m.rsub", f"profile b {profile}\nsolid s = revolve b {options}\n"))
    return m.shapes["s"]


def _richardson(m):
    """Two Richardson steps over measures at levels L, L+1, L+2 (error c₂h² + c₄h⁴, h = 2^-L)."""
    m = np.asarray(m, dtype=np.float64)
    r1 = (4.0 * m[1:] - m[:-1]) / 3.0
    return (16.0 * r1[1] - r1[0]) / 15.0


@pytest.mark.parametrize("options", ["poles interpolate", "poles interpolate angle 90"])
def test_poles_interpolate_measures_are_the_meshs_limit_not_the_spheres(options):
    """The built mesh's volume and area at levels 4, 5, 6, extrapolated, agree with the
    reported limit measures to 1e-9 relative; the exact sphere's are far off (about 1 %)."""
    shape = _shape(f"{options} levels 6")
    volume, area = shape.limit_measures
    meshes = [Run(load(Source("m.rsub", "profile b { circle center (0,0) radius 10 points 8 }"
                              f"\nsolid s = revolve b {options} levels {k}\n"))).result("s")
              for k in (4, 5, 6)]
    ev, ea = _richardson([[r.report.volume, r.report.area] for r in meshes])
    assert volume == pytest.approx(ev, rel=1e-9) and area == pytest.approx(ea, rel=1e-9)
    f = 0.25 if "angle" in options else 1.0
    sphere = 4.0 / 3.0 * np.pi * 1000.0 * f
    assert abs(volume - sphere) > 1e-3 * sphere  # not the closed-form shortcut
    # and the mesh itself is outside the sphere: its poles are at z = ±11.107
    assert meshes[-1].report.bbox[1][2] > 11.0


def test_poles_interpolate_measures_match_dense_exact_profile_samples():
    """Independently of the mesh: the revolve of the exact limit profile samples at levels
    8, 10, 12 (a polygon revolved exactly), extrapolated, to 1e-12."""
    shape = _shape("poles interpolate levels 3")
    m = np.array([polygon_measures(shape.limit_profile(k), closed=False) for k in (8, 10, 12)])
    r1 = (16.0 * m[1:] - m[:-1]) / 15.0
    volume, area = shape.limit_measures
    assert volume == pytest.approx(r1[-1, 0], rel=1e-12)
    assert area == pytest.approx(r1[-1, 1], rel=1e-12)


@pytest.mark.parametrize("options", ["", "poles pi", "poles pi angle 90"])
def test_poles_pi_is_still_the_exact_sphere(options):
    volume, area = _shape(f"{options} levels 3").limit_measures
    f = 0.25 if "angle" in options else 1.0
    assert volume == pytest.approx(4.0 / 3.0 * np.pi * 1000.0 * f, rel=1e-12)
    caps = np.pi * 100.0 if "angle" in options else 0.0  # two half discs
    assert area == pytest.approx(4.0 * np.pi * 100.0 * f + caps, rel=1e-12)


def test_a_closed_circle_is_still_the_exact_torus():
    shape = _shape("levels 3", "closed { circle center (30,0) radius 10 points 8 }")
    volume, area = shape.limit_measures
    assert volume == pytest.approx(2.0 * np.pi**2 * 30.0 * 100.0, rel=1e-12)
    assert area == pytest.approx(4.0 * np.pi**2 * 300.0, rel=1e-12)
