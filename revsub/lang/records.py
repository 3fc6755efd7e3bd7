"""`record`: ``dataclasses.dataclass(frozen=True)`` without its start-up cost.

Python 3.11's dataclass writes the source of six methods per class (``__init__``, ``__repr__``,
``__eq__``, ``__hash__``, ``__setattr__``, ``__delattr__``) and compiles each at import: about
0.7 ms a class, and revsub's language alone has some fifty record classes, which made ``import
revsub.lang.compile`` the largest cost of a whole ``revsub build`` after numpy (issue 19).

`record` gives the same class without compiling anything per class: dataclass's own field
processing (``init=False, repr=False, eq=False``, which writes no code) makes it a dataclass
(`dataclasses.fields`, `dataclasses.replace` and `dataclasses.is_dataclass` work on it, and
``__dataclass_params__`` says frozen, as dataclass's would), and the methods are shared
closures: ``__eq__`` and ``__hash__`` over the compared fields, ``__repr__`` over the shown
ones, ``__setattr__`` and ``__delattr__`` that raise `dataclasses.FrozenInstanceError`, and an
``__init__`` made from a template compiled once per shape of parameter list (a handful for the
whole package) whose parameters are renamed to the fields' names (``code.replace``), so that it
takes keywords and `inspect.signature` shows the fields. ``tests/test_records.py`` holds
records to real frozen dataclasses: construction, defaults and default factories,
``__post_init__``, ``init=False`` and ``compare=False`` fields, equality, hashes, repr,
immutability, `dataclasses.replace`, pickling, slots.
"""

from __future__ import annotations

import copy
import dataclasses
import types
from operator import attrgetter
from reprlib import recursive_repr

__all__ = ["record"]

_NO_DEFAULT = dataclasses.MISSING


class _Factory:
    """The default of an ``__init__`` parameter whose field has a default factory (shown as
    dataclass shows its own)."""

    __slots__ = ()

    def __repr__(self):
        return "<factory>"


_FACTORY = _Factory()
_TEMPLATES: dict = {}


def _template(kinds: tuple[str, ...], post_init: bool, slots: bool):
    """The maker of an ``__init__`` for fields of these kinds (in order): "p" a parameter, "f" a
    parameter with a default factory, "F" no parameter, a factory, "V" no parameter, a default
    value, "-" no parameter and nothing set (``init=False`` without a default). With slots each
    field is set through ``object.__setattr__`` (as dataclass does); without, the instance's
    ``__dict__`` is set at once, holding the same names and values (three times as fast for a
    dozen fields)."""
    key = (kinds, post_init, slots)
    make = _TEMPLATES.get(key)
    if make is not None:
        return make
    params, values, free = [], [], ["_rec_set", "_rec_factory"]
    for i, kind in enumerate(kinds):
        free.append(f"_rec_n{i}")
        if kind in "pf":
            params.append(f"_rec_a{i}")
        if kind == "p":
            values.append((i, f"_rec_a{i}"))
        elif kind == "f":
            free.append(f"_rec_f{i}")
            values.append((i, f"_rec_f{i}() if _rec_a{i} is _rec_factory else _rec_a{i}"))
        elif kind == "F":
            free.append(f"_rec_f{i}")
            values.append((i, f"_rec_f{i}()"))
        elif kind == "V":
            free.append(f"_rec_v{i}")
            values.append((i, f"_rec_v{i}"))
    if slots:
        body = [f"_rec_set(self, _rec_n{i}, {v})" for i, v in values]
    else:
        body = ["_rec_set(self, '__dict__', {"
                + ", ".join(f"_rec_n{i}: ({v})" for i, v in values) + "})"]
    if post_init:
        body.append("self.__post_init__()")
    text = (f"def make({', '.join(free)}):\n"
            f" def __init__({', '.join(['self', *params])}):\n"
            + "".join(f"  {line}\n" for line in body or ["pass"])
            + " return __init__\n")
    namespace: dict = {}
    exec(text, {}, namespace)  # once per shape of parameter list, not per class
    make = _TEMPLATES[key] = namespace["make"]
    return make


