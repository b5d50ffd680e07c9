"""Building a world from a validated scene spec: every call goes through the public API, and an
error the engine raises becomes a SceneError naming the scene key it came from."""

from __future__ import annotations

import re

import numpy as np

from ..registry import KINDS
from .body_schema import MATERIAL_KEYS, SURFACE_KINDS, SURFACE_MATERIAL_KEYS
from .checker import _Checker


def _api():
    import slidespline as ss  # late import: slidespline/__init__ imports this module

    return ss


_ARGUMENT = re.compile(r"([A-Za-z_]\w*(?:\.[A-Za-z_]\w*|\[\d+\])*): (.*)$", re.S)


def _build(spec: dict, source: str):
    """Build the world from a validated spec; engine errors become SceneError with a key path."""
    ss = _api()
    ck = _Checker(source)

    def call(path, fn, *args, _entry=None, **kw):
        """``fn(*args, **kw)``; an error naming an argument that is a key of the scene table
        ``_entry`` (``stretch``, ``springs.samples``, ``uv``...) is reported at that key."""
        try:
            return fn(*args, **kw)
        except (ValueError, TypeError, OverflowError) as e:
            m = _ARGUMENT.match(str(e))
            if m and _entry is not None and re.split(r"[.\[]", m[1])[0] in _entry:
                ck.fail(f"{path}.{m[1]}", m[2])
            ck.fail(path, f"rejected by the engine: {e}")

    w = spec["world"]
    kw = {k: w[k] for k in ("timestep", "solver", "epsilon", "tau", "integrator") if k in w}
    world = call("world", ss.World, gravity=tuple(w["gravity"]), _entry=w, **kw)
    if "linear_solver" in w:
        call("world.linear_solver", setattr, world, "linear_solver", w["linear_solver"])
    if "drift" in w:
        call("world", setattr, world, "drift", w["drift"], _entry=w)

    curves = {}
    for i, b in enumerate(spec["bodies"]):
        path = f"bodies[{i}]"
        if b["kind"] in SURFACE_KINDS:
            curves[b["name"]] = _build_surface(world, b, path, call)
            continue
        pts = np.asarray(b["points"], dtype=float)
        if b["kind"] == "bspline":
            shape = call(path, ss.bspline, pts, degree=b["degree"], knots=b.get("knots"))
        elif b["kind"] == "uniform_bspline":
            shape = call(path, ss.uniform_bspline, pts)
        else:
            shape = call(path, ss.catmull_rom, pts)
        springs = None
        if "springs" in b:
            sp = b["springs"]
            springs = call(
                path + ".springs",
                ss.Springs,
                stretch=sp["stretch"],
                bend=sp["bend"],
                samples=sp["samples"],
            )
        # mass or density, and the physical material's keys when given (docs/materials.md)
        material = {k: b[k] for k in ("mass",) + MATERIAL_KEYS if k in b}
        curve = call(
            path,
            world.add_curve,
            shape,
            _entry=b,
            **material,
            stretch=b["stretch"],
            bend=b["bend"],
            damping=b["damping"],
            springs=springs,
        )
        st = b.get("state", {})
        if "kinks" in st:
            kinks = [float(k) for k in st["kinks"]]
            call(path + ".state.kinks", setattr, curve, "kinks", kinks)
        if "control_points" in st:
            cp = np.asarray(st["control_points"], dtype=float)
            call(path + ".state.control_points", setattr, curve, "control_points", cp)
        if "velocities" in st:
            vel = np.asarray(st["velocities"], dtype=float)
            call(path + ".state.velocities", setattr, curve, "velocities", vel)
        curves[b["name"]] = curve

    handles: dict = {}
    # file order, except that a constraint sharing another's free parameter (sliding, suture)
    # comes right after it: a saved world is rebuilt in its original order
    cons = spec["constraints"]
    pos = {c["name"]: i for i, c in enumerate(cons)}

    def place(i):
        ref = cons[i].get("sliding") or cons[i].get("suture")
        return (pos[ref] + 0.5, i) if ref is not None and pos[ref] > i else (i, 0)

    order = sorted(range(len(cons)), key=place)
    for i in order:
        c = spec["constraints"][i]
        path = f"constraints[{i}]"
        obj = call(path, KINDS[c["type"]].build, c, curves, handles, _entry=c)
        obj = call(path, world.add, obj, _entry=c)
        if not c["active"]:
            call(path + ".active", setattr, obj, "active", False)
        if "state" in c:
            call(path + ".state", obj._restore_free_state, c["state"], _entry=c)
        if "last_force" in c:
            force = [float(x) for x in c["last_force"]]
            call(path + ".last_force", world._core.set_last_force, obj._id, force, _entry=c)
        if "friction_state" in c:
            # After friction, drive and state: setting friction starts every parameter stuck
            # (at rest) or slipping (moving); the saved stick/slip state replaces that.
            fs = c["friction_state"]
            call(path + ".friction_state", obj._restore_friction_state, fs, _entry=c)
        handles[c["name"]] = obj

    for i, p in enumerate(spec["probes"]):
        path = f"probes[{i}]"
        opt = {"stiffness": p["stiffness"]}
        if "target" in p:
            opt["target"] = np.asarray(p["target"], dtype=float)
        if "uv" in p:
            opt["uv"] = tuple(p["uv"])
        else:
            opt["s"] = p["s"]
        obj = call(path, ss.Probe, curves[p["body"]], _entry=p, **opt)
        obj = call(path, world.add, obj, _entry=p)
        if not p["active"]:
            call(path + ".active", setattr, obj, "active", False)
        handles[p["name"]] = obj

    offset = 0.0
    if w.get("time", 0.0):
        try:
            world.time = w["time"]
        except AttributeError:
            # the engine's clock is read-only: the scene keeps the offset (time is not part of
            # the dynamics, only of the script)
            offset = w["time"] - float(world.time)
        except (ValueError, TypeError) as e:
            ck.fail("world.time", f"rejected by the engine: {e}")
    return world, curves, handles, offset


