"""Fast sliding with a small epsilon (issue 13; derivation and measurements in
docs/epsilon-stability.md).

The epsilon resolution (paper eq. 13) gives each free variable the inertia
``eps_j = epsilon * |Ls_j|^2 / s_bar``. Linearising the engine's explicit step about an
equilibrium, the sliding mode's inertia is ``eps_j + a`` with ``a = Ls^T (L M^-1 L^T)^-1 Ls``
(the rope's inertia for sliding through the ring, ``~ |Ls|^2 / s_bar``): the small inertia
adds no stiff mode, and the step is as stable as the exact solver's for every
``epsilon >= ~1e-15``. What a small epsilon does cost is round-off: sigma'' carries a relative
error ``~ u / epsilon`` and below ``epsilon ~ u`` the solve is not finite. The scene of the
issue (a ring swept +-0.2 m at 2 Hz) is sensitive: a near-end event at t ~ 2.46 s amplifies
every perturbation, including a 1e-9 change of the exact solver's start, by ~1e2.

The tests named ``test_unstable_epsilon_*`` state the behaviour the engine must have for an
epsilon below the round-off bound (refused with a clear error naming ``epsilon`` and the
bound); they fail until that check lands.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
import reference as ref
import slidespline as ss
from tolerance import EPSILON_FIRST_ORDER, EPSILON_SENSITIVE_LINEARITY, assert_less

H = 1e-3
G = (0.0, 0.0, -9.81)
#: The sweep of the issue: the ring's target moves +-0.2 m along the rope at 2 Hz.
AMPLITUDE, FREQUENCY = 0.2, 2.0
#: Before this time the swept scene has no near-end event (the exact solver's response to a
#: 1e-9 perturbation of its start does not grow); the event comes at t ~ 2.46 s.
QUIET = 2.0
#: The issue's horizon.
HORIZON = 3.0
#: Size of the perturbation of the exact solver's start (m, one control point).
PERTURBATION = 1e-9


def swept_ring(solver, epsilon=None, seconds=HORIZON, perturbation=0.0):
    """A 10-point cubic rope, ends fixed at (0,0,0) and (1,0,0), gravity, stretch 10, bend
    0.01, damping 1, through a SlidingPoint at s = 0.3 whose target is swept along x by
    ``AMPLITUDE sin(2 pi FREQUENCY t)``. Returns s(t), q(t) and the ring's activity per step."""
    kwargs = {"solver": solver}
    if epsilon is not None:
        kwargs["epsilon"] = epsilon
    world = ss.World(integrator="explicit", timestep=H, gravity=G, **kwargs)
    pts = ref.straight_points(10)
    pts[4, 2] += perturbation
    curve = world.add_curve(
        ss.bspline(pts, degree=3), mass=1.0, stretch=10.0, bend=0.01, damping=1.0
    )
    world.add(ss.FixedPoint(curve, 0.0, target=(0.0, 0.0, 0.0)))
    world.add(ss.FixedPoint(curve, 1.0, target=(1.0, 0.0, 0.0)))
    ring = world.add(ss.SlidingPoint(curve, s=0.3))
    start = np.array(ring.target, float)
    steps = int(round(seconds / H))
    s = np.empty(steps)
    q = np.empty((steps, 10, 3))
    active = np.empty(steps, bool)
    for k in range(steps):
        target = start.copy()
        target[0] += AMPLITUDE * np.sin(2.0 * np.pi * FREQUENCY * (k + 1) * H)
        ring.target = target
        world.step(1)
        s[k], q[k], active[k] = ring.s, curve.control_points, ring.active
    return s, q, active


def distance(a, b, upto=None):
    """Per step, ``max|q_a - q_b| + |s_a - s_b|`` (m + parameter units), first ``upto`` steps."""
    n = min(len(a[0]), len(b[0])) if upto is None else upto
    (sa, qa), (sb, qb) = (a[0][:n], a[1][:n]), (b[0][:n], b[1][:n])
    return np.abs(qa - qb).max(axis=(1, 2)) + np.abs(sa - sb)


@pytest.fixture(scope="module")
def exact():
    return swept_ring("exact")


@pytest.fixture(scope="module")
def perturbed():
    return swept_ring("exact", perturbation=PERTURBATION)


