"""Mesh writers: STL, OBJ, PLY, 3MF and GLB from float64 triangle meshes (numpy only).

Each writer takes the shapes of one export as a list of `MeshItem` and returns ``fill(fh)``,
which writes the file into a binary file object (`revsub.export.files` makes that atomic).
Formats that hold one mesh (STL, OBJ, PLY) join the items into one; 3MF keeps one named object
per item and GLB one named node per item. Lossless formats (OBJ, PLY, 3MF) keep every float64
bit; STL and GLB store float32, the formats' only precision.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator

import numpy as np

from ..lang.records import record
from ..solid import TriMesh
from .formats import UNITS


@record
class MeshItem:
    """One shape of an export: its name, its triangles, whether it is a closed solid, and the
    limit surface's unit normals (N, 3) float64 at its vertices (None: not known)."""

    name: str
    mesh: TriMesh
    solid: bool = True
    normals: np.ndarray | None = None


def joined(items: list[MeshItem]) -> TriMesh:
    """The items' triangles as one mesh (vertex indices offset)."""
    if len(items) == 1:
        return items[0].mesh
    vs, ts, offset = [], [], 0
    for it in items:
        vs.append(it.mesh.vertices)
        ts.append(it.mesh.triangles + offset)
        offset += it.mesh.vertices.shape[0]
    return TriMesh(np.concatenate(vs), np.concatenate(ts))


def _title(items: list[MeshItem]) -> str:
    return ", ".join(it.name for it in items)


def _unit_normals(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)


#: one binary STL triangle: unit normal, three corners (float32), the zero attribute word
STL_RECORD = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])


def stl_writer(items: list[MeshItem], units: str = "mm"):
    """Binary STL: an 80-byte header, the count, then per triangle a unit normal and 3 vertices
    as float32 (the format's only precision) and a zero attribute word. STL has no units.

    The records are made a block at a time (small enough to stay in the cache) and written as
    they are made. A revolved mesh (`revsub.solid.revolved_layout`) has its corners read as
    slices of its grid rather than gathered by index: the same bytes, faster."""
    from ..solid import revolved_layout

    mesh, name = joined(items), _title(items)

    def fill(fh):
        v, t = mesh.vertices, mesh.triangles
        header = f"binary STL from revsub: {name}".encode("ascii", "replace")[:80]
        fh.write(header.ljust(80, b" "))
        fh.write(struct.pack("<I", t.shape[0]))
        rm = revolved_layout(mesh)
        if rm is not None:
            for block in _stl_grid(mesh, rm):
                fh.write(block)
            return
        step = 1 << 14
        rec = np.zeros(min(step, t.shape[0]), dtype=STL_RECORD)
        for s in range(0, t.shape[0], step):
            tt = t[s : s + step]
            r = rec[: tt.shape[0]]
            r["n"] = _unit_normals(v, tt)
            r["v"] = v[tt]
            fh.write(r)

    return fill


def _stl_grid(mesh: TriMesh, rm) -> Iterator[np.ndarray]:
    """The STL records of a revolved mesh (`RevolvedMesh` rm, whose vertices (N, 3) float64
    and `triangulate` (F, 3) int64 the TriMesh holds), in its triangles' order, a block at a
    time: the pole fans by index, then the body's two triangles per quad, corners from slices
    of `RevolvedMesh.corner_grid`. The normals are those revsub's checks made on the way
    (`revsub.solid` keeps them in ``mesh.memo``), else computed here: both are
    `_unit_normals`' arithmetic operation for operation, so the bytes are the same."""
    v, t = mesh.vertices, mesh.triangles
    G = rm.corner_grid
    n_rows, R = G.shape[1] - 1, G.shape[2] - 1
    P = t.shape[0] - 2 * n_rows * R
    if P:
        fans = np.zeros(P, dtype=STL_RECORD)
        fans["n"] = _unit_normals(v, t[:P])
        fans["v"] = v[t[:P]]
        yield fans
    known = mesh.memo.get("grid", {}).get("normals32")
    k = max(1, (1 << 11) // R)
    rec = np.zeros(k * R, dtype=STL_RECORD)
    buf = np.empty((4, 3, k, R + 3))[..., :R]  # padded off powers of two (cache sets)
    length = np.empty((k, R + 3))[:, :R]
    for tri, corners in enumerate(rm.quad_triangle_corners):
        for i in range(0, n_rows, k):
            kk = min(k, n_rows - i)
            a, b, d = (G[:, i + dr : i + dr + kk, dc : dc + R] for dr, dc in corners)
            r = rec[: kk * R].reshape(kk, R)
            rn, rv = r["n"], r["v"]
            if known is not None:
                first = tri * n_rows * R + i * R
                rn[...] = known[first : first + kk * R].reshape(kk, R, 3)
            else:
                e1, e2, n, tmp = (x[:, :kk] for x in buf)
                ln = length[:kk]
                np.subtract(b, a, out=e1)
                np.subtract(d, a, out=e2)
                for x, y, z in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):  # np.cross's order
                    np.multiply(e1[y], e2[z], out=n[x])
                    n[x] -= np.multiply(e1[z], e2[y], out=tmp[0])
                np.einsum("i...,i...->...", n, n, out=ln)  # np.linalg.norm's sum, its order
                np.sqrt(ln, out=ln)
                ln[ln == 0] = 1.0
                for x in range(3):
                    rn[..., x] = np.divide(n[x], ln, out=tmp[x])
            for x in range(3):
                for j, corner in enumerate((a, b, d)):
                    rv[..., j, x] = corner[x]
            yield rec[: kk * R]


