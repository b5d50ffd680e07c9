"""Scene files with physical materials and the integrator (issue 14): the keys ``density`` /
``mass``, ``stretch_stiffness``, ``bend_stiffness``, ``radius`` on a curve and ``integrator``,
``drift`` in ``[world]`` are checked (errors naming the key), built through the public API,
shown by ``slidespline info``, saved and loaded back identically; the shipped laces and sutures
converted to physical materials stretch by less than SCENE_STRETCH while pulled."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
import slidespline as ss
from slidespline import cli
from slidespline.scene import SceneError, load_scene, save_scene, scene_from_text
from tolerance import ROUNDOFF, SCENE_STRETCH, assert_close, assert_less

THREAD = textwrap.dedent(
    """
    [scene]
    name = "thread"

    [world]
    timestep = 1e-3
    gravity = [0.0, 0.0, -9.81]
    integrator = "implicit"
    drift = 0.5

    [[bodies]]
    name = "thread"
    kind = "bspline"
    density = 0.1
    stretch_stiffness = 1e4
    bend_stiffness = 1e-5
    radius = 1e-3
    damping = 10.0
    generator = { type = "line", start = [0.0, 0.0, 0.0], end = [1.0, 0.0, 0.0], n = 21 }

    [[bodies]]
    name = "paper"
    kind = "bspline"
    mass = 0.1
    stretch = 1.0
    generator = { type = "line", start = [0.0, 1.0, 0.0], end = [1.0, 1.0, 0.0], n = 11 }

    [[constraints]]
    type = "FixedPoint"
    name = "left"
    body = "thread"
    s = 0.0

    [[constraints]]
    type = "SlidingPoint"
    name = "ring"
    body = "thread"
    s = 0.5
    target = [0.5, 0.0, 0.0]

    [script]
    duration = 0.2
    """
)


def _edit(old: str, new: str) -> str:
    assert old in THREAD, old
    return THREAD.replace(old, new, 1)


def test_keys_are_built():
    """The keys reach the engine: the material (ρA, EA, EI, radius), the mass ρA x rest length
    (1 m straight rest shape: mass = density), the integrator and the drift correction."""
    sc = scene_from_text(THREAD)
    w = sc.world
    assert (w.integrator, w.drift) == ("implicit", 0.5)
    mat = sc.bodies["thread"].material
    want = {"density": 0.1, "stretch_stiffness": 1e4, "bend_stiffness": 1e-5, "radius": 1e-3}
    assert mat.keys() == want.keys()
    for k, v in want.items():
        assert_close(mat[k], v, ROUNDOFF * v, f"material {k}")
    assert_close(sc.bodies["thread"].mass, 0.1 * 1.0, ROUNDOFF, "mass = density x rest length")
    assert sc.bodies["paper"].material is None
    # mass instead of density: density = mass / rest length
    mass = scene_from_text(_edit("density = 0.1", "mass = 0.05")).bodies["thread"]
    assert_close(mass.material["density"], 0.05, ROUNDOFF, "density from mass")
    # no integrator key: the engine's default
    default = scene_from_text(_edit('integrator = "implicit"\ndrift = 0.5\n', ""))
    assert default.world.integrator == ss.World().integrator


BAD = [
    # (edit of THREAD, key path, words in the message)
    (("density = 0.1", "density = -1.0"), "bodies[0].density", "> 0"),
    (("density = 0.1", "density = 0.0"), "bodies[0].density", "> 0"),
    (("density = 0.1", 'density = "heavy"'), "bodies[0].density", "expected a number"),
    (("density = 0.1", "density = nan"), "bodies[0].density", "finite"),
    (("density = 0.1", "density = 0.1\nmass = 0.1"), "bodies[0].density", "not both"),
    (("density = 0.1\n", ""), "bodies[0].mass", "missing required key"),
    (("stretch_stiffness = 1e4", "stretch_stiffness = -1.0"), "bodies[0].stretch_stiffness", "0"),
    (("stretch_stiffness = 1e4", "stretch_stiffness = 1e13"), "bodies[0].stretch_stiffness", "1e+"),
    (("bend_stiffness = 1e-5", "bend_stiffness = -1e-5"), "bodies[0].bend_stiffness", ">= 0"),
    (("bend_stiffness = 1e-5", "bend_stiffness = true"), "bodies[0].bend_stiffness", "number"),
    (("radius = 1e-3", "radius = -1e-3"), "bodies[0].radius", ">= 0"),
    (("radius = 1e-3", "radius = 1e7"), "bodies[0].radius", "1e+06"),
    (("radius = 1e-3", "radus = 1e-3"), "bodies[0].radus", "unknown key"),
    (('integrator = "implicit"', 'integrator = "backward"'), "world.integrator", "'implicit'"),
    (('integrator = "implicit"', "integrator = 1"), "world.integrator", "expected one of"),
    (("drift = 0.5", "drift = 2.0"), "world.drift", "(0, 1]"),
    (("drift = 0.5", "drift = 0.0"), "world.drift", "> 0"),
    (("drift = 0.5", 'drift = "some"'), "world.drift", "expected a number"),
]


@pytest.mark.parametrize(("change", "keypath", "words"), BAD)
def test_bad_values_name_the_key(change, keypath, words):
    with pytest.raises(SceneError) as e:
        scene_from_text(_edit(*change), "t.toml")
    msg = str(e.value)
    assert msg.startswith(f"t.toml: {keypath}: "), msg
    assert words in msg, msg


def test_curve_material_keys_on_a_surface_are_named():
    """A surface takes a material too (tests/test_surface_material.py) but not a curve's
    ``radius``; without mass or density it names the missing key."""
    text = textwrap.dedent(
        """
        [[bodies]]
        name = "sheet"
        kind = "bspline_surface"
        mass = 0.1
        radius = 1e-3
        generator = { type = "plane", center = [0.0, 0.0, 0.0], size = [1.0, 1.0], n = [4, 4] }
        """
    )
    with pytest.raises(SceneError, match=r"bodies\[0\]\.radius: not allowed .*thickness"):
        scene_from_text(text, "s.toml")
    with pytest.raises(SceneError, match=r"bodies\[0\]\.mass: missing required key"):
        scene_from_text(text.replace("mass = 0.1\nradius = 1e-3\n", ""), "s.toml")


def test_info_shows_material_and_integrator(tmp_path, capsys):
    p = tmp_path / "thread.toml"
    p.write_text(THREAD)
    assert cli.main(["info", str(p)]) == 0
    out = capsys.readouterr().out
    assert "integrator implicit (drift 0.5)" in out
    thread = next(line for line in out.splitlines() if line.strip().startswith("thread"))
    for words in ("mass 0.1 kg", "density 0.1 kg/m", "EA 10000 N", "EI 1e-05 N m^2", "0.001 m"):
        assert words in thread, thread
    paper = next(line for line in out.splitlines() if line.strip().startswith("paper "))
    assert "material" not in paper and "mass 0.1 kg" in paper


def _state(sc) -> dict:
    st = {}
    for n, b in sc.bodies.items():
        st[n + ".q"] = np.array(b.control_points)
        st[n + ".v"] = np.array(b.velocities)
    for n, v in sc.free_parameters().items():
        st[n] = np.array(v)
    return st


def _same(a: dict, b: dict, what: str):
    assert a.keys() == b.keys()
    for k in a:
        err = float(np.max(np.abs(np.asarray(a[k]) - np.asarray(b[k])), initial=0.0))
        assert_less(err, ROUNDOFF, f"{what}: {k}")


@pytest.mark.parametrize("mass_key", ["density = 0.1", "mass = 0.1"])
def test_save_and_load_back_identically(tmp_path, mass_key):
    """load -> step -> save -> load: the same material, integrator, drift and state; saving the
    reloaded scene writes the same text; both continue identically (same steps, same solver)."""
    sc = scene_from_text(_edit("density = 0.1", mass_key))
    sc.advance(0.1)
    p1 = save_scene(sc, tmp_path / "a.toml")
    text = p1.read_text()
    for line in ('integrator = "implicit"', "drift = 0.5", "stretch_stiffness = 10000.0"):
        assert line in text, line
    sc2 = load_scene(p1)
    assert (sc2.world.integrator, sc2.world.drift) == ("implicit", 0.5)
    assert sc2.bodies["thread"].material == sc.bodies["thread"].material
    assert sc2.bodies["paper"].material is None
    assert_close(sc2.bodies["thread"].mass, sc.bodies["thread"].mass, ROUNDOFF, "mass")
    _same(_state(sc), _state(sc2), "reloaded")
    assert save_scene(sc2, tmp_path / "b.toml").read_text() == text
    sc.advance(0.1)
    sc2.advance(0.1)
    _same(_state(sc), _state(sc2), "continued")


def test_bare_world_saves_its_integrator(tmp_path):
    """A bare World: the explicit integrator is written too (a file does not change integrator
    when the engine's default does), and a material curve built with mass= reloads."""
    w = ss.World(timestep=1e-3, integrator="explicit")
    c = w.add_curve(
        ss.bspline(np.linspace([0, 0, 0], [0.5, 0, 0], 9)), mass=0.02, stretch_stiffness=50.0
    )
    w.step(10)
    text = save_scene(w, tmp_path / "w.toml").read_text()
    assert 'integrator = "explicit"' in text and "density = " in text and "\nmass =" not in text
    back = load_scene(tmp_path / "w.toml").world
    assert back.integrator == "explicit"
    assert back.curves[0].material == c.material
    assert_close(back.curves[0].mass, 0.02, ROUNDOFF, "mass from the saved density")
    np.testing.assert_array_equal(back.curves[0].control_points, c.control_points)


def _arc(curve, samples: int = 4001) -> float:
    """Arc length from the curve's points (a polyline of ``samples`` points; its error is
    the same relative O(1/samples^2) for the rest and the pulled shape)."""
    p = curve.evaluate(np.linspace(0.0, 1.0, samples))
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


# the shipped scenes converted to physical materials (docs/scenes.md, "Shipped scenes")
CONVERTED = {
    "shoelace": "lace",
    "spiral-lace": "lace",
    "suture": "thread",
    "suture-tissue": "thread",
}


@pytest.mark.parametrize("name", sorted(CONVERTED))
def test_converted_scene_does_not_stretch(name):
    """Max over the run (sampled every 10 ms) of length / rest length - 1 below the issue's
    0.5 %; the thread is a physical material stepped by the implicit integrator."""
    sc = load_scene(name)
    thread = sc.bodies[CONVERTED[name]]
    assert sc.world.integrator == "implicit" and thread.material is not None
    rest = _arc(thread)
    worst = 0.0
    while sc.time < sc.duration - 1e-9:
        sc.advance(min(0.01, sc.duration - sc.time))
        worst = max(worst, _arc(thread) / rest - 1.0)
    print(f"{name}: max stretch {100 * worst:.4f} %")
    assert np.all(np.isfinite(thread.control_points))
    assert_less(worst, SCENE_STRETCH, f"{name}: max stretch while pulled")
