"""OpenSCAD parameter sets (contract 7.4): ``-p FILE.json -P SET``.

The file is OpenSCAD's own format::

    {"fileFormatVersion": "1",
     "parameterSets": {"large": {"r": "30", "h": 75}, "small": {"r": "12"}}}

Values are numbers or strings holding a number (OpenSCAD writes every value as a string). A set
gives overrides like ``-D``, applied before the ``-D`` flags; every value remembers where it came
from (``-P large (sets.json) r=30``) so that a diagnostic about it names it. Unlike OpenSCAD,
an unknown set or a name that is not a param is an error (the names are checked by
`revsub.lang.compile`, which knows the params).

The file is the user's own argument (not the model's), read wherever it is, but its size is
bounded before it is read.
"""

from __future__ import annotations

import json
import math
import os
import re

from .records import record
from .source import RsubError, Source, Span, printable, suggest

#: parameter-set files larger than this are refused before they are read: OpenSCAD's sets of
#: a model are a few kilobytes; this holds tens of thousands
MAX_SET_FILE_BYTES = 8 * 1024 * 1024
_FORMAT_VERSION = "1"
#: a value: the ``-D`` number syntax (the language's numbers with an optional sign)
_NUMBER = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")


@record
class ParameterSets:
    """The sets of one file, in file order: set name → {param name → value as written}. Only
    the sets a run picks have their values checked (a broken set elsewhere in the file is not
    this run's problem)."""

    path: str
    sets: dict[str, dict[str, object]]

    def names(self) -> list[str]:
        return list(self.sets)

    def pick(self, name: str) -> tuple[dict[str, float], dict[str, str]]:
        """The values of set ``name`` and how each is named in messages (``-P large
        (sets.json) r=30``). Raises RsubError (at the file) for an unknown set or a value that
        is not a number."""
        if name not in self.sets:
            known = ", ".join(f"'{printable(k)}'" for k in self.sets) or "none"
            raise _error(self.path, None, None, f"-P {name}: no parameter set '{name}' in this "
                         f"file{suggest(name, self.sets)} (its sets: {known})")
        values, origins = {}, {}
        for key, raw in self.sets[name].items():
            values[key], text = _number(raw, self.path, name, key)
            origins[key] = f"-P {name} ({self.path}) {key}={text}"
        return values, origins


def _error(path: str, text: str | None, where: tuple[int, int] | None, message: str):
    src = Source(path, text or "", path)
    span = None
    if where is not None:
        line, col = where
        span = Span(line, col, line, col + 1)
    return RsubError.at(src, span, message)


def _number(value, path: str, set_name: str, key: str) -> tuple[float, str]:
    """A set's value: a JSON number, or a string holding one (OpenSCAD's way)."""
    where = f"set '{set_name}', '{key}'"
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        kind = {bool: "a boolean", list: "a list", dict: "an object", type(None): "null"}.get(
            type(value), type(value).__name__)
        raise _error(path, None, None, f"{where}: the value is {kind}; a revsub param is a "
                     "number (a JSON number or a string holding one)")
    text = value.strip() if isinstance(value, str) else repr(value)
    if isinstance(value, str) and not _NUMBER.fullmatch(text):
        raise _error(path, None, None, f"{where}: the value \"{value}\" is not a number")
    v = float(value)
    if not math.isfinite(v):
        raise _error(path, None, None, f"{where}: the value must be a finite number")
    if isinstance(value, int):
        text = str(value)
    return v, text


def _unique(pairs):
    """object_pairs_hook: a JSON object whose keys are unique (a repeated set or name is an
    error, not the last one silently winning)."""
    out = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(k)
        out[k] = v
    return out


def read_parameter_sets(path: str) -> ParameterSets:
    """Read and check an OpenSCAD parameter-set file. Raises RsubError: ``FILE:LINE:COL`` for
    JSON that does not parse, ``FILE`` and the key for a structure that is not the format."""
    try:
        size = os.stat(path).st_size
        if size > MAX_SET_FILE_BYTES:
            raise _error(path, None, None, f"the parameter-set file is {size:,} bytes, over the "
                         f"limit of {MAX_SET_FILE_BYTES:,} bytes")
        with open(path, "rb") as fh:
            data = fh.read(MAX_SET_FILE_BYTES + 1)
    except OSError as exc:
        raise _error(path, None, None, f"cannot read the parameter-set file: "
                     f"{exc.strerror or exc}") from None
    if len(data) > MAX_SET_FILE_BYTES:
        raise _error(path, None, None, "the parameter-set file is over the limit of "
                     f"{MAX_SET_FILE_BYTES:,} bytes")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _error(path, None, None, f"the parameter-set file is not UTF-8 text (byte "
                     f"{exc.start})") from None
    source_text = text.replace("\r\n", "\n")
    try:
        root = json.loads(source_text, object_pairs_hook=_unique)
    except json.JSONDecodeError as exc:
        raise _error(path, source_text, (exc.lineno, exc.colno),
                     f"not valid JSON: {exc.msg}") from None
    except ValueError as exc:  # a repeated key
        raise _error(path, None, None, f"the key '{exc}' is given twice in one object") from None
    except RecursionError:
        raise _error(path, None, None, "not valid JSON: nested too deeply") from None
    if not isinstance(root, dict):
        raise _error(path, None, None, "a parameter-set file is a JSON object "
                     '{"fileFormatVersion": "1", "parameterSets": {...}}')
    version = root.get("fileFormatVersion", _FORMAT_VERSION)
    if str(version) != _FORMAT_VERSION or isinstance(version, bool):
        raise _error(path, None, None, f"'fileFormatVersion' is {json.dumps(version)}: revsub "
                     f"reads OpenSCAD's format version \"{_FORMAT_VERSION}\"")
    if "parameterSets" not in root:
        raise _error(path, None, None, "the key 'parameterSets' is missing (OpenSCAD's format: "
                     '{"fileFormatVersion": "1", "parameterSets": {"SET": {"NAME": "VALUE"}}})')
    sets_in = root["parameterSets"]
    if not isinstance(sets_in, dict):
        raise _error(path, None, None, "'parameterSets' must be an object of named sets")
    for name, values in sets_in.items():
        if not isinstance(values, dict):
            raise _error(path, None, None, f"'parameterSets' / '{name}' must be an object of "
                         "param names and values")
    return ParameterSets(path, dict(sets_in))


__all__ = ["MAX_SET_FILE_BYTES", "ParameterSets", "read_parameter_sets"]
