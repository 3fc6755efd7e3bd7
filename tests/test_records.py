"""`revsub.lang.records.record` against ``dataclasses.dataclass(frozen=True)``: the same class,
behaviour by behaviour, made without generated code."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import pickle
import subprocess
import sys
import typing

import pytest

from revsub.lang import ast, compile, records, source
from revsub.lang.records import FrozenInstanceError, record


def _pair(slots: bool):
    """The same class made by dataclass and by record."""

    def body(field):
        class Point:
            """A point."""

            x: float
            label: str
            tags: list = field(default_factory=list)
            weight: float = 1.0
            note: str = field(default="n", compare=False, repr=False)
            cache: int = field(default=0, init=False)

        return Point

    return (dataclasses.dataclass(frozen=True, slots=slots)(body(dataclasses.field)),
            record(slots=slots)(body(records.field)))


@pytest.mark.parametrize("slots", [False, True])
def test_record_behaves_as_a_frozen_dataclass(slots):
    real, rec = _pair(slots)
    assert records.is_record(rec) and not records.is_record(real)
    assert [f.name for f in dataclasses.fields(real)] == [f.name for f in records.fields(rec)] \
        == ["x", "label", "tags", "weight", "note", "cache"]
    for a, b in zip(dataclasses.fields(real), records.fields(rec), strict=True):
        assert (a.type, a.init, a.compare, a.repr) == (b.type, b.init, b.compare, b.repr)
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
        assert records.replace(b, label="z").label == "z"
        assert records.replace(b, weight=9.0) == rec(*args, **{**kw, "weight": 9.0})
        with pytest.raises(ValueError, match="init=False"):
            records.replace(b, cache=1)
        assert copy.deepcopy(b) == b and copy.copy(b) == b
        for obj, error in ((a, dataclasses.FrozenInstanceError), (b, FrozenInstanceError)):
            with pytest.raises(error):
                obj.x = 3.0
            with pytest.raises(error):
                del obj.x
            with pytest.raises(AttributeError):  # both are AttributeErrors
                obj.x = 3.0
    # note is not compared; the default factory gives a new list each time
    assert rec(1.0, "a", note="p") == rec(1.0, "a", note="q")
    assert rec(1.0, "a").tags is not rec(1.0, "a").tags
    assert hash(rec(1.0, "a", (1,))) == hash(rec(1.0, "a", (1,), note="other"))
    assert hash(rec(1.0, "a", (1,))) != hash(rec(2.0, "a", (1,)))
    assert ("__dict__" in dir(rec(1.0, "a"))) == (not slots)


@pytest.mark.parametrize("slots", [False, True])
def test_bad_calls_fail_as_a_dataclass_s_do(slots):
    real, rec = _pair(slots)
    bad = [((), {}), ((1.0,), {}), ((1.0, "a"), {"cache": 2}), ((1.0, "a"), {"x": 2.0}),
           ((1.0, "a", [], 1.0, "n", 0), {}), ((1.0, "a"), {"other": 1})]
    for args, kw in bad:
        with pytest.raises(TypeError) as want:
            real(*args, **kw)
        with pytest.raises(TypeError) as got:
            rec(*args, **kw)
        # the same message but for the generated function's qualified name
        assert str(got.value).split(": ")[-1] == str(want.value).split(": ")[-1]


def test_post_init_runs_after_every_field_is_set():
    calls = []

    @record
    class A:
        n: int
        m: int = 2
        later: int = records.field(default=5, init=False)

        def __post_init__(self):
            calls.append((self.n, self.m, self.later))

    A(3)
    A(3, m=4)
    records.replace(A(1), n=7)
    assert calls == [(3, 2, 5), (3, 4, 5), (1, 2, 5), (7, 2, 5)]


def test_a_record_on_a_record_is_the_frozen_dataclass_on_a_frozen_one():
    def pair(make):
        @make
        class Base:
            n: int
            label: str = "b"

            def twice(self):
                return 2 * self.n

        @make
        class Sub(Base):
            extra: float = 0.5

            def twice(self):  # zero-argument super() keeps its class
                return super().twice() + 1

        return Base, Sub

    (rbase, rsub), (dbase, dsub) = pair(record), pair(dataclasses.dataclass(frozen=True))
    assert [f.name for f in records.fields(rsub)] == [f.name for f in dataclasses.fields(dsub)]
    for base, sub, error in ((rbase, rsub, FrozenInstanceError),
                             (dbase, dsub, dataclasses.FrozenInstanceError)):
        s = sub(3, extra=2.0)
        assert (s.n, s.label, s.extra, s.twice()) == (3, "b", 2.0, 7)
        assert s == sub(3, "b", 2.0) and s != base(3, "b") and hash(s) == hash(sub(3, "b", 2.0))
        for name in ("n", "extra", "other"):
            with pytest.raises(error):
                setattr(s, name, 1)
    assert records.replace(rsub(3), label="c").label == "c"
    assert repr(rsub(3)) == repr(dsub(3)).replace(dsub.__qualname__, rsub.__qualname__)
    assert str(inspect.signature(rsub)) == str(inspect.signature(dsub))

    @dataclasses.dataclass
    class Loose:
        n: int

    with pytest.raises(TypeError, match="non-frozen"):
        record(type("Tight", (Loose,), {}))


def test_class_variables_mutable_defaults_and_plain_annotations():
    @record
    class WithClassVar:
        n: int
        shared: typing.ClassVar[int] = 3

    assert [f.name for f in records.fields(WithClassVar)] == ["n"]
    assert WithClassVar(1).shared == 3 and WithClassVar.__match_args__ == ("n",)
    with pytest.raises(ValueError, match="mutable default"):
        @record
        class Mutable:
            items: list = []  # noqa: RUF012
    plain = record(type("Plain", (), {"__annotations__": {"x": int}, "x": 2}))
    assert plain().x == 2 and records.fields(plain)[0].type is int
    with pytest.raises(TypeError, match="follows default"):
        record(type("Order", (), {"__annotations__": {"a": int, "b": int}, "a": 1}))


def test_records_refuse_what_they_would_override_and_foreign_fields():
    with pytest.raises(TypeError):
        @record
        class A:
            n: int

            def __eq__(self, other):
                return True
    with pytest.raises(TypeError, match=r"records\.field"):
        @record
        class B:
            n: list = dataclasses.field(default_factory=list)
    with pytest.raises(TypeError, match="not a record"):
        records.fields(object())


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
    found = 0
    for mod in (ast, compile, source):
        for name, cls in vars(mod).items():
            if isinstance(cls, type) and cls.__module__ == mod.__name__:
                assert not dataclasses.is_dataclass(cls), name  # all of them records
                found += records.is_record(cls)
    assert found > 40


def test_no_value_class_of_the_pipeline_is_a_dataclass():
    """Records, not dataclasses, outside the kernel (which imports nothing of revsub and keeps
    two): dataclass compiles generated source for each class at import, and that was most of
    ``import revsub.build``'s time."""
    code = ("import sys, dataclasses, revsub.build, revsub.cli, revsub.export.mesh\n"
            "for name, mod in list(sys.modules.items()):\n"
            "    if name.startswith('revsub.') and not name.startswith('revsub.kernel'):\n"
            "        for k, v in vars(mod).items():\n"
            "            if isinstance(v, type) and v.__module__ == name and \\\n"
            "                    dataclasses.is_dataclass(v):\n"
            "                print(name, k)\n"
            "print(sum(name.startswith('revsub.') for name in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    lines = out.stdout.split("\n")
    assert int(lines[-2]) > 20 and lines[:-2] == [], out
