"""Direct manipulation in the browser (issue 11): real mouse gestures on the canvas.

Debian's /usr/bin/chromium through Playwright (never ``playwright install``), one viewer and one
page for the module.  Every test runs paused and steps a fixed number of single steps (under the
viewer's lock), never a wall-clock wait for the physics, so a loaded machine changes nothing but
the duration.  Where a gesture lands is computed here from the camera the browser reports
(position, look-at, up, vertical field of view, canvas size): a pinhole projection written in
this file, independent of the viewer's own code.
"""

from __future__ import annotations

import io
import time

import numpy as np
import pytest
from slidespline.viewer import run_viewer
from slidespline.viewer.nodes import RING_MAJOR
from tolerance import (
    DRAG_DISTANCE,
    DRAG_FOLLOW,
    EDIT_REACHED,
    FRAME_CENTRE_PX,
    GRAB_PICK_PX,
    PIXEL_CHANGED,
    RENDER_ROUNDING_PX,
    ROUNDOFF,
    SWITCH_PICTURE_CHANGED,
    TUBE_COLOR,
    TUBE_RUN_PX,
    assert_close,
    assert_less,
)
from viewer_support import VIEWPORT, browser_page, free_port, wait_for

DRAG_PX = 100.0  # the drag: 100 pixels
SETTLE = 1.0  # simulated seconds stepped while the mouse holds the grab


@pytest.fixture(scope="module")
def viewer(tmp_path_factory):
    root = tmp_path_factory.mktemp("grab-root")
    v = run_viewer("shoelace", port=free_port(), block=False, verbose=False, fps=10, root=root)
    yield v
    v.stop()


@pytest.fixture(scope="module")
def page(viewer, tmp_path_factory):
    with browser_page(viewer, tmp_path_factory.mktemp("chromium-grab")) as pg:
        yield pg


# --------------------------------------------------------------------------------------------
# the browser's camera, as it reports it, and a pinhole projection


class Camera:
    """The one client's camera: position, look-at, up, vertical fov; the canvas size."""

    def __init__(self, viewer):
        cams = [c.camera for c in viewer.server.get_clients().values()]
        assert len(cams) == 1, f"{len(cams)} clients"
        c = cams[0]
        self.position = np.array(c.position, dtype=float)
        self.look_at = np.array(c.look_at, dtype=float)
        self.fov = float(c.fov)
        # the canvas fills the page: CSS pixels are the viewport's (the size the camera
        # reports is its render resolution, which viser lowers on a slow software renderer)
        self.width, self.height = VIEWPORT["width"], VIEWPORT["height"]
        # ... with the viewport's aspect, to the render size's rounding to whole pixels
        off = abs(c.image_width * self.height - c.image_height * self.width) / self.width
        assert off <= RENDER_ROUNDING_PX, f"render size {c.image_width}x{c.image_height}"
        f = self.look_at - self.position
        self.forward = f / np.linalg.norm(f)
        r = np.cross(self.forward, np.array(c.up_direction, dtype=float))
        self.right = r / np.linalg.norm(r)
        self.up = np.cross(self.right, self.forward)
        # pixels per unit of x/z at the canvas: (H/2) / tan(fov/2)
        self.focal = 0.5 * self.height / np.tan(0.5 * self.fov)

    def pose(self) -> np.ndarray:
        return np.concatenate([self.position, self.look_at])

    def depth(self, p) -> float:
        return float((np.asarray(p, dtype=float) - self.position) @ self.forward)

    def pixel(self, p) -> np.ndarray:
        rel = np.asarray(p, dtype=float) - self.position
        z = rel @ self.forward
        return np.array(
            [
                0.5 * self.width + self.focal * (rel @ self.right) / z,
                0.5 * self.height - self.focal * (rel @ self.up) / z,
            ]
        )

    def world_per_pixel(self, p) -> float:
        """World length of one pixel in the plane through ``p`` parallel to the screen."""
        return self.depth(p) / self.focal


