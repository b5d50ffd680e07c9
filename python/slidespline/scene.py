"""Scene files: TOML descriptions of a world, its script and its scenery.

A scene file describes the world (timestep, gravity, solver, ...), the bodies, the constraints and
probes, the scripted interaction (keyframed paths for targets, enable/disable events, run length),
the scenery (eyelets, rings, ...) and how to draw it (``[view]``).  The format is documented in
``docs/scenes.md``.

Loading is strict: an unknown key, a wrong type, a missing field or an impossible value raises
:class:`SceneError` naming the file, the key path (``constraints[3].target``) and what was
expected.  The world is only returned once it is completely built.

This module adds no physics: it translates the file into calls of the public API
(``slidespline.World``, ``add_curve``, the constraint classes) and applies the script between
steps.
"""

from __future__ import annotations

import copy
import math
import os
import re
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .registry import AXES_CHOICES, KINDS, free_names, kind_of

try:  # Python >= 3.11
    import tomllib as _toml
except ModuleNotFoundError:  # pragma: no cover - Python < 3.11
    import tomli as _toml

__all__ = [
    "SceneError",
    "Scene",
    "load_scene",
    "save_scene",
    "list_scenes",
    "scene_descriptions",
    "scene_path",
    "SCENES_DIR",
]

SCENES_DIR = Path(__file__).resolve().parent / "scenes"

CURVE_KINDS = ("bspline", "uniform_bspline", "catmull_rom")
SURFACE_KINDS = ("bspline_surface", "uniform_bspline_surface", "catmull_rom_surface")
BODY_KINDS = CURVE_KINDS + SURFACE_KINDS
SOLVERS = ("epsilon", "exact")
LINEAR_SOLVERS = ("auto", "schur", "kkt")
CONSTRAINT_TYPES = tuple(KINDS)
# properties a script path may drive, per object type
PATH_PROPERTIES = {k.name: (k.path_property,) for k in KINDS.values() if k.path_property}
PATH_PROPERTIES["Probe"] = ("target",)
SCENERY_TYPES = ("ring", "sphere", "segment", "polyline", "stake")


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


# --------------------------------------------------------------------------------------------
# schema

_TOP_KEYS = {
    "scene": "a table with name and description",
    "world": "a table",
    "bodies": "an array of tables [[bodies]]",
    "constraints": "an array of tables [[constraints]]",
    "probes": "an array of tables [[probes]]",
    "script": "a table",
    "scenery": "an array of tables [[scenery]]",
    "view": "a table",
}
_SCENE_KEYS = {
    "name": "a string",
    "description": "a one-line string",
    "figure": "a string",
    "notes": "a string",
}
_WORLD_KEYS = {
    "timestep": "a number > 0 (seconds)",
    "gravity": "an array of 3 numbers",
    "solver": "'epsilon' or 'exact'",
    "linear_solver": "'auto', 'schur' or 'kkt'",
    "epsilon": "a number > 0",
    "tau": "a number > 0 (seconds)",
    "time": "a number >= 0 (seconds)",
}
_BODY_KEYS = {
    "name": "a name",
    "kind": "one of " + ", ".join(BODY_KINDS),
    "points": "an array of [x, y, z] control points (curves)",
    "grid": "an array of nu rows of nv [x, y, z] control points (surfaces)",
    "generator": "a table (type = line | circle | polyline | helix | plane)",
    "degree": "an integer >= 1 (surfaces: or a pair [du, dv])",
    "knots": "an array of numbers (surfaces: a pair [knots_u, knots_v])",
    "mass": "a number > 0 (kg)",
    "stretch": "a number >= 0",
    "bend": "a number >= 0",
    "damping": "a number >= 0",
    "springs": "a table with stretch, bend, samples (curves)",
    "cloth": "a table with stretch, shear, bend, samples (surfaces)",
    "state": "a table with control_points, velocities",
    "color": "a matplotlib colour string",
}
_SPRINGS_KEYS = {"stretch": "a number >= 0", "bend": "a number >= 0", "samples": "an integer >= 1"}
_CLOTH_KEYS = {
    "stretch": "a number >= 0",
    "shear": "a number >= 0",
    "bend": "a number >= 0",
    "samples": "an integer >= 1",
}
_STATE_KEYS = {
    "control_points": "an array of [x, y, z] points",
    "velocities": "an array of [x, y, z] vectors",
}
_GENERATORS = {
    "line": ({"type": "", "start": "[x, y, z]", "end": "[x, y, z]", "n": "an integer"}, ("n",)),
    "circle": (
        {
            "type": "",
            "center": "[x, y, z]",
            "radius": "a number > 0",
            "normal": "[x, y, z]",
            "u": "[x, y, z]",
            "start_angle": "degrees",
            "end_angle": "degrees",
            "n": "an integer",
        },
        ("n", "radius"),
    ),
    "polyline": (
        {
            "type": "",
            "vertices": "[[x, y, z], ...]",
            "n": "an integer",
            "subdivide": "an integer",
        },
        ("vertices",),
    ),
    "helix": (
        {
            "type": "",
            "center": "[x, y, z]",
            "radius": "a number > 0",
            "pitch": "a number",
            "turns": "a number > 0",
            "n": "an integer",
        },
        ("n", "radius", "turns"),
    ),
}
# surface generators (kind = *_surface)
_SURFACE_GENERATORS = {
    "plane": (
        {
            "type": "",
            "center": "[x, y, z]",
            "size": "[size_u, size_v] (m)",
            "n": "[nu, nv] control points",
            "u": "[x, y, z] direction of the u edges",
            "v": "[x, y, z] direction of the v edges",
            "sag": "a number (depth of a bulge along -(u x v) at the centre)",
        },
        ("n", "size"),
    ),
}
_COMMON_CONSTRAINT_KEYS = {"type": "a constraint type", "name": "a name", "active": "true/false"}
_PROBE_KEYS = {
    "name": "a name",
    "body": "a body name",
    "s": "a curve parameter in [0, 1]",
    "uv": "surface parameters [u, v] in [0, 1]",
    "target": "[x, y, z]",
    "stiffness": "a number >= 0",
    "active": "true/false",
}
_SCRIPT_KEYS = {
    "duration": "a number > 0 (the run's end time, seconds)",
    "paths": "an array of tables [[script.paths]]",
    "events": "an array of tables [[script.events]]",
}
_PATH_KEYS = {
    "object": "the name of a constraint or probe",
    "property": "the driven property (default 'target')",
    "times": "an increasing array of times (seconds)",
    "points": "an array of [x, y, z] key positions, one per time",
}
_EVENT_KEYS = {
    "time": "a number >= 0 (seconds)",
    "object": "the name of a constraint or probe",
    "action": "'enable' or 'disable'",
}
_SCENERY_KEYS = {
    "ring": (
        {
            "type": "",
            "name": "a name",
            "center": "[x, y, z]",
            "radius": "a number > 0",
            "normal": "[x, y, z]",
            "attach": "a constraint name",
            "color": "a colour",
            "width": "a line width (points)",
        },
        ("radius",),
    ),
    "sphere": (
        {
            "type": "",
            "name": "a name",
            "center": "[x, y, z]",
            "radius": "a number > 0",
            "attach": "a constraint name",
            "color": "a colour",
        },
        ("radius",),
    ),
    "segment": (
        {
            "type": "",
            "name": "a name",
            "start": "[x, y, z]",
            "end": "[x, y, z]",
            "color": "a colour",
            "width": "a line width (points)",
        },
        ("start", "end"),
    ),
    "polyline": (
        {
            "type": "",
            "name": "a name",
            "points": "[[x, y, z], ...]",
            "color": "a colour",
            "width": "a line width (points)",
            "closed": "true/false",
        },
        ("points",),
    ),
    "stake": (
        {
            "type": "",
            "name": "a name",
            "base": "[x, y, z] foot of the stake",
            "height": "a number > 0 (m, along +z)",
            "radius": "a number > 0 (m)",
            "color": "a colour",
        },
        ("base", "height"),
    ),
}
_VIEW_KEYS = {
    "plane": "one of xy, xz, yz, yx, zx, zy or 'auto'",
    "right": "[x, y, z] screen-right direction",
    "up": "[x, y, z] screen-up direction",
    "xlim": "[min, max] in screen coordinates",
    "ylim": "[min, max] in screen coordinates",
    "size": "[width, height] in inches",
    "dpi": "an integer",
    "fps": "frames per simulated second for animations",
    "samples": "curve samples per body",
    "surface_samples": "mesh samples per direction of a surface (shading)",
    "surface_lines": "iso-parameter lines per direction of a surface",
    "show_polygon": "true/false",
    "show_control_points": "true/false",
    "show_inactive": "true/false",
    "title": "a string",
    "strip": "an array of times for figure strips",
}
_PLANES = ("xy", "xz", "yz", "yx", "zx", "zy", "auto")


