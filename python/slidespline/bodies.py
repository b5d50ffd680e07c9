"""Body handles: curves and surfaces of a world (control points, velocities, evaluation)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

import numpy as np

from ._convert import ArrayLike, _array, _index, _number
from .shapes import Cloth, Springs

if TYPE_CHECKING:
    from .world import World


class _Body(ABC):
    """What curves and surfaces share: their world, id and physical parameters.

    What does not change after creation (kind, degrees, knots, sizes, mass, springs) and the
    parameters only this handle sets (stretch, bend, damping) are read from the engine once and
    kept; the state (control points, velocities) and derived values (length) are read each time.
    """

    _set_params_call = ""  # name of the engine call that sets stretch, bend and damping

    def __init__(self, world: World, ident: int, initial: np.ndarray) -> None:
        self._world = world
        self._id = ident
        self._initial_points = np.array(initial, dtype=np.float64)
        self._static = dict(self._info())

    @property
    def initial_control_points(self) -> np.ndarray:
        """The control points the body was created with: the rest shape of its springs or
        cloth (a copy)."""
        return self._initial_points.copy()

    @abstractmethod
    def _info(self) -> dict[str, Any]:
        """The engine's description of the body (kind, degree, parameters, ...)."""

    @property
    def world(self) -> World:
        """The world the body is in."""
        return self._world

    def _set_params(self, **kw: float) -> None:
        vals = {k: _number(k, kw.get(k, self._static[k])) for k in ("stretch", "bend", "damping")}
        set_params = getattr(self._world._core, self._set_params_call)
        set_params(self._id, vals["stretch"], vals["bend"], vals["damping"])  # validates
        self._static.update({k: float(v) for k, v in vals.items()})

    stretch = property(
        lambda self: self._static["stretch"],
        lambda self, v: self._set_params(stretch=v),
        doc="Weight of the first-derivative energy (½∫|P'|², membrane on surfaces).",
    )
    bend = property(
        lambda self: self._static["bend"],
        lambda self, v: self._set_params(bend=v),
        doc="Weight of the second-derivative energy (½∫|P''|², thin plate on surfaces).",
    )
    damping = property(
        lambda self: self._static["damping"],
        lambda self, v: self._set_params(damping=v),
        doc="γ of −γ M q̇.",
    )


class Curve(_Body):
    """A curve of a world. Control points and velocities are ``(n, 3)`` arrays."""

    _set_params_call = "set_curve_params"

    def _info(self) -> dict[str, Any]:
        return self._world._core.curve_info(self._id)

    @property
    def control_points(self) -> np.ndarray:
        """Control points ``q``, shape ``(n, 3)`` (a copy; assign to change)."""
        return self._world._core.curve_points(self._id)

    @control_points.setter
    def control_points(self, value: ArrayLike) -> None:
        arr = _array("control_points", value, (None, 3))
        self._world._core.set_curve_state(self._id, "control_points", arr)

    @property
    def velocities(self) -> np.ndarray:
        """Velocities ``q̇``, shape ``(n, 3)``."""
        return self._world._core.curve_velocities(self._id)

    @property
    def kinks(self) -> list[float]:
        """Parameters of the kink knots now (knots of multiplicity p that follow the rings with
        ``kink=True``, issue 15). The control points and velocities belong to the basis with
        these knots; assigning puts the knots there without moving the state (what a saved
        kinked state needs before its control points are read)."""
        return list(self._world._core.curve_kinks(self._id))

    @kinks.setter
    def kinks(self, value) -> None:
        self._world._core.set_curve_kinks(self._id, [float(v) for v in value])

    @velocities.setter
    def velocities(self, value: ArrayLike) -> None:
        arr = _array("velocities", value, (None, 3))
        self._world._core.set_curve_state(self._id, "velocities", arr)

    n = property(lambda self: self._static["n"], doc="Number of control points.")
    kind = property(lambda self: self._static["kind"], doc="Curve kind.")
    degree = property(lambda self: self._static["degree"], doc="Polynomial degree.")
    mass = property(lambda self: self._static["mass"], doc="Total mass (kg).")
    breaks = property(lambda self: np.array(self._static["breaks"]), doc="Span boundaries.")

    @property
    def knots(self) -> np.ndarray | None:
        """Knot vector rescaled to [0, 1] (B-splines), else None."""
        k = self._static["knots"]
        return None if k is None else np.array(k)

    @property
    def springs(self) -> Springs | None:
        """The discrete spring model, if any."""
        s = self._static["springs"]
        return None if s is None else Springs(*s)

    @property
    def material(self) -> dict[str, float] | None:
        """The physical material (``density`` kg/m, ``stretch_stiffness`` EA in N,
        ``bend_stiffness`` EI in N·m², ``radius`` m), or None for the paper's energies."""
        m = self._static["material"]
        keys = ("density", "stretch_stiffness", "bend_stiffness", "radius")
        return None if m is None else dict(zip(keys, m, strict=True))

    def evaluate(self, s: float | ArrayLike) -> np.ndarray:
        """Points ``P(s)``: ``(k, 3)`` for an array of ``k`` parameters, ``(3,)`` for a scalar."""
        return self.derivative(s, 0)

    def derivative(self, s: float | ArrayLike, order: int = 1) -> np.ndarray:
        """``d^order P / ds^order`` at ``s`` (same shapes as :meth:`evaluate`)."""
        scalar = np.ndim(s) == 0
        arr = _array("s", np.atleast_1d(s), (None,))
        out = self._world._core.curve_evaluate(self._id, arr, _index("order", order))
        return out[0] if scalar else out

    def length(self) -> float:
        """Arc length ``∫|P'| ds``."""
        return self._info()["length"]

    def __repr__(self) -> str:
        return f"Curve(#{self._id}, {self.kind}, n={self.n})"


