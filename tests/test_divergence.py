"""Issue 9 §2: numerical blow-ups are caught where they start (``crates/slidespline/src/guard.rs``).

Each test is named after a finding of the issue:

* the shipped shoelace with ``damping = 0`` exploded at t ≈ 2.6 s and ``slidespline run``
  exited 0;
* ``World(timestep=1e3)`` was accepted (now refused; a step beyond the bodies' explicit limit
  warns when it is set);
* at the stability edge 9 of 24 rope configurations ran 10 000 steps unflagged, the others
  raised 300–2 700 steps after the onset, rolled back to a state around 1e154 m with
  ``energy()`` NaN.

The references are independent of the engine: the explicit limit ``h = 2/ω_max`` from a dense
generalised eigen-solve of the stiffness and mass written here with NumPy/SciPy
(``tests/reference.py``'s Gram matrices and the springs' Hessian at rest), and the onset of a
blow-up from the energy of an unguarded run of the same world.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import slidespline as ss
import tolerance as T
from reference import CurveModel, span_samples
from slidespline import (
    DivergenceError,  # the package's export (a RuntimeError)
    cli,
)
from slidespline.scene import load_scene

G = 9.81
HINT = re.compile(
    r"largest stable explicit step for the current stiffness and mass ~ ([0-9.e+-]+) s"
)


# --------------------------------------------------------------------------------------------
# references


def dense_limit_variational(n: int, mass: float, stretch: float, bend: float = 0.0) -> float:
    """``2/ω_max`` of ``K = α K1 + β K2`` against ``M = m G0`` (tests/reference.py's Gram
    matrices, the same on x, y and z)."""
    model = CurveModel(n=n, mass=mass, stretch=stretch, bend=bend, gravity=(0, 0, 0))
    w2 = scipy.linalg.eigh(model.K, model.M, eigvals_only=True).max()
    return 2.0 / np.sqrt(w2)


def dense_limit_springs(points: np.ndarray, mass: float, stretch: float, samples: int) -> float:
    """``2/ω_max`` of the discrete stretch springs at rest: each spring between samples
    ``P(s_a)``, ``P(s_b)`` of direction ``u`` has the Hessian ``k (W_b − W_a)ᵀ (u uᵀ) (W_b − W_a)``
    at its rest length (3n × 3n), against ``M ⊗ I₃``."""
    n = len(points)
    model = CurveModel(n=n, mass=mass, gravity=(0, 0, 0))
    w = model.basis.values(span_samples(model.basis, samples))  # (K, n)
    p = w @ points
    k3 = np.zeros((3 * n, 3 * n))
    for a in range(len(w) - 1):
        u = p[a + 1] - p[a]
        u /= np.linalg.norm(u)
        dw = w[a + 1] - w[a]
        k3 += stretch * np.kron(np.outer(dw, dw), np.outer(u, u))
    m3 = np.kron(model.M, np.eye(3))
    w2 = scipy.linalg.eigh(k3, m3, eigvals_only=True).max()
    return 2.0 / np.sqrt(w2)


def rope_points(n: int, length: float = 1.0) -> np.ndarray:
    return np.linspace([0.0, 0.0, 0.0], [length, 0.0, 0.0], n)


# --------------------------------------------------------------------------------------------
# the stable step estimate (the hint)


@pytest.mark.parametrize("n", [8, 20, 60])
def test_stable_timestep_matches_the_dense_eigenvalue_variational(n):
    """The engine's ``2/ω_max`` (power iteration on finite differences of the forces) vs the
    dense generalised eigenvalue of ``α K1`` and ``m G0``; the implicit step treats ``α K1``
    implicitly, so it has no bound from it (infinite)."""
    mass, alpha = 0.2, 50.0
    w = ss.World(timestep=1e-6, gravity=(0, 0, 0))
    w.add_curve(ss.bspline(rope_points(n)), mass=mass, stretch=alpha)
    ref = dense_limit_variational(n, mass, alpha)
    T.assert_close(
        w._core.stable_timestep("explicit"), ref, T.STABLE_STEP_REL, "2/omega_max", relative=True
    )
    assert w._core.stable_timestep("implicit") == np.inf


def test_stable_timestep_matches_the_dense_eigenvalue_springs():
    """The discrete springs bound the explicit step by their ``2/ω_max`` (dense Hessian at
    rest, written here); the implicit step linearises them (their projected Hessian, issue 14),
    so it reports no bound from them."""
    n, mass, k, samples = 16, 0.1, 40.0, 3
    pts = rope_points(n, 0.5)
    w = ss.World(timestep=1e-6, gravity=(0, 0, 0), integrator="explicit")
    w.add_curve(ss.bspline(pts), mass=mass, springs=ss.Springs(stretch=k, samples=samples))
    ref = dense_limit_springs(pts, mass, k, samples)
    T.assert_close(w._core.stable_timestep(), ref, T.STABLE_STEP_REL, "2/omega_max", relative=True)
    assert w._core.stable_timestep("implicit") == np.inf


def diverging_rope(stretch: float, factor: float = 1.5):
    """A rope with springs ``stretch``, fixed at one end, stepped at ``factor`` times its
    explicit limit (set-time warning off: this world is meant to diverge)."""
    n, mass = 12, 0.1
    w = ss.World(timestep=1e-6, gravity=(0, 0, -G), integrator="explicit")
    w._core.timestep_check = False
    c = w.add_curve(ss.bspline(rope_points(n)), mass=mass, springs=ss.Springs(stretch=stretch))
    w.add(ss.FixedPoint(c, 0.0))
    h = factor * w._core.stable_timestep()
    w.timestep = h
    return w, h


def test_the_hint_halves_when_the_stiffness_quadruples():
    """The error's hint is the explicit limit for the current stiffness and mass, ∝ √(m/k):
    quadrupling the springs' stiffness halves it (to the power iteration's precision at two
    different states: the rolled-back states differ)."""
    hints = []
    for k in (40.0, 160.0):
        w, _ = diverging_rope(k)
        with pytest.raises(RuntimeError) as err:  # DivergenceError, or non-finite: both hint
            w.step(10_000)
        hints.append(float(HINT.search(str(err.value)).group(1)))
    T.assert_close(hints[1] / hints[0], 0.5, T.HINT_SCALING_REL, "hint(4k)/hint(k)", relative=True)


# --------------------------------------------------------------------------------------------
# the time step at set time


def test_world_timestep_1e3_is_refused():
    with pytest.raises(
        ValueError, match=r"timestep: 1e\+?0?3 s is above the largest accepted step"
    ):
        ss.World(timestep=1e3)


def test_a_timestep_beyond_the_explicit_limit_is_flagged_at_set_time():
    """Adding a body, the ``timestep`` setter and the ``integrator`` setter all check the step
    against the bodies' ``2/ω_max`` and warn, naming ``timestep`` (a warning, not an error: a
    test of one step or a study of the limit may need such a step; the divergence guard then
    catches the blow-up where it starts). Below the limit, and with the implicit integrator
    where ``α K1`` is implicit, nothing is said."""
    n, mass, alpha = 10, 0.2, 50.0
    ref = dense_limit_variational(n, mass, alpha)
    shape = ss.bspline(rope_points(n))

    w = ss.World(timestep=1.5 * ref, gravity=(0, 0, 0), integrator="explicit")
    with pytest.warns(
        RuntimeWarning, match=r"^timestep: .* cannot be stable with integrator='explicit'"
    ):
        w.add_curve(shape, mass=mass, stretch=alpha)

    w = ss.World(timestep=1.5 * ref, gravity=(0, 0, 0), integrator="implicit")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        w.add_curve(shape, mass=mass, stretch=alpha)
    with pytest.warns(RuntimeWarning, match=r"^timestep: .*use timestep <= "):
        w.integrator = "explicit"

    w = ss.World(timestep=0.5 * ref, gravity=(0, 0, 0), integrator="explicit")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        w.add_curve(shape, mass=mass, stretch=alpha)
        w.timestep = 0.95 * ref
    with pytest.warns(RuntimeWarning, match=r"^timestep: "):
        w.timestep = 1.05 * ref


def test_the_implicit_step_has_no_bound_from_the_springs():
    """With springs (linearised by the implicit step since issue 14) an implicit world 1.5×
    beyond the springs' explicit limit is not warned about; the explicit one is."""
    n, mass, k = 16, 0.1, 40.0
    pts = rope_points(n, 0.5)
    ref = dense_limit_springs(pts, mass, k, 3)
    w = ss.World(timestep=1.5 * ref, gravity=(0, 0, 0), integrator="implicit")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        w.add_curve(ss.bspline(pts), mass=mass, springs=ss.Springs(stretch=k))
    with pytest.warns(RuntimeWarning, match=r"^timestep: .*integrator='explicit'"):
        w.integrator = "explicit"


