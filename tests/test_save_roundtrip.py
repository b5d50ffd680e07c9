"""Saving a world must not lose data: ``load(save(w))`` reproduces the world's state.

Regression tests for "Saving a world silently loses data" (issue 8, defect 2): ``save_scene`` of
a bare World dropped every surface without a constraint on it and raised AttributeError on a
Link. Here every shipped scene and hand-built worlds (links sliding on either side, sutures,
suture normals, probes on curves and surfaces, bare surfaces) are stepped, saved, reloaded and
compared: first the state (exactly: a TOML float is written with ``repr``), then the next 200
steps of both worlds.

The free parameters' whole state is saved too (values, rates ``ṡ``, held and exited flags), so
the continuation matches to round-off on every scene.
"""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss
from tolerance import ROUNDOFF, assert_close, assert_less

STEPS_AFTER = 200


# --------------------------------------------------------------------------------------------
# helpers (public API only)


def _settings(world: ss.World) -> dict:
    return {
        "timestep": world.timestep,
        "gravity": tuple(world.gravity),
        "solver": world.solver,
        "linear_solver": world.linear_solver,
        "epsilon": world.epsilon,
        "tau": world.tau,
        "tau_follows_timestep": world.tau_follows_timestep,
        "time": world.time,
    }


def _target(h) -> list | None:
    t = getattr(h, "target", None) if not isinstance(h, ss.Suture) else None
    return None if t is None else list(np.asarray(t, dtype=float))


def _state(world: ss.World) -> dict:
    """Everything the public API reads about the world's state, except free velocities."""
    st: dict = {"settings": _settings(world)}
    for i, b in enumerate(world.bodies):
        st[f"body{i}.kind"] = b.kind
        st[f"body{i}.q"] = b.control_points
        st[f"body{i}.v"] = b.velocities
        st[f"body{i}.rest"] = b.initial_control_points
        st[f"body{i}.params"] = (b.mass, b.stretch, b.bend, b.damping)
    for i, c in enumerate(world.constraints):
        st[f"constraint{i}.kind"] = c.kind
        st[f"constraint{i}.active"] = c.active
        st[f"constraint{i}.target"] = _target(c)
        st[f"constraint{i}.free"] = getattr(c, "free_parameters", [])
    for i, p in enumerate(world.probes):
        st[f"probe{i}"] = (p.s, p.uv, list(p.target), p.stiffness, p.active)
    return st


def _free_velocities(world: ss.World) -> np.ndarray:
    return np.array([v for c in world.constraints for v in getattr(c, "free_velocities", [])])


def _assert_same_state(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape and np.array_equal(x, y), f"{k}: differs after reload"
        else:
            assert x == y, f"{k}: {x!r} != {y!r} after reload"


def _trajectory(world: ss.World, steps: int) -> np.ndarray:
    rows = []
    for _ in range(steps):
        world.step(1)
        q = [b.control_points.ravel() for b in world.bodies]
        s = [np.asarray(getattr(c, "free_parameters", []), dtype=float) for c in world.constraints]
        rows.append(np.concatenate(q + s))
    return np.array(rows)


def _round_trip(world: ss.World, tmp_path, name="w") -> ss.World:
    path = ss.save_scene(world, tmp_path / f"{name}.toml")
    return ss.load_scene(path).world


def _check_continuation(w1: ss.World, w2: ss.World) -> None:
    """The free velocities were restored exactly, and the next STEPS_AFTER steps agree to
    round-off."""
    assert_close(_free_velocities(w2), _free_velocities(w1), 0.0, "free velocities after reload")
    drift = _trajectory(w2, STEPS_AFTER) - _trajectory(w1, STEPS_AFTER)
    assert_close(drift, 0.0, ROUNDOFF, f"trajectories over {STEPS_AFTER} steps after reload")


# --------------------------------------------------------------------------------------------
# the two regressions


def _sheet(n=5, z=0.0) -> np.ndarray:
    g = np.linspace(0.0, 1.0, n)
    return np.array([[[x, y, z] for y in g] for x in g])


def test_save_keeps_surfaces_without_constraints(tmp_path):
    w = ss.World(integrator="explicit")
    w.add_surface(ss.bspline_surface(_sheet()), mass=0.2, bend=1e-3)
    w.add_surface(ss.catmull_rom_surface(_sheet(z=0.5)), mass=0.1, stretch=0.5)
    w.step(20)
    w2 = _round_trip(w, tmp_path)
    assert len(w2.surfaces) == 2 and len(w2.curves) == 0
    _assert_same_state(_state(w), _state(w2))


def test_save_with_link_does_not_raise(tmp_path):
    w = ss.World(integrator="explicit")
    a = w.add_curve(ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 6)), mass=0.1, bend=1e-3)
    b = w.add_curve(ss.bspline(np.linspace([1, 0, 0], [2, 0, 0], 6)), mass=0.1, bend=1e-3)
    w.add(ss.FixedPoint(a, 0.0))
    w.add(ss.Link(a, b, 1.0, 0.0))
    w.step(50)
    w2 = _round_trip(w, tmp_path)
    assert [c.kind for c in w2.constraints] == ["FixedPoint", "Link"]
    _assert_same_state(_state(w), _state(w2))
    _check_continuation(w, w2)