def first_order_bound(run, upto, amplification):
    """``T * (max|q'| + max|s'|) * max(1, A)``: the trajectory change per unit epsilon allowed
    by a first-order perturbation argument. The epsilon system is the exact one with the
    sliding inertia raised by the relative amount epsilon (eps_j = epsilon * a, see the module
    docs); the resulting change of the accelerations is at most epsilon times the motion's,
    which integrated over T moves q and s by at most epsilon * T * (max|q'| + max|s'|), times
    the amplification A that the motion itself applies to perturbations (measured with the
    exact solver, not with the epsilon one)."""
    s, q, _ = run
    qd = np.abs(np.diff(q[:upto], axis=0)).max() / H
    sd = np.abs(np.diff(s[:upto])).max() / H
    return upto * H * (qd + sd) * max(1.0, amplification), sd


def test_epsilon_trajectory_error_is_first_order_and_within_its_bound(exact, perturbed):
    """Over the first 2 s (ring sliding at up to |s'| ~ 8 1/s) the epsilon solver's whole
    trajectory stays within epsilon * T * (max|q'| + max|s'|) of the exact solver's for
    epsilon = 1e-4, 1e-6, 1e-8 (measured: 0.384 epsilon against a bound of 45 epsilon), and the
    error per unit epsilon is the same for all three (first order; measured 0.3844, 0.3844,
    0.3836). With sigma'' of the wrong sign or a lost sigma' term the ring leaves the rope
    and the error is O(1)."""
    upto = int(round(QUIET / H))
    amplification = float(distance(perturbed, exact, upto).max() / PERTURBATION)
    print(
        f"amplification of a {PERTURBATION:.0e} start perturbation over [0, {QUIET}] s:"
        f" {amplification:.3f}"
    )
    bound, sdot = first_order_bound(exact, upto, amplification)
    assert_less(1.0, sdot, "the ring slides fast: max |s'| (1/s) over the window")
    per_eps = []
    for eps in (1e-4, 1e-6, 1e-8):
        run = swept_ring("epsilon", eps, seconds=QUIET)
        err = float(distance(run, exact, upto).max())
        per_eps.append(err / eps)
        print(
            f"epsilon={eps:.0e}: max trajectory error {err:.4e} = {err / eps:.4f} epsilon"
            f" (bound {bound:.1f} epsilon)"
        )
        assert_less(
            err,
            eps * bound,
            f"epsilon={eps:.0e}: max |q - q_exact| + |s - s_exact| over [0, {QUIET}] s",
        )
    spread = (max(per_eps) - min(per_eps)) / max(per_eps)
    assert_less(
        spread, EPSILON_FIRST_ORDER, "spread of error / epsilon over epsilon = 1e-4 .. 1e-8"
    )


def test_moving_ring_stays_inside_the_domain():
    """Through the whole 3-s sweep, with epsilon = 1e-4, 1e-5, 1e-6 and the exact solver, the
    ring stays on the rope: 0 < s < 1 at every step (it comes within s = 0.024 of the fixed end
    at t ~ 2.46 s), the constraint is never released, and the state stays finite."""
    for solver, eps in (("epsilon", 1e-4), ("epsilon", 1e-5), ("epsilon", 1e-6), ("exact", None)):
        s, q, active = swept_ring(solver, eps)
        name = f"{solver}" + (f" epsilon={eps:.0e}" if eps else "")
        print(f"{name}: s in [{s.min():.4f}, {s.max():.4f}], s(3 s) = {s[-1]:.4f}")
        assert bool(np.all(np.isfinite(q))), f"{name}: non-finite control points"
        assert bool(np.all(active)), f"{name}: the ring was released (left the rope)"
        assert_less(0.0, float(s.min()), f"{name}: min s over the sweep")
        assert_less(float(s.max()), 1.0, f"{name}: max s over the sweep")


def test_disagreement_at_three_seconds_is_sensitivity_not_a_defect(exact, perturbed):
    """The issue's disagreement at t = 3 s is a property of the motion. A 1e-9 change of the
    exact solver's start is amplified by the near-end event (s -> 0.024 at t ~ 2.46 s) by a
    factor > 10 (measured: 398 over [0, 3] s, 154 from its largest value before 2 s to 3 s);
    the epsilon solver's error goes through the same event and comes out still first order
    in epsilon (error / epsilon at 3 s: 445.2 for 1e-7, 448.9 for 1e-8) and within the
    first-order bound that includes the measured amplification."""
    d = distance(perturbed, exact)
    amplification = float(d.max() / PERTURBATION)
    quiet = int(round(QUIET / H))
    growth = float(d[-1] / d[:quiet].max())
    print(
        f"perturbation amplification over [0, 3] s: {amplification:.1f};"
        f" d(3 s) / max d[0, 2 s] = {growth:.1f}"
    )
    assert_less(
        10.0, growth, "growth of the exact solver's 1e-9 perturbation over the near-end event"
    )
    bound, _ = first_order_bound(exact, len(d), amplification)
    at_end = []
    for eps in (1e-7, 1e-8):
        run = swept_ring("epsilon", eps)
        err = distance(run, exact)
        at_end.append(float(err[-1]) / eps)
        print(
            f"epsilon={eps:.0e}: error at 3 s {err[-1]:.4e} = {err[-1] / eps:.1f} epsilon,"
            f" max {err.max():.3e} (bound {bound:.0f} epsilon)"
        )
        assert_less(
            float(err.max()), eps * bound, f"epsilon={eps:.0e}: max trajectory error over [0, 3] s"
        )
    assert_less(
        abs(at_end[0] - at_end[1]) / at_end[1],
        EPSILON_SENSITIVE_LINEARITY,
        "error / epsilon at 3 s, 1e-7 vs 1e-8",
    )


