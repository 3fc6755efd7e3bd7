"""Pictures: a shaded render of a shape (numpy only) and a plot of the profiles (matplotlib).

`render` is a small software rasteriser. The limit mesh is projected orthographically (views
``iso``, ``front`` looking along +y with z up, ``top`` looking down −z) and fitted into the image
with a margin; triangles are rasterised in chunks: each triangle's bounding box of pixel centres
is enumerated, the affine barycentric coordinates decide which centres lie inside, and the
depth test keeps, per pixel, the nearest candidate (``np.minimum.at`` on a float32 depth
buffer, then the candidates that equal the minimum write their triangle and barycentrics). The
shading is deferred: once every triangle is in, each covered pixel interpolates the limit
surface's normals of its triangle (a smooth look at any level), lit by two directional lights,
ambient and a Blinn–Phong highlight. Solids are back-face culled; surfaces are open sheets whose
back side is shaded with the flipped normal in a warmer tone, so the inside of a shade reads as
the inside. The picture is rendered at twice the size and averaged 2×2 (anti-aliasing) when
that stays under `SUPERSAMPLE_PIXELS`. The control cage is drawn on top: thin dark lines where
they are in front of the surface (depth-tested with a small bias), faint where it hides them.

Memory is bounded by the chunking: at most `CANDIDATES` pixel candidates (≈ 100 B each) and
`TRIANGLES` triangles (≈ 200 B each) are in flight, besides the mesh itself and ≈ 17 B per
(supersampled) pixel of buffers. The PNG is written here too (zlib, struct), atomically.
"""

from __future__ import annotations

import operator
import struct
import zlib

import numpy as np

from .export import MissingDependency, write_atomic

VIEWS = ("iso", "front", "top")
#: the most profiles `plot_profile` draws in one picture, and the most points of all its lines
MAX_PLOT_PROFILES = 24
MAX_PLOT_POINTS = 1_000_000
#: the most cage edges `render --cage` draws
MAX_CAGE_EDGES = 200_000
#: the largest picture side, and the most pixels of one picture
MAX_SIDE = 8192
MAX_PIXELS = 16_777_216
MIN_SIDE = 16
#: supersample 2× while the supersampled picture has at most this many pixels (1920 × 1080 does)
SUPERSAMPLE_PIXELS = 10_000_000
#: pixel candidates and triangles processed at once (memory bound, not speed: see module doc)
CANDIDATES = 1 << 20
TRIANGLES = 1 << 17
MARGIN = 0.06  # of the shorter side, on every side

BACKGROUND_TOP = np.array([1.0, 1.0, 1.0])
BACKGROUND_BOTTOM = np.array([0.84, 0.87, 0.92])
MATERIAL = np.array([0.66, 0.73, 0.85])  # light grey-blue
BACK_MATERIAL = np.array([0.88, 0.78, 0.64])  # the back side of a surface: warmer
CAGE_COLOUR = np.array([0.10, 0.12, 0.20])
CAGE_ALPHA, CAGE_HIDDEN_ALPHA = 0.85, 0.2
AMBIENT = 0.25
# (direction in view coordinates: right, up, towards the viewer; intensity)
LIGHTS = (((-0.45, 0.65, 0.62), 0.68), ((0.7, -0.25, 0.45), 0.28))
SPECULAR, SHININESS = 0.22, 48.0


# ---------------------------------------------------------------------------------------------
# Views and checks
# ---------------------------------------------------------------------------------------------


def view_basis(view: str) -> np.ndarray:
    """The rows (right, up, towards the viewer) of the view's rotation, (3, 3) float64.

    ``front`` looks along +y with z up, ``top`` looks down −z with y up, ``iso`` looks along
    (−1, 1, −1) (from +x, −y, +z) with z up.
    """
    if view == "front":
        return np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    if view == "top":
        return np.eye(3)
    if view == "iso":
        toward = np.array([1.0, -1.0, 1.0]) / np.sqrt(3.0)
        right = np.cross([0.0, 0.0, 1.0], toward)
        right /= np.linalg.norm(right)
        return np.stack([right, np.cross(toward, right), toward])
    raise ValueError(f"unknown view {view!r}; the views are {', '.join(VIEWS)}")


