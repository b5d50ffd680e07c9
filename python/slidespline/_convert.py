"""Argument conversion for the handles: names the argument, never a raw NumPy error.

Only what must hold before anything is sent to the engine (a value is an array of numbers of
the right shape, a number, an integer): the engine checks every value again and names the
argument when it refuses.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Union

import numpy as np

ArrayLike = Union[Sequence[float], np.ndarray]


def _array(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` (None = any length), else TypeError/ValueError."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{name}: expected an array of numbers, got {type(value).__name__}"
        ) from exc
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (no NaN or inf)")
    return np.ascontiguousarray(arr)


def _vec3(name: str, value: Any) -> tuple[float, float, float] | None:
    if value is None:
        return None
    a = _array(name, value, (3,))
    return (float(a[0]), float(a[1]), float(a[2]))


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name}: expected a number, got {type(value).__name__}")
    return float(value)


def _bool(name: str, value: Any) -> bool:
    """A Python or NumPy bool, else TypeError (``bool('no')`` is True: no implicit truth)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected a bool, got {type(value).__name__}")
    return bool(value)


def _opt_number(name: str, value: Any) -> float | None:
    return None if value is None else _number(name, value)


def _spring_fields(name: str, springs: Any, stiffnesses: tuple[str, ...]) -> tuple | None:
    """``(stiffness..., samples)`` of a Springs or Cloth description, each field checked."""
    if springs is None:
        return None
    values = tuple(_number(f"{name}.{k}", getattr(springs, k)) for k in stiffnesses)
    return (*values, _index(f"{name}.samples", springs.samples))


def _index(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if value < 0:
        raise ValueError(f"{name}: must be >= 0, got {value}")
    return int(value)
