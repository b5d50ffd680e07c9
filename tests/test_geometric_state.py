"""The implicit step's state is complete (issue 14, session 4): the sliding points' geometric
stiffness ``h^2 max(0, -lambda . P''(s))`` (integrator/implicit/geometric.rs) is linearised
about the LAST step's constraint force, so that force is part of the world's state: a
snapshot holds it (``World.snapshot``/``restore``), a scene file holds it (each constraint's
``last_force``), and the step solves its system once (session 3 took lambda from two extra
predictor solves of the same step: three solves, 21-23 us instead of 9-10 on the
shoelace-like step; bench/RESULTS.md).

The state is complete in two more ways (regressions of session 3's findings): a snapshot
holds the contacts' warm start, and the friction stick/slip state of the sliding points (the
divergence guard's rollback restores a snapshot; Rust test
``integrator::implicit::tests::restore_puts_back_the_friction_stick_slip_state``).

Every trajectory here is compared with ``np.array_equal``: a reload must continue bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss
import tolerance as tol

PULL = 0.054  # m: the shoelace hand's drag of the finding (viewer, issue 11)
SPEED = 1.0  # m/s: the ramp of tests/test_implicit.py::test_shoelace_hand_pulled_fast...
H = 1e-3  # s: the shipped shoelace's time step
SAVED_AT = 30  # steps into the ramp: the eyelets push hard (the hand still moving)
AFTER = 40  # steps compared after the save


def _target(t0, k):
    return t0 + [min(PULL, SPEED * H * (k + 1)), 0.0, 0.0]


def _run(sc, t0, k0: int, steps: int) -> np.ndarray:
    """Steps ``k0 .. k0 + steps`` of the ramp; the control points and free parameters after
    each step, one row per step."""
    w, hand = sc.world, sc.objects["hand"]
    rows = []
    for k in range(k0, k0 + steps):
        hand.target = _target(t0, k)
        w.step(1)
        q = [b.control_points.ravel() for b in w.bodies]
        s = [np.asarray(getattr(c, "free_parameters", []), dtype=float) for c in w.constraints]
        rows.append(np.concatenate(q + s))
    return np.array(rows)


def _pulled():
    """The shipped shoelace, its hand ramped for SAVED_AT steps."""
    sc = ss.load_scene("shoelace")
    t0 = np.array(sc.objects["hand"].target, dtype=float)
    _run(sc, t0, 0, SAVED_AT)
    assert sc.world.integrator == "implicit" and sc.world.solver == "epsilon"
    eyelets = [sc.objects[f"eyelet{k}"] for k in range(1, 7)]
    assert max(np.linalg.norm(e.force) for e in eyelets) > 1.0, "the eyelets push (N)"
    return sc, t0


def test_snapshot_restore_continues_bit_for_bit_while_pulled():
    sc, t0 = _pulled()
    snap = sc.world.snapshot()
    first = _run(sc, t0, SAVED_AT, AFTER)
    sc.world.restore(snap)
    again = _run(sc, t0, SAVED_AT, AFTER)
    assert np.array_equal(first, again), f"max |diff| {np.max(np.abs(first - again)):.3e}"


def test_scene_file_continues_bit_for_bit_while_pulled(tmp_path):
    sc, t0 = _pulled()
    path = ss.save_scene(sc, tmp_path / "pulled.toml")
    assert "last_force = [" in path.read_text()
    sc2 = ss.load_scene(path)
    for name, c in sc.constraints.items():
        assert np.array_equal(sc2.constraints[name].force, c.force), f"{name}: force after reload"
    first = _run(sc, t0, SAVED_AT, AFTER)
    again = _run(sc2, t0, SAVED_AT, AFTER)
    assert np.array_equal(first, again), f"max |diff| {np.max(np.abs(first - again)):.3e}"


def test_a_file_without_last_force_loads_and_continues(tmp_path):
    """A scene file saved before the force was kept still loads; its constraints start with no
    force, so the first step after the load takes lambda from one predictor solve of that step
    (the term off for it instead, k = 0, made this run diverge two steps after the load:
    measured, DivergenceError at t = 32 ms). It then continues the pull with the eyelets held
    as the uninterrupted run holds them (tests/test_implicit.py's PULL_RESIDUAL)."""
    sc, t0 = _pulled()
    text = ss.save_scene(sc, tmp_path / "new.toml").read_text()
    old = "\n".join(ln for ln in text.splitlines() if not ln.startswith("last_force = "))
    assert "last_force" not in old and old != text
    (tmp_path / "old.toml").write_text(old)
    sc_old = ss.load_scene(tmp_path / "old.toml")
    assert all(not np.any(c.force) for c in sc_old.constraints.values())
    eyelets = [sc_old.objects[f"eyelet{k}"] for k in range(2, 7)]
    hand = sc_old.objects["hand"]
    worst = 0.0
    for k in range(SAVED_AT, SAVED_AT + AFTER):
        hand.target = _target(t0, k)
        sc_old.world.step(1)
        worst = max([worst] + [e.residual for e in eyelets])
    assert all(e.active for e in eyelets), "an eyelet of 2-6 let the lace go"
    tol.assert_less(worst, tol.PULL_RESIDUAL, "eyelets 2-6 residual after the old file's load")


@pytest.mark.parametrize(
    ("value", "message"),
    [("[1.0, 2.0]", "expected at least 3 numbers"), ('[1.0, 2.0, "x"]', "expected a number")],
)
def test_a_bad_last_force_names_its_key(tmp_path, value, message):
    sc, _ = _pulled()
    text = ss.save_scene(sc, tmp_path / "w.toml").read_text()
    lines = text.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("last_force = "))
    lines[k] = f"last_force = {value}"
    (tmp_path / "bad.toml").write_text("\n".join(lines))
    with pytest.raises(ss.SceneError, match=r"constraints\[\d+\]\.last_force.*" + message):
        ss.load_scene(tmp_path / "bad.toml")