def check_size(size) -> tuple[int, int]:
    """(width, height) as whole numbers of pixels, each MIN_SIDE..MAX_SIDE, at most MAX_PIXELS."""
    try:
        w, h = size
        if isinstance(w, bool) or isinstance(h, bool):
            raise TypeError
        w, h = operator.index(w), operator.index(h)
    except (TypeError, ValueError):
        raise ValueError(
            f"size must be (width, height) in whole pixels, got {size!r}"
        ) from None
    for what, v in (("width", w), ("height", h)):
        if not MIN_SIDE <= v <= MAX_SIDE:
            raise ValueError(f"the {what} must be {MIN_SIDE} to {MAX_SIDE} pixels, got {v}")
    if w * h > MAX_PIXELS:
        raise ValueError(f"{w} x {h} is over the limit of {MAX_PIXELS:,} pixels")
    return w, h


# ---------------------------------------------------------------------------------------------
# The control cage
# ---------------------------------------------------------------------------------------------


def check_cage(shape) -> None:
    """Refuse a cage overlay of more than MAX_CAGE_EDGES edges (ValueError), before building
    it: about two edges per control point and copy around the axis."""
    edges = 2 * shape.profile.points.shape[0] * shape.segments
    if edges > MAX_CAGE_EDGES:
        raise ValueError(f"the control cage has about {edges:,} edges, over the "
                         f"{MAX_CAGE_EDGES:,} that render draws: leave out --cage")


def cage_segments(shape) -> np.ndarray:
    """The control cage's edges as segments (E, 2, 3) float64, zero-length ones dropped.

    `revsub.kernel.revolution_cage` where it exists; otherwise (``ends extend``, or the π-revolve
    with fewer than 6 segments) the same thing built here: the M copies of the profile polygon,
    copy i turned by 2πi/M with x scaled by c = β/sin β, β = 2π/M (eq. 16), joined along the
    profile and around the axis. (The π-revolve's mirrored half of copy i is copy i + M/2.)
    """
    from .kernel import revolution_cage

    prof = shape.profile
    M = shape.segments
    if prof.pieces is not None:  # a chain: each piece's own polygon, its copies around the axis
        from .kernel.chain import piece_polygon

        parts = []
        for pc in prof.pieces:
            poly, _, rule, start, stop = piece_polygon(pc)
            if rule == "interpolate":
                poly = poly[start:stop]
            parts.append(_copies_segments(poly, M, closed=False))
        seg = np.concatenate(parts)
        length = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
        return seg[length > 1e-12 * max(float(np.abs(seg).max(initial=0.0)), 1e-300)]
    pi_revolve = prof.kind == "axis" and shape.poles == "pi"
    if not (prof.kind == "open" and shape.ends == "extend") and not (pi_revolve and M < 6):
        verts, quads, _ = revolution_cage(
            prof.points, prof.tensions, M, kind=prof.kind, poles=shape.poles
        )
        edges = np.concatenate([quads[:, [k, (k + 1) % 4]] for k in range(4)])
        edges = np.unique(np.sort(edges, axis=1), axis=0)
        seg = verts[edges]
    else:
        seg = _copies_segments(prof.points, M, closed=prof.kind == "closed")
    length = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    return seg[length > 1e-12 * max(float(np.abs(seg).max(initial=0.0)), 1e-300)]


def _copies_segments(points: np.ndarray, M: int, *, closed: bool) -> np.ndarray:
    beta = 2.0 * np.pi / M
    c = beta / np.sin(beta)
    ang = beta * np.arange(M)
    n = points.shape[0]
    pos = np.empty((M, n, 3))
    pos[..., 0] = c * points[None, :, 0] * np.cos(ang)[:, None]
    pos[..., 1] = c * points[None, :, 0] * np.sin(ang)[:, None]
    pos[..., 2] = points[None, :, 1]
    j = np.arange(n if closed else n - 1)
    along = np.stack([pos[:, j], pos[:, (j + 1) % n]], axis=2).reshape(-1, 2, 3)
    around = np.stack([pos, np.roll(pos, -1, axis=0)], axis=2).reshape(-1, 2, 3)
    return np.concatenate([along, around])


