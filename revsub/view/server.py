"""`revsub view`: a page on 127.0.0.1 that shows a model and rebuilds it on every save.

Three parts, each in its own thread:

- `Session` holds the model's state: the last good meshes (`revsub.view.payload.encode` of a
  `revsub.build.Run`, with the budgets of ``build``), the current error (the CLI's text) and the
  values the page set. One builder thread builds on request; requests that arrive during a build
  are merged into one more build, so a burst of saves or slider moves costs at most two builds.
- A watcher polls the model file's (device, inode, mtime, size) every `POLL` seconds: an editor
  that saves by writing a new file and renaming it over the old one changes the inode, one that
  writes in place changes mtime or size, and a deleted file is seen as missing (the page says so,
  and the server waits for it to come back). A change is built once the file has been quiet for
  `DEBOUNCE` seconds. Polling (a stat per file per tick) needs no platform library and works
  on every file system, network ones included.
- A `ThreadingHTTPServer` bound to 127.0.0.1 (or ``--host``) serves the page, its static files
  (read into memory at start: only those names exist, so no path can reach the disk), the state
  as JSON, the mesh block, and server-sent events that push the state on every change.

Security: without ``--host`` the socket is bound to 127.0.0.1 and a connection from another
address is closed unanswered; requests whose Host is not ``127.0.0.1:PORT`` or
``localhost:PORT`` are refused (DNS rebinding; with ``--host`` also that name and IP literals at
the port, which no rebinding can produce); requests that change anything (POST) need the page's
random token in a header, which a page of another origin can neither read nor send without a
CORS preflight that is never granted; every response carries a Content-Security-Policy that
allows nothing but this server.
"""

from __future__ import annotations

import base64
import contextlib
import errno
import hashlib
import ipaddress
import json
import math
import mimetypes
import os
import re
import secrets
import socket
import socketserver
import sys
import threading
import time
from collections.abc import Callable
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from ..build import Options, Run, load
from ..errors import MissingDependency, RevsubError, UsageError
from ..lang.records import replace
from ..lang.source import RsubError, Source, printable
from .payload import encode, param_rows

STATIC = Path(__file__).resolve().parent / "static"
#: three.js, installed from web/package-lock.json by the Makefile (not kept in git)
THREE = STATIC / "vendor" / "three"


def check_three() -> None:
    """Raise MissingDependency (exit status 2) when three.js is not installed beside the page:
    a source checkout that has not run ``make three`` (a wheel always carries it)."""
    need = ("three.module.js", "three.core.js", "addons/controls/OrbitControls.js", "VERSION")
    if not all((THREE / rel).is_file() for rel in need):
        raise MissingDependency("revsub view needs three.js in revsub/view/static/vendor/three, "
                                "which this checkout has not installed: run `make three` (it "
                                "needs Node.js and npm), or install revsub from a wheel")
#: seconds between two looks at the watched files, and of quiet after a change before a build
POLL = 0.03
DEBOUNCE = 0.05
#: seconds between two keep-alive comments on an idle event stream
KEEPALIVE = 15.0
#: the largest request body (POST) accepted, in bytes
MAX_BODY = 65536
#: the longest name of a parameter set
MAX_SET_NAME = 100


def error_text(exc: BaseException) -> str:
    """The text the CLI prints for an error (``revsub build``'s standard error)."""
    if isinstance(exc, RsubError):
        return exc.render()
    if isinstance(exc, RevsubError):
        if exc.exit_status == 1:
            return (f"revsub: internal error: {printable(str(exc))}\n(please report it with the "
                    "model)")
        return f"revsub: error: {printable(str(exc))}"
    return (f"revsub: internal error: {type(exc).__name__}: {printable(str(exc))}\n"
            "(run again with --debug for the traceback, and please report it)")


def _shown(path: str) -> str:
    rel = os.path.relpath(path)
    return printable(path if rel.startswith(os.pardir) else rel)


def _stat_key(path: str):
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_dev, st.st_ino, st.st_mtime_ns, st.st_size)


def _set_value(v: float) -> str:
    """A param's value as OpenSCAD's parameter files write it: ``20``, ``0.25``."""
    return str(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)


def input_files(desc) -> tuple[str, ...]:
    """The files besides the model that a Description was built from (its ``svg`` profiles,
    contract 7.1), as absolute paths: ``desc.files`` when the compiler records them."""
    files = getattr(desc, "files", None) or ()
    return tuple(os.path.abspath(os.fspath(f)) for f in files)