def kinked_ring(solver, epsilon=None, h=2e-3, stretch=100.0, seconds=2.0):
    """A ring pulls the middle of a tensioned rope (stretch 100, damping 2, no gravity) 0.2 m
    sideways over the first half (smooth ramp) and holds it. Returns the world, curve, ring and
    the hold phase's max |q'| at its start and at its end."""
    kwargs = {"solver": solver}
    if epsilon is not None:
        kwargs["epsilon"] = epsilon
    world = ss.World(integrator="explicit", timestep=h, gravity=(0.0, 0.0, 0.0), **kwargs)
    curve = world.add_curve(
        ss.bspline(ref.straight_points(10), degree=3),
        mass=1.0,
        stretch=stretch,
        bend=0.01,
        damping=2.0,
    )
    world.add(ss.FixedPoint(curve, 0.0, target=(0.0, 0.0, 0.0)))
    world.add(ss.FixedPoint(curve, 1.0, target=(1.0, 0.0, 0.0)))
    ring = world.add(ss.SlidingPoint(curve, s=0.4))
    start = np.array(ring.target, float)
    steps = int(round(seconds / h))
    speeds = []
    for k in range(steps):
        a = min(1.0, (k + 1) / (steps / 2))
        target = start.copy()
        target[2] -= 0.2 * (3 * a * a - 2 * a**3)
        ring.target = target
        world.step(1)
        speeds.append(float(np.abs(curve.velocities).max()))
    hold = steps // 2
    return world, curve, ring, max(speeds[hold : hold + 50]), max(speeds[-50:])


def naive_critical_epsilon(curve, ring, h):
    """The bound one reads off the sigma row alone, h^2 k_sigma / eps_j < 4 with
    k_sigma = |lambda . P''(s)| and eps_j = epsilon |Ls|^2 / s_bar, solved for epsilon.
    lambda (the ring's force on the rope) comes from the statics of the state, independently
    of the solver: at rest the generalised elastic force balances the constraint forces,
    grad V = L^T lambda (ring rows and the two end rows), with grad V by central differences
    of the elastic energy and L from the curve's basis weights; s_bar = sum_i w_i^2 / M_ii with
    M_ii from the kinetic energy of a unit velocity of point i."""
    world = curve._world
    q0 = curve.control_points
    n = q0.shape[0]
    step = 1e-6
    grad = np.zeros_like(q0)
    for i in range(n):
        for a in range(3):
            for sign in (1.0, -1.0):
                q = q0.copy()
                q[i, a] += sign * step
                curve.control_points = q
                grad[i, a] += sign * world.energies()["elastic"] / (2 * step)
    curve.control_points = q0
    probe = ss.World(integrator="explicit", timestep=1e-3, gravity=(0.0, 0.0, 0.0))
    twin = probe.add_curve(ss.bspline(ref.straight_points(n), degree=3), mass=1.0)
    weights = np.zeros((3, n))  # rows: ring at s, end at 0, end at 1
    mass_diag = np.zeros(n)
    for i in range(n):
        unit = np.zeros((n, 3))
        unit[i, 0] = 1.0
        twin.control_points = unit
        weights[:, i] = twin.evaluate(np.array([ring.s, 0.0, 1.0]))[:, 0]
        twin.control_points = ref.straight_points(n)
        twin.velocities = unit
        mass_diag[i] = 2.0 * probe.energies()["kinetic"]
    # grad V = sum_r w_r lambda_r per axis: least squares over the 3 x n weights.
    lam = np.linalg.lstsq(weights.T, grad, rcond=None)[0]  # (3 constraints, 3 axes)
    ls = curve.derivative(ring.s, 1)
    k_sigma = abs(float(lam[0] @ curve.derivative(ring.s, 2)))
    s_bar = float(np.sum(weights[0] ** 2 / mass_diag))
    return h * h * k_sigma * s_bar / (4.0 * float(ls @ ls)), float(np.linalg.norm(lam[0]))


