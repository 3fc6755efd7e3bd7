"""revsub: smooth solids of revolution by Morin–Warren–Weimer subdivision."""

__version__ = "0.1.0"

from .errors import RevsubError

__all__ = ["RevsubError", "__version__"]
