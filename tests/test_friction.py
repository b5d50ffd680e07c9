"""Issue 10: friction and drive at sliding points (``constraint/slide.rs``, docs/contact.md).

The model: at a free parameter ``s`` the constraint force ``Λ`` (N) splits into
``f_t = Λ·t`` along the unit tangent ``t = P'(s)/|P'(s)|`` and ``f_n = |Λ − f_t t|``; Coulomb's
law ``|f_t| ≤ μ f_n``. Stick: ``ṡ = 0`` (the ring holds the material point); slip: the ring
applies ``μ f_n`` (the previous step's ``f_n``) against the sliding.

References computed here, independent of the engine's friction code:

* **Eyelet.** A lace with both ends held, through one eyelet that kinks it (strands at ``±α``
  to the horizontal), gravity off. Quasi-static, the piece of lace around the eyelet is in
  equilibrium under the two strand tensions and the eyelet's force, so
  ``Λ = −(T₁ u₁ + T₂ u₂)`` (``u_k`` the unit strand directions away from the eyelet, read from
  the end supports' forces, which are the strand tensions in zero gravity). The pull ``T₁``
  at which the eyelet starts to slip solves ``|Λ·t| = μ |Λ − (Λ·t) t|`` (SciPy's brentq); for
  a tangent along the bisector this is ``T₁/T₂ = (1 + μ tan α)/(1 − μ tan α)``. The lace's
  tangent at the eyelet is read from the curve (a smooth spline: the bend around the eyelet
  turns it by a few degrees towards the tighter strand, which the balance must include).
* **Winch.** The free part's length ``∫_s^1 |P'| ds`` (trapezoid on 4001 samples of the curve)
  shrinks at the drive speed.
* **Force drive.** Against a spring load ``k (target − P(1))`` the drive force ``F`` is in
  equilibrium when ``k |target − P(1)| = |F|``.
"""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss
from scipy.optimize import brentq
from tolerance import (
    DRIVE_FORCE_BALANCE,
    EYELET_SLIP_FORCE,
    MOVED,
    SCENE_RESIDUAL_TIGHT,
    SLIDE_SHARE_HIGH,
    SLIDE_SHARE_LOW,
    SLIP_BOUND,
    STICK_BOUND,
    WINCH_RATE,
    assert_close,
    assert_less,
)

STRAND, EA, N = 0.5, 1e3, 41


def eyelet_world(mu: float, alpha_deg: float, integrator: str, solver: str):
    """A lace of two 0.5 m strands at ±alpha below the horizontal through an eyelet at the
    origin (s = 0.5), ends held; both strands pre-tensioned to about 10 N (each end moved 5 mm
    out along its strand). Explicit: the time step resolves the lace's axial waves
    (c = sqrt(EA / ρ) = 141 m/s, 12.5 mm between control points)."""
    a = np.radians(alpha_deg)
    u1 = np.array([-np.cos(a), 0.0, -np.sin(a)])
    u2 = np.array([np.cos(a), 0.0, -np.sin(a)])
    t = np.linspace(0.0, 1.0, N)
    pts = np.array([STRAND * (1 - 2 * x) * u1 if x < 0.5 else STRAND * (2 * x - 1) * u2 for x in t])
    explicit = integrator == "explicit"
    h = 2e-5 if explicit else 1e-3
    w = ss.World(timestep=h, gravity=(0.0, 0.0, 0.0), integrator=integrator, solver=solver)
    c = w.add_curve(
        ss.bspline(pts),
        density=0.05,
        stretch_stiffness=EA,
        bend_stiffness=1e-6,
        damping=100.0 if explicit else 20.0,
    )
    end_a = w.add(ss.FixedPoint(c, s=0.0))
    end_b = w.add(ss.FixedPoint(c, s=1.0))
    ring = w.add(ss.SlidingPoint(c, s=0.5, friction=mu))
    a0, b0 = np.array(end_a.target), np.array(end_b.target)
    end_a.target = a0 + 5e-3 * u1
    end_b.target = b0 + 5e-3 * u2
    w.step(int(0.5 / h))
    return w, c, ring, end_a, end_b, u1, a0 + 5e-3 * u1


