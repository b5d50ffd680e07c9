"""Contact and Coulomb friction (issue 10, first slice): ropes resting on a plane and draped
over a sphere (penetration, force balance against the weight), the incline's stick/slide
threshold tan α = μ and the sliding acceleration g (sin α − μ cos α), the issue's drum
program, constraint forces against a closed form, live pose changes, bad input.

Every reference is computed here from the closed forms of statics (weight ρ L g, Coulomb's
law); the gap of every obstacle is checked against finite differences in the Rust tests
(``crates/slidespline/src/contact/tests.rs``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import slidespline as ss
from capstan_rope import capstan_travel
from tolerance import (
    CAPSTAN_BRACKET,
    CAPSTAN_CREEP,
    CAPSTAN_CREEP_FINE,
    CAPSTAN_RUN,
    CONSTRAINT_FORCE_REL,
    CONTACT_FORCE_SUM_REL,
    CONTACT_PENETRATION_REL,
    FRICTION_CONE_REL,
    INCLINE_ANGLE_DEG,
    SLIDE_ACCELERATION_REL,
    STICK_CREEP,
    assert_close,
    assert_less,
)

G = 9.81
DENSITY = 0.1  # kg/m
RADIUS = 0.01  # m


def _rope(world, points, *, radius=RADIUS, damping=2.0, stretch=50.0):
    return world.add_curve(
        ss.bspline(np.asarray(points, dtype=float)),
        density=DENSITY,
        stretch_stiffness=stretch,
        bend_stiffness=1e-4,
        radius=radius,
        damping=damping,
    )


def _penetration(rope, gap_of, samples=2001):
    """Deepest penetration of the rope's surface into an obstacle, as a fraction of its
    radius (0 when apart), from dense samples of the curve and the obstacle's closed-form
    distance ``gap_of``."""
    p = rope.evaluate(np.linspace(0.0, 1.0, samples))
    return max(0.0, -float(np.min(gap_of(p) - RADIUS))) / RADIUS


@pytest.mark.parametrize("integrator", ["explicit", "implicit"])
@pytest.mark.parametrize("friction", [0.0, 0.5])
def test_rope_rests_on_a_plane(integrator, friction):
    """A 1 m rope dropped 1 mm onto a table: at rest, penetration ≤ 1 % of its radius and the
    normal forces carry its weight ρ L g within 0.5 %."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator=integrator)
    n = 12
    rope = _rope(world, [(-0.5 + i / (n - 1), 0.0, RADIUS + 1e-3) for i in range(n)])
    table = world.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1), friction=friction))
    world.step(1500)
    pen = _penetration(rope, lambda p: p[:, 2])
    assert_less(pen, CONTACT_PENETRATION_REL, "penetration / radius")
    weight = DENSITY * 1.0 * G  # the rest length is 1 m
    total = sum(c.normal_force for c in table.contacts)
    assert_close(total, weight, CONTACT_FORCE_SUM_REL, "Σ normal forces vs ρ L g", relative=True)
    assert all(c.mode in ("normal", "stick") for c in table.contacts)


def test_rope_drapes_over_a_sphere():
    """A 0.24 m rope dropped across a ball of radius 0.1 m (μ = 0.8, so it does not slide
    off; it covers ±62° of the ball): at rest, no sample of it is deeper than 1 % of its
    radius and the contact forces (normal + friction, as vectors) sum to its weight within
    0.5 %. (A 0.6 m rope whose ends hang down did not come to rest in 4 s: its stick/slip
    iteration hit the iteration cap; see docs/contact.md.)"""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator="implicit")
    n = 25
    big = 0.1
    rope = _rope(
        world,
        [(-0.12 + 0.24 * i / (n - 1), 0.0, big + RADIUS + 2e-3) for i in range(n)],
        damping=10.0,
    )
    ball = world.add(ss.Sphere(center=(0, 0, 0), radius=big, friction=0.8))
    world.step(3000)
    v = np.abs(rope.velocities).max()
    assert_less(v, 1e-3, "rope speed at rest (m/s)")
    pen = _penetration(rope, lambda p: np.linalg.norm(p, axis=1) - big)
    assert_less(pen, CONTACT_PENETRATION_REL, "penetration / radius")
    total = sum(c.normal_force * c.normal + c.friction_force for c in ball.contacts)
    weight = DENSITY * 0.24 * G
    assert_close(
        total, [0.0, 0.0, weight], CONTACT_FORCE_SUM_REL * weight, "Σ contact forces vs weight"
    )
    modes = {c.mode for c in ball.contacts}
    assert "stick" in modes, modes


