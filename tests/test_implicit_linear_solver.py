"""``linear_solver`` with the implicit integrator (issue 14): the implicit step solves its own
saddle-point system by a Schur complement (``H = (1 + h gamma) M + h^2 K`` per body), so it
takes ``auto`` and ``schur`` and refuses ``kkt`` and ``band`` (explicit-system factorisations,
``M`` only) with an error naming the argument, the world unchanged."""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss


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


@pytest.mark.parametrize("linear", ["kkt", "band"])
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
