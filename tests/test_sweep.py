"""Parameter sweeps (issue 12): key paths, grids and samples, backends, failures, resume, plot.

Every sweep here is a few short runs (at most 60 steps of the shoelace, 8 ms each): the cost
is the worker processes' start (about 0.5 s per pool, 2 s for the Dask cluster).
"""

from __future__ import annotations

import math
import re

import distributed
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import slidespline as ss
from slidespline.record import load_record
from slidespline.scene import load_scene, scene_from_text, scene_path
from slidespline.sweep import SweepError, records_dir, sweep
from slidespline.sweep.table import write_table
from tolerance import ROUNDOFF, assert_close

STEPS = 40  # 0.04 s of the shoelace at dt = 1e-3: the lace starts sliding (free s move)


def _rows(table):
    return table.to_pylist()


def _without_wall_time(table):
    return table.drop_columns(["wall_time"])


# --------------------------------------------------------------------------------------------
# parameter sets


def test_grid_is_the_cartesian_product_in_order():
    assert callable(ss.sweep) and ss.sweep.SweepError is SweepError  # the module runs a sweep
    t = ss.sweep(
        "shoelace",
        {"bodies.lace.damping": "0.5:2:4", "world.timestep": "1e-3,5e-4"},
        steps=0,
        workers=1,
    )
    damping = np.linspace(0.5, 2.0, 4)
    dts = [1e-3, 5e-4]
    expected = [(d, h) for d in damping for h in dts]  # the first key varies slowest
    assert t.num_rows == 8
    np.testing.assert_array_equal(t.column("bodies.lace.damping"), [e[0] for e in expected])
    np.testing.assert_array_equal(t.column("world.timestep"), [e[1] for e in expected])
    assert set(t.column("status").to_pylist()) == {"ok"}
    assert len(set(t.column("run_id").to_pylist())) == 8
    # steps = 0: each run only builds; its time step is the one set
    assert t.column("steps").to_pylist() == [0] * 8


def test_random_samples_match_numpy_with_the_same_seed():
    seed, n = 7, 4
    t = sweep(
        "shoelace",
        {
            "world.timestep": "1e-3,5e-4",
            "bodies.lace.damping": "uniform(0.5,4)",
            "bodies.lace.stretch_stiffness": "loguniform(100,1e4)",
        },
        samples=n,
        seed=seed,
        steps=0,
        workers=1,
    )
    rng = np.random.default_rng(seed)
    damping = rng.uniform(0.5, 4.0, n)  # drawn first: the first random key
    stiff = np.exp(rng.uniform(math.log(100.0), math.log(1e4), n))
    assert t.num_rows == 2 * n
    np.testing.assert_array_equal(t.column("world.timestep").to_pylist(), [1e-3] * n + [5e-4] * n)
    np.testing.assert_array_equal(t.column("bodies.lace.damping").to_pylist(), np.tile(damping, 2))
    np.testing.assert_array_equal(
        t.column("bodies.lace.stretch_stiffness").to_pylist(), np.tile(stiff, 2)
    )
    assert set(t.column("seed").to_pylist()) == {seed}
    # another seed: other draws, other run ids
    t2 = sweep(
        "shoelace", {"bodies.lace.damping": "uniform(0.5,4)"}, samples=n, seed=8, steps=0, workers=1
    )
    d2 = np.random.default_rng(8).uniform(0.5, 4.0, n)
    np.testing.assert_array_equal(t2.column("bodies.lace.damping").to_pylist(), d2)


