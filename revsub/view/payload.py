"""What `revsub view` sends the page: the params as plain JSON, the meshes as one binary block.

The meshes come from the one pipeline (`revsub.build.Run.result`), so the page shows exactly
what `revsub build` writes. They travel as little-endian typed arrays that the page wraps
without parsing (``Float32Array(buffer, offset, count)``):

- positions (N, 3) float32, **relative to the shape's centre** (the centre itself is sent in
  float64 in the JSON). WebGL has no float64 vertex attributes, so the display copy has to be
  float32; subtracting the centre first keeps the rounding at about 6e-8 of the shape's size
  even far from the origin (far below a pixel). The files revsub writes stay float64.
- normals (N, 3) float32: the exact limit surface's unit normals (`revsub.build.Result.normals`).
- indices (F, 3) uint32: the triangles, counter-clockwise from outside.
- cage (E, 2, 3) float32: the control cage's edges as segments, relative to the same centre.

Every array starts at a multiple of 4 bytes. The JSON's ``shapes[i].arrays`` gives each
array's ``offset`` (bytes) and ``count`` (numbers, not vertices).
"""

from __future__ import annotations

import math

import numpy as np

#: JSON field -> the attribute of a param's declaration (`revsub.lang.compile.ParamInfo`)
_RANGE_FIELDS = {"min": "lo", "max": "hi", "step": "step", "description": "description",
                 "group": "group"}


def _number(value) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def param_rows(desc) -> list[dict]:
    """One row per ``param`` of a Description, in file order: ``{"name", "value"}`` and, where
    the param declares them (contract 7.4), ``"min"``, ``"max"``, ``"step"`` (numbers),
    ``"description"`` and ``"group"`` (text). The page shows a slider for a row with both
    ``min`` and ``max``, a number box for the others.

    They are read from ``desc.param_info`` (name → `ParamInfo`: ``lo``, ``hi``, ``step``,
    ``description``, ``group``, each None where not given), with getattr, so a Description of
    a compiler without ranges gives rows with a value only.
    """
    infos = getattr(desc, "param_info", None) or {}
    rows = []
    for name, value in desc.params.items():
        row: dict = {"name": name, "value": float(value)}
        info = infos.get(name) if hasattr(infos, "get") else None
        for key, attr in _RANGE_FIELDS.items():
            got = getattr(info, attr, None)
            if got is None:
                continue
            if key in ("description", "group"):
                row[key] = str(got)
            elif (num := _number(got)) is not None:
                row[key] = num
        if "min" in row and "max" in row and not row["min"] < row["max"]:
            row.pop("min"), row.pop("max")  # not a usable range: a number box
        rows.append(row)
    return rows


def _cage(shape) -> np.ndarray | None:
    """The control cage's segments (E, 2, 3) float64, or None where there is none to show (a
    shape without a single revolved profile) or it has more edges than ``render --cage`` draws
    (`revsub.render.MAX_CAGE_EDGES`)."""
    if getattr(shape, "profile", None) is None:
        return None
    from ..render import cage_segments, check_cage

    try:
        check_cage(shape)
    except ValueError:
        return None
    return cage_segments(shape)


def encode(run, names) -> tuple[list[dict], bytes]:
    """(shapes, block): a JSON row per built shape and the binary block of their arrays.

    ``run``: a `revsub.build.Run`; ``names``: the shapes to send, each built and checked by
    ``run.result`` (with the run's budgets). A row: name, kind, vertices, triangles, bbox
    ``[[x0, y0, z0], [x1, y1, z1]]`` and center ``[x, y, z]`` (float64), radius (of the bounding
    sphere about the centre), cage (whether the block carries it), arrays (offset and count of
    positions, normals, indices, cage).
    """
    chunks: list[bytes] = []
    size = 0
    shapes = []

    def put(array: np.ndarray) -> dict:
        nonlocal size
        data = np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<"), copy=False)
        entry = {"offset": size, "count": int(data.size)}
        raw = data.tobytes()
        chunks.append(raw)
        size += len(raw)
        return entry

    for name in names:
        r = run.result(name)
        verts = np.asarray(r.mesh.vertices, dtype=np.float64)
        lo, hi = verts.min(axis=0), verts.max(axis=0)
        center = (lo + hi) / 2.0
        rel = verts - center
        arrays = {"positions": put(rel.astype(np.float32))}
        # the exact limit normals; a shape expression's are its revolved shapes' placed, and
        # manifold3d's on the intersection curves (`revsub.build.Result.normals`)
        normals = r.normals
        if normals is not None:
            arrays["normals"] = put(np.asarray(normals, dtype=np.float32))
        arrays["indices"] = put(np.asarray(r.mesh.triangles, dtype=np.uint32))
        cage = _cage(r.shape)
        if cage is not None:
            arrays["cage"] = put((cage - center).astype(np.float32))
        shapes.append({
            "name": name,
            "kind": r.shape.kind,
            "vertices": int(verts.shape[0]),
            "triangles": int(r.mesh.triangles.shape[0]),
            "bbox": [lo.tolist(), hi.tolist()],
            "center": center.tolist(),
            "radius": float(np.sqrt((rel * rel).sum(axis=1).max(initial=0.0))),
            "cage": cage is not None,
            "arrays": arrays,
        })
    return shapes, b"".join(chunks)


__all__ = ["encode", "param_rows"]
