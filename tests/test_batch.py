"""Issue 12: batched worlds (``ss.Batch``) stepped on every core.

The reference of a batch is the same worlds stepped one by one, each by its own Scene
(``Scene.advance``: the script applied between steps in Python) or ``World.step``; each
reference copy is built from its own scene-file text with the value written into the text, so
neither the batch's key paths (``scene/keys.py``) nor its native script replay
(``crates/slidespline/src/batch.rs``) is used to build or to step the reference.
"""

from __future__ import annotations

import gc
import threading
import warnings

import numpy as np
import pytest
import slidespline as ss
import tolerance as T
from slidespline.scene import SCENES_DIR, SceneError, scene_from_text

# A rope held at both ends with a ring (sliding point) dragged along a path, a probe that is
# switched on and then pulled along a path, and the right end released: every kind of script
# entry (constraint path, probe path, enable and disable events), with the explicit step.
ROPE = """
[scene]
name = "batch-rope"

[world]
timestep = 1e-3
integrator = "{integrator}"
gravity = [0.0, 0.0, -9.81]

[[bodies]]
name = "rope"
kind = "bspline"
degree = 3
mass = 0.1
stretch = {stretch!r}
bend = 0.01
damping = {damping!r}
generator = {{ type = "line", start = [0.0, 0.0, 0.0], end = [1.0, 0.0, 0.0], n = {n} }}

[[constraints]]
type = "FixedPoint"
name = "left"
body = "rope"
s = 0.0

[[constraints]]
type = "FixedPoint"
name = "right"
body = "rope"
s = 1.0

[[constraints]]
type = "SlidingPoint"
name = "ring"
body = "rope"
s = 0.4
target = [0.4, 0.0, 0.0]

[[probes]]
name = "pull"
body = "rope"
s = 0.8
target = [0.8, 0.0, 0.0]
stiffness = 2.0
active = false

[script]
duration = 1.0

[[script.paths]]
object = "ring"
times = [0.05, 0.15, 0.25]
points = [[0.4, 0.0, 0.0], [0.3, 0.05, -0.1], [0.5, 0.0, -0.2]]

[[script.paths]]
object = "pull"
times = [0.1, 0.3]
points = [[0.8, 0.0, 0.0], [0.9, 0.1, -0.3]]

[[script.events]]
time = 0.12
object = "pull"
action = "enable"

[[script.events]]
time = 0.2
object = "right"
action = "disable"
"""


def rope_text(integrator="explicit", stretch=1.0, damping=2.0, n=12) -> str:
    return ROPE.format(integrator=integrator, stretch=stretch, damping=damping, n=n)


def shoelace_text(stiffness: float) -> str:
    text = (SCENES_DIR / "shoelace.toml").read_text(encoding="utf-8")
    assert "stretch_stiffness = 1e3" in text
    return text.replace("stretch_stiffness = 1e3", f"stretch_stiffness = {stiffness!r}", 1)


def assert_matches_references(batch: ss.Batch, refs: list, body: str) -> None:
    """Every stacked quantity of the batch against the scenes stepped one by one."""
    n = len(refs)
    cp, vel = batch.control_points(body), batch.velocities(body)
    free, res, act = batch.free_parameters(), batch.residuals(), batch.active()
    energy, time = batch.energy(), batch.time
    assert cp.shape == (n, len(refs[0].bodies[body].control_points), 3)
    assert free.shape == (n, len(batch.free_names))
    assert res.shape == act.shape == (n, len(batch.constraint_names))
    for i, ref in enumerate(refs):
        what = f"copy {i}"
        T.assert_close(cp[i], ref.bodies[body].control_points, T.BATCH_SAME, what + " points")
        T.assert_close(vel[i], ref.bodies[body].velocities, T.BATCH_SAME, what + " velocities")
        fp = ref.free_parameters()
        T.assert_close(free[i], [fp[k] for k in batch.free_names], T.BATCH_SAME, what + " s")
        residual = [ref.objects[c].residual for c in batch.constraint_names]
        T.assert_close(res[i], residual, T.BATCH_SAME, what + " residuals")
        assert act[i].tolist() == [ref.objects[c].active for c in batch.constraint_names]
        T.assert_close(energy[i], ref.world.energy(), T.BATCH_SAME, what + " energy", relative=True)
        T.assert_close(time[i], ref.time, T.BATCH_SAME, what + " time")
        assert batch.scenes[i]._fired == ref._fired, what + ": events fired"


# --------------------------------------------------------------------------------------------
# a batch equals the same worlds stepped one by one


