"""What the tests of `revsub view` share: a server in a thread on a free port, raw HTTP requests
(with the Host and path exactly as given), and a reader of its server-sent events."""

import contextlib
import http.client
import json
import os
import queue
import shutil
import socket
import threading
import time
from pathlib import Path

from revsub.build import Options
from revsub.view import Session, Viewer

ROOT = Path(__file__).resolve().parents[1]
VASE = (ROOT / "examples" / "vase.rsub").read_text(encoding="utf-8")


def model_dir(tmp_path: Path, text: str = VASE, name: str = "vase.rsub") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@contextlib.contextmanager
def running(path: Path, *, options: Options | None = None, solid: str | None = None):
    """A started Viewer of ``path`` (port 0: a free one), closed at the end."""
    viewer = Viewer(Session(str(path), solid=solid, options=options), 0).start()
    try:
        yield viewer
    finally:
        viewer.close()


def raw(viewer: Viewer, request: bytes, timeout: float = 10.0) -> tuple[int, dict, bytes]:
    """Send ``request`` bytes as they are (no client rewrites the path or the Host) and return
    (status, headers, body)."""
    with socket.create_connection(("127.0.0.1", viewer.port), timeout=timeout) as s:
        s.sendall(request)
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    status = int(lines[0].split()[1])
    headers = {k.strip().lower(): v.strip() for k, _, v in (h.partition(":") for h in lines[1:])}
    return status, headers, body


def get(viewer: Viewer, path: str, host: str | None = None) -> tuple[int, dict, bytes]:
    host = host if host is not None else f"127.0.0.1:{viewer.port}"
    return raw(viewer, f"GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n".encode())


def post(viewer: Viewer, path: str, body, *, token: str | None = "", origin: str | None = None):
    """POST JSON with the viewer's token (``token=""``), another one, or none (None)."""
    data = json.dumps(body).encode()
    headers = {"Content-Type": "application/json", "Host": f"127.0.0.1:{viewer.port}"}
    if token is not None:
        headers["X-Revsub-Token"] = token or viewer.token
    if origin is not None:
        headers["Origin"] = origin
    conn = http.client.HTTPConnection("127.0.0.1", viewer.port, timeout=10)
    try:
        conn.request("POST", path, body=data, headers=headers)
        r = conn.getresponse()
        return r.status, r.read()
    finally:
        conn.close()


def state(viewer: Viewer) -> dict:
    status, _, body = get(viewer, "/api/state")
    assert status == 200, body
    return json.loads(body)


class Events:
    """The states pushed on /api/events, read by a thread into a queue."""

    def __init__(self, viewer: Viewer):
        self.states: queue.Queue = queue.Queue()
        self.conn = http.client.HTTPConnection("127.0.0.1", viewer.port, timeout=60)
        self.conn.request("GET", "/api/events", headers={"Host": f"127.0.0.1:{viewer.port}"})
        self.sock = self.conn.sock  # http.client lets go of it once the response is read
        self.response = self.conn.getresponse()
        assert self.response.status == 200
        assert self.response.getheader("Content-Type").startswith("text/event-stream")
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        event, data = None, []
        try:
            for line in self.response.fp:
                line = line.decode().rstrip("\n")
                if line.startswith("event:"):
                    event = line[6:].strip()
                elif line.startswith("data:"):
                    data.append(line[5:].strip())
                elif line == "":
                    if event == "state" and data:
                        self.states.put((time.perf_counter(), json.loads("\n".join(data))))
                    event, data = None, []
        except (OSError, ValueError):
            pass

    def next(self, predicate, timeout: float = 10.0):
        """(arrival time, state) of the first state for which ``predicate(state)`` holds."""
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            assert left > 0, "no such state arrived in time"
            try:
                at, s = self.states.get(timeout=left)
            except queue.Empty:
                raise AssertionError("no such state arrived in time") from None
            if predicate(s):
                return at, s

    def close(self):
        with contextlib.suppress(OSError):
            self.sock.shutdown(socket.SHUT_RDWR)
        self.sock.close()
        self.response.close()


def chromium() -> str | None:
    """The Chromium to test with: ``REVSUB_CHROMIUM`` when set (None if that is no file),
    else Debian's chromium if installed."""
    given = os.environ.get("REVSUB_CHROMIUM")
    for path in ([given] if given else ["/usr/bin/chromium", shutil.which("chromium") or ""]):
        if path and Path(path).is_file():
            return path
    return None
