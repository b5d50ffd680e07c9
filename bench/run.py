"""Per-step cost of the engine. Run: ``python bench/run.py`` (or ``./dev bench``).

Prints a Markdown table (paste it into bench/RESULTS.md): per-step medians for

* the shoelace-like scene (40 control points, 6 sliding points, one end dragged by a
  moving fixed point) — the paper's fig. 1, 12 ms per step on a Pentium IV;
* a sweep of the number of control points n with 10 sliding points;
* a sweep of the number of sliding points on n = 10 000 (auto, and the Schur and the condensed
  profile paths forced: issue 14's step that is O(n + c));
* the implicit step (issue 14): the shoelace with ``integrator="implicit"``, and a 161-point
  thread through a ring (EA = 10⁴ N, physical material) at h = 1 ms against the explicit step at
  its largest stable step (bisected in the same run), as cost per simulated second;
* a soak (issue 9 §3): ``step(100)`` on the shoelace before and after 10⁵ cycles of adding and
  removing a sliding point and a probe (removed slots are reused, so the step must not slow down);
* a 10⁶-step soak of the shipped shoelace (issue 9 §2; frictionless eyelets, the divergence
  guard on): time per step and resident memory per block of 10⁵ steps must stay flat;

with the exponents fitted on log–log axes. Each case warms up, snapshots the state,
then times ``repeats`` runs of ``steps`` steps (restoring the snapshot before each).
Timing is a benchmark, never a test.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np
import slidespline as ss


def shoelace(
    n: int = 40, eyelets: int = 6, linear: str = "auto", integrator: str = "explicit"
) -> tuple[ss.World, ss.FixedPoint]:
    """A lace along x through a row of eyelets, its end held by a fixed point that is dragged."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator=integrator)
    world.linear_solver = linear
    x = np.linspace(0.0, 1.0, n)
    pts = np.stack([x, 0.02 * np.sin(2 * np.pi * 3 * x), np.zeros(n)], axis=1)
    # The paper's discrete springs keep the lace's length (the variational stretch
    # energy alone has zero rest length and would collapse a free lace).
    springs = ss.Springs(stretch=200.0, bend=2.0, samples=2)
    lace = world.add_curve(ss.bspline(pts), mass=0.05, bend=1e-6, damping=2.0, springs=springs)
    for k in range(eyelets):
        s = 0.2 + 0.6 * k / (eyelets - 1)
        world.add(ss.SlidingPoint(lace, s=s))
    end = world.add(ss.FixedPoint(lace, s=1.0))
    return world, end


def line_world(n: int, sliding: int, linear: str = "auto") -> tuple[ss.World, ss.FixedPoint]:
    """A straight rope of n control points through `sliding` rings, one end fixed, the other
    dragged along the rope (no gravity: with no stiffness to hold it, a rope under gravity
    would fall through every ring and the rows would leave the system)."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, 0.0), integrator="explicit")
    world.linear_solver = linear
    pts = np.linspace([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], n)
    rope = world.add_curve(ss.bspline(pts), mass=1.0, damping=1.0)
    world.add(ss.FixedPoint(rope, s=0.0))
    end = world.add(ss.FixedPoint(rope, s=1.0))
    for k in range(sliding):
        world.add(ss.SlidingPoint(rope, s=(k + 0.5) / sliding * 0.98 + 0.01, on_exit="clamp"))
    return world, end


def patch_world(n: int, sliding: int, linear: str = "auto") -> ss.World:
    """An n × n bicubic patch, one fixed corner and `sliding` sliding points (paper fig. 5)."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator="explicit")
    world.linear_solver = linear
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n), indexing="ij")
    grid = np.stack([u, v, np.zeros_like(u)], axis=-1)
    patch = world.add_surface(ss.bspline_surface(grid), mass=0.2, stretch=0.05, damping=2.0)
    world.add(ss.FixedPoint(patch, uv=(0.0, 0.0)))
    for k in range(sliding):
        a = 0.3 + 0.4 * k / max(sliding - 1, 1)
        world.add(ss.SlidingPoint(patch, uv=(a, 1.0 - a)))
    return world


