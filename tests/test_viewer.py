"""The browser viewer, driven through a real (headless) Chromium with Playwright.

Needs Debian's chromium at /usr/bin/chromium (``apt-get install -y chromium``) and the Python
``playwright`` package; the browser bundled by ``playwright install`` is never used.  Each test
talks to a viewer served in this process on a free loopback port, opened with the URL it prints
(with its per-launch token), and checks the server's state.
"""

from __future__ import annotations

import io
import os
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from slidespline.scene import load_scene
from slidespline.viewer import ViewerError, run_viewer
from slidespline.viewer.nodes import PANEL_HEIGHTS
from tolerance import (
    CLICK_S_RANGE,
    EDIT_MOVED,
    EDIT_REACHED,
    PIXEL_CHANGED,
    ROUNDOFF,
    SCENE_PIXELS_CURVES,
    SCENE_PIXELS_SURFACE,
    SWITCH_BLUR,
    SWITCH_PIXELS_DIFFER,
    assert_close,
    assert_less,
)
from viewer_support import HIDE_NOTICES, VIEWPORT, browser_page, free_port, wait_for

PANEL_LEFT = 760  # the control panel floats right of this x: compare the 3-D view left of it


# --------------------------------------------------------------------------------------------
# fixtures: one viewer and one browser page for the module


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """The viewer's working directory: the only place its page may save to or load from."""
    return tmp_path_factory.mktemp("viewer-root")


@pytest.fixture(scope="module")
def viewer(root):
    v = run_viewer(None, port=free_port(), block=False, verbose=False, fps=10, root=root)
    yield v
    v.stop()


@pytest.fixture(scope="module")
def page(viewer, tmp_path_factory):
    with browser_page(viewer, tmp_path_factory.mktemp("chromium-profile"), 15000) as pg:
        yield pg


def pick(page, label: str, option: str) -> None:
    """Choose ``option`` in the viser dropdown labelled ``label``."""
    # no_wait_after: the Select's click schedules no real navigation, but Playwright may wait
    page.get_by_label(label, exact=True).click(no_wait_after=True)
    page.get_by_role("option", name=option, exact=True).click(no_wait_after=True)


def text_input(page, label: str):
    """The text box right of ``label`` (viser's text inputs have no id for the label)."""
    row = page.locator("div").filter(has=page.get_by_text(label, exact=True))
    return row.filter(has=page.locator("input")).last.locator("input")


def open_scene(viewer, page, name: str) -> None:
    pick(page, "Scene", name)
    wait_for(lambda: viewer.read(lambda sc: sc.name) == name, what=f"scene {name}")


def view_pixels(page) -> np.ndarray:
    from PIL import Image

    png = page.screenshot(clip={"x": 0, "y": 0, "width": PANEL_LEFT, "height": VIEWPORT["height"]})
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def drawn_pixels(viewer, page) -> int:
    """Pixels of the 3-D view that change when the scene's nodes are hidden (the grid off:
    the scene is compared, not the grid)."""
    page.get_by_label("Grid", exact=True).uncheck()
    viewer.server.scene.set_global_visibility(False)
    time.sleep(1.0)
    background = view_pixels(page)
    viewer.server.scene.set_global_visibility(True)
    time.sleep(1.0)
    shown = view_pixels(page)
    page.get_by_label("Grid", exact=True).check()
    return int(np.count_nonzero(np.abs(shown - background).sum(axis=2) > PIXEL_CHANGED))


# --------------------------------------------------------------------------------------------
# tests


def test_page_renders_the_scene(viewer, page):
    open_scene(viewer, page, "shoelace")
    changed = drawn_pixels(viewer, page)
    print(f"shoelace: {changed} pixels drawn")
    assert changed > SCENE_PIXELS_CURVES, f"only {changed} pixels differ from the background"


def test_pause_stops_and_play_resumes_time(viewer, page):
    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: viewer.state.paused, what="pause")
    time.sleep(0.2)
    t0 = viewer.time
    time.sleep(0.8)
    assert viewer.time == t0, "simulated time advanced while paused"
    page.get_by_role("button", name="Play").click()
    wait_for(lambda: viewer.time > t0 + 0.3, what="time to advance after Play")


