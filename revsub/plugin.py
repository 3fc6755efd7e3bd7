"""What both CAD plugins share: from a source to an OCC solid in millimetres.

`revsub.build123d` and `revsub.cadquery` each import only their own CAD package; this module
needs only OCP (which both bring), imported when a solid is made. Both go through the one
pipeline (`revsub.build`), so a plugin's solid is checked exactly as a STEP export's is.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping

from .export.formats import UNITS
from .lang.source import Diagnostic, RsubError, Source

#: millimetres per model unit: the scale applied to a model's B-rep
MM_PER_UNIT = {name: unit.mm for name, unit in UNITS.items()}

def read_source(source) -> Source:
    """A path (os.PathLike, or a one-line str ending in .rsub or naming a file) or model text."""
    if isinstance(source, os.PathLike):
        return Source.from_file(os.fspath(source))
    if not isinstance(source, str):
        raise TypeError(
            f"source must be a path or the text of a .rsub model, not {type(source).__name__}"
        )
    if "\n" not in source and (source.lower().endswith(".rsub") or os.path.isfile(source)):
        return Source.from_file(source)
    return Source.from_bytes(source.encode("utf-8", "surrogatepass"), "<string>")


def param_overrides(params, source: Source) -> dict[str, float]:
    """``params`` as the ``-D`` overrides of `revsub.model.load` (finite numbers)."""
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise TypeError(f"params must be a dict of param names to numbers, not {params!r}")
    out = {}
    problems = []
    for name, value in params.items():
        if not isinstance(name, str):
            raise TypeError(f"params: a param name must be a str, not {name!r}")
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError(f"params[{name!r}] must be a number, not {value!r}")
        v = float(value)
        if not math.isfinite(v):
            problems.append(f"-D {name}={value}: the value must be a finite number")
        out[name] = v
    if problems:
        where = Source(source.name, "", source.path)
        raise RsubError([Diagnostic(m, where) for m in problems])
    return out


def check_flag(name: str, value) -> bool:
    """A plugin argument that must be a bool (``closed='yes'`` is refused, not taken as true)."""
    if not isinstance(value, bool):
        raise TypeError(f"{name} must be True or False, not {value!r}")
    return value


def load_solid(source, solid: str | None, params):
    """(Source, Model, Shape): the model loaded with ``params`` and the solid picked
    (`revsub.model.pick_name`, with ``solid=`` as the way to pick one)."""
    from .build import Options, load
    from .model import PickError, pick_name

    src = read_source(source)
    overrides = param_overrides(params, src)
    if solid is not None and not isinstance(solid, str):
        raise TypeError(f"solid must be the name of a solid (a str), not {solid!r}")
    origins = {k: f"params[{k!r}]={v!r}" for k, v in overrides.items()}
    try:
        model = load(src, Options(overrides=overrides, origins=origins),
                     only=lambda desc: {pick_name(desc, solid, flag="solid=", solids_only=True)})
    except PickError as exc:
        where = src if exc.span is not None else Source(src.name, "", src.path)
        raise RsubError([Diagnostic(str(exc), where, exc.span)]) from None
    return src, model, model.shapes[pick_name(model.description, solid, flag="solid=",
                                              solids_only=True)]


def occ_solid_mm(model, shape, *, fewest_faces: bool = False):
    """(TopoDS_Solid, info) of a `revsub.model.Shape` of ``model``, built by the pipeline
    (`revsub.build.Run.brep`: the same checks as a STEP export) and scaled from the model's
    units to millimetres.

    ``fewest_faces``: one face per smooth stretch of the profile (fillets never meet a seam),
    instead of faces cut so that OCC's default volume (build123d's ``volume``, CadQuery's
    ``Volume()``) stays within 5e-7 (see `revsub.export.brep`)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.gp import gp_Pnt, gp_Trsf
    from OCP.TopoDS import TopoDS

    from .build import Run
    from .export.brep import BrepError

    units = model.units
    occ, info = Run(model).brep(shape.name, fewest_faces=fewest_faces)
    factor = MM_PER_UNIT[units]
    if factor != 1.0:
        trsf = gp_Trsf()
        trsf.SetScale(gp_Pnt(0.0, 0.0, 0.0), factor)
        occ = TopoDS.Solid_s(BRepBuilderAPI_Transform(occ, trsf, True).Shape())
        if not BRepCheck_Analyzer(occ).IsValid():
            raise BrepError(f"scaling '{shape.name}' to millimetres gave an invalid B-rep")
    return occ, dict(info, units=units, mm_per_unit=factor)
