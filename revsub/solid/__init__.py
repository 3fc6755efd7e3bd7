"""Triangle meshes of the results and revsub's own checks of them.

A `TriMesh` is vertices (N, 3) float64 and triangles (F, 3) int64, counter-clockwise seen from
outside. `measure` measures what `revsub check` reports: watertightness (every directed edge
paired with exactly one opposite edge), genus from the Euler characteristic, volume, area,
bounding box, plus the defects that would make a slicer or CAD system refuse the mesh
(boundary or non-manifold edges, zero-area triangles, non-finite coordinates).
"""

from __future__ import annotations

import numpy as np

from ..kernel.arrays import sorted_unique
from ..kernel.revolve import RevolvedMesh
from ..lang.records import field, record


@record
class TriMesh:
    vertices: np.ndarray  # (N, 3) float64
    triangles: np.ndarray  # (F, 3) int64, counter-clockwise from outside
    #: the `RevolvedMesh` these are the vertices and `triangulate` of, when they are: the
    #: checks and the STL writer then read its grid (`revolved_layout`) instead of the indices
    layout: RevolvedMesh | None = field(default=None, compare=False, repr=False)
    #: results of passes over the mesh, kept for the next check that needs them
    memo: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_revolved(cls, mesh) -> TriMesh:
        """The triangles of a `revsub.kernel.RevolvedMesh` (quads split 0-2, pole fans); of a
        partial revolve (`revsub.kernel.partial.PartialMesh`), its side and its two flat caps
        (`cap_triangles`)."""
        caps = getattr(mesh, "caps", ())
        if not caps:
            layout = mesh if type(mesh) is RevolvedMesh else None
            return cls(mesh.vertices, mesh.triangulate(), layout)
        return cls(mesh.vertices, np.concatenate([mesh.triangulate(), cap_triangles(mesh)]))


def revolved_layout(mesh: TriMesh) -> RevolvedMesh | None:
    """``mesh.layout`` when the mesh is provably its tensor grid: the same vertex array, the
    very (read-only) triangle array `RevolvedMesh.triangulate` made, and a layout whose edges
    `RevolvedMesh.edge_counts` knows; else None (the general passes run)."""
    rm = mesh.layout
    if (rm is None or mesh.vertices is not rm.vertices or mesh.triangles is not rm.triangulate()
            or mesh.triangles.flags.writeable or rm.edge_counts() is None):
        return None
    return rm


@record
class MeshReport:
    vertices: int
    triangles: int
    watertight: bool
    boundary_edges: int
    nonmanifold_edges: int
    zero_area: int
    finite: bool
    genus: int | None  # None unless watertight
    volume: float
    area: float
    bbox: tuple[tuple[float, float, float], tuple[float, float, float]]


#: triangles per block in the measuring passes: small temporaries stay in the cache and are
#: reused, where whole-mesh temporaries would each cost fresh pages (measured 3x slower here)
_BLOCK = 1 << 16


def _blocks(t: np.ndarray):
    for s in range(0, t.shape[0], _BLOCK):
        yield s, t[s : s + _BLOCK]


def _area_volume(v: np.ndarray, t: np.ndarray, c=None) -> tuple[float, float, int]:
    """(area, signed volume, zero-area triangles) in one blocked pass; volumes about the
    point c (3,) (default: the bounding box's centre)."""
    if c is None:
        c = 0.5 * (v.min(axis=0) + v.max(axis=0)) if v.size else np.zeros(3)
    area = vol = 0.0
    zero = 0
    for _, tt in _blocks(t):
        a, b, d = v[tt[:, 0]] - c, v[tt[:, 1]] - c, v[tt[:, 2]] - c
        cr = np.cross(b - a, d - a)
        ar = np.sqrt(np.einsum("ij,ij->i", cr, cr))
        area += 0.5 * float(ar.sum())
        zero += int((ar == 0).sum())
        vol += float(np.einsum("ij,ij->i", a, np.cross(b, d)).sum())
    return area, vol / 6.0, zero


