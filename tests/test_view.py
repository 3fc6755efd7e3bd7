"""`revsub view` without a browser: the server (page, static files, state, mesh block, events),
its security rules (Host, paths, token), reloading on every save (in place and by rename), errors
in the page with the CLI's text while the last good mesh stays, and the command line."""

import json
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from view_client import ROOT, VASE, Events, get, model_dir, post, raw, running, state

from revsub.build import Options, Run, load
from revsub.lang.source import Source
from revsub.view.payload import param_rows

STATIC = ROOT / "revsub" / "view" / "static"
BAD = VASE.replace("tension 4", "tension -3")


def _mesh(viewer, st):
    status, headers, block = get(viewer, st["mesh"]["url"])
    assert status == 200 and headers["content-type"] == "application/octet-stream"
    assert len(block) == st["mesh"]["bytes"]
    return block


def _arrays(block: bytes, shape: dict) -> dict:
    out = {}
    for key, e in shape["arrays"].items():
        dtype = np.dtype("<u4") if key == "indices" else np.dtype("<f4")
        out[key] = np.frombuffer(block, dtype=dtype, count=e["count"], offset=e["offset"])
    return out


def _cli_error(path: Path) -> str:
    r = subprocess.run([sys.executable, "-m", "revsub", "check", str(path)], capture_output=True,
                       text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 2, r
    return r.stderr.rstrip("\n")


def test_page_static_files_and_headers(tmp_path):
    with running(model_dir(tmp_path)) as v:
        status, headers, page = get(v, "/")
        assert status == 200 and headers["content-type"].startswith("text/html")
        csp = headers["content-security-policy"]
        assert "default-src 'none'" in csp and "connect-src 'self'" in csp
        assert "http" not in csp and "*" not in csp  # no remote source of anything
        assert headers["x-content-type-options"] == "nosniff"
        assert headers["cross-origin-resource-policy"] == "same-origin"
        html = page.decode()
        assert v.token in html and "{{TOKEN}}" not in html
        # every file the page names is served, with the bytes of the package
        names = re.findall(r'(?:href|src)="/static/([^"]+)"', html)
        names += [m for m in re.findall(r'"(/static/[^"]+)"', html)]
        assert "viewer.js" in names and "viewer.css" in names
        for rel in ["viewer.js", "viewer.css", "payload.js", "vendor/three/three.module.js",
                    "vendor/three/three.core.js", "vendor/three/addons/controls/OrbitControls.js",
                    "vendor/three/LICENSE"]:
            status, headers, body = get(v, f"/static/{rel}")
            assert status == 200, rel
            assert body == (STATIC / rel).read_bytes(), rel
            if rel.endswith(".js"):
                assert headers["content-type"].startswith("text/javascript"), rel
        # revsub's own page code names no other host (three.js' comments may)
        for rel in ["index.html", "viewer.js", "viewer.css", "payload.js"]:
            assert "://" not in (STATIC / rel).read_text(encoding="utf-8"), rel


def test_the_page_carries_its_first_state_and_preloads_its_mesh(tmp_path):
    """The page holds the state as /api/state gives it (early.js reads it: no request before
    the mesh's), and a preload of that state's mesh, which then downloads as the page
    arrives; a model's text cannot end the script element it sits in."""
    text = VASE.replace("param r = 20", 'param r = 20 "</script><b>&"')
    with running(model_dir(tmp_path, text)) as v:
        _, headers, page = get(v, "/")
        assert headers["cache-control"] == "no-store"
        html = page.decode()
        m = re.search(r'<script type="application/json" id="revsub-state">(.*?)</script>', html,
                      re.S)
        assert m is not None and "</script><b>" not in m.group(1)
        embedded = json.loads(m.group(1))
        st = state(v)
        assert embedded == st and "</script><b>&" in json.dumps(st)
        url = st["mesh"]["url"]
        assert f'<link rel="preload" href="{url}" as="fetch" crossorigin>' in html
        # the preload names the mesh early.js asks for; it comes before any script
        assert html.index(url) < html.index("<script src=")
        assert get(v, url)[0] == 200


def test_a_page_with_no_mesh_yet_preloads_nothing(tmp_path):
    with running(model_dir(tmp_path, "solid s = revolve profile { oops }\n")) as v:
        html = get(v, "/")[2].decode()
        assert 'rel="preload"' not in html and "{{" not in html
        m = re.search(r'id="revsub-state">(.*?)</script>', html, re.S)
        assert json.loads(m.group(1))["mesh"] is None


def test_the_mesh_block_is_the_pipelines_mesh(tmp_path):
    path = model_dir(tmp_path)
    with running(path) as v:
        st = state(v)
        assert st["status"] == "ok" and st["message"] is None
        assert st["params"] == [{"name": "r", "value": 20.0}, {"name": "h", "value": 50.0}]
        block = _mesh(v, st)
        (shape,) = st["mesh"]["shapes"]
        assert get(v, f"/api/mesh?r={st['mesh']['revision'] - 1}")[0] == 404  # only the current
    model = load(Source.from_file(str(path)))
    r = Run(model).result("vase")
    a = _arrays(block, shape)
    center = np.array(shape["center"])
    verts = a["positions"].reshape(-1, 3).astype(np.float64) + center
    size = np.ptp(r.mesh.vertices, axis=0).max()
    assert shape["vertices"] == r.mesh.vertices.shape[0]
    assert shape["triangles"] == r.mesh.triangles.shape[0] == r.report.triangles
    assert np.abs(verts - r.mesh.vertices).max() <= 1e-7 * size  # float32 offsets from centre
    assert np.array_equal(a["indices"].reshape(-1, 3), r.mesh.triangles)
    n = a["normals"].reshape(-1, 3)
    assert np.abs(n - r.revolved.normals).max() < 1e-6
    assert np.allclose(shape["bbox"], r.report.bbox, rtol=0, atol=1e-12 * size)
    assert shape["cage"] and a["cage"].size % 6 == 0 and a["cage"].size > 0


def test_host_header_must_name_this_server(tmp_path):
    with running(model_dir(tmp_path)) as v:
        assert get(v, "/api/state", host=f"localhost:{v.port}")[0] == 200
        for host in (f"evil.example:{v.port}", f"127.0.0.1:{v.port + 1}", "127.0.0.1",
                     f"attacker.127.0.0.1.nip.io:{v.port}", ""):
            status, _, body = get(v, "/api/state", host=host)
            assert status == 403, host
            assert b"mesh" not in body
        status, _, _ = raw(v, b"GET / HTTP/1.0\r\n\r\n")  # no Host at all
        assert status == 403


def test_only_the_page_static_files_and_api_are_served(tmp_path):
    (tmp_path / "secret.txt").write_text("secret")
    with running(model_dir(tmp_path)) as v:
        for path in ["/static/../server.py", "/static/..%2fserver.py", "/static/%2e%2e/server.py",
                     "/../../../../etc/passwd", "/etc/passwd", "/static//etc/passwd",
                     "/static/vendor/three", "/static/vendor/three/", "/vase.rsub",
                     "/secret.txt", "/static/index.html", "/api/mesh?r=999", "/api/mesh?r=x",
                     "/static/viewer.js/..", "//etc/passwd", "/server.py", "/__init__.py"]:
            status, _, body = raw(v, f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{v.port}\r\n"
                                  "Connection: close\r\n\r\n".encode())
            assert status == 404, (path, status)
            assert b"secret" not in body and b"import" not in body, path


def test_changes_need_the_token_and_this_origin(tmp_path):
    with running(model_dir(tmp_path)) as v:
        assert post(v, "/api/params", {"values": {"r": 25}}, token=None)[0] == 403
        assert post(v, "/api/params", {"values": {"r": 25}}, token="wrong")[0] == 403
        assert post(v, "/api/params", {"values": {"r": 25}},
                    origin="http://evil.example")[0] == 403
        assert state(v)["values"] == {}
        status, body = post(v, "/api/params", {"values": {"nope": 1}})
        assert status == 400 and b"no param named" in body
        status, body = post(v, "/api/params", {"values": {"r": "25"}})
        assert status == 400 and b"finite number" in body


def test_params_from_the_page_rebuild(tmp_path):
    with running(model_dir(tmp_path)) as v:
        ev = Events(v)
        try:
            _, first = ev.next(lambda s: s["status"] == "ok")
            status, _ = post(v, "/api/params", {"values": {"r": 25}},
                             origin=f"http://127.0.0.1:{v.port}")
            assert status == 200
            _, s = ev.next(lambda s: s["mesh"]["revision"] > first["mesh"]["revision"])
            assert s["values"] == {"r": 25.0}
            assert {p["name"]: p["value"] for p in s["params"]} == {"r": 25.0, "h": 62.5}
            assert s["mesh"]["shapes"][0]["bbox"][1][2] == pytest.approx(62.5, abs=1e-9)
            # a value the model refuses: the page gets the located message naming it
            post(v, "/api/params", {"values": {"r": -5}})
            _, s = ev.next(lambda s: s["status"] == "error")
            assert "r=-5 (set in the viewer): x must not be negative" in s["message"]
            assert s["mesh"]["shapes"][0]["bbox"][1][2] == pytest.approx(62.5, abs=1e-9)
            post(v, "/api/params", {"values": {}, "reset": True})
            _, s = ev.next(lambda s: s["status"] == "ok")
            assert s["values"] == {} and s["mesh"]["shapes"][0]["bbox"][1][2] == 50.0
        finally:
            ev.close()


def _in_place(path: Path, text: str) -> None:
    with open(path, "r+", encoding="utf-8") as fh:  # the same inode, as most editors save
        fh.seek(0)
        fh.write(text)
        fh.truncate()


def _by_rename(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".swp")  # vim, gedit, JetBrains: a new file renamed over
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


@pytest.mark.parametrize("save", [_in_place, _by_rename], ids=["in place", "by rename"])
def test_each_save_reloads_and_an_error_keeps_the_last_good_mesh(tmp_path, save):
    path = model_dir(tmp_path)
    with running(path) as v:
        ev = Events(v)
        try:
            _, s0 = ev.next(lambda s: s["status"] == "ok")
            rev0 = s0["mesh"]["revision"]
            t = time.perf_counter()
            save(path, VASE.replace("param r = 20", "param r = 30"))
            at, s1 = ev.next(lambda s: s["mesh"] and s["mesh"]["revision"] > rev0, timeout=5)
            assert at - t < 3.0, f"{at - t:.2f} s from save to the new mesh"
            assert s1["status"] == "ok"
            assert s1["mesh"]["shapes"][0]["bbox"][1][2] == pytest.approx(75.0)  # h = 2.5 r
            block = _mesh(v, s1)

            save(path, BAD)
            _, s2 = ev.next(lambda s: s["status"] == "error", timeout=5)
            assert s2["message"] == _cli_error(path)  # the CLI's text, located
            assert ":12:20: error: tension must be at least -1 (got -3)" in s2["message"]
            assert s2["mesh"]["revision"] == s1["mesh"]["revision"]  # the last good one stays
            assert _mesh(v, s2) == block

            save(path, VASE)
            _, s3 = ev.next(lambda s: s["status"] == "ok", timeout=5)
            assert s3["message"] is None and s3["mesh"]["revision"] > s1["mesh"]["revision"]
            assert s3["mesh"]["shapes"][0]["bbox"][1][2] == pytest.approx(50.0)
        finally:
            ev.close()


def test_a_deleted_file_is_waited_for(tmp_path):
    path = model_dir(tmp_path)
    with running(path) as v:
        ev = Events(v)
        try:
            _, s0 = ev.next(lambda s: s["status"] == "ok")
            path.unlink()
            _, s = ev.next(lambda s: s["status"] == "missing", timeout=5)
            assert "the file is missing" in s["message"]
            assert s["mesh"]["revision"] == s0["mesh"]["revision"]
            path.write_text(VASE.replace("param r = 20", "param r = 22"), encoding="utf-8")
            _, s = ev.next(lambda s: s["status"] == "ok", timeout=5)
            assert s["mesh"]["shapes"][0]["bbox"][1][2] == pytest.approx(55.0)
        finally:
            ev.close()


def test_a_model_that_fails_at_start_waits_for_a_fix(tmp_path):
    path = model_dir(tmp_path, BAD)
    with running(path) as v:
        st = state(v)
        assert st["status"] == "error" and st["mesh"] is None
        assert st["message"] == _cli_error(path)
        ev = Events(v)
        try:
            _in_place(path, VASE)
            _, s = ev.next(lambda s: s["status"] == "ok", timeout=5)
            assert s["mesh"]["shapes"][0]["name"] == "vase"
        finally:
            ev.close()


def test_the_budgets_of_build_apply(tmp_path):
    with running(model_dir(tmp_path), options=Options(max_triangles=1000)) as v:
        st = state(v)
        assert st["status"] == "error" and "over the budget of 1,000" in st["message"]


def test_solid_picks_one_shape(tmp_path):
    two = VASE + "\nsolid small = revolve body segments 6 levels 1\n"
    with running(model_dir(tmp_path, two)) as v:
        assert [s["name"] for s in state(v)["mesh"]["shapes"]] == ["vase", "small"]
    with running(model_dir(tmp_path, two), solid="small") as v:
        assert [s["name"] for s in state(v)["mesh"]["shapes"]] == ["small"]
    with running(model_dir(tmp_path, two), solid="smal") as v:
        st = state(v)
        assert st["status"] == "error" and "did you mean" in st["message"]


def test_model_names_reach_the_page_as_data(tmp_path):
    """A name or message is JSON data; the page writes it with textContent only."""
    evil = VASE.replace("solid vase", "solid vase</script><img_src_x_onerror_alert_1>", 1)
    with running(model_dir(tmp_path, evil)) as v:
        st = state(v)
        assert st["status"] == "error" and "<img_src_x" in st["message"]
    js = (STATIC / "viewer.js").read_text(encoding="utf-8")
    assert "innerHTML" not in js and "insertAdjacentHTML" not in js and "eval(" not in js


def test_save_a_parameter_set(tmp_path):
    path = model_dir(tmp_path)
    with running(path) as v:
        ev = Events(v)
        try:
            ev.next(lambda s: s["status"] == "ok")
            post(v, "/api/params", {"values": {"r": 25}})
            ev.next(lambda s: s["values"] == {"r": 25.0} and s["mesh"]["revision"] > 1)
            status, body = post(v, "/api/save-set", {"name": "big"})
            assert status == 200, body
            data = json.loads((tmp_path / "vase.json").read_text())
            assert data == {"fileFormatVersion": "1",
                            "parameterSets": {"big": {"r": "25", "h": "62.5"}}}
            post(v, "/api/params", {"values": {}, "reset": True})
            ev.next(lambda s: s["values"] == {} and s["params"][0]["value"] == 20.0)
        finally:
            ev.close()
        assert post(v, "/api/save-set", {"name": "default"})[0] == 200
        sets = json.loads((tmp_path / "vase.json").read_text())["parameterSets"]
        assert sets == {"big": {"r": "25", "h": "62.5"}, "default": {"r": "20", "h": "50"}}
        assert post(v, "/api/save-set", {"name": ""})[0] == 400
        assert post(v, "/api/save-set", {"name": "a\x1bb"})[0] == 400
        (tmp_path / "vase.json").write_text("not json")
        status, body = post(v, "/api/save-set", {"name": "x"})
        assert status == 400 and b"not a parameter file" in body
        assert (tmp_path / "vase.json").read_text() == "not json"
    assert path.read_text() == VASE  # the model is never written


def test_param_rows_carry_ranges_where_the_compiler_gives_them():
    spec = SimpleNamespace
    desc = SimpleNamespace(
        params={"r": 20.0, "h": 50.0, "n": 3.0, "bad": 1.0},
        param_info={"r": spec(lo=10, hi=40.0, step=0.5, description="radius", group="size"),
                     "h": spec(lo=None, hi=None, step=None, description=None, group=None),
                     "bad": spec(lo=5, hi=1, step=None, description=None, group=None)},
    )
    assert param_rows(desc) == [
        {"name": "r", "value": 20.0, "min": 10.0, "max": 40.0, "step": 0.5,
         "description": "radius", "group": "size"},
        {"name": "h", "value": 50.0},
        {"name": "n", "value": 3.0},
        {"name": "bad", "value": 1.0},  # not a usable range: a number box
    ]
    assert param_rows(SimpleNamespace(params={"r": 1.0})) == [{"name": "r", "value": 1.0}]


#: ``revsub view`` as a user's terminal starts it: with Ctrl-C's usual handler even where the
#: tests themselves run with SIGINT ignored (a shell's background job: ``make test &``), which
#: the command would rightly inherit and keep
_VIEW = ("import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
         "sys.argv[0] = 'revsub'; runpy.run_module('revsub', run_name='__main__')")


def _start_cli(path: Path, *args):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return subprocess.Popen([sys.executable, "-c", _VIEW, "view", str(path), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**env, "PYTHONPATH": str(ROOT)})


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="tgkill is Linux's")
def test_ctrl_c_handed_to_another_thread_still_stops_it(tmp_path):
    """The kernel may hand a process's SIGINT to any of its threads; Python then runs the
    handler when the main thread next runs. Sent to each thread but the main one in turn, it
    must still stop the command at once (a main thread asleep for an hour did not: a fresh
    clone's make test met it)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    tgkill = 234 if os.uname().machine == "x86_64" else 131  # SYS_tgkill (x86-64, arm64)
    for which in range(3):
        (tmp_path / str(which)).mkdir()
        p = _start_cli(model_dir(tmp_path / str(which)), "--no-browser")
        try:
            assert "at http://127.0.0.1:" in p.stdout.readline()
            deadline = time.monotonic() + 30  # the server, builder and watcher threads start
            while True:
                others = sorted(int(t) for t in os.listdir(f"/proc/{p.pid}/task")
                                if int(t) != p.pid)
                if len(others) >= 3 or time.monotonic() > deadline:
                    break
                time.sleep(0.05)
            assert len(others) >= 3, f"the command runs its threads: {others}"
            time.sleep(0.2)  # and they have reached their loops
            tid = others[which % len(others)]
            t = time.perf_counter()
            assert libc.syscall(tgkill, p.pid, tid, signal.SIGINT) == 0, ctypes.get_errno()
            _, err = p.communicate(timeout=10)
            assert p.returncode == 0 and "Traceback" not in err, err
            assert time.perf_counter() - t < 3.0
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()


def test_the_command_serves_prints_the_url_and_stops_on_ctrl_c(tmp_path):
    path = model_dir(tmp_path)
    p = _start_cli(path)  # no display here: it says so rather than start a text browser
    try:
        line = p.stdout.readline()
        m = re.search(r"at (http://127\.0\.0\.1:(\d+)/)", line)
        assert m, line
        port = int(m.group(2))
        assert "no browser to open here" in p.stdout.readline()
        v = SimpleNamespace(port=port)
        st = state(v)
        assert st["status"] == "ok"
        # clients that go away mid-download or mid-stream are no error
        for what in ("/api/mesh?r=1", "/api/events"):
            with socket.create_connection(("127.0.0.1", port)) as s:
                s.sendall(f"GET {what} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
                s.recv(10)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        # a second server on the same port: a clear error, exit status 2
        q = _start_cli(path, "--port", str(port), "--no-browser")
        out, err = q.communicate(timeout=30)
        assert q.returncode == 2
        assert f"--port {port}: the port is in use" in err and "Traceback" not in err
        suggested = int(re.search(r"try --port (\d+), or leave out --port", err).group(1))
        assert suggested > port
        with socket.socket() as s:  # free when suggested (and most likely still)
            s.bind(("127.0.0.1", suggested))
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=10)
        assert p.returncode == 0, err
        assert "stopped" in out and err == "", err
    finally:
        if p.poll() is None:
            p.kill()


def test_the_command_refuses_what_it_cannot_serve(tmp_path):
    r = subprocess.run([sys.executable, "-m", "revsub", "view", str(tmp_path / "none.rsub"),
                        "--no-browser"], capture_output=True, text=True, timeout=30,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "revsub", "view", str(model_dir(tmp_path)),
                        "--port", "70000"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "not a port" in r.stderr


def test_the_page_logic_under_node():
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not on PATH: the page's payload tests (tests/view_js) need Node.js")
    tests = sorted(str(p) for p in (ROOT / "tests" / "view_js").glob("*.test.mjs"))
    assert tests
    r = subprocess.run([node, "--test", "--test-reporter=tap", *tests], capture_output=True,
                       text=True, timeout=120, cwd=ROOT)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert re.search(r"^# fail 0$", out, re.M) and int(re.search(r"^# pass (\d+)$", out,
                                                                   re.M).group(1)) >= 5, out


def test_the_vendored_three_is_the_locked_npm_package(tmp_path):
    """revsub/view/static/vendor/three holds exactly the files of the three.js version that
    web/package-lock.json pins (the Makefile installs them with `npm ci`; git keeps none)."""
    npm = shutil.which("npm")
    if npm is None or shutil.which("node") is None:
        pytest.skip("npm is not on PATH: checking the vendored three.js against the npm "
                    "registry needs Node.js and npm")
    lock = json.loads((ROOT / "web" / "package-lock.json").read_text())
    version = lock["packages"]["node_modules/three"]["version"]
    vendor = STATIC / "vendor" / "three"
    assert (vendor / "VERSION").read_text().strip() == version
    web = tmp_path / "web"
    shutil.copytree(ROOT / "web", web, ignore=shutil.ignore_patterns("node_modules"))
    r = subprocess.run([npm, "ci", "--no-audit", "--no-fund"], cwd=web, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    out = tmp_path / "out"
    r = subprocess.run(["sh", str(web / "vendor.sh")], env={**os.environ, "DEST": str(out)},
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    fresh = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    ours = sorted(p.relative_to(vendor).as_posix() for p in vendor.rglob("*") if p.is_file())
    assert fresh == ours
    tracked = subprocess.run(["git", "ls-files", "revsub/view/static/vendor"], cwd=ROOT,
                             capture_output=True, text=True)
    assert tracked.returncode != 0 or tracked.stdout == "", "three.js is in git"
    for rel in ours:
        assert (out / rel).read_bytes() == (vendor / rel).read_bytes(), rel


def test_show_gives_a_self_contained_page_for_notebooks(tmp_path):
    import html as html_module

    import revsub
    from revsub.lang.source import RsubError

    shown = revsub.show(VASE, r=25)
    (shape,) = shown.state["mesh"]["shapes"]
    assert shape["bbox"][1][2] == pytest.approx(62.5)
    assert shown.state["values"] == {"r": 25.0}
    outer = shown._repr_html_()
    assert outer.startswith('<iframe sandbox="allow-scripts" srcdoc="')
    page = html_module.unescape(outer.split('srcdoc="', 1)[1].split('"', 1)[0])
    assert page == shown.html
    # everything inside: modules as data: URLs, no address of any server
    imports = json.loads(re.search(r'<script type="importmap">(.*?)</script>', page).group(1))
    assert set(imports["imports"]) >= {"three", "three/core", "revsub/viewer", "revsub/payload"}
    assert all(u.startswith("data:text/javascript;base64,") for u in imports["imports"].values())
    outside = re.sub(r"data:[^\"']+", "", page)
    assert "http:" not in outside and "https:" not in outside and "src=\"/" not in outside
    data = re.search(r'<script type="application/json" id="revsub-data">(.*?)</script>',
                     page, re.S).group(1)
    assert "<" not in data  # "<model>" is escaped: no model text can end the element
    assert json.loads(data)["state"]["file"] == "<model>"
    # the same from a file, and an error is raised with the CLI's located message
    path = model_dir(tmp_path)
    assert revsub.show(path).state["mesh"]["shapes"][0]["bbox"][1][2] == 50.0
    with pytest.raises(RsubError) as err:
        revsub.show(BAD)
    assert "<model>:12:20: error: tension must be at least -1 (got -3)" in str(err.value)
    out = tmp_path / "vase.html"
    shown.save(str(out))
    assert out.read_text(encoding="utf-8") == shown.html


def test_a_save_of_a_file_the_model_reads_rebuilds_it(tmp_path, monkeypatch):
    """The files a model reads (its svg profiles, contract 7.1) are watched like the model:
    here the compiler's list of them is given, as `Description.files` will give it."""
    import revsub.view.server as server

    svg = tmp_path / "profile.svg"
    svg.write_text("<svg/>")
    monkeypatch.setattr(server, "input_files", lambda desc: (str(svg),))
    with running(model_dir(tmp_path)) as v:
        assert v.session.watched() == [str(tmp_path / "vase.rsub"), str(svg)]
        ev = Events(v)
        try:
            _, s = ev.next(lambda s: s["status"] == "ok")
            rev = s["mesh"]["revision"]
            tmp = tmp_path / "profile.svg.tmp"
            tmp.write_text("<svg></svg>")
            os.replace(tmp, svg)
            _, s = ev.next(lambda s: s["mesh"]["revision"] > rev, timeout=5)
            assert s["status"] == "ok"
        finally:
            ev.close()


