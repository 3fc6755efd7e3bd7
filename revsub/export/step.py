"""STEP export of the smooth B-rep (`revsub.export.brep`), through OCC's STEP translator (OCP).

The file carries the exact limit surface (no triangles): the revolve of the limit profile curve,
as described in `revsub.export.brep`. Units: the model's ``units`` become the file's length unit
(``mm``, ``cm``, ``m``, ``in``); the shape is written at its own size in that unit (no scaling).
Writes are atomic (`revsub.export.write_atomic_file`). OCP is imported only when a function here
is called; without it they raise `revsub.export.MissingDependency`.

`read_step` and `step_stats` read a file back, for tests and checks.
"""

from __future__ import annotations

import os

from ..errors import EnvironmentFailure, MissingDependency
from .brep import VOLUME_TOLERANCE
from .files import write_atomic_file
from .formats import UNITS

_MISSING = (
    "writing .step needs OCP: pip install 'revsub[cad]' (or revsub[build123d] / revsub[cadquery])"
)


class StepError(EnvironmentFailure):
    """OCC's STEP translator failed."""


def check_occ():
    """Import OCP (or raise MissingDependency) and silence OCC's console messages."""
    try:
        from OCP.Message import Message, Message_Gravity
    except ImportError as exc:
        raise MissingDependency(_MISSING) from exc
    printers = Message.DefaultMessenger_s().Printers()
    for i in range(printers.Lower(), printers.Upper() + 1):
        printers.Value(i).SetTraceLevel(Message_Gravity.Message_Fail)


def _set_units(units: str) -> None:
    """Set the length unit of OCC's shapes and of the STEP file (before every read or write:
    the statics are process-wide)."""
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_Controller

    if units not in UNITS:
        raise ValueError(f"units must be one of {tuple(UNITS)}, got {units!r}")
    STEPControl_Controller.Init_s()
    unit = UNITS[units].occ
    Interface_Static.SetCVal_s("xstep.cascade.unit", unit)
    Interface_Static.SetCVal_s("write.step.unit", unit)


def write_step(
    path: str, shape, *, units: str = "mm", volume_tolerance: float | None = VOLUME_TOLERANCE
) -> dict:
    """Write the smooth B-rep of ``shape`` (a `revsub.model.Shape`) to ``path`` atomically.

    Returns the info of `revsub.export.brep.occ_shape` (method, max_deviation, size, …).
    volume_tolerance: as for `occ_shape` (the default: the faces that keep OCC's default volume
    accurate; None: the fewest faces). Raises MissingDependency without OCP, StepError if OCC's
    translator fails.
    """
    check_occ()
    from .brep import occ_shape

    occ, info = occ_shape(shape, volume_tolerance=volume_tolerance)
    write_occ_step(path, occ, units=units, name=shape.name)
    return info


def write_occ_step(path: str, occ, *, units: str = "mm", name: str = "revsub",
                   file_name: str | None = None, atomic: bool = True,
                   part_names: list[str] | None = None) -> None:
    """Write a TopoDS_Shape, whose lengths are in ``units``, to ``path`` (atomically, unless
    ``atomic`` is False: then ``path`` is a temporary file of the caller's); ``name`` becomes
    the STEP product's name, ``file_name`` the name in the file's header (default: ``path``'s).
    ``part_names``: for a compound (``export (A, B, ...)``), the names of its shapes in order,
    given to their own products (the translator makes the compound's product first, then one
    per shape in the compound's order: ``tests/test_compose_step.py`` reads the names back)."""
    check_occ()
    from OCP.APIHeaderSection import APIHeaderSection_MakeHeader
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_StepModelType, STEPControl_Writer

    from .. import __version__

    def produce(tmp: str) -> None:
        from OCP.Standard import Standard_Failure

        try:
            _write(tmp)
        except Standard_Failure as exc:
            from .brep import occ_failure

            raise occ_failure(exc, f"writing the STEP file of '{name}'") from exc

    def _write(tmp: str) -> None:
        _set_units(units)
        writer = STEPControl_Writer()
        status = writer.Transfer(occ, STEPControl_StepModelType.STEPControl_AsIs)
        if status != IFSelect_ReturnStatus.IFSelect_RetDone:
            raise StepError(f"OCC could not translate '{name}' to STEP ({status.name})")
        model = writer.Model()
        _name_products(model, name, part_names or [])
        header = APIHeaderSection_MakeHeader(model)
        header.SetName(_text(file_name or os.path.basename(path)))
        header.SetOriginatingSystem(_text(f"revsub {__version__}"))
        status = writer.Write(tmp)
        if status != IFSelect_ReturnStatus.IFSelect_RetDone:
            raise StepError(f"OCC could not write the STEP file ({status.name})")

    if atomic:
        write_atomic_file(path, produce)
    else:
        produce(path)


def _text(s: str):
    from OCP.TCollection import TCollection_HAsciiString

    return TCollection_HAsciiString(s.encode("ascii", "replace").decode("ascii"))


def _name_products(model, name: str, parts: list[str]) -> None:
    """Give the PRODUCT entities the shape's name (OCC's own is "Open CASCADE STEP translator
    7.9 N", and its write.step.product.name static appends a counter): the first ``name``,
    the others ``parts`` in order when there is one per part, else ``name`` too."""
    from OCP.StepBasic import StepBasic_Product

    products = [e for e in (model.Value(i) for i in range(1, model.NbEntities() + 1))
                if isinstance(e, StepBasic_Product)]
    names = [name, *parts] if len(products) == len(parts) + 1 else [name] * len(products)
    for entity, label in zip(products, names, strict=True):
        entity.SetId(_text(label))
        entity.SetName(_text(label))


def read_step(path: str, units: str = "mm"):
    """Read a STEP file into one TopoDS_Shape, in ``units``. Raises StepError if OCC cannot."""
    check_occ()
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_Reader

    _set_units(units)
    reader = STEPControl_Reader()
    status = reader.ReadFile(str(path))
    if status != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise StepError(f"OCC could not read {path} ({status.name})")
    if reader.TransferRoots() < 1:
        raise StepError(f"{path} holds no shape OCC can translate")
    return reader.OneShape()


def _count(s, kind) -> int:
    from OCP.TopExp import TopExp_Explorer

    n = 0
    ex = TopExp_Explorer(s, kind)
    while ex.More():
        n += 1
        ex.Next()
    return n


def step_stats(s) -> dict:
    """solids, shells, faces, valid (BRepCheck_Analyzer), volume (Gauss–Kronrod, 1e-9) and area
    of a TopoDS_Shape."""
    check_occ()
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID

    vol = GProp_GProps()
    BRepGProp.VolumePropertiesGK_s(s, vol, 1e-9, True)
    area = GProp_GProps()
    BRepGProp.SurfaceProperties_s(s, area, 1e-9, True)  # adaptive: the default is 1e-3 coarse
    return {
        "solids": _count(s, TopAbs_SOLID),
        "shells": _count(s, TopAbs_SHELL),
        "faces": _count(s, TopAbs_FACE),
        "valid": bool(BRepCheck_Analyzer(s).IsValid()),
        "volume": vol.Mass(),
        "area": area.Mass(),
    }
