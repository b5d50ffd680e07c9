"""Cost of friction at sliding points (issue 10): ``bench/run.py``'s shoelace-like scene (40
control points, 6 eyelets, one end dragged) with ``friction`` on every eyelet against the same
scene without, alternated, thread CPU time through Python (``world.step(10)`` calls, the end's
target moved between them). The issue's target: with friction at most 2× without.

    python bench/friction.py [--mu 0.3] [--integrators explicit implicit] [--pairs 5]

The native counterpart (no Python in the loop):
``cargo run --release -p slidespline --example bench_friction [MU] [explicit|implicit]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import run  # noqa: E402


def per_step(mu: float, integrator: str, steps: int = 2000) -> float:
    """Seconds per step of ``steps`` steps, thread CPU time, after a 10-step warm-up."""
    world, end = run.shoelace(integrator=integrator)
    if mu > 0.0:
        for c in world.constraints:
            if c.kind == "SlidingPoint":
                c.friction = mu
    world.step(10)
    x = 1.0
    t0 = time.thread_time()
    for _ in range(steps // 10):
        x += 2e-4 * 10
        end.target = (x, 0.0, 0.0)
        world.step(10)
    return (time.thread_time() - t0) / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mu", type=float, default=0.3)
    ap.add_argument("--integrators", nargs="+", default=["explicit", "implicit"])
    ap.add_argument("--pairs", type=int, default=5)
    args = ap.parse_args()
    print(f"| integrator | without friction | with μ = {args.mu:g} | ratio |")
    print("|---|---|---|---|")
    for integrator in args.integrators:
        off, on = [], []
        for _ in range(args.pairs):
            off.append(per_step(0.0, integrator))
            on.append(per_step(args.mu, integrator))
        a, b = statistics.median(off), statistics.median(on)
        print(f"| {integrator} | {a * 1e6:.1f} µs | {b * 1e6:.1f} µs | {b / a:.2f} |")


if __name__ == "__main__":
    main()
