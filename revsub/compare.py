"""`revsub compare`: revsub's surfaces against exact revolves, with Catmull–Clark for contrast.

For the sphere, the cylinder and the torus — each built from its model in ``examples/`` (shipped
in the wheel as ``revsub/examples``) with its default params — and each level:

- ``revsub``: the model at that level, vertices projected onto its limit surface;
- ``catmull-clark``: the stationary scheme (every tension 1, around the axis too) on the *same*
  control cage at the same level, vertices projected onto *its* limit surface
  (`revsub.kernel.revolve` with ``ring_tension=1``, tested equal to the general quad kernel with
  every tension 1);

measured against build123d's exact ``Sphere``, ``Cylinder`` and ``Torus``: the largest distance
from a vertex to the exact surface (analytic for these shapes, cross-checked on a sample of
vertices against OCC's point-to-shape distance), and the volume and area errors relative to the
exact solid's (OCC's GProp). Errors are signed: (mesh − exact) / exact.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from .build import Options, Run, load
from .kernel import revolve
from .lang.source import Source
from .solid import TriMesh, measure

SHAPES = ("sphere", "cylinder", "torus")
SCHEMES = ("revsub", "catmull-clark")
FIELDS = ("shape", "scheme", "level", "vertices", "triangles", "max_deviation", "size",
          "volume_error", "area_error")
#: vertices per row whose analytic distance is checked against OCC's
CROSSCHECK_SAMPLE = 40


def example_source(name: str) -> Source:
    """examples/NAME.rsub: the package data of an installed wheel, or the source checkout's."""
    try:
        text = resources.files("revsub.examples").joinpath(f"{name}.rsub").read_text("utf-8")
    except (ModuleNotFoundError, FileNotFoundError):
        path = Path(__file__).resolve().parents[1] / "examples" / f"{name}.rsub"
        text = path.read_text("utf-8")
    return Source(f"examples/{name}.rsub", text)


def analytic_distance(kind: str, dims: dict, p: np.ndarray) -> np.ndarray:
    """Distance (N,) from points (N, 3) to the boundary of the exact solid."""
    rho = np.hypot(p[:, 0], p[:, 1])
    z = p[:, 2]
    if kind == "sphere":
        return np.abs(np.linalg.norm(p, axis=1) - dims["r"])
    if kind == "torus":
        return np.abs(np.hypot(rho - dims["R"], z) - dims["r"])
    if kind == "cylinder":
        r, h = dims["r"], dims["h"]
        inside = (rho <= r) & (z >= 0) & (z <= h)
        d_in = np.minimum(np.minimum(r - rho, z), h - z)
        d_out = np.hypot(np.maximum(rho - r, 0), np.maximum(np.maximum(-z, z - h), 0))
        return np.where(inside, d_in, d_out)
    raise ValueError(kind)


#: the params of each example model that size its exact solid
DIMS = {"sphere": ("r",), "cylinder": ("r", "h"), "torus": ("R", "r")}


def _dims(kind: str, values: dict) -> dict:
    return {k: values[k] for k in DIMS[kind]}


def _row(kind, scheme, level, rm, exact, dims):
    tri = TriMesh.from_revolved(rm)
    rep = measure(tri)
    d = analytic_distance(kind, dims, rm.vertices)
    return {
        "shape": kind,
        "scheme": scheme,
        "level": level,
        "vertices": rep.vertices,
        "triangles": rep.triangles,
        "max_deviation": float(d.max()),
        "size": exact.size,
        "volume_error": (rep.volume - exact.volume) / exact.volume,
        "area_error": (rep.area - exact.area) / exact.area,
    }, d


def compare(levels=range(7), *, crosscheck: bool = True):
    """The rows of the comparison, and the largest gap between the analytic distance and OCC's
    over the sampled vertices (relative to the size); ``crosscheck=False`` skips OCC's."""
    from .export.exact import distances, exact_solid

    rows, gap = [], 0.0
    for kind in SHAPES:
        source = example_source(kind)
        base = load(source)
        dims = _dims(kind, base.description.values)
        exact = exact_solid(kind, **dims)
        for level in levels:
            model = load(source, Options(levels=level))
            shape = model.pick(None)
            prof = shape.profile
            ours = Run(model).result(shape.name).revolved
            cc = revolve(prof.points, 1.0, shape.segments, level, kind=prof.kind,
                         poles=shape.poles, ends=shape.ends, ring_tension=1.0)
            for scheme, rm in (("revsub", ours), ("catmull-clark", cc)):
                row, d = _row(kind, scheme, level, rm, exact, dims)
                rows.append(row)
                if crosscheck:
                    pick = np.unique(np.linspace(0, rm.vertices.shape[0] - 1,
                                                 CROSSCHECK_SAMPLE).astype(np.int64))
                    occ = distances(exact, rm.vertices[pick])
                    gap = max(gap, float(np.abs(occ - d[pick]).max()) / exact.size)
    return rows, gap


