"""One run of a sweep: the scene text with its overrides, built, stepped, measured.

:func:`run_one` is what a backend's worker calls (a local process or a Dask worker: it needs
slidespline installed, nothing else; the scene travels as text and the record comes back as
bytes, so no file system is shared). It never raises for a run that fails: the scene loader's
or the engine's refusal of a value (``status = "failed"``), the engine's divergence guard
(``"diverged"``, ``slidespline.DivergenceError``) and any other exception are returned as the
row's ``error``, with the outcomes of the last state the engine accepted where a world exists.

Outcomes (column names; all read from the engine, no physics here):

============================= ================================================================
``time``, ``steps``            simulated time reached (s), steps taken
``wall_time``                  seconds for loading, building and stepping this run
``energy``, ``energy.<term>``  ``world.energy()`` and each term of ``world.energies()`` (J)
``max_residual``, ``conflict`` ``world.max_residual`` (active constraints, m), ``world.conflict``
``active.<c>``                 each constraint's active flag
``free.<c>.<p>``               each free parameter (``free.eyelet1.s``, ``free.pin.u``)
``constraints.<c>.force``      ``--outcome``: \\|F\\| and ``.x .y .z`` of ``c.force``, the force
                               the constraint applied in the last step, ``Σ_r λ_r d_r`` (N)
``constraints.<c>.residual``   ``--outcome``: \\|g\\| of the constraint (also when inactive)
``constraints.<c>.conflict``   ``--outcome``: in conflict at the last step
``probes.<p>.force``           ``--outcome``: \\|F\\| and ``.x .y .z`` of the probe's spring force
                               ``k (target - P(s))`` on the body, ``P`` evaluated by the engine
                               (zero when inactive)
``bodies.<b>.length``          ``--outcome``: arc length of a curve (m), the engine's quadrature
============================= ================================================================
"""

from __future__ import annotations

import io
import math
import time as _time
import warnings
from typing import Any

import numpy as np

__all__ = ["run_one", "check_outcome", "OUTCOME_KINDS"]

OUTCOME_KINDS = {
    "constraints": ("force", "residual", "conflict"),
    "probes": ("force",),
    "bodies": ("length",),
}


def check_outcome(spec: dict, name: str) -> tuple[str, str, str]:
    """``(section, object name, quantity)`` of an ``--outcome`` name, or a ValueError naming it
    and the outcomes this scene offers."""
    from .params import SweepError

    valid = outcome_names(spec)
    if name not in valid:
        raise SweepError(
            f"--outcome {name!r}: not an outcome of this scene; valid: " + ", ".join(valid)
        )
    section, rest = name.split(".", 1)
    obj, qty = rest.rsplit(".", 1)
    return section, obj, qty


def outcome_names(spec: dict) -> list[str]:
    from ..scene.body_schema import SURFACE_KINDS

    out = []
    for c in spec["constraints"]:
        out += [f"constraints.{c['name']}.{q}" for q in OUTCOME_KINDS["constraints"]]
    for p in spec["probes"]:
        out.append(f"probes.{p['name']}.force")
    for b in spec["bodies"]:
        if b["kind"] not in SURFACE_KINDS:
            out.append(f"bodies.{b['name']}.length")
    return out


def _build(task: dict, text: str):
    """The scene of this run: the text's document with the overrides, validated and built."""
    from ..scene.checker import SceneError, _Checker
    from ..scene.io import _parse
    from ..scene.schema import _validate
    from ..scene.script import Scene
    from .params import apply_overrides

    source = task["source"]
    doc = _parse(text, source)
    base = _validate(doc, _Checker(source))
    try:
        doc = apply_overrides(doc, base, task["overrides"])
    except ValueError as e:
        raise SceneError(str(e)) from None
    spec = _validate(doc, _Checker(source))
    if not spec["scene"].get("name"):
        spec["scene"]["name"] = task["name"]
    return Scene(spec, source)


def _steps(sc, task: dict) -> int:
    dt = float(sc.world.timestep)
    if task.get("steps") is not None:
        return int(task["steps"])
    dur = task.get("duration")
    if dur is None:
        dur = max(0.0, sc.duration - sc.time)
    n = dur / dt
    if not math.isfinite(n) or n > 1e12:
        raise ValueError(f"duration: {dur:g} s is more than 1e12 steps of {dt:g} s")
    return int(round(n))