def test_bad_keys_and_values_fail_before_any_run(tmp_path):
    out = tmp_path / "r.parquet"
    with pytest.raises(SweepError) as e:
        sweep("shoelace", {"bodies.lace.dampin": "1,2"}, steps=1, out=out)
    msg = str(e.value)
    assert "'bodies.lace.dampin'" in msg and "did you mean 'bodies.lace.damping'" in msg
    assert "bodies.lace.{density, stretch_stiffness" in msg and "world.{timestep" in msg
    assert not out.exists()  # nothing ran, nothing written
    for params, kw, what in [
        ({"constraints.nothere.active": "true"}, {}, "'constraints.nothere.active'"),
        ({"world.timestep": "1e-3:2e-3"}, {}, "--set world.timestep"),
        ({"world.timestep": "uniform(2,1)"}, {"samples": 3}, "finite a < b"),
        ({"world.timestep": "loguniform(0,1)"}, {"samples": 3}, "0 < a < b"),
        ({"world.timestep": "uniform(1e-4,1e-3)"}, {}, "needs --samples"),
        ({"world.timestep": "1e-3"}, {"samples": 3}, "only with a distribution"),
        ({"world.timestep": "1e-3,1e-3"}, {}, "listed twice"),
    ]:
        with pytest.raises(SweepError, match=re.escape(what)):
            sweep("shoelace", params, steps=1, out=out, **kw)
    with pytest.raises(SweepError, match="not an outcome"):
        sweep("shoelace", {"world.timestep": "1e-3"}, steps=1, outcomes=["probes.x.force"])
    assert not out.exists()


# --------------------------------------------------------------------------------------------
# outcomes


def test_a_component_of_a_target_is_set_alone():
    """Regression (a key ``constraints.C.target[i]`` failed with "the scene gives no array"):
    the default of an array was looked up even when the file gives the array. Only that
    component changes."""
    from slidespline.scene.checker import _Checker
    from slidespline.scene.io import _parse
    from slidespline.scene.schema import _validate
    from slidespline.sweep.params import apply_overrides

    text = scene_path("shoelace").read_text()
    doc = _parse(text, "shoelace")
    spec = _validate(doc, _Checker("shoelace"))
    names = [c.get("name") for c in doc["constraints"]]
    i = names.index("eyelet3")
    before = list(doc["constraints"][i]["target"])
    out = apply_overrides(doc, spec, [("constraints.eyelet3.target[2]", 0.004)])
    assert out["constraints"][i]["target"] == [*before[:2], 0.004]
    assert doc["constraints"][i]["target"] == before  # the input document is not changed


def test_outcomes_equal_a_direct_run_of_the_same_scene():
    t = sweep(
        "shoelace",
        {"bodies.lace.damping": "3.5"},
        steps=STEPS,
        outcomes=["constraints.eyelet1.force", "bodies.lace.length"],
        workers=1,
    )
    (row,) = _rows(t)
    # the same scene with the value written into its text by hand, run here
    text = scene_path("shoelace").read_text()
    text, n = re.subn(r"(?m)^damping = 2\.0(\s)", r"damping = 3.5\1", text)
    assert n == 1
    sc = scene_from_text(text, "shoelace-by-hand")
    sc.advance(steps=STEPS)
    w = sc.world
    assert row["status"] == "ok" and row["error"] is None and row["steps"] == STEPS
    assert row["time"] == sc.time
    assert row["energy"] == w.energy()
    for k, v in w.energies().items():
        assert row[f"energy.{k}"] == v
    assert row["max_residual"] == w.max_residual
    for name, h in sc.constraints.items():
        assert row[f"active.{name}"] == h.active
    free = sc.free_parameters()
    assert len(free) == 6
    for name, v in free.items():
        assert row[f"free.{name}"] == v
    f = sc.objects["eyelet1"].force
    assert [row[f"constraints.eyelet1.force.{a}"] for a in "xyz"] == list(f)
    assert row["constraints.eyelet1.force"] == float(np.linalg.norm(f))
    assert row["constraints.eyelet1.force"] > 0
    assert row["bodies.lace.length"] == sc.bodies["lace"].length()
    # the run moved: the free parameters are not where the file put them
    start = scene_from_text(text, "start").free_parameters()
    assert max(abs(free[k] - start[k]) for k in free) > 0