def build_payload(source: Source, options: Options, solid: str | None = None):
    """(model, shapes, block, timing) of a model: every shape (or only ``solid``) built and
    checked by `revsub.build.Run` with the options' budgets, then encoded (`encode`); timing:
    seconds of building (``build``) and encoding (``encode``). Raises what the pipeline
    raises."""
    t0 = time.perf_counter()
    if solid is not None:
        from ..model import pick_name

        model = load(source, options, only=lambda d: {pick_name(d, solid)})
        names = [solid]
    else:
        model = load(source, options)
        names = list(model.shapes)
    run = Run(model, options)
    for name in names:
        run.result(name)
    t1 = time.perf_counter()
    shapes, block = encode(run, names)
    return model, shapes, block, {"build": t1 - t0, "encode": time.perf_counter() - t1}


class Session:
    """The state of one viewed model, safe to use from several threads.

    ``path``: the model file; ``solid``: show only this shape (``--solid``); ``options``: the
    run's `revsub.build.Options` (the command line's ``-D`` values and budgets); the page's
    values are applied over its overrides. ``param_file``: the ``-p FILE.json`` the options
    were made with, watched like the model: each save of it rebuilds with ``reload()``'s
    options (the set read again; its error shown in the page like a model's).
    """

    def __init__(self, path: str, *, solid: str | None = None, options: Options | None = None,
                 param_file: str | None = None, reload: Callable[[], Options] | None = None):
        self.given = path  # read by the name the user gave, so messages name it as the CLI does
        self.path = os.path.abspath(path)
        self.shown = _shown(self.path)
        self.solid = solid
        self.base = options or Options()
        self._param_file = None if param_file is None else os.path.abspath(param_file)
        self._reload = reload
        self._param_key = None if param_file is None else _stat_key(self._param_file)
        self._lock = threading.Condition()
        self._values: dict[str, float] = {}
        self._revision = 0
        self._mesh_revision = 0
        self._mesh: bytes = b""
        self._shapes: list[dict] | None = None
        self._units = ""
        self._params: list[dict] = []
        self._status = "starting"
        self._message: str | None = None
        self._timing: dict = {}
        self._inputs: tuple[str, ...] = ()
        self._building = False
        #: changes when the server restarts: a page of an earlier server reloads itself
        self.instance = secrets.token_hex(8)
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []

    # -- the state ------------------------------------------------------------------------

    def state(self) -> dict:
        """The JSON the page gets: revision (of the state), instance (of the server), file,
        status ("ok", "error", "missing"), message (the error's text, or None), building
        (a build is under way), params (`param_rows`), values (set in the page), mesh (None
        until a first good build: revision, url, bytes, units, shapes of `encode`), timing
        (seconds of the last build: build, encode)."""
        with self._lock:
            return self._state()

    def _state(self) -> dict:
        mesh = None
        if self._shapes is not None:
            mesh = {"revision": self._mesh_revision, "url": f"/api/mesh?r={self._mesh_revision}",
                    "bytes": len(self._mesh), "units": self._units, "shapes": self._shapes}
        return {"revision": self._revision, "instance": self.instance, "file": self.shown,
                "status": self._status, "message": self._message, "building": self._building,
                "params": self._params, "values": dict(self._values), "mesh": mesh,
                "timing": dict(self._timing)}

    def wait(self, after: int, timeout: float) -> dict | None:
        """The state once its revision is past ``after`` (None after ``timeout`` seconds or
        when the session stops)."""
        end = time.monotonic() + timeout
        with self._lock:
            while self._revision <= after and not self._stop.is_set():
                left = end - time.monotonic()
                if left <= 0:
                    return None
                self._lock.wait(min(left, 0.5))
            return None if self._stop.is_set() else self._state()

    def mesh(self, revision: int) -> bytes | None:
        """The mesh block of that revision, if it is still the current one."""
        with self._lock:
            return self._mesh if revision == self._mesh_revision and self._shapes else None

    def _publish(self, **changes) -> None:
        with self._lock:
            for k, v in changes.items():
                setattr(self, f"_{k}", v)
            self._revision += 1
            self._lock.notify_all()

    # -- building -------------------------------------------------------------------------

    def options(self) -> Options:
        """The run's Options: the command line's, with the page's values over its ``-D``."""
        with self._lock:
            values = dict(self._values)
        overrides = {**self.base.overrides, **values}
        origins = dict(self.base.origins or {})
        for name, v in values.items():
            origins[name] = f"{name}={_set_value(v)} (set in the viewer)"
        return replace(self.base, overrides=overrides, origins=origins)

    def build(self) -> None:
        """Build the model once and publish the result, or the error (the last good meshes
        stay)."""
        if _stat_key(self.path) is None:
            self._publish(status="missing", building=False,
                          message=f"{self.shown}: the file is missing (deleted or renamed); the "
                          "viewer shows the last good model and waits for it to come back")
            return
        self._publish(building=True)
        if self._reload is not None and _stat_key(self._param_file) != self._param_key:
            key = _stat_key(self._param_file)
            try:  # the -p file changed: its set read again (a bad file is shown, not fatal)
                self.base = self._reload()
            except Exception as exc:
                self._publish(status="error", message=error_text(exc), building=False)
                return
            self._param_key = key
        try:
            model, shapes, block, timing = build_payload(Source.from_file(self.given),
                                                         self.options(), self.solid)
        except Exception as exc:  # every error is shown in the page; the server goes on
            params = None
            with contextlib.suppress(Exception):
                from ..lang.compile import compile_source

                params = param_rows(compile_source(Source.from_file(self.given),
                                                   self.options().overrides))
            changes = {"status": "error", "message": error_text(exc), "building": False}
            if params is not None:
                changes["params"] = params
            self._publish(**changes)
            return
        with self._lock:
            mesh_revision = self._mesh_revision + 1
        self._publish(status="ok", message=None, building=False, shapes=shapes, mesh=block,
                      units=model.units, mesh_revision=mesh_revision,
                      params=param_rows(model.description), timing=timing,
                      inputs=input_files(model.description))

    def request(self) -> None:
        """Ask the builder thread for a build (merged with any already asked for)."""
        self._wake.set()

    def _builder(self) -> None:
        while not self._stop.is_set():
            if not self._wake.wait(0.5):
                continue
            self._wake.clear()
            if self._stop.is_set():
                return
            self.build()

    def watched(self) -> list[str]:
        """The files whose saves rebuild the model: the model, the files it read and the
        ``-p`` parameter file."""
        with self._lock:
            return [self.path, *self._inputs, *([self._param_file] if self._param_file else [])]

    def _keys(self) -> tuple:
        return tuple(_stat_key(p) for p in self.watched())

    def _watcher(self) -> None:
        last = self._keys()
        while not self._stop.wait(POLL):
            key = self._keys()
            if key == last:
                continue
            # changed: wait until it has been quiet for DEBOUNCE (an editor's save in steps)
            quiet_since = time.monotonic()
            while not self._stop.wait(POLL / 2):
                now_key = self._keys()
                if now_key != key:
                    key, quiet_since = now_key, time.monotonic()
                elif time.monotonic() - quiet_since >= DEBOUNCE:
                    break
            self.request()
            last = key

    def start(self) -> None:
        """Build once now, then watch and build in the background."""
        self.build()
        for target in (self._builder, self._watcher):
            t = threading.Thread(target=target, name=f"revsub-view-{target.__name__[1:]}",
                                 daemon=True)
            t.start()
            self._threads.append(t)

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        with self._lock:
            self._lock.notify_all()
        for t in self._threads:
            t.join(timeout=5)

    # -- what the page asks -----------------------------------------------------------------

    def set_values(self, values: dict, *, reset: bool = False) -> None:
        """Set params from the page (names of params, finite numbers), then rebuild. Raises
        ValueError with the reason."""
        with self._lock:
            known = {row["name"] for row in self._params}
        clean = {}
        for name, v in values.items():
            if name not in known:
                raise ValueError(f"no param named {printable(str(name))!r}")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"the value of {name} must be a finite number")
            clean[name] = float(v)
        with self._lock:
            if reset:
                self._values.clear()
            self._values.update(clean)
        self.request()

    def save_set(self, name: str) -> str:
        """Save the params' current values as the parameter set ``name`` in MODEL.json beside
        the model (OpenSCAD's format, other sets kept), atomically. Returns the file's shown
        path; raises ValueError with the reason."""
        from ..export import write_atomic

        if not isinstance(name, str) or not name.strip() or len(name) > MAX_SET_NAME:
            raise ValueError(f"a set's name is 1 to {MAX_SET_NAME} characters")
        if not name.isprintable():
            raise ValueError("a set's name must not hold control characters")
        with self._lock:
            rows = list(self._params)
        if not rows:
            raise ValueError("the model has no params to save")
        target = os.path.splitext(self.path)[0] + ".json"
        shown = _shown(target)
        data = {"fileFormatVersion": "1", "parameterSets": {}}
        if os.path.lexists(target):
            try:
                with open(target, encoding="utf-8") as fh:
                    data = json.load(fh)
            except (OSError, ValueError) as exc:
                raise ValueError(f"{shown} exists and is not a parameter file ({exc}); it is "
                                 "left as it is") from None
            if not (isinstance(data, dict) and isinstance(data.get("parameterSets"), dict)):
                raise ValueError(f"{shown} exists and is not an OpenSCAD parameter file; it is "
                                 "left as it is")
        data["parameterSets"][name] = {r["name"]: _set_value(r["value"]) for r in rows}
        text = json.dumps(data, indent=4, ensure_ascii=False) + "\n"
        try:
            write_atomic(target, lambda fh: fh.write(text.encode("utf-8")))
        except OSError as exc:
            raise ValueError(f"cannot write {shown}: {exc.strerror or exc}") from None
        return shown


