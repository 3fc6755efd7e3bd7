"""`revsub sweep`: a family of variants of one model, built on a local process pool or a Dask
cluster (contract 7.5).

    revsub sweep vase.rsub -o "out/vase-{r}-{h}.stl" -D r=10:5:30 -D h=40,60 --jobs 2

1. `variants`: the product of the ``-P`` sets (outermost; every set of ``-p`` when ``-P`` is
   absent) and the ``-D NAME=LIST`` lists in the order given, the last one varying fastest.
   A LIST is ``V``, ``V1,V2,...`` or ``START:STEP:END`` (OpenSCAD's order, END included when
   it is on the grid; computed in decimal from the text, so ``0:0.1:1`` has 11 values).
2. `Template`: the output path of each variant, from ``{NAME}`` (a param's value, with an
   optional format spec ``{r:05.1f}``), ``{set}`` and ``{index}`` (from 0); an unknown field,
   or two variants on one path, is refused before any work.
3. `plan`: each variant is loaded (the language's and the model's checks: about 1 ms) in this
   process, so that its input errors are reported without building it, and so that the whole
   sweep's files, bytes and triangles are checked against the budgets before any geometry.
4. The engine runs one task per variant that passed: a task carries the model's text and the
   variant's overrides (never geometry or OCP objects) and builds through `revsub.build` —
   the one pipeline. The local pool's workers (forkserver, or spawn where there is none: no
   fork of a process that may hold threads) import revsub once and write each file
   atomically in place; Dask's workers build into a private folder and return the bytes, which
   this process writes atomically (`revsub.export.Staging`), so the outputs are the same bytes
   on either engine and the workers need no shared file system.
5. The manifest gets one row per variant as it finishes (CSV, or JSON lines for ``.jsonl``),
   flushed at once, so an interrupted sweep keeps every finished output and its row; at the
   end it is rewritten in variant order. A row holds the variant's `key` (a hash of the model
   text, the params, the output format, the options and revsub's version) and the output's
   sha256, which ``--resume`` checks before it skips a variant.

Ctrl-C stops submitting work, lets the variants in progress finish (their files are written
whole) and records them; a second Ctrl-C stops them too, and their temporary files are
removed. This module imports only the standard library at import time (``revsub --help``
stays fast); numpy, manifold3d and the writers are imported where a variant is built.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import os
import signal
import string
import sys
import time
from dataclasses import dataclass, field
from decimal import Decimal, InvalidOperation

from .errors import STOP_SIGNALS, EnvironmentFailure, RevsubError, UsageError
from .lang.vocabulary import SWEEP_MAX_BYTES, SWEEP_MAX_FILES, SWEEP_MAX_TRIANGLES

#: most variants of one sweep (before the budgets of files and bytes are even looked at): a
#: product of lists is refused at this size before it is enumerated
MAX_VARIANTS = 1_000_000
#: most values of one LIST
MAX_LIST = 100_000
#: seconds to reach a Dask scheduler before giving up (a TCP probe first, then Dask's own
#: handshake: an unreachable scheduler is reported within 10 s)
PROBE_SECONDS = 3
CONNECT_SECONDS = 6
#: manifest columns, in order (contract 7.5), then revsub's own: the variant's key (for
#: --resume) and the output file's sha256
COLUMNS = ("index", "set", "params", "output", "status", "message", "vertices", "triangles",
           "volume", "area", "bbox", "seconds", "key", "sha256")

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


# -- lists and variants ------------------------------------------------------------------------


def _decimal(text: str, flag: str) -> Decimal:
    t = text.strip()
    try:
        v = Decimal(t)
    except InvalidOperation:
        raise UsageError(f"{flag}: '{t}' is not a number") from None
    if not v.is_finite() or not t or t.lower().lstrip("+-").startswith(("inf", "nan")):
        raise UsageError(f"{flag}: '{t}' is not a finite number")
    return v


def parse_list(text: str, flag: str = "-D") -> list[float]:
    """The values of a LIST: ``V``, ``V1,V2,...`` or ``START:STEP:END`` (inclusive, OpenSCAD's
    order). Raises UsageError for an empty or malformed list, a zero step or one that goes
    away from END, or more than MAX_LIST values."""
    t = text.strip()
    if not t:
        raise UsageError(f"{flag}: the list of values is empty")
    if ":" in t:
        parts = t.split(":")
        if len(parts) != 3:
            raise UsageError(f"{flag}: a range is START:STEP:END (got {len(parts)} parts)")
        start, step, end = (_decimal(p, flag) for p in parts)
        if step == 0:
            raise UsageError(f"{flag}: the step of a range cannot be 0")
        if (end - start) * step < 0:
            raise UsageError(f"{flag}: the step {step} goes away from END {end}: the range "
                             "is empty (START:STEP:END)")
        count = int((end - start) / step) + 1  # exact: decimals from the text
        if count > MAX_LIST:
            raise UsageError(f"{flag}: the range has {count:,} values, over the limit of "
                             f"{MAX_LIST:,}")
        return [float(start + k * step) for k in range(count)]
    items = t.split(",")
    if len(items) > MAX_LIST:
        raise UsageError(f"{flag}: the list has {len(items):,} values, over the limit of "
                         f"{MAX_LIST:,}")
    out = []
    for item in items:
        if not item.strip():
            raise UsageError(f"{flag}: an empty value in the list '{t}'")
        out.append(float(_decimal(item, flag)))
    return out


def _fmt(v: float) -> str:
    """A number as a path or a message shows it: 20, 2.5, 0.1 (shortest round trip)."""
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e16 else repr(float(v))


@dataclass(frozen=True)
class Variant:
    """One variant: its index in the whole sweep, the parameter set it comes from (None
    without -p), its overrides and how each is named in messages."""

    index: int
    set: str | None
    overrides: dict
    origins: dict


def variants(sets, lists) -> list[Variant]:
    """The product of ``sets`` [(name, overrides, origins)] and ``lists`` [(name, values,
    flag text)], sets outermost, the last list varying fastest. -D values win over a set's."""
    import itertools

    total = len(sets)
    for _, values, _ in lists:
        total *= len(values)
    if total > MAX_VARIANTS:
        raise UsageError(f"this sweep has {total:,} variants, over the limit of "
                         f"{MAX_VARIANTS:,}")
    out = []
    index = 0
    for set_name, set_over, set_origins in sets:
        for combo in itertools.product(*(values for _, values, _ in lists)):
            over, origins = dict(set_over), dict(set_origins)
            for (name, _, _), v in zip(lists, combo, strict=True):
                over[name] = v
                origins[name] = f"-D {name}={_fmt(v)}"
            out.append(Variant(index, set_name, over, origins))
            index += 1
    return out


