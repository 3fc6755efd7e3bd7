"""The `revsub` command line (contract section 5).

    revsub build FILE.rsub [-o OUT] [--solid NAME] [-D NAME=VALUE]... [--levels K]
                           [--max-triangles N]
    revsub check FILE.rsub [-D NAME=VALUE]... [--json] [--levels K] [--max-triangles N]
    revsub params FILE.rsub [--json | --schema] [-D NAME=VALUE]... [-p FILE.json -P SET]
    revsub sweep FILE.rsub -o TEMPLATE [-D NAME=LIST]... [-p FILE.json [-P SET]...] [--jobs N]
                 [--scheduler ADDRESS] [--shard I/N] [--manifest FILE] [--resume]
                 [--solid NAME]
    revsub compare [--levels A..B] [--json] [--plot FILE.png]
    revsub render FILE.rsub -o FILE.png [--solid NAME] [--view iso|front|top] [--size WxH]
                  [--cage]
    revsub plot-profile FILE.rsub -o FILE.png [--profile NAME]
    revsub view FILE.rsub [--solid NAME] [-D NAME=VALUE]... [-p FILE.json -P SET] [--port P]
                [--host HOST] [--no-browser]
    revsub --version | --help

Exit status: 0 success, 2 a problem with the input, the arguments or the output path, 1 an
internal error. Heavy modules (numpy, lark, and OCP for STEP only) are imported by the commands
that need them, so ``revsub --help`` starts at once.
"""

from __future__ import annotations

import argparse
import os
import sys

from . import __version__
from .errors import STOP_SIGNALS, UsageError
from .lang.vocabulary import (
    MAX_BYTES,
    MAX_FILES,
    MAX_STEP_POINTS,
    MAX_TRIANGLES,
    SWEEP_MAX_BYTES,
    SWEEP_MAX_FILES,
    SWEEP_MAX_TRIANGLES,
)

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors: status 2, one clear line
        self.print_usage(sys.stderr)
        sys.stderr.write(f"revsub: error: {message}\n")
        raise SystemExit(EXIT_INPUT)


class _Skipped:
    """A command's parser not built (`_parser` with ``only``): takes its arguments, keeps none."""

    def add_argument(self, *args, **kwargs):
        return None

    def add_mutually_exclusive_group(self, *args, **kwargs):
        return self


class _OnlyCommand:
    """The subparsers of `_parser`, building only the parser of command ``only`` (argparse
    makes every parser and argument at once: ~10 ms of every run for the eleven commands)."""

    def __init__(self, sub, only: str):
        self._sub, self._only = sub, only

    def add_parser(self, name, **kwargs):
        return self._sub.add_parser(name, **kwargs) if name == self._only else _Skipped()


def _command(argv: list[str]) -> str | None:
    """The command of a command line (its first word that is not a flag), or None."""
    return next((a for a in argv if not a.startswith("-")), None)


