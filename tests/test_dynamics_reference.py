"""The engine in motion against the dense reference integrator (tests/dense_dynamics.py).

Each test builds one world twice, with the public API (``import slidespline as ss``) and with
the dense NumPy reference written from the paper (eq. 7-13) and the engine's documented step
(semi-implicit Euler, Baumgarte with tau = 2h, domain exit), drives both identically (ring
targets or rope ends moved every step) and asserts that the control points and the free
parameters agree to :data:`tolerance.TRAJECTORY` at every step, for both resolutions
(``epsilon``, eq. 13, and ``exact``, system 12).

The scenes are chosen to be sensitive to the physics of sliding: curved ropes sliding fast
(``|sdot| >= 1 1/s`` for a good part of the run, asserted), gravity, stretch, bend, damping
and the paper's discrete springs. :func:`test_reference_mutations_are_detected` keeps them
sensitive: the comparison fails by orders of magnitude if the reference drops the ``sdot``
terms of eq. 10, flips the sign of ``sdd`` or changes the mass matrix by 1 % keeping its
row sums (issue 13).

Scenes avoid the degenerate configurations of the free-parameter constraints (a double
sliding with ``s1 -> s2``, a running knot with ``s -> anchor``): there the constraint rows
vanish, the motion amplifies round-off without bound, and no two implementations agree.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest
import slidespline as ss
from dense_dynamics import DenseCurve, DenseWorld
from scipy import optimize
from tolerance import (
    ACCELERATION_MATCH,
    FINITE_DIFFERENCE,
    ROUNDOFF,
    TRAJECTORY,
    assert_close,
    assert_less,
)

H = 1e-3
SOLVERS = ("epsilon", "exact")
#: Fast sliding: at least this |sdot| (1/s, issue 13) ...
FAST = 1.0
#: ... during at least this fraction of the steps of the sliding scenes.
FAST_FRACTION = 0.2
#: A degree of freedom left free by a constraint must visibly move in its scene (m, or s).
MOVES = 0.05
#: A released clamp's parameter must slide back inside by at least this much (in s).
RELEASED = 0.02
#: A mutation of the reference must move the trajectories by this many TRAJECTORY (issue 13:
#: the test must fail by a large margin, not by luck).
MUTATION_MARGIN = 1e3


class Pair:
    """The same world in the engine and in the dense reference, stepped side by side."""

    def __init__(self, solver: str, epsilon: float = 1e-3, gravity=(0.0, 0.0, -9.81)):
        self.w = ss.World(
            integrator="explicit", timestep=H, gravity=gravity, solver=solver, epsilon=epsilon
        )
        self.r = DenseWorld(H, gravity, solver=solver, epsilon=epsilon)
        self.curves: list[tuple[ss.Curve, int]] = []
        #: (name, engine getter, reference free-variable id)
        self.free: list[tuple[str, callable, int]] = []
        self.err_q = 0.0
        self.err_s = 0.0
        self.history: dict[str, list[float]] = {}
        self.ref_history: dict[str, list[float]] = {}

    # building --------------------------------------------------------------------------
    def curve(self, pts, springs=None, **kw):
        sp = None if springs is None else ss.Springs(*springs)
        c = self.w.add_curve(ss.bspline(pts), springs=sp, **kw)
        i = self.r.add_curve(DenseCurve(pts, springs=springs, **kw))
        assert_close(c.knots, self.r.bodies[i].t, ROUNDOFF, "clamped uniform knots")
        self.curves.append((c, i))
        return c, i

    def add(self, engine_constraint, rid: int, free=()):
        """A constraint built on both sides; ``free`` = ((name, getter, ref id), ...)."""
        self.w.add(engine_constraint)
        for name, getter, fid in free:
            self.free.append((name, lambda c=engine_constraint, g=getter: g(c), fid))
            self.history[name] = []
            self.ref_history[name] = []
        return engine_constraint, rid

    def set_target(self, pair, target) -> None:
        c, rid = pair
        c.target = target
        self.r.constraints[rid].target = np.asarray(target, dtype=float)

    # running ---------------------------------------------------------------------------
    def step(self) -> None:
        self.w.step(1)
        self.r.step(1)
        for c, i in self.curves:
            self.err_q = max(self.err_q, float(np.abs(c.control_points - self.r.bodies[i].q).max()))
        for name, get, fid in self.free:
            s = get()
            self.err_s = max(self.err_s, abs(s - self.r.free[fid].value))
            self.history[name].append(s)
            self.ref_history[name].append(self.r.free[fid].value)

    @property
    def error(self) -> float:
        return max(self.err_q, self.err_s)

    def sdot(self, name: str) -> np.ndarray:
        """The engine's ``sdot`` after each step (``sigma += h sigmadot``)."""
        return np.diff(self.history[name]) / H


