"""Issue 9 §4-§6 and the CLI half of §2: bounded scene files, one-line CLI errors, strict
handles. Each regression test is named after the input that used to fail."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import slidespline as ss
from slidespline import cli
from slidespline.scene import SceneError, list_scenes, load_scene, scene_from_text
from slidespline.scene import limits as L
from tolerance import REFUSAL_PEAK_RSS_MB, assert_less

ROOT = Path(__file__).resolve().parents[1]

CURVE = """
[world]
timestep = {timestep}
time = {time}
[[bodies]]
name = "c"
kind = "bspline"
mass = 1.0
generator = {{type = "line", n = {n}}}
[script]
duration = {duration}
"""


def scene(tmp_path, text=None, **kw) -> str:
    """Write a scene file (the one-curve template with ``kw`` substituted, or ``text``)."""
    vals = {"timestep": "1e-3", "time": "0.0", "n": "10", "duration": "1.0", **kw}
    p = tmp_path / "scene.toml"
    p.write_text(text if text is not None else CURVE.format(**vals), encoding="utf-8")
    return str(p)


def one_line_error(capsys, *argv) -> str:
    """Run the CLI; assert exit status 2 and exactly one error line, no traceback."""
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert code == 2, (code, out, err)
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("slidespline: error: "), err
    return lines[0]


# --------------------------------------------------------------------------------------------
# §5: tracebacks where one line is promised


def test_cli_timestep_5e_324_is_one_line(tmp_path, capsys):
    msg = one_line_error(capsys, "info", scene(tmp_path, timestep="5e-324"))
    assert "world.timestep: expected a time step in [1e-09, 1] s, got 5e-324" in msg


def test_cli_timestep_1e300_is_refused_at_load(tmp_path, capsys):
    msg = one_line_error(capsys, "run", scene(tmp_path, timestep="1e300"), "--steps", "1")
    assert "world.timestep: expected a time step in [1e-09, 1] s, got 1e+300" in msg


def test_cli_duration_1e308_is_one_line(tmp_path, capsys):
    msg = one_line_error(capsys, "info", scene(tmp_path, duration="1e308"))
    assert "script.duration: expected a number of magnitude at most 1e+06, got 1e+308" in msg


def test_cli_time_1e308_is_one_line(tmp_path, capsys):
    msg = one_line_error(capsys, "info", scene(tmp_path, time="1e308"))
    assert "world.time: expected a number of magnitude at most 1e+06, got 1e+308" in msg


def test_cli_option_duration_1e308_is_one_line(tmp_path, capsys):
    msg = one_line_error(capsys, "run", scene(tmp_path), "--duration", "1e308", "-q")
    assert "--duration: expected a time (s) in [0, 1e+06], got 1e+308" in msg


def test_cli_fps_1e_300_is_one_line(tmp_path, capsys):
    gif = str(tmp_path / "a.gif")
    msg = one_line_error(
        capsys, "run", scene(tmp_path), "--steps", "2", "--gif", gif, "--fps", "1e-300", "-q"
    )
    assert "--fps: expected frames per simulated second in [0.001, 1000], got 1e-300" in msg
    assert not Path(gif).exists()


@pytest.mark.parametrize("opt", ["--fps", "--record-rate"])
def test_cli_rate_nan_is_one_line(tmp_path, capsys, opt):
    msg = one_line_error(capsys, "run", scene(tmp_path), "--steps", "2", opt, "nan", "-q")
    assert f"{opt}: expected" in msg and "got nan" in msg


def test_cli_arrays_nested_1000_deep_is_one_line(tmp_path, capsys):
    text = CURVE.format(timestep="1e-3", time="0", n="10", duration="1") + (
        "[view]\nstrip = " + "[" * 1000 + "]" * 1000 + "\n"
    )
    msg = one_line_error(capsys, "info", scene(tmp_path, text))
    assert f"arrays and tables nested deeper than {L.MAX_NESTING} levels" in msg


def test_cli_arrays_nested_13_deep_is_refused_by_the_walk(tmp_path, capsys):
    """13 levels parse (no RecursionError): the depth walk refuses them, same message."""
    text = CURVE.format(timestep="1e-3", time="0", n="10", duration="1") + (
        "[view]\nstrip = " + "[" * 12 + "]" * 12 + "\n"
    )
    msg = one_line_error(capsys, "info", scene(tmp_path, text))
    assert "nested deeper than 12 levels" in msg


def _peak_rss_of_cli(argv) -> tuple[int, str, float]:
    """Run the CLI in a fresh interpreter; (exit status, stderr, its peak RSS in MB)."""
    code = (
        "import json, resource, sys\n"
        "from slidespline.cli import main\n"
        f"status = main({argv!r})\n"
        "rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024\n"
        "print(json.dumps([status, rss]))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT
    )
    status, rss = json.loads(r.stdout.strip().splitlines()[-1])
    return status, r.stderr, rss


@pytest.mark.parametrize(
    "n, shown",
    [("10000000", "10000000"), ("1000000000", "1000000000"), (str(2**63 - 1), str(2**63 - 1))],
    ids=["n_1e7", "n_1e9", "n_2_63"],
)
def test_cli_generator_n_huge_is_refused_before_allocation(tmp_path, n, shown):
    """``n = 10**7`` took 2.7 GB, ``10**9`` was a MemoryError, ``2**63-1`` an IndexError:
    all three are one line naming the key, and the process stays small (nothing allocated)."""
    path = scene(tmp_path, n=n)
    status, err, rss = _peak_rss_of_cli(["run", path, "--steps", "1", "-q"])
    assert status == 2 and "Traceback" not in err
    assert err.strip() == (
        f"slidespline: error: {path}: bodies[0].generator.n: at most 100000 control points, "
        f"got {shown}"
    )
    assert_less(rss, REFUSAL_PEAK_RSS_MB, f"peak RSS (MB) of a CLI refusing n = {n}")


def test_cli_subdivide_1e7_is_refused_before_allocation(tmp_path):
    text = """
