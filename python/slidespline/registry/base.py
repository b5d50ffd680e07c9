"""The registry's vocabulary: :class:`Field` (one key of a scene-file constraint table),
:class:`Kind` (one constraint kind), the table ``KINDS`` and its look-ups, and the small helpers
and fields the entries in ``kinds`` share (see the package docstring)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..bodies import Surface

AXES_CHOICES = ("x", "y", "z", "xy", "xz", "yz", "xyz")
ON_EXIT = ("release", "clamp")


@dataclass(frozen=True)
class Field:
    """One key of a scene-file constraint table."""

    key: str
    check: str
    doc: str
    required: bool = False
    side: str = ""  # for check == "at": the body key ("a" or "b") the parameter lies on
    refs: tuple[str, ...] = ()  # for check == "ref": the kinds the name may refer to
    on_curve: bool = False  # for check == "ref": the referred constraint must be on a curve


@dataclass(frozen=True)
class Kind:
    """One constraint kind (see the module docstring)."""

    name: str
    handle: type
    fields: tuple[Field, ...]
    build: Callable[[dict, dict, dict], Any]  # (entry, bodies by name, handles by name)
    save: Callable[[Any, Callable[[Any], str]], dict]  # (handle, name_of) -> entry fields
    free: Callable[[Any], list[str]] = lambda h: []
    path_property: str | None = None
    marker: Callable[[Any], dict | None] = lambda h: None
    where: str = ""  # "required" / "optional": the kind holds a point given by s or uv
    # extra checks of a validated entry: (entry, body is a surface) -> (key, message) or None
    check: Callable[[dict, bool], tuple[str, str] | None] = lambda c, surface: None


KINDS: dict[str, Kind] = {}


def _kind(**kw) -> None:
    k = Kind(**kw)
    KINDS[k.name] = k


def kind_of(handle: Any) -> Kind:
    """The entry of a handle (by its exact class: a Suture is not a Link here)."""
    try:
        return KINDS[type(handle).__name__]
    except KeyError:
        raise TypeError(f"no registered constraint kind for {type(handle).__name__}") from None


def free_names(handle: Any) -> list[str]:
    """Names of the free parameters a constraint owns, aligned with ``free_parameters``."""
    return kind_of(handle).free(handle)


# ---- small helpers shared by the entries ---------------------------------------------------------


def _floats(a) -> list:
    return np.asarray(a, dtype=float).tolist()


def _is_surface(body) -> bool:
    return isinstance(body, Surface)


def _opt(c: dict, *keys: str, convert=lambda v: v) -> dict:
    return {k: convert(c[k]) for k in keys if k in c}


def _vec(v) -> np.ndarray:
    return np.asarray(v, dtype=float)


def _point(body, s_or_uv) -> np.ndarray:
    at = np.asarray(s_or_uv, dtype=float)
    out = body.evaluate(at) if at.ndim else body.evaluate(float(at))
    return np.asarray(out, dtype=float).reshape(3)


def _where_of(h) -> dict:
    """``s`` on a curve, ``uv`` on a surface (current values)."""
    if _is_surface(h.curve):
        return {"uv": [float(x) for x in h.uv]}
    return {"s": float(h.s)}


def _where_args(c: dict) -> dict:
    return {"uv": tuple(c["uv"])} if "uv" in c else _opt(c, "s")


def _dot(name: str, pos) -> dict:
    return {"style": name, "pos": np.asarray(pos, dtype=float).reshape(3)}


_BODY = Field("body", "body", "a body name", required=True)
_CURVE = Field("body", "curve", "a curve body name", required=True)
_TARGET = Field("target", "vector", "[x, y, z]")
_AXES = Field("axes", "axes", "one of " + ", ".join(AXES_CHOICES))
_ON_EXIT = Field("on_exit", "on_exit", "'release' or 'clamp'")
_KINK = Field("kink", "bool", "true: the curve may kink here, a ring, eyelet or hole (issue 15)")
_S = Field("s", "where", "a curve parameter in [0, 1]")
_UV = Field("uv", "where", "surface parameters [u, v] in [0, 1]")
_OWNERS = ("SlidingPoint", "RunningKnot")
# Friction and drive at the free parameters (issue 10, docs/contact.md): on the kinds that own
# free parameters on a curve.
_SLIDE = (
    Field("friction", "friction", "Coulomb friction μ >= 0 at the free parameters"),
    Field("speed", "real", "drive speed (m/s along the curve; the material passes towards s=0)"),
    Field("force", "real", "drive force (N, pushing the material along +P')"),
)


def _slide_save(h) -> dict:
    """The friction and drive keys of a live handle (only those set)."""
    out: dict = {}
    if h.friction:
        out["friction"] = float(h.friction)
    if h.speed is not None:
        out["speed"] = float(h.speed)
    if h.drive_force is not None:
        out["force"] = float(h.drive_force)
    return out


def _slide_check(c: dict, surface: bool) -> tuple[str, str] | None:
    """speed and force exclude each other; a surface's free parameters have neither."""
    if "speed" in c and "force" in c:
        return "force", "give speed or force, not both"
    if surface and any(k in c for k in ("friction", "speed", "force")):
        key = next(k for k in ("friction", "speed", "force") if k in c)
        return key, "only free parameters on a curve have friction or a drive (not on a surface)"
    return None


def _both(*checks):
    def check(c: dict, surface: bool) -> tuple[str, str] | None:
        for ch in checks:
            err = ch(c, surface)
            if err is not None:
                return err
        return None

    return check
