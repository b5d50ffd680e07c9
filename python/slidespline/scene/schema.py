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

from ..registry import KINDS
from . import limits as L
from .body_schema import _validate_body
from .checker import _Checker, _join, _tables
from .constraint_schema import (
    _body_ref,
    _count,
    _is_surface,
    _search_budget,
    _surface_budget,
    _validate_constraint,
    _where,
)
from .obstacle_schema import validate_obstacle
from .script_schema import PATH_PROPERTIES, _validate_script  # noqa: F401 (scene's name)
from .view_schema import SCENERY_TYPES, _validate_scenery, _validate_view  # noqa: F401 (scene)

SOLVERS = ("epsilon", "exact")
INTEGRATORS = ("explicit", "implicit")
LINEAR_SOLVERS = ("auto", "schur", "kkt", "band")

_TOP_KEYS = {
    "scene": "a table with name and description",
    "world": "a table",
    "bodies": "an array of tables [[bodies]]",
    "constraints": "an array of tables [[constraints]]",
    "probes": "an array of tables [[probes]]",
    "obstacles": "an array of tables [[obstacles]]",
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
    "contact_subdivisions": "an integer in 1..=64 (contact pieces per knot span)",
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
    if "contact_subdivisions" in w:
        world["contact_subdivisions"] = ck.integer(
            w["contact_subdivisions"], "world.contact_subdivisions", what="pieces per span"
        )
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

    # [[obstacles]] (their names share the namespace: a script path can move them)
    obstacles = []
    items = _tables(data.get("obstacles", []), "obstacles", ck, L.MAX_OBSTACLES, "obstacles")
    for i, o in enumerate(items):
        path = f"obstacles[{i}]"
        ob = validate_obstacle(o, path, ck, i, body_n)
        if ob["name"] in names:
            ck.fail(
                path + ".name",
                f"duplicate name {ob['name']!r} (constraints, probes and obstacles share one "
                "namespace)",
            )
        names[ob["name"]] = ob["type"]
        obstacles.append(ob)
    spec["obstacles"] = obstacles
    obstacle_names = {ob["name"] for ob in obstacles}

    spec["script"] = _validate_script(data, ck, names, obstacle_names)
    spec["scenery"] = _validate_scenery(data, ck, names, obstacle_names)
    spec["view"] = _validate_view(data, ck)
    return spec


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