def test_explicit_rope_batch_equals_the_scenes_stepped_one_by_one():
    """Four copies with their own stretch and damping, 2 x 150 steps (t = 0.3 s: both paths
    run, the probe is switched on at 0.12 s and the right end off at 0.2 s)."""
    stretch, damping = [1.0, 1.5, 2.0, 0.75], [2.0, 1.0, 3.0, 2.5]
    base = scene_from_text(rope_text())
    params = {"bodies.rope.stretch": stretch, "bodies.rope.damping": damping}
    batch = ss.Batch.from_scene(base, 4, params, threads=2)
    refs = [scene_from_text(rope_text(stretch=k, damping=d)) for k, d in zip(stretch, damping)]
    for _ in range(2):
        batch.step(150)
        for r in refs:
            r.advance(steps=150)
    assert_matches_references(batch, refs, "rope")
    assert batch.free_names == ["ring.s"]
    assert batch.constraint_names == ["left", "right", "ring"]
    # not a comparison of still worlds: the ring slid, the copies differ, the events fired
    s = batch.free_parameters()[:, 0]
    T.assert_less(T.BATCH_MOVED, np.abs(s - 0.4).min(), "ring's slide over 0.3 s")
    cp = batch.control_points("rope")
    T.assert_less(T.BATCH_MOVED, np.abs(cp[0] - cp[1]).max(), "copies 0 and 1 differ")
    assert batch.active()[:, 1].tolist() == [False] * 4  # the right end, released at 0.2 s
    assert all(r.objects["pull"].active for r in refs)
    T.assert_close(batch.time, 0.3, T.BATCH_SAME, "time after 300 steps of 1 ms")
    assert batch.status.tolist() == [0] * 4 and batch.errors == [None] * 4


def test_implicit_shoelace_batch_equals_the_scenes_stepped_one_by_one():
    """Three shoelaces with their own EA (implicit step, six sliding eyelets), stepped across
    the start of the hand's path (t = 0.2 s)."""
    ea = [1e3, 5e2, 2e3]
    batch = ss.Batch.from_scene("shoelace", 3, {"bodies.lace.stretch_stiffness": ea})
    refs = [scene_from_text(shoelace_text(k)) for k in ea]
    for steps in (150, 150):
        batch.step(steps)
        for r in refs:
            r.advance(steps=steps)
    assert_matches_references(batch, refs, "lace")
    assert batch.free_names == [f"eyelet{k}.s" for k in range(1, 7)]
    assert refs[0].world.integrator == "implicit"
    s0 = np.array(
        [scene_from_text(shoelace_text(1e3)).free_parameters()[k] for k in batch.free_names]
    )
    T.assert_less(T.BATCH_MOVED, np.abs(batch.free_parameters()[0] - s0).max(), "eyelets' slide")
    cp = batch.control_points("lace")
    T.assert_less(T.BATCH_MOVED, np.abs(cp[1] - cp[2]).max(), "EA 500 vs 2000 N")


def test_bare_worlds_batch_equals_world_step_for_both_integrators():
    """Worlds without a scene (no script): the batch is ``World.step``."""

    def make(integrator, k):
        w = ss.World(timestep=1e-3, integrator=integrator)
        c = w.add_curve(
            ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 10)), mass=0.1, stretch=k, damping=2.0
        )
        w.add(ss.FixedPoint(c, 0.0))
        w.add(ss.FixedPoint(c, 1.0))
        w.add(ss.SlidingPoint(c, s=0.4))
        return w

    for integrator in ("explicit", "implicit"):
        worlds = [make(integrator, 1.0 + k) for k in range(3)]
        alone = [make(integrator, 1.0 + k) for k in range(3)]
        batch = ss.Batch(worlds)
        batch.step(200)
        for w in alone:
            w.step(200)
        assert batch.status.tolist() == [0, 0, 0]
        cp = batch.control_points(0)
        for i, w in enumerate(alone):
            T.assert_close(cp[i], w.curves[0].control_points, T.BATCH_SAME, f"{integrator} {i}")
            s = [w.constraints[2].s]
            T.assert_close(batch.free_parameters()[i], s, T.BATCH_SAME, f"{integrator} {i} s")
        assert batch.free_names == ["SlidingPoint#2.s"]
        T.assert_less(T.BATCH_MOVED, abs(alone[0].constraints[2].s - 0.4), "the ring slid")


def test_one_thread_and_two_threads_give_identical_bits():
    def run(threads):
        stretch = [0.5 + 0.25 * k for k in range(8)]
        b = ss.Batch.from_scene(
            scene_from_text(rope_text()), 8, {"bodies.rope.stretch": stretch}, threads=threads
        )
        b.step(300)
        return b

    one, two = run(1), run(2)
    assert one.threads == 1 and two.threads == 2
    for f in ("control_points", "velocities"):
        assert np.array_equal(getattr(one, f)("rope"), getattr(two, f)("rope")), f
    for f in ("free_parameters", "free_velocities", "residuals", "energy", "active"):
        assert np.array_equal(getattr(one, f)(), getattr(two, f)()), f
    assert np.array_equal(one.time, two.time)
    two.threads = 1  # a new pool, the same worlds
    one.threads = None  # every core
    assert two.threads == 1 and one.threads >= 1
    one.step(50)
    two.step(50)
    assert np.array_equal(one.control_points("rope"), two.control_points("rope"))


