"""The export formats revsub writes, named once: each format's writer, whether it carries the
smooth surface or triangles, and the one table of units.

A mesh format's writer takes a list of `revsub.export.mesh.MeshItem` (one per shape) and the
model's units and returns ``fill(binary_file)``; STEP is written by `revsub.export.step` from
the smooth B-rep.
"""

from __future__ import annotations

from ..lang.records import record


@record
class Unit:
    """A model unit: its 3MF name, its size in metres, OCC's name for it."""

    name_3mf: str
    metres: float
    occ: str

    @property
    def mm(self) -> float:
        """Millimetres per unit (build123d and CadQuery work in millimetres)."""
        return self.metres * 1000.0


UNITS = {
    "mm": Unit("millimeter", 1e-3, "MM"),
    "cm": Unit("centimeter", 1e-2, "CM"),
    "m": Unit("meter", 1.0, "M"),
    "in": Unit("inch", 0.0254, "INCH"),
}


@record
class Format:
    """``name``; ``smooth``: carries the B-rep (STEP), else triangles; ``separate``: keeps
    several shapes of one export apart (3MF objects, GLB nodes, a STEP compound) rather than
    joining them into one mesh; ``float32``: stores coordinates as float32; ``normals``: stores
    the limit surface's vertex normals (`revsub.export.mesh.MeshItem.normals`: the others are
    not given them, so a revolved mesh's are never computed for them)."""

    name: str
    smooth: bool = False
    separate: bool = False
    float32: bool = False
    normals: bool = False


FORMATS = {
    "stl": Format("stl", float32=True),
    "obj": Format("obj"),
    "ply": Format("ply"),
    "3mf": Format("3mf", separate=True),
    "glb": Format("glb", separate=True, float32=True, normals=True),
    "step": Format("step", smooth=True, separate=True),
}


def mesh_writer(fmt: str):
    """The writer function of a mesh format: ``writer(items, units) -> fill``."""
    from . import mesh

    return {
        "stl": mesh.stl_writer,
        "obj": mesh.obj_writer,
        "ply": mesh.ply_writer,
        "3mf": mesh.threemf_writer,
        "glb": mesh.glb_writer,
    }[fmt]