# --------------------------------------------------------------------------------------------
# every shipped scene


@pytest.mark.parametrize("name", ss.list_scenes())
def test_shipped_scene_round_trip(tmp_path, name):
    sc = ss.load_scene(name)
    sc.advance(steps=300)
    sc2 = ss.load_scene(ss.save_scene(sc, tmp_path / f"{name}.toml"))
    _assert_same_state(_state(sc.world), _state(sc2.world))
    assert sc2.time == sc.time and sc2.free_parameters() == sc.free_parameters()
    # a bare World saved from the same state gives the same world
    w3 = _round_trip(sc.world, tmp_path, "bare")
    _assert_same_state(_state(sc.world), _state(w3))
    _check_continuation(sc.world, sc2.world)


def test_released_constraint_stays_released(tmp_path):
    """shoelace: the lace leaves its eyelets (free parameter past 1, on_exit = release)."""
    sc = ss.load_scene("shoelace")
    while all(c.active for c in sc.constraints.values()) and sc.time < sc.duration:
        sc.advance(steps=200)
    released = [n for n, c in sc.constraints.items() if not c.active]
    assert released, "the shoelace scene should release an eyelet before its end"
    sc2 = ss.load_scene(ss.save_scene(sc, tmp_path / "released.toml"))
    assert [n for n, c in sc2.constraints.items() if not c.active] == released
    _assert_same_state(_state(sc.world), _state(sc2.world))
    _check_continuation(sc.world, sc2.world)


# --------------------------------------------------------------------------------------------
# hand-built worlds


def _thread(world, start, end, n=8, **kw):
    return world.add_curve(ss.bspline(np.linspace(start, end, n)), mass=0.05, bend=1e-3, **kw)


@pytest.mark.parametrize(("slide_a", "slide_b"), [(False, False), (True, False), (True, True)])
def test_links_curve_to_surface(tmp_path, slide_a, slide_b):
    w = ss.World(integrator="explicit", timestep=5e-4, tau=2e-3)
    w.linear_solver = "kkt"
    sheet = w.add_surface(ss.bspline_surface(_sheet()), mass=0.2, bend=1e-3, damping=0.5)
    w.add(ss.FixedPoint(sheet, uv=(0.0, 0.0)))
    w.add(ss.FixedPoint(sheet, uv=(1.0, 1.0), target=[1.0, 1.0, 0.1]))
    rope = _thread(w, [0.5, 0.5, 0.0], [0.5, 0.5, -0.6], springs=ss.Springs(stretch=10.0))
    w.add(ss.Link(rope, sheet, 0.0, (0.5, 0.5), slide_a=slide_a, slide_b=slide_b))
    w.add(ss.Probe(sheet, uv=(0.2, 0.8), target=[0.2, 0.8, 0.3], stiffness=5.0))
    w.add(ss.Probe(rope, s=1.0, target=[0.6, 0.5, -0.7], stiffness=2.0))
    w.step(150)
    w2 = _round_trip(w, tmp_path)
    assert w2.linear_solver == "kkt" and not w2.tau_follows_timestep
    assert [c.slide for c in w2.constraints if isinstance(c, ss.Link)] == [(slide_a, slide_b)]
    _assert_same_state(_state(w), _state(w2))
    _check_continuation(w, w2)


