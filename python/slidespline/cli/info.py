"""``slidespline scenes`` and ``slidespline info SCENE``: the shipped scenes, and what a scene
holds (bodies, DOFs, constraints, free variables, probes, obstacles, script, scenery).
"""

from __future__ import annotations

from .common import _load


def cmd_scenes(args) -> int:
    from ..scene import scene_descriptions

    desc = scene_descriptions()
    if not desc:
        print("no shipped scenes found")
        return 0
    width = max(len(n) for n in desc)
    for name, d in desc.items():
        print(f"{name:<{width}}  {d}")
    return 0


def _slide_info(h) -> str:
    """Friction and drive of a constraint's free parameters (issue 10), if any."""
    parts = []
    if getattr(h, "friction", 0.0):
        parts.append(f"friction {h.friction:g}")
    if getattr(h, "speed", None) is not None:
        parts.append(f"speed {h.speed:g} m/s")
    if getattr(h, "drive_force", None) is not None:
        parts.append(f"force {h.drive_force:g} N")
    return ("  " + ", ".join(parts)) if parts else ""


def cmd_info(args) -> int:
    sc = _load(args.scene)
    spec = sc.spec
    w = spec["world"]
    print(f"scene       {sc.name}: {sc.description}")
    if spec["scene"].get("figure"):
        print(f"figure      {spec['scene']['figure']}")
    print(f"file        {sc.source}")
    world = sc.world
    tau = world.tau
    print(
        f"world       timestep {world.timestep:g} s, gravity {tuple(w['gravity'])}, solver "
        f"{world.solver}, epsilon {world.epsilon:g}, tau "
        f"{'default' if tau is None else f'{tau:g} s'}, integrator {world.integrator}"
        + (f" (drift {world.drift:g})" if world.integrator == "implicit" else "")
    )
    print(
        f"run         t = {sc.time:g} s to {sc.duration:g} s "
        f"({max(0, round((sc.duration - sc.time) / world.timestep))} steps)"
    )
    dofs = 0
    print(f"bodies      {len(spec['bodies'])}")
    for b in spec["bodies"]:
        c = sc.bodies[b["name"]]
        if "grid" in b:  # a surface
            nu, nv = c.shape
            dofs += 3 * nu * nv
            deg = f" degree {tuple(b['degree'])}" if "degree" in b else ""
            cloth = ""
            if "cloth" in b:
                cl = b["cloth"]
                cloth = f", cloth {cl['stretch']:g}/{cl['shear']:g}/{cl['bend']:g} x{cl['samples']}"
            sm = c.material  # docs/materials.md "Surfaces": kg/m^2, N/m, -, N m, m
            smat = (
                ""
                if sm is None
                else f", material density {sm['density']:g} kg/m^2, E t {sm['stretch_stiffness']:g}"
                f" N/m, poisson {sm['poisson']:g}, D {sm['bend_stiffness']:g} N m, thickness "
                f"{sm['thickness']:g} m"
            )
            print(
                f"  {b['name']:<14} {b['kind']}{deg}, {nu}x{nv} control points "
                f"({3 * nu * nv} DOFs), mass {float(c.mass):g} kg, stretch {b['stretch']:g}, "
                f"bend {b['bend']:g}, damping {b['damping']:g}{cloth}{smat}"
            )
            continue
        n = int(c.n)
        dofs += 3 * n
        deg = f" degree {b['degree']}" if b["kind"] == "bspline" else ""
        springs = ""
        if "springs" in b:
            sp = b["springs"]
            springs = f", springs {sp['stretch']:g}/{sp['bend']:g} x{sp['samples']}"
        mat = c.material  # docs/materials.md: density kg/m, EA N, EI N m^2, radius m
        material = (
            ""
            if mat is None
            else f", material density {mat['density']:g} kg/m, EA {mat['stretch_stiffness']:g} N,"
            f" EI {mat['bend_stiffness']:g} N m^2, radius {mat['radius']:g} m"
        )
        print(
            f"  {b['name']:<14} {b['kind']}{deg}, {n} control points ({3 * n} DOFs), "
            f"mass {float(c.mass):g} kg, length {float(c.length()):.4g} m, stretch "
            f"{b['stretch']:g}, bend {b['bend']:g}, damping {b['damping']:g}{springs}{material}"
        )
    nfree = 0
    nact = 0
    print(f"constraints {len(spec['constraints'])}")
    for c in spec["constraints"]:
        h = sc.objects[c["name"]]
        prefix = c["name"] + "."
        fvals = {
            k[len(prefix) :]: v for k, v in sc.free_parameters().items() if k.startswith(prefix)
        }
        nfree += len(fvals)
        nact += bool(h.active)
        where = (
            c.get("body")
            or c.get("thread")
            or (f"{c['a']}-{c['b']}" if "a" in c else None)
            or f"on {c.get('sliding') or c.get('suture')}"
        )
        fv = ", ".join(f"{a} = {v:.4f}" for a, v in fvals.items())
        extra = f"  free: {fv}" if fv else ""
        extra += _slide_info(h)
        state = "active" if h.active else "inactive"
        print(f"  {c['name']:<14} {c['type']:<17} {where:<10} {state}{extra}")
    if spec["probes"]:
        print(f"probes      {len(spec['probes'])}")
        for p in spec["probes"]:
            print(
                f"  {p['name']:<14} on {p['body']} at "
                + (f"uv = {tuple(p['uv'])}" if "uv" in p else f"s = {p['s']:g}")
                + f", stiffness {p['stiffness']:g}"
            )
    if spec.get("obstacles"):
        from ..scene.obstacle_schema import OBSTACLE_FIELDS

        print(
            f"obstacles   {len(spec['obstacles'])} (contact pieces per span "
            f"{world.contact_subdivisions})"
        )
        for o in spec["obstacles"]:
            h = sc.obstacles[o["name"]]
            fields = ", ".join(
                f"{f} {_fmt(getattr(h, f))}"
                for f, _ in OBSTACLE_FIELDS[o["type"]]
                if getattr(h, f) is not None
            )
            print(f"  {o['name']:<14} {o['type']:<9} {fields}, friction {h.friction:g}")
    print(f"total       {dofs} DOFs, {nfree} free variables, {nact} active constraints")
    scr = spec["script"]
    if scr["paths"] or scr["events"]:
        print("script")
        for p in scr["paths"]:
            print(
                f"  path   {p['object']}.{p['property']}: {len(p['times'])} keys, "
                f"t = {p['times'][0]:g}..{p['times'][-1]:g} s"
            )
        for e in scr["events"]:
            print(f"  event  t = {e['time']:g} s: {e['action']} {e['object']}")
    if spec["scenery"]:
        kinds = {}
        for it in spec["scenery"]:
            kinds[it["type"]] = kinds.get(it["type"], 0) + 1
        print("scenery     " + ", ".join(f"{v} {k}" for k, v in kinds.items()))
    return 0


def _fmt(v) -> str:
    """A number or a vector (or a 3x3 matrix) for ``info``, 4 significant digits."""
    import numpy as np

    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        return f"{float(a):.4g}"
    if a.ndim == 2:
        return "[" + ", ".join(_fmt(r) for r in a) + "]"
    return "(" + ", ".join(f"{x:.4g}" for x in a) + ")"
