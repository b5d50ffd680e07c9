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


class _PiecewiseBasis:
    """Quadrature, Gram matrices and integrals shared by every basis kind.

    A subclass defines ``n``, ``degree``, ``breaks`` (the polynomial spans' boundaries on
    [0, 1]) and ``values(s, deriv)``.
    """

    def _quadrature(self, extra: int = 2):
        """Gauss-Legendre nodes and weights on every non-empty span."""
        x, w = np.polynomial.legendre.leggauss(self.degree + extra)
        spans = self.breaks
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


class SplineBasis(_PiecewiseBasis):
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
        self.breaks = np.unique(t)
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

    def greville(self) -> np.ndarray:
        """Greville abscissae: sum_i greville_i b_i(s) = s (linear precision)."""
        p = self.degree
        return np.array([self.knots[i + 1 : i + p + 1].mean() for i in range(self.n)])


# Uniform cubic kinds on n >= 4 control points: n - 3 segments of equal length in s; segment j
# (s in [j, j+1] / (n - 3), local t = (n - 3) s - j in [0, 1]) blends q_j .. q_{j+3} with the
# textbook basis matrices below (row m = coefficients of t^m of the four blending functions).
#: Unclamped uniform cubic B-spline: (1-t)^3/6, (3t^3 - 6t^2 + 4)/6, (-3t^3 + 3t^2 + 3t + 1)/6,
#: t^3/6 (Piegl & Tiller; Foley et al. eq. 11.34).
UNIFORM_BSPLINE_MATRIX = (
    np.array(
        [[1.0, 4.0, 1.0, 0.0], [-3.0, 0.0, 3.0, 0.0], [3.0, -6.0, 3.0, 0.0], [-1.0, 3.0, -3.0, 1.0]]
    )
    / 6.0
)
#: Uniform Catmull-Rom (tension 1/2): P(t) = 1/2 [(-t^3 + 2t^2 - t) q_j + (3t^3 - 5t^2 + 2) q_j+1
#: + (-3t^3 + 4t^2 + t) q_j+2 + (t^3 - t^2) q_j+3]; it interpolates q_1 .. q_{n-2}.
CATMULL_ROM_MATRIX = (
    np.array(
        [
            [0.0, 2.0, 0.0, 0.0],
            [-1.0, 0.0, 1.0, 0.0],
            [2.0, -5.0, 4.0, -1.0],
            [-1.0, 3.0, -3.0, 1.0],
        ]
    )
    / 2.0
)


class UniformCubicBasis(_PiecewiseBasis):
    """The n basis functions of a uniform cubic kind ("uniform_bspline" or "catmull_rom")."""

    def __init__(self, n: int, kind: str):
        if n < 4:
            raise ValueError(f"need n >= 4 control points, got {n}")
        self.n, self.degree, self.kind = int(n), 3, kind
        matrices = {"uniform_bspline": UNIFORM_BSPLINE_MATRIX, "catmull_rom": CATMULL_ROM_MATRIX}
        self.matrix = matrices[kind]
        self.segments = self.n - 3
        self.breaks = np.linspace(0.0, 1.0, self.segments + 1)
        self.knots = None
        self._gram_cache: dict[int, np.ndarray] = {}
        self._integral: np.ndarray | None = None

    def values(self, s, deriv: int = 0) -> np.ndarray:
        s_arr = np.asarray(s, dtype=float)
        if np.any(s_arr < 0.0) or np.any(s_arr > 1.0):
            raise ValueError("s outside [0, 1]")
        flat = np.atleast_1d(s_arr).ravel()
        seg = np.minimum((flat * self.segments).astype(int), self.segments - 1)
        t = flat * self.segments - seg
        # d^k/ds^k of t^m = m!/(m-k)! t^(m-k) (n-3)^k
        powers = np.zeros((len(flat), 4))
        for m in range(deriv, 4):
            coef = np.prod(np.arange(m - deriv + 1, m + 1)) if deriv else 1.0
            powers[:, m] = coef * t ** (m - deriv)
        local = powers @ self.matrix * float(self.segments) ** deriv
        out = np.zeros((len(flat), self.n))
        for j in range(4):
            out[np.arange(len(flat)), seg + j] = local[:, j]
        return out.reshape(s_arr.shape + (self.n,))

    def greville(self) -> np.ndarray:
        """Abscissae x_i with sum_i x_i b_i(s) = s (both kinds reproduce linear functions):
        x_i = (i - 1) / (n - 3) for the B-spline (centred weights 1/6, 4/6, 1/6) and for
        Catmull-Rom (it interpolates x_i at s = (i - 1) / (n - 3))."""
        return (np.arange(self.n) - 1.0) / self.segments


