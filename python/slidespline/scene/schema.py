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

from ..registry import AXES_CHOICES, KINDS, ON_EXIT
from . import limits as L
from .body_schema import _validate_body
from .checker import _Checker, _describe, _join
from .limits import echo

SOLVERS = ("epsilon", "exact")
LINEAR_SOLVERS = ("auto", "schur", "kkt")
CONSTRAINT_TYPES = tuple(KINDS)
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
    "linear_solver": "'auto', 'schur' or 'kkt'",
    "epsilon": "a number > 0",
    "tau": "a number > 0 (seconds)",
    "time": "a number >= 0 (seconds)",
}
_COMMON_CONSTRAINT_KEYS = {
    "type": "a constraint type",
    "name": "a name",
    "active": "true/false",
    "state": "a table with s, s_velocity, pinned, exited (the free parameters' saved state)",
}
_FREE_STATE_KEYS = {
    "s": "the free parameters' values",
    "s_velocity": "their rates (1/s)",
    "pinned": "true/false per parameter (held at an end, on_exit = clamp)",
    "exited": "true/false per parameter (left [0, 1], on_exit = release)",
}
#: A constraint owns at most four free parameters (a link sliding on two surfaces).
_MAX_FREE = 4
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
        world["timestep"] = _timestep(w["timestep"], ck)
    if "gravity" in w:
        world["gravity"] = ck.vector(w["gravity"], "world.gravity")
    if "solver" in w:
        world["solver"] = ck.string(w["solver"], "world.solver", SOLVERS)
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


def _surface_budget(constraints: list, body_n: dict, ck: _Checker) -> None:
    """At most MAX_SURFACE_CONSTRAINTS constraints on surfaces, per surface (constraints on it)
    x (its control points) at most MAX_SURFACE_LOAD, and at most MAX_COUPLINGS constraints
    joining two bodies (the engine's cost grows fast with these: limits.py)."""
    on: dict[str, int] = {}
    count = couplings = 0
    for i, c in enumerate(constraints):
        keys = [f.key for f in KINDS[c["type"]].fields if f.check in ("body", "curve", "surface")]
        bodies = {c[k] for k in keys if k in c}
        if len(bodies) > 1:
            couplings += 1
            if couplings > L.MAX_COUPLINGS:
                ck.fail(
                    f"constraints[{i}]",
                    f"at most {L.MAX_COUPLINGS} constraints joining two bodies, got more",
                )
        surfaces = {b for b in bodies if _is_surface(body_n, b)}
        if not surfaces:
            continue
        count += 1
        if count > L.MAX_SURFACE_CONSTRAINTS:
            ck.fail(
                f"constraints[{i}]",
                f"at most {L.MAX_SURFACE_CONSTRAINTS} constraints on surfaces, got more",
            )
        for name in sorted(surfaces):
            on[name] = on.get(name, 0) + 1
            nu, nv = body_n[name]
            if on[name] * nu * nv > L.MAX_SURFACE_LOAD:
                ck.fail(
                    f"constraints[{i}]",
                    f"at most {L.MAX_SURFACE_LOAD // (nu * nv)} constraints on the {nu} x {nv} "
                    f"surface {name!r} (constraints x control points at most "
                    f"{L.MAX_SURFACE_LOAD}), got {on[name]}",
                )


def _search_budget(constraints: list, body_n: dict, ck: _Checker) -> None:
    """The engine finds the start parameter of a kind whose ``where`` is optional by sampling
    its body (32 samples per span of a curve, 256 per span pair of a surface) when the entry
    gives a target and no ``s``/``uv``: the samples of all such searches are bounded."""
    total = 0
    for i, c in enumerate(constraints):
        if KINDS[c["type"]].where != "optional" or "s" in c or "uv" in c or "target" not in c:
            continue
        n = body_n[c["body"]]
        surface = isinstance(n, tuple)
        total += 256 * (n[0] - 1) * (n[1] - 1) if surface else 32 * (n - 1)
        if total > L.MAX_SEARCH_SAMPLES:
            key = "uv" if surface else "s"
            ck.fail(
                f"constraints[{i}].{key}",
                f"missing: the closest-point searches of the constraints without {key} would "
                f"take {total} samples of their bodies, at most {L.MAX_SEARCH_SAMPLES} "
                f"(give {key})",
            )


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


def _count(n) -> int:
    """Control points of a body: ``n`` (curve) or ``nu * nv`` (surface)."""
    return n[0] * n[1] if isinstance(n, tuple) else n


def _known(names: dict) -> str:
    if not names:
        return " (the scene defines none)"
    return " (known: " + L.clip(", ".join(sorted(names)), 200) + ")"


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
            path,
            f"expected the name of a body, got {echo(name)} (bodies: "
            + L.clip(", ".join(body_n), 200)
            + ")",
        )
    return name


def _free_state(st, path, ck: _Checker) -> dict:
    """A constraint's saved ``state``: equal-length arrays; the engine checks the values."""
    ck.table(st, path, _FREE_STATE_KEYS, ("s", "s_velocity"))
    out = {
        "s": ck.numbers(st["s"], path + ".s", min_count=1, max_count=_MAX_FREE, what="values"),
        "s_velocity": ck.numbers(st["s_velocity"], path + ".s_velocity", max_count=_MAX_FREE),
    }
    for k in ("pinned", "exited"):
        v = st.get(k, [False] * len(out["s"]))
        if not isinstance(v, list) or len(v) > _MAX_FREE:
            ck.fail(_join(path, k), f"expected an array of at most {_MAX_FREE} true/false")
        out[k] = [ck.boolean(x, _join(_join(path, k), i)) for i, x in enumerate(v)]
    for k in ("s_velocity", "pinned", "exited"):
        if len(out[k]) != len(out["s"]):
            ck.fail(_join(path, k), f"expected {len(out['s'])} entries (one per value of s)")
    return out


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
    if "state" in c:
        out["state"] = _free_state(c["state"], path + ".state", ck)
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
            out[f.key] = ck.string(v, kp, ON_EXIT)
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
