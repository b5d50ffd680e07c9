"""Every constraint kind at rest against the SciPy static minimisation (tests/reference.py).

For each kind, a damped scene is stepped to rest (every control-point velocity below
AT_REST_VELOCITY) and compared with the constrained minimum of the potential energy over the
control points q AND the free parameters sigma, computed without the engine: for given sigma the
KKT solve of the quadratic energy under the linear rows C(sigma) q = r, then sigma minimising
E*(sigma) (L-BFGS-B and the root of the envelope gradient dE*/dsigma = nu . dC/dsigma q). At rest
sigma'' = 0 gives Ls^T lambda = 0 (DESIGN.md section 2), i.e. dE*/dsigma = 0: the dynamic
equilibrium is that minimum. Both resolutions of the free variables (epsilon, exact) are run.

The clamp's release rule (crates/slidespline/src/world.rs, step 3: "a pinned parameter is
released when the force on it, Ls_j^T lambda, points inward") is checked against the sign of
dE*/dsigma at the boundary, on both sides of the stiffness where that sign changes.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import reference as ref
import slidespline as ss
from scipy import optimize
from tolerance import (
    AT_REST_VELOCITY,
    DELTA_REL,
    EQUILIBRIUM,
    MOVED,
    RESIDUAL,
    ROUNDOFF,
    STATIONARY,
    SUSTAINED_RESIDUAL_MARGIN,
    assert_close,
    assert_less,
)

G = (0.0, 0.0, -9.81)
ZERO_G = (0.0, 0.0, 0.0)
A = np.zeros(3)
B = np.array([1.0, 0.0, 0.0])
H = 1e-3
SOLVERS = ["epsilon", "exact"]
MAX_STEPS = 40000


def free(k):
    return ("free", k)


def at_rest(world, bodies, settle_world):
    steps, vmax = settle_world(world, bodies, max_steps=MAX_STEPS)
    assert_less(vmax, AT_REST_VELOCITY, f"max velocity after {steps} steps")
    return steps


def minimum(system, guess=None):
    """The reference optimum, with its own convergence and second-order checks."""
    sigma, x, grad = system.minimise(guess)
    assert_less(grad, STATIONARY, "reference: |dE*/dsigma| at its optimum")
    if len(sigma):
        eig = np.linalg.eigvalsh(system.hessian(sigma))
        assert_less(0.0, float(eig.min()), "reference: smallest eigenvalue of d2E*/dsigma2")
    return sigma, x


def rope_between_ends(world, stretch=10.0, bend=0.01, damping=10.0, n=10):
    curve = world.add_curve(
        ss.bspline(ref.straight_points(n)), mass=1.0, stretch=stretch, bend=bend, damping=damping
    )
    world.add(ss.FixedPoint(curve, 0.0, target=A))
    world.add(ss.FixedPoint(curve, 1.0, target=B))
    system = ref.StaticSystem([ref.CurveModel(n, 1.0, stretch, bend, world_gravity(world))])
    system.add_point([(0, [0.0], 0, 1.0)], A)
    system.add_point([(0, [1.0], 0, 1.0)], B)
    return curve, system


def world_gravity(world):
    return tuple(float(g) for g in world.gravity)


RING = np.array([0.4, 0.0, -0.2])


# --------------------------------------------------------------------------------------------
# sliding point + curvature / tangent on the shared free parameter (paper section 6)


@pytest.mark.parametrize("solver", SOLVERS)
def test_curvature_sliding_at_rest_is_the_static_minimum(solver, settle_world):
    """Rope with fixed ends under gravity through a ring at (0.4, 0, -0.2) whose point also has
    P''(s) = (0, 0, 3) (CurvatureSliding on the ring's s). At rest q and s equal the static
    minimiser (reference s* = 0.40853, from s = 0.45). The ring's residual is not zero at rest:
    the engine's regularisation delta = 1e-8 s_bar of the row group sustains
    |g_r| = tau^2 delta |lambda_r|, and s_bar is dominated by the curvature rows (weights
    b''); the measured residual is bounded by that prediction (reference multipliers)."""
    world = ss.World(integrator="explicit", timestep=H, gravity=G, solver=solver)
    curve, system = rope_between_ends(world)
    curvature = np.array([0.0, 0.0, 3.0])
    ring = world.add(ss.SlidingPoint(curve, target=RING, s=0.45))
    bent = world.add(ss.CurvatureSliding(ring, curvature=curvature))
    k = system.add_free(0.45)
    system.add_point([(0, [free(k)], 0, 1.0)], RING)
    system.add_point([(0, [free(k)], 2, 1.0)], curvature)
    at_rest(world, curve, settle_world)
    sigma, x = minimum(system)
    print(f"{solver}: s = {ring.s:.10f}, reference s* = {sigma[0]:.10f}")
    assert_close(ring.s, sigma[0], EQUILIBRIUM, "ring s vs static s*")
    assert_close(curve.control_points, system.points(x, 0), EQUILIBRIUM, "q vs static q*")
    assert_close(curve.derivative(ring.s, 2), curvature, EQUILIBRIUM, "P''(s) at rest")
    assert_less(bent.residual, RESIDUAL, "curvature residual at rest")
    assert_less(MOVED, abs(ring.s - 0.45), "the ring slid (|s* - 0.45|)")
    # the regularisation's sustained residual, from the reference multipliers (rows 6..11)
    _, nu, _ = system.solve(sigma)
    basis, md = ref.SplineBasis(10), np.diag(ref.CurveModel(10, 1.0).M)
    wm = [np.sum(basis.values(sigma[0], d) ** 2 / md) for d in (0, 2)]
    s_bar = (3 * wm[0] + 3 * wm[1]) / 6
    sustained = world.tau**2 * DELTA_REL * s_bar * float(np.linalg.norm(nu[6:9]))
    print(f"ring residual {ring.residual:.4e}, sustained by delta: {sustained:.4e}")
    assert_less(ring.residual, SUSTAINED_RESIDUAL_MARGIN * sustained, "ring residual at rest")


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("direction_only", [False, True])
def test_tangent_sliding_at_rest_is_the_static_minimum(solver, direction_only, settle_world):
    """Ring at (0.4, 0, -0.2) with TangentSliding on its s: P'(s) = (1.2, 0, 0.3) (magnitude,
    three rows) or P'(s) parallel to (1, 0, 0.6) (direction only: n_k . P'(s) = 0 for the two
    normals n_k). At rest q and s equal the static minimiser (s* = 0.38720 and 0.38322), and the
    tangent holds to EQUILIBRIUM: |P' - T| for the magnitude; the sine of the angle between
    P'(s) and the direction for direction_only."""
    world = ss.World(integrator="explicit", timestep=H, gravity=G, solver=solver)
    curve, system = rope_between_ends(world)
    tangent = np.array([1.0, 0.0, 0.6]) if direction_only else np.array([1.2, 0.0, 0.3])
    ring = world.add(ss.SlidingPoint(curve, target=RING, s=0.4))
    world.add(ss.TangentSliding(ring, tangent=tangent, direction_only=direction_only))
    k = system.add_free(0.4)
    system.add_point([(0, [free(k)], 0, 1.0)], RING)
    if direction_only:
        system.add_point([(0, [free(k)], 1, 1.0)], dirs=ref.perpendicular_pair(tangent))
    else:
        system.add_point([(0, [free(k)], 1, 1.0)], tangent)
    at_rest(world, curve, settle_world)
    sigma, x = minimum(system)
    print(f"{solver}, direction_only={direction_only}: s = {ring.s:.10f}, s* = {sigma[0]:.10f}")
    assert_close(ring.s, sigma[0], EQUILIBRIUM, "ring s vs static s*")
    assert_close(curve.control_points, system.points(x, 0), EQUILIBRIUM, "q vs static q*")
    assert_less(world.max_residual, RESIDUAL, "residuals at rest")
    d = np.asarray(curve.derivative(ring.s)).reshape(3)
    if direction_only:
        sine = np.linalg.norm(np.cross(d, tangent)) / (np.linalg.norm(d) * np.linalg.norm(tangent))
        assert_less(sine, EQUILIBRIUM, "sin(angle(P'(s), direction)) at rest")
        # the magnitude is free: it is not the direction vector's length
        assert_less(MOVED, abs(np.linalg.norm(d) - np.linalg.norm(tangent)), "|P'| is free")
    else:
        assert_close(d, tangent, EQUILIBRIUM, "P'(s) = T at rest")


