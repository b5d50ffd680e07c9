"""Handles over the native engine: shapes, the world, curves, constraints, probes.

Nothing here computes physics: every property reads or writes the Rust engine
(``slidespline._core``), which validates its input and leaves the world unchanged
when it refuses.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from . import _core

ArrayLike = Union[Sequence[float], np.ndarray]

__all__ = [
    "uniform_bspline_surface",
    "catmull_rom_surface",
    "bspline_surface",
    "SutureNormal",
    "Suture",
    "SurfaceShape",
    "Surface",
    "Link",
    "Cloth",
    "ConflictWarning",
    "Constraint",
    "Curve",
    "CurveShape",
    "CurvatureSliding",
    "DoubleSliding",
    "FixedControlPoint",
    "FixedPoint",
    "Probe",
    "RunningKnot",
    "SlidingPoint",
    "Springs",
    "TangentSliding",
    "World",
    "bspline",
    "catmull_rom",
    "uniform_bspline",
]


class ConflictWarning(UserWarning):
    """Constraints that cannot all hold at once (redundant with different targets)."""


# ---- argument conversion (names the argument, never a raw NumPy error) -----------------------


def _array(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` (None = any length), else TypeError/ValueError."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{name}: expected an array of numbers, got {type(value).__name__}"
        ) from exc
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (no NaN or inf)")
    return np.ascontiguousarray(arr)


def _vec3(name: str, value: Any) -> tuple[float, float, float] | None:
    if value is None:
        return None
    a = _array(name, value, (3,))
    return (float(a[0]), float(a[1]), float(a[2]))


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name}: expected a number, got {type(value).__name__}")
    return float(value)


def _opt_number(name: str, value: Any) -> float | None:
    return None if value is None else _number(name, value)


def _spring_fields(name: str, springs: Any, stiffnesses: tuple[str, ...]) -> tuple | None:
    """``(stiffness..., samples)`` of a Springs or Cloth description, each field checked."""
    if springs is None:
        return None
    values = tuple(_number(f"{name}.{k}", getattr(springs, k)) for k in stiffnesses)
    return (*values, _index(f"{name}.samples", springs.samples))


def _index(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if value < 0:
        raise ValueError(f"{name}: must be >= 0, got {value}")
    return int(value)


# ---- shapes -------------------------------------------------------------------------------------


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
    """
    pts = _array("points", points, (None, 3))
    deg = _index("degree", degree)
    k = None if knots is None else _array("knots", knots, (None,))
    return CurveShape("bspline", pts, deg, k)


def uniform_bspline(points: ArrayLike) -> CurveShape:
    """Unclamped uniform cubic B-spline on control ``points`` ``(n >= 4, 3)``."""
    return CurveShape("uniform_bspline", _array("points", points, (None, 3)), 3)


def catmull_rom(points: ArrayLike) -> CurveShape:
    """Uniform Catmull–Rom spline: passes through ``points[1:-1]``; the ends are handles."""
    return CurveShape("catmull_rom", _array("points", points, (None, 3)), 3)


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


# ---- world --------------------------------------------------------------------------------------