# ---------------------------------------------------------------------------------------------
# Rasterising
# ---------------------------------------------------------------------------------------------


def _mesh_arrays(shape, mesh):
    """(vertices, unit normals, triangles) of a RevolvedMesh-like object (or a TriMesh)."""
    if mesh is None and not hasattr(shape, "mesh"):  # a shape expression: built by a Run
        raise ValueError(f"'{shape.name}' is a shape expression: pass its mesh "
                         "(revsub.build.Run.result(name).mesh)")
    if mesh is None:
        mesh = shape.mesh()
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = mesh.triangulate() if hasattr(mesh, "triangulate") else mesh.triangles  # a TriMesh
    f = np.asarray(f, dtype=np.int64)
    n = getattr(mesh, "normals", None)
    if n is None:  # area-weighted vertex normals
        fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        n = np.zeros_like(v)
        for k in range(3):
            np.add.at(n, f[:, k], fn)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    return v, np.asarray(n, dtype=np.float64), f


class _Frame:
    """Buffers of one (supersampled) picture and the map from view coordinates to pixels."""

    def __init__(self, width: int, height: int, lo, hi, dlo: float, dhi: float):
        self.W, self.H = width, height
        margin = MARGIN * min(width, height)
        extent = np.maximum(hi - lo, 1e-12 * max(float(np.abs(hi).max()), 1.0))
        self.scale = float(min((width - 2 * margin) / extent[0], (height - 2 * margin) / extent[1]))
        self.centre = (lo + hi) / 2.0
        self.dlo, self.drange = dlo, max(dhi - dlo, 1e-300)
        n = width * height
        self.depth = np.full(n, np.inf, dtype=np.float32)
        self.tri = np.full(n, -1, dtype=np.int32)
        self.b1 = np.zeros(n, dtype=np.float32)
        self.b2 = np.zeros(n, dtype=np.float32)
        self.back = np.zeros(n, dtype=bool)

    def project(self, p: np.ndarray):
        """View coordinates (…, 3) → pixel x, pixel y (down), depth in [0, 1] (0 nearest)."""
        x = (p[..., 0] - self.centre[0]) * self.scale + self.W / 2.0
        y = self.H / 2.0 - (p[..., 1] - self.centre[1]) * self.scale
        d = (self.dlo + self.drange - p[..., 2]) / self.drange
        return x, y, d


