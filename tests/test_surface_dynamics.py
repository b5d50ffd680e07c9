"""A surface sliding point in motion against the dense reference (tests/dense_surface.py).

Each test builds one patch twice, with the public API (``import slidespline as ss``) and with
the dense NumPy reference written from the paper (§7, eq. 7-13) and the engine's documented
step, drives both identically (the sliding point's target moved every step) and asserts that
the control points and the free parameters ``(u, v)`` agree to :data:`tolerance.TRAJECTORY`
at every step, for both resolutions (``epsilon``, eq. 13, and ``exact``, system 12).

The scene: a vertical curtain (``x`` along ``u``, ``z`` along ``v``, a small bulge in ``y``)
held at its corners and edge midpoints (with the corners alone the sheet has no in-plane
restoring force and slides off the point within 0.1 s), gravity, membrane, plate, damping, and
a sliding point at the centre whose target sweeps in-plane (x at 1 Hz, z at 1.5 Hz) and
out of plane, so that ``|udot|`` or ``|vdot|`` >= 1 1/s for a good part of the run (asserted)
while the surface moves (``qdot != 0``) and ``udot vdot != 0``: the terms of eq. 10 that only
surfaces have (``2 P_uv udot vdot``, ``2 Pdot_u udot + 2 Pdot_v vdot``) matter.
:func:`test_surface_reference_mutations_are_detected` applies the mutants M40, M41 and M46 of
bench/mutations.py to the reference and checks that the comparison fails by a large margin.
"""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss
from dense_surface import DenseSurface, DenseSurfaceWorld
from tolerance import ROUNDOFF, TRAJECTORY, assert_close, assert_less

H = 1e-3
STEPS = 1000
SOLVERS = ("epsilon", "exact")
#: (degree, grid size): bicubic and one non-bicubic pair. 4 x 5 control points keep the
#: reference's dense KKT system below 100 unknowns (60 + 2 + 27), where OpenBLAS solves it on
#: one thread (above, it spawns threads and a step takes 30x longer on the shared machine).
PATCHES = {"bicubic-4x5": ((3, 3), (4, 5)), "p2x4-4x5": ((2, 4), (4, 5))}
#: Fast sliding: at least this max(|udot|, |vdot|) (1/s, issue 13) ...
FAST = 1.0
#: ... during at least this fraction of the steps.
FAST_FRACTION = 0.2
#: A mutation of the reference must move the trajectories by this many TRAJECTORY (as in
#: tests/test_dynamics_reference.py: fail by a large margin, not by luck).
MUTATION_MARGIN = 1e3
SHEET = dict(mass=0.2, stretch=5.0, bend=0.02, damping=2.0)
HELD = [(0, 0), (0, 1), (1, 0), (1, 1), (0, 0.5), (1, 0.5), (0.5, 0), (0.5, 1)]
UV0 = (0.5, 0.5)


def curtain(nu: int, nv: int) -> np.ndarray:
    """A vertical sheet ``x = u``, ``z = v`` with a bulge of 5 cm in ``y``."""
    u, v = np.meshgrid(np.linspace(0, 1, nu), np.linspace(0, 1, nv), indexing="ij")
    return np.stack([u, 0.05 * np.sin(np.pi * u) * np.sin(np.pi * v), v], axis=-1)


def target_offset(t: float) -> np.ndarray:
    """The sliding point's target minus its start: zero at t = 0 (no initial jump)."""
    return np.array(
        [0.13 * np.sin(2 * np.pi * t), 0.02 * np.sin(2 * np.pi * t), 0.13 * np.sin(3 * np.pi * t)]
    )


