"""The Probe handle: a spring pulling a point of a body toward a target (the user's hand)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ._convert import ArrayLike, _bool, _number, _vec3
from .bodies import Curve, Surface, _body, _uv

if TYPE_CHECKING:
    from .world import World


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
        lambda self, v: self._set(active=_bool("active", v)),
        doc="Whether it pulls (a bool; anything else is a TypeError, as for constraints).",
    )

    def __repr__(self) -> str:
        where = f"#{self._id}" if self._id is not None else "unbound"
        return f"Probe({where}, s={self.s:.3g})"
