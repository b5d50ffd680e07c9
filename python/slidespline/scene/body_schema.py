"""Scene-file bodies: curves (``points`` or ``generator``) and surfaces (``grid`` or
``generator``), their degrees, knots, physical parameters, springs or cloth and saved state."""

from __future__ import annotations

from . import limits as L
from .checker import _Checker, _describe, _join
from .generators import _generate, _generate_surface, _points_word

CURVE_KINDS = ("bspline", "uniform_bspline", "catmull_rom")
SURFACE_KINDS = ("bspline_surface", "uniform_bspline_surface", "catmull_rom_surface")
BODY_KINDS = CURVE_KINDS + SURFACE_KINDS
_BODY_KEYS = {
    "name": "a name",
    "kind": "one of " + ", ".join(BODY_KINDS),
    "points": "an array of [x, y, z] control points (curves)",
    "grid": "an array of nu rows of nv [x, y, z] control points (surfaces)",
    "generator": "a table (type = line | circle | polyline | helix | plane)",
    "degree": "an integer >= 1 (surfaces: or a pair [du, dv])",
    "knots": "an array of numbers (surfaces: a pair [knots_u, knots_v])",
    "mass": "a number > 0 (kg)",
    "density": "a number > 0 (instead of mass: kg/m along a curve's rest shape, kg/m^2 over a "
    "surface's rest area)",
    "stretch_stiffness": "a number >= 0 (curves: EA, N; surfaces: E t, N/m)",
    "bend_stiffness": "a number >= 0 (curves: EI, N m^2; surfaces: D, N m)",
    "radius": "a number >= 0 (m; curves)",
    "poisson": "a number in [0, 0.5] (surfaces; default 0.3)",
    "thickness": "a number >= 0 (m; surfaces)",
    "stretch": "a number >= 0",
    "bend": "a number >= 0",
    "damping": "a number >= 0",
    "springs": "a table with stretch, bend, samples (curves)",
    "cloth": "a table with stretch, shear, bend, samples (surfaces)",
    "state": "a table with control_points, velocities",
    "color": "a matplotlib colour string",
}
# A physical material on a curve (docs/materials.md): any of these keys makes one; the rest
# shape is the construction shape (``points`` / ``generator``), not the saved state.
MATERIAL_KEYS = ("density", "stretch_stiffness", "bend_stiffness", "radius")
# A physical material on a surface (docs/materials.md, "Surfaces"): the same rule.
SURFACE_MATERIAL_KEYS = ("density", "stretch_stiffness", "poisson", "bend_stiffness", "thickness")
_SPRINGS_KEYS = {"stretch": "a number >= 0", "bend": "a number >= 0", "samples": "an integer >= 1"}
_CLOTH_KEYS = {
    "stretch": "a number >= 0",
    "shear": "a number >= 0",
    "bend": "a number >= 0",
    "samples": "an integer >= 1",
}
_STATE_KEYS = {
    "control_points": "an array of [x, y, z] points",
    "velocities": "an array of [x, y, z] vectors",
}

_CURVE_STATE_KEYS = {"kinks": "an array of increasing numbers in (0, 1) (the kink knots, issue 15)"}


