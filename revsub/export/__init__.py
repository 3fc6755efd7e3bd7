"""Writing results: atomic files (`files`), mesh writers (`mesh`), the format registry and the
units table (`formats`), the smooth B-rep (`brep_fit`, numpy; `brep`, OCC) and STEP (`step`).

The pipeline (`revsub.build`) decides what is written; this package only writes. Mesh formats
need numpy alone; STEP imports OCP when it is written.
"""

from __future__ import annotations

from ..errors import MissingDependency
from .files import Staging, write_atomic, write_atomic_file
from .formats import FORMATS, UNITS
from .mesh import MeshItem

__all__ = [
    "FORMATS",
    "UNITS",
    "MeshItem",
    "MissingDependency",
    "Staging",
    "write_atomic",
    "write_atomic_file",
    "write_result",
]


def write_result(path: str, shape, revolved, fmt: str, *, units: str = "mm") -> int:
    """Write one solid or surface (``revolved``: its `revsub.kernel.RevolvedMesh`) as ``fmt``,
    atomically; a convenience for scripts (the command line goes through `revsub.build`).

    Returns the number of triangles written (0 for STEP, which carries the smooth surface).
    """
    from ..solid import TriMesh
    from .formats import FORMATS, mesh_writer

    if fmt == "step":
        from .step import write_step  # imports OCP: only here

        write_step(path, shape, units=units)
        return 0
    mesh = TriMesh.from_revolved(revolved)
    item = MeshItem(shape.name, mesh, shape.kind == "solid",
                    revolved.normals if FORMATS[fmt].normals else None)
    write_atomic(path, mesh_writer(fmt)([item], units))
    return int(mesh.triangles.shape[0])
