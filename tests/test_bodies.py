"""Every body kind against Gram matrices computed in the test (tests/reference.py).

Kinds: clamped B-splines of degree 2, 3 and 5 on uniform knots, a clamped cubic on user
(non-uniform) knots, the unclamped uniform cubic B-spline and Catmull-Rom (their textbook basis
matrices, reference.UNIFORM_BSPLINE_MATRIX / CATMULL_ROM_MATRIX), and surfaces that are not
bicubic. The engine exposes its quadratic forms only through ``world.energies()``; a quadratic
form is determined exactly by its values (polarisation, reference.polarised_matrix), so

* the mass M = m int b b from the kinetic energy 1/2 qdot^T M qdot of unit velocities,
* K1 = int b' b' from the elastic energy of a curve with stretch 1 and bend 0,
* K2 = int b'' b'' from the elastic energy with stretch 0 and bend 1,
* the gravity load m g int b from the gravity energy of unit displacements,

are compared entry by entry with Gauss-Legendre Gram matrices of the reference bases. The
mass used by the step (the banded factor) is checked separately: one step from rest with
elastic forces gives qdot_1 = h M^-1 (-K q) and a few hundred steps follow the reference's
symplectic Euler. A mass change that keeps the row sums (M 1 = m int b) leaves free fall
unchanged, but not these comparisons. Each kind also reaches the static minimiser of a rope
through a ring.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import reference as ref
import slidespline as ss
from tolerance import (
    AT_REST_VELOCITY,
    DISCRETE_EXACT,
    EQUILIBRIUM,
    FINITE_DIFFERENCE,
    MASS_SOLVE,
    RESIDUAL,
    ROUNDOFF,
    SENSITIVITY_MARGIN,
    STATIONARY,
    assert_close,
    assert_less,
)

H = 1e-3
ZERO_G = (0.0, 0.0, 0.0)
G = (0.0, 0.0, -9.81)
USER_KNOTS = [0.0, 0.0, 0.0, 0.0, 0.1, 0.5, 0.55, 0.8, 2.0, 2.0, 2.0, 2.0]

#: (id, kind, degree, knots, n)
CURVE_KINDS = [
    ("bspline-p2", "bspline", 2, None, 8),
    ("bspline-p3", "bspline", 3, None, 8),
    ("bspline-p5", "bspline", 5, None, 9),
    ("bspline-user-knots", "bspline", 3, USER_KNOTS, 8),
    ("uniform-bspline", "uniform_bspline", 3, None, 8),
    ("catmull-rom", "catmull_rom", 3, None, 8),
]
IDS = [k[0] for k in CURVE_KINDS]


def shape(kind, points, degree, knots):
    if kind == "bspline":
        return ss.bspline(points, degree=degree, knots=knots)
    return getattr(ss, kind)(points)


def basis_of(kind, n, degree, knots):
    return ref.make_basis(n, kind, degree, knots)


def straight(basis, start=(0.0, 0.0, 0.0), end=(1.0, 0.0, 0.0)):
    """Control points of the straight segment start + s (end - start) in this basis."""
    a, b = np.asarray(start, float), np.asarray(end, float)
    return a + basis.greville()[:, None] * (b - a)


def relative_error(a, b) -> float:
    return float(np.abs(np.asarray(a) - b).max() / np.abs(b).max())


def test_reference_bases_reproduce_lines_and_interpolate():
    """The reference's own bases (no engine): partition of unity, linear precision (Greville
    abscissae), Catmull-Rom interpolates q_1 .. q_{n-2} at s = (i - 1)/(n - 3), and the
    derivatives equal central differences of the values."""
    s = np.linspace(0.0, 1.0, 41)
    for _, kind, degree, knots, n in CURVE_KINDS:
        b = basis_of(kind, n, degree, knots)
        assert_close(b.values(s).sum(axis=1), 1.0, ROUNDOFF, f"{kind}: partition of unity")
        if knots is None:
            assert_close(b.values(s) @ b.greville(), s, ROUNDOFF, f"{kind}: linear precision")
        for d in (1, 2):
            x, e = 0.37, 1e-6
            fd = (b.values(x + e, d - 1) - b.values(x - e, d - 1)) / (2 * e)
            assert_close(
                b.values(x, d), fd, FINITE_DIFFERENCE * np.abs(fd).max(), f"{kind}: b^({d}) FD"
            )
    cr = basis_of("catmull_rom", 8, 3, None)
    assert_close(cr.values(np.arange(6) / 5), np.eye(8)[1:7], ROUNDOFF, "Catmull-Rom interpolates")


@pytest.mark.parametrize("kind,degree,knots,n", [k[1:] for k in CURVE_KINDS], ids=IDS)
def test_curve_evaluation_matches_reference_basis(kind, degree, knots, n):
    """P(s), P'(s), P''(s) of random control points equal the reference basis (relative
    ROUNDOFF of the value scale; derivatives scale with the number of spans)."""
    rng = np.random.default_rng(3)
    q = rng.normal(size=(n, 3))
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    curve = world.add_curve(shape(kind, q, degree, knots), mass=1.0)
    b = basis_of(kind, n, degree, knots)
    s = np.linspace(0.0, 1.0, 53)
    assert_close(curve.evaluate(s), b.values(s) @ q, ROUNDOFF, f"{kind}: P(s)")
    for d in (1, 2):
        want = b.values(s, d) @ q
        got = curve.derivative(s, d)
        assert_less(relative_error(got, want), ROUNDOFF, f"{kind}: P^({d})(s), relative")


@pytest.mark.parametrize("kind,degree,knots,n", [k[1:] for k in CURVE_KINDS], ids=IDS)
def test_mass_stiffness_and_gravity_equal_the_reference_gram_matrices(kind, degree, knots, n):
    """M = m G0, K1 = G1, K2 = G2 and the gravity load m g int b, read back from the engine's
    energies by polarisation, equal the reference Gram matrices entry by entry (relative to
    their largest entry, ROUNDOFF)."""
    b = basis_of(kind, n, degree, knots)
    q0 = straight(b) if knots is None else ref.SplineBasis(n, degree, knots).greville()[:, None]
    q0 = np.broadcast_to(q0, (n, 3)).copy()
    mass = 0.7
    world = ss.World(integrator="explicit", timestep=H, gravity=G)
    curves = {
        "stretch": world.add_curve(shape(kind, q0, degree, knots), mass=mass, stretch=1.0),
        "bend": world.add_curve(shape(kind, q0, degree, knots), mass=mass, bend=1.0),
    }
    c = curves["stretch"]

    def only(curve, field, vec):
        """Energies with ``vec`` (n,) on the x-axis of ``field`` of one curve, all else 0."""
        x = np.zeros((n, 3))
        x[:, 0] = vec
        for other in curves.values():
            other.control_points = np.zeros((n, 3))
            other.velocities = np.zeros((n, 3))
        setattr(curve, field, x)
        return world.energies()

    m_engine = ref.polarised_matrix(lambda v: only(c, "velocities", v)["kinetic"], n)
    k1_engine = ref.polarised_matrix(lambda v: only(c, "control_points", v)["elastic"], n)
    k2_engine = ref.polarised_matrix(
        lambda v: only(curves["bend"], "control_points", v)["elastic"], n
    )
    # gravity energy -sum_i f_i . q_i with q = e_i along z; x is the axis set by `only`, so
    # set z directly
    load = np.zeros(n)
    for i in range(n):
        for other in curves.values():
            other.control_points = np.zeros((n, 3))
        x = np.zeros((n, 3))
        x[i, 2] = 1.0
        c.control_points = x
        load[i] = -world.energies()["gravity"]
    checks = [
        ("mass", m_engine, mass * b.gram(0)),
        ("K1", k1_engine, b.gram(1)),
        ("K2", k2_engine, b.gram(2)),
        ("gravity load", load, mass * -9.81 * b.integral()),
    ]
    for what, got, want in checks:
        err = relative_error(got, want)
        print(f"{kind} p={degree}: {what} relative error {err:.2e}")
        assert_less(err, ROUNDOFF, f"{kind}: {what} vs reference (relative)")


@pytest.mark.parametrize("kind,degree,knots,n", [k[1:] for k in CURVE_KINDS], ids=IDS)
def test_step_uses_the_reference_mass(kind, degree, knots, n):
    """One step from rest of a randomly deformed elastic curve without gravity:
    qdot_1 = h M^-1 (-(a K1 + b K2) q0) with the reference matrices (relative ROUNDOFF); then
    400 undamped steps equal the reference symplectic Euler run (DISCRETE_EXACT)."""
    rng = np.random.default_rng(5)
    q0 = rng.normal(scale=0.2, size=(n, 3)) + np.linspace(0, 1, n)[:, None]
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    curve = world.add_curve(shape(kind, q0, degree, knots), mass=0.7, stretch=2.0, bend=0.01)
    model = ref.CurveModel(n, 0.7, 2.0, 0.01, ZERO_G, degree, knots, kind)
    world.step(1)
    v1 = H * np.linalg.solve(model.M, -model.K @ q0)
    assert_less(relative_error(curve.velocities, v1), MASS_SOLVE, f"{kind}: qdot_1 (relative)")
    # Sensitivity: a 1 % change of M that keeps its row sums (M' = M + e sum_i (e_i - e_i+1)
    # (e_i - e_i+1)^T, so M' 1 = M 1 and free fall is unchanged) moves qdot_1 by far more than
    # the tolerance: this comparison would catch it.
    bump = sum(np.outer(d, d) for d in (np.eye(n)[i] - np.eye(n)[i + 1] for i in range(n - 1)))
    m_bad = model.M + 0.01 * np.abs(model.M).max() / np.abs(bump).max() * bump
    assert_close(m_bad.sum(axis=1), model.M.sum(axis=1), ROUNDOFF, "perturbed M keeps row sums")
    v_bad = H * np.linalg.solve(m_bad, -model.K @ q0)
    margin = relative_error(v_bad, v1) / MASS_SOLVE
    print(f"{kind}: a 1 % row-sum-preserving change of M moves qdot_1 by {margin:.1e} x tol")
    assert_less(SENSITIVITY_MARGIN, margin, "the qdot_1 comparison resolves a 1 % change of M")
    world.step(399)
    q, v, _ = ref.symplectic_euler(model, q0, np.zeros_like(q0), H, 400, 400)
    assert_close(curve.control_points, q, DISCRETE_EXACT, f"{kind}: q after 400 steps")
    assert_less(relative_error(curve.velocities, v), DISCRETE_EXACT, f"{kind}: qdot after 400")


@pytest.mark.parametrize("kind,degree,knots,n", [k[1:] for k in CURVE_KINDS], ids=IDS)
def test_rope_through_ring_rests_at_the_static_minimum(kind, degree, knots, n, settle_world):
    """Rope with fixed ends under gravity through a ring at (0.35, 0, -0.15): at rest q and s
    equal the static minimiser in this basis (EQUILIBRIUM)."""
    b = basis_of(kind, n, degree, knots)
    q0 = straight(b) if knots is None else None
    if q0 is None:  # user knots: the line through the Greville abscissae of those knots
        q0 = np.zeros((n, 3))
        q0[:, 0] = ref.SplineBasis(n, degree, knots).greville()
    world = ss.World(integrator="explicit", timestep=H, gravity=G)
    curve = world.add_curve(
        shape(kind, q0, degree, knots), mass=1.0, stretch=10.0, bend=0.01, damping=10.0
    )
    ends = curve.evaluate(np.array([0.0, 1.0]))
    model = ref.CurveModel(n, 1.0, 10.0, 0.01, G, degree, knots, kind)
    system = ref.StaticSystem([model])
    for s, target in zip((0.0, 1.0), ends):
        world.add(ss.FixedPoint(curve, s, target=target))
        system.add_point([(0, [s], 0, 1.0)], target)
    ring_target = np.array([0.35, 0.0, -0.15])
    s0 = 0.4
    ring = world.add(ss.SlidingPoint(curve, target=ring_target, s=s0))
    k = system.add_free(s0)
    system.add_point([(0, [("free", k)], 0, 1.0)], ring_target)
    steps, vmax = settle_world(world, curve, max_steps=40000)
    assert_less(vmax, AT_REST_VELOCITY, f"{kind}: velocity after {steps} steps")
    sigma, x, grad = system.minimise()
    assert_less(grad, STATIONARY, "reference |dE*/ds| at its optimum")
    print(f"{kind} p={degree}: s = {ring.s:.10f}, s* = {sigma[0]:.10f} ({steps} steps)")
    assert_close(ring.s, sigma[0], EQUILIBRIUM, f"{kind}: ring s vs static s*")
    assert_close(curve.control_points, system.points(x, 0), EQUILIBRIUM, f"{kind}: q vs q*")
    assert_less(world.max_residual, RESIDUAL, "residuals at rest")


# --------------------------------------------------------------------------------------------
# surfaces that are not bicubic

SURFACE_KINDS = [
    ("bspline-p2x4", ("bspline", "bspline"), (2, 4), (4, 6)),
    ("bspline-p5x2", ("bspline", "bspline"), (5, 2), (6, 4)),
    ("catmull-rom", ("catmull_rom", "catmull_rom"), (3, 3), (5, 4)),
    ("uniform-bspline", ("uniform_bspline", "uniform_bspline"), (3, 3), (4, 5)),
]


def surface_shape(kinds, grid, degree):
    if kinds[0] == "bspline":
        return ss.bspline_surface(grid, degree=degree)
    return getattr(ss, f"{kinds[0]}_surface")(grid)


def plane_grid(model):
    """Control grid of the flat unit square (u, v) -> (u, v, 0) in the model's bases."""
    gu, gv = model.bu.greville(), model.bv.greville()
    grid = np.zeros((len(gu), len(gv), 3))
    grid[..., 0], grid[..., 1] = np.meshgrid(gu, gv, indexing="ij")
    return grid


