"""The scene file's ``[script]`` table: keyframed paths driving a target (or an obstacle's pose)
and enable / disable events, each naming an object the document defines."""

from __future__ import annotations

from ..registry import KINDS
from . import limits as L
from .checker import _Checker, _tables
from .constraint_schema import _known
from .limits import echo
from .obstacle_schema import PATH_FIELDS

# properties a script path may drive, per object type
PATH_PROPERTIES = {k.name: (k.path_property,) for k in KINDS.values() if k.path_property}
PATH_PROPERTIES["Probe"] = ("target",)
PATH_PROPERTIES.update(PATH_FIELDS)  # an obstacle's pose (obstacle_schema)


_SCRIPT_KEYS = {
    "duration": "a number > 0 (the run's end time, seconds)",
    "paths": "an array of tables [[script.paths]]",
    "events": "an array of tables [[script.events]]",
}
_PATH_KEYS = {
    "object": "the name of a constraint, probe or obstacle",
    "property": "the driven property (default 'target')",
    "times": "an increasing array of times (seconds)",
    "points": "an array of [x, y, z] key positions, one per time",
}
_EVENT_KEYS = {
    "time": "a number >= 0 (seconds)",
    "object": "the name of a constraint or probe",
    "action": "'enable' or 'disable'",
}


def _validate_script(data: dict, ck: _Checker, names: dict, obstacle_names: set) -> dict:
    """``[script]`` of a parsed document: its duration, paths and events (``names``: object
    name -> type, constraints, probes and obstacles)."""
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
                f"expected the name of a constraint or probe (or an obstacle), got {echo(obj)}"
                + _known(names),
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
        if obj in obstacle_names:
            ck.fail(
                path + ".object",
                f"{obj!r} is a {names[obj]} obstacle; events enable or disable constraints and "
                "probes (move an obstacle away with a [[script.paths]])",
            )
        events.append(
            {
                "time": ck.number(e["time"], path + ".time", ge=0.0, limit=L.MAX_TIME),
                "object": obj,
                "action": ck.string(e["action"], path + ".action", ("enable", "disable")),
            }
        )
    script["events"] = events
    return script
