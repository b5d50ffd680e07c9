"""Shapes: curves and surfaces before they join a world (pure descriptions), and the
discrete spring models (Springs on curves, Cloth on surfaces)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._convert import ArrayLike, _array, _index


@dataclass(frozen=True)
class CurveShape:
    """A curve before it joins a world: kind, control points ``(n, 3)``, degree, knots."""

    kind: str
    points: np.ndarray
    degree: int = 3
    knots: np.ndarray | None = None


def bspline(points: ArrayLike, degree: int = 3, knots: ArrayLike | None = None) -> CurveShape:
    """Clamped B-spline of ``degree`` (>= 2) through control ``points`` ``(n, 3)``.

    ``knots`` (length ``n + degree + 1``, non-decreasing) gives a non-uniform
    curve; it is rescaled so that the domain is ``s ∈ [0, 1]``.

    Refused at once (ValueError naming the argument, the engine's wording): fewer than
    ``degree + 1`` points, a knot vector of another length. The degree's range (2..9) and the
    knots' order are the engine's checks, when the curve is added.
    """
    pts = _array("points", points, (None, 3))
    deg = _index("degree", degree)
    k = None if knots is None else _array("knots", knots, (None,))
    n = len(pts)
    if n < deg + 1:
        raise ValueError(
            f"points: a degree-{deg} B-spline needs at least {deg + 1} control points, got {n}"
        )
    if k is not None and len(k) != n + deg + 1:
        raise ValueError(f"knots: must have n + degree + 1 = {n + deg + 1} values, got {len(k)}")
    return CurveShape("bspline", pts, deg, k)


def _uniform_points(kind: str, points: ArrayLike) -> np.ndarray:
    """Control points of a uniform cubic curve: at least 4 (one span), checked at once."""
    pts = _array("points", points, (None, 3))
    if len(pts) < 4:
        raise ValueError(f"points: a {kind} curve needs at least 4 points, got {len(pts)}")
    return pts


def uniform_bspline(points: ArrayLike) -> CurveShape:
    """Unclamped uniform cubic B-spline on control ``points`` ``(n >= 4, 3)``."""
    return CurveShape("uniform_bspline", _uniform_points("uniform_bspline", points), 3)


def catmull_rom(points: ArrayLike) -> CurveShape:
    """Uniform Catmull–Rom spline: passes through ``points[1:-1]``; the ends are handles."""
    return CurveShape("catmull_rom", _uniform_points("catmull_rom", points), 3)


@dataclass(frozen=True)
class SurfaceShape:
    """A surface before it joins a world: a kind per direction, control grid ``(nu, nv, 3)``,
    degrees and optional knot vectors ``(knots_u, knots_v)``."""

    kinds: tuple[str, str]
    grid: np.ndarray
    degree: tuple[int, int] = (3, 3)
    knots: tuple[np.ndarray | None, np.ndarray | None] = (None, None)


def _grid(value: Any) -> np.ndarray:
    return _array("grid", value, (None, None, 3))


def bspline_surface(
    grid: ArrayLike,
    degree: tuple[int, int] | int = (3, 3),
    knots: tuple[ArrayLike | None, ArrayLike | None] | None = None,
) -> SurfaceShape:
    """Tensor-product clamped B-spline surface on the control ``grid`` ``(nu, nv, 3)``
    (paper §7); ``degree`` per direction, optional knot vectors ``(knots_u, knots_v)``."""
    g = _grid(grid)
    deg = (degree, degree) if isinstance(degree, (int, np.integer)) else tuple(degree)
    if len(deg) != 2:
        raise ValueError(f"degree: expected an int or a pair (du, dv), got {degree!r}")
    du, dv = _index("degree[0]", deg[0]), _index("degree[1]", deg[1])
    for n, d, along in ((g.shape[0], du, "u"), (g.shape[1], dv, "v")):
        if n < d + 1:
            raise ValueError(
                f"grid: a degree-{d} B-spline needs at least {d + 1} control points, got {n} "
                f"(along {along})"
            )
    ku, kv = (None, None) if knots is None else knots
    ku = None if ku is None else _array("knots[0]", ku, (None,))
    kv = None if kv is None else _array("knots[1]", kv, (None,))
    return SurfaceShape(("bspline", "bspline"), g, (du, dv), (ku, kv))


def uniform_bspline_surface(grid: ArrayLike) -> SurfaceShape:
    """Unclamped uniform bicubic B-spline surface on ``grid`` ``(nu >= 4, nv >= 4, 3)``."""
    return SurfaceShape(("uniform_bspline", "uniform_bspline"), _grid(grid), (3, 3))


def catmull_rom_surface(grid: ArrayLike) -> SurfaceShape:
    """Bicubic Catmull–Rom surface: interpolates the grid's interior points."""
    return SurfaceShape(("catmull_rom", "catmull_rom"), _grid(grid), (3, 3))


@dataclass(frozen=True)
class Cloth:
    """Cloth springs on a surface: structural (grid neighbours), shear (diagonals) and bending
    (every other sample) springs between ``samples`` points per span, N/m, rest lengths from
    the initial shape."""

    stretch: float = 0.0
    shear: float = 0.0
    bend: float = 0.0
    samples: int = 2


@dataclass(frozen=True)
class Springs:
    """The paper's discrete spring model: ``samples`` points per span, stretch springs
    between neighbours and bending springs every other sample (stiffness in N/m), rest
    lengths from the initial shape."""

    stretch: float = 0.0
    bend: float = 0.0
    samples: int = 3
