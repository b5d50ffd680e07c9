"""Independent NumPy/SciPy reference for slidespline's curve model (never imports slidespline).

Model (docs: /work/shared/DESIGN.md sections 1-2, Lenoir et al. 2004 eq. 3-13):

* clamped B-spline of degree p with n control points, knots = p+1 zeros, uniform interior
  knots, p+1 ones (or user knots rescaled to [0, 1]); P(s) = sum_i q_i b_i(s), s in [0, 1];
* mass M_ij = m int b_i b_j ds, stretch K1_ij = int b_i' b_j' ds, bend K2_ij = int b_i'' b_j'' ds,
  by Gauss-Legendre quadrature per knot span (exact: the integrands are polynomials per span);
* gravity force f_i = m g int b_i ds (a 3-vector per control point);
* energy E(q) = 1/2 stretch sum_axes q^T K1 q + 1/2 bend sum_axes q^T K2 q - sum_i f_i . q_i.

The static minimiser :func:`static_equilibrium` solves, for given curve parameters of the
constraints, the equality-constrained quadratic problem exactly through its KKT system, then
minimises the resulting energy over the free (sliding) parameters. At rest the damped dynamics
of the engine must reach the same state (DESIGN.md section 2: "at rest sigma'' = 0 gives
Ls^T lambda = 0: the equilibrium is the constrained minimum of the energy over q and sigma").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import optimize
from scipy.interpolate import BSpline

# ----------------------------------------------------------------------------------------------
# basis


def clamped_knots(n: int, degree: int) -> np.ndarray:
    """Clamped uniform knot vector on [0, 1]: p+1 zeros, n-p-1 uniform interior knots, p+1 ones."""
    if n < degree + 1:
        raise ValueError(f"need n >= degree + 1 control points, got n={n}, degree={degree}")
    interior = np.linspace(0.0, 1.0, n - degree + 1)[1:-1]
    return np.concatenate([np.zeros(degree + 1), interior, np.ones(degree + 1)])


class SplineBasis:
    """All n basis functions of a clamped B-spline (and their derivatives) as one object."""

    def __init__(self, n: int, degree: int = 3, knots=None):
        self.n = int(n)
        self.degree = int(degree)
        if knots is None:
            t = clamped_knots(self.n, self.degree)
        else:
            t = np.asarray(knots, dtype=float)
            if t.shape != (self.n + self.degree + 1,):
                raise ValueError("knots must have length n + degree + 1")
            t = (t - t[0]) / (t[-1] - t[0])  # rescale the domain to [0, 1]
        self.knots = t
        self._splines = [BSpline(t, np.eye(self.n), self.degree)]
        for d in range(1, self.degree + 1):
            self._splines.append(self._splines[0].derivative(d))
        self._gram_cache: dict[int, np.ndarray] = {}
        self._integral: np.ndarray | None = None

    def values(self, s, deriv: int = 0) -> np.ndarray:
        """Matrix B[k, i] = b_i^(deriv)(s_k); a scalar s gives a vector of length n."""
        s_arr = np.asarray(s, dtype=float)
        if np.any(s_arr < 0.0) or np.any(s_arr > 1.0):
            raise ValueError("s outside [0, 1]")
        if deriv > self.degree:
            return np.zeros(s_arr.shape + (self.n,))
        return np.asarray(self._splines[deriv](s_arr))

    def _quadrature(self, extra: int = 2):
        """Gauss-Legendre nodes and weights on every non-empty knot span."""
        x, w = np.polynomial.legendre.leggauss(self.degree + extra)
        spans = np.unique(self.knots)
        nodes, weights = [], []
        for a, b in zip(spans[:-1], spans[1:]):
            nodes.append(0.5 * (b - a) * x + 0.5 * (a + b))
            weights.append(0.5 * (b - a) * w)
        return np.concatenate(nodes), np.concatenate(weights)

    def gram(self, deriv: int) -> np.ndarray:
        """G_ij = int_0^1 b_i^(deriv) b_j^(deriv) ds (exact: degree+2 Gauss points per span)."""
        if deriv not in self._gram_cache:
            s, w = self._quadrature()
            b = self.values(s, deriv)
            self._gram_cache[deriv] = (b * w[:, None]).T @ b
        return self._gram_cache[deriv]

    def integral(self) -> np.ndarray:
        """I_i = int_0^1 b_i ds."""
        if self._integral is None:
            s, w = self._quadrature()
            self._integral = w @ self.values(s)
        return self._integral

    def greville(self) -> np.ndarray:
        """Greville abscissae: sum_i greville_i b_i(s) = s (linear precision)."""
        p = self.degree
        return np.array([self.knots[i + 1 : i + p + 1].mean() for i in range(self.n)])


def evaluate(points, s, degree: int = 3, deriv: int = 0, knots=None) -> np.ndarray:
    """P^(deriv)(s) for control points ``points`` (n, 3); shape (k, 3) or (3,) for scalar s."""
    q = np.asarray(points, dtype=float)
    return SplineBasis(len(q), degree, knots).values(s, deriv) @ q


# ----------------------------------------------------------------------------------------------
# curve model


@dataclass
class CurveModel:
    """Mass, stiffness and gravity of one clamped B-spline curve (same matrices for x, y, z)."""

    n: int
    mass: float
    stretch: float = 0.0
    bend: float = 0.0
    gravity: tuple = (0.0, 0.0, -9.81)
    degree: int = 3
    knots: object = None
    basis: SplineBasis = field(init=False)

    def __post_init__(self):
        self.basis = SplineBasis(self.n, self.degree, self.knots)
        self.M = self.mass * self.basis.gram(0)
        self.K1 = self.basis.gram(1)
        self.K2 = self.basis.gram(2)
        self.K = self.stretch * self.K1 + self.bend * self.K2
        self.f = self.mass * np.outer(self.basis.integral(), np.asarray(self.gravity, float))

    # energies (all take (n, 3) arrays)
    def elastic_energy(self, q) -> float:
        q = np.asarray(q, float)
        return 0.5 * float(np.einsum("ia,ij,ja->", q, self.K, q))

    def gravity_energy(self, q) -> float:
        return -float(np.sum(self.f * np.asarray(q, float)))

    def kinetic_energy(self, qdot) -> float:
        v = np.asarray(qdot, float)
        return 0.5 * float(np.einsum("ia,ij,ja->", v, self.M, v))

    def energy(self, q) -> float:
        """Potential energy E(q) = elastic + gravity (the function the statics minimise)."""
        return self.elastic_energy(q) + self.gravity_energy(q)

    def acceleration(self, q, qdot=None, damping: float = 0.0) -> np.ndarray:
        """Unconstrained acceleration M^-1 (f - K q) - damping * qdot."""
        a = np.linalg.solve(self.M, self.f - self.K @ np.asarray(q, float))
        if qdot is not None and damping:
            a = a - damping * np.asarray(qdot, float)
        return a


def free_fall_discrete(q0, v0, gravity, h: float, nsteps: int):
    """Symplectic Euler free fall (v += h g; q += h v) in closed form.

    After N steps, t = N h:  v = v0 + g t,  q = q0 + v0 t + 1/2 g t^2 + 1/2 g h t.
    """
    q0, v0, g = (np.asarray(x, float) for x in (q0, v0, gravity))
    t = nsteps * h
    return q0 + v0 * t + 0.5 * g * t * t + 0.5 * g * h * t, v0 + g * t


def symplectic_euler(model: CurveModel, q0, v0, h: float, nsteps: int, record_every: int = 1):
    """Unconstrained, undamped symplectic Euler run; returns (q, v, energies[::record_every]).

    Energies are total energies (kinetic + elastic + gravity) recorded every ``record_every``
    steps, starting with the initial state.
    """
    q = np.array(q0, float)
    v = np.array(v0, float)
    minv_k = np.linalg.solve(model.M, model.K)
    minv_f = np.linalg.solve(model.M, model.f)
    energies = [model.kinetic_energy(v) + model.energy(q)]
    for k in range(1, nsteps + 1):
        v += h * (minv_f - minv_k @ q)
        q += h * v
        if k % record_every == 0:
            energies.append(model.kinetic_energy(v) + model.energy(q))
    return q, v, np.array(energies)


# ----------------------------------------------------------------------------------------------
# statics


@dataclass
class KKTSolution:
    q: np.ndarray  # (n, 3) control points
    multipliers: np.ndarray  # (c, 3): K q + C^T nu = f
    rows: np.ndarray  # (c, n) constraint matrix C
    rhs: np.ndarray  # (c, 3)
    energy: float
    kkt_residual: float


def solve_constrained(model: CurveModel, rows, rhs) -> KKTSolution:
    """min E(q) s.t. C q = rhs (per axis), exactly: [[K, C^T], [C, 0]] [q; nu] = [f; rhs]."""
    C = np.atleast_2d(np.asarray(rows, float))
    t = np.atleast_2d(np.asarray(rhs, float))
    n, c = model.n, C.shape[0]
    kkt = np.zeros((n + c, n + c))
    kkt[:n, :n] = model.K
    kkt[:n, n:] = C.T
    kkt[n:, :n] = C
    b = np.vstack([model.f, t])
    x = np.linalg.solve(kkt, b)
    res = float(np.abs(kkt @ x - b).max() / max(1.0, np.abs(b).max()))
    q = x[:n]
    return KKTSolution(q, x[n:], C, t, model.energy(q), res)


@dataclass
class StaticProblem:
    """Constraints of a static problem.

    fixed:   [(s, target)]         P(s) = target, s fixed
    sliding: [(s_guess, target)]   P(s) = target, s free (sliding point, paper eq. 7)
    running: [(s_guess, anchor)]   P(s) = P(anchor), s free (running knot, paper section 6)
    fixed_control: [(index, target)]  q_index = target
    """

    model: CurveModel
    fixed: list = field(default_factory=list)
    sliding: list = field(default_factory=list)
    running: list = field(default_factory=list)
    fixed_control: list = field(default_factory=list)

    @property
    def n_free(self) -> int:
        return len(self.sliding) + len(self.running)

    def solve(self, free_s) -> KKTSolution:
        """Exact constrained minimiser for given values of the free parameters."""
        basis = self.model.basis
        free_s = np.atleast_1d(np.asarray(free_s, float))
        rows, rhs = [], []
        for s, target in self.fixed:
            rows.append(basis.values(float(s)))
            rhs.append(np.asarray(target, float))
        for idx, target in self.fixed_control:
            e = np.zeros(self.model.n)
            e[idx] = 1.0
            rows.append(e)
            rhs.append(np.asarray(target, float))
        k = 0
        for _, target in self.sliding:
            rows.append(basis.values(float(free_s[k])))
            rhs.append(np.asarray(target, float))
            k += 1
        for _, anchor in self.running:
            rows.append(basis.values(float(free_s[k])) - basis.values(float(anchor)))
            rhs.append(np.zeros(3))
            k += 1
        return solve_constrained(self.model, np.array(rows), np.array(rhs))

    def energy(self, free_s) -> float:
        """E*(sigma) = min over q of E(q) under the constraints (inf where ill-posed)."""
        try:
            sol = self.solve(free_s)
        except (np.linalg.LinAlgError, ValueError):
            return np.inf
        return sol.energy if sol.kkt_residual < 1e-6 else np.inf

    def gradient(self, free_s) -> np.ndarray:
        """dE*/dsigma_k = nu_k . P'(sigma_k) (envelope theorem; checked by finite differences).

        With the Lagrangian E(q) + nu^T (C(sigma) q - rhs), the derivative of the optimal value
        with respect to a parameter of row k is nu_k . (dC_k/dsigma q) = nu_k . P'(sigma_k).
        It vanishes iff the constraint force is normal to the curve: Ls^T lambda = 0 (eq. 11).
        """
        free_s = np.atleast_1d(np.asarray(free_s, float))
        sol = self.solve(free_s)
        first = len(self.fixed) + len(self.fixed_control)
        grad = np.empty(len(free_s))
        for k, s in enumerate(free_s):
            tangent = self.model.basis.values(float(s), 1) @ sol.q
            grad[k] = float(sol.multipliers[first + k] @ tangent)
        return grad

    def guesses(self) -> np.ndarray:
        return np.array([s for s, _ in self.sliding] + [s for s, _ in self.running], float)


def _minimise_one(problem: StaticProblem, guess: float, bounds) -> float:
    lo, hi = bounds
    grid = np.linspace(lo, hi, 201)
    vals = np.array([problem.energy(s) for s in grid])
    # local minima of the sampled energy; take the one closest to the guess (the basin the
    # dynamics starting at the guess falls into, for well-posed test scenes)
    interior = [
        j
        for j in range(1, len(grid) - 1)
        if vals[j] <= vals[j - 1] and vals[j] <= vals[j + 1] and np.isfinite(vals[j])
    ]
    if not interior:
        raise RuntimeError(f"no interior minimum of E*(s) in {bounds}")
    j = min(interior, key=lambda j: abs(grid[j] - guess))
    a, b = grid[j - 1], grid[j + 1]
    res = optimize.minimize_scalar(
        problem.energy, bounds=(a, b), method="bounded", options={"xatol": 1e-12}
    )
    s = float(res.x)
    # polish: the root of the analytic derivative is determined to machine precision, while the
    # minimiser of E alone only to sqrt(machine epsilon)
    ga, gb = problem.gradient(a)[0], problem.gradient(b)[0]
    if ga < 0.0 < gb:
        s = optimize.brentq(lambda x: problem.gradient(x)[0], a, b, xtol=1e-15, rtol=1e-15)
    return s


def minimise_free(problem: StaticProblem, bounds=None) -> np.ndarray:
    """Free parameters minimising E*(sigma), starting from the constraints' guesses."""
    guesses = problem.guesses()
    if len(guesses) == 0:
        return guesses
    if bounds is None:
        bounds = [(max(1e-6, g - 0.3), min(1.0 - 1e-6, g + 0.3)) for g in guesses]
    if len(guesses) == 1:
        return np.array([_minimise_one(problem, float(guesses[0]), bounds[0])])
    res = optimize.minimize(
        problem.energy,
        guesses,
        jac=problem.gradient,
        method="L-BFGS-B",
        bounds=bounds,
        options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 1000},
    )
    root = optimize.root(problem.gradient, res.x, method="hybr", options={"xtol": 1e-14})
    return np.asarray(root.x if root.success else res.x, float)


