"""The one build pipeline: compile → plan → build and check → write, atomically.

    from revsub.build import Options, load, Run

    model = load(Source.from_file("vase.rsub"), Options(overrides={"r": 25}))
    run = Run(model)
    written = run.write(model.exports)        # or [output_target("out.stl", ...)]

1. `load`: the language's passes and the model's checks (`revsub.model.load`), every
   diagnostic at once; the triangle budget of the whole run is checked there, from topology.
2. `Run.plan`: the files a run writes, checked against the budgets of bytes, files and STEP
   work before any geometry (each refusal says its estimate and the flag that raises it).
3. `Run.result` / `Run.brep`: every mesh a run needs is built and checked (the limit curve
   does not cross itself; revsub's own checks of the mesh, and manifold3d's with
   ``manifold=True``), every B-rep built and validated (OCC), before any file is written.
4. `Run.write`: every file is written into a temporary file beside its target, and only when
   all of them are complete are they renamed over their targets (`revsub.export.Staging`):
   nothing is written if anything fails.

The command line, the plugins, ``compare`` and ``render`` call this module; it is the only
place that decides what gets built and written.
"""

from __future__ import annotations

import errno
import os
import shutil

from .errors import EnvironmentFailure, InternalError, MissingDependency, UsageError
from .lang.records import field, record
from .lang.source import Diagnostic, RsubError, Source
from .lang.vocabulary import MAX_BYTES, MAX_FILES, MAX_STEP_POINTS, MAX_TRIANGLES
from .model import Composite, ExportTarget, Leaf, Model, Shape, post_order


@record
class Options:
    """What a run may change in a model and how much it may do.

    overrides: ``-D`` values by param name; origins: how each is named in messages (default
    ``-D NAME=VALUE``); levels: ``--levels``; tolerance: ``--tolerance`` (meshes within that
    distance of the limit surface, instead of levels); out_dir: ``--out-dir``; the budgets.
    """

    overrides: dict = field(default_factory=dict)
    origins: dict | None = None
    levels: int | None = None
    tolerance: float | None = None
    out_dir: str | None = None
    max_triangles: int = MAX_TRIANGLES
    max_bytes: int = MAX_BYTES
    max_files: int = MAX_FILES
    max_step_points: int = MAX_STEP_POINTS


def load(source: Source, options: Options | None = None, *, only=None) -> Model:
    """The checked Model of ``source`` (`revsub.model.load` with the options). ``only``: the
    shapes the run builds, or a function of the Description returning them."""
    from .model import load as load_model

    o = options or Options()
    return load_model(source, o.overrides, levels=o.levels, max_triangles=o.max_triangles,
                      only=only, out_dir=o.out_dir, origins=o.origins, tolerance=o.tolerance)


@record
class Result:
    """A built shape: the kernel's `RevolvedMesh`, its triangles and revsub's report of them."""

    shape: Shape
    revolved: object  # revsub.kernel.RevolvedMesh (None for a Composite)
    mesh: object  # revsub.solid.TriMesh
    report: object  # revsub.solid.MeshReport
    #: a Composite's unit normals (N, 3) float64 at its vertices: the revolved surfaces' exact
    #: ones placed, manifold3d's interpolation on the intersection curves
    composite_normals: object = None

    @property
    def normals(self):
        """Unit normals (N, 3) float64 at the mesh's vertices."""
        if self.revolved is None:
            return self.composite_normals
        return self.revolved.normals


@record
class Written:
    """A file a run wrote: the target, and the triangles it holds (0 for STEP)."""

    target: ExportTarget
    shapes: tuple[Shape, ...]
    triangles: int


def estimate_bytes(fmt: str, vertices: int, triangles: int, step_points: int = 0) -> int:
    """An upper estimate of the bytes of a file, from the counts alone (before any geometry).

    Per vertex and triangle: STL 50 B a triangle; PLY 24 B a vertex, 13 B a triangle; GLB 24 B
    a vertex (positions, normals), 12 B a triangle; OBJ text at most 76 B a vertex and 36 B a
    triangle; 3MF, deflated, 40 and 20 (its text is 96 and 48 at most, and compresses 5-fold
    on revsub's meshes: 91 MB for 5.2 million triangles). STEP: 16 KB a control point (a bound
    on the fitted knots and OCC's entities per point).
    """
    per = {
        "stl": (0, 50),
        "ply": (24, 13),
        "glb": (24, 12),
        "obj": (76, 36),
        "3mf": (40, 20),
    }
    if fmt == "step":
        return 4096 + 16384 * step_points
    pv, pt = per[fmt]
    return 1024 + pv * vertices + pt * triangles