def paused_at_start(viewer, page, scene: str) -> None:
    """``scene`` opened, paused at t = 0, its script off (the hand is the user's)."""
    if viewer.read(lambda sc: sc.name) != scene:
        viewer.open(scene)
    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: viewer.state.paused, what="pause")
    viewer.reset()
    viewer.state.paused = True
    viewer.state.script_on = False
    wait_for(lambda: len(viewer.server.get_clients()) == 1, what="the browser")
    time.sleep(1.0)  # the new scene's nodes reach the browser (drawing only, paused)


def step(viewer, seconds: float) -> None:
    """Exactly round(seconds / dt) steps, taken by the paused loop under the lock."""
    with viewer.state.lock:
        dt = viewer.scene.world.timestep
        t0 = viewer.scene.time
        n = round(seconds / dt)
        viewer.state.single_steps += n
    wait_for(lambda: viewer.time >= t0 + (n - 0.5) * dt, what=f"{n} steps")


def drag(page, viewer, start_px, delta_px, hold) -> None:
    """Press at ``start_px``, move by ``delta_px`` in 10 moves (the browser sends a throttled
    update ~20 times a second: each move waits for it), call ``hold()`` with the button still
    down, release."""
    x0, y0 = (float(a) for a in start_px)
    page.mouse.move(x0, y0)
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(x0 + delta_px[0] * k / 10, y0 + delta_px[1] * k / 10)
        time.sleep(0.08)
    try:
        hold()
    finally:
        page.mouse.up()


def wait_for_pointer(viewer, cam: Camera, px, what: str) -> None:
    """Until the last drag event the loop applied has the pointer at pixel ``px``."""

    def there():
        d = viewer.last_drag
        return d is not None and np.linalg.norm(cam.pixel(d[2]) - px) < 1.0

    wait_for(there, what=f"{what} (last drag: {viewer.last_drag})")


# --------------------------------------------------------------------------------------------
# tests


def test_drag_the_lace_moves_it_and_not_the_camera(viewer, page):
    paused_at_start(viewer, page, "shoelace")
    cam = Camera(viewer)
    # a point near the tip of the tail before the first eyelet: the part of the lace nothing
    # else holds (the other end is held by the scene's "hand", a fixed point).  Dragged 100 px
    # right, toward below the first eyelet, the tail folds (no bend stiffness) and the held
    # point can follow all the way; dragged away from the eyelet it could not (the lace is
    # inextensible and its other end fixed)
    s = np.linspace(0.0, 1.0, 2001)
    pts = viewer.read(lambda sc: sc.bodies["lace"].evaluate(s))
    want = np.array([-0.036, -0.0275, 0.0])
    i = int(np.argmin(np.linalg.norm(pts - want, axis=1)))
    p0 = pts[i]
    start = cam.pixel(p0)
    delta = np.array([DRAG_PX, 0.0])  # right
    expected = DRAG_PX * cam.world_per_pixel(p0)  # world distance of the drag
    result = {}

    def hold():
        wait_for_pointer(viewer, cam, start + delta, "the end of the drag")
        probe = viewer.state.grab[0]
        s_held = float(probe.s)
        result["target"] = np.array(probe.target)
        result["s"] = s_held
        result["before"] = viewer.read(lambda sc: sc.bodies["lace"].evaluate(s_held))
        step(viewer, SETTLE)
        result["after"] = viewer.read(lambda sc: sc.bodies["lace"].evaluate(s_held))
        result["probes"] = viewer.read(lambda sc: len(sc.world.probes))
        result["spring"] = "/probe/grab" in viewer.graph.nodes

    drag(page, viewer, start, delta, hold)
    wait_for(lambda: viewer.state.grab is None, what="the release")
    assert viewer.read(lambda sc: len(sc.world.probes)) == 0, "the probe stays after release"
    assert result["probes"] == 1 and result["spring"], "the probe and its drawn spring"
    wait_for(lambda: "/probe/grab" not in viewer.graph.nodes, what="the spring to go")
    # the point held is the one under the pointer: within the tube's radius (the pointer hits
    # its skin) and the pixel the press was rounded to
    near = viewer.graph.tube_radii[0] + GRAB_PICK_PX * cam.world_per_pixel(p0)
    assert_less(np.linalg.norm(result["before"] - p0), near, "held point to the pressed one")
    moved_target = np.linalg.norm(result["target"] - result["before"])
    moved = np.linalg.norm(result["after"] - result["before"])
    print(
        f"drag {DRAG_PX:.0f} px = {expected * 1e3:.2f} mm: target {moved_target * 1e3:.2f} mm,"
        f" lace point {moved * 1e3:.2f} mm after {SETTLE} s"
    )
    assert_close(moved_target, expected, DRAG_DISTANCE, "target moved / expected", relative=True)
    assert_close(moved, expected, DRAG_DISTANCE, "grabbed point moved / expected", relative=True)
    along = (result["after"] - result["before"]) @ cam.right / moved
    assert_less(1.0 - along, DRAG_FOLLOW, "1 - cos(angle) of the motion to the screen's right")
    assert_close(Camera(viewer).pose(), cam.pose(), ROUNDOFF, "camera pose after the drag")
    assert np.all(np.isfinite(viewer.read(lambda sc: sc.bodies["lace"].control_points)))