def test_ctrl_c_during_the_first_build_stops_at_once(tmp_path):
    path = model_dir(tmp_path)
    p = _start_cli(path, "--no-browser", "--levels", "7")  # about 3.5 million triangles
    try:
        assert "at http://127.0.0.1:" in p.stdout.readline()
        t = time.perf_counter()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        assert p.returncode == 0, (out, err)
        assert "stopped" in out and "Traceback" not in err
        assert time.perf_counter() - t < 20
    finally:
        if p.poll() is None:
            p.kill()


def test_a_checkout_without_three_says_how_to_install_it(tmp_path, monkeypatch):
    from revsub.errors import MissingDependency
    from revsub.view import server

    monkeypatch.setattr(server, "THREE", tmp_path / "none")
    with pytest.raises(MissingDependency, match=r"make three"):
        server.check_three()
    model = tmp_path / "m.rsub"
    model.write_text("profile p { (0,0) (5,0) (0,5) }\nsolid s = revolve p\n")
    with pytest.raises(MissingDependency):
        server.serve(str(model), open_browser=False)


# -- who may connect: 127.0.0.1 only, unless --host ---------------------------------------------


def _connect(address: str, port: int) -> bool:
    try:
        with socket.create_connection((address, port), timeout=5):
            return True
    except ConnectionRefusedError:
        return False


