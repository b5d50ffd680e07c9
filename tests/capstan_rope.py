"""The capstan rope of issue 10, shared by ``tests/test_contact.py`` and ``bench/capstan.py``.

A rope over a fixed drum (R = 5 cm, rope radius 1 mm), wrap angle θ, friction μ, nearly constant
end loads (probes of 0.01 N/m pulling from 100 m: T_lo = 1 N). Settled frictionless at equal
tensions, μ is switched on and the high side ramped in 0.1 s to f · e^{μθ} · T_lo; then 0.5 s
more. Stick: the low end creeps; slip: the rope runs off the drum. Not a test module.
"""

from __future__ import annotations

import math

import numpy as np
import slidespline as ss

DRUM_RADIUS, ROPE_RADIUS = 0.05, 0.001  # m


def capstan_travel(theta, mu, f, ds=0.005, subdivisions=1, h=1e-3, pitch=0.0):
    """Run the capstan rope at control spacing ``ds`` (m), ``subdivisions`` contact points per
    span, time step ``h``; the arc rises by ``pitch`` (m) over the wrap (a slight helix: the 2π
    legs do not meet). Returns (the low end's displacement from the start of the ramp to the end,
    0.6 s later (m, 3-vector); the low leg's unit direction; the number of control points)."""
    re = DRUM_RADIUS + ROPE_RADIUS + 2e-4
    leg = 0.08
    phi0 = math.pi / 2 + theta / 2
    narc = max(3, int(round(re * theta / ds)))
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
    w.contact_subdivisions = subdivisions
    rope = w.add_curve(
        ss.bspline(pts),
        density=0.01,
        stretch_stiffness=2e4,
        bend_stiffness=1e-8,
        radius=ROPE_RADIUS,
        damping=2.0,
    )
    drum = w.add(ss.Cylinder(center=(0, 0, 0), axis=(0, 1, 0), radius=DRUM_RADIUS, length=0.1))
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
    return rope.evaluate(0.0) - a, t0, len(pts)
