"""The entries of ``KINDS``, one ``_kind(...)`` call per constraint kind, by family: point
constraints, sliding on one curve, between bodies (see the package docstring)."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .. import constraints as c_
from .base import (
    _AXES,
    _BODY,
    _CURVE,
    _KINK,
    _ON_EXIT,
    _OWNERS,
    _S,
    _SLIDE,
    _TARGET,
    _UV,
    Field,
    _both,
    _dot,
    _floats,
    _is_surface,
    _kind,
    _opt,
    _point,
    _slide_check,
    _slide_save,
    _vec,
    _where_args,
    _where_of,
)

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
    check=_both(_differ("s2", "s1", "s2"), _slide_check),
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
    check=_slide_check,  # a Suture's entry has no "body": surface is False, speed xor force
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