def _rasterise(frame: _Frame, X, Y, D, faces: np.ndarray, *, cull: bool) -> None:
    """Rasterise the triangles ``faces`` (F, 3) of the projected vertices X, Y, D into frame."""
    W, H = frame.W, frame.H
    for s in range(0, faces.shape[0], TRIANGLES):
        f = faces[s : s + TRIANGLES]
        x0, x1, x2 = X[f[:, 0]], X[f[:, 1]], X[f[:, 2]]
        y0, y1, y2 = Y[f[:, 0]], Y[f[:, 1]], Y[f[:, 2]]
        e1x, e1y, e2x, e2y = x1 - x0, y1 - y0, x2 - x0, y2 - y0
        area = e1x * e2y - e1y * e2x  # < 0: counter-clockwise on screen (y down), front facing
        xmin = np.maximum(np.ceil(np.minimum(np.minimum(x0, x1), x2) - 0.5), 0)
        xmax = np.minimum(np.floor(np.maximum(np.maximum(x0, x1), x2) - 0.5), W - 1)
        ymin = np.maximum(np.ceil(np.minimum(np.minimum(y0, y1), y2) - 0.5), 0)
        ymax = np.minimum(np.floor(np.maximum(np.maximum(y0, y1), y2) - 0.5), H - 1)
        w = (xmax - xmin + 1).astype(np.int64)
        h = (ymax - ymin + 1).astype(np.int64)
        keep = (w > 0) & (h > 0) & ((area < -1e-12) if cull else (np.abs(area) > 1e-12))
        idx = np.flatnonzero(keep)
        if not idx.size:
            continue
        w, h, area = w[idx], h[idx], area[idx]
        inv = 1.0 / area
        # the affine barycentrics b1, b2 and the depth, at the box's first pixel centre (c*)
        # and per pixel step in x (a*) and y (b*)
        ox, oy = xmin[idx] + 0.5 - x0[idx], ymin[idx] + 0.5 - y0[idx]
        a1, bb1 = e2y[idx] * inv, -e2x[idx] * inv
        a2, bb2 = -e1y[idx] * inv, e1x[idx] * inv
        c1, c2 = ox * a1 + oy * bb1, ox * a2 + oy * bb2
        d0 = D[f[idx, 0]]
        dd1, dd2 = D[f[idx, 1]] - d0, D[f[idx, 2]] - d0
        az, bz = a1 * dd1 + a2 * dd2, bb1 * dd1 + bb2 * dd2
        cz = d0 + c1 * dd1 + c2 * dd2
        base = ymin[idx].astype(np.int64) * W + xmin[idx].astype(np.int64)
        back = area > 0
        gid = (idx + s).astype(np.int32)
        per = (a1, bb1, c1, a2, bb2, c2, az, bz, cz, w, base, back, gid)
        _candidates(frame, w * h, per)


def _candidates(frame: _Frame, count: np.ndarray, per) -> None:
    """Test the pixel candidates of a chunk of triangles, at most CANDIDATES at a time (a big
    triangle's box is split between rounds like any other run of candidates)."""
    a1, bb1, c1, a2, bb2, c2, az, bz, cz, w, base, back, gid = per
    W = frame.W
    cum = np.cumsum(count)
    start = cum - count
    total = int(cum[-1])
    eps = 1e-7
    for g0 in range(0, total, CANDIDATES):
        g1 = min(g0 + CANDIDATES, total)
        t0 = int(np.searchsorted(cum, g0, side="right"))
        t1 = int(np.searchsorted(cum, g1 - 1, side="right")) + 1
        lo = np.maximum(start[t0:t1], g0)
        hi = np.minimum(cum[t0:t1], g1)
        t = np.repeat(np.arange(t0, t1), hi - lo)
        k = np.arange(g0, g1, dtype=np.int64) - start[t]
        wt = w[t]
        ly = k // wt
        lx = k - ly * wt
        fx, fy = lx.astype(np.float64), ly.astype(np.float64)
        b1 = c1[t] + a1[t] * fx + bb1[t] * fy
        b2 = c2[t] + a2[t] * fx + bb2[t] * fy
        inside = (b1 >= -eps) & (b2 >= -eps) & (b1 + b2 <= 1.0 + eps)
        sel = np.flatnonzero(inside)
        if not sel.size:
            continue
        t, b1, b2 = t[sel], b1[sel], b2[sel]
        fx, fy = fx[sel], fy[sel]
        z = (cz[t] + az[t] * fx + bz[t] * fy).astype(np.float32)
        p = base[t] + ly[sel] * W + lx[sel]
        np.minimum.at(frame.depth, p, z)
        win = np.flatnonzero(z <= frame.depth[p])
        p, t = p[win], t[win]
        frame.tri[p] = gid[t]
        frame.b1[p] = b1[win]
        frame.b2[p] = b2[win]
        frame.back[p] = back[t]