def test_scene_picker_switches_scene(viewer, page):
    open_scene(viewer, page, "hanging-knot")
    assert viewer.read(lambda sc: sc.name) == "hanging-knot"
    open_scene(viewer, page, "direct-edit")
    names = viewer.read(lambda sc: [c["name"] for c in sc.spec["constraints"]])
    assert names == ["left", "right", "edit"]


#: Simulated seconds run after the target edit (the damped motion settles well within it).
EDIT_SETTLE = 1.5


def test_editing_a_sliding_target_moves_the_curve(viewer, page):
    open_scene(viewer, page, "direct-edit")
    # start from the straight curve: where the script has moved it to depends on the time
    page.get_by_role("button", name="Pause").click()
    page.get_by_role("button", name="Reset").click()
    wait_for(lambda: viewer.time == 0.0, what="reset")
    page.get_by_label("Play scene script", exact=True).uncheck()  # take over from the script
    wait_for(lambda: not viewer.state.script_on, what="script off")
    pick(page, "Target of", "edit")
    before = viewer.read(lambda sc: sc.bodies["curve"].control_points)
    first = page.get_by_label("Target", exact=True)
    xyz = first.locator("xpath=ancestor::div[count(.//input)=3][1]").locator("input")
    xyz.nth(2).fill("0.25")
    wait_for(
        lambda: viewer.read(lambda sc: sc.objects["edit"].target[2]) == pytest.approx(0.25),
        what="the target to reach the server",
    )
    # Regression (a CI run under load): with Play and a wall-clock wait, how many steps ran
    # before, during and after the edit depended on the machine, and one run ejected the ring.
    # Paused, the loop runs exactly the single steps asked for (under the viewer's lock).
    dt = viewer.read(lambda sc: sc.world.timestep)
    steps = round(EDIT_SETTLE / dt)

    def ask(sc):
        viewer.state.single_steps += steps

    viewer.read(ask)
    wait_for(lambda: viewer.time >= (steps - 0.5) * dt, what=f"{steps} steps after the edit")
    after, s, residual = viewer.read(
        lambda sc: (sc.bodies["curve"].control_points, sc.objects["edit"].s, sc.world.max_residual)
    )
    assert_less(EDIT_MOVED, np.abs(after - before)[:, 2].max(), "how far the curve followed")
    point = viewer.read(lambda sc: sc.bodies["curve"].evaluate(s))
    assert_close(point[2], 0.25, EDIT_REACHED, "the curve point at the edited target's s")
    assert_less(residual, EDIT_REACHED, "max constraint residual after the edit")


def test_click_on_the_curve_adds_a_sliding_point(viewer, page):
    open_scene(viewer, page, "direct-edit")
    page.get_by_role("button", name="Pause").click()
    page.get_by_role("button", name="Reset").click()  # straight curve again, at t = 0
    wait_for(lambda: viewer.time == 0.0, what="reset")
    pick(page, "Click on curve", "Add sliding point")
    wait_for(lambda: viewer.panel.g["click"].value == "Add sliding point", what="the click mode")
    page.keyboard.press("Escape")
    time.sleep(0.5)
    # direct-edit is seen along +y, the straight curve's centre PANEL_HEIGHTS / 2 view heights
    # left of the canvas centre (the camera frames the area left of the panel): the horizontal
    # line through the view centre is on the curve (its centre holds the 'edit' point's ring)
    centre = VIEWPORT["width"] / 2 - PANEL_HEIGHTS * VIEWPORT["height"] / 2
    page.mouse.click(centre - 100, VIEWPORT["height"] / 2)
    wait_for(
        lambda: "slide1" in viewer.read(lambda sc: sc.objects),
        what=f"a new sliding point (last click: {viewer.last_click})",
    )
    s, target, p = viewer.read(
        lambda sc: (
            sc.objects["slide1"].s,
            sc.objects["slide1"].target,
            sc.bodies["curve"].evaluate(sc.objects["slide1"].s),
        )
    )
    assert CLICK_S_RANGE[0] < s < CLICK_S_RANGE[1], s
    assert_close(target, p, ROUNDOFF, "the new point's target vs P(s) where clicked")
    pick(page, "Click on curve", "Grab (probe)")
    page.get_by_role("button", name="Play").click()


