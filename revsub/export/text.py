"""Lossless, fast text for the OBJ and 3MF writers: every coordinate in its shortest round-trip
decimal form, so that ``float(text)`` gives back the same float64, bit for bit.

orjson formats the numbers (a numpy array at a time, shortest round-trip for floats, as
Python's ``repr``, and plain integers). OBJ lines are orjson's ``[[a,b,c],[d,e,f]]`` with two
``bytes.replace``; for 3MF, whose three separators in a row differ, each chunk of rows is
serialised flat (``[a,b,c,d,...]``), split at its commas and laid into the line template with
one bytes ``%``: all of it runs in C, no Python code per number. Numbers look like
``-0.0``, ``39.999879521491124``, ``1e-7``, ``1.7976931348623157e+308``: all of them match
3MF's ST_Number pattern (``[+-]?(\\d+(\\.\\d+)?|\\.\\d+)([eE][+-]?\\d+)?``, 3MF core spec
appendix B) and read with every OBJ parser that reads C ``strtod`` numbers.

Memory stays bounded: the functions yield chunks of ``rows`` rows (a few MB each). Non-finite
coordinates are refused (ValueError, before anything is yielded), since orjson would write
them as ``null``. Shapes and dtypes are checked when the function is called, too.

Interrupts. orjson's module initialisation imports datetime, uuid, dataclasses and json, and
crashes the process (SIGSEGV) when one of those imports raises — as a KeyboardInterrupt does
when Ctrl-C, or a SIGTERM that revsub's command line turns into one, lands while they run
(their Python code is where a signal handler gets its turn). The first serialisation of a
numpy array looks up numpy's types the same way. So `_orjson` loads orjson and makes that first
call with the Python signal handlers swapped for ones that only note the signal, and then
hands every noted signal to its own handler: the interrupt arrives a moment later, at a point
where it unwinds cleanly (tests/test_text_formats.py reproduces the crash without this).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np

#: rows per chunk; 2^14 rows keep orjson's output and the split pieces in the cache (measured
#: fastest of 2^12..2^18 on the 5M-triangle torus)
CHUNK_ROWS = 1 << 14

_VERTEX_3MF = b'<vertex x="%b" y="%b" z="%b"/>\n'
_TRIANGLE_3MF = b'<triangle v1="%b" v2="%b" v3="%b"/>\n'


_ORJSON = None


def _orjson():
    """The orjson module, loaded (and its numpy support warmed up) once, with signals held back
    while that runs (see the module's docstring)."""
    global _ORJSON
    if _ORJSON is not None:
        return _ORJSON
    import signal
    import threading

    held: list[tuple[int, object]] = []
    swapped = {}
    try:
        if threading.current_thread() is threading.main_thread():  # handlers run there only
            for sig in signal.valid_signals():
                try:
                    handler = signal.getsignal(sig)
                    if callable(handler):
                        signal.signal(sig, lambda signum, frame: held.append((signum, frame)))
                        swapped[sig] = handler
                except (OSError, ValueError, RuntimeError):
                    continue
        import orjson

        orjson.dumps(np.zeros((1, 3)), option=orjson.OPT_SERIALIZE_NUMPY)
        orjson.dumps(np.zeros((1, 3), np.int64), option=orjson.OPT_SERIALIZE_NUMPY)
        _ORJSON = orjson
    finally:
        for sig, handler in swapped.items():
            signal.signal(sig, handler)
        for signum, frame in held:  # now, where raising is safe
            swapped[signum](signum, frame)
    return _ORJSON


def _vertices(vertices) -> np.ndarray:
    v = np.asarray(vertices)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (N, 3), not {v.shape}")
    if v.dtype.kind != "f" or v.dtype.itemsize > 8:
        raise TypeError(f"vertices must be float64 (or a float type it holds exactly), "
                        f"not {v.dtype}")
    finite = np.isfinite(v).all(axis=1)
    if not finite.all():
        bad = int(np.flatnonzero(~finite)[0])
        raise ValueError(f"vertex {bad} is not finite: {v[bad].tolist()}")
    return v


def _triangles(triangles) -> np.ndarray:
    t = np.asarray(triangles)
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"triangles must have shape (F, 3), not {t.shape}")
    if t.dtype.kind not in "iu" or (t.dtype.kind == "u" and t.dtype.itemsize == 8):
        raise TypeError(f"triangles must be int64 (or an integer type it holds), not {t.dtype}")
    return t


