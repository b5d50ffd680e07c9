"""Issue 15 on the physical material (session 4): kinks on a curve with ``density=`` and
``stretch_stiffness=`` (what the shipped laces and sutures use).

The scene of ``tests/test_kink.py`` with the material instead of the paper's springs: a 1 m
thread (0.1 kg, EA = 100 N, EI = 1e-7 N·m²) fixed at the origin, through a frictionless
``SlidingPoint(kink=True)`` at (0.5, 0, 0), the free end hanging under gravity −z. The rest
shape is the straight line at the Greville abscissae (``P₀(u) = (u, 0, 0)``), so the material
coordinate is the curve parameter. The expectation is the force balance of
``tests/test_kink.py`` (an elastic catenary whose end tension is the weight of the hanging
part, Irvine eq. 2.23), solved here with SciPy independently of the engine.

The material keeps its rest shape ``P₀(u)`` as a function of the material parameter while the
kink knot moves (``crates/slidespline/src/force/material/rest.rs``); the conservation of mass
and momentum by the moves and the equality of a local move with a rebuild are tested in Rust
(``body/curve/kink_material_tests.rs``).
"""

from __future__ import annotations

import numpy as np
import slidespline as ss
from scipy.optimize import fsolve
from tolerance import (
    KINK_AT_REST_KE,
    KINK_ESTAR_DIP,
    KINK_FORCE_BALANCE,
    KINK_LACE_SAME_REST,
    KINK_MATERIAL_INTEGRATORS,
    ROUNDOFF,
    assert_close,
    assert_less,
)

MASS, LENGTH, EA, EI, G = 0.1, 1.0, 100.0, 1e-7, 9.81
W = MASS * G / LENGTH
RING = (0.5, 0.0, 0.0)


def force_balance() -> tuple[float, float]:
    """(ℓ, sag): the ring's material coordinate and the fixed span's sag (module docstring)."""

    def eqs(v):
        h, ell = v
        x = h * ell / EA + 2.0 * h / W * np.arcsinh(W * ell / (2.0 * h))
        return [x - RING[0], np.hypot(h, W * ell / 2.0) - W * (LENGTH - ell)]

    (h, ell), _, ok, msg = fsolve(eqs, [0.3, 0.54], xtol=1e-12, full_output=True)
    assert ok == 1, msg
    t_end = np.hypot(h, W * ell / 2.0)
    return float(ell), float((t_end - h) / W + W * ell**2 / (8.0 * EA))


def greville_line(n: int, length: float = LENGTH) -> np.ndarray:
    spans = n - 3
    knots = np.concatenate([[0.0] * 3, np.linspace(0.0, 1.0, spans + 1), [1.0] * 3])
    pts = np.zeros((n, 3))
    pts[:, 0] = length * np.array([knots[i + 1 : i + 4].mean() for i in range(n)])
    return pts


def explicit_step(n: int, ea: float = EA, mass: float = MASS) -> float:
    """0.2 of the axial wave's crossing time of one knot span, (L / spans) / sqrt(EA / ρA):
    below the explicit step's limit (the engine measures 2.42e-4 s at 41 points, this is
    1.66e-4 s)."""
    return 0.2 * (LENGTH / (n - 3)) / np.sqrt(ea / (mass / LENGTH))


def thread(n: int, kink: bool = True, integrator: str = "explicit", timestep: float | None = None):
    h = explicit_step(n) if timestep is None else timestep
    w = ss.World(integrator=integrator, timestep=h, gravity=(0.0, 0.0, -G))
    c = w.add_curve(
        ss.bspline(greville_line(n)),
        mass=MASS,
        stretch_stiffness=EA,
        bend_stiffness=EI,
        damping=6.0,
    )
    w.add(ss.FixedPoint(c, s=0.0))
    ring = w.add(ss.SlidingPoint(c, target=RING, s=0.5, kink=kink))
    return w, c, ring


def settle(w, max_time: float, ke_stop: float) -> float:
    t, n = 0.0, max(1, int(0.5 / w.timestep))
    while t < max_time:
        w.step(n)
        t += n * w.timestep
        if w.energies()["kinetic"] < ke_stop:
            break
    return w.energies()["kinetic"]


def sag(c, s_ring: float) -> float:
    s = np.linspace(0.0, s_ring, 4001)
    return float(-c.evaluate(s)[:, 2].min())