def test_pulling_the_lacing_keeps_it_in_its_eyelets(viewer, page):
    """Regression: the grab spring was 100 N/m whatever the scene; on a lace control point
    (0.5 g / 120) at dt = 1 ms that is ω dt = 4.8, beyond the explicit bound 2 (the probe's
    force is not in the implicit solve): a 3 cm pull between two eyelets overshot, crumpled the
    lace and left it 2.8 cm off its eyelets after 20 steps.  The stiffness now comes from the
    scene (ω dt = 0.5): the eyelets hold the lace to 1 mm all along the pull."""
    paused_at_start(viewer, page, "shoelace")
    cam = Camera(viewer)
    s = np.linspace(0.0, 1.0, 2001)
    pts = viewer.read(lambda sc: sc.bodies["lace"].evaluate(s))
    # the middle of the straight run from the second eyelet (top) to the third (bottom)
    p0 = pts[int(np.argmin(np.linalg.norm(pts - np.array([0.0375, 0.0, 0.0]), axis=1)))]
    start = cam.pixel(p0)
    delta = np.array([60.0, 0.0])
    residuals = []

    def hold():
        wait_for_pointer(viewer, cam, start + delta, "the end of the drag")
        for _ in range(15):  # 20 steps at a time: the transient is in the first tens of steps
            step(viewer, 20 * viewer.read(lambda sc: sc.world.timestep))
            residuals.append(viewer.read(lambda sc: sc.world.max_residual))

    drag(page, viewer, start, delta, hold)
    active = viewer.read(lambda sc: [bool(h.active) for h in sc.world.constraints])
    print(f"max residual while pulled: {max(residuals):.2e} m; active: {active}")
    assert_less(max(residuals), EDIT_REACHED, "max constraint residual while pulled")
    assert all(active), "an eyelet let the lace go"


HAND_PULL = 0.054  # m: the drag of the shoelace's hand that whipped the lace out of its eyelets


