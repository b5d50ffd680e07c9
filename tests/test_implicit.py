"""Physical threads and the linearly implicit step (issue 14).

Analytic references in tests/analytic.py (Irvine's elastic catenary, the cantilever, the taut
string); the explicit dense reference of tests/dense_dynamics.py for convergence as h -> 0.
Engine: crates/slidespline/src/force/material.rs (material), integrator/implicit/ (step).
"""

from __future__ import annotations

import analytic
import dense_dynamics as dd
import numpy as np
import pytest
import slidespline as ss
import tolerance as tol

G = 9.81


def _catenary(n: int, h: float, ea: float):
    """A 1 m, 0.1 kg thread, straight at rest along x; its right end is brought from x = 1 to
    x = 0.8 in 0.5 s (smooth ramp), then it settles for 3 s (damping 10/s)."""
    w = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator="implicit")
    c = w.add_curve(
        ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], n)),
        mass=0.1,
        stretch_stiffness=ea,
        damping=10.0,
    )
    w.add(ss.FixedPoint(c, 0.0, target=(0, 0, 0)))
    end = w.add(ss.FixedPoint(c, 1.0, target=(1, 0, 0)))
    u = np.linspace(0.0, 1.0, 401)
    rest = c.evaluate(u)  # straight: the Lagrangian coordinate is x of the rest shape
    k = int(round(0.5 / h))
    for i in range(k):
        a = (i + 1) / k
        end.target = (1.0 - 0.2 * (3 * a * a - 2 * a**3), 0.0, 0.0)
        w.step(1)
    w.step(int(round(3.0 / h)))
    return c, u, rest[:, 0]


def _length(c, n: int) -> float:
    """Arc length of the curve from its first derivative (Gauss-Legendre, 8 nodes on 4n cells)."""
    x, wts = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(0.0, 1.0, 4 * n + 1)
    a, b = edges[:-1, None], edges[1:, None]
    s = ((a + b) / 2 + (b - a) / 2 * x).ravel()
    d = c.derivative(s, 1)
    return float(np.sum(np.linalg.norm(d, axis=1) * ((b - a) / 2 * wts).ravel()))


@pytest.mark.parametrize("ea", [100.0, 1e4])
@pytest.mark.parametrize("n", [41, 161])
@pytest.mark.parametrize("h", [1e-3, 1 / 60])
def test_elastic_catenary_matches_irvine(ea, n, h):
    """Rest shape within 0.5 mm of Irvine's closed form at the same Lagrangian coordinate, and
    length within 0.05 %, at both time steps and resolutions (the implicit step's fixed point
    is the static equilibrium, whatever h)."""
    c, u, s = _catenary(n, h, ea)
    shape, length, _ = analytic.irvine_catenary(1.0, 0.1 * G, ea, 0.8)
    tol.assert_less(np.abs(c.velocities).max(), 1e-6, "catenary at rest, max |qdot| (m/s)")
    err = np.linalg.norm(c.evaluate(u) - shape(s), axis=1).max()
    tol.assert_less(err, tol.CATENARY_SHAPE, f"catenary EA={ea} n={n} h={h:.4g}: shape error (m)")
    tol.assert_close(_length(c, n), length, tol.THREAD_LENGTH_REL, "catenary length", relative=True)
    # The stretch is resolved: EA = 100 N stretches the thread by 0.43 %, over five times the bound.
    if ea == 100.0:
        tol.assert_less(5 * tol.THREAD_LENGTH_REL, length - 1.0, "EA = 100 N stretch is visible")


@pytest.mark.parametrize("h", [1e-3, 1 / 60])
def test_cantilever_tip_under_its_own_weight(h):
    """Clamped by its first two control points; EI = 12 N m^2 and 0.1 kg/m give a 1 cm tip
    deflection (1 % of L: small). Control points at the Greville abscissae, so the rest shape
    is uniformly parametrised (with equally spaced control points the clamped B-spline's speed
    varies near the ends and the same Galerkin solution converges only at first order: -3.6 %
    at 21 points, -1.8 % at 41, reproduced by an independent NumPy Galerkin)."""
    n, rho, ei = 21, 0.1, 12.0
    x = analytic.greville(n, 3)
    w = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator="implicit")
    c = w.add_curve(
        ss.bspline(np.stack([x, 0 * x, 0 * x], axis=1)),
        density=rho,
        stretch_stiffness=1e4,
        bend_stiffness=ei,
        damping=20.0,
    )
    w.add(ss.FixedControlPoint(c, 0))
    w.add(ss.FixedControlPoint(c, 1))
    w.step(int(round(3.0 / h)) if h < 0.01 else 600)
    tol.assert_less(np.abs(c.velocities).max(), 1e-8, "cantilever at rest, max |qdot| (m/s)")
    tip = -c.evaluate(1.0)[2]
    tol.assert_close(
        tip,
        analytic.cantilever_tip(rho, G, 1.0, ei),
        tol.CANTILEVER_TIP_REL,
        "cantilever tip deflection",
        relative=True,
    )


