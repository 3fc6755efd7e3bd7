"""`revsub view`: the model in the browser, rebuilt on every save (`revsub.view.server`), and the
same viewer inline in a notebook (`show`).

The meshes come from `revsub.build` (the one pipeline) and reach the page as typed arrays
(`revsub.view.payload`); the page (static/) renders them with three.js, served by revsub
itself from static/vendor/three (pinned in web/package.json, refreshed by ``make three``).
"""

from __future__ import annotations

from .notebook import Shown, show
from .server import Session, Viewer, serve

__all__ = ["Session", "Shown", "Viewer", "serve", "show"]
