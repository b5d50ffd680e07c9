"""Dense NumPy reference integrator for tensor-product spline SURFACES (never imports slidespline).

Written from Lenoir et al. 2004 §7 (a sliding point on a surface has two free parameters
``(u(t), v(t))``), eq. 7-13, DESIGN §1-3, and the engine's *documented* choices: the module
doc of ``body/surface.rs`` (mass, membrane, plate, gravity, damping), the module doc of
``solver/mod.rs`` (``eps_j``, ``sbar``, ``delta``) and of the world's step (semi-implicit Euler,
Baumgarte ``tau = 2 h``, domain exit), not from the engine's code. It reuses the curve
reference's 1-D Gram matrices (:class:`dense_dynamics.DenseCurve`, Gauss-Legendre per knot span)
and its step (:meth:`dense_dynamics.DenseWorld._step_once`: dense KKT of eq. 12/13, groups,
clamp/release); only the rows of the surface constraints (eq. 7-10 with ``sigma = (u, v)``) are
new here.

Model (body/surface.rs)
-----------------------
* ``P(u, v) = sum_ij q_ij b_i(u) b_j(v)``, control points row by row ``q[i nv + j]``; the
  weights of a point are ``w = b(u) (x) b(v)`` (Kronecker product of the two 1-D bases).
* Mass (§7): ``M = m (G_u (x) G_v)`` with ``G = int b b`` per direction.
* Stiffness: ``K = alpha (K1_u (x) G_v + G_u (x) K1_v)`` (membrane ``1/2 alpha int int
  |P_u|^2 + |P_v|^2``) ``+ beta (K2_u (x) G_v + 2 K1_u (x) K1_v + G_u (x) K2_v)`` (thin plate
  ``1/2 beta int int |P_uu|^2 + 2 |P_uv|^2 + |P_vv|^2``), ``K1 = int b' b'``, ``K2 = int b'' b''``.
* Forces ``B = m g (bint_u (x) bint_v) - K q - gamma M qdot`` (gravity potential
  ``-m g . int int P``, damping ``-gamma M qdot``).
* Diagonal-mass estimate (solver/mod.rs: ``L M^-1 L^T`` "estimated with ``diag M``"):
  ``M_ii = m G_u[a, a] G_v[b, b]`` for ``i = a nv + b``; ``diag_scale`` multiplies it (a mutation
  hook, 1 in the model).

Constraints on a surface
------------------------
* FixedPoint at ``(u0, v0)``: ``g = P(u0, v0) - A``, ``L = w (x) I_3``, no free variable.
* SlidingPoint (paper §7, eq. 7 with two parameters): ``g = P(u(t), v(t)) - P0``,
  ``L = w(u, v) (x) I_3``, ``Ls = [P_u, P_v]`` (3 x 2). Differentiating twice (eq. 9-10)::

      gdd = L A + P_u udd + P_v vdd
            + 2 Pdot_u udot + 2 Pdot_v vdot                    (2 Pdot'_q(sigma) sigmadot)
            + P_uu udot^2 + 2 P_uv udot vdot + P_vv vdot^2     (P''(sigma)[sigmadot, sigmadot])

  and ``E = -quad - (2/tau) gdot - g / tau^2`` (Baumgarte, eq. 8).
* ``epsilon`` (eq. 13): ``eps_j = eps |Ls_j|^2 / sbar`` for ``j = u, v``, ``sbar`` the mean over
  the group's rows of ``s_r = sum_i w_i^2 / M_ii`` (the "terms" estimate of the curve reference,
  one term per row here); ``delta = 1e-8 sbar``. ``exact``: system 12 (``Ls^T lambda = 0``).
* Step and domain exit: as :class:`dense_dynamics.DenseWorld` (semi-implicit Euler, then a
  parameter that left ``[0, 1]`` is put at the end with zero velocity and releases or pins).
"""

from __future__ import annotations

import numpy as np
from dense_dynamics import DenseConstraint, DenseCurve, DenseWorld, Rows, Term