# -- the output template -----------------------------------------------------------------------


@dataclass(frozen=True)
class Template:
    """An output template: its literal text and fields (name, format spec)."""

    text: str
    parts: tuple  # (literal, field name or None, format spec)

    @classmethod
    def parse(cls, text: str) -> Template:
        try:
            parsed = list(string.Formatter().parse(text))
        except ValueError as exc:
            raise UsageError(f"-o {text}: {exc} (write {{{{ and }}}} for literal braces)") from None
        parts = []
        for literal, name, spec, conversion in parsed:
            if name is not None:
                if conversion is not None:
                    raise UsageError(f"-o {text}: '!{conversion}' is not allowed in a field")
                if not name.isidentifier():
                    raise UsageError(f"-o {text}: '{{{name}}}' is not a field: use {{NAME}} of "
                                     "a param, {set} or {index}")
                if "{" in (spec or ""):
                    raise UsageError(f"-o {text}: a field's format cannot hold another field")
            parts.append((literal, name, spec or ""))
        return cls(text, tuple(parts))

    def fields(self) -> list[str]:
        return [name for _, name, _ in self.parts if name is not None]

    def check(self, params, have_sets: bool) -> None:
        """Every field names a param, ``set`` (with -p) or ``index``."""
        from .lang.source import suggest

        known = [*params, "index", *(["set"] if have_sets else [])]
        for name in self.fields():
            if name == "set" and not have_sets:
                raise UsageError(f"-o {self.text}: {{set}} needs parameter sets (-p FILE.json)")
            if name not in known:
                raise UsageError(f"-o {self.text}: unknown field {{{name}}}{suggest(name, known)}"
                                 "; the fields are the params, {set} and {index}")

    def expand(self, index: int, set_name: str | None, params: dict) -> str:
        out = []
        for literal, name, spec in self.parts:
            out.append(literal)
            if name is None:
                continue
            if name == "index":
                value = index
            elif name == "set":
                value = set_name
                if any(c in value for c in "/\\\0") or value in (".", "..") or not value:
                    raise UsageError(f"-o {self.text}: the set name '{value}' cannot be part "
                                     "of a path")
            else:
                value = params[name]
            try:
                text = format(value, spec) if spec else (
                    _fmt(value) if isinstance(value, float) else str(value))
            except (ValueError, TypeError) as exc:
                raise UsageError(f"-o {self.text}: {{{name}:{spec}}}: {exc}") from None
            out.append(text)
        return "".join(out)

    def folder(self) -> str:
        """The leading folder of the template that holds no field ("" for the working one)."""
        return os.path.dirname(self.parts[0][0] if self.parts else "")


# -- one task ----------------------------------------------------------------------------------


@dataclass
class Row:
    """One manifest row."""

    index: int
    set: str | None
    params: dict
    output: str
    status: str = "ok"  # ok | error (the variant's input) | internal (a bug)
    message: str = ""
    vertices: int | None = None
    triangles: int | None = None
    volume: float | None = None
    area: float | None = None
    bbox: list | None = None
    seconds: float = 0.0
    key: str = ""
    sha256: str = ""

    def as_dict(self) -> dict:
        return {c: getattr(self, c) for c in COLUMNS}


def variant_key(text: str, params: dict, fmt: str, solid: str, options: dict) -> str:
    """The hash --resume compares: the model text, every param's value, the format, the shape,
    the mesh options and revsub's version."""
    from . import __version__

    h = hashlib.sha256()
    h.update(hashlib.sha256(text.encode("utf-8")).digest())
    h.update(json.dumps({"params": {k: repr(float(v)) for k, v in params.items()},
                         "format": fmt, "solid": solid, "options": options,
                         "revsub": __version__}, sort_keys=True).encode())
    return h.hexdigest()