# --------------------------------------------------------------------------------------------
# a diverging copy


def test_a_diverging_copy_is_flagged_and_the_others_finish():
    """Copy 1 has 1e5 x the stretch stiffness: far beyond the explicit step's limit at 1 ms
    (the engine warns when it is built). It is stopped and marked; copies 0 and 2 run their
    300 steps and equal their scenes stepped alone."""
    stretch = [1.0, 1e5, 2.0]
    with pytest.warns(RuntimeWarning, match="cannot be stable"):
        batch = ss.Batch.from_scene(
            scene_from_text(rope_text()), 3, {"bodies.rope.stretch": stretch}
        )
    batch.step(300)
    assert batch.status.tolist() == [ss.Batch.OK, ss.Batch.DIVERGED, ss.Batch.OK]
    assert batch.diverged.tolist() == [False, True, False]
    assert batch.errors[0] is None and batch.errors[2] is None
    assert "diverged" in batch.errors[1] or "non-finite" in batch.errors[1]
    t_bad = batch.time[1]
    T.assert_less(t_bad, 0.3 - 1e-3, "the diverged copy stopped early")
    # rolled back to a finite state
    assert np.isfinite(batch.energy()[1]) and np.all(np.isfinite(batch.control_points("rope")[1]))
    refs = {i: scene_from_text(rope_text(stretch=stretch[i])) for i in (0, 2)}
    for i in (0, 2):
        refs[i].advance(steps=300)
        T.assert_close(
            batch.control_points("rope")[i],
            refs[i].bodies["rope"].control_points,
            T.BATCH_SAME,
            f"copy {i}",
        )
    batch.step(10)  # the others go on, the diverged copy stays where it stopped
    T.assert_close(batch.time, [0.31, t_bad, 0.31], T.BATCH_SAME, "times after 10 more steps")
    assert "diverged=1" in repr(batch)


# --------------------------------------------------------------------------------------------
# arrays of worlds of different sizes


def test_worlds_of_different_sizes_are_refused_where_shapes_differ():
    a, b = scene_from_text(rope_text(n=12)), scene_from_text(rope_text(n=9))
    batch = ss.Batch([a, b])
    batch.step(5)
    with pytest.raises(ValueError, match=r"control points: worlds\[1\] has shape \[9, 3\]"):
        batch.control_points("rope")
    assert batch.free_parameters().shape == (2, 1)  # same constraints: stacks
    T.assert_close(batch.time, 0.005, T.BATCH_SAME, "both stepped")


# --------------------------------------------------------------------------------------------
# bad input names the argument


def small_world() -> ss.World:
    w = ss.World(timestep=1e-3, integrator="explicit")
    c = w.add_curve(ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 5)), mass=0.1, stretch=1.0)
    w.add(ss.FixedPoint(c, 0.0))
    return w


def test_bad_worlds_are_refused_with_their_index():
    with pytest.raises(ValueError, match="worlds: expected at least one"):
        ss.Batch([])
    with pytest.raises(TypeError, match="worlds: expected a list"):
        ss.Batch(small_world())
    with pytest.raises(TypeError, match=r"worlds\[1\]: expected a World or a Scene, got int"):
        ss.Batch([small_world(), 3])
    w = small_world()
    with pytest.raises(ValueError, match=r"worlds\[1\]: the same world as worlds\[0\]"):
        ss.Batch([w, w])
    with pytest.raises(ValueError, match="threads: expected an integer >= 1"):
        ss.Batch([w], threads=0)
    with pytest.raises(TypeError, match="threads"):
        ss.Batch([w], threads=1.5)


def test_a_world_belongs_to_one_batch_at_a_time():
    w, other = small_world(), small_world()
    first = ss.Batch([w])
    with pytest.raises(ValueError, match=r"worlds\[1\]: already in another Batch"):
        ss.Batch([other, w])
    second = ss.Batch([other])  # the refused batch marked nothing
    assert len(second) == 1
    del first
    gc.collect()
    again = ss.Batch([w])  # free once the first batch is gone
    again.step(3)
    T.assert_close(w.time, 0.003, T.BATCH_SAME, "stepped by the new batch")