def _validate(data: dict, ck: _Checker) -> dict:
    """Check a parsed TOML document and return a normalised scene spec (plain dicts)."""
    ck.table(data, "", _TOP_KEYS, ())
    if "bodies" not in data:
        ck.fail("bodies", "missing required key (at least one [[bodies]] table)")
    spec: dict = {}

    # [scene]
    sc = ck.table(data.get("scene", {}), "scene", _SCENE_KEYS)
    meta = {}
    for k in _SCENE_KEYS:
        if k in sc:
            meta[k] = ck.string(sc[k], _join("scene", k))
    spec["scene"] = meta

    # [world]
    w = ck.table(data.get("world", {}), "world", _WORLD_KEYS)
    world = {"timestep": 1e-3, "gravity": [0.0, 0.0, -9.81], "solver": "epsilon"}
    if "timestep" in w:
        world["timestep"] = ck.number(w["timestep"], "world.timestep", gt=0.0)
    if "gravity" in w:
        world["gravity"] = ck.vector(w["gravity"], "world.gravity")
    if "solver" in w:
        world["solver"] = ck.string(w["solver"], "world.solver", SOLVERS)
    if "linear_solver" in w:
        world["linear_solver"] = ck.string(
            w["linear_solver"], "world.linear_solver", LINEAR_SOLVERS
        )
    if "epsilon" in w:
        world["epsilon"] = ck.number(w["epsilon"], "world.epsilon", gt=0.0)
    if "tau" in w:
        world["tau"] = ck.number(w["tau"], "world.tau", gt=0.0)
    if "time" in w:
        world["time"] = ck.number(w["time"], "world.time", ge=0.0)
    spec["world"] = world

    # [[bodies]]
    bodies = []
    body_n: dict[str, int] = {}
    for i, b in enumerate(ck.array_of_tables(data["bodies"], "bodies")):
        bodies.append(_validate_body(b, f"bodies[{i}]", ck, body_n))
    if not bodies:
        ck.fail("bodies", "expected at least one [[bodies]] table, got an empty array")
    spec["bodies"] = bodies

    names: dict[str, str] = {}  # object name -> type (constraints and probes share a namespace)

    # [[constraints]]
    constraints = []
    for i, c in enumerate(ck.array_of_tables(data.get("constraints", []), "constraints")):
        constraints.append(_validate_constraint(c, f"constraints[{i}]", ck, body_n, i))
    for i, c in enumerate(constraints):
        if c["name"] in names:
            ck.fail(f"constraints[{i}].name", f"duplicate name {c['name']!r}")
        names[c["name"]] = c["type"]
    by_name = {c["name"]: c for c in constraints}
    for i, c in enumerate(constraints):
        for f in KINDS[c["type"]].fields:
            if f.check != "ref":
                continue
            ref, kp = c[f.key], f"constraints[{i}].{f.key}"
            if names.get(ref) not in f.refs:
                what = f"a {names[ref]}" if ref in names else "not defined"
                want = " or ".join(f.refs)
                ck.fail(kp, f"expected the name of a {want} constraint, {ref!r} is {what}")
            if f.on_curve and _is_surface(body_n, by_name[ref].get("body")):
                ck.fail(
                    kp,
                    f"{ref!r} slides on the surface {by_name[ref]['body']!r}; a {c['type']} "
                    "needs a sliding point on a curve",
                )
    spec["constraints"] = constraints

    # [[probes]]
    probes = []
    for i, p in enumerate(ck.array_of_tables(data.get("probes", []), "probes")):
        path = f"probes[{i}]"
        ck.table(p, path, _PROBE_KEYS, ("body",))
        pr = {"name": ck.name(p["name"], path + ".name") if "name" in p else f"probe{i}"}
        pr["body"] = _body_ref(p["body"], path + ".body", ck, body_n)
        pr.update(_where(p, path, ck, body_n, pr["body"], required=True))
        if "target" in p:
            pr["target"] = ck.vector(p["target"], path + ".target")
        pr["stiffness"] = ck.number(p.get("stiffness", 100.0), path + ".stiffness", ge=0.0)
        pr["active"] = ck.boolean(p.get("active", True), path + ".active")
        if pr["name"] in names:
            ck.fail(
                path + ".name",
                f"duplicate name {pr['name']!r} (constraints and probes share one namespace)",
            )
        names[pr["name"]] = "Probe"
        probes.append(pr)
    spec["probes"] = probes

    # [script]
    s = ck.table(data.get("script", {}), "script", _SCRIPT_KEYS)
    script: dict = {"duration": ck.number(s.get("duration", 5.0), "script.duration", gt=0.0)}
    paths = []
    for i, p in enumerate(ck.array_of_tables(s.get("paths", []), "script.paths")):
        path = f"script.paths[{i}]"
        ck.table(p, path, _PATH_KEYS, ("object", "times", "points"))
        obj = ck.name(p["object"], path + ".object")
        if obj not in names:
            ck.fail(
                path + ".object",
                f"expected the name of a constraint or probe, got {obj!r}" + _known(names),
            )
        allowed = PATH_PROPERTIES.get(names[obj], ())
        if not allowed:
            ck.fail(
                path + ".object", f"{obj!r} is a {names[obj]}, which has no target a path can drive"
            )
        prop = ck.string(p.get("property", allowed[0]), path + ".property", allowed)
        times = ck.numbers(p["times"], path + ".times", min_count=1)
        for k in range(1, len(times)):
            if not times[k] > times[k - 1]:
                ck.fail(
                    f"{path}.times[{k}]",
                    f"expected times in increasing order, got {times[k]!r} after {times[k - 1]!r}",
                )
        if times[0] < 0:
            ck.fail(f"{path}.times[0]", f"expected a time >= 0, got {times[0]!r}")
        pts = ck.points(p["points"], path + ".points")
        if len(pts) != len(times):
            ck.fail(
                path + ".points", f"expected {len(times)} points (one per time), got {len(pts)}"
            )
        paths.append({"object": obj, "property": prop, "times": times, "points": pts})
    script["paths"] = paths
    events = []
    for i, e in enumerate(ck.array_of_tables(s.get("events", []), "script.events")):
        path = f"script.events[{i}]"
        ck.table(e, path, _EVENT_KEYS, ("time", "object", "action"))
        obj = ck.name(e["object"], path + ".object")
        if obj not in names:
            ck.fail(
                path + ".object",
                f"expected the name of a constraint or probe, got {obj!r}" + _known(names),
            )
        events.append(
            {
                "time": ck.number(e["time"], path + ".time", ge=0.0),
                "object": obj,
                "action": ck.string(e["action"], path + ".action", ("enable", "disable")),
            }
        )
    script["events"] = events
    spec["script"] = script

    # [[scenery]]
    scenery = []
    for i, item in enumerate(ck.array_of_tables(data.get("scenery", []), "scenery")):
        path = f"scenery[{i}]"
        if "type" not in item:
            ck.fail(
                path + ".type", "missing required key (one of " + ", ".join(SCENERY_TYPES) + ")"
            )
        t = ck.string(item["type"], path + ".type", SCENERY_TYPES)
        keys, req = _SCENERY_KEYS[t]
        ck.table(item, path, keys, req)
        out: dict = {"type": t}
        for k, v in item.items():
            kp = _join(path, k)
            if k in ("center", "start", "end", "base"):
                out[k] = ck.vector(v, kp)
            elif k == "normal":
                out[k] = ck.vector(v, kp, nonzero=True)
            elif k in ("radius", "height"):
                out[k] = ck.number(v, kp, gt=0.0)
            elif k == "width":
                out[k] = ck.number(v, kp, gt=0.0)
            elif k == "points":
                out[k] = ck.points(v, kp, min_count=2)
            elif k == "closed":
                out[k] = ck.boolean(v, kp)
            elif k in ("name", "color"):
                out[k] = ck.string(v, kp)
            elif k == "attach":
                ref = ck.name(v, kp)
                if names.get(ref) is None or names[ref] == "Probe":
                    ck.fail(kp, f"expected the name of a constraint, got {ref!r}")
                out[k] = ref
        if t in ("ring", "sphere") and "center" not in out and "attach" not in out:
            ck.fail(path + ".center", "missing required key (give center or attach)")
        scenery.append(out)
    spec["scenery"] = scenery

    # [view]
    v = ck.table(data.get("view", {}), "view", _VIEW_KEYS)
    view: dict = {}
    for k, val in v.items():
        kp = _join("view", k)
        if k == "plane":
            view[k] = ck.string(val, kp, _PLANES)
        elif k in ("right", "up"):
            view[k] = ck.vector(val, kp, nonzero=True)
        elif k in ("xlim", "ylim"):
            lim = ck.vector(val, kp, size=2)
            if not lim[1] > lim[0]:
                ck.fail(kp, f"expected [min, max] with min < max, got {val!r}")
            view[k] = lim
        elif k == "size":
            sz = ck.vector(val, kp, size=2)
            if min(sz) <= 0:
                ck.fail(kp, f"expected positive sizes, got {val!r}")
            view[k] = sz
        elif k == "dpi":
            view[k] = ck.integer(val, kp, ge=10)
        elif k in ("samples", "surface_samples", "surface_lines"):
            view[k] = ck.integer(val, kp, ge=2)
        elif k == "fps":
            view[k] = ck.number(val, kp, gt=0.0)
        elif k in ("show_polygon", "show_control_points", "show_inactive"):
            view[k] = ck.boolean(val, kp)
        elif k == "title":
            view[k] = ck.string(val, kp)
        elif k == "strip":
            view[k] = ck.numbers(val, kp, min_count=1)
    if ("right" in view) != ("up" in view):
        ck.fail(
            "view.up" if "right" in view else "view.right",
            "missing required key (right and up go together)",
        )
    if "right" in view:
        if "plane" in view:
            ck.fail("view.plane", "give either plane or right/up, not both")
        r, u = np.array(view["right"]), np.array(view["up"])
        if np.linalg.norm(np.cross(r, u)) < 1e-9 * np.linalg.norm(r) * np.linalg.norm(u):
            ck.fail("view.up", "expected a direction not parallel to view.right")
    spec["view"] = view
    return spec


