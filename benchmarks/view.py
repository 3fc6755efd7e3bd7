"""`revsub view` benchmark: from a save of the model to the new mesh, for examples/vase.rsub at
levels 4 (54,912 triangles) and 5 (220,416).

Not a test: nothing here asserts; it prints a table. Server side (always): the time from the
write of the file to the arrival of the state with the new mesh on the event stream, then to
the mesh block downloaded (polling, debounce, build and check, encode, push, download), and the
build and encode times the server reports. In the browser (when Debian's chromium and
Playwright are installed): the time from the write to the new picture drawn, the page load to
the first picture, and the frame rate of an orbit. The browser runs headless with SwiftShader
(WebGL on the CPU), so its drawing times are those of a machine without a GPU.

    python benchmarks/view.py [--saves N] [--no-browser]
"""

from __future__ import annotations

import argparse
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


def browser_side(levels: int, saves: int) -> dict | None:
    exe = chromium()
    if exe is None:
        return None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        path = model_dir(Path(tmp))
        b = p.chromium.launch(executable_path=exe, args=ARGS)
        with running(path, options=Options(levels=levels)) as v:
            loads = []
            for _ in range(3):
                page = b.new_page(viewport={"width": 900, "height": 640})
                t = time.perf_counter()
                page.goto(v.url)
                page.wait_for_function("() => window.__revsub && window.__revsub.meshRevision >= 1",
                                       timeout=120_000)
                loads.append(time.perf_counter() - t)
                page.close()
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
    return {"loads": loads, "pictures": pictures, "fps": fps}


def ms(values) -> str:
    return f"{1000 * statistics.median(values):6.0f} ({1000 * min(values):.0f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--saves", type=int, default=8)
    ap.add_argument("--no-browser", action="store_true")
    args = ap.parse_args()
    print("revsub view, examples/vase.rsub: milliseconds from the save, median (best)")
    print(f"{'triangles':>10} {'MB':>5} {'build':>12} {'encode':>10} {'pushed':>12} "
          f"{'downloaded':>12} {'picture':>12} {'page load':>12} {'orbit fps':>9}")
    for levels in (4, 5):
        s = server_side(levels, args.saves)
        br = None if args.no_browser else browser_side(levels, args.saves)
        pic = ms(br["pictures"]) if br else "-"
        load = ms(br["loads"]) if br else "-"
        fps = f"{br['fps']:.1f}" if br else "-"
        print(f"{s['triangles']:>10,} {s['bytes'] / 1e6:5.1f} {ms(s['build']):>12} "
              f"{ms(s['encode']):>10} {ms(s['pushed']):>12} {ms(s['downloaded']):>12} "
              f"{pic:>12} {load:>12} {fps:>9}")
    if args.no_browser or chromium() is None:
        print("(no browser columns: --no-browser, or /usr/bin/chromium or playwright missing)")
    else:
        print("(browser: headless Chromium with SwiftShader, WebGL on the CPU: drawing is far "
              "slower than on a GPU)")


if __name__ == "__main__":
    main()