@dataclass
class Scene:
    """A pair, how it is driven, how long, and which free parameters must slide fast."""

    pair: Pair
    drive: callable
    steps: int
    fast: list[str] = field(default_factory=list)
    handles: list = field(default_factory=list)

    def run(self) -> Pair:
        p = self.pair
        for k in range(self.steps):
            self.drive(k * H)
            p.step()
        return p

    def run_and_check(self, what: str) -> float:
        self.run()
        return self.check(what)

    def check(self, what: str) -> float:
        """After :meth:`run`: the constraints are still active, the sliding is fast, the
        trajectories agree. Returns the error (printed for the report)."""
        p = self.pair
        for h in self.handles:
            assert h.active, f"{what}: {h!r} left the domain"
        for name in self.fast:
            sd = np.abs(p.sdot(name))
            frac = float(np.mean(sd >= FAST))
            print(f"{what}: {name} max |sdot| {sd.max():.2f} 1/s, |sdot| >= 1 in {frac:.0%}")
            assert_less(FAST_FRACTION, frac, f"{what}: fraction of steps with |{name}dot| >= 1")
        assert_less(p.error, TRAJECTORY, f"{what}: max |engine - reference| (q and s)")
        print(f"{what}: max error q {p.err_q:.2e}, s {p.err_s:.2e}")
        return p.error


S_OF = lambda c: c.s  # noqa: E731


def arc(n: int, sag: float = 0.3, bulge: float = 0.1) -> np.ndarray:
    """A curved rope from (0,0,0) to (1,0,0) sagging in z and bulging in y."""
    x = np.linspace(0.0, 1.0, n)
    return np.c_[x, bulge * np.sin(np.pi * x), -sag * np.sin(np.pi * x)]


ROPE = dict(mass=0.1, stretch=10.0, bend=0.01, damping=2.0)


def held_rope(p: Pair, n: int = 10, kw=ROPE, springs=None):
    c, i = p.curve(arc(n), springs=springs, **kw)
    for s0 in (0.0, 1.0):
        p.add(ss.FixedPoint(c, s=s0), p.r.add_fixed_point(i, s0))
    return c, i


def ring_on(p: Pair, c, i, s0: float, name: str, on_exit: str = "release"):
    t0 = c.evaluate(s0)
    fid = len(p.r.free)
    ring = p.add(
        ss.SlidingPoint(c, target=t0, s=s0, on_exit=on_exit),
        p.r.add_sliding_point(i, s0, t0, on_exit=on_exit),
        free=[(name, S_OF, fid)],
    )
    return ring, t0


# ---- scenes -------------------------------------------------------------------------------
def one_ring(solver: str) -> Scene:
    """A curved rope held at both ends; a ring at s = 0.5 swept +-0.3 m along x at 1 Hz
    (and +-0.05 m in z at 2 Hz)."""
    p = Pair(solver)
    c, i = held_rope(p)
    ring, t0 = ring_on(p, c, i, 0.5, "s")

    def drive(t):
        p.set_target(ring, t0 + [0.3 * np.sin(2 * np.pi * t), 0.0, 0.05 * np.sin(4 * np.pi * t)])

    return Scene(p, drive, 3000, ["s"], [ring[0]])