def _parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line's parser; ``only``: a command, the one whose parser is built (another
    command, or an unknown one, is then not recognised: for those the whole parser)."""
    p = _Parser(
        prog="revsub",
        description="Compile .rsub models of smooth solids of revolution (Morin-Warren-Weimer "
        "subdivision) into meshes and CAD files.",
        epilog="Exit status: 0 success, 2 a problem with the input, the arguments or the output "
        "path, 1 an internal error.",
    )
    p.add_argument("--version", action="version", version=f"revsub {__version__}")
    p.add_argument("--debug", action="store_true", help="show Python tracebacks of errors")

    # the flags the commands share, once each
    debug = _Parser(add_help=False)
    debug.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show Python tracebacks of errors")
    model = _Parser(add_help=False, parents=[debug])
    model.add_argument("file", metavar="FILE.rsub", help="the model")
    defines = _Parser(add_help=False)
    defines.add_argument("-D", dest="defines", action="append", default=[],
                         metavar="NAME=VALUE", help="override a param (repeatable)")
    # -- parameter sets (contract 7.4) --
    sets = _Parser(add_help=False)
    sets.add_argument("-p", dest="param_file", metavar="FILE.json", default=None,
                      help="an OpenSCAD parameter-set file")
    sets.add_argument("-P", dest="param_sets", action="append", default=[], metavar="SET",
                      help="the parameter set of -p to apply before -D")
    # --
    build = _Parser(add_help=False, parents=[defines])
    build.add_argument("--levels", type=_levels, metavar="K",
                       help="override the levels of every revolve (0..12)")
    build.add_argument("--tolerance", type=_tolerance, metavar="E", default=None,
                       help="mesh every solid and surface within E (model units) of its exact "
                       "surface, with the fewest triangles: levels along the profile and around "
                       "the axis are chosen separately (instead of --levels)")
    build.add_argument("--max-triangles", type=_positive, metavar="N", default=None,
                       help=f"triangle budget of the whole run (default {MAX_TRIANGLES:,})")
    writes = _Parser(add_help=False)
    writes.add_argument("--out-dir", metavar="DIR", default=None,
                        help="write the file's exports under DIR instead of the model's folder")
    writes.add_argument("--max-bytes", type=_positive, metavar="N", default=None,
                        help=f"bytes the run may write (default {MAX_BYTES:,})")
    writes.add_argument("--max-files", type=_positive, metavar="N", default=None,
                        help=f"files the run may write (default {MAX_FILES})")
    writes.add_argument("--max-step-points", type=_positive, metavar="N", default=None,
                        help="profile control points a STEP export may fit (default "
                        f"{MAX_STEP_POINTS:,})")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    if only is not None:
        sub = _OnlyCommand(sub, only)

    b = sub.add_parser(
        "build", parents=[model, build, writes, sets],
        help="write the model's exports, or one result with -o",
        description="Without -o, run the file's export statements; with -o, "
        "write one solid or surface (pick it with --solid) and ignore them. "
        "Formats by extension: .stl .obj .ply .3mf .glb .step/.stp",
    )
    b.add_argument("-o", dest="output", metavar="OUT", help="write one result to this file")
    b.add_argument("--solid", metavar="NAME", help="the solid or surface to write with -o")
    c = sub.add_parser(
        "check", parents=[model, build, sets],
        help="check the model and report every solid and surface",
        description="Check the model, build every solid and surface and report "
        "name, kind, profile points, segments, levels, vertices, triangles, "
        "watertight, genus, volume, area and bounding box.",
    )
    c.add_argument("--json", action="store_true", help="print one JSON object")
    cmp = sub.add_parser(
        "compare", parents=[debug],
        help="measure revsub and Catmull-Clark against exact sphere, cylinder and torus",
        description="Build the sphere, cylinder and torus examples at each level, with revsub "
        "and with Catmull-Clark on the same cage, and measure them against build123d's exact "
        "solids (needs the [cad] extra).",
    )
    cmp.add_argument("--levels", dest="range", default="0..6", metavar="A..B",
                     help="levels to measure (default 0..6)")
    cmp.add_argument("--json", action="store_true", help='print {"rows": [...]}')
    cmp.add_argument("--plot", metavar="FILE.png", help="draw the convergence picture")
    rd = sub.add_parser("render", parents=[model, build],
                        help="a shaded picture of a solid or surface (PNG)",
                        description="Render a solid or surface headless into a PNG.")
    rd.add_argument("-o", dest="output", metavar="FILE.png", required=True, help="the picture")
    rd.add_argument("--solid", metavar="NAME", help="the solid or surface to draw")
    rd.add_argument("--view", choices=("iso", "front", "top"), default="iso")
    rd.add_argument("--size", default="800x600", metavar="WxH", help="pixels (default 800x600)")
    rd.add_argument("--cage", action="store_true", help="draw the control cage over it")
    pp = sub.add_parser("plot-profile", parents=[model, defines],
                        help="the profiles, their subdivision and limit curves",
                        description="Plot every profile (or one) of a model: control polygon, "
                        "subdivided polygons and limit curve (needs matplotlib).")
    pp.add_argument("-o", dest="output", metavar="FILE.png", required=True, help="the picture")
    pp.add_argument("--profile", metavar="NAME", help="only this profile")
    vw = sub.add_parser("view", parents=[model, build, sets],
                        help="show the model in the browser, rebuilt on every save",
                        description="Serve a page on 127.0.0.1 that shows every solid and "
                        "surface (orbit, pan, zoom, fit, cage, section), a control per param, "
                        "and rebuilds on every save of the model. Ctrl-C stops it.")
    vw.add_argument("--solid", metavar="NAME", help="show only this solid or surface")
    vw.add_argument("--port", type=_port, default=0, metavar="P",
                    help="the port (default: a free one)")
    vw.add_argument("--no-browser", action="store_true", help="print the URL, open no browser")
    vw.add_argument("--host", metavar="HOST", default=None,
                    help="serve on this address (0.0.0.0: every interface) instead of 127.0.0.1; "
                    "anyone who can reach it can see the model")
    pr = sub.add_parser("params", parents=[model, defines, sets],
                        help="list the params and their default values")
    pr_out = pr.add_mutually_exclusive_group()
    pr_out.add_argument("--json", action="store_true", help='print {"NAME": value, ...}')
    pr_out.add_argument("--schema", action="store_true",
                        help="print OpenSCAD's parameter-export JSON (for customizer front ends)")
    # -- sweep (contract 7.5; revsub/sweep.py runs it) --
    sw = sub.add_parser(
        "sweep", parents=[model, build, writes, sets],
        help="build every variant of a model: lists of -D values and parameter sets",
        description="Build the product of every -D NAME=LIST (V, V1,V2,... or START:STEP:END, "
        "inclusive) and every -P set (every set of -p when -P is absent), each to the path of "
        "TEMPLATE ({NAME} of a param, {set}, {index}), with one manifest row per variant. "
        "--max-files, --max-bytes and --max-triangles bound the whole sweep (defaults "
        f"{SWEEP_MAX_FILES:,} files, {SWEEP_MAX_BYTES // 2**30} GiB, {SWEEP_MAX_TRIANGLES:,} "
        "triangles) and each variant.",
        epilog="Exit status: 0 every variant built, 2 a variant failed on its input (the others "
        "are built), 1 an internal error.",
    )
    sw.add_argument("-o", dest="output", metavar="TEMPLATE", required=True,
                    help="output path of each variant, with {NAME}, {set} and {index} fields")
    sw.add_argument("--solid", metavar="NAME", help="the solid or surface to write")
    sw.add_argument("--jobs", type=_positive, metavar="N", default=None,
                    help="local worker processes (default: the cores)")
    sw.add_argument("--scheduler", metavar="ADDRESS", default=None,
                    help="run on a Dask distributed cluster (tcp://HOST:PORT; needs "
                    "revsub[distributed])")
    sw.add_argument("--shard", metavar="I/N", default=None,
                    help="build every N-th variant from the I-th (I from 1 to N)")
    sw.add_argument("--manifest", metavar="FILE", default=None,
                    help="the manifest (.csv, or .jsonl for JSON lines; default "
                    "MODEL.manifest.csv in the template's folder)")
    sw.add_argument("--resume", action="store_true",
                    help="skip variants whose output and manifest row match the model and params")
    # --
    fm = sub.add_parser("fmt", parents=[debug], help="format models in the canonical layout",
                        description="Print each model in the canonical layout (comments kept), "
                        "or check or rewrite the files. Exit status 1 with --check if a file "
                        "would change.")
    fm.add_argument("files", metavar="FILE.rsub", nargs="+", help="the models")
    how = fm.add_mutually_exclusive_group()
    how.add_argument("--check", action="store_true", help="only name the files that would change")
    how.add_argument("--write", action="store_true", help="rewrite the files in place (atomic)")
    sub.add_parser("lsp", parents=[debug], help="the language server (LSP over stdio)",
                   description="Run the .rsub language server on standard input and output "
                   "(needs the [lsp] extra).")
    return p


def _levels(text: str) -> int:
    try:
        k = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if not 0 <= k <= 12:
        raise argparse.ArgumentTypeError(f"levels must be from 0 to 12 (got {k})")
    return k


def _tolerance(text: str) -> float:
    try:
        e = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not (e > 0 and e < float("inf")):
        raise argparse.ArgumentTypeError(f"the tolerance must be a positive number (got {text})")
    return e


def _port(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"'{text}' is not a port (1 to 65535)")
    return int(text)


def _positive(text: str) -> int:
    try:
        k = int(text.replace("_", "").replace(",", ""))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if k < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 (got {k})")
    return k


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    _argparse_messages_once()
    only = _command(argv)
    # the parser of the command alone when the line names one (help, usage errors and every
    # other line: the whole parser, which lists every command)
    args = _parser(only if only in _COMMANDS and "-h" not in argv and "--help" not in argv
                   else None).parse_args(argv)
    if args.command is None:
        _parser().print_help(sys.stderr)
        return EXIT_INPUT
    debug = getattr(args, "debug", False)
    if args.command in _MESHING:
        _keep_freed_memory()
    from .errors import RevsubError
    from .lang.source import RsubError, printable

    _terminate_as_interrupt()
    try:
        return _COMMANDS[args.command](args)
    except RsubError as exc:
        if debug:
            raise
        _err(exc.render())
        return EXIT_INPUT
    except RevsubError as exc:  # usage, environment, missing extras, internal
        if debug:
            raise
        if exc.exit_status == EXIT_INTERNAL:
            _err(f"revsub: internal error: {printable(str(exc))}\n(please report it with the "
                 "model)")
        else:
            _err(f"revsub: error: {printable(str(exc))}")
        return exc.exit_status
    except KeyboardInterrupt:
        # every write has unwound: a further signal (while the interpreter shuts down) ends
        # the process at once, with no traceback from a handler
        _default_signals()
        _err("revsub: interrupted")
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except OSError as exc:  # the environment: stdout on a full disk, a deleted working folder
        if debug:
            raise
        _err(f"revsub: error: {printable(str(exc.strerror or exc))} ({_where(exc)})")
        return EXIT_INPUT
    except Exception as exc:  # an internal error: a bug in revsub
        if debug:
            raise
        _err(f"revsub: internal error: {type(exc).__name__}: {printable(str(exc))}\n"
             "(run again with --debug for the traceback, and please report it)")
        return EXIT_INTERNAL


def _json():
    import json  # only for the commands that print JSON

    return json


def _err(text: str) -> None:
    """Print to standard error, never failing on a closed or full stream."""
    try:
        print(text, file=sys.stderr)
    except (OSError, ValueError):
        pass


def _where(exc: OSError) -> str:
    if exc.filename:
        from .lang.source import printable

        return f"at {printable(str(exc.filename))}"
    return "writing the output"


def _argparse_messages_once() -> None:
    """argparse asks gettext for its messages while it builds a parser (18 times for `build`
    alone), and gettext looks for the translation files anew each time (the locale's names
    normalised, a stat per folder: half of building the parser under LANG=C.UTF-8): each
    message is looked up once per process. The same messages; a locale changed while the
    process runs is not seen (revsub never changes it)."""
    import functools
    import gettext

    if not isinstance(argparse._, functools._lru_cache_wrapper):
        argparse._ = functools.lru_cache(maxsize=None)(gettext.gettext)


#: the commands that build meshes (numpy's temporaries: `_keep_freed_memory`)
_MESHING = frozenset({"build", "check", "compare", "render", "sweep", "view"})


def _keep_freed_memory() -> None:
    """glibc's malloc, for this process: blocks under 64 MiB from the heap, and up to 128 MiB
    of freed memory kept there. Its defaults give memory back as soon as 128 KiB are free at
    the top of the heap and map every block over 128 KiB anew (a threshold raised only by
    frees), so the kernel's numpy temporaries (a profile sampled for a tolerance, a mesh)
    page-fault afresh each time: a quarter of a vase's `--tolerance` sampling. A 100,000-point
    check: 50,800 page faults by default, 33,000 with blocks under 4 MiB from the heap, 23,600
    under 64 MiB. Blocks of 64 MiB and more are still mapped and given back on their own.
    Without glibc, nothing."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes  # numpy imports it too

    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return
    mallopt(-1, 128 << 20)  # M_TRIM_THRESHOLD
    mallopt(-3, 64 << 20)  # M_MMAP_THRESHOLD


