"""Constraint handles (paper §3–§7): created unbound, then ``world.add(c)``.

Each class is one kind; its scene-file fields, free-parameter names, script property and marker
are in ``slidespline.registry``.

The kinds on one curve or surface are here; :class:`Link`, :class:`Suture` and
:class:`SutureNormal` (between two bodies) are in ``constraint_links``, the base and handle
machinery they share in ``constraint_base``; all are importable from here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ._convert import ArrayLike, _index, _number, _vec3
from .bodies import Curve, Surface, _body, _curve, _uv
from .constraint_base import Constraint, _axes, _kink, _on_exit, _set_kink, _Sliding, _Targeted
from .constraint_links import Link, Suture, SutureNormal

if TYPE_CHECKING:
    from .world import World

__all__ = [
    "Constraint",
    "CurvatureSliding",
    "DoubleSliding",
    "FixedControlPoint",
    "FixedPoint",
    "Link",
    "RunningKnot",
    "SlidingPoint",
    "Suture",
    "SutureNormal",
    "TangentSliding",
]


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
    ``body/curve/kink.rs``, ``body/curve/factor.rs``, ``force/kink.rs``). Off by default: the
    paper's model, which the reference tests check, is the smooth one.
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


class _OnShared(_Targeted):
    """A target on the curve's derivatives at the free ``s`` that another constraint,
    ``sliding`` (a SlidingPoint or RunningKnot), owns: it adds rows, not a free parameter."""

    def _bodies(self) -> list[Curve]:
        return [self.sliding.curve]

    def _check_world(self, world: World) -> None:
        if self.sliding._world is not world:
            raise ValueError("sliding: add the sliding constraint to this world first")

    s = property(lambda self: self.sliding.s, doc="The shared free parameter.")


class TangentSliding(_OnShared):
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

    def _attach(self, core: Any) -> int:
        return core.add_tangent_sliding(self.sliding._id, self._target, self.direction_only)

    tangent = _Targeted.target


class CurvatureSliding(_OnShared):
    """``P''(s) = curvature`` at the free ``s`` of ``sliding`` (paper §6)."""

    _target_name = "curvature"

    def __init__(self, sliding: Constraint, curvature: ArrayLike | None = None):
        super().__init__()
        self.sliding = _shared("sliding", sliding)
        self._target = _vec3("curvature", curvature)

    def _attach(self, core: Any) -> int:
        return core.add_curvature_sliding(self.sliding._id, self._target)

    curvature = _Targeted.target