def _check_rows(rows: int) -> None:
    if rows < 1:
        raise ValueError(f"rows must be >= 1, not {rows}")


def _rows(template: bytes, array: np.ndarray, dtype, rows: int, offset: int = 0
          ) -> Iterator[bytes]:
    """``template % row`` for every row of ``array`` (n, 3), ``rows`` rows at a time, the
    numbers formatted by orjson (floats shortest round-trip, integers plain)."""
    orjson = _orjson()

    for s in range(0, array.shape[0], rows):
        block = np.ascontiguousarray(array[s : s + rows], dtype=dtype)
        if offset:
            block = block + offset
        numbers = orjson.dumps(block.reshape(-1), option=orjson.OPT_SERIALIZE_NUMPY)
        yield (template * block.shape[0]) % tuple(numbers[1:-1].split(b","))


def _obj_lines(key: bytes, array: np.ndarray, dtype, rows: int, offset: int = 0
               ) -> Iterator[bytes]:
    """``KEY a b c\\n`` for every row of ``array`` (n, 3), ``rows`` rows at a time: orjson's
    ``[[a,b,c],[d,e,f]]`` with ``],[`` made a line break and ``,`` a space (faster here than
    the split and ``%`` of `_rows`, as the separators need no telling apart)."""
    orjson = _orjson()

    start, newline = key + b" ", b"\n" + key + b" "
    for s in range(0, array.shape[0], rows):
        block = np.ascontiguousarray(array[s : s + rows], dtype=dtype)
        if offset:
            block = block + offset
        numbers = orjson.dumps(block, option=orjson.OPT_SERIALIZE_NUMPY)
        yield start + numbers[2:-2].replace(b"],[", newline).replace(b",", b" ") + b"\n"


def obj_text_chunks(vertices, triangles, name: str, *, rows: int = CHUNK_ROWS
                    ) -> Iterator[bytes]:
    """The whole Wavefront OBJ file, in chunks: ``# revsub NAME\\no NAME\\n``, one
    ``v x y z\\n`` line per vertex (shortest round-trip decimals, lossless), then one
    ``f a b c\\n`` line per triangle (1-based indices).

    vertices: (N, 3) float64 (any float dtype float64 holds exactly), finite, else ValueError;
    triangles: (F, 3) int64 (any integer dtype int64 holds), 0-based. Yields bytes of at most
    ``rows`` lines each (the header alone first).
    """
    v, t = _vertices(vertices), _triangles(triangles)
    _check_rows(rows)
    return itertools.chain(
        (f"# revsub {name}\no {name}\n".encode(),),
        _obj_lines(b"v", v, np.float64, rows),
        _obj_lines(b"f", t, np.int64, rows, offset=1),
    )


def threemf_vertex_chunks(vertices, *, rows: int = CHUNK_ROWS) -> Iterator[bytes]:
    """The 3MF ``<vertex x=".." y=".." z=".."/>\\n`` lines of ``vertices``, in chunks.

    vertices: (N, 3) float64 (any float dtype float64 holds exactly), finite, else ValueError.
    Coordinates in shortest round-trip decimals (lossless, 3MF ST_Number syntax). Yields bytes of
    at most ``rows`` lines each; nothing for N = 0.
    """
    _check_rows(rows)
    return _rows(_VERTEX_3MF, _vertices(vertices), np.float64, rows)


def threemf_triangle_chunks(triangles, *, rows: int = CHUNK_ROWS) -> Iterator[bytes]:
    """The 3MF ``<triangle v1=".." v2=".." v3=".."/>\\n`` lines of ``triangles``, in chunks.

    triangles: (F, 3) int64 (any integer dtype int64 holds), 0-based vertex indices as 3MF
    wants them. Yields bytes of at most ``rows`` lines each; nothing for F = 0.
    """
    _check_rows(rows)
    return _rows(_TRIANGLE_3MF, _triangles(triangles), np.int64, rows)
