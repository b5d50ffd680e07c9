"""``linear_solver`` with the implicit integrator (issue 14): the implicit step solves its own
saddle-point system ``[H C^T; C -D]`` (``H = (1 + h gamma) M + h^2 K`` per body) by its dense
Schur complement (``schur``) or by sparse LDL^T of the whole system (``kkt``; ``auto`` chooses by
the number of rows), and refuses ``band`` (the explicit system's condensed profile, ``M`` only)
with an error naming the argument, the world unchanged."""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss
from tolerance import SADDLE_PATHS_GEOMETRIC_REL, SADDLE_PATHS_REL, assert_close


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


@pytest.mark.parametrize("linear", ["band"])
def test_implicit_refuses_explicit_system_factorisations(linear):
    w = _world("implicit")
    with pytest.raises(ValueError, match="linear_solver.*integrator='implicit'"):
        w.linear_solver = linear
    assert w.linear_solver == "auto"
    ex = _world("explicit")
    ex.linear_solver = linear
    with pytest.raises(ValueError, match="integrator"):
        ex.integrator = "implicit"
    assert (ex.integrator, ex.linear_solver) == ("explicit", linear)
    ex.step(5)  # still steps with its explicit factorisation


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
    f_tol = SADDLE_PATHS_GEOMETRIC_REL if solver == "epsilon" else SADDLE_PATHS_REL
    assert_close(fs, fd, f_tol, "normal forces, kkt vs schur", relative=True)
    assert_close(s2, sd, SADDLE_PATHS_REL, "ring parameter, kkt vs schur")
