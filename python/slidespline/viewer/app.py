"""The viewer: one scene at a time, its state, and what the user's actions do.

Every interaction is a call of the public API: dragging a target sets ``c.target``, grabbing
the curve adds an ``ss.Probe``, clicking adds an ``ss.SlidingPoint``.  No physics is computed
here.  The engine must not be touched while it steps (another thread gets "Already mutably
borrowed"): everything that reads or writes the scene holds ``state.lock``.

A scene switch (:meth:`Viewer.set_scene`: picker, file, upload, reset) rebuilds the scene graph
from nothing: the grab is released, every node and gizmo of the previous scene is removed, and
bounds, camera, gizmos and the per-scene GUI come from the new scene alone.
"""

from __future__ import annotations

import threading
from collections import deque
from pathlib import Path

import numpy as np

import slidespline as ss

from ..frame import capture
from ..registry import kind_of
from ..scene import Scene, SceneError, load_scene, save_scene, scene_from_text
from .edits import add_constraint, movable_targets, new_name, remove_constraint
from .gui import CLICK_MODES, Panel
from .loop import SimLoop
from .nodes import GRAB, SceneGraph
from .picking import pick
from .security import PathPolicy

DEFAULT_SCENE = "shoelace"
FPS = 30.0  # frames per wall-clock second (stepping and drawing), default
HISTORY = 400  # samples kept for the energy / residual plot
NOTICES = 50  # notifications remembered (for tests and debugging)


class ViewerState:
    """What the viewer holds: the scene and the run flags."""

    def __init__(self, scene: Scene, label: str):
        self.lock = threading.RLock()  # guards the scene (sim thread vs GUI callbacks)
        self.scene = scene
        self.label = label  # shipped scene name or file path, for reset / display
        self.initial = scene.current_spec()  # what Reset goes back to
        self.paused = False
        self.script_on = True
        self.single_steps = 0  # steps requested by the Step button while paused
        self.behind = False  # last frames could not keep real time
        self.grab = None  # (handle, kind) of the probe or control-point grab
        self.history: deque = deque(maxlen=HISTORY)  # (t, energy, residual)
        self.step_us = 0.0  # mean wall time per step, µs
        self.rate = 0.0  # simulated seconds per wall second
        self.error = ""  # last error (shown in the status line)
        self.version = 0  # bumped when the scene's object list changes (GUI rebuilds)