def suture_world() -> tuple[ss.World, ss.FixedPoint]:
    """A thread through a hole of a 6 × 6 tissue, its tangent along the normal, pulled up."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, 0.0), integrator="explicit")
    u, v = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 6), indexing="ij")
    tissue = world.add_surface(
        ss.bspline_surface(np.stack([u, v, 0 * u], axis=-1)), mass=0.3, stretch=5.0, damping=5.0
    )
    for uv in [(0, 0), (1, 0), (0, 1), (1, 1)]:
        world.add(ss.FixedPoint(tissue, uv=uv))
    hole = tissue.evaluate((0.5, 0.5))
    pts = np.array([hole + np.array([0.6, 0.0, 0.8]) * (0.5 - i / 11) for i in range(12)])
    springs = ss.Springs(stretch=500.0, bend=5.0, samples=2)
    thread = world.add_curve(ss.bspline(pts), mass=0.1, bend=1e-5, damping=2.0, springs=springs)
    suture = world.add(ss.Suture(thread, tissue, uv=(0.5, 0.5), s=0.5))
    world.add(ss.SutureNormal(suture))
    return world, world.add(ss.FixedPoint(thread, s=0.0))


def ring_world(integrator: str, h: float, n: int = 161) -> ss.World:
    """Issue 14's thread through a ring: 1 m, 0.1 kg, EA = 10⁴ N, EI = 10⁻⁵ N·m², damping 5/s,
    one end fixed, a frictionless ring at mid-span, the free half falling through it."""
    world = ss.World(timestep=h, gravity=(0.0, 0.0, -9.81), integrator=integrator)
    c = world.add_curve(
        ss.bspline(np.linspace([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], n)),
        mass=0.1,
        stretch_stiffness=1e4,
        bend_stiffness=1e-5,
        damping=5.0,
    )
    world.add(ss.FixedPoint(c, 0.0, target=(0.0, 0.0, 0.0)))
    world.add(ss.SlidingPoint(c, s=0.5))
    return world


def stable(integrator: str, h: float, sim: float = 0.05) -> bool:
    """Whether `sim` seconds of the ring scene stay finite with |qdot| < 20 m/s (the free fall
    of 0.05 s reaches 0.5 m/s)."""
    world = ring_world(integrator, h)
    try:
        world.step(max(1, int(round(sim / h))))
    except RuntimeError:
        return False
    v = world.curves[0].velocities
    return bool(np.all(np.isfinite(v)) and np.abs(v).max() < 20.0)


def largest_stable_step(integrator: str, lo: float, hi: float, halvings: int = 6) -> float:
    """Geometric bisection of the largest stable step in [lo, hi] (lo stable, hi not)."""
    for _ in range(halvings):
        mid = (lo * hi) ** 0.5
        lo, hi = (mid, hi) if stable(integrator, mid) else (lo, mid)
    return lo


def time_steps(
    world: ss.World,
    steps: int,
    repeats: int,
    drag: ss.FixedPoint | None = None,
    clock=time.perf_counter,
) -> float:
    """Median seconds per step over `repeats` runs of `steps` steps from the same snapshot
    (after a warm-up), the dragged end moved by 2e-4 m per step; `clock`: wall time, or
    ``time.thread_time`` for this thread's CPU time (bench/implicit_speed.py)."""
    chunk = 10 if drag is not None else steps
    world.step(min(steps, 50))  # warm-up: symbolic analysis, buffers
    snap = world.snapshot()
    start_target = None if drag is None else drag.target.copy()
    runs = []
    for _ in range(repeats):
        world.restore(snap)
        if drag is not None:
            drag.target = start_target
        t0 = clock()
        done = 0
        while done < steps:
            if drag is not None:
                drag.target = drag.target + np.array([2e-4 * chunk, 0.0, 0.0])
            world.step(chunk)
            done += chunk
        runs.append((clock() - t0) / steps)
    return statistics.median(runs)


def soak(cycles: int, repeats: int) -> tuple[float, float, int]:
    """Median seconds of ``step(100)`` on the shoelace before and after ``cycles`` add/remove
    cycles of a sliding point and a probe, and the constraint count at the end."""
    world, _ = shoelace()
    lace = world.curves[0]

    def step100() -> float:
        runs = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            world.step(100)
            runs.append(time.perf_counter() - t0)
        return statistics.median(runs)

    world.step(50)
    before = step100()
    for _ in range(cycles):
        ring = world.add(ss.SlidingPoint(lace, s=0.5))
        probe = world.add(ss.Probe(lace, s=0.5))
        world.remove(probe)
        world.remove(ring)
    return before, step100(), len(world.constraints)