def test_taut_string_fundamental_frequency():
    """A string of 0.1 kg stretched 1 % to L = 1 m (EA = 1000 N: T = 10 N), fixed ends, no
    gravity, no damping, started in its fundamental mode (1 mm): the mid-point's zero
    crossings over 1 s give the frequency, within 1 % of (1/2L) sqrt(T L/m) = 5 Hz."""
    h, n, length, m, ea, tension = 1e-3, 41, 1.0, 0.1, 1e3, 10.0
    l0 = length / (1.0 + tension / ea)
    w = ss.World(timestep=h, gravity=(0.0, 0.0, 0.0), integrator="implicit")
    c = w.add_curve(ss.bspline(np.linspace([0, 0, 0], [l0, 0, 0], n)), mass=m, stretch_stiffness=ea)
    q = c.control_points.copy()
    q[:, 0] *= length / l0
    q[:, 2] = 1e-3 * np.sin(np.pi * q[:, 0] / length)
    c.control_points = q
    w.add(ss.FixedPoint(c, 0.0, target=(0, 0, 0)))
    w.add(ss.FixedPoint(c, 1.0, target=(length, 0, 0)))
    z = []
    for _ in range(1000):
        w.step(1)
        z.append(c.evaluate(0.5)[2])
    z = np.array(z)
    t = (np.arange(len(z)) + 1) * h
    k = np.where(np.sign(z[:-1]) * np.sign(z[1:]) < 0)[0]
    crossings = t[k] - z[k] * h / (z[k + 1] - z[k])
    assert len(crossings) >= 8, f"expected ~10 zero crossings in 1 s, got {len(crossings)}"
    freq = 1.0 / (2.0 * np.mean(np.diff(crossings)))
    tol.assert_close(
        freq,
        analytic.string_frequency(tension, m, length),
        tol.STRING_FREQUENCY_REL,
        "string frequency (Hz)",
        relative=True,
    )


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_thread_through_a_ring_comes_to_rest(solver):
    """161 points, EA = 1e4 N, h = 1 ms: one end fixed, a frictionless ring at mid-span, the
    free half falling through it. After 6 s it is at rest, the ring active inside the thread,
    the constraint held and the length within 0.05 % of the rest length (the tension, at most
    the weight 0.98 N, stretches it by 1e-4)."""
    w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator="implicit", solver=solver)
    c = w.add_curve(
        ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 161)),
        mass=0.1,
        stretch_stiffness=1e4,
        bend_stiffness=1e-5,
        radius=1e-3,
        damping=5.0,
    )
    w.add(ss.FixedPoint(c, 0.0, target=(0, 0, 0)))
    ring = w.add(ss.SlidingPoint(c, s=0.5))
    w.step(500)
    tol.assert_less(1e-3, np.abs(c.velocities).max(), "the thread moves at first")
    w.step(5500)
    tol.assert_less(np.abs(c.velocities).max(), tol.THREAD_AT_REST_VELOCITY, "at rest (m/s)")
    assert ring.active and 0.0 < ring.s < 1.0
    tol.assert_less(w.max_residual, tol.RESIDUAL, "ring residual (m)")
    tol.assert_close(_length(c, 161), 1.0, tol.THREAD_LENGTH_REL, "thread length", relative=True)
    assert c.material == {
        "density": pytest.approx(0.1),
        "stretch_stiffness": 1e4,
        "bend_stiffness": 1e-5,
        "radius": 1e-3,
    }


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
@pytest.mark.parametrize("h", [1 / 60, 1e-3])
def test_stiff_thread_with_sliding_points_is_stable_and_gains_no_energy(solver, h):
    """A 0.01 kg thread, EA = 1e4 N, EI = 1e-3 N m^2, fixed at one end, through two rings,
    undamped, 1e4 steps: finite, the rings held, and the energy (kinetic + gravity + elastic;
    the rings are fixed and frictionless, so they do no work) never rises. The explicit step
    would need h of a few microseconds for this stiffness."""
    w = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator="implicit", solver=solver)
    c = w.add_curve(
        ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 41)),
        mass=0.01,
        stretch_stiffness=1e4,
        bend_stiffness=1e-3,
    )
    w.add(ss.FixedPoint(c, 0.0, target=(0, 0, 0)))
    rings = [w.add(ss.SlidingPoint(c, s=s)) for s in (0.3, 0.6)]
    energy = [w.energy()]
    for _ in range(100):
        w.step(100)
        energy.append(w.energy())
    energy = np.array(energy)
    assert np.all(np.isfinite(c.control_points))
    tol.assert_less(np.diff(energy).max(), tol.ENERGY_NO_GAIN, "energy rise between samples (J)")
    tol.assert_less(energy[-1], energy[0] - 1e-3, "the thread fell: gravity energy released (J)")
    assert all(r.active and 0.0 < r.s < 1.0 for r in rings)
    tol.assert_less(w.max_residual, 1e-6, "ring residuals (m)")


