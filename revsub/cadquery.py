"""revsub solids in CadQuery: ``import revsub.cadquery`` registers ``Workplane.revsub``.

    import cadquery as cq
    import revsub.cadquery

    knob = (
        cq.Workplane("XY")
        .box(40, 40, 4)
        .faces(">Z").workplane()
        .revsub("knob.rsub", params={"r": 12})   # fused with the plate, on its top face
        .faces(">Z").workplane()
        .hole(5)
    )

`Workplane.revsub` follows CadQuery's plugin convention (a function taking ``self``, attached to
`cadquery.Workplane`) and behaves like `Workplane.box` or `Workplane.sphere`: one solid at each
point on the stack (vertices, faces' centres, ``pushPoints``), or at the workplane's origin if
the stack is empty, oriented by the workplane (the model's z axis along its normal), and
combined with the solid in the chain according to ``combine``.

`solid` gives the `cadquery.Solid` itself, for ``Workplane.add``, ``eachpoint`` or ``invoke``.

Both are the smooth B-rep of a revsub solid (`revsub.export.brep.occ_shape`: the exact revolve
of the limit profile curve, no triangles). Units: CadQuery is unitless (millimetres by
convention), so a model's lengths are converted to millimetres: ``units cm`` is scaled by 10,
``m`` by 1000, ``in`` by 25.4 (`MM_PER_UNIT`).

Only users of this module import CadQuery; ``import revsub`` and the ``revsub`` command never
do. See docs/plugins.md.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

try:
    import cadquery as cq
except ImportError as exc:  # say which extra brings it
    raise ImportError(
        "revsub.cadquery needs CadQuery: pip install 'revsub[cadquery]' (or revsub[cad])"
    ) from exc

from .plugin import MM_PER_UNIT, check_flag
from .plugin import load_solid as _load_solid
from .plugin import occ_solid_mm as _occ_solid_mm

__all__ = ["MM_PER_UNIT", "solid"]

# ---------------------------------------------------------------------------------------------
# CadQuery
# ---------------------------------------------------------------------------------------------


def solid(
    source: str | os.PathLike,
    *,
    solid: str | None = None,
    params: Mapping[str, float] | None = None,
    fewest_faces: bool = False,
) -> cq.Solid:
    """The `cadquery.Solid` of a revsub solid, in millimetres, in the model's coordinates.

    :param source: a ``.rsub`` file (a path-like, or a one-line str that ends in ``.rsub`` or
        names a file), or the text of a model
    :param solid: the solid to use when the model defines several (default: the only one)
    :param params: values for the model's ``param``\\ s, as ``-D`` does on the command line
    :param fewest_faces: one face per smooth stretch of the profile, so that fillets never meet
        a seam; by default curved faces are cut so that OCC's default ``Volume()`` is accurate
    :raises RsubError: any problem with the model, the params or the choice of solid, located
        in the source (``.render()`` gives ``FILE:LINE:COL: error: ...`` and a caret)

    The Solid's ``label`` is the solid's name; ``revsub_info`` on it holds the units, the scale
    and the info of `revsub.export.brep.occ_shape` (``method``, ``max_deviation`` in model
    units, ...).
    """
    check_flag("fewest_faces", fewest_faces)
    _, model, shape = _load_solid(source, solid, params)
    occ, info = _occ_solid_mm(model, shape, fewest_faces=fewest_faces)
    out = cq.Solid(occ)
    out.label = shape.name
    out.revsub_info = info
    return out


def _revsub(
    self: cq.Workplane,
    source: str | os.PathLike,
    *,
    solid: str | None = None,
    params: Mapping[str, float] | None = None,
    combine: bool | str = True,
    clean: bool = True,
    fewest_faces: bool = False,
) -> cq.Workplane:
    """A revsub solid (the smooth B-rep of a ``solid`` of a ``.rsub`` model) for each point on
    the stack, or at the workplane's origin if the stack is empty.

    :param source: a ``.rsub`` file (a path-like, or a one-line str that ends in ``.rsub`` or
        names a file), or the text of a model
    :param solid: the solid to use when the model defines several (default: the only one)
    :param params: values for the model's ``param``\\ s, as ``-D`` does on the command line
    :param combine: True or "a": fuse the results with the solid in the chain (and each
        other); "cut" or "s": cut them from it; False: put them on the stack separately
    :param clean: call :meth:`clean` afterwards to have a clean shape
    :param fewest_faces: as for `solid`
    :raises RsubError: any problem with the model, the params or the choice of solid

    Lengths are millimetres (models in cm, m or in are scaled); the model's z axis, its axis
    of revolution, runs along the workplane's normal, its origin at each point.
    """
    if not (isinstance(combine, bool) or combine in ("a", "s", "cut")):
        raise ValueError(f"combine must be True, False, 'a', 's' or 'cut', not {combine!r}")
    check_flag("clean", clean)
    shape = _solid(source, solid=solid, params=params, fewest_faces=fewest_faces)
    return self.eachpoint(lambda loc: shape.moved(loc), True, combine, clean)


_solid = solid  # `solid` is also the name of the keyword argument above
_revsub.__name__ = _revsub.__qualname__ = "revsub"
cq.Workplane.revsub = _revsub
