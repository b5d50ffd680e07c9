"""Every constraint kind, defined once.

An entry says, for one kind: its Python handle class, its scene-file fields (key, what is
checked, required or not), how a scene entry becomes a handle (``build``), how a live handle
becomes a scene entry again (``save``), the names of the free parameters it owns (``free``), the
property a script path may drive (``path_property``) and what a picture draws for it
(``marker``). Scene validation (``scene.schema``), scene build (``scene.build``), save
(``scene.io``), the frame capture of render and viewer (``frame``) and ``slidespline info`` read
these entries; none of them dispatches on a kind's name. Adding a kind = one ``_kind(...)`` call
here plus its handle class.

Field checks (interpreted by ``scene.schema``): ``body`` (a body name), ``curve`` / ``surface``
(a body of that sort), ``where`` (``s`` on a curve body, ``uv`` on a surface body), ``at`` (the
same, for side ``a`` or ``b`` of a link), ``param`` (a number in [0, 1]), ``uv`` (a pair in
[0, 1]), ``vector``, ``nonzero`` (a non-zero vector), ``axes``, ``on_exit``, ``bool``, ``index``
(a control-point index of the body) and ``ref`` (the name of a constraint of the kinds in
``refs``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from . import constraints as c_
from .bodies import Surface

__all__ = ["Field", "Kind", "KINDS", "kind_of", "free_names", "AXES_CHOICES", "ON_EXIT"]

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


# ---- point constraints ---------------------------------------------------------------------------


def _fixed_point_marker(h) -> dict:
    if h.axes == "xyz":
        return _dot("fixed", h.target)
    return _dot("fixed", _point(h.curve, h.uv if h.uv is not None else h.s))


_kind(
    name="FixedPoint",
    handle=c_.FixedPoint,
    fields=(_BODY, _S, _UV, _TARGET, _AXES, _KINK),
    where="required",
    build=lambda c, bodies, refs: c_.FixedPoint(
        bodies[c["body"]], **_where_args(c), **_opt(c, "target", "axes", "kink")
    ),
    save=lambda h, name_of: {
        "body": name_of(h.curve),
        **_where_of(h),
        "target": _floats(h.target),
        "axes": h.axes,
        **({"kink": True} if h.kink else {}),
    },
    path_property="target",
    marker=_fixed_point_marker,
)

_kind(
    name="FixedControlPoint",
    handle=c_.FixedControlPoint,
    fields=(
        _CURVE,
        Field("index", "index", "a control point index", required=True),
        _TARGET,
        _AXES,
    ),
    build=lambda c, bodies, refs: c_.FixedControlPoint(
        bodies[c["body"]], c["index"], **_opt(c, "target", "axes")
    ),
    save=lambda h, name_of: {
        "body": name_of(h.curve),
        "index": int(h.index),
        "target": _floats(h.target),
        "axes": h.axes,
    },
    path_property="target",
    marker=lambda h: _dot("fixed", h.curve.control_points[h.index]),
)


def _sliding_point_check(c: dict, surface: bool) -> tuple[str, str] | None:
    if "target" not in c and "s" not in c and "uv" not in c:
        what = "an initial uv" if surface else "an initial s"
        return "target", f"missing required key (a SlidingPoint needs a target, {what}, or both)"
    return None


_kind(
    name="SlidingPoint",
    handle=c_.SlidingPoint,
    fields=(
        _BODY,
        _TARGET,
        Field("s", "where", "a curve parameter in [0, 1]"),
        Field("uv", "where", "initial surface parameters [u, v] in [0, 1]"),
        _ON_EXIT,
        _KINK,
        *_SLIDE,
    ),
    where="optional",
    build=lambda c, bodies, refs: c_.SlidingPoint(
        bodies[c["body"]],
        **_where_args(c),
        **_opt(c, "target", "on_exit", "kink", "friction", "speed", "force"),
    ),
    save=lambda h, name_of: {
        "body": name_of(h.curve),
        "target": _floats(h.target),
        **_where_of(h),
        "on_exit": h.on_exit,
        **({"kink": True} if h.kink else {}),
        **_slide_save(h),
    },
    free=lambda h: ["u", "v"] if _is_surface(h.curve) else ["s"],
    path_property="target",
    marker=lambda h: _dot("sliding", h.target),
    check=_both(_sliding_point_check, _slide_check),
)


# ---- sliding on one curve ------------------------------------------------------------------------


def _differ(a: str, b: str, what: str) -> Callable[[dict], tuple[str, str] | None]:
    def check(c: dict, surface: bool) -> tuple[str, str] | None:
        if c[a] == c[b]:
            return a, f"expected {what} to differ from {b} ({c[b]!r})"
        return None

    return check


_kind(
    name="RunningKnot",
    handle=c_.RunningKnot,
    fields=(
        _CURVE,
        Field("s", "param", "the free curve parameter in [0, 1]", required=True),
        Field("anchor", "param", "the fixed curve parameter in [0, 1]", required=True),
        _ON_EXIT,
        *_SLIDE,
    ),
    build=lambda c, bodies, refs: c_.RunningKnot(
        bodies[c["body"]], c["s"], c["anchor"], **_opt(c, "on_exit", "friction", "speed", "force")
    ),
    save=lambda h, name_of: {
        "body": name_of(h.curve),
        "s": float(h.s),
        "anchor": float(h.anchor),
        "on_exit": h.on_exit,
        **_slide_save(h),
    },
    free=lambda h: ["s"],
    marker=lambda h: _dot("sliding", _point(h.curve, h.s)),
    check=_both(_differ("s", "anchor", "the free s"), _slide_check),
)

_kind(
    name="DoubleSliding",
    handle=c_.DoubleSliding,
    fields=(
        _CURVE,
        Field("s1", "param", "a curve parameter in [0, 1]", required=True),
        Field("s2", "param", "a curve parameter in [0, 1]", required=True),
        _ON_EXIT,
        *_SLIDE,
    ),
    build=lambda c, bodies, refs: c_.DoubleSliding(
        bodies[c["body"]], c["s1"], c["s2"], **_opt(c, "on_exit", "friction", "speed", "force")
    ),
    save=lambda h, name_of: {
        "body": name_of(h.curve),
        "s1": float(h.s1),
        "s2": float(h.s2),
        "on_exit": h.on_exit,
        **_slide_save(h),
    },
    free=lambda h: ["s1", "s2"],
    marker=lambda h: _dot("sliding", _point(h.curve, h.s1)),
    check=_both(
        lambda c, surface: (
            ("s2", f"expected s2 to differ from s1 ({c['s1']!r})") if c["s1"] == c["s2"] else None
        ),
        _slide_check,
    ),
)


def _tangent_marker(h) -> dict:
    body = h.sliding.curve
    s = float(h.sliding.s)
    want = _vec(h.tangent)
    d = np.asarray(body.derivative(s), dtype=float).reshape(3)
    if d @ want < 0:
        d = -d
    return {"arrow": {"pos": _point(body, s), "dir": want, "actual": d}}


_SLIDING = Field(
    "sliding",
    "ref",
    "the name of a SlidingPoint or RunningKnot",
    required=True,
    refs=_OWNERS,
    on_curve=True,
)

_kind(
    name="TangentSliding",
    handle=c_.TangentSliding,
    fields=(
        _SLIDING,
        Field("tangent", "nonzero", "[x, y, z]", required=True),
        Field("direction_only", "bool", "true/false"),
    ),
    build=lambda c, bodies, refs: c_.TangentSliding(
        refs[c["sliding"]], _vec(c["tangent"]), **_opt(c, "direction_only")
    ),
    save=lambda h, name_of: {
        "sliding": name_of(h.sliding),
        "tangent": _floats(h.tangent),
        "direction_only": bool(h.direction_only),
    },
    path_property="tangent",
    marker=_tangent_marker,
)

_kind(
    name="CurvatureSliding",
    handle=c_.CurvatureSliding,
    fields=(_SLIDING, Field("curvature", "vector", "[x, y, z]", required=True)),
    build=lambda c, bodies, refs: c_.CurvatureSliding(refs[c["sliding"]], _vec(c["curvature"])),
    save=lambda h, name_of: {"sliding": name_of(h.sliding), "curvature": _floats(h.curvature)},
    path_property="curvature",
)


# ---- between bodies ------------------------------------------------------------------------------


def _link_sides(h) -> list[tuple[str, Any, Any]]:
    """(side, body, current parameter: float on a curve, (u, v) on a surface) for a and b."""
    free = list(h.free_parameters)
    out = []
    for side, body, at, slides in (("a", h.a, h.at_a, h.slide[0]), ("b", h.b, h.at_b, h.slide[1])):
        surface = _is_surface(body)
        if slides:
            at = (free.pop(0), free.pop(0)) if surface else (free.pop(0), 0.0)
        out.append((side, body, (float(at[0]), float(at[1])) if surface else float(at[0])))
    return out


def _link_save(h, name_of) -> dict:
    out: dict = {"a": name_of(h.a), "b": name_of(h.b)}
    for side, _, at in _link_sides(h):
        out["at_" + side] = list(at) if isinstance(at, tuple) else at
    out.update(slide_a=bool(h.slide[0]), slide_b=bool(h.slide[1]), on_exit=h.on_exit)
    return out


def _link_free(h) -> list[str]:
    names = []
    for side, body, slides in (("a", h.a, h.slide[0]), ("b", h.b, h.slide[1])):
        if slides:
            names += [f"u_{side}", f"v_{side}"] if _is_surface(body) else [f"s_{side}"]
    return names


def _at_value(at):
    return tuple(at) if isinstance(at, list) else at


_kind(
    name="Link",
    handle=c_.Link,
    fields=(
        Field("a", "body", "a body name", required=True),
        Field("b", "body", "a body name", required=True),
        Field("at_a", "at", "s on a curve, [u, v] on a surface", required=True, side="a"),
        Field("at_b", "at", "s on a curve, [u, v] on a surface", required=True, side="b"),
        Field("slide_a", "bool", "true/false"),
        Field("slide_b", "bool", "true/false"),
        _ON_EXIT,
    ),
    build=lambda c, bodies, refs: c_.Link(
        bodies[c["a"]],
        bodies[c["b"]],
        _at_value(c["at_a"]),
        _at_value(c["at_b"]),
        **_opt(c, "slide_a", "slide_b", "on_exit"),
    ),
    save=_link_save,
    free=_link_free,
    marker=lambda h: _dot("link", _point(h.a, _link_sides(h)[0][2])),
    check=lambda c, surface: (
        ("b", f"expected a body other than a ({c['a']!r})") if c["a"] == c["b"] else None
    ),
)

_kind(
    name="Suture",
    handle=c_.Suture,
    fields=(
        Field("thread", "curve", "the name of a curve body", required=True),
        Field("tissue", "surface", "the name of a surface body", required=True),
        Field("uv", "uv", "the hole's material parameters [u, v] on the tissue", required=True),
        Field("s", "param", "the thread parameter at the hole (default: closest)"),
        _ON_EXIT,
        *_SLIDE,
    ),
    build=lambda c, bodies, refs: c_.Suture(
        bodies[c["thread"]],
        bodies[c["tissue"]],
        tuple(c["uv"]),
        **_opt(c, "s", "on_exit", "friction", "speed", "force"),
    ),
    save=lambda h, name_of: {
        "thread": name_of(h.a),
        "tissue": name_of(h.b),
        "uv": [float(x) for x in h.uv],
        "s": float(h.s),
        "on_exit": h.on_exit,
        **_slide_save(h),
    },
    check=lambda c, surface: (
        ("force", "give speed or force, not both") if "speed" in c and "force" in c else None
    ),
    free=lambda h: ["s"],
    marker=lambda h: _dot("hole", h.b.evaluate(np.asarray(h.uv, dtype=float))),
)


def _suture_normal_marker(h) -> dict:
    su = h.suture
    uv = np.asarray(su.uv, dtype=float)
    d = np.asarray(su.a.derivative(float(su.s)), dtype=float).reshape(3)
    base = np.asarray(su.b.evaluate(uv), dtype=float).reshape(3)
    return {"arrow": {"pos": base, "dir": np.asarray(su.b.normal(uv), dtype=float), "actual": d}}


_kind(
    name="SutureNormal",
    handle=c_.SutureNormal,
    fields=(Field("suture", "ref", "the name of a Suture", required=True, refs=("Suture",)),),
    build=lambda c, bodies, refs: c_.SutureNormal(refs[c["suture"]]),
    save=lambda h, name_of: {"suture": name_of(h.suture)},
    marker=_suture_normal_marker,
)
