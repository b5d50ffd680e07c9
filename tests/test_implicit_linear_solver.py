"""``linear_solver`` with the implicit integrator (issue 14): the implicit step solves its own
saddle-point system ``[H C^T; C -D]`` (``H = (1 + h gamma) M + h^2 K`` per body) by its dense
Schur complement (``schur``), by sparse LDL^T of the whole system (``kkt``), or, when every
body's ``H`` is the same ``n x n`` band on x, y and z (curves without a material), by the
condensed profile path (``band``, O(n + c)); ``auto`` chooses by cost. ``band`` is refused at
the step for a world with a material curve (its ``H`` couples the axes), with an error naming
the argument, the world unchanged."""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss
from tolerance import SADDLE_PATHS_GEOMETRIC_REL, SADDLE_PATHS_REL, assert_close, assert_less


def _world(integrator: str) -> ss.World:
    w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator=integrator)
    c = w.add_curve(
        ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 12)),
        mass=0.05,
        damping=2.0,
        springs=ss.Springs(stretch=200.0, bend=2.0, samples=2),
    )
    w.add(ss.FixedPoint(c, 0.0))
    w.add(ss.SlidingPoint(c, s=0.6))
    return w


def _material_world() -> ss.World:
    w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator="implicit")
    c = w.add_curve(
        ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 12)),
        density=0.1,
        stretch_stiffness=100.0,
        bend_stiffness=1e-5,
        damping=2.0,
    )
    w.add(ss.FixedPoint(c, 0.0))
    w.add(ss.SlidingPoint(c, s=0.6))
    return w


def test_implicit_band_refuses_a_material_curve_at_the_step():
    w = _material_world()
    w.linear_solver = "band"
    before = w.curves[0].control_points.copy()
    refused = "linear_solver.*'band' with integrator='implicit'.*material"
    with pytest.raises(ValueError, match=refused):
        w.step(1)
    assert np.array_equal(w.curves[0].control_points, before)
    w.linear_solver = "schur"
    w.step(5)  # the same world steps on the Schur path


def _long_rope(linear: str, solver: str) -> ss.World:
    """400 points with the paper's stretch and bend (``H = (1 + h gamma) M + h^2 K``, separable),
    both ends fixed, five sliding rings, gravity: long runs between the rows."""
    w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator="implicit")
    w.solver = solver
    w.linear_solver = linear
    n = 400
    x = np.linspace(0.0, 1.0, n)
    pts = np.stack([x, 0.05 * np.sin(3 * x), np.zeros(n)], axis=1)
    c = w.add_curve(ss.bspline(pts), mass=0.1, stretch=1.0, bend=1e-3, damping=1.0)
    w.add(ss.FixedPoint(c, 0.0))
    w.add(ss.FixedPoint(c, 1.0))
    rings = [w.add(ss.SlidingPoint(c, s=s)) for s in (0.15, 0.3, 0.5, 0.7, 0.85)]
    w.step(60)
    return w, rings


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_implicit_band_matches_the_schur_complement(solver):
    """The condensed profile path (``band``) and the dense Schur complement (``schur``) solve
    the same regularised system (the rows' delta from diag(C H^-1 C^T) on both): the same
    control points and ring parameters after 60 steps to round-off; and the rope sags under
    gravity (the comparison is not of two states at rest)."""
    (wb, rb), (ws, rs) = _long_rope("band", solver), _long_rope("schur", solver)
    qb, qs = wb.curves[0].control_points, ws.curves[0].control_points
    scale = np.abs(qs).max()
    assert_close(qb / scale, qs / scale, SADDLE_PATHS_REL, "control points, band vs schur")
    sb, ss_ = [r.s for r in rb], [r.s for r in rs]
    assert_close(sb, ss_, SADDLE_PATHS_REL, "ring parameters, band vs schur")
    assert_less(0.0, -qs[:, 2].min(), "the rope sagged (m)")


def test_implicit_takes_auto_and_schur_the_same_path():
    """``schur`` is the implicit step's own path, ``auto`` takes it too: identical states."""
    runs = []
    for linear in ("auto", "schur"):
        w = _world("implicit")
        w.linear_solver = linear
        w.step(200)
        assert w.linear_solver == linear
        runs.append(w.curves[0].control_points.copy())
    assert np.array_equal(runs[0], runs[1])


def _rope_on_table(n: int = 40) -> tuple[ss.World, object, object]:
    """A material rope (``H`` couples the axes) dropped onto a plane with friction, a sliding
    ring on it: contact rows (stick and slip) and a free variable in the saddle system."""
    w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator="implicit")
    w.linear_solver = "schur"
    pts = np.array([(0.01 * i, 0.0, 0.0101) for i in range(n)])
    c = w.add_curve(
        ss.bspline(pts),
        density=0.1,
        stretch_stiffness=2.0,
        bend_stiffness=1e-6,
        radius=0.01,
        damping=2.0,
    )
    ring = w.add(ss.SlidingPoint(c, s=0.3))
    table = w.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1), friction=0.5))
    w.step(150)
    return w, table, ring


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_implicit_kkt_matches_the_schur_complement(solver):
    """The sparse LDL^T path (``kkt``) and the dense Schur complement (``schur``) step the
    same settled state (two worlds with the same history) to the same states: control points,
    the ring's parameter and the contact forces to round-off."""
    out = []
    for linear in ("schur", "kkt"):
        w, table, ring = _rope_on_table()
        w.solver = solver
        w.linear_solver = linear
        assert w.linear_solver == linear
        w.step(20)
        forces = sum(k.normal_force for k in table.contacts)
        out.append((w.curves[0].control_points.copy(), len(table.contacts), forces, ring.s))
    (qd, nd, fd, sd), (qs, ns, fs, s2) = out
    assert nd > 10 and nd == ns
    scale = np.abs(qd).max()
    assert_close(qs / scale, qd / scale, SADDLE_PATHS_REL, "control points, kkt vs schur")
    assert_close(fs, fd, SADDLE_PATHS_GEOMETRIC_REL, "normal forces, kkt vs schur", relative=True)
    assert_close(s2, sd, SADDLE_PATHS_REL, "ring parameter, kkt vs schur")
