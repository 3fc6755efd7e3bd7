"""OBJ and 3MF text: the old '%.17g' Python loops against `revsub.export.text` (orjson).

Not a test: nothing here asserts; it prints a table. Each figure is the best of ``--repeat``
runs in this process, wall time and (in brackets) this process's CPU time, which is what a
write costs when other processes share the CPUs; on the torus (a closed 8-gon profile
revolved; 1M and 5M triangles):

- OBJ text: the whole file's bytes, in memory; OBJ file: the same written to a file.
- 3MF text: the <vertex> and <triangle> lines; 3MF zip: the whole package (the three parts, as
  revsub's writer lays them out) written to a file through zipfile, the model part ZIP_STORED,
  ZIP_DEFLATED at compresslevel 1 (zlib), and, when the isal package is installed, DEFLATE by
  ISA-L at level 1 (its compressobj swapped in for zipfile's; the zip stays standard).

Files go to a temporary folder on the disk of ``--dir`` (default: the system's), without the
fsync of an atomic export.

A second table times the writers `revsub build` runs (revsub.export.mesh: OBJ and 3MF through
revsub.export.text, 3MF deflated by ISA-L when isal is installed, in a writer thread) on the
same meshes, each read back: the OBJ's coordinates parsed with float() must give the same
float64 bits, the 3MF must unzip to the same model text.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from revsub.export.mesh import MeshItem, obj_writer, threemf_writer
from revsub.export.text import (
    obj_text_chunks,
    threemf_triangle_chunks,
    threemf_vertex_chunks,
)
from revsub.kernel import revolve
from revsub.solid import TriMesh

HEAD = (b'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" '
        b'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
        b'<resources><object id="1" type="model" name="torus"><mesh><vertices>\n')
MIDDLE = b"</vertices><triangles>\n"
TAIL = b'</triangles></mesh></object></resources><build><item objectid="1"/></build></model>\n'
CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" '
    'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" '
    'ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/></Types>'
)
RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
    'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/></Relationships>'
)


def torus(segments: int, levels: int):
    """Vertices (N, 3) float64 and triangles (F, 3) int64 of the torus R = 30, r = 10 (8-gon)."""
    n, big, small = 8, 30.0, 10.0
    beta = 2 * np.pi / n
    th = beta * np.arange(n)
    c = beta / np.sin(beta) * small
    profile = np.c_[big + c * np.cos(th), c * np.sin(th)]
    mesh = revolve(profile, np.cos(beta), segments=segments, levels=levels, kind="closed")
    return mesh.vertices, mesh.triangulate()


# -- the old path: revsub.export's loops before issue 18, copied --------------------------

def old_obj_chunks(v, t, name):
    yield f"# revsub {name}\no {name}\n".encode()
    step = 1 << 18
    for s in range(0, v.shape[0], step):
        block = v[s : s + step]
        yield "".join(f"v {a:.17g} {b:.17g} {c:.17g}\n" for a, b, c in block.tolist()).encode()
    for s in range(0, t.shape[0], step):
        block = t[s : s + step] + 1
        yield "".join(f"f {a} {b} {c}\n" for a, b, c in block.tolist()).encode()


def _format_rows(fmt, rows):
    return "".join(fmt % tuple(r) for r in rows.tolist())


def old_3mf_chunks(v, t):
    step = 1 << 16
    for s in range(0, v.shape[0], step):
        yield _format_rows('<vertex x="%.17g" y="%.17g" z="%.17g"/>\n', v[s : s + step]).encode()
    yield MIDDLE
    for s in range(0, t.shape[0], step):
        yield _format_rows('<triangle v1="%d" v2="%d" v3="%d"/>\n', t[s : s + step]).encode()


def new_3mf_chunks(v, t):
    yield from threemf_vertex_chunks(v)
    yield MIDDLE
    yield from threemf_triangle_chunks(t)


# -- timing --------------------------------------------------------------------------------

def count(chunks) -> int:
    return sum(len(c) for c in chunks)


def to_file(path, chunks) -> int:
    with open(path, "wb") as fh:
        for c in chunks:
            fh.write(c)
    return os.path.getsize(path)


def isal_compressor():
    try:
        from isal import isal_zlib
    except ImportError:
        return None
    return lambda: isal_zlib.compressobj(1, isal_zlib.DEFLATED, -15)


def to_3mf(path, chunks, method: str) -> int:
    compression = zipfile.ZIP_STORED if method == "stored" else zipfile.ZIP_DEFLATED
    with open(path, "wb") as fh, zipfile.ZipFile(fh, "w", compression=compression,
                                                 compresslevel=1) as z:
        z.writestr("[Content_Types].xml", CONTENT_TYPES)
        z.writestr("_rels/.rels", RELS)
        with z.open("3D/3dmodel.model", "w", force_zip64=True) as m:
            if method == "isal":  # zipfile's own compressor, swapped before any byte
                m._compressor = isal_compressor()()
            m.write(HEAD)
            for c in chunks:
                m.write(c)
            m.write(TAIL)
    return os.path.getsize(path)


def best(fn, repeat: int):
    """(best wall seconds, best CPU seconds of this process, fn's result)."""
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return min(walls), min(cpus), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sizes", default="1M,5M", help="1M (16 segments, 6 levels) and/or 5M "
                    "(20 segments, 7 levels)")
    ap.add_argument("--dir", default=None, help="folder for the files written")
    ap.add_argument("--skip-old", action="store_true", help="time only the new path")
    args = ap.parse_args()
    sizes = {"1M": (16, 6), "5M": (20, 7)}
    methods = ["stored", "deflate"] + (["isal"] if isal_compressor() else [])
    cols = ["OBJ text", "OBJ file", "3MF text"] + [f"3MF zip {m}" for m in methods]
    print(f"best of {args.repeat}: wall seconds (CPU seconds of this process, the cost when the "
          "machine is shared), MB = 10^6 bytes written; python "
          f"{sys.version.split()[0]}, {os.cpu_count()} CPUs, load average at the start "
          f"{os.getloadavg()[0]:.2f}")
    print()
    print("| mesh | path | " + " | ".join(cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    writers = []
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        for size in args.sizes.split(","):
            v, t = torus(*sizes[size])
            label = f"{t.shape[0]:,} tri / {v.shape[0]:,} vert"
            paths = [("new", lambda v=v, t=t: obj_text_chunks(v, t, "torus"),
                      lambda v=v, t=t: new_3mf_chunks(v, t))]
            if not args.skip_old:
                paths.insert(0, ("old %.17g", lambda v=v, t=t: old_obj_chunks(v, t, "torus"),
                                 lambda v=v, t=t: old_3mf_chunks(v, t)))
            for name, obj, tmf in paths:
                cells = []
                runs = [lambda obj=obj: count(obj()),
                        lambda obj=obj: to_file(os.path.join(tmp, "a.obj"), obj()),
                        lambda tmf=tmf: count(tmf())]
                runs += [lambda tmf=tmf, m=m: to_3mf(os.path.join(tmp, "a.3mf"), tmf(), m)
                         for m in methods]
                for run in runs:
                    wall, cpu, nbytes = best(run, args.repeat)
                    cells.append(f"{wall:.2f} s ({cpu:.2f}), {nbytes / 1e6:.0f} MB")
                print(f"| {label} | {name} | " + " | ".join(cells) + " |", flush=True)
            if name == "new":
                writers.append((label, v, t))
    print()
    print("revsub's writers (revsub.export.mesh, as `revsub build` runs them), to a file, read "
          "back bit for bit")
    print()
    print("| mesh | OBJ file | 3MF file |")
    print("|---|---|---|")
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        for label, v, t in writers:
            cells = []
            for ext, writer in (("obj", obj_writer), ("3mf", threemf_writer)):
                path = os.path.join(tmp, f"w.{ext}")
                item = MeshItem("torus", TriMesh(v, t))

                def run(path=path, writer=writer, item=item):
                    with open(path, "wb") as fh:
                        writer([item])(fh)
                    return os.path.getsize(path)

                wall, cpu, nbytes = best(run, args.repeat)
                check_read_back(path, ext, v, t)
                cells.append(f"{wall:.2f} s ({cpu:.2f}), {nbytes / 1e6:.0f} MB")
            print(f"| {label} | " + " | ".join(cells) + " |", flush=True)
    print()
    print(f"load average at the end {os.getloadavg()[0]:.2f} (other processes share the CPUs)")


def check_read_back(path: str, ext: str, v: np.ndarray, t: np.ndarray) -> None:
    """The written file holds v and t exactly, its numbers parsed by float() and int()
    (raises AssertionError otherwise)."""
    if ext == "3mf":
        with zipfile.ZipFile(path) as z:
            model = z.read("3D/3dmodel.model")
        text = b"".join(new_3mf_chunks(v, t))
        assert text in model, "3MF: the model part is not the formatted mesh"
        vertices = text.split(b"</vertices>")[0].split(b"\n")[:-1]
        numbers = [row.split(b'"')[1::2] for row in vertices]
    else:
        with open(path, "rb") as fh:
            lines = fh.read().split(b"\n")
        numbers = [ln.split()[1:] for ln in lines if ln.startswith(b"v ")]
        faces = [ln.split()[1:] for ln in lines if ln.startswith(b"f ")]
        back = np.array([[int(x) for x in f] for f in faces], dtype=np.int64)
        assert np.array_equal(back - 1, t), "OBJ: faces differ"
    back = np.array([[float(x) for x in row] for row in numbers], dtype=np.float64)
    assert np.array_equal(back.view(np.uint64), v.view(np.uint64)), f"{ext}: coordinates differ"


if __name__ == "__main__":
    main()