def test_the_shipped_scenes_load_without_a_timestep_warning():
    """The check does not flag the steps the shipped scenes use."""
    from slidespline.scene import list_scenes

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in list_scenes():
            load_scene(name)


# --------------------------------------------------------------------------------------------
# the shoelace without damping


def undamped_shoelace(tmp_path):
    """The issue's scene: the shoelace as shipped before issue 14 (discrete springs, explicit
    step, h = 0.5 ms), with ``damping = 0`` (``tests/issue9_shoelace.toml``)."""
    text = (Path(__file__).parent / "issue9_shoelace.toml").read_text(encoding="utf-8")
    assert "damping = 0.0" in text
    p = tmp_path / "shoelace0.toml"
    p.write_text(text, encoding="utf-8")
    return str(p)


def test_shoelace_without_damping_is_caught_at_the_onset(tmp_path):
    """The undamped shoelace explodes at t ≈ 2.64 s. Unguarded, its energy grows by more than
    ``ONSET_STEP_GROWTH`` per step for three steps in a row for the first time at the onset
    (before it, the hand's work changes it by ~1e-4 of itself per step); guarded, the run
    raises within ``ONSET_LATE_STEPS`` of that step, and the world is back at a state before
    the onset: finite, bounded (the lace's size and speed of the unguarded run before the onset) and
    with a finite energy no larger than the unguarded run's before the onset."""
    path = undamped_shoelace(tmp_path)
    ref = load_scene(path)
    ref.world._core.divergence_check = False
    lace = next(iter(ref.bodies.values()))
    energy, size, speed = [ref.world.energy()], [], []
    for _ in range(int(round(3.0 / ref.world.timestep))):
        ref.advance(steps=1)
        energy.append(ref.world.energy())
        q, v = np.asarray(lace.control_points), np.asarray(lace.velocities)
        size.append(float(np.ptp(q, axis=0).max()))
        speed.append(float(np.abs(v).max()))
    energy = np.array(energy)
    h = ref.world.timestep
    # Searched from t = 1 s: the hand starts at 0.2 s from rest (energy 1e-33 J, round-off),
    # and has pulled for 0.8 s by then (energy 3e-5 J, changing by 1e-4 of itself per step).
    start = int(round(1.0 / h))
    growth = energy[start + 1 :] / energy[start:-1]
    # Sustained: three steps in a row (a ring releasing the lace's end makes single jumps).
    up = growth > T.ONSET_STEP_GROWTH
    onset = start + int(np.argmax(up[:-2] & up[1:-1] & up[2:]))
    assert 2.5 < onset * h < 2.7, onset * h  # the t ≈ 2.6 s
    assert energy[onset + 40] > 1e3 * energy[onset]  # it does explode

    sc = load_scene(path)
    with pytest.raises(DivergenceError) as err:
        sc.advance(duration=3.0)
    msg = str(err.value)
    t_fail = float(re.search(r"\(t = ([0-9.]+) s\)", msg).group(1))
    step_fail = int(round(t_fail / h))
    assert step_fail <= onset + T.ONSET_LATE_STEPS, (step_fail, onset)
    assert "energy" in msg and "integrator='implicit'" in msg
    assert HINT.search(msg)
    # Rolled back to before the onset, to a state of the unguarded run's size.
    n_back = int(round(sc.time / h))
    assert n_back < onset
    lace = next(iter(sc.bodies.values()))
    q, v = np.asarray(lace.control_points), np.asarray(lace.velocities)
    assert np.isfinite(q).all() and np.isfinite(v).all()
    assert np.ptp(q, axis=0).max() <= max(size[:onset]) and np.abs(v).max() <= max(speed[:onset])
    e = sc.world.energy()
    assert np.isfinite(e) and e <= energy[: onset + 1].max()
    T.assert_close(e, energy[n_back], T.ROLLBACK_ENERGY_REL, "energy after rollback", relative=True)


