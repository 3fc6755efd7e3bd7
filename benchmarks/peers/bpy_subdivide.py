"""Blender's Subdivision Surface modifier (OpenSubdiv, Catmull-Clark) on a quad cage, timed.

Run by the `bpy` module's own Python (Blender pins its numpy), not by revsub's:

    python bpy_subdivide.py CAGE.npz LEVELS REPEAT

CAGE.npz holds ``vertices`` (N, 3) float64 and ``quads`` (F, 4) int64. Prints one JSON object:
Blender's version, the evaluated vertex count, the seconds of every evaluation (best first is
the caller's business), the peak resident memory growth in bytes and the threads Blender used.
Each evaluation re-tags the mesh and updates the dependency graph, so OpenSubdiv refines and
evaluates again (the cage's topology cache is Blender's to keep or not).
"""

from __future__ import annotations

import json
import sys
import time

import bpy
import numpy as np


def _status_kib(field: str) -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return 0


def main() -> None:
    path, levels, repeat = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    cage = np.load(path)
    verts, quads = cage["vertices"], cage["quads"]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    mesh = bpy.data.meshes.new("cage")
    mesh.from_pydata(verts.tolist(), [], quads.tolist())
    mesh.update()
    obj = bpy.data.objects.new("cage", mesh)
    bpy.context.scene.collection.objects.link(obj)
    mod = obj.modifiers.new("subsurf", "SUBSURF")
    mod.subdivision_type = "CATMULL_CLARK"
    mod.levels = levels
    mod.render_levels = levels
    limit = len(sys.argv) < 5 or sys.argv[4] != "no-limit"
    mod.use_limit_surface = limit  # Blender's default: vertices placed on the limit surface
    rss0 = _status_kib("VmRSS")
    seconds, count = [], 0
    for _ in range(repeat):
        mesh.update()  # tag the cage as changed: the modifier runs again
        t0 = time.perf_counter()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        depsgraph.update()
        evaluated = obj.evaluated_get(depsgraph)
        count = len(evaluated.data.vertices)
        seconds.append(time.perf_counter() - t0)
    result = {
        "blender": bpy.app.version_string,
        "vertices": count,
        "seconds": seconds,
        "peak_rss_growth": (_status_kib("VmHWM") - rss0) * 1024,
        "threads": bpy.context.scene.render.threads,
        "limit_surface": limit,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
