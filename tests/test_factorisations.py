"""The factorisations of the constraint system from Python: Schur complement vs sparse KKT vs
the condensed profile LDL^T ordered by parameter (issue 14, solver/band/).

``world.linear_solver`` = "schur" | "kkt" | "band" forces one path (docs/python-api.md;
"auto" picks by a cost model). All solve the same quasi-definite system (*) of
crates/slidespline/src/solver, so trajectories must agree to round-off amplified by the step
map (FACTORISATION_MATCH) over a few hundred steps, for both resolutions of the free
variables, on scenes with many constraints: a long rope sliding fast through 32 rings, and
shipped scenes (curves and surfaces). The KKT
path's symbolic analyses counter shows that the forced path is the one that ran.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
import slidespline as ss
from slidespline.scene import load_scene
from tolerance import FACTORISATION_MATCH, MOVED, assert_close, assert_less

H = 1e-3
STEPS = 300
RINGS = 32


def _rope_through_rings(solver, linear):
    world = ss.World(integrator="explicit", timestep=H, gravity=(0.0, 0.0, -9.81), solver=solver)
    world.linear_solver = linear
    n = 100
    q0 = ref.straight_points(n, (0.0, 0.0, 0.0), (3.0, 0.0, 0.0))
    curve = world.add_curve(ss.bspline(q0), mass=2.0, stretch=0.2, bend=1e-6, damping=0.5)
    curve.velocities = np.broadcast_to([0.8, 0.0, 0.0], q0.shape).copy()  # slides through
    rings = [world.add(ss.SlidingPoint(curve, s=s)) for s in np.linspace(0.2, 0.75, RINGS)]
    return world, [curve], rings


def _state(world, bodies, constraints):
    q = np.concatenate([np.asarray(b.control_points).reshape(-1) for b in bodies])
    v = np.concatenate([np.asarray(b.velocities).reshape(-1) for b in bodies])
    free = []
    for c in constraints:
        if hasattr(c, "free_parameters"):
            free += list(c.free_parameters)
        elif getattr(c, "uv", None) is not None:
            free += list(c.uv)
        elif getattr(c, "s1", None) is not None:
            free += [c.s1, c.s2]
        elif getattr(c, "s", None) is not None:
            free.append(c.s)
    return q, v, np.array(free, float)


def _compare(runs, what, names=("schur", "kkt", "band")):
    """Every run against the first (the Schur path's)."""
    qa, va, fa = runs[0]
    for name, (qb, vb, fb) in zip(names[1:], runs[1:]):
        print(f"{what}, {name}: |dq| {np.abs(qb - qa).max():.2e}, |dv| {np.abs(vb - va).max():.2e}")
        assert_close(qb, qa, FACTORISATION_MATCH, f"{what}: control points, {name} vs schur")
        assert_close(vb, va, FACTORISATION_MATCH * 100, f"{what}: velocities, {name} vs schur")
        assert_close(fb, fa, FACTORISATION_MATCH, f"{what}: free parameters, {name} vs schur")


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_kkt_equals_schur_rope_through_32_rings(solver):
    """A 100-point rope moving at 0.8 m/s through 32 rings (96 constraint rows, 32 free
    variables), gravity: 300 steps with the Schur path, the sparse KKT path and the profile
    path give the same control points and ring parameters to FACTORISATION_MATCH (velocities
    to 100x that: they are differences of positions divided by h)."""
    runs = []
    for linear in ("schur", "kkt", "band"):
        world, bodies, rings = _rope_through_rings(solver, linear)
        start = np.array([r.s for r in rings])
        world.step(STEPS)
        assert world.linear_solver == linear
        analyses = world.kkt_analyses
        if linear == "kkt":
            assert_less(0.5, analyses, "the KKT path ran (symbolic analyses)")
        else:
            assert analyses == 0, f"the {linear} run used the KKT path ({analyses} analyses)"
        assert all(r.active for r in rings)
        moved = float(np.abs(np.array([r.s for r in rings]) - start).min())
        assert_less(MOVED, moved, "every ring slid")
        runs.append(_state(world, bodies, rings))
    _compare(runs, f"rope through {RINGS} rings ({solver})")


# Scenes stepped by the explicit integrator: the implicit step (shoelace, spiral-lace, suture
# since issue 14) factors its own saddle-point system whatever linear_solver says (kkt_analyses
# stays 0), so those are not compared here.
SCENES = ["fixed-vs-sliding", "direct-edit", "hanging-knot", "double-sliding", "two-patches"]


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
@pytest.mark.parametrize("name", SCENES)
def test_kkt_equals_schur_shipped_scene(name, solver):
    """A shipped scene (its script running) for 300 steps with each path forced (schur, kkt,
    band): same state to FACTORISATION_MATCH."""
    runs = []
    for linear in ("schur", "kkt", "band"):
        sc = load_scene(name)
        sc.world.solver = solver
        sc.world.linear_solver = linear
        sc.advance(steps=STEPS)
        bodies = list(sc.bodies.values())
        for b in bodies:
            assert np.all(np.isfinite(b.control_points)), f"{name}: non-finite state"
        if linear == "kkt":
            assert_less(0.5, sc.world.kkt_analyses, "the KKT path ran")
        runs.append(_state(sc.world, bodies, sc.world.constraints))
    _compare(runs, f"{name} ({solver})")
