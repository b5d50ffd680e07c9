"""The shoelace's hand pulled fast (branch ``pull``): which pulls the implicit step survives, and
what the sliding points' geometric stiffness costs. Run from the repository root:

* ``python bench/pull.py sweep 0.5,1,1.5 0.002,0.054``: the shipped shoelace (implicit, epsilon,
  h = 1 ms) with its hand ramped 5.4 cm at each speed (m/s; the target moved every step), then
  with its target jumped by each distance (m) in one step, 400 steps each; prints PASS when no
  DivergenceError is raised, eyelets 2-6 stay active with residuals <= 1 mm (the viewer's
  EDIT_REACHED) and the energy never exceeds the hand's work by more than 2 % of it (the work
  summed as the end-of-step force times the lace end's displacement);
* ``python bench/pull.py cpu``: CPU time (``time.process_time``) per step of the shipped scene's
  own script (3 s) and of bench/run.py's implicit shoelace-like case (its ``time_steps`` loop).

A benchmark, not a test: tests/test_implicit.py asserts the 1 m/s ramp and the 5.4 cm jump.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import slidespline as ss

PULL = 0.054  # m: the drag of the finding (viewer, issue 11)


def pull(mode: str, amount: float, steps: int = 400, h: float = 1e-3) -> dict:
    """Ramp (``amount`` m/s, up to PULL) or jump (``amount`` m) of the hand's target."""
    sc = ss.load_scene("shoelace")
    w, hand, lace = sc.world, sc.objects["hand"], sc.bodies["lace"]
    eyes = [sc.objects[f"eyelet{k}"] for k in range(1, 7)]
    t0 = np.array(hand.target, dtype=float)
    e0, work, excess, res = w.energy(), 0.0, -np.inf, 0.0
    end = np.asarray(lace.evaluate(1.0)).reshape(3)
    try:
        for k in range(steps):
            d = amount if mode == "jump" else min(PULL, amount * h * (k + 1))
            hand.target = t0 + [d, 0.0, 0.0]
            w.step(1)
            end1 = np.asarray(lace.evaluate(1.0)).reshape(3)
            work += float(np.dot(hand.force, end1 - end))
            end = end1
            excess = max(excess, w.energy() - e0 - work)
            res = max([res] + [e.residual for e in eyes[1:] if e.active])
    except ss.DivergenceError:
        return {"ok": False, "step": k}
    active = all(e.active for e in eyes[1:])
    good = active and res <= 1e-3 and excess <= 0.02 * work
    return {"ok": good, "res": res, "excess": excess, "work": work, "active": active}


def sweep(speeds: list[float], jumps: list[float]) -> None:
    for mode, values in (("ramp", speeds), ("jump", jumps)):
        for v in values:
            r = pull(mode, v)
            if "res" not in r:
                print(f"{mode} {v:g}: DivergenceError at step {r['step']}")
                continue
            print(
                f"{mode} {v:g}: {'PASS' if r['ok'] else 'fail'}  eyelets 2-6 max residual "
                f"{r['res']:.2e} m, energy beyond work {r['excess']:.2e} J of {r['work']:.2e} J, "
                f"2-6 active {r['active']}"
            )


def cpu() -> None:
    sc = ss.load_scene("shoelace")
    t = time.process_time()
    sc.run(duration=3.0)
    print(
        f"shipped shoelace, its script, 3 s: {(time.process_time() - t) / 3000 * 1e6:.1f} us/step"
    )
    sys.path.insert(0, str(Path(__file__).parent))
    import run as bench

    world, end = bench.shoelace(integrator="implicit")
    wall = time.perf_counter
    time.perf_counter = time.process_time  # run.py's timing loop, in CPU time
    try:
        t = bench.time_steps(world, 2000, 7, drag=end)
    finally:
        time.perf_counter = wall
    print(f"bench/run.py shoelace-like, implicit: {t * 1e6:.1f} us/step (CPU, median of 7)")


if __name__ == "__main__":
    if sys.argv[1:2] == ["sweep"]:
        floats = [[float(x) for x in a.split(",") if x] for a in (sys.argv[2:] + ["", ""])[:2]]
        sweep(*floats)
    elif sys.argv[1:2] == ["cpu"]:
        cpu()
    else:
        sys.exit(__doc__)