class World:
    """Bodies, constraints and probes stepped together by semi-implicit Euler.

    ``solver``: ``"epsilon"`` (paper eq. 13, the default) or ``"exact"`` (system 12).
    ``epsilon``: dimensionless inertia of the free parameters (relative to the
    constrained point's effective mass); ``tau``: Baumgarte time constant in seconds,
    ``None`` for ``2 * timestep`` (stable with this integrator; see DESIGN §2).
    """

    def __init__(
        self,
        timestep: float = 1e-3,
        gravity: ArrayLike = (0.0, 0.0, -9.81),
        solver: str = "epsilon",
        epsilon: float = _core.DEFAULT_EPSILON,
        tau: float | None = None,
    ) -> None:
        if not isinstance(solver, str):
            raise TypeError(f"solver: expected a string, got {type(solver).__name__}")
        self._core = _core.World(
            _number("timestep", timestep),
            _vec3("gravity", gravity),
            solver,
            _number("epsilon", epsilon),
            _opt_number("tau", tau),
        )
        self._curves: list[Curve] = []
        self._surfaces: list[Surface] = []
        self._constraints: dict[int, Constraint] = {}
        self._probes: dict[int, Probe] = {}
        self._warned_conflict = False
        self._tau_given = tau is not None  # False: tau follows 2 * timestep

    # settings
    timestep = property(
        lambda self: self._core.timestep,
        lambda self, v: setattr(self._core, "timestep", _number("timestep", v)),
        doc="Time step h (s).",
    )
    gravity = property(
        lambda self: np.array(self._core.gravity),
        lambda self, v: setattr(self._core, "gravity", _vec3("gravity", v)),
        doc="Gravity (m/s²), shape (3,).",
    )
    solver = property(
        lambda self: self._core.solver,
        lambda self, v: setattr(self._core, "solver", v),
        doc='"epsilon" or "exact".',
    )
    linear_solver = property(
        lambda self: self._core.linear_solver,
        lambda self, v: setattr(self._core, "linear_solver", v),
        doc='How the constraint system is factored: "auto", "schur" or "kkt".',
    )
    epsilon = property(
        lambda self: self._core.epsilon,
        lambda self, v: setattr(self._core, "epsilon", _number("epsilon", v)),
        doc="Dimensionless inertia of the free parameters (eq. 13).",
    )

    @property
    def tau(self) -> float:
        """Baumgarte time constant τ (s); assign ``None`` to follow ``2 * timestep``."""
        return self._core.tau

    @tau.setter
    def tau(self, value: float | None) -> None:
        self._core.set_tau(_opt_number("tau", value))
        self._tau_given = value is not None

    @property
    def tau_follows_timestep(self) -> bool:
        """True while ``tau`` is the engine default ``2 * timestep`` (never assigned)."""
        return not self._tau_given

    @property
    def time(self) -> float:
        """Simulated time (s); assignable (the clock only, e.g. when a saved scene is loaded)."""
        return self._core.time

    @time.setter
    def time(self, value: float) -> None:
        self._core.time = _number("time", value)

    @property
    def curves(self) -> list[Curve]:
        """The curves, in the order they were added."""
        return list(self._curves)

    @property
    def bodies(self) -> list[Curve | Surface]:
        """Curves and surfaces together, in the order they were added."""
        return sorted(self._curves + self._surfaces, key=lambda b: b._id)

    @property
    def constraints(self) -> list[Constraint]:
        """The constraints in the world."""
        return list(self._constraints.values())

    @property
    def probes(self) -> list[Probe]:
        """The probes in the world."""
        return list(self._probes.values())

    @property
    def max_residual(self) -> float:
        """Largest ``|g|`` over the active constraints."""
        return self._core.max_residual

    @property
    def conflict(self) -> bool:
        """True if the last step could not satisfy all constraints at once."""
        return bool(self._core.conflicts)

    @property
    def conflicting(self) -> list[Constraint]:
        """The constraints in conflict at the last step."""
        return [self._constraints[i] for i in self._core.conflicts if i in self._constraints]

    # bodies
    def add_curve(
        self,
        shape: CurveShape,
        mass: float,
        stretch: float = 0.0,
        bend: float = 0.0,
        damping: float = 0.0,
        springs: Springs | None = None,
    ) -> Curve:
        """Add a curve of total ``mass`` (kg) with energy ``½·stretch·∫|P'|² + ½·bend·∫|P''|²``,
        damping ``−damping·M·q̇`` and optional discrete ``springs``."""
        if not isinstance(shape, CurveShape):
            raise TypeError(
                "shape: expected a CurveShape (ss.bspline, ss.uniform_bspline or ss.catmull_rom),"
                f" got {type(shape).__name__}"
            )
        if springs is not None and not isinstance(springs, Springs):
            raise TypeError(f"springs: expected ss.Springs, got {type(springs).__name__}")
        sp = _spring_fields("springs", springs, ("stretch", "bend"))
        cid = self._core.add_curve(
            shape.kind,
            shape.points,
            shape.degree,
            shape.knots,
            _number("mass", mass),
            _number("stretch", stretch),
            _number("bend", bend),
            _number("damping", damping),
            sp,
        )
        curve = Curve(self, cid, shape.points)
        self._curves.append(curve)
        return curve

    def add_surface(
        self,
        shape: SurfaceShape,
        mass: float,
        stretch: float = 0.0,
        bend: float = 0.0,
        damping: float = 0.0,
        cloth: Cloth | None = None,
    ) -> Surface:
        """Add a surface of total ``mass`` with membrane energy ``½·stretch·∫∫|P_u|²+|P_v|²``,
        thin-plate energy ``½·bend·∫∫|P_uu|²+2|P_uv|²+|P_vv|²``, damping and optional cloth
        springs."""
        if not isinstance(shape, SurfaceShape):
            raise TypeError(
                "shape: expected a SurfaceShape (ss.bspline_surface, ss.uniform_bspline_surface,"
                f" ss.catmull_rom_surface), got {type(shape).__name__}"
            )
        if cloth is not None and not isinstance(cloth, Cloth):
            raise TypeError(f"cloth: expected ss.Cloth, got {type(cloth).__name__}")
        cl = _spring_fields("cloth", cloth, ("stretch", "shear", "bend"))
        nu, nv, _ = shape.grid.shape
        sid = self._core.add_surface(
            shape.kinds,
            np.ascontiguousarray(shape.grid.reshape(nu * nv, 3)),
            nu,
            nv,
            shape.degree,
            shape.knots,
            _number("mass", mass),
            _number("stretch", stretch),
            _number("bend", bend),
            _number("damping", damping),
            cl,
        )
        surface = Surface(self, sid, shape.grid)
        self._surfaces.append(surface)
        return surface

    @property
    def surfaces(self) -> list[Surface]:
        """The surfaces, in the order they were added."""
        return list(self._surfaces)

    # constraints and probes
    def add(self, item: Constraint | Probe) -> Any:
        """Add a constraint or a probe; returns the same handle, now bound to this world."""
        if not isinstance(item, (Constraint, Probe)):
            raise TypeError(f"expected a constraint or a probe, got {type(item).__name__}")
        if item._world is not None:
            raise ValueError(f"this {type(item).__name__} is already in a world")
        item._check_world(self)
        ident = item._attach(self._core)
        item._world, item._id = self, ident
        (self._probes if isinstance(item, Probe) else self._constraints)[ident] = item
        return item

    def remove(self, item: Constraint | Probe) -> None:
        """Take a constraint or probe out of the world."""
        if not isinstance(item, (Constraint, Probe)) or item._world is not self:
            raise ValueError("remove: this constraint or probe is not in this world")
        frozen = item._info()  # its last state, kept on the unbound handle
        if isinstance(item, Probe):
            self._core.remove_probe(item._id)
            del self._probes[item._id]
        else:
            self._core.remove_constraint(item._id)
            del self._constraints[item._id]
        item._detach(frozen)

    # dynamics
    def step(self, n: int = 1) -> None:
        """Run ``n`` steps in native code. On a non-finite state the world is rolled back to
        before the failing step and RuntimeError is raised.

        The GIL is released while the engine steps, so other Python threads keep running;
        they must not touch this world until ``step`` returns (guard it with a lock, as the
        viewer does), or the engine refuses with RuntimeError "Already mutably borrowed"."""
        self._core.step(_index("n", n))
        if self._core.conflicts:
            if not self._warned_conflict:
                names = ", ".join(repr(c) for c in self.conflicting)
                warnings.warn(
                    f"constraints in conflict (cannot all hold): {names}; the solve stays finite"
                    " (least-squares compromise)",
                    ConflictWarning,
                    stacklevel=2,
                )
                self._warned_conflict = True
        else:
            self._warned_conflict = False

    def energy(self) -> float:
        """Kinetic + potential energy (gravity, elastic, springs, probes), J."""
        return self._core.energy()

    def energies(self) -> dict[str, float]:
        """The terms of :meth:`energy`: kinetic, gravity, elastic, springs, probe."""
        return dict(self._core.energies())

    def snapshot(self) -> Any:
        """The full mutable state (control points, velocities, free parameters, time)."""
        return self._core.snapshot()

    def restore(self, snapshot: Any) -> None:
        """Put back a state from :meth:`snapshot` of this world."""
        if not isinstance(snapshot, _core.Snapshot):
            raise TypeError(f"snapshot: expected a World.snapshot(), got {type(snapshot).__name__}")
        self._core.restore(snapshot)

    def __repr__(self) -> str:
        return (
            f"World(t={self.time:.4g}, curves={len(self._curves)},"
            f" constraints={len(self._constraints)}, solver={self.solver!r})"
        )


