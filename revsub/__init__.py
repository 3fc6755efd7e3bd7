"""revsub: smooth solids of revolution by Morin–Warren–Weimer subdivision."""

__version__ = "0.1.0"

from .errors import RevsubError

__all__ = ["RevsubError", "__version__", "show"]


def __getattr__(name):
    if name == "show":  # revsub.show(model, **params): the viewer in a notebook, imported lazily
        from .view import show

        return show
    raise AttributeError(f"module 'revsub' has no attribute {name!r}")
