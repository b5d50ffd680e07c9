"""The handle machinery every constraint kind shares (``slidespline.constraints``): the base
:class:`Constraint` (binding to a world, activity, residual, force read-out), movable targets
(:class:`_Targeted`), free parameters with friction and drive (:class:`_Sliding`), and the
checks of the arguments several kinds take (``axes``, ``kink``, ``friction``, ``on_exit``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

import numpy as np

from ._convert import ArrayLike, _bool, _number, _vec3
from .bodies import Curve, Surface

if TYPE_CHECKING:
    from .world import World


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
        value = _bool("active", value)
        self._require_world("active")
        self._world._core.set_active(self._id, value)

    @property
    def enabled(self) -> bool:
        """Whether it is switched on (``active`` is also false once a free parameter left
        [0, 1])."""
        return bool(self._info().get("enabled", False))

    @property
    def residual(self) -> float:
        """``|g|`` now (m, or m per unit s for tangent rows)."""
        return float(self._info().get("residual", float("nan")))

    @property
    def conflict(self) -> bool:
        """Whether this constraint was in conflict at the last step."""
        return bool(self._info().get("conflict", False))

    @property
    def force(self) -> np.ndarray:
        """The force (N, 3-vector) this constraint applied to its (first) curve or surface in
        the last step: ``Σ_r λ_r d_r`` over its rows; zero when inactive or not stepped yet."""
        if self._world is None:
            return np.zeros(3)
        return np.array(self._world._core.constraint_force(self._id))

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
    """A constraint with free parameters.

    **Friction and drive** (issue 10, ``crates/slidespline/src/constraint/slide.rs``,
    docs/contact.md): with ``friction=μ`` the force the constraint applies along the curve at a
    free parameter, ``f_t = Λ·t`` (``t = P'/|P'|``), is bounded by ``μ f_n``, ``f_n`` the
    constraint force's part perpendicular to ``t``. *Stick*: the parameter follows the material
    point (``ṡ = 0``) and the ring pushes as hard along the curve as needed; when that exceeds
    ``μ f_n`` it *slips*: ``ṡ`` is free again and the ring applies the Coulomb force
    ``μ f_n`` against the sliding, with ``f_n`` from the previous step's multipliers; when
    ``ṡ`` stops or reverses the ring catches the lace again. ``speed=v`` (m/s) moves the
    parameter at ``ṡ = v/|P'(s)|`` (the material passes the point at ``v``, towards ``s = 0``
    for ``v > 0``: a winch reeling in the part ``s > s(t)``); ``force=F`` (N) pushes the material
    along ``+P'`` with ``F`` (plus friction). Both integrators, both resolutions; with
    ``friction=0`` and no drive the step is exactly the frictionless one. Curves only.
    """

    def _init_slide(self, friction: Any, speed: Any, force: Any) -> None:
        self._friction = _friction(friction)
        self._speed = None if speed is None else _number("speed", speed)
        self._drive_force = None if force is None else _number("force", force)
        if speed is not None and force is not None:
            raise ValueError("force: give speed or force, not both")
        if self._friction or speed is not None or force is not None:
            for body in self._slide_bodies():
                if isinstance(body, Surface):
                    raise ValueError(
                        "friction: only free parameters on a curve have friction or a drive"
                        " (not on a surface)"
                    )

    def _slide_bodies(self) -> list[Any]:
        return self._bodies()

    def _attach_slide(self, core: Any, ident: int) -> int:
        """Configure friction and drive of a just-created constraint (removed again on error,
        so a refused value leaves the world as it was)."""
        try:
            if getattr(self, "_friction", 0.0):
                core.set_friction(ident, self._friction)
            speed, force = getattr(self, "_speed", None), getattr(self, "_drive_force", None)
            if speed is not None or force is not None:
                core.set_drive(ident, speed, force)
        except Exception:
            core.remove_constraint(ident)
            raise
        return ident

    @property
    def friction(self) -> float:
        """Coulomb friction μ ≥ 0 at the free parameters (0: frictionless). Assignable."""
        if self._world is None:
            return float(getattr(self, "_friction", 0.0))
        return float(self._info().get("friction", 0.0))

    @friction.setter
    def friction(self, value: float) -> None:
        mu = _friction(value)
        if self._world is not None:
            self._world._core.set_friction(self._id, mu)
        self._friction = mu

    @property
    def speed(self) -> float | None:
        """The drive speed (m/s along the curve, ``ṡ = speed/|P'(s)|``), or None. Assigning a
        number replaces a force drive; None switches the speed drive off."""
        if self._world is None:
            return getattr(self, "_speed", None)
        v = self._info().get("speed")
        return None if v is None else float(v)

    @speed.setter
    def speed(self, value: float | None) -> None:
        v = None if value is None else _number("speed", value)
        if self._world is not None:
            force = None if v is not None else self.drive_force
            self._world._core.set_drive(self._id, v, force)
        self._speed = v
        if v is not None:
            self._drive_force = None

    @property
    def drive_force(self) -> float | None:
        """The drive force (N, pushing the material along ``+P'``), or None (the ``force=``
        argument; ``.force`` is the constraint force read-out). Assigning a number replaces a
        speed drive; None switches the force drive off."""
        if self._world is None:
            return getattr(self, "_drive_force", None)
        f = self._info().get("drive_force")
        return None if f is None else float(f)

    @drive_force.setter
    def drive_force(self, value: float | None) -> None:
        f = None if value is None else _number("force", value)
        if self._world is not None:
            speed = None if f is not None else self.speed
            self._world._core.set_drive(self._id, speed, f)
        self._drive_force = f
        if f is not None:
            self._speed = None

    @property
    def stuck(self) -> list[bool]:
        """Per free parameter: held by friction now (empty without friction or drive)."""
        return [bool(x) for x in self._info().get("stuck", [])]

    @property
    def normal_force(self) -> list[float]:
        """Per free parameter: ``f_n`` (N) of the last step (friction only)."""
        return [float(x) for x in self._info().get("normal_force", [])]

    @property
    def tangential_force(self) -> list[float]:
        """Per free parameter: ``f_t`` (N, along ``+P'``) the ring applied in the last step."""
        return [float(x) for x in self._info().get("tangential_force", [])]

    @property
    def friction_state(self) -> dict[str, list]:
        """The friction state the next step reads (issue 10, constraint/slide.rs), one entry per
        free parameter: ``stuck`` (held by friction), ``dir`` (the sign of ``ṡ`` a slipping
        ring's friction opposes: -1, 0, 1), ``normal`` (``f_n``, N, of the last step: a slipping
        ring's Coulomb force ``μ f_n`` uses it), ``tangential`` (``f_t``, N), and ``applied``
        (N, 3 numbers: the known force of friction and drive in the last step). Empty lists
        without friction or drive. Part of the saved state of a scene file."""
        info = self._info()
        return {
            "stuck": [bool(x) for x in info.get("stuck", [])],
            "dir": [float(x) for x in info.get("slip_dir", [])],
            "normal": [float(x) for x in info.get("normal_force", [])],
            "tangential": [float(x) for x in info.get("tangential_force", [])],
            "applied": [float(x) for x in info.get("applied_force", [0.0, 0.0, 0.0])],
        }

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

    @property
    def free_state(self) -> dict[str, list]:
        """The free parameters' whole state: values ``s``, rates ``s_velocity``, ``pinned``
        (held at an end, ``on_exit="clamp"``) and ``exited`` (left [0, 1], ``"release"``)."""
        info = self._info()
        n = len(self._free())
        return {
            "s": [float(x) for x in info.get("s", self._initial)],
            "s_velocity": [float(x) for x in info.get("s_velocity", [0.0] * n)],
            "pinned": [bool(x) for x in info.get("s_pinned", [False] * n)],
            "exited": [bool(x) for x in info.get("s_exited", [False] * n)],
        }

    def _restore_free_state(self, state: dict[str, list]) -> None:
        """Put back a saved :attr:`free_state` (scene loading); the engine checks each value."""
        self._require_world("free_state")
        n = len(self._free())
        if len(state["s"]) != n:
            raise ValueError(f"state.s: this constraint has {n} free parameters, got {state['s']}")
        for k in range(n):
            self._world._core.set_free_state(
                self._id,
                k,
                float(state["s"][k]),
                float(state["s_velocity"][k]),
                bool(state["pinned"][k]),
                bool(state["exited"][k]),
            )


def _axes(axes: Any) -> str:
    if not isinstance(axes, str):
        raise TypeError(f"axes: expected a string such as 'xyz' or 'z', got {type(axes).__name__}")
    return axes


def _set_kink(core: Any, ident: int) -> None:
    """Turn the kink on for a constraint just added; if the engine refuses,
    take the constraint out again so the world is unchanged, and raise its error."""
    try:
        core.set_kink(ident, True)
    except Exception:
        core.remove_constraint(ident)
        raise


def _kink(value: Any) -> bool:
    """``kink`` must be a bool (checked before the constraint joins a world)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"kink: expected True or False, got {type(value).__name__}")
    return bool(value)


def _friction(value: Any) -> float:
    """``friction``: a finite number ≥ 0."""
    mu = _number("friction", value)
    if not np.isfinite(mu) or mu < 0.0:
        raise ValueError(f"friction: expected a finite number >= 0, got {mu!r}")
    return mu


def _on_exit(value: Any) -> str:
    """The type only: the engine parses the value when the constraint joins a world (its error
    names ``on_exit``; nothing is allocated before)."""
    if not isinstance(value, str):
        raise TypeError(f"on_exit: expected 'release' or 'clamp', got {type(value).__name__}")
    return value