def _init(cls, fields) -> object:
    kinds, args, defaults, names = [], [object.__setattr__, _FACTORY], [], []
    for f in fields:
        args.append(f.name)
        has_factory = f.default_factory is not _NO_DEFAULT
        if f.init:
            names.append(f.name)
            kinds.append("f" if has_factory else "p")
            if has_factory:
                args.append(f.default_factory)
                defaults.append(_FACTORY)
            elif f.default is not _NO_DEFAULT:
                defaults.append(f.default)
            elif defaults:
                raise TypeError(f"non-default argument {f.name!r} follows default argument")
        elif has_factory:
            kinds.append("F")
            args.append(f.default_factory)
        elif f.default is not _NO_DEFAULT:
            kinds.append("V")
            args.append(f.default)
        else:
            kinds.append("-")
    slots = "__slots__" in cls.__dict__
    init = _template(tuple(kinds), hasattr(cls, "__post_init__"), slots)(*args)
    init.__code__ = init.__code__.replace(co_varnames=("self", *names),
                                          co_qualname=f"{cls.__qualname__}.__init__")
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__defaults__ = tuple(defaults) or None
    init.__annotations__ = {**{f.name: f.type for f in fields if f.init}, "return": None}
    return init


def _methods(cls, fields):
    compared = [f.name for f in fields if f.compare]
    shown = [f.name for f in fields if f.repr]
    names = frozenset(f.name for f in fields)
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

    def __setattr__(self, name, value):
        if type(self) is cls or name in names:
            raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}")
        super(cls, self).__setattr__(name, value)

    def __delattr__(self, name):
        if type(self) is cls or name in names:
            raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r}")
        super(cls, self).__delattr__(name)

    out = {"__eq__": __eq__, "__hash__": __hash__, "__repr__": __repr__,
           "__setattr__": __setattr__, "__delattr__": __delattr__}
    if "__slots__" in cls.__dict__:  # pickling a frozen class with slots, as dataclass does
        every = [f.name for f in fields]

        def __getstate__(self):
            return [getattr(self, n) for n in every]

        def __setstate__(self, state):
            for n, v in zip(every, state, strict=True):
                object.__setattr__(self, n, v)

        out["__getstate__"] = __getstate__
        out["__setstate__"] = __setstate__
    return out


#: the parameters of ``dataclass(init=False, repr=False, eq=False)``, copied for each record
_PARAMS = dataclasses.dataclass(init=False, repr=False, eq=False)(
    type("_Params", (), {"__doc__": "-"})).__dataclass_params__
#: annotations that dataclass treats otherwise than as fields
_SPECIAL = ("ClassVar", "InitVar", "KW_ONLY")


