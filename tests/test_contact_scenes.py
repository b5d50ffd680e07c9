"""Obstacles in scene files (issue 10): ``[[obstacles]]`` tables of every type, their pose
scripted by ``[[script.paths]]``, strict errors naming the key, save → load → save giving the
same text, ``slidespline info`` listing them, and a scene-file world stepping exactly like the
same world built through the API.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import slidespline as ss
from slidespline.cli import main
from slidespline.scene import scene_from_text
from tolerance import (
    CAPSTAN_SCENE_CREEP,
    CAPSTAN_SCENE_SLIP,
    CONTACT_FORCE_SUM_REL,
    CONTACT_PENETRATION_REL,
    REST_SPEED,
    ROUNDOFF,
    assert_close,
    assert_less,
)

ROPE = """
[scene]
name = "contact-test"
[world]
integrator = "implicit"
contact_subdivisions = 2
[[bodies]]
name = "rope"
kind = "bspline"
density = 0.05
stretch_stiffness = 1e3
bend_stiffness = 1e-6
radius = 0.002
damping = 5.0
generator = { type = "line", start = [-0.3, 0.0, 0.1], end = [0.3, 0.0, 0.1], n = 20 }
"""

ALL = (
    ROPE
    + """
[[obstacles]]
type = "Sphere"
name = "ball"
center = [0.0, 0.0, 0.0]
radius = 0.08
friction = 0.5
color = "#aaaaaa"
[[obstacles]]
type = "Plane"
point = [0.0, 0.0, -0.1]
normal = [0.0, 0.0, 1.0]
[[obstacles]]
type = "Cylinder"
center = [1.0, 0.0, 0.0]
axis = [0.0, 1.0, 0.0]
radius = 0.05
length = 0.2
friction = 0.3
[[obstacles]]
type = "Capsule"
a = [2.0, 0.0, 0.0]
b = [2.0, 0.1, 0.0]
radius = 0.02
[[obstacles]]
type = "Box"
center = [3.0, 0.0, 0.0]
half_extents = [0.1, 0.2, 0.3]
rotation = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
[[obstacles]]
type = "Torus"
center = [4.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
radius = 0.1
tube_radius = 0.02
[script]
duration = 0.2
[[script.paths]]
object = "ball"
times = [0.0, 0.2]
points = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.02]]
[[script.paths]]
object = "cylinder2"
property = "axis"
times = [0.1]
points = [[0.0, 0.0, 1.0]]
"""
)


def test_every_obstacle_type_loads_with_its_fields():
    sc = scene_from_text(ALL, "all.toml")
    kinds = [type(o).__name__ for o in sc.world.obstacles]
    assert kinds == ["Sphere", "Plane", "Cylinder", "Capsule", "Box", "Torus"]
    assert list(sc.obstacles) == ["ball", "plane1", "cylinder2", "capsule3", "box4", "torus5"]
    ball, cyl, box = sc.obstacles["ball"], sc.obstacles["cylinder2"], sc.obstacles["box4"]
    assert ball.radius == 0.08 and ball.friction == 0.5
    assert cyl.length == 0.2 and cyl.friction == 0.3
    assert sc.obstacles["plane1"].friction == 0.0  # the default
    np.testing.assert_array_equal(box.rotation, [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert sc.world.contact_subdivisions == 2


def test_script_paths_move_an_obstacle_pose():
    """A path on ``center`` (default property) is interpolated linearly, one on ``axis`` is
    held from its single key on; the rope on the ball rises with it."""
    sc = scene_from_text(ALL, "all.toml")
    sc.advance(steps=100)
    # the value set before the last step is the path's value at its end time, t = 0.1
    assert_close(sc.obstacles["ball"].center, [0.0, 0.0, 0.01], ROUNDOFF, "ball centre")
    np.testing.assert_array_equal(sc.obstacles["cylinder2"].axis, [0.0, 0.0, 1.0])
    assert len(sc.obstacles["ball"].contacts) > 0


SPHERE = 'type = "Sphere"; center = [0, 0, 0]'
BOX = 'type = "Box"; center = [0, 0, 0]; half_extents = [1, 1, 1]'
BAD_TABLES = [
    (SPHERE + "; radius = 1; radius2 = 1", "obstacles[0].radius2: unknown key"),
    (SPHERE, "obstacles[0].radius: missing required key"),
    ("center = [0, 0, 0]; radius = 1", "obstacles[0].type: missing required key"),
    ('type = "Cone"; center = [0, 0, 0]', "obstacles[0].type: expected one of 'Plane'"),
    ('type = "Sphere"; center = [0, 0]; radius = 1', "obstacles[0].center: expected an array"),
    (SPHERE + '; radius = "big"', "obstacles[0].radius: expected a number"),
    (SPHERE + "; radius = -1", "obstacles[0].radius: must be a finite number > 0"),
    (SPHERE + "; radius = 1; friction = -0.1", "obstacles[0].friction: must be a finite number"),
    (
        'type = "Plane"; point = [0, 0, 0]; normal = [0, 0, 0]',
        "obstacles[0].normal: must not be the zero vector",
    ),
    (
        'type = "Torus"; center = [0, 0, 0]; axis = [0, 0, 1]; radius = 0.1; tube_radius = 0.2',
        "obstacles[0].tube_radius: must be < radius",
    ),
    (BOX + "; rotation = [[1, 0, 0], [0, 1, 0]]", "obstacles[0].rotation: expected a 3x3 matrix"),
    (
        BOX + "; rotation = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]",
        "obstacles[0].rotation: must be a rotation (det = +1)",
    ),
    (
        BOX + "; rotation = [[2, 0, 0], [0, 1, 0], [0, 0, 1]]",
        "obstacles[0].rotation: must be an orthonormal",
    ),
    (
        SPHERE + '; name = "b"; radius = 1; [[obstacles]]; ' + SPHERE + '; name = "b"; radius = 1',
        "obstacles[1].name: duplicate name 'b'",
    ),
]


@pytest.mark.parametrize(("table", "message"), BAD_TABLES)
def test_bad_obstacle_tables_name_the_key(table, message):
    """Each table is written with "; " for line breaks."""
    text = ROPE + "[[obstacles]]\n" + table.replace("; ", "\n") + "\n"
    with pytest.raises(ss.SceneError) as e:
        scene_from_text(text, "bad.toml")
    assert f"bad.toml: {message}" in str(e.value), str(e.value)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            '[[script.paths]]; object = "ball"; property = "radius"; times = [0.0]; '
            "points = [[0, 0, 0]]",
            "script.paths[0].property: expected one of 'center', got 'radius'",
        ),
        (
            '[[script.events]]; time = 0.0; object = "ball"; action = "disable"',
            "script.events[0].object: 'ball' is a Sphere obstacle",
        ),
        (
            '[[scenery]]; type = "ring"; attach = "ball"; radius = 0.01',
            "scenery[0].attach: expected the name of a constraint, got 'ball'",
        ),
    ],
)
def test_scripts_refer_to_obstacles_only_where_they_can(extra, message):
    """A path may move an obstacle's pose, nothing else of it; events and scenery refer to
    constraints only."""
    ball = '[[obstacles]]\ntype = "Sphere"\nname = "ball"\ncenter = [0, 0, 0]\nradius = 0.1\n'
    with pytest.raises(ss.SceneError) as e:
        scene_from_text(ROPE + ball + extra.replace("; ", "\n") + "\n", "bad.toml")
    assert f"bad.toml: {message}" in str(e.value), str(e.value)


def test_world_contact_subdivisions_is_checked_by_the_engine():
    text = ROPE.replace("contact_subdivisions = 2", "contact_subdivisions = 0")
    with pytest.raises(ss.SceneError, match=r"world\.contact_subdivisions: must be in 1\.\.=64"):
        scene_from_text(text, "bad.toml")


def test_save_load_save_writes_the_same_text_and_state(tmp_path):
    """A scene with every obstacle type, run until its script moved the ball: saved, loaded
    and saved again gives the same text; the reloaded obstacles have the moved pose."""
    sc = scene_from_text(ALL, "all.toml")
    sc.advance(steps=150)
    a = ss.save_scene(sc, tmp_path / "a.toml")
    sc2 = ss.load_scene(a)
    b = ss.save_scene(sc2, tmp_path / "b.toml")
    assert a.read_text() == b.read_text()
    for (n1, o1), (n2, o2) in zip(sc.obstacles.items(), sc2.obstacles.items()):
        assert n1 == n2 and repr(o1) == repr(o2)
    assert sc2.spec["obstacles"][0]["color"] == "#aaaaaa"
    np.testing.assert_array_equal(
        sc2.bodies["rope"].control_points, sc.bodies["rope"].control_points
    )


def test_a_bare_world_with_obstacles_saves_and_reloads(tmp_path):
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator="implicit")
    world.add_curve(
        ss.bspline(np.array([(-0.2 + 0.1 * i, 0.0, 0.011) for i in range(5)])),
        density=0.1,
        stretch_stiffness=50.0,
        bend_stiffness=1e-4,
        radius=0.01,
    )
    world.add(ss.Plane(point=(0, 0, 0), normal=(0, 0, 1), friction=0.4))
    world.contact_subdivisions = 3
    world.step(10)
    path = ss.save_scene(world, tmp_path / "w.toml")
    sc = ss.load_scene(path)
    (plane,) = sc.world.obstacles
    assert plane.friction == 0.4 and sc.world.contact_subdivisions == 3
    assert list(sc.obstacles) == ["plane0"]


def test_a_scene_file_world_steps_like_the_api_world():
    """The scene file is translated into the public API: the same rope and obstacles built by
    hand give bit-identical control points after 300 steps."""
    text = ROPE + (
        '[[obstacles]]\ntype = "Sphere"\ncenter = [0.0, 0.0, 0.0]\nradius = 0.08\nfriction = 0.5\n'
    )
    sc = scene_from_text(text, "a.toml")
    sc.advance(steps=300)
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator="implicit")
    world.contact_subdivisions = 2
    pts = np.asarray(sc.spec["bodies"][0]["points"])  # the line generator's points
    rope = world.add_curve(
        ss.bspline(pts),
        density=0.05,
        stretch_stiffness=1e3,
        bend_stiffness=1e-6,
        radius=0.002,
        damping=5.0,
    )
    world.add(ss.Sphere(center=(0, 0, 0), radius=0.08, friction=0.5))
    world.step(300)
    np.testing.assert_array_equal(rope.control_points, sc.bodies["rope"].control_points)


def test_info_lists_the_obstacles(tmp_path, capsys):
    p = tmp_path / "all.toml"
    p.write_text(ALL)
    assert main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    assert "obstacles   6 (contact pieces per span 2)" in out
    assert "ball           Sphere    center (0, 0, 0), radius 0.08, friction 0.5" in out
    assert "box4           Box       center (3, 0, 0), half_extents (0.1, 0.2, 0.3)" in out
    assert "path   ball.center: 2 keys" in out


# --------------------------------------------------------------------------------------------
# the shipped contact scenes


def test_rope_drape_comes_to_rest_on_the_ball_and_the_table():
    """``rope-drape``: a 0.6 m rope (0.05 kg/m, radius 4 mm) falls onto a ball of radius
    0.1 m standing on a table. At the end it is at rest, no sample of it is deeper than 1 % of
    its radius in either (closed-form distances, 4001 samples), and the forces of both
    obstacles (normal + friction, as vectors) sum to its weight ρ L g within 0.5 %."""
    sc = ss.load_scene("rope-drape")
    sc.run()
    rope = sc.bodies["rope"]
    assert_less(float(np.abs(rope.velocities).max()), REST_SPEED, "rope speed at rest (m/s)")
    r = 0.004
    p = rope.evaluate(np.linspace(0.0, 1.0, 4001))
    ball = np.linalg.norm(p - [0.0, 0.0, 0.1], axis=1) - 0.1 - r
    table = p[:, 2] - r
    for gap, what in ((ball, "ball"), (table, "table")):
        pen = max(0.0, -float(gap.min())) / r
        assert_less(pen, CONTACT_PENETRATION_REL, f"penetration / radius into the {what}")
    contacts = sc.obstacles["ball"].contacts + sc.obstacles["table"].contacts
    assert len(sc.obstacles["ball"].contacts) > 0 and len(sc.obstacles["table"].contacts) > 0
    total = sum(c.normal_force * c.normal + c.friction_force for c in contacts)
    weight = 0.05 * 0.6 * 9.81
    assert_close(
        total, [0.0, 0.0, weight], CONTACT_FORCE_SUM_REL * weight, "Σ contact forces vs weight"
    )


def test_capstan_scene_holds_below_e_mu_theta_and_slips_above():
    """``capstan``: θ = π, μ = 0.3. The load ratio T_hi / T_lo is read from the probes
    (k |target − P|) every 0.1 s; while it is below 0.95 e^{μθ} the low end has moved less
    than CAPSTAN_SCENE_CREEP; at the end (1.15 e^{μθ}) it has slipped by more than
    CAPSTAN_SCENE_SLIP toward the drum."""
    sc = ss.load_scene("capstan")
    rope, lo, hi = sc.bodies["rope"], sc.probes["low"], sc.probes["high"]
    bound = math.exp(0.3 * math.pi)
    start = rope.evaluate(0.0).copy()
    held = []
    while sc.time < sc.duration - 1e-9:
        sc.advance(0.1)
        t_lo = lo.stiffness * np.linalg.norm(np.asarray(lo.target) - rope.evaluate(0.0))
        t_hi = hi.stiffness * np.linalg.norm(np.asarray(hi.target) - rope.evaluate(1.0))
        if t_hi / t_lo < 0.95 * bound:
            held.append(float(np.linalg.norm(rope.evaluate(0.0) - start)))
    assert len(held) >= 10, "the ramp should spend at least 1 s below 0.95 e^(μθ)"
    assert_less(max(held), CAPSTAN_SCENE_CREEP, "low-end travel below 0.95 e^(μθ) (m)")
    assert_less(t_hi / t_lo, 1.2 * bound, "final load ratio")
    assert_less(1.1 * bound, t_hi / t_lo, "final load ratio")
    ran = float(rope.evaluate(0.0)[2] - start[2])  # the low end rises toward the drum
    assert_less(CAPSTAN_SCENE_SLIP, ran, "low-end travel at the end (m)")
