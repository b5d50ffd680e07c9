"""The scene file's drawing tables: ``[[scenery]]`` (rings, spheres, segments, polylines,
stakes, maybe attached to a constraint) and ``[view]`` (plane or right/up, limits, size, samples,
the viewer's camera).  The engine owns none of it: every check is here."""

from __future__ import annotations

import numpy as np

from . import limits as L
from .checker import _Checker, _join, _tables
from .limits import echo

SCENERY_TYPES = ("ring", "sphere", "segment", "polyline", "stake")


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


def _validate_scenery(data: dict, ck: _Checker, names: dict, obstacle_names: set) -> list:
    """``[[scenery]]`` of a parsed document (``names``: object name -> type; an item may attach
    to a constraint)."""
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
                if names.get(ref) is None or names[ref] == "Probe" or ref in obstacle_names:
                    ck.fail(kp, f"expected the name of a constraint, got {echo(ref)}")
                out[k] = ref
        if t in ("ring", "sphere") and "center" not in out and "attach" not in out:
            ck.fail(path + ".center", "missing required key (give center or attach)")
        scenery.append(out)
    return scenery


def _validate_view(data: dict, ck: _Checker) -> dict:
    """``[view]`` of a parsed document."""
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
    return view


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
