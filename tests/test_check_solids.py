"""What ``revsub check`` asks of a solid beyond revsub's own checks (`revsub.solid.confirm_solid`):
a revolved grid's mesh is proven by its layout and is not handed to manifold3d again, every other
solid is; the two answers agree wherever both are computed."""

import numpy as np
import pytest

from revsub.build import Run, load
from revsub.lang.source import Source
from revsub.solid import TriMesh, bodies, confirm_solid, revolved_layout, to_manifold

MODELS = """
profile vase { (0, 0) (8, 0) sharp (12, 6) (5, 14) (7, 20) sharp (0, 20) }
profile ring closed { (20, -5) (25, 0) (20, 5) (15, 0) }
solid v = revolve vase levels 3
solid r = revolve ring segments 8 levels 2
solid part = revolve vase angle 300 levels 2
"""


@pytest.fixture(scope="module")
def run():
    return Run(load(Source("m.rsub", MODELS)))


@pytest.mark.parametrize("name", ["v", "r"])
def test_a_revolved_grid_is_proven_and_manifold3d_agrees(run, name):
    r = run.result(name)
    assert revolved_layout(r.mesh) is not None
    assert confirm_solid(r.mesh, genus=r.shape.genus) is None  # not built again
    man = to_manifold(r.mesh, genus=r.shape.genus)  # the same verdict from manifold3d
    assert man.genus() == r.report.genus
    assert man.num_tri() == r.report.triangles
    assert man.volume() == pytest.approx(r.report.volume, rel=1e-12)
    # the layout's single body is the union-find's on the same triangles without the layout
    plain = TriMesh(r.mesh.vertices, np.array(r.mesh.triangles))
    assert revolved_layout(plain) is None
    assert bodies(r.mesh) == bodies(plain) == 1


def test_other_solids_go_to_manifold3d(run):
    r = run.result("part")  # a partial revolve: its caps are not the grid's
    assert revolved_layout(r.mesh) is None
    man = confirm_solid(r.mesh, genus=r.shape.genus)
    assert man is not None and man.genus() == r.shape.genus