def _terminate_as_interrupt() -> None:
    """SIGTERM, SIGHUP, SIGQUIT, SIGUSR1 and SIGUSR2 (a killed job, a closed terminal, a stray
    signal) unwind like Ctrl-C, so a write in progress removes its temporary files and leaves
    the previous outputs intact."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    _handle(STOP_SIGNALS[1:], handler)  # SIGINT is Python's KeyboardInterrupt already


def _default_signals() -> None:
    import signal

    _handle(STOP_SIGNALS, signal.SIG_DFL)


def _handle(names, handler) -> None:
    """``handler`` for each signal of ``names`` that this system has (from the main thread)."""
    import signal

    for sig in names:
        if hasattr(signal, sig):
            try:
                signal.signal(getattr(signal, sig), handler)
            except ValueError:  # not the main thread
                pass


def set_overrides(args, *, several: bool = False) -> list[tuple[str | None, dict, dict]]:
    """The parameter sets of ``-p FILE -P SET`` as (set name, overrides, origins), in the order
    of the -P flags (every set of the file when -P is absent and ``several``; the only one
    otherwise); [(None, {}, {})] without -p."""
    path, names = getattr(args, "param_file", None), list(getattr(args, "param_sets", []))
    if path is None:
        if names:
            raise UsageError(f"-P {names[0]}: a parameter set needs its file: -p FILE.json")
        return [(None, {}, {})]
    from .lang.paramsets import read_parameter_sets

    ps = read_parameter_sets(path)
    if not names:
        names = ps.names()
        if not names:
            raise UsageError(f"-p {path}: the file holds no parameter sets")
        if len(names) > 1 and not several:
            shown = ", ".join(names)
            raise UsageError(f"-p {path} holds {len(names)} parameter sets ({shown}): pick one "
                             "with -P SET")
    if len(names) > 1 and not several:
        raise UsageError(f"-P {names[1]}: one parameter set at a time (revsub sweep builds "
                         "several)")
    seen = set()
    out = []
    for n in names:
        if n in seen:
            raise UsageError(f"-P {n} is given twice")
        seen.add(n)
        out.append((n, *ps.pick(n)))
    return out


def _options(args):
    """The run's `revsub.build.Options` from the shared flags."""
    from .build import Options
    from .lang.compile import parse_override

    ((_, overrides, origins),) = set_overrides(args)
    overrides, origins = dict(overrides), dict(origins)
    for text in getattr(args, "defines", []):
        try:
            name, value = parse_override(text)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        overrides[name] = value
        origins[name] = f"-D {text.strip()}"
    budgets = {k: getattr(args, k) for k in ("max_triangles", "max_bytes", "max_files",
                                             "max_step_points") if getattr(args, k, None)}
    tolerance = getattr(args, "tolerance", None)
    if tolerance is not None and getattr(args, "levels", None) is not None:
        raise UsageError("--levels and --tolerance ask for the mesh in two ways: give one")
    out_dir = getattr(args, "out_dir", None)
    if out_dir is not None and not os.path.isdir(out_dir):
        raise UsageError(f"--out-dir {out_dir}: no such folder")
    return Options(overrides=overrides, origins=origins, levels=getattr(args, "levels", None),
                   tolerance=tolerance, out_dir=out_dir, **budgets)


