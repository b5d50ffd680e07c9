"""Time series of a scene run, saved as NPZ (``slidespline run SCENE --record FILE.npz``).

Layout (all arrays, no pickled objects; F frames, B bodies, K free parameters, C constraints):

==================== ============ ==========================================================
key                  shape        meaning
==================== ============ ==========================================================
``format``           ()           ``"slidespline-record-1"``
``scene_name``       ()           scene name
``timestep``         ()           world timestep (s)
``time``             (F,)         simulated time of each frame (s)
``body_names``       (B,)         body names, in scene order
``control_points_i`` (F, n_i, 3)  control points of body i
``velocities_i``     (F, n_i, 3)  control point velocities of body i
``free_names``       (K,)         ``"<constraint>.s"`` (``.s1``/``.s2`` for DoubleSliding)
``free``             (F, K)       free parameter values
``constraint_names`` (C,)         constraint names, in scene order
``constraint_kinds`` (C,)         constraint types (``SlidingPoint``, ...)
``residual``         (F, C)       \\|g\\| of each constraint (also recorded when inactive)
``active``           (F, C)       active flags (bool)
``max_residual``     (F,)         ``world.max_residual`` (over active constraints)
``conflict``         (F,)         ``world.conflict`` (bool)
``energy_names``     (E,)         keys of ``world.energies()`` (kinetic, gravity, ...)
``energies``         (F, E)       the energy terms (J)
``energy``           (F,)         ``world.energy()`` (J)
==================== ============ ==========================================================
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["Recorder", "load_record", "FORMAT"]

FORMAT = "slidespline-record-1"


class Recorder:
    """Collects frames from a Scene; call it (``recorder(scene)``) at each frame time."""

    def __init__(self, scene):
        self.scene = scene
        self.body_names = [b["name"] for b in scene.spec["bodies"]]
        self.constraint_names = [c["name"] for c in scene.spec["constraints"]]
        self.constraint_kinds = [c["type"] for c in scene.spec["constraints"]]
        self.free_names = list(scene.free_parameters())
        self.energy_names = None
        self.rows: dict = {
            k: []
            for k in (
                "time",
                "free",
                "residual",
                "active",
                "max_residual",
                "conflict",
                "energies",
                "energy",
            )
        }
        self.points = [[] for _ in self.body_names]
        self.vel = [[] for _ in self.body_names]

    def __call__(self, scene=None):
        sc = scene or self.scene
        w = sc.world
        self.rows["time"].append(float(sc.time))
        for i, name in enumerate(self.body_names):
            c = sc.bodies[name]
            self.points[i].append(np.array(c.control_points, dtype=float))
            self.vel[i].append(np.array(c.velocities, dtype=float))
        self.rows["free"].append(list(sc.free_parameters().values()))
        hs = [sc.objects[n] for n in self.constraint_names]
        self.rows["residual"].append([float(h.residual) for h in hs])
        self.rows["active"].append([bool(h.active) for h in hs])
        self.rows["max_residual"].append(float(w.max_residual))
        self.rows["conflict"].append(bool(w.conflict))
        en = dict(w.energies())
        if self.energy_names is None:
            self.energy_names = list(en)
        self.rows["energies"].append([float(en.get(k, np.nan)) for k in self.energy_names])
        self.rows["energy"].append(float(w.energy()))

    def __len__(self):
        return len(self.rows["time"])

    def arrays(self) -> dict:
        f = len(self)
        out = {
            "format": np.array(FORMAT),
            "scene_name": np.array(self.scene.name),
            "timestep": np.array(float(self.scene.world.timestep)),
            "time": np.array(self.rows["time"], dtype=float),
            "body_names": np.array(self.body_names, dtype=str),
            "free_names": np.array(self.free_names, dtype=str).reshape(-1),
            "free": np.array(self.rows["free"], dtype=float).reshape(f, len(self.free_names)),
            "constraint_names": np.array(self.constraint_names, dtype=str).reshape(-1),
            "constraint_kinds": np.array(self.constraint_kinds, dtype=str).reshape(-1),
            "residual": np.array(self.rows["residual"], dtype=float).reshape(
                f, len(self.constraint_names)
            ),
            "active": np.array(self.rows["active"], dtype=bool).reshape(
                f, len(self.constraint_names)
            ),
            "max_residual": np.array(self.rows["max_residual"], dtype=float),
            "conflict": np.array(self.rows["conflict"], dtype=bool),
            "energy_names": np.array(self.energy_names or [], dtype=str).reshape(-1),
            "energies": np.array(self.rows["energies"], dtype=float).reshape(
                f, len(self.energy_names or [])
            ),
            "energy": np.array(self.rows["energy"], dtype=float),
        }
        for i in range(len(self.body_names)):
            out[f"control_points_{i}"] = np.array(self.points[i], dtype=float)
            out[f"velocities_{i}"] = np.array(self.vel[i], dtype=float)
        return out

    def save(self, path) -> Path:
        path = Path(path)
        with open(path, "wb") as fh:  # keep the exact name (np.savez would append .npz)
            np.savez_compressed(fh, **self.arrays())
        return path


def load_record(path) -> dict:
    """Read a record NPZ into a dict of arrays; ValueError if it is not one."""
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: not a readable NPZ file ({e})") from None
    if str(data.get("format", "")) != FORMAT:
        raise ValueError(f"{path}: not a slidespline record (missing format = {FORMAT!r})")
    for k in ("scene_name", "format"):
        data[k] = str(data[k])
    return data