#: the output of the variant this process is building and its identity before (None when not
#: building): an interrupt unwinds the build only until that output is renamed into place
_TARGET: tuple[str | None, object] | None = None


def _stoppable(target) -> bool:
    """Whether a build whose target is ``target`` may still be unwound: its output is not in
    place yet (the file is as it was before the build; a Dask build writes here later)."""
    return target is not None and (target[0] is None or _identity(target[0]) == target[1])


class _Guard:
    """Holds an interrupt back while a finished variant's output and its row are recorded, so
    no file is left without its row. With ``path`` (an output this block may write), an
    interrupt still unwinds the block until that file is renamed into place. ``hits``: the
    interrupts held (``hit``: any); the caller acts on them. Only the main thread can set
    handlers; elsewhere this does nothing."""

    def __init__(self, path: str | None = None):
        self.target = None if path is None else (path, _identity(path))
        self.hits = 0
        self._saved: dict = {}

    @property
    def hit(self) -> bool:
        return self.hits > 0

    def _handler(self, signum, frame) -> None:
        if _stoppable(self.target):
            raise KeyboardInterrupt
        self.hits += 1

    def __enter__(self) -> _Guard:
        import threading

        if threading.current_thread() is threading.main_thread():
            for name in STOP_SIGNALS:
                sig = getattr(signal, name, None)
                # an ignored signal stays ignored; one whose handler is not Python's is left
                if sig is not None and signal.getsignal(sig) not in (signal.SIG_IGN, None):
                    self._saved[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._saved.items():
            signal.signal(sig, handler)


def _worker_init() -> None:
    """A pool worker: Ctrl-C is the parent's to handle (it lets the variant in progress
    finish); SIGTERM (the parent's second Ctrl-C) unwinds a build until its output is renamed
    into place, so Staging removes its temporary file; after that, and between builds, it is
    ignored (the pool's shutdown then ends the worker). revsub's pipeline is imported once,
    before the first task."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def term(signum, frame):
        # between tasks the worker may hold the pool's queue locks: only a build unwinds; a
        # build whose file is in place finishes, so its row reaches the parent
        if _stoppable(_TARGET):
            raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, term)
    from . import build, solid  # noqa: F401  (warm: numpy, manifold3d, the writers)
    from .export import mesh  # noqa: F401


def build_variant(task: dict, text: str | None = None) -> tuple[dict, bytes | None]:
    """Build one variant through `revsub.build` and measure it. ``task``: the model's name,
    path and (unless given as ``text``) text, the variant's overrides and origins, the output,
    its format, the shape, the options; ``task["bytes"]`` True: write into a private folder
    and return the file's bytes (Dask), else write the output in place. Returns the row's
    fields and the bytes (or None)."""
    global _TARGET
    import tempfile

    from .build import Options, Run, load
    from .lang.source import RsubError, Source
    from .model import ExportTarget

    _TARGET = (None, None) if task["bytes"] else (task["output"], _identity(task["output"]))
    start = time.perf_counter()
    row: dict = {}
    data = None
    try:
        source = Source(task["name"], task["text"] if text is None else text, task["path"])
        options = Options(overrides=task["overrides"], origins=task["origins"], **task["options"])
        try:
            model = load(source, options, only={task["solid"]})
            run = Run(model, options)
            shape = model.shapes[task["solid"]]
            if task["bytes"]:
                # a memory file system where there is one: this copy is read back at once
                shm = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) \
                    else None
                with tempfile.TemporaryDirectory(prefix="revsub-sweep-", dir=shm) as tmp:
                    path = os.path.join(tmp, os.path.basename(task["output"]))
                    run.write([ExportTarget(shape.name, path, task["format"], None)])
                    with open(path, "rb") as fh:
                        data = fh.read()
                digest = hashlib.sha256(data).hexdigest()
            else:
                run.write([ExportTarget(shape.name, task["output"], task["format"], None)])
                digest = _file_sha256(task["output"])
            rep = run.result(shape.name).report
            row.update(vertices=int(rep.vertices), triangles=int(rep.triangles),
                       volume=float(rep.volume) if shape.kind == "solid" else None,
                       area=float(rep.area),
                       bbox=[[float(x) for x in rep.bbox[0]], [float(x) for x in rep.bbox[1]]],
                       sha256=digest, status="ok", message="")
        except RsubError as exc:
            row.update(status="error", message=exc.render())
        except RevsubError as exc:
            row.update(status="internal" if exc.exit_status == EXIT_INTERNAL else "error",
                       message=str(exc))
        except MemoryError:
            row.update(status="error", message="out of memory building this variant")
        except Exception as exc:  # a bug in revsub: reported, and the sweep goes on
            row.update(status="internal", message=f"{type(exc).__name__}: {exc}")
    finally:
        _TARGET = None
    row["seconds"] = round(time.perf_counter() - start, 6)
    return row, data


def _identity(path: str):
    """(device, inode, mtime) of a file, or None: a rename over it gives another."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino, st.st_mtime_ns


def _file_sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# -- the manifest ------------------------------------------------------------------------------


class Manifest:
    """The rows of a sweep, in a CSV or JSON-lines file: appended and flushed as each variant
    finishes; `finish` rewrites it atomically in variant order."""

    def __init__(self, path: str):
        self.path = path
        self.jsonl = path.lower().endswith(".jsonl")
        self.rows: dict[int, dict] = {}
        self._fh = None

    @staticmethod
    def read(path: str) -> list[dict]:
        """The rows of an existing manifest (a truncated last line, from a killed sweep, is
        left out); [] when there is none."""
        rows: list[dict] = []
        try:
            with open(path, encoding="utf-8", newline="") as fh:
                text = fh.read()
        except FileNotFoundError:
            return rows
        except (OSError, UnicodeDecodeError) as exc:
            raise UsageError(f"--resume: cannot read the manifest {path}: {exc}") from None
        if path.lower().endswith(".jsonl"):
            for line in text.splitlines():
                with contextlib.suppress(ValueError):
                    row = json.loads(line)
                    if isinstance(row, dict):
                        rows.append(row)
            return rows
        if not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]  # the partial last row
        for row in csv.DictReader(io.StringIO(text)):
            with contextlib.suppress(ValueError, TypeError):
                row["index"] = int(row["index"])
                row["params"] = json.loads(row["params"] or "{}")
                rows.append(row)
        return rows

    def _line(self, row: dict) -> str:
        if self.jsonl:
            return json.dumps(row) + "\n"
        out = io.StringIO()
        flat = dict(row)
        for k in ("params", "bbox"):
            flat[k] = "" if flat[k] is None else json.dumps(flat[k])
        for k in ("volume", "area"):
            if isinstance(flat[k], float):
                flat[k] = repr(flat[k])
        csv.DictWriter(out, COLUMNS, lineterminator="\n").writerow(
            {k: "" if v is None else v for k, v in flat.items()})
        return out.getvalue()

    def _header(self) -> str:
        return "" if self.jsonl else ",".join(COLUMNS) + "\n"

    def start(self, kept: list[dict]) -> None:
        """A new manifest holding ``kept`` (rows that --resume keeps), written atomically, then
        open for appending."""
        from .export import Staging

        for r in kept:
            self.rows[int(r["index"])] = r
        with Staging() as stage:
            tmp = stage.temporary(self.path)
            with open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(self._header())
                for r in sorted(kept, key=lambda r: int(r["index"])):
                    fh.write(self._line(r))
            stage.commit()
        self._fh = open(self.path, "a", encoding="utf-8", newline="")

    def add(self, row: dict) -> None:
        self.rows[row["index"]] = row
        self._fh.write(self._line(row))
        self._fh.flush()

    def finish(self) -> None:
        """Close, and rewrite the rows in variant order (atomically)."""
        from .export import Staging

        if self._fh is not None:
            self._fh.close()
            self._fh = None
        with Staging() as stage:
            tmp = stage.temporary(self.path)
            with open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(self._header())
                for i in sorted(self.rows):
                    fh.write(self._line(self.rows[i]))
            stage.commit()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _normal_row(row: dict) -> dict:
    """A manifest row read back from CSV, with its numbers as numbers."""
    out = dict(row)
    for k in ("vertices", "triangles"):
        with contextlib.suppress(TypeError, ValueError):
            out[k] = int(out[k]) if out[k] not in ("", None) else None
    for k in ("volume", "area", "seconds"):
        with contextlib.suppress(TypeError, ValueError):
            out[k] = float(out[k]) if out[k] not in ("", None) else None
    if isinstance(out.get("bbox"), str):
        out["bbox"] = json.loads(out["bbox"]) if out["bbox"] else None
    if out.get("set") == "":
        out["set"] = None
    return out