def _build_surface(world, b, path, call):
    ss = _api()
    grid = np.asarray(b["grid"], dtype=float)
    if b["kind"] == "bspline_surface":
        knots = tuple(b["knots"]) if "knots" in b else None
        shape = call(path, ss.bspline_surface, grid, degree=tuple(b["degree"]), knots=knots)
    elif b["kind"] == "uniform_bspline_surface":
        shape = call(path, ss.uniform_bspline_surface, grid)
    else:
        shape = call(path, ss.catmull_rom_surface, grid)
    cloth = None
    if "cloth" in b:
        cl = b["cloth"]
        cloth = call(
            path + ".cloth",
            ss.Cloth,
            stretch=cl["stretch"],
            shear=cl["shear"],
            bend=cl["bend"],
            samples=cl["samples"],
        )
    surface = call(
        path,
        world.add_surface,
        shape,
        _entry=b,
        mass=b.get("mass"),
        stretch=b["stretch"],
        bend=b["bend"],
        damping=b["damping"],
        cloth=cloth,
        # a physical material when any of its keys is given (docs/materials.md, "Surfaces")
        **{k: b[k] for k in SURFACE_MATERIAL_KEYS if k in b},
    )
    st = b.get("state", {})
    for k in ("control_points", "velocities"):
        if k in st:
            arr = np.asarray(st[k], dtype=float)
            call(f"{path}.state.{k}", setattr, surface, k, arr)
    return surface


def _build_obstacles(world, spec: dict, source: str, bodies: dict) -> dict:
    """Add the spec's ``[[obstacles]]`` (and ``world.contact_subdivisions``, and the saved
    contacts' warm start) to a built world; returns name -> obstacle handle. Engine errors
    name the key (``obstacles[0].radius``)."""
    from .obstacle_schema import build_obstacle, warm_entries

    ss = _api()
    ck = _Checker(source)

    def call(path, fn, *args, _entry=None):
        try:
            return fn(*args)
        except (ValueError, TypeError, OverflowError) as e:
            m = _ARGUMENT.match(str(e))
            if m and _entry is not None and re.split(r"[.\[]", m[1])[0] in _entry:
                ck.fail(f"{path}.{m[1]}", m[2])
            ck.fail(path, f"rejected by the engine: {e}")

    w = spec["world"]
    if "contact_subdivisions" in w:
        n = w["contact_subdivisions"]
        call("world", setattr, world, "contact_subdivisions", n, _entry=w)
    out = {}
    warm = []
    for i, o in enumerate(spec.get("obstacles", [])):
        path = f"obstacles[{i}]"
        ob = call(path, build_obstacle, ss, o, _entry=o)
        out[o["name"]] = call(path, world.add, ob, _entry=o)
        warm += warm_entries(o, out[o["name"]]._id, lambda name: bodies[name]._id)
    if warm:
        call("obstacles", world._core.set_contact_warm_start, warm)
    return out
