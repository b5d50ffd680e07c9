"""Scene bookkeeping for interactive edits: objects added or removed in the viewer stay in the
Scene's spec so that ``save_scene`` writes them (the Scene has no public add/remove yet), and
the counts the readouts show."""

from __future__ import annotations

from ..registry import KINDS, free_names


def free_variables(scene) -> int:
    """Number of free parameters (curve s, surface (u, v), sliding link sides) owned by the
    active constraints of the world, as the registry names them (``registry.free_names``)."""
    return sum(len(free_names(h)) for h in scene.world.constraints if bool(h.active))


def spec_entry(scene, name: str) -> dict | None:
    return next((c for c in scene.spec["constraints"] if c["name"] == name), None)


def add_constraint(scene, name: str, entry: dict, handle) -> None:
    """Add a bound constraint handle to the scene under ``name`` (spec + objects)."""
    scene.spec["constraints"].append(entry)
    scene.objects[name] = handle


def new_name(scene, stem: str) -> str:
    """``stem1``, ``stem2``, ...: the first not taken by an object of the scene."""
    k = 1
    while f"{stem}{k}" in scene.objects:
        k += 1
    return f"{stem}{k}"


def remove_constraint(scene, name: str) -> list[str]:
    """Remove a constraint, the tangent/curvature constraints sharing its s, its script paths
    and events and its attached scenery.  Returns the names removed."""
    dependants = [c["name"] for c in scene.spec["constraints"] if c.get("sliding") == name]
    removed = []
    for dep in dependants:
        removed += remove_constraint(scene, dep)
    handle = scene.objects.pop(name)
    if handle.world is not None:
        scene.world.remove(handle)
    scene.spec["constraints"] = [c for c in scene.spec["constraints"] if c["name"] != name]
    script = scene.spec["script"]
    script["paths"] = [p for p in script["paths"] if p["object"] != name]
    script["events"] = [e for e in script["events"] if e["object"] != name]
    scene._paths = [p for p in scene._paths if p[0]["object"] != name]
    # event indices changed: mark those already past as fired again
    t, dt = scene.time, scene.world.timestep
    scene._fired = {i for i, e in enumerate(script["events"]) if e["time"] <= t - 0.5 * dt}
    scene.spec["scenery"] = [s for s in scene.spec["scenery"] if s.get("attach") != name]
    return removed + [name]


def movable_targets(scene) -> tuple[str, ...]:
    """Names of the constraints whose ``target`` (a position) the user may move with a gizmo
    or the numeric edit: the kinds whose registry path property is ``target``."""
    return tuple(
        c["name"] for c in scene.spec["constraints"] if KINDS[c["type"]].path_property == "target"
    )