def _known(names: dict) -> str:
    if not names:
        return " (the scene defines none)"
    return " (known: " + ", ".join(sorted(names)) + ")"


def _is_surface(body_n: dict, name) -> bool:
    """Whether the body ``name`` is a surface (body_n holds (nu, nv) for surfaces)."""
    return isinstance(body_n.get(name), tuple)


def _uv_pair(v, path, ck: _Checker) -> list:
    uv = ck.vector(v, path, size=2)
    for k, x in enumerate(uv):
        if not 0.0 <= x <= 1.0:
            ck.fail(_join(path, k), f"expected a surface parameter in [0, 1], got {x!r}")
    return uv


def _where(c, path, ck: _Checker, body_n: dict, body: str, *, required: bool) -> dict:
    """The point of a body a constraint or probe holds: ``s`` on a curve, ``uv`` on a surface."""
    if _is_surface(body_n, body):
        if "s" in c:
            ck.fail(path + ".s", f"{body!r} is a surface: give its point as uv = [u, v], not s")
        if "uv" in c:
            return {"uv": _uv_pair(c["uv"], path + ".uv", ck)}
        if required:
            ck.fail(path + ".uv", f"missing required key ({body!r} is a surface: uv = [u, v])")
        return {}
    if "uv" in c:
        ck.fail(path + ".uv", f"{body!r} is a curve: give its point as s, not uv")
    if "s" in c:
        return {"s": ck.param(c["s"], path + ".s")}
    if required:
        ck.fail(path + ".s", f"missing required key ({body!r} is a curve: s in [0, 1])")
    return {}


def _at(v, path, ck: _Checker, body_n: dict, body: str):
    if _is_surface(body_n, body):
        return _uv_pair(v, path, ck)
    return ck.param(v, path)


def _body_ref(v, path, ck: _Checker, body_n: dict) -> str:
    name = ck.name(v, path)
    if name not in body_n:
        ck.fail(
            path, f"expected the name of a body, got {name!r} (bodies: " + ", ".join(body_n) + ")"
        )
    return name


def _validate_body(b, path, ck: _Checker, body_n: dict) -> dict:
    ck.table(b, path, _BODY_KEYS, ("name", "kind", "mass"))
    out: dict = {"name": ck.name(b["name"], path + ".name")}
    if out["name"] in body_n:
        ck.fail(path + ".name", f"duplicate body name {out['name']!r}")
    kind = out["kind"] = ck.string(b["kind"], path + ".kind", BODY_KINDS)
    if kind in SURFACE_KINDS:
        return _validate_surface(b, path, ck, body_n, out)
    for k in ("grid", "cloth"):
        if k in b:
            ck.fail(
                _join(path, k),
                f"not allowed for the curve kind {kind!r} (surfaces only: kind = "
                "'bspline_surface', ...)",
            )
    if ("points" in b) == ("generator" in b):
        ck.fail(
            path + ".points" if "points" not in b else path + ".generator",
            "give exactly one of points or generator",
        )
    if "points" in b:
        pts = ck.points(b["points"], path + ".points", min_count=2)
    else:
        pts = _generate(b["generator"], path + ".generator", ck)
    n = len(pts)
    if kind == "bspline":
        deg = ck.integer(b.get("degree", 3), path + ".degree", ge=1)
        if n < deg + 1:
            ck.fail(
                path + (".points" if "points" in b else ".generator.n"),
                f"a degree-{deg} B-spline needs at least {deg + 1} control points, got {n}",
            )
        out["degree"] = deg
        if "knots" in b:
            kn = ck.numbers(b["knots"], path + ".knots")
            if len(kn) != n + deg + 1:
                ck.fail(
                    path + ".knots",
                    f"expected {n + deg + 1} knots (n + degree + 1 with "
                    f"n = {n}, degree = {deg}), got {len(kn)}",
                )
            for k in range(1, len(kn)):
                if kn[k] < kn[k - 1]:
                    ck.fail(
                        f"{path}.knots[{k}]",
                        f"expected non-decreasing knots, got {kn[k]!r} after {kn[k - 1]!r}",
                    )
            if not kn[n] > kn[deg]:
                ck.fail(path + ".knots", "expected a non-empty domain (knots[degree] < knots[n])")
            out["knots"] = kn
    else:
        for k in ("degree", "knots"):
            if k in b:
                if k == "degree" and b[k] == 3 and not isinstance(b[k], bool):
                    continue
                ck.fail(
                    _join(path, k),
                    f"not allowed for kind {kind!r} (it is a uniform "
                    "cubic curve); remove it or use kind = 'bspline'",
                )
        if n < 4:
            ck.fail(
                path + (".points" if "points" in b else ".generator.n"),
                f"a {kind} curve needs at least 4 control points, got {n}",
            )
    out["points"] = pts
    out["mass"] = ck.number(b["mass"], path + ".mass", gt=0.0)
    for k in ("stretch", "bend", "damping"):
        out[k] = ck.number(b.get(k, 0.0), _join(path, k), ge=0.0)
    if "springs" in b:
        sp = ck.table(b["springs"], path + ".springs", _SPRINGS_KEYS)
        out["springs"] = {
            "stretch": ck.number(sp.get("stretch", 0.0), path + ".springs.stretch", ge=0.0),
            "bend": ck.number(sp.get("bend", 0.0), path + ".springs.bend", ge=0.0),
            "samples": ck.integer(sp.get("samples", 4), path + ".springs.samples", ge=1),
        }
    if "color" in b:
        out["color"] = ck.string(b["color"], path + ".color")
    if "state" in b:
        st = ck.table(b["state"], path + ".state", _STATE_KEYS)
        state = {}
        for k in _STATE_KEYS:
            if k in st:
                arr = ck.points(st[k], f"{path}.state.{k}")
                if len(arr) != n:
                    ck.fail(
                        f"{path}.state.{k}",
                        f"expected {n} rows (one per control point), got {len(arr)}",
                    )
                state[k] = arr
        out["state"] = state
    body_n[out["name"]] = n
    return out