def slip_pull(mu: float, fa, fb, tangent) -> float:
    """The pull T₁ at which the eyelet slips, from the force balance (module docstring), for
    the strand directions and the far tension T₂ of the end forces fa, fb."""
    t2 = np.linalg.norm(fb)
    v1, v2 = fa / np.linalg.norm(fa), fb / t2
    t = tangent / np.linalg.norm(tangent)

    def excess(t1):
        lam = -(t1 * v1 + t2 * v2)
        ft = lam @ t
        return abs(ft) - mu * np.linalg.norm(lam - ft * t)

    return float(brentq(excess, t2, 50.0 * t2, xtol=1e-12))


@pytest.mark.parametrize(
    "mu, alpha, integrator, solver",
    [
        (0.3, 30.0, "implicit", "epsilon"),
        (0.5, 45.0, "implicit", "exact"),
        (0.1, 60.0, "implicit", "epsilon"),
        (0.3, 30.0, "explicit", "epsilon"),
    ],
)
def test_eyelet_slips_at_the_force_balance(mu, alpha, integrator, solver):
    """Pull end A out along its strand at 2 mm/s: the eyelet holds (s bit for bit unchanged)
    until T₁ reaches the force balance's slip pull within 2 %, then slides towards A."""
    w, c, ring, end_a, end_b, u1, a_start = eyelet_world(mu, alpha, integrator, solver)
    assert ring.stuck == [True]
    assert ring.s == 0.5
    h, rate = w.timestep, 2e-3
    k, onset = 0, None
    while onset is None:
        k += 1
        assert k < int(8.0 / h), "no slip within 16 mm of pull"
        end_a.target = a_start + rate * k * h * u1
        fa, fb = end_a.force.copy(), end_b.force.copy()
        tangent = c.derivative(0.5)
        w.step(1)
        if ring.s != 0.5:
            onset = (np.linalg.norm(fa), slip_pull(mu, fa, fb, tangent))
    pulled, predicted = onset
    print(f"mu {mu} alpha {alpha}: slip at T1 = {pulled:.5f} N, balance {predicted:.5f} N")
    assert_close(pulled, predicted, EYELET_SLIP_FORCE, "pull at the onset of slip", relative=True)
    # Slide above: keep pulling 0.1 s more; the lace runs through the eyelet towards A (s grows:
    # the material passes towards s = 0). Quasi-static, the pull Δ is shared: sliding δ takes
    # material from strand B (T₂ rises by EA δ / L, and the slip pull by r = T₁/T₂ times that),
    # strand A stretches by Δ − δ, so EA (Δ − δ) / L = r EA δ / L, δ = Δ / (1 + r).
    s_onset, t2 = ring.s, np.linalg.norm(end_b.force)
    for _ in range(int(0.1 / h)):
        k += 1
        end_a.target = a_start + rate * k * h * u1
        w.step(1)
    moved = (ring.s - s_onset) * np.linalg.norm(c.derivative(ring.s))
    share = rate * 0.1 / (1.0 + predicted / t2)
    print(f"slid {moved:.4e} m, quasi-static share {share:.4e} m")
    assert_less(SLIDE_SHARE_LOW * share, moved, "lace slid through the eyelet (m)")
    assert_less(moved, SLIDE_SHARE_HIGH * share, "lace slid through the eyelet (m)")