# -- the plan ----------------------------------------------------------------------------------


@dataclass
class Plan:
    """What a sweep will do: the tasks to run, the rows already known (input errors found while
    planning, variants --resume keeps) and the totals checked against the budgets."""

    tasks: list = field(default_factory=list)
    failed: list = field(default_factory=list)  # rows of variants refused while planning
    kept: list = field(default_factory=list)  # rows --resume keeps
    total: int = 0
    triangles: int = 0
    bytes: int = 0


def _budgets(args) -> tuple[dict, dict]:
    """(per-variant options of revsub.build.Options, the whole sweep's budgets)."""
    per = {}
    if args.max_triangles:
        per["max_triangles"] = args.max_triangles
    if args.max_step_points:
        per["max_step_points"] = args.max_step_points
    if args.max_bytes:
        per["max_bytes"] = args.max_bytes
    whole = {"files": args.max_files or SWEEP_MAX_FILES,
             "bytes": args.max_bytes or SWEEP_MAX_BYTES,
             "triangles": args.max_triangles or SWEEP_MAX_TRIANGLES}
    return per, whole


def plan(args, source, items: list[Variant], template: Template, per: dict, whole: dict,
         out_manifest: str, resume_rows: list[dict]) -> Plan:
    """Load every variant of this shard, expand its output, check collisions and budgets."""
    from .build import Options, Run, estimate_bytes, load
    from .lang.source import RsubError
    from .lang.vocabulary import FORMATS
    from .model import ExportTarget, pick_name, same_file, target_problem

    p = Plan(total=len(items))
    if len(items) > whole["files"]:  # before the variants are even loaded
        raise UsageError(f"this sweep would write {len(items):,} files ({len(items):,} "
                         f"variants), over the sweep's budget of {whole['files']:,} (raise "
                         "--max-files); nothing was written")
    mesh_opts = {"levels": args.levels, "tolerance": args.tolerance}
    seen: dict[str, int] = {}
    by_output = {}
    for r in resume_rows:
        by_output[(os.path.abspath(r.get("output", "")), str(r.get("key")))] = r
    # the default values of every param, for {NAME} of a param that no variant overrides
    try:
        default_model = load(source, Options(**per, **mesh_opts), only=set())
        defaults = dict(default_model.description.params)
    except RsubError:
        # a syntax error fails every variant alike: refused before any work; a problem of the
        # default values may be one that the variants' values do not have
        from .lang.parser import parse

        parse(source)
        defaults = None
    if defaults is not None:
        pick_name(default_model.description, args.solid)  # which shape: one answer for all
        _check_names(items, default_model.description)
        template.check(defaults, have_sets=any(v.set is not None for v in items))
    for v in items:
        params = dict(defaults or {})
        params.update(v.overrides)
        try:
            output = template.expand(v.index, v.set, params)
        except KeyError as exc:  # a field for a param of a model that did not load
            raise UsageError(f"-o {template.text}: unknown field {{{exc.args[0]}}}") from None
        full = os.path.abspath(output)
        if full in seen:
            varying = [n for n in template.fields()]
            why = ("the template has no field" if not varying else
                   f"its fields ({', '.join('{' + n + '}' for n in varying)}) do not tell them "
                   "apart")
            raise UsageError(f"-o {template.text}: variants {seen[full]} and {v.index} would "
                             f"both write {output}: {why}; add {{index}} or a field that "
                             "varies. Nothing was written")
        seen[full] = v.index
        problem = target_problem(full, output, source.path, disk=False)
        if problem is None and source.path and same_file(full, source.path):
            problem = "this would overwrite the model file itself"
        if problem is None and same_file(full, out_manifest):
            problem = "this would overwrite the manifest"
        if problem is not None:
            raise UsageError(f"-o {template.text}: variant {v.index}: {output}: {problem}")
        fmt = FORMATS[os.path.splitext(output)[1].lower()]
        row = Row(v.index, v.set, dict(params), output)
        try:
            options = Options(overrides=v.overrides, origins=v.origins, **per, **mesh_opts)
            model = load(source, options,
                         only=lambda desc: {pick_name(desc, args.solid)})
            name = pick_name(model.description, args.solid)
            row.params = dict(model.description.params)
            shape = model.shapes[name]
            Run(model, options).plan([ExportTarget(name, full, fmt, None)])
        except (RsubError, RevsubError) as exc:
            # the model did not load with these values: its params are the ones given (the
            # others, computed from them, are unknown: not the defaults' values)
            row.params = dict(v.overrides)
            row.status = "error"
            row.message = exc.render() if isinstance(exc, RsubError) else str(exc)
            p.failed.append(row)
            continue
        row.key = variant_key(source.text, row.params, fmt, name, mesh_opts)
        old = by_output.get((full, row.key))
        if old is not None and old.get("status") == "ok" and _output_matches(full, old):
            p.kept.append({**old, "index": v.index, "set": v.set})
            continue
        vertices, tris = shape.size
        p.triangles += tris
        p.bytes += estimate_bytes(fmt, vertices, tris, shape.profile.points.shape[0])
        p.tasks.append({"index": v.index, "set": v.set, "params": row.params, "output": full,
                        "shown": output, "format": fmt, "solid": name, "key": row.key,
                        "overrides": dict(v.overrides), "origins": dict(v.origins),
                        "options": {**per, **mesh_opts}, "name": source.name,
                        "path": source.path, "bytes": False})
    n = len(p.tasks)
    for what, amount, flag in (("files", n, "--max-files"),
                               ("bytes", p.bytes, "--max-bytes"),
                               ("triangles", p.triangles, "--max-triangles")):
        if amount > whole[what]:
            raise UsageError(f"this sweep would write about {amount:,} {what} ({n:,} variants), "
                             f"over the sweep's budget of {whole[what]:,} (raise {flag}); "
                             "nothing was written")
    return p


