"""Capstan measurement (issue 10): a rope over a fixed drum (R = 5 cm, rope radius 1 mm),
wrap angle θ, friction μ, nearly constant end loads (probes of 0.01 N/m pulling from 100 m:
T_lo = 1 N). After settling frictionless at equal tensions, μ is switched on and the high
side is ramped in 0.1 s to f · e^{μθ} · T_lo; printed: how far the low end moves toward the
drum in the next 0.5 s (m). Stick: it creeps; slip: the rope runs off the drum.

    .venv/bin/python bench/capstan.py [ds_m] [subdivisions]
"""

import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))

from capstan_rope import capstan_travel  # noqa: E402  (tests/capstan_rope.py: the set-up)


def run(theta, mu, f, ds, m, h=1e-3):
    """Low-end travel (m) toward the drum, and the number of control points (the rope a
    slight helix of pitch 4 mm per turn)."""
    pitch = 0.004 * theta / (2 * math.pi)  # a slight helix: the 2π legs do not meet
    travel, t0, n = capstan_travel(theta, mu, f, ds, m, h, pitch=pitch)
    return float(np.dot(travel, t0)), n


if __name__ == "__main__":
    ds = float(sys.argv[1]) if len(sys.argv) > 1 else 0.005
    m = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    fs = [0.9, 0.95, 0.98, 1.02, 1.05, 1.1]
    print(f"ds = {ds} m, subdivisions = {m}; low-end travel (m) in 0.5 s at f · e^(μθ)")
    print("theta  mu   n   " + "  ".join(f"f={f:<5}" for f in fs) + "   s/run")
    for theta, name in [(math.pi / 2, "π/2"), (math.pi, "π"), (2 * math.pi, "2π")]:
        for mu in (0.1, 0.3, 0.5):
            t = time.time()
            row = [run(theta, mu, f, ds, m) for f in fs]
            cells = "  ".join(f"{x:+.1e}" for x, _ in row)
            print(
                f"{name:5} {mu:.1f} {row[0][1]:4d}  {cells}   {(time.time() - t) / len(fs):.1f}",
                flush=True,
            )