def _shade(frame: _Frame, normals_view: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The picture as three colour planes (3, H·W) float32 in [0, 1]: the background gradient
    and the shaded surface (deferred: one interpolated normal per covered pixel)."""
    W, H = frame.W, frame.H
    t = np.linspace(0.0, 1.0, H, dtype=np.float32)[:, None]
    img = np.empty((3, H, W), dtype=np.float32)
    for c in range(3):
        img[c] = BACKGROUND_TOP[c] * (1.0 - t) + BACKGROUND_BOTTOM[c] * t
    img = img.reshape(3, -1)
    covered = np.flatnonzero(frame.tri >= 0)
    lights = [(np.asarray(d) / np.linalg.norm(d), k) for d, k in LIGHTS]
    half = lights[0][0] + np.array([0.0, 0.0, 1.0])
    half /= np.linalg.norm(half)
    comps = [np.ascontiguousarray(normals_view[:, c], dtype=np.float32) for c in range(3)]
    step = 1 << 19
    for s in range(0, covered.size, step):
        px = covered[s : s + step]
        f = faces[frame.tri[px]]
        f0, f1, f2 = f[:, 0], f[:, 1], f[:, 2]
        w1, w2 = frame.b1[px], frame.b2[px]
        w0 = 1.0 - w1 - w2
        # the side seen: the back of a surface is lit with the flipped normal
        sign = np.where(frame.back[px], np.float32(-1.0), np.float32(1.0))
        n = [(w0 * a[f0] + w1 * a[f1] + w2 * a[f2]) * sign for a in comps]
        inv = 1.0 / np.maximum(np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1e-30)
        n = [a * inv for a in n]
        light = np.full(px.size, AMBIENT, dtype=np.float32)
        for d, k in lights:
            light += np.float32(k) * np.maximum(n[0] * d[0] + n[1] * d[1] + n[2] * d[2], 0.0)
        cos_h = np.maximum(n[0] * half[0] + n[1] * half[1] + n[2] * half[2], 0.0)
        spec = np.float32(SPECULAR) * cos_h**SHININESS
        back = frame.back[px]
        for c in range(3):
            base = np.where(back, np.float32(BACK_MATERIAL[c]), np.float32(MATERIAL[c]))
            img[c, px] = np.minimum(base * light + spec, 1.0)
    return img


def _draw_segments(img: np.ndarray, frame: _Frame, seg_view: np.ndarray, ss: int) -> None:
    """Overlay segments (E, 2, 3) in view coordinates: dark where they are in front of the
    surface (depth within a small bias), faint where it hides them; ``ss`` pixels wide."""
    if not seg_view.shape[0]:
        return
    W, H = frame.W, frame.H
    x, y, d = frame.project(seg_view)
    length = np.hypot(x[:, 1] - x[:, 0], y[:, 1] - y[:, 0])
    count = np.ceil(length / 0.5).astype(np.int64) + 1  # a sample every half pixel
    alpha = np.zeros(W * H, dtype=np.float32)
    bias = 2e-3
    cum = np.cumsum(count)
    for g0 in range(0, int(cum[-1]), CANDIDATES):
        g1 = min(g0 + CANDIDATES, int(cum[-1]))
        e0 = int(np.searchsorted(cum, g0, side="right"))
        e1 = int(np.searchsorted(cum, g1 - 1, side="right")) + 1
        st = cum[e0:e1] - count[e0:e1]
        reps = np.minimum(cum[e0:e1], g1) - np.maximum(st, g0)
        e = np.repeat(np.arange(e0, e1), reps)
        u = (np.arange(g0, g1) - (cum[e] - count[e])) / np.maximum(count[e] - 1, 1)
        sx = x[e, 0] + u * (x[e, 1] - x[e, 0]) - (ss - 1) / 2.0
        sy = y[e, 0] + u * (y[e, 1] - y[e, 0]) - (ss - 1) / 2.0
        sd = d[e, 0] + u * (d[e, 1] - d[e, 0])
        for oy in range(ss):
            for ox in range(ss):
                ix = np.floor(sx + ox).astype(np.int64)
                iy = np.floor(sy + oy).astype(np.int64)
                ok = (ix >= 0) & (ix < W) & (iy >= 0) & (iy < H)
                p = iy[ok] * W + ix[ok]
                seen = sd[ok] <= frame.depth[p] + bias
                a = np.where(seen, CAGE_ALPHA, CAGE_HIDDEN_ALPHA).astype(np.float32)
                np.maximum.at(alpha, p, a)
    for c in range(3):
        img[c] = img[c] * (1.0 - alpha) + alpha * np.float32(CAGE_COLOUR[c])


def render_image(shape, *, view: str = "iso", size=(800, 600), cage: bool = False, mesh=None):
    """The picture of ``shape`` as an (height, width, 3) uint8 array; see `render`."""
    basis = view_basis(view)
    width, height = check_size(size)
    ss = 2 if 4 * width * height <= SUPERSAMPLE_PIXELS else 1
    v, nrm, faces = _mesh_arrays(shape, mesh)
    pv = v @ basis.T
    seg_view = None
    lo, hi = pv.min(axis=0), pv.max(axis=0)
    if cage:
        seg_view = cage_segments(shape) @ basis.T
        if seg_view.size:
            pts = seg_view.reshape(-1, 3)
            lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
    frame = _Frame(width * ss, height * ss, lo[:2], hi[:2], float(lo[2]), float(hi[2]))
    X, Y, D = frame.project(pv)
    del pv
    _rasterise(frame, X, Y, D, faces, cull=getattr(shape, "kind", "solid") == "solid")
    del X, Y, D
    img = _shade(frame, nrm @ basis.T, faces)
    if seg_view is not None:
        _draw_segments(img, frame, seg_view, ss)
    del frame
    img = img.reshape(3, height, ss, width, ss).mean(axis=(2, 4)) if ss > 1 else img
    img = img.reshape(3, height, width)
    np.multiply(img, 255.0, out=img)
    np.rint(img, out=img)
    out = np.empty((height, width, 3), dtype=np.uint8)
    for c in range(3):
        out[..., c] = img[c]
    return out


def png_bytes(img: np.ndarray) -> bytes:
    """A PNG file of an (height, width, 3) uint8 RGB image: 8-bit truecolour, every row with
    the "up" filter (the difference to the row above), one zlib stream."""
    img = np.ascontiguousarray(img, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"an RGB image has shape (height, width, 3), got {img.shape}")
    h, w, _ = img.shape
    rows = img.reshape(h, w * 3)
    up = rows.copy()
    up[1:] -= rows[:-1]  # uint8: modulo 256, as the filter is defined
    raw = np.empty((h, w * 3 + 1), dtype=np.uint8)
    raw[:, 0] = 2
    raw[:, 1:] = up

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw.tobytes(), 6))
        + chunk(b"IEND", b"")
    )


def render(shape, path, *, view: str = "iso", size=(800, 600), cage: bool = False, mesh=None):
    """Write a shaded PNG picture of a solid or surface to ``path`` (atomically).

    shape: a `revsub.model.Shape`; view: ``"iso"``, ``"front"`` (looking along +y, z up) or
    ``"top"`` (looking down −z); size: (width, height) in pixels; cage: overlay the control
    cage's edges; mesh: the shape's `RevolvedMesh` if it is built already (else it is built).
    Raises ValueError for an unknown view or a bad size (before any geometry is computed).
    """
    png = png_bytes(render_image(shape, view=view, size=size, cage=cage, mesh=mesh))
    write_atomic(path, lambda fh: fh.write(png))


# ---------------------------------------------------------------------------------------------
# Profile plots
# ---------------------------------------------------------------------------------------------

#: subdivision levels drawn by default, and the most one may ask for
DEFAULT_LEVELS = (1, 2)
MAX_PLOT_LEVEL = 8
LEVEL_COLOURS = ("tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


def _levels(levels) -> tuple[int, ...]:
    """None → DEFAULT_LEVELS; a whole number K → 1..K; a list of whole numbers → those."""
    if levels is None:
        return DEFAULT_LEVELS
    whole = (int, np.integer)
    bad = ValueError(
        f"levels must be a whole number K (levels 1..K) or a list of levels, got {levels!r}"
    )
    if isinstance(levels, whole) and not isinstance(levels, bool):
        given = [int(levels)]
        ks = tuple(range(1, int(levels) + 1))
    else:
        try:
            given = list(levels)
        except TypeError:
            raise bad from None
        if any(isinstance(k, bool) or not isinstance(k, whole) for k in given):
            raise bad
        ks = tuple(sorted({int(k) for k in given}))
    for k in given:
        if not 0 <= k <= MAX_PLOT_LEVEL:
            raise ValueError(f"plot levels must be 0 to {MAX_PLOT_LEVEL}, got {k}")
    return ks


def _profile_options(model, name: str) -> tuple[str, str]:
    """The end rules the profile is revolved with: those of its first shape, else the defaults."""
    for shape in model.shapes.values():
        if getattr(shape, "profile", None) is not None and shape.profile.name == name:
            return shape.poles, shape.ends
    return "pi", "interpolate"


def _chain_of(model, name: str, prof, poles: str):
    """A chain profile with its pieces: those of its first shape, else solved here."""
    from .model import resolve_profile

    for shape in model.shapes.values():
        if shape.profile.name == name:
            return shape.profile
    return resolve_profile(prof, poles, model.description.source)


def _chain_curves(pieces, closed: bool, levels):
    """`profile_curves` of a chain: each piece's polygon and its subdivisions (an arc's with
    its two extension points, which the limit does not reach), joined, and the limit."""
    from .kernel import subdivide_curve
    from .kernel.chain import chain_samples, piece_polygon

    polygons = {}
    for k in (0, *levels):
        parts = []
        for pc in pieces:
            poly, tens, rule, start, stop = piece_polygon(pc)
            if k:
                poly = subdivide_curve(poly, tens, k, closed=False, ends=rule)[0]
            if rule == "interpolate":
                poly = poly[start * 2**k : (stop - 1) * 2**k + 1]
            parts.append(poly)
        polygons[k] = np.concatenate(parts)
    n_seg = sum(np.asarray(pc.points).shape[0] for pc in pieces)
    limit = chain_samples(pieces, _dense_level(n_seg, levels), closed=closed)[0]
    return polygons, limit


def _dense_level(n_seg: int, levels) -> int:
    """The level `profile_curves` draws the limit curve at: about 2048 points, at least the
    finest polygon's level, at most 10."""
    return min(10, max([0, *levels, int(np.ceil(np.log2(max(2048 / max(n_seg, 1), 1.0))))]))