def _springs_probe_patch(h: float, integrator: str) -> ss.World:
    """A lace with stiff discrete springs through a ring, pulled by a probe, and a membrane
    patch hanging from two corners; undamped."""
    w = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator=integrator)
    lace = w.add_curve(
        ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 21)),
        mass=0.05,
        springs=ss.Springs(stretch=1e4, bend=1e2, samples=2),
    )
    w.add(ss.FixedPoint(lace, 0.0, target=(0, 0, 0)))
    w.add(ss.SlidingPoint(lace, s=0.5))
    w.add(ss.Probe(lace, s=1.0, target=(0.9, 0.0, -0.3), stiffness=1e3))
    u, v = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 6), indexing="ij")
    patch = w.add_surface(
        ss.bspline_surface(np.stack([u, v + 1.0, 0 * u], axis=-1)), mass=0.01, stretch=50.0
    )
    w.add(ss.FixedPoint(patch, uv=(0.0, 0.0)))
    w.add(ss.FixedPoint(patch, uv=(1.0, 0.0)))
    return w


@pytest.mark.parametrize("h", [1 / 60, 1e-3])
def test_stiff_springs_probe_and_surface_are_linearised(h):
    """Every force of the implicit step has its Hessian in H (springs, probe, membrane): 600
    undamped steps at time steps beyond the explicit limit (springs of 1e4 N/m between samples
    of about 1 g: the explicit step needs h below ~0.5 ms, and diverges here, checked), the
    energy (kinetic + gravity + elastic + springs + probe) never rises."""
    w = _springs_probe_patch(h, "implicit")
    energy = [w.energy()]
    for _ in range(60):
        w.step(10)
        energy.append(w.energy())
    energy = np.array(energy)
    assert np.all(np.isfinite(energy))
    tol.assert_less(np.diff(energy).max(), tol.ENERGY_NO_GAIN_SPRINGS, "energy rise (J)")
    tol.assert_less(energy[-1], energy[0] - 1e-3, "the lace and the patch fell (J)")
    ex = _springs_probe_patch(h, "explicit")
    with pytest.raises(RuntimeError):
        for _ in range(60):
            ex.step(10)
            if not np.isfinite(ex.energy()) or ex.energy() > 1e6:
                raise RuntimeError(f"explicit diverged: energy {ex.energy()}")


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_implicit_step_converges_to_the_explicit_dense_reference_at_first_order(solver):
    """The paper's energies (mass, stretch, bend, damping), ends fixed, a ring at s = 0.3,
    gravity, 0.2 s: the implicit engine at h against the explicit dense reference at the same
    h. Both are first-order, with different error constants: the difference halves with h."""
    pts = np.linspace([0, 0, 0], [1, 0, 0], 8)
    errors = []
    for h in (5e-4, 2.5e-4, 1.25e-4):
        k = int(round(0.2 / h))
        w = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator="implicit", solver=solver)
        c = w.add_curve(ss.bspline(pts), mass=0.1, stretch=1.0, bend=1e-3, damping=0.5)
        w.add(ss.FixedPoint(c, 0.0, target=(0, 0, 0)))
        w.add(ss.FixedPoint(c, 1.0, target=(1, 0, 0)))
        ring = w.add(ss.SlidingPoint(c, s=0.3))
        w.step(k)
        d = dd.DenseWorld(timestep=h, gravity=(0.0, 0.0, -G), solver=solver)
        b = d.add_curve(dd.DenseCurve(pts, mass=0.1, stretch=1.0, bend=1e-3, damping=0.5))
        d.add_fixed_point(b, 0.0, target=(0, 0, 0))
        d.add_fixed_point(b, 1.0, target=(1, 0, 0))
        d.add_sliding_point(b, 0.3)
        d.step(k)
        errors.append(
            np.abs(c.control_points - d.bodies[0].q).max() + abs(ring.s - d.free[0].value)
        )
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    lo, hi = tol.IMPLICIT_FIRST_ORDER_RATIO
    for r in ratios:
        tol.assert_less(lo, r, f"error ratio (errors {errors})")
        tol.assert_less(r, hi, f"error ratio (errors {errors})")