class DenseSurface:
    """A clamped tensor-product B-spline surface with its dense matrices (body/surface.rs)."""

    def __init__(
        self,
        grid,
        degree=(3, 3),
        knots=(None, None),
        mass: float = 1.0,
        stretch: float = 0.0,
        bend: float = 0.0,
        damping: float = 0.0,
    ):
        grid = np.asarray(grid, dtype=float)
        self.nu, self.nv = grid.shape[:2]
        self.n = self.nu * self.nv
        self.q = grid.reshape(self.n, 3).copy()
        self.qd = np.zeros_like(self.q)
        self.mass, self.stretch, self.bend, self.damping = mass, stretch, bend, damping
        # 1-D bases and Gram matrices along u and v (Gauss-Legendre per span, exact).
        self.bu = DenseCurve(np.zeros((self.nu, 3)), degree=degree[0], knots=knots[0])
        self.bv = DenseCurve(np.zeros((self.nv, 3)), degree=degree[1], knots=knots[1])
        Gu, Gv = self.bu.M, self.bv.M  # unit mass: G = int b b
        #: §7: M = m (G_u (x) G_v)
        self.M = mass * np.kron(Gu, Gv)
        #: membrane + thin plate (body/surface.rs module doc)
        self.K = stretch * (np.kron(self.bu.K1, Gv) + np.kron(Gu, self.bv.K1)) + bend * (
            np.kron(self.bu.K2, Gv)
            + 2.0 * np.kron(self.bu.K1, self.bv.K1)
            + np.kron(Gu, self.bv.K2)
        )
        self.bint = np.kron(self.bu.bint, self.bv.bint)
        #: Mutation hook: the diagonal-mass estimate used for sbar (1: the documented model).
        self.diag_scale = 1.0

    @property
    def knots(self):
        return self.bu.t, self.bv.t

    def diag_estimate(self) -> np.ndarray:
        """``M_ii = m G_u[a, a] G_v[b, b]`` (the diag of the Kronecker product)."""
        return self.diag_scale * np.diag(self.M)

    def basis(self, uv, du: int = 0, dv: int = 0) -> np.ndarray:
        """Weights ``d^du b_a(u)/du^du * d^dv b_b(v)/dv^dv`` in the order ``a nv + b``."""
        return np.kron(self.bu.basis(float(uv[0]), du), self.bv.basis(float(uv[1]), dv))

    def evaluate(self, uv, du: int = 0, dv: int = 0) -> np.ndarray:
        """``d^(du+dv) P / du^du dv^dv`` at ``(u, v)``."""
        return self.basis(uv, du, dv) @ self.q

    def forces(self, gravity) -> np.ndarray:
        """``B = m g int int b - K q - gamma M qdot`` (right-hand side of eq. 12)."""
        f = self.mass * np.outer(self.bint, gravity)
        f -= self.K @ self.q
        f -= self.damping * self.M @ self.qd
        return f