def three_rings(solver: str) -> Scene:
    """Three rings on a rope with the paper's discrete springs (rest lengths from the initial
    shape), swept along x (+-0.15 m) and y at 1 Hz with phases 0, 1/3, 2/3."""
    p = Pair(solver)
    kw = dict(mass=0.1, stretch=1.0, bend=0.01, damping=2.0)
    c, i = held_rope(p, n=12, kw=kw, springs=(50.0, 1.0, 2))
    rings = [ring_on(p, c, i, s0, f"s{k}") for k, s0 in enumerate((0.25, 0.5, 0.75))]

    def drive(t):
        for k, (ring, t0) in enumerate(rings):
            ph, ph0 = 2 * np.pi * (t + k / 3), 2 * np.pi * k / 3
            d = [0.15 * (np.sin(ph) - np.sin(ph0)), 0.03 * (np.cos(ph) - np.cos(ph0)), 0.0]
            p.set_target(ring, t0 + d)

    return Scene(p, drive, 3000, ["s0", "s1", "s2"], [r[0] for r, _ in rings])


def loop_rope(n: int = 12) -> tuple[np.ndarray, float, float]:
    """A rope with a loop (a prolate cycloid, bent out of plane symmetrically) and the two
    parameters where it crosses itself, ``P(s) = P(a)``, solved on the reference's spline."""
    th = np.linspace(-np.pi, np.pi, n)
    pts = np.c_[0.1 * (th - 2.0 * np.sin(th)), 0.05 * np.cos(th), -0.2 * np.cos(th)]
    c = DenseCurve(pts)
    xz = [0, 2]  # y is even in th, so the crossing in the xz plane is a crossing in 3-D
    s, a = optimize.fsolve(lambda x: (c.evaluate(x[0]) - c.evaluate(x[1]))[xz], [0.2, 0.8])
    return pts, float(s), float(a)


LOOP = dict(mass=0.1, stretch=0.1, bend=0.001, damping=1.0)
LOOP_SPRINGS = (100.0, 5.0, 2)


def loop_scene(solver: str, knot: str) -> Scene:
    """The loop held by its ends, moved at 1 Hz: pulled apart and pushed together (+-0.1 m,
    running knot) or both down and up (+-0.2 m, double sliding, with two points of the loop
    held so that it cannot slip out): the knot slides."""
    p = Pair(solver)
    pts, s, a = loop_rope()
    c, i = p.curve(pts, springs=LOOP_SPRINGS, **LOOP)
    assert_close(c.evaluate(s), c.evaluate(a), ROUNDOFF, "the loop crosses itself at (s, a)")
    ends = [p.add(ss.FixedPoint(c, s=e), p.r.add_fixed_point(i, e)) for e in (0.0, 1.0)]
    fid = len(p.r.free)
    if knot == "running":
        k = p.add(ss.RunningKnot(c, s, a), p.r.add_running_knot(i, s, a), free=[("s", S_OF, fid)])
        fast = ["s"]
    else:
        for h in (0.4, 0.6):
            p.add(ss.FixedPoint(c, s=h), p.r.add_fixed_point(i, h))
        k = p.add(
            ss.DoubleSliding(c, s, a),
            p.r.add_double_sliding(i, s, a),
            free=[("s1", lambda c: c.s1, fid), ("s2", lambda c: c.s2, fid + 1)],
        )
        fast = ["s1", "s2"]
    e0, e1 = pts[0].copy(), pts[-1].copy()

    def drive(t):
        if knot == "running":
            d = np.array([-0.1 * np.sin(2 * np.pi * t), 0.0, 0.0])
            p.set_target(ends[0], e0 + d)
            p.set_target(ends[1], e1 - d)
        else:
            d = np.array([0.0, 0.0, -0.2 * np.sin(2 * np.pi * t)])
            p.set_target(ends[0], e0 + d)
            p.set_target(ends[1], e1 + d)

    return Scene(p, drive, 3000, fast, [k[0]])


