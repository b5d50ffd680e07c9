"""The viewer: one scene at a time, its state, and what the user's actions do.

Every interaction is a call of the public API: dragging a target sets ``c.target``, grabbing
the curve adds an ``ss.Probe``, clicking adds an ``ss.SlidingPoint``.  No physics is computed
here.  The engine must not be touched while it steps (another thread gets "Already mutably
borrowed"): everything that reads or writes the scene holds ``state.lock``.

A scene switch (:meth:`Viewer.set_scene`: picker, file, upload, reset) rebuilds the scene graph
from nothing: the grab is released, every node and gizmo of the previous scene is removed, and
bounds, camera, gizmos and the per-scene GUI come from the new scene alone.

What the user's hands do in the 3-D view (drags, gizmos, clicks, grabs, deletions) is
:class:`~.actions.Actions`, which :class:`Viewer` extends; the control panel is ``gui.py``.
"""

from __future__ import annotations

import queue
import threading
from collections import deque
from pathlib import Path

import numpy as np

import slidespline as ss

from ..frame import capture
from ..registry import kind_of
from ..scene import Scene, SceneError, load_scene, save_scene, scene_from_text
from .actions import Actions
from .edits import movable_targets
from .gui import Panel
from .loop import SimLoop
from .nodes import SceneGraph
from .obstacles import capture_obstacles
from .params import ParameterRefused, set_checked
from .recording import MAX_FRAMES, Recording
from .security import PathPolicy
from .worldscene import WorldScene

DEFAULT_SCENE = "shoelace"
FPS = 30.0  # frames per wall-clock second (stepping and drawing), default
HISTORY = 400  # samples kept for the energy / residual plot
NOTICES = 50  # notifications remembered (for tests and debugging)
#: the speed (scene sizes per simulated second) at which a dragged target (a marker or a
#: gizmo) follows the pointer.  A target that jumps makes the constraint pull its point there
#: within the stabilisation's tau = 2 dt: dragging the shoelace's hand (a FixedPoint) 5.4 cm
#: in one move raised a DivergenceError within 16 steps, and even a smooth pull at 0.1 m/s
#: (0.5 sizes/s) made the middle eyelets' s(t) oscillate with period 2 steps (|s'| growing to
#: 20/s) until the guard stopped it; at 0.15 sizes/s (0.031 m/s), moved every step, the same
#: 5.4 cm pull keeps every holding eyelet within 8e-7 m (tests/test_viewer_grab.py; World(
#: newton_iterations=10) survives a 0.4 m/s pull, but at 4.7 mm and 2.3 ms a step)
DRAG_SPEED = 0.15


def marker_axis(h):
    """The axis of a sliding point's ring: the curve's tangent P'(s), or a surface point's
    normal (the ring lies in the surface); None for other constraints."""
    if h is None or kind_of(h).name not in ("SlidingPoint", "RunningKnot"):
        return None
    body = h.curve
    if isinstance(body, ss.Surface):
        uv = np.asarray(h.uv, dtype=float)
        return np.asarray(body.normal(uv), dtype=float).reshape(3)
    return np.asarray(body.derivative(float(h.s)), dtype=float).reshape(3)


class ViewerState:
    """What the viewer holds: the scene and the run flags."""

    def __init__(self, scene: Scene, label: str):
        self.lock = threading.RLock()  # guards the scene (sim thread vs GUI callbacks)
        self.scene = scene
        self.label = label  # shipped scene name or file path, for reset / display
        self.initial = scene.current_spec()  # what Reset goes back to
        self.paused = True  # until the first browser connects (``waiting``)
        self.waiting = True  # the clock starts when a browser first connects
        self.time_scale: float | None = 1.0  # simulated / wall seconds; None: as fast as possible
        self.script_on = True
        self.single_steps = 0  # steps requested by the Step button while paused
        self.behind = False  # last frames could not keep real time
        self.grab = None  # (handle, kind) of the probe or control-point grab
        self.goals: dict = {}  # constraint name -> where its dragged target is going
        self.drag_speed = DRAG_SPEED  # scene sizes per simulated second (see DRAG_SPEED)
        self.hand = None  # the drag in progress: {"key", "start", "offset" | "target0"}
        self.history: deque = deque(maxlen=HISTORY)  # (t, energy, residual)
        self.step_us = 0.0  # mean wall time per step, µs
        self.rate = 0.0  # simulated seconds per wall second
        self.error = ""  # last error (shown in the status line)
        self.version = 0  # bumped when the scene's object list changes (GUI rebuilds)