# -- the HTTP side ----------------------------------------------------------------------------

def json_in_html(obj) -> str:
    """JSON that cannot end the ``<script>`` element it sits in, whatever the model's names
    (``<``, ``>`` and ``&`` as JSON escapes)."""
    return (json.dumps(obj).replace("<", "\\u003c").replace(">", "\\u003e")
            .replace("&", "\\u0026"))


_IMPORTMAP = re.compile(r'<script type="importmap">(.*?)</script>', re.S)


def _static_files() -> dict[str, tuple[bytes, str]]:
    """Every file under static/ by its path (``vendor/three/three.module.js``): bytes and
    content type. Read once: a request can only name one of these."""
    files = {}
    for path in sorted(STATIC.rglob("*")):
        if path.is_file() and path.name != "index.html":
            rel = path.relative_to(STATIC).as_posix()
            ctype = {".js": "text/javascript", ".css": "text/css"}.get(path.suffix)
            ctype = ctype or mimetypes.guess_type(path.name)[0] or "text/plain"
            files[rel] = (path.read_bytes(), f"{ctype}; charset=utf-8")
    return files


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    quiet = True
    #: only clients on this machine, unless --host (`Viewer`)
    loopback_only = True

    def server_bind(self):
        # HTTPServer.server_bind asks DNS for the host's full name (socket.getfqdn), which can
        # take seconds where DNS does not answer; the name is never used here
        socketserver.TCPServer.server_bind(self)
        self.server_name, self.server_port = str(self.server_address[0]), self.server_address[1]

    def verify_request(self, request, client_address) -> bool:
        """Without --host, a connection from anywhere but this machine is closed unanswered
        (bound to 127.0.0.1, none can arrive: this holds even if the binding changes)."""
        if not self.loopback_only:
            return True
        return _is_loopback(client_address[0])

    def handle_error(self, request, client_address):
        """A page closed in the middle of a download is normal; anything else is one line on
        standard error (the traceback with --debug), never a traceback for the user."""
        exc = sys.exc_info()[1]
        if isinstance(exc, (ConnectionError, TimeoutError)):
            return
        if not self.quiet:
            super().handle_error(request, client_address)
        else:
            sys.stderr.write(f"revsub view: a request failed: {type(exc).__name__}: "
                             f"{printable(str(exc))}\n")