def _check_names(items: list[Variant], desc) -> None:
    """Every -D list and every set names params of the model: refused before any work (each
    variant would fail the same way)."""
    from .lang.source import suggest

    lets = set(desc.values) - set(desc.params)
    for v in items[:1] + [w for w in items[1:] if w.set != items[0].set]:
        for name in v.overrides:
            if name in desc.params:
                continue
            flag = v.origins.get(name, f"-D {name}").rpartition("=")[0] or f"-D {name}"
            if name in lets:
                raise UsageError(f"{flag}: '{name}' is a let (a constant); only params can be "
                                 "overridden")
            raise UsageError(f"{flag}: '{name}' is not a param of this model"
                             f"{suggest(name, desc.params)}")


def _output_matches(path: str, row: dict) -> bool:
    try:
        return bool(row.get("sha256")) and _file_sha256(path) == row["sha256"]
    except OSError:
        return False


# -- engines -----------------------------------------------------------------------------------


class _Progress:
    """done/total, rate and time left on a terminal (tqdm, to stderr); nothing otherwise."""

    def __init__(self, total: int, done: int = 0):
        self.bar = None
        if total and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, unit="variant", file=sys.stderr,
                            dynamic_ncols=True, leave=False)

    def update(self) -> None:
        if self.bar is not None:
            self.bar.update(1)

    def write(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run_inline(tasks, text, on_done) -> None:
    for t in tasks:
        # an interrupt stops the build until its file is in place; then it waits for the row
        with _Guard(t["output"]) as guard:
            row, _ = build_variant(t, text)
            on_done(t, row, None)
        if guard.hit:
            raise KeyboardInterrupt


def _mp_context():
    import multiprocessing as mp

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        # the server imports revsub's pipeline once; each worker is forked from it warm
        ctx.set_forkserver_preload(["revsub.sweep", "revsub.build", "revsub.solid",
                                    "revsub.export.mesh"])
        return ctx
    return mp.get_context("spawn")


#: seconds the pool's loop waits for a variant before it looks at the interrupts held
POLL_SECONDS = 0.1


def _run_pool(tasks, text, jobs: int, on_done, progress: _Progress) -> None:
    """The tasks on a local process pool. The parent takes no interrupt as an exception while
    the pool runs (one raised inside concurrent.futures' ``wait`` can leave a future's lock
    held, and the pool's shutdown then waits forever): a `_Guard` counts them and the loop acts
    on the count. The first lets the variants in progress finish, the second stops them; a
    finished variant's row is always recorded with its file."""
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=_mp_context(),
                               initializer=_worker_init)
    pending = {}
    todo = iter(tasks)
    seen = 0  # interrupts acted on
    with _Guard() as guard:
        try:
            while True:
                if guard.hits > seen:
                    seen = guard.hits
                    if seen > 1:
                        raise KeyboardInterrupt  # the second: stop the variants in progress
                    running = [f for f in pending if not f.cancel()]
                    for f in list(pending):
                        if f.cancelled():
                            del pending[f]
                    progress.write(f"revsub: interrupted: finishing the {len(running)} "
                                   "variant(s) in progress (Ctrl-C again stops them)")
                # at most 2 tasks a worker queued: an interrupt then has little to cancel
                while not seen and len(pending) < 2 * jobs:
                    t = next(todo, None)
                    if t is None:
                        break
                    pending[pool.submit(build_variant, t, text)] = t
                if not pending:
                    break
                done, _ = wait(pending, timeout=POLL_SECONDS, return_when=FIRST_COMPLETED)
                for f in done:
                    t = pending.pop(f)
                    try:
                        row, _ = f.result()
                    except KeyboardInterrupt:
                        continue  # stopped by a second Ctrl-C: no file, no row
                    except Exception as exc:  # the worker died (killed, out of memory)
                        row = {"status": "internal", "seconds": 0.0,
                               "message": f"the worker stopped: {exc}"}
                    on_done(t, row, None)
            if seen:
                raise KeyboardInterrupt
        except BaseException:
            _stop_workers(pool)
            pool.shutdown(wait=True, cancel_futures=True)
            # a variant that finished before its worker was stopped has its file: record it
            for f, t in pending.items():
                if f.done() and not f.cancelled() and f.exception() is None:
                    on_done(t, f.result()[0], None)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _stop_workers(pool) -> None:
    """SIGTERM to the pool's workers: each unwinds its build (its temporary file removed)."""
    procs = getattr(pool, "_processes", None) or {}
    for proc in list(procs.values()):
        with contextlib.suppress(OSError, AttributeError):
            os.kill(proc.pid, signal.SIGTERM)