def static_equilibrium(
    points,
    mass: float,
    stretch: float,
    bend: float,
    gravity=(0.0, 0.0, -9.81),
    fixed=(),
    sliding=(),
    running=(),
    fixed_control=(),
    degree: int = 3,
    knots=None,
    bounds=None,
):
    """Static equilibrium of a clamped B-spline curve; returns ``(q, s_values)``.

    ``points`` gives n (its values are not used: the problem is a convex quadratic in q).
    ``fixed=[(s, target)]``, ``sliding=[(s_guess, target)]``, ``running=[(s_guess, anchor)]``,
    ``fixed_control=[(index, target)]``. ``s_values`` are the optimal free parameters, sliding
    points first, then running knots.
    """
    model = CurveModel(len(np.asarray(points)), mass, stretch, bend, tuple(gravity), degree, knots)
    problem = StaticProblem(model, list(fixed), list(sliding), list(running), list(fixed_control))
    s_values = minimise_free(problem, bounds)
    return problem.solve(s_values).q, s_values


# ----------------------------------------------------------------------------------------------
# geometry helpers


def spacing_cv(points, trim: int = 0) -> float:
    """Coefficient of variation (std / mean) of consecutive control-point distances.

    0 for evenly spaced control points; used for paper fig. 2 (a sliding point lets the curve
    "distribute its energy" so the control points are more evenly distributed). ``trim`` drops
    that many distances at each end: a clamped cubic is unevenly spaced near its ends even
    when straight and uniformly parametrised (Greville abscissae 0, h/3, h, 2h, ...), so
    ``trim=degree - 1`` measures the spacing that the constraints create.
    """
    q = np.asarray(points, float)
    d = np.linalg.norm(np.diff(q, axis=0), axis=1)
    if trim:
        d = d[trim:-trim]
    return float(d.std() / d.mean())


