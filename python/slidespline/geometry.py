"""Geometry shared by pictures: rings, scenery outlines, the points a frame shows, its bounds,
and the orthographic projection of the 2-D pictures. NumPy only; no drawing."""

from __future__ import annotations

import numpy as np

__all__ = [
    "Projection",
    "ring_points",
    "scenery_points",
    "obstacle_points",
    "convex_hull",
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


def _frame_of(axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A unit ``axis`` and two unit vectors perpendicular to it and to each other."""
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = a - n * (a @ n)
    u /= np.linalg.norm(u)
    return n, u, np.cross(n, u)


def obstacle_points(o: dict, k: int = 48) -> np.ndarray:
    """Points on the surface of an obstacle (a captured ``frame["obstacle_shapes"]`` item; the
    viewer keeps its own ``frame["obstacles"]``), enough
    that the convex hull of their projection is its outline (a Plane has none: it is
    unbounded)."""
    t = o["type"]
    if t == "Plane":
        return np.zeros((0, 3))
    ang = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    if t in ("Sphere", "Capsule"):
        # three great circles per ball: the outline of a ball seen from any axis direction is
        # within 1 - cos(pi / k) of their hull
        ends = [o["center"]] if t == "Sphere" else [o["a"], o["b"]]
        r = o["radius"]
        pts = []
        for c in ends:
            for ax in np.eye(3):
                pts.append(ring_points(c, r, ax, k, closed=False))
            pts.append(np.asarray(c, dtype=float) + r * _fibonacci(4 * k))
        return np.concatenate(pts)
    if t == "Cylinder":
        n, _, _ = _frame_of(o["axis"])
        c = np.asarray(o["center"], dtype=float)
        h = 0.5 * o["length"] * n
        return np.concatenate(
            [ring_points(c + h, o["radius"], n, k), ring_points(c - h, o["radius"], n, k)]
        )
    if t == "Box":
        rot = np.eye(3) if o.get("rotation") is None else np.asarray(o["rotation"], dtype=float)
        he = np.asarray(o["half_extents"], dtype=float)
        corners = np.array([[i, j, m] for i in (-1, 1) for j in (-1, 1) for m in (-1, 1)])
        return np.asarray(o["center"], dtype=float) + (corners * he) @ rot.T
    if t == "Torus":
        n, u, v = _frame_of(o["axis"])
        c = np.asarray(o["center"], dtype=float)
        pts = []
        for a in ang:
            radial = np.cos(a) * u + np.sin(a) * v
            ring = c + o["radius"] * radial
            for ax in (n, radial, np.cross(n, radial)):
                pts.append(ring_points(ring, o["tube_radius"], ax, k // 2, closed=False))
        return np.concatenate(pts)
    raise ValueError(f"obstacle_points: unknown obstacle type {t!r}")


def _fibonacci(m: int) -> np.ndarray:
    """``m`` unit vectors spread evenly over the sphere (Fibonacci lattice)."""
    i = np.arange(m) + 0.5
    z = 1.0 - 2.0 * i / m
    phi = np.pi * (1.0 + 5.0**0.5) * i
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def convex_hull(xy: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(np.asarray(xy, dtype=float), 12))))
    if len(pts) < 3:
        return np.asarray(pts, dtype=float).reshape(-1, 2)

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0:
                    break
                out.pop()
            out.append(p)
        return out[:-1]

    return np.asarray(half(pts) + half(pts[::-1]), dtype=float)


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
    for o in frame.get("obstacle_shapes", []):
        pts.append(obstacle_points(o))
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
