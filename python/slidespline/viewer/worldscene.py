"""A World built in Python, shown by the viewer as a scene (``ss.view(world)``).

The viewer works on a :class:`~slidespline.scene.Scene` (a world plus the file's sections); a
``WorldScene`` is one around a live world that no file describes: its ``spec`` is the world's
sections as ``save_scene`` would write them (``scene.state.world_spec``), with no script, no
scenery and the ``view`` given, and ``bodies`` / ``objects`` are the world's own handles, so
what the user holds (obstacles included, which the file format does not have yet) is what the
viewer steps.  *Reset* puts back the state, obstacle fields and constraint targets it had when
the viewer opened it.
"""

from __future__ import annotations

import numpy as np

from ..scene import Scene
from ..scene.state import world_spec

#: obstacle fields a Reset puts back (every field of every kind, by name)
OBSTACLE_FIELDS = ("point", "normal", "center", "radius", "axis", "length", "a", "b",
                   "half_extents", "rotation", "tube_radius", "friction")  # fmt: skip


def _plain(value):
    """An obstacle field as its setter takes it: None, a float, or nested lists."""
    if value is None:
        return None
    a = np.asarray(value, dtype=float)
    return float(a) if a.ndim == 0 else a.tolist()


class WorldScene(Scene):
    """A Scene around ``world`` (not rebuilt from a spec: the world is the user's)."""

    def __init__(self, world, name: str = "world", *, view: dict | None = None):
        import slidespline as ss

        if not isinstance(world, ss.World):
            raise TypeError(f"world: expected a slidespline.World, got {type(world).__name__}")
        if not isinstance(name, str) or not name:
            raise ValueError(f"name: expected a non-empty string, got {name!r}")
        # names as save_scene gives them (curve0, surface1, slidingpoint2, probe0, ...)
        names: dict = {}
        for i, b in enumerate(world.bodies):
            kind = "surface" if isinstance(b, ss.Surface) else "curve"
            names[id(b)] = f"{kind}{i}"
        for i, h in enumerate(world.constraints):
            names[id(h)] = f"{type(h).__name__.lower()}{i}"
        for i, h in enumerate(world.probes):
            names[id(h)] = f"probe{i}"
        spec = world_spec(world, names)
        spec["scene"] = {"name": name, "description": "a World built in Python (ss.view)"}
        spec["script"] = {"duration": 1e6, "paths": [], "events": []}
        spec["scenery"] = []
        spec["view"] = dict(view or {})
        self.spec = spec
        self.source = f"<{name}>"
        self.world = world
        self.bodies = {names[id(b)]: b for b in world.bodies}
        self.objects = {names[id(h)]: h for h in [*world.constraints, *world.probes]}
        self._time_offset = 0.0
        self._fired = set()
        self._paths = []
        self._initial = self._state()

    def _state(self):
        """What Reset puts back: the engine's snapshot, obstacle fields, targets, flags."""
        fields = [
            {k: _plain(getattr(ob, k)) for k in OBSTACLE_FIELDS if hasattr(ob, k)}
            for ob in self.world.obstacles
        ]
        targets = {
            n: np.array(h.target, dtype=float)
            for n, h in self.objects.items()
            if hasattr(h, "target") and np.ndim(h.target) == 1
        }
        active = {n: bool(h.active) for n, h in self.objects.items()}
        return self.world.snapshot(), list(self.world.obstacles), fields, targets, active

    def reset(self) -> None:
        """Back to the state the viewer opened it with (ValueError if the world's objects
        changed since in a way the engine's snapshot cannot be put back into)."""
        snap, obstacles, fields, targets, active = self._initial
        for ob, values in zip(obstacles, fields):
            if ob.world is self.world:
                for k, v in values.items():
                    setattr(ob, k, v)
        for n, t in targets.items():
            if n in self.objects and self.objects[n].world is self.world:
                self.objects[n].target = t
        for n, a in active.items():
            if n in self.objects and self.objects[n].world is self.world:
                self.objects[n].active = a
        try:
            self.world.restore(snap)
        except (ValueError, RuntimeError) as e:
            raise ValueError(f"reset: the world's objects changed since it was opened ({e})") from e
