"""Scene files: strict loading (every class of malformed scene), shipped scenes, save/load."""

from __future__ import annotations

import math
import re
import textwrap

import numpy as np
import pytest
import slidespline as ss
from slidespline import scene as scn
from slidespline.scene import Scene, SceneError, list_scenes, load_scene, save_scene
from tolerance import (
    FIXED_VS_SLIDING_RATIO,
    HANGING_KNOT_TIGHTEN,
    MOVED,
    PATCH_RESIDUAL,
    ROUNDOFF,
    SCENE_AT_REST_RESIDUAL,
    SCENE_RESIDUAL,
    SCENE_RESIDUAL_LOOSE,
    SCENE_RESIDUAL_TIGHT,
    SHOELACE_RESIDUAL,
    assert_close,
    assert_less,
)

MINIMAL = """
[world]
timestep = 1e-3
gravity = [0.0, 0.0, 0.0]

[[bodies]]
name = "c"
kind = "bspline"
mass = 1.0
stretch = 1.0
damping = 1.0
generator = { type = "line", start = [0.0, 0.0, 0.0], end = [1.0, 0.0, 0.0], n = 8 }

[[constraints]]
type = "FixedPoint"
name = "left"
body = "c"
s = 0.0

[[constraints]]
type = "SlidingPoint"
name = "slide"
body = "c"
target = [0.5, 0.0, 0.1]

[[constraints]]
type = "TangentSliding"
name = "tan"
sliding = "slide"
tangent = [1.0, 0.0, 0.0]
direction_only = true

[[probes]]
name = "pull"
body = "c"
s = 1.0
target = [1.0, 0.0, 0.2]
stiffness = 5.0

[script]
duration = 0.05

[[script.paths]]
object = "slide"
times = [0.0, 0.05]
points = [[0.5, 0.0, 0.1], [0.5, 0.0, 0.2]]

[[script.events]]
time = 0.02
object = "pull"
action = "disable"
"""