@pytest.mark.parametrize(
    "kinds,degree,size", [k[1:] for k in SURFACE_KINDS], ids=[k[0] for k in SURFACE_KINDS]
)
def test_surface_mass_membrane_plate_equal_the_reference(kinds, degree, size):
    """Non-bicubic surfaces: M = m G0_u kron G0_v (kinetic energy), the membrane
    G1 kron G0 + G0 kron G1 (elastic energy with stretch 1) and the thin plate
    G2 kron G0 + 2 G1 kron G1 + G0 kron G2 (bend 1), read back by polarisation, equal the
    reference (relative ROUNDOFF); one step from rest of a deformed patch gives
    qdot_1 = h M^-1 (-K q0)."""
    nu, nv = size
    mass = 0.4
    model = {
        key: ref.SurfaceModel(nu, nv, mass, st, be, ZERO_G, degree, kinds)
        for key, st, be in (("membrane", 1.0, 0.0), ("plate", 0.0, 1.0))
    }
    grid = plane_grid(model["membrane"])
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    patches = {
        "membrane": world.add_surface(surface_shape(kinds, grid, degree), mass=mass, stretch=1.0),
        "plate": world.add_surface(surface_shape(kinds, grid, degree), mass=mass, bend=1.0),
    }
    n = nu * nv

    def only(patch, field, vec):
        for other in patches.values():
            other.control_points = np.zeros((nu, nv, 3))
            other.velocities = np.zeros((nu, nv, 3))
        x = np.zeros((n, 3))
        x[:, 2] = vec
        setattr(patch, field, x.reshape(nu, nv, 3))
        return world.energies()

    m_engine = ref.polarised_matrix(
        lambda v: only(patches["membrane"], "velocities", v)["kinetic"], n
    )
    for key in ("membrane", "plate"):
        k_engine = ref.polarised_matrix(
            lambda v, key=key: only(patches[key], "control_points", v)["elastic"], n
        )
        err = relative_error(k_engine, model[key].K)
        print(f"{kinds} {degree}: {key} relative error {err:.2e}")
        assert_less(err, ROUNDOFF, f"{key} stiffness vs reference (relative)")
    err = relative_error(m_engine, model["membrane"].M)
    assert_less(err, ROUNDOFF, "surface mass vs reference (relative)")

    rng = np.random.default_rng(11)
    q0 = grid + rng.normal(scale=0.05, size=grid.shape)
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    patch = world.add_surface(surface_shape(kinds, q0, degree), mass=mass, stretch=1.0, bend=0.1)
    m = ref.SurfaceModel(nu, nv, mass, 1.0, 0.1, ZERO_G, degree, kinds)
    world.step(1)
    v1 = H * np.linalg.solve(m.M, -m.K @ q0.reshape(n, 3))
    got = patch.velocities.reshape(n, 3)
    assert_less(relative_error(got, v1), MASS_SOLVE, "surface qdot_1 (relative)")