def convergence_order(rows, shape: str, scheme: str, field: str) -> float | None:
    """Least-squares slope of −log2 |error| against the level (2 for a polyhedral error that
    shrinks 4-fold per level)."""
    pts = [(r["level"], abs(r[field])) for r in rows
           if r["shape"] == shape and r["scheme"] == scheme and r[field] != 0]
    pts = [(k, e) for k, e in pts if k >= 2]  # the asymptotic range
    if len(pts) < 2:
        return None
    k = np.array([p[0] for p in pts], dtype=float)
    e = np.log2([p[1] for p in pts])
    return float(-np.polyfit(k, e, 1)[0])


def format_table(rows, gap: float | None) -> str:
    head = (f"| {'shape':<8} | {'scheme':<13} | {'level':>5} | {'vertices':>9} | "
            f"{'triangles':>9} | {'max dev / size':>14} | {'volume error':>12} | "
            f"{'area error':>11} |")
    lines = [head, "|" + "|".join("-" * (len(c)) for c in head.split("|")[1:-1]) + "|"]
    for r in rows:
        lines.append(
            f"| {r['shape']:<8} | {r['scheme']:<13} | {r['level']:>5} | {r['vertices']:>9,} | "
            f"{r['triangles']:>9,} | {r['max_deviation'] / r['size']:>14.2e} | "
            f"{r['volume_error']:>12.3e} | {r['area_error']:>11.3e} |"
        )
    lines.append("")
    for shape in SHAPES:
        o_v = convergence_order(rows, shape, "revsub", "volume_error")
        o_a = convergence_order(rows, shape, "revsub", "area_error")
        if o_v is not None:
            lines.append(f"{shape}, revsub: volume and area errors shrink as 2^-{o_v:.2f} and "
                         f"2^-{o_a:.2f} per level (a polyhedral approximation: order 2)")
        cc = [r for r in rows if r["shape"] == shape and r["scheme"] == "catmull-clark"]
        if cc:
            last = cc[-1]
            lines.append(f"{shape}, catmull-clark: its limit surface is not the {shape}: "
                         f"deviation {last['max_deviation'] / last['size']:.1e} of the size, "
                         f"volume error {last['volume_error']:.2e} at level {last['level']}")
    if gap is not None:
        lines.append(f"analytic distances agree with OCC's point-to-shape distance to "
                     f"{gap:.1e} of the size (sampled vertices)")
    return "\n".join(lines)


