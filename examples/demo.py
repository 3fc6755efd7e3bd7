"""Demo of the revsub kernel: exact shapes as OBJ files and the paper's figures as PNG pictures.

Usage: ``python examples/demo.py OUTDIR [--docs]`` (``make demo`` writes into ``out`` and
nothing else; ``make docs`` adds ``--docs``, which also copies the README's pictures and the
accuracy report into ``docs/``).

Uses only the public kernel API (``revsub.kernel``). Figures follow Morin, Warren and Weimer,
"Subdivision surfaces of revolution" (2001): Fig. 1–5 (curves), 7 (cube), 8 (vase), 9 (sphere,
cylinder, torus) and 10 (poles of the π-revolve). Fig. 4 here is the basis function of section 2.2.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from revsub.kernel import (
    limit_curve,
    revolution_cage,
    revolve,
    round_steps,
    subdivide_curve,
    subdivide_quads,
)

GREY = "0.72"  # control polygons
DARK = "0.12"  # curves
ACCENT = "#c0392b"
SURFACE = np.array([0.55, 0.68, 0.85])  # base colour of shaded surfaces
DPI = 110
plt.rcParams.update({"lines.solid_capstyle": "round", "lines.solid_joinstyle": "round"})


# ---------------------------------------------------------------------------------------------
# Exact shapes (control polygons), as in the paper
# ---------------------------------------------------------------------------------------------


def arc_scale(n: int) -> float:
    """c = β / sin β, β = 2π/n: the scale that puts the limit of a regular n-gon on its circle."""
    beta = 2.0 * np.pi / n
    return beta / np.sin(beta)


def half_circle(n: int, r: float = 1.0):
    """Axis profile (x, z) whose mirror is a regular n-gon: revolved, the sphere of radius r."""
    beta = 2.0 * np.pi / n
    th = -np.pi / 2 + beta * np.arange(n // 2 + 1)
    c = arc_scale(n) * r
    p = np.stack([c * np.cos(th), c * np.sin(th)], axis=1)
    p[0, 0] = p[-1, 0] = 0.0  # the ends lie exactly on the axis
    return p, np.cos(beta)


def circle(n: int, xc: float, r: float):
    """Closed regular n-gon whose limit is the circle of radius r about (xc, 0): the torus."""
    beta = 2.0 * np.pi / n
    th = beta * np.arange(n)
    c = arc_scale(n) * r
    return np.stack([xc + c * np.cos(th), c * np.sin(th)], axis=1), np.cos(beta)


def cylinder(r: float = 1.0, h: float = 2.0):
    """The cylinder: the generating rectangle's two corners repeated three times (sharp)."""
    b, c = (r, 0.0), (r, h)
    return np.array([(0.0, 0.0), b, b, b, c, c, c, (0.0, h)]), 1.0


def vase():
    """The vase of Fig. 8: sharp points repeated 3 times, tension 4 on the segment from (26, 15)."""
    spec = [  # (point, repeat, tension of the segment leaving it)
        ((0.0, 0.0), 1, 1.0),
        ((16.0, 0.0), 3, 1.0),
        ((26.0, 15.0), 1, 4.0),
        ((12.0, 35.0), 1, 1.0),
        ((20.0, 50.0), 3, 1.0),
        ((0.0, 50.0), 1, None),
    ]
    pts, tens = [], []
    for p, rep, t in spec:
        for k in range(rep):
            pts.append(p)
            # the segments inside a repeated point keep the default tension
            tens.append(t if k == rep - 1 else 1.0)
    return np.array(pts), np.array(tens[:-1])


def mirror_profile(p, t):
    """The closed polygon of an axis profile and its mirror image in the z axis (the π-revolve)."""
    m = p[-2:0:-1] * np.array([-1.0, 1.0])
    t = np.broadcast_to(np.asarray(t, dtype=float), (p.shape[0] - 1,))
    return np.concatenate([p, m]), np.concatenate([t, t[::-1]])


def diamond():
    """The square of Fig. 1–3, turned 45° (a diamond), circumradius 1."""
    ang = 2.0 * np.pi * np.arange(4) / 4
    return np.stack([np.cos(ang), np.sin(ang)], axis=1)


def cube():
    v = np.array([(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float) - 0.5
    q = np.array(  # outward, counter-clockwise seen from outside
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]],
        dtype=np.int64,
    )
    return v, q, np.ones((6, 2))


# ---------------------------------------------------------------------------------------------
# Output: atomic files, OBJ
# ---------------------------------------------------------------------------------------------