def _load(args, *, only=None):
    """The checked Model of the file named on the command line, and the run's Options."""
    from .build import load
    from .lang.source import Source

    options = _options(args)
    return load(Source.from_file(args.file), options, only=only), options


def _cmd_params(args) -> int:
    from .lang.compile import compile_source
    from .lang.source import Diagnostics, Source

    options = _options(args)
    source = Source.from_file(args.file)
    d = Diagnostics(source, options.origins)
    desc = compile_source(source, options.overrides, diagnostics=d)
    d.raise_if_any()
    if args.schema:
        print(_json().dumps(_schema(desc, args.file), sort_keys=True, separators=(",", ":")))
    elif args.json:
        print(_json().dumps(desc.params))
    else:
        width = max((len(k) for k in desc.params), default=0)
        for k, v in desc.params.items():
            print(f"{k:<{width}}  {_num(v)}")
    return EXIT_OK


def _schema(desc, path: str) -> dict:
    """OpenSCAD's parameter-export JSON (its ``export_param``): ``title`` the file's stem;
    per param ``name``, ``caption`` (the description, when there is one), ``group``
    ("Parameters" before any ``group``, as OpenSCAD), ``type`` "number", ``initial``, and with
    a range ``min`` and ``max``; ``step`` when one is written. OpenSCAD leaves out
    ``parameters`` when there are none, and writes its keys sorted, without spaces."""
    rows = []
    for name, info in desc.param_info.items():
        group = info.group if info.group is not None else "Parameters"
        row = {"name": name, "type": "number", "initial": desc.params.get(name, info.default)}
        if group:  # OpenSCAD leaves out an empty group
            row["group"] = group
        if info.description:
            row["caption"] = info.description
        if info.lo is not None and info.hi is not None:
            row["min"], row["max"] = info.lo, info.hi
        if info.step is not None:
            row["step"] = info.step
        rows.append(row)
    stem = os.path.splitext(os.path.basename(path))[0]
    out: dict = {"title": stem or "Unnamed"}
    if rows:
        out["parameters"] = rows
    return out


