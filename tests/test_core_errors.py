"""Bad input raises ValueError/TypeError naming the argument, and leaves the world unchanged.

Contract (docs/python-api.md, "Errors"): "Bad input raises ValueError/TypeError naming the
argument (e.g. "timestep must be > 0, got -1"); the world is unchanged." Each test takes a
snapshot (plus the curve and constraint lists and the world's settings) before the bad call
and compares after it.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
import slidespline as ss

ERRORS = (ValueError, TypeError)


def make_curve(make, *args, **kwargs):
    """Build a shape and add it to a fresh world. The implementation validates some shape
    arguments (degree, knots, point count) only in add_curve, not in ss.bspline (deviation
    from a strict reading of docs/python-api.md; accepted: the error still precedes any change
    to a world). Returns the fresh world."""
    world = ss.World(integrator="explicit")
    world.add_curve(make(*args, **kwargs), mass=1.0)
    return world


@pytest.fixture
def scene():
    """A small world that has already run: curve, two constraints, a probe."""
    world = ss.World(integrator="explicit", timestep=1e-3, gravity=(0.0, 0.0, -9.81))
    curve = world.add_curve(ss.bspline(ref.straight_points(8)), mass=1.0, stretch=1.0, bend=0.01)
    fixed = world.add(ss.FixedPoint(curve, 0.0))
    slide = world.add(ss.SlidingPoint(curve, s=0.6))
    world.step(10)
    return world, curve, fixed, slide


def full_state(world):
    return {
        "snapshot": world.snapshot(),
        "n_curves": len(world.curves),
        "constraints": [c.kind for c in world.constraints],
        "settings": (world.timestep, tuple(world.gravity), world.solver, world.epsilon, world.tau),
        "q": [np.array(c.control_points) for c in world.curves],
        "time": world.time,
    }


@pytest.fixture
def unchanged(scene, same_state):
    """Context manager: the bad call raises an error naming ``name``; world state is unchanged."""
    world = scene[0]

    class _Check:
        def __init__(self, name, errors=ERRORS):
            self.name, self.errors = name, errors

        def __enter__(self):
            self.before = full_state(world)
            self.raises = pytest.raises(self.errors, match=rf"(?i)\b{self.name}\b")
            self.raises.__enter__()
            return self

        def __exit__(self, *exc):
            handled = self.raises.__exit__(*exc)
            same_state(self.before, full_state(world), f"state after bad '{self.name}'")
            return handled

    return _Check


# --------------------------------------------------------------------------------------------
# shapes


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_points(bad):
    """NaN or inf in the control points of a shape is rejected and names 'points'."""
    pts = ref.straight_points(6)
    pts[2, 1] = bad
    for make in (ss.bspline, ss.uniform_bspline, ss.catmull_rom):
        with pytest.raises(ValueError, match=r"\bpoints\b"):
            make(pts)


@pytest.mark.parametrize(
    "pts", [np.zeros((6, 2)), np.zeros(6), np.zeros((6, 3, 1)), np.zeros((0, 3))]
)
def test_wrong_point_shapes(pts):
    """Control points must be (n, 3): other shapes raise and name 'points'."""
    with pytest.raises(ERRORS, match=r"\bpoints\b"):
        make_curve(ss.bspline, pts)


def test_too_few_points_for_degree():
    """A clamped B-spline of degree p needs at least p + 1 control points."""
    with pytest.raises(ValueError, match=r"\bpoints\b|\bdegree\b"):
        make_curve(ss.bspline, ref.straight_points(3), degree=3)


@pytest.mark.parametrize("degree", [1, 0, -2])
def test_degree_below_two(degree):
    """Degree < 2 is rejected (the bending energy needs b''), naming 'degree'."""
    with pytest.raises(ValueError, match=r"\bdegree\b"):
        make_curve(ss.bspline, ref.straight_points(6), degree=degree)


def test_non_integer_degree():
    with pytest.raises(ERRORS, match=r"\bdegree\b"):
        make_curve(ss.bspline, ref.straight_points(6), degree="three")


def test_knots_decreasing_or_wrong_length():
    """User knots must be non-decreasing, finite and of length n + degree + 1."""
    pts = ref.straight_points(6)
    good = ref.clamped_knots(6, 3)
    decreasing = good.copy()
    decreasing[5], decreasing[4] = decreasing[4], decreasing[5] + 0.1
    assert np.any(np.diff(decreasing) < 0)
    for bad in (decreasing, good[:-1], np.append(good, 1.0), np.where(good > 0.5, np.nan, good)):
        with pytest.raises(ValueError, match=r"\bknots\b"):
            make_curve(ss.bspline, pts, degree=3, knots=bad)
    # all knots equal: the domain cannot be rescaled to [0, 1]
    with pytest.raises(ValueError, match=r"\bknots\b"):
        make_curve(ss.bspline, pts, degree=3, knots=np.zeros(10))
    world = make_curve(ss.bspline, pts, degree=3, knots=2.0 * good + 1.0)  # valid, for contrast
    assert world.curves[0].degree == 3


# --------------------------------------------------------------------------------------------
# world


@pytest.mark.parametrize("dt", [0.0, -1.0, np.nan, np.inf])
def test_world_timestep_must_be_positive(dt):
    with pytest.raises(ValueError, match=r"\btimestep\b"):
        ss.World(integrator="explicit", timestep=dt)


@pytest.mark.parametrize("dt", [0.0, -1e-3, np.nan])
def test_set_timestep_must_be_positive(dt, scene, unchanged):
    world = scene[0]
    with unchanged("timestep", ValueError):
        world.timestep = dt


def test_unknown_solver(scene, unchanged):
    with pytest.raises(ValueError, match=r"\bsolver\b"):
        ss.World(integrator="explicit", solver="newton")
    world = scene[0]
    with unchanged("solver", ValueError):
        world.solver = "implicit"


@pytest.mark.parametrize("eps", [0.0, -1.0, np.nan])
def test_epsilon_must_be_positive(eps, scene, unchanged):
    with pytest.raises(ValueError, match=r"\bepsilon\b"):
        ss.World(integrator="explicit", epsilon=eps)
    with unchanged("epsilon", ValueError):
        scene[0].epsilon = eps


@pytest.mark.parametrize("tau", [0.0, -1.0])
def test_tau_must_be_positive(tau, scene, unchanged):
    with pytest.raises(ValueError, match=r"\btau\b"):
        ss.World(integrator="explicit", tau=tau)
    with unchanged("tau", ValueError):
        scene[0].tau = tau


@pytest.mark.parametrize("g", [(0.0, 0.0), (0.0, np.nan, 0.0), "down"])
def test_gravity_must_be_a_finite_3_vector(g, scene, unchanged):
    with pytest.raises(ERRORS, match=r"\bgravity\b"):
        ss.World(integrator="explicit", gravity=g)
    with unchanged("gravity"):
        scene[0].gravity = g


@pytest.mark.parametrize("mass", [0.0, -1.0, np.nan])
def test_mass_must_be_positive(mass, scene, unchanged):
    world = scene[0]
    with unchanged("mass", ValueError):
        world.add_curve(ss.bspline(ref.straight_points(6)), mass=mass)


@pytest.mark.parametrize("arg", ["stretch", "bend", "damping"])
def test_negative_material_parameters(arg, scene, unchanged):
    world = scene[0]
    with unchanged(arg, ValueError):
        world.add_curve(ss.bspline(ref.straight_points(6)), mass=1.0, **{arg: -1.0})


def test_step_count_must_be_non_negative_integer(scene, unchanged):
    world = scene[0]
    with unchanged("n"):
        world.step(-1)
    with unchanged("n", TypeError):
        world.step(1.5)


# --------------------------------------------------------------------------------------------
# curve handle


@pytest.mark.parametrize("attr", ["control_points", "velocities"])
def test_set_non_finite_or_misshaped_state(attr, scene, unchanged):
    """Writing NaN, inf or a wrong shape into control points / velocities is rejected."""
    curve = scene[1]
    bad_nan = np.array(curve.control_points)
    bad_nan[3, 2] = np.nan
    bad_inf = np.array(curve.control_points)
    bad_inf[0, 0] = np.inf
    for bad in (bad_nan, bad_inf, np.zeros((curve.n + 1, 3)), np.zeros((curve.n, 2))):
        with unchanged(attr):
            setattr(curve, attr, bad)


def test_evaluate_outside_domain(scene, unchanged):
    curve = scene[1]
    for s in (-0.1, 1.1, np.nan):
        with unchanged("s", ValueError):
            curve.evaluate(s)
    with unchanged("order", ValueError):
        curve.derivative(0.5, order=-1)


# --------------------------------------------------------------------------------------------
# constraints


@pytest.mark.parametrize("s", [-0.01, 1.01, np.nan, np.inf])
def test_constraint_parameter_outside_unit_interval(s, scene, unchanged):
    """Every curve parameter must lie in [0, 1]: FixedPoint s, SlidingPoint s, RunningKnot s
    and anchor, DoubleSliding s1/s2, Probe s."""
    world, curve = scene[0], scene[1]
    with unchanged("s", ValueError):
        world.add(ss.FixedPoint(curve, s))
    with unchanged("s", ValueError):
        world.add(ss.SlidingPoint(curve, s=s))
    with unchanged("s", ValueError):
        world.add(ss.RunningKnot(curve, s=s, anchor=0.2))
    with unchanged("anchor", ValueError):
        world.add(ss.RunningKnot(curve, s=0.7, anchor=s))
    with unchanged("s1", ValueError):
        world.add(ss.DoubleSliding(curve, s1=s, s2=0.5))
    with unchanged("s2", ValueError):
        world.add(ss.DoubleSliding(curve, s1=0.5, s2=s))
    with unchanged("s", ValueError):
        world.add(ss.Probe(curve, s))


@pytest.mark.parametrize("axes", ["", "xq", "w", "xx", 3])
def test_unknown_axes(axes, scene, unchanged):
    world, curve = scene[0], scene[1]
    with unchanged("axes"):
        world.add(ss.FixedPoint(curve, 0.5, axes=axes))
    with unchanged("axes"):
        world.add(ss.FixedControlPoint(curve, 2, axes=axes))


@pytest.mark.parametrize("on_exit", ["bounce", "", None])
def test_bad_on_exit(on_exit, scene, unchanged):
    world, curve = scene[0], scene[1]
    with unchanged("on_exit"):
        world.add(ss.SlidingPoint(curve, s=0.4, on_exit=on_exit))
    with unchanged("on_exit"):
        world.add(ss.RunningKnot(curve, s=0.7, anchor=0.2, on_exit=on_exit))


def test_bad_targets(scene, unchanged):
    """Targets must be finite 3-vectors, at construction and when reassigned."""
    world, curve, fixed = scene[0], scene[1], scene[2]
    for bad in ([0.0, 1.0], [0.0, np.nan, 1.0], [np.inf, 0.0, 0.0]):
        with unchanged("target"):
            world.add(ss.FixedPoint(curve, 0.5, target=bad))
        with unchanged("target"):
            world.add(ss.SlidingPoint(curve, target=bad, s=0.5))
        with unchanged("target"):
            fixed.target = bad


@pytest.mark.parametrize("index", [-1, 8, 100])
def test_fixed_control_point_index_out_of_range(index, scene, unchanged):
    world, curve = scene[0], scene[1]
    with unchanged("index"):
        world.add(ss.FixedControlPoint(curve, index))


@pytest.mark.parametrize("stiffness", [-1.0, np.nan])
def test_probe_stiffness(stiffness, scene, unchanged):
    world, curve = scene[0], scene[1]
    with unchanged("stiffness", ValueError):
        world.add(ss.Probe(curve, 0.5, stiffness=stiffness))


def test_constraint_on_a_curve_of_another_world(scene, unchanged):
    """A constraint built on a curve of world A cannot be added to world B (names 'curve');
    neither world changes."""
    world, curve = scene[0], scene[1]
    other = ss.World(integrator="explicit", timestep=1e-3)
    other_curve = other.add_curve(ss.bspline(ref.straight_points(6)), mass=1.0)
    other_before = other.snapshot()
    with unchanged("curve"):
        world.add(ss.FixedPoint(other_curve, 0.5))
    with unchanged("curve"):
        world.add(ss.Probe(other_curve, 0.5))
    with pytest.raises(ERRORS, match=r"\bcurve\b"):
        other.add(ss.FixedPoint(curve, 0.5))
    assert len(other.constraints) == 0
    np.testing.assert_equal(other.snapshot(), other_before)


def test_add_same_constraint_twice(scene, unchanged):
    world, fixed = scene[0], scene[2]
    # the message names the object ("this FixedPoint is already in a world")
    with unchanged("(constraint|FixedPoint)", ValueError):
        world.add(fixed)


def test_remove_constraint_twice(scene, same_state):
    """Removing works once; a second removal raises ValueError naming the constraint and the
    world keeps its (already reduced) state."""
    world, slide = scene[0], scene[3]
    n_before = len(world.constraints)
    world.remove(slide)
    assert len(world.constraints) == n_before - 1
    before = full_state(world)
    with pytest.raises(ValueError, match=r"(?i)constraint"):
        world.remove(slide)
    same_state(before, full_state(world), "state after removing twice")


def test_remove_foreign_object(scene, unchanged):
    world, curve = scene[0], scene[1]
    with unchanged("constraint", ERRORS):
        world.remove(ss.FixedPoint(curve, 0.5))  # never added
    with unchanged("constraint", ERRORS):
        world.remove("not a constraint")


def test_restore_rejects_foreign_or_corrupt_snapshot(scene, unchanged):
    """restore() of a snapshot with wrong shapes or NaN is rejected without a partial write."""
    world = scene[0]
    snap = world.snapshot()
    other = ss.World(integrator="explicit")
    other.add_curve(ss.bspline(ref.straight_points(5)), mass=1.0)
    with unchanged("snap(shot)?", ERRORS):
        world.restore(other.snapshot())
    with unchanged("snap(shot)?", ERRORS):
        world.restore({"nonsense": 1})
    # sanity: a valid restore works and round-trips
    world.step(5)
    world.restore(snap)
    np.testing.assert_equal(world.snapshot(), snap)


def test_clock_setter_rejects_bad_times_and_keeps_the_state():
    """world.time is assignable (a loaded scene sets its clock) but only to a finite t >= 0;
    a refused value changes nothing, an accepted one changes only the clock."""
    world = ss.World(integrator="explicit")
    curve = world.add_curve(ss.bspline(ref.straight_points(6)), mass=1.0)
    world.step(3)
    before = curve.control_points
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="^time"):
            world.time = bad
    with pytest.raises(TypeError, match="^time"):
        world.time = "soon"
    assert world.time == pytest.approx(3 * world.timestep)
    world.time = 12.5
    assert world.time == 12.5
    np.testing.assert_array_equal(curve.control_points, before)