def plot(rows, path: str) -> None:
    """The convergence picture: deviation and volume error against the level, log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    styles = {"revsub": "-", "catmull-clark": "--"}
    colours = {"sphere": "tab:blue", "cylinder": "tab:green", "torus": "tab:red"}
    floor = 1e-17
    for shape in SHAPES:
        for scheme in SCHEMES:
            sel = [r for r in rows if r["shape"] == shape and r["scheme"] == scheme]
            k = [r["level"] for r in sel]
            dev = [max(r["max_deviation"] / r["size"], floor) for r in sel]
            vol = [max(abs(r["volume_error"]), floor) for r in sel]
            kw = dict(color=colours[shape], linestyle=styles[scheme], marker="o", ms=3,
                      label=f"{shape}, {scheme}")
            axes[0].semilogy(k, dev, **kw)
            axes[1].semilogy(k, vol, **kw)
    axes[0].set_title("max distance of the vertices to the exact surface / size")
    axes[1].set_title("|volume error| of the mesh (relative)")
    for ax in axes:
        ax.set_xlabel("level")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].axhline(1e-12, color="grey", lw=0.8)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    from .export import write_atomic

    write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)


#: the finest level at which every shape of the comparison is within the triangle budget
MAX_LEVEL = 7


def parse_levels(text: str) -> range:
    """``A..B`` (inclusive) or a single level."""
    a, sep, b = text.partition("..")
    try:
        lo = int(a)
        hi = int(b) if sep else lo
    except ValueError:
        raise ValueError(f"--levels {text}: expected A..B, e.g. 0..6") from None
    if not 0 <= lo <= hi <= MAX_LEVEL:
        raise ValueError(f"--levels {text}: levels from 0 to {MAX_LEVEL}, the first not above "
                         f"the last (at level {MAX_LEVEL + 1} the cylinder and the torus are over "
                         "the triangle budget)")
    return range(lo, hi + 1)


#: shapes of the report beyond the three of `compare`: (name, model, exact solid, what)
def _ellipse_profile(a: float, c: float, n: int = 8) -> str:
    beta = 2 * np.pi / n
    k = beta / np.sin(beta)
    th = -np.pi / 2 + beta * np.arange(n // 2 + 1)
    pts = [(0.0 if j in (0, n // 2) else k * a * np.cos(t), k * c * np.sin(t))
           for j, t in enumerate(th)]
    body = " ".join(f"({float(x)!r}, {float(z)!r})" for x, z in pts)
    return (f"profile half {{ default tension arc_tension({n}) {body} }}\n"
            "solid ellipsoid = revolve half segments 8 levels 0\n")


EXTRA = {
    "ellipsoid": "an ellipsoid a = 10, c = 6 (an affine image of the sphere's cage)",
    "cone": "a cone r = 10, h = 20 (straight segments, sharp rim and apex)",
    "vase": "examples/vase.rsub against the OCC revolve of revsub's own limit profile",
}


def extra_rows(levels=range(7), sample: int = 400):
    """revsub against exact OCC solids for the ellipsoid, the cone and the vase (distances by
    OCC on a sample of vertices: no analytic distance here)."""
    from .export.brep import occ_shape
    from .export.exact import cone, distances, ellipsoid, measure

    cases = {
        "ellipsoid": (Source("ellipsoid.rsub", _ellipse_profile(10.0, 6.0)),
                      lambda m: ellipsoid(10.0, 6.0)),
        "cone": (Source("cone.rsub", "profile c { (0, 0) (10, 0) sharp (0, 20) sharp }\n"
                                     "solid cone = revolve c segments 8 levels 0\n"),
                 lambda m: cone(10.0, 20.0)),
        "vase": (example_source("vase"),
                 lambda m: measure(occ_shape(next(iter(m.shapes.values())))[0])),
    }
    rows = []
    for name, (source, make_exact) in cases.items():
        exact = make_exact(load(source))
        for level in levels:
            model = load(source, Options(levels=level))
            result = Run(model).result(model.pick(None).name)
            rm, rep = result.revolved, result.report
            pick = np.unique(np.linspace(0, rm.vertices.shape[0] - 1, sample).astype(np.int64))
            d = distances(exact, rm.vertices[pick])
            rows.append({
                "shape": name, "scheme": "revsub", "level": level, "vertices": rep.vertices,
                "triangles": rep.triangles, "max_deviation": float(d.max()), "size": exact.size,
                "volume_error": (rep.volume - exact.volume) / exact.volume,
                "area_error": (rep.area - exact.area) / exact.area,
            })
    return rows


def write_report(md_path: str, png_path: str, levels=range(7)) -> float:
    """docs/accuracy.md and its plot, from measurements made now. Returns the seconds taken."""
    import time

    from .export import write_atomic

    t0 = time.perf_counter()
    rows, gap = compare(levels)
    t_compare = time.perf_counter() - t0
    extra = extra_rows(levels)
    plot(rows, png_path)
    seconds = time.perf_counter() - t0
    rel_png = Path(png_path).name
    lo, hi = levels[0], levels[-1]
    text = f"""# Accuracy against exact revolves

*Generated by `make docs` (`revsub.compare.write_report`); every number below was measured when
this page was written. Reproduce the first table with `revsub compare --levels {lo}..{hi}`.*

revsub's scheme makes circles exact, so its sphere, cylinder and torus are the exact solids: every
output vertex lies on the exact surface, to rounding error. Catmull–Clark — the stationary scheme,
every tension 1 — on the *same* control cages converges to a different surface. Both are measured
against build123d's exact `Sphere`, `Cylinder` and `Torus` (OCC): the largest distance from an
output vertex to the exact surface (analytic; cross-checked against OCC's point-to-shape distance
on sampled vertices, agreement {gap:.1e} of the size), and the volume and area of the triangle
mesh against the exact solid's (OCC GProp), as signed relative errors.

The models are `examples/sphere.rsub` (r = 10, an 8-gon), `examples/cylinder.rsub` (r = 10,
h = 20, sharp corners) and `examples/torus.rsub` (R = 30, r = 10), with their default params.

![convergence]({rel_png})

{format_table(rows, gap)}

The mesh is inscribed in the exact surface (its vertices are on it), so its volume and area are
a little smaller: a polyhedral approximation whose error falls 4-fold per level (order 2 in the
edge length). Catmull–Clark's vertices are on its own limit surface, which misses the exact one
by the deviation shown at every level; its volume and area errors settle at that surface's error
instead of going to zero.

## More shapes

Against exact OCC solids, with OCC's point-to-shape distance on {400} sampled vertices per row:
{"; ".join(f"**{k}**: {v}" for k, v in EXTRA.items())}. The vase's exact solid is the OCC
revolve of revsub's own limit profile (the B-rep that `revsub build` writes to STEP), so its
deviation shows what the mesh adds to the smooth surface — at the finest level, the fitted
B-spline's own tolerance.

{format_table(extra, None)}

Measured in {seconds:.0f} s (the three-shape comparison alone: {t_compare:.1f} s).
"""
    write_atomic(md_path, lambda fh: fh.write(text.encode("utf-8")))
    return seconds