# --------------------------------------------------------------------------------------------
# double sliding (paper section 6): a knot sliding on both strands


@pytest.mark.parametrize("solver", SOLVERS)
def test_double_sliding_at_rest_is_the_static_minimum(solver, settle_world):
    """A loop (tests/test_reference.loop_points, self-crossing at anchor = 0.112, u0 = 0.690)
    whose crossing is a DoubleSliding P(s1) = P(s2), both free; the curve is held at its ends and
    at two posts inside the loop (30 % and 70 % of the way from s1 to s2), so the knot cannot
    close the loop (the zero-rest-length stretch energy would). No gravity. At rest (s1, s2)
    and q equal the static minimiser (s1*, s2*) = (0.22378, 0.71701)."""
    pts = ref.loop_points()
    anchor, u0 = ref.self_intersection(pts, (0.25, 0.75))
    posts = (anchor + 0.3 * (u0 - anchor), anchor + 0.7 * (u0 - anchor))
    stretch, bend = 10.0, 0.1
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G, solver=solver)
    # damping 30/s: with 10/s the transient makes P'(s1) parallel to P'(s2) (Ls singular) and the
    # exact solver ejects the knot, see the report of issue 13
    curve = world.add_curve(ss.bspline(pts), mass=1.0, stretch=stretch, bend=bend, damping=30.0)
    system = ref.StaticSystem([ref.CurveModel(len(pts), 1.0, stretch, bend, ZERO_G)])
    for s in (0.0, *posts, 1.0):
        target = curve.evaluate(s)
        world.add(ss.FixedPoint(curve, s, target=target))
        system.add_point([(0, [s], 0, 1.0)], target)
    knot = world.add(ss.DoubleSliding(curve, anchor, u0))
    k1 = system.add_free(anchor, (0.0, posts[0]))
    k2 = system.add_free(u0, (posts[1], 1.0))
    system.add_point([(0, [free(k1)], 0, 1.0), (0, [free(k2)], 0, -1.0)])
    at_rest(world, curve, settle_world)
    sigma, x = minimum(system)
    print(f"{solver}: (s1, s2) = ({knot.s1:.10f}, {knot.s2:.10f}), reference {sigma}")
    assert knot.active, "the knot stayed on both strands"
    assert_close([knot.s1, knot.s2], sigma, EQUILIBRIUM, "(s1, s2) vs static minimiser")
    assert_close(curve.control_points, system.points(x, 0), EQUILIBRIUM, "q vs static q*")
    assert_less(world.max_residual, RESIDUAL, "residuals at rest")
    assert_less(MOVED, min(abs(knot.s1 - anchor), abs(knot.s2 - u0)), "both parameters slid")


