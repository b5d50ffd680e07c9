"""03 — eight shoelaces at once: the lace's damping swept on every core (issue 12).

``ss.Batch.from_scene`` builds the shipped shoelace (paper fig. 1) eight times, copy ``i``
with its own lace damping (the scene key ``bodies.lace.damping``), and ``batch.step`` pulls
all eight laces through their eyelets in parallel, in native code, the hand following the
scene's scripted path in each. The state comes back as stacked arrays: the free parameter
``s`` of every eyelet in every copy, ``(8, 6)``, and the lace's control points ``(8, 120, 3)``.
Prints, per damping, how far the lace slid through the first and the last eyelet (Δs < 0: the
lace runs towards the hand at s = 1) and its energy. Run: ``python examples/03_batch.py``.
"""

import numpy as np
import slidespline as ss

damping = np.geomspace(0.5, 8.0, 8)  # 1/s
batch = ss.Batch.from_scene("shoelace", len(damping), {"bodies.lace.damping": damping})
s0 = batch.free_parameters()
batch.step(1500)  # 1.5 s: the hand pulls from 0.2 s on
slide = batch.free_parameters() - s0
lace = batch.control_points("lace")
energy = batch.energy()

print(f"{len(batch)} shoelaces on {batch.threads} threads, t = {batch.time[0]:.2f} s")
print(f"columns: {', '.join(batch.free_names)}; lace control points {lace.shape}")
print(" damping (1/s) |   Δs at eyelet1 |   Δs at eyelet6 | energy (J) | status")
for i, d in enumerate(damping):
    status = "ok" if batch.ok[i] else batch.errors[i]
    print(f"{d:14.2f} | {slide[i, 0]:15.5f} | {slide[i, -1]:15.5f} | {energy[i]:10.3e} | {status}")