def test_small_epsilon_adds_no_step_bound():
    """The sigma row alone suggests h^2 k_sigma / eps_j < 4; here (h = 2 ms, stretch 100,
    ring force 87 N) that reads epsilon > 5e-3 (computed from the state's statics). It
    does not hold: the sliding mode's inertia is eps_j + a, not eps_j (module docs), and with
    epsilon = 1e-4, 1e-8 and 1e-12 the rope settles as the exact solver does: during the hold
    the speed decays (damping 2/s), where an unstable mode would grow by |mu|^500 over the
    500 steps. (The step's real limit is the rope's own stretch modes: h = 2.29 ms here, the
    same within 0.5 % for every epsilon and for exact, docs/epsilon-stability.md.)"""
    h = 2e-3
    world, curve, ring, v_start, v_end = kinked_ring("exact", h=h)
    eps_naive, force = naive_critical_epsilon(curve, ring, h)
    print(
        f"ring force {force:.1f} N, naive critical epsilon {eps_naive:.2e};"
        f" exact: hold speed {v_start:.3e} -> {v_end:.3e}"
    )
    assert_less(1e-4, eps_naive, "the sigma-row-alone bound would forbid epsilon = 1e-4")
    assert_less(v_end, v_start, "exact: the hold speed decays")
    for eps in (1e-4, 1e-8, 1e-12):
        _, _, r, v0, v1 = kinked_ring("epsilon", eps, h=h)
        print(f"epsilon={eps:.0e}: hold speed {v0:.3e} -> {v1:.3e}, s = {r.s:.6f}")
        assert_less(v1, v0, f"epsilon={eps:.0e}: the hold speed decays (no unstable mode)")


# ------------------------------------------------------------------------------------------
# Below the round-off bound: these need the engine's epsilon check (they fail until it lands).

#: Far below the bound (the step is not finite there today: the Cholesky of L M^-1 L^T +
#: Ls Ls^T / eps_j loses L M^-1 L^T entirely once s_bar / epsilon exceeds s_bar / u).
UNSTABLE_EPSILONS = (1e-16, 1e-14)


def _bound_in_message(message: str, given: float) -> float | None:
    """The first number in ``message`` other than ``given`` that could be the bound."""
    for token in re.findall(r"[0-9]+(?:\.[0-9]+)?(?:e[-+]?[0-9]+)", message):
        value = float(token)
        if not np.isclose(value, given, rtol=1e-6, atol=0.0) and 1e-15 < value <= 1e-6:
            return value
    return None


@pytest.mark.parametrize("eps", UNSTABLE_EPSILONS)
def test_unstable_epsilon_is_refused_with_the_bound(eps):
    """World(epsilon=eps) for eps below the round-off bound raises ValueError naming
    ``epsilon`` and stating the bound (a number in (1e-15, 1e-6]); the bound itself is
    accepted and a world with epsilon = 1e-8 (used above) still runs."""
    with pytest.raises(ValueError, match="epsilon") as info:
        ss.World(integrator="explicit", timestep=H, gravity=G, epsilon=eps)
    bound = _bound_in_message(str(info.value), eps)
    assert bound is not None, f"the error does not state the bound: {info.value}"
    assert_less(eps, bound, "the stated bound is above the refused epsilon")
    ss.World(integrator="explicit", timestep=H, gravity=G, epsilon=bound)
    ss.World(integrator="explicit", timestep=H, gravity=G, epsilon=1e-8)


@pytest.mark.parametrize("eps", UNSTABLE_EPSILONS)
def test_unstable_epsilon_setter_leaves_the_world_unchanged(eps):
    """Setting ``world.epsilon`` below the bound raises ValueError naming ``epsilon`` and
    leaves the world as it was: same epsilon, and it steps on to the same state as a twin."""
    worlds = []
    for _ in range(2):
        world = ss.World(integrator="explicit", timestep=H, gravity=G, epsilon=1e-3)
        curve = world.add_curve(
            ss.bspline(ref.straight_points(10), degree=3), mass=1.0, stretch=10.0
        )
        world.add(ss.FixedPoint(curve, 0.0))
        world.add(ss.FixedPoint(curve, 1.0))
        world.add(ss.SlidingPoint(curve, s=0.3))
        worlds.append((world, curve))
    with pytest.raises(ValueError, match="epsilon") as info:
        worlds[0][0].epsilon = eps
    assert _bound_in_message(str(info.value), eps) is not None, f"no bound in: {info.value}"
    assert worlds[0][0].epsilon == 1e-3
    for world, _ in worlds:
        world.step(200)
    assert np.array_equal(worlds[0][1].control_points, worlds[1][1].control_points)
