"""``[[obstacles]]`` tables: kinematic obstacles with Coulomb friction (issue 10,
``docs/contact.md``), checked here and built through the public API (``ss.Plane``, ...).

One table per obstacle::

    [[obstacles]]
    type = "Cylinder"            # Plane | Sphere | Cylinder | Capsule | Box | Torus
    name = "drum"                # optional (default "<type><index>", lower case)
    center = [0.0, 0.0, 0.0]
    axis = [0.0, 1.0, 0.0]
    radius = 0.05
    length = 0.2
    friction = 0.3               # Coulomb mu >= 0 (default 0)
    color = "#8d99ae"            # optional, for pictures

The fields of each type are the keyword arguments of its class in ``slidespline.obstacles``
(one table, ``OBSTACLE_FIELDS``). The schema checks keys, types and counts; ranges (radius > 0,
a non-zero normal, an orthonormal rotation, tube radius below radius, friction >= 0) are the
engine's, reported at the key its error names. Obstacle names share the namespace of
constraints and probes, so that a ``[[script.paths]]`` can move an obstacle: every
3-vector field of its pose (``PATH_FIELDS``: point/normal, center/axis, a/b) is scriptable;
the obstacle then jumps to the path's value before each step (kinematic obstacle, no velocity
of its own). A Box's ``rotation`` is set in the file and is not scriptable (a 3x3 matrix is not
interpolated linearly into a rotation).
"""

from __future__ import annotations

from .checker import _Checker, _join
from .limits import echo

# type -> ((field, kind), ...) in the constructor's order; kind: vec | num | rot
OBSTACLE_FIELDS: dict[str, tuple[tuple[str, str], ...]] = {
    "Plane": (("point", "vec"), ("normal", "vec")),
    "Sphere": (("center", "vec"), ("radius", "num")),
    "Cylinder": (("center", "vec"), ("axis", "vec"), ("radius", "num"), ("length", "num")),
    "Capsule": (("a", "vec"), ("b", "vec"), ("radius", "num")),
    "Box": (("center", "vec"), ("half_extents", "vec"), ("rotation", "rot")),
    "Torus": (("center", "vec"), ("axis", "vec"), ("radius", "num"), ("tube_radius", "num")),
}
OBSTACLE_TYPES = tuple(OBSTACLE_FIELDS)
# the pose fields a script path may drive, per type (the first is the default property)
PATH_FIELDS: dict[str, tuple[str, ...]] = {
    "Plane": ("point", "normal"),
    "Sphere": ("center",),
    "Cylinder": ("center", "axis"),
    "Capsule": ("a", "b"),
    "Box": ("center",),
    "Torus": ("center", "axis"),
}
_OPTIONAL = {"rotation"}  # fields with a default (Box: the world axes)
_DESCRIBE = {
    "point": "[x, y, z] a point of the plane (m)",
    "normal": "[x, y, z] outward normal",
    "center": "[x, y, z] centre (m)",
    "axis": "[x, y, z] axis direction",
    "radius": "a number > 0 (m)",
    "length": "a number > 0 (m, along the axis)",
    "a": "[x, y, z] one end of the segment (m)",
    "b": "[x, y, z] the other end (m)",
    "half_extents": "[hx, hy, hz] half extents (m)",
    "rotation": "a 3x3 rotation matrix (columns the box's axes)",
    "tube_radius": "a number > 0 (m), < radius",
}
_COMMON = {
    "type": "one of " + ", ".join(OBSTACLE_TYPES),
    "name": "a name",
    "friction": "a number >= 0 (Coulomb mu)",
    "color": "a colour",
    "state": "the contacts' warm start (written by save_scene)",
}
# ``state`` (saved files): one entry per contact candidate of the last step, column by column;
# what the next step's active set starts from (docs/contact.md, "Solve"), so that a reloaded
# world continues exactly as the saved one would have
_STATE_KEYS = {
    "curve": "an array of body names",
    "piece": "an array of integers (span x subdivisions + k)",
    "s": "an array of curve parameters (a surface's u)",
    "v": "an array of surface parameters v (surface contacts; absent: all 0)",
    "mode": "an array of 'off', 'normal', 'stick' or 'slip'",
    "slip_dir": "an array of [x, y, z]",
    "slip_normal": "an array of numbers (N)",
}
MODES = ("off", "normal", "stick", "slip")


def obstacle_keys(kind: str) -> dict[str, str]:
    """The keys of an ``[[obstacles]]`` table of type ``kind`` -> what each expects."""
    return {**_COMMON, **{f: _DESCRIBE[f] for f, _ in OBSTACLE_FIELDS[kind]}}