def _validate_body(b, path, ck: _Checker, body_n: dict, budget: int = L.MAX_CONTROL_POINTS) -> dict:
    """One [[bodies]] table; ``budget``: control points the scene's earlier bodies left over."""
    ck.table(b, path, _BODY_KEYS, ("name", "kind"))
    out: dict = {"name": ck.name(b["name"], path + ".name")}
    if out["name"] in body_n:
        ck.fail(path + ".name", f"duplicate body name {out['name']!r}")
    kind = out["kind"] = ck.string(b["kind"], path + ".kind", BODY_KINDS)
    if kind in SURFACE_KINDS:
        if "radius" in b:
            ck.fail(
                path + ".radius",
                f"not allowed for the surface kind {kind!r} (a surface's physical material "
                "takes thickness)",
            )
        _mass_or_density(b, path, ck, "kg/m^2")
        return _validate_surface(b, path, ck, body_n, out, budget)
    for k in ("poisson", "thickness"):
        if k in b:
            ck.fail(
                _join(path, k),
                f"not allowed for the curve kind {kind!r} (surfaces only; a curve's material "
                "takes density, stretch_stiffness, bend_stiffness, radius)",
            )
    _mass_or_density(b, path, ck)
    for k in ("grid", "cloth"):
        if k in b:
            ck.fail(
                _join(path, k),
                f"not allowed for the curve kind {kind!r} (surfaces only: kind = "
                "'bspline_surface', ...)",
            )
    if ("points" in b) == ("generator" in b):
        ck.fail(
            path + ".points" if "points" not in b else path + ".generator",
            "give exactly one of points or generator",
        )
    if "points" in b:
        pts = ck.points(
            b["points"], path + ".points", min_count=2, max_count=budget, what=_points_word(budget)
        )
    else:
        pts = _generate(b["generator"], path + ".generator", ck, budget)
    n = len(pts)
    if kind == "bspline":
        deg = ck.integer(
            b.get("degree", 3), path + ".degree", ge=1, le=L.MAX_DEGREE, what="(the largest degree)"
        )
        if n < deg + 1:
            ck.fail(
                path + (".points" if "points" in b else ".generator.n"),
                f"a degree-{deg} B-spline needs at least {deg + 1} control points, got {n}",
            )
        out["degree"] = deg
        if "knots" in b:
            kn = ck.numbers(b["knots"], path + ".knots", max_count=n + deg + 1, what="knots")
            if len(kn) != n + deg + 1:
                ck.fail(
                    path + ".knots",
                    f"expected {n + deg + 1} knots (n + degree + 1 with "
                    f"n = {n}, degree = {deg}), got {len(kn)}",
                )
            for k in range(1, len(kn)):
                if kn[k] < kn[k - 1]:
                    ck.fail(
                        f"{path}.knots[{k}]",
                        f"expected non-decreasing knots, got {kn[k]!r} after {kn[k - 1]!r}",
                    )
            if not kn[n] > kn[deg]:
                ck.fail(path + ".knots", "expected a non-empty domain (knots[degree] < knots[n])")
            out["knots"] = kn
    else:
        for k in ("degree", "knots"):
            if k in b:
                if k == "degree" and b[k] == 3 and not isinstance(b[k], bool):
                    continue
                ck.fail(
                    _join(path, k),
                    f"not allowed for kind {kind!r} (it is a uniform "
                    "cubic curve); remove it or use kind = 'bspline'",
                )
        if n < 4:
            ck.fail(
                path + (".points" if "points" in b else ".generator.n"),
                f"a {kind} curve needs at least 4 control points, got {n}",
            )
    out["points"] = pts
    for k in ("mass",) + MATERIAL_KEYS:
        if k in b:
            top = L.MAX_COORDINATE if k == "radius" else None
            out[k] = ck.number(b[k], _join(path, k), limit=top)
    for k in ("stretch", "bend", "damping"):
        out[k] = ck.number(b.get(k, 0.0), _join(path, k))
    if "springs" in b:
        sp = ck.table(b["springs"], path + ".springs", _SPRINGS_KEYS)
        out["springs"] = {
            "stretch": ck.number(sp.get("stretch", 0.0), path + ".springs.stretch"),
            "bend": ck.number(sp.get("bend", 0.0), path + ".springs.bend"),
            "samples": _samples(sp.get("samples", 4), path + ".springs.samples", ck, n, 1),
        }
    if "color" in b:
        out["color"] = ck.string(b["color"], path + ".color")
    if "state" in b:
        st = ck.table(b["state"], path + ".state", {**_STATE_KEYS, **_CURVE_STATE_KEYS})
        state = {}
        if "kinks" in st:
            # The kink knots the saved control points belong to (issue 15); the engine checks
            # that they can be made (increasing, in (0, 1), apart) when the curve gets them.
            state["kinks"] = ck.numbers(st["kinks"], f"{path}.state.kinks", max_count=n)
        for k in _STATE_KEYS:
            if k in st:
                arr = ck.points(
                    st[k], f"{path}.state.{k}", max_count=n, what="rows (one per control point)"
                )
                if len(arr) != n:
                    ck.fail(
                        f"{path}.state.{k}",
                        f"expected {n} rows (one per control point), got {len(arr)}",
                    )
                state[k] = arr
        out["state"] = state
    body_n[out["name"]] = n
    return out