def test_stick_below_slip_above_and_friction_settable_live():
    """Held at 95 % of the slip pull the eyelet does not move for 0.5 s (s bit for bit), the
    ring's |f_t| stays within μ f_n; lowering μ live below the ratio the balance needs,
    |Λ·t| / |Λ⊥| (computed from the end forces), starts the slide."""
    mu = 0.4
    w, c, ring, end_a, end_b, u1, a_start = eyelet_world(mu, 40.0, "implicit", "epsilon")
    h, k = w.timestep, 0
    while True:
        k += 1
        end_a.target = a_start + 2e-3 * k * h * u1
        w.step(1)
        fa, fb = end_a.force, end_b.force
        if np.linalg.norm(fa) >= 0.95 * slip_pull(mu, fa, fb, c.derivative(0.5)):
            break
    for _ in range(500):
        w.step(1)
        assert ring.s == 0.5 and ring.stuck == [True]
        assert_less(abs(ring.tangential_force[0]), mu * ring.normal_force[0] * STICK_BOUND, "|f_t|")
    fa, fb = end_a.force, end_b.force
    t = c.derivative(0.5) / np.linalg.norm(c.derivative(0.5))
    lam = -(fa + fb)
    need = abs(lam @ t) / np.linalg.norm(lam - (lam @ t) * t)
    ring.friction = 1.02 * need
    w.step(200)
    assert ring.s == 0.5, "still held just above the needed friction"
    ring.friction = 0.9 * need
    assert ring.friction == 0.9 * need
    w.step(200)
    assert_less(1e-4, ring.s - 0.5, "slides once μ is below the needed ratio")


def free_length(c, s0: float) -> float:
    p = c.evaluate(np.linspace(s0, 1.0, 4001))
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


@pytest.mark.parametrize(
    "integrator, solver, speed",
    [("implicit", "epsilon", 0.1), ("implicit", "exact", -0.05), ("explicit", "epsilon", 0.1)],
)
def test_winch_reels_at_its_speed(integrator, solver, speed):
    """A 1 m rope through a ring at its middle, a spring load on the free end s = 1 (9 N),
    gravity off; the ring starts with speed 0 (a brake) and reels at ``speed`` from t = 0.3 s:
    over 1 s (after 0.2 s of start-up) the free part shrinks at ``speed`` within 1 %."""
    pts = np.zeros((41, 3))
    pts[:, 0] = np.linspace(-0.5, 0.5, 41)
    h = 1e-3 if integrator == "implicit" else 5e-5
    w = ss.World(timestep=h, gravity=(0.0, 0.0, 0.0), integrator=integrator, solver=solver)
    c = w.add_curve(
        ss.bspline(pts), density=0.05, stretch_stiffness=1e3, bend_stiffness=1e-5, damping=5.0
    )
    ring = w.add(ss.SlidingPoint(c, s=0.5, speed=0.0))
    w.add(ss.Probe(c, s=1.0, target=(5.0, 0.0, 0.0), stiffness=2.0))
    w.step(int(0.3 / h))
    assert ring.s == 0.5, "speed 0 holds the rope"
    ring.speed = speed
    assert ring.speed == speed
    w.step(int(0.2 / h))
    l0 = free_length(c, ring.s)
    w.step(int(1.0 / h))
    rate = l0 - free_length(c, ring.s)
    print(f"{integrator}/{solver}: free part shrinks at {rate:.6f} m/s (speed {speed})")
    assert_close(rate, speed, WINCH_RATE, "reeling rate (m/s)", relative=True)


@pytest.mark.parametrize("integrator", ["implicit", "explicit"])
def test_force_drive_balances_a_spring_load(integrator):
    """A straight rope through a ring, gravity off, a spring load k = 10 N/m on the end s = 1
    (5 N at the start) and a drive F = −2 N (pulling the material back through the ring): the
    rope runs out until the load is 2 N, k |target − P(1)| = |F| within 1 %, and stays."""
    pts = np.zeros((41, 3))
    pts[:, 0] = np.linspace(-0.5, 0.5, 41)
    h = 1e-3 if integrator == "implicit" else 5e-5
    w = ss.World(timestep=h, gravity=(0.0, 0.0, 0.0), integrator=integrator)
    c = w.add_curve(
        ss.bspline(pts), density=0.05, stretch_stiffness=1e3, bend_stiffness=1e-5, damping=8.0
    )
    force, k, target = -2.0, 10.0, np.array([1.0, 0.0, 0.0])
    ring = w.add(ss.SlidingPoint(c, s=0.5, force=force))
    w.add(ss.Probe(c, s=1.0, target=target, stiffness=k))
    w.step(int(4.0 / h))
    load = k * np.linalg.norm(target - c.evaluate(1.0))
    print(f"{integrator}: load {load:.6f} N, ring at s = {ring.s:.6f}")
    assert_close(load, abs(force), DRIVE_FORCE_BALANCE, "spring load = drive force", relative=True)
    ft = ring.tangential_force[0]
    assert_close(ft, force, DRIVE_FORCE_BALANCE, "f_t the ring applies", relative=True)
    assert_close(ring.drive_force, force, 0.0, "drive force read back")


