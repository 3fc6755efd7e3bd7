"""The CAD extra in tests: a test module that needs build123d, CadQuery or OCP asks for it here.

Where the package is missing, the module is skipped with the reason, except in CI (``CI`` set),
where the extra must be installed (``make test`` installs it): there a missing package fails.
"""

import importlib
import os

import pytest


def need(name: str):
    """The imported module ``name``, or a skip (a failure in CI) saying which extra brings it."""
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        if os.environ.get("CI"):
            raise ImportError(f"{name} must be installed in CI (the [cad] extra): {exc}") from exc
        pytest.skip(f"{name} is not installed (pip install 'revsub[cad]'): {exc}",
                    allow_module_level=True)