class _Body(ABC):
    """What curves and surfaces share: their world, id and physical parameters."""

    _set_params_call = ""  # name of the engine call that sets stretch, bend and damping

    def __init__(self, world: World, ident: int, initial: np.ndarray) -> None:
        self._world = world
        self._id = ident
        self._initial_points = np.array(initial, dtype=np.float64)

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
        info = self._info()
        vals = {k: _number(k, kw.get(k, info[k])) for k in ("stretch", "bend", "damping")}
        set_params = getattr(self._world._core, self._set_params_call)
        set_params(self._id, vals["stretch"], vals["bend"], vals["damping"])

    stretch = property(
        lambda self: self._info()["stretch"],
        lambda self, v: self._set_params(stretch=v),
        doc="Weight of the first-derivative energy (½∫|P'|², membrane on surfaces).",
    )
    bend = property(
        lambda self: self._info()["bend"],
        lambda self, v: self._set_params(bend=v),
        doc="Weight of the second-derivative energy (½∫|P''|², thin plate on surfaces).",
    )
    damping = property(
        lambda self: self._info()["damping"],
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

    @velocities.setter
    def velocities(self, value: ArrayLike) -> None:
        arr = _array("velocities", value, (None, 3))
        self._world._core.set_curve_state(self._id, "velocities", arr)

    n = property(lambda self: self._info()["n"], doc="Number of control points.")
    kind = property(lambda self: self._info()["kind"], doc="Curve kind.")
    degree = property(lambda self: self._info()["degree"], doc="Polynomial degree.")
    mass = property(lambda self: self._info()["mass"], doc="Total mass (kg).")
    breaks = property(lambda self: np.array(self._info()["breaks"]), doc="Span boundaries.")

    @property
    def knots(self) -> np.ndarray | None:
        """Knot vector rescaled to [0, 1] (B-splines), else None."""
        k = self._info()["knots"]
        return None if k is None else np.array(k)

    @property
    def springs(self) -> Springs | None:
        """The discrete spring model, if any."""
        s = self._info()["springs"]
        return None if s is None else Springs(*s)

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
        return tuple(self._info()["shape"])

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

    kind = property(lambda self: tuple(self._info()["kind"]), doc="Kind per direction.")
    degree = property(lambda self: tuple(self._info()["degree"]), doc="Degrees (du, dv).")
    mass = property(lambda self: self._info()["mass"], doc="Total mass (kg).")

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


# ---- constraints --------------------------------------------------------------------------------


class Constraint(ABC):
    """Base of all constraints: create one unbound, then ``world.add(c)``."""

    _target_name = "target"

    def __init__(self) -> None:
        self._world: World | None = None
        self._id: int | None = None

    def _bodies(self) -> list[Curve]:
        return []

    def _check_world(self, world: World) -> None:
        for body in self._bodies():
            if body._world is not world:
                raise ValueError(f"{type(self).__name__}: its curve belongs to another world")

    @abstractmethod
    def _attach(self, core: Any) -> int:
        """Create the constraint in the engine ``core``; returns its id."""

    def _detach(self, info: dict[str, Any]) -> None:
        self._frozen = {**info, "active": False}
        self._world, self._id = None, None

    def _info(self) -> dict[str, Any]:
        if self._world is None:
            return getattr(self, "_frozen", {})
        return self._world._core.constraint_info(self._id)

    @property
    def kind(self) -> str:
        """The constraint's class name."""
        return type(self).__name__

    @property
    def world(self) -> World | None:
        """The world it is in, or None."""
        return self._world

    @property
    def active(self) -> bool:
        """Whether it takes part in the solve (enabled and inside [0, 1]). Assignable."""
        return bool(self._info().get("active", False))

    @active.setter
    def active(self, value: bool) -> None:
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"active: expected a bool, got {type(value).__name__}")
        self._require_world("active")
        self._world._core.set_active(self._id, bool(value))

    @property
    def residual(self) -> float:
        """``|g|`` now (m, or m per unit s for tangent rows)."""
        return float(self._info().get("residual", float("nan")))

    @property
    def conflict(self) -> bool:
        """Whether this constraint was in conflict at the last step."""
        return bool(self._info().get("conflict", False))

    def _require_world(self, what: str) -> None:
        if self._world is None:
            raise ValueError(f"{what}: add the {self.kind} to a world first")

    def __repr__(self) -> str:
        where = f"#{self._id}" if self._id is not None else "unbound"
        return f"{self.kind}({where})"


