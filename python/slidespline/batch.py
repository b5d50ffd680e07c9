"""Many worlds stepped at once on every core (issue 12): :class:`Batch`.

``Batch(worlds)`` takes worlds (or scenes, whose scripts then run too) and ``step(n)``
advances all of them in native code, in parallel on a thread pool with the GIL released
(``crates/slidespline-py/src/batch.rs``; one world is one task, its steps and its script
exactly as it would run alone: ``crates/slidespline/src/batch.rs``). The state of all worlds
is read back as stacked NumPy arrays, without a Python loop. ``Batch.from_scene`` builds the
worlds from one scene file with per-copy values of scene keys (``bodies.lace.damping``).

A world that diverges or errors is marked (:attr:`Batch.status`, :attr:`Batch.errors`) and
not stepped again; the others go on. Arrays stack equal shapes only: worlds whose curves
(or numbers of constraints) differ in size give a ``ValueError`` naming the first world
that differs when that quantity is read (no padding); read those worlds one by one.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from . import _core
from ._convert import _index
from .bodies import Curve
from .probe import Probe
from .registry import free_names
from .scene import Scene, SceneError
from .scene.checker import _Checker
from .scene.io import _parse, _read_toml, _spec_to_toml, scene_path
from .scene.schema import _validate
from .sweep.params import SweepError, apply_overrides, check_key
from .world import World

_ENERGY_TERMS = ("kinetic", "gravity", "elastic", "springs", "probe")


def _threads(value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"threads: expected an integer >= 1 or None, got {type(value).__name__}")
    if value < 1:
        raise ValueError(f"threads: expected an integer >= 1 or None (every core), got {value}")
    return int(value)


def _script_of(scene: Scene) -> tuple:
    """A scene's script for the engine: events ``(time, is_probe, id, enable)``, paths
    ``(is_probe, id, times, points)``, the time offset and which events have fired."""
    script = scene.spec["script"]
    objs = scene.objects

    def target(name: str) -> tuple[bool, int]:
        h = objs[name]
        return isinstance(h, Probe), int(h._id)

    events = [
        (float(e["time"]), *target(e["object"]), e["action"] == "enable") for e in script["events"]
    ]
    paths = [
        (
            *target(p["object"]),
            [float(t) for t in p["times"]],
            [list(map(float, q)) for q in p["points"]],
        )
        for p in script["paths"]
    ]
    fired = [i in scene._fired for i in range(len(events))]
    return events, paths, float(scene._time_offset), fired


def _scene_document(scene: Any) -> tuple[dict, str, str]:
    """(TOML document, source for messages, default name) of a scene name, path or Scene (its
    current state, as ``save_scene`` writes it: what ``slidespline.sweep`` copies too)."""
    if isinstance(scene, Scene):
        import tomli_w

        if scene.world.obstacles:
            raise SceneError("scene: obstacles are not in the scene-file format yet")
        text = tomli_w.dumps(_spec_to_toml(scene.current_spec()))
        return _parse(text, scene.source), scene.source, scene.name
    if not isinstance(scene, (str, os.PathLike)):
        raise TypeError(
            f"scene: expected a scene name, a file path or a Scene, got {type(scene).__name__}"
        )
    path = scene_path(scene)
    return _read_toml(path), str(path), path.stem


class Batch:
    """Worlds (or scenes) stepped together, in parallel, in native code.

    ``worlds``: a non-empty list of :class:`World` or :class:`Scene` objects (a scene's
    script, its keyframed paths and events, is applied between steps as
    ``Scene.advance`` applies it). ``threads``: pool threads, ``None`` for every core.
    A world belongs to one batch at a time; while :meth:`step` runs, every world is in use
    (another thread's call on one of them fails with RuntimeError, and a step started while
    another thread uses one of the worlds refuses with nothing stepped).
    """

    OK, DIVERGED, ERROR = 0, 1, 2

    def __init__(self, worlds: Iterable[World | Scene], *, threads: int | None = None) -> None:
        if isinstance(worlds, (World, Scene, str, bytes)) or not isinstance(worlds, Iterable):
            raise TypeError(
                f"worlds: expected a list of World or Scene objects, got {type(worlds).__name__}"
            )
        items = list(worlds)
        if not items:
            raise ValueError("worlds: expected at least one World or Scene, got an empty list")
        cores, scripts, self._worlds, self._scenes = [], [], [], []
        for i, item in enumerate(items):
            if isinstance(item, Scene):
                world, script = item.world, _script_of(item)
            elif isinstance(item, World):
                world, script = item, None
            else:
                raise TypeError(
                    f"worlds[{i}]: expected a World or a Scene, got {type(item).__name__}"
                )
            cores.append(world._core)
            scripts.append(script)
            self._worlds.append(world)
            self._scenes.append(item if isinstance(item, Scene) else None)
        self._core = _core.Batch(cores, scripts, _threads(threads))
        self._ids: dict[Any, np.ndarray] = {}
        self.params: dict[str, np.ndarray] = {}

    @classmethod
    def from_scene(
        cls,
        scene: Any,
        n: int,
        params: Mapping[str, Any] | None = None,
        *,
        threads: int | None = None,
    ) -> Batch:
        """``n`` copies of a scene (a shipped scene's name, a file path, or a :class:`Scene`,
        copied in its current state as ``save_scene`` writes it), copy ``i`` with
        ``params[key][i]`` written at each scene key path ``key`` (``world.timestep``,
        ``bodies.lace.stretch_stiffness``, ``world.gravity[2]``: the key paths of
        ``slidespline sweep``, :mod:`slidespline.sweep.params`). Each copy is validated as a
        scene file is: a bad key, or a value the loader or the engine refuses, is a SceneError
        naming ``params[key]`` (with the value and the copy)."""
        doc, source, name = _scene_document(scene)
        count = _index("n", n)
        if count < 1:
            raise ValueError(f"n: expected at least one copy, got {count}")
        if params is None:
            params = {}
        if not isinstance(params, Mapping):
            raise TypeError(
                "params: expected a mapping of scene key paths to per-copy values, got "
                f"{type(params).__name__}"
            )
        base = _validate(copy.deepcopy(doc), _Checker(source))
        values: dict[str, list] = {}
        for key, vals in params.items():
            try:
                check_key(base, key)
            except SweepError as e:
                raise SceneError(f"params[{key!r}]: {e}") from None
            if isinstance(vals, (str, bytes)) or not hasattr(vals, "__len__"):
                raise TypeError(
                    f"params[{key!r}]: expected a sequence of {count} values (one per copy), got "
                    f"{type(vals).__name__}"
                )
            vals = [v.item() if isinstance(v, np.generic) else v for v in vals]
            if len(vals) != count:
                raise ValueError(
                    f"params[{key!r}]: expected {count} values (one per copy), got {len(vals)}"
                )
            values[key] = vals
        scenes = []
        for i in range(count):
            what = ", ".join(f"params[{k!r}] = {v[i]!r}" for k, v in values.items())
            try:
                d = apply_overrides(doc, base, [(k, v[i]) for k, v in values.items()])
                spec = _validate(d, _Checker(source))
                if not spec["scene"].get("name"):
                    spec["scene"]["name"] = name
                scenes.append(Scene(spec, source))
            except (SceneError, SweepError) as e:
                raise SceneError(f"{what or 'the scene'} (copy {i}): {e}") from None
        batch = cls(scenes, threads=threads)
        batch.params = {k: np.asarray(v) for k, v in values.items()}
        return batch

    # ---- the batch -----------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self._worlds)

    @property
    def worlds(self) -> list[World]:
        """The worlds, in order."""
        return list(self._worlds)

    @property
    def scenes(self) -> list[Scene | None]:
        """The scenes the worlds came from (None for a bare world)."""
        return list(self._scenes)

    @property
    def threads(self) -> int:
        """Threads of the pool (assign an integer, or None for every core)."""
        return self._core.threads

    @threads.setter
    def threads(self, value: int | None) -> None:
        self._core.threads = _threads(value)

    def step(self, n: int = 1) -> None:
        """Advance every world that has not failed by ``n`` steps, in parallel, GIL released
        (a scene's script applied before each step it touches). A world that diverges or
        errors is marked in :attr:`status` and left where the engine rolled it back."""
        fired = self._core.step(_index("n", n))
        for w, e in fired:  # the scenes' own record of their events, for Scene.advance later
            self._scenes[w]._fired.add(e)

    # ---- status --------------------------------------------------------------------------

    @property
    def status(self) -> np.ndarray:
        """``(N,)`` int8: ``Batch.OK`` (0), ``Batch.DIVERGED`` (1: a divergence or a
        non-finite state, rolled back) or ``Batch.ERROR`` (2: any other error)."""
        return self._core.status()[0].astype(np.int8)

    @property
    def ok(self) -> np.ndarray:
        """``(N,)`` bool: the worlds still stepping."""
        return self.status == self.OK

    @property
    def diverged(self) -> np.ndarray:
        """``(N,)`` bool: the worlds stopped by a divergence."""
        return self.status == self.DIVERGED

    @property
    def errors(self) -> list[str | None]:
        """Each world's error message (None while it is ok)."""
        return list(self._core.status()[1])

    # ---- state as stacked arrays ---------------------------------------------------------

    @property
    def time(self) -> np.ndarray:
        """``(N,)`` simulated time of each world (s; a scene's time)."""
        return self._core.time()

    def energy(self) -> np.ndarray:
        """``(N,)`` kinetic + potential energy of each world (J)."""
        return self._core.energy()

    def energies(self) -> dict[str, np.ndarray]:
        """The terms of :meth:`energy`, each ``(N,)``: kinetic, gravity, elastic, springs,
        probe."""
        e = self._core.energies()
        return {k: e[:, j].copy() for j, k in enumerate(_ENERGY_TERMS)}

    def _curve_ids(self, curve: Any) -> np.ndarray:
        if isinstance(curve, (bool, np.bool_)) or not isinstance(curve, (str, int, np.integer)):
            raise TypeError(
                "curve: expected a body name (worlds from scenes) or an index into world.curves,"
                f" got {type(curve).__name__}"
            )
        key = curve if isinstance(curve, str) else int(curve)
        if key in self._ids:
            return self._ids[key]
        ids = []
        for i, (world, scene) in enumerate(zip(self._worlds, self._scenes)):
            if isinstance(key, str):
                if scene is None:
                    raise ValueError(
                        f"curve: worlds[{i}] is a World without body names (not from a scene);"
                        " give an index into world.curves"
                    )
                h = scene.bodies.get(key)
                if h is None:
                    known = ", ".join(map(repr, scene.bodies)) or "none"
                    raise ValueError(f"curve: worlds[{i}] has no body {key!r} (known: {known})")
                if not isinstance(h, Curve):
                    raise ValueError(f"curve: {key!r} is a surface, not a curve")
            else:
                curves = world.curves
                if not -len(curves) <= key < len(curves):
                    raise ValueError(f"curve: worlds[{i}] has {len(curves)} curves, no index {key}")
                h = curves[key]
            ids.append(h._id)
        self._ids[key] = arr = np.asarray(ids, dtype=np.int64)
        return arr

    def control_points(self, curve: str | int = 0) -> np.ndarray:
        """``(N, n, 3)`` control points of ``curve`` (a body name, or an index into
        ``world.curves``) in every world."""
        return self._core.points(self._curve_ids(curve).tolist(), False)

    def velocities(self, curve: str | int = 0) -> np.ndarray:
        """``(N, n, 3)`` control-point velocities of ``curve``."""
        return self._core.points(self._curve_ids(curve).tolist(), True)

    def free_parameters(self) -> np.ndarray:
        """``(N, k)`` free parameters (s of a sliding point, u and v on a surface...) of every
        world, columns named by :attr:`free_names`."""
        return self._core.free_parameters(False)

    def free_velocities(self) -> np.ndarray:
        """``(N, k)`` rates ds/dt of the free parameters."""
        return self._core.free_parameters(True)

    def residuals(self) -> np.ndarray:
        """``(N, m)`` residual ``|g|`` of every constraint, columns named by
        :attr:`constraint_names` (m, or m per unit s for tangent rows)."""
        return self._core.residuals()

    def active(self) -> np.ndarray:
        """``(N, m)`` bool: whether each constraint takes part in the solve."""
        return self._core.active()

    @property
    def max_residual(self) -> np.ndarray:
        """``(N,)`` largest ``|g|`` over each world's active constraints."""
        return self._core.max_residual()

    @property
    def conflict(self) -> np.ndarray:
        """``(N,)`` bool: constraints in conflict at each world's last step."""
        return self._core.conflict()

    def _constraints(self) -> list[tuple[str, Any]]:
        """(name, handle) of world 0's constraints, in the engine's order (the columns)."""
        world, scene = self._worlds[0], self._scenes[0]
        names = {id(h): n for n, h in scene.objects.items()} if scene is not None else {}
        out = []
        for j, cid in enumerate(world._core.constraint_ids()):
            h = world._constraints[cid]
            out.append((names.get(id(h), f"{h.kind}#{j}"), h))
        return out

    @property
    def constraint_names(self) -> list[str]:
        """Names of the columns of :meth:`residuals` and :meth:`active` (world 0's: the scene's
        names, or ``Kind#j``)."""
        return [n for n, _ in self._constraints()]

    @property
    def free_names(self) -> list[str]:
        """Names of the columns of :meth:`free_parameters`: ``"eyelet1.s"`` (as
        ``Scene.free_parameters``), from world 0."""
        return [f"{n}.{f}" for n, h in self._constraints() for f in free_names(h)]

    def __repr__(self) -> str:
        st = self.status
        return (
            f"Batch({len(self)} worlds, threads={self.threads}, ok={int((st == 0).sum())},"
            f" diverged={int((st == 1).sum())}, error={int((st == 2).sum())})"
        )
