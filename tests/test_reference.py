"""Validation of the independent reference (tests/reference.py); does not need the engine.

The reference is the ground truth for the engine's statics, so it is itself checked against
identities of the B-spline basis and against closed-form solutions of the continuous problem.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
from tolerance import (
    DISCRETE_EXACT,
    FINITE_DIFFERENCE,
    GALERKIN,
    GALERKIN_RATIO_HIGH,
    GALERKIN_RATIO_LOW,
    KKT,
    MOVED,
    REFERENCE_ROOT,
    ROUNDOFF,
    STATIC_S,
    TRAPEZOID,
    assert_close,
    assert_less,
)

G = np.array([0.0, 0.0, -9.81])
A = np.zeros(3)
B = np.array([1.0, 0.0, 0.0])
S = np.linspace(0.0, 1.0, 101)


@pytest.mark.parametrize("n,degree", [(4, 3), (8, 3), (12, 2), (9, 4), (15, 5)])
def test_partition_of_unity_and_derivatives(n, degree):
    """sum_i b_i(s) = 1 on [0, 1] (including s = 1), so sum_i b_i^(k)(s) = 0 for k >= 1."""
    basis = ref.SplineBasis(n, degree)
    assert_close(basis.values(S).sum(axis=1), 1.0, ROUNDOFF, "sum_i b_i(s)")
    assert_close(basis.values(S, 1).sum(axis=1), 0.0, ROUNDOFF * n * n, "sum_i b_i'(s)")
    assert_close(basis.values(S, 2).sum(axis=1), 0.0, ROUNDOFF * n**4, "sum_i b_i''(s)")
    # clamped ends interpolate the end control points
    assert_close(basis.values(0.0), np.eye(n)[0], ROUNDOFF, "b(0)")
    assert_close(basis.values(1.0), np.eye(n)[-1], ROUNDOFF, "b(1)")
    # linear precision with Greville abscissae: sum_i x_i b_i(s) = s
    assert_close(basis.values(S) @ basis.greville(), S, ROUNDOFF, "linear precision")


@pytest.mark.parametrize("n,degree", [(4, 3), (10, 3), (12, 2), (9, 4)])
def test_gram_matrix_identities(n, degree):
    """M 1 = m int b (partition of unity), 1^T M 1 = m, K1 1 = 0, K2 x = 0 for linear x.

    And K1 x = b(1) - b(0) for the linear function x (int b_i' ds), the Gram matrices are
    symmetric and M is positive definite; M is banded with bandwidth = degree.
    """
    m = 2.5
    model = ref.CurveModel(n, m, 1.0, 1.0, tuple(G), degree)
    basis = model.basis
    one = np.ones(n)
    x = basis.greville()
    assert_close(model.M @ one, m * basis.integral(), ROUNDOFF, "M 1 = m int b")
    assert_close(one @ model.M @ one, m, ROUNDOFF, "1^T M 1 = m")
    assert_close(basis.integral().sum(), 1.0, ROUNDOFF, "sum_i int b_i")
    assert_close(model.K1 @ one, 0.0, ROUNDOFF * n * n, "K1 1 = 0")
    assert_close(model.K2 @ x, 0.0, ROUNDOFF * n**4, "K2 x = 0")
    assert_close(model.K1 @ x, np.eye(n)[-1] - np.eye(n)[0], ROUNDOFF * n * n, "K1 x")
    assert_close(x @ model.K1 @ x, 1.0, ROUNDOFF * n * n, "int |(s)'|^2 = 1")
    for name, mat in (("M", model.M), ("K1", model.K1), ("K2", model.K2)):
        assert_close(mat, mat.T, ROUNDOFF * n**4, f"{name} symmetric")
    assert_less(0.0, float(np.linalg.eigvalsh(model.M).min()), "min eigenvalue of M")
    band = np.abs(np.subtract.outer(np.arange(n), np.arange(n))) > degree
    assert_close(model.M[band], 0.0, 0.0, "M outside its band")
    # gravity force: f_i = m g int b_i, total force m g
    assert_close(model.f.sum(axis=0), m * G, ROUNDOFF * 10, "total gravity force")


def test_gram_matrix_against_fine_quadrature():
    """The per-span Gauss rule equals a brute-force composite trapezoid rule (to its accuracy)."""
    n, degree = 7, 3
    basis = ref.SplineBasis(n, degree)
    s = np.linspace(0.0, 1.0, 20001)
    for k in (0, 1, 2):
        b = basis.values(s, k)
        brute = np.trapezoid(b[:, :, None] * b[:, None, :], s, axis=0)
        scale = float(np.abs(brute).max())
        assert_close(basis.gram(k) / scale, brute / scale, TRAPEZOID, f"Gram({k}) vs trapezoid")


def test_energy_of_known_curves():
    """E of a straight segment: stretch int |P'|^2 = L^2, bend 0, gravity -m g . (A + B) / 2."""
    n, m, alpha, beta = 9, 1.7, 3.0, 0.5
    model = ref.CurveModel(n, m, alpha, beta, tuple(G))
    a, b = np.array([0.1, 0.2, 0.3]), np.array([1.1, -0.4, 2.3])
    q = ref.straight_points(n, a, b)
    length2 = float((b - a) @ (b - a))
    assert_close(model.elastic_energy(q), 0.5 * alpha * length2, ROUNDOFF * 10, "stretch energy")
    assert_close(model.gravity_energy(q), -m * G @ (0.5 * (a + b)), ROUNDOFF * 10, "gravity E")
    # a rigid translation with velocity v has kinetic energy 1/2 m |v|^2
    v = np.array([0.3, -1.0, 2.0])
    assert_close(model.kinetic_energy(np.tile(v, (n, 1))), 0.5 * m * v @ v, ROUNDOFF, "kinetic")


def test_free_fall_closed_form_matches_recurrence():
    """The closed form q0 + v0 t + g t^2/2 + g h t/2 is the symplectic-Euler recurrence."""
    q0, v0, h, steps = np.array([0.0, 1.0, 2.0]), np.array([1.0, 0.0, 3.0]), 1e-3, 1000
    q, v = q0.copy(), v0.copy()
    for _ in range(steps):
        v = v + h * G
        q = q + h * v
    qf, vf = ref.free_fall_discrete(q0, v0, G, h, steps)
    assert_close(q, qf, DISCRETE_EXACT, "free-fall position")
    assert_close(v, vf, DISCRETE_EXACT, "free-fall velocity")


def test_stretch_only_rope_is_the_exact_parabola():
    """Stretch + gravity, fixed ends: alpha P'' = -m g, so P = A + (B-A)s + m g s(1-s)/(2 alpha).

    The parabola is in the spline space (degree >= 2), hence the Galerkin solution is exact.
    """
    m, alpha = 1.3, 10.0
    for degree, n in ((2, 5), (3, 8), (3, 12)):
        q, s_free = ref.static_equilibrium(
            np.zeros((n, 3)), m, alpha, 0.0, G, fixed=[(0.0, A), (1.0, B)], degree=degree
        )
        assert s_free.size == 0
        exact = A + np.outer(S, B - A) + (m * G / (2 * alpha)) * (S * (1 - S))[:, None]
        assert_close(ref.evaluate(q, S, degree), exact, ROUNDOFF * 10, f"parabola p={degree}")


def test_bend_only_beam_is_the_simply_supported_quartic():
    """Bend + gravity, pinned ends: beta P'''' = m g, P'' = 0 at the ends (natural condition),
    so P = A + (B-A)s + m g (s^4 - 2 s^3 + s) / (24 beta): exact for degree >= 4."""
    m, beta = 1.3, 0.2
    for degree, n in ((4, 6), (5, 11)):
        q, _ = ref.static_equilibrium(
            np.zeros((n, 3)), m, 0.0, beta, G, fixed=[(0.0, A), (1.0, B)], degree=degree
        )
        exact = A + np.outer(S, B - A) + (m * G / (24 * beta)) * (S**4 - 2 * S**3 + S)[:, None]
        assert_close(ref.evaluate(q, S, degree), exact, ROUNDOFF * 10, f"quartic p={degree}")


def _stretch_bend_closed_form(s, m, alpha, beta):
    """-alpha P'' + beta P'''' = m g, P(0)=A, P(1)=B, P''(0)=P''(1)=0 (k = sqrt(alpha/beta)):
    P = a + b s + c cosh(k(s-1/2)) + d sinh(k(s-1/2)) - m g s^2 / (2 alpha)."""
    k = np.sqrt(alpha / beta)
    ch, sh = np.cosh(k / 2), np.sinh(k / 2)
    lhs = np.array(
        [
            [1, 0, ch, -sh],
            [1, 1, ch, sh],
            [0, 0, k * k * ch, -k * k * sh],
            [0, 0, k * k * ch, k * k * sh],
        ]
    )
    out = np.empty((len(s), 3))
    for ax in range(3):
        p2 = m * G[ax] / alpha
        rhs = np.array([A[ax], B[ax] + 0.5 * p2, p2, p2])
        a, b, c, d = np.linalg.solve(lhs, rhs)
        out[:, ax] = a + b * s + c * np.cosh(k * (s - 0.5)) + d * np.sinh(k * (s - 0.5))
        out[:, ax] -= 0.5 * p2 * s * s
    return out


def test_stretch_bend_rope_converges_to_continuous_solution():
    """With stretch and bend the continuous solution is not a polynomial; the spline Galerkin
    solution converges to it as n grows (measured: cubic 7.7e-4, 3.2e-5, 1.4e-6 at n = 10, 20,
    40 ~ h^4.5; quintic 2.2e-9 at n = 40)."""
    m, alpha, beta = 1.0, 1.0, 0.01
    exact = _stretch_bend_closed_form(S, m, alpha, beta)
    errors = []
    for n in (10, 20, 40):
        q, _ = ref.static_equilibrium(np.zeros((n, 3)), m, alpha, beta, G, fixed=[(0, A), (1, B)])
        errors.append(float(np.abs(ref.evaluate(q, S) - exact).max()))
    print("cubic Galerkin errors n=10,20,40:", errors)
    assert errors[0] > errors[1] > errors[2]
    assert_less(errors[1] / errors[2], GALERKIN_RATIO_HIGH, "error ratio n=20 -> 40 (<= 2^5)")
    assert_less(GALERKIN_RATIO_LOW, errors[1] / errors[2], "error ratio n=20 -> 40 (>= 2^3)")
    q, _ = ref.static_equilibrium(
        np.zeros((40, 3)), m, alpha, beta, G, fixed=[(0, A), (1, B)], degree=5
    )
    assert_close(ref.evaluate(q, S, 5), exact, GALERKIN, "quintic n=40 vs closed form")


def _sliding_problem(targets):
    model = ref.CurveModel(10, 1.0, 10.0, 0.01, tuple(G))
    return ref.StaticProblem(model, fixed=[(0.0, A), (1.0, B)], sliding=targets)


def test_kkt_residual_and_constraints_satisfied():
    """The KKT solve satisfies its own equations and the constraints P(s_k) = target_k."""
    targets = [(0.3, np.array([0.3, 0.0, 0.1])), (0.7, np.array([0.72, 0.05, -0.1]))]
    problem = _sliding_problem(targets)
    sol = problem.solve([0.31, 0.68])
    assert_less(sol.kkt_residual, KKT, "KKT residual")
    assert_close(sol.rows @ sol.q, sol.rhs, KKT, "C q = rhs")
    stationarity = problem.model.K @ sol.q + sol.rows.T @ sol.multipliers - problem.model.f
    assert_close(stationarity, 0.0, KKT * 100, "K q + C^T nu = f")
    # the constrained minimiser beats any feasible perturbation (null-space directions of C)
    rng = np.random.default_rng(0)
    _, _, vt = np.linalg.svd(sol.rows)
    null = vt[sol.rows.shape[0] :]
    for _ in range(5):
        dq = null.T @ rng.normal(size=(null.shape[0], 3)) * 1e-2
        assert_close(sol.rows @ (sol.q + dq), sol.rhs, KKT, "perturbation feasible")
        assert_less(sol.energy, problem.model.energy(sol.q + dq), "E(q*) < E(q* + dq)")


@pytest.mark.parametrize("s", [0.2, 0.33, 0.5])
def test_sliding_gradient_matches_finite_difference(s):
    """The analytic dE*/ds = nu . P'(s) equals a central finite difference of E*(s)."""
    problem = _sliding_problem([(s, np.array([0.35, 0.0, -0.05]))])
    h = 1e-5
    fd = (problem.energy(s + h) - problem.energy(s - h)) / (2 * h)
    an = float(problem.gradient(s)[0])
    assert_close(an, fd, FINITE_DIFFERENCE * max(1.0, abs(fd)), f"dE*/ds at s={s}")


def test_one_sliding_point_optimum():
    """Rope with fixed ends through a ring: at the optimum dE*/ds = 0 (the ring force is normal
    to the curve, eq. 11), E* is minimal among neighbours, and the curve passes the ring."""
    target = np.array([0.35, 0.0, -0.05])
    problem = _sliding_problem([(0.35, target)])
    q, s = ref.static_equilibrium(
        np.zeros((10, 3)), 1.0, 10.0, 0.01, G, fixed=[(0.0, A), (1.0, B)], sliding=[(0.35, target)]
    )
    print("sliding optimum s* =", s)
    assert s.shape == (1,)
    assert_close(problem.gradient(s), 0.0, REFERENCE_ROOT, "dE*/ds at s*")
    assert_close(ref.evaluate(q, s[0]), target, KKT, "P(s*) = target")
    # the force on the ring is normal to the curve: nu . P'(s*) = 0 (same statement, via q)
    e0 = problem.energy(s[0])
    for ds in (1e-4, -1e-4, 1e-2, -1e-2):
        assert_less(e0, problem.energy(s[0] + ds), f"E*(s*) < E*(s* + {ds})")
    # sharpness: the polished root is far more precise than the bounded search tolerance
    fd = (problem.energy(s[0] + 1e-5) - problem.energy(s[0] - 1e-5)) / 2e-5
    assert_less(abs(fd), FINITE_DIFFERENCE, "finite-difference slope at s*")
    assert_less(abs(s[0] - 0.34297801824), STATIC_S * 1e4, "s* regression value")


def test_two_sliding_points_optimum():
    """Two rings: both partial derivatives vanish and E* is a local minimum in (s1, s2)."""
    targets = [(0.3, np.array([0.35, 0.0, -0.05])), (0.7, np.array([0.7, 0.0, -0.02]))]
    problem = _sliding_problem(targets)
    q, s = ref.static_equilibrium(
        np.zeros((10, 3)), 1.0, 10.0, 0.01, G, fixed=[(0.0, A), (1.0, B)], sliding=targets
    )
    print("two sliding optimum s* =", s)
    assert_close(problem.gradient(s), 0.0, REFERENCE_ROOT * 10, "grad E* at s*")
    e0 = problem.energy(s)
    for d in ([1e-3, 0], [0, 1e-3], [-1e-3, 1e-3], [1e-3, 1e-3], [-1e-3, 0]):
        assert_less(e0, problem.energy(s + np.array(d)), f"E*(s*) < E*(s* + {d})")
    for k, (_, target) in enumerate(targets):
        assert_close(ref.evaluate(q, s[k]), target, KKT, f"ring {k} passed")


def test_running_knot_statics_close_the_loop():
    """Running knot P(u) = P(anchor) around a post (a fixed point inside the loop): at the
    optimum dE*/du = 0, the loop is closed, and moving the free end outward shrinks the loop
    (smaller parameter extent u - anchor and shorter loop)."""
    pts = ref.loop_points()
    anchor, u0 = ref.self_intersection(pts, (0.25, 0.75))
    assert_close(ref.evaluate(pts, anchor), ref.evaluate(pts, u0), KKT, "initial crossing")
    s_post = 0.5 * (anchor + u0)
    post = ref.evaluate(pts, s_post)
    extents, lengths = [], []
    for dx in (0.0, 0.6):
        end = pts[-1] + np.array([dx, 0.0, 0.0])
        problem = ref.StaticProblem(
            ref.CurveModel(len(pts), 1.0, 1.0, 0.01, (0.0, 0.0, 0.0)),
            fixed=[(0.0, pts[0]), (s_post, post), (1.0, end)],
            running=[(u0, anchor)],
        )
        u = ref.minimise_free(problem, bounds=[(s_post + 0.01, 0.98)])
        q = problem.solve(u).q
        assert_close(problem.gradient(u), 0.0, REFERENCE_ROOT * 100, f"dE*/du at u* (dx={dx})")
        assert_close(ref.evaluate(q, u[0]), ref.evaluate(q, anchor), KKT, "loop closed")
        extents.append(u[0] - anchor)
        lengths.append(ref.arc_length(q, anchor, u[0]))
    print(f"anchor={anchor:.4f} u0={u0:.4f} extents={extents} loop lengths={lengths}")
    assert_less(extents[1], extents[0] - 5 * MOVED, "loop extent after pulling")
    assert_less(lengths[1], lengths[0] - 5 * MOVED, "loop length after pulling")


def test_spacing_measure():
    """spacing_cv is 0 for evenly spaced points, scale invariant, and grows with unevenness."""
    even = np.outer(np.arange(6.0), [1.0, 2.0, 0.5])
    assert_close(ref.spacing_cv(even), 0.0, ROUNDOFF, "cv of even points")
    uneven = np.outer([0.0, 1.0, 2.0, 4.0, 7.0], [1.0, 0.0, 0.0])
    d = np.array([1.0, 1.0, 2.0, 3.0])
    assert_close(ref.spacing_cv(uneven), d.std() / d.mean(), ROUNDOFF, "cv of uneven points")
    assert_close(ref.spacing_cv(10 * uneven), ref.spacing_cv(uneven), ROUNDOFF, "scale inv.")
    assert_close(ref.arc_length(ref.straight_points(8, A, 3 * B)), 3.0, ROUNDOFF * 10, "length")