def ring_with(solver: str, extra: str) -> Scene:
    """One ring on the held curved rope, swept +-0.2 m along x, with ``extra`` at the ring's
    free ``s`` (shared): ``P'(s) = T``, ``P'(s) || T`` or ``P''(s) = C`` (paper section 6),
    with T and C the values at the start."""
    p = Pair(solver)
    c, i = held_rope(p)
    ring, t0 = ring_on(p, c, i, 0.5, "s")
    if extra == "tangent":
        tan = c.derivative([0.5], order=1)[0]
        p.add(ss.TangentSliding(ring[0], tangent=tan), p.r.add_tangent(ring[1], tan))
    elif extra == "direction":
        tan = c.derivative([0.5], order=1)[0]
        p.add(
            ss.TangentSliding(ring[0], tangent=tan, direction_only=True),
            p.r.add_tangent(ring[1], tan, direction_only=True),
        )
    else:
        cur = c.derivative([0.5], order=2)[0]
        p.add(ss.CurvatureSliding(ring[0], curvature=cur), p.r.add_curvature(ring[1], cur))

    def drive(t):
        p.set_target(ring, t0 + [0.2 * np.sin(2 * np.pi * t), 0.0, 0.05 * np.sin(4 * np.pi * t)])

    return Scene(p, drive, 1500, ["s"], [ring[0]])


def control_point_and_xz(solver: str) -> Scene:
    """A rope hung by its first control point (``FixedControlPoint``, moved on a circle)
    with its end held in x and z only (``FixedPoint(axes="xz")``, free along y); a ring
    swept +-0.3 m along y drags the rope sideways."""
    p = Pair(solver)
    c, i = p.curve(arc(10), **ROPE)
    q0 = c.control_points[0].copy()
    head = p.add(ss.FixedControlPoint(c, 0), p.r.add_fixed_control_point(i, 0))
    p.add(ss.FixedPoint(c, s=1.0, axes="xz"), p.r.add_fixed_point(i, 1.0, axes="xz"))
    ring, t0 = ring_on(p, c, i, 0.6, "s")

    def drive(t):
        w = 2 * np.pi * t
        p.set_target(head, q0 + 0.1 * np.array([np.cos(w) - 1.0, np.sin(w), 0.0]))
        p.set_target(ring, t0 + [0.0, 0.3 * np.sin(w), 0.0])

    return Scene(p, drive, 1500, [], [ring[0]])


CLAMP_ROPE = dict(mass=0.1, stretch=0.1, bend=0.001, damping=1.0)
CLAMP_SPRINGS = (50.0, 1.0, 2)


def clamp(solver: str, end: float = 1.0, on_exit: str = "clamp") -> Scene:
    """A rope with discrete springs held at one end, through a ring 0.2 from its other end
    (``end``) that moves away along the rope at 1 m/s for 0.4 s, then back: the rope's end
    reaches the ring; with ``on_exit="clamp"`` it is held there while the ring drags it and
    released when the ring pushes it back, three times; with ``"release"`` the ring lets the
    rope go. ``end = 0`` is the mirror image (control points reversed, P(s) -> P(1 - s))."""
    p = Pair(solver)
    pts = arc(10, sag=0.2)
    if end == 0.0:
        pts = pts[::-1].copy()
    c, i = p.curve(pts, springs=CLAMP_SPRINGS, **CLAMP_ROPE)
    p.add(ss.FixedPoint(c, s=1.0 - end), p.r.add_fixed_point(i, 1.0 - end))
    s0 = 0.8 if end == 1.0 else 0.2
    ring, t0 = ring_on(p, c, i, s0, "s", on_exit=on_exit)

    def drive(t):  # the same motion in space for both ends
        d = t if t < 0.4 else 0.8 - t
        p.set_target(ring, t0 + [d, 0.0, 0.0])

    return Scene(p, drive, 1000, [], [ring[0]] if on_exit == "clamp" else [])


