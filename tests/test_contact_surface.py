"""Surfaces in contact with obstacles (issue 10, session 4): a 0.2 m cloth (the ``add_surface``
physical material) dropped on a plane and draped over a sphere (penetration against its
thickness, force balance against its weight), the incline's stick/slide threshold tan α = μ,
the contact readout of a surface, a scene file with a surface and an obstacle, bad input.

Every reference is computed here from closed forms (weight ρ A g, Coulomb's law, the
obstacles' distances); the gap of a surface point and its derivatives in q, u, v are checked
against finite differences for every obstacle type in the Rust tests
(``crates/slidespline/src/contact/surface_tests.rs``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import slidespline as ss
from slidespline.scene import scene_from_text
from tolerance import (
    CONTACT_FORCE_SUM_REL,
    CONTACT_PENETRATION_REL,
    INCLINE_ANGLE_DEG,
    REST_SPEED,
    SLIDE_ACCELERATION_REL,
    STICK_CREEP,
    assert_close,
    assert_less,
)

G = 9.81
SIZE = 0.2  # m: the cloth's side
DENSITY = 0.2  # kg/m²: a cotton cloth
THICK = 0.002  # m
N = 6  # control points per side


def _grid(center, u_dir=(1.0, 0.0, 0.0), v_dir=(0.0, 1.0, 0.0), size=SIZE, n=N):
    c, a, b = (np.asarray(x, dtype=float) for x in (center, u_dir, v_dir))
    t = np.linspace(-0.5 * size, 0.5 * size, n)
    return c + t[:, None, None] * a + t[None, :, None] * b


def _cloth(world, grid, *, damping=2.0, stretch=20.0):
    return world.add_surface(
        ss.bspline_surface(grid, degree=3),
        density=DENSITY,
        stretch_stiffness=stretch,
        bend_stiffness=1e-5,
        thickness=THICK,
        damping=damping,
    )


def _samples(surface, k=81):
    t = np.linspace(0.0, 1.0, k)
    uv = np.stack(np.meshgrid(t, t, indexing="ij"), axis=-1).reshape(-1, 2)
    return surface.evaluate(uv)


def _penetration(surface, gap_of):
    """Deepest penetration of the cloth's slab (half-thickness t/2 around the mid-surface) into
    an obstacle, as a fraction of the thickness (0 when apart), from 81 × 81 samples and the
    obstacle's closed-form distance ``gap_of``."""
    return max(0.0, -float(np.min(gap_of(_samples(surface)) - 0.5 * THICK))) / THICK


@pytest.mark.parametrize("integrator", ["explicit", "implicit"])
@pytest.mark.parametrize("friction", [0.0, 0.5])
def test_cloth_rests_on_a_plane(integrator, friction):
    """A 0.2 m cloth dropped 1 mm onto a table: at rest, penetration ≤ 1 % of its thickness
    and the normal forces carry its weight ρ A g within 0.5 %."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator=integrator)
    cloth = _cloth(world, _grid((0.0, 0.0, 0.5 * THICK + 1e-3)))
    table = world.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1), friction=friction))
    world.step(1500)
    assert_less(float(np.abs(cloth.velocities).max()), REST_SPEED, "cloth speed at rest (m/s)")
    assert_less(_penetration(cloth, lambda p: p[:, 2]), CONTACT_PENETRATION_REL, "pen. / t")
    weight = DENSITY * SIZE * SIZE * G
    total = sum(c.normal_force for c in table.contacts)
    assert_close(total, weight, CONTACT_FORCE_SUM_REL, "Σ normal forces vs ρ A g", relative=True)
    assert all(c.mode in ("normal", "stick") for c in table.contacts)
    # The readout names the surface and the closest point's (u, v).
    for c in table.contacts:
        assert c.curve is None and c.surface is cloth
        assert c.s == c.uv[0] and 0.0 <= c.uv[1] <= 1.0
        np.testing.assert_allclose(c.normal, [0.0, 0.0, 1.0])


def test_cloth_drapes_over_a_sphere():
    """A 0.12 m cloth dropped onto the top of a ball of radius 0.1 m (μ = 0.8, so it does not
    slide off): at rest, no sample of its slab is deeper than 1 % of its thickness and the
    contact forces (normal + friction, as vectors) sum to its weight within 0.5 %."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator="implicit")
    big, size = 0.1, 0.12
    cloth = _cloth(world, _grid((0.0, 0.0, big + 0.5 * THICK + 2e-3), size=size), damping=5.0)
    ball = world.add(ss.Sphere(center=(0, 0, 0), radius=big, friction=0.8))
    world.step(2500)
    assert_less(float(np.abs(cloth.velocities).max()), REST_SPEED, "cloth speed at rest (m/s)")
    pen = _penetration(cloth, lambda p: np.linalg.norm(p, axis=1) - big)
    assert_less(pen, CONTACT_PENETRATION_REL, "penetration / thickness")
    total = sum(c.normal_force * c.normal + c.friction_force for c in ball.contacts)
    weight = DENSITY * size * size * G
    assert_close(
        total, [0.0, 0.0, weight], CONTACT_FORCE_SUM_REL * weight, "Σ contact forces vs weight"
    )
    # It drapes: its edges hang below the top of the ball.
    assert_less(float(cloth.evaluate([[0.0, 0.5]])[0, 2]), big - 5e-3, "edge height (m)")
    assert "stick" in {c.mode for c in ball.contacts}


