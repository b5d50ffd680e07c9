"""Forces against energies computed in the test from their documented definitions.

* discrete springs on a curve (paper section 3.2, docs/python-api.md ``springs=``): samples
  ``samples`` per span plus s = 1, stretch springs between neighbours, bending springs between
  every other sample, rest lengths from the initial shape, energy sum 1/2 k (l - l0)^2
  (reference.CurveSprings);
* cloth springs on a surface (``cloth=``): a sample grid, structural, shear (both diagonals)
  and bending (second neighbours) springs (reference.ClothSprings);
* probes: 1/2 k |P(s) - target|^2.

The engine's force is F = -grad E: one step from rest (no other force, no damping) gives
qdot_1 = h M^-1 F, so F = M qdot_1 / h with the reference mass M (tests/test_bodies.py checks
that mass), compared with the central-difference gradient of the reference energy. Every entry
of ``world.energies()`` is asserted in a scene that has all of them. Damping -gamma M qdot is
checked against the exact recurrence of the documented step (semi-implicit Euler, world.rs:
qdot += h A, q += h qdot) and against the closed form v0 e^(-gamma t) to O(h).
"""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
import slidespline as ss
from tolerance import (
    DISCRETE_EXACT,
    ENERGY_MATCH,
    FIRST_ORDER_RATIO,
    FORCE_MATCH,
    ROUNDOFF,
    assert_close,
    assert_less,
)

H = 1e-3
ZERO_G = (0.0, 0.0, 0.0)
G = np.array([0.0, 0.0, -9.81])


def force_from_one_step(world, body, M):
    """F = M qdot_1 / h after one step from rest (body at rest, M its reference mass)."""
    shape = body.control_points.shape
    body.velocities = np.zeros(shape)
    world.step(1)
    return (M @ body.velocities.reshape(-1, 3) / world.timestep).reshape(shape)


def relative(a, b) -> float:
    return float(np.abs(np.asarray(a) - b).max() / np.abs(b).max())


@pytest.mark.parametrize("kind", ["bspline", "catmull_rom"])
def test_curve_springs_energy_and_force(kind):
    """Springs(stretch=300, bend=20, samples=3) on a curve deformed after creation: the
    engine's spring energy equals the reference's sum over springs (relative ENERGY_MATCH), and
    its force (from one step) equals -grad of the reference energy by central differences
    (relative FORCE_MATCH)."""
    n = 8
    basis = ref.make_basis(n, kind)
    q0 = ref.straight_points(n) if kind == "bspline" else basis.greville()[:, None] * [1, 0, 0]
    q0 = np.asarray(q0, float)
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    springs = ss.Springs(stretch=300.0, bend=20.0, samples=3)
    shp = ss.bspline(q0) if kind == "bspline" else ss.catmull_rom(q0)
    curve = world.add_curve(shp, mass=0.5, springs=springs)
    assert_less(world.energies()["springs"], ROUNDOFF, "spring energy of the rest shape")
    rng = np.random.default_rng(7)
    q = q0 + rng.normal(scale=0.05, size=q0.shape)
    curve.control_points = q
    model = ref.CurveSprings(basis, q0, 300.0, 20.0, 3)
    e_ref = model.energy(q)
    assert_close(world.energies()["springs"], e_ref, ENERGY_MATCH, "spring energy", relative=True)
    grad = ref.numerical_gradient(model.energy, q)
    M = ref.CurveModel(n, 0.5, kind=kind).M
    force = force_from_one_step(world, curve, M)
    err = relative(force, -grad)
    print(f"{kind}: E_springs = {e_ref:.6f}, |F| = {np.abs(force).max():.3f}, rel. err {err:.2e}")
    assert_less(err, FORCE_MATCH, "spring force vs -grad E (relative)")


def test_cloth_springs_energy_and_force():
    """Cloth(stretch=200, shear=40, bend=5, samples=2) on a bicubic 5 x 4 patch deformed after
    creation: energy vs the reference's structural + shear + bending springs, force (one step)
    vs -grad of the reference energy."""
    nu, nv = 5, 4
    model = ref.SurfaceModel(nu, nv, 0.4)
    gu, gv = model.bu.greville(), model.bv.greville()
    grid = np.zeros((nu, nv, 3))
    grid[..., 0], grid[..., 1] = np.meshgrid(gu, gv, indexing="ij")
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    cloth = ss.Cloth(stretch=200.0, shear=40.0, bend=5.0, samples=2)
    patch = world.add_surface(ss.bspline_surface(grid), mass=0.4, cloth=cloth)
    assert_less(world.energies()["springs"], ROUNDOFF, "cloth energy of the rest shape")
    rng = np.random.default_rng(8)
    q = grid + rng.normal(scale=0.04, size=grid.shape)
    patch.control_points = q
    springs = ref.ClothSprings(model, grid, 200.0, 40.0, 5.0, 2)
    e_ref = springs.energy(q)
    assert_close(world.energies()["springs"], e_ref, ENERGY_MATCH, "cloth energy", relative=True)
    grad = ref.numerical_gradient(springs.energy, q)
    force = force_from_one_step(world, patch, model.M)
    err = relative(force, -grad)
    print(f"cloth: E = {e_ref:.6f}, |F| = {np.abs(force).max():.3f}, relative error {err:.2e}")
    assert_less(err, FORCE_MATCH, "cloth force vs -grad E (relative)")