# --------------------------------------------------------------------------------------------
# fixed control points and fixed points on some axes


@pytest.mark.parametrize("solver", SOLVERS)
def test_fixed_control_points_and_partial_axes_at_rest(solver, settle_world):
    """Rope under gravity with a y-component (0, -3, -9.81): FixedControlPoint(0) where it is,
    FixedControlPoint(9) moved 10 cm in y, FixedControlPoint(5, axes="z") (q_5 moves only in x
    and y), and FixedPoint(s = 0.3, target (0.3, 0.7, -0.1), axes="xz") whose y is free. At rest
    q equals the static minimiser with exactly those rows (per axis), the held coordinates hold
    and the free ones moved."""
    g = (0.0, -3.0, -9.81)
    world = ss.World(integrator="explicit", timestep=H, gravity=g, solver=solver)
    n = 10
    curve = world.add_curve(
        ss.bspline(ref.straight_points(n)), mass=1.0, stretch=10.0, bend=0.01, damping=10.0
    )
    q0 = curve.control_points
    end = q0[9] + np.array([0.0, 0.1, 0.0])
    point = np.array([0.3, 0.7, -0.1])
    world.add(ss.FixedControlPoint(curve, 0))
    world.add(ss.FixedControlPoint(curve, 9, target=end))
    world.add(ss.FixedControlPoint(curve, 5, axes="z"))
    world.add(ss.FixedPoint(curve, 0.3, target=point, axes="xz"))
    system = ref.StaticSystem([ref.CurveModel(n, 1.0, 10.0, 0.01, g)])
    system.add_fixed_control(0, 0, q0[0])
    system.add_fixed_control(0, 9, end)
    system.add_fixed_control(0, 5, q0[5], "z")
    system.add_point([(0, [0.3], 0, 1.0)], point, dirs=np.eye(3)[[0, 2]])
    at_rest(world, curve, settle_world)
    _, x = minimum(system)
    q = curve.control_points
    assert_close(q, system.points(x, 0), EQUILIBRIUM, "q vs static q*")
    assert_less(world.max_residual, RESIDUAL, "residuals at rest")
    assert_close(q[9], end, RESIDUAL, "q_9 at its target")
    assert_close(q[5, 2], q0[5, 2], RESIDUAL, "q_5 z held")
    p = curve.evaluate(0.3)
    assert_close(p[[0, 2]], point[[0, 2]], RESIDUAL, "P(0.3) x and z held")
    print(f"{solver}: P(0.3) y = {p[1]:.6f} (target y {point[1]}), q_5 = {q[5]}")
    assert_less(MOVED, abs(p[1] - point[1]), "P(0.3) y is free")
    assert_less(MOVED, float(np.abs(q[5, :2] - q0[5, :2]).max()), "q_5 x, y are free")