def arc_length(points, s0: float = 0.0, s1: float = 1.0, degree: int = 3, samples: int = 2000):
    """Arc length of the curve between parameters s0 and s1 (composite Gauss-Legendre)."""
    q = np.asarray(points, float)
    basis = SplineBasis(len(q), degree)
    lo, hi = min(s0, s1), max(s0, s1)
    x, w = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(lo, hi, samples // 8 + 1)
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        s = 0.5 * (b - a) * x + 0.5 * (a + b)
        speed = np.linalg.norm(basis.values(s, 1) @ q, axis=1)
        total += float(0.5 * (b - a) * w @ speed)
    return total


def self_intersection(points, guess, degree: int = 3, plane=(0, 2)):
    """(s, u) with s < u and P(s) = P(u) for a planar curve (coordinates ``plane``)."""
    q = np.asarray(points, float)
    basis = SplineBasis(len(q), degree)
    ax = list(plane)

    def f(x):
        s, u = np.clip(x, 0.0, 1.0)
        return (basis.values(s) @ q - basis.values(u) @ q)[ax]

    sol = optimize.fsolve(f, np.asarray(guess, float), xtol=1e-14, full_output=True)
    s, u = sorted(sol[0])
    return float(s), float(u)


def straight_points(n: int, start=(0.0, 0.0, 0.0), end=(1.0, 0.0, 0.0), degree: int = 3):
    """Control points of the straight segment P(s) = start + s (end - start), s in [0, 1].

    They sit at the Greville abscissae (linear precision), so the parametrisation is uniform:
    P(0.3) is 30 % of the way from start to end.
    """
    a, b = np.asarray(start, float), np.asarray(end, float)
    x = SplineBasis(n, degree).greville()
    return a + x[:, None] * (b - a)


# ----------------------------------------------------------------------------------------------
# surfaces (DESIGN.md section 3, paper section 7)
#
# Tensor-product clamped B-spline surface P(u, v) = sum_ij q_ij b_i(u) b_j(v), control grid
# (nu, nv, 3) indexed [i, j] and flattened row-major (index i * nv + j), so that every
# tensor-product matrix is np.kron(A_u, A_v):
#
# * mass M = m (G0_u kron G0_v), G0 = int b b (Gauss-Legendre per span, SplineBasis.gram);
# * membrane 1/2 stretch int int |P_u|^2 + |P_v|^2:  K_m = G1_u kron G0_v + G0_u kron G1_v;
# * thin plate 1/2 bend int int |P_uu|^2 + 2 |P_uv|^2 + |P_vv|^2:
#   K_p = G2_u kron G0_v + 2 G1_u kron G1_v + G0_u kron G2_v;
# * gravity f_ij = m g int b_i du int b_j dv.


@dataclass
class SurfaceModel:
    """Dense (nu nv x nu nv) mass, stiffness and gravity of a clamped B-spline surface."""

    nu: int
    nv: int
    mass: float
    stretch: float = 0.0
    bend: float = 0.0
    gravity: tuple = (0.0, 0.0, -9.81)
    degree: tuple = (3, 3)

    def __post_init__(self):
        self.bu = SplineBasis(self.nu, self.degree[0])
        self.bv = SplineBasis(self.nv, self.degree[1])
        gu = [self.bu.gram(d) for d in range(3)]
        gv = [self.bv.gram(d) for d in range(3)]
        self.M = self.mass * np.kron(gu[0], gv[0])
        k_membrane = np.kron(gu[1], gv[0]) + np.kron(gu[0], gv[1])
        k_plate = np.kron(gu[2], gv[0]) + 2.0 * np.kron(gu[1], gv[1]) + np.kron(gu[0], gv[2])
        self.K = self.stretch * k_membrane + self.bend * k_plate
        integral = np.kron(self.bu.integral(), self.bv.integral())
        self.f = self.mass * np.outer(integral, np.asarray(self.gravity, float))

    @property
    def n(self) -> int:
        return self.nu * self.nv

    def row(self, uv, du: int = 0, dv: int = 0) -> np.ndarray:
        """Weights w_ij = b_i^(du)(u) b_j^(dv)(v), flattened: P^(du,dv)(u, v) = w @ q."""
        u, v = float(uv[0]), float(uv[1])
        return np.kron(self.bu.values(u, du), self.bv.values(v, dv))

    def evaluate(self, q, uv, du: int = 0, dv: int = 0) -> np.ndarray:
        return self.row(uv, du, dv) @ np.asarray(q, float).reshape(self.n, 3)

    def energy(self, q) -> float:
        """Potential energy: elastic (membrane + plate) + gravity; q is (nu, nv, 3) or (n, 3)."""
        q = np.asarray(q, float).reshape(self.n, 3)
        return 0.5 * float(np.einsum("ia,ij,ja->", q, self.K, q)) - float(np.sum(self.f * q))


def surface_symplectic_euler(
    model: SurfaceModel, q0, v0, h: float, nsteps: int, damping: float = 0.0
):
    """Unconstrained dense symplectic Euler: v += h (M^-1 (f - K q) - damping v); q += h v
    (damping force -damping M qdot, explicit, as the engine's semi-implicit Euler)."""
    shape = np.shape(q0)
    q = np.array(q0, float).reshape(model.n, 3)
    v = np.array(v0, float).reshape(model.n, 3)
    minv_k = np.linalg.solve(model.M, model.K)
    minv_f = np.linalg.solve(model.M, model.f)
    for _ in range(nsteps):
        v += h * (minv_f - minv_k @ q - damping * v)
        q += h * v
    return q.reshape(shape), v.reshape(shape)


@dataclass
class SurfaceStatic:
    """Static problem on one surface: fixed=[(uv, target)], sliding=[(uv_guess, target)]."""

    model: SurfaceModel
    fixed: list = field(default_factory=list)
    sliding: list = field(default_factory=list)

    def solve(self, free_uv) -> KKTSolution:
        """Exact constrained minimiser for given (u, v) of the sliding points (KKT solve)."""
        free_uv = np.asarray(free_uv, float).reshape(-1, 2)
        rows = [self.model.row(uv) for uv, _ in self.fixed]
        rows += [self.model.row(uv) for uv in free_uv]
        rhs = [np.asarray(t, float) for _, t in self.fixed]
        rhs += [np.asarray(t, float) for _, t in self.sliding]
        C, t = np.array(rows), np.array(rhs)
        n, c = self.model.n, len(rows)
        kkt = np.zeros((n + c, n + c))
        kkt[:n, :n] = self.model.K
        kkt[:n, n:] = C.T
        kkt[n:, :n] = C
        b = np.vstack([self.model.f, t])
        x = np.linalg.solve(kkt, b)
        res = float(np.abs(kkt @ x - b).max() / max(1.0, np.abs(b).max()))
        q = x[:n]
        return KKTSolution(q, x[n:], C, t, self.model.energy(q), res)

    def energy(self, free_uv) -> float:
        if np.any(np.asarray(free_uv) < 0.0) or np.any(np.asarray(free_uv) > 1.0):
            return np.inf
        return self.solve(free_uv).energy

    def gradient(self, free_uv) -> np.ndarray:
        """dE*/du_k = nu_k . P_u, dE*/dv_k = nu_k . P_v (envelope theorem, as for curves)."""
        free_uv = np.asarray(free_uv, float).reshape(-1, 2)
        sol = self.solve(free_uv)
        q = sol.q
        first = len(self.fixed)
        grad = np.empty_like(free_uv)
        for k, uv in enumerate(free_uv):
            lam = sol.multipliers[first + k]
            grad[k, 0] = lam @ self.model.evaluate(q, uv, 1, 0)
            grad[k, 1] = lam @ self.model.evaluate(q, uv, 0, 1)
        return grad.ravel()


def surface_static_equilibrium(problem: SurfaceStatic):
    """(q (nu, nv, 3), free uv (k, 2), |grad E*| at the optimum): L-BFGS-B on E*(u, v) with
    the analytic gradient, then Newton-type root polishing of the gradient (hybr)."""
    guesses = np.array([uv for uv, _ in problem.sliding], float).ravel()
    res = optimize.minimize(
        problem.energy,
        guesses,
        jac=problem.gradient,
        method="L-BFGS-B",
        bounds=[(1e-6, 1.0 - 1e-6)] * len(guesses),
        options={"ftol": 1e-15, "gtol": 1e-13, "maxiter": 2000},
    )
    root = optimize.root(problem.gradient, res.x, method="hybr", options={"xtol": 1e-15})
    x = root.x if root.success else res.x
    grad = float(np.abs(problem.gradient(x)).max())
    q = problem.solve(x).q.reshape(problem.model.nu, problem.model.nv, 3)
    return q, x.reshape(-1, 2), grad
