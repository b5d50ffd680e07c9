"""Sweep key paths: the keys a scene accepts (:func:`settable_keys`), one key path checked
against them (:func:`check_key`), and a run's overrides applied to a parsed scene document
(:func:`apply_overrides`).  The key-path syntax is described in :mod:`slidespline.sweep.params`.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from typing import Any

from ..registry import KINDS
from ..scene.body_schema import _CLOTH_KEYS, _SPRINGS_KEYS, MATERIAL_KEYS, SURFACE_KINDS
from ..scene.limits import clip, echo


class SweepError(ValueError):
    """A sweep's arguments are invalid (a key path, a value list, the output): nothing ran."""


_WORLD_SCALARS = {
    "timestep": "a number > 0 (s)",
    "epsilon": "a number > 0",
    "tau": "a number > 0 (s)",
    "drift": "a number in (0, 1]",
    "solver": "'epsilon' or 'exact'",
    "integrator": "'explicit' or 'implicit'",
    "linear_solver": "'auto', 'schur', 'kkt' or 'band'",
}
_BODY_COMMON = {"stretch": "a number >= 0", "bend": "a number >= 0", "damping": "a number >= 0"}
_CURVE_MATERIAL = {
    "density": "a number > 0 (kg/m)",
    "stretch_stiffness": "a number >= 0 (EA, N)",
    "bend_stiffness": "a number >= 0 (EI, N m^2)",
    "radius": "a number >= 0 (m)",
}
_SPRINGS = _SPRINGS_KEYS  # the keys the schema accepts in [bodies.springs] / [bodies.cloth]
_CLOTH = {**_SPRINGS, **_CLOTH_KEYS}
# registry field checks that name other tables: not something a sweep varies
_REFERENCE_CHECKS = ("body", "curve", "surface", "ref")
_VECTOR_CHECKS = {"vector": 3, "nonzero": 3, "uv": 2}


def _components(out: dict, key: str, value, what: str) -> None:
    """``key[i]`` for each component of an array value present in the scene."""
    if isinstance(value, (list, tuple)) and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) for x in value
    ):
        for i in range(len(value)):
            out[f"{key}[{i}]"] = f"component {i} of {what}"


def settable_keys(spec: dict) -> dict[str, str]:
    """Every key path a sweep may set in this (validated) scene spec -> what it expects."""
    out: dict[str, str] = {}
    w = spec["world"]
    for k, what in _WORLD_SCALARS.items():
        out[f"world.{k}"] = what
    _components(out, "world.gravity", w.get("gravity", [0.0, 0.0, -9.81]), "the gravity (m/s^2)")
    surfaces = {b["name"] for b in spec["bodies"] if b["kind"] in SURFACE_KINDS}
    for b in spec["bodies"]:
        p = f"bodies.{b['name']}."
        if b["name"] in surfaces:
            keys = {"mass": "a number > 0 (kg)", **_BODY_COMMON}
            sub = ("cloth", _CLOTH)
        elif any(k in b for k in MATERIAL_KEYS):
            keys = {**_CURVE_MATERIAL, **_BODY_COMMON}
            sub = ("springs", _SPRINGS)
        else:
            keys = {"mass": "a number > 0 (kg)", **_BODY_COMMON}
            sub = ("springs", _SPRINGS)
        for k, what in keys.items():
            out[p + k] = what
        if sub[0] in b:
            for k, what in sub[1].items():
                out[f"{p}{sub[0]}.{k}"] = what
    for c in spec["constraints"]:
        p = f"constraints.{c['name']}."
        out[p + "active"] = "true/false"
        kind = KINDS.get(c["type"])
        for f in kind.fields if kind else ():
            if f.check in _REFERENCE_CHECKS:
                continue
            if f.check == "where":  # s on a curve, uv on a surface
                if c.get("body") in surfaces:
                    if f.key == "uv":
                        _components(out, p + f.key, c.get(f.key), f.doc)
                elif f.key == "s":
                    out[p + f.key] = f.doc
            elif f.check == "at":  # s on a curve side, [u, v] on a surface side
                if c.get(f.side) in surfaces:
                    _components(out, p + f.key, c.get(f.key), f.doc)
                else:
                    out[p + f.key] = f.doc
            elif f.check in _VECTOR_CHECKS:
                _components(out, p + f.key, c.get(f.key), f.doc)
            else:
                out[p + f.key] = f.doc
    for pr in spec["probes"]:
        p = f"probes.{pr['name']}."
        if pr["body"] in surfaces:
            _components(out, p + "uv", pr.get("uv"), "the probe's surface parameters")
        else:
            out[p + "s"] = "a curve parameter in [0, 1]"
        _components(out, p + "target", pr.get("target"), "the probe's target (m)")
        out[p + "stiffness"] = "a number >= 0 (N/m)"
        out[p + "active"] = "true/false"
    return out