# --------------------------------------------------------------------------------------------
# links between two curves with sliding sides


def _crossing_ropes(solver, slide_a, slide_b):
    """Two ropes crossing in an X, each held at both ends, linked at their crossing."""
    world = ss.World(integrator="explicit", timestep=H, gravity=G, solver=solver)
    ends_a = (np.array([0.0, -0.5, 0.0]), np.array([1.0, 0.5, 0.1]))
    ends_b = (np.array([0.2, 0.5, 0.3]), np.array([1.0, -0.5, -0.1]))
    pa = ref.straight_points(9, *ends_a)
    pb = ref.straight_points(8, *ends_b)
    # the crossing of the two straight segments in the x-y plane (uniform parametrisation)
    da, db = ends_a[1] - ends_a[0], ends_b[1] - ends_b[0]
    sa, sb = np.linalg.solve(np.array([da[:2], -db[:2]]).T, (ends_b[0] - ends_a[0])[:2])
    a = world.add_curve(ss.bspline(pa), mass=1.0, stretch=10.0, bend=0.01, damping=10.0)
    b = world.add_curve(ss.bspline(pb), mass=2.0, stretch=4.0, bend=0.02, damping=10.0)
    system = ref.StaticSystem(
        [ref.CurveModel(9, 1.0, 10.0, 0.01, G), ref.CurveModel(8, 2.0, 4.0, 0.02, G)]
    )
    for body, curve, ends in ((0, a, ends_a), (1, b, ends_b)):
        for s, target in zip((0.0, 1.0), ends):
            world.add(ss.FixedPoint(curve, s, target=target))
            system.add_point([(body, [s], 0, 1.0)], target)
    link = world.add(ss.Link(a, b, float(sa), float(sb), slide_a=slide_a, slide_b=slide_b))
    at_a = free(system.add_free(sa)) if slide_a else float(sa)
    at_b = free(system.add_free(sb)) if slide_b else float(sb)
    system.add_point([(0, [at_a], 0, 1.0), (1, [at_b], 0, -1.0)])
    return world, (a, b), link, system, (float(sa), float(sb))


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("slides", [(True, False), (False, True), (True, True)])
def test_link_with_sliding_sides_at_rest_is_the_static_minimum(solver, slides, settle_world):
    """Two ropes in an X (different masses and stiffnesses), linked where they cross:
    Link(a, b, s_a, s_b, slide_a, slide_b). A sliding side's parameter is free (a ring on that
    rope), a fixed side is a material point. At rest every free parameter and both ropes'
    control points equal the static minimiser of the two-body energy."""
    world, curves, link, system, start = _crossing_ropes(solver, *slides)
    at_rest(world, list(curves), settle_world)
    sigma, x = minimum(system)
    print(f"{solver}, slides={slides}: free {link.free_parameters}, reference {sigma}")
    assert link.active
    assert_close(link.free_parameters, sigma, EQUILIBRIUM, "free parameters vs static")
    for body, curve in enumerate(curves):
        assert_close(curve.control_points, system.points(x, body), EQUILIBRIUM, f"q of rope {body}")
    assert_less(world.max_residual, RESIDUAL, "residuals at rest")
    moved = np.abs(np.asarray(sigma) - [s for s, f in zip(start, slides) if f]).max()
    assert_less(MOVED, float(moved), "a sliding side slid")


