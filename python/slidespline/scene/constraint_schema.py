"""Scene-file schema of one ``[[constraints]]`` table: the keys its registry entry declares,
where it sits on its body (``s`` / ``uv``), its saved free-parameter ``state``, and the budgets
that bound constraints on surfaces and closest-point searches before anything is built."""

from __future__ import annotations

from ..registry import AXES_CHOICES, KINDS, ON_EXIT
from . import limits as L
from .checker import _Checker, _describe, _join
from .limits import echo

CONSTRAINT_TYPES = tuple(KINDS)

_COMMON_CONSTRAINT_KEYS = {
    "type": "a constraint type",
    "name": "a name",
    "active": "true/false",
    "state": "a table with s, s_velocity, pinned, exited (the free parameters' saved state)",
    "last_force": "the force (N, 3 numbers) it applied in the last step (saved state)",
    "friction_state": "a table with stuck, dir, normal, tangential, applied (saved friction state)",
}
_FREE_STATE_KEYS = {
    "s": "the free parameters' values",
    "s_velocity": "their rates (1/s)",
    "pinned": "true/false per parameter (held at an end, on_exit = clamp)",
    "exited": "true/false per parameter (left [0, 1], on_exit = release)",
}
_FRICTION_STATE_KEYS = {
    "stuck": "true/false per free parameter (held by friction)",
    "dir": "per free parameter: the slip direction friction opposes (-1, 0 or 1)",
    "normal": "per free parameter: the last step's normal force f_n (N)",
    "tangential": "per free parameter: the last step's force along the curve f_t (N)",
    "applied": "the known force (N, 3 numbers) of friction and drive in the last step",
}
#: A constraint owns at most four free parameters (a link sliding on two surfaces).
_MAX_FREE = 4


def _surface_budget(constraints: list, body_n: dict, ck: _Checker) -> None:
    """At most MAX_SURFACE_CONSTRAINTS constraints on surfaces, per surface (constraints on it)
    x (its control points) at most MAX_SURFACE_LOAD, and at most MAX_COUPLINGS constraints
    joining two bodies (the engine's cost grows fast with these: limits.py)."""
    on: dict[str, int] = {}
    count = couplings = 0
    for i, c in enumerate(constraints):
        keys = [f.key for f in KINDS[c["type"]].fields if f.check in ("body", "curve", "surface")]
        bodies = {c[k] for k in keys if k in c}
        if len(bodies) > 1:
            couplings += 1
            if couplings > L.MAX_COUPLINGS:
                ck.fail(
                    f"constraints[{i}]",
                    f"at most {L.MAX_COUPLINGS} constraints joining two bodies, got more",
                )
        surfaces = {b for b in bodies if _is_surface(body_n, b)}
        if not surfaces:
            continue
        count += 1
        if count > L.MAX_SURFACE_CONSTRAINTS:
            ck.fail(
                f"constraints[{i}]",
                f"at most {L.MAX_SURFACE_CONSTRAINTS} constraints on surfaces, got more",
            )
        for name in sorted(surfaces):
            on[name] = on.get(name, 0) + 1
            nu, nv = body_n[name]
            if on[name] * nu * nv > L.MAX_SURFACE_LOAD:
                ck.fail(
                    f"constraints[{i}]",
                    f"at most {L.MAX_SURFACE_LOAD // (nu * nv)} constraints on the {nu} x {nv} "
                    f"surface {name!r} (constraints x control points at most "
                    f"{L.MAX_SURFACE_LOAD}), got {on[name]}",
                )


def _search_budget(constraints: list, body_n: dict, ck: _Checker) -> None:
    """The engine finds the start parameter of a kind whose ``where`` is optional by sampling
    its body (32 samples per span of a curve, 256 per span pair of a surface) when the entry
    gives a target and no ``s``/``uv``: the samples of all such searches are bounded."""
    total = 0
    for i, c in enumerate(constraints):
        if KINDS[c["type"]].where != "optional" or "s" in c or "uv" in c or "target" not in c:
            continue
        n = body_n[c["body"]]
        surface = isinstance(n, tuple)
        total += 256 * (n[0] - 1) * (n[1] - 1) if surface else 32 * (n - 1)
        if total > L.MAX_SEARCH_SAMPLES:
            key = "uv" if surface else "s"
            ck.fail(
                f"constraints[{i}].{key}",
                f"missing: the closest-point searches of the constraints without {key} would "
                f"take {total} samples of their bodies, at most {L.MAX_SEARCH_SAMPLES} "
                f"(give {key})",
            )


