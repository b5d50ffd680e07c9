"""The scene-file schema: key tables and the checker that turns a parsed TOML document into a
normalised spec (plain dicts), naming the file, the key path and what was expected on failure.

Validation happens once per value. The schema checks what needs the file: keys, types, counts
(control points per degree, knots, indices), names and references between tables, and what the
engine does not own (script, scenery, view). Physical ranges (timestep, epsilon, tau > 0;
mass > 0; stiffnesses >= 0; spring samples) are the engine's: ``scene.build`` turns its error,
which names the argument, into ``file: key.path: message``. Constraint tables are checked as
their registry entry (``slidespline.registry``) declares; curve parameters keep their
``[0, 1]`` check here for its message (``expected a number <= 1``).
"""

from __future__ import annotations

import math

import numpy as np

from ..registry import KINDS
from . import limits as L
from .body_schema import _validate_body
from .checker import _Checker, _join
from .constraint_schema import (
    _body_ref,
    _count,
    _is_surface,
    _known,
    _search_budget,
    _surface_budget,
    _validate_constraint,
    _where,
)
from .limits import echo

SOLVERS = ("epsilon", "exact")
INTEGRATORS = ("explicit", "implicit")
LINEAR_SOLVERS = ("auto", "schur", "kkt", "band")
# properties a script path may drive, per object type
PATH_PROPERTIES = {k.name: (k.path_property,) for k in KINDS.values() if k.path_property}
PATH_PROPERTIES["Probe"] = ("target",)
SCENERY_TYPES = ("ring", "sphere", "segment", "polyline", "stake")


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
    "integrator": "'explicit' or 'implicit'",
    "drift": "a number in (0, 1] (the implicit step's drift correction)",
    "linear_solver": "'auto', 'schur', 'kkt' or 'band'",
    "epsilon": "a number > 0",
    "tau": "a number > 0 (seconds)",
    "time": "a number >= 0 (seconds)",
}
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
    "camera": "the viewer's camera: {position = [x, y, z], look_at = [x, y, z], up = [x, y, z]}",
}
_CAMERA_KEYS = {
    "position": "[x, y, z] where the camera is (m)",
    "look_at": "[x, y, z] the point it looks at (m)",
    "up": "[x, y, z] the screen's up direction (default: the [view] plane's)",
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
        world["timestep"] = _timestep(w["timestep"], ck)
    if "gravity" in w:
        world["gravity"] = ck.vector(w["gravity"], "world.gravity")
    if "solver" in w:
        world["solver"] = ck.string(w["solver"], "world.solver", SOLVERS)
    if "integrator" in w:
        world["integrator"] = ck.string(w["integrator"], "world.integrator", INTEGRATORS)
    if "drift" in w:
        world["drift"] = ck.number(w["drift"], "world.drift")
    if "linear_solver" in w:
        world["linear_solver"] = ck.string(
            w["linear_solver"], "world.linear_solver", LINEAR_SOLVERS
        )
    if "epsilon" in w:
        world["epsilon"] = ck.number(w["epsilon"], "world.epsilon")
    if "tau" in w:
        world["tau"] = ck.number(w["tau"], "world.tau", limit=L.MAX_TIME)
        if 0 < world["tau"] < L.MIN_TIMESTEP:
            ck.fail("world.tau", f"expected a time >= {L.MIN_TIMESTEP:g} s, got {world['tau']!r}")
    if "time" in w:
        world["time"] = ck.number(w["time"], "world.time", ge=0.0, limit=L.MAX_TIME)
    spec["world"] = world

    # [[bodies]]
    bodies = []
    body_n: dict[str, int] = {}
    total = 0  # control points of all bodies so far
    for i, b in enumerate(_tables(data["bodies"], "bodies", ck, L.MAX_BODIES, "bodies")):
        bodies.append(_validate_body(b, f"bodies[{i}]", ck, body_n, L.MAX_CONTROL_POINTS - total))
        total += _count(body_n[bodies[-1]["name"]])
    if not bodies:
        ck.fail("bodies", "expected at least one [[bodies]] table, got an empty array")
    spec["bodies"] = bodies

    names: dict[str, str] = {}  # object name -> type (constraints and probes share a namespace)

    # [[constraints]]
    constraints = []
    items = _tables(
        data.get("constraints", []), "constraints", ck, L.MAX_CONSTRAINTS, "constraints"
    )
    for i, c in enumerate(items):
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
    _search_budget(constraints, body_n, ck)
    _surface_budget(constraints, body_n, ck)
    spec["constraints"] = constraints

    # [[probes]]
    probes = []
    for i, p in enumerate(_tables(data.get("probes", []), "probes", ck, L.MAX_PROBES, "probes")):
        path = f"probes[{i}]"
        ck.table(p, path, _PROBE_KEYS, ("body",))
        pr = {"name": ck.name(p["name"], path + ".name") if "name" in p else f"probe{i}"}
        pr["body"] = _body_ref(p["body"], path + ".body", ck, body_n)
        pr.update(_where(p, path, ck, body_n, pr["body"], required=True))
        if "target" in p:
            pr["target"] = ck.vector(p["target"], path + ".target")
        pr["stiffness"] = ck.number(p.get("stiffness", 100.0), path + ".stiffness")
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
    script: dict = {
        "duration": ck.number(s.get("duration", 5.0), "script.duration", gt=0.0, limit=L.MAX_TIME)
    }
    paths = []
    for i, p in enumerate(_tables(s.get("paths", []), "script.paths", ck, L.MAX_PATHS, "paths")):
        path = f"script.paths[{i}]"
        ck.table(p, path, _PATH_KEYS, ("object", "times", "points"))
        obj = ck.name(p["object"], path + ".object")
        if obj not in names:
            ck.fail(
                path + ".object",
                f"expected the name of a constraint or probe, got {echo(obj)}" + _known(names),
            )
        allowed = PATH_PROPERTIES.get(names[obj], ())
        if not allowed:
            ck.fail(
                path + ".object", f"{obj!r} is a {names[obj]}, which has no target a path can drive"
            )
        prop = ck.string(p.get("property", allowed[0]), path + ".property", allowed)
        times = ck.numbers(
            p["times"],
            path + ".times",
            min_count=1,
            max_count=L.MAX_KEYS,
            what="keyframes",
            limit=L.MAX_TIME,
        )
        for k in range(1, len(times)):
            if not times[k] > times[k - 1]:
                ck.fail(
                    f"{path}.times[{k}]",
                    f"expected times in increasing order, got {times[k]!r} after {times[k - 1]!r}",
                )
        if times[0] < 0:
            ck.fail(f"{path}.times[0]", f"expected a time >= 0, got {times[0]!r}")
        pts = ck.points(p["points"], path + ".points", max_count=L.MAX_KEYS, what="keyframes")
        if len(pts) != len(times):
            ck.fail(
                path + ".points", f"expected {len(times)} points (one per time), got {len(pts)}"
            )
        paths.append({"object": obj, "property": prop, "times": times, "points": pts})
    script["paths"] = paths
    events = []
    items = _tables(s.get("events", []), "script.events", ck, L.MAX_KEYS, "events")
    for i, e in enumerate(items):
        path = f"script.events[{i}]"
        ck.table(e, path, _EVENT_KEYS, ("time", "object", "action"))
        obj = ck.name(e["object"], path + ".object")
        if obj not in names:
            ck.fail(
                path + ".object",
                f"expected the name of a constraint or probe, got {echo(obj)}" + _known(names),
            )
        events.append(
            {
                "time": ck.number(e["time"], path + ".time", ge=0.0, limit=L.MAX_TIME),
                "object": obj,
                "action": ck.string(e["action"], path + ".action", ("enable", "disable")),
            }
        )
    script["events"] = events
    spec["script"] = script

    # [[scenery]]
    scenery = []
    items = _tables(data.get("scenery", []), "scenery", ck, L.MAX_SCENERY, "scenery items")
    for i, item in enumerate(items):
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
                out[k] = ck.number(v, kp, gt=0.0, limit=L.MAX_COORDINATE)
            elif k == "width":
                out[k] = ck.number(v, kp, gt=0.0, limit=L.MAX_COORDINATE)
            elif k == "points":
                out[k] = ck.points(v, kp, min_count=2)
            elif k == "closed":
                out[k] = ck.boolean(v, kp)
            elif k in ("name", "color"):
                out[k] = ck.string(v, kp, max_len=L.MAX_NAME)
            elif k == "attach":
                ref = ck.name(v, kp)
                if names.get(ref) is None or names[ref] == "Probe":
                    ck.fail(kp, f"expected the name of a constraint, got {echo(ref)}")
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
            if min(sz) <= 0 or max(sz) > L.MAX_FIGURE_INCHES:
                ck.fail(
                    kp,
                    f"expected sizes > 0 and <= {L.MAX_FIGURE_INCHES:g} inches, got {echo(val)}",
                )
            view[k] = sz
        elif k == "dpi":
            view[k] = ck.integer(val, kp, ge=10, le=L.MAX_DPI, what="dots per inch")
        elif k in ("samples", "surface_samples", "surface_lines"):
            top = {
                "samples": L.MAX_VIEW_SAMPLES,
                "surface_samples": L.MAX_SURFACE_SAMPLES,
                "surface_lines": L.MAX_SURFACE_LINES,
            }[k]
            view[k] = ck.integer(val, kp, ge=2, le=top, what=k.replace("_", " "))
        elif k == "fps":
            view[k] = ck.number(val, kp, ge=L.MIN_FPS, le=L.MAX_FPS)
        elif k in ("show_polygon", "show_control_points", "show_inactive"):
            view[k] = ck.boolean(val, kp)
        elif k == "title":
            view[k] = ck.string(val, kp)
        elif k == "strip":
            view[k] = ck.numbers(
                val, kp, min_count=1, max_count=L.MAX_STRIP, what="strip times", limit=L.MAX_TIME
            )
        elif k == "camera":
            view[k] = _camera(val, kp, ck)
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
    if "size" in view:
        px = (view["size"][0] * view.get("dpi", 100)) * (view["size"][1] * view.get("dpi", 100))
        if px > L.MAX_PIXELS:
            ck.fail("view.size", f"at most {L.MAX_PIXELS} pixels (size x dpi), got {px:.3g}")
    spec["view"] = view
    return spec


def _camera(v, path: str, ck: _Checker) -> dict:
    """``[view] camera``: the viewer's initial camera (and its *Frame scene* button's);
    ``position`` and ``look_at`` required and distinct, ``up`` optional, not along the line of
    sight."""
    c = ck.table(v, path, _CAMERA_KEYS, required=("position", "look_at"))
    cam = {k: ck.vector(c[k], _join(path, k), nonzero=(k == "up")) for k in c}
    sight = np.array(cam["look_at"]) - np.array(cam["position"])
    if not np.linalg.norm(sight) > 0.0:
        ck.fail(_join(path, "look_at"), "expected a point other than camera.position")
    if "up" in cam:
        up = np.array(cam["up"])
        if np.linalg.norm(np.cross(sight, up)) < 1e-9 * np.linalg.norm(sight) * np.linalg.norm(up):
            ck.fail(_join(path, "up"), "expected a direction not along the line of sight")
    return cam


def _timestep(v, ck: _Checker) -> float:
    """``world.timestep`` in [MIN_TIMESTEP, MAX_TIMESTEP] when positive (``> 0`` is the
    engine's check: its error is reported at this key by ``scene.build``)."""
    h = ck.number(v, "world.timestep", limit=math.inf)
    if h > 0 and not L.MIN_TIMESTEP <= h <= L.MAX_TIMESTEP:
        ck.fail(
            "world.timestep",
            f"expected a time step in [{L.MIN_TIMESTEP:g}, {L.MAX_TIMESTEP:g}] s, got {h!r}",
        )
    return h


def _tables(v, path: str, ck: _Checker, most: int, what: str) -> list:
    """An array of tables of at most ``most`` entries (counted before any is checked)."""
    if isinstance(v, list) and len(v) > most:
        ck.fail(path, f"at most {most} {what}, got {len(v)}")
    return ck.array_of_tables(v, path)