def test_cli_run_of_the_undamped_shoelace_exits_2_with_one_line(tmp_path, capsys):
    """``slidespline run`` of a run that diverges: status 2, and the error is the last line on
    stderr, one line, after any progress line."""
    code = cli.main(["run", undamped_shoelace(tmp_path), "--duration", "3"])
    out, err = capsys.readouterr()
    assert code == 2, (code, out, err)
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("slidespline: error: simulation failed at t = "), err
    assert "diverged" in last and "energy" in last and "largest stable explicit step" in last
    assert out == ""  # no summary line claiming a finished run


# --------------------------------------------------------------------------------------------
# the stability edge


EDGE_FACTORS = (0.3, 0.4, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8, 0.9, 1.0, 1.2, 1.6)
EDGE_STEPS = 10_000


def edge_rope(integrator: str, factor: float, guard: bool):
    """An undamped rope with springs, fixed at one end, released horizontally under gravity,
    stepped at ``factor`` times its explicit limit (the same step for both integrators; the
    implicit one linearises the springs since issue 14, so it has no limit there)."""
    n, mass, k = 12, 0.05, 60.0
    w = ss.World(timestep=1e-6, gravity=(0, 0, -G), integrator=integrator)
    w._core.timestep_check = False
    w._core.divergence_check = guard
    c = w.add_curve(ss.bspline(rope_points(n)), mass=mass, springs=ss.Springs(stretch=k))
    w.add(ss.FixedPoint(c, 0.0))
    w.timestep = factor * w._core.stable_timestep("explicit")
    return w, c, mass * G * 1.0  # energy scale m g L