def two_ropes(solver: str) -> Scene:
    """Two curved ropes crossing, joined at their midpoints by a ``Link`` that slides on both
    (``slide_a``, ``slide_b``: a carabiner); rope a is held at both ends, rope b's ends are
    swept +-0.1 m along x and y: the joint slides along both ropes."""
    p = Pair(solver)
    a, ia = p.curve(arc(10), **ROPE)
    pts_b = arc(11, sag=0.1, bulge=0.2)[:, [1, 0, 2]]  # along y
    pts_b += a.evaluate(0.5) - DenseCurve(pts_b).evaluate(0.5)
    b, ib = p.curve(pts_b, **ROPE)
    for s0 in (0.0, 1.0):
        p.add(ss.FixedPoint(a, s=s0), p.r.add_fixed_point(ia, s0))
    ends = [p.add(ss.FixedPoint(b, s=s0), p.r.add_fixed_point(ib, s0)) for s0 in (0.0, 1.0)]
    fid = len(p.r.free)
    link = p.add(
        ss.Link(a, b, 0.5, 0.5, slide_a=True, slide_b=True),
        p.r.add_link(ia, 0.5, True, ib, 0.5, True),
        free=[
            ("sa", lambda c: c.free_parameters[0], fid),
            ("sb", lambda c: c.free_parameters[1], fid + 1),
        ],
    )
    e = [pts_b[0].copy(), pts_b[-1].copy()]

    def drive(t):
        d = np.array([0.1 * np.sin(2 * np.pi * t), 0.05 * np.sin(4 * np.pi * t), 0.0])
        p.set_target(ends[0], e[0] + d)
        p.set_target(ends[1], e[1] + d)

    return Scene(p, drive, 1500, ["sa", "sb"], [link[0]])


# ---- fast sliding: rings, running knot, double sliding -----------------------------------
@pytest.mark.parametrize("solver", SOLVERS)
def test_one_ring_fast_sliding(solver):
    one_ring(solver).run_and_check(f"one ring, 3000 steps ({solver})")


@pytest.mark.parametrize("solver", SOLVERS)
def test_three_rings_fast_sliding(solver):
    three_rings(solver).run_and_check(f"three rings with springs, 3000 steps ({solver})")


@pytest.mark.parametrize("solver", SOLVERS)
def test_running_knot_fast_sliding(solver):
    loop_scene(solver, "running").run_and_check(f"running knot, 3000 steps ({solver})")


@pytest.mark.parametrize("solver", SOLVERS)
def test_double_sliding_fast_sliding(solver):
    loop_scene(solver, "double").run_and_check(f"double sliding, 3000 steps ({solver})")


# ---- every constraint kind in motion -----------------------------------------------------
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("extra", ["tangent", "direction", "curvature"])
def test_shared_parameter_constraints_in_motion(solver, extra):
    """TangentSliding with a magnitude and direction-only, CurvatureSliding, on the free s
    of a swept ring."""
    ring_with(solver, extra).run_and_check(f"ring + {extra}, 1500 steps ({solver})")


@pytest.mark.parametrize("solver", SOLVERS)
def test_fixed_control_point_and_two_axes_in_motion(solver):
    sc = control_point_and_xz(solver)
    c = sc.pair.curves[0][0]
    y_end = []
    for k in range(sc.steps):
        sc.drive(k * H)
        sc.pair.step()
        y_end.append(c.evaluate(1.0)[1])
    print(f"fixed control point + xz ({solver}): the end moved {np.ptp(y_end):.3f} m along y")
    assert_less(MOVES, np.ptp(y_end), "the xz-held end must move along y (m)")
    sc.check(f"FixedControlPoint + FixedPoint(axes='xz'), 1500 steps ({solver})")