class Viewer:
    """A `Session` served over HTTP. ``port`` 0: a free one. ``host`` None: on 127.0.0.1,
    for clients of this machine only; else on that address (``0.0.0.0`` or ``::``: every
    interface) for anyone who can reach it (``revsub view --host``). `url` is the page;
    `serve_forever` or `start` (in a thread), then `close`."""

    def __init__(self, session: Session, port: int = 0, *, quiet: bool = True,
                 host: str | None = None):
        self.session = session
        self.token = secrets.token_urlsafe(24)
        self.host = host
        bind = "127.0.0.1" if host is None else host.strip("[]")
        flag = "--port" if host is None else "--host/--port"
        try:
            family = socket.getaddrinfo(bind, port, type=socket.SOCK_STREAM,
                                        flags=socket.AI_PASSIVE)[0][0]
        except (OSError, UnicodeError) as exc:
            raise UsageError(f"--host {printable(bind)}: not an address of this machine "
                             f"({getattr(exc, 'strerror', None) or exc})") from None
        server = _Server if family == socket.AF_INET else type(
            "_Server6", (_Server,), {"address_family": family})
        try:
            self.httpd = server((bind, port), _handler(self))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                free = _free_port(family, bind, port)
                hint = f"try --port {free}" if free else "pick another"
                raise UsageError(f"--port {port}: the port is in use (another revsub view?); "
                                 f"{hint}, or leave out --port for a free one") from None
            if exc.errno == errno.EACCES:
                raise UsageError(f"--port {port}: not allowed to listen on this port (ports "
                                 "below 1024 need privileges); pick one above 1024") from None
            if exc.errno == errno.EADDRNOTAVAIL:
                raise UsageError(f"--host {printable(bind)}: not an address of this machine "
                                 "(pick one of its own addresses, or 0.0.0.0 for all)") from None
            raise UsageError(f"{flag}: cannot listen on {printable(bind)} port {port}: "
                             f"{exc.strerror or exc}") from None
        self.httpd.loopback_only = host is None
        self.httpd.quiet = quiet
        self.port = self.httpd.server_address[1]
        wildcard = bind in ("0.0.0.0", "::", "")
        shown = "127.0.0.1" if host is None or wildcard else _bracketed(bind.lower())
        self.url = f"http://{shown}:{self.port}/"
        #: the Host headers answered (DNS rebinding): this server's own names; with --host also
        #: that name and any IP literal at this port (a rebinding attack needs a DNS name)
        self.hosts = {f"127.0.0.1:{self.port}", f"localhost:{self.port}", f"{shown}:{self.port}"}
        self.quiet = quiet
        self.static = _static_files()
        page = (STATIC / "index.html").read_text(encoding="utf-8")
        page = page.replace("{{TOKEN}}", self.token)
        m = _IMPORTMAP.search(page)
        digest = base64.b64encode(hashlib.sha256(m.group(1).encode()).digest()).decode()
        self._page = page
        self.csp = ("default-src 'none'; "
                    f"script-src 'self' 'sha256-{digest}'; style-src 'self'; "
                    "img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; "
                    "form-action 'none'; frame-ancestors 'none'")
        self._thread: threading.Thread | None = None

    def page(self) -> bytes:
        """The page with the model's current state in it (``#revsub-state``, read by early.js)
        and, once there is a mesh, a preload of it: its download starts as the page arrives,
        before any script runs."""
        state = self.session.state()
        mesh = state["mesh"]
        preload = ("" if mesh is None else
                   f'<link rel="preload" href="{mesh["url"]}" as="fetch" crossorigin>\n')
        return (self._page.replace("{{PRELOAD}}", preload)
                .replace("{{STATE}}", json_in_html(state)).encode("utf-8"))

    def start(self) -> Viewer:
        """Start the session and serve in a background thread."""
        self.session.start()
        self._thread = threading.Thread(target=self.httpd.serve_forever, name="revsub-view-http",
                                        daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self.session.stop()
        if self._thread is not None:  # shutdown() would wait forever for a loop never started
            self.httpd.shutdown()
            self._thread.join(timeout=5)
        self.httpd.server_close()


def _free_port(family, bind: str, near: int) -> int | None:
    """A port above ``near`` that is free on ``bind`` now (for the message of a port in use),
    or None."""
    for candidate in range(near + 1, min(near + 50, 65536)):
        with socket.socket(family, socket.SOCK_STREAM) as s:
            try:
                s.bind((bind, candidate))
            except OSError:
                continue
            return candidate
    return None


def _is_loopback(address: str) -> bool:
    try:
        ip = ipaddress.ip_address(address.split("%", 1)[0])
    except ValueError:
        return False
    mapped = getattr(ip, "ipv4_mapped", None)  # ::ffff:127.0.0.1 from a dual-stack socket
    return (mapped or ip).is_loopback


def _is_ip_host(host: str) -> bool:
    """Whether a Host header's name (without the port) is an IP address literal: a name that
    DNS rebinding cannot have pointed at this server."""
    name = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


def _bracketed(host: str) -> str:
    return f"[{host}]" if ":" in host else host


def _handler(viewer: Viewer):
    session = viewer.session

    class Handler(BaseHTTPRequestHandler):
        # headers, events and meshes go out as several small writes: without TCP_NODELAY,
        # Nagle's algorithm holds each behind the client's delayed acknowledgement
        disable_nagle_algorithm = True
        def version_string(self):
            return "revsub-view"

        def log_message(self, format, *args):
            if not viewer.quiet:
                sys.stderr.write(printable(format % args) + "\n")

        def _headers(self, status: int, ctype: str, length: int | None = None) -> None:
            self.send_response(status)
            self.send_header("Content-Type", ctype)
            if length is not None:
                self.send_header("Content-Length", str(length))
            self.send_header("Content-Security-Policy", viewer.csp)
            self.send_header("X-Content-Type-Options", "nosniff")
            self.send_header("Cross-Origin-Resource-Policy", "same-origin")
            self.send_header("Referrer-Policy", "no-referrer")
            self.send_header("X-Frame-Options", "DENY")
            self.send_header("Cache-Control", "no-store")
            self.end_headers()

        def _send(self, status: int, body: bytes, ctype: str) -> None:
            self._headers(status, ctype, len(body))
            if self.command != "HEAD":
                self.wfile.write(body)

        def _json(self, obj, status: int = 200) -> None:
            self._send(status, json.dumps(obj).encode(), "application/json")

        def _fail(self, status: HTTPStatus, text: str) -> None:
            self._send(status, (text + "\n").encode(), "text/plain; charset=utf-8")

        def _host_ok(self) -> bool:
            host = (self.headers.get("Host") or "").strip().lower()
            if host in viewer.hosts:
                return True
            name, sep, port = host.rpartition(":")
            if (viewer.host is not None and sep and port == str(viewer.port)
                    and _is_ip_host(name)):
                return True
            self._fail(HTTPStatus.FORBIDDEN, "revsub view answers only to 127.0.0.1 and "
                       "localhost at its own port" + ("" if viewer.host is None else
                                                      ", to --host and to IP addresses"))
            return False

        def do_GET(self):
            if not self._host_ok():
                return
            url = urlsplit(self.path)
            path = url.path
            if path in ("/", "/index.html"):
                self._send(200, viewer.page(), "text/html; charset=utf-8")
            elif path.startswith("/static/") and path[len("/static/"):] in viewer.static:
                body, ctype = viewer.static[path[len("/static/"):]]
                self._send(200, body, ctype)
            elif path == "/api/state":
                self._json(session.state())
            elif path == "/api/mesh":
                try:
                    rev = int(parse_qs(url.query).get("r", ["-1"])[0])
                except ValueError:
                    rev = -1
                block = session.mesh(rev)
                if block is None:
                    self._fail(HTTPStatus.NOT_FOUND, "no such mesh (a newer one replaced it)")
                else:
                    self._send(200, block, "application/octet-stream")
            elif path == "/api/events":
                self._events()
            else:
                self._fail(HTTPStatus.NOT_FOUND, "not found")

        do_HEAD = do_GET

        def _events(self) -> None:
            self._headers(200, "text/event-stream; charset=utf-8")
            if self.command == "HEAD":
                return
            try:
                self.wfile.write(b"retry: 500\n\n")
                state = session.state()
                while state is not None:
                    self.wfile.write(b"event: state\ndata: " + json.dumps(state).encode()
                                     + b"\n\n")
                    self.wfile.flush()
                    while True:
                        nxt = session.wait(state["revision"], KEEPALIVE)
                        if nxt is not None or session._stop.is_set():
                            break
                        self.wfile.write(b": keep-alive\n\n")
                        self.wfile.flush()
                    state = nxt
            except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError):
                pass
            self.close_connection = True

        def do_POST(self):
            if not self._host_ok():
                return
            # the page's own origin is this very Host (checked above): any other is a page of
            # another site
            origin = self.headers.get("Origin")
            own = f"http://{(self.headers.get('Host') or '').strip()}".lower()
            if origin is not None and origin.lower() != own:
                return self._fail(HTTPStatus.FORBIDDEN, "requests from other pages are refused")
            if not secrets.compare_digest(self.headers.get("X-Revsub-Token", ""), viewer.token):
                return self._fail(HTTPStatus.FORBIDDEN, "missing or wrong X-Revsub-Token")
            try:
                length = int(self.headers.get("Content-Length", "0"))
            except ValueError:
                length = -1
            if not 0 <= length <= MAX_BODY:
                return self._fail(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, "bad request size")
            try:
                body = json.loads(self.rfile.read(length) or b"{}")
                if not isinstance(body, dict):
                    raise ValueError("expected a JSON object")
                path = urlsplit(self.path).path
                if path == "/api/params":
                    values = body.get("values", {})
                    if not isinstance(values, dict):
                        raise ValueError("values: expected an object")
                    session.set_values(values, reset=bool(body.get("reset")))
                    self._json({"ok": True})
                elif path == "/api/save-set":
                    self._json({"ok": True, "file": session.save_set(body.get("name"))})
                else:
                    self._fail(HTTPStatus.NOT_FOUND, "not found")
            except ValueError as exc:
                self._json({"ok": False, "message": str(exc)}, 400)

    return Handler