def test_dragging_the_shoelace_hand_keeps_the_lace_in_its_eyelets(viewer, page):
    """Regression (issue 11, last session's finding): dragging the hand (the FixedPoint at the
    lace's end) 5.4 cm whipped the lace out of all six eyelets; with the divergence guard the
    same jump of the target raised a DivergenceError within 16 steps, and a smooth pull at
    0.1 m/s made the middle eyelets' s(t) oscillate with period two steps (|s'| to 20/s).  The
    dragged target now follows the pointer at ``app.DRAG_SPEED`` (0.15 scene sizes/s, 3 cm/s
    here), moved every step: the lace is pulled through, every eyelet holding it to 1 mm, and
    those it leaves are the first ones from its free tail, left through its end (s = 0)."""
    paused_at_start(viewer, page, "shoelace")
    cam = Camera(viewer)
    hand0 = viewer.read(lambda sc: np.array(sc.objects["hand"].target))
    start = cam.pixel(hand0)  # the centre of the hand's sphere
    delta = np.array([HAND_PULL / cam.world_per_pixel(hand0), 0.0])  # 5.4 cm right (+x)

    def hold():
        wait_for_pointer(viewer, cam, start + delta, "the end of the drag")

    drag(page, viewer, start, delta, hold)
    assert viewer.state.grab is None, "a drag on the hand grabbed the lace"
    goal = np.array(viewer.state.goals["hand"])
    assert_close(goal - hand0, [HAND_PULL, 0.0, 0.0], DRAG_DISTANCE * HAND_PULL, "hand's goal")
    dt = viewer.read(lambda sc: sc.world.timestep)
    travel = HAND_PULL / (viewer.state.drag_speed * viewer.size)
    residuals = []
    for _ in range(round((travel + SETTLE) / (20 * dt))):  # 20 steps at a time
        step(viewer, 20 * dt)
        residuals.append(viewer.read(lambda sc: sc.world.max_residual))
    names = [f"eyelet{k}" for k in range(1, 7)]

    def read(sc):
        eyelets = [sc.objects[n] for n in names]
        end = np.asarray(sc.bodies["lace"].evaluate(1.0)).reshape(3)
        return (
            [bool(h.active) for h in eyelets],
            [bool(h.free_state["exited"][0]) for h in eyelets],
            [float(h.s) for h in eyelets],
            np.array(sc.objects["hand"].target),
            end,
            np.all(np.isfinite(sc.bodies["lace"].control_points)),
        )

    active, exited, s, hand, end, finite = viewer.read(read)
    print(
        f"hand pulled {np.linalg.norm(hand - hand0) * 1e3:.1f} mm in {travel:.2f} s: max residual"
        f" {max(residuals):.2e} m; active {active}; exited {exited}; s {np.round(s, 3)}"
    )
    assert viewer.state.error == "" and finite, viewer.state.error
    assert_close(hand, goal, 0.0, "the hand's target at the pointer's goal")
    assert_less(float(np.linalg.norm(end - hand)), EDIT_REACHED, "lace end to the hand")
    assert_less(max(residuals), EDIT_REACHED, "max residual of the holding eyelets")
    held = active.index(True)
    assert all(active[held:]), f"an eyelet other than the first ones let go: {active}"
    assert all(exited[:held]), f"a released eyelet did not leave through the end: {exited}"
    assert held <= 2 and all(x == 0.0 for x in s[:held]), (held, s)


def ring_rim(viewer, cam: Camera, name: str) -> np.ndarray:
    """A world point on the rim of sliding point ``name``'s ring, toward the screen's up (the
    ring's axis is the curve's tangent; the rim direction is the screen's up made normal to
    it)."""

    def read(sc):
        h = sc.objects[name]
        return np.array(h.target), np.array(h.curve.derivative(float(h.s)))

    centre, tangent = viewer.read(read)
    t = tangent / np.linalg.norm(tangent)
    e = cam.up - (cam.up @ t) * t
    e /= np.linalg.norm(e)
    return centre + RING_MAJOR * viewer.graph.marker_radius * e