def _connect(address: str):
    try:
        from distributed import Client
    except ImportError:
        from .errors import MissingDependency

        raise MissingDependency("--scheduler needs Dask: pip install 'revsub[distributed]'") \
            from None
    import logging

    for name in ("distributed", "distributed.client", "distributed.core", "distributed.comm"):
        logging.getLogger(name).setLevel(logging.CRITICAL)  # its own retries are not errors
    _probe(address)
    try:
        return Client(address, timeout=f"{CONNECT_SECONDS}s")
    except (OSError, TimeoutError) as exc:
        raise UsageError(f"--scheduler {address}: cannot reach the Dask scheduler within "
                         f"{CONNECT_SECONDS} s ({exc}); nothing was written") from None
    except Exception as exc:  # something answered, but not a Dask scheduler (MemoryError too)
        raise UsageError(f"--scheduler {address}: what answered there is not a Dask scheduler "
                         f"({type(exc).__name__}); nothing was written") from None


def _probe(address: str) -> None:
    """A plain TCP connection to a ``tcp://HOST:PORT`` (or ``HOST:PORT``) scheduler, so that a
    refused or unroutable address is reported at once rather than after Dask's retries."""
    import socket
    from urllib.parse import urlsplit

    text = address if "://" in address else f"tcp://{address}"
    parts = urlsplit(text)
    if parts.scheme != "tcp":
        return  # tls://, ucx://, inproc://: Dask's own handshake decides
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        raise UsageError(f"--scheduler {address}: expected tcp://HOST:PORT") from None
    if not host or port is None:
        raise UsageError(f"--scheduler {address}: expected tcp://HOST:PORT")
    try:
        socket.create_connection((host, port), timeout=PROBE_SECONDS).close()
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise UsageError(f"--scheduler {address}: cannot reach the Dask scheduler ({reason}); "
                         "nothing was written") from None


