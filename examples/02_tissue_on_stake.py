"""02 — a tissue patch pulled by one corner slides over a stake (paper §7, fig. 5).

A 7 × 7 bicubic patch with three fixed corners is draped over the tip of a stake: a sliding
point holds the patch on the tip wherever the patch needs to touch it (its (u, v) are free).
A probe drags the fourth corner up and across: the contact slides over the patch until
it reaches the patch's edge, where the patch slips off the stake (the constraint releases).
Prints the path of the contact. Run:
``python examples/02_tissue_on_stake.py``.
"""

import numpy as np
import slidespline as ss

world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81))
u, v = np.meshgrid(np.linspace(0, 1, 7), np.linspace(0, 1, 7), indexing="ij")
patch = world.add_surface(
    ss.bspline_surface(np.stack([u, v, np.zeros_like(u)], axis=-1)),
    mass=0.2,
    stretch=1.0,
    bend=0.01,
    damping=5.0,
)
for corner in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]:
    world.add(ss.FixedPoint(patch, uv=corner))
tip = np.array([0.5, 0.5, 0.15])  # the stake's tip, above the flat patch
stake = world.add(ss.SlidingPoint(patch, target=tip, uv=(0.5, 0.5)))
hand = world.add(ss.Probe(patch, uv=(1.0, 1.0), stiffness=200.0))

start = stake.uv
for _ in range(60):
    hand.target = hand.target + np.array([-0.01, -0.01, 0.01])  # drag the free corner
    world.step(100)
    if stake.active:
        print(f"t = {world.time:.1f} s  contact at (u, v) = ({stake.uv[0]:.3f}, {stake.uv[1]:.3f})")
    else:
        print(f"t = {world.time:.1f} s  the patch slipped off the stake at its edge")
        break
print(
    f"t = {world.time:.2f} s: the stake touches the patch at (u, v) = "
    f"({stake.uv[0]:.3f}, {stake.uv[1]:.3f}), it started at ({start[0]:.3f}, {start[1]:.3f})"
)
print(f"stake residual |g| = {stake.residual:.2e} m, active = {stake.active}")