def test_drag_a_sliding_point_marker_moves_its_target(viewer, page):
    paused_at_start(viewer, page, "direct-edit")
    cam = Camera(viewer)
    target0 = viewer.read(lambda sc: np.array(sc.objects["edit"].target))
    rim = ring_rim(viewer, cam, "edit")
    start = cam.pixel(rim)
    delta = np.array([0.0, -60.0])
    expected = 60.0 * cam.world_per_pixel(rim) * cam.up  # the target's displacement

    def hold():
        wait_for_pointer(viewer, cam, start + delta, "the end of the drag")

    drag(page, viewer, start, delta, hold)
    assert viewer.state.grab is None, "a drag on the marker grabbed the curve"
    # the target goes where the pointer went, at the drag speed (app.DRAG_SPEED): paused, it
    # has not moved yet; it gets there within |displacement| / speed of simulated time
    goal = viewer.read(lambda sc: np.array(viewer.state.goals["edit"]))
    assert_close(goal - target0, expected, DRAG_DISTANCE * np.linalg.norm(expected), "goal")
    speed = viewer.state.drag_speed * viewer.size
    travel = float(np.linalg.norm(goal - target0)) / speed
    step(viewer, travel + SETTLE)
    assert "edit" not in viewer.state.goals, "the target did not arrive"
    target = viewer.read(lambda sc: np.array(sc.objects["edit"].target))
    moved = target - target0
    print(f"target moved {moved * 1e3} mm in {travel:.2f} s, expected {expected * 1e3} mm")
    assert_close(moved, expected, DRAG_DISTANCE * np.linalg.norm(expected), "target displacement")

    def through(sc):
        s = np.linspace(0.0, 1.0, 4001)
        pts = sc.bodies["curve"].evaluate(s)
        return float(np.linalg.norm(pts - target, axis=1).min()), sc.world.max_residual

    gap, residual = viewer.read(through)
    print(f"curve to the new target: {gap * 1e3:.3f} mm, residual {residual:.2e} m")
    assert_less(gap, EDIT_REACHED, "distance of the curve to the dragged target")
    assert_close(Camera(viewer).pose(), cam.pose(), ROUNDOFF, "camera pose after the drag")


def test_drag_a_patch(viewer, page):
    paused_at_start(viewer, page, "patch-sliding")
    cam = Camera(viewer)
    # a point of the patch away from its sliding points: the one nearest to the view centre
    # among a grid, kept only if no marker is within 15 % of the scene size

    def read(sc):
        body = next(iter(sc.bodies.values()))
        g = np.linspace(0.1, 0.9, 9)
        uv = np.array([(u, v) for u in g for v in g])
        pts = np.asarray(body.evaluate(uv))
        marks = [np.array(sc.objects[c["name"]].target) for c in sc.spec["constraints"]]
        return body, uv, pts, marks

    body_name = viewer.read(lambda sc: next(iter(sc.bodies)))
    _, uv, pts, marks = viewer.read(read)
    far = [min(np.linalg.norm(p - m) for m in marks) for p in pts]
    i = int(np.argmax(far))
    p0 = pts[i]
    start = cam.pixel(p0)
    delta = np.array([0.0, -DRAG_PX * 0.6])
    expected = DRAG_PX * 0.6 * cam.world_per_pixel(p0)
    result = {}

    def hold():
        wait_for_pointer(viewer, cam, start + delta, "the end of the drag")
        probe = viewer.state.grab[0]
        result["uv"] = np.array(probe.uv)
        result["target"] = np.array(probe.target)
        held = tuple(result["uv"])
        result["before"] = viewer.read(lambda sc: sc.bodies[body_name].evaluate(np.array(held)))
        step(viewer, SETTLE)
        result["after"] = viewer.read(lambda sc: sc.bodies[body_name].evaluate(np.array(held)))

    drag(page, viewer, start, delta, hold)
    wait_for(lambda: viewer.state.grab is None, what="the release")
    assert_close(result["uv"], uv[i], 0.05, "(u, v) held vs under the pointer")
    moved_target = np.linalg.norm(result["target"] - np.asarray(result["before"]).reshape(3))
    moved = (np.asarray(result["after"]) - np.asarray(result["before"])).reshape(3)
    print(
        f"patch: drag {expected * 1e3:.1f} mm, target {moved_target * 1e3:.1f} mm,"
        f" point {np.linalg.norm(moved) * 1e3:.1f} mm"
    )
    assert_close(moved_target, expected, DRAG_DISTANCE, "target moved / expected", relative=True)
    assert_less(0.5 * expected, moved @ cam.up, "the patch point's motion up the screen")
    assert_close(Camera(viewer).pose(), cam.pose(), ROUNDOFF, "camera pose after the drag")