[[bodies]]
name = "c"
kind = "bspline"
mass = 1.0
generator = {type = "polyline", vertices = [[0, 0, 0], [1, 0, 0], [1, 1, 0]], subdivide = 10000000}
"""
    path = scene(tmp_path, text)
    status, err, rss = _peak_rss_of_cli(["info", path])
    assert status == 2
    assert "bodies[0].generator.subdivide: at most 100000 control points, got 10000000" in err
    assert_less(rss, REFUSAL_PEAK_RSS_MB, "peak RSS (MB) of a CLI refusing subdivide = 1e7")


def test_cli_surface_2000_x_2000_is_refused_before_allocation(tmp_path):
    text = """
[[bodies]]
name = "p"
kind = "bspline_surface"
mass = 1.0
generator = {type = "plane", size = [1.0, 1.0], n = [2000, 2000]}
"""
    path = scene(tmp_path, text)
    status, err, rss = _peak_rss_of_cli(["info", path])
    assert status == 2
    assert "bodies[0].generator.n: at most 100000 control points, got 2000 x 2000 = 4000000" in err
    assert_less(rss, REFUSAL_PEAK_RSS_MB, "peak RSS (MB) of a CLI refusing a 2000 x 2000 grid")


def test_cli_points_near_1e308_are_refused_at_load(tmp_path, capsys):
    """These gave ``length nan`` in ``info``: refused at the point's key."""
    text = """
[[bodies]]
name = "c"
kind = "bspline"
mass = 1.0
points = [[0, 0, 0], [1e308, 0, 0], [-1e308, 0, 0], [1e308, 1e308, 0]]
"""
    msg = one_line_error(capsys, "info", scene(tmp_path, text))
    assert "bodies[0].points[1]: expected coordinates of magnitude at most 1e+06 m" in msg