def _count(n) -> int:
    """Control points of a body: ``n`` (curve) or ``nu * nv`` (surface)."""
    return n[0] * n[1] if isinstance(n, tuple) else n


def _known(names: dict) -> str:
    if not names:
        return " (the scene defines none)"
    return " (known: " + L.clip(", ".join(sorted(names)), 200) + ")"


def _is_surface(body_n: dict, name) -> bool:
    """Whether the body ``name`` is a surface (body_n holds (nu, nv) for surfaces)."""
    return isinstance(body_n.get(name), tuple)


def _uv_pair(v, path, ck: _Checker) -> list:
    uv = ck.vector(v, path, size=2)
    for k, x in enumerate(uv):
        if not 0.0 <= x <= 1.0:
            ck.fail(_join(path, k), f"expected a surface parameter in [0, 1], got {x!r}")
    return uv


def _where(c, path, ck: _Checker, body_n: dict, body: str, *, required: bool) -> dict:
    """The point of a body a constraint or probe holds: ``s`` on a curve, ``uv`` on a surface."""
    if _is_surface(body_n, body):
        if "s" in c:
            ck.fail(path + ".s", f"{body!r} is a surface: give its point as uv = [u, v], not s")
        if "uv" in c:
            return {"uv": _uv_pair(c["uv"], path + ".uv", ck)}
        if required:
            ck.fail(path + ".uv", f"missing required key ({body!r} is a surface: uv = [u, v])")
        return {}
    if "uv" in c:
        ck.fail(path + ".uv", f"{body!r} is a curve: give its point as s, not uv")
    if "s" in c:
        return {"s": ck.param(c["s"], path + ".s")}
    if required:
        ck.fail(path + ".s", f"missing required key ({body!r} is a curve: s in [0, 1])")
    return {}


def _at(v, path, ck: _Checker, body_n: dict, body: str):
    if _is_surface(body_n, body):
        return _uv_pair(v, path, ck)
    return ck.param(v, path)


def _body_ref(v, path, ck: _Checker, body_n: dict) -> str:
    name = ck.name(v, path)
    if name not in body_n:
        ck.fail(
            path,
            f"expected the name of a body, got {echo(name)} (bodies: "
            + L.clip(", ".join(body_n), 200)
            + ")",
        )
    return name


def _free_state(st, path, ck: _Checker) -> dict:
    """A constraint's saved ``state``: equal-length arrays; the engine checks the values."""
    ck.table(st, path, _FREE_STATE_KEYS, ("s", "s_velocity"))
    out = {
        "s": ck.numbers(st["s"], path + ".s", min_count=1, max_count=_MAX_FREE, what="values"),
        "s_velocity": ck.numbers(st["s_velocity"], path + ".s_velocity", max_count=_MAX_FREE),
    }
    for k in ("pinned", "exited"):
        v = st.get(k, [False] * len(out["s"]))
        if not isinstance(v, list) or len(v) > _MAX_FREE:
            ck.fail(_join(path, k), f"expected an array of at most {_MAX_FREE} true/false")
        out[k] = [ck.boolean(x, _join(_join(path, k), i)) for i, x in enumerate(v)]
    for k in ("s_velocity", "pinned", "exited"):
        if len(out[k]) != len(out["s"]):
            ck.fail(_join(path, k), f"expected {len(out['s'])} entries (one per value of s)")
    return out


def _friction_state(st, path, ck: _Checker) -> dict:
    """A constraint's saved ``friction_state`` (issue 10, constraint/slide.rs): equal-length
    arrays, one entry per free parameter; the engine checks the values."""
    ck.table(st, path, _FRICTION_STATE_KEYS, tuple(_FRICTION_STATE_KEYS))
    v = st["stuck"]
    if not isinstance(v, list) or len(v) > _MAX_FREE:
        ck.fail(path + ".stuck", f"expected an array of at most {_MAX_FREE} true/false")
    out: dict = {"stuck": [ck.boolean(x, _join(path + ".stuck", i)) for i, x in enumerate(v)]}
    for k in ("dir", "normal", "tangential"):
        out[k] = ck.numbers(st[k], _join(path, k), max_count=_MAX_FREE)
        if len(out[k]) != len(out["stuck"]):
            n = len(out["stuck"])
            ck.fail(_join(path, k), f"expected {n} entries (one per value of stuck)")
    out["applied"] = ck.numbers(st["applied"], path + ".applied", min_count=3, max_count=3)
    return out


