"""The viewer on a World built in Python (``ss.view(world)``, issue 11): obstacles drawn at
their poses and following a kinematic move, their live contacts, constraint-force readouts,
the ground's soft shadows and a camera set by the scene file.

Debian's /usr/bin/chromium through Playwright (never ``playwright install``), one viewer and one
page for the module, paused: nothing here waits on the physics.  Every reference is computed in
this file: the obstacles' closed-form surfaces (a mesh vertex lies on them), the weight a
hanging rope's fixed point carries (ρ L g), the pinhole projection of the camera the browser
reports (``test_viewer_grab.Camera``) and the straight line from a lace point to its shadow
along the light.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import slidespline as ss
from slidespline.viewer.nodes import FORCE_LENGTH_MIN
from slidespline.viewer.obstacles import FORCE_SIZES, OBSTACLE_RGB
from test_viewer_grab import Camera, screenshot
from tolerance import (
    CAMERA_POSE,
    CONSTRAINT_FORCE_REL,
    MESH_FLOAT32,
    OBSTACLE_CHROMA,
    OBSTACLE_HUE_COS,
    SHADOW_DARKER,
    SHADOW_HIT,
    SHADOW_PIXELS,
    assert_close,
    assert_less,
)
from viewer_support import VIEWPORT, browser_page, free_port, wait_for

G = 9.81
DENSITY = 0.1  # kg/m
RADIUS = 0.01  # m, the ropes' radius
HANG = 0.25  # m, the hanging rope's length
BALL = 0.1  # m, the radius of the ball the other rope is draped over


def _rope(world, points):
    return world.add_curve(
        ss.bspline(np.asarray(points, dtype=float)),
        density=DENSITY,
        stretch_stiffness=50.0,
        bend_stiffness=1e-4,
        radius=RADIUS,
        damping=10.0,
    )


def build_world():
    """A rope draped over a ball (μ = 0.8: it stays), a rope hanging from a FixedPoint, and one
    obstacle of every other kind, at rest after 3 s (``tests/test_contact.py``'s recipes)."""
    world = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -G), integrator="implicit")
    n = 25
    _rope(world, [(-0.12 + 0.24 * i / (n - 1), 0.0, BALL + RADIUS + 2e-3) for i in range(n)])
    hang = _rope(world, [(0.35, 0.0, 0.1 - HANG * i / 7) for i in range(8)])
    world.add(ss.FixedPoint(hang, s=0.0))
    c, s = np.cos(0.5), np.sin(0.5)
    obstacles = {
        "ball": ss.Sphere(center=(0.0, 0.0, 0.0), radius=BALL, friction=0.8),
        "box": ss.Box(
            center=(-0.3, 0.0, -0.05),
            half_extents=(0.04, 0.03, 0.05),
            rotation=[[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
        ),
        "cylinder": ss.Cylinder(center=(-0.3, 0.0, 0.12), axis=(1, 0, 1), radius=0.03, length=0.1),
        "capsule": ss.Capsule(a=(0.15, 0.0, -0.15), b=(0.25, 0.0, -0.05), radius=0.02),
        "torus": ss.Torus(center=(-0.15, 0, -0.12), axis=(0, 1, 0), radius=0.04, tube_radius=0.01),
        "mover": ss.Sphere(center=(0.2, 0.0, 0.15), radius=0.03),
        "floor": ss.Plane(point=(0.0, 0.0, -0.2), normal=(0.0, 0.0, 1.0)),
    }
    for ob in obstacles.values():
        world.add(ob)
    world.step(3000)
    return world, obstacles


@pytest.fixture(scope="module")
def built():
    return build_world()


@pytest.fixture(scope="module")
def viewer(built, tmp_path_factory):
    world, _ = built
    root = tmp_path_factory.mktemp("world-root")
    v = ss.view(
        world, port=free_port(), block=False, open_browser=False, verbose=False, fps=10, root=root
    )
    yield v
    v.stop()


@pytest.fixture(scope="module")
def page(viewer, tmp_path_factory):
    with browser_page(viewer, tmp_path_factory.mktemp("chromium-world")) as pg:
        pg.get_by_role("button", name="Pause").click()
        wait_for(lambda: viewer.state.paused, what="pause")
        yield pg


def on_world(viewer, page):
    """The World scene shown, paused, its camera the framed one, the nodes in the browser."""
    if not viewer.read(lambda sc: sc.name == "world"):
        raise AssertionError("the world scene is not shown")
    viewer.state.paused = True
    viewer.frame_scene()
    wait_for(
        lambda: np.allclose(Camera(viewer).pose(), np.concatenate(viewer.graph.camera[:2])),
        what="the framed camera",
    )
    time.sleep(1.0)


def settled(page, tries: int = 20) -> np.ndarray:
    """A screenshot once the picture has stopped changing (two in a row, 0.5 s apart, equal):
    the last change sent reached the browser and was drawn, however loaded the machine."""
    last = screenshot(page)
    for _ in range(tries):
        time.sleep(0.5)
        now = screenshot(page)
        if np.array_equal(now, last):
            return now
        last = now
    raise AssertionError(f"the picture still changes after {tries} screenshots")


# --------------------------------------------------------------------------------------------
# independent geometry


def rotation(wxyz) -> np.ndarray:
    """The rotation matrix of a unit quaternion (w, x, y, z) (the textbook form)."""
    w, x, y, z = (float(a) for a in wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def posed_vertices(node) -> np.ndarray:
    """A mesh node's vertices in the world: its rotation and position applied."""
    v = np.asarray(node.vertices, dtype=float)
    return v @ rotation(node.wxyz).T + np.asarray(node.position, dtype=float)


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def surface_error(ob, p: np.ndarray) -> float:
    """How far the points ``p`` are from the obstacle's closed-form surface (or, for the flat
    and faceted parts, the edges and caps a vertex must lie on), the largest over ``p``."""
    kind = ob.kind
    if kind == "Sphere":
        return float(np.abs(np.linalg.norm(p - ob.center, axis=1) - ob.radius).max())
    if kind == "Plane":
        return float(np.abs((p - ob.point) @ unit(ob.normal)).max())
    if kind == "Box":
        q = (p - ob.center) @ np.asarray(ob.rotation, dtype=float)  # box axes: the columns
        return float(np.abs(np.abs(q) - ob.half_extents).max())
    if kind == "Capsule":
        a, b = np.asarray(ob.a, dtype=float), np.asarray(ob.b, dtype=float)
        t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        d = np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1)
        return float(np.abs(d - ob.radius).max())
    a = unit(ob.axis)
    t = (p - ob.center) @ a
    rho = np.linalg.norm(p - ob.center - t[:, None] * a, axis=1)
    if kind == "Torus":
        return float(np.abs(np.hypot(rho - ob.radius, t) - ob.tube_radius).max())
    if kind == "Cylinder":  # every vertex on a rim (ρ = r) or a cap's centre (ρ = 0), |t| = L/2
        on_rim = np.minimum(np.abs(rho - ob.radius), rho)
        return float(max(np.abs(np.abs(t) - 0.5 * ob.length).max(), on_rim.max()))
    raise AssertionError(kind)


def inside_point(ob) -> np.ndarray:
    """A point whose pixel shows the obstacle (on the line of sight through its body)."""
    if ob.kind == "Torus":  # the centre is the hole: a point of the tube's centre circle
        e = np.cross(unit(ob.axis), [0.0, 0.0, 1.0])
        e = e if np.linalg.norm(e) > 1e-9 else np.array([1.0, 0.0, 0.0])
        return np.asarray(ob.center) + ob.radius * unit(np.cross(e, unit(ob.axis)))
    if ob.kind == "Capsule":
        return 0.5 * (np.asarray(ob.a) + np.asarray(ob.b))
    return np.asarray(ob.center, dtype=float)


def obstacle_coloured(pixel) -> bool:
    """``pixel`` has the obstacles' hue, however shaded: its chroma (the pixel less its grey
    mean) points the way the obstacle colour's does (cosine >= ``OBSTACLE_HUE_COS``) and is at
    least ``OBSTACLE_CHROMA`` of its brightness; the background and the ground are grey or
    bluish (chroma ~0 or the other way)."""
    p, c = np.asarray(pixel, dtype=float), np.asarray(OBSTACLE_RGB, dtype=float)
    pc, cc = p - p.mean(), c - c.mean()
    norm = np.linalg.norm(pc)
    if p.mean() <= 0 or norm == 0:
        return False
    cos = float(pc @ cc / (norm * np.linalg.norm(cc)))
    return cos >= OBSTACLE_HUE_COS and norm / p.mean() >= OBSTACLE_CHROMA


# --------------------------------------------------------------------------------------------
# tests


def test_every_obstacle_is_drawn_at_its_pose(viewer, page, built):
    _, obstacles = built
    on_world(viewer, page)
    world_obstacles = viewer.read(lambda sc: sc.world.obstacles)
    assert len(world_obstacles) == len(obstacles)
    cam = Camera(viewer)
    img = settled(page)
    size = viewer.size
    for i, ob in enumerate(world_obstacles):
        node = viewer.graph.nodes[f"/obstacle/{i}"]
        p = posed_vertices(node)
        err = surface_error(ob, p)
        print(f"{ob.kind}: {len(p)} vertices, off its surface by {err:.2e} m")
        assert_less(err, MESH_FLOAT32 * size, f"{ob.kind}: mesh vertices off the surface")
        if ob.kind == "Plane":
            span = np.ptp((p - ob.point) @ np.eye(3)[:2].T, axis=0)
            assert_less(size, span.min(), "the plane's square spans the scene")
            continue
        x, y = cam.pixel(inside_point(ob))
        pixel = img[int(round(y)), int(round(x))]
        print(f"  pixel ({x:.0f}, {y:.0f}): {pixel}")
        assert obstacle_coloured(pixel), f"{ob.kind}: pixel {pixel} at ({x:.0f}, {y:.0f})"


def test_a_kinematic_obstacle_is_followed_and_reset(viewer, page, built):
    _, obstacles = built
    on_world(viewer, page)
    mover = obstacles["mover"]
    i = viewer.read(lambda sc: sc.world.obstacles.index(mover))
    old = np.array(mover.center)
    new = old + np.array([0.0, 0.0, -0.12])  # down, into empty space left of the capsule
    viewer.read(lambda sc: setattr(mover, "center", new))
    node = viewer.graph.nodes[f"/obstacle/{i}"]
    wait_for(lambda: np.allclose(node.position, new, atol=0.0, rtol=1e-7), what="the move")
    cam = Camera(viewer)
    img = settled(page)  # the new pose drawn
    at_new, at_old = (img[int(round(y)), int(round(x))] for x, y in map(cam.pixel, (new, old)))
    print(f"moved: pixel at the new centre {at_new}, at the old one {at_old}")
    assert obstacle_coloured(at_new), f"the moved sphere is not drawn where it is: {at_new}"
    assert not obstacle_coloured(at_old), f"the moved sphere is still drawn where it was: {at_old}"
    assert_close(posed_vertices(node).mean(axis=0), new, MESH_FLOAT32 * viewer.size, "mesh centre")
    viewer.reset()  # ss.view's Reset: the state and the obstacles' fields as opened
    assert_close(np.array(mover.center), old, 0.0, "the obstacle's centre after Reset")
    node = viewer.graph.nodes[f"/obstacle/{i}"]
    assert_close(np.asarray(node.position, dtype=float), old, 0.0, "its node after Reset")


def test_live_contacts_are_drawn(viewer, page, built):
    _, obstacles = built
    on_world(viewer, page)

    def read(sc):
        cs = [c for ob in sc.world.obstacles for c in ob.contacts]
        pts = viewer.graph.nodes["/contacts"].points
        lines = viewer.graph.nodes["/forces"].points
        return cs, np.asarray(pts, dtype=float), np.asarray(lines, dtype=float)

    contacts, pts, lines = viewer.read(read)
    assert len(contacts) >= 3, f"{len(contacts)} contacts: the rope rests on the ball"
    assert all(c.normal_force > 0 for c in contacts)
    size = viewer.size
    want = np.array([c.point for c in contacts])
    assert pts.shape == want.shape, (pts.shape, want.shape)
    assert_close(pts, want, MESH_FLOAT32 * size, "contact markers vs the contacts' points")
    # force lines: along the normal, (FORCE_LENGTH_MIN + FORCE_SIZES F / F_max) sizes long
    top = max(c.normal_force for c in contacts)
    for c, (a, b) in zip(contacts, lines):
        length = FORCE_LENGTH_MIN * size + FORCE_SIZES * size * c.normal_force / top
        assert_close(a, c.point, MESH_FLOAT32 * size, "force line start")
        assert_close(b - a, length * unit(c.normal), MESH_FLOAT32 * size, "force line")
    print(f"{len(contacts)} contacts, normal forces {min(c.normal_force for c in contacts):.3g}"
          f" ... {top:.3g} N")  # fmt: skip


def test_constraint_forces_are_read_out(viewer, page):
    """The hanging rope's fixed point carries the rope's weight, ρ L g upward: the readout says
    so, in newtons, on the page."""
    on_world(viewer, page)
    viewer.panel.update_readouts(force=True)
    table = viewer.panel.g["forces"].content
    row = next(r for r in table.splitlines() if r.startswith("| fixedpoint"))
    cell = row.split("|")[2].strip()
    shown = float(cell)
    weight = DENSITY * HANG * G
    print(f"readout: {row!r}; ρ L g = {weight:.6g} N")
    # the engine's force to CONSTRAINT_FORCE_REL, plus the readout's rounding to 6 digits
    rounding = 0.5 * 10.0 ** (np.floor(np.log10(shown)) - 5)
    assert_close(shown, weight, CONSTRAINT_FORCE_REL * weight + rounding, "|F| shown (N)")
    page.locator("td", has_text=cell).first.wait_for(state="attached")


def test_the_ground_takes_soft_shadows(viewer, page):
    """Shoelace from above: with *Shadows* on, the ground (``graph.ground_z``) darkens, never
    brightens, and what darkens is the lace carried to the ground along one light direction:
    of the lace points ``p + (z - ground) (a, b, -1)`` (a, b fitted on a grid: the key light is
    viser's, its direction not ours to set) that the lace does not cover, at least
    ``SHADOW_HIT`` land on darkened pixels, for a light from above (|(a, b)| < 1; measured
    (a, b) = (-0.2, -0.2): three.js' (-0.2, 1, -0.2) of viser's default key light)."""
    viewer.open("shoelace")
    viewer.state.paused = True
    try:
        page.get_by_label("Grid", exact=True).check()
        page.get_by_label("Shadows", exact=True).check()
        time.sleep(1.0)
        cam = Camera(viewer)
        lit = settled(page)
        page.get_by_label("Shadows", exact=True).uncheck()
        time.sleep(1.0)
        unlit = settled(page)
    finally:
        page.get_by_label("Shadows", exact=True).check()
    left = int(VIEWPORT["width"] * 0.68)  # the canvas left of the panel
    darker = (unlit - lit).sum(axis=2)[:, :left]
    dark = int(np.count_nonzero(darker > SHADOW_DARKER))
    brighter = int(np.count_nonzero(darker < -SHADOW_DARKER))
    s = np.linspace(0.0, 1.0, 400)
    lace = viewer.read(lambda sc: sc.bodies["lace"].evaluate(s))
    lace_px = np.array([cam.pixel(p) for p in lace])
    radius_px = viewer.graph.tube_radii[0] / cam.world_per_pixel(lace[200])
    drop = lace[:, 2] - viewer.graph.ground_z

    def fit(a: float, b: float) -> tuple[float, int]:
        shadow = lace + drop[:, None] * np.array([a, b, -1.0])
        px = np.array([cam.pixel(p) for p in shadow])
        gap = np.linalg.norm(px[:, None] - lace_px[None], axis=2).min(axis=1)
        seen = px[(gap > radius_px + 2.0) & (px[:, 0] < left - 1)]
        hits = [darker[int(round(y)), int(round(x))] > SHADOW_DARKER / 2 for x, y in seen]
        return (float(np.mean(hits)) if len(seen) else 0.0), len(seen)

    grid = np.linspace(-0.8, 0.8, 17)
    (hit, seen), a, b = max((fit(a, b), a, b) for a in grid for b in grid)
    print(
        f"shadows: {dark} pixels darker, {brighter} brighter; light (a, b) = ({a:.1f}, {b:.1f}):"
        f" {hit:.2f} of {seen} shadow points darkened"
    )
    assert_less(SHADOW_PIXELS, dark, "pixels the shadows darken")
    assert brighter == 0, f"{brighter} pixels brighter with shadows on"
    assert seen > 50, f"only {seen} shadow points outside the lace"
    assert_less(SHADOW_HIT, hit, "fraction of the fitted shadow's points on dark pixels")
    assert np.hypot(a, b) < 1.0, f"the light is not from above: ({a}, {b}, -1)"


CAMERA = {"position": [0.9, -1.2, 0.6], "look_at": [0.45, 0.0, 0.05], "up": [0.0, 0.0, 1.0]}


def test_the_scene_files_camera_and_frame_button(viewer, page):
    """``[view] camera`` opens the scene with that camera; an orbit moves it, *Frame scene*
    puts it back; a bad camera is refused naming its key, the scene shown unchanged."""
    from pathlib import Path

    from slidespline.scene import scene_path

    text = Path(scene_path("direct-edit")).read_text()
    cam_toml = ", ".join(f"{k} = {v}" for k, v in CAMERA.items())
    good = text.replace("[view]", f"[view]\ncamera = {{{cam_toml}}}", 1)
    assert good != text
    (viewer.paths.root / "camera.toml").write_text(good)
    bad = good.replace("look_at = [0.45, 0.0, 0.05]", "look_at = [0.9, -1.2, 0.6]")
    (viewer.paths.root / "bad-camera.toml").write_text(bad)
    viewer.load_file("camera.toml")
    viewer.state.paused = True
    want = np.concatenate([CAMERA["position"], CAMERA["look_at"]])
    size = viewer.size
    wait_for(
        lambda: np.allclose(Camera(viewer).pose(), want, atol=CAMERA_POSE * size, rtol=0.0),
        what="the file's camera in the browser",
    )
    got = Camera(viewer)
    assert_close(got.pose(), want, CAMERA_POSE * size, "browser camera vs the file's")
    client = next(iter(viewer.server.get_clients().values()))
    up = unit(client.camera.up_direction)
    assert_close(up, CAMERA["up"], CAMERA_POSE, "the browser's up direction vs the file's")
    time.sleep(1.0)
    page.mouse.move(60, VIEWPORT["height"] - 60)  # orbit: a drag in empty space
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(60 + 15 * k, VIEWPORT["height"] - 60 - 5 * k)
        time.sleep(0.05)
    page.mouse.up()
    wait_for(lambda: np.linalg.norm(Camera(viewer).pose() - want) > 0.01 * size, what="the orbit")
    page.get_by_role("button", name="Frame scene").click()
    wait_for(
        lambda: np.allclose(Camera(viewer).pose(), want, atol=CAMERA_POSE * size, rtol=0.0),
        what="Frame scene back to the file's camera",
    )
    notices = len(viewer.notices)
    viewer.guarded(lambda: viewer.load_file("bad-camera.toml"))
    message = list(viewer.notices)[notices:]
    assert message and "view.camera.look_at" in message[-1][1], message
    assert viewer.read(lambda sc: sc.view.get("camera")) == CAMERA, "the scene shown changed"


@pytest.mark.parametrize(
    ("camera", "key", "says"),
    [
        ("{position = [0, -1, 0]}", "view.camera.look_at", "missing required key"),
        ("{position = [0, -1, 0], look_at = [0, -1, 0]}", "view.camera.look_at", "other than"),
        ("{position = [0, -1, 0], look_at = [0, 0, 0], up = [0, 2, 0]}", "view.camera.up", "sight"),
        ("{position = [0, -1, 0], look_at = [0, 0, 0], up = [0, 0, 0]}", "view.camera.up", "zero"),
        ("{position = [0, -1, 0], look_at = [0, 0, 0], fov = 1}", "view.camera.fov", "unknown"),
        ("{position = [0, 'a', 0], look_at = [0, 0, 0]}", "view.camera.position", "3 numbers"),
        ("[0, -1, 0]", "view.camera", "expected a table"),
    ],
)
def test_a_bad_camera_is_refused_naming_its_key(camera, key, says):
    from pathlib import Path

    from slidespline.scene import SceneError, scene_from_text, scene_path

    text = (
        Path(scene_path("direct-edit"))
        .read_text()
        .replace("[view]", f"[view]\ncamera = {camera}", 1)
    )
    with pytest.raises(SceneError) as e:
        scene_from_text(text, "cam.toml")
    assert f"cam.toml: {key}: " in str(e.value) and says in str(e.value), str(e.value)