class Run:
    """Builds the results of one Model and writes them. Results and B-reps are built once each
    and kept (a solid exported twice is built once)."""

    def __init__(self, model: Model, options: Options | None = None, *, manifold: bool = False):
        self.model = model
        self.options = options or Options()
        self.manifold = manifold
        self._results: dict[str, Result] = {}
        #: revolved shapes built only as operands of shape expressions: (revolved, TriMesh)
        self._operands: dict[str, tuple] = {}
        self._breps: dict[str, tuple] = {}

    # -- planning -------------------------------------------------------------------------

    def plan(self, targets) -> list[ExportTarget]:
        """Check the targets against the budgets of files, bytes and STEP work, from topology
        alone. Raises RsubError at the export that crosses a budget (UsageError for ``-o``)."""
        o = self.options
        targets = list(targets)
        if len(targets) > o.max_files:
            self._refuse(targets[o.max_files], f"this run would write {len(targets)} files, over "
                         f"the budget of {o.max_files} (raise --max-files)")
        total = 0
        for t in targets:
            v = tris = points = 0
            for name in t.shapes:
                shape = self.model.shapes[name]
                v, tris = v + shape.size[0], tris + shape.size[1]
                points += (shape.step_points if isinstance(shape, Composite)
                           else shape.profile.points.shape[0])
            if t.format == "step" and points > o.max_step_points:
                self._refuse(t, f"the smooth B-rep of {shape.kind} '{shape.name}' would be fitted "
                             f"to {points:,} control points, over the STEP budget of "
                             f"{o.max_step_points:,} (raise --max-step-points)")
            total += estimate_bytes(t.format, v, tris, points)
            if total > o.max_bytes:
                self._refuse(t, f"this run would write about {total:,} bytes by this file, over "
                             f"the budget of {o.max_bytes:,} (raise --max-bytes)")
        return targets

    def _refuse(self, target: ExportTarget, message: str):
        src = self.model.description.source
        if target.span is None:
            raise UsageError(message)
        raise RsubError([Diagnostic(message, src, target.span)])

    # -- building -------------------------------------------------------------------------

    def result(self, name: str) -> Result:
        """The built and checked mesh of shape ``name``. Raises InternalError when a check
        fails (a bug in revsub: the model's checks should have refused the shape)."""
        if name not in self._results and isinstance(self.model.shapes[name], Composite):
            self._results[name] = self._composite(self.model.shapes[name])
        if name not in self._results:
            from .solid import InvalidMesh, TriMesh, check_result, to_manifold

            shape = self.model.shapes[name]
            if name in self._operands:  # built for a shape expression already
                revolved, mesh = self._operands.pop(name)
            elif shape.limit_check_reads_mesh:  # the check reads the mesh's own samples
                revolved = shape.mesh()
                self.model.check_limit(name, revolved)
                mesh = TriMesh.from_revolved(revolved)
            else:
                self.model.check_limit(name)
                revolved = shape.mesh()
                mesh = TriMesh.from_revolved(revolved)
            try:
                report = check_result(mesh, solid=shape.kind == "solid", genus=shape.genus,
                                      size=shape.size)
                if self.manifold and shape.kind == "solid":
                    to_manifold(mesh, genus=shape.genus)
            except InvalidMesh as exc:
                raise InternalError(f"{shape.kind} {name}: the mesh failed its checks: "
                                    f"{exc}") from None
            self._results[name] = Result(shape, revolved, mesh, report)
        return self._results[name]

    def _composite(self, shape: Composite) -> Result:
        """A shape expression's mesh: every revolved shape built once and placed per copy
        (`revsub.solid.place`), the booleans by manifold3d on float64 meshes, the result
        checked like any solid (watertight, no zero-area triangle, positive volume) and against
        the triangle budget; genus and bodies as manifold3d and the mesh give them."""
        from .solid import (
            InvalidMesh,
            TriMesh,
            boolean,
            check_report,
            is_empty,
            measure,
            mesh_of,
            operand_checks,
            place,
            solid_of,
        )

        def placed(leaf: Leaf):
            r = self.result(leaf.shape.name)
            return place(r.mesh, r.normals, leaf.matrix)

        checked: set[str] = set()

        def operand(leaf: Leaf):
            """A placed solid's Manifold. A shape built only for this expression is checked
            by manifold3d's construction of it (status, nothing collapsed, its genus,
            positive volume: `operand_checks`) and its counts against the prediction,
            instead of measuring its mesh as well (revsub's `measure` repeats those)."""
            name = leaf.shape.name
            if name in self._results:
                r = self._results[name]
                return solid_of(*place(r.mesh, r.normals, leaf.matrix))
            if name not in self._operands:
                self.model.check_limit(name)
                revolved = leaf.shape.mesh()
                self._operands[name] = (revolved, TriMesh.from_revolved(revolved))
            revolved, mesh = self._operands[name]
            man = solid_of(*place(mesh, revolved.normals, leaf.matrix))
            if name not in checked:
                try:
                    operand_checks(man, mesh, genus=leaf.shape.genus, size=leaf.shape.size)
                except InvalidMesh as exc:
                    raise InternalError(f"solid {name}: the mesh failed its checks: "
                                        f"{exc}") from None
                checked.add(name)
            return man

        if shape.kind == "surface":  # one surface, placed
            mesh, normals = placed(shape.tree)
            genus = None
        else:
            def combine(node, parts):
                out = boolean(parts, node.op)
                if is_empty(out):
                    self._empty(node)
                return out

            try:
                result = post_order(shape.tree, operand, combine)
                mesh, normals, genus = mesh_of(result)
            except InvalidMesh as exc:
                raise InternalError(f"solid {shape.name}: {exc}") from None
        src = self.model.description.source
        measured = measure(mesh)
        zero = measured.zero_area
        if zero:  # coincident or touching surfaces: manifold3d keeps collinear slivers there
            raise RsubError([Diagnostic(
                f"the booleans of {shape.kind} '{shape.name}' leave {zero:,} degenerate "
                "(zero-area) triangles where surfaces of its shapes coincide or touch (such as "
                "copies of a shape that is symmetric about z, turned by around): move the "
                "shapes so that their surfaces cross or stay apart", src, shape.spec.span)])
        try:
            # revsub's checks of the mesh read back; manifold3d's of it are those of the
            # boolean's own result (its genus is the one reported), so it is not rebuilt
            report = check_report(measured, solid=shape.kind == "solid", genus=genus, size=None)
        except InvalidMesh as exc:
            raise InternalError(f"{shape.kind} {shape.name}: the mesh failed its checks: "
                                f"{exc}") from None
        budget = self.options.max_triangles
        if report.triangles > budget:
            raise RsubError([Diagnostic(
                f"{shape.kind} '{shape.name}' has {report.triangles:,} triangles after its "
                f"booleans, over the budget of {budget:,} (raise --max-triangles)", src,
                shape.spec.span)])
        return Result(shape, None, mesh, report, normals)

    def _empty(self, node) -> None:
        from .lang.source import printable

        src = self.model.description.source
        names = [f"'{printable(t)}'" for t in node.texts]
        if node.op == "intersection":
            msg = f"the intersection of {' and '.join(names)} is empty: they do not overlap"
        else:
            taken = " and ".join(names[1:])
            msg = (f"the difference {' - '.join(names)} is empty: {taken} "
                   f"cover{'s' if len(names) == 2 else ''} all of {names[0]}")
        raise RsubError([Diagnostic(msg, src, node.span)])

    def brep(self, name: str, *, fewest_faces: bool = False):
        """(TopoDS_Shape, info) of shape ``name``, validated by OCC (`occ_shape`).
        ``fewest_faces``: one face per smooth stretch (the plugins' option), instead of faces
        cut so that OCC's default volume integration is accurate."""
        key = (name, fewest_faces)
        if key not in self._breps:
            from .export.brep import VOLUME_TOLERANCE, occ_composite, occ_shape

            shape = self.model.shapes[name]
            self.model.check_limit(name)
            if isinstance(shape, Composite):  # the same expression on the smooth B-reps
                self._breps[key] = occ_composite(
                    shape, lambda leaf: self.brep(leaf.shape.name, fewest_faces=fewest_faces),
                    self._empty, post_order)
                return self._breps[key]
            tolerance = None if fewest_faces else VOLUME_TOLERANCE
            from .model import ShellShape

            if isinstance(shape, ShellShape):
                self._breps[key] = self._wall_brep(shape, tolerance)
                return self._breps[key]
            self._breps[key] = occ_shape(shape, volume_tolerance=tolerance)
        return self._breps[key]

    def _wall_brep(self, shape, tolerance):
        """A wall's B-rep: a hollow solid is its whole revolve less its offset
        (`occ_hollow`); an open profile's wall with flat rims its sheet thickened
        (`occ_thick`), on the side the mesh's wall is (OpenCASCADE's face normals follow the
        profile's order: the offset is −T read from the profile's first point); with round
        rims the sheet, its offset and a torus face at each free end sewn into a solid
        (`occ_round_wall`); an open wall checked against the exact wall's volume."""
        from .export.brep import occ_hollow, occ_round_wall, occ_shape, occ_thick, occ_volume

        occ, info = occ_shape(shape.whole, volume_tolerance=tolerance)
        info = {**info, "method": f"{info['method']}+offset"}
        if shape.profile.kind != "open":
            return occ_hollow(occ, shape.shell, shape.name), info
        exact = shape.limit_measures[0]
        if shape.rim == "round":
            walls = iter((occ_round_wall(occ, shape.shell, shape.rims, info["size"],
                                         shape.name),))
        else:
            pts = shape.profile.points
            reversed_ = pts[-1, 0] == 0.0 and pts[0, 0] != 0.0  # read from its end on the axis
            walls = (occ_thick(occ, offset, shape.name) for offset in
                     ((shape.shell, -shape.shell) if reversed_ else (-shape.shell, shape.shell)))
        for wall in walls:
            if abs(occ_volume(wall) - exact) <= 1e-6 * exact:
                return wall, info
        raise InternalError(f"solid {shape.name}: the B-rep of its wall does not have the "
                            "wall's volume")

    # -- writing --------------------------------------------------------------------------

    def write(self, targets) -> list[Written]:
        """Plan, build and check everything the targets need, then write every file; nothing
        is written if anything fails. Returns what was written, in order."""
        from .export import MeshItem, Staging
        from .export.files import early_writeback
        from .export.formats import FORMATS, mesh_writer

        targets = self.plan(targets)
        for t in targets:  # build and check everything first
            for name in t.shapes:
                if FORMATS[t.format].smooth:
                    self._step_ready()
                    self.brep(name)
                else:
                    r = self.result(name)
                    if FORMATS[t.format].float32:
                        self._float32_ok(t, r)
        written = []
        formatted: dict[tuple, str] = {}  # (shapes, format) -> their staged file
        units = self.model.units
        current = targets[0].path if targets else ""
        try:
            with Staging() as stage:
                for t in targets:
                    current = t.path
                    shapes = tuple(self.model.shapes[n] for n in t.shapes)
                    title = ", ".join(s.name for s in shapes)
                    tmp = stage.temporary(t.path)
                    if FORMATS[t.format].smooth:
                        from .export.brep import occ_compound
                        from .export.step import write_occ_step

                        occ = (self.brep(t.shape)[0] if len(shapes) == 1 else
                               occ_compound([self.brep(s.name)[0] for s in shapes]))
                        write_occ_step(tmp, occ, units=units, name=title,
                                       file_name=os.path.basename(t.path), atomic=False,
                                       part_names=[s.name for s in shapes]
                                       if len(shapes) > 1 else None)
                        written.append(Written(t, shapes, 0))
                        continue
                    results = [self.result(s.name) for s in shapes]
                    same = formatted.get((t.shapes, t.format))
                    if same is not None:  # the same shapes in the same format: copy the bytes
                        shutil.copyfile(same, tmp)
                    else:
                        # normals only for a format that stores them: an STL's are its
                        # faces', and a revolved mesh's vertex normals are computed on demand
                        normals = FORMATS[t.format].normals
                        items = [MeshItem(s.name, r.mesh, s.kind == "solid",
                                          r.normals if normals else None)
                                 for s, r in zip(shapes, results, strict=True)]
                        with open(tmp, "wb") as fh:
                            mesh_writer(t.format)(items, units)(early_writeback(fh))
                        formatted[(t.shapes, t.format)] = tmp
                    written.append(Written(t, shapes,
                                           sum(int(r.mesh.triangles.shape[0]) for r in results)))
                current = "the outputs"
                stage.commit()
        except OSError as exc:
            raise _environment(exc, current) from None
        return written

    def _float32_ok(self, target: ExportTarget, result: Result) -> None:
        """STL and GLB store float32: refuse a mesh that rounding would break."""
        from .solid import float32_collapse

        broken = float32_collapse(result.mesh)
        if broken:
            big = float(abs(result.mesh.vertices).max())
            self._refuse(target, f"{target.format.upper()} stores coordinates as float32, and at "
                         f"this size and distance from the origin (coordinates up to {big:.3g}) "
                         f"rounding would collapse {broken:,} triangles or vertices of "
                         f"{result.shape.kind} '{result.shape.name}': export .obj, .ply or .3mf "
                         "(float64), or move the model nearer the origin")

    def _step_ready(self) -> None:
        from .export.step import check_occ

        check_occ()


def _environment(exc: OSError, path: str) -> EnvironmentFailure:
    """A clear message for a failure of the file system while writing."""
    hint = {
        errno.ENOSPC: "free some space or write elsewhere",
        errno.EDQUOT: "the disk quota is used up: free some space or write elsewhere",
        errno.EACCES: "check the folder's permissions",
        errno.EPERM: "check the folder's permissions",
        errno.EROFS: "the file system is read-only: write elsewhere",
        errno.ENOENT: "the folder was removed while revsub was writing",
    }.get(exc.errno, "check the disk and the folder")
    return EnvironmentFailure(f"cannot write {path}: {exc.strerror or exc} ({hint}); nothing "
                              "was written")


__all__ = [
    "MAX_BYTES",
    "MAX_FILES",
    "MAX_STEP_POINTS",
    "MissingDependency",
    "Options",
    "Result",
    "Run",
    "Written",
    "estimate_bytes",
    "load",
]