def _run_dask(tasks, text, client, on_done) -> None:
    from distributed import as_completed

    futures = []
    try:
        shared = client.scatter(text, broadcast=True, hash=False)
        for t in tasks:
            # the worker may be another machine: it writes into its own folder, and the model
            # is only text there (this process checked its paths and writes the files)
            t["bytes"], t["path"] = True, None
        futures = client.map(build_variant, tasks, text=shared, pure=False)
        index = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        done = as_completed(futures)
        # as in `_run_pool`: no interrupt is raised inside Dask's client (its locks, its
        # event loop's thread); the loop looks at the interrupts held between batches
        with _Guard() as waiting:
            while not done.is_empty():
                if waiting.hit:
                    raise KeyboardInterrupt
                batch = done.next_batch(block=False)
                if not batch:
                    time.sleep(POLL_SECONDS)
                for f in batch:
                    t = index[f.key]
                    try:
                        row, data = f.result()
                    except Exception as exc:  # the worker died or could not run revsub
                        row, data = {"status": "internal", "seconds": 0.0,
                                     "message": f"the Dask task failed: {exc}"}, None
                    # an interrupt stops the file's write until it is in place, then waits
                    # for its row
                    with _Guard(t["output"] if data is not None else None) as guard:
                        on_done(t, row, data)
                    if guard.hit:
                        raise KeyboardInterrupt
    finally:
        with contextlib.suppress(Exception):
            client.cancel(futures)


def _write_bytes(path: str, data: bytes) -> None:
    """A file built by a Dask worker, written here atomically."""
    from .export import Staging

    try:
        with Staging() as stage:
            tmp = stage.temporary(path)
            with open(tmp, "wb") as fh:
                fh.write(data)
            stage.commit()
    except OSError as exc:
        raise EnvironmentFailure(f"cannot write {path}: {exc.strerror or exc}; the sweep "
                                 "stopped (the files written so far are in the manifest)") \
            from None


# -- the command -------------------------------------------------------------------------------


def _shard(text: str | None) -> tuple[int, int]:
    if text is None:
        return 1, 1
    i, sep, n = text.partition("/")
    if not (sep and i.strip().isdigit() and n.strip().isdigit()):
        raise UsageError(f"--shard {text}: expected I/N, e.g. 1/4")
    i, n = int(i), int(n)
    if not 1 <= i <= n:
        raise UsageError(f"--shard {text}: I must be from 1 to N (got {i}/{n})")
    return i, n


def _lists(args) -> list[tuple[str, list[float], str]]:
    out, seen = [], set()
    for text in args.defines:
        name, sep, values = text.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UsageError(f"-D {text}: expected NAME=LIST (V, V1,V2,... or START:STEP:END)")
        if name in seen:
            raise UsageError(f"-D {name} is given twice: put every value in one list")
        seen.add(name)
        out.append((name, parse_list(values, f"-D {text.strip()}"), text))
    return out


def default_manifest(template: Template, model_file: str, shard: tuple[int, int]) -> str:
    stem = os.path.splitext(os.path.basename(model_file))[0] or "sweep"
    suffix = f".shard{shard[0]}of{shard[1]}" if shard[1] > 1 else ""
    return os.path.join(template.folder(), f"{stem}{suffix}.manifest.csv")