def _backward_euler_reference(h: float, steps: int, gamma: float):
    """Backward Euler of the stiff spring thread of ``test_newton_...`` in dense NumPy (bodies
    and springs from tests/dense_dynamics.py, independent of the engine): per step, solve
    ``(1 + h gamma) M v+ - M v - h F(q + h v+) - L^T Lambda = 0``,
    ``L (q + h v+) = targets`` (two fixed points, linear) for ``(v+, Lambda)`` with
    scipy's MINPACK hybrd to round-off, then ``q += h v+``."""
    from scipy.optimize import fsolve

    cur = dd.DenseCurve(np.linspace([0, 0, 0], [1, 0, 0], 8), mass=0.1, springs=(1e3, 10.0, 2))
    n = cur.n
    m3 = np.kron(cur.M, np.eye(3))
    rows = []
    for s0 in (0.0, 1.0):
        b = cur.basis(s0, 0)
        rows.append(np.kron(b, np.eye(3)))
    lmat = np.vstack(rows)  # (6, 3n)
    target = np.array([0.0, 0.0, 0.0, 1.1, 0.0, 0.0])
    g = np.array([0.0, 0.0, -G])
    q, v = cur.q.reshape(-1).copy(), np.zeros(3 * n)

    def residual(x):
        vp, lam = x[: 3 * n], x[3 * n :]
        cur.q = (q + h * vp).reshape(n, 3)
        f = cur.forces(g).reshape(-1)
        r1 = (1 + h * gamma) * m3 @ vp - m3 @ v - h * f - lmat.T @ lam
        return np.concatenate([r1, lmat @ (q + h * vp) - target])

    out = []
    for _ in range(steps):
        x = fsolve(residual, np.zeros(3 * n + 6), xtol=1e-14)
        tol.assert_less(np.abs(residual(x)).max(), 1e-10, "reference residual")
        v = x[: 3 * n]
        q = q + h * v
        out.append(q.reshape(n, 3).copy())
    return out


def test_newton_converges_quadratically_to_the_dense_backward_euler_reference():
    """A thread of 8 points with stiff discrete springs (1e3 N/m, bend 10 N/m), its ends fixed
    at x = 0 and pulled from x = 1 to 1.1 in one step (every spring stretched: the projected
    spring Hessian is exact), damping 1/s, gravity, h = 1/60 s. With newton_iterations = 20
    the engine's step norms fall quadratically (measured on the first step: 1e-1, 3e-3, 7e-6,
    3e-10, 5e-16 m) to below the tolerance, and the state after 3 steps matches a dense NumPy
    backward Euler (solved to round-off) within 1e-7 m (the rows' regularisation delta leaves
    h delta Lambda ~ 1e-9 m; measured 2.6e-9 m); the linearly implicit step is 2.9e-3 m off."""
    h, gamma = 1 / 60, 1.0
    ref = _backward_euler_reference(h, 3, gamma)
    errs = {}
    for iterations in (1, 20):
        w = ss.World(
            timestep=h,
            gravity=(0.0, 0.0, -G),
            integrator="implicit",
            newton_iterations=iterations,
            newton_tolerance=1e-12,
        )
        c = w.add_curve(
            ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 8)),
            mass=0.1,
            damping=gamma,
            springs=ss.Springs(stretch=1e3, bend=10.0, samples=2),
        )
        w.add(ss.FixedPoint(c, 0.0, target=(0, 0, 0)))
        w.add(ss.FixedPoint(c, 1.0, target=(1.1, 0, 0)))
        err = 0.0
        for k in range(3):
            w.step(1)
            hist = w.newton_history
            if iterations > 1:
                assert len(hist) >= 3, f"Newton stopped after {hist}"
                tol.assert_less(hist[-1], 1e-12, "last Newton step norm (m)")
                for a, b in zip(hist[1:], hist[2:]):
                    if b > tol.NEWTON_ROUNDOFF:
                        tol.assert_less(b, a**tol.NEWTON_ORDER, f"quadratic decrease {hist}")
            else:
                assert hist == []
            err = max(err, np.abs(c.control_points - ref[k]).max())
        errs[iterations] = err
    tol.assert_less(errs[20], tol.NEWTON_REFERENCE, "Newton vs dense backward Euler (m)")
    tol.assert_less(1e-4, errs[1], "the linearly implicit step is not backward Euler (m)")