def _validate_surface(b, path, ck: _Checker, body_n: dict, out: dict) -> dict:
    kind = out["kind"]
    for k in ("points", "springs"):
        if k in b:
            alt = "grid" if k == "points" else "cloth"
            ck.fail(_join(path, k), f"not allowed for the surface kind {kind!r} (use {alt})")
    if ("grid" in b) == ("generator" in b):
        ck.fail(
            path + ".grid" if "grid" not in b else path + ".generator",
            "give exactly one of grid or generator",
        )
    if "grid" in b:
        grid = _grid(b["grid"], path + ".grid", ck)
    else:
        grid = _generate_surface(b["generator"], path + ".generator", ck)
    nu, nv = len(grid), len(grid[0])
    where = path + (".grid" if "grid" in b else ".generator.n")
    if kind == "bspline_surface":
        d = b.get("degree", 3)
        if isinstance(d, list):
            if len(d) != 2:
                ck.fail(path + ".degree", f"expected an integer or [du, dv], got {_describe(d)}")
            deg = [ck.integer(x, f"{path}.degree[{k}]", ge=1) for k, x in enumerate(d)]
        else:
            deg = [ck.integer(d, path + ".degree", ge=1)] * 2
        for k, (n, dk) in enumerate(zip((nu, nv), deg)):
            if n < dk + 1:
                ck.fail(
                    where,
                    f"a degree-{dk} direction needs at least {dk + 1} control points, got "
                    f"{n} in the {'uv'[k]} direction",
                )
        out["degree"] = deg
        if "knots" in b:
            kn = b["knots"]
            if not isinstance(kn, list) or len(kn) != 2:
                ck.fail(
                    path + ".knots",
                    f"expected a pair [knots_u, knots_v] of arrays, got {_describe(kn)}",
                )
            pair = []
            for k, (n, dk) in enumerate(zip((nu, nv), deg)):
                kp = f"{path}.knots[{k}]"
                vals = ck.numbers(kn[k], kp)
                if len(vals) != n + dk + 1:
                    ck.fail(
                        kp,
                        f"expected {n + dk + 1} knots (n + degree + 1 with n = {n}, "
                        f"degree = {dk}), got {len(vals)}",
                    )
                for j in range(1, len(vals)):
                    if vals[j] < vals[j - 1]:
                        ck.fail(
                            f"{kp}[{j}]",
                            f"expected non-decreasing knots, got {vals[j]!r} after {vals[j - 1]!r}",
                        )
                if not vals[n] > vals[dk]:
                    ck.fail(kp, "expected a non-empty domain (knots[degree] < knots[n])")
                pair.append(vals)
            out["knots"] = pair
    else:
        for k in ("degree", "knots"):
            if k in b:
                if k == "degree" and b[k] in (3, [3, 3]) and not isinstance(b[k], bool):
                    continue
                ck.fail(
                    _join(path, k),
                    f"not allowed for kind {kind!r} (it is a uniform bicubic surface); "
                    "remove it or use kind = 'bspline_surface'",
                )
        if nu < 4 or nv < 4:
            ck.fail(where, f"a {kind} needs at least 4 x 4 control points, got {nu} x {nv}")
    out["grid"] = grid
    out["mass"] = ck.number(b["mass"], path + ".mass", gt=0.0)
    for k in ("stretch", "bend", "damping"):
        out[k] = ck.number(b.get(k, 0.0), _join(path, k), ge=0.0)
    if "cloth" in b:
        cl = ck.table(b["cloth"], path + ".cloth", _CLOTH_KEYS)
        out["cloth"] = {
            k: ck.number(cl.get(k, 0.0), f"{path}.cloth.{k}", ge=0.0)
            for k in ("stretch", "shear", "bend")
        }
        out["cloth"]["samples"] = ck.integer(cl.get("samples", 2), path + ".cloth.samples", ge=1)
    if "color" in b:
        out["color"] = ck.string(b["color"], path + ".color")
    if "state" in b:
        st = ck.table(b["state"], path + ".state", _STATE_KEYS)
        state = {}
        for k in _STATE_KEYS:
            if k in st:
                arr = _grid(st[k], f"{path}.state.{k}", ck)
                if (len(arr), len(arr[0])) != (nu, nv):
                    ck.fail(
                        f"{path}.state.{k}",
                        f"expected {nu} x {nv} rows of points (the control grid), got "
                        f"{len(arr)} x {len(arr[0])}",
                    )
                state[k] = arr
        out["state"] = state
    body_n[out["name"]] = (nu, nv)
    return out


def _grid(v, path, ck: _Checker) -> list:
    """An array of nu rows of nv [x, y, z] points (all rows the same length)."""
    if not isinstance(v, list) or not v or not all(isinstance(r, list) for r in v):
        ck.fail(path, f"expected an array of rows of [x, y, z] points, got {_describe(v)}")
    rows = [ck.points(r, _join(path, i)) for i, r in enumerate(v)]
    for i, r in enumerate(rows):
        if len(r) != len(rows[0]):
            ck.fail(
                _join(path, i),
                f"expected {len(rows[0])} points (the length of row 0), got {len(r)}",
            )
    return rows


