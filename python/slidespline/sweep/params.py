"""Sweep parameters: scene-file key paths, their values, and the set of runs they make.

A key path names one value of a scene file by the names the file gives its tables:

==================================== ========================================================
``world.timestep``                   ``[world]`` keys (``gravity[2]``: one component)
``bodies.lace.stretch_stiffness``    the ``[[bodies]]`` table named ``lace``
``bodies.rope.springs.stretch``      a key of its ``springs`` (``cloth`` on a surface)
``constraints.eyelet1.active``       the ``[[constraints]]`` table named ``eyelet1``
``constraints.hand.target[0]``       one component of an array value
``probes.pull.stiffness``            the ``[[probes]]`` table named ``pull``
==================================== ========================================================

The keys a scene accepts (:func:`settable_keys`) are the ones its tables may hold and a run can
change: physical parameters, world settings, constraint and probe fields (per the constraint
kind's entry in :mod:`slidespline.registry`, so a kind that gains a field gains a key), never
names, references, points or saved state. A key path is checked against that list before any
run (:func:`check_key`); its values are checked by the loader and the engine in each run, so a
value they refuse makes a failed row, not a failed sweep.

Values (:func:`parse_values`): a comma-separated list (``5e-4,2.5e-4``; ``true``/``false`` and
words are kept as booleans and strings), a range ``a:b:n`` (``numpy.linspace(a, b, n)``) or a
distribution ``uniform(a,b)`` / ``loguniform(a,b)`` sampled ``samples`` times.

The runs (:func:`plan`): the grid keys (lists and ranges) make the full Cartesian product, in
the order they are given, the first varying slowest. The random keys are drawn jointly, once:
``rng = numpy.random.default_rng(seed)``, then for each random key in the order given,
``rng.uniform(a, b, samples)`` (``exp(rng.uniform(log a, log b, samples))`` for
``loguniform``); sample ``j`` takes the ``j``-th draw of every random key. With both kinds,
every grid point is run with every sample (the grid varies slowest).

The key-path functions live in :mod:`slidespline.sweep.keys` (imported here by their old names);
this module holds the values and the runs.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass

import numpy as np

from ..scene.limits import echo
from .keys import (  # noqa: F401 (params' names: key paths live in keys)
    SweepError,
    Target,
    apply_overrides,
    check_key,
    compact_keys,
    settable_keys,
)

__all__ = [
    "SweepError",
    "Axis",
    "settable_keys",
    "check_key",
    "parse_values",
    "plan",
    "apply_overrides",
    "run_id",
]

MAX_RUNS = 1_000_000
"""A sweep makes at most 1e6 runs (a grid of a few long lists multiplies fast; the table of a
million rows is already ~1 GB in memory)."""


# --------------------------------------------------------------------------------------------
# values

_NUM = r"\s*[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|inf|nan)\s*"
_RANGE = re.compile(rf"^({_NUM}):({_NUM}):\s*(\d+)\s*$")
_DIST = re.compile(rf"^\s*(uniform|loguniform)\s*\(({_NUM}),({_NUM})\)\s*$")
_INT = re.compile(r"^\s*[-+]?\d+\s*$")


@dataclass(frozen=True)
class Axis:
    """One swept key: grid ``values``, or a distribution (``dist``, ``low``, ``high``)."""

    key: str
    values: tuple = ()
    dist: str | None = None
    low: float = 0.0
    high: float = 0.0

    @property
    def random(self) -> bool:
        return self.dist is not None


def _scalar(text: str):
    t = text.strip()
    if t in ("true", "false"):
        return t == "true"
    if _INT.match(t):
        return int(t)
    try:
        return float(t)
    except ValueError:
        return t.strip("'\"")


def parse_values(key: str, values) -> Axis:
    """``values`` (a string as on the command line, or a sequence of values) -> an Axis."""
    where = f"--set {key}"
    if isinstance(values, str):
        text = values.strip()
        m = _DIST.match(text)
        if m:
            dist, lo, hi = m.group(1), float(m.group(2)), float(m.group(3))
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise SweepError(f"{where}: {dist}(a,b) needs finite a < b, got {echo(text)}")
            if dist == "loguniform" and lo <= 0:
                raise SweepError(f"{where}: loguniform(a,b) needs 0 < a < b, got {echo(text)}")
            return Axis(key, dist=dist, low=lo, high=hi)
        m = _RANGE.match(text)
        if m:
            lo, hi, n = float(m.group(1)), float(m.group(2)), int(m.group(3))
            if not (math.isfinite(lo) and math.isfinite(hi)) or not 1 <= n <= MAX_RUNS:
                raise SweepError(
                    f"{where}: a range a:b:n needs finite a, b and 1 <= n <= {MAX_RUNS}, "
                    f"got {echo(text)}"
                )
            return Axis(key, values=tuple(float(x) for x in np.linspace(lo, hi, n)))
        if ":" in text:
            raise SweepError(
                f"{where}: a range is a:b:n (n values from a to b, n an integer >= 1), "
                f"got {echo(text)}"
            )
        if "(" in text and text.endswith(")"):
            raise SweepError(
                f"{where}: unknown distribution {echo(text)} (expected uniform(a,b) or "
                "loguniform(a,b))"
            )
        parts = [p for p in text.split(",")]
        if not text or any(not p.strip() for p in parts):
            raise SweepError(
                f"{where}: expected a comma-separated list, a range a:b:n or uniform(a,b) / "
                f"loguniform(a,b), got {echo(text)}"
            )
        vals = tuple(_scalar(p) for p in parts)
    else:
        try:
            vals = tuple(np.asarray(values).tolist())
        except Exception:
            raise SweepError(f"{where}: expected a string or a sequence of values") from None
        if not vals:
            raise SweepError(f"{where}: expected at least one value")
        if any(isinstance(v, (list, tuple, dict)) for v in vals):
            raise SweepError(f"{where}: expected scalar values (one component per key path)")
    if len(vals) > MAX_RUNS:
        raise SweepError(f"{where}: at most {MAX_RUNS} values, got {len(vals)}")
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals) and any(
        isinstance(v, float) for v in vals
    ):
        vals = tuple(float(v) for v in vals)  # one column type: 1,2.5 -> 1.0, 2.5
    return Axis(key, values=vals)


def plan(axes: list[Axis], samples: int | None, seed: int) -> list[dict]:
    """The parameter sets of a sweep, in run order (module docstring)."""
    seen = set()
    for a in axes:
        if a.key in seen:
            raise SweepError(f"--set {a.key}: given twice")
        seen.add(a.key)
    grid = [a for a in axes if not a.random]
    rand = [a for a in axes if a.random]
    if rand and samples is None:
        raise SweepError(f"--set {rand[0].key}: a distribution needs --samples N")
    if samples is not None and not rand:
        raise SweepError("--samples: only with a distribution (uniform(a,b) or loguniform(a,b))")
    if samples is not None and not 1 <= samples <= MAX_RUNS:
        raise SweepError(f"--samples: expected 1..{MAX_RUNS}, got {samples}")
    n = samples or 1
    total = n * math.prod(len(a.values) for a in grid)
    if total > MAX_RUNS:
        raise SweepError(f"at most {MAX_RUNS} runs in a sweep, got {total}")
    draws = {}
    if rand:
        rng = np.random.default_rng(seed)
        for a in rand:
            if a.dist == "uniform":
                draws[a.key] = rng.uniform(a.low, a.high, n)
            else:
                draws[a.key] = np.exp(rng.uniform(math.log(a.low), math.log(a.high), n))
    runs = []
    for point in itertools.product(*(a.values for a in grid)):
        for j in range(n):
            p = dict(zip((a.key for a in grid), point))
            p.update({k: float(v[j]) for k, v in draws.items()})
            runs.append({a.key: p[a.key] for a in axes})  # columns in --set order
    return runs


def run_id(scene_digest: str, params: dict, seed: int | None, length: dict) -> str:
    """A run's id: 16 hex digits of SHA-256 over the scene text's digest, the parameters (key
    -> value, JSON with the shortest round-trip floats), the run length and, for a sweep that
    samples, the seed. Same inputs, same id: that is what resume matches on."""
    blob = json.dumps(
        {"scene": scene_digest, "params": params, "seed": seed, "length": length},
        sort_keys=True,
        allow_nan=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
