"""Geometry shared by pictures: rings, scenery outlines, the points a frame shows, its bounds,
and the orthographic projection of the 2-D pictures. NumPy only; no drawing."""

from __future__ import annotations

import numpy as np

__all__ = [
    "Projection",
    "ring_points",
    "scenery_points",
    "frame_points",
    "bounds",
]

_AXIS = {"x": 0, "y": 1, "z": 2}


def ring_points(center, radius: float, normal, k: int = 64, *, closed: bool = True) -> np.ndarray:
    """``k`` points of the circle of ``radius`` around ``center`` perpendicular to ``normal``
    (the first point repeated at the end when ``closed``)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = a - n * (a @ n)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=closed)
    return np.asarray(center, dtype=float) + radius * (
        np.cos(t)[:, None] * u + np.sin(t)[:, None] * v
    )


def scenery_points(it: dict) -> np.ndarray:
    """Points that outline one scenery item (for bounds and line drawing)."""
    t = it["type"]
    if t == "ring":
        return ring_points(it["center"], it["radius"], it.get("normal", [0, 0, 1]))
    if t == "sphere":
        c = np.asarray(it["center"], dtype=float)
        return np.stack([c - it["radius"], c + it["radius"]])
    if t == "segment":
        return np.array([it["start"], it["end"]], dtype=float)
    if t == "stake":
        base = np.asarray(it["base"], dtype=float)
        return np.stack([base, base + [0.0, 0.0, it["height"]]])
    return np.asarray(it["points"], dtype=float)


def frame_points(frame: dict) -> np.ndarray:
    """Every point a captured frame shows, ``(k, 3)``: curve samples and control points, surface
    meshes and control nets, markers, probes and scenery."""
    pts = []
    for c in frame["curves"]:
        pts += [c["samples"], c["control"]]
    for sf in frame.get("surfaces", []):
        pts += [sf["mesh"].reshape(-1, 3), sf["control"].reshape(-1, 3)]
    for m in frame["markers"]:
        pts.append(m["pos"][None])
    for p in frame["probes"]:
        pts += [p["from"][None], p["to"][None]]
    for it in frame["scenery"]:
        pts.append(scenery_points(it))
    return np.concatenate(pts) if pts else np.zeros((1, 3))


def bounds(frames) -> tuple[np.ndarray, float]:
    """Centre and size (largest extent, at least 1 mm) of what one frame or frames show."""
    frames = [frames] if isinstance(frames, dict) else list(frames)
    allp = np.concatenate([frame_points(f) for f in frames])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return 0.5 * (lo + hi), float(max(np.max(hi - lo), 1e-3))


class Projection:
    """Orthographic projection onto a plane: screen x = p . right, screen y = p . up."""

    def __init__(self, right, up):
        r = np.asarray(right, dtype=float)
        u = np.asarray(up, dtype=float)
        r = r / np.linalg.norm(r)
        u = u - r * (u @ r)
        self.right, self.up = r, u / np.linalg.norm(u)

    @classmethod
    def for_scene(cls, view: dict, gravity, points) -> Projection:
        """The ``[view]`` projection, or the axis plane that shows ``points`` best (the
        smallest extent is dropped, gravity points down the screen when it can)."""
        if "right" in view:
            return cls(view["right"], view["up"])
        plane = view.get("plane", "auto")
        if plane == "auto":
            pts = np.asarray(points, dtype=float).reshape(-1, 3)
            ext = np.ptp(pts, axis=0) if len(pts) else np.ones(3)
            g = np.asarray(gravity, dtype=float)
            drop = int(np.argmin(ext + 1e-12 * np.arange(3)))  # ties: drop x last
            keep = [k for k in range(3) if k != drop]
            gk = int(np.argmax(np.abs(g))) if np.any(g) else None
            up_axis = gk if gk in keep else keep[1]
            right_axis = keep[0] if keep[0] != up_axis else keep[1]
            plane = "xyz"[right_axis] + "xyz"[up_axis]
        e = np.eye(3)
        return cls(e[_AXIS[plane[0]]], e[_AXIS[plane[1]]])

    def __call__(self, p) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        return np.stack([p @ self.right, p @ self.up], axis=-1)

    @property
    def normal(self) -> np.ndarray:
        return np.cross(self.right, self.up)