def test_the_engine_refuses_a_force_that_is_not_finite():
    sc, _ = _pulled()
    c = sc.objects["eyelet3"]
    before = c.force.copy()
    with pytest.raises(ValueError, match="last_force"):
        sc.world._core.set_last_force(c._id, [float("nan"), 0.0, 0.0])
    assert np.array_equal(c.force, before)


def test_an_obstacle_out_of_reach_keeps_the_geometric_stiffness():
    """Regression (session 3 kept the term off in any world with an obstacle, because its
    predictor solves would have moved the contacts' active set; without the term the ramp
    diverged at step 24, bench/RESULTS.md): with an obstacle that nothing touches the pulled
    shoelace runs exactly as without it. The obstacle joins after the first step (that step's
    predictor solve, for the forces a fresh world lacks, is not taken with obstacles)."""
    sc = ss.load_scene("shoelace")
    t0 = np.array(sc.objects["hand"].target, dtype=float)
    plain = _run(sc, t0, 0, 2 * SAVED_AT)
    sc2 = ss.load_scene("shoelace")
    first = _run(sc2, t0, 0, 1)
    plane = sc2.world.add(ss.Plane(point=(0.0, 0.0, -10.0), normal=(0.0, 0.0, 1.0)))
    with_plane = np.vstack([first, _run(sc2, t0, 1, 2 * SAVED_AT - 1)])
    assert plane.contacts == []
    assert np.array_equal(plain, with_plane), f"max |diff| {np.max(np.abs(plain - with_plane))}"


@pytest.mark.parametrize("solver", ["epsilon", "exact"])
def test_restore_with_contacts_reproduces_the_run(solver):
    """Regression (state completeness, session 4): ``World.restore`` with contacts did not
    reproduce a run: the contacts' warm start (each candidate's parameter, stick/slip mode and
    slip direction, where the next active-set solve starts) was not in the snapshot. Measured
    before the fix: the 20 steps after a restore differed from the first 20 by 2.0e-5 m
    (epsilon) and 6.5e-5 m (exact). A material rope settled on a plane with friction 0.5."""
    w = ss.World(timestep=1e-3, gravity=(0.0, 0.0, -9.81), integrator="implicit", solver=solver)
    w.linear_solver = "schur"
    pts = np.array([[-0.5 + i / 29, 0.0, 0.012] for i in range(30)])
    rope = w.add_curve(
        ss.bspline(pts),
        density=0.1,
        stretch_stiffness=50.0,
        bend_stiffness=1e-4,
        radius=0.01,
        damping=2.0,
    )
    plane = w.add(ss.Plane(point=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), friction=0.5))
    w.add(ss.SlidingPoint(rope, s=0.1, on_exit="clamp"))
    w.step(400)
    assert len(plane.contacts) >= 10, "the rope lies on the plane"
    snap = w.snapshot()

    def run():
        out = []
        for _ in range(20):
            w.step(1)
            out.append(rope.control_points.copy())
        return np.array(out)

    first = run()
    w.restore(snap)
    again = run()
    assert np.array_equal(first, again), f"max |diff| {np.max(np.abs(first - again)):.3e}"


def _slipping_cable_routing():
    """The shipped cable-routing scene after 250 steps: a friction clip slips with s' = 0 at
    that instant (a reload that infers the state from s' makes it stuck; since session 4's stick
    test the clips' states at a given step differ from the ones this test first used, 300)."""
    sc = ss.load_scene("cable-routing")
    sc.advance(steps=250)
    clips = [sc.objects[f"clip{k}"] for k in range(1, 5)]
    assert any(not c.stuck[0] and c.free_velocities[0] == 0.0 for c in clips)
    return sc, clips


def test_the_friction_state_is_saved_in_scene_files(tmp_path):
    """Regression (issue 10, found on main): a sliding point's stick/slip state was not saved,
    so a clip slipping at the save reloaded stuck and the continuation differed (7e-4 m after
    200 steps). Now each constraint with friction writes ``slide_state``: same states, and the
    next 200 steps agree bit for bit."""
    sc, clips = _slipping_cable_routing()
    path = ss.save_scene(sc, tmp_path / "cable.toml")
    sc2 = ss.load_scene(path)
    clips2 = [sc2.objects[f"clip{k}"] for k in range(1, 5)]
    assert [c.stuck for c in clips2] == [c.stuck for c in clips]
    a, b = [], []
    for _ in range(200):
        sc.world.step(1)
        sc2.world.step(1)
        a.append(np.concatenate([x.control_points.ravel() for x in sc.world.bodies]))
        b.append(np.concatenate([x.control_points.ravel() for x in sc2.world.bodies]))
    assert np.array_equal(np.array(a), np.array(b)), (
        f"max |diff| {np.max(np.abs(np.subtract(a, b)))}"
    )


def test_a_bad_slide_state_names_its_key(tmp_path):
    sc, _ = _slipping_cable_routing()
    text = ss.save_scene(sc, tmp_path / "w.toml").read_text()
    lines = text.splitlines()
    head = lines.index("[constraints.slide_state]")
    k = next(i for i in range(head, len(lines)) if lines[i].startswith("normal = "))
    lines[k] = "normal = [0.0, 1.0]"  # two entries for one free parameter
    (tmp_path / "bad.toml").write_text("\n".join(lines))
    with pytest.raises(ss.SceneError, match=r"constraints\[\d+\]\.slide_state\.normal.*1 entries"):
        ss.load_scene(tmp_path / "bad.toml")
