"""Dense NumPy reference integrator of the paper's dynamics (never imports slidespline).

Written from Lenoir et al. 2004 (eq. 3-13, text in /work/shared/paper/) and DESIGN.md
sections 1-2, with the engine's *documented* choices (docs/python-api.md, the module docs
of the engine's world (``world.rs``) and solver (``solver/mod.rs``), the doc comments of its
springs and curve modules), not from its code. Everything is dense: one ``(3N, 3N)`` mass
matrix, dense constraint Jacobians, one dense KKT system per step (``numpy.linalg.solve``).

Model
-----
* Curve (eq. 3): ``P(s) = sum_i q_i b_i(s)``, ``s in [0, 1]``, clamped B-spline of degree
  ``p`` (``p + 1`` zeros, uniform interior knots, ``p + 1`` ones; user knots rescaled to
  ``[0, 1]``). The basis ``b_i^(k)`` comes from :class:`scipy.interpolate.BSpline` with the
  identity as coefficients (Cox-de Boor), independent of the engine.
* Mass (eq. 4-6): ``M_ij = m int b_i b_j ds``; stiffness ``K1 = int b_i' b_j'``,
  ``K2 = int b_i'' b_j''``; gravity ``m g int b_i``; all by Gauss-Legendre quadrature per
  knot span (``p + 1`` nodes: exact for the degree-``2p`` integrands).
* Forces ``B = m g int b - (alpha K1 + beta K2) q + F_springs - gamma M qdot``
  (DESIGN section 1; damping ``-gamma M qdot`` as documented for the curve body).
* Discrete springs (the springs module's docs, the paper's section 3.2): samples ``s_k`` at
  ``samples`` equal steps in every knot span plus ``s = 1``; stretch springs between
  neighbours, bending springs between ``k`` and ``k + 2``, energy ``1/2 k (|d| - l0)^2``
  with ``l0`` from the initial shape, forces mapped back by ``b_i(s_k)``.

Constraints (DESIGN section 2)
------------------------------
``g(q, sigma) = D (sum_t sign_t d^{k_t} P_{body_t}(param_t) / ds^{k_t} - target)``, linear
in ``q`` with weights ``w_i(sigma) = b_i^(k)(sigma)``; ``L = dg/dq``, ``Ls = dg/dsigma``.
Baumgarte (eq. 8) ``gdd + (2/tau) gd + g / tau^2 = 0`` with ``tau = 2 h`` by default
(DESIGN section 2, world.rs ``DEFAULT_TAU_STEPS``), expanded (eq. 9-10):

    L A + Ls sigmadd = E,
    E = -(sum_t sign_t D [2 (sum_i qdot_i dw_i/dsigma) sigmadot
                           + (sum_i q_i d2w_i/dsigma2) sigmadot^2])
        - (2/tau) gdot - g / tau^2,          gdot = L qdot + Ls sigmadot.

Resolutions, as one dense KKT system in ``(A, sigmadd, lambda)``:

    M_g A - L^T lambda                   = B          (eq. 12, first block rows)
    Eps sigmadd - Ls^T lambda            = 0          (eq. 13; exact, eq. 11: Eps = 0)
    L A + Ls sigmadd + delta lambda      = E          (eq. 10)

* ``epsilon`` (eq. 13): ``Eps = diag(eps_j)``, ``eps_j = eps |Ls_j|^2 / sbar`` (solver/mod.rs
  docs), ``sbar`` = mean over the rows of the free variable's group of the diagonal of
  ``L M^-1 L^T`` "estimated with ``diag M``". That phrase has two readings, which differ
  only when two terms of one row share control points (a running knot or a double sliding
  whose two parameters are less than ``p + 1`` spans apart):

  - ``sbar_estimate="terms"`` (default, what the engine computes): term by term,
    ``s_r = |D_r|^2 sum_t sum_i w_ti^2 / M_ii``;
  - ``sbar_estimate="rows"``: ``s_r = sum_i L_ri^2 / M_ii`` with the row's summed
    coefficients ``L_ri = D_r sum_t sign_t w_ti`` (cross products ``2 w_si w_ai / M_ii``).
* ``exact`` (system 12): ``Ls^T lambda = 0`` (massless free variables).
* ``delta = 1e-8 sbar`` per group (solver/mod.rs: "keeps redundant or conflicting rows
  finite"). With ``delta`` the exact KKT above is the same system as the engine's documented
  null-space form ``lambda = N mu``, ``sigmadd = Ls^+ (E - L A)``; ``delta_rel=0`` gives the
  paper's system 12 itself.

A *group* is a set of constraints that share free variables (a sliding point and the tangent
at its ``s``); ``sbar`` and ``delta`` are per group.

Step (world.rs module doc), semi-implicit Euler::

    qdot += h A;  q += h qdot;  sigmadot += h sigmadd;  sigma += h sigmadot

then domain exit (paper section 8): a free variable that left ``[0, 1]`` is put at the end
with zero velocity and either deactivates its constraints (``release``) or is *pinned*
(``clamp``): a pinned variable acts as a fixed parameter (no ``Ls`` column, ``sigmadd = 0``)
until the force on it, ``Ls_j^T lambda`` with its true column, points back inside
(``< 0`` at 1, ``> 0`` at 0); then it moves again from the next step on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BSpline

#: Regularisation of every constraint row relative to its group's ``sbar`` (solver/mod.rs).
DELTA_REL = 1e-8


def clamped_knots(n: int, degree: int) -> np.ndarray:
    """Clamped uniform knot vector on [0, 1]: p+1 zeros, n-p-1 uniform interior knots, p+1 ones."""
    interior = np.linspace(0.0, 1.0, n - degree + 1)[1:-1]
    return np.concatenate([np.zeros(degree + 1), interior, np.ones(degree + 1)])


def perpendiculars(t) -> np.ndarray:
    """Two orthonormal rows perpendicular to ``t`` (the direction-only tangent's ``D``).

    Any orthonormal pair gives the same dynamics: ``E``, ``L``, ``Ls`` rotate together,
    ``sum_r (L diag(M)^-1 L^T)_rr`` and ``|Ls_j|^2`` are invariant, ``delta I`` is isotropic.
    """
    t = np.asarray(t, dtype=float)
    _, _, vt = np.linalg.svd(t[None, :])
    return vt[1:3].copy()


AXES = {"x": 0, "y": 1, "z": 2}


def axis_rows(axes: str) -> np.ndarray:
    """Unit rows of the selected axes (the paper's one- and two-coordinate fixed points)."""
    return np.eye(3)[[AXES[a] for a in axes]]


class DenseCurve:
    """A clamped B-spline body with its dense Gram matrices and forces (eq. 3-6)."""

    def __init__(
        self,
        points,
        degree: int = 3,
        knots=None,
        mass: float = 1.0,
        stretch: float = 0.0,
        bend: float = 0.0,
        damping: float = 0.0,
        springs: tuple[float, float, int] | None = None,
    ):
        self.q = np.array(points, dtype=float)
        self.n = len(self.q)
        self.p = degree
        if knots is None:
            t = clamped_knots(self.n, degree)
        else:
            t = np.asarray(knots, dtype=float)
            t = (t - t[0]) / (t[-1] - t[0])
        self.t = t
        self.qd = np.zeros_like(self.q)
        self.mass, self.stretch, self.bend, self.damping = mass, stretch, bend, damping
        base = BSpline(t, np.eye(self.n), degree, extrapolate=True)
        self._b = [base] + [base.derivative(k) for k in range(1, degree + 1)]
        self.breaks = np.unique(t)
        xg, wg = np.polynomial.legendre.leggauss(degree + 1)
        nodes, weights = [], []
        for a, b in zip(self.breaks[:-1], self.breaks[1:]):
            nodes.append(0.5 * (b - a) * xg + 0.5 * (a + b))
            weights.append(0.5 * (b - a) * wg)
        s, w = np.concatenate(nodes), np.concatenate(weights)
        b0, b1, b2 = (self.basis(s, k) for k in range(3))  # (k, n)
        #: eq. 6: M_ij = m int b_i b_j ds
        self.M = mass * (b0.T * w) @ b0
        self.K1 = (b1.T * w) @ b1
        self.K2 = (b2.T * w) @ b2
        self.bint = w @ b0
        self.springs = None
        if springs is not None:
            ks, kb, per_span = springs
            ss_ = [
                a + (b - a) * k / per_span
                for a, b in zip(self.breaks[:-1], self.breaks[1:])
                for k in range(per_span)
            ] + [1.0]
            W = self.basis(np.array(ss_), 0)  # (K, n)
            pts = W @ self.q
            rest1 = np.linalg.norm(pts[1:] - pts[:-1], axis=1)
            rest2 = np.linalg.norm(pts[2:] - pts[:-2], axis=1)
            self.springs = (ks, kb, W, rest1, rest2)

    def basis(self, s, k: int = 0) -> np.ndarray:
        """``b_i^(k)(s)``: shape ``(n,)`` for a scalar ``s``, ``(len(s), n)`` for an array."""
        if k > self.p:
            return np.zeros(np.shape(s) + (self.n,))
        return self._b[k](s)

    def evaluate(self, s, k: int = 0) -> np.ndarray:
        """``P^(k)(s)``."""
        return self.basis(s, k) @ self.q

    def forces(self, gravity) -> np.ndarray:
        """Generalised forces ``B`` (right-hand side of eq. 12), shape ``(n, 3)``."""
        f = self.mass * np.outer(self.bint, gravity)
        f -= (self.stretch * self.K1 + self.bend * self.K2) @ self.q
        f -= self.damping * self.M @ self.qd
        if self.springs is not None:
            ks, kb, W, rest1, rest2 = self.springs
            pts = W @ self.q
            fk = np.zeros_like(pts)
            for gap, rest, k in ((1, rest1, ks), (2, rest2, kb)):
                if k == 0.0:
                    continue
                d = pts[gap:] - pts[:-gap]
                ln = np.linalg.norm(d, axis=1)
                c = k * (ln - rest) / ln
                fk[:-gap] += c[:, None] * d
                fk[gap:] -= c[:, None] * d
            f += W.T @ fk
        return f


@dataclass
class FreeVar:
    """A free variable ``sigma`` (a curve parameter moving with the dynamics)."""

    value: float
    on_exit: str = "release"
    velocity: float = 0.0
    exited: bool = False
    pinned: bool = False


@dataclass
class Term:
    """``sign * d^order P_body(param) / ds^order``; ``param`` is ``("fixed", s0)``,
    ``("free", var)`` or ``("cp", index)`` (a control point, weights ``delta_ik``)."""

    body: int
    order: int
    param: tuple
    sign: float = 1.0


@dataclass
class DenseConstraint:
    """``g = D (sum_t sign_t P_t - target)`` (DESIGN section 2)."""

    terms: list[Term]
    dirs: np.ndarray
    target: np.ndarray
    enabled: bool = True
    free: list[int] = field(default_factory=list)


@dataclass
class Rows:
    """The active rows of one step (see :meth:`DenseWorld.rows`)."""

    active: list[int]
    fids: list[int]
    owner: np.ndarray
    L: np.ndarray
    Ls: np.ndarray
    E: np.ndarray
    quad: np.ndarray
    g: np.ndarray
    gdot: np.ndarray
    s_terms: list


class DenseWorld:
    """Bodies, constraints and free variables stepped as the engine documents (see module doc)."""

    def __init__(
        self,
        timestep: float = 1e-3,
        gravity=(0.0, 0.0, -9.81),
        solver: str = "epsilon",
        epsilon: float = 1e-3,
        tau: float | None = None,
        delta_rel: float = DELTA_REL,
        sbar_estimate: str = "terms",
    ):
        if solver not in ("epsilon", "exact"):
            raise ValueError(f"solver must be 'epsilon' or 'exact', got {solver!r}")
        self.h = timestep
        self.gravity = np.asarray(gravity, dtype=float)
        self.solver = solver
        self.epsilon = epsilon
        self.tau = 2.0 * timestep if tau is None else tau
        self.delta_rel = delta_rel
        if sbar_estimate not in ("terms", "rows"):
            raise ValueError(f"sbar_estimate must be 'terms' or 'rows', got {sbar_estimate!r}")
        self.sbar_estimate = sbar_estimate
        self.bodies: list[DenseCurve] = []
        self.constraints: list[DenseConstraint] = []
        self.free: list[FreeVar] = []
        self.time = 0.0
        #: Mutation hooks for the sensitivity checks of the tests (all off: the model above).
        self.sigma_dot_terms = True
        self.sigma_acc_sign = 1.0
        self.clamp_release = 1.0  # 0: never release; -1: release when the force points out
        self.last_lambda = np.zeros(0)
        self._memo: dict = {}
        self._mass_cache = None

    # ---- building ---------------------------------------------------------------------
    def add_curve(self, curve: DenseCurve) -> int:
        self.bodies.append(curve)
        return len(self.bodies) - 1

    def _new_free(self, value: float, on_exit: str) -> int:
        self.free.append(FreeVar(float(value), on_exit))
        return len(self.free) - 1

    def _add(self, terms, dirs, target) -> int:
        free = []
        for t in terms:
            if t.param[0] == "free" and t.param[1] not in free:
                free.append(t.param[1])
        self.constraints.append(
            DenseConstraint(terms, np.asarray(dirs, float), np.asarray(target, float), free=free)
        )
        return len(self.constraints) - 1

    def add_fixed_point(self, body: int, s0: float, target=None, axes: str = "xyz") -> int:
        """``P(s0) - A`` on ``axes`` (paper section 3.2)."""
        if target is None:
            target = self.bodies[body].evaluate(s0)
        return self._add([Term(body, 0, ("fixed", s0))], axis_rows(axes), target)

    def add_fixed_control_point(self, body: int, index: int, target=None, axes="xyz") -> int:
        """``q_k - A`` on ``axes``."""
        if target is None:
            target = self.bodies[body].q[index]
        return self._add([Term(body, 0, ("cp", index))], axis_rows(axes), target)

    def add_sliding_point(self, body: int, s: float, target=None, on_exit="release") -> int:
        """Eq. 7: ``P(s(t)) - P0``."""
        if target is None:
            target = self.bodies[body].evaluate(s)
        f = self._new_free(s, on_exit)
        return self._add([Term(body, 0, ("free", f))], np.eye(3), target)

    def add_running_knot(self, body: int, s: float, anchor: float, on_exit="release") -> int:
        """Section 6: ``P(s(t)) - P(s0)``."""
        f = self._new_free(s, on_exit)
        terms = [Term(body, 0, ("free", f)), Term(body, 0, ("fixed", anchor), -1.0)]
        return self._add(terms, np.eye(3), np.zeros(3))

    def add_double_sliding(self, body: int, s1: float, s2: float, on_exit="release") -> int:
        """Section 6: ``P(s1(t)) - P(s2(t))``."""
        f1, f2 = self._new_free(s1, on_exit), self._new_free(s2, on_exit)
        terms = [Term(body, 0, ("free", f1)), Term(body, 0, ("free", f2), -1.0)]
        return self._add(terms, np.eye(3), np.zeros(3))

    def add_tangent(self, of: int, tangent, direction_only: bool = False) -> int:
        """Section 6: ``P'(s) - T`` at the free ``s`` of constraint ``of`` (shared), or
        ``n_k . P'(s) = 0`` for two unit ``n_k`` perpendicular to ``T``."""
        c = self.constraints[of]
        (f,) = c.free
        body = c.terms[0].body
        if direction_only:
            return self._add([Term(body, 1, ("free", f))], perpendiculars(tangent), np.zeros(3))
        return self._add([Term(body, 1, ("free", f))], np.eye(3), tangent)

    def add_curvature(self, of: int, curvature) -> int:
        """Section 6: ``P''(s) - C`` at the free ``s`` of constraint ``of`` (shared)."""
        c = self.constraints[of]
        (f,) = c.free
        return self._add([Term(c.terms[0].body, 2, ("free", f))], np.eye(3), curvature)

    def add_link(self, a, sa, slide_a, b, sb, slide_b, on_exit="release") -> int:
        """``P_a(s_a) - P_b(s_b)`` between two curves; a sliding side's ``s`` is free."""
        terms = []
        for body, s, slide, sign in ((a, sa, slide_a, 1.0), (b, sb, slide_b, -1.0)):
            param = ("free", self._new_free(s, on_exit)) if slide else ("fixed", s)
            terms.append(Term(body, 0, param, sign))
        return self._add(terms, np.eye(3), np.zeros(3))

    # ---- state --------------------------------------------------------------------------
    def is_active(self, cid: int) -> bool:
        c = self.constraints[cid]
        return c.enabled and not any(self.free[f].exited for f in c.free)

    def _offsets(self) -> list[int]:
        off, o = [], 0
        for b in self.bodies:
            off.append(o)
            o += 3 * b.n
        return off

    def residual(self, cid: int) -> np.ndarray:
        """``g`` of constraint ``cid`` now."""
        c = self.constraints[cid]
        val = np.zeros(3)
        for t in c.terms:
            b = self.bodies[t.body]
            val += t.sign * (self._weights(t, 0) @ b.q)
        return c.dirs @ (val - c.target)

    def _weights(self, t: Term, extra: int) -> np.ndarray:
        """``d^extra w_i / dsigma^extra`` of term ``t`` (weights ``b_i^(order)(param)``)."""
        b = self.bodies[t.body]
        kind, x = t.param
        if kind == "cp":
            w = np.zeros(b.n)
            if extra == 0:
                w[x] = 1.0
            return w
        s = self.free[x].value if kind == "free" else x
        key = (t.body, s, t.order + extra)
        if key not in self._memo:
            self._memo[key] = b.basis(s, t.order + extra)
        return self._memo[key]

    def _mass(self, off: list[int], n3: int) -> tuple[np.ndarray, np.ndarray]:
        """``M_g`` (``M`` for x, y and z of every body) and ``1 / diag(M_g)``, cached while
        the bodies' ``M`` are the same arrays."""
        key = tuple(id(b.M) for b in self.bodies)
        if self._mass_cache is None or self._mass_cache[0] != key:
            Mg = np.zeros((n3, n3))
            Minv_diag = np.zeros(n3)
            for b, o in zip(self.bodies, off):
                Mg[o : o + 3 * b.n, o : o + 3 * b.n] = np.kron(b.M, np.eye(3))
                Minv_diag[o : o + 3 * b.n] = np.repeat(1.0 / np.diag(b.M), 3)
            self._mass_cache = (key, Mg, Minv_diag)
        return self._mass_cache[1], self._mass_cache[2]

    def rows(self, off=None, n3=None, Minv_diag=None) -> Rows:
        """``g``, ``gdot``, ``L``, ``Ls`` and ``E`` of every active constraint (eq. 8-10).

        ``quad`` holds the velocity-product terms of eq. 10, ``D sum_t sign_t (2 (sum_i
        qdot_i dw_i/dsigma) sigmadot + (sum_i q_i d2w_i/dsigma2) sigmadot^2)``, so that along
        any motion ``gdd = L A + Ls sigmadd + quad``.
        """
        if off is None:
            off = self._offsets()
            n3 = off[-1] + 3 * self.bodies[-1].n
            Minv_diag = self._mass(off, n3)[1]
        inv_tau = 1.0 / self.tau
        qd = np.concatenate([b.qd.ravel() for b in self.bodies])
        active = [i for i in range(len(self.constraints)) if self.is_active(i)]
        fids = sorted({f for i in active for f in self.constraints[i].free})
        col = {f: j for j, f in enumerate(fids)}
        sdot = np.array([self.free[f].velocity for f in fids])
        Lrows, LsRows, Erows, owner, s_terms = [], [], [], [], []
        Qrows, Grows, GDrows = [], [], []
        for i in active:
            c = self.constraints[i]
            nr = len(c.dirs)
            Ld = np.zeros((nr, n3))  # L = dg/dq = D (sum_t sign_t w_t (x) I_3)
            Lsd = np.zeros((nr, len(fids)))  # Ls = dg/dsigma = D P_t^(k+1)
            value, quad, s_t = -c.target, np.zeros(3), 0.0
            for t in c.terms:
                b, o = self.bodies[t.body], off[t.body]
                w = self._weights(t, 0)
                value = value + t.sign * (w @ b.q)
                Ld[:, o : o + 3 * b.n] += t.sign * (c.dirs[:, None, :] * w[None, :, None]).reshape(
                    nr, 3 * b.n
                )
                # sum_t sign_t^2 sum_i w_ti^2 / M_ii: the row's diag estimate, term by term
                s_t += float(w**2 @ Minv_diag[o : o + 3 * b.n : 3])
                if t.param[0] == "free":
                    f = t.param[1]
                    dw, d2w = self._weights(t, 1), self._weights(t, 2)
                    sd = self.free[f].velocity
                    Lsd[:, col[f]] += t.sign * (c.dirs @ (dw @ b.q))
                    # eq. 10: 2 Pdot'(s) sdot + P''(s) sdot^2 (velocity-product terms)
                    if self.sigma_dot_terms:
                        quad += t.sign * (2.0 * (dw @ b.qd) * sd + (d2w @ b.q) * sd * sd)
            s_terms.append(s_t * np.sum(c.dirs**2, axis=1))
            g = c.dirs @ value
            gd = Ld @ qd + Lsd @ sdot
            # eq. 8-10: gdd + (2/tau) gd + g / tau^2 = 0
            Erows.append(-(c.dirs @ quad) - 2.0 * inv_tau * gd - inv_tau * inv_tau * g)
            Qrows.append(c.dirs @ quad)
            Grows.append(g)
            GDrows.append(gd)
            Lrows.append(Ld)
            LsRows.append(Lsd)
            owner += [i] * nr
        rows = sum(len(e) for e in Erows)
        L = np.vstack(Lrows) if rows else np.zeros((0, n3))
        Ls_true = np.vstack(LsRows) if rows else np.zeros((0, len(fids)))
        E = np.concatenate(Erows) if rows else np.zeros(0)
        cat = lambda x: np.concatenate(x) if rows else np.zeros(0)  # noqa: E731
        return Rows(
            active,
            fids,
            np.array(owner, dtype=int),
            L,
            Ls_true,
            E,
            cat(Qrows),
            cat(Grows),
            cat(GDrows),
            s_terms,
        )

    # ---- the step -----------------------------------------------------------------------
    def step(self, nsteps: int = 1) -> None:
        for _ in range(nsteps):
            self._step_once()

    def _step_once(self) -> None:
        h = self.h
        off = self._offsets()
        n3 = off[-1] + 3 * self.bodies[-1].n
        # 1. B and M_g (eq. 12, first block rows).
        Bv = np.concatenate([b.forces(self.gravity).ravel() for b in self.bodies])
        Mg, Minv_diag = self._mass(off, n3)
        self._memo = {}
        q = np.concatenate([b.q.ravel() for b in self.bodies])
        qd = np.concatenate([b.qd.ravel() for b in self.bodies])
        # 2. Rows of the active constraints (eq. 8-10).
        R = self.rows(off, n3, Minv_diag)
        active, fids, owner, rows = R.active, R.fids, R.owner, len(R.E)
        L, Ls_true, E, s_terms = R.L, R.Ls, R.E, R.s_terms
        # Groups (constraints sharing free variables): sbar, delta and eps_j per group.
        group = {i: i for i in active}

        def root(i):
            while group[i] != i:
                i = group[i]
            return i

        by_free: dict[int, int] = {}
        for i in active:
            for f in self.constraints[i].free:
                if f in by_free:
                    group[root(i)] = root(by_free[f])
                else:
                    by_free[f] = i
        row_group = np.array([root(i) for i in owner], dtype=int)
        if self.sbar_estimate == "rows":
            s_row = (L * L) @ Minv_diag  # (L diag(M)^-1 L^T)_rr, cross products included
        else:
            s_row = np.concatenate(s_terms) if rows else np.zeros(0)
        sbar_row = np.zeros(rows)
        for gid in set(row_group.tolist()):
            sel = row_group == gid
            sbar_row[sel] = s_row[sel].mean()
        delta = self.delta_rel * sbar_row
        # Pinned (clamped) variables act as fixed parameters: no Ls column, sigmadd = 0.
        moving = [j for j, f in enumerate(fids) if not self.free[f].pinned]
        Ls = Ls_true[:, moving]
        eps = np.zeros(len(moving))
        keep = []
        sbar_free = {f: sbar_row[row_group == root(by_free[f])][0] for f in fids}
        for k, j in enumerate(moving):
            l2 = float(Ls[:, k] @ Ls[:, k])
            if l2 > 0.0:
                keep.append(k)
                eps[k] = self.epsilon * l2 / sbar_free[fids[j]]  # eps_j = eps |Ls_j|^2 / sbar
        Ls, eps = Ls[:, keep], eps[keep]
        moving = [moving[k] for k in keep]
        nf = len(moving)
        # 3. The dense KKT system (eq. 12 / 13).
        K = np.zeros((n3 + nf + rows, n3 + nf + rows))
        K[:n3, :n3] = Mg
        K[:n3, n3 + nf :] = -L.T
        if self.solver == "epsilon":
            K[n3 : n3 + nf, n3 : n3 + nf] = np.diag(eps)  # eq. 13: eps sdd = Ls^T lambda
        K[n3 : n3 + nf, n3 + nf :] = -Ls.T  # exact (eq. 11): Ls^T lambda = 0
        K[n3 + nf :, :n3] = L
        K[n3 + nf :, n3 : n3 + nf] = Ls
        K[n3 + nf :, n3 + nf :] = np.diag(delta)
        rhs = np.concatenate([Bv, np.zeros(nf), E])
        x = np.linalg.solve(K, rhs)
        A, sdd_m, lam = x[:n3], x[n3 : n3 + nf], x[n3 + nf :]
        self.last_lambda = lam
        sdd = np.zeros(len(fids))
        sdd[moving] = self.sigma_acc_sign * sdd_m
        # Clamp release: the force on a pinned variable, Ls_j^T lambda, points inside.
        for j, f in enumerate(fids):
            v = self.free[f]
            if v.pinned:
                force = self.clamp_release * float(Ls_true[:, j] @ lam)
                if (v.value >= 1.0 and force < 0.0) or (v.value <= 0.0 and force > 0.0):
                    v.pinned = False
        # 4. Semi-implicit Euler (world.rs step 4).
        qd_new = qd + h * A
        q_new = q + h * qd_new
        for b, o in zip(self.bodies, off):
            b.qd = qd_new[o : o + 3 * b.n].reshape(b.n, 3).copy()
            b.q = q_new[o : o + 3 * b.n].reshape(b.n, 3).copy()
        # 5. Domain exit (paper section 8): release or clamp.
        for j, f in enumerate(fids):
            v = self.free[f]
            if v.pinned:
                v.velocity = 0.0
                continue
            vel = v.velocity + h * sdd[j]
            x_new = v.value + h * vel
            if 0.0 <= x_new <= 1.0:
                v.value, v.velocity = x_new, vel
            else:
                v.value, v.velocity = min(max(x_new, 0.0), 1.0), 0.0
                if v.on_exit == "release":
                    v.exited = True
                else:
                    v.pinned = True
        self.time += h