class Viewer:
    """A viser server showing one scene at a time, with the simulation in its own thread.

    ``root`` is the only directory "Load file" and "Save as" may touch (see ``security.py``).
    """

    def __init__(
        self,
        server,
        scene: Scene,
        label: str,
        *,
        max_substeps: int = 4000,
        fps: float = FPS,
        root=None,
        url: str = "",
    ):
        self.server = server
        self.url = url  # what the user opens (with the token)
        self.frame = 1.0 / float(fps)  # wall-clock seconds per frame
        self.max_substeps = int(max_substeps)
        self.paths = PathPolicy(Path.cwd() if root is None else root)
        self.state = ViewerState(scene, label)
        self.notices: deque = deque(maxlen=NOTICES)  # (title, body, color) as shown
        self.last_click = None
        self.graph = SceneGraph(server)
        self.panel = Panel(self, DEFAULT_SCENE)
        self.server.scene.on_click()(self._on_click)
        self.set_scene(scene, label)
        self.loop = SimLoop(self)
        self.loop.start()

    # ---- lifecycle ------------------------------------------------------------------------

    @property
    def scene(self) -> Scene:
        return self.state.scene

    @property
    def size(self) -> float:
        return self.graph.size

    def read(self, fn):
        """``fn(scene)`` with the lock held."""
        with self.state.lock:
            return fn(self.scene)

    @property
    def time(self) -> float:
        """Simulated time of the current scene."""
        return self.read(lambda sc: sc.time)

    def stop(self) -> None:
        """Stop the simulation thread and the server."""
        self.loop.stop()
        self.server.stop()

    def set_scene(self, scene: Scene, label: str) -> None:
        """Show another scene (scene picker, file load, reset): rebuilt from nothing."""
        st = self.state
        with st.lock:
            self._release_grab()
            self.graph.clear()  # before anything reads the new scene through old names
            st.scene, st.label = scene, label
            st.initial = scene.current_spec()
            st.history.clear()
            st.error = ""
            st.single_steps = 0
            st.step_us = 0.0
            st.script_on = True
            self.panel.g["script"].value = True
            self.graph.build(scene, capture(scene), grid_visible=self.panel.g["grid"].value)
            for name in movable_targets(scene):
                h = scene.objects[name]
                self._add_gizmo(name, h.target, self._target_setter(h))
            st.version += 1
            self.panel.sync_scene(scene)
            self.draw()

    def open(self, name_or_path: str) -> None:
        """Load a shipped scene by name or a scene file by path (SceneError if invalid).
        From Python, any path; the GUI's "Load file" goes through :meth:`load_file`."""
        self.set_scene(load_scene(name_or_path), str(name_or_path))

    def load_file(self, text: str) -> None:
        """The GUI's "Load file": a path inside the root only (PathRefused otherwise)."""
        path = self.paths.for_load(text)
        self.set_scene(load_scene(path), str(path))

    def open_text(self, text: str, source: str) -> None:
        """A scene from TOML text (the browser's upload)."""
        self.set_scene(scene_from_text(text, source), source)

    def reset(self) -> None:
        """Back to the state the current scene was opened with."""
        with self.state.lock:
            self.set_scene(Scene(self.state.initial, self.scene.source), self.state.label)

    def save(self, path) -> Path:
        """Write the current state as a scene TOML file (from Python: any path)."""
        with self.state.lock:
            return save_scene(self.scene, path)

    def save_file(self, text: str, overwrite: bool = False) -> Path:
        """The GUI's "Save TOML": a path inside the root only, an existing file only with
        ``overwrite`` (PathRefused otherwise, nothing written)."""
        with self.state.lock:
            return self.paths.save(
                lambda tmp: save_scene(self.scene, tmp), text, overwrite=overwrite
            )

    def play(self) -> None:
        st = self.state
        with st.lock:
            st.error = ""
            st.paused = False

    def guarded(self, action) -> None:
        """Run a GUI action; user errors become a red notification instead of a traceback."""
        try:
            action()
        except (SceneError, OSError, ValueError, TypeError, UnicodeDecodeError) as e:
            self.notify("Error", str(e), color="red")

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        self.notices.append((title, body, color))
        for client in self.server.get_clients().values():
            client.add_notification(title, body, auto_close_seconds=4.0, color=color)

    # ---- drawing ----------------------------------------------------------------------------

    def snapshot(self) -> dict:
        """Everything a frame draws, read from the engine (call with the lock held)."""
        frame = capture(self.scene)
        grab = self.state.grab
        frame["grab"] = None
        if grab is not None:
            h, kind = grab
            if kind == "probe":
                a, b = h.curve.evaluate(float(h.s)), h.target
            else:
                a = b = h.curve.control_points[h.index]
            frame["grab"] = np.array([a, b], dtype=float).reshape(2, 3)
        objects = self.scene.objects
        frame["targets"] = {
            name: np.asarray(objects[name].target, dtype=float)
            for name in self.graph.gizmos
            if name in objects and hasattr(objects[name], "target")
        }
        return frame

    def draw(self) -> None:
        """One frame of the current state (call with the lock held)."""
        self.graph.draw(self.snapshot(), show_poly=self.panel.g["polygon"].value)

    # ---- gizmos and edits -------------------------------------------------------------------

    def _add_gizmo(self, name: str, position, on_move):
        """A gizmo calling ``on_move(xyz)`` (under the lock) while the user drags it."""
        graph, st = self.graph, self.state

        def on_update(ev) -> None:
            if ev.client is None:
                return
            if ev.phase == "start":
                graph.dragging.add(name)
                self._take_over(name)
            with st.lock:
                if graph.gizmos.get(name) is ev.target:  # not a gizmo of a previous scene
                    on_move(np.array(ev.target.position, dtype=float))
            if ev.phase == "end":
                graph.dragging.discard(name)

        visible = self.panel.g["gizmos"].value or name == GRAB
        return graph.add_gizmo(name, position, visible, on_update)

    def _target_setter(self, handle):
        def move(xyz):
            handle.target = xyz

        return move

    def _take_over(self, name: str) -> None:
        """The user grabbed something the script drives: turn the script off."""
        scripted = {p["object"] for p in self.scene.spec["script"]["paths"]}
        if name in scripted and self.state.script_on:
            self.state.script_on = False
            self.panel.g["script"].value = False
            self.notify("Script off", f"you took over {name!r}; the scripted paths stopped")

    def set_target(self, name: str, xyz) -> None:
        """Numeric edition of a movable target."""
        with self.state.lock:
            h = self.scene.objects.get(name)
            if h is None or not hasattr(h, "target"):
                raise ValueError(f"no movable target named {name!r}")
            self._take_over(name)
            h.target = np.array(xyz, dtype=float)

    def set_active(self, name: str, active: bool) -> None:
        with self.state.lock:
            self.scene.objects[name].active = bool(active)

    def _on_click(self, ev) -> None:
        """A click in the 3-D view: grab the curve there, or add a sliding point there."""
        mode = self.panel.g["click"].value
        if mode == "Off" or ev.ray_origin is None:
            return
        with self.state.lock:
            grab_mode = mode == CLICK_MODES[0]
            show_poly = bool(self.panel.g["polygon"].value) and grab_mode
            (what, body, where), dist = pick(
                self.scene, ev.ray_origin, ev.ray_direction, self.size, control_points=show_poly
            )
            self.last_click = (mode, body, where, dist)  # for tests and debugging
            if what == "none":
                return  # clicked in empty space
            if not grab_mode:
                self.add_sliding_point(body, where)
            elif what == "control":
                self.grab_control_point(body, where)
            else:
                self.grab_curve(body, where)

    def add_sliding_point(self, body: str, s: float):
        """A new SlidingPoint at P(s) of ``body`` (kept in the scene: saved with it)."""
        with self.state.lock:
            curve = self.scene.bodies[body]
            target = np.asarray(curve.evaluate(float(s)), dtype=float).reshape(3)
            name = new_name(self.scene, "slide")
            h = self.scene.world.add(ss.SlidingPoint(curve, target=target, s=float(s)))
            # the scene entry as the registry writes it (the kind's ``save``, as save_scene)
            names = {id(b): n for n, b in self.scene.bodies.items()}
            kind = kind_of(h)
            entry = {"type": kind.name, "name": name, **kind.save(h, lambda b: names[id(b)])}
            entry["active"] = True
            add_constraint(self.scene, name, entry, h)
            self._add_gizmo(name, target, self._target_setter(h))
            self.state.version += 1
            self.panel.rebuild_lists(self.scene)
            self.panel.sync_targets(self.scene)
            return h

    def delete(self, name: str) -> None:
        """Remove a constraint (and what depends on it) from the world and the scene."""
        with self.state.lock:
            for gone in remove_constraint(self.scene, name):
                self.graph.remove_object(gone)
            self.graph.rebuild_static(self.snapshot(), grid_visible=self.panel.g["grid"].value)
            self.state.version += 1
            self.panel.rebuild_lists(self.scene)
            self.panel.sync_targets(self.scene)

    def grab_curve(self, body: str, s: float):
        """Hold P(s) with a probe whose target follows a gizmo."""
        with self.state.lock:
            self._release_grab()
            curve = self.scene.bodies[body]
            k = float(self.panel.g["stiffness"].value)
            probe = self.scene.world.add(ss.Probe(curve, float(s), stiffness=k))
            self.state.grab = (probe, "probe")
            self._add_gizmo(GRAB, probe.target, self._target_setter(probe))
            self.panel.g["release"].disabled = False
            return probe

    def grab_control_point(self, body: str, index: int):
        """Hold a control point where it is (FixedControlPoint) and drag it with a gizmo."""
        with self.state.lock:
            self._release_grab()
            curve = self.scene.bodies[body]
            c = self.scene.world.add(ss.FixedControlPoint(curve, int(index)))
            self.state.grab = (c, "control point")
            self._add_gizmo(GRAB, c.target, self._target_setter(c))
            self.panel.g["release"].disabled = False
            return c

    def set_grab_stiffness(self, k: float) -> None:
        with self.state.lock:
            grab = self.state.grab
            if grab is not None and grab[1] == "probe":
                grab[0].stiffness = k

    def _release_grab(self) -> None:
        st = self.state
        if st.grab is not None:
            h, _ = st.grab
            try:
                self.scene.world.remove(h)
            except ValueError:
                pass  # already gone with a previous scene
            st.grab = None
        g = self.graph.gizmos.pop(GRAB, None)
        if g is not None:
            g.remove()
        self.graph.dragging.discard(GRAB)
        self.panel.g["release"].disabled = True

    def release_grab(self) -> None:
        with self.state.lock:
            self._release_grab()