def _validate_state(st, path: str, ck: _Checker, bodies) -> dict:
    from . import limits as L

    ck.table(st, path, _STATE_KEYS, tuple(k for k in _STATE_KEYS if k != "v"))
    curves = st["curve"]
    if not isinstance(curves, list):
        ck.fail(path + ".curve", "expected an array of body names")
    if len(curves) > L.MAX_ARRAY:
        ck.fail(path + ".curve", f"at most {L.MAX_ARRAY} contacts, got {len(curves)}")
    out: dict = {"curve": []}
    for i, c in enumerate(curves):
        name = ck.name(c, f"{path}.curve[{i}]")
        if name not in bodies:
            ck.fail(f"{path}.curve[{i}]", f"expected a body name, got {echo(name)}")
        out["curve"].append(name)
    n = len(curves)
    out["piece"] = [
        ck.integer(v, f"{path}.piece[{i}]", ge=0)
        for i, v in enumerate(_list(st, "piece", n, ck, path))
    ]
    out["s"] = [ck.param(v, f"{path}.s[{i}]") for i, v in enumerate(_list(st, "s", n, ck, path))]
    if "v" in st:
        out["v"] = [
            ck.param(v, f"{path}.v[{i}]") for i, v in enumerate(_list(st, "v", n, ck, path))
        ]
    out["mode"] = [
        ck.string(v, f"{path}.mode[{i}]", MODES)
        for i, v in enumerate(_list(st, "mode", n, ck, path))
    ]
    dirs = _list(st, "slip_dir", n, ck, path)
    out["slip_dir"] = [ck.vector(v, f"{path}.slip_dir[{i}]") for i, v in enumerate(dirs)]
    fns = _list(st, "slip_normal", n, ck, path)
    out["slip_normal"] = [ck.number(v, f"{path}.slip_normal[{i}]") for i, v in enumerate(fns)]
    return out


def _list(st: dict, key: str, n: int, ck: _Checker, path: str) -> list:
    v = st[key]
    if not isinstance(v, list) or len(v) != n:
        ck.fail(f"{path}.{key}", f"expected an array of {n} entries (one per curve), got {echo(v)}")
    return v


def validate_obstacle(o, path: str, ck: _Checker, index: int, bodies=()) -> dict:
    """One ``[[obstacles]]`` table -> a normalised spec (keys and types; ranges: the engine)."""
    if not isinstance(o, dict):
        ck.fail(path, "expected a table")
    if "type" not in o:
        ck.fail(path + ".type", "missing required key (one of " + ", ".join(OBSTACLE_TYPES) + ")")
    kind = ck.string(o["type"], path + ".type", OBSTACLE_TYPES)
    keys = obstacle_keys(kind)
    required = tuple(f for f, _ in OBSTACLE_FIELDS[kind] if f not in _OPTIONAL)
    ck.table(o, path, keys, required)
    out: dict = {"type": kind}
    out["name"] = ck.name(o["name"], path + ".name") if "name" in o else f"{kind.lower()}{index}"
    for f, k in OBSTACLE_FIELDS[kind]:
        if f not in o:
            continue
        kp = _join(path, f)
        if k == "vec":
            out[f] = ck.vector(o[f], kp)
        elif k == "num":
            out[f] = ck.number(o[f], kp)
        else:
            rows = o[f]
            if not isinstance(rows, list) or len(rows) != 3:
                ck.fail(kp, f"expected a 3x3 matrix (3 rows of 3 numbers), got {echo(rows)}")
            out[f] = [ck.vector(r, _join(kp, i)) for i, r in enumerate(rows)]
    out["friction"] = ck.number(o.get("friction", 0.0), path + ".friction")
    if "color" in o:
        from . import limits as L

        out["color"] = ck.string(o["color"], path + ".color", max_len=L.MAX_NAME)
    if "state" in o:
        out["state"] = _validate_state(o["state"], path + ".state", ck, bodies)
    return out


def build_obstacle(ss, o: dict):
    """An unbound ``ss.<type>`` obstacle from a validated spec."""
    cls = getattr(ss, o["type"])
    kw = {f: o[f] for f, _ in OBSTACLE_FIELDS[o["type"]] if f in o}
    return cls(**kw, friction=o["friction"])


def warm_entries(o: dict, ident: int, curve_id) -> list:
    """The engine's warm-start tuples of a validated obstacle spec with ``state`` (``ident``
    its engine id, ``curve_id(name)`` a body's engine index)."""
    st = o.get("state")
    if not st:
        return []
    vs = st.get("v", [0.0] * len(st["s"]))
    return [
        (ident, curve_id(c), p, s, v, m, tuple(d), f)
        for c, p, s, v, m, d, f in zip(
            st["curve"], st["piece"], st["s"], vs, st["mode"], st["slip_dir"], st["slip_normal"]
        )
    ]


def obstacle_state(entries: list, curve_name) -> dict | None:
    """``state`` of one obstacle from the engine's warm-start dicts of its contacts."""
    if not entries:
        return None
    out = {
        "curve": [curve_name(e["curve"]) for e in entries],
        "piece": [int(e["piece"]) for e in entries],
        "s": [float(e["s"]) for e in entries],
        "mode": [str(e["mode"]) for e in entries],
        "slip_dir": [[float(x) for x in e["slip_dir"]] for e in entries],
        "slip_normal": [float(e["slip_normal"]) for e in entries],
    }
    # a surface contact's v (only when one is not 0: files of curves keep their text)
    if any(float(e["v"]) != 0.0 for e in entries):
        out["v"] = [float(e["v"]) for e in entries]
    return out


def obstacle_spec(h, name: str, color: str | None = None, state: dict | None = None) -> dict:
    """A scene-file ``[[obstacles]]`` table from a live obstacle (its current pose; ``state``:
    its contacts' warm start, :func:`obstacle_state`)."""
    out: dict = {"type": h.kind, "name": name}
    for f, k in OBSTACLE_FIELDS[h.kind]:
        v = h._values[f]
        if v is None:
            continue
        out[f] = [list(map(float, r)) for r in v] if k == "rot" else _plain(v, k)
    out["friction"] = float(h.friction)
    if color is not None:
        out["color"] = color
    if state is not None:
        out["state"] = state
    return out


def _plain(v, kind: str):
    return [float(x) for x in v] if kind == "vec" else float(v)
