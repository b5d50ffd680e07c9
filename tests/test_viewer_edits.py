"""The viewer's edits and readouts through its Python-level API (no browser).

The free-variable readout missed ``Suture``, ``Link`` and surface sliding points (issue 8, "one
constraint registry"): here it is checked against counts made by hand from the scene files
(one s per curve sliding point, running knot and suture; two per double sliding point and per
surface sliding point (u, v); one per sliding link side on a curve, two on a surface).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from slidespline.scene import load_scene
from slidespline.viewer import run_viewer
from tolerance import ROUNDOFF, assert_close
from viewer_support import wait_for

#: free variables of the shipped scenes, counted by hand from their [[constraints]]
HAND_COUNT = {
    "direct-edit": 1,  # one SlidingPoint on a curve
    "double-sliding": 2,  # DoubleSliding: s1, s2
    "hanging-knot": 2,  # RunningKnot + SlidingPoint
    "patch-one-slide": 2,  # one SlidingPoint on a surface: (u, v)
    "patch-sliding": 6,  # three on a surface
    "suture": 2,  # two SlidingPoints; the TangentSliding share their s
    "suture-tissue": 3,  # three Sutures, one s each
    "two-patches": 0,  # five Links, none sliding
    "tissue-on-stake": 2,  # a surface SlidingPoint
}

SLIDING_LINKS = """
[scene]
name = "sliding-links"
[world]
gravity = [0.0, 0.0, 0.0]
[[bodies]]
name = "one"
kind = "bspline"
mass = 0.1
generator = { type = "line", start = [0.0, 0.0, 0.0], end = [1.0, 0.0, 0.0], n = 8 }
[[bodies]]
name = "two"
kind = "bspline"
mass = 0.1
generator = { type = "line", start = [0.0, 0.0, 0.0], end = [1.0, 0.0, 0.0], n = 8 }
[[bodies]]
name = "sheet"
kind = "bspline_surface"
mass = 0.2
generator = { type = "plane", center = [0.9, 0.0, 0.0], size = [0.5, 0.5], n = [4, 4] }
[[constraints]]
type = "Link"
name = "tie"
a = "one"
b = "two"
at_a = 0.5
at_b = 0.5
slide_a = true
slide_b = true
[[constraints]]
type = "Link"
name = "stitch"
a = "one"
b = "sheet"
at_a = 0.9
at_b = [0.5, 0.5]
slide_b = true
"""


@pytest.fixture(scope="module")
def viewer():
    v = run_viewer("direct-edit", port=0, block=False, verbose=False, fps=20)
    yield v
    v.stop()


def free_readout(v) -> int:
    v.panel.update_readouts(force=True)
    line = next(x for x in v.panel.g["numbers"].content.splitlines() if "free variables" in x)
    return int(line.split("|")[2])


@pytest.mark.parametrize("scene", sorted(HAND_COUNT))
def test_viewer_free_variables_count_every_kind(viewer, scene):
    viewer.state.paused = True  # the count of the scene as loaded
    viewer.open(scene)
    assert free_readout(viewer) == HAND_COUNT[scene]
    viewer.play()


def test_viewer_free_variables_count_sliding_links(viewer):
    # paused: a sliding parameter that leaves [0, 1] deactivates its link ("release"), and the
    # count is of the scene as loaded (the links join coincident points: nothing pulls)
    viewer.state.paused = True
    viewer.open_text(SLIDING_LINKS, "sliding-links.toml")
    assert free_readout(viewer) == 2 + 2  # tie: s_a and s_b; stitch: (u, v) on the sheet
    viewer.set_active("tie", False)
    assert free_readout(viewer) == 2
    viewer.set_active("tie", True)
    viewer.play()


def test_viewer_click_point_then_delete(viewer, tmp_path):
    viewer.open("direct-edit")
    viewer.state.paused = True  # the saved state must be the one read back below
    base = free_readout(viewer)
    viewer.show_gizmos(True)  # "Target gizmos" ticked: the new point gets one
    h = viewer.add_sliding_point("curve", 0.25)
    assert viewer.read(lambda sc: "slide1" in sc.objects and h in sc.world.constraints)
    assert "slide1" in viewer.graph.gizmos
    assert "slide1" in viewer.panel.g["edit_which"].options
    assert free_readout(viewer) == base + 1
    wait_for(lambda: "/marker/slide1" in viewer.graph.nodes, "the new point's marker")
    # the added point is part of the scene: saved, it loads back as a SlidingPoint on the curve
    saved = load_scene(viewer.save(tmp_path / "with-slide.toml"))
    entry = next(c for c in saved.spec["constraints"] if c["name"] == "slide1")
    assert entry["type"] == "SlidingPoint" and entry["body"] == "curve"
    s_now = viewer.read(lambda sc: sc.objects["slide1"].s)
    assert_close(saved.objects["slide1"].s, s_now, ROUNDOFF, "saved s of the added point")
    viewer.delete("slide1")
    assert viewer.read(lambda sc: "slide1" not in sc.objects and h not in sc.world.constraints)
    assert "slide1" not in viewer.graph.gizmos and "/marker/slide1" not in viewer.graph.nodes
    viewer.show_gizmos(False)
    assert all(n == "__grab__" for n in viewer.graph.gizmos), "gizmos left while unticked"
    assert free_readout(viewer) == base
    # deleting a scripted object drops its script path too; the loop keeps running
    viewer.play()
    viewer.delete("edit")
    paths = viewer.read(lambda sc: [p["object"] for p in sc.spec["script"]["paths"]])
    assert "edit" not in paths
    t0 = viewer.time
    wait_for(lambda: viewer.time > t0, "time to advance after the deletions")
    assert viewer.state.error == ""


def test_viewer_time_scale_sets_the_steps_per_frame(viewer):
    """Time scale k: a frame of wall time w owes floor(k w / dt) steps (capped by the frame's
    budget); 'as fast as possible' takes the whole budget, ¾ of the frame / the step time."""
    from slidespline.viewer.gui import SPEEDS
    from slidespline.viewer.loop import STEP_BUDGET

    viewer.open("direct-edit")
    st = viewer.state
    with st.lock:  # the loop thread must not step or change these meanwhile
        paused, scale, step_us = st.paused, st.time_scale, st.step_us
        try:
            st.paused = False
            st.step_us = 1.0  # a 1 µs step: the budget is far above what 10× real time needs
            dt, wall = 1e-3, 0.05
            for label, k in SPEEDS.items():
                st.time_scale = k
                n = viewer.loop.steps_this_frame(wall, dt, 0.0)
                budget = int(STEP_BUDGET * viewer.frame / 1e-6)
                want = budget if k is None else int(k * wall / dt)
                assert n == min(want, viewer.max_substeps, budget), (label, n, want)
                assert not st.behind
        finally:
            st.paused, st.time_scale, st.step_us = paused, scale, step_us
    viewer.play()


def test_viewer_rate_is_never_negative_after_a_reset(viewer):
    viewer.open("direct-edit")
    viewer.play()
    t0 = viewer.time
    wait_for(lambda: viewer.time > t0 + 0.05, "time to advance")
    for _ in range(3):
        viewer.reset()
        end = time.monotonic() + 0.6
        while time.monotonic() < end:
            assert viewer.state.rate >= 0.0, viewer.state.rate
            time.sleep(0.02)


def test_viewer_plot_axes_carry_si_units(viewer):
    """Each plotted quantity in the SI unit that puts its largest value in [1, 1000), named in
    its axis label (in plain J and m, uPlot labelled a 1e-6 m residual 0 on every tick)."""
    from slidespline.viewer.gui import si_scaled

    values, unit = si_scaled(np.array([2.0e-6, -7.5e-6, 1.0e-7]), "m")
    assert unit == "µm"
    assert_close(values, [2.0, -7.5, 0.1], ROUNDOFF, "residuals in µm")
    assert si_scaled(np.array([1234.0]), "J")[1] == "kJ"
    assert si_scaled(np.zeros(3), "J")[1] == "J"
    viewer.open("direct-edit")
    viewer.play()
    t0 = viewer.time
    wait_for(lambda: viewer.time > t0 + 0.1 and len(viewer.state.history) > 3, "a history")
    viewer.panel.update_readouts(force=True)
    plot = viewer.panel.g["plot"]
    t, e, r = (np.asarray(x) for x in plot.data)
    labels = [a["label"] for a in plot.axes]
    _, eu = si_scaled(np.asarray(viewer.state.history)[:, 1], "J")
    assert labels[1] == f"energy ({eu})" and labels[2].startswith("residual ("), labels
    for name, x in (("energy", e), ("residual", r)):
        top = float(np.abs(x).max())
        assert top == 0.0 or 1.0 <= top < 1000.0, (name, top)


def test_viewer_record_button_writes_a_record_and_a_gif(viewer, tmp_path):
    """Record, five paused single-step batches, Stop: an .npz record (slidespline.record's
    format) with the starting frame and one row per frame whose time moved, its last row the
    scene's state, and a GIF of as many pictures (sub-sampled to 20 per second of wall
    time)."""
    from slidespline.viewer.security import PathPolicy

    paths, viewer.paths = viewer.paths, PathPolicy(tmp_path)
    try:
        record_and_check(viewer, tmp_path)
    finally:
        viewer.paths = paths
        viewer.play()


def record_and_check(viewer, tmp_path) -> None:
    from PIL import Image
    from slidespline.record import load_record

    viewer.open("direct-edit")
    viewer.state.paused = True
    viewer.start_recording()
    assert "Stop recording" == viewer.panel.g["record"].label
    dt = viewer.read(lambda sc: sc.world.timestep)
    for k in range(1, 6):
        with viewer.state.lock:
            viewer.state.single_steps += 10
        wait_for(lambda k=k: len(viewer.recording) >= k + 1, f"recorded frame {k}")
    npz, gif, thread = viewer.stop_recording()
    assert viewer.recording is None and viewer.panel.g["record"].label == "Record"
    rec = load_record(npz)
    assert_close(rec["time"], dt * 10 * np.arange(0, 6), ROUNDOFF, "recorded times")
    cp = viewer.read(lambda sc: sc.bodies["curve"].control_points)
    assert_close(rec["control_points_0"][-1], cp, ROUNDOFF, "last recorded control points")
    thread.join(timeout=120)
    assert gif.exists() and npz.parent == tmp_path == gif.parent
    with Image.open(gif) as im:
        pictures = im.n_frames
    step = max(1, round(1.0 / (20.0 * viewer.frame)))
    assert pictures == len(range(0, 6, step)), pictures