def _fields_of(cls, slots: bool):
    """What ``dataclass(cls, init=False, repr=False, eq=False, slots=slots)`` does, for the
    plain classes records are (string annotations, no ClassVar, InitVar or KW_ONLY, defaults
    that dataclass accepts, no slotted bases): the fields and parameters set, defaults as class
    attributes, ``__match_args__``, and with slots the class remade with its fields as slots.
    Without dataclass's code for the general case (a regular expression per annotation, its
    checks): a third of a record's cost. None for any other class: dataclass makes it."""
    if type(cls) is not type or "__slots__" in cls.__dict__:
        return None
    own = cls.__dict__.get("__annotations__", {})  # noqa: RUF063 (as dataclass reads them)
    fields = {}
    for b in cls.__mro__[-1:0:-1]:
        base = getattr(b, "__dataclass_fields__", None)
        if base is not None:
            fields.update((f.name, f) for f in base.values())
    if slots and any("__slots__" in b.__dict__ for b in cls.__mro__[1:-1]):
        return None
    made = []
    for name, tp in own.items():
        if not isinstance(tp, str) or any(w in tp for w in _SPECIAL):
            return None
        default = cls.__dict__.get(name, _NO_DEFAULT)
        if isinstance(default, dataclasses.Field):
            f = default
        elif isinstance(default, types.MemberDescriptorType):
            return None  # a slot of the class itself
        else:
            f = dataclasses.field(default=default)
        if f.default is not _NO_DEFAULT and f.default.__class__.__hash__ is None:
            return None  # a mutable default: dataclass refuses it
        made.append((name, tp, f))
    if any(isinstance(v, dataclasses.Field) and k not in own for k, v in cls.__dict__.items()):
        return None  # a field() without an annotation: dataclass refuses it
    for name, tp, f in made:
        f.name, f.type, f._field_type = name, tp, dataclasses._FIELD
        if f.kw_only is _NO_DEFAULT:
            f.kw_only = False
        fields[name] = f
        if isinstance(cls.__dict__.get(name), dataclasses.Field):
            if f.default is _NO_DEFAULT:
                delattr(cls, name)
            else:
                setattr(cls, name, f.default)
    cls.__dataclass_fields__ = fields
    cls.__dataclass_params__ = copy.copy(_PARAMS)
    every = [f for f in fields.values() if f._field_type is dataclasses._FIELD]
    if "__match_args__" not in cls.__dict__:
        cls.__match_args__ = tuple(f.name for f in every if f.init and not f.kw_only)
    if not slots:
        return cls
    names = tuple(f.name for f in every)
    body = {k: v for k, v in cls.__dict__.items()
            if k not in names and k not in ("__dict__", "__weakref__")}
    body["__slots__"] = names
    qualname = cls.__qualname__
    cls = type(cls)(cls.__name__, cls.__bases__, body)
    cls.__qualname__ = qualname
    return cls


def record(cls=None, /, *, slots: bool = False):
    """``@record`` or ``@record(slots=True)``: the class as ``@dataclass(frozen=True)`` (with
    ``slots``) makes it, built without compiling code for it (see the module docstring)."""

    def wrap(cls):
        doc = cls.__dict__.get("__doc__")
        for name in ("__eq__", "__hash__", "__repr__", "__init__", "__setattr__"):
            if name in cls.__dict__:
                raise TypeError(f"record {cls.__name__} defines {name}: use a dataclass")
        # a record's base records say frozen (as a frozen dataclass's do), and dataclass
        # refuses a non-frozen class on a frozen base: they say not while this one is made
        bases = [b.__dict__["__dataclass_params__"] for b in cls.__mro__[1:]
                 if "__dataclass_params__" in b.__dict__]
        frozen = [p.frozen for p in bases]
        if not all(frozen):  # as dataclass(frozen=True) refuses it
            raise TypeError("cannot inherit frozen dataclass from a non-frozen one")
        for p in bases:
            p.frozen = False
        if not doc:  # else dataclass would write one from the signature of object's
            cls.__doc__ = "-"  # __init__ (through tokenize's regular expressions: ~3 ms)
        try:
            made = _fields_of(cls, slots)
            cls = made if made is not None else dataclasses.dataclass(
                cls, init=False, repr=False, eq=False, slots=slots)
        finally:
            for p, was in zip(bases, frozen, strict=True):
                p.frozen = was
        fields = dataclasses.fields(cls)
        params = cls.__dataclass_params__
        params.init = params.repr = params.eq = params.frozen = True
        cls.__init__ = _init(cls, fields)
        for name, fn in _methods(cls, fields).items():
            fn.__qualname__ = f"{cls.__qualname__}.{name}"
            setattr(cls, name, fn)
        if not doc:  # as dataclass writes it: the name and the signature
            import inspect

            cls.__doc__ = cls.__name__ + str(inspect.signature(cls)).replace(" -> None", "")
        return cls

    return wrap if cls is None else wrap(cls)
