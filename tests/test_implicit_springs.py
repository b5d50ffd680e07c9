"""The linearly implicit step with the paper's discrete springs (issue 14, speed): the springs'
constant separable bound ``K_bar = sum_springs k c c^T`` (``c = b(s_b) - b(s_a)``, the exact
Hessian of zero-rest-length springs) replaces their projected Hessian in ``H`` when the damping
it adds to the slowest transverse mode, ``h w1^2`` with ``w1^2 = v^T K_bar v / v^T M v`` on the
half-sine ``v``, is at most the curve's own damping rate; otherwise (and for Newton iterations)
the projected Hessian stays. Engine: ``Springs::add_bound``, ``Curve::spring_bound_rate``,
``integrator/implicit/mod.rs``.

References here are independent of the engine: the static force balance and ``w1^2`` are
computed in NumPy from tests/dense_dynamics.py (the paper's springs sampled by SciPy's B-splines).
"""

from __future__ import annotations

import dense_dynamics as dd
import numpy as np
import pytest
import slidespline as ss
import tolerance as tol

G = 9.81


def _thread(n, k, kb, mass, damping, h, ends=(0.0, 1.0), newton=1):
    pts = np.linspace([0, 0, 0], [1, 0, 0], n)
    w = ss.World(
        timestep=h,
        gravity=(0.0, 0.0, -G),
        integrator="implicit",
        newton_iterations=newton,
        newton_tolerance=1e-10,
    )
    c = w.add_curve(
        ss.bspline(pts),
        mass=mass,
        damping=damping,
        springs=ss.Springs(stretch=k, bend=kb, samples=2),
    )
    for s0 in ends:
        w.add(ss.FixedPoint(c, s0, target=tuple(c.evaluate(s0))))
    return w, c, pts


def _dense(pts, k, kb, mass) -> dd.DenseCurve:
    return dd.DenseCurve(pts, mass=mass, springs=(k, kb, 2))


def _static_residual(c, pts, k, kb, mass) -> float:
    """|f(q) + L^T lambda| / (m g) at the engine's state, lambda by least squares, with the
    forces of the dense reference and the rows of the two fixed ends (L = b(s0) kron I3)."""
    d = _dense(pts, k, kb, mass)
    d.q = c.control_points.copy()
    f = d.forces(np.array([0.0, 0.0, -G])).reshape(-1)
    rows = np.vstack([np.kron(d.basis(s0, 0), np.eye(3)) for s0 in (0.0, 1.0)])
    lam, *_ = np.linalg.lstsq(rows.T, f, rcond=None)
    return float(np.abs(f - rows.T @ lam).max() / (mass * G))


def _bound_rate(pts, k, kb, mass) -> float:
    """w1^2 = v^T K_bar v / v^T M v, v_i = sin(pi i / (n - 1)), K_bar = sum k c c^T over the
    stretch (samples a, a + 1) and bending (a, a + 2) springs, in NumPy."""
    d = _dense(pts, k, kb, mass)
    _, _, sample_weights, _, _ = d.springs
    v = np.sin(np.pi * np.arange(d.n) / (d.n - 1))
    x = sample_weights @ v
    quad = k * np.sum((x[1:] - x[:-1]) ** 2) + kb * np.sum((x[2:] - x[:-2]) ** 2)
    return float(quad / (v @ d.M @ v))


# The shoelace-like thread of bench/run.py (40 points, 200 N/m, bend 2 N/m, 0.05 kg, 2/s) and
# a stiff one (21 points, 1e4 N/m, bend 100 N/m, 0.05 kg, 5/s).
SHOELACE = (40, 200.0, 2.0, 0.05, 2.0)
STIFF = (21, 1e4, 1e2, 0.05, 5.0)


def test_the_bound_is_taken_where_its_damping_is_below_the_curves():
    """Which path each thread takes, from w1^2 computed in NumPy (601/s^2 and 6.4e4/s^2): the
    shoelace at 1 ms adds h w1^2 = 0.60/s < 2/s (bound); the shoelace at 1/60 s (10/s against
    2/s) and the stiff thread at 1 ms (64/s against 5/s) keep the projected Hessian."""
    n, k, kb, m, gamma = SHOELACE
    w1 = _bound_rate(np.linspace([0, 0, 0], [1, 0, 0], n), k, kb, m)
    tol.assert_less(1e-3 * w1, gamma, "shoelace at 1 ms: bound damping (1/s)")
    tol.assert_less(gamma, w1 / 60, "shoelace at 1/60 s: bound damping (1/s)")
    n, k, kb, m, gamma = STIFF
    w1 = _bound_rate(np.linspace([0, 0, 0], [1, 0, 0], n), k, kb, m)
    tol.assert_less(gamma, 1e-3 * w1, "stiff thread at 1 ms: bound damping (1/s)")


@pytest.mark.parametrize(
    "case, h", [(SHOELACE, 1e-3), (SHOELACE, 1 / 60), (STIFF, 1e-3), (STIFF, 1 / 60)]
)
def test_spring_threads_rest_at_the_static_equilibrium(case, h):
    """Both ends fixed, from straight: after 8 s the shape is the static equilibrium of the
    dense reference's forces (the implicit step's fixed point is f + L^T lambda = 0 whatever
    H is), and it agrees with Newton on backward Euler (projected Hessian, to 1e-10 m)."""
    n, k, kb, m, gamma = case
    w, c, pts = _thread(n, k, kb, m, gamma, h)
    w.step(int(round(8.0 / h)))
    tol.assert_less(_static_residual(c, pts, k, kb, m), tol.SPRING_REST_BALANCE, "f + L^T lam")
    wn, cn, _ = _thread(n, k, kb, m, gamma, h, newton=8)
    wn.step(int(round(8.0 / h)))
    tol.assert_less(
        np.abs(c.control_points - cn.control_points).max(),
        tol.SPRING_REST_SHAPE,
        "rest shape: linearly implicit vs Newton (m)",
    )


def test_spring_bound_step_never_gains_energy():
    """The shoelace-like thread with one end fixed falls from horizontal and swings (springs
    in tension and compression) at h = 1 ms on the bound's path: with K_bar >= K_proj >= K/2
    (Loewner) each step dissipates h^2 v+^T (K_bar - K/2) v+ >= 0 plus the damping, so the
    energy (kinetic + gravity + springs) never rises; 2 s in steps of 10 ms."""
    n, k, kb, m, gamma = SHOELACE
    w, c, _ = _thread(n, k, kb, m, gamma, 1e-3, ends=(0.0,))
    energy = [w.energy()]
    for _ in range(200):
        w.step(10)
        energy.append(w.energy())
    energy = np.array(energy)
    assert np.all(np.isfinite(energy))
    tol.assert_less(np.diff(energy).max(), tol.ENERGY_NO_GAIN_SPRINGS, "energy rise (J)")
    tol.assert_less(energy[-1], energy[0] - 0.1, "the thread fell and swung (J)")