class Surface(_Body):
    """A spline surface of a world. Control points and velocities are ``(nu, nv, 3)`` arrays."""

    _set_params_call = "set_surface_params"

    def _info(self) -> dict[str, Any]:
        return self._world._core.surface_info(self._id)

    @property
    def shape(self) -> tuple[int, int]:
        """``(nu, nv)``."""
        return tuple(self._static["shape"])

    @property
    def control_points(self) -> np.ndarray:
        """Control grid ``q``, shape ``(nu, nv, 3)`` (a copy; assign to change)."""
        nu, nv = self.shape
        return self._world._core.body_points(self._id).reshape(nu, nv, 3)

    @control_points.setter
    def control_points(self, value: ArrayLike) -> None:
        nu, nv = self.shape
        arr = _array("control_points", value, (nu, nv, 3)).reshape(nu * nv, 3)
        self._world._core.set_body_state(self._id, "control_points", arr)

    @property
    def velocities(self) -> np.ndarray:
        """Velocities, shape ``(nu, nv, 3)``."""
        nu, nv = self.shape
        return self._world._core.body_velocities(self._id).reshape(nu, nv, 3)

    @velocities.setter
    def velocities(self, value: ArrayLike) -> None:
        nu, nv = self.shape
        arr = _array("velocities", value, (nu, nv, 3)).reshape(nu * nv, 3)
        self._world._core.set_body_state(self._id, "velocities", arr)

    kind = property(lambda self: tuple(self._static["kind"]), doc="Kind per direction.")
    degree = property(lambda self: tuple(self._static["degree"]), doc="Degrees (du, dv).")
    mass = property(lambda self: self._static["mass"], doc="Total mass (kg).")

    @property
    def material(self) -> dict[str, float] | None:
        """The physical material (``density`` ρ kg/m², ``stretch_stiffness`` Y = E·t in N/m,
        ``poisson`` ν, ``bend_stiffness`` D in N·m, ``thickness`` m, and the ``rest_area`` m²),
        or None for the paper's energies."""
        m = self._static["material"]
        if m is None:
            return None
        keys = ("density", "stretch_stiffness", "poisson", "bend_stiffness", "thickness")
        return {**dict(zip(keys, m, strict=True)), "rest_area": self._static["rest_area"]}

    @property
    def knots(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Knot vectors ``(knots_u, knots_v)`` rescaled to [0, 1] (None for uniform kinds)."""
        return tuple(None if k is None else np.array(k) for k in self._static["knots"])

    @property
    def cloth(self) -> Cloth | None:
        """The cloth springs, if any."""
        c = self._static["cloth"]
        return None if c is None else Cloth(*c)

    def evaluate(self, uv: ArrayLike, du: int = 0, dv: int = 0) -> np.ndarray:
        """``∂^(du+dv) P / ∂u^du ∂v^dv`` at parameters ``uv``: ``(k, 2)`` → ``(k, 3)``,
        ``(2,)`` → ``(3,)``."""
        arr = np.asarray(uv, dtype=float)
        single = arr.ndim == 1
        a = _array("uv", np.atleast_2d(arr), (None, 2))
        out = self._world._core.surface_evaluate(self._id, a, _index("du", du), _index("dv", dv))
        return out[0] if single else out

    def normal(self, uv: ArrayLike) -> np.ndarray:
        """Unit normal ``P_u × P_v / |P_u × P_v|`` at ``uv`` (same shapes as :meth:`evaluate`)."""
        arr = np.asarray(uv, dtype=float)
        single = arr.ndim == 1
        out = self._world._core.surface_normal(
            self._id, _array("uv", np.atleast_2d(arr), (None, 2))
        )
        return out[0] if single else out

    def __repr__(self) -> str:
        nu, nv = self.shape
        return f"Surface(#{self._id}, {nu}×{nv})"


# ---- body arguments of constraints and probes ------------------------------------------------


def _curve(name: str, curve: Any) -> Curve:
    if not isinstance(curve, Curve):
        raise TypeError(
            f"{name}: expected a Curve (from world.add_curve), got {type(curve).__name__}"
        )
    return curve


def _body(name: str, body: Any) -> Curve | Surface:
    if not isinstance(body, (Curve, Surface)):
        raise TypeError(
            f"{name}: expected a Curve or a Surface (from world.add_curve / add_surface),"
            f" got {type(body).__name__}"
        )
    return body


def _uv(body: Any, s: Any, uv: Any, required: bool) -> tuple[float, float] | None:
    """The surface parameters of a point of ``body`` (None on a curve, where ``s`` is used)."""
    if isinstance(body, Surface):
        if s is not None:
            raise ValueError("s: a surface point is given by uv=(u, v), not s")
        if uv is None:
            if required:
                raise ValueError("uv: a point of a surface needs uv=(u, v)")
            return None
        a = _array("uv", uv, (2,))
        return (float(a[0]), float(a[1]))
    if uv is not None:
        raise ValueError("uv: a curve point is given by s, not uv")
    if s is None and required:
        raise ValueError("s: a point of a curve needs s")
    return None