def test_material_ring_rests_at_the_force_balance():
    """41, 81, 161 control points: ring and sag within 1 mm of the force balance (measured
    -0.024 / -0.041 / -0.091 mm and -0.028 / -0.049 / -0.109 mm; the smooth basis misses by
    16-23 mm). The issue's monotone convergence is NOT met: the errors grow with the
    resolution (bench/RESULTS.md, "Kinks on the material"); asserted: each within the target,
    and the kink's error at least 10 times below the smooth basis' at the same resolution."""
    ell, sg = force_balance()
    for n in (41, 81, 161):
        w, c, ring = thread(n)
        ke = settle(w, max_time=20.0, ke_stop=1e-18)
        assert_less(ke, KINK_AT_REST_KE, f"n = {n}: kinetic energy at rest")
        assert_close(ring.s * LENGTH, ell * LENGTH, KINK_FORCE_BALANCE, f"n = {n}: ring (m)")
        assert_close(sag(c, ring.s), sg, KINK_FORCE_BALANCE, f"n = {n}: sag (m)")
        assert_less(w.max_residual, 1e-6, f"n = {n}: ring residual (m)")
        print(
            f"n = {n}: ring {1e3 * (ring.s - ell):+.4f} mm, sag {1e3 * (sag(c, ring.s) - sg):+.4f}"
        )
        if n == 41:
            ws, cs, rs = thread(n, kink=False)
            settle(ws, max_time=20.0, ke_stop=1e-18)
            assert_less(10 * abs(ring.s - ell), abs(rs.s - ell), "kink vs smooth basis")


def test_material_kink_rest_is_the_same_with_both_integrators():
    """The implicit step (at 0.25 ms) comes to the explicit step's rest: the rest state is the
    static equilibrium of the same discrete energy, whatever the integrator. (At 1 ms the
    implicit step with a moving kink is NOT stable: bench/RESULTS.md.)"""
    ell, _ = force_balance()
    we, ce, re = thread(41)
    wi, ci, ri = thread(41, integrator="implicit", timestep=2.5e-4)
    for w in (we, wi):
        assert_less(settle(w, max_time=20.0, ke_stop=1e-18), KINK_AT_REST_KE, "at rest")
    assert_close(ri.s, re.s, KINK_MATERIAL_INTEGRATORS, "ring parameter, implicit vs explicit")
    s = np.linspace(0.0, 1.0, 201)
    assert_close(ci.evaluate(s), ce.evaluate(s), KINK_MATERIAL_INTEGRATORS, "shape (m)")
    # The knot is where the ring was at the start of the last step (a lag of v h at rest).
    assert_close(ci.kinks, [ri.s], ROUNDOFF, "kink knot at the ring, implicit")
    assert_close(ce.kinks, [re.s], ROUNDOFF, "kink knot at the ring, explicit")


def largest_dip(e) -> float:
    """Deepest trap of e: over the local minima other than the global one, the rise to the
    highest value between it and the global minimum."""
    e = np.asarray(e)
    g = int(np.argmin(e))
    worst = 0.0
    for i in range(1, len(e) - 1):
        if i != g and e[i] <= e[i - 1] and e[i] <= e[i + 1]:
            worst = max(worst, float(e[min(i, g) : max(i, g) + 1].max() - e[i]))
    return worst


def test_material_pinned_energy_is_smooth():
    """E*(s) with the ring pinned at s (a FixedPoint with kink=True), 50 values across three
    knot spans around the force balance (41 points): no trap deeper than 1e-6 J, its minimum
    inside the sweep, and the sliding ring at rest within one sample of it and not above it."""
    n = 41
    w, c, ring = thread(n)
    settle(w, max_time=20.0, ke_stop=1e-18)
    s_rest = ring.s
    en = w.energies()
    e_rest = en["gravity"] + en["elastic"]
    w.remove(ring)
    start = w.snapshot()
    ell, _ = force_balance()
    h = 1.0 / (n - 3)
    svals = np.linspace(ell - 1.5 * h, ell + 1.5 * h, 50)
    split = int(np.searchsorted(svals, s_rest))
    e = np.empty(len(svals))
    for order in (range(split, len(svals)), range(split - 1, -1, -1)):
        w.restore(start)
        pin = None
        for k in order:
            if pin is not None:
                w.remove(pin)
            pin = w.add(ss.FixedPoint(c, s=float(svals[k]), target=RING, kink=True))
            settle(w, max_time=1.0, ke_stop=1e-18)
            en = w.energies()
            e[k] = en["gravity"] + en["elastic"]
        w.remove(pin)
    dip = largest_dip(e)
    print(f"E* from {e.min():.8f} to {e.max():.8f} J, deepest trap {dip:.2e} J")
    assert_less(dip, KINK_ESTAR_DIP, "deepest trap of E*(s) (J)")
    i = int(np.argmin(e))
    assert 0 < i < len(e) - 1, "minimum inside the sweep"
    assert_less(e_rest - e.min(), KINK_ESTAR_DIP, "sliding rest energy above min E* (J)")
    assert svals[i - 1] < s_rest < svals[i + 1], (svals[i - 1], s_rest, svals[i + 1])