def pendulum_world(integrator: str, **ring_args):
    """A rope under gravity through a ring, sliding (the paper's pendulum-like test scene)."""
    pts = np.zeros((12, 3))
    pts[:, 0] = np.linspace(0.0, 1.0, 12)
    pts[:, 2] = -0.3 * pts[:, 0] ** 2
    h = 1e-3 if integrator == "implicit" else 2e-4
    w = ss.World(timestep=h, integrator=integrator)
    c = w.add_curve(ss.bspline(pts), density=0.05, stretch_stiffness=1e3, damping=0.5)
    w.add(ss.FixedPoint(c, s=0.0))
    ring = w.add(ss.SlidingPoint(c, s=0.4, **ring_args))
    return w, c, ring


@pytest.mark.parametrize("integrator", ["implicit", "explicit"])
def test_friction_zero_is_the_frictionless_step_bit_for_bit(integrator):
    """friction = 0 (given, or set to 0.3 and back to 0 before stepping) and speed = force =
    None give the same trajectory as the plain SlidingPoint, bit for bit."""
    runs = []
    for args in ({}, {"friction": 0.0, "speed": None, "force": None}, {"friction": 0.3}):
        w, c, ring = pendulum_world(integrator, **args)
        if args.get("friction") == 0.3:
            ring.friction = 0.0
        w.step(300)
        runs.append((np.array(c.control_points), ring.s, ring.free_velocities[0]))
    for other in runs[1:]:
        assert np.array_equal(runs[0][0], other[0])
        assert (runs[0][1], runs[0][2]) == (other[1], other[2])


def test_bad_friction_and_drive_are_refused_with_the_argument_named():
    pts = np.zeros((8, 3))
    pts[:, 0] = np.linspace(0.0, 1.0, 8)
    with pytest.raises(ValueError, match="friction"):
        ss.SlidingPoint(ss.World().add_curve(ss.bspline(pts), mass=0.1), s=0.5, friction=-0.1)
    w = ss.World()
    c = w.add_curve(ss.bspline(pts), mass=0.1)
    for kwargs, err, name in (
        ({"friction": float("nan")}, ValueError, "friction"),
        ({"friction": "high"}, TypeError, "friction"),
        ({"speed": "fast"}, TypeError, "speed"),
        ({"force": [1.0]}, TypeError, "force"),
        ({"speed": 1.0, "force": 1.0}, ValueError, "force"),
    ):
        with pytest.raises(err, match=name):
            ss.SlidingPoint(c, s=0.5, **kwargs)
    ring = w.add(ss.SlidingPoint(c, s=0.5, friction=0.2, speed=0.1))
    n = len(w.constraints) if hasattr(w, "constraints") else None
    for attr, value, err in (
        ("friction", -1.0, ValueError),
        ("friction", float("inf"), ValueError),
        ("speed", float("nan"), ValueError),
        ("drive_force", float("inf"), ValueError),
        ("speed", "x", TypeError),
    ):
        name = "force" if attr == "drive_force" else attr
        with pytest.raises(err, match=name):
            setattr(ring, attr, value)
        assert (ring.friction, ring.speed, ring.drive_force) == (0.2, 0.1, None)
    # The engine refuses friction where there is no free parameter on a curve.
    fixed = w.add(ss.FixedPoint(c, s=0.0))
    with pytest.raises(ValueError, match="friction"):
        w._core.set_friction(fixed._id, 0.3)
    with pytest.raises(ValueError, match="speed"):
        w._core.set_drive(fixed._id, 1.0, None)
    grid = np.zeros((4, 4, 3))
    grid[..., 0], grid[..., 1] = np.meshgrid(np.linspace(0, 1, 4), np.linspace(0, 1, 4))
    surface = w.add_surface(ss.bspline_surface(grid), mass=0.1)
    with pytest.raises(ValueError, match="friction"):
        ss.SlidingPoint(surface, uv=(0.5, 0.5), friction=0.3)
    if n is not None:
        assert len(w.constraints) == n + 1