class _Targeted(Constraint):
    """A constraint with a movable target (direct edition, paper fig. 4)."""

    @property
    def target(self) -> np.ndarray | None:
        """Target point (world frame); assign to move it."""
        if self._world is None:
            return None if self._target is None else np.array(self._target)
        t = self._info()["target"]
        return None if t is None else np.array(t)

    @target.setter
    def target(self, value: ArrayLike) -> None:
        v = _vec3(self._target_name, value)
        if self._world is None:
            self._target = v
        else:
            self._world._core.set_target(self._id, v)


class _Sliding(Constraint):
    """A constraint with free parameters."""

    @property
    def on_exit(self) -> str:
        """ "release" or "clamp": what happens when a free parameter reaches 0 or 1."""
        return self._on_exit

    def _free(self) -> list[float]:
        if self._world is None:
            frozen = getattr(self, "_frozen", None)
            return list(frozen["s"]) if frozen else list(self._initial)
        return list(self._info()["s"])

    @property
    def free_parameters(self) -> list[float]:
        """Current values of the free parameters this constraint owns (s, or u, v, ...)."""
        return self._free()

    @property
    def free_velocities(self) -> list[float]:
        """Their rates ``ṡ`` (zeros while unbound)."""
        if self._world is None:
            frozen = getattr(self, "_frozen", None)
            return list(frozen["s_velocity"]) if frozen else [0.0] * len(self._initial)
        return list(self._info()["s_velocity"])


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