def _incline(angle_deg, mu, integrator, steps):
    """A rope laid at rest along the slope of an incline of ``angle_deg`` (touching it); its
    mean displacement down the slope after ``steps``."""
    a = math.radians(angle_deg)
    down = np.array([math.cos(a), 0.0, -math.sin(a)])
    normal = np.array([math.sin(a), 0.0, math.cos(a)])
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator=integrator)
    n = 10
    pts = [(-0.25 + 0.5 * i / (n - 1)) * down + RADIUS * normal for i in range(n)]
    rope = _rope(world, pts, damping=0.0)
    world.add(ss.Plane(point=(0, 0, 0), normal=tuple(normal), friction=mu))
    x0 = rope.control_points @ down
    world.step(steps)
    return float(np.mean(rope.control_points @ down - x0)), world


@pytest.mark.parametrize("integrator", ["explicit", "implicit"])
def test_incline_sticks_below_tan_alpha_mu_and_slides_above(integrator):
    """μ = 0.4 (threshold atan μ = 21.80°): 1° below it the rope stays (creep < 0.1 mm in
    0.5 s); 1° above it slides with Coulomb's acceleration g (sin α − μ cos α) within 2 %."""
    mu = 0.4
    alpha = math.degrees(math.atan(mu))
    t = 0.5
    steps = int(t / 1e-3)
    stuck, _ = _incline(alpha - INCLINE_ANGLE_DEG, mu, integrator, steps)
    assert_less(abs(stuck), STICK_CREEP, f"displacement 1° below atan μ ({integrator})")
    slid, world = _incline(alpha + INCLINE_ANGLE_DEG, mu, integrator, steps)
    a = math.radians(alpha + INCLINE_ANGLE_DEG)
    expected = 0.5 * G * (math.sin(a) - mu * math.cos(a)) * t * t
    assert_close(slid, expected, SLIDE_ACCELERATION_REL, "½ a t² down the slope", relative=True)
    assert {c.mode for c in world.obstacles[0].contacts} == {"slip"}


def test_issue_program_runs_with_the_implicit_integrator():
    """The drum program of issue 10 (with ``integrator="implicit"``: the explicit step is
    unstable for EA = 1e4 at this spacing with or without contact). At rest every contact
    force is in the cone |f_t| ≤ μ f_n, and the hold force lies between the capstan bounds
    T e^{−μθ} and T e^{μθ} of the load T (θ ≈ π)."""
    r_drum = 0.05
    th = np.linspace(0.0, math.pi, 9)
    points = np.array(
        [(-0.055, 0.0, -0.3 + 0.3 * k / 4) for k in range(4)]
        + [(-0.055 * math.cos(t), 0.0, 0.055 * math.sin(t)) for t in th]
        + [(0.055, 0.0, -0.3 * k / 4) for k in range(1, 5)]
    )
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, 0.0), integrator="implicit")
    rope = world.add_curve(
        ss.bspline(points),
        density=0.05,
        stretch_stiffness=1e4,
        bend_stiffness=1e-6,
        radius=0.002,
        damping=5.0,
    )
    drum = world.add(
        ss.Cylinder(center=(0, 0, 0), axis=(0, 1, 0), radius=r_drum, length=0.2, friction=0.3)
    )
    pull = world.add(ss.FixedPoint(rope, s=0.0))
    load = world.add(ss.Probe(rope, s=1.0, target=(0.05, 0.0, -0.4), stiffness=50.0))
    world.step(100)
    print(pull.force, drum.contacts)
    world.step(1900)
    assert len(drum.contacts) > 0
    for c in drum.contacts:
        assert c.normal_force >= 0.0
        assert_less(
            np.linalg.norm(c.friction_force),
            0.3 * c.normal_force * (1 + FRICTION_CONE_REL),
            "|f_t| vs μ f_n",
        )
    tension = load.stiffness * np.linalg.norm(np.asarray(load.target) - rope.evaluate(1.0))
    hold = np.linalg.norm(pull.force)
    bound = math.exp(0.3 * math.pi)
    assert tension / bound < hold < tension * bound, (hold, tension)
    pen = _penetration_of_radius(rope, r_drum, 0.002)
    assert_less(pen, CONTACT_PENETRATION_REL, "penetration / radius on the drum")


def _penetration_of_radius(rope, r_drum, r):
    p = rope.evaluate(np.linspace(0.0, 1.0, 4001))
    return max(0.0, -float(np.min(np.hypot(p[:, 0], p[:, 2]) - r_drum - r))) / r


def test_constraint_force_carries_the_weight_of_a_hanging_rope():
    """A rope hanging from a FixedPoint at its top: at rest ``.force`` (the force on the
    rope) is its weight, upward: (0, 0, ρ L g). No contact involved."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator="implicit")
    rope = _rope(world, [(0.0, 0.0, -0.5 * i / 7) for i in range(8)], damping=10.0)
    top = world.add(ss.FixedPoint(rope, s=0.0))
    assert np.all(top.force == 0.0)  # not stepped yet
    world.step(3000)
    assert_close(
        top.force, [0.0, 0.0, DENSITY * 0.5 * G], CONSTRAINT_FORCE_REL * DENSITY * 0.5 * G, "force"
    )


def test_moving_an_obstacle_moves_what_rests_on_it():
    """A plane raised by 5 cm while the rope rests on it: the rope rests at the new height."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator="implicit")
    rope = _rope(world, [(-0.5 + i / 9, 0.0, RADIUS) for i in range(10)])
    table = world.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1)))
    world.step(200)
    for k in range(50):
        table.point = (0.0, 0.0, 0.001 * (k + 1))
        world.step(10)
    world.step(1000)
    pen = _penetration(rope, lambda p: p[:, 2] - 0.05)
    assert_less(pen, CONTACT_PENETRATION_REL, "penetration / radius after the move")
    assert_less(
        float(rope.evaluate(np.linspace(0, 1, 101))[:, 2].max() - 0.05 - RADIUS), 1e-3, "lift-off"
    )