def _num(v: float) -> str:
    return f"{v:.12g}"


def _row(result) -> dict:
    from .solid import bodies

    shape, rep = result.shape, result.report
    composite = result.revolved is None  # a shape expression (contract 7.3)
    limit = (None, None) if composite else shape.limit_measures
    return {
        "name": shape.name,
        "kind": "expression" if composite else shape.profile.kind,
        "vertices": rep.vertices,
        "triangles": rep.triangles,
        "watertight": rep.watertight,
        "genus": rep.genus,  # a shape expression's: as manifold3d reports it (the same count)
        "bodies": bodies(result.mesh, solid=shape.kind == "solid"),
        "volume": rep.volume if shape.kind == "solid" else None,
        "area": rep.area,
        "bbox": [list(rep.bbox[0]), list(rep.bbox[1])],
        "limit_volume": limit[0] if shape.kind == "solid" else None,
        "limit_area": limit[1],
    }


def _cmd_check(args) -> int:
    from .build import Run
    from .errors import InternalError
    from .model import Shape
    from .solid import InvalidMesh, confirm_solid

    model, options = _load(args)
    # the exact measures of each plain revolve before any mesh is built: their temporaries
    # (60 MB for 100,000 points) free again for the meshes, not added to them (peak 146 ->
    # 92 MB traced). A wall's or a partial revolve's may raise what its mesh explains better
    for shape in model.shapes.values():
        if type(shape) is Shape:
            shape.limit_measures  # noqa: B018 (a cached property, kept for the rows)
    run = Run(model, options)  # its checks measure what check reports
    results = [run.result(name) for name in model.shapes]
    for r in results:  # manifold3d's acceptance, where the checks do not prove it already
        if r.revolved is not None and r.shape.kind == "solid":
            try:
                confirm_solid(r.mesh, genus=r.shape.genus)
            except InvalidMesh as exc:
                raise InternalError(f"solid {r.shape.name}: the mesh failed its checks: "
                                    f"{exc}") from None
    rows = {id(r): _row(r) for r in results}  # once each: bodies() walks the whole mesh
    out = {
        "solids": [rows[id(r)] for r in results if r.shape.kind == "solid"],
        "surfaces": [rows[id(r)] for r in results if r.shape.kind == "surface"],
    }
    if args.json:
        print(_json().dumps(out))
        return EXIT_OK
    for r in [r for r in results if r.shape.kind == "solid"] + [
        r for r in results if r.shape.kind == "surface"
    ]:
        row, shape = rows[id(r)], r.shape
        lo, hi = row["bbox"]
        if r.revolved is None:  # a shape expression
            head = [("kind", f"{shape.kind} (shape expression)"),
                    ("placed shapes", f"{len(shape.leaves)} "
                                      f"({', '.join(shape.revolved)})")]
        else:
            head = [
                ("kind", f"{shape.kind} ({row['kind']} profile)"),
                ("profile points", f"{shape.profile.points.shape[0]}"),
                *([("tolerance", f"{_num(shape.tolerance)} (profile samples "
                                 f"{r.revolved.profile.shape[0]}, ring "
                                 f"{r.revolved.ring.shape[0]})")]
                  if shape.tolerance is not None else
                  [("segments", f"{shape.segments}"), ("levels", f"{shape.levels}")]),
            ]
        lines = [
            *head,
            ("vertices", f"{row['vertices']:,}"),
            ("triangles", f"{row['triangles']:,}"),
            ("watertight", "yes" if row["watertight"] else "no"),
            ("genus", "-" if row["genus"] is None else str(row["genus"])),
            ("bodies", str(row["bodies"])),
            ("volume (mesh)", "-" if row["volume"] is None else _num(row["volume"])),
            ("area (mesh)", _num(row["area"])),
            ("limit volume", "-" if row["limit_volume"] is None else _num(row["limit_volume"])),
            ("limit area", "-" if row["limit_area"] is None else _num(row["limit_area"])),
            ("bounding box",
             f"({', '.join(_num(x) for x in lo)}) .. ({', '.join(_num(x) for x in hi)})"),
        ]
        print(f"{row['name']}:")
        for k, v in lines:
            print(f"  {k:<15} {v}")
    if results:
        print("(volume and area are the mesh's; the limit ones are the exact surface's)")
    if not model.shapes:
        print(f"{_shown(args.file)}: no solids or surfaces")
    return EXIT_OK