def _axes(axes: Any) -> str:
    if not isinstance(axes, str):
        raise TypeError(f"axes: expected a string such as 'xyz' or 'z', got {type(axes).__name__}")
    return axes


def _on_exit(value: Any) -> str:
    if value not in ("release", "clamp"):
        raise ValueError(f'on_exit: must be "release" or "clamp", got {value!r}')
    return value


class FixedPoint(_Targeted):
    """``P(s) = target`` on ``axes`` (paper §3.2); on a surface ``P(u, v) = target`` with
    ``uv=(u, v)``. ``target`` defaults to where the point is now."""

    def __init__(
        self,
        curve: Curve | Surface,
        s: float | None = None,
        target: ArrayLike | None = None,
        axes: str = "xyz",
        uv: ArrayLike | None = None,
    ):
        super().__init__()
        self.curve = _body("curve", curve)
        self.uv_fixed = _uv(self.curve, s, uv, required=True)
        self.s_fixed = None if self.uv_fixed is not None else _number("s", s)
        self._target = _vec3("target", target)
        self.axes = _axes(axes)

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        if self.uv_fixed is not None:
            return core.add_surface_fixed_point(
                self.curve._id, self.uv_fixed, self._target, self.axes
            )
        return core.add_fixed_point(self.curve._id, self.s_fixed, self._target, self.axes)

    @property
    def uv(self) -> tuple[float, float] | None:
        """The surface parameters held (None on a curve)."""
        return self.uv_fixed

    @property
    def s(self) -> float:
        """The curve parameter held."""
        return self.s_fixed


