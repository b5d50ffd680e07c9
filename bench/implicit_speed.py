"""The implicit step's speed targets (issue 14) in thread CPU time (``time.thread_time``: the
machine is shared, the wall clock counts other people's jobs). Scenes from ``bench/run.py``.

    .venv/bin/python bench/implicit_speed.py [--repeats 5]

Prints one markdown table: the shoelace-like scene (n = 40, 6 sliding + 1 dragged fixed, the
paper's discrete springs) with both integrators, and the 161-point thread through a ring
(EA = 10⁴ N) explicit at its bisected largest stable step and implicit at 1 ms and 1/60 s,
with the implicit/explicit cost per simulated second. Run it with two builds back to back
(before/after) to compare them in the same minute.
"""

from __future__ import annotations

import argparse
import time

import run as R


def cpu_per_step(world, steps: int, repeats: int, drag=None) -> float:
    """Median thread CPU seconds per step (``bench/run.py``'s ``time_steps`` on
    ``time.thread_time``), the dragged end moved by 2e-4 m per step as there."""
    return R.time_steps(world, steps, repeats, drag=drag, clock=time.thread_time)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    reps = ap.parse_args().repeats
    import slidespline as ss

    print(f"slidespline from {ss.__file__}")
    print("| case | step | CPU per step | CPU s per simulated s | ratio / target |")
    print("|---|---|---|---|---|")
    for integrator in ("explicit", "implicit"):
        world, end = R.shoelace(integrator=integrator)
        t = cpu_per_step(world, 2000, reps, drag=end)
        target = "≤ 12 µs" if integrator == "implicit" else "≈ 4–8 µs"
        print(
            f"| shoelace-like, {integrator} | 1 ms | {t * 1e6:.2f} µs | {t / 1e-3:.4f} | {target} |"
        )
    h_exp = R.largest_stable_step("explicit", 1e-6, 1e-4)
    t_exp = cpu_per_step(R.ring_world("explicit", h_exp), 500, reps)
    cost_exp = t_exp / h_exp
    print(
        f"| ring 161, explicit (bisected) | {h_exp * 1e6:.2f} µs | {t_exp * 1e6:.1f} µs "
        f"| {cost_exp:.3f} | 1 |"
    )
    for h, label in ((1e-3, "1 ms"), (1 / 60, "1/60 s")):
        t = cpu_per_step(R.ring_world("implicit", h), 500 if h == 1e-3 else 200, reps)
        note = " (target ≤ 1/50)" if h == 1e-3 else ""
        print(
            f"| ring 161, implicit | {label} | {t * 1e6:.1f} µs | {t / h:.4f} "
            f"| 1/{cost_exp / (t / h):.0f}{note} |"
        )


if __name__ == "__main__":
    main()
