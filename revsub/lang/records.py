"""`record`: revsub's frozen value classes, made without generating or compiling code.

A record is what ``dataclasses.dataclass(frozen=True)`` makes of a class: fields from its
annotations (after its bases' fields), an ``__init__`` taking them in order with their
defaults and default factories, ``__post_init__``, ``init=False`` and ``compare=False``
fields (`field`), equality and hashing over the compared fields, a repr of the shown ones,
immutability (`FrozenInstanceError`), `replace`, pickling and copying, and ``slots``.

Why not dataclass itself: Python 3.11's dataclass writes the source of six methods per class
and compiles each at import. revsub has some seventy value classes, and that was 33 of the
47 ms of ``import revsub.build`` after numpy: the largest cost of a whole ``revsub build``
after numpy itself (issue 19). Here every class shares one ``__init__`` per class built as a
closure over its fields, and three shared methods; making a class takes microseconds.
``tests/test_records.py`` holds records to real frozen dataclasses, behaviour by behaviour.
"""

from __future__ import annotations

from operator import attrgetter
from reprlib import recursive_repr

__all__ = ["MISSING", "Field", "FrozenInstanceError", "field", "fields", "is_record", "record",
           "replace"]


class _Missing:
    __slots__ = ()

    def __repr__(self) -> str:
        return "MISSING"

    def __reduce__(self):
        return "MISSING"


#: no default (as ``dataclasses.MISSING``)
MISSING = _Missing()


class FrozenInstanceError(AttributeError):
    """An assignment to, or deletion of, a field of a record."""


class Field:
    """One field of a record: its name and annotation (strings under ``from __future__ import
    annotations``), default or default factory, and whether ``__init__`` takes it, equality
    and hashing compare it, and the repr shows it."""

    __slots__ = ("compare", "default", "default_factory", "init", "name", "repr", "type")

    def __init__(self, default=MISSING, default_factory=MISSING, init=True, compare=True,
                 repr=True):
        if default is not MISSING and default_factory is not MISSING:
            raise ValueError("a field cannot have both a default and a default factory")
        self.name, self.type = None, None
        self.default, self.default_factory = default, default_factory
        self.init, self.compare, self.repr = init, compare, repr

    def __repr__(self) -> str:
        return (f"Field(name={self.name!r}, type={self.type!r}, default={self.default!r}, "
                f"default_factory={self.default_factory!r}, init={self.init}, "
                f"compare={self.compare}, repr={self.repr})")


def field(*, default=MISSING, default_factory=MISSING, init: bool = True, compare: bool = True,
          repr: bool = True) -> Field:
    """A field with options, as ``dataclasses.field``: ``x: list = field(default_factory=list)``."""
    return Field(default, default_factory, init, compare, repr)


def fields(obj) -> tuple[Field, ...]:
    """The fields of a record class or instance, in order (TypeError for anything else)."""
    try:
        return (obj if isinstance(obj, type) else type(obj)).__record_fields__
    except AttributeError:
        raise TypeError(f"{obj!r} is not a record") from None


def is_record(obj) -> bool:
    """Whether ``obj`` is a record class or instance."""
    return hasattr(obj if isinstance(obj, type) else type(obj), "__record_fields__")


def replace(obj, /, **changes):
    """A copy of the record ``obj`` with ``changes`` (as ``dataclasses.replace``; its
    ``__post_init__`` runs again)."""
    for f in fields(obj):
        if not f.init:
            if f.name in changes:
                raise ValueError(f"field {f.name} is declared with init=False, it cannot be "
                                 "specified with replace()")
        elif f.name not in changes:
            changes[f.name] = getattr(obj, f.name)
    return type(obj)(**changes)


def _is_classvar(annotation) -> bool:
    if isinstance(annotation, str):
        return annotation.startswith(("ClassVar", "typing.ClassVar"))
    import typing

    return getattr(annotation, "__origin__", annotation) is typing.ClassVar


def _collect(cls) -> list[Field]:
    """The fields of ``cls``: its bases' (the last definition of a name wins, in the place of
    the first), then its own annotations, as dataclass orders them."""
    found: dict[str, Field] = {}
    for base in reversed(cls.__mro__[1:]):
        if "__record_fields__" in base.__dict__:
            for f in base.__record_fields__:
                found[f.name] = f
        elif "__dataclass_fields__" in base.__dict__:
            raise TypeError("cannot inherit frozen dataclass from a non-frozen one")
    # the class's own annotations, as dataclass reads them (inspect is not imported for it)
    for name, annotation in cls.__dict__.get("__annotations__", {}).items():  # noqa: RUF063
        if _is_classvar(annotation):
            continue
        value = cls.__dict__.get(name, MISSING)
        if isinstance(value, Field):
            f = value
        elif type(value).__module__ == "dataclasses" and type(value).__name__ == "Field":
            raise TypeError(f"{cls.__name__}.{name}: use revsub.lang.records.field, not "
                            "dataclasses.field")
        else:
            f = Field(default=value)
        if type(f.default) in (list, dict, set):
            raise ValueError(f"mutable default {type(f.default)} for field {name} is not "
                             "allowed: use default_factory")
        f.name, f.type = name, annotation
        found[name] = f
    return list(found.values())