def _shown(path: str) -> str:
    """A path as the user would name it: relative to the working folder when it lies inside
    it, else absolute; control characters escaped."""
    from .lang.source import printable

    full = os.path.abspath(path)
    rel = os.path.relpath(full)
    return printable(full if rel.startswith(os.pardir) else rel)


def _cmd_build(args) -> int:
    from .build import Run
    from .lang.records import replace
    from .model import output_target, pick_name

    if args.output is not None:
        target = output_target(args.output, args.file)
        model, options = _load(args, only=lambda desc: {pick_name(desc, args.solid)})
        targets = [replace(target, shape=pick_name(model.description, args.solid))]
    else:
        if args.solid is not None:
            raise UsageError(
                "--solid picks the result written with -o; without -o the file's "
                "export statements are run"
            )
        model, options = _load(args, only=lambda desc: {n for e in desc.exports
                                                        for n in e.shapes})
        if not model.exports:
            raise UsageError(f"{_shown(args.file)} has no export statements; write one result "
                             "with -o OUT")
        targets = model.exports
    for w in Run(model, options).write(targets):
        what = f"{w.triangles:,} triangles" if w.target.format != "step" else "smooth B-rep"
        shapes = ", ".join(f"{s.kind} {s.name}" for s in w.shapes)
        print(f"wrote {_shown(w.target.path)} ({shapes}, {what})")
    return EXIT_OK