# --------------------------------------------------------------------------------------------
# scene files: the keys friction, speed, force (docs/scenes.md), the shipped winch

SCENE = """
[world]
timestep = 1e-3
gravity = [0.0, 0.0, -9.81]

[[bodies]]
name = "lace"
kind = "bspline"
density = 0.05
stretch_stiffness = 1000.0
damping = 2.0
generator = { type = "line", start = [0.0, 0.0, 0.0], end = [1.0, 0.0, 0.0], n = 12 }

[[constraints]]
type = "FixedPoint"
name = "end"
body = "lace"
s = 0.0

[[constraints]]
type = "SlidingPoint"
name = "eyelet"
body = "lace"
s = 0.5
friction = 0.3
force = -0.5

[[constraints]]
type = "RunningKnot"
name = "knot"
body = "lace"
s = 0.9
anchor = 0.7
speed = 0.01

[script]
duration = 0.05
"""


def test_scene_keys_build_save_and_info(tmp_path, capsys):
    from slidespline.cli import main
    from slidespline.scene import load_scene, save_scene

    p = tmp_path / "s.toml"
    p.write_text(SCENE)
    sc = load_scene(p)
    eyelet, knot = sc.objects["eyelet"], sc.objects["knot"]
    assert (eyelet.friction, eyelet.speed, eyelet.drive_force) == (0.3, None, -0.5)
    assert (knot.friction, knot.speed, knot.drive_force) == (0.0, 0.01, None)
    sc.advance(0.02)
    again = load_scene(save_scene(sc, tmp_path / "t.toml"))
    e2, k2 = again.objects["eyelet"], again.objects["knot"]
    assert (e2.friction, e2.speed, e2.drive_force) == (0.3, None, -0.5)
    assert (k2.friction, k2.speed, k2.drive_force) == (0.0, 0.01, None)
    assert main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    assert "friction 0.3, force -0.5 N" in out
    assert "speed 0.01 m/s" in out


@pytest.mark.parametrize(
    "old, new, keypath, words",
    [
        ("friction = 0.3", "friction = -0.3", "constraints[1].friction", ">= 0"),
        ("friction = 0.3", 'friction = "grippy"', "constraints[1].friction", "a number"),
        ("force = -0.5", "force = -0.5\nspeed = 1.0", "constraints[1].force", "not both"),
        ("speed = 0.01", "speed = nan", "constraints[2].speed", "finite"),
    ],
)
def test_scene_keys_are_checked(tmp_path, old, new, keypath, words):
    from slidespline.scene import SceneError, load_scene

    assert old in SCENE
    p = tmp_path / "s.toml"
    p.write_text(SCENE.replace(old, new, 1))
    with pytest.raises(SceneError) as ei:
        load_scene(p)
    msg = str(ei.value)
    assert f": {keypath}: " in msg and words in msg, msg


def test_winch_scene_hoists_the_load():
    """The shipped winch: from t = 1 s to 3.5 s the rope beyond the winch ring (over the pulley
    to the load) shortens at the winch's 0.1 m/s within 1 %, and the load rises by > 0.2 m."""
    from slidespline.scene import load_scene

    sc = load_scene("winch")
    rope, winch, pulley = sc.bodies["rope"], sc.objects["winch"], sc.objects["pulley"]
    sc.run(1.0)
    l0, z0 = free_length(rope, winch.s), float(rope.evaluate(1.0)[2])
    sc.run(2.5)
    l1, z1 = free_length(rope, winch.s), float(rope.evaluate(1.0)[2])
    rate = (l0 - l1) / 2.5
    print(f"winch scene: reeled at {rate:.5f} m/s, load rose {z1 - z0:.4f} m")
    assert_close(rate, winch.speed, WINCH_RATE, "reeling rate of the scene (m/s)", relative=True)
    assert_less(0.2, z1 - z0, "the load rose (m)")
    assert_less(max(winch.residual, pulley.residual), SCENE_RESIDUAL_TIGHT, "rings residuals (m)")