@pytest.mark.parametrize("body", ["curve", "surface"])
def test_probe_energy_and_force(body):
    """A probe of stiffness 40 pulling P(0.3) (or P(0.3, 0.6)) toward a target 10 cm away:
    energy 1/2 k |P - target|^2 and force k w (target - P) = -grad E (one step)."""
    world = ss.World(integrator="explicit", timestep=H, gravity=ZERO_G)
    k = 40.0
    if body == "curve":
        q0 = ref.straight_points(8)
        handle = world.add_curve(ss.bspline(q0), mass=0.5)
        model = ref.CurveModel(8, 0.5)
        w = model.basis.values(0.3)
        probe = world.add(ss.Probe(handle, 0.3, stiffness=k))
    else:
        model = ref.SurfaceModel(4, 5, 0.5)
        q0 = np.zeros((4, 5, 3))
        q0[..., 0], q0[..., 1] = np.meshgrid(
            model.bu.greville(), model.bv.greville(), indexing="ij"
        )
        handle = world.add_surface(ss.bspline_surface(q0), mass=0.5)
        w = model.row((0.3, 0.6))
        probe = world.add(ss.Probe(handle, uv=(0.3, 0.6), stiffness=k))
    target = w @ q0.reshape(-1, 3) + np.array([0.03, -0.05, 0.08])
    probe.target = target

    def energy(q):
        d = w @ np.asarray(q).reshape(-1, 3) - target
        return 0.5 * k * float(d @ d)

    e = world.energies()
    assert_close(e["probe"], energy(q0), ENERGY_MATCH, "probe energy", relative=True)
    force = force_from_one_step(world, handle, model.M)
    assert_less(relative(force, -ref.numerical_gradient(energy, q0)), FORCE_MATCH, "probe force")


def test_every_energy_entry():
    """A world with a moving elastic curve with springs, a probe and gravity, and a surface with
    cloth: kinetic (1/2 qdot^T M qdot), gravity (-sum f . q), elastic (membrane/plate and
    stretch/bend quadratic forms), springs (curve springs + cloth) and probe entries each equal
    the reference, and world.energy() is their sum (relative ENERGY_MATCH)."""
    world = ss.World(integrator="explicit", timestep=H, gravity=tuple(G))
    rng = np.random.default_rng(9)
    n = 8
    q0 = ref.straight_points(n)
    curve = world.add_curve(
        ss.bspline(q0),
        mass=0.6,
        stretch=3.0,
        bend=0.02,
        springs=ss.Springs(stretch=100.0, bend=10.0, samples=2),
    )
    cm = ref.CurveModel(n, 0.6, 3.0, 0.02, tuple(G))
    sm = ref.SurfaceModel(4, 4, 0.3, 1.5, 0.05, tuple(G))
    grid = np.zeros((4, 4, 3))
    grid[..., 0], grid[..., 1] = np.meshgrid(sm.bu.greville(), sm.bv.greville(), indexing="ij")
    grid[..., 2] = 0.5
    patch = world.add_surface(
        ss.bspline_surface(grid),
        mass=0.3,
        stretch=1.5,
        bend=0.05,
        cloth=ss.Cloth(stretch=50.0, shear=10.0, bend=1.0, samples=2),
    )
    probe_target = np.array([0.5, 0.2, 0.1])
    world.add(ss.Probe(curve, 0.7, target=probe_target, stiffness=25.0))
    q = q0 + rng.normal(scale=0.05, size=q0.shape)
    v = rng.normal(size=q0.shape)
    gq = grid + rng.normal(scale=0.03, size=grid.shape)
    gv = rng.normal(size=grid.shape)
    curve.control_points, curve.velocities = q, v
    patch.control_points, patch.velocities = gq, gv
    gq2, gv2 = gq.reshape(-1, 3), gv.reshape(-1, 3)
    d = cm.basis.values(0.7) @ q - probe_target
    expected = {
        "kinetic": cm.kinetic_energy(v) + 0.5 * float(np.einsum("ia,ij,ja->", gv2, sm.M, gv2)),
        "gravity": cm.gravity_energy(q) - float(np.sum(sm.f * gq2)),
        "elastic": cm.elastic_energy(q) + 0.5 * float(np.einsum("ia,ij,ja->", gq2, sm.K, gq2)),
        "springs": ref.CurveSprings(cm.basis, q0, 100.0, 10.0, 2).energy(q)
        + ref.ClothSprings(sm, grid, 50.0, 10.0, 1.0, 2).energy(gq),
        "probe": 0.5 * 25.0 * float(d @ d),
    }
    got = world.energies()
    print("energies:", got)
    assert set(got) == set(expected), f"energies() keys {sorted(got)}"
    for key, want in expected.items():
        assert_close(got[key], want, ENERGY_MATCH, f"energies()[{key!r}]", relative=True)
    assert_close(world.energy(), sum(expected.values()), ENERGY_MATCH, "energy()", relative=True)


