"""The ``slidespline`` command line: run shipped or user scenes, list them, draw pictures.

    slidespline scenes
    slidespline info SCENE
    slidespline run SCENE [--duration T | --steps N] [--png FILE [--strip T0,T1,...]]
                          [--gif FILE] [--fps F] [--record FILE.npz] [--save FILE.toml]
    slidespline plot FILE.npz [--png out.png]
    slidespline sweep SCENE --set KEY=VALUES ... [--samples N --seed S] [--duration T | --steps N]
                      --out results.parquet [--backend local|dask --address ... --workers W]
                      [--record] [--outcome NAME ...]
    slidespline plot results.parquet --x KEY --y OUTCOME [--out fig.png]

SCENE is a shipped scene name (see ``slidespline scenes``) or a path to a scene file.

Exit status: 0 on success; 2 on any error, with one line ``slidespline: error: ...`` on stderr
and no traceback: a bad argument, an invalid scene file (its key path named), a run that failed
(the engine refused a step: a non-finite or diverged state, reported with the simulated time),
a file that cannot be written, and an internal error (a bug: ``--debug`` shows its traceback);
130 when interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import math
import sys
import time as _time
from pathlib import Path

__all__ = ["main"]

MAX_STEPS = 10**12
"""``--steps`` at most 1e12 (with the smallest time step and the longest duration of a scene
file, a run is at most 1e15 steps; nobody waits for 1e12)."""


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


# --------------------------------------------------------------------------------------------
# progress


class Progress:
    """A one-line progress bar on stderr (simulated time and steps/s), shown on long runs."""

    def __init__(self, t0, t1, steps, enabled, stream=None):
        self.t0, self.t1, self.steps = t0, t1, max(1, steps)
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.start = _time.perf_counter()
        self.last = self.start
        self.shown = False
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def update(self, t, done, force=False):
        if not self.enabled:
            return
        now = _time.perf_counter()
        wall = now - self.start
        if not force and (wall < 1.0 or now - self.last < (0.2 if self.tty else 5.0)):
            return
        if force and not self.shown:
            return
        self.last = now
        self.shown = True
        frac = min(1.0, done / self.steps)
        width = 24
        bar = "#" * int(frac * width) + "." * (width - int(frac * width))
        rate = done / wall if wall > 0 else 0.0
        msg = (
            f"[{bar}] t = {t:8.3f} / {self.t1:.3f} s  {done}/{self.steps} steps  "
            f"{rate:,.0f} steps/s"
        )
        end = "\r" if self.tty and not force else "\n"
        self.stream.write(msg + end)
        self.stream.flush()

    def close(self, t, done):
        self.update(t, done, force=True)


# --------------------------------------------------------------------------------------------
# commands


def _load(name, duration=None):
    from ..scene import load_scene

    return load_scene(name, duration=duration)


def _echo(value) -> str:
    from ..scene.limits import echo

    return echo(value)


def _in_range(opt: str, value, lo: float, hi: float, what: str) -> float:
    """``value`` of option ``opt`` in [lo, hi] (finite), else CliError naming the option."""
    if value is None:
        return None
    if not (math.isfinite(value) and lo <= value <= hi):
        raise CliError(f"{opt}: expected {what} in [{lo:g}, {hi:g}], got {_echo(value)}")
    return value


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


def _parse_times(text) -> list:
    try:
        times = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise CliError(f"--strip: expected comma-separated times, got {text!r}") from None
    if not times or any(not math.isfinite(t) or t < 0 for t in times):
        raise CliError(f"--strip: expected times >= 0, got {text!r}")
    if any(b <= a for a, b in zip(times, times[1:])):
        raise CliError(f"--strip: expected increasing times, got {text!r}")
    return times


def cmd_run(args) -> int:
    from .. import render
    from ..record import Recorder

    for opt, ext in (("png", ".png"), ("gif", ".gif"), ("record", ".npz"), ("save", ".toml")):
        val = getattr(args, opt)
        if val is not None and Path(val).suffix.lower() != ext:
            raise CliError(f"--{opt}: expected a file name ending in {ext}, got {_echo(val)}")
    if args.strip is not None and args.png is None:
        raise CliError("--strip needs --png FILE")
    from ..scene import limits as L

    _in_range("--duration", args.duration, 0.0, L.MAX_TIME, "a time (s)")
    _in_range("--fps", args.fps, L.MIN_FPS, L.MAX_FPS, "frames per simulated second")
    _in_range(
        "--record-rate", args.record_rate, L.MIN_RECORD_RATE, L.MAX_RECORD_RATE, "a rate (Hz)"
    )
    if args.steps is not None and not 0 <= args.steps <= MAX_STEPS:
        raise CliError(f"--steps: expected a number of steps in [0, {MAX_STEPS}], got {args.steps}")

    sc = _load(args.scene)
    world = sc.world
    dt = float(world.timestep)
    t0 = sc.time
    if args.steps is not None:
        steps = args.steps
    else:
        dur = args.duration if args.duration is not None else max(0.0, sc.duration - t0)
        steps = int(round(dur / dt))
    t_end = t0 + steps * dt

    strip = None
    if args.strip == "view":
        if "strip" not in sc.view:
            raise CliError(f"--strip view: scene {sc.name!r} has no [view] strip times")
        strip = [float(t) for t in sc.view["strip"]]
    elif args.strip is not None:
        strip = _parse_times(args.strip)
    if strip is not None:
        late = [t for t in strip if t > t_end + 0.5 * dt or t < t0 - 0.5 * dt]
        if late:
            raise CliError(f"--strip: time {late[0]:g} s is outside the run [{t0:g}, {t_end:g}] s")

    fps = args.fps or float(sc.view.get("fps", 20))
    if not fps > 0:
        raise CliError(f"--fps: expected a number > 0, got {fps}")
    # capture points: step indices at which we need something
    marks: dict = {}  # step index -> set of needs

    def need(k, what):
        marks.setdefault(min(max(k, 0), steps), set()).add(what)

    if args.gif:
        nframes = max(2, int(round((t_end - t0) * fps)) + 1)
        nframes = min(nframes, 400)
        for k in range(nframes):
            need(int(round(k * steps / (nframes - 1))), "gif")
    if args.record:
        rec_every = max(1, int(round(1.0 / (float(args.record_rate) * dt))))
        for k in range(0, steps + 1, rec_every):
            need(k, "rec")
        need(steps, "rec")
    if strip is not None:
        for t in strip:
            need(int(round((t - t0) / dt)), ("strip", t))

    gif_frames, strip_frames = [], {}
    recorder = Recorder(sc) if args.record else None

    def visit():
        for what in marks.get(done, ()):
            if what == "gif":
                gif_frames.append(render.capture(sc))
            elif what == "rec":
                recorder(sc)
            else:
                strip_frames[what[1]] = render.capture(sc)

    progress = Progress(t0, t_end, steps, enabled=not args.quiet)
    wall0 = _time.perf_counter()
    done = 0
    visit()
    stops = sorted(k for k in marks if k > 0)
    tick = max(1, int(round(0.05 / dt)))
    try:
        while done < steps:
            nxt = min([k for k in stops if k > done] + [steps, done + tick])
            done += _advance(sc, nxt - done, args, progress, done)
            visit()
            progress.update(sc.time, done)
    except KeyboardInterrupt:
        progress.close(sc.time, done)
        print(f"interrupted at t = {sc.time:.4g} s", file=sys.stderr)
        return 130
    progress.close(sc.time, done)
    wall = _time.perf_counter() - wall0

    act = sum(bool(h.active) for h in sc.constraints.values())
    rate = f"{done / wall:,.0f} steps/s" if wall > 0 and done else "-"
    print(
        f"{sc.name}: t = {sc.time:.3f} s, {done} steps in {wall:.2f} s ({rate}), "
        f"{act}/{len(sc.constraints)} constraints active, max residual "
        f"{float(world.max_residual):.2e}, energy {float(world.energy()):.4g} J"
    )

    if args.record:
        recorder.save(args.record)
        print(f"wrote {args.record} ({len(recorder)} frames)")
    if args.png:
        if strip is not None:
            render.render_strip(sc, [strip_frames[t] for t in strip], args.png)
        else:
            render.render_png(sc, args.png)
        print(f"wrote {args.png}")
    if args.gif:
        render.render_gif(sc, gif_frames, args.gif, fps=fps)
        print(f"wrote {args.gif} ({len(gif_frames)} frames)")
    if args.save:
        from ..scene import save_scene

        save_scene(sc, args.save)
        print(f"wrote {args.save}")
    return 0


def _advance(sc, n: int, args, progress, done: int) -> int:
    """``sc.advance(steps=n)``; any engine error (a non-finite or diverged state, a script value
    it refuses) ends the run with one line naming the simulated time (the world is left at the
    last state the engine accepted). ``--debug`` lets it through with its traceback."""
    try:
        return sc.advance(steps=n)
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as e:
        if getattr(args, "debug", False):
            raise
        progress.close(sc.time, done)
        kind = "" if isinstance(e, (RuntimeError, ValueError)) else f"{type(e).__name__}: "
        raise CliError(f"simulation failed at t = {sc.time:.4g} s: {kind}{e}") from None


def cmd_plot(args) -> int:
    from ..record import load_record
    from ..render import plot_record

    src = Path(args.record)
    if not src.is_file():
        raise CliError(f"{src}: no such file")
    if args.png and args.out:
        raise CliError("give --png or --out, not both")
    args.png = args.png or args.out
    if src.suffix.lower() == ".parquet":
        return cmd_plot_sweep(args, src)
    if args.x or args.y:
        raise CliError("--x/--y are for a sweep table (results.parquet), not a record")
    out = Path(args.png) if args.png else src.with_suffix(".png")
    if out.suffix.lower() != ".png":
        raise CliError(f"--png: expected a file name ending in .png, got {str(out)!r}")
    plot_record(load_record(src), out)
    print(f"wrote {out}")
    return 0


def cmd_plot_sweep(args, src: Path) -> int:
    """``slidespline plot results.parquet --x KEY --y OUTCOME``: docs/sweeps.md."""
    from ..sweep import MissingDependency
    from ..sweep.plot import plot_sweep

    if not args.y:
        raise CliError("--y OUTCOME: which column of the sweep table to draw")
    out = Path(args.png) if args.png else src.with_suffix(".png")
    if out.suffix.lower() != ".png":
        raise CliError(f"--out: expected a file name ending in .png, got {_echo(str(out))}")
    try:
        plot_sweep(src, args.x, args.y, out, logx=args.logx, logy=args.logy)
    except MissingDependency as e:
        raise CliError(str(e)) from None
    print(f"wrote {out}")
    return 0


def _sweep_keys(scene) -> int:
    from ..sweep import outcome_names, settable_keys

    spec = _load(scene).spec
    print("keys (--set KEY=VALUES):")
    for k, what in settable_keys(spec).items():
        print(f"  {k:<40} {what}")
    print("outcomes (--outcome NAME; always: energies, max_residual, active.*, free.*):")
    for k in outcome_names(spec):
        print(f"  {k}")
    return 0


def cmd_sweep(args) -> int:
    """``slidespline sweep``: docs/sweeps.md."""
    from .. import sweep as sw

    if args.keys:
        return _sweep_keys(args.scene)
    if not args.set or not args.out:
        raise CliError("sweep needs --set KEY=VALUES and --out FILE.parquet (--keys lists keys)")
    if Path(args.out).suffix.lower() != ".parquet":
        raise CliError(f"--out: expected a file name ending in .parquet, got {_echo(args.out)}")
    if args.address and args.backend != "dask":
        raise CliError("--address: only with --backend dask")
    params = {}
    for item in args.set:
        key, eq, values = item.partition("=")
        if not eq or not key.strip():
            raise CliError(f"--set: expected KEY=VALUES, got {_echo(item)}")
        if key.strip() in params:
            raise CliError(f"--set {key.strip()}: given twice")
        params[key.strip()] = values
    state = {"last": 0.0, "bad": 0, "ran": 0}
    start = _time.perf_counter()

    def progress(row, done, total):
        state["bad"] += row["status"] != "ok"
        state["ran"] = done
        now = _time.perf_counter()
        if args.quiet or (now - state["last"] < 2.0 and done < total):
            return
        state["last"] = now
        print(
            f"[{done}/{total}] {now - start:.1f} s, {state['bad']} failed or diverged",
            file=sys.stderr,
        )

    try:
        table = sw.sweep(
            args.scene,
            params,
            samples=args.samples,
            seed=args.seed,
            duration=args.duration,
            steps=args.steps,
            outcomes=args.outcome or (),
            out=args.out,
            resume=not args.overwrite,
            record=args.record,
            record_rate=args.record_rate,
            backend=args.backend,
            address=args.address,
            workers=args.workers,
            progress=progress,
        )
    except sw.MissingDependency as e:
        raise CliError(str(e)) from None
    status = table.column("status").to_pylist()
    ran = state["ran"]
    kinds = {k: status.count(k) for k in ("ok", "diverged", "failed", "lost") if k in status}
    print(
        f"wrote {args.out}: {table.num_rows} runs ("
        + ", ".join(f"{v} {k}" for k, v in kinds.items())
        + f"); {ran} ran now, {table.num_rows - ran} were already in the file; "
        f"{_time.perf_counter() - start:.1f} s"
    )
    if args.record:
        print(f"records in {sw.records_dir(args.out)}")
    return 0


# --------------------------------------------------------------------------------------------
# parser


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2 (argparse's default also prints the usage)
        msg = _one_line(message)
        self.exit(2, f"{self.prog}: error: {msg} (see {self.prog} --help)\n")


def _one_line(text: str, limit: int = 500) -> str:
    """A message on one line of at most ``limit`` characters (inputs in it are already cut)."""
    from ..scene.limits import clip

    return clip(" ".join(str(text).split()), limit)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="slidespline",
        description="Dynamic spline curves with sliding constraints: run scenes, draw pictures.",
    )
    p.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    # also accepted after the command; SUPPRESS: the command's parser keeps a --debug given first
    debug = dict(action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    s = sub.add_parser("scenes", help="list the shipped scenes")
    s.set_defaults(func=cmd_scenes)
    s.add_argument("--debug", **debug)

    s = sub.add_parser("info", help="bodies, DOFs, constraints and free variables of a scene")
    s.add_argument("scene", metavar="SCENE", help="shipped scene name or scene file")
    s.set_defaults(func=cmd_info)
    s.add_argument("--debug", **debug)

    s = sub.add_parser("run", help="run a scene headless; optionally draw or record it")
    s.add_argument("scene", metavar="SCENE", help="shipped scene name or scene file")
    g = s.add_mutually_exclusive_group()
    g.add_argument(
        "--duration",
        type=float,
        metavar="T",
        help="simulate T seconds (default: to the scene's end time)",
    )
    g.add_argument("--steps", type=int, metavar="N", help="simulate N steps")
    s.add_argument("--png", metavar="FILE", help="draw the final frame (or --strip) to FILE")
    s.add_argument(
        "--strip",
        metavar="T0,T1,...",
        help="with --png: frames at these simulated times ('view': the scene's [view] strip)",
    )
    s.add_argument("--gif", metavar="FILE", help="animate the run into FILE (Pillow writer)")
    s.add_argument(
        "--fps",
        type=float,
        metavar="F",
        help="animation frames per simulated second (default: [view] fps or 20)",
    )
    s.add_argument(
        "--record", metavar="FILE.npz", help="save time series (docs/scenes.md, 'Records')"
    )
    s.add_argument(
        "--record-rate",
        type=float,
        default=100.0,
        metavar="HZ",
        help="record frames per simulated second (default 100)",
    )
    s.add_argument("--save", metavar="FILE.toml", help="save the final state as a scene file")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_run)
    s.add_argument("--debug", **debug)

    s = sub.add_parser(
        "plot",
        help="draw a --record file over time, or a sweep table (results.parquet, --x, --y)",
    )
    s.add_argument("record", metavar="FILE", help="FILE.npz (a record) or FILE.parquet (a sweep)")
    s.add_argument("--png", metavar="FILE", help="output picture (default: FILE.png)")
    s.add_argument("--out", metavar="FILE", help="the same as --png")
    s.add_argument("--x", metavar="KEY", help="sweep: the swept key on the x axis")
    s.add_argument("--y", metavar="OUTCOME", help="sweep: the column on the y axis")
    s.add_argument("--logx", action="store_true", help="sweep: logarithmic x axis")
    s.add_argument("--logy", action="store_true", help="sweep: logarithmic y axis")
    s.set_defaults(func=cmd_plot)
    s.add_argument("--debug", **debug)

    s = sub.add_parser("sweep", help="run a scene over a grid or sample of parameters (Parquet)")
    s.add_argument("scene", metavar="SCENE", help="shipped scene name or scene file")
    s.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUES",
        help="a scene key path (world.timestep, bodies.lace.damping, constraints.NAME.KEY) and "
        "its values: a,b,c | a:b:n | uniform(a,b) | loguniform(a,b); several make a grid",
    )
    s.add_argument("--samples", type=int, metavar="N", help="draws of each distribution")
    s.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--duration", type=float, metavar="T", help="simulate T s per run")
    g.add_argument("--steps", type=int, metavar="N", help="simulate N steps per run")
    s.add_argument("--out", metavar="FILE.parquet", help="the table (resumed)")
    s.add_argument("--keys", action="store_true", help="list the scene's keys and outcomes")
    s.add_argument("--overwrite", action="store_true", help="start over instead of resuming")
    s.add_argument("--backend", choices=("local", "dask"), default="local")
    s.add_argument("--address", metavar="tcp://HOST:PORT", help="dask: the scheduler")
    s.add_argument("--workers", type=int, metavar="W", help="processes (default: one per core)")
    s.add_argument("--record", action="store_true", help="each run's time series, beside --out")
    s.add_argument("--record-rate", type=float, default=100.0, metavar="HZ")
    s.add_argument(
        "--outcome",
        action="extend",
        nargs="+",
        metavar="NAME",
        help="an extra column: constraints.NAME.force|residual|conflict, probes.NAME.force, "
        "bodies.NAME.length",
    )
    s.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    s.set_defaults(func=cmd_sweep)
    s.add_argument("--debug", **debug)

    from ..viewer import add_view_parser  # the browser viewer (viser), docs/viewer.md

    add_view_parser(sub)
    return p


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"slidespline: warning: {message}", file=sys.stderr)


def main(argv=None) -> int:
    import warnings

    saved = warnings.showwarning
    warnings.showwarning = _one_line_warning
    try:
        return _main(argv)
    finally:
        warnings.showwarning = saved


def _main(argv) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except SystemExit:
        raise
    except KeyboardInterrupt:
        print("slidespline: interrupted", file=sys.stderr)
        return 130
    except CliError as e:
        msg = str(e)
    except ValueError as e:  # SceneError is a ValueError
        msg = str(e)
    except OSError as e:
        name = _echo(str(e.filename)) if e.filename else ""
        msg = f"{e.strerror or type(e).__name__}: {name}" if name else f"{e}"
    except ImportError as e:
        if debug:
            raise
        msg = f"cannot import the engine ({e}); is slidespline installed?"
    except MemoryError:
        if debug:
            raise
        msg = "out of memory (the scene or the options ask for more than this machine has)"
    except Exception as e:  # a bug: one line here, the traceback with --debug
        if debug:
            raise
        msg = f"internal error ({type(e).__name__}: {e}); rerun with --debug for the traceback"
    print(f"slidespline: error: {_one_line(msg)}", file=sys.stderr)
    return 2
