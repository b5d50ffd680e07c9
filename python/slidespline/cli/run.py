"""``slidespline run SCENE``: a headless run, drawn (``--png``, ``--strip``, ``--gif``),
recorded (``--record``) or saved (``--save``).
"""

from __future__ import annotations

import math
import sys
import time as _time
from pathlib import Path

from .common import MAX_STEPS, CliError, Progress, _echo, _in_range, _load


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