def profile_curves(profile, *, poles: str = "pi", ends: str = "interpolate", levels=(1, 2)):
    """What `plot_profile` draws for one `revsub.model.Profile`, as arrays in (x, z):

    ``(polygons, limit)``: polygons {level: (m, 2)} the polygons the profile direction of
    `revolve` subdivides (level 0 the control polygon), limit (T, 2) the limit curve, densely.
    For an axis profile with ``poles="pi"`` the mirrored polygon is subdivided and its half from
    pole to pole is returned; closed polygons are returned without repeating the first point.
    """
    from .kernel import limit_curve, subdivide_curve
    from .kernel.revolve import profile_polygon

    if profile.pieces is not None:
        return _chain_curves(profile.pieces, profile.kind == "closed", levels)
    poly, tens, closed, rule = profile_polygon(
        profile.points, profile.tensions, profile.kind, poles, ends
    )
    half = profile.kind == "axis" and poles == "pi"
    n0 = profile.points.shape[0]
    n_seg = tens.shape[0]

    def cut(p, k):
        return p[: (n0 - 1) * 2**k + 1] if half else p

    polygons = {0: profile.points.copy()}
    for k in levels:
        if k:
            polygons[k] = cut(subdivide_curve(poly, tens, k, closed=closed, ends=rule)[0], k)
    dense = _dense_level(n_seg, levels)
    pK, tK = subdivide_curve(poly, tens, dense, closed=closed, ends=rule)
    limit = cut(limit_curve(pK, tK, closed=closed, ends=rule)[0], dense)
    return polygons, limit


