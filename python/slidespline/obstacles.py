"""Kinematic obstacles that curves rest on and wrap around, with Coulomb friction (issue 10).

``world.add(ss.Cylinder(center=..., axis=..., radius=..., length=..., friction=0.3))``. A curve
touches an obstacle where ``gap = φ(P(s)) − r = 0`` (``r`` the curve's ``radius``, 0 without a
material); the contact points are the closest points of each piece of each knot span (see
``docs/contact.md``). A surface touches it where ``gap = φ(P(u, v)) − t/2 = 0`` (``t`` its
``thickness``, 0 without a material), at the closest points of the pieces of each knot cell.
Every field (the pose included) can be set while the world runs; the obstacle then jumps there
(it has no velocity of its own). ``obstacle.contacts`` lists the live contacts of the last step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ._convert import _array, _number, _vec3

if TYPE_CHECKING:
    from .bodies import Curve, Surface
    from .world import World


@dataclass(frozen=True)
class Contact:
    """One live contact of the last step: the curve, the closest point's parameter ``s``, the
    point ``P(s)`` and the obstacle's outward ``normal`` there, the ``gap`` (m) at the start
    of the step, its ``mode`` (``"normal"``, ``"stick"`` or ``"slip"``), and the forces the
    obstacle applies to the curve (N): ``normal_force`` (scalar) and ``friction_force``.

    A surface's contact has ``curve=None``, ``surface`` the surface and ``uv`` its closest
    point's ``(u, v)`` (``s`` is then ``u``)."""

    curve: Curve | None
    s: float
    point: np.ndarray
    normal: np.ndarray
    gap: float
    mode: str
    normal_force: float
    friction_force: np.ndarray
    surface: Surface | None = None
    uv: tuple[float, float] | None = None


def _rotation(name: str, value: Any) -> tuple | None:
    if value is None:
        return None
    a = _array(name, value, (3, 3))
    return tuple(tuple(float(x) for x in row) for row in a)


_CONVERT = {"vec": _vec3, "num": _number, "rot": _rotation}


class Obstacle:
    """Base class: a shape (fields of the subclass) and ``friction`` μ ≥ 0."""

    _fields: ClassVar[tuple[tuple[str, str], ...]] = ()

    def __init__(self, friction: float = 0.0, **fields: Any) -> None:
        self._world: World | None = None
        self._id: int | None = None
        self._friction = _number("friction", friction)
        if self._friction < 0.0 or not np.isfinite(self._friction):
            raise ValueError(f"friction: must be a finite number >= 0, got {friction}")
        self._values: dict[str, Any] = {}
        for name, kind in self._fields:
            value = fields[name]
            if value is None and kind != "rot":
                raise ValueError(f"{name}: required")
            self._values[name] = _CONVERT[kind](name, value)

    def _shape(self, **override: Any) -> dict[str, Any]:
        d = {"kind": type(self).__name__, **self._values, **override}
        return d

    def _attach(self, core: Any) -> int:
        return core.add_obstacle(self._shape(), self._friction)

    def _set(self, name: str, kind: str, value: Any) -> None:
        v = _CONVERT[kind](name, value)
        if v is None and kind != "rot":
            raise ValueError(f"{name}: required")
        if self._world is not None:
            # The engine validates the whole shape; on error nothing changes.
            self._world._core.set_obstacle_shape(self._id, self._shape(**{name: v}))
        self._values[name] = v

    @property
    def kind(self) -> str:
        """The obstacle's class name."""
        return type(self).__name__

    @property
    def world(self) -> World | None:
        """The world it is in (None before ``world.add``)."""
        return self._world

    @property
    def friction(self) -> float:
        """Coulomb coefficient μ."""
        return self._friction

    @friction.setter
    def friction(self, value: float) -> None:
        mu = _number("friction", value)
        if self._world is not None:
            self._world._core.set_obstacle_friction(self._id, mu)
        elif mu < 0.0 or not np.isfinite(mu):
            raise ValueError(f"friction: must be a finite number >= 0, got {value}")
        self._friction = mu

    @property
    def contacts(self) -> list[Contact]:
        """Live contacts (pushing) of the last step."""
        if self._world is None:
            return []
        bodies = {b._id: b for b in self._world.bodies}
        out = []
        for c in self._world._core.contacts(self._id):
            body = bodies[c["curve"]]
            uv = c["uv"]
            out.append(
                Contact(
                    curve=body if uv is None else None,
                    s=c["s"],
                    point=np.array(c["point"]),
                    normal=np.array(c["normal"]),
                    gap=c["gap"],
                    mode=c["mode"],
                    normal_force=c["normal_force"],
                    friction_force=np.array(c["friction_force"]),
                    surface=None if uv is None else body,
                    uv=None if uv is None else (float(uv[0]), float(uv[1])),
                )
            )
        return out

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={v}" for k, v in self._values.items())
        return f"{self.kind}({fields}, friction={self._friction})"