def _picture_target(output: str, model_file: str) -> None:
    from .model import same_file

    if same_file(output, model_file):
        raise UsageError(f"-o {output}: this would overwrite the model file itself")
    if os.path.splitext(output)[1].lower() != ".png":
        raise UsageError(f"-o {output}: the picture is written as .png")


def _cmd_render(args) -> int:
    from .build import Run
    from .model import pick_name
    from .render import check_cage, check_size, render

    _picture_target(args.output, args.file)
    w, sep, h = args.size.lower().partition("x")
    if not (sep and w.strip().isdigit() and h.strip().isdigit()):
        raise UsageError(f"--size {args.size}: expected WxH in pixels, e.g. 800x600")
    try:
        size = check_size((int(w), int(h)))
    except ValueError as exc:
        raise UsageError(f"--size {args.size}: {exc}") from None
    model, options = _load(args, only=lambda desc: {pick_name(desc, args.solid)})
    shape = model.pick(args.solid)
    if args.cage and not hasattr(shape, "profile"):
        raise UsageError(f"--cage: {shape.kind} '{shape.name}' is a shape expression, made of "
                         "several revolved shapes; render one of them with --cage")
    if args.cage:
        try:
            check_cage(shape)
        except ValueError as exc:
            raise UsageError(f"--cage: {exc}") from None
    result = Run(model, options).result(shape.name)
    try:
        render(shape, args.output, view=args.view, size=size, cage=args.cage,
               mesh=result.mesh if result.revolved is None or getattr(result.revolved, "caps", ())
               else result.revolved)
    except OSError as exc:
        raise UsageError(f"cannot write {args.output}: {exc.strerror or exc}") from None
    print(f"wrote {_shown(args.output)} ({shape.kind} {shape.name}, {args.view} view)")
    return EXIT_OK


