"""Per-step cost of a rope lying on a plane (issue 10 benchmark): n control points 1 cm apart
(a rope of n cm, 0.1 kg/m, EA = 2 N, radius 1 cm, μ = 0.5) dropped 0.1 mm onto a table,
gravity; after ``settle`` steps, the mean wall time of the next ``steps`` steps, the live
contacts, the active-set solves per step (mean) and the time per solve.

    .venv/bin/python bench/contact_plane.py [--integrator explicit] [--solver band]
                                            [--subdivisions 4] 100 300 1000 3000 10000

EA = 2 N keeps the explicit step stable at h = 1 ms (its limit is 1.37 ms; the EA = 5 N of
the first version is past it since the time-step check of issue 9). ``--solver``: the
explicit step's ``linear_solver`` (``band``: the condensed profile, O(n + c) per solve;
``kkt``: faer's sparse LDLᵀ; ``auto``). The implicit step (``--integrator implicit``) takes
``schur`` (its dense Schur complement of the rows, O(T n + c³)), ``kkt`` (sparse LDLᵀ of its
saddle system) or ``auto`` (chosen by the number of rows). The last column is the process's CPU
time per step (the machine is shared).
"""

import argparse
import time

import numpy as np
import slidespline as ss


def measure(n, integrator, solver, subdivisions, settle=100, steps=20):
    w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator=integrator)
    w.linear_solver = solver
    w.contact_subdivisions = subdivisions
    length = n * 0.01
    pts = np.array([(length * i / (n - 1), 0.0, 0.0101) for i in range(n)])
    w.add_curve(
        ss.bspline(pts),
        density=0.1,
        stretch_stiffness=2.0,
        bend_stiffness=1e-6,
        radius=0.01,
        damping=2.0,
    )
    table = w.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1), friction=0.5))
    try:
        w.step(settle)
        solves = 0
        t, cpu = time.perf_counter(), time.process_time()
        for _ in range(steps):
            w.step(1)
            solves += w._core.contact_iterations
        dt = (time.perf_counter() - t) / steps
        dcpu = (time.process_time() - cpu) / steps
    except (ss.DivergenceError, RuntimeError) as e:
        return None, str(e).split(";")[0]
    return (dt, len(table.contacts), solves / steps, dcpu), None


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--integrator", default="explicit")
    ap.add_argument("--solver", default="band")
    ap.add_argument("--subdivisions", type=int, default=4)
    ap.add_argument("n", type=int, nargs="*", default=[100, 300, 1000, 3000, 10000])
    a = ap.parse_args()
    print(f"integrator {a.integrator}, linear_solver {a.solver}, {a.subdivisions} pieces/span")
    rows = []
    for n in a.n:
        out, err = measure(n, a.integrator, a.solver, a.subdivisions)
        if out is None:
            print(f"n = {n:5d}  failed: {err}", flush=True)
            continue
        dt, c, it, dcpu = out
        rows.append((n, c, dt, dt / it))
        print(
            f"n = {n:5d}  contacts = {c:5d}  solves/step = {it:5.2f}  {dt * 1e3:9.3f} ms/step"
            f"  {dt / it * 1e3:8.3f} ms/solve  {dcpu * 1e3:9.3f} ms CPU/step",
            flush=True,
        )
    if len(rows) > 1:
        x = np.log([r[0] + r[1] for r in rows])
        for k, what in ((2, "step"), (3, "solve")):
            e = np.polyfit(x, np.log([r[k] for r in rows]), 1)[0]
            print(f"fitted exponent of the cost per {what} in (points + contacts): {e:.2f}")