def _get_at(address: str, port: int, host: str) -> int:
    with socket.create_connection((address, port), timeout=10) as s:
        s.sendall(f"GET /api/state HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
                  .encode())
        return int(s.recv(64).split()[1])


@pytest.mark.skipif(sys.platform != "linux", reason="127.0.0.2 is a loopback address on Linux")
def test_without_host_only_127_0_0_1_is_served_and_with_host_that_address(tmp_path):
    from revsub.view import Session, Viewer
    from revsub.view.server import host_warning

    path = model_dir(tmp_path)
    with running(path) as v:
        assert v.httpd.server_address[0] == "127.0.0.1" and host_warning(v) is None
        assert _connect("127.0.0.1", v.port) and not _connect("127.0.0.2", v.port)
        # a connection from another machine is closed unanswered even if one could arrive
        assert v.httpd.verify_request(None, ("127.0.0.1", 5000))
        assert v.httpd.verify_request(None, ("::ffff:127.0.0.1", 5000))
        for other in ("192.0.2.9", "10.0.0.1", "::ffff:192.0.2.9", "fe80::1%eth0", "x"):
            assert not v.httpd.verify_request(None, (other, 5000)), other
        # an IP literal of another interface is no name of this server
        assert get(v, "/api/state", host=f"192.0.2.9:{v.port}")[0] == 403
    v = Viewer(Session(str(path)), 0, host="127.0.0.2").start()
    try:
        assert v.url == f"http://127.0.0.2:{v.port}/" and host_warning(v) is None  # loopback
        assert not _connect("127.0.0.1", v.port)
        assert _get_at("127.0.0.2", v.port, f"127.0.0.2:{v.port}") == 200
        assert _get_at("127.0.0.2", v.port, f"192.0.2.9:{v.port}") == 200  # an IP: no rebinding
        assert _get_at("127.0.0.2", v.port, f"[::1]:{v.port}") == 200
        assert not v.httpd.loopback_only and v.httpd.verify_request(None, ("192.0.2.9", 1))
        for host in (f"evil.example:{v.port}", f"192.0.2.9:{v.port + 1}", "192.0.2.9",
                     f"127.0.0.2.nip.io:{v.port}"):
            assert _get_at("127.0.0.2", v.port, host) == 403, host
    finally:
        v.close()