def test_newton_settings_errors():
    """Bad Newton settings name their argument and leave the world unchanged."""
    w = ss.World(integrator="implicit", newton_iterations=3)
    assert w.newton_iterations == 3 and w.newton_tolerance == pytest.approx(1e-9)
    with pytest.raises(ValueError, match="newton_iterations"):
        w.newton_iterations = 0
    with pytest.raises(ValueError, match="newton_tolerance"):
        w.newton_tolerance = -1.0
    with pytest.raises(ValueError, match="newton_iterations"):
        ss.World(newton_iterations=1000)
    assert w.newton_iterations == 3 and w.newton_tolerance == pytest.approx(1e-9)


def test_drift_correction_error_map_of_a_linear_constraint():
    """A fixed point 1 mm off its target at h = 1/60 s: each step leaves (1 - drift) of the
    residual (integrator/implicit/mod.rs, error map), for drift = 0.5 and the default 1."""
    for beta in (0.5, 1.0):
        w = ss.World(timestep=1 / 60, gravity=(0.0, 0.0, 0.0), integrator="implicit")
        w.drift = beta
        c = w.add_curve(
            ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 21)),
            density=0.1,
            stretch_stiffness=1e4,
            bend_stiffness=1e-3,
        )
        w.add(ss.FixedPoint(c, 0.0, target=(0, 0, 0)))
        end = w.add(ss.FixedPoint(c, 1.0, target=(1, 0, 1e-3)))
        g = [end.residual]
        for _ in range(4):
            w.step(1)
            g.append(end.residual)
        want = 1e-3 * (1.0 - beta) ** np.arange(5)
        tol.assert_close(g, want, tol.DRIFT_MAP_REL * 1e-3, f"residuals, drift = {beta}")


def test_implicit_is_the_default_and_integrator_and_material_errors():
    """The implicit step is the default (issue 14's API), the explicit one is kept for the
    paper's results; bad input names its argument and leaves the world unchanged."""
    assert ss.World(timestep=1e-3, integrator="explicit").integrator == "explicit"
    w = ss.World(timestep=1e-3)
    assert w.integrator == "implicit" and w.drift == 1.0 and w.newton_iterations == 1
    with pytest.raises(ValueError, match="integrator"):
        ss.World(integrator="backward")
    with pytest.raises(ValueError, match="integrator"):
        w.integrator = "rk4"
    assert w.integrator == "implicit"
    with pytest.raises(ValueError, match="drift"):
        w.drift = 1.5
    assert w.drift == 1.0
    shape = ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 11))
    with pytest.raises(ValueError, match="density"):
        w.add_curve(shape, mass=0.1, density=0.1, stretch_stiffness=1.0)
    with pytest.raises(ValueError, match="stretch_stiffness"):
        w.add_curve(shape, density=0.1, stretch_stiffness=-1.0)
    with pytest.raises(ValueError, match="points"):
        w.add_curve(ss.bspline(np.zeros((11, 3))), density=0.1, stretch_stiffness=1.0)
    assert w.curves == [] and w.bodies == []
    c = w.add_curve(shape, density=0.2, stretch_stiffness=1.0)
    assert c.material == {
        "density": 0.2,
        "stretch_stiffness": 1.0,
        "bend_stiffness": 0.0,
        "radius": 0.0,
    }
    tol.assert_close(c.mass, 0.2, tol.ROUNDOFF, "mass = density x rest length")
    assert w.add_curve(shape, mass=0.1).material is None