class DenseSurfaceWorld(DenseWorld):
    """:class:`dense_dynamics.DenseWorld` with surface constraints (two free parameters).

    Only :meth:`rows` differs: a surface term's parameter is ``("fixed", (u0, v0))`` or
    ``("free", (fu, fv))`` (two free-variable ids). Mutation hooks (all off: the model):
    ``mixed_term`` (0 drops ``2 P_uv udot vdot``), ``swap_velocity_derivatives`` (uses
    ``Pdot_v`` with ``udot`` and ``Pdot_u`` with ``vdot``).
    """

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.mixed_term = 1.0
        self.swap_velocity_derivatives = False

    def add_surface(self, surface: DenseSurface) -> int:
        self.bodies.append(surface)
        return len(self.bodies) - 1

    def add_surface_fixed_point(self, body: int, uv, target=None) -> int:
        """``P(u0, v0) - A``."""
        uv = (float(uv[0]), float(uv[1]))
        if target is None:
            target = self.bodies[body].evaluate(uv)
        c = DenseConstraint([Term(body, 0, ("fixed", uv))], np.eye(3), np.asarray(target, float))
        self.constraints.append(c)
        return len(self.constraints) - 1

    def add_surface_sliding_point(self, body: int, uv, target=None, on_exit="release") -> int:
        """Eq. 7 on a surface: ``P(u(t), v(t)) - P0``, free ``(u, v)``."""
        if target is None:
            target = self.bodies[body].evaluate(uv)
        fu, fv = self._new_free(uv[0], on_exit), self._new_free(uv[1], on_exit)
        c = DenseConstraint(
            [Term(body, 0, ("free", (fu, fv)))],
            np.eye(3),
            np.asarray(target, float),
            free=[fu, fv],
        )
        self.constraints.append(c)
        return len(self.constraints) - 1

    def uv_of(self, cid: int) -> tuple[float, float]:
        fu, fv = self.constraints[cid].free
        return self.free[fu].value, self.free[fv].value

    def rows(self, off=None, n3=None, Minv_diag=None) -> Rows:
        """``g``, ``gdot``, ``L``, ``Ls``, ``E`` of the active surface constraints (eq. 7-10)."""
        if off is None:
            off = self._offsets()
            n3 = off[-1] + 3 * self.bodies[-1].n
        inv_tau = 1.0 / self.tau
        qd = np.concatenate([b.qd.ravel() for b in self.bodies])
        active = [i for i in range(len(self.constraints)) if self.is_active(i)]
        fids = sorted({f for i in active for f in self.constraints[i].free})
        col = {f: j for j, f in enumerate(fids)}
        sdot = np.array([self.free[f].velocity for f in fids])
        Lr, Lsr, Er, Qr, Gr, GDr, owner, s_terms = [], [], [], [], [], [], [], []
        for i in active:
            c = self.constraints[i]
            (t,) = c.terms
            b, o = self.bodies[t.body], off[t.body]
            kind, x = t.param
            uv = x if kind == "fixed" else (self.free[x[0]].value, self.free[x[1]].value)
            w = b.basis(uv)
            g = w @ b.q - c.target
            L = np.zeros((3, n3))
            L[:, o : o + 3 * b.n] = np.kron(w[None, :], np.eye(3))  # w (x) I_3
            Ls = np.zeros((3, len(fids)))
            quad = np.zeros(3)
            if kind == "free":
                fu, fv = x
                ud, vd = self.free[fu].velocity, self.free[fv].velocity
                Pu, Pv = b.evaluate(uv, 1, 0), b.evaluate(uv, 0, 1)
                Ls[:, col[fu]], Ls[:, col[fv]] = Pu, Pv  # Ls = [P_u, P_v]
                Pdu = b.basis(uv, 1, 0) @ b.qd  # Pdot_u
                Pdv = b.basis(uv, 0, 1) @ b.qd  # Pdot_v
                if self.swap_velocity_derivatives:
                    Pdu, Pdv = Pdv, Pdu
                Puu, Puv, Pvv = b.evaluate(uv, 2, 0), b.evaluate(uv, 1, 1), b.evaluate(uv, 0, 2)
                # eq. 10: 2 Pdot'_q(sigma) sigmadot + P''(sigma)[sigmadot, sigmadot]
                quad = (
                    2.0 * (Pdu * ud + Pdv * vd)
                    + Puu * ud * ud
                    + self.mixed_term * 2.0 * Puv * ud * vd
                    + Pvv * vd * vd
                )
            gd = L @ qd + Ls @ sdot
            # eq. 8-10: gdd + (2/tau) gd + g / tau^2 = 0
            Er.append(-quad - 2.0 * inv_tau * gd - inv_tau * inv_tau * g)
            # s_r = sum_i w_i^2 / M_ii (diag estimate), the same for the three rows
            s_terms.append(np.full(3, float(w**2 @ (1.0 / b.diag_estimate()))))
            Lr.append(L)
            Lsr.append(Ls)
            Qr.append(quad)
            Gr.append(g)
            GDr.append(gd)
            owner += [i] * 3
        if not active:
            z = np.zeros(0)
            return Rows(
                [], [], np.zeros(0, int), np.zeros((0, n3)), np.zeros((0, 0)), z, z, z, z, []
            )
        cat = np.concatenate
        return Rows(
            active,
            fids,
            np.array(owner, dtype=int),
            np.vstack(Lr),
            np.vstack(Lsr),
            cat(Er),
            cat(Qr),
            cat(Gr),
            cat(GDr),
            s_terms,
        )