def _generate_surface(g, path, ck: _Checker) -> list:
    if not isinstance(g, dict):
        ck.fail(path, f"expected a table with a type, got {_describe(g)}")
    if "type" not in g:
        ck.fail(
            path + ".type", "missing required key (one of " + ", ".join(_SURFACE_GENERATORS) + ")"
        )
    t = ck.string(g["type"], path + ".type", tuple(_SURFACE_GENERATORS))
    keys, req = _SURFACE_GENERATORS[t]
    ck.table(g, path, keys, req)
    n = g["n"]
    if not isinstance(n, list) or len(n) != 2:
        ck.fail(path + ".n", f"expected [nu, nv] (two integers), got {_describe(n)}")
    nu, nv = (ck.integer(x, f"{path}.n[{k}]", ge=2) for k, x in enumerate(n))
    size = ck.vector(g["size"], path + ".size", size=2)
    for k, x in enumerate(size):
        if not x > 0:
            ck.fail(f"{path}.size[{k}]", f"expected a size > 0, got {x!r}")
    c = np.array(ck.vector(g["center"], path + ".center") if "center" in g else [0.0, 0.0, 0.0])
    u = np.array(ck.vector(g["u"], path + ".u", nonzero=True) if "u" in g else [1.0, 0.0, 0.0])
    v = np.array(ck.vector(g["v"], path + ".v", nonzero=True) if "v" in g else [0.0, 1.0, 0.0])
    u = u / np.linalg.norm(u)
    v = v - u * (u @ v)
    if np.linalg.norm(v) < 1e-9:
        ck.fail(path + ".v", "expected a direction not parallel to u")
    v = v / np.linalg.norm(v)
    sag = ck.number(g.get("sag", 0.0), path + ".sag")
    a = np.linspace(-0.5, 0.5, nu)
    b = np.linspace(-0.5, 0.5, nv)
    A, B = np.meshgrid(a, b, indexing="ij")
    depth = sag * (1.0 - (2.0 * A) ** 2) * (1.0 - (2.0 * B) ** 2)
    nrm = np.cross(u, v)
    pts = c + (A * size[0])[..., None] * u + (B * size[1])[..., None] * v - depth[..., None] * nrm
    return pts.tolist()


