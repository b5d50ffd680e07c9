"""Constraints between two bodies (``slidespline.constraints``): :class:`Link` (a point of
one on a point of the other, either side sliding), :class:`Suture` (a thread through a material
point of a surface) and :class:`SutureNormal` (the thread along the tissue's normal there).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ._convert import ArrayLike, _array, _number
from .bodies import Curve, Surface, _body
from .constraint_base import Constraint, _on_exit, _Sliding

if TYPE_CHECKING:
    from .world import World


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