class FixedControlPoint(_Targeted):
    """``q_index = target`` on ``axes``. ``target`` defaults to the control point now."""

    def __init__(
        self, curve: Curve, index: int, target: ArrayLike | None = None, axes: str = "xyz"
    ):
        super().__init__()
        self.curve = _curve("curve", curve)
        self.index = _index("index", index)
        self._target = _vec3("target", target)
        self.axes = _axes(axes)

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        return core.add_fixed_control_point(self.curve._id, self.index, self._target, self.axes)


class SlidingPoint(_Targeted, _Sliding):
    """The curve passes through ``target`` at a free parameter ``s(t)`` (paper eq. 7–13).

    ``s=None`` starts at the curve point closest to ``target``; ``target=None`` uses ``P(s)``.
    """

    def __init__(
        self,
        curve: Curve | Surface,
        target: ArrayLike | None = None,
        s: float | None = None,
        on_exit: str = "release",
        uv: ArrayLike | None = None,
    ):
        super().__init__()
        self.curve = _body("curve", curve)
        self._target = _vec3("target", target)
        start = _uv(self.curve, s, uv, required=False)
        if isinstance(self.curve, Surface):
            self._initial = [] if start is None else list(start)
        else:
            self._initial = [] if s is None else [_number("s", s)]
        if not self._initial and target is None:
            raise ValueError("target: a SlidingPoint needs a target or a starting parameter")
        self._on_exit = _on_exit(on_exit)

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        if isinstance(self.curve, Surface):
            uv = tuple(self._initial) if self._initial else None
            return core.add_surface_sliding_point(self.curve._id, uv, self._target, self._on_exit)
        s = self._initial[0] if self._initial else None
        return core.add_sliding_point(self.curve._id, s, self._target, self._on_exit)

    @property
    def uv(self) -> tuple[float, float] | None:
        """The free surface parameters ``(u(t), v(t))`` (None on a curve)."""
        if not isinstance(self.curve, Surface):
            return None
        f = self._free()
        return (f[0], f[1]) if f else None

    @property
    def s(self) -> float | None:
        """The free parameter ``s(t)``; assign to move the slide point along the curve."""
        f = self._free()
        return f[0] if f else None

    @s.setter
    def s(self, value: float) -> None:
        self._require_world("s")
        self._world._core.set_free_value(self._id, 0, _number("s", value))


class RunningKnot(_Sliding):
    """Slipknot (paper §6, fig. 3): ``P(s(t)) = P(anchor)``; ``s`` is free, ``anchor`` fixed."""

    def __init__(self, curve: Curve, s: float, anchor: float, on_exit: str = "release"):
        super().__init__()
        self.curve = _curve("curve", curve)
        self._initial = [_number("s", s)]
        self.anchor = _number("anchor", anchor)
        self._on_exit = _on_exit(on_exit)

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        return core.add_running_knot(self.curve._id, self._initial[0], self.anchor, self._on_exit)

    @property
    def s(self) -> float:
        """The free parameter of the knot."""
        return self._free()[0]


class DoubleSliding(_Sliding):
    """``P(s1(t)) = P(s2(t))`` with both parameters free (paper §6)."""

    def __init__(self, curve: Curve, s1: float, s2: float, on_exit: str = "release"):
        super().__init__()
        self.curve = _curve("curve", curve)
        self._initial = [_number("s1", s1), _number("s2", s2)]
        self._on_exit = _on_exit(on_exit)

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        return core.add_double_sliding(self.curve._id, *self._initial, self._on_exit)

    s1 = property(lambda self: self._free()[0], doc="First free parameter.")
    s2 = property(lambda self: self._free()[1], doc="Second free parameter.")


def _shared(name: str, sliding: Any) -> Constraint:
    if not isinstance(sliding, (SlidingPoint, RunningKnot)):
        raise TypeError(
            f"{name}: expected a SlidingPoint or RunningKnot whose free parameter is shared,"
            f" got {type(sliding).__name__}"
        )
    return sliding