def test_a_scene_object_is_swept_from_its_current_state():
    """A Scene is swept from its state now (saved and loaded again, bit for bit per
    docs/scenes.md): a run equals the scene continued here."""
    sc = load_scene("shoelace")
    sc.advance(steps=STEPS // 2)
    (row,) = _rows(ss.sweep(sc, {"bodies.lace.damping": "2.0"}, steps=STEPS // 2, workers=1))
    sc.advance(steps=STEPS // 2)
    assert row["status"] == "ok" and row["time"] == sc.time
    assert row["energy"] == sc.world.energy() and row["max_residual"] == sc.world.max_residual
    for name, v in sc.free_parameters().items():
        assert row[f"free.{name}"] == v


def test_probe_force_is_the_spring_of_the_probe_energy():
    """|F| = k |target - P| and the engine's probe energy is k |target - P|^2 / 2, so
    |F| = sqrt(2 k E_probe) (an independent read-out of the same spring)."""
    t = sweep(
        "hanging-knot",
        {"probes.widen.active": "true", "probes.widen.stiffness": "1,3"},
        steps=20,
        outcomes=["probes.widen.force"],
        workers=1,
    )
    for r in _rows(t):
        k, e = r["probes.widen.stiffness"], r["energy.probe"]
        assert r["status"] == "ok" and e > 0
        assert_close(r["probes.widen.force"], math.sqrt(2 * k * e), ROUNDOFF, "|F|", relative=True)
        vec = np.array([r[f"probes.widen.force.{a}"] for a in "xyz"])
        assert_close(np.linalg.norm(vec), r["probes.widen.force"], ROUNDOFF, "norm", relative=True)


# --------------------------------------------------------------------------------------------
# failures


def test_invalid_and_diverged_runs_are_rows_and_the_sweep_finishes(tmp_path):
    out = tmp_path / "r.parquet"
    t = sweep(
        "double-sliding",
        {"world.timestep": "5e-4,-1e-3,5e-3", "bodies.sling.damping": "8,-2"},
        duration=0.1,
        out=out,
        workers=2,
    )
    rows = {(r["world.timestep"], r["bodies.sling.damping"]): r for r in _rows(t)}
    assert len(rows) == 6
    ok = rows[(5e-4, 8)]
    assert ok["status"] == "ok" and ok["error"] is None and ok["steps"] == 200
    bad = rows[(-1e-3, 8)]
    assert bad["status"] == "failed" and not bad["diverged"]
    assert "world.timestep" in bad["error"] and "-0.001" in bad["error"]
    assert bad["energy"] is None and bad["steps"] is None
    neg = rows[(5e-4, -2)]
    assert neg["status"] == "failed" and "bodies[0].damping" in neg["error"]
    # 5e-3 s is beyond the explicit limit 2/omega_max = 1.8e-3 s: the guard stops the run
    div = rows[(5e-3, 8)]
    assert div["status"] == "diverged" and div["diverged"]
    assert div["error"].startswith("DivergenceError: diverged at step")
    assert "cannot be stable" in div["warnings"]  # the engine's warning, kept with the run
    assert 0 < div["steps"] < 20 and div["time"] == pytest.approx(div["steps"] * 5e-3)
    assert math.isfinite(div["energy"])  # the last state the engine accepted
    assert pq.read_table(out).num_rows == 6


def test_missing_pyarrow_is_a_clear_error(monkeypatch):
    import sys

    from slidespline.sweep import MissingDependency

    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(MissingDependency, match=re.escape("pip install 'slidespline[sweep]'")):
        sweep("shoelace", {"world.timestep": "1e-3"}, steps=1)


# --------------------------------------------------------------------------------------------
# resume, record


def test_resume_skips_finished_runs(tmp_path):
    out = tmp_path / "r.parquet"
    ran = []

    def count(row, done, total):
        ran.append(row["bodies.lace.damping"])

    first = sweep(
        "shoelace", {"bodies.lace.damping": "1,2,3"}, steps=10, out=out, progress=count, workers=1
    )
    assert sorted(ran) == [1, 2, 3] and first.num_rows == 3
    ran.clear()
    second = sweep(
        "shoelace",
        {"bodies.lace.damping": "1,2,3,4,5"},
        steps=10,
        out=out,
        progress=count,
        workers=1,
    )
    assert sorted(ran) == [4, 5]  # 3 skipped, 2 ran
    assert second.num_rows == 5
    # the skipped rows are the first sweep's rows, wall time included (they did not run again)
    assert _rows(second)[:3] == _rows(first)
    ran.clear()
    third = sweep(
        "shoelace",
        {"bodies.lace.damping": "1,2,3,4,5"},
        steps=10,
        out=out,
        progress=count,
        workers=1,
    )
    assert ran == [] and third.equals(second)
    # another run length is another run
    sweep("shoelace", {"bodies.lace.damping": "1"}, steps=11, out=out, progress=count, workers=1)
    assert ran == [1]
    # a run whose worker was lost is run again
    t = pq.read_table(out)
    status = t.column("status").to_pylist()
    status[1] = "lost"
    t = t.set_column(t.column_names.index("status"), "status", pa.array(status))
    write_table(t, out)
    ran.clear()
    sweep(
        "shoelace",
        {"bodies.lace.damping": "1,2,3,4,5"},
        steps=10,
        out=out,
        progress=count,
        workers=1,
    )
    assert ran == [2]
    assert pq.read_table(out).num_rows == 6
    # a file that is not a sweep table is refused, not overwritten
    other = tmp_path / "other.parquet"
    pq.write_table(pa.table({"x": [1]}), other)
    with pytest.raises(ValueError, match="not a slidespline sweep table"):
        sweep("shoelace", {"bodies.lace.damping": "1"}, steps=1, out=other)
    assert pq.read_table(other).column_names == ["x"]


def test_rows_the_file_cannot_take_are_kept_beside_it(tmp_path):
    out = tmp_path / "r.parquet"
    sweep("shoelace", {"world.linear_solver": "1,2"}, steps=0, out=out, workers=1)  # failed rows
    with pytest.raises(SweepError, match="cannot append these runs") as e:
        sweep("shoelace", {"world.linear_solver": "auto,band"}, steps=0, out=out, workers=1)
    (side,) = tmp_path.glob("r.new-*.parquet")
    assert str(side) in str(e.value)
    assert pq.read_table(side).column("world.linear_solver").to_pylist() == ["auto", "band"]
    assert pq.read_table(out).column("world.linear_solver").to_pylist() == [1, 2]  # untouched


def test_record_keeps_each_runs_time_series(tmp_path):
    out = tmp_path / "r.parquet"
    t = sweep(
        "shoelace",
        {"bodies.lace.damping": "1,2"},
        steps=STEPS,
        out=out,
        record=True,
        record_rate=100.0,
        workers=1,
    )
    rdir = records_dir(out)
    assert rdir == tmp_path / "r.records"
    for r in _rows(t):
        path = rdir / f"{r['run_id']}.npz"
        assert r["record"] == f"r.records/{r['run_id']}.npz"
        rec = load_record(path)
        # 100 Hz at dt = 1e-3: every 10 steps, 0..40 -> 5 frames
        # (the engine's clock sums dt: round-off only)
        assert_close(rec["time"], [0.0, 0.01, 0.02, 0.03, 0.04], ROUNDOFF, "frame times")
        assert rec["energy"][-1] == r["energy"] and rec["max_residual"][-1] == r["max_residual"]
        assert rec["free"][-1, 0] == r["free.eyelet1.s"]
    assert len(list(rdir.glob("*.npz"))) == 2


def test_an_interrupted_sweep_resumes_from_its_checkpoint(tmp_path, monkeypatch):
    import slidespline.sweep as sw

    monkeypatch.setattr(sw, "CHECKPOINT_SECONDS", 0.0)  # write after every run
    out = tmp_path / "r.parquet"
    seen = []

    def stop_after_two(row, done, total):
        seen.append(pq.read_table(out).num_rows if out.exists() else 0)
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(
            "shoelace",
            {"bodies.lace.damping": "1,2,3,4"},
            steps=5,
            out=out,
            workers=1,
            progress=stop_after_two,
        )
    assert seen == [0, 1]  # the first run was on disk before the second finished
    assert pq.read_table(out).num_rows == 2  # written when interrupted
    ran = []
    t = sweep(
        "shoelace",
        {"bodies.lace.damping": "1,2,3,4"},
        steps=5,
        out=out,
        workers=1,
        progress=lambda row, done, total: ran.append(row["bodies.lace.damping"]),
    )
    assert len(ran) == 2 and t.num_rows == 4
    assert sorted(t.column("bodies.lace.damping").to_pylist()) == [1, 2, 3, 4]


# --------------------------------------------------------------------------------------------
# backends


def test_a_run_that_kills_its_worker_is_a_lost_row_and_the_others_finish():
    from slidespline.sweep.backends import _local
    from sweep_worker import die_on_b  # a small module: what a spawned worker imports

    tasks = [{"run_id": r} for r in "abcd"]
    rows = {r["run_id"]: r for r in _local(tasks, "", 2, fn=die_on_b)}
    assert sorted(rows) == ["a", "b", "c", "d"]
    assert rows["b"]["status"] == "lost" and "worker process died" in rows["b"]["error"]
    assert all(rows[k]["status"] == "ok" for k in "acd")


def test_local_and_a_dask_cluster_give_identical_tables():
    params = {"bodies.lace.damping": "1,-1", "world.timestep": "uniform(5e-4,1e-3)"}
    kw = dict(samples=3, seed=11, steps=STEPS, outcomes=["constraints.eyelet3.force"])
    local = sweep("shoelace", params, workers=2, **kw)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        remote = sweep("shoelace", params, backend="dask", address=cluster.scheduler_address, **kw)
        with distributed.Client(cluster) as client:
            workers = {w["id"] for w in client.scheduler_info()["workers"].values()}
    assert len(workers) == 2
    assert local.num_rows == remote.num_rows == 6
    assert local.column("status").to_pylist() == ["ok"] * 3 + ["failed"] * 3
    assert _without_wall_time(local).equals(_without_wall_time(remote))
    # the same again, locally on one worker: the table does not depend on how runs are spread
    one = sweep("shoelace", params, workers=1, **kw)
    assert _without_wall_time(one).equals(_without_wall_time(local))


# --------------------------------------------------------------------------------------------
# command line and plot


def test_cli_sweep_resume_and_plot(tmp_path, capsys):
    from PIL import Image
    from slidespline.cli import main

    out = tmp_path / "r.parquet"
    args = ["sweep", "shoelace", "--set", "bodies.lace.damping=0.5:3:3", "--steps", "10"]
    args += ["--out", str(out), "--workers", "1", "-q", "--outcome", "constraints.eyelet1.force"]
    assert main(args) == 0
    assert "3 runs (3 ok); 3 ran now, 0 were already in the file" in capsys.readouterr().out
    args[3] = "bodies.lace.damping=0.5:3:3,"  # invalid list: nothing runs
    assert main(args) == 2
    assert "--set bodies.lace.damping" in capsys.readouterr().err
    args[3] = "bodies.lace.damping=0.5,1.75,3,-1"
    assert main(args) == 0
    msg = capsys.readouterr().out
    assert "4 runs (3 ok, 1 failed); 1 ran now, 3 were already in the file" in msg
    png = tmp_path / "f.png"
    assert main(["plot", str(out), "--y", "constraints.eyelet1.force", "--out", str(png)]) == 0
    img = np.asarray(Image.open(png).convert("L"))
    assert img.shape[0] > 300 and img.shape[1] > 500
    assert (img < 128).sum() > 2000  # axes, labels, the curve: not a blank picture
    assert main(["plot", str(out), "--x", "bodies.lace.damping", "--y", "nope"]) == 2
    assert "no such column" in capsys.readouterr().err
    assert main(["sweep", "shoelace", "--set", "bodies.lace.dampin=1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "did you mean 'bodies.lace.damping'" in err
    assert main(["sweep", "shoelace", "--keys"]) == 0
    assert "bodies.lace.stretch_stiffness" in capsys.readouterr().out
