"""Constraint handles (paper §3–§7): created unbound, then ``world.add(c)``.

Each class is one kind; its scene-file fields, free-parameter names, script property and marker
are in ``slidespline.registry``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

import numpy as np

from ._convert import ArrayLike, _array, _bool, _index, _number, _vec3
from .bodies import Curve, Surface, _body, _curve, _uv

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
        kink: bool = False,
    ):
        super().__init__()
        self.curve = _body("curve", curve)
        self.uv_fixed = _uv(self.curve, s, uv, required=True)
        self.s_fixed = None if self.uv_fixed is not None else _number("s", s)
        self._target = _vec3("target", target)
        self.axes = _axes(axes)
        self.kink = _kink(kink)
        if self.kink and (isinstance(self.curve, Surface) or self.axes != "xyz"):
            raise ValueError("kink: only a point of a curve held on all three axes can kink")

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        if self.uv_fixed is not None:
            return core.add_surface_fixed_point(
                self.curve._id, self.uv_fixed, self._target, self.axes
            )
        ident = core.add_fixed_point(self.curve._id, self.s_fixed, self._target, self.axes)
        if self.kink:
            _set_kink(core, ident)
        return ident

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

    ``kink=True`` (B-spline curves): the point is a frictionless ring, eyelet or hole, where the
    thread bends sharply. The curve then carries a knot of multiplicity ``degree`` that follows
    ``s(t)`` (C⁰ there; each move updates only the ``2 degree + 1`` basis functions holding the
    knot, their state carried over by a local L² projection that keeps the mass, the momentum
    and the ring's point, the kinetic energy up to the square of the projection's error), and
    the discrete springs that straddle it are measured through it (issue 15,
    ``body/curve/kink.rs``, ``body/curve/factor.rs``, ``force/kink.rs``). On a physical
    material (``density=``, ``stretch_stiffness=``) the rest shape stays a function of the
    material parameter and the quadrature is split at the kink (``force/material/rest.rs``).
    Off by default: the paper's model, which the reference tests check, is the smooth one, and
    with the implicit step at 1 ms a moving kink is not stable (bench/RESULTS.md, "Kinks on the
    material"): use the explicit step, or the implicit one at 0.25 ms, with ``kink=True``.
    """

    def __init__(
        self,
        curve: Curve | Surface,
        target: ArrayLike | None = None,
        s: float | None = None,
        on_exit: str = "release",
        uv: ArrayLike | None = None,
        kink: bool = False,
        friction: float = 0.0,
        speed: float | None = None,
        force: float | None = None,
    ):
        super().__init__()
        self.curve = _body("curve", curve)
        self._target = _vec3("target", target)
        self._init_slide(friction, speed, force)
        start = _uv(self.curve, s, uv, required=False)
        if isinstance(self.curve, Surface):
            self._initial = [] if start is None else list(start)
        else:
            self._initial = [] if s is None else [_number("s", s)]
        if not self._initial and target is None:
            raise ValueError("target: a SlidingPoint needs a target or a starting parameter")
        self._on_exit = _on_exit(on_exit)
        self.kink = _kink(kink)
        if self.kink and isinstance(self.curve, Surface):
            raise ValueError("kink: a SlidingPoint on a surface cannot kink (curves only)")

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        if isinstance(self.curve, Surface):
            uv = tuple(self._initial) if self._initial else None
            return core.add_surface_sliding_point(self.curve._id, uv, self._target, self._on_exit)
        s = self._initial[0] if self._initial else None
        ident = core.add_sliding_point(self.curve._id, s, self._target, self._on_exit)
        if self.kink:
            _set_kink(core, ident)
        return self._attach_slide(core, ident)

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

    def __init__(
        self,
        curve: Curve,
        s: float,
        anchor: float,
        on_exit: str = "release",
        friction: float = 0.0,
        speed: float | None = None,
        force: float | None = None,
    ):
        super().__init__()
        self.curve = _curve("curve", curve)
        self._initial = [_number("s", s)]
        self.anchor = _number("anchor", anchor)
        self._on_exit = _on_exit(on_exit)
        self._init_slide(friction, speed, force)

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        ident = core.add_running_knot(self.curve._id, self._initial[0], self.anchor, self._on_exit)
        return self._attach_slide(core, ident)

    @property
    def s(self) -> float:
        """The free parameter of the knot."""
        return self._free()[0]


class DoubleSliding(_Sliding):
    """``P(s1(t)) = P(s2(t))`` with both parameters free (paper §6)."""

    def __init__(
        self,
        curve: Curve,
        s1: float,
        s2: float,
        on_exit: str = "release",
        friction: float = 0.0,
        speed: float | None = None,
        force: float | None = None,
    ):
        super().__init__()
        self.curve = _curve("curve", curve)
        self._initial = [_number("s1", s1), _number("s2", s2)]
        self._on_exit = _on_exit(on_exit)
        self._init_slide(friction, speed, force)

    def _bodies(self) -> list[Curve]:
        return [self.curve]

    def _attach(self, core: Any) -> int:
        ident = core.add_double_sliding(self.curve._id, *self._initial, self._on_exit)
        return self._attach_slide(core, ident)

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
        friction: float = 0.0,
        speed: float | None = None,
        force: float | None = None,
    ):
        super().__init__()
        self.a, self.b = _body("a", a), _body("b", b)
        self.at_a, self.at_b = _at("at_a", self.a, at_a), _at("at_b", self.b, at_b)
        self.slide = (bool(slide_a), bool(slide_b))
        self._on_exit = _on_exit(on_exit)
        self._init_slide(friction, speed, force)
        self._initial = []
        for body, at, free in ((self.a, self.at_a, slide_a), (self.b, self.at_b, slide_b)):
            if free:
                self._initial += list(at) if isinstance(body, Surface) else [at[0]]

    def _bodies(self) -> list[Any]:
        return [self.a, self.b]

    def _slide_bodies(self) -> list[Any]:
        return [b for b, free in zip((self.a, self.b), self.slide) if free]

    def _attach(self, core: Any) -> int:
        ident = core.add_link(
            self.a._id,
            self.at_a,
            self.slide[0],
            self.b._id,
            self.at_b,
            self.slide[1],
            self._on_exit,
        )
        return self._attach_slide(core, ident)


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
        friction: float = 0.0,
        speed: float | None = None,
        force: float | None = None,
    ):
        if not isinstance(thread, Curve):
            raise TypeError(f"thread: expected a Curve, got {type(thread).__name__}")
        if not isinstance(tissue, Surface):
            raise TypeError(f"tissue: expected a Surface, got {type(tissue).__name__}")
        hole = _at("uv", tissue, uv)
        if not all(0.0 <= x <= 1.0 for x in hole):  # the engine would name it at_b (a Link's)
            raise ValueError(f"uv: must be in [0, 1]², got {hole}")
        if s is None:
            # start at the thread point closest to the hole (a convenience of the handle)
            p = tissue.evaluate(hole)
            ss_ = np.linspace(0.0, 1.0, 2001)
            s = float(ss_[np.argmin(np.linalg.norm(thread.evaluate(ss_) - p, axis=1))])
        super().__init__(
            thread,
            tissue,
            s,
            hole,
            slide_a=True,
            on_exit=on_exit,
            friction=friction,
            speed=speed,
            force=force,
        )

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
