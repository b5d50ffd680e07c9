"""Generators of control points for scene bodies (``generator = {type = ...}``): lines, circles,
polylines, helices and (surfaces) planes with an optional bulge."""

from __future__ import annotations

import numpy as np

from . import limits as L
from .checker import _Checker, _describe, _join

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


def _points_word(budget: int) -> str:
    """'control points', saying when earlier bodies took part of the scene's budget."""
    if budget >= L.MAX_CONTROL_POINTS:
        return "control points"
    used = L.MAX_CONTROL_POINTS - budget
    return f"control points (the scene's earlier bodies have {used} of {L.MAX_CONTROL_POINTS})"


def _within(pts: np.ndarray, path: str, ck: _Checker) -> list:
    """Generated points as lists, each coordinate at most MAX_COORDINATE in magnitude."""
    if not np.all(np.abs(pts) <= L.MAX_COORDINATE):
        ck.fail(path, f"the generated points exceed {L.MAX_COORDINATE:g} m in magnitude")
    return pts.tolist()


def _generate_surface(g, path, ck: _Checker, budget: int = L.MAX_CONTROL_POINTS) -> list:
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
    nu, nv = (
        ck.integer(x, f"{path}.n[{k}]", ge=2, le=budget, what=_points_word(budget))
        for k, x in enumerate(n)
    )
    if nu * nv > budget:
        ck.fail(
            path + ".n", f"at most {budget} {_points_word(budget)}, got {nu} x {nv} = {nu * nv}"
        )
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
    sag = ck.number(g.get("sag", 0.0), path + ".sag", limit=L.MAX_COORDINATE)
    a = np.linspace(-0.5, 0.5, nu)
    b = np.linspace(-0.5, 0.5, nv)
    A, B = np.meshgrid(a, b, indexing="ij")
    depth = sag * (1.0 - (2.0 * A) ** 2) * (1.0 - (2.0 * B) ** 2)
    nrm = np.cross(u, v)
    pts = c + (A * size[0])[..., None] * u + (B * size[1])[..., None] * v - depth[..., None] * nrm
    return _within(pts, path, ck)


def _generate(g, path, ck: _Checker, budget: int = L.MAX_CONTROL_POINTS) -> list:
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
            k = ck.integer(
                g["subdivide"], path + ".subdivide", ge=1, le=budget, what=_points_word(budget)
            )
            if k * (len(verts) - 1) + 1 > budget:  # before the points are made
                ck.fail(
                    path + ".subdivide",
                    f"at most {budget} {_points_word(budget)}, got {k} x {len(verts) - 1} "
                    f"segments + 1 = {k * (len(verts) - 1) + 1}",
                )
            f = np.arange(k) / k
            pts = [a + fi * (b - a) for a, b in zip(verts[:-1], verts[1:]) for fi in f]
            return np.vstack([pts, verts[-1:]]).tolist()
        if "n" not in g:
            if len(verts) > budget:
                ck.fail(
                    path + ".vertices", f"at most {budget} {_points_word(budget)}, got {len(verts)}"
                )
            return verts.tolist()
        n = ck.integer(g["n"], path + ".n", ge=2, le=budget, what=_points_word(budget))
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        u = np.linspace(0.0, cum[-1], n)
        pts = np.stack([np.interp(u, cum, verts[:, k]) for k in range(3)], axis=1)
        return pts.tolist()
    n = ck.integer(g["n"], path + ".n", ge=2, le=budget, what=_points_word(budget))
    if t == "line":
        a, b = vec("start", [0.0, 0.0, 0.0]), vec("end", [1.0, 0.0, 0.0])
        if np.allclose(a, b):
            ck.fail(path + ".end", "expected an end point different from start")
        return (a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)).tolist()
    c = vec("center", [0.0, 0.0, 0.0])
    r = ck.number(g["radius"], path + ".radius", gt=0.0, limit=L.MAX_COORDINATE)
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
        return _within(c + r * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v), path, ck)
    # helix around +z
    turns = ck.number(g["turns"], path + ".turns", gt=0.0)
    pitch = ck.number(g.get("pitch", 0.0), path + ".pitch")
    ang = np.linspace(0.0, 2 * np.pi * turns, n)
    pts = np.stack([r * np.cos(ang), r * np.sin(ang), pitch * ang / (2 * np.pi)], axis=1)
    return _within(c + pts, path, ck)
