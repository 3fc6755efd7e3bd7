"""`revsub view` benchmark: from a save of the model to the new mesh, and the page load, for
examples/vase.rsub at levels 4 (54,912 triangles) and 5 (220,416).

Not a test: nothing here asserts; it prints tables. Server side (always): the time from the
write of the file to the arrival of the state with the new mesh on the event stream, then to
the mesh block downloaded (polling, debounce, build and check, encode, push, download), and the
build and encode times the server reports. In the browser (when Debian's chromium and
Playwright are installed): the time from the write to the new picture drawn, the frame rate of
an orbit, and the page load. The browser runs headless with SwiftShader (WebGL on the CPU), so
its drawing times are those of a machine without a GPU.

Page load: from the navigation's start (``performance.timeOrigin``: the browser starts to ask
for the page) to the first frame showing the model, at the canvas's size, on the screen (the
page's ``__revsub.times.drawn``: the animation frame after the one that drew it, once one pixel
read back says the GPU has finished it). It holds everything a user waits for: the page, every
script (three.js fetched, compiled and run), the WebGL context, the state and the mesh, the
scene, the shaders and the drawing. Each load is a new page; the page is opened and left 1 s
before it navigates (a new window's own user interface, Chromium's work and not the page's,
would otherwise take the CPU in the middle: 1.5 s of it here). Three ways: ``cold``, a browser
started for that load (its first WebGL context, nothing cached); ``new``, a running browser
and a new profile (nothing cached: what a new tab of a running browser, the usual case, pays
the first time); ``again``, the same browser and profile once more (the server sends every
response no-store, so nothing comes from the HTTP cache; what the browser keeps in memory for
the site may help). Medians (worst) of ``--loads`` each, and the medians of
the page's own marks for ``new`` (``--marks``).

    python benchmarks/view.py [--saves N] [--loads N] [--marks] [--no-browser]
    python benchmarks/view.py --page-load [--loads N] [--marks]   # only the page loads
    python benchmarks/view.py --orbit      # frames/s of an orbit, 14k to 1M triangles
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from view_client import VASE, Events, chromium, get, model_dir, running  # noqa: E402

from revsub.build import Options  # noqa: E402

ARGS = ["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


def server_side(levels: int, saves: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        path = model_dir(Path(tmp))
        with running(path, options=Options(levels=levels)) as v:
            ev = Events(v)
            try:
                _, s = ev.next(lambda s: s["status"] == "ok", timeout=60)
                pushed, downloaded, build, encode = [], [], [], []
                for k in range(saves):
                    rev = s["mesh"]["revision"]
                    t = time.perf_counter()
                    path.write_text(VASE.replace("param r = 20", f"param r = {21 + k % 5}.5"))
                    at, s = ev.next(lambda s, rev=rev: s["mesh"]["revision"] > rev, timeout=60)
                    get(v, s["mesh"]["url"])
                    done = time.perf_counter()
                    pushed.append(at - t)
                    downloaded.append(done - t)
                    build.append(s["timing"]["build"])
                    encode.append(s["timing"]["encode"])
                    time.sleep(0.2)
            finally:
                ev.close()
        return {"triangles": s["mesh"]["shapes"][0]["triangles"], "bytes": s["mesh"]["bytes"],
                "pushed": pushed, "downloaded": downloaded, "build": build, "encode": encode}


def _browser():
    """(Chromium's executable, Playwright's sync_playwright), or None without either."""
    exe = chromium()
    if exe is None:
        return None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        return None
    return exe, sync_playwright


#: the page's marks of a load, milliseconds from the navigation's start (viewer.js: `times`)
MARKS = ("html", "scripts", "module", "renderer", "state", "fetched", "built", "rendered",
         "drawn", "still")
VIEWPORT = {"width": 900, "height": 640}
#: seconds a new page is left before it navigates (the new window's own interface settles)
SETTLE = 1.0
_READ_MARKS = """() => {
  const t = { ...window.__revsub.times };
  const nav = performance.getEntriesByType('navigation')[0];
  t.html = nav.responseEnd;
  t.scripts = Math.max(...performance.getEntriesByType('resource')
    .filter((e) => e.name.endsWith('.js')).map((e) => e.responseEnd));
  return t;
}"""


def _load(context, url: str) -> dict:
    """One page load in ``context``: the page's marks (`MARKS`, ms) and ``wall``, seconds from
    Playwright's goto to the first frame seen by this process (its own overheads included)."""
    page = context.new_page()
    try:
        time.sleep(SETTLE)
        t = time.perf_counter()
        page.goto(url)
        page.wait_for_function("() => window.__revsub && window.__revsub.meshRevision >= 1",
                               timeout=120_000, polling=10)
        wall = time.perf_counter() - t
        page.wait_for_function("() => window.__revsub.times.still !== undefined",
                               timeout=120_000, polling=10)
        marks = page.evaluate(_READ_MARKS)
        marks["wall"] = 1000 * wall
        return marks
    finally:
        page.close()