def make_basis(n: int, kind: str = "bspline", degree: int = 3, knots=None):
    """Basis of one of the engine's curve kinds, built from its textbook definition."""
    if kind == "bspline":
        return SplineBasis(n, degree, knots)
    if degree != 3 or knots is not None:
        raise ValueError(f"{kind} is cubic and uniform")
    return UniformCubicBasis(n, kind)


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
    kind: str = "bspline"
    basis: SplineBasis = field(init=False)

    def __post_init__(self):
        self.basis = make_basis(self.n, self.kind, self.degree, self.knots)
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
    kinds: tuple = ("bspline", "bspline")
    knots: tuple = (None, None)

    def __post_init__(self):
        self.bu = make_basis(self.nu, self.kinds[0], self.degree[0], self.knots[0])
        self.bv = make_basis(self.nv, self.kinds[1], self.degree[1], self.knots[1])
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


# ----------------------------------------------------------------------------------------------
# statics of every constraint kind (several bodies, constraints coupling the axes)
#
# The unknowns are all control points of all bodies, stacked body after body and flattened
# row-major, x[offset_b + 3 i + a] = q^b_i[a], so a body's stiffness is np.kron(K_b, I_3). Every
# constraint of slidespline is linear in x for given free parameters sigma:  C(sigma) x = r.
# (paper eq. 7 and section 6: sliding point, running knot, double sliding, tangent and curvature
# sliding; DESIGN.md: fixed points on some axes, fixed control points, links between bodies.)
# For given sigma the minimiser of E(x) = 1/2 x^T K x - f^T x under C x = r is the KKT solve;
# E*(sigma) is then minimised over sigma with dE*/dsigma_k = nu . (dC/dsigma_k x - dr/dsigma_k)
# (envelope theorem, with K x - f + C^T nu = 0), which vanishes iff the constraint force does
# no work along sigma (Ls^T lambda = 0 at rest, DESIGN.md section 2).

_AXES = {"x": 0, "y": 1, "z": 2}


class StaticBody:
    """One body of a :class:`StaticSystem`: a CurveModel or a SurfaceModel, at ``offset``."""

    def __init__(self, model, offset: int):
        self.model = model
        self.offset = offset
        self.surface = isinstance(model, SurfaceModel)

    def weights(self, at, d=(0, 0)) -> np.ndarray:
        """w with P^(d)(at) = sum_i w_i q_i (d = derivative order(s))."""
        if self.surface:
            return self.model.row(at, d[0], d[1])
        return self.model.basis.values(float(at[0]), d[0])

    def dims(self) -> int:
        return 1 if not self.surface else 2