UMASK = os.umask(0o022)
os.umask(UMASK)


def atomic_write(path: Path, write) -> None:
    """Call write(file) on a temporary file next to path, then rename it onto path."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o666 & ~UMASK)  # mkstemp creates 0600; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_obj(path: Path, vertices, normals, triangles) -> None:
    """Wavefront OBJ: ``v``/``vn`` with 17 significant digits, ``f a//a b//b c//c`` (1-based)."""
    lines = [f"# revsub demo: {path.stem}", f"# {len(vertices)} vertices, {len(triangles)} faces"]
    lines += [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in vertices.tolist()]
    lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in normals.tolist()]
    lines += ["f {0}//{0} {1}//{1} {2}//{2}".format(*t) for t in (triangles + 1).tolist()]
    data = ("\n".join(lines) + "\n").encode("ascii")
    atomic_write(path, lambda f: f.write(data))


def save_figure(fig, path: Path) -> None:
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=DPI))
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# Drawing helpers
# ---------------------------------------------------------------------------------------------


def closed_loop(p):
    return np.vstack([p, p[:1]])


def style_2d(ax, title=None):
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_color("0.85")
    if title:
        ax.set_title(title, fontsize=10)


def light_for(elev: float, azim: float) -> np.ndarray:
    """A light a little above and to the left of the camera."""
    e, a = np.radians(elev + 25.0), np.radians(azim - 35.0)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def view_dir(elev: float, azim: float) -> np.ndarray:
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def face_normals(vertices, faces):
    """Unit face normals of triangles or quads (quads: cross product of the diagonals)."""
    p = vertices[faces]
    if faces.shape[1] == 3:
        n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    else:
        n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    length = np.linalg.norm(n, axis=1)
    return n / np.maximum(length, 1e-300)[:, None], length


def shaded(
    ax,
    vertices,
    faces,
    *,
    normals=None,
    two_sided=False,
    elev=20.0,
    azim=-60.0,
    edgecolor="none",
    linewidth=0.0,
    color=SURFACE,
):
    """Lambert-shaded faces in a 3D axes; returns the number of faces drawn.

    normals: per-vertex unit normals (averaged per face) or None for flat face normals.
    Zero-area faces (poles, sharp points of control meshes) are dropped; with two_sided=False
    faces turned away from the camera are culled (closed, outward-oriented meshes).
    """
    fn, area = face_normals(vertices, faces)
    keep = area > 1e-12 * max(float(np.ptp(vertices, axis=0).max()), 1e-300) ** 2
    if normals is not None:
        vn = normals[faces].mean(axis=1)
        fn = vn / np.maximum(np.linalg.norm(vn, axis=1), 1e-300)[:, None]
    if not two_sided:
        keep &= fn @ view_dir(elev, azim) > 0.0
    faces, fn = faces[keep], fn[keep]
    lam = fn @ light_for(elev, azim)
    lam = np.abs(lam) if two_sided else np.maximum(lam, 0.0)
    rgb = np.clip(color[None, :] * (0.3 + 0.8 * lam[:, None]), 0.0, 1.0)
    coll = Poly3DCollection(
        vertices[faces], facecolors=rgb, edgecolors=edgecolor, linewidths=linewidth
    )
    ax.add_collection3d(coll)
    return faces.shape[0]


def frame_3d(ax, vertices, title=None, elev=20.0, azim=-60.0):
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    ctr, half = (lo + hi) / 2, (hi - lo) / 2 * 1.02 + 1e-9
    ax.set_xlim(ctr[0] - half[0], ctr[0] + half[0])
    ax.set_ylim(ctr[1] - half[1], ctr[1] + half[1])
    ax.set_zlim(ctr[2] - half[2], ctr[2] + half[2])
    ax.set_box_aspect(tuple(half), zoom=1.15)  # equal aspect
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=10)