def test_bad_obstacles_are_refused_naming_the_argument_and_change_nothing():
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G))
    with pytest.raises(ValueError, match="radius"):
        world.add(ss.Sphere(center=(0, 0, 0), radius=-1.0))
    with pytest.raises(ValueError, match="normal"):
        world.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 0)))
    with pytest.raises(ValueError, match="tube_radius"):
        world.add(ss.Torus(center=(0, 0, 0), axis=(0, 0, 1), radius=0.1, tube_radius=0.2))
    with pytest.raises(ValueError, match="rotation"):
        world.add(
            ss.Box(center=(0, 0, 0), half_extents=(1, 1, 1), rotation=np.diag([1.0, 1.0, -1.0]))
        )
    with pytest.raises(ValueError, match="friction"):
        ss.Capsule(a=(0, 0, 0), b=(1, 0, 0), radius=0.1, friction=-0.1)
    with pytest.raises(ValueError, match="center"):
        ss.Cylinder(center=(0, 0, np.nan), axis=(0, 0, 1), radius=1.0, length=1.0)
    assert world.obstacles == []
    ball = world.add(ss.Sphere(center=(0, 0, 0), radius=1.0, friction=0.2))
    with pytest.raises(ValueError, match="radius"):
        ball.radius = 0.0
    assert ball.radius == 1.0
    with pytest.raises(ValueError, match="friction"):
        ball.friction = -1.0
    assert ball.friction == 0.2
    with pytest.raises(ValueError, match="contact_subdivisions"):
        world.contact_subdivisions = 0
    world.remove(ball)
    assert world.obstacles == [] and ball.world is None


def _capstan_travel(theta, mu, f, ds=0.005):
    """Low-end travel (m) in 0.5 s of a rope over a fixed drum (R = 5 cm, rope radius 1 mm,
    one contact point per span: ``contact_subdivisions = 1``, control spacing ``ds``),
    nearly constant loads (probes of 0.01 N/m pulling from 100 m: T_lo = 1 N), settled
    frictionless at equal tensions, then μ on and the high side ramped in 0.1 s to
    f · e^{μθ} · T_lo. The set-up is bench/capstan.py's (``tests/capstan_rope.py``; the full
    table is in bench/RESULTS.md), the rope flat here (no helix)."""
    travel, _, _ = capstan_travel(theta, mu, f, ds)
    return float(np.linalg.norm(travel))


@pytest.mark.parametrize("mu", [0.1, 0.3, 0.5])
def test_capstan_rope_over_a_drum_slips_at_e_mu_theta(mu):
    """θ = π at 5 mm control spacing: the rope holds (creeps < 5 cm, see CAPSTAN_CREEP) at
    0.98 e^{μθ} and runs off the drum at 1.02 e^{μθ}. Not tested here: θ = π/2 (same result
    in bench/capstan.py) and θ = 2π, where the 2 % bracket is missed (bench/RESULTS.md)."""
    held = _capstan_travel(math.pi, mu, 1.0 - CAPSTAN_BRACKET)
    assert_less(held, CAPSTAN_CREEP, f"travel at 0.98 e^(μθ), μ = {mu}")
    ran = _capstan_travel(math.pi, mu, 1.0 + CAPSTAN_BRACKET)
    assert_less(CAPSTAN_RUN, ran, f"travel at 1.02 e^(μθ), μ = {mu}")


def test_capstan_at_half_the_spacing_sticks_below_and_slips_above():
    """θ = π, μ = 0.3 at 2.5 mm control spacing (twice the resolution of the test above): the
    rope now truly sticks at 0.98 e^{μθ} (travel < 5 mm, CAPSTAN_CREEP_FINE) and still runs off
    at 1.02 e^{μθ}: the creep of the coarser rope is a resolution effect (convergence table in
    bench/RESULTS.md)."""
    held = _capstan_travel(math.pi, 0.3, 1.0 - CAPSTAN_BRACKET, ds=0.0025)
    assert_less(held, CAPSTAN_CREEP_FINE, "travel at 0.98 e^(μθ), 2.5 mm")
    ran = _capstan_travel(math.pi, 0.3, 1.0 + CAPSTAN_BRACKET, ds=0.0025)
    assert_less(CAPSTAN_RUN, ran, "travel at 1.02 e^(μθ), 2.5 mm")
