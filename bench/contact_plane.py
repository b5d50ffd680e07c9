"""Per-step cost of a rope lying on a plane (issue 10 benchmark): n control points, explicit
step, sparse KKT solve (linear_solver="kkt"), 4 contact pieces per span, gravity; after 200
steps of settling, the mean wall time of the next steps and the live contacts.

    .venv/bin/python bench/contact_plane.py 100 300 1000 3000
"""

import sys
import time

import numpy as np
import slidespline as ss


def measure(n, steps=50):
    w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator="explicit")
    w.linear_solver = "kkt"
    length = n * 0.01
    pts = np.array([(length * i / (n - 1), 0.0, 0.0101) for i in range(n)])
    w.add_curve(
        ss.bspline(pts),
        density=0.1,
        stretch_stiffness=5.0,
        bend_stiffness=1e-6,
        radius=0.01,
        damping=2.0,
    )
    table = w.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1), friction=0.5))
    w.step(200)
    t = time.perf_counter()
    w.step(steps)
    dt = (time.perf_counter() - t) / steps
    return dt, len(table.contacts), w._core.contact_iterations


if __name__ == "__main__":
    ns = [int(x) for x in sys.argv[1:]] or [100, 300, 1000, 3000]
    rows = []
    for n in ns:
        dt, c, it = measure(n)
        rows.append((n, c, dt))
        print(
            f"n = {n:5d}  contacts = {c:5d}  solves/step = {it}  {dt * 1e3:8.3f} ms/step",
            flush=True,
        )
    if len(rows) > 1:
        x = np.log([r[0] + r[1] for r in rows])
        y = np.log([r[2] for r in rows])
        print(f"fitted exponent of cost in (points + contacts): {np.polyfit(x, y, 1)[0]:.2f}")