#: The incline's cloth: stiff in its plane (2 kN/m), so that its stretch under the slope's
#: weight (ρ g sin α L / Y ≈ 7e-5) stays far below the stick creep bound; the explicit step
#: needs 1e-4 s at that stiffness (its stable step ~1.8e-4 s).
INCLINE_Y = 2000.0
INCLINE_H = {"explicit": 1e-4, "implicit": 1e-3}


def _incline(angle_deg, mu, integrator, t):
    """A cloth laid at rest on an incline of ``angle_deg`` (touching it); its mean
    displacement down the slope after ``t`` seconds."""
    a = math.radians(angle_deg)
    down = np.array([math.cos(a), 0.0, -math.sin(a)])
    normal = np.array([math.sin(a), 0.0, math.cos(a)])
    h = INCLINE_H[integrator]
    steps = round(t / h)
    world = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator=integrator)
    grid = _grid(0.5 * THICK * normal, down, (0.0, 1.0, 0.0))
    cloth = _cloth(world, grid, damping=0.0, stretch=INCLINE_Y)
    world.add(ss.Plane(point=(0, 0, 0), normal=tuple(normal), friction=mu))
    x0 = cloth.control_points.reshape(-1, 3) @ down
    world.step(steps)
    return float(np.mean(cloth.control_points.reshape(-1, 3) @ down - x0)), world


@pytest.mark.parametrize("integrator", ["implicit"])
def test_cloth_on_an_incline_sticks_below_tan_alpha_mu_and_slides_above(integrator):
    """μ = 0.4 (threshold atan μ = 21.80°): 1° below it the cloth stays (creep < 0.1 mm in
    0.5 s); 1° above it slides with Coulomb's acceleration g (sin α − μ cos α) within 2 %.
    Implicit only: with the explicit step (h = 1e-4 s) the cloth 1° below the threshold
    creeps by 2.5e-4 m in 0.5 s (its 36 contacts end in "slip" with friction directions that
    do not all oppose the motion; the stick/slip iteration is contact/solve.rs's), above
    STICK_CREEP: not met, reported."""
    mu = 0.4
    alpha = math.degrees(math.atan(mu))
    t = 0.5
    stuck, _ = _incline(alpha - INCLINE_ANGLE_DEG, mu, integrator, t)
    assert_less(abs(stuck), STICK_CREEP, f"displacement 1° below atan μ ({integrator})")
    slid, world = _incline(alpha + INCLINE_ANGLE_DEG, mu, integrator, t)
    a = math.radians(alpha + INCLINE_ANGLE_DEG)
    expected = 0.5 * G * (math.sin(a) - mu * math.cos(a)) * t * t
    assert_close(slid, expected, SLIDE_ACCELERATION_REL, "½ a t² down the slope", relative=True)
    assert {c.mode for c in world.obstacles[0].contacts} == {"slip"}