def obj_writer(items: list[MeshItem], units: str = "mm"):
    """Wavefront OBJ, lossless: coordinates in their shortest round-trip decimals
    (`revsub.export.text`, formatted by orjson, which reads back bit for bit), 1-based faces."""
    from .text import obj_text_chunks

    mesh, name = joined(items), _title(items)

    def fill(fh):
        for chunk in obj_text_chunks(mesh.vertices, mesh.triangles, name):
            fh.write(chunk)

    return fill


def ply_writer(items: list[MeshItem], units: str = "mm"):
    """Binary little-endian PLY with float64 ("double") vertices, lossless."""
    mesh, name = joined(items), _title(items)

    def fill(fh):
        v, t = mesh.vertices, mesh.triangles
        head = (
            "ply\nformat binary_little_endian 1.0\n"
            f"comment revsub {name}\n"
            f"element vertex {v.shape[0]}\n"
            "property double x\nproperty double y\nproperty double z\n"
            f"element face {t.shape[0]}\n"
            "property list uchar int vertex_indices\nend_header\n"
        )
        fh.write(head.encode("ascii"))
        fh.write(np.ascontiguousarray(v, dtype="<f8").tobytes())
        face = np.zeros(t.shape[0], dtype=[("n", "u1"), ("i", "<i4", 3)])
        face["n"] = 3
        face["i"] = t
        fh.write(face.tobytes())

    return fill


def threemf_writer(items: list[MeshItem], units: str = "mm"):
    """3MF (a zip of XML parts) with the model's units, one named object per item (each a
    build item); coordinates in their shortest round-trip decimals (`revsub.export.text`, see
    `obj_writer`), so the file is lossless. A surface (not closed) is an object of type
    "surface" (3MF core 1.3). ZIP64 only when the model part may pass 2 GiB (the spec prefers
    plain ZIP)."""
    import zipfile
    from xml.sax.saxutils import quoteattr

    from .text import threemf_triangle_chunks, threemf_vertex_chunks

    # an upper estimate of the model part's text (as revsub.build.estimate_bytes)
    text = sum(96 * it.mesh.vertices.shape[0] + 48 * it.mesh.triangles.shape[0] for it in items)

    content_types = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
        '<Default Extension="rels" '
        'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
        '<Default Extension="model" '
        'ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/></Types>'
    )
    rels = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
        '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
        'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/></Relationships>'
    )

    def entry(name):
        # a fixed time (1980-01-01, ZIP's first day) rather than the clock: the same model gives
        # the same bytes (reproducible builds; sweeps compare engines byte for byte)
        zi = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
        zi.compress_type, zi.external_attr = zipfile.ZIP_DEFLATED, 0o600 << 16
        zi._compresslevel = 1  # what ZipFile(compresslevel=1) gives a named entry
        return zi

    def fill(fh):
        with zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as z:
            z.writestr(entry("[Content_Types].xml"), content_types)
            z.writestr(entry("_rels/.rels"), rels)
            with z.open(entry("3D/3dmodel.model"), "w",
                        force_zip64=text > 2**31 - 2**24) as m:
                _fast_deflate(m)
                with _WriterThread(m.write) as write:
                    write(
                        (
                            '<?xml version="1.0" encoding="UTF-8"?>\n'
                            f'<model unit="{UNITS[units].name_3mf}" xml:lang="en-US" '
                            'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
                            '<metadata name="Application">revsub</metadata><resources>'
                        ).encode()
                    )
                    for i, it in enumerate(items, start=1):
                        kind = "model" if it.solid else "surface"
                        write(f'<object id="{i}" type="{kind}" name={quoteattr(it.name)}>'
                              "<mesh><vertices>\n".encode())
                        for chunk in threemf_vertex_chunks(it.mesh.vertices):
                            write(chunk)
                        write(b"</vertices><triangles>\n")
                        for chunk in threemf_triangle_chunks(it.mesh.triangles):
                            write(chunk)
                        write(b"</triangles></mesh></object>")
                    build = "".join(f'<item objectid="{i}"/>' for i in range(1, len(items) + 1))
                    write(f"</resources><build>{build}</build></model>\n".encode())

    return fill