def save_as(viewer, page, text: str) -> None:
    box = text_input(page, "Save as")
    box.fill(text)
    wait_for(lambda: viewer.panel.g["save_path"].value == text, what="the path to reach the server")
    page.get_by_role("button", name="Save TOML").click()


def test_save_writes_a_scene_that_loads_back(viewer, page, root):
    open_scene(viewer, page, "shoelace")
    time.sleep(0.5)
    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: viewer.state.paused, what="pause")
    out = root / "saved.toml"
    save_as(viewer, page, "saved.toml")  # relative to the root
    wait_for(out.exists, what="the saved file")
    back = load_scene(out)
    cp, t = viewer.read(lambda sc: (sc.bodies["lace"].control_points, sc.time))
    assert back.name == "shoelace"
    assert back.time == pytest.approx(t)
    assert np.allclose(back.bodies["lace"].control_points, cp)
    page.get_by_role("button", name="Play").click()


def test_viewer_save_refuses_path_outside_root_in_the_page(viewer, page, root):
    escaped = root.parent / "escaped-from-page.toml"
    save_as(viewer, page, "../escaped-from-page.toml")
    wait_for(
        lambda: any("outside the working directory" in b for _, b, _ in viewer.notices),
        what="the refusal to be shown",
    )
    assert not escaped.exists()
    # an existing file is not overwritten unless 'Overwrite' is ticked
    keep = root / "keep-from-page.toml"
    keep.write_text("# mine\n", encoding="utf-8")
    save_as(viewer, page, "keep-from-page.toml")
    wait_for(lambda: any("already exists" in b for _, b, _ in viewer.notices), what="refusal")
    assert keep.read_text(encoding="utf-8") == "# mine\n"
    page.get_by_label("Overwrite", exact=True).check()
    wait_for(lambda: viewer.panel.g["overwrite"].value, what="the confirmation")
    page.get_by_role("button", name="Save TOML").click()
    wait_for(lambda: keep.read_text(encoding="utf-8") != "# mine\n", what="the overwrite")
    assert load_scene(keep).name == viewer.read(lambda sc: sc.name)
    assert not viewer.panel.g["overwrite"].value, "a confirmation must be good for one save"


ATTACK_PAGE = """<!doctype html><title>waiting</title><script>
const ws = new WebSocket("ws://127.0.0.1:{port}/?token={token}", ["{protocol}"]);
ws.onopen = () => {{ document.title = "open"; }};
ws.onclose = (e) => {{ if (document.title !== "open") document.title = "refused " + e.code; }};
</script>"""


def test_viewer_refuses_foreign_page_in_the_browser(viewer, page):
    # another local service's page (same site, other port: the token cookie is sent) that even
    # knows the token: refused on its Origin, at the handshake
    import http.server

    import viser

    port = viewer.server.get_port()
    token = viewer.url.split("token=", 1)[1]
    body = ATTACK_PAGE.format(port=port, token=token, protocol=f"viser-v{viser.__version__}")

    class Attack(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            data = body.encode()
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)

        def log_message(self, *args):
            pass

    httpd = http.server.HTTPServer(("127.0.0.1", 0), Attack)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    refused = viewer.access.refused
    clients = len(viewer.server.get_clients())
    attacker = page.context.new_page()
    try:
        attacker.goto(f"http://127.0.0.1:{httpd.server_address[1]}/")
        wait_for(lambda: attacker.title() != "waiting", what="the attack page's websocket")
        assert attacker.title().startswith("refused"), attacker.title()
    finally:
        attacker.close()
        httpd.shutdown()
    assert viewer.access.refused > refused
    assert len(viewer.server.get_clients()) == clients


