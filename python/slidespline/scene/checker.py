"""Typed accessors for scene files: every failure is a SceneError ``file: key.path: message``."""

from __future__ import annotations

import math
from typing import Any


class SceneError(ValueError):
    """A scene file (or scene object) is invalid; the message names the file and key path."""


# --------------------------------------------------------------------------------------------
# validation helpers


def _describe(v: Any) -> str:
    if isinstance(v, bool):
        return f"the boolean {str(v).lower()}"
    if isinstance(v, str):
        return f"the string {v!r}"
    if isinstance(v, (int, float)):
        return f"the number {v!r}"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return f"an array of length {len(v)}"
    return type(v).__name__


def _join(path: str, key: Any) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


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

    def number(self, v, path, *, gt=None, ge=None, le=None, lt=None, finite=True):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(path, f"expected a number, got {_describe(v)}")
        v = float(v)
        if finite and not math.isfinite(v):
            self.fail(path, f"expected a finite number, got {v!r}")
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

    def integer(self, v, path, *, ge=None):
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(path, f"expected an integer, got {_describe(v)}")
        if ge is not None and v < ge:
            self.fail(path, f"expected an integer >= {ge}, got {v}")
        return int(v)

    def boolean(self, v, path):
        if not isinstance(v, bool):
            self.fail(path, f"expected true or false, got {_describe(v)}")
        return v

    def string(self, v, path, choices=None):
        if not isinstance(v, str):
            what = "one of " + ", ".join(repr(c) for c in choices) if choices else "a string"
            self.fail(path, f"expected {what}, got {_describe(v)}")
        if choices is not None and v not in choices:
            self.fail(
                path, "expected one of " + ", ".join(repr(c) for c in choices) + f", got {v!r}"
            )
        return v

    def name(self, v, path):
        s = self.string(v, path)
        if not s or s.strip() != s:
            self.fail(path, f"expected a non-empty name without surrounding spaces, got {s!r}")
        return s

    def vector(self, v, path, size=3, *, nonzero=False):
        if (
            not isinstance(v, list)
            or len(v) != size
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)
        ):
            self.fail(path, f"expected an array of {size} numbers, got {_describe(v)}")
        out = [float(x) for x in v]
        if not all(math.isfinite(x) for x in out):
            self.fail(path, f"expected finite numbers, got {v!r}")
        if nonzero and not any(out):
            self.fail(path, "expected a non-zero vector, got [0, 0, 0]")
        return out

    def points(self, v, path, *, min_count=1):
        if not isinstance(v, list):
            self.fail(path, f"expected an array of [x, y, z] points, got {_describe(v)}")
        if len(v) < min_count:
            self.fail(path, f"expected at least {min_count} points, got {len(v)}")
        return [self.vector(p, _join(path, i)) for i, p in enumerate(v)]

    def numbers(self, v, path, *, min_count=0):
        if not isinstance(v, list):
            self.fail(path, f"expected an array of numbers, got {_describe(v)}")
        if len(v) < min_count:
            self.fail(path, f"expected at least {min_count} numbers, got {len(v)}")
        return [self.number(x, _join(path, i)) for i, x in enumerate(v)]
