"""Throughput of a batch of worlds on every core (issue 12): ``ss.Batch`` of shoelaces.

    python bench/batch.py [--worlds 1000] [--steps 40] [--threads 1 2] [--repeats 3]

Builds ``--worlds`` copies of the shipped shoelace (``Batch.from_scene``), warms them up to
t = 0.21 s (the hand's path runs from 0.2 s: from then on the script sets its target before
every step, as in a real run), then times ``batch.step(--steps)`` with each thread count in
turn, alternated ``--repeats`` times (a shared machine drifts; alternation shares the drift).
For each run: wall time, process CPU time (all threads) and the load average. Reported per
thread count (best wall of the repeats): world-steps per second, wall and CPU per world-step,
the speed-up over one thread and the speed-up per core (target >= 0.9).

The lone world: one shoelace Scene at the same time, ``scene.advance(steps)`` (the script
applied in Python, what a user loop does) and its world's bare ``world.step`` (the engine
alone, no script), thread CPU time, best of the repeats.

Timing is a benchmark, never a test.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import time

import slidespline as ss

WARM_STEPS = 210  # to t = 0.21 s: the hand moves from 0.2 s


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def lone(steps: int, repeats: int) -> tuple[float, float]:
    """(Scene.advance, bare World.step) seconds per step of one shoelace, thread CPU time."""
    scene = ss.load_scene("shoelace")
    scene.advance(steps=WARM_STEPS)
    best_scene = best_world = float("inf")
    for _ in range(repeats):
        t0 = time.thread_time()
        scene.advance(steps=steps)
        best_scene = min(best_scene, (time.thread_time() - t0) / steps)
        t0 = time.thread_time()
        scene.world.step(steps)
        best_world = min(best_world, (time.thread_time() - t0) / steps)
    return best_scene, best_world


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--worlds", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    cores = os.cpu_count()
    print(f"machine: {cpu_name()}, {cores} cores, Python {platform.python_version()}")
    t0 = time.perf_counter()
    batch = ss.Batch.from_scene("shoelace", args.worlds)
    built = time.perf_counter() - t0
    t0 = time.perf_counter()
    batch.step(WARM_STEPS)
    warm = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"{args.worlds} shoelaces built in {built:.1f} s, warmed up {WARM_STEPS} steps in"
        f" {warm:.1f} s ({batch.threads} threads); max RSS {rss:.0f} MiB"
    )

    runs: dict[int, list[tuple[float, float, float]]] = {t: [] for t in args.threads}
    for rep in range(args.repeats):
        for t in args.threads:
            batch.threads = t
            load = os.getloadavg()[0]
            w0, c0 = time.perf_counter(), time.process_time()
            batch.step(args.steps)
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            runs[t].append((wall, cpu, load))
            print(
                f"  repeat {rep}: threads {t}: wall {wall:.3f} s, CPU {cpu:.3f} s"
                f" ({cpu / wall:.2f} cores busy), load {load:.2f}"
            )
    assert batch.ok.all(), batch.errors

    scene_step, world_step = lone(args.steps, args.repeats)
    ws = args.worlds * args.steps
    best = {t: min(r, key=lambda x: x[0]) for t, r in runs.items()}
    base = best[args.threads[0]][0] * args.threads[0]
    print()
    print(
        "| threads | wall | CPU | world-steps/s | wall per world-step | CPU per world-step"
        " | speed-up | per core | load (1 min) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for t, (wall, cpu, load) in best.items():
        speed = base / wall
        print(
            f"| {t} | {wall:.3f} s | {cpu:.3f} s | {ws / wall:,.0f} | {wall / ws * 1e6:.1f} µs"
            f" | {cpu / ws * 1e6:.1f} µs | {speed:.2f}× | {speed / t:.2f} | {load:.2f} |"
        )
    print()
    print(
        f"lone shoelace at t = {WARM_STEPS / 1000:.2f} s: Scene.advance {scene_step * 1e6:.1f} µs"
        f" per step (script in Python), bare World.step {world_step * 1e6:.1f} µs (engine only)"
    )


if __name__ == "__main__":
    main()
