"""The viewer inline in a notebook: `show` builds a model and returns an object that Jupyter (or
anything that calls ``_repr_html_``) displays as the page of `revsub view`, with the mesh and
three.js inside the HTML itself: it needs no server and no network, and it survives saving the
notebook as HTML.

The page runs in an ``<iframe sandbox="allow-scripts">`` (no access to the notebook, its cookies
or its kernel) from a ``srcdoc``; its ES modules are data: URLs joined by an import map, so the
few relative imports of three.js and of the page are rewritten to names of that map (each
rewrite is checked: an update of three.js that changes them fails loudly, not silently).
"""

from __future__ import annotations

import base64
import html
import json
import os
import re

from ..build import Options
from ..lang.source import Source
from .payload import encode, param_rows
from .server import STATIC, build_payload, check_three

#: (file under static/, [(text, replacement), ...]) of the modules the page imports, by name
_MODULES = {
    "three/core": ("vendor/three/three.core.js", []),
    "three": ("vendor/three/three.module.js", [("from './three.core.js'", "from 'three/core'")]),
    "three/addons/controls/OrbitControls.js": ("vendor/three/addons/controls/OrbitControls.js", []),
    "revsub/payload": ("payload.js", []),
    "revsub/viewer": ("viewer.js", [("from './payload.js'", "from 'revsub/payload'")]),
}


def _module(rel: str, rewrites) -> str:
    text = (STATIC / rel).read_text(encoding="utf-8")
    for old, new in rewrites:
        if old not in text:
            raise RuntimeError(f"{rel}: the import {old!r} to rewrite is not there (a new "
                               "three.js? update revsub/view/notebook.py)")
        text = text.replace(old, new)
    left = re.findall(r"""(?:from|import)\s*['"](\.{1,2}/[^'"]+)['"]""", text)
    if left:
        raise RuntimeError(f"{rel}: relative imports {left} cannot load from a data: URL")
    return "data:text/javascript;base64," + base64.b64encode(text.encode()).decode()


def _json_in_html(obj) -> str:
    """JSON that cannot end the ``<script>`` element it sits in, whatever the model's names."""
    return (json.dumps(obj).replace("<", "\\u003c").replace(">", "\\u003e")
            .replace("&", "\\u0026"))


def page_html(state: dict, block: bytes) -> str:
    """The viewer's page as one self-contained HTML document showing ``state`` (the JSON of
    `revsub.view.Session.state`) and its mesh ``block``."""
    index = (STATIC / "index.html").read_text(encoding="utf-8")
    body = index[index.index("<body>"): index.index("</body>") + len("</body>")]
    css = (STATIC / "viewer.css").read_text(encoding="utf-8")
    imports = {name: _module(rel, rw) for name, (rel, rw) in _MODULES.items()}
    data = {"state": state, "mesh": base64.b64encode(block).decode()}
    title = html.escape(f"{state['file']} · revsub")
    return ("<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{title}</title>\n<style>\n{css}</style>\n"
            f"<script type=\"importmap\">{json.dumps({'imports': imports})}</script>\n"
            f"<script type=\"application/json\" id=\"revsub-data\">{_json_in_html(data)}</script>\n"
            "<script type=\"module\">import 'revsub/viewer';</script>\n"
            f"</head>\n{body}\n</html>\n")


class Shown:
    """A built model for display: ``html`` is the standalone page; Jupyter shows
    ``_repr_html_()``, the page in a sandboxed iframe of ``height`` pixels. ``state`` is the
    JSON the page shows (shapes, params, bounding boxes)."""

    def __init__(self, state: dict, block: bytes, height: int = 520):
        self.state = state
        self.html = page_html(state, block)
        self.height = int(height)

    def _repr_html_(self) -> str:
        return (f'<iframe sandbox="allow-scripts" srcdoc="{html.escape(self.html, quote=True)}" '
                f'style="width: 100%; height: {self.height}px; border: 1px solid #cfd6e0;" '
                'title="revsub model"></iframe>')

    def save(self, path: str) -> None:
        """Write the standalone page (open it in any browser, offline)."""
        from ..export import write_atomic

        write_atomic(path, lambda fh: fh.write(self.html.encode("utf-8")))