class TangentSliding(_Targeted):
    """``P'(s) = tangent`` at the free ``s`` of ``sliding`` (paper §6); with
    ``direction_only=True``, ``P'(s) ∥ tangent`` (two rows perpendicular to it)."""

    _target_name = "tangent"

    def __init__(
        self, sliding: Constraint, tangent: ArrayLike | None = None, direction_only: bool = False
    ):
        super().__init__()
        self.sliding = _shared("sliding", sliding)
        self._target = _vec3("tangent", tangent)
        self.direction_only = bool(direction_only)

    def _bodies(self) -> list[Curve]:
        return [self.sliding.curve]

    def _check_world(self, world: World) -> None:
        if self.sliding._world is not world:
            raise ValueError("sliding: add the sliding constraint to this world first")

    def _attach(self, core: Any) -> int:
        return core.add_tangent_sliding(self.sliding._id, self._target, self.direction_only)

    tangent = _Targeted.target
    s = property(lambda self: self.sliding.s, doc="The shared free parameter.")


class CurvatureSliding(_Targeted):
    """``P''(s) = curvature`` at the free ``s`` of ``sliding`` (paper §6)."""

    _target_name = "curvature"

    def __init__(self, sliding: Constraint, curvature: ArrayLike | None = None):
        super().__init__()
        self.sliding = _shared("sliding", sliding)
        self._target = _vec3("curvature", curvature)

    def _bodies(self) -> list[Curve]:
        return [self.sliding.curve]

    def _check_world(self, world: World) -> None:
        if self.sliding._world is not world:
            raise ValueError("sliding: add the sliding constraint to this world first")

    def _attach(self, core: Any) -> int:
        return core.add_curvature_sliding(self.sliding._id, self._target)

    curvature = _Targeted.target
    s = property(lambda self: self.sliding.s, doc="The shared free parameter.")


def _at(name: str, body: Any, at: Any) -> tuple[float, float]:
    if isinstance(body, Surface):
        a = _array(name, at, (2,))
        return (float(a[0]), float(a[1]))
    return (_number(name, at), 0.0)


class Link(_Sliding):
    """``P_a(at_a) = P_b(at_b)`` between two bodies (curves or surfaces). ``at`` is ``s`` on a
    curve and ``(u, v)`` on a surface; a side with ``slide_*=True`` has free parameters that
    start at ``at`` and slide (e.g. a curve end on a surface it may glide over)."""

    def __init__(
        self,
        a: Curve | Surface,
        b: Curve | Surface,
        at_a: Any,
        at_b: Any,
        slide_a: bool = False,
        slide_b: bool = False,
        on_exit: str = "release",
    ):
        super().__init__()
        self.a, self.b = _body("a", a), _body("b", b)
        self.at_a, self.at_b = _at("at_a", self.a, at_a), _at("at_b", self.b, at_b)
        self.slide = (bool(slide_a), bool(slide_b))
        self._on_exit = _on_exit(on_exit)
        self._initial = []
        for body, at, free in ((self.a, self.at_a, slide_a), (self.b, self.at_b, slide_b)):
            if free:
                self._initial += list(at) if isinstance(body, Surface) else [at[0]]

    def _bodies(self) -> list[Any]:
        return [self.a, self.b]

    def _attach(self, core: Any) -> int:
        return core.add_link(
            self.a._id,
            self.at_a,
            self.slide[0],
            self.b._id,
            self.at_b,
            self.slide[1],
            self._on_exit,
        )


class Suture(Link):
    """A thread through a material point of a deformable surface (none of the peers does this):
    ``P_thread(s(t)) = P_tissue(u0, v0)``. The hole moves with the tissue and the thread slides
    through it; when ``s`` leaves ``[0, 1]`` the thread has left the hole."""

    def __init__(
        self,
        thread: Curve,
        tissue: Surface,
        uv: ArrayLike,
        s: float | None = None,
        on_exit: str = "release",
    ):
        if not isinstance(thread, Curve):
            raise TypeError(f"thread: expected a Curve, got {type(thread).__name__}")
        if not isinstance(tissue, Surface):
            raise TypeError(f"tissue: expected a Surface, got {type(tissue).__name__}")
        hole = _at("uv", tissue, uv)
        if not all(0.0 <= x <= 1.0 for x in hole):
            raise ValueError(f"uv: must be in [0, 1]², got {hole}")
        if s is None:
            # start at the thread point closest to the hole (a convenience of the handle)
            p = tissue.evaluate(hole)
            ss_ = np.linspace(0.0, 1.0, 2001)
            s = float(ss_[np.argmin(np.linalg.norm(thread.evaluate(ss_) - p, axis=1))])
        super().__init__(thread, tissue, s, hole, slide_a=True, on_exit=on_exit)

    @property
    def s(self) -> float:
        """The thread's free parameter at the hole."""
        return self._free()[0]

    @property
    def uv(self) -> tuple[float, float]:
        """The hole's material parameters on the tissue."""
        return self.at_b


