"""The Scene: a world plus its script (keyframed paths, enable/disable events), scenery and
view, stepped with the script applied between steps."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..registry import free_names
from .body_schema import SURFACE_KINDS
from .build import _build, _build_obstacles
from .state import world_spec


class Scene:
    """A world plus its script, scenery and metadata.

    ``scene.world`` is the :class:`slidespline.World`; ``scene.bodies`` / ``scene.objects`` /
    ``scene.obstacles`` map names to curve / constraint-or-probe / obstacle handles (a script
    path may move an obstacle's pose); ``scene.advance(duration)`` or
    ``scene.advance(steps=n)`` steps the world while applying the script.
    """

    def __init__(self, spec: dict, source: str = "<scene>"):
        self.spec = copy.deepcopy(spec)
        self.source = source
        self.world, self.bodies, self.objects, self._time_offset = _build(self.spec, source)
        self.spec.setdefault("obstacles", [])
        # name -> obstacle handle (kept apart from ``objects``: obstacles have no ``active``)
        self.obstacles = _build_obstacles(self.world, self.spec, source, self.bodies)
        self._fired = set()
        t = self.time
        dt = self.world.timestep
        for i, e in enumerate(self.spec["script"]["events"]):
            if e["time"] <= t - 0.5 * dt:
                self._fired.add(i)
        self._paths = [
            (p, np.asarray(p["times"]), np.asarray(p["points"], dtype=float))
            for p in self.spec["script"]["paths"]
        ]

    # metadata ---------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.spec["scene"].get("name") or Path(self.source).stem

    @property
    def description(self) -> str:
        return self.spec["scene"].get("description", "")

    @property
    def duration(self) -> float:
        """End time of the scripted run (seconds from t = 0)."""
        return self.spec["script"]["duration"]

    @duration.setter
    def duration(self, value: float):
        from .io import _duration

        self.spec["script"]["duration"] = _duration(value)

    @property
    def time(self) -> float:
        """Simulated time (the world's clock, plus the loaded time if the engine cannot set it)."""
        return float(self.world.time) + self._time_offset

    @property
    def scenery(self) -> list:
        return self.spec["scenery"]

    @property
    def view(self) -> dict:
        return self.spec["view"]

    @property
    def constraints(self) -> dict:
        """Constraint name -> handle, in file order."""
        return {c["name"]: self.objects[c["name"]] for c in self.spec["constraints"]}

    @property
    def surfaces(self) -> dict:
        """Surface body name -> handle, in file order (they are in ``bodies`` too)."""
        return {
            b["name"]: self.bodies[b["name"]]
            for b in self.spec["bodies"]
            if b["kind"] in SURFACE_KINDS
        }

    @property
    def probes(self) -> dict:
        return {p["name"]: self.objects[p["name"]] for p in self.spec["probes"]}

    def _named_obstacles(self) -> dict:
        """``self.obstacles`` (a subclass that wraps a World, the viewer's, may have none)."""
        return getattr(self, "obstacles", {})

    def object_type(self, name: str) -> str:
        for c in self.spec["constraints"] + self.spec.get("obstacles", []):
            if c["name"] == name:
                return c["type"]
        return "Probe"

    def __repr__(self):
        return (
            f"<Scene {self.name!r} t={self.time:.4g}s bodies={len(self.bodies)} "
            f"constraints={len(self.spec['constraints'])}>"
        )

    # script ------------------------------------------------------------------------------
    def _apply_script(self, t: float, dt: float):
        """Apply events due and path targets for the step starting at time t."""
        for i, e in enumerate(self.spec["script"]["events"]):
            if i not in self._fired and e["time"] <= t + 0.5 * dt:
                self._fired.add(i)
                self.objects[e["object"]].active = e["action"] == "enable"
        tn = t + dt
        for p, times, pts in self._paths:
            if tn >= times[0] - 1e-12 and t <= times[-1] + 1e-12:
                value = np.array([np.interp(tn, times, pts[:, k]) for k in range(3)])
                n = p["object"]
                h = self.objects[n] if n in self.objects else self._named_obstacles()[n]
                set_property(h, p["property"], value)

    def _quiet_steps(self, t: float, dt: float) -> int:
        """Number of steps from t during which the script does nothing (>= 1 if none)."""
        nxt = math.inf
        for i, e in enumerate(self.spec["script"]["events"]):
            if i not in self._fired:
                nxt = min(nxt, e["time"] - 0.5 * dt)
        for _, times, _ in self._paths:
            if t <= times[-1] + 1e-12:
                nxt = min(nxt, times[0] - dt - 1e-12)
        if nxt == math.inf:
            return 1 << 62
        return max(0, math.ceil((nxt - t) / dt - 1e-9))

    def advance(
        self,
        duration: float | None = None,
        *,
        steps: int | None = None,
        callback: Callable[[Scene], Any] | None = None,
        every: int = 1,
    ) -> int:
        """Advance by ``duration`` seconds (rounded to whole steps) or by ``steps`` steps,
        applying the script before every step.  ``callback(scene)`` is called every ``every``
        steps and after the last one.  Returns the number of steps taken."""
        dt = float(self.world.timestep)
        if (duration is None) == (steps is None):
            raise TypeError("advance() takes either a duration (seconds) or steps=n")
        if steps is None:
            duration = float(duration)
            if not duration >= 0 or not math.isfinite(duration / dt):
                raise ValueError(
                    f"duration: expected a number of seconds >= 0 that is a finite number of "
                    f"steps of {dt:g} s, got {duration!r}"
                )
            steps = int(round(duration / dt))
        else:
            if isinstance(steps, bool) or int(steps) != steps or steps < 0:
                raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
            steps = int(steps)
        every = max(1, int(every))
        done = 0
        while done < steps:
            t = self.time
            quiet = self._quiet_steps(t, dt)
            chunk = min(steps - done, every - (done % every) if callback else steps - done)
            if quiet >= 1:
                n = min(chunk, quiet)
            else:
                self._apply_script(t, dt)
                n = 1
            self.world.step(n)
            done += n
            if callback is not None and (done % every == 0 or done == steps):
                callback(self)
        return done

    def run(self, duration: float | None = None, **kw) -> int:
        """Run for ``duration`` seconds, or until the scene's end time if None."""
        if duration is None:
            duration = max(0.0, self.duration - self.time)
        return self.advance(duration, **kw)

    # state -------------------------------------------------------------------------------
    def free_parameters(self) -> dict:
        """``"name.s"`` -> current value, for every constraint that owns free parameters (the
        names are the registry's: ``s``, ``u``/``v`` on a surface, ``s_a``/``u_b``... on a link)."""
        out = {}
        for c in self.spec["constraints"]:
            h = self.objects[c["name"]]
            names = free_names(h)
            if names:
                for name, val in zip(names, h.free_parameters):
                    out[f"{c['name']}.{name}"] = float(val)
        return out

    def current_spec(self) -> dict:
        """The scene spec with every state field replaced by the current state."""
        spec = copy.deepcopy(self.spec)
        named = {**self.bodies, **self.objects, **self._named_obstacles()}
        names = {id(h): n for n, h in named.items()}
        live = world_spec(self.world, names)
        spec["world"] = live["world"]
        spec["world"]["time"] = self.time
        live_bodies = {b["name"]: b for b in live["bodies"]}
        for b in spec["bodies"]:
            lb = live_bodies[b["name"]]
            for k in ("mass", "density", "stretch_stiffness", "bend_stiffness", "radius"):
                b.pop(k, None)  # mass or the material, as the live world has it
            b.update({k: v for k, v in lb.items() if k in _LIVE_BODY_KEYS})
        by_name = {c["name"]: c for c in live["constraints"] + live["probes"]}
        spec["constraints"] = [by_name[c["name"]] for c in spec["constraints"]]
        spec["probes"] = [by_name[p["name"]] for p in spec["probes"]]
        # the world's obstacles at their current pose and friction (a script may have moved
        # them), with the file's names and colours
        colors = {o["name"]: o["color"] for o in spec.get("obstacles", []) if "color" in o}
        spec["obstacles"] = [{**o, **_color(colors, o["name"])} for o in live["obstacles"]]
        return spec


# body keys a saved scene takes from the live world (physics that may have been edited, the
# material as the engine holds it, the state); construction keys stay as the file gave them
_LIVE_BODY_KEYS = (
    "mass",
    "density",
    "stretch_stiffness",
    "bend_stiffness",
    "radius",
    "stretch",
    "bend",
    "damping",
    "state",
)


def _color(colors: dict, name: str) -> dict:
    return {"color": colors[name]} if name in colors else {}


def get_property(handle, prop: str):
    """Read a scripted property; tangent/curvature are the handle's ``target`` in the API."""
    if prop in ("tangent", "curvature") and not hasattr(handle, prop):
        prop = "target"
    return getattr(handle, prop)


def set_property(handle, prop: str, value):
    if prop in ("tangent", "curvature") and not hasattr(handle, prop):
        prop = "target"
    setattr(handle, prop, value)
