"""01 — quick start: a rope held at both ends, pulled through a ring that slides along it.

Run: ``python examples/01_quickstart.py`` (or ``./dev demo``). Prints the state and draws
``demo.png`` with the rope, its control polygon and the ring.
"""

import sys

import numpy as np
import slidespline as ss

world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81))
rope = world.add_curve(
    ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 12), degree=3),
    mass=0.1,
    stretch=1.0,
    bend=0.01,
    damping=20.0,
)
world.add(ss.FixedPoint(rope, s=0.0))  # held where it is now
world.add(ss.FixedPoint(rope, s=1.0, target=(1.0, 0.0, 0.0)))
ring = world.add(ss.SlidingPoint(rope, target=(0.4, 0.0, 0.0), s=0.4))
world.step(2000)
ring.target = (0.35, 0.0, -0.1)  # direct edition (paper fig. 4)
world.step(2000)

print(f"t = {world.time:.3f} s   ring at s = {ring.s:.4f}   active = {ring.active}")
print(f"ring residual |g| = {ring.residual:.2e}   energy = {world.energy():.6f} J")
print("P(0), P(0.5), P(1):")
print(np.array2string(rope.evaluate([0.0, 0.5, 1.0]), precision=4, suppress_small=True))

out = sys.argv[1] if len(sys.argv) > 1 else "demo.png"
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover - matplotlib is a dependency
    sys.exit(0)
s = np.linspace(0.0, 1.0, 400)
p = rope.evaluate(s)
q = rope.control_points
fig, ax = plt.subplots(figsize=(6, 3.2), dpi=120)
ax.plot(p[:, 0], p[:, 2], color="#1f3b73", lw=2.5, label="curve")
ax.plot(q[:, 0], q[:, 2], color="0.6", lw=0.8, ls="--", label="control polygon")
ax.plot(q[:, 0], q[:, 2], "x", color="crimson", ms=7, mew=1.8, label="control points")
t = ring.target
ax.plot(t[0], t[2], "o", ms=11, mfc="white", mec="k", mew=1.5, label="sliding point")
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("z (m)")
ax.set_title(f"quick start — t = {world.time:.2f} s, ring at s = {ring.s:.3f}")
ax.legend(loc="lower right", fontsize=7, frameon=False)
fig.tight_layout()
fig.savefig(out)
print(f"wrote {out}")
