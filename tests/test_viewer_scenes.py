"""Issue 8, defect 3: switching scenes in the viewer froze it or left the previous scene's
geometry behind.  Through the Python-level API (no browser): after every switch the loop
runs without an exception, time advances, and the scene graph (node names, line widths, point
and marker sizes, gizmo scales, bounds, camera) is that of a fresh viewer opened on the same
scene.  And an exception in the frame loop pauses and is shown, never a frozen "running".
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from slidespline.scene import list_scenes
from slidespline.viewer import run_viewer
from tolerance import ROUNDOFF, assert_close
from viewer_support import wait_for

SIZE_PROPS = ("thickness", "point_size", "radius", "cell_size", "width", "height")


def _open_viewer(scene: str):
    return run_viewer(scene, port=0, block=False, verbose=False, fps=20)


@pytest.fixture(scope="module")
def viewer():
    v = _open_viewer("shoelace")
    yield v
    v.stop()


def layout(v) -> dict:
    """What a switch must reproduce: every node and gizmo with its size-derived properties,
    the bounds and the camera (read under the lock: the loop draws concurrently)."""

    def read(_sc):
        g = v.graph
        nodes = {}
        for name, h in g.nodes.items():
            nodes[name] = (
                type(h).__name__,
                {a: getattr(h, a) for a in SIZE_PROPS if hasattr(h, a)},
            )
        gizmos = {name: float(h.scale) for name, h in g.gizmos.items()}
        init = v.server.initial_camera
        camera = (tuple(init.position), tuple(init.look_at), tuple(init.up))
        return nodes, gizmos, (g.center.copy(), g.size), camera

    nodes, gizmos, bounds, camera = v.read(read)
    return {"nodes": nodes, "gizmos": gizmos, "bounds": bounds, "camera": camera}


def assert_same_layout(got: dict, fresh: dict, what: str) -> None:
    assert sorted(got["nodes"]) == sorted(fresh["nodes"]), f"{what}: node names differ"
    for name, (kind, props) in fresh["nodes"].items():
        kind_got, props_got = got["nodes"][name]
        assert kind_got == kind, f"{what}: {name} is a {kind_got}, fresh: {kind}"
        assert sorted(props_got) == sorted(props), f"{what}: {name} properties"
        for a, x in props.items():
            assert_close(props_got[a], x, ROUNDOFF, f"{what}: {name}.{a}", relative=True)
    assert got["gizmos"].keys() == fresh["gizmos"].keys(), f"{what}: gizmos differ"
    for name, x in fresh["gizmos"].items():
        assert_close(got["gizmos"][name], x, ROUNDOFF, f"{what}: gizmo {name}", relative=True)
    assert_close(got["bounds"][0], fresh["bounds"][0], ROUNDOFF, f"{what}: centre")
    assert_close(got["bounds"][1], fresh["bounds"][1], ROUNDOFF, f"{what}: size")
    for k, label in enumerate(("position", "look_at", "up")):
        assert_close(got["camera"][k], fresh["camera"][k], ROUNDOFF, f"{what}: camera {label}")


def fresh_layout(scene: str) -> dict:
    v = _open_viewer(scene)
    try:
        return layout(v)
    finally:
        v.stop()


def switch_and_check(v, scene: str, fresh: dict) -> None:
    failures = v.loop.failures
    v.play()
    # the layout right after the switch, before the loop steps the scene: the fresh one is
    # before any step, and a step adds an obstacle's contact nodes (a race: capstan failed)
    with v.state.lock:
        v.open(scene)
        assert v.read(lambda sc: sc.name) == scene
        got = layout(v)
    assert_same_layout(got, fresh, f"switched to {scene}")
    frames = v.loop.frames
    t0 = v.time
    wait_for(lambda: v.time > t0 and v.loop.frames > frames + 2, f"{scene}: time to advance")
    assert v.loop.failures == failures, f"{scene}: the loop raised ({v.state.error})"
    assert v.state.error == "" and not v.state.paused, v.state.error


@pytest.mark.parametrize(
    ("first", "then"), [("suture", "suture-tissue"), ("spiral-lace", "shoelace")]
)
def test_viewer_scene_switch_that_froze(viewer, first, then):
    fresh = fresh_layout(then)
    viewer.open(first)
    t0 = viewer.time
    wait_for(lambda: viewer.time > t0, f"{first} to run")
    switch_and_check(viewer, then, fresh)


def test_viewer_scene_switch_through_every_shipped_scene(viewer):
    names = list_scenes()
    assert len(names) >= 12
    fresh = {name: fresh_layout(name) for name in names}
    order = names + names[::-1]  # every scene after a different one, both ways
    for a, b in zip(order, order[1:]):
        if a != b:
            switch_and_check(viewer, b, fresh[b])


def test_viewer_grab_does_not_survive_a_switch(viewer):
    viewer.open("direct-edit")
    viewer.grab_curve("curve", 0.3)
    assert "__grab__" in viewer.graph.gizmos
    viewer.open("shoelace")
    assert viewer.state.grab is None and "__grab__" not in viewer.graph.gizmos
    t0 = viewer.time
    wait_for(lambda: viewer.time > t0, "shoelace to run after a switch with a grab")
    assert viewer.state.error == ""


def test_viewer_loop_exception_pauses_and_is_shown(viewer):
    viewer.open("direct-edit")
    viewer.play()
    graph = viewer.graph
    real_draw = graph.draw
    calls = {"n": 0}

    def broken(frame, **kw):  # a drawing bug, injected: raises on every frame
        calls["n"] += 1
        raise RuntimeError("injected drawing failure")

    graph.draw = broken
    try:
        wait_for(lambda: viewer.state.paused, "the loop to pause on the exception")
        assert "injected drawing failure" in viewer.state.error
        wait_for(
            lambda: "injected drawing failure" in viewer.panel.g["status"].content,
            "the status line to show the error",
        )
        status = viewer.panel.g["status"].content
        assert "paused" in status and "running" not in status, status
        assert any("injected drawing failure" in body for _, body, _ in viewer.notices)
        t_paused = viewer.time
        time.sleep(0.3)
        assert viewer.time == t_paused, "time advanced after the loop paused on an error"
    finally:
        graph.draw = real_draw
    viewer.play()
    t0 = viewer.time
    wait_for(lambda: viewer.time > t0, "time to advance after Play")
    assert viewer.state.error == ""
    wait_for(lambda: "running" in viewer.panel.g["status"].content, "status back to running")
    assert np.isfinite(viewer.time)