def runs_at_end(s) -> list[tuple[int, int]]:
    """Maximal runs of steps ``[start, stop)`` with ``s == 1`` exactly (held by the clamp)."""
    at = np.r_[False, np.asarray(s) == 1.0, False].astype(int)
    d = np.diff(at)
    return [(int(a), int(b)) for a, b in zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0])]


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("end", [1.0, 0.0])
def test_clamp_holds_then_releases_in_motion(solver, end):
    """The documented clamp rule (world.rs): a free parameter that reaches an end is held
    there (the constraint stays active, s does not move) until ``Ls_j^T lambda`` points back
    into [0, 1]; then it slides again. The reference implements that rule; the engine must
    hold and release at the same steps, at s = 1 and (mirrored scene) at s = 0."""
    sc = clamp(solver, end)
    p = sc.run()
    s = np.array(p.history["s"])
    runs = runs_at_end(s if end == 1.0 else 1.0 - s)
    print(f"clamp ({solver}): held at s = {end:g} during steps {runs}")
    assert_less(100, max(b - a for a, b in runs), f"steps held at s = {end:g} while dragged")
    assert_less(2, len(runs), "number of clamp/release cycles")
    inside = np.abs(s[runs[0][1] :] - end).max()
    assert_less(RELEASED, inside, "distance from the end after the first release")
    ref = np.array(p.ref_history["s"])
    assert runs == runs_at_end(ref if end == 1.0 else 1.0 - ref)
    sc.check(f"clamp at s = {end:g}, 1000 steps ({solver})")


@pytest.mark.parametrize("solver", SOLVERS)
def test_release_at_the_end_in_motion(solver):
    """``on_exit="release"``: when s leaves [0, 1] the ring's constraint deactivates (paper
    section 8, the lace's end through the eyelet), at the same step as in the reference; the
    rope then moves free of it."""
    sc = clamp(solver, 1.0, on_exit="release")
    p = sc.run()
    ring = p.w.constraints[-1]
    assert not ring.active
    exit_engine = int(np.argmax(np.array(p.history["s"]) == 1.0))
    exit_ref = int(np.argmax(np.array(p.ref_history["s"]) == 1.0))
    print(f"release ({solver}): the ring let the rope go at step {exit_engine}")
    assert exit_engine == exit_ref
    assert_less(exit_engine, sc.steps - 100, "step of the release (it must leave time after)")
    sc.check(f"release at s = 1, 1000 steps ({solver})")


@pytest.mark.parametrize("solver", SOLVERS)
def test_link_sliding_on_two_curves_in_motion(solver):
    sc = two_ropes(solver)
    p = sc.run()
    for name in ("sa", "sb"):
        assert_less(MOVES, np.ptp(p.history[name]), f"the joint slides (range of {name})")
    sc.check(f"sliding Link between two curves, 1500 steps ({solver})")


# ---- both factorisations of the engine, one step -------------------------------------------
def held_loop(solver: str, knot: str) -> Scene:
    """The loop rope held at s = 0, 0.3, 0.7 and 1 (four fixed points) with a running knot or
    a double sliding at its crossing: rows far apart along the curve (the knot's two terms)
    next to local ones."""
    p = Pair(solver)
    pts, s, a = loop_rope()
    c, i = p.curve(pts, springs=LOOP_SPRINGS, **LOOP)
    for h in (0.0, 0.3, 0.7, 1.0):
        p.add(ss.FixedPoint(c, s=h), p.r.add_fixed_point(i, h))
    if knot == "running":
        p.add(ss.RunningKnot(c, s, a), p.r.add_running_knot(i, s, a))
    else:
        p.add(ss.DoubleSliding(c, s, a), p.r.add_double_sliding(i, s, a))
    return Scene(p, lambda t: None, 1)


