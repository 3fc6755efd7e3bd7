"""`revsub.lang.records.record` against ``dataclasses.dataclass(frozen=True)``: the same class."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import pickle
import typing

import pytest

from revsub.lang import ast, compile, source
from revsub.lang.records import record


def _pair(slots: bool):
    """The same class made by dataclass and by record."""

    def body():
        class Point:
            """A point."""

            x: float
            label: str
            tags: list = dataclasses.field(default_factory=list)
            weight: float = 1.0
            note: str = dataclasses.field(default="n", compare=False, repr=False)
            cache: int = dataclasses.field(default=0, init=False)

        return Point

    return (dataclasses.dataclass(frozen=True, slots=slots)(body()),
            record(slots=slots)(body()))


@pytest.mark.parametrize("slots", [False, True])
def test_record_behaves_as_a_frozen_dataclass(slots):
    real, rec = _pair(slots)
    for cls in (real, rec):
        assert dataclasses.is_dataclass(cls)
        assert cls.__dataclass_params__.frozen and cls.__dataclass_params__.eq
        assert [f.name for f in dataclasses.fields(cls)] == ["x", "label", "tags", "weight",
                                                             "note", "cache"]
    assert str(inspect.signature(real)) == str(inspect.signature(rec))
    assert rec.__match_args__ == real.__match_args__
    cases = [((1.5, "a"), {}), ((2.0,), {"label": "b", "weight": 3.0}),
             ((), {"x": 1.0, "label": "c", "tags": [1], "note": "m"})]
    for args, kw in cases:
        a, b = real(*args, **kw), rec(*args, **kw)
        for f in dataclasses.fields(real):
            assert getattr(a, f.name) == getattr(b, f.name)
        assert repr(a).replace(real.__qualname__, "X") == repr(b).replace(rec.__qualname__, "X")
        assert b == rec(*args, **kw) and not (b != rec(*args, **kw))
        assert b.__eq__(a) is NotImplemented  # another class
        assert dataclasses.replace(b, label="z").label == "z"
        assert dataclasses.replace(b, weight=9.0) == rec(*args, **{**kw, "weight": 9.0})
        assert copy.deepcopy(b) == b and copy.copy(b) == b
        for obj in (a, b):
            with pytest.raises(dataclasses.FrozenInstanceError):
                obj.x = 3.0
            with pytest.raises(dataclasses.FrozenInstanceError):
                del obj.x
    # note is not compared; the default factory gives a new list each time
    assert rec(1.0, "a", note="p") == rec(1.0, "a", note="q")
    assert rec(1.0, "a").tags is not rec(1.0, "a").tags
    assert hash(rec(1.0, "a", (1,))) == hash(rec(1.0, "a", (1,), note="other"))
    assert hash(rec(1.0, "a", (1,))) != hash(rec(2.0, "a", (1,)))
    with pytest.raises(TypeError):
        rec()
    with pytest.raises(TypeError):
        rec(1.0, "a", cache=2)  # init=False
    assert ("__dict__" in dir(rec(1.0, "a"))) == (not slots)


def test_post_init_and_undocumented_classes():
    calls = []

    @record
    class A:
        n: int

        def __post_init__(self):
            calls.append(self.n)

    @dataclasses.dataclass(frozen=True)
    class B:
        n: int

    A(3)
    assert calls == [3]
    assert A.__doc__ == "A(n: 'int')" and B.__doc__ == "B(n: 'int')"


def test_a_record_on_a_record_is_the_frozen_dataclass_on_a_frozen_one():
    def pair(make):
        @make
        class Base:
            n: int
            label: str = "b"

        @make
        class Sub(Base):
            extra: float = 0.5

        return Base, Sub

    (rbase, rsub), (dbase, dsub) = pair(record), pair(dataclasses.dataclass(frozen=True))
    for base, sub in ((rbase, rsub), (dbase, dsub)):
        assert base.__dataclass_params__.frozen and sub.__dataclass_params__.frozen
        s = sub(3, extra=2.0)
        assert [f.name for f in dataclasses.fields(s)] == ["n", "label", "extra"]
        assert (s.n, s.label, s.extra) == (3, "b", 2.0)
        assert s == sub(3, "b", 2.0) and s != base(3, "b") and hash(s) == hash(sub(3, "b", 2.0))
        assert dataclasses.replace(s, label="c").label == "c"
        for name in ("n", "extra", "other"):
            with pytest.raises(dataclasses.FrozenInstanceError):
                setattr(s, name, 1)
    assert repr(rsub(3)) == repr(dsub(3)).replace(dsub.__qualname__, rsub.__qualname__)
    assert inspect.signature(rsub) == inspect.signature(dsub)

    @dataclasses.dataclass
    class Loose:
        n: int

    with pytest.raises(TypeError, match="non-frozen"):
        dataclasses.dataclass(frozen=True)(type("Tight", (Loose,), {}))
    with pytest.raises(TypeError, match="non-frozen"):
        record(type("Tight", (Loose,), {}))


def test_what_records_do_not_make_themselves_dataclass_makes():
    """A ClassVar, a mutable default, a non-string annotation: dataclass's own processing,
    with the same fields as a frozen dataclass."""

    def body():
        class WithClassVar:
            n: int
            shared: typing.ClassVar[int] = 3

        return WithClassVar

    real, rec = dataclasses.dataclass(frozen=True)(body()), record(body())
    assert [f.name for f in dataclasses.fields(rec)] == [f.name for f in dataclasses.fields(real)]
    assert rec(1).shared == real(1).shared == 3 and rec.__match_args__ == real.__match_args__
    with pytest.raises(ValueError, match="mutable default"):
        @record
        class Mutable:
            items: list = []  # noqa: RUF012
    plain = record(type("Plain", (), {"__annotations__": {"x": int}, "x": 2}))
    assert plain().x == 2 and dataclasses.fields(plain)[0].type is int


def test_records_refuse_what_they_would_override():
    with pytest.raises(TypeError):
        @record
        class A:
            n: int

            def __eq__(self, other):
                return True


def test_revsub_records_are_records():
    """Every record class of the language hashes, compares and reprs like a dataclass."""
    sp = source.Span(1, 2, 3, 4)
    assert sp == source.Span(1, 2, 3, 4) and hash(sp) == hash(source.Span(1, 2, 3, 4))
    assert repr(sp) == "Span(line=1, column=2, end_line=3, end_column=4)"
    n = ast.Number(1.0, "1", sp)
    assert repr(n) == f"Number(value=1.0, text='1', span={sp!r})"
    src = source.Source("m.rsub", "units mm\nparam r = 1\n")
    for obj in (sp, n, src, compile.ExportSpec("s", "s.stl", sp, sp)):
        back = pickle.loads(pickle.dumps(obj))
        assert back == obj and type(back) is type(obj)
    assert pickle.loads(pickle.dumps(src)).lines == src.lines
    for mod in (ast, compile, source):
        for name, cls in vars(mod).items():
            if isinstance(cls, type) and dataclasses.is_dataclass(cls) and \
                    cls.__module__ == mod.__name__:
                assert cls.__dataclass_params__.frozen, name