def page_loads(levels: int, loads: int) -> dict | None:
    """The page's marks of ``loads`` page loads each way (module docstring: cold, new,
    again), taken in turn so that a change of the machine's load touches all three; None
    without a browser."""
    found = _browser()
    if found is None:
        return None
    exe, sync_playwright = found
    out: dict = {"cold": [], "new": [], "again": []}
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        path = model_dir(Path(tmp))
        with running(path, options=Options(levels=levels)) as v:
            warm = p.chromium.launch(executable_path=exe, args=ARGS)
            kept = warm.new_context(viewport=VIEWPORT)
            try:
                _load(kept, v.url)  # fills the kept profile's cache
                for _ in range(loads):
                    b = p.chromium.launch(executable_path=exe, args=ARGS)
                    try:
                        out["cold"].append(_load(b.new_context(viewport=VIEWPORT), v.url))
                    finally:
                        b.close()
                    fresh = warm.new_context(viewport=VIEWPORT)
                    try:
                        out["new"].append(_load(fresh, v.url))
                    finally:
                        fresh.close()
                    out["again"].append(_load(kept, v.url))
            finally:
                warm.close()
    return out


def browser_side(levels: int, saves: int) -> dict | None:
    found = _browser()
    if found is None:
        return None
    exe, sync_playwright = found
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        path = model_dir(Path(tmp))
        b = p.chromium.launch(executable_path=exe, args=ARGS)
        with running(path, options=Options(levels=levels)) as v:
            page = b.new_page(viewport={"width": 900, "height": 640})
            page.goto(v.url)
            page.wait_for_function("() => window.__revsub && window.__revsub.meshRevision >= 1",
                                   timeout=120_000)
            pictures = []
            for k in range(saves):
                rev = page.evaluate("() => window.__revsub.meshRevision")
                t = time.perf_counter()
                path.write_text(VASE.replace("param r = 20", f"param r = {21 + k % 5}.5"))
                page.wait_for_function("(r) => window.__revsub.meshRevision > r", arg=rev,
                                       polling=5, timeout=120_000)
                pictures.append(time.perf_counter() - t)
                time.sleep(0.2)
            fps = page.evaluate("() => window.__revsub.orbit(20)")
        b.close()
    return {"pictures": pictures, "fps": fps}


#: (segments, levels) of examples/vase.rsub for about 14k, 55k, 100k, 200k and 1M triangles
#: (the segments its sharp points allow)
ORBIT_SIZES = ((12, 3), (12, 4), (24, 4), (12, 5), (14, 6))


def orbit_fps(size: tuple[int, int], *, seconds: float = 3.0, repeats: int = 3) -> dict | None:
    """Frames per second of an orbit of the vase at ``size`` (segments, levels) in headless
    Chromium: the page's ``__revsub.orbit`` renders frame after frame, each turned by 2°,
    waiting for each (one pixel read back), for about ``seconds``; best of ``repeats``, for
    each way the page draws (``moving``: the frames of a moving view, a large shape's stand-in;
    ``full``: the same with the full mesh; ``still``: the fine frame of a still view). None
    without a browser."""
    found = _browser()
    if found is None:
        return None
    exe, sync_playwright = found
    segments, levels = size
    text = VASE.replace("segments 12 levels 4", f"segments {segments} levels {levels}")
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        path = model_dir(Path(tmp), text)
        b = p.chromium.launch(executable_path=exe, args=ARGS)
        try:
            with running(path) as v:
                if v.session.state()["status"] != "ok":
                    raise SystemExit(v.session.state()["message"])
                page = b.new_page(viewport={"width": 900, "height": 640})
                page.goto(v.url)
                page.wait_for_function("() => window.__revsub && window.__revsub.meshRevision >= 1",
                                       timeout=300_000)
                out["triangles"] = v.session.state()["mesh"]["shapes"][0]["triangles"]
                out["proxy"] = page.evaluate("() => window.__revsub.proxies[0]")
                out["canvas"] = page.evaluate("() => { const c = document.querySelector('canvas');"
                                              " return [c.clientWidth, c.clientHeight]; }")
                for mode in ("moving", "full", "still"):
                    one = page.evaluate(f"() => window.__revsub.orbit(2, '{mode}')")  # warm
                    n = max(3, min(150, round(seconds * one)))
                    out[mode] = (n, [page.evaluate(f"() => window.__revsub.orbit({n}, '{mode}')")
                                     for _ in range(repeats)])
        finally:
            b.close()
    return out