def quad_edges(vertices, quads, dims=(0, 1)):
    """Line segments (E, 2, len(dims)) of all quad sides (each shared side once)."""
    e = np.concatenate([quads[:, [0, 1]], quads[:, [1, 2]], quads[:, [2, 3]], quads[:, [3, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    return vertices[e][:, :, list(dims)]


# ---------------------------------------------------------------------------------------------
# The files
# ---------------------------------------------------------------------------------------------


def model_files(out: Path, summary) -> None:
    """Every examples/*.rsub: each solid and surface as STL, STEP and a rendered picture."""
    from revsub.export import write_result
    from revsub.lang.source import Source
    from revsub.model import load
    from revsub.render import render
    from revsub.solid import TriMesh, check_result, to_manifold

    for path in sorted(Path(__file__).parent.glob("*.rsub")):
        t0 = time.perf_counter()
        model = load(Source.from_file(str(path)))
        for shape in model.shapes.values():
            mesh = shape.mesh()
            tri = TriMesh.from_revolved(mesh)
            solid = shape.kind == "solid"
            genus = (1 if shape.profile.kind == "closed" else 0) if solid else None
            rep = check_result(tri, solid=solid, genus=genus, size=shape.size)
            if solid:
                to_manifold(tri, genus=genus)
            stem = shape.name if shape.name == path.stem else f"{path.stem}-{shape.name}"
            write_result(str(out / f"{stem}.stl"), shape, mesh, "stl", units=model.units)
            write_result(str(out / f"{stem}.step"), shape, mesh, "step", units=model.units)
            render(shape, str(out / f"{stem}.png"), size=(480, 360), mesh=mesh)
            summary.append((path.name, shape.name, rep.triangles,
                            rep.volume if solid else float("nan"), rep.watertight,
                            time.perf_counter() - t0))
            t0 = time.perf_counter()


def composed_files(out: Path, summary) -> None:
    """Every examples/composed/*.rsub (shape expressions, walls, partial revolves: contract
    7.3): built through the pipeline as `revsub build FILE --out-dir OUT` would, every export
    of the file written into ``out``, each result checked by revsub and manifold3d."""
    from revsub.build import Options, Run, load
    from revsub.lang.source import Source
    from revsub.solid import bodies

    for path in sorted((Path(__file__).parent / "composed").glob("*.rsub")):
        t0 = time.perf_counter()
        options = Options(out_dir=str(out))
        model = load(Source.from_file(str(path)), options)
        run = Run(model, options, manifold=True)
        run.write(model.exports)
        for name in dict.fromkeys(n for t in model.exports for n in t.shapes):
            r = run.result(name)
            summary.append((f"composed/{path.name}", f"{name} ({bodies(r.mesh)})",
                            r.report.triangles, r.report.volume, r.report.watertight,
                            time.perf_counter() - t0))
            t0 = time.perf_counter()


def fig1_tensions():
    p = diamond()
    alphas = (-1.0, 0.0, 1.0, 10.0, 100.0)
    fig, axes = plt.subplots(1, len(alphas), figsize=(13, 3.2))
    n = 0
    for ax, a in zip(axes, alphas, strict=True):
        q, tq = subdivide_curve(p, a, 6, closed=True)
        lim, _ = limit_curve(q, tq, closed=True)
        ax.plot(*closed_loop(p).T, color=GREY, lw=1.2, marker="o", ms=4)
        ax.plot(*closed_loop(lim).T, color=DARK, lw=1.6)
        style_2d(ax, f"α₀ = {a:g}")
        ax.set_xlim(-1.15, 1.15)
        ax.set_ylim(-1.15, 1.15)
        n += lim.shape[0]
    fig.suptitle("Fig. 1 — the effect of the initial tension α₀ on the limit curve (diamond)")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, n, None


def fig2_circle():
    p = diamond()
    beta = 2.0 * np.pi / 4
    radius = np.sin(beta) / beta
    th = np.linspace(0, 2 * np.pi, 400)
    fig, axes = plt.subplots(1, 5, figsize=(13, 3.2))
    n = 0
    for k, ax in enumerate(axes):
        q, _ = subdivide_curve(p, np.cos(beta), k, closed=True)
        ax.plot(radius * np.cos(th), radius * np.sin(th), color=ACCENT, lw=1.0, ls="--")
        if k:
            ax.plot(*closed_loop(p).T, color="0.88", lw=0.8)
        ax.plot(*closed_loop(q).T, color=DARK, lw=1.3, marker="o", ms=max(4 - k * 0.7, 1.5))
        r = np.linalg.norm(q, axis=1)
        style_2d(ax, f"p{k}: {q.shape[0]} points\nradius {r.min():.4f}…{r.max():.4f}")
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.1, 1.1)
        n += q.shape[0]
    fig.suptitle(
        f"Fig. 2 — a square with α₀ = cos(2π/4) = 0 converges to a circle "
        f"(dashed: radius sin β/β = {radius:.4f})"
    )
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, n, None


def fig3_round_steps():
    p = diamond()
    lin, weighted, final = round_steps(p, 0.0)
    steps = [
        ("p₀ (α₀ = 0)", p),
        ("p̂₀: linear subdivision", lin),
        ("weighted averaging, α₁ = √½\n(a regular 'stop sign')", weighted),
        ("p₁: midpoint averaging", final),
    ]
    fig, axes = plt.subplots(1, 4, figsize=(12, 3.6))
    prev = None
    for ax, (title, q) in zip(axes, steps, strict=True):
        if prev is not None:
            ax.plot(*closed_loop(prev).T, color=GREY, lw=1.0, marker="o", ms=3)
        ax.plot(*closed_loop(q).T, color=DARK, lw=1.5, marker="o", ms=4)
        style_2d(ax, title)
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.1, 1.1)
        prev = q
    sides = np.linalg.norm(np.diff(closed_loop(weighted), axis=0), axis=1)
    axes[2].text(0, -1.05, f"sides {sides.min():.6f}…{sides.max():.6f}", ha="center", fontsize=8)
    fig.suptitle("Fig. 3 — the three steps of the first round of subdivision of the square")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, 4 + 3 * 8, None


def fig4_basis():
    levels, half = 7, 4
    n = 2 * half + 1
    values = np.zeros((n, 1))
    values[half] = 1.0  # impulse at vertex 0
    tens = np.where(np.arange(n - 1) < half, 0.2, 1.9)  # segments left of it 0.2, right 1.9
    f, _ = subdivide_curve(values, tens, levels, closed=False, ends="interpolate")
    f = f[:, 0]
    h = 2.0**-levels
    x = (np.arange(f.shape[0]) - half * 2**levels) * h
    d1 = np.diff(f) / h
    d2 = np.diff(f, 2) / h**2
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    data = [
        (x, f, "basis function"),
        ((x[:-1] + x[1:]) / 2, d1, "first divided differences"),
        (x[1:-1], d2, "second divided differences"),
    ]
    for ax, (xx, yy, title) in zip(axes, data, strict=True):
        ax.axvline(0, color="0.85", lw=0.8)
        ax.axhline(0, color="0.85", lw=0.8)
        ax.plot(xx, yy, color=DARK, lw=1.3)
        ax.set_xlim(-2.3, 2.3)
        ax.set_title(title, fontsize=10)
        ax.tick_params(labelsize=8)
    axes[0].text(-1.5, 0.5, "α₀ = 0.2", ha="center", fontsize=9)
    axes[0].text(1.5, 0.5, "α̂₀ = 1.9", ha="center", fontsize=9)
    fig.suptitle(
        "Fig. 4 — basis function with tension 0.2 on the left and 1.9 on the right, "
        f"after {levels} rounds (spacing 2⁻⁷)"
    )
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, f.shape[0], None


def fig5_arc():
    m = 16
    beta = 2.0 * np.pi / m
    ang = beta * np.arange(-1, 6)  # the arc 0…90° plus one extension segment at each end
    p = arc_scale(m) * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    fig, axes = plt.subplots(1, 2, figsize=(10, 5))
    th = np.linspace(-0.5, np.pi / 2 + 0.5, 300)
    n = 0
    for ax, lv in zip(axes, (2, 6), strict=True):
        q, tq = subdivide_curve(p, np.cos(beta), lv, closed=False, ends="extend")
        lim, _ = limit_curve(q, tq, closed=False, ends="extend")
        err = np.abs(np.linalg.norm(lim, axis=1) - 1.0).max()
        ax.plot(np.cos(th), np.sin(th), color=ACCENT, lw=1.0, ls="--", label="exact circle")
        ax.plot(*p.T, color=GREY, lw=1.2, marker="o", ms=4, label="control polygon")
        ax.plot(*p[[0, 1]].T, color=GREY, lw=3.5, alpha=0.5)
        ax.plot(*p[[-2, -1]].T, color=GREY, lw=3.5, alpha=0.5, label="extension segments")
        if lv <= 3:
            ax.plot(*q.T, color="0.45", lw=0.9, marker=".", ms=3, label=f"level {lv}")
        ax.plot(*lim.T, color=DARK, lw=1.8, label="limit arc")
        ax.plot(*lim[[0, -1]].T, ls="none", marker="o", color=DARK, ms=5)
        style_2d(ax, f"level {lv}: {lim.shape[0]} limit points, |r − 1| ≤ {err:.1e}")
        ax.set_xlim(-0.5, 1.25)
        ax.set_ylim(-0.5, 1.25)
        n += lim.shape[0]
    axes[0].legend(loc="lower left", fontsize=8, frameon=False)
    fig.suptitle("Fig. 5 — a quarter circle from part of a regular 16-gon (ends = 'extend')")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, n, None


def fig7_cube():
    v0, q0, t0 = cube()
    fig = plt.figure(figsize=(12, 4.4))
    nv = nf = 0
    for k in range(3):
        ax = fig.add_subplot(1, 3, k + 1, projection="3d")
        v, q, _ = subdivide_quads(v0, q0, t0, k)
        nv += v.shape[0]
        shaded(ax, v, q, edgecolor="0.25", linewidth=0.5)
        nf += 2 * q.shape[0]  # quads, counted as triangles
        frame_3d(ax, v0, f"level {k}: {q.shape[0]} quads")
    fig.suptitle("Fig. 7 — bi-linear subdivision and weighted quad averaging of a cube (α = 1)")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, nv, nf


def fig8_vase():
    p, t = vase()
    full, ft = mirror_profile(p, t)
    V, Q, T = revolution_cage(p, t, 12, kind="axis", poles="pi")
    fig = plt.figure(figsize=(13, 7.2))
    nv = nf = 0
    elev, azim = 18.0, -60.0
    for k in range(4):
        ax = fig.add_subplot(2, 4, k + 1)
        q, _ = subdivide_curve(full, ft, k, closed=True)
        ax.axvline(0, color="0.88", lw=0.8, ls="--")
        if k:
            ax.plot(*closed_loop(full).T, color=GREY, lw=0.9)
        ax.plot(*closed_loop(q).T, color=DARK, lw=1.3, marker="o", ms=max(3.5 - k, 1.2))
        style_2d(ax, f"p{k}")
        ax.set_xlim(-30, 30)
        ax.set_ylim(-4, 54)
        ax3 = fig.add_subplot(2, 4, k + 5, projection="3d")
        v, quads, _ = subdivide_quads(V, Q, T, k)
        nv += v.shape[0]
        # the π-revolved cage cannot be oriented consistently (its pole copies stay distinct):
        # light both sides, cull nothing
        nf += 2 * quads.shape[0]
        shaded(
            ax3,
            v,
            quads,
            two_sided=True,
            elev=elev,
            azim=azim,
            edgecolor=(0.1, 0.1, 0.15, 0.5) if k < 2 else "none",
            linewidth=0.3,
        )
        frame_3d(ax3, V, f"q{k}: {quads.shape[0]} quads", elev=elev, azim=azim)
    fig.suptitle("Fig. 8 — subdivision for the design of a vase: profile p_k (top), surface q_k")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, nv, nf


def fig9_shapes():
    shapes = [
        ("sphere", revolve(*half_circle(8), 8, 3)),
        ("cylinder", revolve(*cylinder(1.0, 2.0), 8, 3)),
        ("torus (R = 3, r = 1)", revolve(*circle(8, 3.0, 1.0), 12, 3, kind="closed")),
    ]
    fig = plt.figure(figsize=(13, 4.8))
    nv = nf = 0
    elev, azim = 22.0, -60.0
    for i, (name, m) in enumerate(shapes):
        ax = fig.add_subplot(1, 3, i + 1, projection="3d")
        nv += m.vertices.shape[0]
        # draw the quads (and the pole fans as degenerate quads) so that the grid lines show
        faces = np.concatenate([m.quads, m.pole_fans[:, [0, 1, 2, 2]]])
        nf += m.triangulate().shape[0]
        shaded(
            ax,
            m.vertices,
            faces,
            normals=m.normals,
            elev=elev,
            azim=azim,
            edgecolor=(0.1, 0.15, 0.3, 0.16),
            linewidth=0.2,
        )
        frame_3d(ax, m.vertices, f"{name}, level 3", elev=elev, azim=azim)
    fig.suptitle("Fig. 9 — a sphere, a cylinder and a torus (exact, uniform grid lines around)")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, nv, nf


def fig10_pole():
    p, t = half_circle(8)
    V, Q, T = revolution_cage(p, t, 8, kind="axis", poles="pi")
    zmin = V[:, 2].min()
    fig, axes = plt.subplots(1, 2, figsize=(10, 5.2))
    n = 0
    parents = None
    for k, ax in enumerate(axes):
        v, q, _ = subdivide_quads(V, Q, T, k)
        at_pole = np.all(np.abs(v[:, :2]) <= 1e-12, axis=1) & (v[:, 2] < 0.0)  # bottom pole
        pole_quads = np.flatnonzero(at_pole[q].any(axis=1))
        if k == 0:
            parents = pole_quads
        L = 2**k
        children = (parents[:, None] * L * L + np.arange(L * L)[None, :]).ravel()
        lower = q[np.all(v[q][:, :, 2] < zmin + 0.75 * np.ptp(V[:, 2]) / 2, axis=1)]
        for seg in quad_edges(v, lower):
            ax.plot(*seg.T, color="0.85", lw=0.8)
        if k:  # level-0 pole quads, for reference
            for seg in quad_edges(V, Q[parents]):
                ax.plot(*seg.T, color=GREY, lw=1.0, ls=":")
        edges = quad_edges(v, q[children])
        zero = np.linalg.norm(edges[:, 0] - edges[:, 1], axis=1) <= 1e-12  # rounding: ~1e-17
        for seg in edges[~zero]:
            ax.plot(*seg.T, color=DARK, lw=1.4)
        copies = np.flatnonzero(at_pole)
        ax.plot(0, 0, "o", color=ACCENT, ms=6)
        ax.annotate(
            f"pole: {copies.size} coincident vertices\n{int(zero.sum())} zero-length edges",
            (0, 0),
            (0.05, 0.05),
            textcoords="axes fraction",
            fontsize=9,
            color=ACCENT,
        )
        style_2d(ax, f"level {k}: {children.size} quads at the pole (top view)")
        n += np.unique(q[children]).size  # vertices of the quads drawn
    fig.suptitle("Fig. 10 — degenerate quads around a pole of the π-revolved sphere")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig, n, None


FIGURES = [
    fig1_tensions,
    fig2_circle,
    fig3_round_steps,
    fig4_basis,
    fig5_arc,
    fig7_cube,
    fig8_vase,
    fig9_shapes,
    fig10_pole,
]


def main(argv: list[str]) -> int:
    args = argv[1:]
    docs_too = "--docs" in args
    args = [a for a in args if a != "--docs"]
    if len(args) != 1:
        print(f"usage: {argv[0]} OUTDIR [--docs]", file=sys.stderr)
        return 2
    out = Path(args[0])
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    figures = []
    for make in FIGURES:
        t0 = time.perf_counter()
        name = make.__name__ + ".png"
        fig, verts, tris = make()
        save_figure(fig, out / name)
        figures.append((name, verts, "-" if tris is None else tris, time.perf_counter() - t0))
    w = max(len(r[0]) for r in figures)
    print(f"{'figure':<{w}}  {'vertices':>9}  {'triangles':>9}  {'time':>7}")
    for name, verts, tris, seconds in figures:
        print(f"{name:<{w}}  {verts!s:>9}  {tris!s:>9}  {seconds:6.2f}s")
    print()

    summary = []
    model_files(out, summary)
    composed_files(out, summary)
    wm = max([len("model")] + [len(row[0]) for row in summary])  # columns as wide as their
    wn = max([len("result")] + [len(row[1]) for row in summary])  # longest entry
    print(f"{'model':<{wm}} {'result':<{wn}} {'triangles':>9} {'volume':>14} {'watertight':>10} "
          f"{'time':>7}")
    for model, name, tris, vol, tight, seconds in summary:
        v = "-" if vol != vol else f"{vol:.6g}"
        print(f"{model:<{wm}} {name:<{wn}} {tris:>9,} {v:>14} {'yes' if tight else 'no':>10} "
              f"{seconds:6.2f}s")
    print()

    from revsub.compare import write_report

    secs = write_report(str(out / "accuracy.md"), str(out / "accuracy.png"))
    print(f"accuracy report: {out}/accuracy.md and {out}/accuracy.png ({secs:.0f} s)")
    if docs_too:
        docs = Path(__file__).resolve().parents[1] / "docs"
        images = docs / "images"
        images.mkdir(exist_ok=True)
        for name in ("vase.png", "wineglass.png", "pawn.png", "ring.png", "lampshade.png",
                     "fig2_circle.png", "fig9_shapes.png"):
            if (out / name).exists():
                shutil.copyfile(out / name, images / name)
        for name in ("accuracy.md", "accuracy.png"):
            shutil.copyfile(out / name, docs / name)
        print("copied the pictures and the accuracy report into docs/")
    n = len(list(out.iterdir()))
    print(f"{n} files in {out}/, {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