class _WriterThread:
    """``with _WriterThread(write) as put: put(data)…``: ``write(data)`` runs in a thread of its
    own, in order, while the caller makes the next data. zipfile's CRC and the compressors
    release the GIL on big buffers, so a 3MF's deflating overlaps with the formatting of its
    text (which holds it). At most `DEPTH` chunks wait. An error of ``write`` (a full disk) is
    raised in the caller at its next ``put`` or at the end; leaving the block by an exception
    (an interrupt) stops the thread after the write in progress and waits for it, so nothing
    writes to the file once the block is left."""

    DEPTH = 4

    def __init__(self, write):
        import queue
        import threading

        self._write = write
        self._queue = queue.Queue(self.DEPTH)
        self._error: BaseException | None = None
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="revsub-writer", daemon=True)

    def _run(self) -> None:
        while True:
            data = self._queue.get()
            if data is None:
                return
            if self._stop or self._error is not None:
                continue  # drain until the end marker
            try:
                self._write(data)
            except BaseException as exc:  # handed to the caller
                self._error = exc

    def __enter__(self):
        self._thread.start()
        return self._put

    def _put(self, data) -> None:
        if self._error is not None:
            raise self._error
        self._queue.put(data)

    def __exit__(self, kind, exc, tb) -> None:
        if kind is not None:
            self._stop = True
        self._queue.put(None)
        self._thread.join()
        if kind is None and self._error is not None:
            raise self._error


def _fast_deflate(entry) -> None:
    """Give a zip entry being written (zipfile's writer, before its first byte) ISA-L's
    DEFLATE at level 1 in place of zlib's, when the isal package is there: 3× less CPU for a
    slightly smaller stream, still standard DEFLATE that every unzip reads (at 5M triangles
    the model part is ~470 MB of text: zlib took 2.5 s of CPU for it, ISA-L 0.8 s). Without
    isal, or on a zipfile whose writer no longer has its compressor where this expects it,
    zlib's stays."""
    try:
        from isal import isal_zlib
    except ImportError:
        return
    if getattr(entry, "_compressor", None) is not None and entry._file_size == 0:
        entry._compressor = isal_zlib.compressobj(1, isal_zlib.DEFLATED, -15)


def glb_writer(items: list[MeshItem], units: str = "mm"):
    """Binary glTF 2.0, one named node and mesh per item: float32 positions (and the limit
    surface's unit normals when known), uint32 indices. Coordinates stay in model units; a root
    node scales them to metres (glTF's unit) and turns the model's +Z up into glTF's +Y up."""
    import json

    def fill(fh):
        parts, views, accessors, meshes = [], [], [], []
        offset = 0

        def add(data: bytes, target: int) -> int:
            nonlocal offset
            parts.append(data)
            views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data),
                          "target": target})
            offset += (len(data) + 3) // 4 * 4
            return len(views) - 1

        for it in items:
            v = np.ascontiguousarray(it.mesh.vertices, dtype="<f4")
            t = np.ascontiguousarray(it.mesh.triangles, dtype="<u4")
            ti = add(t.tobytes(), 34963)
            vi = add(v.tobytes(), 34962)
            indices = len(accessors)
            accessors.append({"bufferView": ti, "componentType": 5125, "count": int(t.size),
                              "type": "SCALAR"})
            accessors.append({"bufferView": vi, "componentType": 5126,
                              "count": int(v.shape[0]), "type": "VEC3",
                              "min": [float(x) for x in v.min(axis=0)],
                              "max": [float(x) for x in v.max(axis=0)]})
            attributes = {"POSITION": len(accessors) - 1}
            if it.normals is not None:
                ni = add(np.ascontiguousarray(it.normals, dtype="<f4").tobytes(), 34962)
                accessors.append({"bufferView": ni, "componentType": 5126,
                                  "count": int(v.shape[0]), "type": "VEC3"})
                attributes["NORMAL"] = len(accessors) - 1
            meshes.append({"name": it.name, "primitives": [
                {"attributes": attributes, "indices": indices, "mode": 4}]})
        s = float(UNITS[units].metres)
        half = float(np.sqrt(0.5))
        if len(items) == 1:
            nodes = [{"mesh": 0, "name": items[0].name, "scale": [s, s, s],
                      "rotation": [-half, 0.0, 0.0, half]}]
        else:
            nodes = [{"name": "revsub", "scale": [s, s, s], "rotation": [-half, 0.0, 0.0, half],
                      "children": list(range(1, len(items) + 1))}]
            nodes += [{"mesh": i, "name": it.name} for i, it in enumerate(items)]
        doc = {
            "asset": {"version": "2.0", "generator": "revsub"},
            "scene": 0,
            "scenes": [{"nodes": [0]}],
            "nodes": nodes,
            "meshes": meshes,
            "buffers": [{"byteLength": offset}],
            "bufferViews": views,
            "accessors": accessors,
        }
        js = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()
        js += b" " * (-len(js) % 4)
        total = 12 + 8 + len(js) + 8 + offset
        fh.write(struct.pack("<III", 0x46546C67, 2, total))
        fh.write(struct.pack("<II", len(js), 0x4E4F534A))
        fh.write(js)
        fh.write(struct.pack("<II", offset, 0x004E4942))
        for data in parts:
            fh.write(data)
            fh.write(b"\0" * (-len(data) % 4))

    return fill