def rss_mb() -> float:
    """Resident memory of this process (MB), from /proc/self/statm (Linux), else NaN."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError):
        return float("nan")


def soak_shoelace(steps: int, blocks: int) -> list[tuple[int, float, float, float, float]]:
    """The shipped shoelace (its script: the hand pulls for 6 s, then holds) run for ``steps``
    steps in ``blocks`` blocks, the divergence guard on. Per block: steps done, simulated
    time, seconds per step, resident memory (MB), energy (J)."""
    from slidespline.scene import load_scene

    sc = load_scene("shoelace")
    per = steps // blocks
    rows = []
    for b in range(blocks):
        t0 = time.perf_counter()
        sc.advance(steps=per)
        dt = (time.perf_counter() - t0) / per
        rows.append(((b + 1) * per, sc.time, dt, rss_mb(), float(sc.world.energy())))
    return rows


def fit_exponent(xs: list[float], ts: list[float]) -> float:
    """Slope of log t against log x (least squares)."""
    return float(np.polyfit(np.log(xs), np.log(ts), 1)[0])


def fmt(t: float) -> str:
    return f"{t * 1e6:,.1f} µs" if t < 1e-3 else f"{t * 1e3:,.2f} ms"


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def implicit_tables(reps: int) -> None:
    """The implicit step's tables: the shoelace with ``integrator="implicit"`` and the
    161-point ring against the explicit step at its bisected largest stable step."""
    world, end = shoelace(integrator="implicit")
    t = time_steps(world, 2000, reps, drag=end)
    print(
        f"| shoelace-like: n = 40, 6 sliding + 1 dragged fixed | implicit (banded H) | {fmt(t)} "
        f"| 12 ms | {12e-3 / t:,.0f}× |"
    )

    print(
        "\n| 161-point thread through a ring, EA = 10⁴ N | step | per step "
        "| wall s per simulated s | ratio |"
    )
    print("|---|---|---|---|---|")
    h_exp = largest_stable_step("explicit", 1e-6, 1e-4)
    t_exp = time_steps(ring_world("explicit", h_exp), 500, reps)
    t_imp = time_steps(ring_world("implicit", 1e-3), 500, reps)
    cost_exp, cost_imp = t_exp / h_exp, t_imp / 1e-3
    print(
        f"| explicit, largest stable step (bisected) | {h_exp * 1e6:.2f} µs | {fmt(t_exp)} "
        f"| {cost_exp:.2f} | 1 |"
    )
    print(
        f"| implicit | 1 ms | {fmt(t_imp)} | {cost_imp:.3f} | 1/{cost_exp / cost_imp:.0f} "
        f"(target ≤ 1/50) |"
    )
    t_60 = time_steps(ring_world("implicit", 1 / 60), 200, reps)
    print(f"| implicit | 1/60 s | {fmt(t_60)} | {t_60 * 60:.4f} | 1/{cost_exp / (t_60 * 60):.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and smaller sweeps")
    ap.add_argument("--implicit", action="store_true", help="only the implicit-step tables")
    ap.add_argument(
        "--soak-only", action="store_true", help="only the 10⁶-step shoelace soak (issue 9 §2)"
    )
    args = ap.parse_args()
    if args.soak_only:
        print(f"Machine: {machine()}")
        soak_table(100_000 if args.quick else 1_000_000)
        return
    reps = 3 if args.quick else 7
    if args.implicit:
        implicit_tables(reps)
        return

    print(f"Machine: {machine()}\n")
    print("| case | linear solver | per step | paper (P4 2.4 GHz) | ratio |")
    print("|---|---|---|---|---|")
    for linear in ("auto", "schur", "kkt"):
        world, end = shoelace(linear=linear)
        t = time_steps(world, 2000, reps, drag=end)
        print(
            f"| shoelace-like: n = 40, 6 sliding + 1 dragged fixed | {linear} | {fmt(t)} "
            f"| 12 ms | {12e-3 / t:,.0f}× |"
        )

    implicit_tables(reps)

    sizes = [100, 1000, 10000] if args.quick else [100, 1000, 10000, 100000]
    print("\n| n (control points), 10 sliding | per step | steps timed |")
    print("|---|---|---|")
    ts = []
    for n in sizes:
        steps = max(20, min(2000, 2_000_000 // n))
        world, end = line_world(n, 10)
        t = time_steps(world, steps, reps, drag=end)
        ts.append(t)
        print(f"| {n:,} | {fmt(t)} | {steps} |")
    print(f"\nFitted exponent in n: **{fit_exponent(sizes, ts):.2f}** (target ≤ 1.1, issue 14)")

    counts = [1, 10, 100] if args.quick else [1, 10, 100, 1000]
    print("\n| sliding points on n = 10,000 | rows | per step (auto) | schur | band |")
    print("|---|---|---|---|---|")
    ts = []
    for c in counts:
        row = []
        for linear in ("auto", "schur", "band"):
            if linear == "schur" and c > 100:
                row.append("—")  # O(n c): 10⁴ points × 10³ rings take minutes per case
                continue
            world, end = line_world(10000, c, linear)
            t = time_steps(world, 100, reps, drag=end)
            assert sum(k.active for k in world.constraints) == c + 2, "rows left the system"
            if linear == "auto":
                ts.append(t)
            row.append(fmt(t))
        print(f"| {c:,} | {3 * c + 6:,} | {' | '.join(row)} |")
    print(f"\nFitted exponent in sliding points: **{fit_exponent(counts, ts):.2f}** (target ≤ 1.1)")
    ratio = ts[counts.index(100)] / ts[counts.index(10)]
    print(f"\nStep with 100 sliding points / with 10 (auto): **{ratio:.2f}** (target ≤ 1.5)")

    print("\n| surface case | per step | paper (P4 2.4 GHz) | ratio | target |")
    print("|---|---|---|---|---|")
    for label, sliding, paper, target in [
        ("7 × 7 patch, 3 sliding + 1 fixed", 3, 20e-3, 20e-6),
        ("7 × 7 patch, 1 sliding + 1 fixed", 1, 14e-3, 14e-6),
    ]:
        t = time_steps(patch_world(7, sliding), 2000, reps)
        print(
            f"| {label} | {fmt(t)} | {paper * 1e3:.0f} ms | {paper / t:,.0f}× | ≤ {fmt(target)} |"
        )
    world, top = suture_world()
    t = time_steps(world, 2000, reps, drag=top)
    print(f"| suture: 6 × 6 tissue + 12-point thread, normal-aligned | {fmt(t)} | — | — | — |")

    sides = [8, 16, 32, 64] if args.quick else [8, 16, 32, 64, 128, 256]
    print("\n| patch n × n, 1 fixed + 3 sliding | control points | per step |")
    print("|---|---|---|")
    ts = []
    for n in sides:
        steps = max(10, min(1000, 2_000_000 // (n * n * 20)))
        t = time_steps(patch_world(n, 3), steps, reps)
        ts.append(t)
        print(f"| {n} × {n} | {n * n:,} | {fmt(t)} |")
    slope = fit_exponent([n * n for n in sides], ts)
    print(f"\nFitted exponent in control points: **{slope:.2f}** (target ≤ 1.15)")

    cycles = 20_000 if args.quick else 100_000
    before, after, live = soak(cycles, reps)
    print(
        "\n| soak (issue 9 §3), shoelace | add/remove cycles | step(100) before | after "
        "| live constraints |"
    )
    print("|---|---|---|---|---|")
    print(
        f"| sliding point + probe, added and removed | {cycles:,} | {fmt(before)} "
        f"| {fmt(after)} | {live} |"
    )

    soak_table(100_000 if args.quick else 1_000_000)


def soak_table(total: int) -> None:
    print(
        f"\n| soak (issue 9 §2), shipped shoelace, {total:,} steps | steps | simulated time "
        "| per step | resident memory | energy |"
    )
    print("|---|---|---|---|---|---|")
    for done, t, dt, mb, e in soak_shoelace(total, 10):
        print(f"| block | {done:,} | {t:,.1f} s | {fmt(dt)} | {mb:.1f} MB | {e:.4g} J |")


if __name__ == "__main__":
    main()
