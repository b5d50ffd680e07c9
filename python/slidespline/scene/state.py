"""A live world as scene-file sections: settings, bodies (construction and current state),
constraints (their registry entry's ``save``), probes and obstacles (their current pose)."""

from __future__ import annotations

import numpy as np

from ..registry import kind_of
from .checker import SceneError
from .obstacle_schema import obstacle_spec, obstacle_state

# a body's energies as saved from the live body (a material curve: density instead of mass)
_BODY_PHYSICS = ("mass", "stretch", "bend", "damping")


def _api():
    import slidespline as ss  # late import: slidespline/__init__ imports the scene package

    return ss


def _floats(a):
    arr = np.asarray(a, dtype=float)
    return arr.tolist()


def _surface_kind(kinds) -> str:
    if kinds[0] != kinds[1]:
        raise SceneError(f"save_scene: a surface with kinds {kinds} has no scene-file kind")
    return f"{kinds[0]}_surface"


def _springs_spec(springs, keys) -> dict | None:
    if springs is None:
        return None
    out = {k: float(getattr(springs, k)) for k in keys}
    out["samples"] = int(springs.samples)
    return out


def _body_spec(body, name: str) -> dict:
    """A scene-file body from a live curve or surface: its construction (the initial control
    points, the rest shape of its springs) and its current state."""
    if isinstance(body, _api().Surface):
        b = {"name": name, "kind": _surface_kind(body.kind)}
        if b["kind"] == "bspline_surface":
            b["degree"] = [int(d) for d in body.degree]
            b["knots"] = [_floats(k) for k in body.knots]
        cloth = _springs_spec(body.cloth, ("stretch", "shear", "bend"))
        b.update({"cloth": cloth} if cloth else {}, grid=_floats(body.initial_control_points))
        if body.material is not None:
            # density (kg/m^2; the mass is density x rest area), E t, nu, D, thickness; the
            # rest shape is the initial shape, which ``grid`` holds.
            b.update({k: float(v) for k, v in body.material.items() if k != "rest_area"})
    else:
        b = {"name": name, "kind": str(body.kind)}
        if b["kind"] == "bspline":
            b.update(degree=int(body.degree), knots=_floats(body.knots))
        springs = _springs_spec(body.springs, ("stretch", "bend"))
        b.update(
            {"springs": springs} if springs else {}, points=_floats(body.initial_control_points)
        )
        if body.material is not None:
            # A physical material: density (kg/m; the mass is density x rest length), EA, EI and
            # radius. Its rest shape is the initial shape, which ``points`` holds.
            b.update({k: float(v) for k, v in body.material.items()})
    for k in ("stretch", "bend", "damping") if "density" in b else _BODY_PHYSICS:
        b[k] = float(getattr(body, k))
    b["state"] = {
        "control_points": _floats(body.control_points),
        "velocities": _floats(body.velocities),
    }
    # The control points belong to the basis with the kink knots (issue 15).
    kinks = getattr(body, "kinks", [])
    if kinks:
        b["state"]["kinks"] = [float(k) for k in kinks]
    return b


def _constraint_spec(h, name: str, name_of) -> dict:
    """A scene-file constraint from a live handle (its registry entry's ``save``)."""
    kind = kind_of(h)
    out = {"type": kind.name, "name": name, **kind.save(h, name_of)}
    # The enabled flag, and the free parameters' whole state: a parameter that left [0, 1]
    # (exited) or is held at an end (pinned) is saved as such, so the reload is exact.
    out["active"] = bool(h.enabled)
    if hasattr(h, "free_state"):
        st = h.free_state
        if any(st["s_velocity"]) or any(st["pinned"]) or any(st["exited"]):
            out["state"] = {k: [type(x)(x) for x in v] for k, v in st.items()}
    # The force its multiplier applied in the last step: the next implicit step linearises the
    # sliding points' geometric stiffness about it (integrator/implicit/geometric.rs), so the
    # reload continues bit-for-bit. Not written before the first step (zero).
    force = [float(x) for x in h._world._core.last_force(h._id)]
    if any(force):
        out["last_force"] = force
    # The friction state (issue 10): stuck or slipping, the slip direction, the last step's
    # f_n (a slipping ring's Coulomb force uses it) and f_t, the known force: without it a ring
    # that slips at the save would reload stuck and the continuation would differ.
    fs = h.friction_state if hasattr(h, "friction_state") else None
    if fs and fs["stuck"]:
        out["friction_state"] = fs
    return out