def unguarded_onset(integrator: str, factor: float):
    """Step of the onset in an unguarded run (the first step at which the energy exceeds its
    initial value by ``EDGE_ONSET_FRACTION`` of m g L; None if it never does) and the largest
    size before it."""
    w, c, scale = edge_rope(integrator, factor, guard=False)
    e0 = w.energy()
    for k in range(EDGE_STEPS // 10):
        try:
            w.step(10)
        except RuntimeError:
            return 10 * k, None  # non-finite within these 10 steps
        if not w.energy() - e0 <= T.EDGE_ONSET_FRACTION * scale:
            return 10 * k, None
    return None, None


@pytest.mark.parametrize("integrator", ["explicit", "implicit"])
def test_stability_edge_sweep_every_blow_up_raised_near_its_onset(integrator):
    """12 step sizes around the explicit limit per integrator (24 rope configurations): every
    one that diverges unguarded raises a DivergenceError within ``ONSET_LATE_STEPS`` of its
    onset when the step is at or above the rest-state limit (fast growth), within
    ``EDGE_LATE_STEPS`` below it (slow growth: the swing's tension lowers the limit) (+ the
    10-step sampling of the reference) and is rolled back to a finite state of the rope's size
    with a finite energy; none that stays bounded unguarded is flagged in 10 000 steps. The
    implicit step (springs linearised) stays bounded at all 12 and is never flagged."""
    diverged, stable = [], []
    for f in EDGE_FACTORS:
        onset, _ = unguarded_onset(integrator, f)
        w, c, scale = edge_rope(integrator, f, guard=True)
        try:
            w.step(EDGE_STEPS)
            raised = None
        except DivergenceError as e:
            raised = int(
                round(float(re.search(r"\(t = ([0-9.e+-]+) s\)", str(e)).group(1)) / w.timestep)
            )
        except RuntimeError as e:  # a non-finite step also rolls back to the last good state
            raised = int(re.search(r"step (\d+) of", str(e)).group(1))
        if onset is None:
            stable.append(f)
            assert raised is None, f"factor {f}: a bounded run was flagged at step {raised}"
            continue
        diverged.append(f)
        print(f"{integrator} factor {f}: onset {onset}, raised at {raised}")
        assert raised is not None, f"factor {f}: diverged at step {onset} unguarded, never raised"
        late = T.ONSET_LATE_STEPS if f >= 1.0 else T.EDGE_LATE_STEPS
        assert raised <= onset + 10 + late, (f, raised, onset)
        q = np.asarray(c.control_points)
        assert np.isfinite(q).all() and np.abs(q).max() < T.EDGE_ROLLBACK_SIZE
        e = w.energy()
        assert np.isfinite(e) and abs(e) < scale, (f, e)
    if integrator == "implicit":
        # The springs are linearised (issue 14): no step of the sweep diverges, none is flagged.
        assert not diverged, diverged
        return
    # The sweep straddles the edge: both kinds occur.
    assert diverged and stable, (diverged, stable)
    assert max(stable) < min(diverged), (stable, diverged)