def test_cli_integer_beyond_float_is_one_line(tmp_path, capsys):
    """``mass = 10**400`` overflowed float() (OverflowError)."""
    text = CURVE.format(timestep="1e-3", time="0", n="10", duration="1").replace(
        "mass = 1.0", "mass = " + "9" * 400
    )
    msg = one_line_error(capsys, "info", scene(tmp_path, text))
    assert "bodies[0].mass: expected a number of magnitude at most 1e+12" in msg
    assert len(msg) < 200 + len(str(tmp_path)), msg  # the 400 digits are cut


def test_cli_run_that_diverges_exits_2_with_one_line(tmp_path, capsys):
    """§2, CLI half: a run whose step cannot be stable (stiffness 1e9 on 1 µg with h = 10 ms:
    h * omega ~ 1e7, far beyond the explicit limit 2) warns when the scene is built, naming
    ``timestep``, then ends with status 2 and one error line giving the simulated time (the
    divergence guard's or the non-finite check's), not status 0. The explicit integrator is named:
    the implicit one (the default since issue 14) is stable there."""
    text = """
[world]
timestep = 0.01
integrator = "explicit"
[[bodies]]
name = "c"
kind = "bspline"
mass = 1e-6
stretch = 1e9
generator = {type = "circle", radius = 1.0, n = 12}
"""
    code = cli.main(["run", scene(tmp_path, text), "--steps", "100", "-q"])
    out, err = capsys.readouterr()
    assert code == 2, (code, out, err)
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert lines[0].startswith("slidespline: warning: timestep: 1e-2 s cannot be stable"), err
    assert len(lines) == 2 and lines[1].startswith("slidespline: error: simulation failed at t = ")
    assert "diverged" in lines[1] or "non-finite" in lines[1], err


def test_cli_engine_error_mid_run_is_one_line(tmp_path, capsys, monkeypatch):
    """Whatever the engine raises while stepping (RuntimeError for a non-finite state today, a
    divergence error later) is one line with status 2, never a traceback."""
    from slidespline.scene import Scene

    class Diverged(ArithmeticError):
        pass

    def boom(self, *a, **k):
        raise Diverged("energy grew 1e6 times beyond the work of external forces")

    monkeypatch.setattr(Scene, "advance", boom)
    msg = one_line_error(capsys, "run", scene(tmp_path), "--steps", "5", "-q")
    assert "simulation failed at t = 0 s: Diverged: energy grew" in msg


def test_cli_internal_error_is_one_line_and_debug_shows_the_traceback(
    tmp_path, capsys, monkeypatch
):
    def bug(args):
        return 1 // 0

    monkeypatch.setattr(cli, "cmd_info", bug)
    msg = one_line_error(capsys, "info", "shoelace")
    assert "internal error (ZeroDivisionError" in msg and "--debug" in msg
    for argv in (["--debug", "info", "shoelace"], ["info", "shoelace", "--debug"]):
        with pytest.raises(ZeroDivisionError):
            cli.main(argv)


def test_cli_bad_option_is_one_line(capsys):
    """argparse's own errors: one line (it used to print the usage first)."""
    with pytest.raises(SystemExit) as ei:
        cli.main(["run", "shoelace", "--fps", "abc"])
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--fps" in err and "Traceback" not in err


def test_cli_scene_name_of_5000_characters_is_cut(capsys):
    msg = one_line_error(capsys, "info", "a" * 5000)
    assert "a" * 77 + "..." in msg and "a" * 78 not in msg, msg


def test_cli_unwritable_output_is_one_line(tmp_path, capsys):
    out = str(tmp_path / "no-such-dir" / "x.toml")
    msg = one_line_error(capsys, "run", scene(tmp_path), "--steps", "1", "-q", "--save", out)
    assert "No such file or directory" in msg


