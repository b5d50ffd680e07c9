"""Interactive browser viewer (viser): watch and edit a scene while the engine minimises its energy.

    python -m slidespline.viewer [SCENE] [--host H] [--port P] [--open]

The simulation runs in real time in its own thread (as many steps per frame as the timestep
requires, capped); the browser talks to a viser server.  Every interaction is a call of the public
API: dragging a target sets ``c.target``, grabbing the curve adds an ``ss.Probe``, clicking adds an
``ss.SlidingPoint``.  No physics is computed here.  See ``docs/viewer.md``.
"""

from __future__ import annotations

import argparse
import ipaddress
import math
import socket
import sys
import tempfile
import threading
import time
import warnings
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

import slidespline as ss

from .render import Projection, capture
from .scene import Scene, SceneError, list_scenes, load_scene, save_scene, scene_from_text

__all__ = ["Viewer", "ViewerError", "run_viewer", "add_view_parser", "view_main"]

DEFAULT_SCENE = "shoelace"
FPS = 30.0  # frames per wall-clock second (stepping and drawing), default
STEP_BUDGET = 0.75  # fraction of a frame the stepping may use before we fall behind
CURVE_SAMPLES = 240  # points per curve for drawing and for picking
HISTORY = 400  # samples kept for the energy / residual plot

# colours (RGB 0-255)
FIXED_RGB = (40, 200, 90)
SLIDING_RGB = (255, 255, 255)
KNOT_RGB = (255, 200, 60)
INACTIVE_RGB = (110, 110, 110)
PROBE_RGB = (255, 140, 30)
POLYGON_RGB = (120, 160, 255)
CURVE_RGB = ((230, 80, 60), (170, 120, 240), (70, 170, 230), (220, 160, 90), (120, 200, 120))
SURFACE_RGB = ((233, 184, 165), (140, 190, 230), (200, 170, 230), (170, 215, 160))
CLICK_MODES = ("Grab (probe)", "Add sliding point", "Off")


class ViewerError(Exception):
    """A user error when starting the viewer (bad host, port taken): one line, exit status 2."""


# --------------------------------------------------------------------------------------------
# small helpers (geometry for drawing and picking only)


def _rgb(color: Any, default=(200, 200, 200)) -> tuple[int, int, int]:
    """A matplotlib colour string (or RGB tuple) as 0-255 integers."""
    if color is None:
        return default
    try:
        from matplotlib.colors import to_rgb

        return tuple(int(round(255 * c)) for c in to_rgb(color))
    except (ImportError, ValueError):
        return default


def _bright(color, fallback) -> tuple[int, int, int]:
    """``color`` if it shows on the dark background, else ``fallback``."""
    if color is None or (0.3 * color[0] + 0.6 * color[1] + 0.1 * color[2]) < 100:
        return fallback
    return color


def _segments(points: np.ndarray, closed: bool = False) -> np.ndarray:
    """Consecutive points as (N, 2, 3) line segments."""
    p = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    if closed:
        p = np.vstack([p, p[:1]])
    return np.stack([p[:-1], p[1:]], axis=1)


def _ring(radius: float, normal, k: int = 48) -> np.ndarray:
    """A circle of ``radius`` around the origin, perpendicular to ``normal``, as points."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = a - n * (a @ n)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    return radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


def _ray_distance(points: np.ndarray, origin, direction) -> np.ndarray:
    """Distance of each point to the ray ``origin + t * direction`` (t >= 0)."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    rel = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
    t = np.maximum(rel @ d, 0.0)
    return np.linalg.norm(rel - t[:, None] * d, axis=1)