def ms(values) -> str:
    return f"{1000 * statistics.median(values):6.0f} ({1000 * min(values):.0f})"


def print_page_loads(levels_list, loads: int, marks: bool) -> None:
    print(f"page load of examples/vase.rsub, ms from the navigation's start to the first frame "
          f"on the screen: median (worst) of {loads}; load average {os.getloadavg()[0]:.1f} "
          "at the start")
    print(f"{'triangles':>10} {'cold browser':>14} {'new profile':>14} {'again':>14} "
          f"{'fine frame':>12}")
    for levels in levels_list:
        r = page_loads(levels, loads)
        if r is None:
            print("(no browser: /usr/bin/chromium or playwright missing)")
            return
        tris = {4: 54912, 5: 220416}.get(levels, f"levels {levels}")
        cells = [f"{statistics.median(x['drawn'] for x in r[k]):.0f} "
                 f"({max(x['drawn'] for x in r[k]):.0f})" for k in ("cold", "new", "again")]
        still = f"{statistics.median(x['still'] for x in r['new']):.0f}"
        print(f"{tris:>10,} {cells[0]:>14} {cells[1]:>14} {cells[2]:>14} {still:>12}"
              f"   (load average {os.getloadavg()[0]:.1f})")
        if marks:
            for k in ("cold", "new", "again"):
                med = {m: statistics.median(x[m] for x in r[k]) for m in MARKS}
                wall = statistics.median(x["wall"] for x in r[k])
                print(f"{'':10}   {k:>5} marks: " + " ".join(f"{m} {med[m]:.0f}" for m in MARKS)
                      + f"; Playwright's goto to seen {wall:.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--saves", type=int, default=8)
    ap.add_argument("--no-browser", action="store_true")
    ap.add_argument("--orbit", action="store_true",
                    help="only the orbit's frames per second, 14k to 1M triangles")
    ap.add_argument("--page-load", action="store_true", help="only the page loads")
    ap.add_argument("--loads", type=int, default=10, help="page loads of each kind and size")
    ap.add_argument("--marks", action="store_true",
                    help="the medians of the page's marks of each kind of load")
    ap.add_argument("--levels", type=int, nargs="*", default=[4, 5])
    args = ap.parse_args()
    if args.page_load:
        print_page_loads(args.levels, args.loads, args.marks)
        return
    if args.orbit:
        print("orbiting examples/vase.rsub in headless Chromium (SwiftShader: WebGL on the CPU), "
              "900x640 window: frames per second, best of 3 (all three)")
        for size in ORBIT_SIZES:
            r = orbit_fps(size)
            if r is None:
                print("(no browser: /usr/bin/chromium or playwright missing)")
                return
            w, h = r["canvas"]
            cells = []
            for mode in ("moving", "full", "still"):
                n, fps = r[mode]
                cells.append(f"{mode} {max(fps):5.1f} ({', '.join(f'{f:.1f}' for f in fps)}; "
                             f"{n} frames)")
            stand_in = f"stand-in {r['proxy']:,}" if r["proxy"] else "no stand-in"
            print(f"{r['triangles']:>10,} triangles ({stand_in}), {w}x{h} canvas: "
                  + "  ".join(cells))
        return
    print("revsub view, examples/vase.rsub: milliseconds from the save, median (best)")
    print(f"{'triangles':>10} {'MB':>5} {'build':>12} {'encode':>10} {'pushed':>12} "
          f"{'downloaded':>12} {'picture':>12} {'orbit fps':>9}")
    for levels in args.levels:
        s = server_side(levels, args.saves)
        br = None if args.no_browser else browser_side(levels, args.saves)
        pic = ms(br["pictures"]) if br else "-"
        fps = f"{br['fps']:.1f}" if br else "-"
        print(f"{s['triangles']:>10,} {s['bytes'] / 1e6:5.1f} {ms(s['build']):>12} "
              f"{ms(s['encode']):>10} {ms(s['pushed']):>12} {ms(s['downloaded']):>12} "
              f"{pic:>12} {fps:>9}")
    if args.no_browser or chromium() is None:
        print("(no browser columns: --no-browser, or /usr/bin/chromium or playwright missing)")
        return
    print("(browser: headless Chromium with SwiftShader, WebGL on the CPU: drawing is far "
          "slower than on a GPU)\n")
    print_page_loads(args.levels, args.loads, args.marks)


if __name__ == "__main__":
    main()