def test_host_warns_that_the_network_can_see_the_model(tmp_path):
    from revsub.view import Session, Viewer
    from revsub.view.server import host_warning

    v = Viewer(Session(str(model_dir(tmp_path))), 0, host="0.0.0.0")
    try:
        assert v.url == f"http://127.0.0.1:{v.port}/"  # the browser here opens it locally
        warning = host_warning(v)
        assert warning.startswith("revsub view: warning: --host 0.0.0.0: anyone on the network")
        assert f"any address of this machine at port {v.port}" in warning
    finally:
        v.close()
    v = SimpleNamespace(host="192.0.2.2", port=8000)
    assert "who can reach 192.0.2.2:8000 can see the model" in host_warning(v)
    assert "[fd00::2]:8000" in host_warning(SimpleNamespace(host="fd00::2", port=8000))
    for loopback in ("127.0.0.1", "127.0.0.2", "::1", "[::1]", "localhost"):
        assert host_warning(SimpleNamespace(host=loopback, port=8000)) is None, loopback


def test_the_command_with_host_prints_the_warning_and_serves(tmp_path):
    path = model_dir(tmp_path)
    p = _start_cli(path, "--host", "0.0.0.0", "--no-browser")
    try:
        line = p.stdout.readline()
        m = re.search(r"at http://127\.0\.0\.1:(\d+)/", line)
        assert m, line
        port = int(m.group(1))
        assert state(SimpleNamespace(port=port))["status"] == "ok"
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=10)
        assert p.returncode == 0, err
        assert err.startswith("revsub view: warning: --host 0.0.0.0: anyone on the network who "
                              f"can reach any address of this machine at port {port} can see "
                              "the model"), err
    finally:
        if p.poll() is None:
            p.kill()
    for host, says in (("203.0.113.9", "--host 203.0.113.9: not an address of this machine"),
                       ("no-such-host.invalid", "--host no-such-host.invalid: not an address")):
        r = subprocess.run([sys.executable, "-m", "revsub", "view", str(path), "--host", host,
                            "--no-browser"], capture_output=True, text=True, timeout=30,
                           env={**os.environ, "PYTHONPATH": str(ROOT)})
        assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr
    # the usage line and the help name it
    r = subprocess.run([sys.executable, "-m", "revsub", "view", "--help"], capture_output=True,
                       text=True, timeout=30, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert "--host HOST" in r.stdout and "-p FILE.json" in r.stdout and "-P SET" in r.stdout


# -- parameter sets and -D, as build takes them ------------------------------------------------


def test_the_command_starts_from_a_parameter_set_and_d(tmp_path):
    path = model_dir(tmp_path)
    sets = tmp_path / "vase.json"
    sets.write_text(json.dumps({"fileFormatVersion": "1", "parameterSets": {
        "big": {"r": "25", "h": "70"}, "small": {"r": "12"}}}))
    p = _start_cli(path, "-p", str(sets), "-P", "big", "-D", "h=80", "--no-browser")
    try:
        port = int(re.search(r":(\d+)/", p.stdout.readline()).group(1))
        st = state(SimpleNamespace(port=port))
        assert st["status"] == "ok", st["message"]
        # the set's r, and -D over the set's h, as `revsub build -p -P -D` applies them
        assert {row["name"]: row["value"] for row in st["params"]} == {"r": 25.0, "h": 80.0}
        assert st["mesh"]["shapes"][0]["bbox"][1][2] == pytest.approx(80.0)
        # the page's values go over the set's and -D's, and Reset goes back to them
        v = SimpleNamespace(port=port, token=_token(port))

        def rebuilt(after: int) -> dict:
            deadline = time.monotonic() + 20
            while (st := state(v))["mesh"]["revision"] <= after or st["building"]:
                assert time.monotonic() < deadline, st
                time.sleep(0.05)
            return st

        status, body = post(v, "/api/params", {"values": {"r": 30}})
        assert status == 200, body
        st = rebuilt(st["mesh"]["revision"])
        assert st["values"] == {"r": 30.0}
        assert {row["name"]: row["value"] for row in st["params"]} == {"r": 30.0, "h": 80.0}
        assert st["mesh"]["shapes"][0]["bbox"][1][2] == pytest.approx(80.0)
        post(v, "/api/params", {"values": {}, "reset": True})
        st = rebuilt(st["mesh"]["revision"])
        assert st["values"] == {}
        assert {row["name"]: row["value"] for row in st["params"]} == {"r": 25.0, "h": 80.0}
        # the -p file is watched like the model: a save of it rebuilds with the set read
        # again (-D still over it); a broken file is an error in the page, the model kept
        sets.write_text(json.dumps({"fileFormatVersion": "1", "parameterSets": {
            "big": {"r": "28", "h": "70"}, "small": {"r": "12"}}}))
        st = rebuilt(st["mesh"]["revision"])
        assert {row["name"]: row["value"] for row in st["params"]} == {"r": 28.0, "h": 80.0}
        revision = st["revision"]
        sets.write_text("{ not json")
        deadline = time.monotonic() + 20
        while (st := state(v))["status"] != "error" or st["revision"] <= revision:
            assert time.monotonic() < deadline, st
            time.sleep(0.05)
        assert "vase.json" in st["message"] and "Traceback" not in st["message"]
        assert st["mesh"]["shapes"][0]["bbox"][1][2] == pytest.approx(80.0)
        sets.write_text(json.dumps({"fileFormatVersion": "1", "parameterSets": {
            "big": {"r": "20"}, "small": {"r": "12"}}}))
        st = rebuilt(st["mesh"]["revision"])
        assert st["status"] == "ok"
        assert {row["name"]: row["value"] for row in st["params"]} == {"r": 20.0, "h": 80.0}
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
    # the same Options as `revsub check -p -P` builds with: the same mesh
    from revsub.cli import _options, _parser

    args = _parser().parse_args(["view", str(path), "-p", str(sets), "-P", "small"])
    with running(path, options=_options(args)) as v:
        st = state(v)
        assert {row["name"]: row["value"] for row in st["params"]} == {"r": 12.0, "h": 30.0}
        r = subprocess.run([sys.executable, "-m", "revsub", "check", str(path), "-p", str(sets),
                            "-P", "small", "--json"], capture_output=True, text=True,
                           env={**os.environ, "PYTHONPATH": str(ROOT)})
        bbox = json.loads(r.stdout)["solids"][0]["bbox"]
        assert np.allclose(st["mesh"]["shapes"][0]["bbox"], bbox, rtol=0, atol=1e-9)
    for args, says in ((["-P", "big"], "-P big: a parameter set needs its file: -p FILE.json"),
                       (["-p", str(sets)], "holds 2 parameter sets (big, small): pick one"),
                       (["-p", str(sets), "-P", "huge"], "huge")):
        r = subprocess.run([sys.executable, "-m", "revsub", "view", str(path), *args,
                            "--no-browser"], capture_output=True, text=True, timeout=30,
                           env={**os.environ, "PYTHONPATH": str(ROOT)})
        assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert "revsub view:" not in r.stdout  # refused before serving


def _token(port: int) -> str:
    _, _, page = get(SimpleNamespace(port=port), "/")
    return re.search(r'name="revsub-token" content="([^"]+)"', page.decode()).group(1)


# -- a built shape in a notebook (_repr_html_) ---------------------------------------------------

MUG = ROOT / "examples" / "composed" / "mug.rsub"


def _inline_page(outer: str) -> tuple[str, dict, bytes]:
    """(page, state, mesh block) of an ``_repr_html_``: the iframe's srcdoc, checked to need
    nothing but itself."""
    import base64
    import html as html_module

    assert outer.startswith('<iframe sandbox="allow-scripts" srcdoc="')
    page = html_module.unescape(outer.split('srcdoc="', 1)[1].split('"', 1)[0])
    imports = json.loads(re.search(r'<script type="importmap">(.*?)</script>', page).group(1))
    assert set(imports["imports"]) >= {"three", "three/core", "revsub/viewer", "revsub/payload"}
    assert all(u.startswith("data:text/javascript;base64,") for u in imports["imports"].values())
    # the page without its modules (data: URLs) and its model (JSON, the mesh in base64)
    outside = re.sub(r"data:[^\"']+", "", page)
    outside = re.sub(r'(<script type="application/json" id="revsub-data">).*?</script>', r"\1",
                     outside, flags=re.S)
    assert not re.search(r"https?:|//[a-z]", outside), "an address outside the page"
    assert not re.search(r"""(?:src|href)\s*=\s*["']?[^"'\s>]""", outside), "a resource to fetch"
    data = json.loads(re.search(r'<script type="application/json" id="revsub-data">(.*?)'
                                r"</script>", page, re.S).group(1))
    return page, data["state"], base64.b64decode(data["mesh"])


def _same_mesh(block: bytes, row: dict, result) -> None:
    a = _arrays(block, row)
    verts = a["positions"].reshape(-1, 3).astype(np.float64) + np.array(row["center"])
    size = np.ptp(result.mesh.vertices, axis=0).max()
    assert row["triangles"] == result.report.triangles > 0
    assert np.abs(verts - result.mesh.vertices).max() <= 1e-7 * size
    assert np.array_equal(a["indices"].reshape(-1, 3), result.mesh.triangles)
    assert np.abs(a["normals"].reshape(-1, 3) - result.normals).max() < 1e-6


def test_a_built_shape_shows_itself_inline_in_a_notebook():
    """`_repr_html_` of every kind of shape of `revsub.model.load` (a wall, a partial revolve,
    a shape expression with its boolean, a plain revolve) and of the Model: the viewer of
    `revsub.show`, with the shape's own mesh of `revsub.build.Run` inside the HTML."""
    from revsub.model import Composite, PartialShape, Shape, ShellShape
    from revsub.model import load as load_model
    from revsub.view.notebook import page_html

    model = load_model(Source.from_file(str(MUG)))
    run = Run(model)
    kinds = {"cup": ShellShape, "handle": PartialShape, "mug": Composite}
    for name, shape in model.shapes.items():
        assert type(shape) is kinds[name]
        page, st, block = _inline_page(shape._repr_html_())
        (row,) = st["mesh"]["shapes"]
        assert row["name"] == name and st["file"] == f"solid {name}"
        _same_mesh(block, row, run.result(name))
        assert page == page_html(st, block)  # the page of revsub.show, with this state
    vase = load_model(Source.from_file(str(ROOT / "examples" / "vase.rsub"))).shapes["vase"]
    assert type(vase) is Shape
    _, st, block = _inline_page(vase._repr_html_())
    (row,) = st["mesh"]["shapes"]
    _same_mesh(block, row, Run(load(Source.from_file(str(ROOT / "examples" / "vase.rsub"))))
               .result("vase"))
    _, st, block = _inline_page(model._repr_html_())
    assert [r["name"] for r in st["mesh"]["shapes"]] == ["cup", "handle", "mug"]
    assert st["mesh"]["units"] == "mm" and st["file"] == str(MUG)
    for row in st["mesh"]["shapes"]:
        _same_mesh(block, row, run.result(row["name"]))


def test_a_shape_that_fails_its_build_raises_its_message_in_the_notebook():
    """The limit curve's check runs when a shape is built (as in build): a shape shown alone
    raises its located message (the model's text is not the shape's, so its name stands)."""
    from revsub.errors import RevsubError
    from revsub.model import load as load_model

    path = ROOT / "tests" / "errors" / "limit_crosses_itself.rsub"
    model = load_model(Source.from_file(str(path)))
    with pytest.raises(RevsubError) as built:
        Run(model).result(next(iter(model.shapes)))
    with pytest.raises(RevsubError) as err:
        next(iter(model.shapes.values()))._repr_html_()
    message = str(built.value).split("\n")[0].split(": error: ", 1)[1]
    assert "the limit curve of 'p' crosses itself" in message
    assert str(err.value).split(": error: ", 1)[1] == message


def test_loading_a_model_and_the_commands_do_not_import_the_viewer(tmp_path):
    path = model_dir(tmp_path)
    tail = "\nimport sys\nprint(sorted(m for m in sys.modules if m.startswith('revsub.view')))"
    for code in ("from revsub.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n"
                 "    pass",
                 f"from revsub.cli import main\nassert main(['check', {str(path)!r}]) == 0",
                 "import revsub\nfrom revsub.model import load\nfrom revsub.lang.source import "
                 f"Source\nm = load(Source.from_file({str(path)!r}))\n"
                 "assert hasattr(m.shapes['vase'], '_repr_html_')"):
        r = subprocess.run([sys.executable, "-c", code + tail], capture_output=True, text=True,
                           env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=60)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip().splitlines()[-1] == "[]", (code, r.stdout)


# -- the browser tests fail, not skip, where a browser is required (CI) ---------------------------


@pytest.mark.parametrize("chromium", ["missing", "broken"])
def test_the_browser_tests_fail_without_a_browser_where_one_is_required(tmp_path, chromium):
    """tests/test_view_browser.py with a Chromium that is not there, or that cannot start:
    skipped saying why, and with REVSUB_REQUIRE_BROWSER=1 (CI) a failure saying why."""
    exe = tmp_path / "chromium"
    if chromium == "broken":
        exe.write_text("#!/bin/sh\necho 'chromium: cannot open display' >&2\nexit 1\n")
        exe.chmod(0o755)
    env = {k: v for k, v in os.environ.items() if k != "REVSUB_REQUIRE_BROWSER"}
    env.update(PYTHONPATH=str(ROOT), REVSUB_CHROMIUM=str(exe))
    base = [sys.executable, "-m", "pytest", "-rsE", "-p", "no:cacheprovider", "-p",
            "no:randomly", str(ROOT / "tests" / "test_view_browser.py"),
            "-k", "renders_the_model_offline or standard_views"]
    reason = ("not installed" if chromium == "missing" else "did not start under Playwright")
    r = subprocess.run(base, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 skipped" in r.stdout and reason in r.stdout, r.stdout
    r = subprocess.run(base, capture_output=True, text=True, cwd=tmp_path, timeout=300,
                       env={**env, "REVSUB_REQUIRE_BROWSER": "1"})
    assert r.returncode == 1, r.stdout + r.stderr
    assert "skipped" not in r.stdout and "2 error" in r.stdout, r.stdout
    assert "REVSUB_REQUIRE_BROWSER is set, but " in r.stdout and reason in r.stdout, r.stdout
