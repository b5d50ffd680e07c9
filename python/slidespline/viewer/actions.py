"""What the user's hands do in the 3-D view, as public-API calls on the scene shown: drags on
the curves, surfaces and markers (a probe, or a target moved at the drag speed), gizmos,
clicks (grab the curve or a control point, add a sliding point), deleting a constraint.  No
physics here; everything runs with ``state.lock`` held (see ``app.py``).
"""

from __future__ import annotations

import queue

import numpy as np

import slidespline as ss

from ..registry import kind_of
from .edits import add_constraint, movable_targets, new_name, remove_constraint
from .gui import CLICK_MODES
from .nodes import GRAB
from .picking import nearest_curve_s, nearest_surface_uv, pick


class Actions:
    """The user-action methods of :class:`~slidespline.viewer.app.Viewer` (a mixin: they use
    its ``state``, ``scene``, ``graph``, ``panel``, ``drags``, ``size`` and ``notify``)."""

    # ---- direct manipulation: drags on the curves, surfaces and markers --------------------

    def _drag_callback(self, key: tuple):
        """The callback of a node's drag gesture.  viser runs ``async`` callbacks in order on
        its event loop (sync ones may run out of order in a thread pool); this one only queues
        the event: the simulation thread applies it under the lock before its next steps
        (:meth:`apply_drags`), so a drag never waits for a step nor races with one."""
        generation = self.graph.generation

        async def on_drag(ev) -> None:
            start = np.array(ev.start_position, dtype=float)
            end = np.array(ev.end_position, dtype=float)
            self.drags.put((generation, key, ev.phase, start, end))

        return on_drag

    def apply_drags(self) -> None:
        """Apply the queued drag events (call with the lock held; the loop does, each frame).

        A drag on a curve or surface holds the material point nearest to where it started with
        a probe (``ss.Probe``, a spring of *Probe stiffness*) whose target follows the pointer
        in the plane through that point parallel to the screen (viser's drag plane); release
        removes the probe.  A drag on a constraint's marker moves its target by the pointer's
        displacement in that plane."""
        while True:
            try:
                generation, key, phase, start, end = self.drags.get_nowait()
            except queue.Empty:
                return
            if generation != self.graph.generation:
                continue  # a gesture on a node of a previous scene
            try:
                self._drag_event(key, phase, start, end)
            except (ValueError, KeyError, RuntimeError) as e:
                self.state.hand = None
                self.notify("Drag refused", f"{key[1]}: {e}", color="red")

    def _drag_event(self, key: tuple, phase: str, start, end) -> None:
        st = self.state
        hand = st.hand
        if phase == "start" or hand is None or hand["key"] != key:
            if phase == "end":
                return  # the end of a gesture whose start was dropped
            hand = self._begin_drag(key, start)
        if key[0] == "marker":
            st.goals[key[1]] = hand["target0"] + (end - hand["start"])
        else:
            st.grab[0].target = end + hand["offset"]
        if phase == "end":
            st.hand = None
            if key[0] != "marker":
                self._release_grab()
        self.last_drag = (key, phase, np.array(end))

    def _begin_drag(self, key: tuple, start) -> dict:
        """The start of a drag: the probe on the nearest material point, or the marker's
        target as it is."""
        kind, name = key
        st = self.state
        if kind == "marker":
            h = self.scene.objects[name]
            if not hasattr(h, "target") or kind_of(h).path_property != "target":
                raise ValueError("this constraint has no target to move")
            self._take_over(name)
            # from where the target is going (a drag that starts before the last one's target
            # arrived continues from that goal, not from the point in between)
            target0 = st.goals.get(name, np.array(h.target, dtype=float))
            hand = {"key": key, "start": start, "target0": np.array(target0, dtype=float)}
        else:
            self._release_grab()
            body = self.scene.bodies[name]
            k = self.panel.probe_stiffness()
            if kind == "surface":
                uv = nearest_surface_uv(body, start)
                probe = self.scene.world.add(ss.Probe(body, uv=uv, stiffness=k))
                held = np.asarray(body.evaluate(np.asarray(uv)), dtype=float).reshape(3)
            else:
                s = nearest_curve_s(body, start)
                probe = self.scene.world.add(ss.Probe(body, s, stiffness=k))
                held = np.asarray(body.evaluate(s), dtype=float).reshape(3)
            st.grab = (probe, "probe")
            self.panel.g["release"].disabled = False
            # the pointer moves in the plane through the grab point (on the tube's skin): the
            # target keeps the held point's offset from it, so a drag that does not move
            # leaves the target on the point (no jump)
            hand = {"key": key, "start": start, "offset": held - start}
        st.hand = hand
        return hand

    # ---- gizmos and edits -------------------------------------------------------------------

    def _add_gizmo(self, name: str, position, on_move):
        """A gizmo calling ``on_move(xyz)`` (under the lock) while the user drags it; none
        while *Target gizmos* is off (the grab's always): viser's transform controls still
        take presses when hidden, and a hidden gizmo at a fixed point's target ate every press
        on its sphere (found dragging the shoelace's hand)."""
        graph, st = self.graph, self.state
        if not (self.panel.g["gizmos"].value or name == GRAB):
            return None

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

        return graph.add_gizmo(name, position, True, on_update)

    def show_gizmos(self, on: bool) -> None:
        """*Target gizmos*: a gizmo on every movable target, or none (but the grab's)."""
        with self.state.lock:
            if self.panel.g["gizmos"].value != bool(on):
                self.panel.g["gizmos"].value = bool(on)
            if on:
                for name in movable_targets(self.scene):
                    if name not in self.graph.gizmos:
                        h = self.scene.objects[name]
                        self._add_gizmo(name, h.target, self._target_setter(h))
                return
            for name in [n for n in self.graph.gizmos if n != GRAB]:
                self.graph.gizmos.pop(name).remove()
                self.graph.dragging.discard(name)

    def _target_setter(self, handle):
        """A gizmo's move: the target goes toward it at the drag speed (:meth:`follow`)."""
        name = next((n for n, h in self.scene.objects.items() if h is handle), None)

        def move(xyz):
            if name is None:
                handle.target = xyz
            else:
                self.state.goals[name] = np.array(xyz, dtype=float)

        return move

    def follow(self, dt: float) -> None:
        """Move each dragged target toward its goal by at most ``drag_speed`` scene sizes per
        second over one step of ``dt`` (call with the lock held, before each step): the hand
        moves at a speed the step can follow rather than jumping (see ``DRAG_SPEED``)."""
        st = self.state
        reach = st.drag_speed * self.size * dt
        for name, goal in list(st.goals.items()):
            h = self.scene.objects.get(name)
            if h is None or h.world is None:
                del st.goals[name]
                continue
            now = np.asarray(h.target, dtype=float)
            gap = goal - now
            d = float(np.linalg.norm(gap))
            if d <= reach:
                h.target = goal
                if st.hand is None or st.hand["key"] != ("marker", name):
                    del st.goals[name]  # arrived and no longer held
            else:
                h.target = now + gap * (reach / d)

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
            k = self.panel.probe_stiffness()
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
        if st.hand is not None and st.hand["key"][0] != "marker":
            st.hand = None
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