def _make_init(qualname: str, all_fields: list[Field], post: bool):
    """The ``__init__`` of a record: a closure over its fields (no generated source)."""
    taken = [f for f in all_fields if f.init]
    names = tuple(f.name for f in taken)
    n = len(names)
    seen_default = False
    for f in taken:
        has = f.default is not MISSING or f.default_factory is not MISSING
        if seen_default and not has:
            raise TypeError(f"non-default argument {f.name!r} follows default argument")
        seen_default = seen_default or has
    # per taken field: its default, or a factory to call, or MISSING (required)
    fill = tuple(f.default if f.default_factory is MISSING else f.default_factory
                 for f in taken)
    call = tuple(f.default_factory is not MISSING for f in taken)
    rest = tuple((f.name, f.default if f.default_factory is MISSING else f.default_factory,
                  f.default_factory is not MISSING) for f in all_fields
                 if not f.init and (f.default is not MISSING or f.default_factory is not MISSING))
    index = frozenset(names)
    required = sum(f is MISSING for f in fill)
    takes = f"{n + 1}" if required == n else f"from {required + 1} to {n + 1}"
    set_ = object.__setattr__

    def __init__(self, *args, **kw):
        given = len(args)
        if given > n:
            raise TypeError(f"{qualname}.__init__() takes {takes} positional arguments but "
                            f"{given + 1} were given")
        for name, value in zip(names, args, strict=False):
            set_(self, name, value)
        if given < n or kw:
            missing = []
            for i in range(given, n):
                name = names[i]
                if name in kw:
                    set_(self, name, kw.pop(name))
                elif fill[i] is MISSING:
                    missing.append(name)
                else:
                    set_(self, name, fill[i]() if call[i] else fill[i])
            if missing:
                raise TypeError(f"{qualname}.__init__() {_missing(missing)}")
            for name in kw:
                raise TypeError(f"{qualname}.__init__() got multiple values for argument "
                                f"'{name}'" if name in index else
                                f"{qualname}.__init__() got an unexpected keyword argument "
                                f"'{name}'")
        for name, value, factory in rest:
            set_(self, name, value() if factory else value)
        if post:
            self.__post_init__()

    __init__.__qualname__ = f"{qualname}.__init__"
    return __init__


def _missing(names: list[str]) -> str:
    """Python's own words for missing arguments."""
    quoted = [f"'{n}'" for n in names]
    if len(quoted) == 1:
        return f"missing 1 required positional argument: {quoted[0]}"
    listed = (" and ".join(quoted) if len(quoted) == 2
              else ", ".join(quoted[:-1]) + ", and " + quoted[-1])
    return f"missing {len(quoted)} required positional arguments: {listed}"


def _frozen_setattr(self, name, value):
    raise FrozenInstanceError(f"cannot assign to field '{name}'")


def _frozen_delattr(self, name):
    raise FrozenInstanceError(f"cannot delete field '{name}'")


def _methods(all_fields: list[Field]) -> dict:
    """``__eq__``, ``__hash__`` and ``__repr__`` as ``dataclass(frozen=True)`` writes them."""
    compared = [f.name for f in all_fields if f.compare]
    shown = [f.name for f in all_fields if f.repr]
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


class _Signature:
    """``inspect.signature`` of a record class, made when asked for (inspect is not imported
    for it at start-up)."""

    def __get__(self, obj, cls):
        import inspect

        if obj is not None:
            raise AttributeError("__signature__")
        kind = inspect.Parameter.POSITIONAL_OR_KEYWORD
        params = []
        for f in cls.__record_fields__:
            if f.init:
                default = (f.default if f.default_factory is MISSING else _FACTORY)
                params.append(inspect.Parameter(
                    f.name, kind, annotation=f.type,
                    default=inspect.Parameter.empty if default is MISSING else default))
        return inspect.Signature(params, return_annotation=None)  # as __init__'s


class _Factory:
    def __repr__(self) -> str:
        return "<factory>"


_FACTORY = _Factory()


def _getstate(self):
    return [getattr(self, f.name) for f in self.__record_fields__]


def _setstate(self, state):
    for f, value in zip(self.__record_fields__, state, strict=True):
        object.__setattr__(self, f.name, value)


def record(cls=None, /, *, slots: bool = False):
    """``@record`` or ``@record(slots=True)``: the class as a frozen value class (see the
    module docstring)."""

    def wrap(cls):
        for name in ("__eq__", "__hash__", "__repr__", "__init__", "__setattr__",
                     "__delattr__"):
            if name in cls.__dict__:
                raise TypeError(f"record {cls.__name__} defines {name}")
        all_fields = _collect(cls)
        own = cls.__dict__.get("__annotations__", {})  # noqa: RUF063
        methods = _methods(all_fields)
        for fn in methods.values():
            fn.__qualname__ = f"{cls.__qualname__}.{fn.__name__}"
        methods.update(__record_fields__=tuple(all_fields),
                       __init__=_make_init(cls.__qualname__, all_fields,
                                           hasattr(cls, "__post_init__")),
                       __setattr__=_frozen_setattr, __delattr__=_frozen_delattr,
                       __match_args__=tuple(f.name for f in all_fields if f.init),
                       __signature__=_Signature())
        if not slots:  # in place (methods' zero-argument super() keeps its class)
            for f in all_fields:
                if f.name in own and isinstance(cls.__dict__.get(f.name), Field):
                    if f.default is MISSING:
                        delattr(cls, f.name)
                    else:
                        setattr(cls, f.name, f.default)
            for name, value in methods.items():
                setattr(cls, name, value)
            return cls
        # slots: a new class, as dataclass makes one (slots cannot be added to a class)
        ns = {k: v for k, v in cls.__dict__.items()
              if k not in ("__dict__", "__weakref__") and k not in own}
        inherited = {s for b in cls.__mro__[1:] for s in b.__dict__.get("__slots__", ())}
        ns["__slots__"] = tuple(f.name for f in all_fields if f.name not in inherited)
        ns.update(methods, __getstate__=_getstate, __setstate__=_setstate)
        new = type(cls)(cls.__name__, cls.__bases__, ns)
        new.__qualname__ = cls.__qualname__
        return new

    return wrap if cls is None else wrap(cls)

