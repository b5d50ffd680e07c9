"""The friction state of a sliding point is part of the world's state (issue 10, session 4).

Regression tests for "The friction state is not saved": a ring slipping when the world was
saved reloaded stuck, with the last step's normal force ``f_n`` (which a slipping ring's
Coulomb force ``μ f_n`` uses) lost, so the continuation drifted (7e-4 m over 200 steps in
``cable-routing``). Now each constraint with friction or a drive saves ``slide_state``
(stuck, slip direction, ``f_n``, ``f_t``, broke) and a reload continues bit for bit;
the divergence guard's rollback restores it with the rest of the state.

Every trajectory is compared with ``np.array_equal``: a reload must continue bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss
import tomllib

STEPS_AFTER = 200


def slipping_rope(integrator: str):
    """A rope under gravity through a ring with friction 0.1 at s = 0.4, its start fixed:
    gravity draws it through the ring, which slips (tests/test_friction.py's pendulum)."""
    pts = np.zeros((12, 3))
    pts[:, 0] = np.linspace(0.0, 1.0, 12)
    pts[:, 2] = -0.3 * pts[:, 0] ** 2
    h = 1e-3 if integrator == "implicit" else 2e-4
    w = ss.World(timestep=h, integrator=integrator)
    c = w.add_curve(ss.bspline(pts), density=0.05, stretch_stiffness=1e3, damping=0.5)
    w.add(ss.FixedPoint(c, s=0.0))
    ring = w.add(ss.SlidingPoint(c, s=0.4, friction=0.1))
    w.step(150)
    assert ring.stuck == [False], "the ring slips at the save"
    assert ring.normal_force[0] > 0.0 and ring.free_velocities[0] != 0.0
    return w, c, ring


def _run(world: ss.World, curve, ring, steps: int) -> tuple:
    world.step(steps)
    return np.array(curve.control_points), ring.s, ring.free_velocities[0], ring.friction_state


def _saved_part(state: dict) -> dict:
    """What a scene file's ``slide_state`` keeps of :attr:`friction_state` (not the read-out of
    the last step's known force, ``applied``)."""
    return {k: v for k, v in state.items() if k != "applied"}


def _without_friction_state(text: str) -> str:
    """The saved text without its ``[constraints.slide_state]`` tables (an older file)."""
    out, skip = [], False
    for line in text.splitlines():
        if line.startswith("["):
            skip = line.strip() == "[constraints.slide_state]"
        if not skip:
            out.append(line)
    return "\n".join(out) + "\n"


def _friction_table(text: str) -> str:
    """The ``[constraints.slide_state]`` table of a saved text (one ring)."""
    i = text.index("[constraints.slide_state]")
    return text[i : text.index("\n\n", i)]


@pytest.mark.parametrize("integrator", ["explicit", "implicit"])
def test_a_world_saved_while_a_ring_slips_continues_bit_for_bit(integrator, tmp_path):
    """Saved while the ring slips, reloaded: the friction state is the saved one, and the next
    200 steps equal the uninterrupted run's bit for bit (control points, s, ṡ, friction
    state). The same file without ``slide_state`` (as written before it was saved) still
    loads: its ring starts slipping in the direction of its ṡ with f_n = 0 (no friction in
    the first step), and that continuation differs — the bug this test guards."""
    w, c, ring = slipping_rope(integrator)
    path = ss.save_scene(w, tmp_path / "slip.toml")
    saved = ring.friction_state
    text = path.read_text()
    assert "slide_state" in text
    w2 = ss.load_scene(path).world
    c2, ring2 = w2.bodies[0], w2.constraints[1]
    assert _saved_part(ring2.friction_state) == _saved_part(saved)
    a = _run(w, c, ring, STEPS_AFTER)
    b = _run(w2, c2, ring2, STEPS_AFTER)
    assert np.array_equal(a[0], b[0]), "control points after 200 steps"
    assert a[1:] == b[1:], "s, ṡ and the friction state after 200 steps"

    # an old file: no slide_state key
    old = _without_friction_state(text)
    assert "slide_state" not in old
    assert tomllib.loads(old)["constraints"] == [
        {k: v for k, v in c.items() if k != "slide_state"}
        for c in tomllib.loads(text)["constraints"]
    ]
    (tmp_path / "old.toml").write_text(old)
    w3 = ss.load_scene(tmp_path / "old.toml").world
    ring3 = w3.constraints[1]
    st = ring3.friction_state
    assert st["stuck"] == [False] and st["normal"] == [0.0]
    assert st["dir"] == [float(np.sign(saved["dir"][0]))]
    d = _run(w3, w3.bodies[0], ring3, STEPS_AFTER)
    assert not np.array_equal(a[0], d[0]), "without the friction state the run differs"


def test_a_bad_saved_friction_state_names_its_key(tmp_path):
    """A saved friction state the engine refuses is reported at its key, world not built."""
    w, _, _ = slipping_rope("explicit")
    text = ss.save_scene(w, tmp_path / "w.toml").read_text()
    table = _friction_table(text)
    normal = next(x for x in table.splitlines() if x.startswith("normal"))
    direction = next(x for x in table.splitlines() if x.startswith("dir"))
    for bad, key in (
        (table.replace(normal, "normal = [-1.0]"), "slide_state.normal"),
        (table.replace(direction, "dir = [0.5]"), "slide_state.dir"),
        (table.replace(direction, "dir = [1.0, 1.0]"), "slide_state.dir"),
        (table.replace("stuck = [", "stuck = [true, "), "slide_state"),
    ):
        (tmp_path / "bad.toml").write_text(text.replace(table, bad))
        with pytest.raises(ValueError) as err:
            ss.load_scene(tmp_path / "bad.toml")
        assert key in str(err.value), str(err.value)


def test_the_guard_rollback_puts_back_the_friction_state():
    """A slipping ring, then a time step 1.5× beyond the explicit limit: the guard raises and
    rolls the world back to its last good state; the friction state (stuck/slip, slip
    direction, f_n, f_t) is the one the world had at that time, recorded step by step."""
    w, c, ring = slipping_rope("explicit")
    w._core.timestep_check = False
    h = w.timestep
    record = {}
    w.timestep = 1.5 * w._core.stable_timestep()
    h = w.timestep
    with pytest.raises(ss.DivergenceError):
        for _ in range(20_000):
            w.step(1)
            record[round(w.time / h)] = (ring.friction_state, np.array(c.control_points))
    k = round(w.time / h)
    assert k in record, "rolled back to a state the run went through"
    state, q = record[k]
    assert np.array_equal(np.array(c.control_points), q)
    assert ring.friction_state == state
    last = record[max(record)][0]
    assert last != state, "the friction state changed between the good state and the blow-up"