def _validate_surface(b, path, ck: _Checker, body_n: dict, out: dict, budget: int) -> dict:
    kind = out["kind"]
    for k in ("points", "springs"):
        if k in b:
            alt = "grid" if k == "points" else "cloth"
            ck.fail(_join(path, k), f"not allowed for the surface kind {kind!r} (use {alt})")
    if ("grid" in b) == ("generator" in b):
        ck.fail(
            path + ".grid" if "grid" not in b else path + ".generator",
            "give exactly one of grid or generator",
        )
    if "grid" in b:
        grid = _grid(b["grid"], path + ".grid", ck, budget)
    else:
        grid = _generate_surface(b["generator"], path + ".generator", ck, budget)
    nu, nv = len(grid), len(grid[0])
    where = path + (".grid" if "grid" in b else ".generator.n")
    if kind == "bspline_surface":
        d = b.get("degree", 3)
        if isinstance(d, list):
            if len(d) != 2:
                ck.fail(path + ".degree", f"expected an integer or [du, dv], got {_describe(d)}")
            deg = [
                ck.integer(
                    x, f"{path}.degree[{k}]", ge=1, le=L.MAX_DEGREE, what="(the largest degree)"
                )
                for k, x in enumerate(d)
            ]
        else:
            deg = [
                ck.integer(d, path + ".degree", ge=1, le=L.MAX_DEGREE, what="(the largest degree)")
            ] * 2
        for k, (n, dk) in enumerate(zip((nu, nv), deg)):
            if n < dk + 1:
                ck.fail(
                    where,
                    f"a degree-{dk} direction needs at least {dk + 1} control points, got "
                    f"{n} in the {'uv'[k]} direction",
                )
        out["degree"] = deg
        if "knots" in b:
            kn = b["knots"]
            if not isinstance(kn, list) or len(kn) != 2:
                ck.fail(
                    path + ".knots",
                    f"expected a pair [knots_u, knots_v] of arrays, got {_describe(kn)}",
                )
            pair = []
            for k, (n, dk) in enumerate(zip((nu, nv), deg)):
                kp = f"{path}.knots[{k}]"
                vals = ck.numbers(kn[k], kp, max_count=n + dk + 1, what="knots")
                if len(vals) != n + dk + 1:
                    ck.fail(
                        kp,
                        f"expected {n + dk + 1} knots (n + degree + 1 with n = {n}, "
                        f"degree = {dk}), got {len(vals)}",
                    )
                for j in range(1, len(vals)):
                    if vals[j] < vals[j - 1]:
                        ck.fail(
                            f"{kp}[{j}]",
                            f"expected non-decreasing knots, got {vals[j]!r} after {vals[j - 1]!r}",
                        )
                if not vals[n] > vals[dk]:
                    ck.fail(kp, "expected a non-empty domain (knots[degree] < knots[n])")
                pair.append(vals)
            out["knots"] = pair
    else:
        for k in ("degree", "knots"):
            if k in b:
                if k == "degree" and b[k] in (3, [3, 3]) and not isinstance(b[k], bool):
                    continue
                ck.fail(
                    _join(path, k),
                    f"not allowed for kind {kind!r} (it is a uniform bicubic surface); "
                    "remove it or use kind = 'bspline_surface'",
                )
        if nu < 4 or nv < 4:
            ck.fail(where, f"a {kind} needs at least 4 x 4 control points, got {nu} x {nv}")
    out["grid"] = grid
    bounds = {"mass": {}, "density": {"gt": 0.0}, "poisson": {"ge": 0.0, "le": 0.5}}
    for k in ("mass",) + SURFACE_MATERIAL_KEYS:
        if k in b:
            out[k] = ck.number(b[k], _join(path, k), **bounds.get(k, {"ge": 0.0}))
    for k in ("stretch", "bend", "damping"):
        out[k] = ck.number(b.get(k, 0.0), _join(path, k))
    if "cloth" in b:
        cl = ck.table(b["cloth"], path + ".cloth", _CLOTH_KEYS)
        out["cloth"] = {
            k: ck.number(cl.get(k, 0.0), f"{path}.cloth.{k}") for k in ("stretch", "shear", "bend")
        }
        out["cloth"]["samples"] = _samples(
            cl.get("samples", 2), path + ".cloth.samples", ck, nu * nv, 2
        )
    if "color" in b:
        out["color"] = ck.string(b["color"], path + ".color")
    if "state" in b:
        st = ck.table(b["state"], path + ".state", _STATE_KEYS)
        state = {}
        for k in _STATE_KEYS:
            if k in st:
                arr = _grid(st[k], f"{path}.state.{k}", ck, nu * nv)
                if (len(arr), len(arr[0])) != (nu, nv):
                    ck.fail(
                        f"{path}.state.{k}",
                        f"expected {nu} x {nv} rows of points (the control grid), got "
                        f"{len(arr)} x {len(arr[0])}",
                    )
                state[k] = arr
        out["state"] = state
    body_n[out["name"]] = (nu, nv)
    return out


