"""The simulation thread: real-time stepping, one drawn frame per wall-clock frame.

Each frame takes ``n = floor((debt + k * elapsed) / dt)`` steps (``k`` the time scale, 0.1 ... 10;
*as fast as possible*: the whole budget), capped by the sub-step limit and by
a time budget of ``STEP_BUDGET`` of the frame (from the measured mean step time).  Time owed
carries over between frames, but not when paused or behind: a slow frame is lost, never caught
up faster than real time.  Any exception in a frame (stepping, capture, drawing) pauses the
simulation and is shown in the status line and a notification: the picture never freezes while
the status says "running".
"""

from __future__ import annotations

import threading
import time
import traceback
import warnings
from collections import deque

import slidespline as ss

STEP_BUDGET = 0.75  # fraction of a frame the stepping may use before we fall behind
MAX_ELAPSED = 0.25  # wall seconds one frame may account for (after a stall)
RATE_WINDOW = 1.0  # wall seconds over which the sim/wall rate is measured


class SimLoop:
    """Runs ``viewer``'s scene in a daemon thread until :meth:`stop`."""

    def __init__(self, viewer):
        self.viewer = viewer
        self.running = True
        self.frames = 0  # frames completed (drawn) since start
        self.failures = 0  # frames that raised
        self._thread = threading.Thread(target=self._run, name="slidespline-sim", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self.running = False
        self._thread.join(timeout=2.0)

    def _run(self) -> None:
        st = self.viewer.state
        while self.running:
            try:
                self._frames()
            except Exception as e:  # noqa: BLE001 - keep serving, report in the status line
                self.failures += 1
                message = f"{type(e).__name__}: {e}"
                with st.lock:
                    first = message != st.error
                    st.paused = True
                    st.error = message
                if first:  # once per distinct error, not once per frame
                    traceback.print_exc()
                try:
                    if first:
                        self.viewer.notify("Simulation paused", message, color="red")
                    self.viewer.panel.update_readouts(force=True)
                except Exception:  # noqa: BLE001 - the thread must outlive a broken panel
                    traceback.print_exc()
                time.sleep(self.viewer.frame)

    def _frames(self) -> None:
        """Step in real time: each frame, the steps the elapsed wall time calls for (capped)."""
        v = self.viewer
        st = v.state
        last = time.perf_counter()
        debt = 0.0  # simulated seconds owed to the wall clock
        window: deque = deque()  # (wall, sim time) for the rate readout
        while self.running:
            now = time.perf_counter()
            elapsed, last = min(now - last, MAX_ELAPSED), now
            with st.lock:
                v.apply_drags()  # the user's hand first: the steps below see it
                scene = v.scene
                if v.on_frame is not None:  # the user's kinematics (ss.view(world, on_frame=))
                    v.on_frame(scene.world, scene.time)
                dt = scene.world.timestep
                n = self.steps_this_frame(elapsed, dt, debt)
                owed = debt + elapsed * (st.time_scale or 0.0)
                debt = 0.0 if st.paused or st.behind else max(0.0, owed - n * dt)
                if n:
                    self.advance(n)
                window.append((now, scene.time))
                while len(window) > 2 and now - window[0][0] > RATE_WINDOW:
                    window.popleft()
                if window[0][1] > window[-1][1]:  # the scene changed (or was reset)
                    window.clear()
                    window.append((now, scene.time))
                self.record()
                # drawing only queues messages: do it under the lock so that a scene switch or
                # a deletion never races with a frame of the previous state
                v.draw()
            if len(window) > 1 and window[-1][0] > window[0][0]:
                # never negative: a reset or switch clears the window above
                st.rate = max(0.0, window[-1][1] - window[0][1]) / (window[-1][0] - window[0][0])
            self.frames += 1
            v.panel.update_readouts()
            time.sleep(max(0.0, v.frame - (time.perf_counter() - now)))

    def steps_this_frame(self, elapsed: float, dt: float, debt: float) -> int:
        """Steps owed this frame, capped by the sub-step limit and the frame's time budget."""
        v = self.viewer
        st = v.state
        if st.paused:
            n, st.single_steps = st.single_steps, 0
            st.behind = False
            return n
        budget = STEP_BUDGET * v.frame / max(st.step_us * 1e-6, 1e-7)
        cap = max(1, min(v.max_substeps, int(budget)))
        if st.time_scale is None:  # as fast as possible: the whole budget, never "behind"
            st.behind = False
            return cap
        want = int((debt + elapsed * st.time_scale) / dt)
        st.behind = want > cap
        return min(want, cap)

    def advance(self, n: int) -> None:
        """n steps (script on: through the scene, which applies it); measures the step time.
        While a dragged target is on its way (``state.goals``), one step at a time, the target
        moved before each (:meth:`Viewer.follow`)."""
        v = self.viewer
        st = v.state
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ss.ConflictWarning)
                done = 0
                while done < n:
                    k = 1 if st.goals else n - done
                    if st.goals:
                        v.follow(v.scene.world.timestep)
                    if st.script_on:
                        v.scene.advance(steps=k)
                    else:
                        v.scene.world.step(k)
                    done += k
        except RuntimeError as e:  # non-finite state: the engine rolled back; pause
            st.paused = True
            st.error = str(e)
            v.notify("Simulation paused", str(e), color="red")
        per = (time.perf_counter() - t0) / n * 1e6
        st.step_us = per if st.step_us == 0 else 0.8 * st.step_us + 0.2 * per

    def record(self) -> None:
        v = self.viewer
        w = v.scene.world
        h = v.state.history
        if not h or h[-1][0] != v.scene.time:
            h.append((v.scene.time, w.energy(), w.max_residual))