# --------------------------------------------------------------------------------------------
# damping


@pytest.mark.parametrize("gravity", [False, True])
def test_damping_decay_of_a_free_rope_in_uniform_motion(gravity):
    """A free rope (no elasticity, springs whose rest shape moves rigidly) moving uniformly with
    v0, damping gamma = 3/s. Every control point has the acceleration a = g - gamma qdot (M^-1
    of m g int b is g by the partition of unity; the damping force -gamma M qdot gives
    -gamma qdot), so the documented step qdot_{k+1} = qdot_k + h a_k is the exact recurrence
    v_k = g/gamma + (v0 - g/gamma)(1 - h gamma)^k (g = 0: v0 (1 - h gamma)^k), and
    q_k = q_0 + h sum_{j=1..k} v_j. Both asserted to DISCRETE_EXACT after 1000 steps. The
    continuous closed form v(t) = g/gamma + (v0 - g/gamma) e^(-gamma t) differs by
    |v0 - g/gamma| e^(-gamma t) (1 - e^(-k (x^2/2 + x^3/3 + ...))) <= |v0 - g/gamma| e^(-gamma t)
    gamma^2 h t / (2 (1 - h gamma)) (x = h gamma, ln(1 - x) = -x - x^2/2 - ...), asserted,
    and the error is first order: at h/2 it is halved (ratio within 1 % of 2)."""
    gamma = 3.0
    g = G if gravity else np.zeros(3)
    v0 = np.array([0.4, -0.2, 0.7])
    errors = {}
    for h in (H, H / 2):
        steps = int(round(1.0 / h))
        world = ss.World(integrator="explicit", timestep=h, gravity=tuple(g))
        q0 = ref.straight_points(9, (0.0, 0.0, 1.0), (1.0, 0.3, 1.2))
        curve = world.add_curve(
            ss.bspline(q0),
            mass=0.8,
            damping=gamma,
            springs=ss.Springs(stretch=50.0, bend=5.0, samples=2),
        )
        curve.velocities = np.broadcast_to(v0, q0.shape).copy()
        world.step(steps)
        x = 1.0 - h * gamma
        terminal = g / gamma
        v_k = terminal + (v0 - terminal) * x**steps
        # sum_{j=1..k} v_j = k terminal + (v0 - terminal) x (1 - x^k) / (1 - x)
        q_k = q0 + h * (steps * terminal + (v0 - terminal) * x * (1 - x**steps) / (1 - x))
        assert_close(curve.velocities, np.broadcast_to(v_k, q0.shape), DISCRETE_EXACT, "v_k")
        assert_close(curve.control_points, q_k, DISCRETE_EXACT, "q_k (discrete sum)")
        t = steps * h
        v_t = terminal + (v0 - terminal) * np.exp(-gamma * t)
        err = float(np.abs(curve.velocities - v_t).max())
        bound = float(np.abs(v0 - terminal).max() * np.exp(-gamma * t)) * gamma**2 * h * t
        bound /= 2 * (1 - h * gamma)
        print(f"h = {h:.1e}: |v - v(t)| = {err:.4e}, O(h) bound {bound:.4e}")
        assert_less(err, bound, f"|v_k - v(t)| vs first-order bound (h = {h})")
        errors[h] = err
    ratio = errors[H] / errors[H / 2]
    assert_close(ratio, 2.0, FIRST_ORDER_RATIO, "error ratio h / (h/2): first order")