def _mass_or_density(b: dict, path: str, ck: _Checker, unit: str = "kg/m") -> None:
    """A body needs ``mass`` (kg), or ``density`` (kg/m on a curve, kg/m^2 on a surface) with
    a physical material, not both (``World.add_curve`` / ``add_surface``: the mass is the
    density times the rest length or area)."""
    rest = "rest length" if unit == "kg/m" else "rest area"
    if "mass" in b and "density" in b:
        ck.fail(
            path + ".density",
            f"give either mass (kg) or density ({unit}), not both (the mass is density x {rest})",
        )
    if "mass" not in b and "density" not in b:
        ck.fail(
            path + ".mass",
            f"missing required key ({_BODY_KEYS['mass']}, or density in {unit} for a physical "
            "material)",
        )


def _samples(v, path, ck: _Checker, points: int, power: int) -> int:
    """Spring samples per span: at most MAX_SAMPLES, and ``samples**power * points`` (the
    engine's spring count, ``power`` 1 on a curve, 2 on a surface) at most MAX_SPRING_SAMPLES."""
    k = ck.integer(v, path, le=L.MAX_SAMPLES, what="samples per span")
    if k > 0 and k**power * points > L.MAX_SPRING_SAMPLES:
        ck.fail(
            path,
            f"at most {L.MAX_SPRING_SAMPLES} spring samples per body (samples"
            f"{'' if power == 1 else '**2'} x {points} control points), got {k**power * points}",
        )
    return k


def _grid(v, path, ck: _Checker, budget: int = L.MAX_CONTROL_POINTS) -> list:
    """An array of nu rows of nv [x, y, z] points (all rows the same length), at most
    ``budget`` points in all (counted before the points are converted)."""
    if not isinstance(v, list) or not v or not all(isinstance(r, list) for r in v):
        ck.fail(path, f"expected an array of rows of [x, y, z] points, got {_describe(v)}")
    total = sum(len(r) for r in v[: budget + 1])
    if len(v) > budget or total > budget:
        ck.fail(path, f"at most {budget} {_points_word(budget)}, got {max(total, len(v))} or more")
    rows = [ck.points(r, _join(path, i)) for i, r in enumerate(v)]
    for i, r in enumerate(rows):
        if len(r) != len(rows[0]):
            ck.fail(
                _join(path, i),
                f"expected {len(rows[0])} points (the length of row 0), got {len(r)}",
            )
    return rows