def run_command(args) -> int:
    """``revsub sweep``: returns the exit status (0 all ok, 2 a variant failed on its input,
    1 a variant hit an internal error)."""
    from .cli import set_overrides
    from .lang.source import Source, printable

    if args.jobs is not None and args.scheduler is not None:
        raise UsageError("--jobs runs the local pool and --scheduler a Dask cluster: give one")
    if args.levels is not None and args.tolerance is not None:
        raise UsageError("--levels and --tolerance ask for the mesh in two ways: give one")
    if args.out_dir is not None:
        raise UsageError("--out-dir moves the file's export statements; a sweep writes -o "
                         "TEMPLATE")
    shard = _shard(args.shard)
    template = Template.parse(args.output)
    lists = _lists(args)
    sets = set_overrides(args, several=True)
    source = Source.from_file(args.file)
    everything = variants(sets, lists)
    mine = [v for v in everything if v.index % shard[1] == shard[0] - 1]
    manifest_path = args.manifest or default_manifest(template, args.file, shard)
    _check_manifest(manifest_path, args)
    resume_rows = Manifest.read(manifest_path) if args.resume else []
    per, whole = _budgets(args)
    # collisions across the whole sweep (another shard's outputs included), then this shard
    if shard[1] > 1:
        _check_collisions(template, everything, source)
    p = plan(args, source, mine, template, per, whole, manifest_path, resume_rows)
    # the cluster is reached before anything is written
    client = _connect(args.scheduler) if args.scheduler is not None and p.tasks else None

    try:
        _prepare_outputs(p, args, source, manifest_path)
        manifest = Manifest(manifest_path)
        manifest.start([_normal_row(r) for r in p.kept])
    except BaseException:
        if client is not None:
            with contextlib.suppress(Exception):
                client.close(timeout=CONNECT_SECONDS)
        raise
    progress = _Progress(len(p.tasks) + len(p.failed), 0)
    counts = {"ok": 0, "error": 0, "internal": 0}
    began = time.perf_counter()

    def record(row: dict) -> None:
        manifest.add(row)
        counts[row["status"] if row["status"] in counts else "internal"] += 1
        if row["status"] != "ok":
            what = ", ".join(f"{k}={_fmt(v)}" for k, v in row["params"].items()
                             if k in _varied(lists, sets))
            head = f"revsub: variant {row['index']}" + (f" (set {row['set']})" if row["set"]
                                                         else "") + (f" ({what})" if what
                                                                     else "")
            progress.write(printable(head) + " failed:\n" + row["message"]
                           if row["status"] == "error" else
                           printable(head + f" hit an internal error: {row['message']}"))
        progress.update()

    def on_done(task: dict, result: dict, data: bytes | None) -> None:
        row = Row(task["index"], task["set"], task["params"], task["shown"], key=task["key"])
        for k, v in result.items():
            setattr(row, k, v)
        if data is not None and row.status == "ok":
            _write_bytes(task["output"], data)
        record(row.as_dict())

    try:
        for row in p.failed:
            record(row.as_dict())
        if p.tasks:
            jobs = args.jobs or _cores()
            if client is not None:
                _run_dask(p.tasks, source.text, client, on_done)
            elif jobs == 1 or len(p.tasks) == 1:
                _run_inline(p.tasks, source.text, on_done)
            else:
                _run_pool(p.tasks, source.text, min(jobs, len(p.tasks)), on_done, progress)
    finally:
        progress.close()
        manifest.close()
        if client is not None:
            with contextlib.suppress(Exception):
                client.close(timeout=CONNECT_SECONDS)
    manifest.finish()
    seconds = time.perf_counter() - began
    built = counts["ok"]
    parts = [f"{built} built"]
    if p.kept:
        parts.append(f"{len(p.kept)} kept (--resume)")
    if counts["error"]:
        parts.append(f"{counts['error']} failed")
    if counts["internal"]:
        parts.append(f"{counts['internal']} internal errors")
    rate = f", {built / seconds:.1f} variants/s" if built and seconds > 0 else ""
    print(f"swept {p.total} variant{'s' if p.total != 1 else ''} of {_shown(args.file)}: "
          f"{', '.join(parts)} in {seconds:.1f} s{rate}; manifest {_shown(manifest_path)}")
    if counts["internal"]:
        return EXIT_INTERNAL
    return EXIT_INPUT if counts["error"] else EXIT_OK


def _prepare_outputs(p: Plan, args, source, manifest_path: str) -> None:
    """The folders of the outputs and of the manifest (created), and the rules of every
    output file on disk (`revsub.model.target_problem`: a regular file revsub may replace)."""
    from .model import target_problem

    for t in p.tasks:
        os.makedirs(os.path.dirname(t["output"]), exist_ok=True)
        problem = target_problem(t["output"], t["shown"], source.path)
        if problem is not None:
            raise UsageError(f"-o {args.output}: variant {t['index']}: {problem}")
    os.makedirs(os.path.dirname(os.path.abspath(manifest_path)), exist_ok=True)


def _check_manifest(path: str, args) -> None:
    """The manifest is written as every output is: never over the model or the parameter-set
    file, and only as a regular file revsub may replace (no device, FIFO, folder or read-only
    file: `revsub.model.replace_problem`)."""
    from .model import replace_problem

    if same_file(path, args.file):
        raise UsageError(f"--manifest {path}: this would overwrite the model file")
    param_file = getattr(args, "param_file", None)
    if param_file is not None and same_file(path, param_file):
        raise UsageError(f"--manifest {path}: this would overwrite the parameter-set file "
                         f"{param_file}")
    if os.path.isdir(path):
        raise UsageError(f"--manifest {path}: a folder, not a file")
    problem = replace_problem(os.path.abspath(path), path)
    if problem is not None:
        raise UsageError(f"--manifest {path}: {problem}")


def _cores() -> int:
    """The cores this process may run on (a container's or a taskset's share)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _varied(lists, sets) -> set:
    names = {n for n, values, _ in lists if len(values) > 1}
    for _, over, _ in sets:
        names |= set(over)
    return names


def _shown(path: str) -> str:
    from .lang.source import printable

    full = os.path.abspath(path)
    rel = os.path.relpath(full)
    return printable(full if rel.startswith(os.pardir) else rel)


def same_file(a: str, b: str) -> bool:
    from .model import same_file as same

    return same(a, b)


def _check_collisions(template: Template, everything: list[Variant], source) -> None:
    """Two variants of the whole sweep (every shard) on one path: refused before work."""
    from .build import Options, load
    from .lang.source import RsubError

    try:
        defaults = dict(load(source, Options(), only=set()).description.params)
    except RsubError:
        return  # reported per variant
    seen: dict[str, int] = {}
    for v in everything:
        params = {**defaults, **v.overrides}
        try:
            full = os.path.abspath(template.expand(v.index, v.set, params))
        except KeyError:
            return
        if full in seen:
            raise UsageError(f"-o {template.text}: variants {seen[full]} and {v.index} would "
                             f"both write {full}; add {{index}} or a field that varies. "
                             "Nothing was written")
        seen[full] = v.index


__all__ = ["COLUMNS", "Manifest", "Template", "Variant", "build_variant", "parse_list",
           "run_command", "variants"]
