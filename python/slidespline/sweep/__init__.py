"""Parameter sweeps: one scene run many times with scene-file keys set to many values.

    table = slidespline.sweep("shoelace", {"bodies.lace.damping": "0.5:4:8"},
                              duration=1.0, out="damping.parquet")

Each run is the scene with its ``--set`` keys changed in the file (key paths and values:
:mod:`slidespline.sweep.params`), run headless for the run length, measured (outcomes:
:mod:`slidespline.sweep.runner`) and returned as one row of a :class:`pyarrow.Table` (also
written as Parquet to ``out``). Runs execute on a local process pool or a Dask cluster
(:mod:`slidespline.sweep.backends`); the table is in plan order whatever the backend. A run
the loader or the engine refuses (an invalid value, a divergence) is a row with its ``error``;
the sweep goes on. With ``out`` an existing sweep table, runs already in it are skipped
(resume); a run's id hashes the scene text, its parameters, the run length and, when the
sweep samples, the seed. Guide: docs/sweeps.md.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time as _time
import types
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from .params import MAX_RUNS, SweepError, check_key, parse_values, plan, run_id, settable_keys
from .runner import check_outcome, outcome_names
from .table import FORMAT, MissingDependency, read_table, require_pyarrow

__all__ = [
    "sweep",
    "SweepError",
    "MissingDependency",
    "settable_keys",
    "outcome_names",
    "records_dir",
    "CHECKPOINT_SECONDS",
    "MAX_RUNS",
]

CHECKPOINT_SECONDS = 10.0
"""While a sweep with ``out`` runs, the finished rows are written every 10 s (and at the end, and
when it is interrupted), so an interrupted sweep resumes from its last checkpoint."""

MAX_STEPS = 10**12


def records_dir(out) -> Path:
    """Where ``record=True`` puts each run's time series: ``<out without .parquet>.records/``,
    one ``<run_id>.npz`` per run (the ``slidespline run --record`` format)."""
    out = Path(out)
    return out.with_name(out.stem + ".records")


def _scene_text(scene) -> tuple[str, str, str]:
    """(TOML text, source for messages, default name) of a scene name, path or Scene."""
    from ..scene import Scene
    from ..scene.io import _spec_to_toml, scene_path
    from ..scene.limits import MAX_FILE_BYTES

    if isinstance(scene, Scene):
        import tomli_w

        if getattr(scene.world, "obstacles", None):
            raise SweepError("scene: obstacles are not in the scene-file format yet")
        return tomli_w.dumps(_spec_to_toml(scene.current_spec())), scene.source, scene.name
    path = scene_path(scene)
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise SweepError(f"{path}: at most {MAX_FILE_BYTES} bytes in a scene file")
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise SweepError(f"{path}: cannot read: {e}") from None
    return text, str(path), path.stem


def _length(duration, steps) -> dict:
    from ..scene.limits import MAX_TIME

    if duration is not None and steps is not None:
        raise SweepError("give either duration (--duration) or steps (--steps), not both")
    if duration is not None:
        if isinstance(duration, bool) or not isinstance(duration, (int, float)):
            raise SweepError(f"duration: expected a number of seconds, got {duration!r}")
        if not (math.isfinite(duration) and 0 <= duration <= MAX_TIME):
            raise SweepError(f"duration: expected a time in [0, {MAX_TIME:g}] s, got {duration!r}")
        return {"duration": float(duration)}
    if steps is not None:
        if isinstance(steps, bool) or int(steps) != steps or not 0 <= steps <= MAX_STEPS:
            raise SweepError(f"steps: expected an integer in [0, {MAX_STEPS}], got {steps!r}")
        return {"steps": int(steps)}
    return {"duration": None}  # to the scene's end time


def sweep(
    scene,
    parameters: Mapping[str, str | Sequence],
    *,
    samples: int | None = None,
    seed: int = 0,
    duration: float | None = None,
    steps: int | None = None,
    outcomes: Sequence[str] = (),
    out=None,
    resume: bool = True,
    record: bool = False,
    record_rate: float = 100.0,
    backend: str = "local",
    address: str | None = None,
    workers: int | None = None,
    client=None,
    progress: Callable[[dict, int, int], None] | None = None,
):
    """Run ``scene`` once per parameter set and return the table (a :class:`pyarrow.Table`).

    ``scene``: a shipped scene name, a scene file path or a :class:`slidespline.Scene` (its
    current state). ``parameters``: key path -> values, a string as on the command line
    (``"5e-4,2.5e-4"``, ``"0.5:4:8"``, ``"uniform(0,1)"``, ``"loguniform(1e-4,1e-2)"``) or a
    sequence of values; several keys make the full grid, distributions are sampled
    ``samples`` times with ``numpy.random.default_rng(seed)``. ``duration`` (s) or ``steps``
    per run (default: each run to the scene's end time). ``outcomes``: extra columns
    (``"constraints.eyelet1.force"``, ``"probes.pull.force"``, ``"bodies.lace.length"``).
    ``out``: write the table there as Parquet and, when it already holds a sweep table and
    ``resume``, skip the runs in it (the returned table is then the whole file). ``record``:
    each run's time series in :func:`records_dir` (``record_rate`` frames per simulated s).
    ``backend``: ``"local"`` (``workers`` processes, default one per core) or ``"dask"``
    (``address`` of a scheduler, a ``client``, or a LocalCluster of ``workers``).
    ``progress(row, done, total)`` is called as each run finishes.

    Raises :class:`SweepError` (a ValueError) before any run for an invalid key, value list,
    outcome, length or output, and :class:`slidespline.SceneError` for an invalid scene.
    """
    from ..scene.checker import _Checker
    from ..scene.io import _parse
    from ..scene.schema import _validate
    from .backends import BACKENDS, execute
    from .table import concat, finished_ids, to_table, write_table

    pa, _ = require_pyarrow()
    if backend not in BACKENDS:
        raise SweepError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    bad_workers = isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    if workers is not None and bad_workers:
        raise SweepError(f"workers: expected an integer >= 1, got {workers!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"seed: expected an integer >= 0, got {seed!r}")
    if not isinstance(parameters, Mapping) or not parameters:
        raise SweepError("parameters: expected a mapping of scene key paths to values")
    text, source, name = _scene_text(scene)
    spec = _validate(_parse(text, source), _Checker(source))
    keys = settable_keys(spec)
    for key in parameters:
        check_key(spec, key, keys)
    axes = [parse_values(k, v) for k, v in parameters.items()]
    outcomes = list(dict.fromkeys(outcomes))
    for o in outcomes:
        check_outcome(spec, o)
    length = _length(duration, steps)
    if record:
        if out is None:
            raise SweepError("record: needs out (the records go beside the table)")
        if not (isinstance(record_rate, (int, float)) and 1e-3 <= record_rate <= 1e6):
            raise SweepError(f"record_rate: expected a rate in [0.001, 1e6] Hz, got {record_rate}")
    runs = plan(axes, samples, seed)
    random = any(a.random for a in axes)
    digest = hashlib.sha256(text.encode()).hexdigest()
    tasks = []
    for params in runs:
        rid = run_id(digest, params, seed if random else None, length)
        tasks.append(
            {
                "run_id": rid,
                "source": source,
                "name": name,
                "overrides": list(params.items()),
                **{k: v for k, v in length.items() if v is not None},
                "outcomes": outcomes,
                "record_rate": float(record_rate) if record else None,
            }
        )
    ids = [t["run_id"] for t in tasks]
    if len(set(ids)) != len(ids):
        raise SweepError("parameters: a value is listed twice (the sweep would run a run twice)")
    meta = {
        "format": FORMAT,
        "scene": name,
        "source": source,
        "parameters": [a.key for a in axes],
        "seed": seed if random else None,
        "samples": samples,
        "length": length,
    }

    existing = None
    if out is not None:
        out = Path(os.fspath(out))
        if out.exists() and resume:
            existing = read_table(out)
        elif out.exists() and not out.is_file():
            raise SweepError(f"{out}: not a file")
        if not out.parent.is_dir():
            raise SweepError(f"{out.parent}: no such directory")
    done_ids = finished_ids(existing) if existing is not None else set()
    todo = [t for t in tasks if t["run_id"] not in done_ids]
    order = {rid: i for i, rid in enumerate(ids)}
    rdir = records_dir(out) if record else None
    if rdir is not None:
        rdir.mkdir(exist_ok=True)

    rows: list[dict] = []
    params_of = {t["run_id"]: dict(t["overrides"]) for t in tasks}

    def table_now():
        new = to_table(sorted(rows, key=lambda r: order[r["run_id"]]), [a.key for a in axes])
        try:
            t = concat(existing, new)
        except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError) as e:
            # the file's columns do not take these rows (a key swept with numbers there and
            # words here): keep the new rows beside it rather than lose them
            side = out.with_name(f"{out.stem}.new-{os.getpid()}.parquet")
            write_table(new.replace_schema_metadata({"slidespline": json.dumps(meta)}), side)
            raise SweepError(
                f"{out}: cannot append these runs ({e}); they are in {side}; use a new --out"
            ) from None
        return t.replace_schema_metadata({"slidespline": json.dumps(meta)})

    last = _time.monotonic()
    try:
        for row in execute(todo, text, backend, address=address, workers=workers, client=client):
            rid = row["run_id"]
            full = {"run_id": rid, **params_of[rid]}
            if random:
                full["seed"] = seed
            blob = row.pop("_record", None)
            full.update(row)
            if blob is not None:
                path = rdir / f"{rid}.npz"
                path.write_bytes(blob)
                full["record"] = str(Path(rdir.name) / path.name)
            rows.append(full)
            if progress is not None:
                progress(full, len(rows), len(todo))
            if out is not None and _time.monotonic() - last > CHECKPOINT_SECONDS:
                write_table(table_now(), out)
                last = _time.monotonic()
    finally:
        if out is not None and rows:
            result = table_now()
            write_table(result, out)
    return result if out is not None and rows else table_now()


class _CallableModule(types.ModuleType):
    """``slidespline.sweep(...)`` runs :func:`sweep`: the package keeps its name for the module
    (``slidespline.sweep.SweepError``, ``import slidespline.sweep``) and is the function too."""

    def __call__(self, *args, **kw):
        return sweep(*args, **kw)


sys.modules[__name__].__class__ = _CallableModule
