"""The World handle: settings, bodies, constraints and probes, stepping, energies, snapshots."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from . import _core
from ._convert import ArrayLike, _index, _number, _opt_number, _spring_fields, _vec3
from .bodies import Curve, Surface
from .constraints import Constraint
from .obstacles import Obstacle
from .probe import Probe
from .shapes import Cloth, CurveShape, Springs, SurfaceShape


class ConflictWarning(UserWarning):
    """Constraints that cannot all hold at once (redundant with different targets)."""


class World:
    """Bodies, constraints and probes stepped together.

    ``integrator``: ``"implicit"`` (the default: one Newton step of backward Euler with the
    constraints in one saddle-point system, every force linearised; stable at large time
    steps for stiff physical threads; ``integrator/implicit/``) or ``"explicit"``
    (semi-implicit Euler with Baumgarte stabilisation, the paper's step and its results).
    ``solver``: ``"epsilon"`` (paper eq. 13, the default) or ``"exact"`` (system 12).
    ``epsilon``: dimensionless inertia of the free parameters (relative to the
    constrained point's effective mass); ``tau``: Baumgarte time constant in seconds,
    ``None`` for ``2 * timestep`` (stable with this integrator; see DESIGN §2).
    ``newton_iterations``, ``newton_tolerance`` (m): the fully implicit option of the implicit
    integrator: Newton iterations of backward Euler with the constraint rows in the same
    system, until an iteration moves no control point by more than the tolerance
    (``integrator/implicit/newton.rs``); the default, one iteration, is the linearly implicit
    step.
    """

    def __init__(
        self,
        timestep: float = 1e-3,
        gravity: ArrayLike = (0.0, 0.0, -9.81),
        solver: str = "epsilon",
        epsilon: float = _core.DEFAULT_EPSILON,
        tau: float | None = None,
        integrator: str = "implicit",
        newton_iterations: int = 1,
        newton_tolerance: float = _core.DEFAULT_NEWTON_TOLERANCE,
    ) -> None:
        if not isinstance(solver, str):
            raise TypeError(f"solver: expected a string, got {type(solver).__name__}")
        if not isinstance(integrator, str):
            raise TypeError(f"integrator: expected a string, got {type(integrator).__name__}")
        self._core = _core.World(
            _number("timestep", timestep),
            _vec3("gravity", gravity),
            solver,
            _number("epsilon", epsilon),
            _opt_number("tau", tau),
            integrator,
            _index("newton_iterations", newton_iterations),
            _number("newton_tolerance", newton_tolerance),
        )
        self._curves: list[Curve] = []
        self._surfaces: list[Surface] = []
        self._constraints: dict[int, Constraint] = {}
        self._probes: dict[int, Probe] = {}
        self._obstacles: dict[int, Obstacle] = {}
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
    integrator = property(
        lambda self: self._core.integrator,
        lambda self, v: setattr(self._core, "integrator", v),
        doc='"explicit" (semi-implicit Euler) or "implicit" (linearly implicit backward Euler).',
    )
    newton_iterations = property(
        lambda self: self._core.newton_iterations,
        lambda self, v: setattr(self._core, "newton_iterations", _index("newton_iterations", v)),
        doc="Newton iterations of backward Euler per implicit step, 1..100 (1: linearly implicit).",
    )
    newton_tolerance = property(
        lambda self: self._core.newton_tolerance,
        lambda self, v: setattr(self._core, "newton_tolerance", _number("newton_tolerance", v)),
        doc="Newton stops when an iteration moves no control point by more than this (m).",
    )

    @property
    def newton_history(self) -> list[float]:
        """The Newton step norms (m) of the last implicit step, one per iteration (empty with
        ``newton_iterations = 1``)."""
        return list(self._core.newton_history)

    drift = property(
        lambda self: self._core.drift,
        lambda self, v: setattr(self._core, "drift", _number("drift", v)),
        doc="Drift correction β in (0, 1] of the implicit step: L v⁺ + Ls σ̇⁺ = −β g/h.",
    )
    linear_solver = property(
        lambda self: self._core.linear_solver,
        lambda self, v: setattr(self._core, "linear_solver", v),
        doc='How the constraint system is factored: "auto", "schur", "kkt" or "band".',
    )
    epsilon = property(
        lambda self: self._core.epsilon,
        lambda self, v: setattr(self._core, "epsilon", _number("epsilon", v)),
        doc="Dimensionless inertia of the free parameters (eq. 13).",
    )

    @property
    def kkt_analyses(self) -> int:
        """How many symbolic analyses the sparse KKT factorisation has made so far (one per
        change of its sparsity pattern; 0 while every step took the Schur path)."""
        return int(self._core.kkt_analyses)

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
        mass: float | None = None,
        stretch: float = 0.0,
        bend: float = 0.0,
        damping: float = 0.0,
        springs: Springs | None = None,
        *,
        density: float | None = None,
        stretch_stiffness: float | None = None,
        bend_stiffness: float | None = None,
        radius: float | None = None,
    ) -> Curve:
        """Add a curve.

        The paper's energies: total ``mass`` (kg) spread along the parameter, energy
        ``½·stretch·∫|P'|² + ½·bend·∫|P''|²``, optional discrete ``springs``.

        A physical material (any of ``density``, ``stretch_stiffness``, ``bend_stiffness``,
        ``radius`` given): the rest shape is the initial shape; ``density`` ρA (kg/m along the
        rest arc length, or ``mass`` in kg), ``stretch_stiffness`` EA (N) in
        ``½·EA·∫(|P'|/|P'₀| − 1)²|P'₀| ds``, ``bend_stiffness`` EI (N·m²) in
        ``½·EI·∫|κ − κ₀|²|P'₀| ds``, ``radius`` (m). ``stretch``, ``bend`` and ``springs``
        still add the paper's energies. ``damping``: the force ``−damping·M·q̇`` (1/s)."""
        if not isinstance(shape, CurveShape):
            raise TypeError(
                "shape: expected a CurveShape (ss.bspline, ss.uniform_bspline or ss.catmull_rom),"
                f" got {type(shape).__name__}"
            )
        if springs is not None and not isinstance(springs, Springs):
            raise TypeError(f"springs: expected ss.Springs, got {type(springs).__name__}")
        sp = _spring_fields("springs", springs, ("stretch", "bend"))
        physical = any(x is not None for x in (density, stretch_stiffness, bend_stiffness, radius))
        if physical:
            if (density is None) == (mass is None):
                raise ValueError("density: give exactly one of density= (kg/m) or mass= (kg)")
            cid = self._core.add_material_curve(
                shape.kind,
                shape.points,
                shape.degree,
                shape.knots,
                _opt_number("density", density),
                _opt_number("mass", mass),
                _number("stretch", stretch),
                _number("bend", bend),
                _number("damping", damping),
                sp,
                _number("stretch_stiffness", stretch_stiffness or 0.0),
                _number("bend_stiffness", bend_stiffness or 0.0),
                _number("radius", radius or 0.0),
            )
        else:
            if mass is None:
                raise TypeError("mass: required (kg), or give density= with a physical material")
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
        mass: float | None = None,
        stretch: float = 0.0,
        bend: float = 0.0,
        damping: float = 0.0,
        cloth: Cloth | None = None,
        *,
        density: float | None = None,
        stretch_stiffness: float | None = None,
        poisson: float | None = None,
        bend_stiffness: float | None = None,
        thickness: float | None = None,
    ) -> Surface:
        """Add a surface.

        The paper's energies: total ``mass`` (kg) spread over ``(u, v)``, membrane energy
        ``½·stretch·∫∫|P_u|²+|P_v|²``, thin-plate energy ``½·bend·∫∫|P_uu|²+2|P_uv|²+|P_vv|²``,
        optional ``cloth`` springs.

        A physical material (any of ``density``, ``stretch_stiffness``, ``poisson``,
        ``bend_stiffness``, ``thickness`` given; docs/materials.md): the rest shape is the
        initial shape (its first fundamental form is the rest metric); ``density`` ρ (kg/m²
        of rest area, or ``mass=`` kg), ``stretch_stiffness`` Y = E·t (N/m) and ``poisson`` ν
        (default 0.3) of a St Venant–Kirchhoff membrane, ``bend_stiffness`` D (N·m),
        ``thickness`` t (m; recorded, for drawing and contact later). ``stretch``, ``bend``
        and ``cloth`` add their energies. ``damping`` is ``−damping·M·q̇`` (1/s)."""
        if not isinstance(shape, SurfaceShape):
            raise TypeError(
                "shape: expected a SurfaceShape (ss.bspline_surface, ss.uniform_bspline_surface,"
                f" ss.catmull_rom_surface), got {type(shape).__name__}"
            )
        if cloth is not None and not isinstance(cloth, Cloth):
            raise TypeError(f"cloth: expected ss.Cloth, got {type(cloth).__name__}")
        cl = _spring_fields("cloth", cloth, ("stretch", "shear", "bend"))
        nu, nv, _ = shape.grid.shape
        grid = np.ascontiguousarray(shape.grid.reshape(nu * nv, 3))
        material = (density, stretch_stiffness, poisson, bend_stiffness, thickness)
        if any(x is not None for x in material):
            if (density is None) == (mass is None):
                raise ValueError("density: give exactly one of density= (kg/m²) or mass= (kg)")
            sid = self._core.add_material_surface(
                shape.kinds,
                grid,
                nu,
                nv,
                shape.degree,
                shape.knots,
                _opt_number("density", density),
                _opt_number("mass", mass),
                _number("stretch", stretch),
                _number("bend", bend),
                _number("damping", damping),
                cl,
                _number(
                    "stretch_stiffness", 0.0 if stretch_stiffness is None else stretch_stiffness
                ),
                _number("poisson", 0.3 if poisson is None else poisson),
                _number("bend_stiffness", 0.0 if bend_stiffness is None else bend_stiffness),
                _number("thickness", 0.0 if thickness is None else thickness),
            )
        else:
            if mass is None:
                raise TypeError("mass: required (kg), or give density= with a physical material")
            sid = self._core.add_surface(
                shape.kinds,
                grid,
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
    def add(self, item: Constraint | Probe | Obstacle) -> Any:
        """Add a constraint, a probe or an obstacle; returns the same handle, now bound to
        this world."""
        if not isinstance(item, (Constraint, Probe, Obstacle)):
            raise TypeError(
                f"expected a constraint, a probe or an obstacle, got {type(item).__name__}"
            )
        if item._world is not None:
            raise ValueError(f"this {type(item).__name__} is already in a world")
        if isinstance(item, Obstacle):
            ident = item._attach(self._core)
            item._world, item._id = self, ident
            self._obstacles[ident] = item
            return item
        item._check_world(self)
        ident = item._attach(self._core)
        item._world, item._id = self, ident
        (self._probes if isinstance(item, Probe) else self._constraints)[ident] = item
        return item

    @property
    def obstacles(self) -> list[Obstacle]:
        """The obstacles in the world."""
        return list(self._obstacles.values())

    @property
    def contact_subdivisions(self) -> int:
        """Pieces per knot span that get a contact point each (docs/contact.md)."""
        return self._core.contact_subdivisions

    @contact_subdivisions.setter
    def contact_subdivisions(self, value: int) -> None:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"contact_subdivisions: expected an int, got {type(value).__name__}")
        if value < 1:
            raise ValueError(f"contact_subdivisions: must be in 1..=64, got {value}")
        self._core.contact_subdivisions = value

    def _curve_handles(self) -> dict[int, Curve]:
        return {c._id: c for c in self._curves}

    def remove(self, item: Constraint | Probe | Obstacle) -> None:
        """Take a constraint, probe or obstacle out of the world."""
        if isinstance(item, Obstacle):
            if item._world is not self:
                raise ValueError("remove: this obstacle is not in this world")
            self._core.remove_obstacle(item._id)
            del self._obstacles[item._id]
            item._world, item._id = None, None
            return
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
        """The full mutable state: control points, velocities, free parameters, time, and what
        the next step reads of the last one (each constraint's force, which the implicit step's
        sliding points linearise about; the contacts' warm start; the friction stick/slip
        state), so that a restored world continues bit for bit."""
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