_SECTIONS = {"bodies": "bodies", "constraints": "constraints", "probes": "probes"}
_INDEX = re.compile(r"^(.*)\[(\d+)\]$")


@dataclass(frozen=True)
class Target:
    """Where a key path points in the TOML document: ``doc[section][index][path...]``."""

    section: str
    index: int | None  # position in the array of tables (None for [world])
    path: tuple[str, ...]
    component: int | None


def check_key(spec: dict, key: str, keys: dict[str, str] | None = None) -> Target:
    """The place of ``key`` in the scene document, or SweepError naming the key and the scene's
    valid keys."""
    if not isinstance(key, str):
        raise SweepError(f"key: expected a scene key path such as 'world.timestep', got {key!r}")
    keys = settable_keys(spec) if keys is None else keys
    if key not in keys:
        near = _near(key, keys)
        raise SweepError(
            f"{echo(key)}: not a key this scene can sweep"
            + (f" (did you mean {near}?)" if near else "")
            + "; valid keys (all: slidespline sweep SCENE --keys): "
            + clip(compact_keys(keys), 3000)
        )
    m = _INDEX.match(key)
    comp = int(m.group(2)) if m else None
    base = m.group(1) if m else key
    if base.startswith("world."):
        return Target("world", None, (base[len("world.") :],), comp)
    section, rest = base.split(".", 1)
    names = [t["name"] for t in spec[section]]
    # the longest name that prefixes the rest (names may contain dots)
    best = max((n for n in names if rest.startswith(n + ".")), key=len)
    return Target(section, names.index(best), tuple(rest[len(best) + 1 :].split(".")), comp)


def compact_keys(keys) -> str:
    """Key paths grouped for a message: ``world.{timestep, tau}; constraints.{a, b}.{active, s}``
    (tables with the same keys share one group; ``target[0..2]`` for the components)."""
    by_obj: dict[str, list[str]] = {}
    for k in keys:
        section, rest = k.split(".", 1)
        if section == "world":
            obj, leaf = "world", rest
        else:
            best = rest.rsplit(".", 1)[0]
            for depth in range(rest.count(".")):  # bodies.rope.springs.stretch
                head = rest.split(".")[: depth + 1]
                cand = ".".join(head)
                if any(x.startswith(f"{section}.{cand}.") for x in keys):
                    best = cand
                    break
            obj, leaf = f"{section}.{best}", rest[len(best) + 1 :]
        by_obj.setdefault(obj, []).append(leaf)
    groups: dict[tuple, list[str]] = {}
    for obj, leaves in by_obj.items():
        merged: dict[str, list[int]] = {}
        for leaf in leaves:
            m = _INDEX.match(leaf)
            merged.setdefault(m.group(1) if m else leaf, []).extend([int(m.group(2))] if m else [])
        names = tuple(f"{n}[{min(ix)}..{max(ix)}]" if ix else n for n, ix in merged.items())
        section, _, name = obj.partition(".")
        groups.setdefault((section, names), []).append(name)
    parts = []
    for (section, names), objs in groups.items():
        head = (
            section
            if section == "world"
            else (f"{section}.{objs[0]}" if len(objs) == 1 else f"{section}.{{{', '.join(objs)}}}")
        )
        parts.append(f"{head}.{{{', '.join(names)}}}")
    return "; ".join(parts)


def _near(key: str, keys) -> str:
    import difflib

    m = difflib.get_close_matches(key, list(keys), n=1, cutoff=0.75)
    return repr(m[0]) if m else ""


def apply_overrides(doc: dict, spec: dict, overrides: list[tuple[str, Any]]) -> dict:
    """A copy of the TOML document ``doc`` with each ``(key, value)`` written at its key path.

    ``spec`` is the document's validated spec (the scene's defaults and table names); a
    component ``key[i]`` of an array the file leaves to its default starts from the spec's
    value."""
    doc = copy.deepcopy(doc)
    keys = settable_keys(spec)
    for key, value in overrides:
        t = check_key(spec, key, keys)
        if t.section == "world":
            table, spec_table = doc.setdefault("world", {}), spec["world"]
        else:
            table, spec_table = doc[t.section][t.index], spec[t.section][t.index]
        for p in t.path[:-1]:
            table, spec_table = table.setdefault(p, {}), spec_table.get(p, {})
        last = t.path[-1]
        if t.component is None:
            table[last] = value
        else:
            if last in table:
                base = table[last]
            elif last in spec_table:
                base = spec_table[last]
            else:  # only now: the default is an error for any array but gravity
                base = _default_vector(t)
            vec = list(base)
            vec[t.component] = value
            table[last] = vec
    return doc


def _default_vector(t: Target) -> list:
    if t.section == "world" and t.path == ("gravity",):
        return [0.0, 0.0, -9.81]
    raise SweepError(f"{'.'.join(t.path)}: the scene gives no array to change a component of")
