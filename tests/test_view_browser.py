"""`revsub view` in a real browser: headless Chromium (Debian's ``chromium`` package) driven by
Playwright, rendering with SwiftShader (WebGL on the CPU).

Checked: the page loads with no request leaving 127.0.0.1 and no error, the canvas shows the
model (pixels differ from the background), saving the file changes the picture, a slider and a
number box rebuild the model, an error appears in the page with the CLI's text while the last
good picture stays, and the section cut and the cage change the picture.

Where Chromium or Playwright is missing, or the browser cannot start, every test here is
skipped with the reason (a developer's machine without Debian's ``chromium`` package), unless
``REVSUB_REQUIRE_BROWSER=1`` is set: then each of them fails with that reason. CI sets it
(``.ci/run``, after ``make chromium``), so the browser tests cannot silently vanish there.
``REVSUB_CHROMIUM`` names another Chromium executable. ``playwright install`` is not used: it
downloads browsers from a CDN, which revsub does not depend on.
"""

import os
import subprocess
import sys
import time

import pytest
from view_client import ROOT, VASE, chromium, model_dir, running

#: a launched browser is needed: its absence fails (CI) rather than skips
REQUIRED = os.environ.get("REVSUB_REQUIRE_BROWSER", "") not in ("", "0")
ARGS = ["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


def _missing(reason: str):
    if REQUIRED:
        pytest.fail(f"REVSUB_REQUIRE_BROWSER is set, but {reason}", pytrace=False)
    pytest.skip(f"{reason}; set REVSUB_REQUIRE_BROWSER=1 to make this a failure")


@pytest.fixture(scope="module")
def browser():
    exe = chromium()
    if exe is None:
        _missing("Debian's chromium is not installed (/usr/bin/chromium, or REVSUB_CHROMIUM): "
                 "the browser tests of revsub view need it; `make chromium` installs it "
                 "(apt-get install -y chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        _missing(f"playwright is not installed (the [test] extra brings it): {exc}")
    with sync_playwright() as p:
        problem = None
        try:
            b = p.chromium.launch(executable_path=exe, args=ARGS, timeout=60_000)
        except Exception as exc:  # whatever stops the browser is the reason
            lines = str(exc).strip().splitlines() or [type(exc).__name__]
            problem = f"Chromium ({exe}) did not start under Playwright: {lines[0]}"
        if problem is not None:  # outside the except: the reason alone, not its traceback
            _missing(problem)
        yield b
        b.close()


BAD = VASE.replace("tension 4", "tension -3")


class Page:
    """A page of the viewer with what it requested and every console error."""

    def __init__(self, browser, viewer):
        self.viewer = viewer
        self.page = browser.new_page(viewport={"width": 900, "height": 640})
        self.requests, self.problems = [], []
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on("console", lambda m: m.type == "error" and self.problems.append(m.text))
        self.page.on("pageerror", lambda e: self.problems.append(str(e)))
        t = time.perf_counter()
        self.page.goto(viewer.url)
        self.wait_mesh(0)
        self.load_seconds = time.perf_counter() - t

    def probe(self, what: str):
        return self.page.evaluate(f"() => window.__revsub.{what}")

    def pixels(self) -> dict:
        return self.probe("pixels()")

    def settled_pixels(self, timeout: float = 10.0) -> dict:
        """The picture once the page has stopped changing it (on a loaded machine the layout of
        the panel, and with it the canvas, may still settle after the first mesh is drawn): two
        reads 0.2 s apart that agree."""
        last, end = self.pixels(), time.monotonic() + timeout
        while time.monotonic() < end:
            self.page.wait_for_timeout(200)
            now = self.pixels()
            if now == last:
                return now
            last = now
        raise AssertionError(f"the picture kept changing for {timeout} s: {last}")

    def wait_mesh(self, after: int, timeout: float = 20_000) -> int:
        self.page.wait_for_function("(r) => window.__revsub && window.__revsub.meshRevision > r",
                                    arg=after, timeout=timeout)
        return self.probe("meshRevision")

    def close(self):
        self.page.close()


@pytest.fixture
def viewed(browser, tmp_path):
    path = model_dir(tmp_path)
    with running(path) as viewer:
        page = Page(browser, viewer)
        try:
            yield path, page
        finally:
            page.close()


def _cli_error(path) -> str:
    r = subprocess.run([sys.executable, "-m", "revsub", "check", str(path)], capture_output=True,
                       text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    return r.stderr.rstrip("\n")


def test_the_page_renders_the_model_offline(viewed):
    _, page = viewed
    px = page.pixels()
    assert px["covered"] > 0.05 * px["width"] * px["height"], px  # the vase, not a blank canvas
    x0, y0, x1, y1 = px["box"]
    assert 0 < x0 < x1 < px["width"] - 1 and 0 < y0 < y1 < px["height"] - 1, px  # fitted
    origin = page.viewer.url
    assert page.requests and all(u.startswith(origin) or u.startswith("data:")
                                 for u in page.requests), page.requests
    assert not page.problems, page.problems
    assert page.page.locator("#file").text_content().endswith("vase.rsub")
    assert "54,912 triangles" in page.page.locator("#status").text_content()
    print(f"\npage load to first picture: {page.load_seconds:.2f} s")


def test_saving_the_file_changes_the_picture(viewed):
    path, page = viewed
    before = page.pixels()
    rev = page.probe("meshRevision")
    t = time.perf_counter()
    path.write_text(VASE.replace("param r = 20", "param r = 26"), encoding="utf-8")
    page.wait_mesh(rev)
    seconds = time.perf_counter() - t
    after = page.pixels()
    # wider and taller (h = 2.5 r) in the same camera: more pixels and a larger box
    assert after["covered"] > 1.3 * before["covered"], (before, after)
    assert after["box"][3] - after["box"][1] > before["box"][3] - before["box"][1]
    print(f"\nsave to new picture: {1000 * seconds:.0f} ms (polling, debounce, build, page)")


def test_an_error_shows_in_the_page_and_the_last_picture_stays(viewed):
    path, page = viewed
    before = page.pixels()
    assert page.page.locator("#error").is_hidden()
    path.write_text(BAD, encoding="utf-8")
    page.page.locator("#error").wait_for(state="visible", timeout=10_000)
    text = page.page.locator("#error-text").text_content()
    assert text == _cli_error(path)
    assert "tension must be at least -1 (got -3)" in text
    assert page.pixels() == before  # the last good model is still drawn
    path.write_text(VASE, encoding="utf-8")
    page.page.locator("#error").wait_for(state="hidden", timeout=10_000)


def test_a_model_failing_at_start_shows_its_error_and_waits_for_the_fix(browser, tmp_path):
    path = model_dir(tmp_path, BAD)
    with running(path) as viewer:
        page = browser.new_page(viewport={"width": 900, "height": 640})
        try:
            page.goto(viewer.url)
            page.locator("#error").wait_for(state="visible", timeout=20_000)
            assert page.locator("#error-text").text_content() == _cli_error(path)
            assert page.locator("#status").text_content().startswith("error")
            assert page.evaluate("() => window.__revsub.meshRevision") == 0
            px = page.evaluate("() => window.__revsub.pixels()")
            assert px["covered"] == 0, px  # nothing drawn yet
            path.write_text(VASE, encoding="utf-8")
            page.wait_for_function("() => window.__revsub.meshRevision > 0", timeout=20_000)
            page.locator("#error").wait_for(state="hidden", timeout=10_000)
            px = page.evaluate("() => window.__revsub.pixels()")
            assert px["covered"] > 0.05 * px["width"] * px["height"], px
        finally:
            page.close()


def test_a_deleted_file_is_said_and_the_last_picture_stays(viewed):
    path, page = viewed
    before = page.settled_pixels()
    rev = page.probe("meshRevision")
    path.unlink()
    page.page.locator("#error").wait_for(state="visible", timeout=10_000)
    assert "vase.rsub: the file is missing (deleted or renamed)" in \
        page.page.locator("#error-text").text_content()
    assert "the file is missing" in page.page.locator("#status").text_content()
    assert page.settled_pixels() == before
    path.write_text(VASE.replace("param r = 20", "param r = 26"), encoding="utf-8")
    page.wait_mesh(rev)  # the server kept running and picked the file up again
    page.page.locator("#error").wait_for(state="hidden", timeout=10_000)
    assert page.pixels()["covered"] > 1.3 * before["covered"]


def test_the_header_stays_one_line_whatever_the_status(viewed):
    """The header shows the file's path and the status: a longer status (a missing file, an
    error, building) must not wrap it onto a second line, which shrank the canvas and moved the
    picture (seen with a 64-character path at 900 pixels)."""
    _, page = viewed
    heights = page.page.evaluate("""() => {
      const f = document.getElementById('file'), s = document.getElementById('status');
      const out = new Set();
      for (let k = 0; k < 16; k++) {
        f.textContent = '/tmp/' + 'folder-'.repeat(k) + 'vase.rsub';
        for (const t of ['1,234 triangles · built in 123 ms',
                         'the file is missing: showing the last good model · building…',
                         'error: showing the last good model · building…']) {
          s.textContent = t;
          out.add(document.getElementById('view').clientHeight);
        }
      }
      return [...out];
    }""")
    assert len(heights) == 1, heights


def test_a_large_shape_moves_as_a_coarse_stand_in_of_the_same_outline(browser, tmp_path):
    """A shape of more than 150,000 triangles (here 220,416) is drawn while the view moves as
    a stand-in of about 50,000 (vertex clustering in the page), at one sample a pixel; the
    still frame draws the full mesh supersampled. The two cover the same part of the canvas."""
    path = model_dir(tmp_path)
    from revsub.build import Options

    with running(path, options=Options(levels=5)) as viewer:
        page = Page(browser, viewer)
        try:
            (stand_in,) = page.probe("proxies")
            assert 50_000 / 3 < stand_in < 110_000, stand_in
            still = page.pixels()
            moving = page.probe("pixels(true)")
            assert still["width"] == 2 * moving["width"]  # supersampled when still

            def share(px):
                return px["covered"] / (px["width"] * px["height"])

            assert abs(share(moving) - share(still)) < 0.03 * share(still), (moving, still)
            for a, b in zip(moving["box"], still["box"], strict=True):
                assert abs(2 * a - b) <= 6, (moving, still)
            assert page.probe("orbit(3)") > 0
            page.page.wait_for_timeout(400)  # the still frame follows the moving ones
            assert page.pixels()["width"] == still["width"]
            assert not page.problems, page.problems
        finally:
            page.close()


def test_the_section_cut_and_the_cage_change_the_picture(viewed):
    _, page = viewed
    before = page.pixels()
    assert before["red"] == 0
    page.page.locator("#section").check()
    cut = page.pixels()
    assert cut["red"] > 500, cut  # the inside of the wall, seen through the cut
    assert cut["covered"] < before["covered"]  # half of the vase is gone
    page.page.locator("#section").uncheck()
    assert page.pixels() == before
    page.page.locator("#cage").check()
    caged = page.pixels()
    assert caged["box"] != before["box"] or caged["covered"] != before["covered"]


def _ranges_supported() -> bool:
    from revsub.errors import RevsubError
    from revsub.lang.compile import compile_source
    from revsub.lang.source import Source

    try:
        return bool(getattr(compile_source(Source("r.rsub", RANGED)), "param_info", None))
    except RevsubError:
        return False


RANGED = VASE.replace("param r = 20", 'param r = 20 range 10 to 40 step 1 "the radius"', 1)


def test_a_slider_and_a_number_box_rebuild_the_model(browser, tmp_path, monkeypatch):
    """r gets a slider from its range (contract 7.4), h a number box. Where the compiler does
    not know ranges yet, the rows the server sends are given r's range instead."""
    import revsub.view.server as server

    text = RANGED
    if not _ranges_supported():
        text = VASE
        rows = server.param_rows

        def ranged(desc):
            out = rows(desc)
            for row in out:
                if row["name"] == "r":
                    row.update(min=10.0, max=40.0, step=1.0, description="the radius")
            return out

        monkeypatch.setattr(server, "param_rows", ranged)
    with running(model_dir(tmp_path, text)) as viewer:
        page = Page(browser, viewer)
        try:
            slider = page.page.locator('input[data-param="r"]')
            assert slider.get_attribute("type") == "range"
            assert page.page.locator(".param .desc").first.text_content() == "the radius"
            before = page.pixels()
            rev = page.probe("meshRevision")
            slider.focus()
            for _ in range(6):
                page.page.keyboard.press("ArrowRight")
            rev = page.wait_mesh(rev)
            page.page.wait_for_function(
                "() => window.__revsub.meshRevision > 0 && "
                "document.querySelector('.param output').textContent === '26'")
            page.page.wait_for_function("(r) => window.__revsub.meshRevision >= r", arg=rev)
            # the last of the moves arrives (the server merges the ones it could not build)
            page.page.wait_for_function(
                "() => fetch('/api/state').then(r => r.json()).then(s => s.values.r === 26 && "
                "s.mesh.shapes[0].bbox[1][2] === 65 && s.mesh.revision === "
                "window.__revsub.meshRevision)", timeout=20_000)
            after = page.pixels()
            assert after["covered"] > 1.3 * before["covered"], (before, after)
            page.page.click("#fit")
            fitted = page.pixels()
            box = page.page.locator('input[data-param="h"]')
            assert box.get_attribute("type") == "number"
            rev = page.probe("meshRevision")
            box.fill("90")
            box.press("Enter")
            page.wait_mesh(rev)
            page.page.wait_for_function(
                "() => fetch('/api/state').then(r => r.json()).then(s => s.values.h === 90 && "
                "s.mesh.revision === window.__revsub.meshRevision)", timeout=20_000)
            page.page.click("#fit")
            taller = page.pixels()

            def aspect(px):
                x0, y0, x1, y1 = px["box"]
                return (y1 - y0) / (x1 - x0)

            assert aspect(taller) > 1.15 * aspect(fitted), (fitted, taller)  # h 65 -> 90
            assert not page.problems, page.problems
        finally:
            page.close()


def _vase_shown():
    import revsub

    return revsub.show(VASE)._repr_html_()


def _mug_shape():
    from revsub.lang.source import Source
    from revsub.model import load

    return load(Source.from_file(str(ROOT / "examples" / "composed" / "mug.rsub"))).shapes["mug"]


@pytest.mark.parametrize("inline", [_vase_shown, lambda: _mug_shape()._repr_html_()],
                         ids=["revsub.show", "Shape._repr_html_"])
def test_the_notebook_page_renders_with_nothing_but_itself(browser, inline):
    outer = inline()
    page = browser.new_page(viewport={"width": 900, "height": 700})
    try:
        requests, problems = [], []
        page.on("request", lambda r: requests.append(r.url))
        page.on("console", lambda m: m.type == "error" and problems.append(m.text))
        page.on("pageerror", lambda e: problems.append(str(e)))
        page.context.set_offline(True)
        page.set_content(f"<h1>a notebook</h1>{outer}")
        frame = page.frames[1]
        frame.wait_for_function("() => window.__revsub && window.__revsub.meshRevision >= 1",
                                timeout=30_000)
        px = frame.evaluate("() => window.__revsub.pixels()")
        assert px["covered"] > 0.05 * px["width"] * px["height"], px
        assert all(u.startswith(("data:", "about:")) for u in requests), requests
        assert not problems, problems
        assert frame.locator("#params-section").is_hidden()
    finally:
        page.context.set_offline(False)
        page.close()


def test_the_standard_views(viewed):
    _, page = viewed

    def aspect(px):
        x0, y0, x1, y1 = px["box"]
        return (y1 - y0) / (x1 - x0)

    page.page.click("button[data-view=top]")
    top = page.pixels()
    page.page.click("button[data-view=front]")
    front = page.pixels()
    assert abs(aspect(top) - 1) < 0.05, top  # the vase from above: a disc
    # from the front: its outline, 50 high and 2 x 22.36 wide, taller still in perspective (the
    # rims' near edges are nearer the camera)
    assert 50 / 44.72 < aspect(front) < 1.5, front
