"""Cost of the divergence guard (issue 9 §2): the smooth ring of ``bench/kink.py`` stepped with
``divergence_check`` on and off, alternated, thread CPU time (steady on a shared machine).

    python bench/guard.py [--points 41 161] [--pairs 2]

Prints, per resolution and pair, the best of 5 runs of 2000 steps in µs per step, and the ratio.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import kink  # noqa: E402


def per_step(n: int, guard: bool, steps: int = 2000, repeats: int = 5) -> float:
    """Best of ``repeats`` runs of ``steps`` steps (seconds per step, thread CPU time)."""
    w = kink.thread(n, kink=False)[0]
    w._core.divergence_check = guard
    w.step(steps)  # warm-up: caches, the guard's reference
    best = float("inf")
    for _ in range(repeats):
        t0 = time.thread_time()
        w.step(steps)
        best = min(best, (time.thread_time() - t0) / steps)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, nargs="+", default=[41, 161])
    ap.add_argument("--pairs", type=int, default=2)
    args = ap.parse_args()
    for n in args.points:
        for _ in range(args.pairs):
            on, off = per_step(n, True), per_step(n, False)
            print(f"n = {n}: guard on {on * 1e6:.2f} µs, off {off * 1e6:.2f} µs ({on / off:.3f}×)")


if __name__ == "__main__":
    main()