def coulomb_run(world, handle, steps: int, drive=None, slip_law: bool = True) -> dict:
    """Step one at a time and check Coulomb's law as modelled (constraint/slide.rs) at every
    step: a parameter stuck before and after a step did not move (bit for bit) and its |f_t|
    is within μ f_n; one that moved in the step (slipping) got |f_t| = μ f_n' with f_n' the
    previous step's f_n (or this step's, if that is below half of it: never more) — checked
    with ``solver="exact"`` only: ``epsilon`` gives the free parameter the inertia ε, whose
    ε σ̈ adds to f_t (``slip_law=False``). Returns how many parameter-steps were stuck and
    slipping, and how many of the slipping ones had |f_t| = μ f_n(previous step)."""
    mu = handle.friction
    count = {"stuck": 0, "slip": 0, "slip_at_previous_fn": 0}
    prev_s, prev_stuck = list(handle.free_parameters), list(handle.stuck)
    prev_fn = list(handle.normal_force)
    for k in range(steps):
        if drive is not None:
            drive(k)
        world.step(1)
        s, stuck = list(handle.free_parameters), list(handle.stuck)
        ft, fn = handle.tangential_force, handle.normal_force
        for j in range(len(s)):
            if stuck[j] and prev_stuck[j]:
                assert s[j] == prev_s[j], f"step {k}: stuck parameter {j} moved"
                assert_less(abs(ft[j]), mu * fn[j] * STICK_BOUND + 1e-300, f"step {k}: |f_t|")
                count["stuck"] += 1
            elif slip_law and s[j] != prev_s[j] and prev_fn:
                # it moved: it was not held in this step, so the ring applied the Coulomb force
                # (a ring that stuck in the step and broke loose at its end did not move: its f_t
                # is the holding force that broke it, above μ f_n)
                bound = mu * prev_fn[j] * SLIP_BOUND
                assert_less(abs(ft[j]), bound + 1e-300, f"step {k}: slip |f_t|")
                count["slip"] += 1
                count["slip_at_previous_fn"] += abs(ft[j]) >= mu * prev_fn[j] / SLIP_BOUND
        prev_s, prev_stuck, prev_fn = s, stuck, list(fn)
    return count


def test_running_knot_with_friction_holds_then_slips():
    """A slipknot (paper §6) closing a loop at s = 0.3 on s = 0.7, the end s = 0 fixed, the
    end s = 1 pulled along the rope: with friction the knot grips (both phases occur, each
    obeys Coulomb's law step by step); without friction the same pull slides it at once."""

    def world(mu):
        # a straight lead to the origin (s < 0.3), a circle of radius 0.1 back to it (the
        # loop), a straight lead out; the knot holds P(0.7) on P(0.3) at the origin
        a = np.linspace(0.0, 2.0 * np.pi, 25)[1:-1]
        loop = np.c_[0.1 * np.sin(a), 0.1 * (1.0 - np.cos(a)), 0 * a]
        lead = np.linspace(-0.4, 0.0, 8)
        pts = np.vstack(
            [np.c_[lead, 0 * lead, 0 * lead], loop, np.c_[-lead[::-1], 0 * lead, 0 * lead]]
        )
        w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, 0.0), solver="exact")
        c = w.add_curve(
            ss.bspline(pts), density=0.05, stretch_stiffness=500.0, bend_stiffness=1e-5, damping=5
        )
        knot = w.add(ss.RunningKnot(c, s=0.7, anchor=0.3, friction=mu))
        w.add(ss.FixedPoint(c, s=0.0))
        end = w.add(ss.FixedPoint(c, s=1.0))
        w.step(300)
        return w, knot, end

    w, knot, end = world(0.5)
    e0 = np.array(end.target)
    count = coulomb_run(
        w, knot, 1500, lambda k: setattr(end, "target", e0 + [0.02 * k / 1000, 0, 0])
    )
    print("knot", count)
    assert count["stuck"] > 100 and count["slip"] > 10, count
    assert_less(0.9 * count["slip"], count["slip_at_previous_fn"], "slips at μ f_n(previous)")
    w0, knot0, end0 = world(0.0)
    for k in range(100):
        end0.target = e0 + [0.02 * k / 1000, 0, 0]
        w0.step(1)
    assert_less(1e-6, abs(knot0.s - 0.7), "frictionless knot slides under the same pull")


