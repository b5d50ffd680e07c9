"""One capture of a scene's state for drawing, shared by render and the viewer.

A *frame* is a plain dictionary of NumPy arrays (no engine handles), so pictures of a run can be
made after it has finished and a GUI thread can draw while the engine steps:

``time``, ``name``
``curves``    [{name, samples (k, 3), control (n, 3), color}]
``surfaces``  [{name, mesh (m, m, 3), normals (m, m, 3), lines [(k, 3)], control (nu, nv, 3),
               color}]
``markers``   [{name, kind, style, pos (3,), active}] — style from the kind's registry marker:
               "fixed", "sliding", "link" or "hole"
``arrows``    [{pos, dir, actual, active}] — tangent and normal constraints
``probes``    [{from, to, active}]
``scenery``   the scene's [[scenery]] items, ``attach``-ed ones moved to their constraint
``obstacle_shapes`` [{type, name, color, <its fields at their current values>, contacts (k, 3)}]

Colours come from ``slidespline.style`` (one palette, one order); no physics here.
"""

from __future__ import annotations

import numpy as np

from .registry import kind_of
from .style import body_color

__all__ = ["capture"]


def _vec(a) -> np.ndarray:
    return np.asarray(a, dtype=float).reshape(3)


def _point(curve, s) -> np.ndarray:
    return np.asarray(curve.evaluate(float(s)), dtype=float).reshape(3)


def capture(scene) -> dict:
    """Everything needed to draw the scene now, as plain arrays (no engine handles)."""
    samples = int(scene.view.get("samples", 200))
    s = np.linspace(0.0, 1.0, samples)
    frame: dict = {
        "time": scene.time,
        "name": scene.name,
        "curves": [],
        "surfaces": [],
        "markers": [],
        "arrows": [],
        "probes": [],
        "scenery": [],
    }
    for b in scene.spec["bodies"]:
        body = scene.bodies[b["name"]]
        if b["kind"].endswith("_surface"):
            color = body_color(b.get("color"), len(frame["surfaces"]), surface=True)
            frame["surfaces"].append(_capture_surface(scene, b["name"], body, color))
            continue
        frame["curves"].append(
            {
                "name": b["name"],
                "samples": np.asarray(body.evaluate(s), dtype=float).reshape(-1, 3),
                "control": np.asarray(body.control_points, dtype=float).copy(),
                "color": body_color(b.get("color"), len(frame["curves"]), surface=False),
            }
        )
    where: dict = {}
    for c in scene.spec["constraints"]:
        h = scene.objects[c["name"]]
        mark = kind_of(h).marker(h)  # the registry says what to draw for each kind
        if mark is None:
            continue
        active = bool(h.active)
        if "arrow" in mark:
            frame["arrows"].append({**mark["arrow"], "active": active})
            continue
        where[c["name"]] = mark["pos"]
        frame["markers"].append(
            {
                "name": c["name"],
                "kind": c["type"],
                "style": mark["style"],
                "pos": mark["pos"],
                "active": active,
            }
        )
    for p in scene.spec["probes"]:
        h = scene.objects[p["name"]]
        body = scene.bodies[p["body"]]
        frame["probes"].append(
            {
                "from": _point(body, h.s)
                if h.uv is None
                else _vec(body.evaluate(np.asarray(h.uv))),
                "to": _vec(h.target),
                "active": bool(h.active),
            }
        )
    frame["obstacle_shapes"] = _capture_obstacles(scene)
    for item in scene.spec["scenery"]:
        it = dict(item)
        if it["type"] == "stake":
            it["tip"] = np.asarray(it["base"], dtype=float) + [0.0, 0.0, it["height"]]
        if "attach" in it:
            it["center"] = where.get(it["attach"], it.get("center"))
            if it["center"] is None:
                continue
        frame["scenery"].append(it)
    return frame


def _capture_obstacles(scene) -> list:
    """The obstacles at their current pose, with their live contact points."""
    colors = {o["name"]: o.get("color") for o in scene.spec.get("obstacles", [])}
    out = []
    for name, h in getattr(scene, "obstacles", {}).items():
        o = {"type": h.kind, "name": name, "color": colors.get(name)}
        for k, v in h._values.items():
            o[k] = None if v is None else (np.asarray(v, dtype=float) if k != "radius" else v)
        for k in ("radius", "length", "tube_radius"):
            if k in o:
                o[k] = float(o[k])
        pts = [c.point for c in h.contacts]
        o["contacts"] = np.asarray(pts, dtype=float).reshape(-1, 3)
        o["friction"] = float(h.friction)
        out.append(o)
    return out


def _capture_surface(scene, name: str, surface, color: str) -> dict:
    """Mesh samples (for shading), iso-parameter lines and the control net of a surface."""
    m = int(scene.view.get("surface_samples", 25))
    lines = int(scene.view.get("surface_lines", 9))
    g = np.linspace(0.0, 1.0, m)
    U, V = np.meshgrid(g, g, indexing="ij")
    uv = np.stack([U.ravel(), V.ravel()], axis=1)
    mesh = np.asarray(surface.evaluate(uv), dtype=float).reshape(m, m, 3)
    normals = np.asarray(surface.normal(uv), dtype=float).reshape(m, m, 3)
    fine = np.linspace(0.0, 1.0, 4 * m)
    iso = []
    for c in np.linspace(0.0, 1.0, lines):
        for uvl in (
            np.stack([np.full_like(fine, c), fine], 1),
            np.stack([fine, np.full_like(fine, c)], 1),
        ):
            iso.append(np.asarray(surface.evaluate(uvl), dtype=float))
    return {
        "name": name,
        "mesh": mesh,
        "normals": normals,
        "lines": iso,
        "control": np.asarray(surface.control_points, dtype=float).copy(),
        "color": color,
    }