def _open_browser(url: str) -> bool:
    """Open ``url`` in a graphical browser. On Linux and the BSDs only where there is a display:
    without one, Python's webbrowser would start a text browser in this very terminal."""
    if sys.platform not in ("darwin", "win32") and not (os.environ.get("DISPLAY")
                                                        or os.environ.get("WAYLAND_DISPLAY")):
        return False
    import webbrowser

    try:
        return webbrowser.open(url)
    except webbrowser.Error:
        return False


def host_warning(viewer: Viewer) -> str | None:
    """The warning `serve` prints with ``--host`` (None for a loopback address: only this
    machine can connect there)."""
    if viewer.host is None:
        return None
    bind = viewer.host.strip("[]")
    try:  # a name (localhost) by the addresses it stands for
        addresses = {a[4][0] for a in socket.getaddrinfo(bind, None, type=socket.SOCK_STREAM)}
    except (OSError, UnicodeError):
        addresses = {bind}
    if addresses and all(_is_loopback(a) for a in addresses):
        return None
    where = (f"any address of this machine at port {viewer.port}"
             if bind in ("0.0.0.0", "::", "") else f"{_bracketed(bind)}:{viewer.port}")
    return (f"revsub view: warning: --host {printable(bind)}: anyone on the network who can "
            f"reach {printable(where)} can see the model, its params and its meshes, and "
            "change its params (the page's token is in the page); without --host only this "
            "machine can connect")