def lace(start_speed: float):
    """A material lace (61 points, 1 m, 0.05 kg, EA = 50 N, EI = 1e-7) fixed at the origin,
    through 6 frictionless eyelets on the x axis 0.1 m apart, free end hanging; every control
    point starts moving at ``start_speed`` along x, so the material between the eyelets
    differs from one start to the other, then it comes to rest."""
    n = 61
    h = explicit_step(n, ea=50.0, mass=0.05)
    w = ss.World(integrator="explicit", timestep=h, gravity=(0.0, 0.0, -G))
    c = w.add_curve(
        ss.bspline(greville_line(n)),
        mass=0.05,
        stretch_stiffness=50.0,
        bend_stiffness=1e-7,
        damping=6.0,
    )
    w.add(ss.FixedPoint(c, s=0.0))
    rings = [
        w.add(ss.SlidingPoint(c, target=(x, 0.0, 0.0), s=x, kink=True))
        for x in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    ]
    v = np.zeros((n, 3))
    v[:, 0] = start_speed
    c.velocities = v
    w.step(int(0.02 / h))
    moved = [r.s for r in rings]
    settle(w, max_time=10.0, ke_stop=1e-16)
    return w, c, rings, moved


def test_material_lace_through_six_eyelets_has_one_rest():
    """Frictionless eyelets on the material: the same rest (eyelet parameters and the lace's
    shape within 1 mm) from two starts whose material between the eyelets differs by more
    than 10 mm."""
    wa, ca, ra, ma = lace(+0.5)
    wb, cb, rb, mb = lace(-0.5)
    assert_less(10 * KINK_LACE_SAME_REST, abs(ma[-1] - mb[-1]) * LENGTH, "the starts differ (m)")
    for w in (wa, wb):
        assert_less(w.energies()["kinetic"], KINK_AT_REST_KE, "lace at rest")
    sa, sb = np.array([r.s for r in ra]), np.array([r.s for r in rb])
    print("eyelets' s:", sa, sb, "max diff (mm)", 1e3 * np.abs(sa - sb).max())
    assert_close(sa * LENGTH, sb * LENGTH, KINK_LACE_SAME_REST, "eyelet parameters (m)")
    s = np.linspace(0.0, 1.0, 401)
    assert_close(ca.evaluate(s), cb.evaluate(s), KINK_LACE_SAME_REST, "lace shape at rest (m)")


def test_kinked_material_state_round_trip(tmp_path):
    """A kinked material thread saved and loaded is the same state: the kink knots, the control
    points, the curve at 401 parameters, and the next 200 steps of both worlds (to round-off:
    the material's rest shape is rebuilt from the file on the base knots, then the saved knots
    re-discretise it as the moves did)."""
    w, c, ring = thread(21)
    w.add(ss.FixedPoint(c, s=0.8, target=c.evaluate(0.8), kink=True))
    w.step(300)
    assert len(c.kinks) == 2, c.kinks
    w2 = ss.load_scene(ss.save_scene(w, tmp_path / "kinked.toml")).world
    c2 = w2.curves[0]
    assert c2.kinks == c.kinks
    assert np.array_equal(c2.control_points, c.control_points)
    s = np.linspace(0.0, 1.0, 401)
    assert_close(c2.evaluate(s), c.evaluate(s), ROUNDOFF, "reloaded kinked curve (m)")
    ring2 = next(h for h in w2.constraints if isinstance(h, ss.SlidingPoint))
    for _ in range(200):
        w.step(1)
        w2.step(1)
    assert_close(c2.control_points, c.control_points, ROUNDOFF, "200 steps after reload (m)")
    assert_close(ring2.s, ring.s, ROUNDOFF, "ring parameter 200 steps after reload")
