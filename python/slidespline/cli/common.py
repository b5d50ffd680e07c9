"""What every subcommand shares: the user error, the progress bar, scene loading and option
checks.
"""

from __future__ import annotations

import math
import sys
import time as _time

MAX_STEPS = 10**12
"""``--steps`` at most 1e12 (with the smallest time step and the longest duration of a scene
file, a run is at most 1e15 steps; nobody waits for 1e12)."""


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


# --------------------------------------------------------------------------------------------
# progress


class Progress:
    """A one-line progress bar on stderr (simulated time and steps/s), shown on long runs."""

    def __init__(self, t0, t1, steps, enabled, stream=None):
        self.t0, self.t1, self.steps = t0, t1, max(1, steps)
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.start = _time.perf_counter()
        self.last = self.start
        self.shown = False
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def update(self, t, done, force=False):
        if not self.enabled:
            return
        now = _time.perf_counter()
        wall = now - self.start
        if not force and (wall < 1.0 or now - self.last < (0.2 if self.tty else 5.0)):
            return
        if force and not self.shown:
            return
        self.last = now
        self.shown = True
        frac = min(1.0, done / self.steps)
        width = 24
        bar = "#" * int(frac * width) + "." * (width - int(frac * width))
        rate = done / wall if wall > 0 else 0.0
        msg = (
            f"[{bar}] t = {t:8.3f} / {self.t1:.3f} s  {done}/{self.steps} steps  "
            f"{rate:,.0f} steps/s"
        )
        end = "\r" if self.tty and not force else "\n"
        self.stream.write(msg + end)
        self.stream.flush()

    def close(self, t, done):
        self.update(t, done, force=True)


# --------------------------------------------------------------------------------------------
# commands


def _load(name, duration=None):
    from ..scene import load_scene

    return load_scene(name, duration=duration)


def _echo(value) -> str:
    from ..scene.limits import echo

    return echo(value)


def _in_range(opt: str, value, lo: float, hi: float, what: str) -> float:
    """``value`` of option ``opt`` in [lo, hi] (finite), else CliError naming the option."""
    if value is None:
        return None
    if not (math.isfinite(value) and lo <= value <= hi):
        raise CliError(f"{opt}: expected {what} in [{lo:g}, {hi:g}], got {_echo(value)}")
    return value
