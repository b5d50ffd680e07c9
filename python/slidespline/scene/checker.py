"""Typed accessors for scene files: every failure is a SceneError ``file: key.path: message``."""

from __future__ import annotations

import math
from typing import Any

from . import limits as L
from .limits import echo


class SceneError(ValueError):
    """A scene file (or scene object) is invalid; the message names the file and key path."""


# --------------------------------------------------------------------------------------------
# validation helpers


def _describe(v: Any) -> str:
    if isinstance(v, bool):
        return f"the boolean {str(v).lower()}"
    if isinstance(v, str):
        return f"the string {echo(v)}"
    if isinstance(v, (int, float)):
        return f"the number {echo(v)}"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return f"an array of length {len(v)}"
    return type(v).__name__


def _join(path: str, key: Any) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    key = L.clip(str(key))  # a key from the file is echoed: at most MAX_ECHO characters
    return f"{path}.{key}" if path else key


def _nesting(data: Any) -> int:
    """Deepest nesting of arrays and tables in a parsed document (iterative: no recursion)."""
    deepest, todo = 0, [(data, 0)]
    while todo:
        v, d = todo.pop()
        if isinstance(v, dict):
            v = list(v.values())
        elif not isinstance(v, list):
            continue
        deepest = max(deepest, d + 1)
        if d + 1 > L.MAX_NESTING:
            return d + 1
        todo.extend((x, d + 1) for x in v if isinstance(x, (list, dict)))
    return deepest


class _Checker:
    """Typed accessors that raise SceneError with ``file: key.path: message``."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, msg: str):
        where = f"{self.source}: {path}" if path else self.source
        raise SceneError(f"{where}: {msg}")

    def table(self, v, path, allowed, required=()):
        if not isinstance(v, dict):
            self.fail(path, f"expected a table, got {_describe(v)}")
        for k in v:
            if k not in allowed:
                self.fail(
                    _join(path, k),
                    "unknown key (expected one of: " + ", ".join(sorted(allowed)) + ")",
                )
        for k in required:
            if k not in v:
                self.fail(_join(path, k), f"missing required key ({allowed[k]})")
        return v

    def array_of_tables(self, v, path):
        if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
            self.fail(path, f"expected an array of tables ([[{path}]]), got {_describe(v)}")
        return v

    def number(self, v, path, *, gt=None, ge=None, le=None, lt=None, finite=True, limit=None):
        """A finite number with ``|v| <= limit`` (default MAX_NUMBER) and the given bounds."""
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(path, f"expected a number, got {_describe(v)}")
        limit = L.MAX_NUMBER if limit is None else limit
        if isinstance(v, int) and abs(v) > limit:  # before float(): 10**400 overflows
            self.fail(path, f"expected a number of magnitude at most {limit:g}, got {echo(v)}")
        v = float(v)
        if finite and not math.isfinite(v):
            self.fail(path, f"expected a finite number, got {v!r}")
        if abs(v) > limit:
            self.fail(path, f"expected a number of magnitude at most {limit:g}, got {v!r}")
        if gt is not None and not v > gt:
            self.fail(path, f"expected a number > {gt:g}, got {v!r}")
        if ge is not None and not v >= ge:
            self.fail(path, f"expected a number >= {ge:g}, got {v!r}")
        if le is not None and not v <= le:
            self.fail(path, f"expected a number <= {le:g}, got {v!r}")
        if lt is not None and not v < lt:
            self.fail(path, f"expected a number < {lt:g}, got {v!r}")
        return v

    def param(self, v, path):
        return self.number(v, path, ge=0.0, le=1.0)

    def integer(self, v, path, *, ge=None, le=None, what="an integer"):
        """An integer in ``[ge, le]``; ``what`` names the count in the upper-limit message
        (``at most 100000 control points, got 10000000``)."""
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(path, f"expected an integer, got {_describe(v)}")
        if ge is not None and v < ge:
            self.fail(path, f"expected an integer >= {ge}, got {echo(v)}")
        if le is not None and v > le:
            self.fail(path, f"at most {le} {what}, got {echo(v)}")
        return int(v)

    def boolean(self, v, path):
        if not isinstance(v, bool):
            self.fail(path, f"expected true or false, got {_describe(v)}")
        return v

    def string(self, v, path, choices=None, *, max_len=L.MAX_STRING):
        if not isinstance(v, str):
            what = "one of " + ", ".join(repr(c) for c in choices) if choices else "a string"
            self.fail(path, f"expected {what}, got {_describe(v)}")
        if choices is not None and v not in choices:
            self.fail(
                path, "expected one of " + ", ".join(repr(c) for c in choices) + f", got {echo(v)}"
            )
        if len(v) > max_len:
            self.fail(path, f"at most {max_len} characters, got {len(v)}")
        return v

    def name(self, v, path):
        s = self.string(v, path, max_len=L.MAX_NAME)
        if not s or s.strip() != s:
            self.fail(path, f"expected a non-empty name without surrounding spaces, got {echo(s)}")
        return s

    def vector(self, v, path, size=3, *, nonzero=False):
        if (
            not isinstance(v, list)
            or len(v) != size
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)
        ):
            self.fail(path, f"expected an array of {size} numbers, got {_describe(v)}")
        if any(isinstance(x, int) and abs(x) > L.MAX_COORDINATE for x in v):
            self.fail(path, f"expected coordinates of magnitude at most {L.MAX_COORDINATE:g} m")
        out = [float(x) for x in v]
        if not all(math.isfinite(x) for x in out):
            self.fail(path, f"expected finite numbers, got {echo(v)}")
        if any(abs(x) > L.MAX_COORDINATE for x in out):
            self.fail(
                path,
                f"expected coordinates of magnitude at most {L.MAX_COORDINATE:g} m, got {echo(v)}",
            )
        if nonzero and not any(out):
            self.fail(path, "expected a non-zero vector, got [0, 0, 0]")
        return out

    def points(self, v, path, *, min_count=1, max_count=L.MAX_ARRAY, what="points"):
        if not isinstance(v, list):
            self.fail(path, f"expected an array of [x, y, z] points, got {_describe(v)}")
        if len(v) < min_count:
            self.fail(path, f"expected at least {min_count} points, got {len(v)}")
        if len(v) > max_count:
            self.fail(path, f"at most {max_count} {what}, got {len(v)}")
        return [self.vector(p, _join(path, i)) for i, p in enumerate(v)]

    def numbers(self, v, path, *, min_count=0, max_count=L.MAX_ARRAY, what="numbers", **bounds):
        if not isinstance(v, list):
            self.fail(path, f"expected an array of numbers, got {_describe(v)}")
        if len(v) < min_count:
            self.fail(path, f"expected at least {min_count} numbers, got {len(v)}")
        if len(v) > max_count:
            self.fail(path, f"at most {max_count} {what}, got {len(v)}")
        return [self.number(x, _join(path, i), **bounds) for i, x in enumerate(v)]


def _tables(v, path: str, ck: _Checker, most: int, what: str) -> list:
    """An array of tables of at most ``most`` entries (counted before any is checked)."""
    if isinstance(v, list) and len(v) > most:
        ck.fail(path, f"at most {most} {what}, got {len(v)}")
    return ck.array_of_tables(v, path)