def _cmd_plot_profile(args) -> int:
    from .render import plot_profile

    _picture_target(args.output, args.file)
    model, _ = _load(args, only=set())
    try:
        plot_profile(model, args.output, profile=args.profile)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"cannot write {args.output}: {exc.strerror or exc}") from None
    print(f"wrote {_shown(args.output)}")
    return EXIT_OK


def _cmd_compare(args) -> int:
    from .compare import compare, format_table, parse_levels, plot

    try:
        levels = parse_levels(args.range)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    rows, gap = compare(levels)
    if args.plot:
        try:
            plot(rows, args.plot)
        except OSError as exc:
            raise UsageError(f"cannot write {args.plot}: {exc.strerror or exc}") from None
    if args.json:
        print(_json().dumps({"rows": rows}))
    else:
        print(format_table(rows, gap))
    return EXIT_OK


def _cmd_sweep(args) -> int:
    from .sweep import run_command

    return run_command(args)


def _cmd_view(args) -> int:
    from .view import serve

    param_file = getattr(args, "param_file", None)
    return serve(args.file, solid=args.solid, options=_options(args), port=args.port,
                 open_browser=not args.no_browser, quiet=not getattr(args, "debug", False),
                 host=args.host, param_file=param_file,
                 reload=None if param_file is None else lambda: _options(args))


def _cmd_fmt(args) -> int:
    from .fmt import run

    return run(args.files, check=args.check, write=args.write)


def _cmd_lsp(args) -> int:
    from .lsp import serve

    return serve()


_COMMANDS = {"build": _cmd_build, "check": _cmd_check, "params": _cmd_params,
             "compare": _cmd_compare, "render": _cmd_render, "plot-profile": _cmd_plot_profile,
             "sweep": _cmd_sweep, "view": _cmd_view,
             "fmt": _cmd_fmt, "lsp": _cmd_lsp}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
