"""`record`: ``dataclasses.dataclass(frozen=True)`` at a third of its start-up cost.

Python 3.11's dataclass writes the source of six methods per class (``__init__``, ``__repr__``,
``__eq__``, ``__hash__``, ``__setattr__``, ``__delattr__``) and compiles each at import, and
revsub has some eighty value classes: together the largest cost of a whole ``revsub build``
after numpy (issue 19). `record` lets dataclass make the class frozen, with its ``__init__``
and the frozen ``__setattr__``/``__delattr__`` (and, with slots, its pickling), but not
``__eq__``, ``__hash__`` and ``__repr__``: those three are shared closures over the compared
and shown fields, written once here. revsub compiles no code of its own for it.
``tests/test_records.py`` holds records to real frozen dataclasses: construction, defaults and
default factories, ``__post_init__``, ``init=False`` and ``compare=False`` fields, equality,
hashes, repr, immutability, `dataclasses.replace`, pickling, slots.
"""

from __future__ import annotations

import dataclasses
from operator import attrgetter
from reprlib import recursive_repr

__all__ = ["record"]


def _methods(cls, fields) -> dict:
    """``__eq__``, ``__hash__`` and ``__repr__`` as ``dataclass(frozen=True)`` writes them."""
    compared = [f.name for f in fields if f.compare]
    shown = [f.name for f in fields if f.repr]
    key = attrgetter(*compared) if compared else (lambda self: ())
    if len(compared) == 1:  # attrgetter of one name gives the value, not a 1-tuple
        one = key

        def key(self, one=one):
            return (one(self),)

    def __eq__(self, other):
        if other.__class__ is self.__class__:
            return key(self) == key(other)
        return NotImplemented

    def __hash__(self):
        return hash(key(self))

    @recursive_repr()
    def __repr__(self):
        inner = ", ".join(f"{n}={getattr(self, n)!r}" for n in shown)
        return f"{self.__class__.__qualname__}({inner})"

    return {"__eq__": __eq__, "__hash__": __hash__, "__repr__": __repr__}


def record(cls=None, /, *, slots: bool = False):
    """``@record`` or ``@record(slots=True)``: the class as ``@dataclass(frozen=True)`` (with
    ``slots``) makes it (see the module docstring)."""

    def wrap(cls):
        for name in ("__eq__", "__hash__", "__repr__"):
            if name in cls.__dict__:
                raise TypeError(f"record {cls.__name__} defines {name}: use a dataclass")
        doc = cls.__dict__.get("__doc__")
        if not doc:  # else dataclass would write one from the signature of object's
            cls.__doc__ = "-"  # __init__ (through tokenize's regular expressions: ~3 ms)
        cls = dataclasses.dataclass(cls, frozen=True, eq=False, repr=False, slots=slots)
        params = cls.__dataclass_params__
        params.eq = params.repr = True
        for name, fn in _methods(cls, dataclasses.fields(cls)).items():
            fn.__qualname__ = f"{cls.__qualname__}.{name}"
            setattr(cls, name, fn)
        if not doc:  # as dataclass writes it: the name and the signature
            import inspect

            cls.__doc__ = cls.__name__ + str(inspect.signature(cls)).replace(" -> None", "")
        return cls

    return wrap if cls is None else wrap(cls)
