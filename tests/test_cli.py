"""The slidespline command line."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from slidespline.cli import main
from slidespline.record import FORMAT, load_record
from slidespline.scene import list_scenes, load_scene


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_scenes_lists_all(capsys):
    code, out, _ = run(capsys, "scenes")
    assert code == 0
    for name in list_scenes():
        assert name in out
    assert "shoelace" in out and "Fig. 1" in out


def test_info(capsys):
    code, out, _ = run(capsys, "info", "shoelace")
    assert code == 0
    assert "lace" in out and "DOFs" in out and "free variables" in out
    assert "eyelet1" in out and "SlidingPoint" in out


def test_run_record_plot(tmp_path, capsys):
    rec = tmp_path / "r.npz"
    png = tmp_path / "r.png"
    save = tmp_path / "end.toml"
    code, out, err = run(
        capsys,
        "run",
        "hanging-knot",
        "--steps",
        "200",
        "--record",
        str(rec),
        "--save",
        str(save),
        "-q",
    )
    assert code == 0, err
    assert "t = 0.100 s" in out
    data = load_record(rec)
    assert data["format"] == FORMAT
    f = len(data["time"])
    assert f >= 2 and data["time"][-1] == pytest.approx(0.1)
    assert data["control_points_0"].shape[0] == f and data["control_points_0"].shape[2] == 3
    assert data["free"].shape == (f, len(data["free_names"]))
    assert list(data["free_names"]) == ["knot.s", "peg.s"]
    assert data["residual"].shape == data["active"].shape == (f, len(data["constraint_names"]))
    assert data["energies"].shape == (f, len(data["energy_names"]))
    assert np.all(np.isfinite(data["energy"]))
    assert load_scene(save).time == pytest.approx(0.1)
    code, out, err = run(capsys, "plot", str(rec), "--png", str(png))
    assert code == 0, err
    assert png.stat().st_size > 5000


def test_errors_exit_2_with_one_message(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[bodies]]\nname = "c"\nkind = "bspline"\nmass = -1\npoints = []\n')
    for argv, words in [
        (["run", "no-such-scene"], "unknown scene"),
        (["run", str(bad)], "bodies[0].points"),
        (["info", str(tmp_path / "nope.toml")], "no such scene file"),
        (["run", "shoelace", "--png", "x.jpg"], "--png"),
        (["run", "shoelace", "--steps", "5", "--png", "x.png", "--strip", "0,abc"], "--strip"),
        (["run", "shoelace", "--steps", "5", "--png", "x.png", "--strip", "0,9"], "outside"),
        (["plot", str(tmp_path / "none.npz")], "no such file"),
        (["plot", str(bad)], "not a readable NPZ"),
        (["run", "shoelace", "--steps", "5", "--strip", "view"], "--strip needs --png"),
    ]:
        code, out, err = run(capsys, *argv)
        assert code == 2, (argv, out, err)
        assert words in err, (argv, err)
        assert "Traceback" not in err
        assert len(err.strip().splitlines()) == 1, err


def test_argparse_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as ei:
        main(["run", "shoelace", "--duration", "1", "--steps", "3"])
    assert ei.value.code == 2
    with pytest.raises(SystemExit) as ei:
        main(["no-such-command", "shoelace"])
    assert ei.value.code == 2


def test_console_script_subprocess(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run(
        [sys.executable, "-m", "slidespline.cli", "run", "direct-edit", "--steps", "20", "-q"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "direct-edit" in r.stdout
    r = subprocess.run(
        [sys.executable, "-m", "slidespline.cli", "run", "nope"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr and "unknown scene" in r.stderr


def test_progress_bar(capsys):
    import io

    from slidespline.cli import Progress

    buf = io.StringIO()
    p = Progress(0.0, 1.0, 100, enabled=True, stream=buf)
    p.start -= 10  # pretend the run is long
    p.last -= 10
    p.update(0.5, 50)
    p.close(1.0, 100)
    text = buf.getvalue()
    assert "t =" in text and "steps/s" in text and "100/100" in text