class StaticSystem:
    """Quadratic energy of several bodies (+ probes) under linear constraints C(sigma) x = r.

    Constraint rows are built by the ``add_*`` methods; free parameters are numbered in the order
    they are created (``add_free`` returns the index), their guesses in ``self.guess``.
    """

    def __init__(self, models):
        self.bodies = []
        off = 0
        for m in models:
            self.bodies.append(StaticBody(m, off))
            off += 3 * m.n
        self.size = off
        self.K = np.zeros((off, off))
        self.f = np.zeros(off)
        for b in self.bodies:
            sl = slice(b.offset, b.offset + 3 * b.model.n)
            self.K[sl, sl] = np.kron(b.model.K, np.eye(3))
            self.f[sl] = b.model.f.ravel()
        self.constant = 0.0
        self.guess: list[float] = []
        self.bounds: list[tuple] = []
        self._cons: list = []  # functions sigma -> (rows (r, N), rhs (r,), d rows, d rhs)

    # -- building blocks ------------------------------------------------------------------
    def add_free(self, guess: float, bounds=(0.0, 1.0)) -> int:
        self.guess.append(float(guess))
        self.bounds.append(bounds)
        return len(self.guess) - 1

    def _point_rows(self, body: int, w: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Rows d . P = d . sum_i w_i q_i for every direction d in ``dirs`` (k, 3)."""
        b = self.bodies[body]
        rows = np.zeros((len(dirs), self.size))
        block = np.einsum("i,ka->kia", w, dirs).reshape(len(dirs), -1)
        rows[:, b.offset : b.offset + 3 * b.model.n] = block
        return rows

    def _param(self, sigma, p):
        """A parameter: a number, or ("free", k) for sigma_k."""
        return sigma[p[1]] if isinstance(p, tuple) else p

    def add_point(self, terms, target=None, dirs=None):
        """Rows dirs . (sum_k sign_k P^(d_k)_{body_k}(at_k) - target) = 0.

        ``terms``: [(body, at, deriv, sign)], ``at`` a list of parameters (one on a curve, two
        on a surface), each a number or ("free", index); ``deriv`` the derivative order(s).
        """
        dirs = np.eye(3) if dirs is None else np.atleast_2d(np.asarray(dirs, float))
        target = np.zeros(3) if target is None else np.asarray(target, float)

        def build(sigma):
            rows = np.zeros((len(dirs), self.size))
            drows = np.zeros((len(self.guess), len(dirs), self.size))
            for body, at, deriv, sign in terms:
                b = self.bodies[body]
                d = (deriv, 0) if not b.surface else tuple(deriv)
                vals = [self._param(sigma, p) for p in at]
                rows += sign * self._point_rows(body, b.weights(vals, d), dirs)
                for slot, p in enumerate(at):
                    if isinstance(p, tuple):
                        dd = list(d)
                        dd[slot] += 1
                        drows[p[1]] += sign * self._point_rows(body, b.weights(vals, dd), dirs)
            return rows, dirs @ target, drows, np.zeros((len(self.guess), len(dirs)))

        self._cons.append(build)

    def add_fixed_control(self, body: int, index: int, target, axes: str = "xyz"):
        b = self.bodies[body]
        dirs = np.eye(3)[[_AXES[a] for a in axes]]
        w = np.zeros(b.model.n)
        w[index] = 1.0
        rows = self._point_rows(body, w, dirs)
        rhs = dirs @ np.asarray(target, float)

        def build(sigma):
            nf = len(self.guess)
            return rows, rhs, np.zeros((nf,) + rows.shape), np.zeros((nf, len(rhs)))

        self._cons.append(build)

    def add_probe(self, body: int, at, target, stiffness: float):
        """Probe energy 1/2 k |P(at) - target|^2 = 1/2 k (w.x)^2 - k target.(w.x) + const."""
        b = self.bodies[body]
        w = b.weights(list(at), (0, 0))
        rows = self._point_rows(body, w, np.eye(3))
        t = np.asarray(target, float)
        self.K += stiffness * rows.T @ rows
        self.f += stiffness * rows.T @ t
        self.constant += 0.5 * stiffness * float(t @ t)

    # -- solution -------------------------------------------------------------------------
    def assemble(self, sigma):
        parts = [c(np.asarray(sigma, float)) for c in self._cons]
        C = np.vstack([p[0] for p in parts])
        r = np.concatenate([p[1] for p in parts])
        dC = np.concatenate([p[2] for p in parts], axis=1)
        dr = np.concatenate([p[3] for p in parts], axis=1)
        return C, r, dC, dr

    def solve(self, sigma):
        """(x, nu, relative KKT residual) of min E s.t. C(sigma) x = r."""
        C, r, _, _ = self.assemble(sigma)
        n, c = self.size, len(r)
        kkt = np.zeros((n + c, n + c))
        kkt[:n, :n] = self.K
        kkt[:n, n:] = C.T
        kkt[n:, :n] = C
        b = np.concatenate([self.f, r])
        sol = np.linalg.lstsq(kkt, b, rcond=None)[0] if c > n else np.linalg.solve(kkt, b)
        res = float(np.abs(kkt @ sol - b).max() / max(1.0, np.abs(b).max()))
        return sol[:n], sol[n:], res

    def energy_of(self, x) -> float:
        return 0.5 * float(x @ self.K @ x) - float(self.f @ x) + self.constant

    def energy(self, sigma) -> float:
        sigma = np.asarray(sigma, float)
        if np.any(sigma < 0.0) or np.any(sigma > 1.0):
            return np.inf
        try:
            x, _, res = self.solve(sigma)
        except np.linalg.LinAlgError:
            return np.inf
        return self.energy_of(x) if res < 1e-8 else np.inf

    def gradient(self, sigma) -> np.ndarray:
        """dE*/dsigma_k = nu . (dC_k x - dr_k)."""
        sigma = np.asarray(sigma, float)
        x, nu, _ = self.solve(sigma)
        _, _, dC, dr = self.assemble(sigma)
        return np.array([nu @ (dC[k] @ x - dr[k]) for k in range(len(sigma))])

    def minimise(self, guess=None, bounds=None, reach: float = 0.25):
        """(sigma*, x*, |grad E*(sigma*)|): L-BFGS-B from the guesses within +-``reach`` of
        them (and within each parameter's bounds: away from coincident constraints, where the
        KKT matrix is singular and E* undefined), then Newton's method on the analytic
        gradient (Hessian by central differences of it), accepted while |grad| decreases, to
        machine precision."""
        g0 = np.asarray(self.guess if guess is None else guess, float)
        if len(g0) == 0:
            x, _, _ = self.solve(g0)
            return g0, x, 0.0
        bnds = bounds or [
            (max(lo, g - reach, 1e-9), min(hi, g + reach, 1.0 - 1e-9))
            for g, (lo, hi) in zip(g0, self.bounds)
        ]
        res = optimize.minimize(
            self.energy,
            g0,
            jac=self.gradient,
            method="L-BFGS-B",
            bounds=bnds,
            options={"ftol": 1e-13, "gtol": 1e-9, "maxiter": 3000},
        )
        sigma = np.asarray(res.x, float)
        grad = self.gradient(sigma)
        best = float(np.abs(grad).max())
        for _ in range(30):
            if best < 1e-15:
                break
            try:
                cand = sigma - np.linalg.solve(self.hessian(sigma), grad)
            except np.linalg.LinAlgError:
                break
            if not all(lo <= c <= hi for c, (lo, hi) in zip(cand, bnds)):
                break
            g_cand = self.gradient(cand)
            if float(np.abs(g_cand).max()) >= best:
                break
            sigma, grad, best = cand, g_cand, float(np.abs(g_cand).max())
        x, _, _ = self.solve(sigma)
        return sigma, x, best

    def hessian(self, sigma, step: float = 1e-6) -> np.ndarray:
        """d^2 E*/dsigma^2 by central differences of the analytic gradient (to check that a
        root of the gradient is a minimum)."""
        sigma = np.asarray(sigma, float)
        h = np.zeros((len(sigma), len(sigma)))
        for k in range(len(sigma)):
            e = np.zeros(len(sigma))
            e[k] = step
            h[:, k] = (self.gradient(sigma + e) - self.gradient(sigma - e)) / (2 * step)
        return 0.5 * (h + h.T)

    def points(self, x, body: int) -> np.ndarray:
        """Control points of ``body`` in x, (n, 3) (or (nu, nv, 3) for a surface)."""
        b = self.bodies[body]
        q = x[b.offset : b.offset + 3 * b.model.n].reshape(b.model.n, 3)
        return q.reshape(b.model.nu, b.model.nv, 3) if b.surface else q


def perpendicular_pair(t) -> np.ndarray:
    """Two unit vectors spanning the plane perpendicular to t (any such pair gives the same
    constraint n_k . P'(s) = 0 as the engine's direction-only tangent)."""
    t = np.asarray(t, float) / np.linalg.norm(t)
    a = np.eye(3)[int(np.argmin(np.abs(t)))]
    n1 = np.cross(t, a)
    n1 /= np.linalg.norm(n1)
    return np.array([n1, np.cross(t, n1)])


# ----------------------------------------------------------------------------------------------
# discrete forces (paper section 3.2 springs; DESIGN.md cloth springs; probes)


def span_samples(basis, samples: int) -> np.ndarray:
    """``samples`` equally spaced parameters per polynomial span (left ends included), then 1."""
    br = basis.breaks
    s = [a + (b - a) * k / samples for a, b in zip(br[:-1], br[1:]) for k in range(samples)]
    return np.array(s + [1.0])


def spring_energy(points, rest_points, pairs, stiffness) -> float:
    """sum over springs (a, b) of 1/2 k (|p_b - p_a| - l0)^2, rest lengths l0 from rest_points."""
    p, p0 = np.asarray(points, float), np.asarray(rest_points, float)
    a, b = np.asarray(pairs, int).T
    length = np.linalg.norm(p[b] - p[a], axis=1)
    rest = np.linalg.norm(p0[b] - p0[a], axis=1)
    return float(0.5 * np.sum(np.asarray(stiffness) * (length - rest) ** 2))


class CurveSprings:
    """The paper's discrete springs on a curve: samples P(s_k), stretch springs (k, k+1) and
    bending springs (k, k+2), rest lengths from the initial shape ``q0``."""

    def __init__(self, basis, q0, stretch: float, bend: float, samples: int):
        self.W = basis.values(span_samples(basis, samples))  # (K, n)
        k = len(self.W)
        self.pairs = [(a, a + 1) for a in range(k - 1)] + [(a, a + 2) for a in range(k - 2)]
        self.k = np.array([stretch] * (k - 1) + [bend] * (k - 2))
        self.rest = self.W @ np.asarray(q0, float)

    def energy(self, q) -> float:
        return spring_energy(self.W @ np.asarray(q, float), self.rest, self.pairs, self.k)


class ClothSprings:
    """Cloth springs on a surface: a grid of samples (``samples`` per span in u and in v, plus
    the far edge), structural springs to the u and v neighbours, shear springs on both diagonals
    of every grid cell, bending springs to the second neighbours in u and in v."""

    def __init__(self, model: SurfaceModel, q0, stretch, shear, bend, samples: int):
        su, sv = span_samples(model.bu, samples), span_samples(model.bv, samples)
        self.W = np.kron(model.bu.values(su), model.bv.values(sv))  # sample (a, b) at a*mv + b
        mu, mv = len(su), len(sv)
        pairs, ks = [], []
        for a in range(mu):
            for b in range(mv):
                at = a * mv + b
                for cond, other, k in (
                    (a + 1 < mu, (a + 1) * mv + b, stretch),
                    (b + 1 < mv, a * mv + b + 1, stretch),
                    (a + 2 < mu, (a + 2) * mv + b, bend),
                    (b + 2 < mv, a * mv + b + 2, bend),
                ):
                    if cond:
                        pairs.append((at, other))
                        ks.append(k)
                if a + 1 < mu and b + 1 < mv:
                    pairs += [(at, (a + 1) * mv + b + 1), ((a + 1) * mv + b, a * mv + b + 1)]
                    ks += [shear, shear]
        self.pairs, self.k = pairs, np.array(ks)
        self.rest = self.W @ np.asarray(q0, float).reshape(-1, 3)

    def energy(self, q) -> float:
        p = self.W @ np.asarray(q, float).reshape(-1, 3)
        return spring_energy(p, self.rest, self.pairs, self.k)


def numerical_gradient(fun, x, step: float = 1e-6) -> np.ndarray:
    """Central-difference gradient of a scalar function of an array (any shape)."""
    x = np.asarray(x, float)
    g = np.zeros_like(x)
    for idx in np.ndindex(x.shape):
        e = np.zeros_like(x)
        e[idx] = step
        g[idx] = (fun(x + e) - fun(x - e)) / (2 * step)
    return g


def polarised_matrix(quadratic, n: int) -> np.ndarray:
    """The symmetric A with quadratic(v) = 1/2 v^T A v, from n (n + 1) / 2 evaluations
    (polarisation: A_ii = 2 Q(e_i), A_ij = Q(e_i + e_j) - Q(e_i) - Q(e_j))."""
    diag = np.array([quadratic(np.eye(n)[i]) for i in range(n)])
    a = np.diag(2.0 * diag)
    for i in range(n):
        for j in range(i + 1, n):
            a[i, j] = a[j, i] = quadratic(np.eye(n)[i] + np.eye(n)[j]) - diag[i] - diag[j]
    return a


def loop_points():
    """A planar (x, z) curve with one self-crossing (a loop), used for running-knot tests."""
    return np.array(
        [
            [0.0, 0.0, 0.0],
            [0.3, 0.0, 0.0],
            [0.6, 0.0, 0.0],
            [0.9, 0.0, 0.2],
            [0.8, 0.0, 0.5],
            [0.5, 0.0, 0.5],
            [0.45, 0.0, 0.2],
            [0.6, 0.0, -0.15],
            [0.9, 0.0, -0.2],
            [1.2, 0.0, -0.2],
            [1.5, 0.0, -0.2],
        ]
    )