# --------------------------------------------------------------------------------------------
# on_exit="clamp": hold at the boundary, release when the force points back inside


CLAMP_RING = np.array([0.5, 0.0, 0.0])
PROBE_TARGET = np.array([0.8, 0.0, 0.0])


def _clamp_static(stiffness):
    """Rope fixed at s = 0 through a ring at (0.5, 0, 0), no gravity, a probe of the given
    stiffness pulling P(1) toward (0.8, 0, 0)."""
    system = ref.StaticSystem([ref.CurveModel(10, 1.0, 10.0, 0.01, ZERO_G)])
    system.add_point([(0, [0.0], 0, 1.0)], A)
    k = system.add_free(0.9, (0.0, 1.0))
    system.add_point([(0, [free(k)], 0, 1.0)], CLAMP_RING)
    if stiffness > 0.0:
        system.add_probe(0, [1.0], PROBE_TARGET, stiffness)
    return system


@pytest.mark.parametrize("solver", SOLVERS)
def test_clamp_holds_then_releases_when_the_force_points_inside(solver, settle_world):
    """A rope fixed at s = 0 through a ring (SlidingPoint, on_exit="clamp") at (0.5, 0, 0), no
    gravity. The zero-rest-length stretch energy pulls the tail through the ring: dE*/ds < 0 at
    s = 1 (reference: -2.5), so s reaches 1 and is clamped; at rest q equals the static
    minimiser with s fixed at 1. A probe at P(1) pulling toward (0.8, 0, 0) with stiffness k
    makes dE*/ds(1) = 0 at k* = 16.667 (reference root). Ramped to 0.8 k* the force on s still
    points out (dE*/ds(1) = -0.5): s stays clamped at 1 and q is the held minimiser. Ramped
    on to 1.25 k* it points inside (dE*/ds(1) > 0): the ring is released, s moves inside and the
    rope comes to rest at the interior minimiser (s* = 0.925)."""
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G, solver=solver)
    curve = world.add_curve(
        ss.bspline(ref.straight_points(10)), mass=1.0, stretch=10.0, bend=0.01, damping=10.0
    )
    world.add(ss.FixedPoint(curve, 0.0, target=A))
    ring = world.add(ss.SlidingPoint(curve, s=0.5, on_exit="clamp"))
    assert_close(ring.target, CLAMP_RING, ROUNDOFF, "ring target = P(0.5)")
    slope0 = _clamp_static(0.0).gradient([1.0])[0]
    assert_less(slope0, 0.0, "reference: dE*/ds(1) without the probe (points out)")
    at_rest(world, curve, settle_world)
    assert ring.active
    assert_close(ring.s, 1.0, ROUNDOFF, "s clamped at the boundary")
    x, _, _ = _clamp_static(0.0).solve([1.0])
    assert_close(curve.control_points, x.reshape(10, 3), EQUILIBRIUM, "held q vs static (s = 1)")

    k_star = optimize.brentq(lambda k: _clamp_static(k).gradient([1.0])[0], 1e-3, 1e3)
    print(f"{solver}: dE*/ds(1) = {slope0:.6f} without probe; threshold k* = {k_star:.6f}")
    probe = world.add(ss.Probe(curve, 1.0, target=PROBE_TARGET, stiffness=0.0))
    for factor, held in ((0.8, True), (1.25, False)):
        k = factor * k_star
        start = probe.stiffness
        for j in range(1, 501):
            probe.stiffness = start + (k - start) * j / 500
            world.step(1)
        at_rest(world, curve, settle_world)
        system = _clamp_static(k)
        slope = system.gradient([1.0])[0]
        print(f"  k = {factor} k*: dE*/ds(1) = {slope:+.6f}, engine s = {ring.s:.12f}")
        assert ring.active, "a clamped constraint stays active"
        if held:
            assert_less(slope, 0.0, "reference: the force on s points out at 0.8 k*")
            assert_close(ring.s, 1.0, ROUNDOFF, "still clamped at 0.8 k*")
            x, _, _ = system.solve([1.0])
        else:
            assert_less(0.0, slope, "reference: the force on s points inside at 1.25 k*")
            sigma, x = minimum(system, [0.9])
            assert_close(ring.s, sigma[0], EQUILIBRIUM, "released s vs interior minimiser")
            assert_less(ring.s, 1.0 - MOVED, "the ring moved inside")
        assert_close(curve.control_points, x.reshape(10, 3), EQUILIBRIUM, f"q vs static, {k=}")
        assert_less(world.max_residual, RESIDUAL, "residuals at rest")