def test_double_sliding_bead_grips_with_friction():
    """The shipped double-sliding scene (a ring on both strands of a sling slides down and
    closes the loop): with friction 5 on the bead its two parameters stay stuck while the
    anchors are drawn apart (1 s to 4 s), Coulomb's law checked at every step."""
    from slidespline.scene import load_scene

    sc = load_scene("double-sliding")
    bead = sc.objects["bead"]
    bead.friction = 5.0
    sc.run(0.5)
    s0 = (bead.s1, bead.s2)
    count = coulomb_run(sc.world, bead, 2000, slip_law=False)
    print("bead", count, s0, (bead.s1, bead.s2))
    assert count["stuck"] > 0
    free = load_scene("double-sliding")
    free.run(2.5)
    assert_less(abs(bead.s1 - s0[0]), abs(free.objects["bead"].s1 - 0.25), "grips vs slides")


def test_suture_with_friction_drags_the_tissue():
    """A thread through a hole of a membrane (corners held), bent at the hole (it enters and
    leaves at 45° below the sheet on either side), one end pulled outwards: with friction the
    thread drags the hole with it while stuck (the hole moves, s does not), then slips;
    without friction the same pull slides the thread through the hole."""

    def world(mu):
        w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, 0.0), solver="exact")
        g = np.zeros((6, 6, 3))
        g[..., 0], g[..., 1] = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 6))
        tissue = w.add_surface(ss.bspline_surface(g), mass=0.2, stretch=5.0, damping=2.0)
        for uv in ((0, 0), (0, 1), (1, 0), (1, 1)):
            w.add(ss.FixedPoint(tissue, uv=uv))
        hole = tissue.evaluate((0.5, 0.5))
        t = np.linspace(-1.0, 1.0, 21)[:, None]
        pts = hole + 0.3 * np.c_[t[:, 0], 0 * t[:, 0], -np.abs(t[:, 0])]
        thread = w.add_curve(
            ss.bspline(pts), density=0.05, stretch_stiffness=200.0, bend_stiffness=1e-6, damping=5
        )
        suture = w.add(ss.Suture(thread, tissue, uv=(0.5, 0.5), s=0.5, friction=mu))
        w.add(ss.FixedPoint(thread, s=0.0))
        end = w.add(ss.FixedPoint(thread, s=1.0))
        return w, tissue, suture, end, hole

    w, tissue, suture, end, hole = world(0.8)
    e0 = np.array(end.target)
    pull = lambda k: setattr(end, "target", e0 + 0.03 * k / 1000 * np.array([1.0, 0, -1.0]))  # noqa: E731
    count = coulomb_run(w, suture, 800, pull)
    moved = float(np.linalg.norm(tissue.evaluate((0.5, 0.5)) - hole))
    print("suture", count, "hole moved", moved, "s", suture.s)
    assert count["stuck"] > 0
    assert_less(MOVED / 10, moved, "the hole moved with the thread (m)")
    w0, _, suture0, end0, _ = world(0.0)
    for k in range(100):
        end0.target = e0 + 0.03 * k / 1000 * np.array([1.0, 0, -1.0])
        w0.step(1)
    assert_less(1e-6, abs(suture0.s - 0.5), "frictionless thread slides through the hole")