def _field(name: str, kind: str, doc: str) -> property:
    def get(self: Obstacle) -> Any:
        v = self._values[name]
        return None if v is None else np.array(v)

    def put(self: Obstacle, value: Any) -> None:
        self._set(name, kind, value)

    return property(get, put, doc=doc)


class Plane(Obstacle):
    """The half-space below the plane through ``point`` with outward ``normal``."""

    _fields = (("point", "vec"), ("normal", "vec"))
    point = _field("point", "vec", "A point of the plane (m).")
    normal = _field("normal", "vec", "Outward normal (normalised by the engine).")

    def __init__(self, point: Any, normal: Any, friction: float = 0.0) -> None:
        super().__init__(friction, point=point, normal=normal)


class Sphere(Obstacle):
    """A ball of ``radius`` around ``center``."""

    _fields = (("center", "vec"), ("radius", "num"))
    center = _field("center", "vec", "Centre (m).")
    radius = _field("radius", "num", "Radius (m).")

    def __init__(self, center: Any, radius: float, friction: float = 0.0) -> None:
        super().__init__(friction, center=center, radius=radius)


class Cylinder(Obstacle):
    """A cylinder with flat caps: ``center``, unit ``axis``, ``radius``, ``length``."""

    _fields = (("center", "vec"), ("axis", "vec"), ("radius", "num"), ("length", "num"))
    center = _field("center", "vec", "Centre (m).")
    axis = _field("axis", "vec", "Axis (normalised by the engine).")
    radius = _field("radius", "num", "Radius (m).")
    length = _field("length", "num", "Length along the axis (m).")

    def __init__(
        self, center: Any, axis: Any, radius: float, length: float, friction: float = 0.0
    ) -> None:
        super().__init__(friction, center=center, axis=axis, radius=radius, length=length)


class Capsule(Obstacle):
    """The points within ``radius`` of the segment ``[a, b]``."""

    _fields = (("a", "vec"), ("b", "vec"), ("radius", "num"))
    a = _field("a", "vec", "One end of the segment (m).")
    b = _field("b", "vec", "The other end (m).")
    radius = _field("radius", "num", "Radius (m).")

    def __init__(self, a: Any, b: Any, radius: float, friction: float = 0.0) -> None:
        super().__init__(friction, a=a, b=b, radius=radius)


class Box(Obstacle):
    """A box: ``rotation`` (3×3, columns the box's axes; None: the world axes) times
    ``[-h, h]`` per axis (``half_extents``) plus ``center``."""

    _fields = (("center", "vec"), ("half_extents", "vec"), ("rotation", "rot"))
    center = _field("center", "vec", "Centre (m).")
    half_extents = _field("half_extents", "vec", "Half extents along the box's axes (m).")
    rotation = _field("rotation", "rot", "Rotation matrix (columns the box's axes), or None.")

    def __init__(
        self, center: Any, half_extents: Any, rotation: Any = None, friction: float = 0.0
    ) -> None:
        super().__init__(friction, center=center, half_extents=half_extents, rotation=rotation)


class Torus(Obstacle):
    """A torus around unit ``axis`` through ``center``: centre circle ``radius``, tube
    ``tube_radius``."""

    _fields = (("center", "vec"), ("axis", "vec"), ("radius", "num"), ("tube_radius", "num"))
    center = _field("center", "vec", "Centre (m).")
    axis = _field("axis", "vec", "Axis (normalised by the engine).")
    radius = _field("radius", "num", "Radius of the centre circle (m).")
    tube_radius = _field("tube_radius", "num", "Radius of the tube (m).")

    def __init__(
        self, center: Any, axis: Any, radius: float, tube_radius: float, friction: float = 0.0
    ) -> None:
        super().__init__(friction, center=center, axis=axis, radius=radius, tube_radius=tube_radius)