def _validate_constraint(c, path, ck: _Checker, body_n: dict, index: int) -> dict:
    """One [[constraints]] table, checked field by field as its registry entry declares."""
    if not isinstance(c, dict):
        ck.fail(path, f"expected a table, got {_describe(c)}")
    if "type" not in c:
        ck.fail(path + ".type", "missing required key (one of " + ", ".join(CONSTRAINT_TYPES) + ")")
    t = ck.string(c["type"], path + ".type", CONSTRAINT_TYPES)
    kind = KINDS[t]
    keys = {**_COMMON_CONSTRAINT_KEYS, **{f.key: f.doc for f in kind.fields}}
    ck.table(c, path, keys, tuple(f.key for f in kind.fields if f.required))
    out: dict = {"type": t}
    out["name"] = ck.name(c["name"], path + ".name") if "name" in c else f"{t}{index}"
    out["active"] = ck.boolean(c.get("active", True), path + ".active")
    if "state" in c:
        out["state"] = _free_state(c["state"], path + ".state", ck)
    if "last_force" in c:
        kp = path + ".last_force"
        out["last_force"] = ck.numbers(c["last_force"], kp, min_count=3, max_count=3)
    if "friction_state" in c:
        out["friction_state"] = _friction_state(c["friction_state"], path + ".friction_state", ck)
    for f in kind.fields:  # bodies first: where a parameter lies depends on them
        if f.check in ("body", "curve", "surface") and f.key in c:
            kp = _join(path, f.key)
            name = out[f.key] = _body_ref(c[f.key], kp, ck, body_n)
            if f.check == "curve" and _is_surface(body_n, name):
                ck.fail(
                    kp, f"expected a curve body (a {t} works on curves only), {name!r} is a surface"
                )
            if f.check == "surface" and not _is_surface(body_n, name):
                ck.fail(kp, f"expected a surface body, {name!r} is a curve")
    if kind.where:
        out.update(_where(c, path, ck, body_n, out["body"], required=kind.where == "required"))
    for f in kind.fields:
        if f.key not in c or f.key in out:
            continue
        kp, v = _join(path, f.key), c[f.key]
        if f.check == "param":
            out[f.key] = ck.param(v, kp)
        elif f.check == "uv":
            out[f.key] = _uv_pair(v, kp, ck)
        elif f.check == "at":
            out[f.key] = _at(v, kp, ck, body_n, out[f.side])
        elif f.check in ("vector", "nonzero"):
            out[f.key] = ck.vector(v, kp, nonzero=f.check == "nonzero")
        elif f.check == "axes":
            out[f.key] = ck.string(v, kp, AXES_CHOICES)
        elif f.check == "on_exit":
            out[f.key] = ck.string(v, kp, ON_EXIT)
        elif f.check == "bool":
            out[f.key] = ck.boolean(v, kp)
        elif f.check == "friction":  # issue 10: Coulomb μ at the free parameters
            out[f.key] = ck.number(v, kp, ge=0.0)
        elif f.check == "real":  # issue 10: a drive's speed (m/s) or force (N)
            out[f.key] = ck.number(v, kp)
        elif f.check == "ref":
            out[f.key] = ck.name(v, kp)
        elif f.check == "index":
            n = body_n[out["body"]]
            idx = ck.integer(v, kp, ge=0)
            if idx >= n:
                ck.fail(
                    kp,
                    f"expected a control point index in 0..{n - 1} (body "
                    f"{out['body']!r} has {n} control points), got {idx}",
                )
            out[f.key] = idx
        else:  # pragma: no cover - a registry entry with a check this schema does not know
            raise AssertionError(f"registry field {t}.{f.key}: unknown check {f.check!r}")
    err = kind.check(out, _is_surface(body_n, out.get("body")))
    if err is not None:
        ck.fail(_join(path, err[0]), err[1])
    return out
