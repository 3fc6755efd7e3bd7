"""Blender peer of benchmarks/peers.py: one mesh built with bpy, written as binary STL.

Run by the Python of the bpy venv (``.peers/bpy-venv/bin/python``), never imported by revsub.

    python blender_peer.py REQUEST.json      # one request: the whole process is what is timed
    python blender_peer.py --serve           # JSON requests on stdin, one per line (the search)

A request is ``{"model": ..., "out": PATH, ...}``:

- ``"sphere"``, ``R``, ``u``, ``v``: the UV sphere primitive (``u`` segments around the axis,
  ``v`` rings from pole to pole);
- ``"torus"``, ``R``, ``r``, ``major``, ``minor``: the torus primitive;
- ``"polygon"``, ``points`` [[x, z], ...] (a profile from axis to axis, or with ``"closed":
  true`` a closed one), ``steps``: the profile polyline spun about the z axis by
  ``bmesh.ops.spin`` (what the Screw modifier does), the copies of the poles merged. (The torus
  primitive stops at 256 segments each way: the million-triangle torus is spun.)

Quads are split along their shorter diagonal (the Triangulate modifier's default) and the
triangles written by Blender's STL exporter. The reply (stdout, one JSON line) gives the count.
"""

import itertools
import json
import math
import sys

import bpy

# isort: split
import bmesh  # only once bpy is imported


def build(req: dict) -> bmesh.types.BMesh:
    bm = bmesh.new()
    model = req["model"]
    if model == "sphere":
        bmesh.ops.create_uvsphere(bm, u_segments=req["u"], v_segments=req["v"], radius=req["R"])
    elif model == "torus":
        bpy.ops.mesh.primitive_torus_add(
            major_segments=req["major"],
            minor_segments=req["minor"],
            major_radius=req["R"],
            minor_radius=req["r"],
        )
        obj = bpy.context.active_object
        bm.from_mesh(obj.data)
        bpy.data.objects.remove(obj)
    elif model == "polygon":
        verts = [bm.verts.new((x, 0.0, z)) for x, z in req["points"]]
        ring = [*verts, verts[0]] if req.get("closed") else verts
        edges = [bm.edges.new(pair) for pair in itertools.pairwise(ring)]
        bmesh.ops.spin(
            bm,
            geom=verts + edges,
            cent=(0.0, 0.0, 0.0),
            axis=(0.0, 0.0, 1.0),
            angle=2.0 * math.pi,
            steps=req["steps"],
            use_merge=True,
        )
        bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=1e-9)  # the pole copies
    else:
        raise ValueError(f"unknown model {model!r}")
    bmesh.ops.triangulate(bm, faces=bm.faces, quad_method="SHORT_EDGE")
    return bm


def write(req: dict) -> int:
    bm = build(req)
    triangles = len(bm.faces)
    mesh = bpy.data.meshes.new("peer")
    bm.to_mesh(mesh)
    bm.free()
    obj = bpy.data.objects.new("peer", mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.ops.wm.stl_export(filepath=req["out"], ascii_format=False, apply_modifiers=False)
    bpy.data.objects.remove(obj)
    bpy.data.meshes.remove(mesh)
    return triangles


def main() -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if sys.argv[1:] == ["--serve"]:
        for line in sys.stdin:
            print(json.dumps({"triangles": write(json.loads(line))}), flush=True)
    else:
        with open(sys.argv[1]) as f:
            print(json.dumps({"triangles": write(json.load(f))}))


if __name__ == "__main__":
    main()
