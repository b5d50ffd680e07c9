"""The constraint registry: one entry per handle class, read by scenes, save, render and info."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import slidespline as ss
from slidespline.cli import main
from slidespline.registry import KINDS, free_names, kind_of


def _exported_constraint_classes() -> set[type]:
    out = set()
    for name in ss.__all__:
        obj = getattr(ss, name)
        if inspect.isclass(obj) and issubclass(obj, ss.Constraint) and not inspect.isabstract(obj):
            out.add(obj)
    return out


def test_every_handle_class_has_exactly_one_entry():
    classes = _exported_constraint_classes()
    handles = [k.handle for k in KINDS.values()]
    assert len(handles) == len(set(handles)), "two entries share a handle class"
    assert set(handles) == classes
    for name, k in KINDS.items():
        assert k.name == name == k.handle.__name__
        keys = [f.key for f in k.fields]
        assert len(keys) == len(set(keys)), f"{name}: a field is declared twice"


def _sheet(n=5, z=0.0) -> np.ndarray:
    g = np.linspace(0.0, 1.0, n)
    return np.array([[[x, y, z] for y in g] for x in g])


def _rope(world, start, end, n=8):
    return world.add_curve(ss.bspline(np.linspace(start, end, n)), mass=0.05, bend=1e-3)


def _world_with_every_kind() -> ss.World:
    """One constraint of each kind (surface variants too), each owner added before its users."""
    w = ss.World(integrator="explicit")
    sheet = w.add_surface(ss.bspline_surface(_sheet()), mass=0.2, bend=1e-3, damping=0.5)
    w.add(ss.FixedPoint(sheet, uv=(0.0, 0.0)))
    w.add(ss.SlidingPoint(sheet, target=[1.0, 1.0, 0.0], uv=(0.9, 0.9), on_exit="clamp"))
    rope = _rope(w, [0.0, -0.5, 0.0], [1.0, -0.5, 0.0])
    w.add(ss.FixedPoint(rope, 0.0, axes="xz"))
    w.add(ss.FixedControlPoint(rope, 7, target=[1.0, -0.5, 0.05]))
    hand = w.add(ss.SlidingPoint(rope, target=[0.5, -0.5, 0.0]))
    w.add(ss.TangentSliding(hand, tangent=[1.0, 0.0, 0.0]))
    knot = w.add(ss.RunningKnot(rope, 0.7, 0.2))
    w.add(ss.CurvatureSliding(knot, curvature=[0.0, 0.0, 0.0]))
    w.add(ss.DoubleSliding(rope, 0.35, 0.9))
    thread = _rope(w, [0.5, 0.5, 0.3], [0.5, 0.5, -0.3])
    suture = w.add(ss.Suture(thread, sheet, (0.5, 0.5)))
    w.add(ss.SutureNormal(suture))
    tail = _rope(w, [1.0, 0.0, 0.0], [1.5, 0.0, -0.5])
    w.add(ss.Link(tail, sheet, 0.0, (1.0, 0.0), slide_a=True, slide_b=True))
    w.step(40)
    return w


def _entries(world: ss.World) -> list[dict]:
    names = {id(h): f"x{i}" for i, h in enumerate(world.bodies + world.constraints)}

    def name_of(h):
        return names[id(h)]

    return [{"type": kind_of(h).name, **kind_of(h).save(h, name_of)} for h in world.constraints]


def test_every_entry_round_trips_through_save_and_load(tmp_path):
    w = _world_with_every_kind()
    assert {c.kind for c in w.constraints} == set(KINDS)
    w2 = ss.load_scene(ss.save_scene(w, tmp_path / "all.toml")).world
    assert _entries(w2) == _entries(w)
    for a, b in zip(w.constraints, w2.constraints):
        assert free_names(a) == free_names(b)
        assert b.active == a.active


def test_info_lists_the_free_variables_of_every_kind(tmp_path, capsys):
    w = _world_with_every_kind()
    path = ss.save_scene(w, tmp_path / "all.toml")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    lines = {ln.split()[0]: ln for ln in out.splitlines() if ln.startswith("  ")}
    sc = ss.load_scene(path)
    owners = 0
    for name, h in sc.constraints.items():
        expected = free_names(h)
        for fname, value in zip(expected, h.free_parameters if expected else []):
            assert f"{fname} = {value:.4f}" in lines[name], (name, lines[name])
        owners += bool(expected)
        if not expected:
            assert "free:" not in lines[name], lines[name]
    # Suture, Link (both sides), surface and curve SlidingPoint, RunningKnot, DoubleSliding
    assert owners == 6
    n_free = sum(len(free_names(h)) for h in sc.constraints.values())
    assert f"{n_free} free variables" in out


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_scene_file_accepts_exactly_the_declared_fields(tmp_path, kind):
    """A saved entry uses only keys its registry entry declares (plus type, name, active)."""
    w = _world_with_every_kind()
    names = {id(h): f"x{i}" for i, h in enumerate(w.bodies + w.constraints)}
    h = next(c for c in w.constraints if c.kind == kind)
    entry = KINDS[kind].save(h, lambda x: names[id(x)])
    assert set(entry) <= {f.key for f in KINDS[kind].fields}
    required = {f.key for f in KINDS[kind].fields if f.required}
    assert required <= set(entry)


# --------------------------------------------------------------------------------------------
# validation once: physical ranges are the engine's, reported at the scene key


BASE = """
[world]
timestep = 1e-3
[[bodies]]
name = "c"
kind = "bspline"
mass = 1.0
generator = { type = "line", n = 6 }
[[probes]]
body = "c"
s = 0.5
"""


@pytest.mark.parametrize(
    ("old", "new", "key", "words"),
    [
        ("timestep = 1e-3", "timestep = 0.0", "world.timestep", "> 0"),
        ("timestep = 1e-3", "epsilon = -1.0", "world.epsilon", "> 0"),
        ("mass = 1.0", "mass = -1.0", "bodies[0].mass", "> 0"),
        ("mass = 1.0", "mass = 1.0\nbend = -2.0", "bodies[0].bend", ">= 0"),
        ("mass = 1.0", "mass = 1.0\nsprings = { samples = 0 }", "bodies[0].springs.samples", "1.."),
        ("s = 0.5", "s = 0.5\nstiffness = -3.0", "probes[0].stiffness", ">= 0"),
    ],
)
def test_engine_range_errors_name_the_scene_key(old, new, key, words):
    assert old in BASE
    with pytest.raises(ss.SceneError) as e:
        ss.scene.scene_from_text(BASE.replace(old, new), "t.toml")
    assert str(e.value).startswith(f"t.toml: {key}: "), str(e.value)
    assert words in str(e.value)


# --------------------------------------------------------------------------------------------
# the entries' checks: each kind's extra check names the key and says why


TWO_BODIES = """
[[bodies]]
name = "c"
kind = "bspline"
mass = 1.0
generator = { type = "line", n = 6 }
[[bodies]]
name = "pad"
kind = "bspline_surface"
mass = 1.0
generator = { type = "plane", size = [0.6, 0.6], n = [5, 5] }
[[constraints]]
"""


@pytest.mark.parametrize(
    ("entry", "key", "message"),
    [
        (
            'type = "DoubleSliding"\nbody = "c"\ns1 = 0.25\ns2 = 0.25',
            "constraints[0].s2",
            "expected s2 to differ from s1 (0.25)",
        ),
        (
            'type = "RunningKnot"\nbody = "c"\ns = 0.5\nanchor = 0.5',
            "constraints[0].s",
            "expected the free s to differ from anchor (0.5)",
        ),
        (
            'type = "Suture"\nthread = "c"\ntissue = "pad"\nuv = [0.5, 0.5]\n'
            "speed = 0.1\nforce = 1.0",
            "constraints[0].force",
            "give speed or force, not both",
        ),
        (
            'type = "SlidingPoint"\nbody = "c"\ns = 0.5\nspeed = 0.1\nforce = 1.0',
            "constraints[0].force",
            "give speed or force, not both",
        ),
    ],
)
def test_entry_checks_name_the_key(entry, key, message):
    with pytest.raises(ss.SceneError) as e:
        ss.scene.scene_from_text(TWO_BODIES + entry + "\n", "t.toml")
    assert str(e.value) == f"t.toml: {key}: {message}"


def test_a_suture_with_friction_and_a_drive_speed_loads():
    """A Suture's entry has no ``body`` key: its check sees a curve (friction and drive allowed
    on the thread's free s), only speed together with force is refused."""
    text = (
        'type = "Suture"\nthread = "c"\ntissue = "pad"\nuv = [0.5, 0.5]\n'
        "friction = 0.3\nspeed = 0.1"
    )
    sc = ss.scene.scene_from_text(TWO_BODIES + text + "\n", "t.toml")
    (h,) = sc.constraints.values()
    assert float(h.friction) == 0.3
    assert float(h.speed) == 0.1