def _outcomes(sc, row: dict, extra: list) -> None:
    w = sc.world
    row["time"] = float(sc.time)
    row["energy"] = float(w.energy())
    for k, v in dict(w.energies()).items():
        row[f"energy.{k}"] = float(v)
    row["max_residual"] = float(w.max_residual)
    row["conflict"] = bool(w.conflict)
    for name, h in sc.constraints.items():
        row[f"active.{name}"] = bool(h.active)
    for name, v in sc.free_parameters().items():
        row[f"free.{name}"] = float(v)
    for name in extra:
        section, obj, qty = name.split(".", 1)[0], *name.split(".", 1)[1].rsplit(".", 1)
        if section == "constraints":
            h = sc.objects[obj]
            if qty == "force":
                _vector(row, name, h.force)
            elif qty == "residual":
                row[name] = float(h.residual)
            else:
                row[name] = bool(h.conflict)
        elif section == "probes":
            _vector(row, name, _probe_force(sc.objects[obj]))
        else:
            row[name] = float(sc.bodies[obj].length())


def _vector(row: dict, name: str, v) -> None:
    v = np.asarray(v, dtype=float).reshape(3)
    row[name] = float(np.linalg.norm(v))
    for k, axis in enumerate("xyz"):
        row[f"{name}.{axis}"] = float(v[k])


def _probe_force(p) -> np.ndarray:
    """The probe's spring force on its body, ``k (target - P)``: a zero-rest-length spring of
    stiffness ``k`` (N/m) whose energy is ``k |target - P|^2 / 2`` (the engine's ``probe``
    energy term); ``P`` is the engine's evaluation at the probe's ``s`` (``uv``)."""
    if not p.active or p.target is None:
        return np.zeros(3)
    at = p.uv if p.uv is not None else p.s
    point = np.asarray(p.curve.evaluate(at), dtype=float).reshape(-1)[:3]
    return float(p.stiffness) * (np.asarray(p.target, dtype=float) - point)


def run_one(task: dict, text: str) -> dict[str, Any]:
    """Run one parameter set (``task``: id, overrides, run length, outcomes, record) of the
    scene ``text``; returns its row (and ``"_record"``: NPZ bytes when asked; ``warnings``: the
    warnings the run raised, joined)."""
    row: dict[str, Any] = {"run_id": task["run_id"], "status": "ok", "diverged": False}
    row["error"] = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _run(task, text, row)
    if caught:  # the engine's time-step warning, ...: kept with the run, not printed by a worker
        row["warnings"] = "; ".join(dict.fromkeys(str(w.message) for w in caught))
    return row


def _run(task: dict, text: str, row: dict) -> None:
    from .._core import DivergenceError

    t0 = _time.perf_counter()
    sc = None
    done = 0
    recorder = None
    t_start = 0.0
    try:
        sc = _build(task, text)
        t_start = sc.time
        steps = _steps(sc, task)
        if task.get("record_rate"):
            from ..record import Recorder

            recorder = Recorder(sc)
            every = max(1, int(round(1.0 / (task["record_rate"] * float(sc.world.timestep)))))
            recorder(sc)
            done = sc.advance(steps=steps, callback=recorder, every=every)
        else:
            done = sc.advance(steps=steps)
    except DivergenceError as e:
        row.update(status="diverged", diverged=True, error=f"DivergenceError: {e}")
    except Exception as e:  # SceneError (a ValueError), an engine error, a bug: still a row
        row.update(status="failed", error=f"{type(e).__name__}: {e}")
    if sc is not None:
        if row["status"] != "ok":
            done = int(round((sc.time - t_start) / float(sc.world.timestep)))
            if recorder is not None:
                recorder(sc)  # the last state the engine accepted
        row["steps"] = int(done)
        try:
            _outcomes(sc, row, task.get("outcomes", []))
        except Exception as e:  # the state cannot be read: the error says so
            row["status"] = "failed" if row["status"] == "ok" else row["status"]
            row["error"] = (row["error"] + "; " if row["error"] else "") + f"outcomes: {e}"
    row["wall_time"] = _time.perf_counter() - t0
    if recorder is not None and len(recorder):
        buf = io.BytesIO()
        np.savez_compressed(buf, **recorder.arrays())
        row["_record"] = buf.getvalue()