def test_cli_real_entry_point_is_one_line(tmp_path):
    """The installed entry (``python -m slidespline.cli``), not only ``cli.main``."""
    path = scene(tmp_path, duration="1e308")
    r = subprocess.run(
        [sys.executable, "-m", "slidespline.cli", "run", path, "-q"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "script.duration" in r.stderr


# --------------------------------------------------------------------------------------------
# §4: documented limits, checked before allocation, short echoes


@pytest.mark.parametrize(
    "key, value, expect",
    [
        (
            "springs",
            "{stretch = 1.0, samples = 17}",
            "springs.samples: at most 16 samples per span",
        ),
        ("springs", "{stretch = 1.0, samples = 16}", "at most 500000 spring samples per body"),
        ("degree", "10", "bodies[0].degree: at most 9 (the largest degree), got 10"),
    ],
)
def test_body_count_limits_name_the_key(key, value, expect):
    n = 40000 if "samples = 16" in value else 40
    text = f"""
[[bodies]]
name = "c"
kind = "bspline"
mass = 1.0
{key} = {value}
generator = {{type = "line", n = {n}}}
"""
    with pytest.raises(SceneError, match=r"^<string>: ") as ei:
        scene_from_text(text)
    assert expect in str(ei.value)


def test_total_control_points_over_all_bodies():
    body = """
[[bodies]]
name = "c{i}"
kind = "bspline"
mass = 1.0
generator = {{type = "line", n = 60000}}
"""
    with pytest.raises(SceneError) as ei:
        scene_from_text(body.format(i=0) + body.format(i=1))
    assert (
        "bodies[1].generator.n: at most 40000 control points (the scene's earlier bodies have "
        "60000 of 100000), got 60000" in str(ei.value)
    )


def test_closest_point_searches_are_bounded():
    """SlidingPoints without s on a 90 000-point lace: each search samples 32 points per span
    in the engine (0.55 s each; a fuzzed spiral-lace with 17 took 11.7 s to build). Within the
    budget the scene loads; one more search is refused at its key, and with s it loads."""
    body = '[[bodies]]\nname = "c"\nkind = "bspline"\nmass = 1.0\n'
    body += 'generator = {type = "line", n = 90000}\n'
    eyelet = '[[constraints]]\ntype = "SlidingPoint"\nbody = "c"\ntarget = [0.5, 0.1, 0.0]\n'
    per = 32 * (90000 - 1)
    fits = L.MAX_SEARCH_SAMPLES // per
    spec_text = body + eyelet * (fits + 1)
    with pytest.raises(SceneError) as ei:
        scene_from_text(spec_text)
    assert str(ei.value) == (
        f"<string>: constraints[{fits}].s: missing: the closest-point searches of the constraints"
        f" without s would take {per * (fits + 1)} samples of their bodies, at most "
        f"{L.MAX_SEARCH_SAMPLES} (give s)"
    )
    given = spec_text.replace("target = [0.5, 0.1, 0.0]\n", "target = [0.5, 0.1, 0.0]\ns = 0.5\n")
    from slidespline.scene import parse_scene_text

    assert len(parse_scene_text(given)["constraints"]) == fits + 1


def test_constraints_on_surfaces_are_bounded():
    """1 000 SlidingPoints on a 316 x 316 patch went past 2.5 GB in the engine's solve."""
    body = '[[bodies]]\nname = "p"\nkind = "bspline_surface"\nmass = 1.0\n'
    body += 'generator = {type = "plane", size = [1.0, 1.0], n = [%d, %d]}\n'
    eyelet = '[[constraints]]\ntype = "SlidingPoint"\nbody = "p"\nuv = [0.5, 0.5]\n'
    with pytest.raises(SceneError) as ei:
        scene_from_text(body % (316, 316) + eyelet * 1000)
    assert str(ei.value) == (
        "<string>: constraints[20]: at most 20 constraints on the 316 x 316 surface 'p' "
        "(constraints x control points at most 2000000), got 21"
    )
    with pytest.raises(SceneError, match=r"constraints\[200\]: at most 200 constraints on surf"):
        scene_from_text(body % (7, 7) + eyelet * 201)
    from slidespline.scene import parse_scene_text

    assert len(parse_scene_text(body % (7, 7) + eyelet * 200)["constraints"]) == 200


def test_constraints_joining_two_bodies_are_bounded():
    bodies = "".join(
        f'[[bodies]]\nname = "c{k}"\nkind = "bspline"\nmass = 1.0\n'
        f'generator = {{type = "line", start = [0, {k}, 0], end = [1, {k}, 0], n = 8}}\n'
        for k in range(2)
    )
    link = '[[constraints]]\ntype = "Link"\na = "c0"\nb = "c1"\nat_a = 0.5\nat_b = 0.5\n'
    with pytest.raises(SceneError) as ei:
        scene_from_text(bodies + link * (L.MAX_COUPLINGS + 1))
    assert str(ei.value) == (
        f"<string>: constraints[{L.MAX_COUPLINGS}]: at most {L.MAX_COUPLINGS} constraints "
        "joining two bodies, got more"
    )


def test_array_of_tables_counts_are_checked_first():
    text = "[[bodies]]\n" * (L.MAX_BODIES + 1)
    with pytest.raises(SceneError) as ei:
        scene_from_text(text)
    assert str(ei.value) == f"<string>: bodies: at most {L.MAX_BODIES} bodies, got 101"


def test_echoed_input_is_cut_to_80_characters():
    long = "z" * 5000
    text = f'[[bodies]]\nname = "c"\nkind = "{long}"\nmass = 1.0\n'
    with pytest.raises(SceneError) as ei:
        scene_from_text(text)
    msg = str(ei.value)
    assert "'" + "z" * 76 + "..." in msg and "z" * 77 not in msg  # repr cut to 80 characters
    text = f'[world]\n{"k" * 3000} = 1\n[[bodies]]\nname = "c"\n'
    with pytest.raises(SceneError) as ei:
        scene_from_text(text)
    assert len(str(ei.value)) < 400 and "k" * 77 + "..." in str(ei.value)
    assert "k" * 78 not in str(ei.value)


def test_name_and_string_lengths():
    with pytest.raises(SceneError, match=r"bodies\[0\]\.name: at most 64 characters, got 65"):
        scene_from_text(f'[[bodies]]\nname = "{"n" * 65}"\nkind = "bspline"\nmass = 1.0\n')
    with pytest.raises(SceneError, match=r"scene\.description: at most 4096 characters, got 4097"):
        scene_from_text(f'[scene]\ndescription = "{"d" * 4097}"\n[[bodies]]\n')


def test_file_size_is_checked_before_reading(tmp_path):
    p = tmp_path / "big.toml"
    with p.open("wb") as f:
        f.truncate(L.MAX_FILE_BYTES + 1)  # sparse: no 16 MiB written
    with pytest.raises(SceneError) as ei:
        load_scene(p)
    assert str(ei.value) == f"{p}: at most {L.MAX_FILE_BYTES} bytes in a scene file, got " + str(
        L.MAX_FILE_BYTES + 1
    )


@pytest.mark.parametrize("unit", ["[],", "0,", "{},", "x=1\n", "[[a]]\n"])
def test_token_count_is_checked_before_parsing(unit):
    """2.1 million values of any kind are refused before the parser makes an object (16 MiB of
    ``[],`` used to take 880 MB in the parser; duplicate keys are not even looked at)."""
    n = L.MAX_TOKENS // (2 if unit == "[[a]]\n" else 1) + 100_000
    text = unit * n if unit.startswith(("x", "[[")) else "a = [" + unit * n + "]\n"
    with pytest.raises(SceneError, match=rf"^<string>: at most {L.MAX_TOKENS} values "):
        scene_from_text(text)


def test_view_sizes_are_bounded():
    base = '[[bodies]]\nname = "c"\nkind = "bspline"\nmass = 1.0\npoints = ' + (
        "[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]\n"
    )
    for view, expect in [
        ("dpi = 100000", "view.dpi: at most 1200 dots per inch, got 100000"),
        ("size = [1000.0, 1.0]", "view.size: expected sizes > 0 and <= 100 inches"),
        ("size = [90.0, 90.0]\ndpi = 1200", "view.size: at most 100000000 pixels"),
        ("fps = 1e-300", "view.fps: expected a number >= 0.001, got 1e-300"),
        ("samples = 10000000", "view.samples: at most 100000 samples, got 10000000"),
    ]:
        with pytest.raises(SceneError) as ei:
            scene_from_text(base + "[view]\n" + view + "\n")
        assert expect in str(ei.value), str(ei.value)


def test_shipped_scenes_are_far_within_the_limits():
    """Every shipped scene loads, and uses at most 1 % of each count limit (so the limits
    never get in the way of a scene like them)."""
    for name in list_scenes():
        spec = load_scene(name).spec
        pts = sum(
            len(b["points"]) if "points" in b else len(b["grid"]) * len(b["grid"][0])
            for b in spec["bodies"]
        )
        assert pts * 100 <= L.MAX_CONTROL_POINTS, name
        assert len(spec["bodies"]) * 100 <= L.MAX_BODIES * 10, name  # at most 10 %
        assert len(spec["constraints"]) * 100 <= L.MAX_CONSTRAINTS, name
        assert spec["world"]["timestep"] >= 100 * L.MIN_TIMESTEP, name
        assert spec["script"]["duration"] * 100 <= L.MAX_TIME, name


def test_docs_state_every_limit():
    doc = (ROOT / "docs" / "scenes.md").read_text(encoding="utf-8")
    for name in (
        "MAX_FILE_BYTES",
        "MAX_TOKENS",
        "MAX_NESTING",
        "MAX_STRING",
        "MAX_NAME",
        "MAX_ECHO",
        "MAX_BODIES",
        "MAX_CONTROL_POINTS",
        "MAX_SPRING_SAMPLES",
        "MAX_SAMPLES",
        "MAX_DEGREE",
        "MAX_CONSTRAINTS",
        "MAX_SEARCH_SAMPLES",
        "MAX_SURFACE_CONSTRAINTS",
        "MAX_SURFACE_LOAD",
        "MAX_COUPLINGS",
        "MAX_PROBES",
        "MAX_SCENERY",
        "MAX_PATHS",
        "MAX_KEYS",
        "MAX_STRIP",
        "MAX_ARRAY",
        "MAX_TIME",
        "MAX_DPI",
        "MAX_PIXELS",
    ):
        value = getattr(L, name)
        shown = f"{value:,}".replace(",", " ") if isinstance(value, int) else f"{value:g}"
        assert shown in doc, f"docs/scenes.md does not state {name} = {shown}"


# --------------------------------------------------------------------------------------------
# Scene API: bad input never changes the state


def test_scene_advance_1e308_refused_and_state_unchanged():
    sc = load_scene("hanging-knot")
    sc.advance(steps=3)
    before = sc.world.snapshot()
    cp = sc.bodies["rope"].control_points.copy()
    with pytest.raises(ValueError, match="duration: expected a number of seconds"):
        sc.advance(1e308)
    assert sc.time == pytest.approx(3 * sc.world.timestep, rel=0, abs=0)
    np.testing.assert_array_equal(sc.bodies["rope"].control_points, cp)
    sc.world.restore(before)  # the snapshot is still this world's
    with pytest.raises(SceneError, match=r"duration: expected a time > 0 and <= 1e\+06 s"):
        sc.duration = 1e308
    assert sc.duration == 6.0


def test_load_scene_duration_override_is_checked():
    with pytest.raises(SceneError, match=r"^duration: expected a time > 0 and <= 1e\+06 s"):
        load_scene("shoelace", duration=float("inf"))


# --------------------------------------------------------------------------------------------
# §6: Probe.active like Constraint.active; bspline point count at once


def _knot_scene():
    sc = load_scene("hanging-knot")
    return sc, sc.probes[next(iter(sc.probes))], sc.constraints["knot"]


def _state(sc, probe) -> tuple:
    return (
        sc.bodies["rope"].control_points.copy(),
        tuple(probe.target),
        probe.stiffness,
        probe.s,
        sorted(sc.free_parameters().items()),
        {n: h.active for n, h in sc.objects.items()},
    )


@pytest.mark.parametrize("bad", ["no", "", 1, 0, None, 1.0, [True], np.array([True])])
def test_probe_active_accepts_only_bool(bad):
    """``'no'`` used to switch the probe on through ``bool()``; now a TypeError worded as
    Constraint.active's, and nothing changes (the step after it matches an untouched scene)."""
    sc, probe, knot = _knot_scene()
    ref, _, _ = _knot_scene()
    before = _state(sc, probe)
    for handle in (probe, knot):
        with pytest.raises(TypeError) as ei:
            handle.active = bad
        assert str(ei.value) == f"active: expected a bool, got {type(bad).__name__}"
    after = _state(sc, probe)
    np.testing.assert_array_equal(after[0], before[0])
    assert after[1:] == before[1:]
    sc.advance(steps=5)
    ref.advance(steps=5)
    np.testing.assert_array_equal(
        sc.bodies["rope"].control_points, ref.bodies["rope"].control_points
    )


def test_probe_active_accepts_numpy_bool():
    sc, probe, _ = _knot_scene()
    probe.active = np.bool_(False)
    assert probe.active is False
    probe.active = True
    assert probe.active is True


@pytest.mark.parametrize("degree", [2, 3, 5])
def test_bspline_with_too_few_points_is_refused_when_made(degree):
    pts = np.column_stack([np.arange(degree), np.zeros(degree), np.zeros(degree)])
    with pytest.raises(ValueError) as ei:
        ss.bspline(pts, degree=degree)
    assert str(ei.value) == (
        f"points: a degree-{degree} B-spline needs at least {degree + 1} control points, "
        f"got {degree}"
    )
    shape = ss.bspline(np.vstack([pts, [[degree, 0.0, 0.0]]]), degree=degree)  # deg + 1: fine
    world = ss.World(integrator="explicit")
    world.add_curve(shape, mass=1.0)
    assert len(world.curves) == 1


@pytest.mark.parametrize("make", [ss.uniform_bspline, ss.catmull_rom])
def test_uniform_curves_with_too_few_points_are_refused_when_made(make):
    with pytest.raises(ValueError, match=r"^points: a \w+ curve needs at least 4 points, got 3$"):
        make(np.eye(3))


def test_bspline_knots_of_wrong_length_refused_when_made():
    pts = np.column_stack([np.arange(5.0), np.zeros(5), np.zeros(5)])
    with pytest.raises(ValueError, match=r"^knots: must have n \+ degree \+ 1 = 9 values, got 3$"):
        ss.bspline(pts, knots=[0.0, 0.5, 1.0])


def test_bspline_surface_with_too_few_rows_refused_when_made():
    grid = np.zeros((3, 5, 3))
    with pytest.raises(ValueError, match=r"^grid: a degree-3 B-spline needs at least 4 .*along u"):
        ss.bspline_surface(grid)


def test_bad_shape_leaves_world_unchanged():
    world = ss.World(integrator="explicit")
    world.add_curve(ss.bspline(np.column_stack([np.arange(4.0), np.zeros(4), np.zeros(4)])), 1.0)
    snap = world.snapshot()
    with pytest.raises(ValueError):
        world.add_curve(ss.bspline(np.zeros((2, 3))), mass=1.0)
    assert len(world.curves) == 1 and len(world.bodies) == 1
    world.restore(snap)