def _sharp_points(points: np.ndarray, closed: bool) -> np.ndarray:
    """The points repeated consecutively (sharp ones), each once, (s, 2)."""
    nxt = np.roll(points, -1, axis=0)
    same = np.all(points == nxt, axis=1)
    if not closed:
        same[-1] = False
    if not same.any():
        return np.zeros((0, 2))
    return np.unique(points[same], axis=0)


def plot_profile(model, path, *, profile=None, levels=None) -> None:
    """Plot each profile of ``model`` (or only the one named ``profile``) into a PNG at ``path``.

    One panel per profile, in the (x, z) plane with equal aspect and the axis x = 0: the control
    polygon and its points (sharp points marked), the polygons after the given subdivision
    ``levels`` (None: 1 and 2; a whole number K: 1..K; or a list), and the limit curve. Each
    profile is subdivided with the end rules of the first shape that revolves it. Needs
    matplotlib (raises `revsub.export.MissingDependency` without it); written atomically.
    """
    ks = _levels(levels)
    profiles = dict(model.profiles)
    if profile is not None:
        if profile not in profiles:
            known = ", ".join(profiles) or "none"
            raise ValueError(f"unknown profile {profile!r}; the model's profiles: {known}")
        profiles = {profile: profiles[profile]}
    if not profiles:
        raise ValueError("the model has no profiles to plot")
    if len(profiles) > MAX_PLOT_PROFILES:
        raise ValueError(f"the model has {len(profiles)} profiles; plot-profile draws at most "
                         f"{MAX_PLOT_PROFILES} in one picture: pick one with --profile")
    points = sum(
        2 * p.points.shape[0] * (sum(2**k for k in ks) + 2 ** _dense_level(p.points.shape[0], ks))
        for p in profiles.values()
    )
    if points > MAX_PLOT_POINTS:
        raise ValueError(f"drawing these profiles would take {points:,} points, over the "
                         f"{MAX_PLOT_POINTS:,} plot-profile draws: pick one with --profile, or "
                         "fewer levels")
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise MissingDependency(
            "plot-profile needs matplotlib: pip install 'revsub[plot]'"
        ) from None

    count = len(profiles)
    cols = min(count, 3)
    rows = -(-count // cols)
    fig = Figure(figsize=(4.6 * cols, 4.8 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[count:]:
        ax.set_visible(False)
    for ax, (name, prof) in zip(axes, profiles.items(), strict=False):
        poles, ends = _profile_options(model, name)
        closed = prof.kind == "closed"
        if prof.stretches is not None:  # a chain: the pieces as its first shape solves them
            prof = _chain_of(model, name, prof, poles)
        polygons, limit = profile_curves(prof, poles=poles, ends=ends, levels=ks)

        def line(p, closed=closed):
            return np.vstack([p, p[:1]]) if closed else p

        ax.axvline(0.0, color="0.35", lw=0.9, ls="-.", zorder=0, label="axis (x = 0)")
        ctrl = line(polygons[0])
        ax.plot(ctrl[:, 0], ctrl[:, 1], "--", color="0.45", lw=1.0, label="control polygon")
        ax.plot(polygons[0][:, 0], polygons[0][:, 1], "o", color="0.25", ms=4, zorder=4)
        sharp = _sharp_points(prof.points, closed)
        if sharp.size:
            ax.plot(sharp[:, 0], sharp[:, 1], "s", mfc="none", mec="tab:red", ms=9, mew=1.5,
                    zorder=5, label="sharp point")
        shown = [k for k in ks if k]
        for i, k in enumerate(shown):
            q = line(polygons[k])
            ax.plot(q[:, 0], q[:, 1], "-", color=LEVEL_COLOURS[i % len(LEVEL_COLOURS)], lw=0.9,
                    alpha=0.9, marker=".", ms=3, label=f"level {k}")
        lim = line(limit)
        ax.plot(lim[:, 0], lim[:, 1], "-", color="tab:blue", lw=2.0, label="limit curve",
                zorder=3)
        rule = f", poles {poles}" if prof.kind == "axis" else (
            f", ends {ends}" if prof.kind == "open" else "")
        ax.set_title(f"profile {name} ({prof.kind}{rule})")
        ax.set_xlabel("x (distance from the axis)")
        ax.set_ylabel("z")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.25)
        ax.legend(fontsize=7, loc="best")
    write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=100))