def run(solver: str, patch: str, mutate=None, steps: int = STEPS):
    """Engine and reference side by side; returns (max error, engine (u, v) history)."""
    degree, (nu, nv) = PATCHES[patch]
    grid = curtain(nu, nv)
    w = ss.World(
        integrator="explicit", timestep=H, gravity=(0, 0, -9.81), solver=solver, epsilon=1e-3
    )
    r = DenseSurfaceWorld(H, (0, 0, -9.81), solver=solver, epsilon=1e-3)
    p = w.add_surface(ss.bspline_surface(grid, degree=degree), **SHEET)
    i = r.add_surface(DenseSurface(grid, degree, **SHEET))
    for k in range(2):
        assert_close(p.knots[k], r.bodies[i].knots[k], ROUNDOFF, f"clamped knots along {'uv'[k]}")
    if mutate is not None:
        mutate(r, r.bodies[i])
    for uv in HELD:
        w.add(ss.FixedPoint(p, uv=uv))
        r.add_surface_fixed_point(i, uv)
    t0 = p.evaluate(np.array(UV0))
    assert_close(t0, r.bodies[i].evaluate(UV0), ROUNDOFF, "P(0.5, 0.5)")
    stake = w.add(ss.SlidingPoint(p, target=t0, uv=UV0))
    sid = r.add_surface_sliding_point(i, UV0, t0)
    err, uvs = 0.0, []
    for k in range(steps):
        target = t0 + target_offset(k * H)
        stake.target = target
        r.constraints[sid].target = target
        w.step(1)
        r.step(1)
        eq = float(np.abs(p.control_points.reshape(-1, 3) - r.bodies[i].q).max())
        es = float(np.abs(np.array(stake.uv) - np.array(r.uv_of(sid))).max())
        err = max(err, eq, es)
        uvs.append(stake.uv)
    assert stake.active, f"{patch} {solver}: the sliding point left the domain"
    return err, np.array(uvs)


@pytest.mark.parametrize("patch", list(PATCHES))
@pytest.mark.parametrize("solver", SOLVERS)
def test_surface_sliding_point_in_motion_equals_the_reference(solver, patch):
    """1000 steps of a fast surface sliding point: engine = dense reference to 1e-9."""
    err, uvs = run(solver, patch)
    rate = np.abs(np.diff(uvs, axis=0)).max(axis=1) / H
    frac = float(np.mean(rate >= FAST))
    both = float(np.mean(np.abs(np.diff(uvs, axis=0)).min(axis=1) / H >= 0.1 * FAST))
    print(f"{patch} {solver}: max |uv dot| {rate.max():.2f} 1/s, >= 1 in {frac:.0%}, err {err:.2e}")
    assert_less(FAST_FRACTION, frac, f"{patch} {solver}: fraction of steps with |uv dot| >= 1")
    assert_less(FAST_FRACTION, both, f"{patch} {solver}: fraction with |udot|, |vdot| >= 0.1")
    assert_less(err, TRAJECTORY, f"{patch} {solver}: max |engine - reference| (q and uv)")


def _m40(world, body):
    world.mixed_term = 0.0


def _m41(world, body):
    world.swap_velocity_derivatives = True


def _m46(world, body):
    body.diag_scale = 4.0


MUTANTS = {
    "M40 no 2 P_uv udot vdot": (_m40, SOLVERS),
    "M41 Pdot_u, Pdot_v swapped": (_m41, SOLVERS),
    # M46 changes eps_j and delta: the epsilon trajectories by O(eps), the exact ones by
    # O(delta) only (1e-8 relative; 1.3e-10 and 4.3e-10 on the real M46 build of
    # bench/mutations.py, below TRAJECTORY), so it is checked with the epsilon solver.
    "M46 diag M x4": (_m46, ("epsilon",)),
}


@pytest.mark.parametrize("mutant", list(MUTANTS))
def test_surface_reference_mutations_are_detected(mutant):
    """The comparison fails by >= MUTATION_MARGIN x TRAJECTORY if the reference is mutated
    as bench/mutations.py mutates the engine (M40, M41, M46)."""
    mutate, solvers = MUTANTS[mutant]
    for solver in solvers:
        err, _ = run(solver, "bicubic-4x5", mutate)
        print(f"{mutant} {solver}: max |engine - mutated reference| {err:.2e}")
        assert_less(MUTATION_MARGIN * TRAJECTORY, err, f"{mutant} {solver}: mutation moves")
