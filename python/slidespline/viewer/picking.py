"""Picking: which curve point or control point a click ray in the 3-D view is nearest to.

A click gives a ray ``o + t d`` (t >= 0).  The distance of a point p to it is
``|r - max(r.d, 0) d|`` with ``r = p - o`` and ``|d| = 1``; the nearest curve point is found on
``CURVE_SAMPLES * 2`` samples of each curve, then refined on 41 samples between the neighbours of
the best one.  Surfaces are not picked.  Geometry only: what a click does is in ``app.py``.
"""

from __future__ import annotations

import math

import numpy as np

import slidespline as ss

CURVE_SAMPLES = 240  # samples per curve for picking (twice this many on the coarse pass)
PICK_RADIUS = 0.08  # a click farther than this fraction of the scene size hits empty space
CONTROL_RADIUS = 0.03  # ... and a control point is preferred within this fraction


def ray_distance(points: np.ndarray, origin, direction) -> np.ndarray:
    """Distance of each point to the ray ``origin + t * direction`` (t >= 0)."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    rel = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
    t = np.maximum(rel @ d, 0.0)
    return np.linalg.norm(rel - t[:, None] * d, axis=1)


def curves(scene) -> dict:
    """The scene's curve bodies (surfaces are not picked by clicks)."""
    return {name: b for name, b in scene.bodies.items() if isinstance(b, ss.Curve)}


def closest_curve_point(scene, origin, direction) -> tuple[str, float, float]:
    """(body name, s, distance) of the curve point nearest to a click ray."""
    s = np.linspace(0.0, 1.0, CURVE_SAMPLES * 2)
    best = ("", 0.0, math.inf)
    for name, curve in curves(scene).items():
        d = ray_distance(np.asarray(curve.evaluate(s)).reshape(-1, 3), origin, direction)
        i = int(np.argmin(d))
        if d[i] < best[2]:
            # refine between the neighbours of the best sample
            fine = np.linspace(s[max(i - 1, 0)], s[min(i + 1, len(s) - 1)], 41)
            df = ray_distance(np.asarray(curve.evaluate(fine)).reshape(-1, 3), origin, direction)
            j = int(np.argmin(df))
            best = (name, float(fine[j]), float(df[j]))
    return best


def closest_control_point(scene, origin, direction) -> tuple[str, int, float]:
    """(body name, index, distance) of the control point nearest to a click ray."""
    best = ("", 0, math.inf)
    for name, curve in curves(scene).items():
        d = ray_distance(np.asarray(curve.control_points), origin, direction)
        i = int(np.argmin(d))
        if d[i] < best[2]:
            best = (name, i, float(d[i]))
    return best


def pick(scene, origin, direction, size: float, *, control_points: bool) -> tuple:
    """What a click hits: ``("curve", body, s)``, ``("control", body, index)`` (only when
    ``control_points`` are shown) or ``("none", body, s)``; plus the distance / ``size``."""
    body, s, dist = closest_curve_point(scene, origin, direction)
    if dist > PICK_RADIUS * size:
        return ("none", body, s), dist / size
    if control_points:
        cbody, idx, cdist = closest_control_point(scene, origin, direction)
        if cdist < min(dist, CONTROL_RADIUS * size):
            return ("control", cbody, idx), dist / size
    return ("curve", body, s), dist / size


def nearest_curve_s(curve, point) -> float:
    """The s of the curve point nearest to ``point`` (the grab point a drag starts at):
    ``argmin |P(s) - p|`` on ``CURVE_SAMPLES * 2`` samples, refined on 41 samples between the
    neighbours of the best one."""
    p = np.asarray(point, dtype=float).reshape(3)
    s = np.linspace(0.0, 1.0, CURVE_SAMPLES * 2)
    d = np.linalg.norm(np.asarray(curve.evaluate(s)).reshape(-1, 3) - p, axis=1)
    i = int(np.argmin(d))
    fine = np.linspace(s[max(i - 1, 0)], s[min(i + 1, len(s) - 1)], 41)
    df = np.linalg.norm(np.asarray(curve.evaluate(fine)).reshape(-1, 3) - p, axis=1)
    return float(fine[int(np.argmin(df))])


def nearest_surface_uv(surface, point, m: int = 41) -> tuple[float, float]:
    """The (u, v) of the surface point nearest to ``point``: the best of an ``m x m`` grid,
    refined on an ``m x m`` grid spanning the neighbouring cells."""
    p = np.asarray(point, dtype=float).reshape(3)
    lo, hi = np.zeros(2), np.ones(2)
    best = (0.5, 0.5)
    for _ in range(2):
        gu, gv = np.linspace(lo[0], hi[0], m), np.linspace(lo[1], hi[1], m)
        U, V = np.meshgrid(gu, gv, indexing="ij")
        uv = np.stack([U.ravel(), V.ravel()], 1)
        d = np.linalg.norm(np.asarray(surface.evaluate(uv)).reshape(-1, 3) - p, axis=1)
        best = tuple(float(x) for x in uv[int(np.argmin(d))])
        step = (hi - lo) / (m - 1)
        lo, hi = np.maximum(np.array(best) - step, 0.0), np.minimum(np.array(best) + step, 1.0)
    return best