class Viewer(Actions):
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
        on_frame=None,
    ):
        self.server = server
        #: ``on_frame(world, t)``: called under the lock before each frame's steps (it may
        #: move obstacles: kinematic obstacles of a World given to ``ss.view``)
        self.on_frame = on_frame
        self.url = url  # what the user opens (with the token)
        self.frame = 1.0 / float(fps)  # wall-clock seconds per frame
        self.max_substeps = int(max_substeps)
        self.paths = PathPolicy(Path.cwd() if root is None else root)
        self.state = ViewerState(scene, label)
        self.notices: deque = deque(maxlen=NOTICES)  # (title, body, color) as shown
        self.last_click = None
        self.last_drag = None  # (key, phase, pointer) of the last drag event applied
        self._refused = None  # (what, message) of the last parameter change refused
        self.recording: Recording | None = None  # the Record button's recording in progress
        self.last_recording = None  # (npz path, gif path, rendering thread) of the last one
        self.graph = SceneGraph(server)
        self.drags: queue.SimpleQueue = queue.SimpleQueue()  # drag events, in arrival order
        self.graph.drag_handler = self._drag_callback
        self.panel = Panel(self, DEFAULT_SCENE)
        self.server.scene.on_click()(self._on_click)
        self.server.on_client_connect(self._on_connect)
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
            st.hand = None
            st.goals = {}
            if self.recording is not None:
                self.stop_recording()  # the record's columns belong to the previous scene
            self.graph.clear()  # before anything reads the new scene through old names
            if st.waiting and self.graph.generation > 0:
                st.waiting, st.paused = False, False  # another scene asked for: run it
            st.scene, st.label = scene, label
            st.initial = scene.current_spec()
            st.history.clear()
            st.error = ""
            st.single_steps = 0
            st.step_us = 0.0
            st.script_on = True
            self.panel.g["script"].value = True
            frame = capture(scene)
            frame["obstacles"] = capture_obstacles(scene.world, self.graph.center, self.size)
            self.graph.build(scene, frame, grid_visible=self.panel.g["grid"].value)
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
        """Back to the state the current scene was opened with (a World given to ``ss.view``:
        its state, obstacle fields and targets then, :meth:`WorldScene.reset`)."""
        with self.state.lock:
            if isinstance(self.scene, WorldScene):
                self._release_grab()
                self.scene.reset()
                self.set_scene(self.scene, self.state.label)
                return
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

    def set_parameter(self, label: str, setter, value: float, unit: str) -> None:
        """A panel change of a world or body parameter, kept only if the step stays stable
        (``params.set_checked``: a trial run from the current state, then put back); refused
        with a message naming the stable range otherwise (ParameterRefused, a ValueError)."""
        with self.state.lock:
            w = self.scene.world
            old = {"timestep": lambda: w.timestep}.get(label)
            if old is None:
                body = self.scene.bodies[self.panel.g["body"].value]
                current = float(getattr(body, label))
            else:
                current = float(old())
            key = (self.graph.generation, label, float(value), current)
            if self._refused is not None and self._refused[0] == key:
                raise ParameterRefused(self._refused[1])  # the slider repeats a refused value
            try:
                set_checked(w, self.size, label, setter, value, current, unit)
            except ParameterRefused as e:
                self._refused = (key, str(e))
                raise

    def _on_connect(self, client) -> None:
        """The first browser starts the clock: the scene runs from t = 0 as the user sees it
        (a scripted scene was over before the page opened)."""
        st = self.state
        with st.lock:
            if st.waiting:
                st.waiting, st.paused = False, False

    def frame_scene(self) -> None:
        """The "Frame scene" button: the camera a fresh open of the scene sets."""
        with self.state.lock:
            self.graph.set_camera(self.scene, self.snapshot())

    def play(self) -> None:
        st = self.state
        with st.lock:
            st.error = ""
            st.waiting = False
            st.paused = False

    def guarded(self, action) -> None:
        """Run a GUI action; user errors become a red notification instead of a traceback."""
        try:
            action()
        except (SceneError, OSError, ValueError, TypeError, UnicodeDecodeError) as e:
            self.notify("Error", str(e), color="red")

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        if self.notices and self.notices[-1] == (title, body, color):
            return  # the same again (a slider repeating a refused value): shown already
        self.notices.append((title, body, color))
        for client in self.server.get_clients().values():
            client.add_notification(title, body, auto_close_seconds=4.0, color=color)

    # ---- drawing ----------------------------------------------------------------------------

    def snapshot(self) -> dict:
        """Everything a frame draws, read from the engine (call with the lock held)."""
        frame = capture(self.scene)
        frame["obstacles"] = capture_obstacles(self.scene.world, self.graph.center, self.size)
        grab = self.state.grab
        frame["grab"] = None
        if grab is not None:
            h, kind = grab
            if kind == "probe" and h.uv is not None:
                a, b = h.curve.evaluate(np.asarray(h.uv, dtype=float)), h.target
            elif kind == "probe":
                a, b = h.curve.evaluate(float(h.s)), h.target
            else:
                a = b = h.curve.control_points[h.index]
            frame["grab"] = np.array([a, b], dtype=float).reshape(2, 3)
        objects = self.scene.objects
        for m in frame["markers"]:
            axis = marker_axis(objects.get(m["name"]))
            if axis is not None:
                m["axis"] = axis
        frame["targets"] = {
            name: np.asarray(objects[name].target, dtype=float)
            for name in self.graph.gizmos
            if name in objects and hasattr(objects[name], "target")
        }
        return frame

    def draw(self) -> None:
        """One frame of the current state (call with the lock held); kept by the recording."""
        frame = self.snapshot()
        self.graph.draw(frame, show_poly=self.panel.g["polygon"].value)
        rec = self.recording
        if rec is not None:
            if rec.scene is not self.scene or rec.version != self.state.version:
                self.stop_recording()  # a constraint added or deleted: the columns changed
            else:
                rec.add(self.scene, frame)
                if len(rec) >= MAX_FRAMES:
                    self.stop_recording()

    # ---- recording ----------------------------------------------------------------------------

    def start_recording(self) -> None:
        """The Record button: keep every drawn frame from now (``recording.py``)."""
        with self.state.lock:
            if self.recording is None:
                self.recording = Recording(self.scene, self.state.version, self.frame)
                self.recording.add(self.scene, self.snapshot())  # the state it starts from
                self.panel.show_recording(True)

    def stop_recording(self):
        """Stop: the ``.npz`` record is written in the root now, the GIF in the background.
        Returns (npz, gif, thread), or None when nothing was recorded."""
        with self.state.lock:
            rec, self.recording = self.recording, None
            self.panel.show_recording(False)
            if rec is None or len(rec) == 0:
                self.notify("Recording", "nothing recorded (the simulation did not run)")
                return None
            self.last_recording = rec.save(self.paths, self.scene.name)
            npz, gif, _ = self.last_recording
            self.notify("Recorded", f"{len(rec)} frames: {npz.name}; {gif.name} being drawn")
            return self.last_recording
