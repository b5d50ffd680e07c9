"""Capstan measurement (issue 10): a rope over a fixed drum (R = 5 cm, rope radius 1 mm),
wrap angle θ, friction μ, nearly constant end loads (probes of 0.01 N/m pulling from 100 m:
T_lo = 1 N). After settling frictionless at equal tensions, μ is switched on and the high
side is ramped in 0.1 s to f · e^{μθ} · T_lo; printed: how far the low end moves toward the
drum in the next 0.5 s (m). Stick: it creeps; slip: the rope runs off the drum.

    .venv/bin/python bench/capstan.py [ds_m] [subdivisions]
"""

import math
import sys
import time

import numpy as np
import slidespline as ss

R, RR = 0.05, 0.001


def run(theta, mu, f, ds, m, h=1e-3):
    re = R + RR + 2e-4
    leg = 0.08
    phi0 = math.pi / 2 + theta / 2
    narc = max(3, int(round(re * theta / ds)))
    pitch = 0.004 * theta / (2 * math.pi)  # a slight helix: the 2π legs do not meet
    arc = [
        (
            re * math.cos(phi0 - theta * k / narc),
            -pitch / 2 + pitch * k / narc,
            re * math.sin(phi0 - theta * k / narc),
        )
        for k in range(narc + 1)
    ]
    t0 = np.array([math.sin(phi0), 0.0, -math.cos(phi0)])
    t1 = np.array([math.sin(phi0 - theta), 0.0, -math.cos(phi0 - theta)])
    nl = max(2, int(round(leg / ds)))
    p0, p1 = np.array(arc[0]), np.array(arc[-1])
    pts = np.array(
        [p0 - t0 * leg * (nl - k) / nl for k in range(nl)]
        + arc
        + [p1 + t1 * leg * (k + 1) / nl for k in range(nl)]
    )
    w = ss.World(timestep=h, gravity=(0.0, 0.0, 0.0), integrator="implicit")
    w.contact_subdivisions = m
    rope = w.add_curve(
        ss.bspline(pts),
        density=0.01,
        stretch_stiffness=2e4,
        bend_stiffness=1e-8,
        radius=RR,
        damping=2.0,
    )
    drum = w.add(ss.Cylinder(center=(0, 0, 0), axis=(0, 1, 0), radius=R, length=0.1))
    k, d = 0.01, 100.0
    w.add(ss.Probe(rope, s=0.0, target=tuple(pts[0] - t0 * d), stiffness=k))
    hi = w.add(ss.Probe(rope, s=1.0, target=tuple(pts[-1] + t1 * d), stiffness=k))
    w.step(int(0.3 / h))
    drum.friction = mu
    w.step(int(0.05 / h))
    a = rope.evaluate(0.0).copy()
    ratio = f * math.exp(mu * theta)
    for j in range(20):
        hi.stiffness = k * (1 + (ratio - 1) * (j + 1) / 20)
        w.step(int(0.005 / h))
    w.step(int(0.5 / h))
    return float(np.dot(rope.evaluate(0.0) - a, t0)), len(pts)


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