# --------------------------------------------------------------------------------------------
# a curve end gliding over a surface: Link(curve, surface, slide_b=True)

ROPE_ANCHOR = np.array([0.55, 0.45, -0.15])
PATCH_CORNERS = ((0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0))


def _flat_grid(model):
    gu, gv = model.bu.greville(), model.bv.greville()
    grid = np.zeros((len(gu), len(gv), 3))
    grid[..., 0], grid[..., 1] = np.meshgrid(gu, gv, indexing="ij")
    return grid


@functools.lru_cache(maxsize=1)
def _rope_on_patch_reference():
    patch = ref.SurfaceModel(5, 5, 0.3, 2.0, 0.01, ZERO_G)
    rope = ref.CurveModel(8, 0.2, 0.5, 0.01, ZERO_G)
    grid = _flat_grid(patch)
    system = ref.StaticSystem([patch, rope])
    for uv in PATCH_CORNERS:
        system.add_point([(0, list(uv), (0, 0), 1.0)], patch.evaluate(grid, uv))
    system.add_point([(1, [0.0], 0, 1.0)], ROPE_ANCHOR)
    ku, kv = system.add_free(0.5), system.add_free(0.5)
    system.add_point([(1, [1.0], 0, 1.0), (0, [free(ku), free(kv)], (0, 0), -1.0)])
    sigma, x = minimum(system)
    return grid, sigma, system.points(x, 0), system.points(x, 1)


@pytest.mark.parametrize("solver", SOLVERS)
def test_link_gliding_on_a_surface_at_rest_is_the_static_minimum(solver, settle_world):
    """A rope anchored at (0.55, 0.45, -0.15) below a bicubic patch held at its corners, no
    gravity; its end is linked to the patch with a sliding surface side (Link(rope, patch, 1,
    (0.5, 0.5), slide_b=True): the end glides over the patch, free (u, v)). At rest (u, v) and
    both bodies' control points equal the static minimiser of the two-body energy
    ((u, v)* = (0.6175, 0.3825), a minimum). (Pulled harder, or from above, the stationary
    point is a saddle and the end slides off the edge.)"""
    grid, sigma, q_patch, q_rope = _rope_on_patch_reference()
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G, solver=solver)
    patch = world.add_surface(
        ss.bspline_surface(grid), mass=0.3, stretch=2.0, bend=0.01, damping=10.0
    )
    rope = world.add_curve(
        ss.bspline(ref.straight_points(8, ROPE_ANCHOR, (0.5, 0.5, 0.0))),
        mass=0.2,
        stretch=0.5,
        bend=0.01,
        damping=10.0,
    )
    for uv in PATCH_CORNERS:
        world.add(ss.FixedPoint(patch, uv=uv))
    world.add(ss.FixedPoint(rope, 0.0, target=ROPE_ANCHOR))
    link = world.add(ss.Link(rope, patch, 1.0, (0.5, 0.5), slide_b=True))
    at_rest(world, [rope, patch], settle_world)
    print(f"{solver}: (u, v) = {link.free_parameters}, reference {sigma}")
    assert link.active
    assert_close(link.free_parameters, sigma, EQUILIBRIUM, "(u, v) of the end vs static")
    assert_close(patch.control_points, q_patch, EQUILIBRIUM, "patch q vs static")
    assert_close(rope.control_points, q_rope, EQUILIBRIUM, "rope q vs static")
    assert_less(world.max_residual, RESIDUAL, "residuals at rest")
    assert_less(MOVED, float(np.abs(np.asarray(sigma) - 0.5).min()), "the end glided")