def _cross(a, b, out, tmp):
    """a × b of coordinate-first arrays (3, ...) into out, as np.cross computes it (the same
    products and differences in the same order: the same bits)."""
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.multiply(a[j], b[k], out=out[i])
        out[i] -= np.multiply(a[k], b[j], out=tmp)
    return out


def _f32_bound(l12: float, step: float) -> float:
    """`_grid_pass`'s bound on the change of a cross product by float32 rounding, for
    l12 = l1 + l2 (its two edges' squared lengths), the same arithmetic as its array form."""
    return (2.0 * 3.0**0.5 * step) * (l12 * 2.0) ** 0.5 + 6.0 * step * step + 5e-13 * l12


def _grid_pass(mesh: TriMesh, rm: RevolvedMesh) -> dict:
    """One pass over the triangles of a revolved mesh (``revolved_layout(mesh) is rm``), their
    corners read as slices of `RevolvedMesh.corner_grid` (the pole fans by index). Kept in
    ``mesh.memo``. Returns a dict: area, volume (signed, about the bounding box's centre),
    zero (triangles of zero area), lo, hi (the bounding box), finite, shortest (the shortest
    edge), step (a float32 rounding step at the largest coordinate) and suspects: the
    triangles (sorted indices) that float32 coordinates might make degenerate — the others
    provably not (see `float32_collapse`); normals32: the body triangles' unit normals
    (2·Q, 3) float32, as `revsub.export.mesh` writes them to STL (from row P of the
    triangles on)."""
    if "grid" in mesh.memo:
        return mesh.memo["grid"]
    v, t = mesh.vertices, mesh.triangles
    lo, hi = v.min(axis=0), v.max(axis=0)  # a NaN or an inf shows in these
    out = {"lo": lo, "hi": hi, "finite": bool(np.isfinite(lo).all() and np.isfinite(hi).all())}
    if not out["finite"]:
        mesh.memo["grid"] = out
        return out
    c = 0.5 * (lo + hi)
    step = max(float(np.abs(lo).max()), float(np.abs(hi).max())) * 2.0**-23
    R = rm.ring.shape[0]
    # area and volume are summed per block of k rows (the blocks' sums added in order, first
    # triangles then second of each block: the same floats for every mesh of a layout); the
    # arithmetic runs over passes of K blocks at once (fewer numpy calls, measured ~15% less)
    k = max(1, (1 << 11) // R)
    K = max(1, (1 << 13) // (k * R))
    # numpy's inner loops run along the last axis: along the R points of a ring when rings
    # are wide, along the rows of a pass when they are narrow (a 100,000-point profile of 4
    # segments: loops of 2,048 rows, not of 4 points; measured 3x faster)
    by_columns = K * k > R
    G = rm.corner_grid_columns if by_columns else rm.corner_grid
    n_rows = G.shape[2 if by_columns else 1] - 1
    P = t.shape[0] - 2 * n_rows * R  # the pole fans come first

    def cells(x, i, kk, dr=0, dc=0):
        """rows i + dr .. i + dr + kk, columns dc .. dc + R of a grid-shaped array x."""
        if by_columns:
            return x[:, dc : dc + R, i + dr : i + dr + kk]
        return x[:, i + dr : i + dr + kk, dc : dc + R]

    area = vol = 0.0
    zero = 0
    shortest2 = np.inf
    suspects = []
    if P:  # the fans, by index as in the general passes
        fa, fv, fz = _area_volume(v, t[:P], c)
        area, vol, zero = fa, 6.0 * fv, fz
        e = v[t[:P]] - v[np.roll(t[:P], 1, axis=1)]
        shortest2 = float(np.einsum("ijk,ijk->ij", e, e).min())
        suspects.append(np.arange(P))  # few: checked exactly
    # every edge of the body's triangles is one of their first two edges, but for the ring
    # edges of one end row (row n_rows for one winding, row 0 for the other): those here
    for row in (0, n_rows):
        ring = G[:, 1:, row] - G[:, :-1, row] if by_columns else G[:, row, 1:] - G[:, row, :-1]
        shortest2 = min(shortest2, float(np.einsum("ij,ij->j", ring, ring).min()))
    # the unit normals as the STL writer computes them (`_unit_normals`), float32, kept for it
    normals = np.empty((2, n_rows * R, 3), dtype=np.float32)
    # scratch rows padded off powers of two (planes 2^n bytes apart share cache sets)
    if by_columns:
        buf = np.empty((6, 3, R, K * k + 3))[..., : K * k]
        sq = np.empty((5, R, K * k + 3))[..., : K * k]
    else:
        buf = np.empty((6, 3, K * k, R + 3))[..., :R]
        sq = np.empty((5, K * k, R + 3))[..., :R]
    cc = c[:, None, None]
    root3 = 3.0**0.5
    (a0, _, d0), (a1, d1, _) = rm.quad_triangle_corners
    # both triangles of a quad start at its corner A and have the diagonal A → D as an edge
    # (the first's second, the second's first): that edge, its square and A − c are computed
    # once per quad, the same values as computed for each triangle
    assert a0 == a1 and d0 == d1
    for i in range(0, n_rows, K * k):
        kk = min(K * k, n_rows - i)
        if by_columns:
            eb, ed, ec, n, ac, tmp = (x[..., :kk] for x in buf)
            nn, lb, ld, lc, bound = (x[..., :kk] for x in sq)
        else:
            eb, ed, ec, n, ac, tmp = (x[:, :kk] for x in buf)
            nn, lb, ld, lc, bound = (x[:kk] for x in sq)
        parts = ([], [])  # per triangle kind: (area, 6·volume) of each block of k rows
        for tri, corners in enumerate(rm.quad_triangle_corners):
            a, b, d = (cells(G, i, kk, dr, dc) for dr, dc in corners)
            if tri == 0:
                e1, e2, l1, l2 = eb, ed, lb, ld
                np.subtract(b, a, out=e1)
                np.subtract(d, a, out=e2)
                np.subtract(a, cc, out=ac)
            else:
                e1, e2, l1, l2 = ed, ec, ld, lc
                np.subtract(d, a, out=e2)
            _cross(e1, e2, n, tmp[0])
            np.einsum("i...,i...->...", n, n, out=nn)
            smallest = float(nn.min())
            np.sqrt(nn, out=bound)
            for j in range(0, kk, k):
                if by_columns:
                    parts[tri].append((0.5 * float(bound[:, j : j + k].sum()),
                                       float(np.vdot(ac[..., j : j + k], n[..., j : j + k]))))
                else:
                    parts[tri].append((0.5 * float(bound[j : j + k].sum()),
                                       float(np.vdot(ac[:, j : j + k], n[:, j : j + k]))))
            if smallest == 0:
                zero += int(np.count_nonzero(nn == 0))
                bound[bound == 0] = 1.0
            nb = normals[tri, i * R : (i + kk) * R].reshape(kk, R, 3)
            if by_columns:
                nb = nb.transpose(1, 0, 2)
            for x in range(3):
                nb[..., x] = np.divide(n[x], bound, out=tmp[x])
            if tri == 0:
                np.einsum("i...,i...->...", e1, e1, out=l1)
                shortest2 = min(shortest2, float(l1.min()))
            np.einsum("i...,i...->...", e2, e2, out=l2)
            shortest2 = min(shortest2, float(l2.min()))
            # float32 moves each coordinate by at most step / 2, so each edge by at most
            # √3·step, and the cross product by at most √3·step·(|e1| + |e2|) + 3·step²
            # (|e1| + |e2| ≤ √(2 (l1 + l2))); twice that plus float64's own rounding (far
            # below 1e-12 |e1||e2|) bounds it safely: a triangle whose |n| is above the bound
            # cannot become degenerate in float32. The bound grows with l1 + l2: tested for
            # the pass's largest first, each triangle only when that fails.
            l12 = np.add(l1, l2, out=bound)
            longest = float(l12.max())
            if smallest > _f32_bound(longest, step) ** 2:
                continue
            np.multiply(l12, 2.0, out=tmp[0])
            np.sqrt(tmp[0], out=tmp[0])
            tmp[0] *= 2.0 * root3 * step
            tmp[0] += 6.0 * step * step
            l12 *= 5e-13
            tmp[0] += l12
            np.multiply(tmp[0], tmp[0], out=bound)
            weak = np.flatnonzero(nn <= bound)
            if weak.size:
                if by_columns:
                    col, row = np.divmod(weak, kk)
                else:
                    row, col = np.divmod(weak, R)
                suspects.append(P + tri * n_rows * R + (i + row) * R + col)
        for (ar0, vo0), (ar1, vo1) in zip(*parts, strict=True):
            area += ar0
            vol += vo0
            area += ar1
            vol += vo1
    out.update(area=area, volume=vol / 6.0, zero=zero, shortest=float(np.sqrt(shortest2)),
               step=step, normals32=normals.reshape(-1, 3),
               suspects=np.sort(np.concatenate(suspects)) if suspects else np.zeros(0, np.int64))
    mesh.memo["grid"] = out
    return out


def edge_report(t: np.ndarray, n: int) -> tuple[int, int, int]:
    """(unpaired directed edges, directed edges used more than once, distinct undirected edges).

    Every directed edge of a closed, consistently oriented 2-manifold appears once and its
    reverse once; an open sheet's boundary edges are unpaired. One sort: each edge is keyed by
    its two vertices, smaller first, with its direction in the lowest bit, so the two uses of an
    edge sort next to each other, forward (bit 0) before backward (bit 1).
    """
    a = t.reshape(-1)
    b = np.roll(t, -1, axis=1).reshape(-1)  # the next corner of each triangle
    key = np.minimum(a, b)
    key *= n
    key += np.maximum(a, b)
    key <<= 1
    key |= a > b
    key.sort()
    und = key >> 1
    starts = np.flatnonzero(np.concatenate([[True], und[1:] != und[:-1]]))
    lengths = np.diff(np.append(starts, key.shape[0]))
    n_edges = int(starts.shape[0])
    single = int((lengths == 1).sum())
    many = lengths > 2
    pair = starts[lengths == 2]
    # a pair must be one forward and one backward use
    same_way = int(((key[pair] & 1) == (key[pair + 1] & 1)).sum())
    unpaired = single + 2 * same_way
    repeated = int(lengths[many].sum()) + same_way
    return unpaired, repeated, n_edges


def measure(mesh: TriMesh) -> MeshReport:
    """What `revsub check` reports of a triangle mesh, and the defects it looks for."""
    v, t = mesh.vertices, mesh.triangles
    n = v.shape[0]
    rm = revolved_layout(mesh)
    grid = _grid_pass(mesh, rm) if rm is not None else None
    if grid is not None and grid["finite"]:
        # a revolved mesh: its edges counted from its layout (proven there), its geometry
        # from one pass over its grid
        unpaired, repeated, n_edges = rm.edge_counts()
        area, volume, zero = grid["area"], grid["volume"], grid["zero"]
        finite = True
        lo, hi = (tuple(float(x) for x in grid[k]) for k in ("lo", "hi"))
    else:
        unpaired, repeated, n_edges = edge_report(t, n)
        area, volume, zero = _area_volume(v, t)
        finite = bool(np.all(np.isfinite(v)))
        lo = tuple(float(x) for x in v.min(axis=0)) if n else (0.0, 0.0, 0.0)
        hi = tuple(float(x) for x in v.max(axis=0)) if n else (0.0, 0.0, 0.0)
    watertight = unpaired == 0 and repeated == 0
    genus = None
    if watertight:
        chi = n - n_edges + t.shape[0]
        genus = (2 - chi) // 2
    return MeshReport(
        vertices=n,
        triangles=int(t.shape[0]),
        watertight=watertight,
        boundary_edges=unpaired,
        nonmanifold_edges=repeated,
        zero_area=zero,
        finite=finite,
        genus=genus,
        volume=volume if watertight else float("nan"),
        area=area,
        bbox=(lo, hi),
    )


def float32_collapse(mesh: TriMesh) -> int:
    """How many triangles float32 coordinates (STL, GLB) would break: triangles whose rounded
    corners coincide or lie on a line, and triangles of distinct vertices that round to one.

    A fast bound first: no two vertices closer than 4 float32 rounding steps at the mesh's
    largest coordinate can meet when rounded, and the nearest vertices of revsub's meshes are
    joined by an edge (quads are split along a diagonal), so when every edge is longer than
    that only the area test remains.
    """
    v, t = mesh.vertices, mesh.triangles
    if not t.shape[0]:
        return 0
    rm = revolved_layout(mesh)
    grid = _grid_pass(mesh, rm) if rm is not None else None
    if grid is not None and grid["finite"]:
        # a revolved mesh: only the triangles too small for the bound of `_grid_pass`
        # are rounded and tested; every other one provably keeps its area in float32
        step, shortest = grid["step"], grid["shortest"]
        tt = t[grid["suspects"]]
        used = sorted_unique(tt.ravel())
        v32 = v[used].astype(np.float32).astype(np.float64)
        tt = np.searchsorted(used, tt)
        a, b, c = v32[tt[:, 0]], v32[tt[:, 1]], v32[tt[:, 2]]
        bad = int((~np.any(np.cross(b - a, c - a) != 0, axis=1)).sum()) if tt.size else 0
    else:
        step = float(np.abs(v).max()) * 2.0**-23  # a float32 ulp at the largest coordinate
        v32 = v.astype(np.float32).astype(np.float64)
        bad = 0
        shortest = np.inf
        for _, tt in _blocks(t):
            a, b, c = v32[tt[:, 0]], v32[tt[:, 1]], v32[tt[:, 2]]
            cr = np.cross(b - a, c - a)
            bad += int((~np.any(cr != 0, axis=1)).sum())
            e = v[tt] - v[np.roll(tt, 1, axis=1)]
            shortest = min(shortest, float(np.sqrt(np.einsum("ijk,ijk->ij", e, e).min())))
    if bad or shortest > 4.0 * step:
        return bad
    v32 = v.astype(np.float32).astype(np.float64)
    # near the limit: count the vertices that round onto another one
    order = np.lexsort(v32.T[::-1])
    s = v32[order]
    same = np.all(s[1:] == s[:-1], axis=1)
    return int(same.sum())


class InvalidMesh(Exception):
    """revsub's own checks (or manifold3d) found a defect: a bug or a degenerate model."""


def check_result(mesh: TriMesh, *, solid: bool, genus: int | None,
                 size: tuple[int, int] | None):
    """revsub's checks of a result before it is handed on; raises InvalidMesh naming each defect.

    Solids: every directed edge paired with exactly one opposite edge, genus ``genus`` from
    the Euler characteristic, positive volume. Every result: no zero-area triangle, no
    non-finite coordinate, vertex and triangle counts equal to ``size``, the prediction made
    from topology before any geometry (None: a boolean's result, which is not predicted).
    Returns the MeshReport.
    """
    return check_report(measure(mesh), solid=solid, genus=genus, size=size)


def check_report(rep: MeshReport, *, solid: bool, genus: int | None,
                 size: tuple[int, int] | None) -> MeshReport:
    """`check_result` on a MeshReport already measured. Raises InvalidMesh."""
    problems = []
    if size is not None and (rep.vertices, rep.triangles) != tuple(size):
        problems.append(f"{rep.vertices} vertices and {rep.triangles} triangles, predicted "
                        f"{size[0]} and {size[1]}")
    if not rep.finite:
        problems.append("non-finite coordinates")
    if rep.zero_area:
        problems.append(f"{rep.zero_area} zero-area triangles")
    if rep.nonmanifold_edges:
        problems.append(f"{rep.nonmanifold_edges} directed edges used more than once")
    if solid:
        if not rep.watertight:
            problems.append(f"{rep.boundary_edges} unpaired edges (not watertight)")
        elif genus is not None and rep.genus != genus:
            problems.append(f"genus {rep.genus}, expected {genus}")
        if rep.watertight and not rep.volume > 0:
            problems.append(f"volume {rep.volume} (not outward)")
    if problems:
        raise InvalidMesh("; ".join(problems))
    return rep


#: manifold3d's status codes by name (a status this version does not name is still reported)
_STATUS_TEXT = {
    "NoError": "no error",
    "NonFiniteVertex": "a vertex is not finite",
    "NotManifold": "the mesh is not a closed 2-manifold",
    "VertexOutOfBounds": "a triangle refers to a missing vertex",
    "PropertiesWrongLength": "wrong vertex property length",
    "MissingPositionProperties": "vertex positions missing",
    "MergeVectorsDifferentLengths": "merge vectors differ in length",
    "MergeIndexOutOfBounds": "merge index out of bounds",
    "TransformWrongLength": "wrong transform length",
    "RunIndexWrongLength": "wrong run index length",
    "FaceIDWrongLength": "wrong face id length",
    "InvalidConstruction": "invalid construction",
    "ResultTooLarge": "the result is too large",
}


def status_text(status) -> str:
    name = getattr(status, "name", str(status))
    return _STATUS_TEXT.get(name, f"manifold3d status {name}")


def to_manifold(mesh: TriMesh, *, genus: int):
    """A `manifold3d.Manifold` built from the float64 `Mesh64` (the float32 `Mesh` would round
    the coordinates), checked: status NoError, not empty, positive volume, the given genus and
    the triangle count it was given (manifold collapsed nothing). Raises InvalidMesh."""
    import manifold3d

    m64 = manifold3d.Mesh64(
        np.ascontiguousarray(mesh.vertices, dtype=np.float64),
        np.ascontiguousarray(mesh.triangles, dtype=np.uint64),
    )
    man = manifold3d.Manifold(m64)
    status = man.status()
    if getattr(status, "name", None) != "NoError":
        raise InvalidMesh(f"manifold3d refused the mesh: {status_text(status)}")
    problems = []
    if man.is_empty():
        problems.append("it is empty")
    if not man.volume() > 0:
        problems.append(f"volume {man.volume()}")
    if man.genus() != genus:
        problems.append(f"genus {man.genus()}, expected {genus}")
    if man.num_tri() != mesh.triangles.shape[0]:
        problems.append(f"{man.num_tri()} triangles kept of {mesh.triangles.shape[0]}")
    if problems:
        raise InvalidMesh("manifold3d: " + "; ".join(problems))
    return man


def confirm_solid(mesh: TriMesh, *, genus: int):
    """What ``revsub check`` asks of a solid beyond `check_result`: manifold3d's acceptance
    (`to_manifold`), unless `revolved_layout` proves everything that construction checks.

    manifold3d's constructor from a `Mesh64` checks that the coordinates are finite, that
    every index names a vertex and that every halfedge is paired with one opposite halfedge;
    `to_manifold` then reads back its genus, volume and triangle count. For a mesh whose
    triangles are its `RevolvedMesh`'s own (``revolved_layout(mesh)`` not None) each of these
    is already established by `check_result`: the pairing and the edge count from the grid
    (`RevolvedMesh.edge_counts`, proven for the layouts it answers for, and compared with the
    edge sort on every small layout by tests/test_revolve.py), hence the genus from the Euler
    characteristic; indices in range by construction; finiteness, the positive volume and no
    zero-area triangle from the grid pass; and nothing is collapsed, since nothing is merged.
    So such a mesh is not handed to manifold3d again (on a 100,000-point profile's 800,000
    triangles that construction alone took 1.1 s of the 4 s of ``revsub check``); every other
    solid mesh (partial revolves with their caps, walls) is. The tests still build the
    Manifold of every example and of every property-test solid (tests/test_examples.py,
    tests/test_fuzz.py), so the proof and manifold3d are held to the same answer.
    Returns the Manifold, or None where it was not needed. Raises InvalidMesh."""
    if revolved_layout(mesh) is not None:
        return None
    return to_manifold(mesh, genus=genus)


# -- booleans and placements (contract 7.3) ----------------------------------------------------


def place(mesh: TriMesh, normals: np.ndarray | None, matrix: np.ndarray):
    """``mesh`` under the affine map ``matrix`` (4, 4) float64: vertices (N, 3) float64 mapped
    once; unit normals (N, 3) by the inverse transpose, renormalised; triangles reversed when
    the map turns space inside out (a mirror, a negative scale), so they stay counter-clockwise
    from outside. Returns (TriMesh, normals or None)."""
    if np.array_equal(matrix, np.eye(4)):  # not placed: the same arrays
        return mesh, normals
    a = matrix[:3, :3]
    v = mesh.vertices @ a.T + matrix[:3, 3]
    t = mesh.triangles if np.linalg.det(a) > 0 else mesh.triangles[:, ::-1].copy()
    n = None
    if normals is not None:
        n = normals @ np.linalg.inv(a)  # (A^-T n) for every row n
        n /= np.linalg.norm(n, axis=1, keepdims=True)
    return TriMesh(v, t), n


def solid_of(mesh: TriMesh, normals: np.ndarray | None = None):
    """A `manifold3d.Manifold` from the float64 `Mesh64` (never the float32 `Mesh`), the unit
    normals (N, 3) carried as vertex properties 3-5 through the booleans (manifold3d keeps a
    kept vertex's properties and interpolates those of new vertices). Raises InvalidMesh when
    manifold3d refuses the mesh."""
    import manifold3d

    v = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    props = v if normals is None else np.ascontiguousarray(np.hstack([v, normals]))
    man = manifold3d.Manifold(
        manifold3d.Mesh64(props, np.ascontiguousarray(mesh.triangles, dtype=np.uint64)))
    status = man.status()
    if getattr(status, "name", None) != "NoError":
        raise InvalidMesh(f"manifold3d refused the mesh: {status_text(status)}")
    return man


def operand_checks(man, mesh: TriMesh, *, genus: int | None,
                   size: tuple[int, int] | None) -> None:
    """`check_result`'s checks of a solid's mesh, those manifold3d's construction of it does
    not make read from the Manifold that `solid_of` built (the construction already refused a
    mesh that is not a closed, consistently oriented 2-manifold or has a non-finite vertex, so
    the edge pass of `measure` is not repeated): vertex and triangle counts equal to ``size``
    and every triangle kept, no zero-area triangle (manifold3d keeps them: measured here, as
    `measure` does), genus ``genus``, positive volume. Raises InvalidMesh."""
    problems = []
    counts = (int(mesh.vertices.shape[0]), int(mesh.triangles.shape[0]))
    if size is not None and counts != tuple(size):
        problems.append(f"{counts[0]} vertices and {counts[1]} triangles, predicted {size[0]} "
                        f"and {size[1]}")
    if man.num_tri() != counts[1]:
        problems.append(f"manifold3d kept {man.num_tri()} triangles of {counts[1]}")
    zero = _area_volume(mesh.vertices, mesh.triangles)[2]
    if zero:
        problems.append(f"{zero} zero-area triangles")
    if genus is not None and man.genus() != genus:
        problems.append(f"genus {man.genus()}, expected {genus}")
    if not man.volume() > 0:
        problems.append(f"volume {man.volume()} (not outward)")
    if problems:
        raise InvalidMesh("; ".join(problems))


def boolean(parts, op: str):
    """The ``op`` ("union" | "difference" | "intersection") of Manifolds ``parts``, left to
    right (a − b − c: b and c taken from a), by manifold3d's exact-predicate booleans."""
    import manifold3d

    kind = {"union": manifold3d.OpType.Add, "difference": manifold3d.OpType.Subtract,
            "intersection": manifold3d.OpType.Intersect}[op]
    if len(parts) == 2:
        a, b = parts
        return a + b if op == "union" else a - b if op == "difference" else a ^ b
    return manifold3d.Manifold.batch_boolean(list(parts), kind)


def is_empty(man) -> bool:
    return bool(man.is_empty()) or man.num_tri() == 0


def mesh_of(man):
    """(TriMesh, unit normals (N, 3) float64 or None, genus as manifold3d reports it) of a
    Manifold, read back as float64 (`to_mesh64`)."""
    m = man.to_mesh64()
    props = np.asarray(m.vert_properties, dtype=np.float64)
    tri = np.asarray(m.tri_verts, dtype=np.int64)
    # a vertex whose properties differ on two sides (the normals of two surfaces meeting at an
    # intersection curve) comes out once per side; manifold3d's merge vectors name the copies
    # of one position, which are welded back here (the weld keeps one side's normal)
    src = np.asarray(m.merge_from_vert, dtype=np.int64)
    if src.size:
        remap = np.arange(props.shape[0])
        remap[src] = np.asarray(m.merge_to_vert, dtype=np.int64)
        tri = remap[tri]
        used = np.zeros(props.shape[0], dtype=bool)
        used[tri.reshape(-1)] = True
        index = np.cumsum(used) - 1
        props, tri = props[used], index[tri]
    normals = None
    if props.shape[1] >= 6:
        normals = np.ascontiguousarray(props[:, 3:6])
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        normals /= np.where(length > 0, length, 1.0)  # interpolated ones are not unit
    return TriMesh(np.ascontiguousarray(props[:, :3]), tri), normals, int(man.genus())


def bodies(mesh: TriMesh, *, solid: bool = True) -> int:
    """The bodies of a mesh: its connected components (vertices joined by triangle edges);
    for a solid only those that enclose positive volume, since a cavity's inward-facing shell
    (a hollow ball: two components) belongs to the body around it. Components by union-find,
    vectorised: each edge's larger root hooked onto its smaller, paths compressed, until no
    edge joins two roots."""
    n = mesh.vertices.shape[0]
    t = mesh.triangles
    if not t.shape[0]:
        return 0
    if revolved_layout(mesh) is not None:
        # a revolved grid is one connected piece: its rings are cycles joined row to row by
        # the quads (and the fans); a solid's encloses positive volume (check_result)
        return 1
    used = np.zeros(n, dtype=bool)
    used[t.reshape(-1)] = True
    a = np.concatenate([t[:, 0], t[:, 1]])
    b = np.concatenate([t[:, 1], t[:, 2]])
    parent = np.arange(n)
    while True:
        ra, rb = parent[a], parent[b]
        differ = ra != rb
        if not differ.any():
            break
        lo, hi = np.minimum(ra[differ], rb[differ]), np.maximum(ra[differ], rb[differ])
        np.minimum.at(parent, hi, lo)
        while True:  # compress every path to its root
            nxt = parent[parent]
            if np.array_equal(nxt, parent):
                break
            parent = nxt
    if not solid:
        return int(sorted_unique(parent[used]).shape[0])
    v = mesh.vertices - mesh.vertices.mean(axis=0)
    six = np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]]))
    labels, comp = np.unique(parent[t[:, 0]], return_inverse=True)
    volume = np.bincount(comp, weights=six, minlength=labels.shape[0])
    return int((volume > 0).sum())


def cap_triangles(mesh) -> np.ndarray:
    """The flat caps of a partial revolve as triangles (F, 3) int64, counter-clockwise from
    outside: each cap's polygon (the profile's region in (x, z), a simple polygon: the model
    checks that the limit profile does not cross itself) triangulated by manifold3d's polygon
    triangulation, without new vertices (P − 2 triangles), then turned to face its outward
    normal."""
    import manifold3d

    pts = np.ascontiguousarray(mesh.cap_points, dtype=np.float64)
    x, z = pts[:, 0], pts[:, 1]
    ccw = float(np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1))) > 0
    order = np.arange(pts.shape[0]) if ccw else np.arange(pts.shape[0])[::-1]
    local = np.asarray(manifold3d.triangulate([pts[order]]), dtype=np.int64)
    local = order[local]  # indices into the profile's order, counter-clockwise in (x, z)
    out = []
    v = mesh.vertices
    for cap, normal in zip(mesh.caps, mesh.cap_normals, strict=True):
        tri = cap[local]
        cr = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]]).sum(axis=0)
        out.append(tri if float(cr @ normal) > 0 else tri[:, ::-1])
    return np.ascontiguousarray(np.concatenate(out))