def write(tmp_path, text, name="scene.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def edit(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


# --------------------------------------------------------------------------------------------
# malformed scenes: each class names the file, the key path and what was expected

MALFORMED = [
    # (description, edit (old, new) on MINIMAL, key path, words expected in the message)
    ("toml syntax", ("timestep = 1e-3", "timestep = = 1"), None, "invalid TOML"),
    ("unknown top-level key", ("[world]", "[wrold]"), "wrold", "unknown key"),
    ("unknown key", ("s = 0.0\n", "s = 0.0\ntagret = 1\n"), "constraints[0].tagret", "unknown key"),
    (
        "wrong type number",
        ("timestep = 1e-3", 'timestep = "fast"'),
        "world.timestep",
        "expected a number",
    ),
    (
        "wrong type vector",
        ("target = [0.5, 0.0, 0.1]", 'target = "abc"'),
        "constraints[1].target",
        "expected an array of 3 numbers",
    ),
    (
        "vector length",
        ("target = [0.5, 0.0, 0.1]", "target = [0.5, 0.0]"),
        "constraints[1].target",
        "3 numbers",
    ),
    (
        "bool type",
        ("direction_only = true", "direction_only = 1"),
        "constraints[2].direction_only",
        "true or false",
    ),
    ("missing body field", ("mass = 1.0\n", ""), "bodies[0].mass", "missing required key"),
    (
        "missing constraint field",
        ('body = "c"\ns = 0.0', 'body = "c"'),
        "constraints[0].s",
        "missing required key",
    ),
    ("missing type", ('type = "FixedPoint"\n', ""), "constraints[0].type", "missing required"),
    (
        "bad constraint type",
        ('type = "FixedPoint"', 'type = "Glue"'),
        "constraints[0].type",
        "expected one of",
    ),
    ("negative timestep", ("timestep = 1e-3", "timestep = -1.0"), "world.timestep", "> 0"),
    ("parameter out of range", ("s = 0.0", "s = 1.5"), "constraints[0].s", "<= 1"),
    (
        "unknown body",
        ('body = "c"\ns = 0.0', 'body = "rope"\ns = 0.0'),
        "constraints[0].body",
        "name of a body",
    ),
    ("bad kind", ('kind = "bspline"', 'kind = "nurbs"'), "bodies[0].kind", "expected one of"),
    ("too few points", ("n = 8", "n = 3"), "bodies[0].generator.n", "at least 4"),
    (
        "bad solver",
        ("gravity = [0.0, 0.0, 0.0]", 'gravity = [0.0, 0.0, 0.0]\nsolver = "magic"'),
        "world.solver",
        "'epsilon'",
    ),
    (
        "sliding ref to fixed",
        ('sliding = "slide"', 'sliding = "left"'),
        "constraints[2].sliding",
        "SlidingPoint or RunningKnot",
    ),
    (
        "sliding ref unknown",
        ('sliding = "slide"', 'sliding = "nope"'),
        "constraints[2].sliding",
        "not defined",
    ),
    ("duplicate name", ('name = "slide"', 'name = "left"'), "constraints[1].name", "duplicate"),
    (
        "path unknown object",
        ('object = "slide"', 'object = "ghost"'),
        "script.paths[0].object",
        "constraint or probe",
    ),
    (
        "path times order",
        ("times = [0.0, 0.05]", "times = [0.05, 0.0]"),
        "script.paths[0].times[1]",
        "increasing",
    ),
    (
        "path points count",
        ("points = [[0.5, 0.0, 0.1], [0.5, 0.0, 0.2]]", "points = [[0.5, 0.0, 0.1]]"),
        "script.paths[0].points",
        "2 points",
    ),
    (
        "event action",
        ('action = "disable"', 'action = "explode"'),
        "script.events[0].action",
        "'enable'",
    ),
    ("negative stiffness", ("stiffness = 5.0", "stiffness = -5.0"), "probes[0].stiffness", ">= 0"),
    ("nan value", ("stretch = 1.0", "stretch = nan"), "bodies[0].stretch", "finite"),
    (
        "zero tangent",
        ("tangent = [1.0, 0.0, 0.0]", "tangent = [0.0, 0.0, 0.0]"),
        "constraints[2].tangent",
        "non-zero",
    ),
    (
        "points and generator",
        ("generator = {", "points = [[0.0, 0.0, 0.0]]\ngenerator = {"),
        "bodies[0].generator",
        "exactly one of points or generator",
    ),
    ("duration", ("duration = 0.05", "duration = 0"), "script.duration", "> 0"),
]


@pytest.mark.parametrize("what,change,keypath,words", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_scene_messages(tmp_path, what, change, keypath, words):
    p = write(tmp_path, edit(MINIMAL, *change))
    with pytest.raises(SceneError) as ei:
        load_scene(p)
    msg = str(ei.value)
    assert msg.startswith(str(p) + ":"), msg
    if keypath is not None:
        assert f": {keypath}: " in msg, msg
    assert words in msg, msg
    assert "\n" not in msg.strip()
    assert isinstance(ei.value, ValueError)


def test_more_malformed_cases(tmp_path):
    cases = {
        # control point index past the end
        'type = "FixedPoint"\nname = "left"\nbody = "c"\ns = 0.0': (
            'type = "FixedControlPoint"\nname = "left"\nbody = "c"\nindex = 8',
            "constraints[0].index",
            "0..7",
        ),
        # knots of the wrong length
        'kind = "bspline"': ('kind = "bspline"\nknots = [0.0, 1.0]', "bodies[0].knots", "12 knots"),
        # degree not allowed on uniform kinds
        'kind = "bspline"\n': (
            'kind = "catmull_rom"\ndegree = 5\n',
            "bodies[0].degree",
            "not allowed",
        ),
    }
    for old, (new, keypath, words) in cases.items():
        p = write(tmp_path, edit(MINIMAL, old, new))
        with pytest.raises(SceneError, match=re.escape(keypath) + ".*" + re.escape(words)):
            load_scene(p)


def test_missing_bodies_and_unknown_scene(tmp_path):
    p = write(tmp_path, "[world]\ntimestep = 1e-3\n")
    with pytest.raises(SceneError, match=r"bodies: missing required key"):
        load_scene(p)
    with pytest.raises(SceneError, match=r"unknown scene 'no-such-scene'.*shoelace"):
        load_scene("no-such-scene")
    with pytest.raises(SceneError, match=r"no such scene file"):
        load_scene(tmp_path / "missing.toml")


def test_engine_errors_become_scene_errors(tmp_path, monkeypatch):
    """A ValueError raised by the engine while building names the key path."""
    p = write(tmp_path, MINIMAL)

    def refuse(*a, **k):
        raise ValueError("knots must be non-decreasing")

    monkeypatch.setattr(ss, "bspline", refuse)
    with pytest.raises(SceneError, match=r"bodies\[0\]: rejected by the engine: knots must"):
        load_scene(p)


def test_minimal_scene_script(tmp_path):
    sc = load_scene(write(tmp_path, MINIMAL))
    assert isinstance(sc, Scene)
    assert sc.name == "scene"
    assert_close(sc.duration, 0.05, ROUNDOFF, "script duration")
    pull = sc.objects["pull"]
    assert pull.active
    n = sc.run()
    assert n == 50
    assert_close(sc.time, 0.05, ROUNDOFF, "time after the script")
    assert not pull.active  # the event fired at t = 0.02
    np.testing.assert_allclose(sc.objects["slide"].target, [0.5, 0.0, 0.2], atol=ROUNDOFF)
    with pytest.raises(TypeError):
        sc.advance()
    sc.advance(steps=3)
    assert_close(sc.time, 0.053, ROUNDOFF, "time after 3 more steps")


# --------------------------------------------------------------------------------------------
# save / load


def _state(sc):
    st = {"time": sc.time}
    for name, c in sc.bodies.items():
        st[name + ".q"] = np.array(c.control_points)
        st[name + ".v"] = np.array(c.velocities)
    st.update({k: np.array(v) for k, v in sc.free_parameters().items()})
    for name, h in sc.objects.items():
        st[name + ".active"] = bool(h.active)
        if hasattr(h, "target") and sc.object_type(name) != "TangentSliding":
            try:
                st[name + ".target"] = np.array(h.target)
            except (AttributeError, TypeError, ValueError):
                pass
    return st


def _assert_same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=ROUNDOFF, err_msg=k)


@pytest.mark.parametrize("name", ["shoelace", "hanging-knot"])
def test_round_trip(tmp_path, name):
    sc = load_scene(name)
    sc.advance(0.6)
    p1 = save_scene(sc, tmp_path / "a.toml")
    sc2 = load_scene(p1)
    _assert_same(_state(sc), _state(sc2))
    p2 = save_scene(sc2, tmp_path / "b.toml")
    assert p1.read_text() == p2.read_text()
    # the script continues from where it was
    assert sc2.duration == sc.duration
    sc.advance(0.05)
    sc2.advance(0.05)
    assert_close(sc2.time, sc.time, ROUNDOFF, "time of the reloaded scene")
    np.testing.assert_allclose(sc2.objects["hand"].target, sc.objects["hand"].target, atol=ROUNDOFF)


def test_round_trip_inactive_and_world(tmp_path):
    sc = load_scene(write(tmp_path, MINIMAL))
    sc.advance(0.03)
    assert not sc.objects["pull"].active
    sc2 = load_scene(save_scene(sc, tmp_path / "s.toml"))
    assert not sc2.objects["pull"].active
    _assert_same(_state(sc), _state(sc2))
    # the event already happened: continuing does not re-fire or re-enable it
    sc2.advance(0.01)
    assert not sc2.objects["pull"].active
    # a bare World can be saved too
    p = save_scene(sc.world, tmp_path / "w.toml")
    w = load_scene(p)
    np.testing.assert_allclose(
        w.world.curves[0].control_points, sc.world.curves[0].control_points, atol=ROUNDOFF
    )
    assert_close(w.time, sc.time, ROUNDOFF, "time of the reloaded world")


# --------------------------------------------------------------------------------------------
# shipped scenes


def test_shipped_scene_list():
    names = list_scenes()
    for n in ("shoelace", "fixed-vs-sliding", "hanging-knot", "direct-edit"):
        assert n in names
    assert len(names) >= 6
    desc = scn.scene_descriptions()
    assert all(desc[n] and not desc[n].startswith("(invalid") for n in names)


def _finite(sc):
    return all(np.all(np.isfinite(c.control_points)) for c in sc.bodies.values())


def test_shoelace_end_leaves_first_eyelets():
    sc = load_scene("shoelace")
    sc.run()
    assert _finite(sc)
    eyelets = [sc.objects[f"eyelet{k}"] for k in range(1, 7)]
    assert not eyelets[0].active and not eyelets[1].active
    for e in eyelets[2:]:
        assert e.active
        assert_less(e.residual, SHOELACE_RESIDUAL, "eyelet residual")
    assert_less(sc.objects["hand"].residual, SHOELACE_RESIDUAL, "hand residual")
    # the lace slid: the remaining eyelets hold smaller parameters than at the start
    s = [e.s for e in eyelets[2:]]
    assert all(0.0 < x < 1.0 for x in s) and s == sorted(s)


def _arc(curve, a, b, samples=2000):
    p = curve.evaluate(np.linspace(a, b, samples))
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _knot_state(sc):
    """(loop length, hand-segment length, its chord, total length, knot point, hand point)."""
    rope, s = sc.bodies["rope"], sc.objects["knot"].s
    knot, hand = rope.evaluate(s), rope.evaluate(0.0)
    return {
        "loop": _arc(rope, s, 1.0),
        "hand_arc": _arc(rope, 0.0, s),
        "chord": float(np.linalg.norm(knot - hand)),
        "total": _arc(rope, 0.0, 1.0),
        "knot": knot,
        "hand": np.asarray(sc.objects["hand"].target, float),
    }


def test_hanging_knot_tightens_and_widens():
    """Pulling the hand down by D = 0.15 m (t = 0.5 .. 2.5 s) draws rope out of the loop: with
    the loop length l = L - a (L the rope's length, a the hand segment's arc length) and
    a >= chord |knot - hand| (chord <= arc), the triangle inequality gives
        l0 - l1 >= D - |knot1 - knot0| - (a0 - chord0) - |L1 - L0|,
    i.e. the loop gives up the travel of the hand, less the knot's displacement, the hand
    segment's initial slack and the rope's change of length (small: stiff springs). Asserted
    with those measured terms (bound 0.113 m vs 0.161 m measured; the loop diameter ratio is
    then <= 0.76, stricter than the former fitted d1 < 0.85 d0, which is kept). Releasing the
    hand with the probe pulling widens the loop again."""
    sc = load_scene("hanging-knot")
    sc.advance(0.5)
    a = _knot_state(sc)
    sc.advance(2.0)  # hand pulled down until t = 2.5
    b = _knot_state(sc)
    d0, d1 = a["loop"] / math.pi, b["loop"] / math.pi
    travel = float(np.linalg.norm(b["hand"] - a["hand"]))
    assert_close(travel, 0.15, ROUNDOFF, "hand travel (script)")
    given_up = (
        travel
        - float(np.linalg.norm(b["knot"] - a["knot"]))
        - (a["hand_arc"] - a["chord"])
        - abs(b["total"] - a["total"])
    )
    print(f"loop {a['loop']:.4f} -> {b['loop']:.4f}; derived decrease >= {given_up:.4f}")
    assert_less(MOVED, given_up, "the derived decrease is a real decrease")
    assert_less(b["loop"], a["loop"] - given_up + ROUNDOFF, "loop length after the pull")
    assert_less(d1, HANGING_KNOT_TIGHTEN * d0, "loop diameter after the pull (former bound)")
    sc.run()  # rope given back and the loop pulled open by a probe from t = 3
    d2 = _knot_state(sc)["loop"] / math.pi
    assert _finite(sc)
    assert_less(d1, d2, "the loop widens again")
    assert sc.objects["knot"].active
    assert_less(sc.objects["knot"].residual, SCENE_RESIDUAL_LOOSE, "knot residual")


def _spacing(curve):
    """Unevenness of the parameterisation: coefficient of variation of |P(s_k+1) - P(s_k)| for
    uniform s (0 for a curve travelled at constant speed)."""
    p = curve.evaluate(np.linspace(0.0, 1.0, 201))
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    return float(seg.std() / seg.mean())


def test_fixed_vs_sliding_spacing():
    sc = load_scene("fixed-vs-sliding")
    sc.run()
    assert _finite(sc)
    fixed = _spacing(sc.bodies["fixed"])
    sliding = _spacing(sc.bodies["sliding"])
    assert_less(sliding, FIXED_VS_SLIDING_RATIO * fixed, "spacing CV sliding vs fixed")
    # both curves pass through their (identical, offset) targets
    for name in ("fixed-pull", "sliding-pull"):
        assert_less(sc.objects[name].residual, SCENE_RESIDUAL_TIGHT, f"{name} residual")
    assert sc.objects["sliding-pull"].s > 0.55  # it slid toward the longer side


def test_direct_edit_follows_target():
    sc = load_scene("direct-edit")
    sc.run()
    assert _finite(sc)
    edit_c = sc.objects["edit"]
    np.testing.assert_allclose(edit_c.target, [0.45, 0.0, -0.1], atol=ROUNDOFF)
    assert edit_c.active
    assert_less(edit_c.residual, SCENE_RESIDUAL_TIGHT, "edit residual")


def test_double_sliding_ring_slides_down():
    sc = load_scene("double-sliding")
    bead = sc.objects["bead"]
    s1, s2 = bead.s1, bead.s2
    z0 = float(sc.bodies["sling"].evaluate(s1)[2])
    sc.run()
    z1 = float(sc.bodies["sling"].evaluate(bead.s1)[2])
    assert _finite(sc)
    assert bead.active
    assert_less(bead.residual, SCENE_RESIDUAL_TIGHT, "bead residual")
    # both free parameters moved toward each other: the loop under the ring closed
    assert_less(s1 + 20 * MOVED, bead.s1, "s1 moved toward s2")
    assert_less(bead.s2, s2 - 20 * MOVED, "s2 moved toward s1")
    assert_less(abs(bead.s1 - bead.s2), 2 * MOVED, "the loop under the ring closed")
    assert_less(z1, z0 - 5 * MOVED, "the ring slid down the strands")


def test_suture_keeps_directions():
    sc = load_scene("suture")
    s0 = sc.objects["hole1"].s
    sc.run()
    assert _finite(sc)
    for k in (1, 2):
        hole = sc.objects[f"hole{k}"]
        assert hole.active
        assert_less(hole.residual, SCENE_RESIDUAL, f"hole{k} residual")
        d = np.asarray(sc.bodies["thread"].derivative(hole.s)).reshape(3)
        want = np.array([1.0, 0.0, 1.0 if k == 1 else -1.0]) / math.sqrt(2)
        # Direction-only tangent sliding keeps the rows n_j . P'(s) = 0 for the two unit normals
        # n_j of the direction, so its residual is |P'(s)| sin(angle): the angle is bounded by
        # the residual bound, sin < SCENE_RESIDUAL / |P'| (measured 1.4e-4; it was cos > 0.98).
        direction = sc.objects[f"hole{k}-direction"]
        sine = float(np.linalg.norm(np.cross(d, want)) / np.linalg.norm(d))
        speed = float(np.linalg.norm(d))
        assert_close(sine * speed, direction.residual, ROUNDOFF, f"hole{k}: |P'| sin = residual")
        assert_less(direction.residual, SCENE_RESIDUAL, f"hole{k} direction residual")
        assert_less(sine, SCENE_RESIDUAL / speed, f"hole{k}: sin(angle to the hole direction)")
        assert_less(0.0, float(d @ want), f"hole{k}: the thread crosses forward")
    assert_less(sc.objects["hole1"].s, s0 - 15 * MOVED, "the thread slid toward the needle")


def test_spiral_lace_releases_in_order():
    sc = load_scene("spiral-lace")
    sc.run()
    assert _finite(sc)
    active = [sc.objects[f"eyelet{k}"].active for k in range(1, 17)]
    first_on = active.index(True)
    assert first_on >= 1 and all(active[first_on:]), active
    for k in range(first_on + 1, 17):
        assert_less(sc.objects[f"eyelet{k}"].residual, SCENE_RESIDUAL, f"eyelet{k} residual")


def test_docs_example_is_valid():
    """The annotated example in docs/scenes.md is a valid scene."""
    from pathlib import Path

    doc = Path(__file__).resolve().parents[1] / "docs" / "scenes.md"
    block = re.search(r"```toml\n(.*?)```", doc.read_text(), re.S).group(1)
    spec = scn.parse_scene_text(block, "docs/scenes.md")
    assert [c["type"] for c in spec["constraints"]][:3] == [
        "FixedPoint",
        "FixedControlPoint",
        "SlidingPoint",
    ]


# --------------------------------------------------------------------------------------------
# surfaces

SURFACE = """
[world]
gravity = [0.0, 0.0, 0.0]

[[bodies]]
name = "sheet"
kind = "bspline_surface"
degree = [3, 3]
mass = 0.5
bend = 0.05
damping = 3.0
cloth = { stretch = 200.0, shear = 40.0, bend = 0.5, samples = 2 }
generator = { type = "plane", size = [1.0, 1.0], n = [5, 5] }

[[constraints]]
type = "FixedPoint"
name = "corner"
body = "sheet"
uv = [0.0, 0.0]

[[constraints]]
type = "SlidingPoint"
name = "pin"
body = "sheet"
uv = [0.5, 0.5]

[[probes]]
name = "pull"
body = "sheet"
uv = [1.0, 1.0]
target = [0.5, 0.5, 0.2]
stiffness = 5.0

[script]
duration = 0.05

[[script.paths]]
object = "pin"
times = [0.0, 0.05]
points = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.05]]

[[scenery]]
type = "stake"
base = [0.0, 0.0, -0.5]
height = 0.5
"""

SURFACE_MALFORMED = [
    ('kind = "bspline_surface"', 'kind = "surface"', "bodies[0].kind", "bspline_surface"),
    ("n = [5, 5]", "n = [5]", "bodies[0].generator.n", "[nu, nv]"),
    ("n = [5, 5]", "n = [3, 5]", "bodies[0].generator.n", "at least 4"),
    ("degree = [3, 3]", "degree = [3, 3, 3]", "bodies[0].degree", "[du, dv]"),
    ("samples = 2 }", "samples = 2, twist = 1 }", "bodies[0].cloth.twist", "unknown key"),
    ("uv = [0.0, 0.0]", "s = 0.0", "constraints[0].s", "surface"),
    ("uv = [0.0, 0.0]", "uv = [0.0, 1.5]", "constraints[0].uv[1]", "[0, 1]"),
    ("uv = [1.0, 1.0]", "uv = [1.0]", "probes[0].uv", "2 numbers"),
    ("height = 0.5", "height = -0.5", "scenery[0].height", "> 0"),
    ("size = [1.0, 1.0], ", "", "bodies[0].generator.size", "missing required key"),
]


@pytest.mark.parametrize("old,new,keypath,words", SURFACE_MALFORMED)
def test_malformed_surface_scene_messages(tmp_path, old, new, keypath, words):
    p = write(tmp_path, edit(SURFACE, old, new))
    with pytest.raises(SceneError) as e:
        load_scene(p)
    msg = str(e.value)
    assert msg.startswith(f"{p}: {keypath}:"), msg
    assert words in msg, msg


def test_malformed_surface_references(tmp_path):
    cases = [
        (
            SURFACE + '\n[[constraints]]\ntype = "RunningKnot"\nbody = "sheet"\ns = 0.2\n'
            "anchor = 0.5\n",
            "constraints[2].body",
            "curves only",
        ),
        (
            SURFACE + '\n[[constraints]]\ntype = "Suture"\nthread = "sheet"\ntissue = "sheet"\n'
            "uv = [0.5, 0.5]\n",
            "constraints[2].thread",
            "is a surface",
        ),
        (
            SURFACE + '\n[[constraints]]\ntype = "SutureNormal"\nsuture = "pin"\n',
            "constraints[2].suture",
            "a SlidingPoint",
        ),
        (
            SURFACE.replace("generator = {", "grid = [[[0.0, 0.0, 0.0]]]\ngenerator = {"),
            "bodies[0].generator",
            "exactly one of grid or generator",
        ),
    ]
    for text, keypath, words in cases:
        p = write(tmp_path, text)
        with pytest.raises(SceneError) as e:
            load_scene(p)
        assert f"{p}: {keypath}:" in str(e.value) and words in str(e.value), str(e.value)


def test_surface_scene_script_and_round_trip(tmp_path):
    sc = scn.scene_from_text(textwrap.dedent(SURFACE))
    assert list(sc.surfaces) == ["sheet"]
    sc.run()
    assert_close(sc.objects["pin"].target, [0.0, 0.0, 0.05], ROUNDOFF, "scripted pin target")
    p = save_scene(sc, tmp_path / "saved.toml")
    sc2 = load_scene(p)
    a, b = sc.bodies["sheet"], sc2.bodies["sheet"]
    assert a.control_points.shape == (5, 5, 3)
    np.testing.assert_allclose(b.control_points, a.control_points, atol=ROUNDOFF)
    np.testing.assert_allclose(b.velocities, a.velocities, atol=ROUNDOFF)
    f1, f2 = sc.free_parameters(), sc2.free_parameters()
    assert set(f1) == {"pin.u", "pin.v"}
    assert f1 == pytest.approx(f2, abs=ROUNDOFF)
    assert_close(sc2.time, sc.time, ROUNDOFF, "time of the reloaded scene")


def test_suture_tissue_round_trip(tmp_path):
    sc = load_scene("suture-tissue", duration=0.5)
    sc.run()
    sc2 = load_scene(save_scene(sc, tmp_path / "s.toml"))
    for name in ("tissue", "thread"):
        np.testing.assert_allclose(
            sc2.bodies[name].control_points, sc.bodies[name].control_points, atol=ROUNDOFF
        )
    assert sc2.free_parameters() == pytest.approx(sc.free_parameters(), abs=ROUNDOFF)


def _surface_finite(sc):
    for h in sc.bodies.values():
        assert np.all(np.isfinite(h.control_points))


def test_patch_sliding_pins_slide():
    sc = load_scene("patch-sliding")
    start = sc.free_parameters()
    sc.run()
    _surface_finite(sc)
    assert all(sc.objects[n].active for n in ("centre", "pin1", "pin2", "pin3"))
    assert_less(sc.world.max_residual, PATCH_RESIDUAL, "max residual")
    moved = max(abs(sc.free_parameters()[k] - start[k]) for k in start)
    assert_less(5 * MOVED, moved, "the patch slid over its pins")
    for n in ("pin1", "pin2", "pin3"):
        p = sc.bodies["patch"].evaluate(np.array(sc.objects[n].uv))
        assert_less(float(np.linalg.norm(p - sc.objects[n].target)), SCENE_RESIDUAL_TIGHT, n)


def test_patch_one_slide_reparameterises():
    sc = load_scene("patch-one-slide")
    sc.run()
    _surface_finite(sc)
    h = sc.objects["edit"]
    assert_less(sc.world.max_residual, SCENE_AT_REST_RESIDUAL, "max residual")
    u, v = h.uv
    assert u > 0.6 and v > 0.55  # the patch slid under the point instead of being dragged
    p = sc.bodies["patch"].evaluate(np.array([u, v]))
    assert_close(p, [0.25, 0.15, 0.3], PATCH_RESIDUAL, "edited point on its target")


def test_tissue_slips_off_the_stake():
    sc = load_scene("tissue-on-stake")
    sc.advance(1.0)
    assert sc.objects["tip"].active
    u0 = sc.objects["tip"].uv
    assert u0[0] < 0.45 and u0[1] < 0.45  # sliding toward the far corner
    sc.run()
    _surface_finite(sc)
    assert not sc.objects["tip"].active  # released at the edge
    assert_less(sc.objects["corner"].residual, SCENE_AT_REST_RESIDUAL, "corner residual")


def test_suture_tissue_thread_holds_and_tissue_moves():
    sc = load_scene("suture-tissue")
    z0 = sc.bodies["tissue"].control_points[..., 2].max()
    sc.run()
    _surface_finite(sc)
    for n in ("hole1", "hole2", "hole3"):
        h = sc.objects[n]
        assert h.active and 0.0 < h.s < 1.0  # the thread is still through every hole
        assert_less(h.residual, SCENE_RESIDUAL_LOOSE, f"{n} residual")
    s = [sc.objects[n].s for n in ("hole1", "hole2", "hole3")]
    assert s[0] < s[1] < s[2]
    z1 = sc.bodies["tissue"].control_points[..., 2].max()
    assert_less(z0 + 3 * MOVED, z1, "the tissue is pulled up")


def test_two_patches_seam_stays_closed():
    sc = load_scene("two-patches")
    sc.run()
    _surface_finite(sc)
    left, right = sc.bodies["left"], sc.bodies["right"]
    v = np.linspace(0.0, 1.0, 5)
    a = left.evaluate(np.stack([np.ones(5), v], 1))
    b = right.evaluate(np.stack([np.zeros(5), v], 1))
    assert_less(float(np.max(np.linalg.norm(a - b, axis=1))), SCENE_AT_REST_RESIDUAL, "seam gap")
    assert right.control_points[..., 2].min() < -0.3  # it swung down


def test_docs_surface_example_is_valid():
    """The annotated surface example in docs/scenes.md builds and steps."""
    from pathlib import Path

    doc = Path(__file__).resolve().parents[1] / "docs" / "scenes.md"
    blocks = re.findall(r"```toml\n(.*?)```", doc.read_text(), re.S)
    block = next(b for b in blocks if "bspline_surface" in b)
    sc = scn.scene_from_text(block, "docs/scenes.md")
    assert [c["type"] for c in sc.spec["constraints"]] == [
        "FixedPoint",
        "SlidingPoint",
        "Suture",
        "SutureNormal",
        "Link",
    ]
    sc.advance(steps=20)
    assert set(sc.free_parameters()) == {"pin.u", "pin.v", "hole.s", "glue.u_b", "glue.v_b"}