def _shown(model, run, names, file: str, values: dict, height: int) -> Shown:
    """The `Shown` of shapes ``names`` of ``model`` built by ``run`` (a `revsub.build.Run`)."""
    import time

    t0 = time.perf_counter()
    for name in names:
        run.result(name)
    t1 = time.perf_counter()
    shapes, block = encode(run, names)
    timing = {"build": t1 - t0, "encode": time.perf_counter() - t1}
    state = {"revision": 1, "file": file, "status": "ok", "message": None,
             "params": param_rows(model.description), "values": values,
             "mesh": {"revision": 1, "url": "", "bytes": len(block), "units": model.units,
                      "shapes": shapes}, "timing": timing}
    return Shown(state, block, height)


def show(model, *, solid: str | None = None, height: int = 520, levels: int | None = None,
         tolerance: float | None = None, **params) -> Shown:
    """Build ``model`` (a path to a .rsub file, or .rsub text) with ``params`` as its param
    overrides (like ``-D``) and return it for display. Raises what ``revsub build`` reports
    (`revsub.RevsubError`; ``str()`` is the located message)."""
    check_three()
    if isinstance(model, os.PathLike) or (isinstance(model, str) and "\n" not in model
                                          and os.path.isfile(model)):
        source = Source.from_file(os.fspath(model))
        shown = os.fspath(model)
    else:
        source = Source("<model>", str(model))
        shown = "<model>"
    overrides = {k: float(v) for k, v in params.items()}
    options = Options(overrides=overrides, origins={k: f"{k}={v}" for k, v in params.items()},
                      levels=levels, tolerance=tolerance)
    m, shapes, block, timing = build_payload(source, options, solid)
    state = {"revision": 1, "file": shown, "status": "ok", "message": None,
             "params": param_rows(m.description), "values": overrides,
             "mesh": {"revision": 1, "url": "", "bytes": len(block), "units": m.units,
                      "shapes": shapes}, "timing": timing}
    return Shown(state, block, height)


def model_shown(model, *, height: int = 520) -> Shown:
    """A built `revsub.model.Model` for display (``Model._repr_html_``): every shape, built
    and checked by `revsub.build.Run` with the default budgets."""
    check_three()
    from ..build import Run

    name = model.description.source.name
    return _shown(model, Run(model), list(model.shapes), name, {}, height)


def shape_shown(shape, *, height: int = 520) -> Shown:
    """One shape of a Model for display (``_repr_html_`` of `revsub.model.Shape`, its kinds
    and `revsub.model.Composite`): built and checked by `revsub.build.Run` as ``build`` builds
    it, a shape expression with its booleans by manifold3d (`revsub.solid`).

    A shape does not know the Model it came from, so it is built in one of its own: the
    shape, and for a shape expression the revolved shapes it is made of. Its messages name the
    model's text where the shape carries it (a shape expression), else ``<solid NAME>``; the
    units are not known (none is shown)."""
    check_three()
    from types import SimpleNamespace

    from ..build import Run
    from ..model import Composite, Model

    if isinstance(shape, Composite):
        source, shapes = shape.source, {**shape.revolved, shape.name: shape}
    else:
        source, shapes = Source(f"<{shape.kind} {shape.name}>", ""), {shape.name: shape}
    desc = SimpleNamespace(source=source, units="", params={}, param_info={})
    model = Model(desc, {}, shapes, ())
    return _shown(model, Run(model), [shape.name], f"{shape.kind} {shape.name}", {}, height)


__all__ = ["Shown", "model_shown", "page_html", "shape_shown", "show"]
