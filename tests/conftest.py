"""Shared fixtures for the slidespline tests.

Deliberately does not import slidespline at module level, so that tests/test_reference.py (the
reference's own validation) runs without the engine being built.
"""

from __future__ import annotations

import numpy as np
import pytest
from tolerance import AT_REST_VELOCITY


def _compare(a, b, path: str) -> list[str]:
    """Differences between two snapshot-like structures (exact equality)."""
    diffs: list[str] = []
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            diffs.append(f"{path}: keys {sorted(map(str, a))} != {sorted(map(str, b))}")
        for key in set(a) & set(b):
            diffs += _compare(a[key], b[key], f"{path}[{key!r}]")
    elif isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            diffs.append(f"{path}: length {len(a)} != {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            diffs += _compare(x, y, f"{path}[{i}]")
    elif isinstance(a, (np.ndarray, float, int, np.floating, np.integer)) and not isinstance(
        a, bool
    ):
        x, y = np.asarray(a), np.asarray(b)
        if x.shape != y.shape or not np.array_equal(x, y, equal_nan=True):
            diffs.append(f"{path}: {x!r} != {y!r}")
    elif a != b:
        diffs.append(f"{path}: {a!r} != {b!r}")
    return diffs


def assert_same_state(before, after, what: str = "world state") -> None:
    """Exact equality of two ``world.snapshot()`` results (or any nested dict/list/array)."""
    diffs = _compare(before, after, "snapshot")
    if diffs:
        raise AssertionError(f"{what} changed:\n  " + "\n  ".join(diffs[:10]))


def settle(world, curves, max_steps: int, chunk: int = 200, tol: float = AT_REST_VELOCITY):
    """Step ``world`` in chunks until every control-point velocity is below ``tol``.

    Returns (steps taken, final max velocity); the caller asserts on the latter.
    """
    if not isinstance(curves, (list, tuple)):
        curves = [curves]
    steps = 0
    vmax = np.inf
    while steps < max_steps:
        world.step(chunk)
        steps += chunk
        vmax = max(float(np.abs(c.velocities).max()) for c in curves)
        if vmax < tol:
            break
    return steps, vmax


@pytest.fixture
def same_state():
    """``assert_same_state(before, after, what)`` for comparing world snapshots."""
    return assert_same_state


@pytest.fixture
def settle_world():
    """``settle(world, curves, max_steps, chunk=200, tol=AT_REST_VELOCITY)``."""
    return settle


def ramp(world, constraint, target, steps: int) -> None:
    """Move ``constraint.target`` linearly to ``target`` over ``steps`` steps."""
    start = np.asarray(constraint.target, float).copy()
    target = np.asarray(target, float)
    for k in range(1, steps + 1):
        constraint.target = start + (target - start) * (k / steps)
        world.step(1)


@pytest.fixture
def ramp_target():
    """``ramp(world, constraint, target, steps)``: the target moved there linearly, one step
    at a time."""
    return ramp