def screenshot(page) -> np.ndarray:
    from PIL import Image

    png = page.screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def curve_coloured(pixels: np.ndarray, color) -> np.ndarray:
    """Pixels of the curve's colour, shaded: ``pixel ≈ k * color`` for a k in [0.3, 1.3]
    (the lights darken or brighten the tube across it), within ``TUBE_COLOR`` of that line in
    RGB relative to |color|."""
    c = np.asarray(color, dtype=float)
    k = pixels @ c / (c @ c)
    off = np.linalg.norm(pixels - k[..., None] * c, axis=-1) / np.linalg.norm(c)
    return (k > 0.3) & (k < 1.3) & (off < TUBE_COLOR)


def longest_run(mask: np.ndarray) -> int:
    best = run = 0
    for m in mask:
        run = run + 1 if m else 0
        best = max(best, run)
    return best


def test_the_lace_is_drawn_as_a_tube(viewer, page):
    paused_at_start(viewer, page, "shoelace")
    page.get_by_label("Grid", exact=True).uncheck()
    time.sleep(1.0)
    cam = Camera(viewer)
    # the row through the middle of the lace between the first eyelet and the second
    mid = viewer.read(lambda sc: sc.bodies["lace"].evaluate(0.3))
    s = np.linspace(0.0, 1.0, 2001)
    pts = viewer.read(lambda sc: sc.bodies["lace"].evaluate(s))
    want = np.array([0.0125, 0.0, 0.0])
    mid = pts[int(np.argmin(np.linalg.norm(pts - want, axis=1)))]
    x, y = cam.pixel(mid)
    img = screenshot(page)
    page.get_by_label("Grid", exact=True).check()
    row = img[int(round(y)), max(0, int(x) - 40) : int(x) + 40]
    color = viewer.graph.curve_colors[0]
    run = longest_run(curve_coloured(row, color))
    radius_px = viewer.graph.tube_radii[0] / cam.world_per_pixel(mid)
    print(f"tube: {run} curve-coloured pixels in a row (radius {radius_px:.1f} px)")
    assert run >= TUBE_RUN_PX, f"{run} curve-coloured pixels across the lace"


def slide_to_the_right_end(page, label: str) -> None:
    """Press the thumb of the slider labelled ``label`` and drag it past the track's right
    end with the mouse (viser's slider is Mantine's: the thumb has role "slider")."""
    row = page.locator("div").filter(has=page.get_by_text(label, exact=True))
    thumb = row.filter(has=page.get_by_role("slider")).last.get_by_role("slider")
    thumb.scroll_into_view_if_needed()
    time.sleep(0.3)
    box = thumb.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(x + 30.0 * k, y)
        time.sleep(0.03)
    page.mouse.up()


def open_parameters(page) -> None:
    if not page.get_by_text("log10 bend", exact=True).is_visible():
        page.get_by_text("Parameters", exact=True).click()
        page.get_by_text("log10 bend", exact=True).wait_for()