class SutureNormal(Constraint):
    """The thread's tangent at a :class:`Suture`'s hole held along the tissue's normal there
    (direction only, ``P'(s) ∥ n``); the rows follow the tissue as it moves."""

    def __init__(self, suture: Suture):
        super().__init__()
        if not isinstance(suture, Suture):
            raise TypeError(f"suture: expected a Suture, got {type(suture).__name__}")
        self.suture = suture

    def _bodies(self) -> list[Any]:
        return [self.suture.a, self.suture.b]

    def _check_world(self, world: World) -> None:
        if self.suture._world is not world:
            raise ValueError("suture: add the Suture to this world first")

    def _attach(self, core: Any) -> int:
        return core.add_tangent_along_normal(self.suture._id, self.suture.b._id, self.suture.at_b)


# ---- probe --------------------------------------------------------------------------------------


class Probe:
    """A spring of ``stiffness`` (N/m) pulling ``P(s)`` toward ``target`` (default: ``P(s)``)."""

    def __init__(
        self,
        curve: Curve | Surface,
        s: float | None = None,
        target: ArrayLike | None = None,
        stiffness: float = 100.0,
        uv: ArrayLike | None = None,
    ):
        self.curve = _body("curve", curve)
        at = _uv(self.curve, s, uv, required=True)
        self._s = _number("s", s) if at is None else at[0]
        self._uv = (self._s, 0.0) if at is None else at
        self._target = _vec3("target", target)
        self._stiffness = _number("stiffness", stiffness)
        self._world: World | None = None
        self._id: int | None = None

    @property
    def world(self) -> World | None:
        """The world the probe is in, or None."""
        return self._world

    @property
    def uv(self) -> tuple[float, float] | None:
        """The surface parameters held (None on a curve)."""
        return tuple(self._info()["uv"]) if isinstance(self.curve, Surface) else None

    def _check_world(self, world: World) -> None:
        if self.curve._world is not world:
            raise ValueError("Probe: its curve belongs to another world")

    def _attach(self, core: Any) -> int:
        return core.add_probe(self.curve._id, self._uv, self._target, self._stiffness)

    def _detach(self, info: dict[str, Any]) -> None:
        self._s, self._target, self._stiffness = info["s"], tuple(info["target"]), info["stiffness"]
        self._world, self._id = None, None

    def _info(self) -> dict[str, Any]:
        if self._world is None:
            return {
                "s": self._s,
                "target": self._target,
                "stiffness": self._stiffness,
                "active": False,
            }
        return self._world._core.probe_info(self._id)

    def _set(self, **kw: Any) -> None:
        if self._world is None:
            for k, v in kw.items():
                setattr(self, "_" + k, v)
        else:
            self._world._core.set_probe(self._id, **kw)

    target = property(
        lambda self: None if self._info()["target"] is None else np.array(self._info()["target"]),
        lambda self, v: self._set(target=_vec3("target", v)),
        doc="Where the probe pulls (assignable).",
    )
    s = property(
        lambda self: self._info()["s"],
        lambda self, v: self._set(s=_number("s", v)),
        doc="Curve parameter held (assignable).",
    )
    stiffness = property(
        lambda self: self._info()["stiffness"],
        lambda self, v: self._set(stiffness=_number("stiffness", v)),
        doc="Spring stiffness (N/m).",
    )
    active = property(
        lambda self: bool(self._info()["active"]),
        lambda self, v: self._set(active=bool(v)),
        doc="Whether it pulls.",
    )

    def __repr__(self) -> str:
        where = f"#{self._id}" if self._id is not None else "unbound"
        return f"Probe({where}, s={self.s:.3g})"