def test_scene_files_hold_materials_and_the_integrator(tmp_path):
    """A physical material and the implicit integrator are in the scene-file format: a saved
    world reloads with the same material, integrator and drift correction, not as the paper's
    energies stepped explicitly (the full round trip: tests/test_scene_materials.py)."""
    w = ss.World(timestep=1e-3, integrator="implicit")
    w.drift = 0.5
    c = w.add_curve(ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 11)), mass=0.1, stretch=1.0)
    m = w.add_curve(
        ss.bspline(np.linspace([0, 1, 0], [1, 1, 0], 11)), density=0.1, stretch_stiffness=1e3
    )
    back = ss.load_scene(ss.save_scene(w, tmp_path / "material.toml")).world
    assert (back.integrator, back.drift) == ("implicit", 0.5)
    paper, thread = back.curves
    assert paper.material is None and c.material is None
    assert thread.material == m.material
    tol.assert_close(thread.mass, m.mass, tol.ROUNDOFF, "mass from density x rest length")


HAND_PULL = 0.054  # m: the drag of the shoelace's hand in the finding (viewer, issue 11)


def _pull_shoelace(profile, steps: int, settle: int):
    """The shipped shoelace (implicit, epsilon, h = 1 ms) with its hand's target moved by
    ``profile(k)`` (m along +x) before step k, then held for ``settle`` steps. Returns the
    eyelets, the max residual of the active eyelets 2-6 while pulled, their residuals at the
    end, the largest energy gain beyond the hand's work (J) and that work (J). The work is
    summed as the hand's force at the end of each step times the lace end's displacement over
    it (the impulse's work in backward Euler; an independent sum, not the engine's guard)."""
    sc = ss.load_scene("shoelace")
    w, hand, lace = sc.world, sc.objects["hand"], sc.bodies["lace"]
    eyelets = [sc.objects[f"eyelet{k}"] for k in range(1, 7)]
    target0 = np.array(hand.target, dtype=float)
    e0, work, excess, pulled = w.energy(), 0.0, -np.inf, 0.0
    end = np.asarray(lace.evaluate(1.0)).reshape(3)
    for k in range(steps + settle):
        hand.target = target0 + [profile(k) if k < steps else profile(steps), 0.0, 0.0]
        w.step(1)
        end1 = np.asarray(lace.evaluate(1.0)).reshape(3)
        work += float(np.dot(hand.force, end1 - end))
        end = end1
        excess = max(excess, w.energy() - e0 - work)
        if k < steps:
            pulled = max([pulled] + [e.residual for e in eyelets[1:] if e.active])
    assert np.all(np.isfinite(lace.control_points))
    settled = [e.residual for e in eyelets[1:]]
    return eyelets, pulled, settled, excess, work


@pytest.mark.parametrize("speed", [1.0, 1.5])
def test_shoelace_hand_pulled_fast_does_not_diverge(speed):
    """Regression (branch pull): the shoelace's hand ramped 5.4 cm at 1 m/s with h = 1 ms
    raised a DivergenceError at step 24 (at 0.27 m/s: step 176; the middle eyelets' s' flipped
    sign every step, growing to 26/s). Cause: the eyelet's push on its free parameter,
    P'(s) . lambda, was integrated explicitly in s; its stiffness -lambda . P''(s) (the lace
    bent around the eyelet) reached 21 times the lace's tangential inertia over h^2
    (integrator/implicit/geometric.rs). With it in the s-block the pull finishes: eyelets 2-6
    hold the lace to PULL_RESIDUAL while pulled and to the scene's bound once settled, and the
    energy stays below the hand's work. At 1.5 m/s (session 4): with the term linearised
    about the last step's force without LAG_SAFETY the run diverged at step 32; with it the
    residual is 6.9e-4 m and the energy gain 1.2 % of the work (bench/RESULTS.md)."""
    h = 1e-3
    steps = round(HAND_PULL / (speed * h))
    ramp = lambda k: min(HAND_PULL, speed * h * (k + 1))  # noqa: E731
    eyelets, pulled, settled, excess, work = _pull_shoelace(ramp, steps, 200)
    assert all(e.active for e in eyelets[1:]), "an eyelet of 2-6 let the lace go"
    tol.assert_less(pulled, tol.PULL_RESIDUAL, "eyelets 2-6 residual while pulled at 1 m/s (m)")
    tol.assert_less(max(settled), tol.PULL_SETTLED_RESIDUAL, "eyelets 2-6 residual, settled (m)")
    assert work > 0.0
    gain = excess / work
    tol.assert_less(gain, tol.PULL_ENERGY_EXCESS_REL, "energy gained beyond the hand's work")