@pytest.mark.parametrize(
    ("scene", "key"), [("direct-edit", "bend"), ("patch-sliding", "bend"), ("shoelace", "damping")]
)
def test_a_parameter_slid_to_the_end_leaves_a_finite_state(viewer, page, scene, key):
    paused_at_start(viewer, page, scene)
    open_parameters(page)
    slider = viewer.panel.g[key]
    top = 10.0**slider.max
    body = viewer.panel.g["body"].value
    before = viewer.read(lambda sc: float(getattr(sc.bodies[body], key)))
    notices = len(viewer.notices)
    slide_to_the_right_end(page, f"log10 {key}")

    def settled():
        value = viewer.read(lambda sc: float(getattr(sc.bodies[body], key)))
        refused = any("refused" in b for _, b, _ in list(viewer.notices)[notices:])
        return refused or value == pytest.approx(top)

    wait_for(settled, what=f"{key} at the end of its range, or refused")
    value = viewer.read(lambda sc: float(getattr(sc.bodies[body], key)))
    refusals = [b for _, b, _ in list(viewer.notices)[notices:] if "refused" in b]
    step(viewer, SETTLE)

    def state(sc):
        cps = [np.asarray(b.control_points) for b in sc.bodies.values()]
        return all(np.all(np.isfinite(c)) for c in cps), sc.world.max_residual, sc.world.integrator

    finite, residual, integrator = viewer.read(state)
    print(f"{scene} {key}: {before:.3g} -> {value:.3g} ({integrator}); {refusals}")
    assert finite and np.isfinite(residual), f"{scene}: a non-finite state after {key} = {value}"
    assert viewer.state.error == "", viewer.state.error
    if refusals:  # refused: the message names the stable range; the value is the last one
        # accepted on the way (the slider sends values while it moves), inside that range
        assert "stable up to about" in refusals[-1], refusals[-1]
        stable = float(refusals[-1].split("stable up to about ")[1].split()[0])
        assert before <= value <= stable < top, (before, value, stable, top)
        assert integrator == "explicit", "the implicit step refused a change"
    else:
        assert_close(value, top, ROUNDOFF, f"{key} at the right end", relative=True)


# --------------------------------------------------------------------------------------------
# camera and time


def panel_left(page) -> float:
    """The x of the control panel's left edge (the panel floats over the canvas)."""
    box = page.get_by_role("button", name="Frame scene").bounding_box()
    return box["x"] - 10.0  # the panel's padding left of its buttons (measured: ~10 px)


def test_the_camera_frames_the_scene_left_of_the_panel(viewer, page):
    paused_at_start(viewer, page, "shoelace")
    viewer.frame_scene()
    wait_for(
        lambda: np.allclose(Camera(viewer).pose(), np.concatenate(viewer.graph.camera[:2])),
        what="the framed camera to reach the browser",
    )
    cam = Camera(viewer)
    # everything the scene shows: the lace, the hand (the fixed point at its end), the eyelets
    s = np.linspace(0.0, 1.0, 400)
    pts = viewer.read(lambda sc: sc.bodies["lace"].evaluate(s))
    xs = np.array([cam.pixel(p)[0] for p in pts])
    left = panel_left(page)
    print(f"lace from x = {xs.min():.0f} to {xs.max():.0f} px; the panel starts at {left:.0f} px")
    assert_less(xs.max(), left, "rightmost pixel of the lace vs the panel's left edge")
    assert_less(0.0, xs.min(), "leftmost pixel of the lace")
    # the centre of the scene is in the middle of the free area, to the panel's width estimate
    centre = cam.pixel(viewer.graph.center)[0]
    assert_close(centre, 0.5 * left, FRAME_CENTRE_PX, "scene centre vs the free area's middle")


def test_frame_scene_button_restores_the_camera(viewer, page):
    paused_at_start(viewer, page, "direct-edit")
    framed = np.concatenate(viewer.graph.camera[:2])
    # orbit: a drag that starts in empty space (bottom left, below the curve) moves the camera
    page.mouse.move(60, VIEWPORT["height"] - 60)
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(60 + 15 * k, VIEWPORT["height"] - 60 - 5 * k)
        time.sleep(0.05)
    page.mouse.up()
    wait_for(
        lambda: np.linalg.norm(Camera(viewer).pose() - framed) > 0.01 * viewer.size,
        what="the camera to orbit",
    )
    page.get_by_role("button", name="Frame scene").click()
    wait_for(
        lambda: np.linalg.norm(Camera(viewer).pose() - framed) < ROUNDOFF * viewer.size + 1e-9,
        what="the camera back where the scene opened",
    )