def test_suture_normal_and_shared_parameters(tmp_path):
    w = ss.World(integrator="explicit")
    tissue = w.add_surface(
        ss.bspline_surface(_sheet()), mass=0.2, bend=1e-3, cloth=ss.Cloth(stretch=5.0, shear=1.0)
    )
    for uv in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
        w.add(ss.FixedPoint(tissue, uv=uv))
    thread = _thread(w, [0.5, 0.5, 0.3], [0.5, 0.5, -0.3])
    suture = w.add(ss.Suture(thread, tissue, (0.5, 0.5)))
    w.add(ss.SutureNormal(suture))
    hand = w.add(ss.SlidingPoint(thread, target=[0.5, 0.5, 0.35], s=0.0))
    w.add(ss.TangentSliding(hand, tangent=[0.0, 0.0, 1.0], direction_only=True))
    lace = _thread(w, [0.0, -0.5, 0.0], [1.0, -0.5, 0.0])
    w.add(ss.FixedControlPoint(lace, 0, axes="xz"))
    knot = w.add(ss.RunningKnot(lace, 0.7, 0.2, on_exit="clamp"))
    w.add(ss.CurvatureSliding(knot, curvature=[0.0, 0.0, 0.0]))
    w.add(ss.DoubleSliding(lace, 0.4, 0.9))
    last = w.add(ss.FixedPoint(lace, 1.0, axes="z"))
    last.active = False
    w.step(120)
    w2 = _round_trip(w, tmp_path)
    assert [c.kind for c in w2.constraints] == [c.kind for c in w.constraints]
    _assert_same_state(_state(w), _state(w2))
    _check_continuation(w, w2)


def test_saved_file_is_stable(tmp_path):
    """Saving the reloaded world writes the same text: nothing is lost or reordered."""
    w = ss.World(integrator="explicit")
    sheet = w.add_surface(ss.uniform_bspline_surface(_sheet()), mass=0.2)
    rope = _thread(w, [0, 0, 0], [0, 0, -1])
    w.add(ss.Link(rope, sheet, 0.0, (0.5, 0.5), slide_b=True))
    w.step(30)
    p1 = ss.save_scene(w, tmp_path / "a.toml")
    p2 = ss.save_scene(ss.load_scene(p1).world, tmp_path / "b.toml")
    assert p1.read_text() == p2.read_text()


def test_reloaded_free_velocities(tmp_path):
    """Regression: a reload restarted every sliding parameter at rest (the extension could not
    set ``ṡ``), so the reloaded hanging knot drifted by 9.5e-5 m over 200 steps."""
    sc = ss.load_scene("hanging-knot")
    sc.advance(steps=300)
    w2 = _round_trip(sc.world, tmp_path)
    before = _free_velocities(sc.world)
    assert_less(0.0, float(np.max(np.abs(before))), "largest free velocity at the save")
    assert_close(_free_velocities(w2), before, 0.0, "free velocities after reload")


def test_a_bad_saved_free_state_names_its_key(tmp_path):
    """A hand-edited ``state`` the engine refuses (held away from an end) is reported at
    ``constraints[i].state`` and no world is made."""
    world = ss.World(integrator="explicit", timestep=1e-3, gravity=(0.0, 0.0, -9.81))
    rope = world.add_curve(ss.bspline(np.linspace([0, 0, 0], [1, 0, 0], 8)), mass=0.1)
    ring = world.add(ss.SlidingPoint(rope, s=0.4, on_exit="clamp"))
    ring.s = 0.4
    text = ss.save_scene(world, tmp_path / "w.toml").read_text()
    assert "state" not in text.split("[[constraints]]")[1], "a ring at rest saves no state"
    bad = text.replace(
        'on_exit = "clamp"',
        'on_exit = "clamp"\nstate = {s = [0.4], s_velocity = [0.0], pinned = [true]}',
    )
    (tmp_path / "bad.toml").write_text(bad)
    with pytest.raises(ss.SceneError, match=r"constraints\[0\]\.state.*pinned"):
        ss.load_scene(tmp_path / "bad.toml")