def _generate(g, path, ck: _Checker) -> list:
    if not isinstance(g, dict):
        ck.fail(path, f"expected a table with a type, got {_describe(g)}")
    if "type" not in g:
        ck.fail(path + ".type", "missing required key (one of " + ", ".join(_GENERATORS) + ")")
    t = ck.string(g["type"], path + ".type", tuple(_GENERATORS))
    keys, req = _GENERATORS[t]
    ck.table(g, path, keys, req)

    def vec(k, default, nonzero=False):
        return np.array(ck.vector(g[k], _join(path, k), nonzero=nonzero) if k in g else default)

    if t == "polyline":
        verts = np.array(ck.points(g["vertices"], path + ".vertices", min_count=2))
        seg = np.linalg.norm(np.diff(verts, axis=0), axis=1)
        if not seg.sum() > 0:
            ck.fail(path + ".vertices", "expected vertices that are not all the same point")
        if "subdivide" in g:
            if "n" in g:
                ck.fail(path + ".subdivide", "give either n or subdivide, not both")
            k = ck.integer(g["subdivide"], path + ".subdivide", ge=1)
            f = np.arange(k) / k
            pts = [a + fi * (b - a) for a, b in zip(verts[:-1], verts[1:]) for fi in f]
            return np.vstack([pts, verts[-1:]]).tolist()
        if "n" not in g:
            return verts.tolist()
        n = ck.integer(g["n"], path + ".n", ge=2)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        u = np.linspace(0.0, cum[-1], n)
        pts = np.stack([np.interp(u, cum, verts[:, k]) for k in range(3)], axis=1)
        return pts.tolist()
    n = ck.integer(g["n"], path + ".n", ge=2)
    if t == "line":
        a, b = vec("start", [0.0, 0.0, 0.0]), vec("end", [1.0, 0.0, 0.0])
        if np.allclose(a, b):
            ck.fail(path + ".end", "expected an end point different from start")
        return (a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)).tolist()
    c = vec("center", [0.0, 0.0, 0.0])
    r = ck.number(g["radius"], path + ".radius", gt=0.0)
    if t == "circle":
        nrm = vec("normal", [0.0, 0.0, 1.0], nonzero=True)
        nrm = nrm / np.linalg.norm(nrm)
        if "u" in g:
            u = vec("u", None, nonzero=True)
            u = u - nrm * (u @ nrm)
            if np.linalg.norm(u) < 1e-12:
                ck.fail(path + ".u", "expected a direction not parallel to normal")
        else:
            u = np.array([1.0, 0.0, 0.0]) if abs(nrm[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
            u = u - nrm * (u @ nrm)
        u = u / np.linalg.norm(u)
        v = np.cross(nrm, u)
        a0 = ck.number(g.get("start_angle", 0.0), path + ".start_angle")
        a1 = ck.number(g.get("end_angle", 360.0), path + ".end_angle")
        if a0 == a1:
            ck.fail(path + ".end_angle", "expected end_angle different from start_angle")
        ang = np.radians(np.linspace(a0, a1, n))
        return (c + r * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)).tolist()
    # helix around +z
    turns = ck.number(g["turns"], path + ".turns", gt=0.0)
    pitch = ck.number(g.get("pitch", 0.0), path + ".pitch")
    ang = np.linspace(0.0, 2 * np.pi * turns, n)
    pts = np.stack([r * np.cos(ang), r * np.sin(ang), pitch * ang / (2 * np.pi)], axis=1)
    return (c + pts).tolist()


def _validate_constraint(c, path, ck: _Checker, body_n: dict, index: int) -> dict:
    """One [[constraints]] table, checked field by field as its registry entry declares."""
    if not isinstance(c, dict):
        ck.fail(path, f"expected a table, got {_describe(c)}")
    if "type" not in c:
        ck.fail(path + ".type", "missing required key (one of " + ", ".join(CONSTRAINT_TYPES) + ")")
    t = ck.string(c["type"], path + ".type", CONSTRAINT_TYPES)
    kind = KINDS[t]
    keys = {**_COMMON_CONSTRAINT_KEYS, **{f.key: f.doc for f in kind.fields}}
    ck.table(c, path, keys, tuple(f.key for f in kind.fields if f.required))
    out: dict = {"type": t}
    out["name"] = ck.name(c["name"], path + ".name") if "name" in c else f"{t}{index}"
    out["active"] = ck.boolean(c.get("active", True), path + ".active")
    for f in kind.fields:  # bodies first: where a parameter lies depends on them
        if f.check in ("body", "curve", "surface") and f.key in c:
            kp = _join(path, f.key)
            name = out[f.key] = _body_ref(c[f.key], kp, ck, body_n)
            if f.check == "curve" and _is_surface(body_n, name):
                ck.fail(
                    kp, f"expected a curve body (a {t} works on curves only), {name!r} is a surface"
                )
            if f.check == "surface" and not _is_surface(body_n, name):
                ck.fail(kp, f"expected a surface body, {name!r} is a curve")
    if kind.where:
        out.update(_where(c, path, ck, body_n, out["body"], required=kind.where == "required"))
    for f in kind.fields:
        if f.key not in c or f.key in out:
            continue
        kp, v = _join(path, f.key), c[f.key]
        if f.check == "param":
            out[f.key] = ck.param(v, kp)
        elif f.check == "uv":
            out[f.key] = _uv_pair(v, kp, ck)
        elif f.check == "at":
            out[f.key] = _at(v, kp, ck, body_n, out[f.side])
        elif f.check in ("vector", "nonzero"):
            out[f.key] = ck.vector(v, kp, nonzero=f.check == "nonzero")
        elif f.check == "axes":
            out[f.key] = ck.string(v, kp, AXES_CHOICES)
        elif f.check == "on_exit":
            out[f.key] = ck.string(v, kp, ("release", "clamp"))
        elif f.check == "bool":
            out[f.key] = ck.boolean(v, kp)
        elif f.check == "ref":
            out[f.key] = ck.name(v, kp)
        elif f.check == "index":
            n = body_n[out["body"]]
            idx = ck.integer(v, kp, ge=0)
            if idx >= n:
                ck.fail(
                    kp,
                    f"expected a control point index in 0..{n - 1} (body "
                    f"{out['body']!r} has {n} control points), got {idx}",
                )
            out[f.key] = idx
        else:  # pragma: no cover - a registry entry with a check this schema does not know
            raise AssertionError(f"registry field {t}.{f.key}: unknown check {f.check!r}")
    err = kind.check(out, _is_surface(body_n, out.get("body")))
    if err is not None:
        ck.fail(_join(path, err[0]), err[1])
    return out


# --------------------------------------------------------------------------------------------
# reading files


def scene_path(name_or_path) -> Path:
    """Resolve a shipped scene name or a file path to a path (SceneError if neither)."""
    p = Path(os.fspath(name_or_path))
    if p.exists() or p.suffix == ".toml" or len(p.parts) > 1:
        if not p.is_file():
            raise SceneError(f"{p}: no such scene file")
        return p
    shipped = SCENES_DIR / f"{p.name}.toml"
    if shipped.is_file():
        return shipped
    raise SceneError(
        f"unknown scene {str(name_or_path)!r} (shipped scenes: {', '.join(list_scenes())}; "
        "to load a file, give its path)"
    )


def list_scenes() -> list[str]:
    """Names of the scenes shipped with the package (sorted)."""
    if not SCENES_DIR.is_dir():
        return []
    return sorted(p.stem for p in SCENES_DIR.glob("*.toml"))


def scene_descriptions() -> dict[str, str]:
    """Shipped scene name -> one-line description (read from the files, no world built)."""
    out = {}
    for name in list_scenes():
        try:
            data = _read_toml(SCENES_DIR / f"{name}.toml")
            out[name] = str(data.get("scene", {}).get("description", ""))
        except SceneError as e:
            out[name] = f"(invalid: {e})"
    return out


def _read_toml(path: Path) -> dict:
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise SceneError(f"{path}: cannot read: {e.strerror or e}") from None
    try:
        return _toml.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise SceneError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except _toml.TOMLDecodeError as e:
        raise SceneError(f"{path}: invalid TOML: {e}") from None


def parse_scene_text(text: str, source: str = "<string>") -> dict:
    """Validate TOML text and return the normalised spec (no world is built)."""
    try:
        data = _toml.loads(text)
    except _toml.TOMLDecodeError as e:
        raise SceneError(f"{source}: invalid TOML: {e}") from None
    return _validate(data, _Checker(source))


# --------------------------------------------------------------------------------------------
# building


def _api():
    import slidespline as ss  # late import: slidespline/__init__ imports this module

    return ss


def _build(spec: dict, source: str):
    """Build the world from a validated spec; engine errors become SceneError with a key path."""
    ss = _api()
    ck = _Checker(source)

    def call(path, fn, *args, **kw):
        try:
            return fn(*args, **kw)
        except (ValueError, TypeError, OverflowError) as e:
            ck.fail(path, f"rejected by the engine: {e}")

    w = spec["world"]
    kw = {k: w[k] for k in ("timestep", "solver", "epsilon", "tau") if k in w}
    world = call("world", ss.World, gravity=tuple(w["gravity"]), **kw)
    if "linear_solver" in w:
        call("world.linear_solver", setattr, world, "linear_solver", w["linear_solver"])

    curves = {}
    for i, b in enumerate(spec["bodies"]):
        path = f"bodies[{i}]"
        if b["kind"] in SURFACE_KINDS:
            curves[b["name"]] = _build_surface(world, b, path, call)
            continue
        pts = np.asarray(b["points"], dtype=float)
        if b["kind"] == "bspline":
            shape = call(path, ss.bspline, pts, degree=b["degree"], knots=b.get("knots"))
        elif b["kind"] == "uniform_bspline":
            shape = call(path, ss.uniform_bspline, pts)
        else:
            shape = call(path, ss.catmull_rom, pts)
        springs = None
        if "springs" in b:
            sp = b["springs"]
            springs = call(
                path + ".springs",
                ss.Springs,
                stretch=sp["stretch"],
                bend=sp["bend"],
                samples=sp["samples"],
            )
        curve = call(
            path,
            world.add_curve,
            shape,
            mass=b["mass"],
            stretch=b["stretch"],
            bend=b["bend"],
            damping=b["damping"],
            springs=springs,
        )
        st = b.get("state", {})
        if "control_points" in st:
            cp = np.asarray(st["control_points"], dtype=float)
            call(path + ".state.control_points", setattr, curve, "control_points", cp)
        if "velocities" in st:
            vel = np.asarray(st["velocities"], dtype=float)
            call(path + ".state.velocities", setattr, curve, "velocities", vel)
        curves[b["name"]] = curve

    handles: dict = {}
    # file order, except that a constraint sharing another's free parameter (sliding, suture)
    # comes right after it: a saved world is rebuilt in its original order
    cons = spec["constraints"]
    pos = {c["name"]: i for i, c in enumerate(cons)}

    def place(i):
        ref = cons[i].get("sliding") or cons[i].get("suture")
        return (pos[ref] + 0.5, i) if ref is not None and pos[ref] > i else (i, 0)

    order = sorted(range(len(cons)), key=place)
    for i in order:
        c = spec["constraints"][i]
        path = f"constraints[{i}]"
        obj = call(path, KINDS[c["type"]].build, c, curves, handles)
        obj = call(path, world.add, obj)
        if not c["active"]:
            call(path + ".active", setattr, obj, "active", False)
        handles[c["name"]] = obj

    for i, p in enumerate(spec["probes"]):
        path = f"probes[{i}]"
        opt = {"stiffness": p["stiffness"]}
        if "target" in p:
            opt["target"] = np.asarray(p["target"], dtype=float)
        if "uv" in p:
            opt["uv"] = tuple(p["uv"])
        else:
            opt["s"] = p["s"]
        obj = call(path, world.add, call(path, ss.Probe, curves[p["body"]], **opt))
        if not p["active"]:
            call(path + ".active", setattr, obj, "active", False)
        handles[p["name"]] = obj

    offset = 0.0
    if w.get("time", 0.0):
        try:
            world.time = w["time"]
        except AttributeError:
            # the engine's clock is read-only: the scene keeps the offset (time is not part of
            # the dynamics, only of the script)
            offset = w["time"] - float(world.time)
        except (ValueError, TypeError) as e:
            ck.fail("world.time", f"rejected by the engine: {e}")
    return world, curves, handles, offset


def _build_surface(world, b, path, call):
    ss = _api()
    grid = np.asarray(b["grid"], dtype=float)
    if b["kind"] == "bspline_surface":
        knots = tuple(b["knots"]) if "knots" in b else None
        shape = call(path, ss.bspline_surface, grid, degree=tuple(b["degree"]), knots=knots)
    elif b["kind"] == "uniform_bspline_surface":
        shape = call(path, ss.uniform_bspline_surface, grid)
    else:
        shape = call(path, ss.catmull_rom_surface, grid)
    cloth = None
    if "cloth" in b:
        cl = b["cloth"]
        cloth = call(
            path + ".cloth",
            ss.Cloth,
            stretch=cl["stretch"],
            shear=cl["shear"],
            bend=cl["bend"],
            samples=cl["samples"],
        )
    surface = call(
        path,
        world.add_surface,
        shape,
        mass=b["mass"],
        stretch=b["stretch"],
        bend=b["bend"],
        damping=b["damping"],
        cloth=cloth,
    )
    st = b.get("state", {})
    for k in ("control_points", "velocities"):
        if k in st:
            arr = np.asarray(st[k], dtype=float)
            call(f"{path}.state.{k}", setattr, surface, k, arr)
    return surface


# --------------------------------------------------------------------------------------------
# the Scene


class Scene:
    """A world plus its script, scenery and metadata.

    ``scene.world`` is the :class:`slidespline.World`; ``scene.bodies`` / ``scene.objects`` map
    names to curve / constraint-or-probe handles; ``scene.advance(duration)`` or
    ``scene.advance(steps=n)`` steps the world while applying the script.
    """

    def __init__(self, spec: dict, source: str = "<scene>"):
        self.spec = copy.deepcopy(spec)
        self.source = source
        self.world, self.bodies, self.objects, self._time_offset = _build(self.spec, source)
        self._fired = set()
        t = self.time
        dt = self.world.timestep
        for i, e in enumerate(self.spec["script"]["events"]):
            if e["time"] <= t - 0.5 * dt:
                self._fired.add(i)
        self._paths = [
            (p, np.asarray(p["times"]), np.asarray(p["points"], dtype=float))
            for p in self.spec["script"]["paths"]
        ]

    # metadata ---------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.spec["scene"].get("name") or Path(self.source).stem

    @property
    def description(self) -> str:
        return self.spec["scene"].get("description", "")

    @property
    def duration(self) -> float:
        """End time of the scripted run (seconds from t = 0)."""
        return self.spec["script"]["duration"]

    @duration.setter
    def duration(self, value: float):
        value = float(value)
        if not value > 0:
            raise ValueError(f"duration must be > 0, got {value}")
        self.spec["script"]["duration"] = value

    @property
    def time(self) -> float:
        """Simulated time (the world's clock, plus the loaded time if the engine cannot set it)."""
        return float(self.world.time) + self._time_offset

    @property
    def scenery(self) -> list:
        return self.spec["scenery"]

    @property
    def view(self) -> dict:
        return self.spec["view"]

    @property
    def constraints(self) -> dict:
        """Constraint name -> handle, in file order."""
        return {c["name"]: self.objects[c["name"]] for c in self.spec["constraints"]}

    @property
    def surfaces(self) -> dict:
        """Surface body name -> handle, in file order (they are in ``bodies`` too)."""
        return {
            b["name"]: self.bodies[b["name"]]
            for b in self.spec["bodies"]
            if b["kind"] in SURFACE_KINDS
        }

    @property
    def probes(self) -> dict:
        return {p["name"]: self.objects[p["name"]] for p in self.spec["probes"]}

    def object_type(self, name: str) -> str:
        for c in self.spec["constraints"]:
            if c["name"] == name:
                return c["type"]
        return "Probe"

    def __repr__(self):
        return (
            f"<Scene {self.name!r} t={self.time:.4g}s bodies={len(self.bodies)} "
            f"constraints={len(self.spec['constraints'])}>"
        )

    # script ------------------------------------------------------------------------------
    def _apply_script(self, t: float, dt: float):
        """Apply events due and path targets for the step starting at time t."""
        for i, e in enumerate(self.spec["script"]["events"]):
            if i not in self._fired and e["time"] <= t + 0.5 * dt:
                self._fired.add(i)
                self.objects[e["object"]].active = e["action"] == "enable"
        tn = t + dt
        for p, times, pts in self._paths:
            if tn >= times[0] - 1e-12 and t <= times[-1] + 1e-12:
                value = np.array([np.interp(tn, times, pts[:, k]) for k in range(3)])
                set_property(self.objects[p["object"]], p["property"], value)

    def _quiet_steps(self, t: float, dt: float) -> int:
        """Number of steps from t during which the script does nothing (>= 1 if none)."""
        nxt = math.inf
        for i, e in enumerate(self.spec["script"]["events"]):
            if i not in self._fired:
                nxt = min(nxt, e["time"] - 0.5 * dt)
        for _, times, _ in self._paths:
            if t <= times[-1] + 1e-12:
                nxt = min(nxt, times[0] - dt - 1e-12)
        if nxt == math.inf:
            return 1 << 62
        return max(0, math.ceil((nxt - t) / dt - 1e-9))

    def advance(
        self,
        duration: float | None = None,
        *,
        steps: int | None = None,
        callback: Callable[[Scene], Any] | None = None,
        every: int = 1,
    ) -> int:
        """Advance by ``duration`` seconds (rounded to whole steps) or by ``steps`` steps,
        applying the script before every step.  ``callback(scene)`` is called every ``every``
        steps and after the last one.  Returns the number of steps taken."""
        dt = float(self.world.timestep)
        if (duration is None) == (steps is None):
            raise TypeError("advance() takes either a duration (seconds) or steps=n")
        if steps is None:
            duration = float(duration)
            if not duration >= 0 or not math.isfinite(duration):
                raise ValueError(f"duration must be a finite number >= 0, got {duration}")
            steps = int(round(duration / dt))
        else:
            if isinstance(steps, bool) or int(steps) != steps or steps < 0:
                raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
            steps = int(steps)
        every = max(1, int(every))
        done = 0
        while done < steps:
            t = self.time
            quiet = self._quiet_steps(t, dt)
            chunk = min(steps - done, every - (done % every) if callback else steps - done)
            if quiet >= 1:
                n = min(chunk, quiet)
            else:
                self._apply_script(t, dt)
                n = 1
            self.world.step(n)
            done += n
            if callback is not None and (done % every == 0 or done == steps):
                callback(self)
        return done

    def run(self, duration: float | None = None, **kw) -> int:
        """Run for ``duration`` seconds, or until the scene's end time if None."""
        if duration is None:
            duration = max(0.0, self.duration - self.time)
        return self.advance(duration, **kw)

    # state -------------------------------------------------------------------------------
    def free_parameters(self) -> dict:
        """``"name.s"`` -> current value, for every constraint that owns free parameters (the
        names are the registry's: ``s``, ``u``/``v`` on a surface, ``s_a``/``u_b``... on a link)."""
        out = {}
        for c in self.spec["constraints"]:
            h = self.objects[c["name"]]
            names = free_names(h)
            if names:
                for name, val in zip(names, h.free_parameters):
                    out[f"{c['name']}.{name}"] = float(val)
        return out

    def current_spec(self) -> dict:
        """The scene spec with every state field replaced by the current state."""
        spec = copy.deepcopy(self.spec)
        names = {id(h): n for n, h in {**self.bodies, **self.objects}.items()}
        live = world_spec(self.world, names)
        spec["world"] = live["world"]
        spec["world"]["time"] = self.time
        live_bodies = {b["name"]: b for b in live["bodies"]}
        for b in spec["bodies"]:
            lb = live_bodies[b["name"]]
            for k in ("mass", "stretch", "bend", "damping", "state"):
                b[k] = lb[k]
        by_name = {c["name"]: c for c in live["constraints"] + live["probes"]}
        spec["constraints"] = [by_name[c["name"]] for c in spec["constraints"]]
        spec["probes"] = [by_name[p["name"]] for p in spec["probes"]]
        return spec


def get_property(handle, prop: str):
    """Read a scripted property; tangent/curvature are the handle's ``target`` in the API."""
    if prop in ("tangent", "curvature") and not hasattr(handle, prop):
        prop = "target"
    return getattr(handle, prop)


def set_property(handle, prop: str, value):
    if prop in ("tangent", "curvature") and not hasattr(handle, prop):
        prop = "target"
    setattr(handle, prop, value)


def _floats(a):
    arr = np.asarray(a, dtype=float)
    return arr.tolist()


# --------------------------------------------------------------------------------------------
# public functions


def load_scene(path_or_name, *, duration: float | None = None) -> Scene:
    """Load a scene file (a path) or a shipped scene (a name, see :func:`list_scenes`).

    ``duration`` overrides the script's run length.  Raises :class:`SceneError` with the file,
    key path and expectation for any invalid content.
    """
    if isinstance(path_or_name, Scene):
        raise TypeError("load_scene() takes a path or a scene name, not a Scene")
    path = scene_path(path_or_name)
    data = _read_toml(path)
    spec = _validate(data, _Checker(str(path)))
    if duration is not None:
        spec["script"]["duration"] = float(duration)
    if not spec["scene"].get("name"):
        spec["scene"]["name"] = path.stem
    return Scene(spec, str(path))


def scene_from_text(text: str, source: str = "<string>") -> Scene:
    """Build a Scene from TOML text (same rules as :func:`load_scene`)."""
    return Scene(parse_scene_text(text, source), source)


def save_scene(scene_or_world, path) -> Path:
    """Write the CURRENT state of a Scene (or a bare World) as a scene file.

    Loading the file again gives the same control points, velocities, free parameters, active
    flags, targets and time.  Returns the path written.
    """
    import tomli_w

    if isinstance(scene_or_world, Scene):
        spec = scene_or_world.current_spec()
    else:
        spec = _spec_from_world(scene_or_world)
    doc = _spec_to_toml(spec)
    path = Path(os.fspath(path))
    text = _compact_arrays(tomli_w.dumps(doc, multiline_strings=False))
    header = "# slidespline scene (written by save_scene; format: docs/scenes.md)\n"
    path.write_text(header + text, encoding="utf-8")
    return path


_NUM = r"-?(?:\d[\d_]*(?:\.\d+)?(?:[eE][+-]?\d+)?|inf|nan)"
_FLAT_ARRAY = re.compile(r"\[\n(?:[ \t]*" + _NUM + r",\n)+[ \t]*\]")


def _compact_arrays(text: str) -> str:
    """tomli_w writes one number per line; put each array of plain numbers on one line."""

    def join(m):
        nums = [x.strip().rstrip(",") for x in m.group(0)[1:-1].split("\n") if x.strip()]
        return "[" + ", ".join(nums) + "]"

    return _FLAT_ARRAY.sub(join, text)


def _spec_to_toml(spec: dict) -> dict:
    """Order keys for a readable file and drop empty sections."""
    doc: dict = {}
    doc["scene"] = spec["scene"]
    doc["world"] = _ordered(spec["world"], _WORLD_KEYS)
    doc["bodies"] = [_ordered(b, _BODY_ORDER) for b in spec["bodies"]]
    for k in ("constraints", "probes"):
        if spec[k]:
            doc[k] = [_ordered(c, _CONSTRAINT_ORDER) for c in spec[k]]
    script = {"duration": spec["script"]["duration"]}
    for k in ("paths", "events"):
        if spec["script"][k]:
            script[k] = spec["script"][k]
    doc["script"] = script
    if spec["scenery"]:
        doc["scenery"] = spec["scenery"]
    if spec["view"]:
        doc["view"] = spec["view"]
    return doc


_BODY_ORDER = (
    "name",
    "kind",
    "degree",
    "knots",
    "mass",
    "stretch",
    "bend",
    "damping",
    "springs",
    "cloth",
    "color",
    "points",
    "grid",
    "state",
)
_CONSTRAINT_ORDER = (
    "type",
    "name",
    "body",
    "a",
    "b",
    "at_a",
    "at_b",
    "slide_a",
    "slide_b",
    "thread",
    "tissue",
    "sliding",
    "suture",
    "index",
    "uv",
    "s",
    "s1",
    "s2",
    "anchor",
    "target",
    "tangent",
    "curvature",
    "axes",
    "direction_only",
    "on_exit",
    "stiffness",
    "active",
)


def _ordered(d: dict, order) -> dict:
    """Canonical key order so that saving the same state always writes the same text."""
    out = {k: d[k] for k in order if k in d}
    out.update({k: v for k, v in d.items() if k not in out})
    return out


def _surface_kind(kinds) -> str:
    if kinds[0] != kinds[1]:
        raise SceneError(f"save_scene: a surface with kinds {kinds} has no scene-file kind")
    return f"{kinds[0]}_surface"


def _body_spec(body, name: str) -> dict:
    """A scene-file body from a live curve or surface: its construction (the initial control
    points, the rest shape of its springs) and its current state."""
    state = {"control_points": _floats(body.control_points), "velocities": _floats(body.velocities)}
    if isinstance(body, _api().Surface):
        b = {"name": name, "kind": _surface_kind(body.kind)}
        if b["kind"] == "bspline_surface":
            b["degree"] = [int(d) for d in body.degree]
            info = body._info()
            b["knots"] = [_floats(k) for k in info["knots"]]
        cloth = body._info()["cloth"]
        if cloth is not None:
            b["cloth"] = dict(zip(("stretch", "shear", "bend"), map(float, cloth[:3])))
            b["cloth"]["samples"] = int(cloth[3])
        b["grid"] = _floats(body.initial_control_points)
    else:
        b = {"name": name, "kind": str(body.kind)}
        if b["kind"] == "bspline":
            b["degree"] = int(body.degree)
            b["knots"] = _floats(body.knots)
        if body.springs is not None:
            sp = body.springs
            b["springs"] = {
                "stretch": float(sp.stretch),
                "bend": float(sp.bend),
                "samples": int(sp.samples),
            }
        b["points"] = _floats(body.initial_control_points)
    for k in ("mass", "stretch", "bend", "damping"):
        b[k] = float(getattr(body, k))
    b["state"] = state
    return b


def _constraint_spec(h, name: str, name_of) -> dict:
    """A scene-file constraint from a live handle (its registry entry's ``save``)."""
    kind = kind_of(h)
    return {"type": kind.name, "name": name, **kind.save(h, name_of), "active": bool(h.active)}


def _probe_spec(h, name: str, name_of) -> dict:
    p = {"name": name, "body": name_of(h.curve)}
    p.update({"uv": [float(x) for x in h.uv]} if h.uv is not None else {"s": float(h.s)})
    p.update(target=_floats(h.target), stiffness=float(h.stiffness), active=bool(h.active))
    return p


def world_spec(world, names: dict | None = None) -> dict:
    """The world's settings, bodies, constraints and probes as scene-file sections.

    ``names`` maps ``id(handle)`` to a name; handles without one get ``curve0``, ``surface1``,
    ``slidingpoint2``, ``probe0``, ... Bodies, constraints and probes are listed in the order
    they were added (the engine's order, so that a reloaded world solves the same rows)."""
    names = dict(names or {})
    ss = _api()
    if not isinstance(world, ss.World):
        raise TypeError(f"save_scene() takes a Scene or a World, not {type(world).__name__}")

    def name(h, default: str) -> str:
        return names.setdefault(id(h), default)

    def name_of(h) -> str:
        if id(h) not in names:
            raise SceneError(f"save_scene: {h!r} refers to an object that is not in this world")
        return names[id(h)]

    w = {
        "timestep": float(world.timestep),
        "gravity": _floats(world.gravity),
        "solver": str(world.solver),
        "linear_solver": str(world.linear_solver),
        "epsilon": float(world.epsilon),
    }
    if not world.tau_follows_timestep:
        w["tau"] = float(world.tau)
    w["time"] = float(world.time)
    bodies = []
    for i, b in enumerate(world.bodies):
        kind = "surface" if isinstance(b, ss.Surface) else "curve"
        bodies.append(_body_spec(b, name(b, f"{kind}{i}")))
    constraints = [
        _constraint_spec(h, name(h, f"{type(h).__name__.lower()}{i}"), name_of)
        for i, h in enumerate(world.constraints)
    ]
    probes = [_probe_spec(h, name(h, f"probe{i}"), name_of) for i, h in enumerate(world.probes)]
    return {"world": w, "bodies": bodies, "constraints": constraints, "probes": probes}


def _spec_from_world(world) -> dict:
    """Describe a bare World (no Scene) as a spec; names are generated."""
    spec: dict = {"scene": {"name": "world", "description": "saved from a World"}}
    spec.update(world_spec(world))
    spec["script"] = {"duration": max(1.0, float(world.time) + 1.0), "paths": [], "events": []}
    spec["scenery"] = []
    spec["view"] = {}
    return spec