SURFACE_PULL = np.array([0.55, 0.45, -0.1])
CORNERS = ((0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0))


@functools.lru_cache(maxsize=1)
def _surface_reference():
    """Static minimiser of the (2, 4)-degree patch scene (shared by both solvers' runs)."""
    model = ref.SurfaceModel(5, 6, 0.3, 2.0, 0.01, ZERO_G, (2, 4))
    grid = plane_grid(model)
    system = ref.StaticSystem([model])
    for uv in CORNERS:
        system.add_point([(0, list(uv), (0, 0), 1.0)], model.evaluate(grid, uv))
    ku, kv = system.add_free(0.5), system.add_free(0.5)
    system.add_point([(0, [("free", ku), ("free", kv)], (0, 0), 1.0)], SURFACE_PULL)
    sigma, x, grad = system.minimise()
    eig = np.linalg.eigvalsh(system.hessian(sigma))
    return grid, sigma, system.points(x, 0), grad, eig


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_non_bicubic_surface_rests_at_the_static_minimum(solver, settle_world):
    """A (2, 4)-degree patch held at its four corners, no gravity, a point of it pulled to
    (0.55, 0.45, -0.1) by a SlidingPoint (free (u, v), starting at (0.5, 0.5)): at rest q and
    (u, v) equal the static minimiser of the surface energy (reference.StaticSystem with a
    SurfaceModel: (u, v)* = (0.6046, 0.3729), a minimum: both eigenvalues of d2E*/d(u,v)2 > 0).
    (A stake pushing up, or gravity, makes the reference's stationary point a saddle: the
    patch slides off, as in the tissue-on-stake scene.)"""
    grid, sigma, q_ref, grad, eig = _surface_reference()
    assert_less(grad, STATIONARY, "reference |grad E*| at its optimum")
    assert_less(0.0, float(eig.min()), "reference: a minimum, not a saddle")
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G, solver=solver)
    patch = world.add_surface(
        ss.bspline_surface(grid, degree=(2, 4)), mass=0.3, stretch=2.0, bend=0.01, damping=10.0
    )
    for uv in CORNERS:
        world.add(ss.FixedPoint(patch, uv=uv))
    point = world.add(ss.SlidingPoint(patch, target=SURFACE_PULL, uv=(0.5, 0.5)))
    steps, vmax = settle_world(world, [patch], max_steps=40000)
    assert_less(vmax, AT_REST_VELOCITY, f"velocity after {steps} steps")
    print(f"{solver}: (u, v) = {point.uv}, reference {sigma} ({steps} steps)")
    assert point.active
    assert_close(point.uv, sigma, EQUILIBRIUM, "(u, v) vs static")
    assert_close(patch.control_points, q_ref, EQUILIBRIUM, "q vs static q*")
    assert_less(world.max_residual, RESIDUAL, "residuals at rest")