def _probe_spec(h, name: str, name_of) -> dict:
    p = {"name": name, "body": name_of(h.curve)}
    p.update({"uv": [float(x) for x in h.uv]} if h.uv is not None else {"s": float(h.s)})
    p.update(target=_floats(h.target), stiffness=float(h.stiffness), active=bool(h.active))
    return p


def world_spec(world, names: dict | None = None) -> dict:
    """The world's settings, bodies, constraints and probes as scene-file sections.

    ``names`` maps ``id(handle)`` to a name; handles without one get ``curve0``, ``surface1``,
    ``slidingpoint2``, ``probe0``, ... Bodies, constraints and probes are listed in the order
    they were added (the engine's order, so that a reloaded world solves the same rows)."""
    names = dict(names or {})
    ss = _api()
    if not isinstance(world, ss.World):
        raise TypeError(f"save_scene() takes a Scene or a World, not {type(world).__name__}")

    def name(h, default: str) -> str:
        return names.setdefault(id(h), default)

    def name_of(h) -> str:
        if id(h) not in names:
            raise SceneError(f"save_scene: {h!r} refers to an object that is not in this world")
        return names[id(h)]

    w = {
        "timestep": float(world.timestep),
        "gravity": _floats(world.gravity),
        "solver": str(world.solver),
        # always written: a file must not change integrator when the engine's default does
        "integrator": str(world.integrator),
        "drift": float(world.drift),
        "linear_solver": str(world.linear_solver),
        "epsilon": float(world.epsilon),
    }
    if not world.tau_follows_timestep:
        w["tau"] = float(world.tau)
    w["time"] = float(world.time)
    if world.obstacles:  # only then: files without obstacles keep their text
        w["contact_subdivisions"] = int(world.contact_subdivisions)
    bodies = []
    for i, b in enumerate(world.bodies):
        kind = "surface" if isinstance(b, ss.Surface) else "curve"
        bodies.append(_body_spec(b, name(b, f"{kind}{i}")))
    constraints = [
        _constraint_spec(h, name(h, f"{type(h).__name__.lower()}{i}"), name_of)
        for i, h in enumerate(world.constraints)
    ]
    probes = [_probe_spec(h, name(h, f"probe{i}"), name_of) for i, h in enumerate(world.probes)]
    # the contacts' warm start, per obstacle, so that a reloaded world continues exactly
    warm: dict = {}
    for e in world._core.contact_warm_start():
        warm.setdefault(e["obstacle"], []).append(e)
    curves = world._curve_handles()
    obstacles = [
        obstacle_spec(
            h,
            name(h, f"{h.kind.lower()}{i}"),
            state=obstacle_state(warm.get(h._id, []), lambda b: name_of(curves[b])),
        )
        for i, h in enumerate(world.obstacles)
    ]
    return {
        "world": w,
        "bodies": bodies,
        "constraints": constraints,
        "probes": probes,
        "obstacles": obstacles,
    }


def _spec_from_world(world) -> dict:
    """Describe a bare World (no Scene) as a spec; names are generated."""
    spec: dict = {"scene": {"name": "world", "description": "saved from a World"}}
    spec.update(world_spec(world))
    spec["script"] = {"duration": max(1.0, float(world.time) + 1.0), "paths": [], "events": []}
    spec["scenery"] = []
    spec["view"] = {}
    return spec
