"""Sweep parameters: scene-file key paths, their values, and the set of runs they make.

A key path names one value of a scene file by the names the file gives its tables:

==================================== ========================================================
``world.timestep``                   ``[world]`` keys (``gravity[2]``: one component)
``bodies.lace.stretch_stiffness``    the ``[[bodies]]`` table named ``lace``
``bodies.rope.springs.stretch``      a key of its ``springs`` (``cloth`` on a surface)
``constraints.eyelet1.active``       the ``[[constraints]]`` table named ``eyelet1``
``constraints.hand.target[0]``       one component of an array value
``probes.pull.stiffness``            the ``[[probes]]`` table named ``pull``
==================================== ========================================================

The keys a scene accepts (:func:`settable_keys`) are the ones its tables may hold and a run can
change: physical parameters, world settings, constraint and probe fields (per the constraint
kind's entry in :mod:`slidespline.registry`, so a kind that gains a field gains a key), never
names, references, points or saved state. A key path is checked against that list before any
run (:func:`check_key`); its values are checked by the loader and the engine in each run, so a
value they refuse makes a failed row, not a failed sweep.

Values (:func:`parse_values`): a comma-separated list (``5e-4,2.5e-4``; ``true``/``false`` and
words are kept as booleans and strings), a range ``a:b:n`` (``numpy.linspace(a, b, n)``) or a
distribution ``uniform(a,b)`` / ``loguniform(a,b)`` sampled ``samples`` times.

The runs (:func:`plan`): the grid keys (lists and ranges) make the full Cartesian product, in
the order they are given, the first varying slowest. The random keys are drawn jointly, once:
``rng = numpy.random.default_rng(seed)``, then for each random key in the order given,
``rng.uniform(a, b, samples)`` (``exp(rng.uniform(log a, log b, samples))`` for
``loguniform``); sample ``j`` takes the ``j``-th draw of every random key. With both kinds,
every grid point is run with every sample (the grid varies slowest).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..registry import KINDS
from ..scene.body_schema import MATERIAL_KEYS, SURFACE_KINDS
from ..scene.limits import clip, echo

__all__ = [
    "SweepError",
    "Axis",
    "settable_keys",
    "check_key",
    "parse_values",
    "plan",
    "apply_overrides",
    "run_id",
]

MAX_RUNS = 1_000_000
"""A sweep makes at most 1e6 runs (a grid of a few long lists multiplies fast; the table of a
million rows is already ~1 GB in memory)."""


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
_SPRINGS = {"stretch": "a number >= 0", "bend": "a number >= 0", "samples": "an integer >= 1"}
_CLOTH = {**_SPRINGS, "shear": "a number >= 0"}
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


# --------------------------------------------------------------------------------------------
# values

_NUM = r"\s*[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|inf|nan)\s*"
_RANGE = re.compile(rf"^({_NUM}):({_NUM}):\s*(\d+)\s*$")
_DIST = re.compile(rf"^\s*(uniform|loguniform)\s*\(({_NUM}),({_NUM})\)\s*$")
_INT = re.compile(r"^\s*[-+]?\d+\s*$")


@dataclass(frozen=True)
class Axis:
    """One swept key: grid ``values``, or a distribution (``dist``, ``low``, ``high``)."""

    key: str
    values: tuple = ()
    dist: str | None = None
    low: float = 0.0
    high: float = 0.0

    @property
    def random(self) -> bool:
        return self.dist is not None


def _scalar(text: str):
    t = text.strip()
    if t in ("true", "false"):
        return t == "true"
    if _INT.match(t):
        return int(t)
    try:
        return float(t)
    except ValueError:
        return t.strip("'\"")


def parse_values(key: str, values) -> Axis:
    """``values`` (a string as on the command line, or a sequence of values) -> an Axis."""
    where = f"--set {key}"
    if isinstance(values, str):
        text = values.strip()
        m = _DIST.match(text)
        if m:
            dist, lo, hi = m.group(1), float(m.group(2)), float(m.group(3))
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise SweepError(f"{where}: {dist}(a,b) needs finite a < b, got {echo(text)}")
            if dist == "loguniform" and lo <= 0:
                raise SweepError(f"{where}: loguniform(a,b) needs 0 < a < b, got {echo(text)}")
            return Axis(key, dist=dist, low=lo, high=hi)
        m = _RANGE.match(text)
        if m:
            lo, hi, n = float(m.group(1)), float(m.group(2)), int(m.group(3))
            if not (math.isfinite(lo) and math.isfinite(hi)) or not 1 <= n <= MAX_RUNS:
                raise SweepError(
                    f"{where}: a range a:b:n needs finite a, b and 1 <= n <= {MAX_RUNS}, "
                    f"got {echo(text)}"
                )
            return Axis(key, values=tuple(float(x) for x in np.linspace(lo, hi, n)))
        if ":" in text:
            raise SweepError(
                f"{where}: a range is a:b:n (n values from a to b, n an integer >= 1), "
                f"got {echo(text)}"
            )
        if "(" in text and text.endswith(")"):
            raise SweepError(
                f"{where}: unknown distribution {echo(text)} (expected uniform(a,b) or "
                "loguniform(a,b))"
            )
        parts = [p for p in text.split(",")]
        if not text or any(not p.strip() for p in parts):
            raise SweepError(
                f"{where}: expected a comma-separated list, a range a:b:n or uniform(a,b) / "
                f"loguniform(a,b), got {echo(text)}"
            )
        vals = tuple(_scalar(p) for p in parts)
    else:
        try:
            vals = tuple(np.asarray(values).tolist())
        except Exception:
            raise SweepError(f"{where}: expected a string or a sequence of values") from None
        if not vals:
            raise SweepError(f"{where}: expected at least one value")
        if any(isinstance(v, (list, tuple, dict)) for v in vals):
            raise SweepError(f"{where}: expected scalar values (one component per key path)")
    if len(vals) > MAX_RUNS:
        raise SweepError(f"{where}: at most {MAX_RUNS} values, got {len(vals)}")
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals) and any(
        isinstance(v, float) for v in vals
    ):
        vals = tuple(float(v) for v in vals)  # one column type: 1,2.5 -> 1.0, 2.5
    return Axis(key, values=vals)


def plan(axes: list[Axis], samples: int | None, seed: int) -> list[dict]:
    """The parameter sets of a sweep, in run order (module docstring)."""
    seen = set()
    for a in axes:
        if a.key in seen:
            raise SweepError(f"--set {a.key}: given twice")
        seen.add(a.key)
    grid = [a for a in axes if not a.random]
    rand = [a for a in axes if a.random]
    if rand and samples is None:
        raise SweepError(f"--set {rand[0].key}: a distribution needs --samples N")
    if samples is not None and not rand:
        raise SweepError("--samples: only with a distribution (uniform(a,b) or loguniform(a,b))")
    if samples is not None and not 1 <= samples <= MAX_RUNS:
        raise SweepError(f"--samples: expected 1..{MAX_RUNS}, got {samples}")
    n = samples or 1
    total = n * math.prod(len(a.values) for a in grid)
    if total > MAX_RUNS:
        raise SweepError(f"at most {MAX_RUNS} runs in a sweep, got {total}")
    draws = {}
    if rand:
        rng = np.random.default_rng(seed)
        for a in rand:
            if a.dist == "uniform":
                draws[a.key] = rng.uniform(a.low, a.high, n)
            else:
                draws[a.key] = np.exp(rng.uniform(math.log(a.low), math.log(a.high), n))
    runs = []
    for point in itertools.product(*(a.values for a in grid)):
        for j in range(n):
            p = dict(zip((a.key for a in grid), point))
            p.update({k: float(v[j]) for k, v in draws.items()})
            runs.append({a.key: p[a.key] for a in axes})  # columns in --set order
    return runs


def run_id(scene_digest: str, params: dict, seed: int | None, length: dict) -> str:
    """A run's id: 16 hex digits of SHA-256 over the scene text's digest, the parameters (key
    -> value, JSON with the shortest round-trip floats), the run length and, for a sweep that
    samples, the seed. Same inputs, same id: that is what resume matches on."""
    blob = json.dumps(
        {"scene": scene_digest, "params": params, "seed": seed, "length": length},
        sort_keys=True,
        allow_nan=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