def test_a_scene_waits_for_the_first_browser(page, tmp_path):
    v = run_viewer("shoelace", port=free_port(), block=False, verbose=False, fps=10, root=tmp_path)
    other = None
    try:
        frames = v.loop.frames
        wait_for(lambda: v.loop.frames > frames + 5, what="frames without a browser")
        assert v.time == 0.0 and v.state.waiting and v.state.paused
        assert "waiting for a browser" in v.panel.status_line()
        other = page.context.new_page()
        other.goto(v.url)
        other.get_by_role("button", name="Pause").wait_for()
        wait_for(lambda: v.time > 0.0, what="the clock to start with the first browser")
        assert not v.state.waiting
    finally:
        if other is not None:
            other.close()
        v.stop()


# --------------------------------------------------------------------------------------------
# scene switches from the page


def pick(page, label: str, option: str) -> None:
    """Choose ``option`` in the viser dropdown labelled ``label``."""
    page.get_by_label(label, exact=True).click(no_wait_after=True)
    page.get_by_role("option", name=option, exact=True).click(no_wait_after=True)


def view_pixels(page) -> np.ndarray:
    """The canvas left of the panel."""
    left = int(panel_left(page))
    return screenshot(page)[:, :left]


def readout(viewer, name: str) -> int:
    viewer.panel.update_readouts(force=True)
    line = next(x for x in viewer.panel.g["numbers"].content.splitlines() if f"| {name} |" in x)
    return int(line.split("|")[2].split()[0])


def test_every_scene_switch_in_the_browser(viewer, page):
    """The covering set: every shipped scene opened after a different one, in both orders of
    the list (names + reversed names: each scene follows two different scenes), from the
    page's picker.  After each: no exception in the loop, a different picture, and the
    readouts (DOFs, free variables) of the new scene."""
    from slidespline.scene import list_scenes
    from slidespline.viewer.edits import free_variables

    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: viewer.state.paused, what="pause")
    names = list_scenes()
    order = names + names[::-1]
    failures = viewer.loop.failures
    if viewer.read(lambda sc: sc.name) != order[0]:
        pick(page, "Scene", order[0])
        wait_for(lambda: viewer.read(lambda sc: sc.name) == order[0], what=order[0])
    time.sleep(1.5)
    before = view_pixels(page)
    for a, b in zip(order, order[1:]):
        if a == b:
            continue
        pick(page, "Scene", b)
        wait_for(lambda b=b: viewer.read(lambda sc: sc.name) == b, what=f"{a} -> {b}")
        time.sleep(1.5)  # drawing only (paused): the new nodes reach the page
        after = view_pixels(page)
        changed = int(np.count_nonzero(np.abs(after - before).sum(axis=2) > PIXEL_CHANGED))
        dofs, free = viewer.read(
            lambda sc: (
                sum(np.asarray(x.control_points).size for x in sc.bodies.values()),
                free_variables(sc),
            )
        )
        print(f"{a} -> {b}: {changed} pixels changed, {dofs} DOFs, {free} free")
        assert viewer.loop.failures == failures and viewer.state.error == "", (
            f"{a} -> {b}: {viewer.state.error}"
        )
        assert changed > SWITCH_PICTURE_CHANGED, f"{a} -> {b}: only {changed} pixels changed"
        assert readout(viewer, "DOFs") == dofs, f"{a} -> {b}: DOFs"
        assert readout(viewer, "free variables") == free, f"{a} -> {b}: free variables"
        before = after


def test_names_checkbox_labels_every_marker(viewer, page):
    paused_at_start(viewer, page, "shoelace")
    page.get_by_label("Names", exact=True).check()
    names = viewer.read(lambda sc: [c["name"] for c in sc.spec["constraints"]])
    try:
        wait_for(lambda: all(f"/label/{n}" in viewer.graph.nodes for n in names), what="the labels")
        for n in names:
            h = viewer.graph.nodes[f"/label/{n}"]
            assert h.visible and h.text.startswith(f"{n} ("), h.text
    finally:
        page.get_by_label("Names", exact=True).uncheck()
    wait_for(
        lambda: not any(viewer.graph.nodes[f"/label/{n}"].visible for n in names),
        what="the labels hidden",
    )