def test_a_world_stepped_by_another_thread_makes_the_batch_refuse():
    busy, idle = small_world(), small_world()
    batch = ss.Batch([idle, busy])
    runner = threading.Thread(target=busy.step, args=(300_000,))
    caught = None
    runner.start()
    try:
        while runner.is_alive():
            try:
                busy._core.time  # noqa: B018  (fails while the other thread steps it)
            except RuntimeError:
                with pytest.raises(RuntimeError, match=r"worlds\[1\]: in use by another thread"):
                    batch.step(1)
                caught = True
                break
    finally:
        runner.join()
    assert caught, "the other thread finished before the batch could try"
    assert idle.time == 0.0  # refused before anything ran
    batch.step(1)
    T.assert_close(batch.time[0], 1e-3, T.BATCH_SAME, "the batch steps once the world is free")


def test_bad_params_name_the_key_and_the_copy():
    not_a_key = r"params\['{}'\]: '{}': not a key this scene can sweep"
    with pytest.raises(SceneError, match=not_a_key.format(*["bodies.lace.stretch_stifness"] * 2)):
        ss.Batch.from_scene("shoelace", 2, {"bodies.lace.stretch_stifness": [1.0, 2.0]})
    with pytest.raises(SceneError, match="did you mean 'bodies.lace.stretch_stiffness'"):
        ss.Batch.from_scene("shoelace", 2, {"bodies.lace.stretch_stifness": [1.0, 2.0]})
    with pytest.raises(SceneError, match=not_a_key.format(*["bodies.shoe.damping"] * 2)):
        ss.Batch.from_scene("shoelace", 2, {"bodies.shoe.damping": [1.0, 2.0]})
    with pytest.raises(ValueError, match=r"params\['world.timestep'\]: expected 2 values"):
        ss.Batch.from_scene("shoelace", 2, {"world.timestep": [1e-3]})
    with pytest.raises(TypeError, match=r"params\['world.timestep'\]: expected a sequence"):
        ss.Batch.from_scene("shoelace", 2, {"world.timestep": 1e-3})
    with pytest.raises(SceneError, match=r"params\['bodies.lace.damping'\] = -1.0 \(copy 1\): "):
        ss.Batch.from_scene("shoelace", 2, {"bodies.lace.damping": [1.0, -1.0]})
    with pytest.raises(TypeError, match="params: expected a mapping"):
        ss.Batch.from_scene("shoelace", 2, [("world.timestep", [1e-3, 2e-3])])
    with pytest.raises(ValueError, match="n: expected at least one copy"):
        ss.Batch.from_scene("shoelace", 0)
    with pytest.raises(SceneError, match="unknown scene"):
        ss.Batch.from_scene("no-such-scene", 2)
    with pytest.raises(TypeError, match="scene: expected a scene name"):
        ss.Batch.from_scene(3, 2)


def test_from_scene_copies_a_scene_in_its_current_state_with_component_keys():
    """A Scene object is copied as save_scene writes it: the batch continues it. A vector is
    set by component (``world.gravity[2]``), as ``slidespline sweep`` sets it."""
    scene = scene_from_text(rope_text())
    scene.advance(steps=120)  # past the first event (0.12 s) and into the ring's path
    batch = ss.Batch.from_scene(scene, 2, {"probes.pull.stiffness": np.array([2.0, 4.0])})
    assert batch.params["probes.pull.stiffness"].tolist() == [2.0, 4.0]
    T.assert_close(batch.time, 0.12, T.BATCH_SAME, "the copies start where the scene is")
    batch.step(100)
    scene.advance(steps=100)
    T.assert_close(
        batch.control_points("rope")[0],
        scene.bodies["rope"].control_points,
        T.BATCH_SAME,
        "copy 0 (same stiffness) vs the scene continued",
    )
    cp = batch.control_points("rope")
    T.assert_less(T.BATCH_MOVED, np.abs(cp[0] - cp[1]).max(), "the stiffer probe pulls more")
    g = ss.Batch.from_scene(scene_from_text(rope_text()), 2, {"world.gravity[2]": [-9.81, -1.0]})
    assert [w.gravity[2] for w in g.worlds] == [-9.81, -1.0]


def test_bad_curve_names_the_argument():
    batch = ss.Batch([scene_from_text(rope_text()), small_world()])
    with pytest.raises(ValueError, match=r"curve: worlds\[0\] has no body 'lace'"):
        batch.control_points("lace")
    with pytest.raises(ValueError, match=r"curve: worlds\[1\] is a World without body names"):
        batch.control_points("rope")
    with pytest.raises(ValueError, match=r"curve: worlds\[0\] has 1 curves, no index 3"):
        batch.control_points(3)
    with pytest.raises(TypeError, match="curve: expected a body name"):
        batch.control_points(1.0)
    with pytest.raises(ValueError, match=r"n: must be >= 0"):
        batch.step(-1)


def test_a_batch_leaves_no_warning_behind_on_a_quiet_scene():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        batch = ss.Batch.from_scene("shoelace", 2, threads=1)
        batch.step(2)
    assert batch.conflict.tolist() == [False, False]
    assert batch.max_residual.shape == (2,)
