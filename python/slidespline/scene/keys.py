"""Scene key paths: ``world.timestep``, ``bodies.lace.stretch_stiffness``,
``constraints.eyelet1.target``, ``probes[0].stiffness``, ``script.duration``.

A key path names one value of a validated scene spec (the keys of ``docs/scenes.md``): a
section (``world``, ``script``, or one of the named lists ``bodies``, ``constraints``,
``probes``), for a list the entry's ``name`` or ``[index]``, then the key (and sub-keys of a
table, e.g. ``bodies.lace.springs.stretch``).  :func:`set_key` changes a spec in place; the
caller validates the spec again (``schema._validate``), which checks the value and reports a
bad one at its key.  A generator's keys (``generator.n``) are not in a validated spec: its
points are.
"""

from __future__ import annotations

import re
from typing import Any

from .checker import SceneError

_LISTS = ("bodies", "constraints", "probes")
_TABLES = ("world", "script")
_TOKEN = re.compile(r"\.?([A-Za-z_][\w-]*)|\[(\d+)\]")


def split_key(key: str) -> list[str | int]:
    """``"bodies[0].springs.stretch"`` -> ``["bodies", 0, "springs", "stretch"]``."""
    if not isinstance(key, str):
        raise SceneError(f"key path: expected a string such as 'world.timestep', got {key!r}")
    out: list[str | int] = []
    pos = 0
    while pos < len(key):
        m = _TOKEN.match(key, pos)
        if m is None or (pos == 0 and key.startswith(".")):
            raise SceneError(f"{key!r}: not a key path (expected e.g. 'bodies.lace.damping')")
        out.append(m[1] if m[1] is not None else int(m[2]))
        pos = m.end()
    if not out:
        raise SceneError("'': not a key path (expected e.g. 'bodies.lace.damping')")
    return out


def _plain(value: Any) -> Any:
    """NumPy scalars and arrays as the Python numbers and lists a TOML file gives."""
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def set_key(spec: dict, key: str, value: Any) -> None:
    """Set ``key`` (a key path) of ``spec`` to ``value``; SceneError naming the key if the path
    does not lead to an entry of the spec (the last key may be new: validation decides)."""
    parts = split_key(key)
    section = parts[0]
    if section in _TABLES:
        node: Any = spec[section]
        rest = parts[1:]
        where = str(section)
    elif section in _LISTS:
        if len(parts) < 2:
            raise SceneError(f"{key!r}: name an entry of {section} ({section}.NAME.key)")
        entries = spec[section]
        sel = parts[1]
        if isinstance(sel, int):
            if sel >= len(entries):
                raise SceneError(f"{key!r}: {section} has {len(entries)} entries, no [{sel}]")
            node = entries[sel]
        else:
            named = [e for e in entries if e.get("name") == sel]
            if not named:
                known = ", ".join(repr(e.get("name")) for e in entries) or "none"
                raise SceneError(f"{key!r}: no {section} entry named {sel!r} (known: {known})")
            node = named[0]
        rest = parts[2:]
        where = f"{section}.{sel}" if isinstance(sel, str) else f"{section}[{sel}]"
    else:
        raise SceneError(
            f"{key!r}: unknown section {section!r} (expected one of "
            + ", ".join(_TABLES + _LISTS)
            + ")"
        )
    if not rest:
        raise SceneError(f"{key!r}: name a key of {where}")
    for k in rest[:-1]:
        if isinstance(k, int):
            ok = isinstance(node, list) and k < len(node)
        else:
            ok = isinstance(node, dict) and k in node
        if not ok or not isinstance(node[k], (dict, list)):
            raise SceneError(f"{key!r}: {where} has no table or array {k!r}")
        node = node[k]
        where = f"{where}[{k}]" if isinstance(k, int) else f"{where}.{k}"
    last = rest[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise SceneError(f"{key!r}: {where} has no element [{last}]")
    elif not isinstance(node, dict):
        raise SceneError(f"{key!r}: {where} is not a table")
    node[last] = _plain(value)
