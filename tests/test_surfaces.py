"""Spline surfaces (paper section 7, DESIGN.md sections 1-3): statics, dynamics and constraints.

Every test asserts numbers. The reference (tests/reference.py, SurfaceModel / SurfaceStatic) is
independent of the engine: tensor-product basis by scipy.interpolate.BSpline, Gram matrices by
Gauss-Legendre quadrature per span, dense Kronecker assembly with np.kron, KKT solves and a
minimisation over the free (u, v) of the sliding points with scipy.optimize.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
import slidespline as ss
from tolerance import (
    AT_REST_VELOCITY,
    DISCRETE_EXACT,
    DRAG_ALONG_V,
    ENERGY_MATCH,
    EQUILIBRIUM,
    MOVED,
    RESIDUAL,
    ROUNDOFF,
    STABLE_OMEGA_H,
    STATIC_S,
    SUTURE_ANGLE_DEG,
    THREAD_LENGTH_CHANGE,
    assert_close,
    assert_less,
)

G = (0.0, 0.0, -9.81)
ZERO_G = (0.0, 0.0, 0.0)
H = 1e-3
CORNERS = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]


def flat_grid(nu, nv, x0=0.0, x1=1.0, y0=0.0, y1=1.0):
    """Control grid (nu, nv, 3) spread evenly over [x0, x1] x [y0, y1] at z = 0 (u along x)."""
    grid = np.zeros((nu, nv, 3))
    grid[..., 0] = np.linspace(x0, x1, nu)[:, None]
    grid[..., 1] = np.linspace(y0, y1, nv)[None, :]
    return grid


def all_finite(world) -> bool:
    bodies = world.curves + world.surfaces
    ok = all(
        np.all(np.isfinite(b.control_points)) and np.all(np.isfinite(b.velocities)) for b in bodies
    )
    return bool(ok and np.isfinite(world.energy()))


# --------------------------------------------------------------------------------------------
# 1. damped dynamics at rest = static minimum over control points and (u, v)


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_patch_with_sliding_point_rests_at_static_equilibrium(solver, settle_world, ramp_target):
    """Clamped bicubic 7x7 patch over [0, 1]^2 (mass 0.2, stretch 1, bend 0.01, damping 10),
    four corners fixed, gravity; a SlidingPoint starting at uv = (0.5, 0.5) whose target is
    ramped to (0.40, 0.60, -0.85), BELOW the sagging sheet (its natural centre hangs at
    z = -0.665). Damped to rest, the control points and the free (u, v) equal the reference's
    constrained minimum of the energy over q AND (u, v) to 1e-6 (measured 3.5e-9 in q, 3.3e-9 in uv,
    limited by the 1e-8 rest-velocity threshold).

    Pulling down keeps the slide point interior: E*(u, v) is smallest where the free sheet
    already hangs lowest. A target ABOVE the sheet pushes it up, and E* decreases toward the
    edge (the reference's minimiser for (0.42, 0.56, -0.45) is u = 0, and the dynamics slides
    out through u = 0), so that scene has no interior equilibrium to compare."""
    n, mass, stretch, bend = 7, 0.2, 1.0, 0.01
    grid = flat_grid(n, n)
    world = ss.World(integrator="explicit", timestep=H, gravity=G, solver=solver)
    patch = world.add_surface(
        ss.bspline_surface(grid), mass=mass, stretch=stretch, bend=bend, damping=10.0
    )
    fixed = [world.add(ss.FixedPoint(patch, uv=uv)) for uv in CORNERS]
    slide = world.add(ss.SlidingPoint(patch, uv=(0.5, 0.5)))
    assert_close(slide.target, [0.5, 0.5, 0.0], ROUNDOFF, "default target = P(0.5, 0.5)")
    target = np.array([0.40, 0.60, -0.85])
    ramp_target(world, slide, target, 500)
    steps, vmax = settle_world(world, patch, max_steps=30000)

    model = ref.SurfaceModel(n, n, mass, stretch, bend, G)
    problem = ref.SurfaceStatic(
        model,
        fixed=[(uv, grid[int(uv[0]) * (n - 1), int(uv[1]) * (n - 1)]) for uv in CORNERS],
        sliding=[((0.5, 0.5), target)],
    )
    q_ref, uv_ref, grad = ref.surface_static_equilibrium(problem)
    uv = np.array(slide.uv)
    print(
        f"{solver}: at rest after {steps} steps (|v|max = {vmax:.2e}); uv = {uv}, reference "
        f"{uv_ref[0]} (diff {np.abs(uv - uv_ref[0]).max():.1e}), |dE*/duv| = {grad:.1e}, "
        "|q - q*| = "
        f"{np.abs(patch.control_points - q_ref).max():.2e}"
    )
    assert_less(vmax, AT_REST_VELOCITY, "max control-point velocity at rest")
    assert slide.active, "the sliding point must still be active at rest"
    assert_less(grad, STATIC_S, "reference: gradient of E*(u, v) at its minimiser")
    interior = (uv_ref > 5 * MOVED) & (uv_ref < 1 - 5 * MOVED)
    assert np.all(interior), f"reference optimum not interior: {uv_ref}"
    assert_less(5 * MOVED, float(np.abs(uv - 0.5).min()), "the point actually slid (|uv - 0.5|)")
    assert_less(world.max_residual, RESIDUAL, "constraint residuals at rest")
    for c in fixed:
        assert_less(c.residual, RESIDUAL, f"corner {c.uv} residual")
    assert_close(uv, uv_ref[0], EQUILIBRIUM, "sliding (u, v) vs static minimiser")
    assert_close(patch.control_points, q_ref, EQUILIBRIUM, "control grid vs static q*")
    assert_close(patch.evaluate(uv), target, EQUILIBRIUM, "P(u, v) = target at rest")


# --------------------------------------------------------------------------------------------
# 2. Kronecker-structured engine = dense reference integration


@pytest.mark.parametrize("damping", [0.0, 3.0])
def test_free_patch_matches_dense_kronecker_integration(damping):
    """A free 6x5 patch (random bumps, random initial velocities, stretch 1.5, bend 0.02,
    gravity) for 1000 steps equals the reference's dense symplectic Euler with the
    (nu nv x nu nv) mass m G_u kron G_v, stiffness stretch (K1 kron G + G kron K1) + bend
    (K2 kron G + 2 K1 kron K1 + G kron K2) and explicit damping -gamma M qdot (measured
    ~1e-13 in q and ~1e-12 in v, asserted 1e-10). The energy of the final state matches too."""
    rng = np.random.default_rng(3)
    nu, nv, mass, stretch, bend = 6, 5, 0.3, 1.5, 0.02
    grid = flat_grid(nu, nv)
    grid[..., 2] = 0.05 * rng.normal(size=(nu, nv))
    v0 = 0.1 * rng.normal(size=grid.shape)
    world = ss.World(integrator="explicit", timestep=H, gravity=G)
    patch = world.add_surface(
        ss.bspline_surface(grid), mass=mass, stretch=stretch, bend=bend, damping=damping
    )
    patch.velocities = v0
    model = ref.SurfaceModel(nu, nv, mass, stretch, bend, G)
    omega_h = H * np.sqrt(np.linalg.eigvals(np.linalg.solve(model.M, model.K)).real.max())
    assert_less(omega_h, STABLE_OMEGA_H, "h * omega_max (the run is well inside the stable range)")
    assert_close(
        world.energies()["elastic"] + world.energies()["gravity"],
        model.energy(grid),
        ENERGY_MATCH,
        "initial potential energy vs reference",
        relative=True,
    )
    steps = 1000
    world.step(steps)
    q, v = ref.surface_symplectic_euler(model, grid, v0, H, steps, damping)
    err_q = assert_close(patch.control_points, q, DISCRETE_EXACT, "q vs dense integration")
    err_v = assert_close(patch.velocities, v, DISCRETE_EXACT, "v vs dense integration")
    print(f"damping {damping}: |q - q_dense| = {err_q:.2e}, |v - v_dense| = {err_v:.2e}")
    assert_less(10 * MOVED, float(np.abs(q - grid).max()), "the patch actually moved")
    e = world.energies()
    assert_close(
        e["elastic"] + e["gravity"],
        model.energy(q),
        ENERGY_MATCH,
        "final potential energy vs reference",
        relative=True,
    )


# --------------------------------------------------------------------------------------------
# 3. domain exit


def test_sliding_point_dragged_past_edge_releases():
    """A SlidingPoint at uv = (0.5, 0.5) of a 7x7 patch with fixed corners (gravity, damping
    10) has its target dragged to x = 1.6, beyond the edge u = 1 (over 2 s). The free u reaches
    1, the constraint deactivates (release) with u = 1.0 exactly and v still ~0.5, nothing
    becomes NaN, the fixed corners keep residuals < 1e-9 throughout (measured ~1e-10), and
    the patch then settles under gravity and the corners alone."""
    world = ss.World(integrator="explicit", timestep=H, gravity=G)
    patch = world.add_surface(
        ss.bspline_surface(flat_grid(7, 7)), mass=0.2, stretch=1.0, bend=0.01, damping=10.0
    )
    corners = [world.add(ss.FixedPoint(patch, uv=uv)) for uv in CORNERS]
    slide = world.add(ss.SlidingPoint(patch, uv=(0.5, 0.5)))
    assert slide.on_exit == "release"
    start = slide.target.copy()
    end = np.array([1.6, 0.5, -0.3])
    exit_step, worst_corner, max_u = None, 0.0, 0.0
    for k in range(1, 3001):
        slide.target = start + (end - start) * min(1.0, k / 2000)
        world.step(1)
        worst_corner = max(worst_corner, max(c.residual for c in corners))
        if slide.active:
            max_u = max(max_u, slide.uv[0])
        else:
            exit_step = k
            break
    print(f"released at step {exit_step}, uv = {slide.uv}, worst corner residual {worst_corner}")
    assert exit_step is not None, f"never released (u reached {max_u:.4f})"
    u, v = slide.uv
    assert u == 1.0, f"u at release: {u!r} (expected exactly the edge 1.0)"
    assert_less(abs(v - 0.5), DRAG_ALONG_V, "|v - 0.5| at release (drag along v = 0.5)")
    assert all_finite(world)
    world.step(3000)
    assert not slide.active, "a released constraint stays inactive"
    assert slide.uv == (u, v), "the released constraint keeps its state for inspection"
    assert all_finite(world)
    worst_corner = max(worst_corner, max(c.residual for c in corners))
    assert_less(worst_corner, RESIDUAL, "fixed corners' residual during and after the exit")
    assert_less(world.max_residual, RESIDUAL, "world.max_residual (corners only)")


# --------------------------------------------------------------------------------------------
# 4. suture: a thread pulled through a hole in a deformable tissue


def test_thread_pulled_through_tissue_hole():
    """Taut 6x6 tissue over [0, 1]^2 (no gravity, stretch 5, mass 0.2, damping 1, corners
    fixed); a 12-point thread 0.4 m long (mass 0.1, bend 1e-5, damping 2, discrete springs
    stretch 500 / bend 5 / 2 samples per span) crosses the hole uv = (0.5, 0.5) diagonally
    along (0.6, 0, 0.8), Suture at s = 0.5 plus SutureNormal. The top end (FixedPoint s = 0)
    is pulled up at 0.2 m/s (1 mm every 5 steps).

    The springs matter (measured with this scene): a thread 10x lighter (mass 0.01) blows up
    within the first 5 steps (length 0.4 m -> 277 m: the 500 N/m springs on the lighter
    samples exceed the explicit stability limit h * omega < 2), and the zero-rest-length
    variational stretch alone (stretch 50 or 500, no springs) does not keep the length and
    diverges (length -> 42 m, resp. 4e10 m, hole residual 0.5 m, resp. 500 m).

    Asserted while the suture is active: hole residual < 2 tau |v| = 8e-4 (the Baumgarte lag
    of a constraint dragged at speed |v|; measured ~7.5e-5); after the first 50 steps that
    align the thread with the normal (initial angle 36.9 deg), the thread's tangent at the
    hole stays within 0.5 deg of the tissue normal (measured 0.23 deg); the tissue's hole
    point moves > 5 mm (measured 15.6 mm). The thread leaves the hole (active False, s = 1.0)
    within 3000 x 5 steps (measured 217 x 5), its length kept to 5 % by the springs."""
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    tissue = world.add_surface(
        ss.bspline_surface(flat_grid(6, 6)), mass=0.2, stretch=5.0, damping=1.0
    )
    corners = [world.add(ss.FixedPoint(tissue, uv=uv)) for uv in CORNERS]
    hole0 = tissue.evaluate((0.5, 0.5))
    assert_close(hole0, [0.5, 0.5, 0.0], ROUNDOFF, "hole position (symmetric grid)")
    direction = np.array([0.6, 0.0, 0.8])
    length = 0.4
    half = 0.5 * length * direction
    pts = ref.straight_points(12, hole0 + half, hole0 - half)
    thread = world.add_curve(
        ss.bspline(pts),
        mass=0.1,
        bend=1e-5,
        damping=2.0,
        springs=ss.Springs(stretch=500.0, bend=5.0, samples=2),
    )
    suture = world.add(ss.Suture(thread, tissue, uv=(0.5, 0.5), s=0.5))
    normal = world.add(ss.SutureNormal(suture))
    top = world.add(ss.FixedPoint(thread, s=0.0))
    assert suture.uv == (0.5, 0.5)
    assert_close(suture.s, 0.5, ROUNDOFF, "initial suture s")
    assert_less(suture.residual, ROUNDOFF, "initial hole residual (thread through the hole)")

    speed, chunk, lift = 0.2, 5, np.array([0.0, 0.0, 1e-3])
    assert_close(np.linalg.norm(lift) / (chunk * H), speed, ROUNDOFF, "pull speed")
    bound = 2.0 * world.tau * speed
    assert_close(bound, 8e-4, ROUNDOFF, "2 tau |v|")
    max_res, max_move, max_angle, s_hist, exit_chunk = 0.0, 0.0, 0.0, [], None
    for k in range(1, 3001):
        top.target = top.target + lift
        world.step(chunk)
        if not suture.active:
            exit_chunk = k
            break
        max_res = max(max_res, suture.residual)
        max_move = max(max_move, float(np.linalg.norm(tissue.evaluate((0.5, 0.5)) - hole0)))
        s_hist.append(suture.s)
        if k > 10:
            t = thread.derivative(suture.s)
            cos = abs(t @ tissue.normal((0.5, 0.5))) / np.linalg.norm(t)
            max_angle = max(max_angle, float(np.degrees(np.arccos(min(1.0, cos)))))
    print(
        f"exit after {exit_chunk} x {chunk} steps; max hole residual {max_res:.3e} "
        f"(bound {bound:.1e}), hole moved {1e3 * max_move:.2f} mm, max tangent-normal angle "
        f"{max_angle:.4f} deg, normal residual now {normal.residual:.2e}"
    )
    assert exit_chunk is not None, f"thread still in the hole after 3000 x 5 steps, s={suture.s}"
    assert all_finite(world)
    assert not suture.active
    assert suture.s == 1.0, f"suture.s at exit: {suture.s!r} (expected the thread's end 1.0)"
    assert_less(max_res, bound, "hole residual while active (< 2 tau |v|)")
    assert_less(max_angle, SUTURE_ANGLE_DEG, "angle (deg) between thread tangent and tissue normal")
    assert_less(MOVED / 2, max_move, "displacement of the tissue's hole point (m)")
    assert_less(1 - 10 * MOVED, max(s_hist), "the thread slid through the hole (max s, active)")
    length_change = abs(thread.length() / length - 1.0)
    assert_less(length_change, THREAD_LENGTH_CHANGE, "relative change of thread length")
    for c in corners:
        assert_less(c.residual, RESIDUAL, f"tissue corner {c.uv} residual")


# --------------------------------------------------------------------------------------------
# 5. links between two surfaces


def test_two_patches_linked_along_shared_edge_rest_continuous(settle_world):
    """Two 7x7 patches over [0, 1] x [0, 1] and [1, 2] x [0, 1] linked along the shared edge
    x = 1 by seven Links P1(1, v_k) = P2(0, v_k), v_k = 0, 1/6, ..., 1; only the outer
    edges' corners are fixed; gravity, damping 10. At rest the links' residuals are < 1e-9
    and the edge is continuous: P1(1, v) = P2(0, v) to 1e-6 at the link parameters, and also
    between them (7 interpolation conditions on a 7-control-point cubic edge curve make the
    two edge curves identical). The joined sheet sags symmetrically about x = 1."""
    n = 7
    world = ss.World(integrator="explicit", timestep=H, gravity=G)
    kw = {"mass": 0.2, "stretch": 1.0, "bend": 0.01, "damping": 10.0}
    p1 = world.add_surface(ss.bspline_surface(flat_grid(n, n, 0.0, 1.0)), **kw)
    p2 = world.add_surface(ss.bspline_surface(flat_grid(n, n, 1.0, 2.0)), **kw)
    fixed = [world.add(ss.FixedPoint(p1, uv=(0.0, v))) for v in (0.0, 1.0)]
    fixed += [world.add(ss.FixedPoint(p2, uv=(1.0, v))) for v in (0.0, 1.0)]
    vk = np.linspace(0.0, 1.0, n)
    links = [world.add(ss.Link(p1, p2, at_a=(1.0, v), at_b=(0.0, v))) for v in vk]
    assert_less(max(c.residual for c in links), ROUNDOFF, "initial link residuals")
    steps, vmax = settle_world(world, [p1, p2], max_steps=30000)
    print(f"at rest after {steps} steps (|v|max = {vmax:.2e})")
    assert_less(vmax, AT_REST_VELOCITY, "max velocity at rest")
    assert all_finite(world)
    link_res = max(c.residual for c in links)
    print(
        f"max link residual {link_res:.2e}, max corner residual "
        f"{max(c.residual for c in fixed):.2e}"
    )
    assert all(c.active for c in links)
    assert_less(link_res, RESIDUAL, "link residuals at rest")
    assert_less(max(c.residual for c in fixed), RESIDUAL, "corner residuals at rest")
    side1 = p1.evaluate(np.column_stack([np.ones(n), vk]))
    side2 = p2.evaluate(np.column_stack([np.zeros(n), vk]))
    assert_close(side1, side2, EQUILIBRIUM, "shared edge at the link parameters")
    vm = np.linspace(0.0, 1.0, 61)
    assert_close(
        p1.evaluate(np.column_stack([np.ones_like(vm), vm])),
        p2.evaluate(np.column_stack([np.zeros_like(vm), vm])),
        EQUILIBRIUM,
        "shared edge between the link parameters",
    )
    sag = float(side1[n // 2, 2])
    assert_less(sag, -5 * MOVED, "the joined sheet sags at the middle of the shared edge (z, m)")
    # mirror symmetry about x = 1: P2(u, v) = mirror(P1(1 - u, v))
    uv = np.array([[0.2, 0.3], [0.5, 0.5], [0.8, 0.9]])
    a = p1.evaluate(uv)
    b = p2.evaluate(np.column_stack([1.0 - uv[:, 0], uv[:, 1]]))
    assert_close(a[:, 1:], b[:, 1:], EQUILIBRIUM, "mirror symmetry (y, z)")
    assert_close(2.0 - a[:, 0], b[:, 0], EQUILIBRIUM, "mirror symmetry (x)")


# --------------------------------------------------------------------------------------------
# 6. bad input: ValueError/TypeError naming the argument, world unchanged


@pytest.fixture
def surface_scene():
    """A world that has run: a patch with a fixed corner and a sliding point, and a curve."""
    world = ss.World(integrator="explicit", timestep=H, gravity=G)
    patch = world.add_surface(
        ss.bspline_surface(flat_grid(7, 7)), mass=0.2, stretch=1.0, bend=0.01, damping=1.0
    )
    curve = world.add_curve(ss.bspline(ref.straight_points(8)), mass=1.0, stretch=1.0)
    world.add(ss.FixedPoint(patch, uv=(0.0, 0.0)))
    world.add(ss.SlidingPoint(patch, uv=(0.5, 0.5)))
    world.step(10)
    return world, patch, curve


def _state(world):
    return {
        "snapshot": world.snapshot(),
        "surfaces": len(world.surfaces),
        "curves": len(world.curves),
        "constraints": [c.kind for c in world.constraints],
        "probes": len(world.probes),
        "q": [np.array(b.control_points) for b in world.surfaces + world.curves],
    }


def _bad_grid(kind):
    grid = flat_grid(7, 7)
    if kind == "last axis 2":
        return grid[..., :2]
    if kind == "2-d":
        return grid[0]
    if kind == "nan":
        grid[2, 3, 1] = np.nan
        return grid
    if kind == "inf":
        grid[6, 0, 2] = np.inf
        return grid
    if kind == "too few along u":
        return grid[:3]
    raise AssertionError(kind)


BAD_CALLS = {
    # name in the message, exception, call(world, patch, curve)
    "grid: last axis 2": (
        "grid",
        ValueError,
        lambda w, p, c: w.add_surface(ss.bspline_surface(_bad_grid("last axis 2")), mass=1.0),
    ),
    "grid: 2-d": (
        "grid",
        ValueError,
        lambda w, p, c: w.add_surface(ss.bspline_surface(_bad_grid("2-d")), mass=1.0),
    ),
    "grid: NaN": (
        "grid",
        ValueError,
        lambda w, p, c: w.add_surface(ss.bspline_surface(_bad_grid("nan")), mass=1.0),
    ),
    "grid: inf, bypassing the helper": (
        "grid",
        ValueError,
        lambda w, p, c: w.add_surface(
            ss.SurfaceShape(("bspline", "bspline"), _bad_grid("inf")), mass=1.0
        ),
    ),
    "grid: too few points for cubic": (
        "grid",
        ValueError,
        lambda w, p, c: w.add_surface(ss.bspline_surface(_bad_grid("too few along u")), mass=1.0),
    ),
    "control_points: wrong grid shape": (
        "control_points",
        ValueError,
        lambda w, p, c: setattr(p, "control_points", flat_grid(6, 7)),
    ),
    "FixedPoint uv > 1": ("uv", ValueError, lambda w, p, c: w.add(ss.FixedPoint(p, uv=(1.2, 0.5)))),
    "SlidingPoint uv < 0": (
        "uv",
        ValueError,
        lambda w, p, c: w.add(ss.SlidingPoint(p, uv=(0.5, -0.1))),
    ),
    "FixedPoint uv NaN": (
        "uv",
        ValueError,
        lambda w, p, c: w.add(ss.FixedPoint(p, uv=(np.nan, 0.5))),
    ),
    "FixedPoint uv of length 3": (
        "uv",
        ValueError,
        lambda w, p, c: w.add(ss.FixedPoint(p, uv=(0.5, 0.5, 0.5))),
    ),
    "Probe uv > 1": ("uv", ValueError, lambda w, p, c: w.add(ss.Probe(p, uv=(0.5, 1.5)))),
    "Link at_a outside": (
        "at_a",
        ValueError,
        lambda w, p, c: w.add(ss.Link(p, c, at_a=(1.5, 0.5), at_b=0.5)),
    ),
    "Suture uv outside": (
        "uv",
        ValueError,
        lambda w, p, c: w.add(ss.Suture(c, p, uv=(0.5, 1.5), s=0.5)),
    ),
    "surface.evaluate uv outside": ("uv", ValueError, lambda w, p, c: p.evaluate((1.5, 0.5))),
    "FixedPoint s on a surface": ("s", ValueError, lambda w, p, c: w.add(ss.FixedPoint(p, s=0.5))),
    "SlidingPoint s on a surface": (
        "s",
        ValueError,
        lambda w, p, c: w.add(ss.SlidingPoint(p, s=0.5, target=(0.0, 0.0, 0.0))),
    ),
    "Probe s on a surface": ("s", ValueError, lambda w, p, c: w.add(ss.Probe(p, s=0.5))),
    "FixedPoint without uv on a surface": (
        "uv",
        ValueError,
        lambda w, p, c: w.add(ss.FixedPoint(p)),
    ),
    "FixedPoint uv on a curve": (
        "uv",
        ValueError,
        lambda w, p, c: w.add(ss.FixedPoint(c, uv=(0.5, 0.5))),
    ),
    "SlidingPoint uv on a curve": (
        "uv",
        ValueError,
        lambda w, p, c: w.add(ss.SlidingPoint(c, uv=(0.5, 0.5))),
    ),
    "Probe uv on a curve": ("uv", ValueError, lambda w, p, c: w.add(ss.Probe(c, uv=(0.5, 0.5)))),
    "Suture thread is a surface": (
        "thread",
        TypeError,
        lambda w, p, c: w.add(ss.Suture(p, p, uv=(0.5, 0.5))),
    ),
    "Suture tissue is a curve": (
        "tissue",
        TypeError,
        lambda w, p, c: w.add(ss.Suture(c, c, uv=(0.5, 0.5), s=0.5)),
    ),
    "Suture arguments swapped": (
        "thread",
        TypeError,
        lambda w, p, c: w.add(ss.Suture(p, c, uv=(0.5, 0.5))),
    ),
    "SutureNormal of a Link": (
        "suture",
        TypeError,
        lambda w, p, c: w.add(ss.SutureNormal(ss.Link(c, p, 0.5, (0.5, 0.5), slide_a=True))),
    ),
    "SutureNormal before its Suture": (
        "suture",
        ValueError,
        lambda w, p, c: w.add(ss.SutureNormal(ss.Suture(c, p, uv=(0.5, 0.5), s=0.5))),
    ),
    "add_surface shape is a curve shape": (
        "shape",
        TypeError,
        lambda w, p, c: w.add_surface(ss.bspline(ref.straight_points(8)), mass=1.0),
    ),
}


@pytest.mark.parametrize("case", list(BAD_CALLS))
def test_bad_surface_input_names_argument_and_leaves_world_unchanged(
    case, surface_scene, same_state
):
    """Each bad call raises the stated exception whose message starts with the argument's
    name ("uv: ...", "uv[0]: ..."), and the world (snapshot, bodies, constraints, probes,
    control points) is exactly as before. The world still steps afterwards."""
    world, patch, curve = surface_scene
    name, error, call = BAD_CALLS[case]
    before = _state(world)
    with pytest.raises(error, match=rf"^{name}(\[\d\])?:") as info:
        call(world, patch, curve)
    print(f"{case}: {info.type.__name__}: {info.value}")
    same_state(before, _state(world), f"state after bad input ({case})")
    world.step(5)
    assert all_finite(world)