def _grid_faces(m: int, n: int) -> np.ndarray:
    """Triangles (two per cell) of an ``m x n`` vertex grid stored row-major."""
    i, j = np.meshgrid(np.arange(m - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    b, c, d = a + n, a + 1, a + n + 1
    return np.concatenate([np.stack([a, b, c], 1), np.stack([c, b, d], 1)]).astype(np.uint32)


def _net_segments(control: np.ndarray) -> np.ndarray:
    """The control net of a ``(nu, nv, 3)`` grid as (N, 2, 3) line segments."""
    q = np.asarray(control, dtype=np.float32)
    rows = [_segments(q[i]) for i in range(q.shape[0])]
    cols = [_segments(q[:, j]) for j in range(q.shape[1])]
    return np.concatenate(rows + cols)


def _cylinder(base, height: float, radius: float, k: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A vertical (+z) closed cylinder as (vertices, faces), for stakes."""
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    ring = np.stack([radius * np.cos(t), radius * np.sin(t), np.zeros(k)], 1)
    b = np.asarray(base, dtype=float)
    top = ring + [0.0, 0.0, height]
    verts = np.vstack([b + ring, b + top, [b], [b + [0.0, 0.0, height]]])
    i = np.arange(k)
    j = (i + 1) % k
    side = np.concatenate([np.stack([i, j, i + k], 1), np.stack([j, j + k, i + k], 1)])
    caps = np.concatenate(
        [np.stack([np.full(k, 2 * k), j, i], 1), np.stack([np.full(k, 2 * k + 1), i + k, j + k], 1)]
    )
    return verts.astype(np.float32), np.concatenate([side, caps]).astype(np.uint32)


def _is_loopback(host: str) -> bool:
    if host in ("localhost", "ip6-localhost"):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_bind(host: str, port: int, allow_remote: bool) -> None:
    """Refuse a non-loopback host unless allowed (``--host`` given), and a port in use."""
    if not _is_loopback(host) and not allow_remote:
        raise ViewerError(
            f"refusing to bind {host!r}: not a loopback address (pass --host {host} explicitly)"
        )
    if not 0 <= int(port) <= 65535:
        raise ViewerError(f"--port must be in 0..65535, got {port}")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, int(port)))
        except OSError as e:
            if e.errno in (98, 48, 10048):  # EADDRINUSE on Linux / macOS / Windows
                raise ViewerError(
                    f"port {port} on {host} is already in use (choose another with --port)"
                ) from None
            raise ViewerError(f"cannot bind {host}:{port}: {e.strerror or e}") from None


def free_variables(scene: Scene) -> int:
    """Number of free curve parameters s(t) of the active constraints."""
    count = {"SlidingPoint": 1, "RunningKnot": 1, "DoubleSliding": 2}
    return sum(
        count.get(c["type"], 0)
        for c in scene.spec["constraints"]
        if c["name"] in scene.objects and scene.objects[c["name"]].active
    )


# --------------------------------------------------------------------------------------------
# scene bookkeeping: objects added or removed interactively stay in the Scene's spec so that
# save_scene writes them (the Scene has no public add/remove yet)


def _spec_entry(scene: Scene, name: str) -> dict | None:
    return next((c for c in scene.spec["constraints"] if c["name"] == name), None)


def add_constraint(scene: Scene, name: str, entry: dict, handle) -> None:
    """Add a bound constraint handle to the scene under ``name`` (spec + objects)."""
    scene.spec["constraints"].append(entry)
    scene.objects[name] = handle


def remove_constraint(scene: Scene, name: str) -> list[str]:
    """Remove a constraint, the tangent/curvature constraints sharing its s, its script paths
    and events and its attached scenery.  Returns the names removed."""
    dependants = [c["name"] for c in scene.spec["constraints"] if c.get("sliding") == name]
    removed = []
    for dep in dependants:
        removed += remove_constraint(scene, dep)
    handle = scene.objects.pop(name)
    if handle.world is not None:
        scene.world.remove(handle)
    scene.spec["constraints"] = [c for c in scene.spec["constraints"] if c["name"] != name]
    script = scene.spec["script"]
    script["paths"] = [p for p in script["paths"] if p["object"] != name]
    script["events"] = [e for e in script["events"] if e["object"] != name]
    scene._paths = [p for p in scene._paths if p[0]["object"] != name]
    # event indices changed: mark those already past as fired again
    t, dt = scene.time, scene.world.timestep
    scene._fired = {i for i, e in enumerate(script["events"]) if e["time"] <= t - 0.5 * dt}
    scene.spec["scenery"] = [s for s in scene.spec["scenery"] if s.get("attach") != name]
    return removed + [name]


def scene_bounds(frame: dict) -> tuple[np.ndarray, float]:
    """Centre and size (largest extent) of what a captured frame shows."""
    pts = _body_points(frame) + [m["pos"][None] for m in frame["markers"]]
    for it in frame["scenery"]:
        for k in ("center", "start", "end", "base", "tip"):
            if k in it:
                pts.append(np.asarray(it[k], dtype=float).reshape(1, 3))
        if "points" in it:
            pts.append(np.asarray(it["points"], dtype=float))
    allp = np.concatenate(pts) if pts else np.zeros((1, 3))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return 0.5 * (lo + hi), float(max(np.max(hi - lo), 1e-3))


def _body_points(frame: dict) -> list[np.ndarray]:
    """Curve samples and control points, surface meshes and control nets, as (k, 3) arrays."""
    pts = [c["samples"] for c in frame["curves"]] + [c["control"] for c in frame["curves"]]
    for sf in frame.get("surfaces", []):
        pts += [sf["mesh"].reshape(-1, 3), sf["control"].reshape(-1, 3)]
    return pts


def _curves(scene: Scene) -> dict:
    """The scene's curve bodies (surfaces are not picked by clicks)."""
    return {name: b for name, b in scene.bodies.items() if isinstance(b, ss.Curve)}


def closest_curve_point(scene: Scene, origin, direction) -> tuple[str, float, float]:
    """(body name, s, distance) of the curve point nearest to a click ray."""
    s = np.linspace(0.0, 1.0, CURVE_SAMPLES * 2)
    best = ("", 0.0, math.inf)
    for name, curve in _curves(scene).items():
        d = _ray_distance(np.asarray(curve.evaluate(s)).reshape(-1, 3), origin, direction)
        i = int(np.argmin(d))
        if d[i] < best[2]:
            # refine between the neighbours of the best sample
            fine = np.linspace(s[max(i - 1, 0)], s[min(i + 1, len(s) - 1)], 41)
            df = _ray_distance(np.asarray(curve.evaluate(fine)).reshape(-1, 3), origin, direction)
            j = int(np.argmin(df))
            best = (name, float(fine[j]), float(df[j]))
    return best


def closest_control_point(scene: Scene, origin, direction) -> tuple[str, int, float]:
    """(body name, index, distance) of the control point nearest to a click ray."""
    best = ("", 0, math.inf)
    for name, curve in _curves(scene).items():
        d = _ray_distance(np.asarray(curve.control_points), origin, direction)
        i = int(np.argmin(d))
        if d[i] < best[2]:
            best = (name, i, float(d[i]))
    return best


# --------------------------------------------------------------------------------------------
# the viewer state


class ViewerState:
    """What the viewer holds: the scene, the run flags and the scene-node / gizmo handles."""

    def __init__(self, scene: Scene, label: str):
        self.lock = threading.RLock()  # guards the scene (sim thread vs GUI callbacks)
        self.scene = scene
        self.label = label  # shipped scene name or file path, for reset / display
        self.initial = scene.current_spec()  # what Reset goes back to
        self.paused = False
        self.script_on = True
        self.single_steps = 0  # steps requested by the Step button while paused
        self.behind = False  # last frames could not keep real time
        self.dragging: set[str] = set()  # gizmos being dragged (not synced from the world)
        self.grab = None  # (handle, kind) of the probe or control-point grab
        self.nodes: dict[str, Any] = {}  # scene node handles by name
        self.gizmos: dict[str, Any] = {}  # constraint / probe name -> transform controls
        self.history: deque = deque(maxlen=HISTORY)  # (t, energy, residual)
        self.step_us = 0.0  # mean wall time per step, µs
        self.rate = 0.0  # simulated seconds per wall second
        self.error = ""  # last engine error (shown in the readouts)
        self.version = 0  # bumped when the scene's object list changes (GUI rebuilds)


# --------------------------------------------------------------------------------------------
# the viewer


class Viewer:
    """A viser server showing one scene at a time, with the simulation in its own thread."""

    def __init__(
        self, server, scene: Scene, label: str, *, max_substeps: int = 4000, fps: float = FPS
    ):
        self.server = server
        self.frame = 1.0 / float(fps)  # wall-clock seconds per frame
        self.max_substeps = int(max_substeps)
        self.state = ViewerState(scene, label)
        self.size = 1.0
        self._running = True
        self._gui: dict[str, Any] = {}
        self._list_folder = None
        self._list_handles: dict[str, Any] = {}
        self.last_click = None
        self._build_gui()
        self._setup_scene()
        self._thread = threading.Thread(target=self._sim_loop, name="slidespline-sim", daemon=True)
        self._thread.start()

    # ---- lifecycle ------------------------------------------------------------------------

    @property
    def scene(self) -> Scene:
        return self.state.scene

    def read(self, fn):
        """``fn(scene)`` with the lock held: the engine must not be touched while it steps
        (another thread gets "Already mutably borrowed")."""
        with self.state.lock:
            return fn(self.scene)

    @property
    def time(self) -> float:
        """Simulated time of the current scene."""
        return self.read(lambda sc: sc.time)

    def stop(self) -> None:
        """Stop the simulation thread and the server."""
        self._running = False
        self._thread.join(timeout=2.0)
        self.server.stop()

    def set_scene(self, scene: Scene, label: str) -> None:
        """Show another scene (scene picker, file load, reset)."""
        with self.state.lock:
            self._release_grab()
            st = self.state
            st.scene, st.label = scene, label
            st.initial = scene.current_spec()
            st.history.clear()
            st.error = ""
            st.script_on = True
            self._gui["script"].value = True
            self._setup_scene()

    def open(self, name_or_path: str) -> None:
        """Load a shipped scene by name or a scene file by path (SceneError if invalid)."""
        self.set_scene(load_scene(name_or_path), str(name_or_path))

    def reset(self) -> None:
        """Back to the state the current scene was opened with."""
        with self.state.lock:
            self.set_scene(Scene(self.state.initial, self.scene.source), self.state.label)

    def save(self, path) -> Path:
        """Write the current state as a scene TOML file."""
        with self.state.lock:
            return save_scene(self.scene, path)

    # ---- simulation thread ------------------------------------------------------------------

    def _sim_loop(self) -> None:
        """The simulation thread: frames until stopped; an unexpected error pauses and is shown
        (the thread never dies silently)."""
        while self._running:
            try:
                self._frames()
            except Exception as e:  # noqa: BLE001 - keep serving, report in the status line
                import traceback

                traceback.print_exc()
                self.state.paused = True
                self.state.error = f"{type(e).__name__}: {e}"
                time.sleep(self.frame)

    def _frames(self) -> None:
        """Step in real time: each frame, the steps the elapsed wall time calls for (capped)."""
        st = self.state
        last = time.perf_counter()
        debt = 0.0  # simulated seconds owed to the wall clock
        window: deque = deque()  # (wall, sim time) for the rate readout
        while self._running:
            now = time.perf_counter()
            elapsed, last = min(now - last, 0.25), now
            with st.lock:
                dt = self.scene.world.timestep
                n = self._steps_this_frame(elapsed, dt, debt)
                # time owed carries over between frames, but not when paused or behind:
                # a slow frame is lost, never caught up faster than real time
                debt = 0.0 if st.paused or st.behind else max(0.0, debt + elapsed - n * dt)
                if n:
                    self._advance(n)
                window.append((now, self.scene.time))
                while len(window) > 2 and now - window[0][0] > 1.0:
                    window.popleft()
                self._record()
                # drawing only queues messages: do it under the lock so that a scene switch or
                # a deletion never races with a frame of the previous state
                self._draw(self._snapshot())
            if len(window) > 1 and window[-1][0] > window[0][0]:
                st.rate = (window[-1][1] - window[0][1]) / (window[-1][0] - window[0][0])
            self._update_readouts()
            time.sleep(max(0.0, self.frame - (time.perf_counter() - now)))

    def _steps_this_frame(self, elapsed: float, dt: float, debt: float) -> int:
        """Steps owed this frame, capped by the sub-step limit and the frame's time budget."""
        st = self.state
        if st.paused:
            n, st.single_steps = st.single_steps, 0
            st.behind = False
            return n
        want = int((debt + elapsed) / dt)
        budget = STEP_BUDGET * self.frame / max(st.step_us * 1e-6, 1e-7)
        cap = max(1, min(self.max_substeps, int(budget)))
        st.behind = want > cap
        return min(want, cap)

    def _advance(self, n: int) -> None:
        """n steps (script on: through the scene, which applies it); measures the step time."""
        st = self.state
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ss.ConflictWarning)
                if st.script_on:
                    self.scene.advance(steps=n)
                else:
                    self.scene.world.step(n)
        except RuntimeError as e:  # non-finite state: the engine rolled back; pause
            st.paused = True
            st.error = str(e)
            self._notify("Simulation paused", str(e), color="red")
        per = (time.perf_counter() - t0) / n * 1e6
        st.step_us = per if st.step_us == 0 else 0.8 * st.step_us + 0.2 * per

    def _record(self) -> None:
        w = self.scene.world
        h = self.state.history
        if not h or h[-1][0] != self.scene.time:
            h.append((self.scene.time, w.energy(), w.max_residual))

    # ---- scene nodes --------------------------------------------------------------------------

    def _snapshot(self) -> dict:
        """Everything _draw needs, read from the engine (call with the lock held)."""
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
        frame["targets"] = {
            name: np.asarray(self.scene.objects[name].target, dtype=float)
            for name in self.state.gizmos
            if name in self.scene.objects
        }
        return frame

    def _setup_scene(self) -> None:
        """(Re)create every scene node, gizmo and the per-scene GUI for the current scene."""
        st = self.state
        with st.lock:
            frame = self._snapshot()
            center, self.size = scene_bounds(frame)
            curves = [b for b in self.scene.spec["bodies"] if not _is_surface(b)]
            surfaces = [b for b in self.scene.spec["bodies"] if _is_surface(b)]
            self._curve_colors = [
                _bright(_rgb(b.get("color"), None), CURVE_RGB[i % len(CURVE_RGB)])
                for i, b in enumerate(curves)
            ] or [CURVE_RGB[0]]
            self._surface_colors = [
                _bright(_rgb(b.get("color"), None), SURFACE_RGB[i % len(SURFACE_RGB)])
                for i, b in enumerate(surfaces)
            ] or [SURFACE_RGB[0]]
            for h in list(st.nodes.values()) + list(st.gizmos.values()):
                h.remove()
            st.nodes.clear()
            st.gizmos.clear()
            st.dragging.clear()
            self._add_static(frame, center)
            self._add_gizmos()
            self._set_camera(frame, center)
            st.version += 1
            self._rebuild_lists()
            self._sync_params()
            self._draw(self._snapshot())

    def _add_static(self, frame: dict, center: np.ndarray) -> None:
        """Scenery (rings, spheres, segments, polylines) and a faint grid."""
        sc = self.server.scene
        nodes = self.state.nodes
        w = self.size * 0.004
        for i, it in enumerate(frame["scenery"]):
            color = _bright(_rgb(it.get("color"), None), (190, 190, 200))
            name = f"/scenery/{i}"
            if it["type"] == "ring":
                pts = _segments(_ring(it["radius"], it.get("normal", [0, 0, 1])), closed=True)
                nodes[name] = sc.add_line_segments(
                    name, pts, color, thickness=w, position=tuple(it["center"])
                )
            elif it["type"] == "sphere":
                nodes[name] = sc.add_icosphere(
                    name, it["radius"], color, opacity=0.6, position=tuple(it["center"])
                )
            elif it["type"] == "segment":
                pts = _segments(np.array([it["start"], it["end"]]))
                nodes[name] = sc.add_line_segments(name, pts, color, thickness=w * 0.7)
            elif it["type"] == "stake":
                verts, faces = _cylinder(it["base"], it["height"], it.get("radius", 0.01))
                nodes[name] = sc.add_mesh_simple(
                    name, verts, faces, color=color, cast_shadow=False, receive_shadow=False
                )
            elif "points" in it:
                pts = _segments(np.array(it["points"]), closed=it.get("closed", False))
                nodes[name] = sc.add_line_segments(name, pts, color, thickness=w * 0.5)
        cell = 10.0 ** math.floor(math.log10(self.size / 4))
        nodes["/grid"] = sc.add_grid(
            "/grid",
            width=self.size * 2,
            height=self.size * 2,
            cell_size=cell,
            section_size=cell * 5,
            cell_color=(45, 45, 52),
            section_color=(70, 70, 80),
            position=(center[0], center[1], frame_min_z(frame) - 0.02 * self.size),
            visible=self._gui["grid"].value,
        )

    def _add_gizmos(self) -> None:
        """A translation gizmo on every movable target (fixed and sliding points)."""
        for c in self.scene.spec["constraints"]:
            if c["type"] in ("FixedPoint", "FixedControlPoint", "SlidingPoint"):
                h = self.scene.objects[c["name"]]
                self._add_gizmo(c["name"], h.target, self._target_setter(h))

    def _add_gizmo(self, name: str, position, on_move) -> Any:
        """A transform control at ``position`` calling ``on_move(xyz)`` while dragged."""
        st = self.state
        g = self.server.scene.add_transform_controls(
            f"/gizmo/{name}",
            scale=self.size * 0.07,
            disable_rotations=True,
            depth_test=False,
            line_width=2.0,
            position=tuple(float(x) for x in position),
            visible=self._gui["gizmos"].value or name == "__grab__",
        )

        @g.on_update
        def _(ev) -> None:
            if ev.client is None:
                return
            if ev.phase == "start":
                st.dragging.add(name)
                self._take_over(name)
            with st.lock:
                on_move(np.array(ev.target.position, dtype=float))
            if ev.phase == "end":
                st.dragging.discard(name)

        st.gizmos[name] = g
        return g

    def _target_setter(self, handle):
        def move(xyz):
            handle.target = xyz

        return move

    def _take_over(self, name: str) -> None:
        """The user grabbed something the script drives: turn the script off."""
        scripted = {p["object"] for p in self.scene.spec["script"]["paths"]}
        if name in scripted and self.state.script_on:
            self.state.script_on = False
            self._gui["script"].value = False
            self._notify("Script off", f"you took over {name!r}; the scripted paths stopped")

    def _set_camera(self, frame: dict, center: np.ndarray) -> None:
        """Look at the scene along the normal of its [view] plane."""
        pts = np.concatenate(_body_points(frame) or [np.zeros((1, 3))])
        proj = Projection.for_scene(self.scene.view, self.scene.world.gravity, pts)
        position = center + proj.normal * self.size * 1.15
        cam = self.server.initial_camera
        cam.position, cam.look_at, cam.up = tuple(position), tuple(center), tuple(proj.up)
        for client in self.server.get_clients().values():
            client.camera.position = tuple(position)
            client.camera.look_at = tuple(center)
            client.camera.up_direction = tuple(proj.up)

    def _draw(self, frame: dict) -> None:
        """Send the current shapes: curves, control polygons, markers, scenery, probe."""
        show_poly = self._gui["polygon"].value
        with self.server.atomic():
            for i, c in enumerate(frame["curves"]):
                color = self._curve_colors[i % len(self._curve_colors)]
                self._lines(f"/curve/{i}", _segments(c["samples"]), color, 0.008)
                self._lines(f"/polygon/{i}", _segments(c["control"]), POLYGON_RGB, 0.002, show_poly)
                self._points(f"/cpoints/{i}", c["control"], POLYGON_RGB, 0.012, show_poly)
            for i, sf in enumerate(frame.get("surfaces", [])):
                color = self._surface_colors[i % len(self._surface_colors)]
                self._mesh(f"/surface/{i}", sf["mesh"], color)
                net = _net_segments(sf["control"])
                self._lines(f"/net/{i}", net, POLYGON_RGB, 0.002, show_poly)
                cp = sf["control"].reshape(-1, 3)
                self._points(f"/netpoints/{i}", cp, POLYGON_RGB, 0.012, show_poly)
            self._draw_markers(frame)
            self._draw_probe(frame)
            self._move_attached(frame)
            self._sync_gizmos(frame)

    def _lines(self, name, segments, color, width, visible=True) -> None:
        """Line segments ``name``: created once, then only their points are updated (creating
        nodes every frame makes the browser rebuild its buffers)."""
        h = self.state.nodes.get(name)
        if h is None or len(h.points) != len(segments):
            if h is not None:
                h.remove()
            self.state.nodes[name] = self.server.scene.add_line_segments(
                name, segments, color, thickness=self.size * width, visible=visible
            )
            return
        h.points = segments
        if h.visible != visible:
            h.visible = visible

    def _mesh(self, name, grid, color) -> None:
        """A shaded surface mesh from an ``(m, n, 3)`` grid of points: created once, then only
        its vertices are updated."""
        m, n = grid.shape[:2]
        verts = np.ascontiguousarray(grid.reshape(-1, 3), dtype=np.float32)
        h = self.state.nodes.get(name)
        if h is None or len(h.vertices) != len(verts):
            if h is not None:
                h.remove()
            self.state.nodes[name] = self.server.scene.add_mesh_simple(
                name,
                verts,
                _grid_faces(m, n),
                color=color,
                side="double",
                cast_shadow=False,
                receive_shadow=False,
            )
            return
        h.vertices = verts

    def _points(self, name, points, color, size, visible=True) -> None:
        """A point cloud ``name`` (control points), updated in place like :meth:`_lines`."""
        pts = np.asarray(points, dtype=np.float32)
        h = self.state.nodes.get(name)
        if h is None or len(h.points) != len(pts):
            if h is not None:
                h.remove()
            self.state.nodes[name] = self.server.scene.add_point_cloud(
                name,
                pts,
                color,
                point_size=self.size * size,
                point_shape="circle",
                precision="float32",
                visible=visible,
            )
            return
        h.points = pts
        if h.visible != visible:
            h.visible = visible

    def _draw_markers(self, frame: dict) -> None:
        """Fixed points green, sliding points white, knots yellow, inactive grey."""
        sc, nodes = self.server.scene, self.state.nodes
        for m in frame["markers"]:
            name = f"/marker/{m['name']}"
            color = {"fixed": FIXED_RGB, "sliding": SLIDING_RGB}.get(m["style"], SLIDING_RGB)
            if m["kind"] in ("RunningKnot", "DoubleSliding"):
                color = KNOT_RGB
            if not m["active"]:
                color = INACTIVE_RGB
            h = nodes.get(name)
            if h is None or tuple(h.color) != color:
                if h is not None:
                    h.remove()
                nodes[name] = sc.add_icosphere(
                    name, self.size * 0.009, color, subdivisions=2, position=tuple(m["pos"])
                )
            else:
                h.position = tuple(m["pos"])

    def _draw_probe(self, frame: dict) -> None:
        """Each probe (and the grab): a line from the held curve point to its target."""
        for i, p in enumerate(frame["probes"]):
            seg = _segments(np.array([p["from"], p["to"]]))
            self._lines(f"/probe/{i}", seg, PROBE_RGB, 0.003, p["active"])
        name = "/probe/grab"
        if frame["grab"] is not None:
            self._lines(name, _segments(frame["grab"]), PROBE_RGB, 0.004)
        elif name in self.state.nodes:
            self.state.nodes.pop(name).remove()

    def _move_attached(self, frame: dict) -> None:
        """Rings and spheres attached to a constraint follow its target."""
        for i, it in enumerate(frame["scenery"]):
            if "attach" in it and f"/scenery/{i}" in self.state.nodes:
                self.state.nodes[f"/scenery/{i}"].position = tuple(it["center"])

    def _sync_gizmos(self, frame: dict) -> None:
        """Gizmos follow targets moved by the script (except the one being dragged)."""
        st = self.state
        for name, t in frame["targets"].items():
            g = st.gizmos.get(name)
            if g is not None and name not in st.dragging:
                if np.linalg.norm(np.asarray(g.position) - t) > 1e-9 * self.size:
                    g.position = tuple(t)

    # ---- interactions -----------------------------------------------------------------------

    def _on_click(self, ev) -> None:
        """A click in the 3-D view: grab the curve there, or add a sliding point there."""
        mode = self._gui["click"].value
        if mode == "Off" or ev.ray_origin is None:
            return
        with self.state.lock:
            body, s, dist = closest_curve_point(self.scene, ev.ray_origin, ev.ray_direction)
            self.last_click = (mode, body, s, dist / self.size)  # for tests and debugging
            if dist > 0.08 * self.size:
                return  # clicked in empty space
            if mode == CLICK_MODES[1]:
                self.add_sliding_point(body, s)
                return
            cbody, idx, cdist = closest_control_point(self.scene, ev.ray_origin, ev.ray_direction)
            if self._gui["polygon"].value and cdist < min(dist, 0.03 * self.size):
                self.grab_control_point(cbody, idx)
            else:
                self.grab_curve(body, s)

    def add_sliding_point(self, body: str, s: float):
        """A new SlidingPoint at P(s) of ``body`` (kept in the scene: saved with it)."""
        with self.state.lock:
            curve = self.scene.bodies[body]
            target = np.asarray(curve.evaluate(float(s)), dtype=float).reshape(3)
            k = 1
            while f"slide{k}" in self.scene.objects:
                k += 1
            name = f"slide{k}"
            h = self.scene.world.add(ss.SlidingPoint(curve, target=target, s=float(s)))
            entry = {
                "type": "SlidingPoint",
                "name": name,
                "active": True,
                "body": body,
                "target": target.tolist(),
                "s": float(s),
            }
            add_constraint(self.scene, name, entry, h)
            self._add_gizmo(name, target, self._target_setter(h))
            self.state.version += 1
            self._rebuild_lists()
            return h

    def delete(self, name: str) -> None:
        """Remove a constraint (and what depends on it) from the world and the scene."""
        with self.state.lock:
            for gone in remove_constraint(self.scene, name):
                g = self.state.gizmos.pop(gone, None)
                if g is not None:
                    g.remove()
                m = self.state.nodes.pop(f"/marker/{gone}", None)
                if m is not None:
                    m.remove()
            self._rebuild_scenery()
            self.state.version += 1
            self._rebuild_lists()

    def _rebuild_scenery(self) -> None:
        for key in [k for k in self.state.nodes if k.startswith("/scenery/")]:
            self.state.nodes.pop(key).remove()
        frame = self._snapshot()
        grid = self.state.nodes.pop("/grid")
        grid.remove()
        self._add_static(frame, scene_bounds(frame)[0])

    def set_active(self, name: str, active: bool) -> None:
        with self.state.lock:
            self.scene.objects[name].active = bool(active)

    def grab_curve(self, body: str, s: float):
        """Hold P(s) with a probe whose target follows a gizmo."""
        with self.state.lock:
            self._release_grab()
            curve = self.scene.bodies[body]
            k = float(self._gui["stiffness"].value)
            probe = self.scene.world.add(ss.Probe(curve, float(s), stiffness=k))
            self.state.grab = (probe, "probe")
            self._add_gizmo("__grab__", probe.target, self._target_setter(probe))
            self._gui["release"].disabled = False
            return probe

    def grab_control_point(self, body: str, index: int):
        """Hold a control point where it is (FixedControlPoint) and drag it with a gizmo."""
        with self.state.lock:
            self._release_grab()
            curve = self.scene.bodies[body]
            c = self.scene.world.add(ss.FixedControlPoint(curve, int(index)))
            self.state.grab = (c, "control point")
            self._add_gizmo("__grab__", c.target, self._target_setter(c))
            self._gui["release"].disabled = False
            return c

    def _release_grab(self) -> None:
        st = self.state
        if st.grab is not None:
            h, _ = st.grab
            try:  # (a Probe handle has no .world, unlike constraints)
                self.scene.world.remove(h)
            except ValueError:
                pass  # already gone with a previous scene
            st.grab = None
        g = st.gizmos.pop("__grab__", None)
        if g is not None:
            g.remove()
        if "release" in self._gui:
            self._gui["release"].disabled = True

    def release_grab(self) -> None:
        with self.state.lock:
            self._release_grab()

    def _notify(self, title: str, body: str, color: str = "blue") -> None:
        for client in self.server.get_clients().values():
            client.add_notification(title, body, auto_close_seconds=4.0, color=color)

    # ---- GUI ----------------------------------------------------------------------------------

    def _build_gui(self) -> None:
        """The control panel, top to bottom."""
        gui = self.server.gui
        # no image-based lighting: its start-up filtering stalls software (SwiftShader) WebGL
        # for seconds, and the unlit lines and small spheres do not need it
        self.server.scene.configure_environment_map(hdri=None)
        # cheap lights instead, enough to shade the surfaces (no shadows: acne on thin sheets)
        self.server.scene.configure_default_lights(enabled=True, cast_shadow=False)
        s = math.sqrt(0.5)
        self.server.scene.add_light_hemisphere(
            "/lights/hemisphere",
            sky_color=(255, 255, 255),
            ground_color=(90, 90, 110),
            intensity=0.7,
            wxyz=(s, s, 0.0, 0.0),  # three.js' +y sky toward +z
        )
        gui.configure_theme(dark_mode=True, control_width="medium", show_share_button=False)
        gui.set_panel_label("slidespline")
        self._gui_run(gui)
        self._gui_scene(gui)
        self._gui_edit(gui)
        self._gui_readouts(gui)
        self._gui_files(gui)
        self._gui_params(gui)
        self._list_folder = gui.add_folder("Constraints", expand_by_default=False)
        self.server.scene.on_click()(self._on_click)

    def _gui_run(self, gui) -> None:
        """Pause / play / step / reset, the script switch, the view toggles."""
        st = self.state
        row = gui.add_button_group("Run", ("Play", "Pause", "Step", "Reset"))

        @row.on_click
        def _(ev) -> None:
            what = ev.target.value
            if what == "Play":
                st.paused = False
            elif what == "Pause":
                st.paused = True
            elif what == "Step":
                st.paused = True
                st.single_steps += 1
            else:
                self.reset()

        g = self._gui
        g["status"] = gui.add_markdown("")
        g["script"] = gui.add_checkbox("Play scene script", True)

        @g["script"].on_update
        def _(ev) -> None:
            st.script_on = bool(ev.target.value)

        g["polygon"] = gui.add_checkbox("Control polygon", False)
        g["gizmos"] = gui.add_checkbox("Target gizmos", True)
        g["grid"] = gui.add_checkbox("Grid", True)

        @g["gizmos"].on_update
        def _(ev) -> None:
            for name, h in st.gizmos.items():
                h.visible = bool(ev.target.value) or name == "__grab__"

        @g["grid"].on_update
        def _(ev) -> None:
            if "/grid" in st.nodes:
                st.nodes["/grid"].visible = bool(ev.target.value)

    def _gui_scene(self, gui) -> None:
        """Scene picker (every shipped scene) and the scene's description."""
        g = self._gui
        with gui.add_folder("Scene"):
            g["picker"] = gui.add_dropdown(
                "Scene", tuple(list_scenes()), initial_value=DEFAULT_SCENE
            )
            g["about"] = gui.add_markdown("")

        @g["picker"].on_update
        def _(ev) -> None:
            if ev.client is not None:
                self._guarded(lambda: self.open(ev.target.value))

    def _gui_files(self, gui) -> None:
        """Load a scene file (path or upload), save the current state (file or download)."""
        g = self._gui
        with gui.add_folder("Files"):
            g["path"] = gui.add_text("Scene file", "")
            g["load"] = gui.add_button("Load file")
            g["upload"] = gui.add_upload_button("Upload TOML", mime_type=".toml")
            g["save_path"] = gui.add_text("Save as", "")
            g["save"] = gui.add_button("Save TOML")
            g["download"] = gui.add_button("Download TOML")

        @g["load"].on_click
        def _(_) -> None:
            self._guarded(lambda: self.open(g["path"].value.strip()))

        @g["upload"].on_upload
        def _(ev) -> None:
            f = ev.target.value

            def load():
                self.set_scene(scene_from_text(f.content.decode("utf-8"), f.name), f.name)

            self._guarded(load)

        @g["save"].on_click
        def _(_) -> None:
            self._guarded(lambda: self._notify("Saved", str(self.save(g["save_path"].value))))

        @g["download"].on_click
        def _(ev) -> None:
            with tempfile.TemporaryDirectory() as tmp:
                path = self.save(Path(tmp) / f"{self.scene.name}.toml")
                ev.client.send_file_download(path.name, path.read_bytes())

    def _guarded(self, action) -> None:
        """Run a GUI action; scene errors become a red notification instead of a traceback."""
        try:
            action()
        except (SceneError, OSError, ValueError, TypeError, UnicodeDecodeError) as e:
            self._notify("Error", str(e), color="red")

    def _gui_edit(self, gui) -> None:
        """Click mode, probe stiffness and release, numeric target edition."""
        g = self._gui
        with gui.add_folder("Edit"):
            g["click"] = gui.add_dropdown(
                "Click on curve", CLICK_MODES, initial_value=CLICK_MODES[0]
            )
            g["stiffness"] = gui.add_slider("Probe stiffness", 1.0, 1000.0, 1.0, 100.0)
            g["release"] = gui.add_button("Release grab", disabled=True)
            g["edit_which"] = gui.add_dropdown("Target of", ("-",), initial_value="-")
            g["edit_target"] = gui.add_vector3("Target", (0.0, 0.0, 0.0), step=1e-4)

        @g["release"].on_click
        def _(_) -> None:
            self.release_grab()

        @g["stiffness"].on_update
        def _(ev) -> None:
            grab = self.state.grab
            if grab is not None and grab[1] == "probe":
                with self.state.lock:
                    grab[0].stiffness = float(ev.target.value)

        @g["edit_which"].on_update
        def _(ev) -> None:
            with self.state.lock:
                h = self.scene.objects.get(ev.target.value)
                if h is not None:
                    g["edit_target"].value = tuple(float(x) for x in h.target)

        @g["edit_target"].on_update
        def _(ev) -> None:
            if ev.client is None:
                return
            name = g["edit_which"].value
            h = self.scene.objects.get(name)
            if h is not None:
                self._take_over(name)
                with self.state.lock:
                    h.target = np.array(ev.target.value, dtype=float)

    def _gui_params(self, gui) -> None:
        """Timestep, solver, ε, τ, and the curve energies."""
        g = self._gui
        with gui.add_folder("Parameters", expand_by_default=False):
            g["dt"] = gui.add_slider("Timestep (ms)", 0.05, 5.0, 0.05, 1.0)
            g["solver"] = gui.add_dropdown("Solver", ("epsilon", "exact"), initial_value="epsilon")
            g["eps"] = gui.add_slider("log10 ε", -6.0, 0.0, 0.1, -3.0)
            g["tau_auto"] = gui.add_checkbox("τ = 2·timestep", True)
            g["tau"] = gui.add_slider("Baumgarte τ (ms)", 0.1, 50.0, 0.1, 2.0)
            g["body"] = gui.add_dropdown("Body", ("-",), initial_value="-")
            g["stretch"] = gui.add_slider("Stretch", 0.0, 10.0, 0.01, 0.0)
            g["bend"] = gui.add_slider("Bend", 0.0, 1.0, 0.001, 0.0)
            g["damping"] = gui.add_slider("Damping", 0.0, 20.0, 0.1, 0.0)
            g["substeps"] = gui.add_number("Sub-step cap / frame", self.max_substeps, min=1, step=1)

        def world_setter(key, convert):
            def cb(ev) -> None:
                if ev.client is None:
                    return
                with self.state.lock:
                    self._guarded(lambda: convert(ev.target.value))

            g[key].on_update(cb)

        w = lambda: self.scene.world  # noqa: E731
        world_setter("dt", lambda v: setattr(w(), "timestep", v * 1e-3))
        world_setter("solver", lambda v: setattr(w(), "solver", v))
        world_setter("eps", lambda v: setattr(w(), "epsilon", 10.0**v))
        world_setter("tau", lambda v: setattr(w(), "tau", v * 1e-3))
        world_setter(
            "tau_auto", lambda v: setattr(w(), "tau", None if v else g["tau"].value * 1e-3)
        )
        for key in ("stretch", "bend", "damping"):
            world_setter(key, self._body_setter(key))
        world_setter("body", lambda v: self._sync_params())
        world_setter("substeps", lambda v: setattr(self, "max_substeps", max(1, int(v))))

    def _body_setter(self, key: str):
        def set_value(v) -> None:
            body = self.scene.bodies.get(self._gui["body"].value)
            if body is not None:
                setattr(body, key, float(v))

        return set_value

    def _sync_params(self) -> None:
        """Parameter widgets show the current world's values (after a scene change)."""
        g, w = self._gui, self.scene.world
        g["dt"].value = round(w.timestep * 1e3, 4)
        g["solver"].value = w.solver
        g["eps"].value = round(math.log10(w.epsilon), 2)
        g["tau"].value = round(w.tau * 1e3, 3)
        g["tau_auto"].value = "tau" not in self.scene.spec["world"]
        names = tuple(self.scene.bodies)
        if g["body"].options != names:
            g["body"].options = names
        if g["body"].value not in names:
            g["body"].value = names[0]
        body = self.scene.bodies[g["body"].value]
        for key, top in (("stretch", 10.0), ("bend", 1.0), ("damping", 20.0)):
            v = float(getattr(body, key))
            g[key].max = max(top, 4.0 * v)
            g[key].value = v
        targets = tuple(
            c["name"]
            for c in self.scene.spec["constraints"]
            if c["type"] in ("FixedPoint", "FixedControlPoint", "SlidingPoint")
        ) or ("-",)
        g["edit_which"].options = targets
        g["edit_which"].value = targets[0]
        h = self.scene.objects.get(targets[0])
        if h is not None:
            g["edit_target"].value = tuple(float(x) for x in h.target)
        if self._gui["picker"].value != self.scene.name and self.scene.name in list_scenes():
            self._gui["picker"].value = self.scene.name
        self._gui["about"].content = f"**{self.scene.name}** — {self.scene.description}"
        self._gui["save_path"].value = str(Path.cwd() / f"{self.scene.name}-saved.toml")

    def _gui_readouts(self, gui) -> None:
        """Live numbers and the energy / residual plot."""
        import viser.uplot as uplot

        g = self._gui
        with gui.add_folder("Readouts"):
            g["numbers"] = gui.add_markdown("")
            zero = np.zeros(2)
            g["plot"] = gui.add_uplot(
                (zero, zero, zero),
                (
                    uplot.Series(label="t (s)"),
                    uplot.Series(label="energy (J)", stroke="#f5a623", width=2, scale="e"),
                    uplot.Series(label="residual (m)", stroke="#4a90e2", width=2, scale="r"),
                ),
                scales={"x": uplot.Scale(time=False), "e": {"auto": True}, "r": {"auto": True}},
                axes=(
                    uplot.Axis(stroke="#aaa"),
                    uplot.Axis(scale="e", stroke="#f5a623"),
                    uplot.Axis(scale="r", side=1, stroke="#4a90e2"),
                ),
                aspect=1.6,
            )
        self._last_readout = 0.0

    def _update_readouts(self) -> None:
        """Refresh the numbers (5 Hz) and the plot; sync the constraint checkboxes."""
        now = time.perf_counter()
        if now - self._last_readout < 0.2:
            return
        self._last_readout = now
        st = self.state
        with st.lock:
            sc, w = self.scene, self.scene.world
            dofs = sum(np.asarray(b.control_points).size for b in sc.bodies.values())
            active = sum(bool(h.active) for h in w.constraints)
            text = (
                f"| | |\n|---|---|\n"
                f"| time | {sc.time:.3f} s |\n"
                f"| step time | {st.step_us:.1f} µs |\n"
                f"| rate (sim / wall) | {st.rate:.2f} |\n"
                f"| DOFs | {dofs} |\n"
                f"| constraints (active) | {len(w.constraints)} ({active}) |\n"
                f"| free variables | {free_variables(sc)} |\n"
                f"| max residual | {w.max_residual:.2e} m |\n"
                f"| energy | {w.energy():.4e} J |\n"
                f"| conflict | {'yes' if w.conflict else 'no'} |"
            )
            actives = {n: bool(h.active) for n, h in sc.objects.items() if n in self._list_handles}
            hist = np.array(st.history) if len(st.history) > 1 else None
        self._gui["numbers"].content = text
        self._gui["status"].content = self._status_line()
        if hist is not None:
            self._gui["plot"].data = (hist[:, 0], hist[:, 1], hist[:, 2])
        for name, value in actives.items():
            self._list_handles[name].value = value

    def _status_line(self) -> str:
        st = self.state
        run = "**paused**" if st.paused else "**running**"
        slow = " — <span style='color:#ff6b6b'>slower than real time</span>" if st.behind else ""
        err = f"<br><span style='color:#ff6b6b'>{st.error}</span>" if st.error else ""
        return f"{run}, t = {self.scene.time:.3f} s, ×{st.rate:.2f}{slow}{err}"

    def _rebuild_lists(self) -> None:
        """The constraint list: an 'active' checkbox and a delete button per constraint."""
        gui = self.server.gui
        for h in self._list_handles.values():
            h.remove()
        for h in getattr(self, "_list_buttons", []):
            h.remove()
        self._list_handles, self._list_buttons = {}, []
        with self._list_folder:
            for c in self.scene.spec["constraints"]:
                name = c["name"]
                box = gui.add_checkbox(
                    f"{name} ({c['type']})", bool(self.scene.objects[name].active)
                )
                button = gui.add_button(f"Delete {name}", color="red")
                box.on_update(self._active_cb(name))
                button.on_click(lambda _ev, n=name: self.delete(n))
                self._list_handles[name] = box
                self._list_buttons.append(button)

    def _active_cb(self, name: str):
        def cb(ev) -> None:
            if ev.client is not None:
                self.set_active(name, ev.target.value)

        return cb


def _is_surface(body_spec: dict) -> bool:
    return str(body_spec.get("kind", "")).endswith("_surface")


def frame_min_z(frame: dict) -> float:
    """Lowest z of what a frame shows (curves, surfaces, markers, scenery), for the grid."""
    pts = _body_points(frame) + [m["pos"][None] for m in frame["markers"]]
    pts += [np.asarray(it["base"], dtype=float)[None] for it in frame["scenery"] if "base" in it]
    return float(min(np.min(np.asarray(p)[..., 2]) for p in pts)) if pts else 0.0


# --------------------------------------------------------------------------------------------
# entry points


def run_viewer(
    scene: str | Scene | None = None,
    host: str = "127.0.0.1",
    port: int = 8080,
    open_browser: bool = False,
    *,
    allow_remote: bool = False,
    block: bool = True,
    max_substeps: int = 4000,
    fps: float = FPS,
    verbose: bool = True,
) -> Viewer:
    """Serve the viewer on ``http://host:port`` showing ``scene`` (a name, path or Scene;
    default: the shoelace).  ``block=False`` returns the running :class:`Viewer` (call
    ``.stop()``); otherwise serves until Ctrl-C.  A non-loopback ``host`` needs
    ``allow_remote=True`` (``--host`` given explicitly).  Raises :class:`ViewerError` if the
    port is taken or the host is refused."""
    import viser

    if isinstance(scene, Scene):
        sc, label = scene, scene.name
    else:
        label = DEFAULT_SCENE if scene is None else str(scene)
        sc = load_scene(label)
    check_bind(host, port, allow_remote)
    if not _is_loopback(host):
        print(
            f"warning: serving on {host}: anyone who can reach this machine can control it",
            file=sys.stderr,
        )
    server = viser.ViserServer(host=host, port=port, verbose=False)
    if port and server.get_port() != port:  # viser moves to the next port silently
        server.stop()
        raise ViewerError(f"port {port} on {host} is already in use (choose another with --port)")
    viewer = Viewer(server, sc, label, max_substeps=max_substeps, fps=fps)
    shown = "localhost" if host in ("127.0.0.1", "::1") else host
    url = f"http://{shown}:{server.get_port()}"
    if verbose:
        print(f"slidespline viewer on {url}  (scene: {sc.name}; Ctrl-C to stop)", flush=True)
    if open_browser:
        import webbrowser

        webbrowser.open(url)
    if not block:
        return viewer
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        viewer.stop()
    return viewer


def add_view_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``view`` command to an argparse subparsers object (``slidespline view``)."""
    p = subparsers.add_parser(
        "view",
        help="interactive browser viewer",
        description="Serve an interactive viewer of a scene in the browser (viser).",
    )
    _add_arguments(p)
    p.set_defaults(func=view_main)
    return p


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", nargs="?", default=None, help=f"scene name or file ({DEFAULT_SCENE})")
    p.add_argument(
        "--host",
        default=None,
        help="address to bind (default 127.0.0.1; a non-loopback address must be explicit)",
    )
    p.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    p.add_argument("--open", action="store_true", dest="open_browser", help="open a browser")
    p.add_argument("--max-substeps", type=int, default=4000, help="steps per frame at most")


def view_main(args) -> int:
    """Run ``slidespline view`` from parsed arguments; returns the exit status (2 on errors)."""
    host = args.host if args.host is not None else "127.0.0.1"
    try:
        run_viewer(
            args.scene,
            host=host,
            port=args.port,
            open_browser=args.open_browser,
            allow_remote=args.host is not None,
            max_substeps=getattr(args, "max_substeps", 4000),
        )
    except (ViewerError, SceneError) as e:
        print(f"slidespline view: error: {e}", file=sys.stderr)
        return 2
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m slidespline.viewer", description=__doc__)
    _add_arguments(p)
    return view_main(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