def serve(path: str, *, solid: str | None = None, options: Options | None = None,
          port: int = 0, open_browser: bool = True, quiet: bool = True,
          host: str | None = None, param_file: str | None = None,
          reload: Callable[[], Options] | None = None) -> int:
    """`revsub view`: serve until Ctrl-C (or SIGTERM), then stop cleanly. Returns 0.
    ``host``: `Viewer`'s (``--host``); a warning goes to standard error. ``param_file``,
    ``reload``: `Session`'s."""
    if not os.path.isfile(path):
        raise UsageError(f"{path}: no such file" if not os.path.exists(path)
                         else f"{path}: not a file")
    check_three()
    viewer = Viewer(Session(path, solid=solid, options=options, param_file=param_file,
                            reload=reload), port, quiet=quiet, host=host)
    try:  # from here on, Ctrl-C (even in the middle of this print) stops cleanly
        if (warning := host_warning(viewer)) is not None:
            sys.stderr.write(warning + "\n")
            sys.stderr.flush()
        print(f"revsub view: {viewer.session.shown} at {viewer.url}  (Ctrl-C stops)",
              flush=True)
        viewer.start()
        state = viewer.session.state()
        if state["status"] != "ok":
            sys.stderr.write(f"{state['message']}\n(the page shows this until the model is "
                             "fixed)\n")
        if open_browser:
            if not _open_browser(viewer.url):
                print(f"revsub view: no browser to open here; open {viewer.url}", flush=True)
        while True:
            # short sleeps: a signal the kernel hands to another of the process's threads only
            # reaches Python's handler when this thread next runs, so a long sleep could hold a
            # Ctrl-C back for its whole length
            time.sleep(0.25)
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()
    print("revsub view: stopped", flush=True)
    return 0


__all__ = ["DEBOUNCE", "POLL", "Session", "Viewer", "build_payload", "check_three", "error_text",
           "host_warning", "serve"]
