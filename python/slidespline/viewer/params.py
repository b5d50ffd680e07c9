"""Parameter changes from the panel, refused when they would make the step unstable.

The explicit step is only conditionally stable: a stiffness k acting on a mass m needs about
``dt < 2 / ω`` with ``ω = sqrt(k / m)`` (an explicit step of ``M x'' = f``), and a damping c
about ``dt < 2 / c``.  Rather than estimating ω from
the energies, a change is *tried*: the world's state is saved (``world.snapshot()``), the change
made, ``TRIAL_STEPS`` steps taken, the state put back (``world.restore``) and the old value set
again.  The change is kept only if the trial stayed finite and no control point sped up by more
than ``GROWTH`` times the larger of its speed before and ``REFERENCE_SPEED`` scene sizes per
second: a diverging step grows like ``λⁿ`` with ``|λ| > 1``, which 200 steps make obvious, while
a stable one keeps the speeds the motion has.  A refused change says up to where the same trial
passes (bisection between the current value and the asked one, in log scale), so the message
names the stable range.  The linearly implicit integrator is stable for these changes: its trial
passes and the change is accepted; the trial still guards it.

No physics here: only the public API (``snapshot``, ``restore``, ``step``, the properties).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

TRIAL_STEPS = 200  # steps of the trial run
GROWTH = 50.0  # a speed growing more than this factor in the trial is a divergence
REFERENCE_SPEED = 10.0  # scene sizes per second: speeds below this never count as divergence
BISECTIONS = 8  # halvings of the log interval when searching the stable range


class ParameterRefused(ValueError):
    """A change refused because the step would diverge (the message names the stable range)."""


def max_speed(world) -> float:
    """The largest control-point speed of every body (m/s)."""
    speeds = [float(np.abs(np.asarray(b.velocities)).max(initial=0.0)) for b in world.bodies]
    return max(speeds, default=0.0)


def stable_with(world, size: float, setter: Callable[[float], None], value, old) -> bool:
    """Whether ``TRIAL_STEPS`` steps with ``setter(value)`` stay finite and do not diverge.
    The world's state and the parameter (``setter(old)``) are put back either way."""
    snap = world.snapshot()
    before = max_speed(world)
    try:
        setter(value)
        world.step(TRIAL_STEPS)
        after = max_speed(world)
        bodies = [np.asarray(b.control_points) for b in world.bodies]
        finite = all(np.all(np.isfinite(p)) for p in bodies) and math.isfinite(after)
        return finite and after <= GROWTH * max(before, REFERENCE_SPEED * size)
    except (RuntimeError, ValueError):  # the engine's non-finite-state refusal, rolled back
        return False
    finally:
        setter(old)
        world.restore(snap)


def set_checked(world, size, label: str, setter, value: float, old: float, unit: str) -> None:
    """``setter(value)`` if the trial passes; otherwise :class:`ParameterRefused` naming the
    largest value the trial passes with (between ``old`` and ``value``), state unchanged."""
    value, old = float(value), float(old)
    if not math.isfinite(value) or value < 0.0:
        raise ParameterRefused(f"{label} = {value!r}: expected a finite number >= 0")
    if stable_with(world, size, setter, value, old):
        setter(value)
        return
    integrator = getattr(world, "integrator", "explicit")
    where = f"the {integrator} step at {world.timestep * 1e3:.3g} ms"
    if label == "timestep":
        where = f"the {integrator} step"
    if value <= old or not stable_with(world, size, setter, old, old):
        raise ParameterRefused(f"{label} = {value:.3g}{unit} refused: {where} diverges with it")
    lo, hi = old, value  # stable, unstable
    for _ in range(BISECTIONS):
        mid = math.sqrt(lo * hi) if lo > 0.0 else hi / 16.0
        if stable_with(world, size, setter, mid, old):
            lo = mid
        else:
            hi = mid
    raise ParameterRefused(
        f"{label} = {value:.3g}{unit} refused: {where} diverges; stable up to about "
        f"{lo:.3g}{unit} (diverges from {hi:.3g}{unit})"
    )