def client_camera(viewer) -> np.ndarray:
    """(position, look_at) the one connected browser reported last."""
    cams = [c.camera for c in viewer.server.get_clients().values()]
    assert len(cams) == 1, f"{len(cams)} clients"
    return np.array([cams[0].position, cams[0].look_at])


def box_blur(img: np.ndarray, k: int) -> np.ndarray:
    """Mean over k x k pixels (edges repeated): absorbs sub-pixel offsets of thin lines."""
    r = k // 2
    pad = np.pad(img.astype(float), ((r, r), (r, r), (0, 0)), mode="edge")
    h, w = img.shape[:2]
    return sum(pad[dy : dy + h, dx : dx + w] for dy in range(k) for dx in range(k)) / (k * k)


def test_viewer_scene_switch_matches_a_reload(viewer, page):
    # spiral-lace -> shoelace left the outline shifted and scaled until the page was reloaded
    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: viewer.state.paused, what="pause")
    open_scene(viewer, page, "spiral-lace")
    time.sleep(0.5)
    open_scene(viewer, page, "shoelace")
    time.sleep(2.0)
    switched = view_pixels(page)
    page.reload()
    page.get_by_role("button", name="Pause").wait_for()
    page.add_style_tag(content=HIDE_NOTICES)
    time.sleep(2.0)
    reloaded = view_pixels(page)
    # the reloaded page's camera is the one a fresh open of the scene sets
    assert_close(client_camera(viewer), viewer.graph.camera[:2], ROUNDOFF, "reloaded camera")
    diff = np.abs(box_blur(switched, SWITCH_BLUR) - box_blur(reloaded, SWITCH_BLUR)).sum(axis=2)
    changed = np.count_nonzero(diff > PIXEL_CHANGED)
    print(f"switch vs reload: {changed} pixels differ")
    assert changed < SWITCH_PIXELS_DIFFER, f"{changed} pixels differ from a reload"
    page.get_by_role("button", name="Play").click()


def test_surface_scene_renders_and_runs(viewer, page):
    # after the curve tests: opening a fresh scene changes what they start from
    open_scene(viewer, page, "patch-one-slide")
    page.get_by_role("button", name="Play").click()
    wait_for(lambda: not viewer.state.paused, what="play")
    assert viewer.read(lambda sc: sc.name) == "patch-one-slide"
    assert "/surface/0" in viewer.graph.nodes
    changed = drawn_pixels(viewer, page)
    print(f"patch-one-slide: {changed} pixels drawn")
    assert changed > SCENE_PIXELS_SURFACE, f"only {changed} pixels differ from the background"
    t0 = viewer.time
    wait_for(lambda: viewer.time > t0 + 0.3, what="simulated time to advance")
    assert viewer.state.error == ""


def test_refuses_non_loopback_unless_asked():
    with pytest.raises(ViewerError, match="not a loopback address"):
        run_viewer(None, host="0.0.0.0", port=free_port(), block=False, verbose=False)


def _viewer_process(*args):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    cmd = [sys.executable, "-m", "slidespline.viewer", *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)


def test_command_line_port_taken_and_explicit_host():
    # a port in use: clear message, exit status 2
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = _viewer_process("--port", str(port))
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert f"port {port}" in err and "already in use" in err
    # --host 0.0.0.0 given explicitly: served, with a warning; the URL is printed
    port = free_port()
    proc = _viewer_process("direct-edit", "--host", "0.0.0.0", "--port", str(port))
    try:
        killer = threading.Timer(40.0, proc.kill)  # never hang the suite on a silent server
        killer.start()
        lines = []
        while not any("slidespline viewer on" in x for x in lines):
            lines.append(proc.stdout.readline())
            if not lines[-1]:
                break
        killer.cancel()
        line = next((x for x in lines if "slidespline viewer on" in x), "")
        assert f":{port}" in line and "direct-edit" in line, lines
    finally:
        proc.terminate()
        out, err = proc.communicate(timeout=30)
    assert "warning" in err


def test_default_binds_loopback_only(viewer):
    assert viewer.server.get_host() == "127.0.0.1"