ONE_STEP_SCENES = {
    "one_ring": one_ring,
    "three_rings": three_rings,
    "tangent": lambda s: ring_with(s, "tangent"),
    "direction": lambda s: ring_with(s, "direction"),
    "curvature": lambda s: ring_with(s, "curvature"),
    "control_point_xz": control_point_and_xz,
    "link": two_ropes,
    "held_running_knot": lambda s: held_loop(s, "running"),
    "held_double_sliding": lambda s: held_loop(s, "double"),
}


@pytest.mark.parametrize("linear", ["schur", "kkt", "band"])
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("scene", list(ONE_STEP_SCENES))
def test_one_step_acceleration_both_factorisations(scene, solver, linear):
    """The accelerations of one step, with the Schur path, the sparse KKT path or the
    condensed profile path (issue 14, solver/band/) forced (``world.linear_solver``), against
    the reference's dense solve of the same system (*) (solver/mod.rs: every path factors the
    same quasi-definite matrix).

    Fails for the KKT path with the epsilon solver on the held loops (measured 9.8e-9 and
    9.5e-9 relative, Schur path 2e-14 and 1.5e-15): an LDL^T of
    ``[[M, L^T], [L, -(Ls Ls^T / eps + delta I)]]`` that eliminates the constraint rows
    before the control points reproduces that error (6e-9, 1e-8; control points first:
    5e-15): the rank-deficient ``Ls Ls^T / eps`` block cancels down to ``delta``. DESIGN
    section 3's matrix ``[[M, 0, L^T], [0, eps I, Ls^T], [L, Ls, -delta I]]`` keeps ``sdd``
    as unknowns and has no such block."""
    sc = ONE_STEP_SCENES[scene](solver)
    p = sc.pair
    p.w.linear_solver = linear
    v0 = [c.velocities.copy() for c, _ in p.curves]
    sc.drive(0.0)
    p.step()
    A = np.concatenate([(c.velocities - v).ravel() / H for (c, _), v in zip(p.curves, v0)])
    Ar = np.concatenate([(p.r.bodies[i].qd - v).ravel() / H for (_, i), v in zip(p.curves, v0)])
    err = assert_close(
        A, Ar, ACCELERATION_MATCH, f"A of one step, {scene} ({solver}, {linear})", relative=True
    )
    print(f"one step {scene} ({solver}, {linear}): relative error of A {err:.1e}")


# ---- the comparison is sensitive ---------------------------------------------------------
def keep_row_sums(M: np.ndarray, rel: float = 0.01) -> np.ndarray:
    """``M`` with its off-diagonal entries scaled by ``1 + rel`` and the diagonal corrected
    so that every row sum (hence the total mass and the gravity load) is unchanged."""
    off = M - np.diag(np.diag(M))
    return M + rel * off - rel * np.diag(off.sum(axis=1))


def mutate(p: Pair, mutation: str) -> None:
    """Apply one of issue 13's mutations to the reference of ``p`` (before stepping)."""
    if mutation == "no_sdot_terms":
        p.r.sigma_dot_terms = False  # eq. 10 without 2 Pdot'(s) sdot + P''(s) sdot^2
    elif mutation == "sdd_sign":
        p.r.sigma_acc_sign = -1.0
    elif mutation == "mass_1pc":
        for b in p.r.bodies:
            b.M = keep_row_sums(b.M)
    else:
        raise ValueError(mutation)


@pytest.mark.parametrize("mutation", ["no_sdot_terms", "sdd_sign", "mass_1pc"])
def test_reference_mutations_are_detected(mutation):
    """With one of issue 13's mutations in the reference, the one-ring comparison fails by
    MUTATION_MARGIN * TRAJECTORY at least (1000 steps, epsilon solver)."""
    sc = one_ring("epsilon")
    sc.steps = 1000
    mutate(sc.pair, mutation)
    p = sc.run()
    print(f"mutation {mutation}: max error q {p.err_q:.2e}, s {p.err_s:.2e}")
    assert_less(MUTATION_MARGIN * TRAJECTORY, p.error, f"{mutation}: engine vs mutated reference")