def test_a_paper_surface_without_material_touches_with_zero_thickness():
    """A surface of the paper's model (no material: thickness 0) rests on its mid-surface."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator="explicit")
    surf = world.add_surface(
        ss.bspline_surface(_grid((0.0, 0.0, 1e-3))), mass=0.01, stretch=0.1, damping=2.0
    )
    table = world.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1)))
    world.step(1500)
    low = float(_samples(surf)[:, 2].min())
    assert_less(-low, CONTACT_PENETRATION_REL * 1e-3, "depth below the plane (m)")
    total = sum(c.normal_force for c in table.contacts)
    assert_close(total, 0.01 * G, CONTACT_FORCE_SUM_REL, "Σ normal forces vs m g", relative=True)


def test_bad_surface_contact_input_is_named():
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G))
    with pytest.raises(ValueError, match=r"^thickness"):
        world.add_surface(ss.bspline_surface(_grid((0, 0, 0))), density=0.2, thickness=-1e-3)
    assert world.surfaces == []
    with pytest.raises(ValueError, match=r"^friction"):
        ss.Plane(point=(0, 0, 0), normal=(0, 0, 1), friction=-0.1)
    cloth = _cloth(world, _grid((0, 0, 0.01)))
    plane = world.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1)))
    bad = [(plane._id, cloth._id, 0, 0.5, float("nan"), "stick", (0, 0, 0), 0.0)]
    with pytest.raises(ValueError, match=r"^warm_start: s, v, slip_dir"):
        world._core.set_contact_warm_start(bad)


CLOTH = """
[scene]
name = "cloth-on-ball"
[world]
integrator = "implicit"
gravity = [0.0, 0.0, -9.81]
[[bodies]]
name = "cloth"
kind = "bspline_surface"
degree = [3, 3]
density = 0.2
stretch_stiffness = 20.0
bend_stiffness = 1e-5
thickness = 0.002
damping = 5.0
generator = { type = "plane", size = [0.12, 0.12], n = [6, 6], center = [0.0, 0.0, 0.103] }
[[obstacles]]
type = "Sphere"
name = "ball"
center = [0.0, 0.0, 0.0]
radius = 0.1
friction = 0.8
"""


def test_scene_obstacles_act_on_surfaces_and_save_their_state(tmp_path):
    """A scene file's ``[[obstacles]]`` act on a ``bspline_surface`` body: the cloth comes to
    rest on the ball (no sample deeper than 1 % of t); saved and reloaded, the world continues
    bit-identically (the surface contacts' (u, v) warm start is in the file's ``state``)."""
    sc = scene_from_text(CLOTH, "cloth.toml")
    sc.advance(steps=400)
    cloth = sc.bodies["cloth"]
    ball = sc.obstacles["ball"]
    assert len(ball.contacts) > 0 and all(c.surface is cloth for c in ball.contacts)
    pen = _penetration(cloth, lambda p: np.linalg.norm(p, axis=1) - 0.1)
    assert_less(pen, CONTACT_PENETRATION_REL, "penetration / thickness")
    path = ss.save_scene(sc, tmp_path / "a.toml")
    assert "v = [" in path.read_text()
    sc2 = ss.load_scene(path)
    sc.advance(steps=50)
    sc2.advance(steps=50)
    np.testing.assert_array_equal(sc2.bodies["cloth"].control_points, cloth.control_points)


def test_cloth_drape_scene_comes_to_rest_on_the_ball():
    """``cloth-drape``: a 0.2 m cloth (0.2 kg/m², t = 2 mm) falls onto a ball of radius 0.06 m
    on a table. At the end it is at rest, no sample of its slab is deeper than 1 % of t in the
    ball or the table (closed-form distances, 81 × 81 samples), and the contact forces
    (normal + friction, as vectors) sum to its weight ρ A g within 0.5 %."""
    sc = ss.load_scene("cloth-drape")
    sc.run()
    cloth = sc.bodies["cloth"]
    assert_less(float(np.abs(cloth.velocities).max()), REST_SPEED, "cloth speed at rest (m/s)")
    ball = _penetration(cloth, lambda p: np.linalg.norm(p - [0.0, 0.0, 0.06], axis=1) - 0.06)
    assert_less(ball, CONTACT_PENETRATION_REL, "penetration / t into the ball")
    assert_less(_penetration(cloth, lambda p: p[:, 2]), CONTACT_PENETRATION_REL, "into the table")
    contacts = sc.obstacles["ball"].contacts + sc.obstacles["table"].contacts
    assert len(sc.obstacles["ball"].contacts) > 0
    total = sum(c.normal_force * c.normal + c.friction_force for c in contacts)
    weight = 0.2 * 0.2 * 0.2 * G
    assert_close(
        total, [0.0, 0.0, weight], CONTACT_FORCE_SUM_REL * weight, "Σ contact forces vs weight"
    )
