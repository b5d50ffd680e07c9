"""Physics of the engine checked against analytic results and the independent static reference.

Every test states a physical claim and asserts numbers. Scenes are small (8-12 control points,
cubic) so that damped runs reach rest in a few thousand steps.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import reference as ref
import slidespline as ss
from tolerance import (
    AT_REST_VELOCITY,
    BAUMGARTE_50_STEPS,
    BOUNDED,
    DAMPED_ENERGY_DROP,
    DISCRETE_EXACT,
    ENERGY_BAND,
    ENERGY_DRIFT,
    ENERGY_MATCH,
    EPSILON_RATIO_HIGH,
    EPSILON_RATIO_LOW,
    EPSILON_SCENE_SLIDE,
    EQUILIBRIUM,
    FIG2_SPREAD_RATIO,
    KNOT_WHILE_PULLING,
    MOVED,
    RELEASE_RESIDUAL,
    RESIDUAL,
    ROUNDOFF,
    assert_close,
    assert_less,
)

G = np.array([0.0, 0.0, -9.81])
ZERO_G = (0.0, 0.0, 0.0)
A = np.zeros(3)
B = np.array([1.0, 0.0, 0.0])
H = 1e-3


def rope(world, n=10, mass=1.0, stretch=10.0, bend=0.01, damping=0.0, points=None):
    pts = ref.straight_points(n) if points is None else np.asarray(points, float)
    return world.add_curve(
        ss.bspline(pts, degree=3), mass=mass, stretch=stretch, bend=bend, damping=damping
    )


def fix_ends(world, curve, start=A, end=B):
    return (
        world.add(ss.FixedPoint(curve, 0.0, target=np.asarray(start, float))),
        world.add(ss.FixedPoint(curve, 1.0, target=np.asarray(end, float))),
    )


def all_finite(world) -> bool:
    ok = all(
        np.all(np.isfinite(c.control_points)) and np.all(np.isfinite(c.velocities))
        for c in world.curves
    )
    return bool(ok and np.isfinite(world.energy()))


# --------------------------------------------------------------------------------------------
# a. free fall and energy conservation


def test_free_fall_is_the_discrete_symplectic_euler_parabola():
    """Without constraints and elasticity every control point falls freely (M^-1 f = g per
    point). Symplectic Euler gives exactly q0 + v0 t + g t^2/2 + g h t/2 (checked to 1e-10),
    which is the analytic parabola up to the O(h) term g h t / 2 (4.9e-3 m at t = 1 s)."""
    world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G))
    rng = np.random.default_rng(1)
    pts = ref.straight_points(8, (0.0, 0.0, 2.0), (1.0, 0.5, 2.0))
    curve = world.add_curve(ss.bspline(pts), mass=0.7)
    v0 = rng.normal(size=pts.shape)
    curve.velocities = v0
    steps = 1000
    world.step(steps)
    t = steps * H
    assert_close(world.time, t, DISCRETE_EXACT, "world.time")
    q_disc, v_disc = ref.free_fall_discrete(pts, v0, G, H, steps)
    assert_close(curve.control_points, q_disc, DISCRETE_EXACT, "q vs discrete formula")
    assert_close(curve.velocities, v_disc, DISCRETE_EXACT, "v vs v0 + g t")
    parabola = pts + v0 * t + 0.5 * G * t * t
    err = float(np.abs(curve.control_points - parabola).max())
    print(f"free fall: |q - analytic parabola| = {err:.4e} (g h t / 2 = {9.81 * H * t / 2:.4e})")
    assert_close(err, 0.5 * 9.81 * H * t, DISCRETE_EXACT, "O(h) deviation = g h t / 2")
    # the curve point follows the same law (partition of unity)
    s = np.array([0.0, 0.37, 1.0])
    assert_close(
        curve.evaluate(s), ref.evaluate(q_disc, s), DISCRETE_EXACT, "P(s) of the falling curve"
    )


def _wavy_curve(world, n=8):
    pts = ref.straight_points(n)
    x = ref.SplineBasis(n, 3).greville()
    pts[:, 2] = 0.1 * np.sin(np.pi * x) + 0.05 * np.sin(3 * np.pi * x)
    curve = world.add_curve(ss.bspline(pts), mass=1.0, stretch=1.0, bend=1e-3)
    return curve, pts


def test_energies_match_reference_gram_matrices():
    """world.energies() of a given state equals the reference's 1/2 qdot^T M qdot, the elastic
    1/2 alpha q^T K1 q + 1/2 beta q^T K2 q and the gravity -sum f_i . q_i (relative 1e-9)."""
    world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G))
    curve, pts = _wavy_curve(world)
    rng = np.random.default_rng(2)
    v = rng.normal(size=pts.shape)
    curve.velocities = v
    model = ref.CurveModel(len(pts), 1.0, 1.0, 1e-3, tuple(G))
    e = world.energies()
    print("engine energies:", e)
    assert_close(e["kinetic"], model.kinetic_energy(v), ENERGY_MATCH, "kinetic", relative=True)
    assert_close(e["elastic"], model.elastic_energy(pts), ENERGY_MATCH, "elastic", relative=True)
    assert_close(e["gravity"], model.gravity_energy(pts), ENERGY_MATCH, "gravity", relative=True)
    total = model.kinetic_energy(v) + model.energy(pts)
    assert_close(world.energy(), total, ENERGY_MATCH, "total energy", relative=True)


def test_elastic_dynamics_matches_reference_integrator():
    """1000 undamped steps of a free elastic curve equal the reference's symplectic Euler run
    with the reference Gram matrices (same discrete map, so agreement to 1e-9)."""
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    curve, pts = _wavy_curve(world)
    model = ref.CurveModel(len(pts), 1.0, 1.0, 1e-3, ZERO_G)
    world.step(1000)
    q, v, _ = ref.symplectic_euler(model, pts, np.zeros_like(pts), H, 1000, 1000)
    assert_close(curve.control_points, q, RESIDUAL, "q after 1000 steps vs reference")
    assert_close(curve.velocities, v, RESIDUAL * 100, "v after 1000 steps vs reference")


def test_undamped_energy_stays_in_band_over_1e5_steps():
    """Symplectic Euler does not drift: over 1e5 steps (100 s, ~150 periods of the lowest mode)
    of a free elastic curve the total energy stays within ENERGY_BAND (2 %, relative) of its
    initial value (the reference integrator shows 0.32 %), and the mean over the last 10 % of
    the run equals the mean over the first 10 % to 0.1 %."""
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    curve, pts = _wavy_curve(world)
    e0 = world.energy()
    energies = [e0]
    for _ in range(1000):
        world.step(100)
        energies.append(world.energy())
    energies = np.array(energies)
    band = float(np.abs(energies - e0).max() / e0)
    k = len(energies) // 10
    drift = abs(energies[-k:].mean() - energies[:k].mean()) / e0
    print(f"E0 = {e0:.6f}, relative band = {band:.3e}, drift of the mean = {drift:.3e}")
    assert all_finite(world)
    assert_less(band, ENERGY_BAND, "relative energy band over 1e5 steps")
    assert_less(drift, ENERGY_DRIFT, "drift of the mean energy")
    assert_close(world.time, 100.0, DISCRETE_EXACT * 100, "world.time after 1e5 steps")


# --------------------------------------------------------------------------------------------
# b. fixed-point residual


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_fixed_point_residual_decays_and_stays_small(solver):
    """A FixedPoint whose target is 5 cm away from the curve: the Baumgarte-stabilised
    residual (default tau = 2 h, eigenvalues 0 and 3/4) decays below 1e-9 within 300 steps
    and stays below it for 2000 more steps while gravity keeps loading the curve."""
    world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G), solver=solver)
    curve = rope(world, n=8, stretch=1.0, bend=0.01)
    target = curve.evaluate(0.3) + np.array([0.0, 0.02, 0.05])
    c = world.add(ss.FixedPoint(curve, 0.3, target=target))
    r0 = c.residual
    assert_close(r0, np.hypot(0.02, 0.05), ROUNDOFF, "initial residual")
    history = []
    for _ in range(300):
        world.step(1)
        history.append(c.residual)
    print(f"{solver}: residual after 10, 50, 100, 300 steps:", [history[i] for i in (9, 49, 99)])
    assert_less(history[49], BAUMGARTE_50_STEPS * r0, "residual after 50 steps (0.75^50 = 5.7e-7)")
    assert_less(history[-1], RESIDUAL, "residual after 300 steps")
    late = []
    for _ in range(200):
        world.step(10)
        late.append(c.residual)
    assert_less(max(late), RESIDUAL, "max residual over the next 2000 steps")
    assert_less(world.max_residual, RESIDUAL, "world.max_residual")
    assert_close(curve.evaluate(0.3), target, RESIDUAL, "P(0.3) = target")


# --------------------------------------------------------------------------------------------
# c. damped dynamics reach the static equilibrium


def _ring_scene(solver, damping=12.0):
    world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G), solver=solver)
    curve = rope(world, n=10, stretch=10.0, bend=0.01, damping=damping)
    ends = fix_ends(world, curve)
    ring = world.add(ss.SlidingPoint(curve, s=0.3))
    return world, curve, ends, ring


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_rope_through_ring_rests_at_static_equilibrium(solver, settle_world, ramp_target):
    """Rope (n=10, cubic) with fixed ends, gravity, through a ring (SlidingPoint) pulled down to
    (0.3, 0, -0.25). Damped to rest, the control points and the ring's parameter s equal the
    static constrained minimum of the energy over q AND s (reference KKT + minimisation over
    s) to 1e-6: the dynamic equilibrium has Ls^T lambda = 0."""
    world, curve, _, ring = _ring_scene(solver)
    ring_target = np.array([0.3, 0.0, -0.25])
    ramp_target(world, ring, ring_target, 500)
    steps, vmax = settle_world(world, curve, max_steps=30000)
    q_ref, s_ref = ref.static_equilibrium(
        curve.control_points,
        1.0,
        10.0,
        0.01,
        G,
        fixed=[(0.0, A), (1.0, B)],
        sliding=[(0.3, ring_target)],
    )
    print(
        f"{solver}: settled after {steps} steps (|v|max={vmax:.2e}); s = {ring.s:.10f}, "
        f"reference s* = {s_ref[0]:.10f}"
    )
    assert_less(vmax, AT_REST_VELOCITY, "max velocity at rest")
    assert_less(world.max_residual, RESIDUAL, "constraint residuals at rest")
    assert_close(ring.s, s_ref[0], EQUILIBRIUM, "ring parameter s vs static s*")
    assert_close(curve.control_points, q_ref, EQUILIBRIUM, "control points vs static q*")
    assert_less(2 * MOVED, abs(ring.s - 0.3), "the ring actually slid (|s* - 0.3|)")


# --------------------------------------------------------------------------------------------
# d. paper fig. 2: fixed vs sliding point


def test_sliding_point_spreads_control_points_evenly_fig2(settle_world, ramp_target):
    """Paper fig. 2: a curve with fixed ends pulled through the off-centre point (0.8, 0, 0.3).
    A FixedPoint at s = 0.5 crowds the control points on one side; a SlidingPoint lets s move
    (to ~0.70) so the control points spread evenly. Spacing measure: coefficient of variation
    of consecutive control-point distances without the two clamped-end spans at each end
    (0 for the straight curve). Reference prediction: 0.41 (fixed) vs 0.07 (sliding). Asserted:
    sliding < 0.5 x fixed, and both equal the static reference to 1e-6 in q."""
    target = np.array([0.8, 0.0, 0.3])
    results = {}
    for kind in ("fixed", "sliding"):
        world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
        curve = rope(world, n=10, stretch=10.0, bend=0.01, damping=10.0)
        fix_ends(world, curve)
        if kind == "fixed":
            c = world.add(ss.FixedPoint(curve, 0.5))
        else:
            c = world.add(ss.SlidingPoint(curve, s=0.5))
        ramp_target(world, c, target, 500)
        _, vmax = settle_world(world, curve, max_steps=30000)
        assert_less(vmax, AT_REST_VELOCITY, f"{kind}: max velocity at rest")
        q = curve.control_points
        if kind == "fixed":
            q_ref, _ = ref.static_equilibrium(
                q, 1.0, 10.0, 0.01, ZERO_G, fixed=[(0.0, A), (1.0, B), (0.5, target)]
            )
        else:
            q_ref, s_ref = ref.static_equilibrium(
                q, 1.0, 10.0, 0.01, ZERO_G, fixed=[(0.0, A), (1.0, B)], sliding=[(0.5, target)]
            )
            assert_close(c.s, s_ref[0], EQUILIBRIUM, "sliding s vs static s*")
        assert_close(q, q_ref, EQUILIBRIUM, f"{kind}: control points vs static reference")
        results[kind] = (ref.spacing_cv(q, trim=2), ref.spacing_cv(q_ref, trim=2))
    (cf, cf_ref), (cs, cs_ref) = results["fixed"], results["sliding"]
    print(f"fig. 2 spacing CV: fixed {cf:.4f} (ref {cf_ref:.4f}), ", end="")
    print(f"sliding {cs:.4f} (ref {cs_ref:.4f})")
    assert_less(
        results["sliding"][0],
        FIG2_SPREAD_RATIO * results["fixed"][0],
        "CV sliding vs 0.5 x CV fixed",
    )


# --------------------------------------------------------------------------------------------
# e. epsilon -> exact


def test_epsilon_solver_converges_to_exact_solver():
    """Paper eq. 13 gives s a small inertia epsilon; system 12 is its epsilon -> 0 limit. A rope
    with fixed ends sagging through a ring at (0.3, 0, 0) (s moves while it sags) is run for
    0.3 s with each solver; the state difference |q_eps - q_exact| + |s_eps - s_exact|
    decreases monotonically for epsilon = 1e-1 ... 1e-4, by a factor within [3, 30] per
    decade (first order in epsilon)."""

    def run(solver, eps=None):
        kwargs = {"solver": solver}
        if eps is not None:
            kwargs["epsilon"] = eps
        world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G), **kwargs)
        curve = rope(world, n=10, stretch=10.0, bend=0.01, damping=1.0)
        fix_ends(world, curve)
        ring = world.add(ss.SlidingPoint(curve, s=0.3))
        world.step(300)
        assert all_finite(world)
        return curve.control_points.copy(), ring.s

    q_exact, s_exact = run("exact")
    print(f"exact: s(0.3 s) = {s_exact:.8f}")
    errors = []
    for eps in (1e-1, 1e-2, 1e-3, 1e-4):
        q, s = run("epsilon", eps)
        errors.append(float(np.abs(q - q_exact).max() + abs(s - s_exact)))
        print(f"epsilon={eps:.0e}: s = {s:.8f}, error vs exact = {errors[-1]:.3e}")
    assert_less(
        EPSILON_SCENE_SLIDE, abs(s_exact - 0.3), "the ring slides in this scene (|s - 0.3|)"
    )
    ratios = [a / b for a, b in zip(errors[:-1], errors[1:])]
    print("error ratios per decade of epsilon:", ratios)
    for k, r in enumerate(ratios):
        assert_less(EPSILON_RATIO_LOW, r, f"error ratio {k} (monotone, roughly proportional)")
        assert_less(r, EPSILON_RATIO_HIGH, f"error ratio {k} (roughly proportional)")


# --------------------------------------------------------------------------------------------
# f. running knot


def test_running_knot_loop_closes_and_shrinks_when_pulled(settle_world):
    """A loop tied with a RunningKnot P(u) = P(anchor) around a post (FixedPoint inside the
    loop), left end fixed. At rest the loop is closed (|g| < 1e-9) and equals the static
    reference; pulling the free end 0.6 m outward (moving the end's FixedPoint target)
    tightens the knot: the loop's parameter extent u - anchor and its arc length decrease
    (reference: extent 0.506 -> 0.439, length 0.80 -> 0.72, for bend/stretch = 0.01)."""
    pts = ref.loop_points()
    anchor, u0 = ref.self_intersection(pts, (0.25, 0.75))
    s_post = 0.5 * (anchor + u0)
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    stretch, bend = 10.0, 0.1
    curve = world.add_curve(ss.bspline(pts), mass=1.0, stretch=stretch, bend=bend, damping=8.0)
    post = curve.evaluate(s_post)
    world.add(ss.FixedPoint(curve, 0.0))
    world.add(ss.FixedPoint(curve, s_post))
    end = world.add(ss.FixedPoint(curve, 1.0))
    knot = world.add(ss.RunningKnot(curve, s=u0, anchor=anchor))
    assert_less(knot.residual, RESIDUAL, "initial knot residual (the curve crosses itself)")
    extents, lengths = [], []
    for dx in (0.0, 0.6):
        end_target = pts[-1] + np.array([dx, 0.0, 0.0])
        if dx:
            worst = 0.0
            start = np.asarray(end.target, float).copy()
            for k in range(1, 1001):
                end.target = start + (end_target - start) * (k / 1000)
                world.step(1)
                worst = max(worst, knot.residual)
            print(f"max knot residual while pulling: {worst:.3e}")
            assert_less(worst, KNOT_WHILE_PULLING, "knot residual while pulling")
        _, vmax = settle_world(world, curve, max_steps=40000)
        assert_less(vmax, AT_REST_VELOCITY, f"max velocity at rest (dx={dx})")
        assert_less(knot.residual, RESIDUAL, f"knot residual at rest (dx={dx})")
        problem = ref.StaticProblem(
            ref.CurveModel(len(pts), 1.0, stretch, bend, ZERO_G),
            fixed=[(0.0, pts[0]), (s_post, post), (1.0, end_target)],
            running=[(knot.s, anchor)],
        )
        u_ref = ref.minimise_free(problem, bounds=[(s_post + 0.01, 0.98)])
        assert_close(knot.s, u_ref[0], EQUILIBRIUM, f"knot parameter vs static (dx={dx})")
        assert_close(
            curve.control_points, problem.solve(u_ref).q, EQUILIBRIUM, f"q vs static (dx={dx})"
        )
        extents.append(abs(knot.s - anchor))
        lengths.append(curve_arc_length(curve, anchor, knot.s))
    print(
        f"loop extent {extents[0]:.4f} -> {extents[1]:.4f}, length {lengths[0]:.4f} -> "
        f"{lengths[1]:.4f}"
    )
    assert_less(extents[1], extents[0] - 3 * MOVED, "loop extent after pulling")
    assert_less(lengths[1], lengths[0] - 3 * MOVED, "loop arc length after pulling")


def curve_arc_length(curve, s0, s1):
    return ref.arc_length(curve.control_points, s0, s1, degree=curve.degree)


# --------------------------------------------------------------------------------------------
# g. domain exit


PULL_SPEED = 0.5  # m/s, reached after a 0.2 s ramp


def _shoelace(on_exit):
    """Straight lace (1 m) through two eyelets at x = 0.3 and x = 0.8; its s=0 end is pulled.

    The lace keeps its length through the paper's discrete springs (rest lengths from the
    initial shape) instead of the variational stretch energy: that energy is a zero-rest-length
    band, whose free tail would collapse into the eyelet on its own.
    """
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    curve = world.add_curve(
        ss.bspline(ref.straight_points(10)),
        mass=1.0,
        stretch=0.0,
        bend=0.01,
        damping=5.0,
        springs=ss.Springs(stretch=1000.0, bend=0.0, samples=4),
    )
    hand = world.add(ss.FixedPoint(curve, 0.0))
    eyelet1 = world.add(ss.SlidingPoint(curve, s=0.3))
    eyelet2 = world.add(ss.SlidingPoint(curve, s=0.8, on_exit=on_exit))
    return world, curve, hand, eyelet1, eyelet2


def _pull_until_exit(world, hand, eyelet, max_steps=3000):
    """Pull the hand toward -x (speed ramped to PULL_SPEED in 0.2 s) until the eyelet's s
    reaches 1 or it is released; returns (steps, worst hand residual while pulling)."""
    worst_hand = 0.0
    for k in range(1, max_steps + 1):
        speed = PULL_SPEED * min(1.0, k * H / 0.2)
        hand.target = np.asarray(hand.target, float) + np.array([-speed * H, 0.0, 0.0])
        world.step(1)
        worst_hand = max(worst_hand, hand.residual)
        if not eyelet.active or eyelet.s >= 1.0:
            return k, worst_hand
    return max_steps, worst_hand


def test_sliding_point_released_when_the_lace_end_passes():
    """Shoelace (paper section 8): pulling one end drags the lace through two eyelets; when
    the free s of the second eyelet reaches 1 the constraint is released (active False, s at
    the boundary 1), nothing becomes NaN, and the other constraints (the hand's FixedPoint and
    the first eyelet) keep their residuals small afterwards."""
    world, curve, hand, eyelet1, eyelet2 = _shoelace("release")
    k, worst_hand = _pull_until_exit(world, hand, eyelet2)
    print(f"eyelet 2 left after {k} steps, s = {eyelet2.s!r}; eyelet 1 s = {eyelet1.s:.4f}")
    world.step(1)
    assert not eyelet2.active, "eyelet 2 still active after its s reached the end"
    assert_close(eyelet2.s, 1.0, ROUNDOFF, "released s at the boundary")
    world.step(500)  # keep simulating after the release
    assert all_finite(world), "non-finite state after the release"
    assert eyelet1.active
    assert 0.3 < eyelet1.s < 1.0
    assert_less(eyelet1.residual, RELEASE_RESIDUAL, "eyelet 1 residual after release")
    assert_less(hand.residual, RELEASE_RESIDUAL, "hand residual after release")
    # a target moved by the user is tracked with the Baumgarte lag of a ramp, <= 2 tau |v|
    assert_less(worst_hand, 2 * world.tau * PULL_SPEED, "hand residual while pulling (lag)")
    assert_less(world.max_residual, RELEASE_RESIDUAL, "max residual over active constraints")
    assert eyelet2 in world.constraints, "an inactive constraint stays in the world for inspection"


def test_sliding_point_clamped_at_the_lace_end():
    """on_exit="clamp": the eyelet stays active with s held at 1, so the lace's end stays in
    the eyelet (P(1) = eyelet position) and nothing becomes NaN."""
    world, curve, hand, eyelet1, eyelet2 = _shoelace("clamp")
    eyelet_pos = np.asarray(eyelet2.target, float).copy()
    _pull_until_exit(world, hand, eyelet2)
    world.step(500)
    assert all_finite(world)
    assert eyelet2.active
    assert_close(eyelet2.s, 1.0, ROUNDOFF, "clamped s")
    assert_close(curve.evaluate(1.0), eyelet_pos, RELEASE_RESIDUAL, "lace end held in the eyelet")


# --------------------------------------------------------------------------------------------
# h. dissipation and conflicts


def test_damped_energy_decreases_monotonically():
    """Rope with fixed ends (residual 0) released under gravity with damping 2/s and no
    driving: the total energy never increases from one step to the next (beyond round-off,
    1e-12 relative) over 5000 steps, and drops by more than 5 %."""
    world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G))
    curve = rope(world, n=10, stretch=10.0, bend=0.01, damping=2.0)
    fix_ends(world, curve)
    energies = [world.energy()]
    for _ in range(5000):
        world.step(1)
        energies.append(world.energy())
    energies = np.array(energies)
    increase = float(np.diff(energies).max())
    print(f"E: {energies[0]:.6f} -> {energies[-1]:.6f}, largest one-step increase {increase:.2e}")
    assert_less(increase, ROUNDOFF * abs(energies[0]), "largest one-step energy increase")
    assert_less(energies[-1], DAMPED_ENERGY_DROP * energies[0], "energy after 5 s of damping")


def test_conflicting_fixed_points_flag_conflict_and_stay_finite():
    """Two FixedPoints at the same s with targets 10 cm apart cannot both hold: the state stays
    finite, world.conflict is True and the step warns."""
    world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G))
    curve = rope(world, n=8, stretch=1.0, bend=0.01, damping=1.0)
    p = curve.evaluate(0.5)
    world.add(ss.FixedPoint(curve, 0.5, target=p))
    world.add(ss.FixedPoint(curve, 0.5, target=p + np.array([0.0, 0.0, 0.1])))
    with pytest.warns(UserWarning, match="conflict") as record:
        world.step(100)
    print("warnings:", [f"{w.category.__name__}: {w.message}" for w in record])
    assert world.conflict is True
    assert all_finite(world)
    # the conflict is reported but never turns into a blow-up
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        world.step(1000)
    assert all_finite(world)
    assert_less(float(np.abs(curve.control_points).max()), BOUNDED, "control points stay bounded")


def test_consistent_constraints_do_not_flag_conflict():
    """No false alarm: a FixedPoint pulling toward an offset target, and fixed ends with a
    sliding ring at rest, are satisfiable, so world.conflict stays False and no conflict
    warning is issued during the first 100 steps."""
    for scene in ("offset fixed point", "ends + ring"):
        world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G))
        curve = rope(world, n=8, stretch=1.0, bend=0.01, damping=1.0)
        if scene == "offset fixed point":
            world.add(ss.FixedPoint(curve, 0.3, target=curve.evaluate(0.3) + [0.0, 0.0, 0.05]))
        else:
            fix_ends(world, curve)
            world.add(ss.SlidingPoint(curve, s=0.6))
        flagged = []
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            for k in range(100):
                world.step(1)
                if world.conflict:
                    flagged.append(k)
        messages = [str(w.message) for w in record if "conflict" in str(w.message)]
        print(f"{scene}: conflict flagged at steps {flagged[:10]}; warnings {messages[:2]}")
        assert flagged == [], f"{scene}: world.conflict True at steps {flagged[:10]}"
        assert messages == [], f"{scene}: conflict warnings {messages}"