def test_reference_eq10_against_finite_differences():
    """The reference's own eq. 10, without the engine: along q(t) = q + t qdot + t^2 A / 2,
    sigma(t) = sigma + t sigmadot + t^2 sigmadd / 2, central differences of g give
    ``gdot = L qdot + Ls sigmadot`` and ``gdd = L A + Ls sigmadd + quad`` (the velocity
    products ``2 Pdot'(s) sdot + P''(s) sdot^2``) for every constraint kind at once: point,
    tangent (both forms), curvature, running knot, double sliding, sliding link, fixed
    point on two axes, fixed control point."""
    rng = np.random.default_rng(13)
    r = DenseWorld(H)
    a = r.add_curve(DenseCurve(arc(10) + 0.02 * rng.standard_normal((10, 3))))
    b = r.add_curve(DenseCurve(arc(12, sag=0.1)[:, [1, 0, 2]]))
    ring = r.add_sliding_point(a, 0.3, target=(0.3, 0.0, -0.2))
    r.add_tangent(ring, (1.0, 0.1, 0.0))
    r.add_curvature(ring, (0.0, 0.0, 1.0))
    r.add_running_knot(a, 0.75, 0.1)
    knot = r.add_sliding_point(b, 0.2)
    r.add_tangent(knot, (0.2, 1.0, 0.3), direction_only=True)
    r.add_double_sliding(b, 0.35, 0.8)
    r.add_link(a, 0.55, True, b, 0.6, True)
    r.add_fixed_point(a, 0.9, target=(1.0, 0.0, 0.0), axes="xz")
    r.add_fixed_control_point(b, 4)
    q0 = [c.q.copy() for c in r.bodies]
    qd = [rng.standard_normal(c.q.shape) for c in r.bodies]
    A = [rng.standard_normal(c.q.shape) for c in r.bodies]
    s0 = np.array([f.value for f in r.free])
    sd = rng.uniform(-2.0, 2.0, len(s0))
    sdd = rng.uniform(-20.0, 20.0, len(s0))

    def g_at(t):
        for c, q, v, acc in zip(r.bodies, q0, qd, A):
            c.q, c.qd = q + t * v + 0.5 * t * t * acc, v + t * acc
        for f, x, v, acc in zip(r.free, s0, sd, sdd):
            f.value, f.velocity = x + t * v + 0.5 * t * t * acc, v + t * acc
        return r.rows()

    def differences(d):
        gp, g0, gm = g_at(d).g, g_at(0.0).g, g_at(-d).g
        return (gp - gm) / (2 * d), (gp - 2 * g0 + gm) / (d * d)

    # central differences at d and d/2, Richardson-extrapolated: error O(d^4)
    (d1, dd1), (d2, dd2) = differences(2e-4), differences(1e-4)
    gdot_fd, gdd_fd = (4 * d2 - d1) / 3, (4 * dd2 - dd1) / 3
    R = g_at(0.0)
    Avec = np.concatenate([x.ravel() for x in A])
    qdvec = np.concatenate([x.ravel() for x in qd])
    assert R.fids == list(range(len(s0)))
    gdd = R.L @ Avec + R.Ls @ sdd + R.quad
    assert_close(R.gdot, R.L @ qdvec + R.Ls @ sd, ROUNDOFF, "gdot = L qdot + Ls sdot")
    assert_close(gdot_fd, R.gdot, FINITE_DIFFERENCE, "gdot by central differences", relative=True)
    assert_close(gdd_fd, gdd, FINITE_DIFFERENCE, "gdd by central differences", relative=True)
    # and the velocity products are not negligible here (the check would see them missing)
    assert_less(1e3 * FINITE_DIFFERENCE, np.abs(R.quad).max() / np.abs(gdd).max(), "|quad|/|gdd|")
