"""The control panel: run controls, scene picker, editing, readouts, files, parameters and the
constraint list.  Widgets only call :class:`~slidespline.viewer.app.Viewer` methods or set the
public API's properties; the per-scene parts (parameter values, target list, constraint list)
are rebuilt by :meth:`Panel.sync_scene` on every scene switch."""

from __future__ import annotations

import html
import math
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..scene import list_scenes
from .edits import free_variables, movable_targets

CLICK_MODES = ("Grab (probe)", "Add sliding point", "Off")
#: the time-scale choices: simulated seconds per wall second (None: as fast as possible)
SPEEDS = {
    "0.1×": 0.1,
    "0.2×": 0.2,
    "0.5×": 0.5,
    "1×": 1.0,
    "2×": 2.0,
    "5×": 5.0,
    "10×": 10.0,
    "as fast as possible": None,
}
BODY_PARAMS = ("stretch", "bend", "damping")  # the body energy weights with sliders
LOG_STEP = 0.05  # log10 slider step (12 % per notch)
LOG_DECADES = 2.0  # log10 sliders span this many decades either side of the scene's value
#: top of the range of a body weight the scene sets to 0 (the paper's energies, SI units)
LOG_ZERO_TOP = {"stretch": 1.0, "bend": -1.0, "damping": 1.0}
PROBE_WDT = 0.5  # default grab stiffness: ω dt of the lightest control point (see sync_probe)
PROBE_MAX_WDT = 1.0  # the stiffest grab the slider allows, the same measure
READOUT_PERIOD = 0.2  # seconds between refreshes of the numbers (5 Hz)


class Panel:
    """The viser GUI of one :class:`Viewer` (``g``: widget handles by key)."""

    def __init__(self, viewer, default_scene: str):
        self.viewer = viewer
        self.server = viewer.server
        self.g: dict[str, Any] = {}
        self._list_handles: dict[str, Any] = {}
        self._list_buttons: list = []
        self._last_readout = 0.0
        self._zero_at_min: dict[str, bool] = {}  # log slider whose left end means 0
        self._build(default_scene)

    def _build(self, default_scene: str) -> None:
        """The control panel, top to bottom, and the lights."""
        gui, scene = self.server.gui, self.server.scene
        # no image-based lighting: its start-up filtering stalls software (SwiftShader) WebGL
        # for seconds, and the unlit lines and small spheres do not need it
        scene.configure_environment_map(hdri=None)
        # cheap lights instead, enough to shade the surfaces; the key light (from above: viser's
        # default lights live in three.js' +y-up frame) casts soft (percentage-closer filtered)
        # shadows, which only the ground receives: every mesh has receive_shadow=False (a thin
        # sheet receiving its own shadow shows acne)
        scene.configure_default_lights(enabled=True, cast_shadow=True)
        s = math.sqrt(0.5)
        scene.add_light_hemisphere(
            "/lights/hemisphere",
            sky_color=(255, 255, 255),
            ground_color=(90, 90, 110),
            intensity=0.7,
            wxyz=(s, s, 0.0, 0.0),  # three.js' +y sky toward +z
        )
        gui.configure_theme(dark_mode=True, control_width="medium", show_share_button=False)
        gui.set_panel_label("slidespline")
        self._run(gui)
        self._scene(gui, default_scene)
        self._edit(gui)
        self._readouts(gui)
        self._files(gui)
        self._params(gui)
        self._list_folder = gui.add_folder("Constraints", expand_by_default=False)

    # ---- folders ----------------------------------------------------------------------------

    def _run(self, gui) -> None:
        """Pause / play / step / reset, the script switch, the view toggles."""
        v, st, g = self.viewer, self.viewer.state, self.g
        row = gui.add_button_group("Run", ("Play", "Pause", "Step", "Reset"))

        @row.on_click
        def _(ev) -> None:
            what = ev.target.value
            if what == "Play":
                v.play()
            elif what == "Pause":
                st.paused = True
            elif what == "Step":
                st.paused = True
                st.single_steps += 1
            else:
                v.guarded(v.reset)

        g["record"] = gui.add_button("Record")

        @g["record"].on_click
        def _(_ev) -> None:
            if v.recording is None:
                v.start_recording()
            else:
                v.guarded(v.stop_recording)

        g["frame"] = gui.add_button("Frame scene")
        g["frame"].on_click(lambda _ev: v.frame_scene())
        g["speed"] = gui.add_dropdown("Time scale", tuple(SPEEDS), initial_value="1×")

        @g["speed"].on_update
        def _(ev) -> None:
            st.time_scale = SPEEDS[ev.target.value]

        g["status"] = gui.add_markdown("")
        g["script"] = gui.add_checkbox("Play scene script", True)

        @g["script"].on_update
        def _(ev) -> None:
            st.script_on = bool(ev.target.value)

        g["polygon"] = gui.add_checkbox("Control polygon", False)
        g["gizmos"] = gui.add_checkbox("Target gizmos", False)
        g["grid"] = gui.add_checkbox("Grid", True)
        g["shadows"] = gui.add_checkbox("Shadows", True)
        g["names"] = gui.add_checkbox("Names", False)

        @g["names"].on_update
        def _(ev) -> None:
            v.graph.show_names = bool(ev.target.value)

        @g["gizmos"].on_update
        def _(ev) -> None:
            v.show_gizmos(bool(ev.target.value))

        @g["shadows"].on_update
        def _(ev) -> None:
            self.server.scene.configure_default_lights(enabled=True, cast_shadow=ev.target.value)

        @g["grid"].on_update
        def _(ev) -> None:
            if "/grid" in v.graph.nodes:
                v.graph.nodes["/grid"].visible = bool(ev.target.value)

    def _scene(self, gui, default_scene: str) -> None:
        """Scene picker (every shipped scene) and the scene's description."""
        v, g = self.viewer, self.g
        with gui.add_folder("Scene"):
            g["picker"] = gui.add_dropdown(
                "Scene", tuple(list_scenes()), initial_value=default_scene
            )
            g["about"] = gui.add_markdown("")

        @g["picker"].on_update
        def _(ev) -> None:
            if ev.client is not None:
                v.guarded(lambda: v.open(ev.target.value))

    def _edit(self, gui) -> None:
        """Click mode, probe stiffness and release, numeric target edition."""
        v, g = self.viewer, self.g
        with gui.add_folder("Edit"):
            g["click"] = gui.add_dropdown(
                "Click on curve", CLICK_MODES, initial_value=CLICK_MODES[0]
            )
            g["stiffness"] = gui.add_slider("log10 probe N/m", -2.0, 0.0, LOG_STEP, -1.0)
            g["release"] = gui.add_button("Release grab", disabled=True)
            g["drag_speed"] = gui.add_slider(
                "Drag speed (sizes/s)", 0.01, 2.0, 0.01, min(v.state.drag_speed, 2.0)
            )
            g["edit_which"] = gui.add_dropdown("Target of", ("-",), initial_value="-")
            g["edit_target"] = gui.add_vector3("Target", (0.0, 0.0, 0.0), step=1e-4)

        @g["release"].on_click
        def _(_) -> None:
            v.release_grab()

        @g["drag_speed"].on_update
        def _(ev) -> None:
            v.state.drag_speed = float(ev.target.value)

        @g["stiffness"].on_update
        def _(ev) -> None:
            v.set_grab_stiffness(self.probe_stiffness())

        @g["edit_which"].on_update
        def _(ev) -> None:
            target = v.read(lambda sc: _target_of(sc, ev.target.value))
            if target is not None:
                g["edit_target"].value = target

        @g["edit_target"].on_update
        def _(ev) -> None:
            if ev.client is not None:
                v.guarded(lambda: v.set_target(g["edit_which"].value, ev.target.value))

    def _readouts(self, gui) -> None:
        """Live numbers and the energy / residual plot."""
        import viser.uplot as uplot

        g = self.g
        with gui.add_folder("Readouts"):
            g["numbers"] = gui.add_markdown("")
            g["forces"] = gui.add_markdown("")
            zero = np.zeros(2)
            self._plot_units = ("J", "m")
            series, axes = plot_layout(*self._plot_units)
            g["plot"] = gui.add_uplot(
                (zero, zero, zero),
                series,
                scales={"x": uplot.Scale(time=False), "e": {"auto": True}, "r": {"auto": True}},
                axes=axes,
                aspect=1.4,
            )

    def _files(self, gui) -> None:
        """Load a scene file (path in the root, or upload), save the current state (file in
        the root, or download)."""
        v, g = self.viewer, self.g
        with gui.add_folder("Files"):
            g["root"] = gui.add_markdown(f"Files are read and written in `{v.paths.root}`")
            g["path"] = gui.add_text("Scene file", "")
            g["load"] = gui.add_button("Load file")
            g["upload"] = gui.add_upload_button("Upload TOML", mime_type=".toml")
            g["save_path"] = gui.add_text("Save as", "")
            g["overwrite"] = gui.add_checkbox("Overwrite", False)
            g["save"] = gui.add_button("Save TOML")
            g["download"] = gui.add_button("Download TOML")

        @g["load"].on_click
        def _(_) -> None:
            v.guarded(lambda: v.load_file(g["path"].value))

        @g["upload"].on_upload
        def _(ev) -> None:
            f = ev.target.value
            v.guarded(lambda: v.open_text(f.content.decode("utf-8"), f.name))

        @g["save"].on_click
        def _(_) -> None:
            overwrite = bool(g["overwrite"].value)
            g["overwrite"].value = False  # a confirmation is good for one save only
            v.guarded(lambda: v.notify("Saved", str(v.save_file(g["save_path"].value, overwrite))))

        @g["download"].on_click
        def _(ev) -> None:
            with tempfile.TemporaryDirectory() as tmp:
                path = v.save(Path(tmp) / f"{v.read(lambda sc: sc.name)}.toml")
                ev.client.send_file_download(path.name, path.read_bytes())

    def _params(self, gui) -> None:
        """Timestep, solver, ε, τ, and the body energies."""
        v, g = self.viewer, self.g
        with gui.add_folder("Parameters", expand_by_default=False):
            g["dt"] = gui.add_slider("Timestep (ms)", 0.1, 10.0, 0.05, 1.0)
            g["solver"] = gui.add_dropdown("Solver", ("epsilon", "exact"), initial_value="epsilon")
            g["eps"] = gui.add_slider("log10 ε", -6.0, 0.0, 0.1, -3.0)
            g["tau_auto"] = gui.add_checkbox("τ = 2·timestep", True)
            g["tau"] = gui.add_slider("Baumgarte τ (ms)", 0.1, 50.0, 0.1, 2.0)
            g["body"] = gui.add_dropdown("Body", ("-",), initial_value="-")
            for key in BODY_PARAMS:
                g[key] = gui.add_slider(f"log10 {key}", -2.0, 2.0, LOG_STEP, 0.0)
            g["values"] = gui.add_markdown("")
            g["substeps"] = gui.add_number("Sub-step cap / frame", v.max_substeps, min=1, step=1)

        def world_setter(key, convert):
            def cb(ev) -> None:
                if ev.client is None:
                    return
                with v.state.lock:
                    v.guarded(lambda: convert(ev.target.value))

            g[key].on_update(cb)

        w = lambda: v.scene.world  # noqa: E731

        def set_dt(x) -> None:
            try:
                v.set_parameter("timestep", lambda y: setattr(w(), "timestep", y), x * 1e-3, " s")
            finally:
                if abs(g["dt"].value - w().timestep * 1e3) > 1e-9:
                    g["dt"].value = w().timestep * 1e3  # refused: the slider goes back
                self.show_values(v.scene)
                self.sync_probe(v.scene)

        world_setter("dt", set_dt)
        world_setter("solver", lambda x: setattr(w(), "solver", x))
        world_setter("eps", lambda x: setattr(w(), "epsilon", 10.0**x))
        world_setter("tau", lambda x: setattr(w(), "tau", x * 1e-3))
        world_setter(
            "tau_auto", lambda x: setattr(w(), "tau", None if x else g["tau"].value * 1e-3)
        )
        for key in BODY_PARAMS:
            world_setter(key, self._body_setter(key))
        world_setter("body", lambda x: self.sync_scene(v.scene))
        world_setter("substeps", lambda x: setattr(v, "max_substeps", max(1, int(x))))

    def _body_setter(self, key: str):
        """A log10 slider of a body energy weight: the slider at its left end is 0 when the
        scene's value is 0 (a log scale has no 0).  Changes go through the stability trial
        (:meth:`Viewer.set_parameter`)."""

        def set_value(x) -> None:
            v = self.viewer
            body = v.scene.bodies.get(self.g["body"].value)
            if body is None:
                return
            current = float(getattr(body, key))
            if current > 0 and abs(float(x) - math.log10(current)) < 0.5 * LOG_STEP:
                return  # the notch the value is on (the browser rounds to the step): no change
            value = 10.0 ** float(x)
            if self._zero_at_min.get(key) and float(x) <= self.g[key].min + 0.5 * LOG_STEP:
                if current == 0.0:
                    return
                value = 0.0
            try:
                v.set_parameter(key, lambda y: setattr(body, key, y), value, "")
            finally:
                self.show_slider(key, float(getattr(body, key)))
                self.show_values(v.scene)

        return set_value

    def show_recording(self, on: bool) -> None:
        """The Record button reads "Stop recording" while recording."""
        self.g["record"].label = "Stop recording" if on else "Record"
        self.g["record"].color = "red" if on else None

    def probe_stiffness(self) -> float:
        """The grab probe's stiffness (N/m) the log10 slider stands for."""
        return 10.0 ** float(self.g["stiffness"].value)

    def sync_probe(self, scene) -> None:
        """The probe stiffness range from the scene: a spring k on a control point of mass m
        (body mass / control points, the lightest body) with the step dt oscillates at
        ω = sqrt(k / m); the probe's force is not in the implicit solve, so an explicit bound
        holds for both integrators: ω dt < 2, and the slider stops at ω dt = ``PROBE_MAX_WDT``
        (measured on the shoelace: a 3 cm pull at ω dt = 4.8 overshoots and leaves the eyelets'
        residual at 2.8 cm after 20 steps; at ω dt = 0.95, 1e-5 m).  Default ω dt =
        ``PROBE_WDT``, the range down two decades."""
        dt = scene.world.timestep
        masses = [
            float(b.mass) / max(1, np.asarray(b.control_points).size // 3)
            for b in scene.bodies.values()
        ]
        m = min(masses, default=1.0)
        # on the slider's notches (the browser rounds to them): the top rounded down
        top = math.floor(math.log10(PROBE_MAX_WDT**2 * m / dt**2) / LOG_STEP) * LOG_STEP
        default = round(math.log10(PROBE_WDT**2 * m / dt**2) / LOG_STEP) * LOG_STEP
        g = self.g["stiffness"]
        g.min, g.max = top - 2.0 - LOG_DECADES, top
        g.value = default

    def show_slider(self, key: str, x: float) -> None:
        """Put slider ``key`` (log10) at value ``x`` (its left end for 0)."""
        g = self.g[key]
        pos = g.min if x <= 0.0 else min(max(math.log10(x), g.min), g.max)
        if abs(g.value - pos) > 1e-12:
            g.value = pos

    def show_values(self, scene) -> None:
        """The values the log sliders stand for, and the world's timestep and integrator."""
        body = scene.bodies.get(self.g["body"].value)
        w = scene.world
        parts = [f"{k} = {float(getattr(body, k)):.4g}" for k in BODY_PARAMS] if body else []
        parts.append(f"timestep = {w.timestep * 1e3:.4g} ms ({w.integrator})")
        self.g["values"].content = ", ".join(parts)

    # ---- per scene ----------------------------------------------------------------------------

    def sync_scene(self, scene) -> None:
        """Every per-scene widget shows ``scene`` (call with the lock held): parameters, the
        target list, picker, description, save name and the constraint list."""
        g, w = self.g, scene.world
        # ranges from the scene's own values: the timestep from 1/10 to 10 times the scene's
        dt = w.timestep * 1e3
        g["dt"].min, g["dt"].max, g["dt"].step = dt / 10.0, dt * 10.0, dt / 20.0
        g["dt"].value = dt
        g["solver"].value = w.solver
        g["eps"].value = round(math.log10(w.epsilon), 2)
        g["tau"].value = round(w.tau * 1e3, 3)
        g["tau_auto"].value = "tau" not in scene.spec["world"]
        names = tuple(scene.bodies)
        if g["body"].options != names:
            g["body"].options = names
        if g["body"].value not in names:
            g["body"].value = names[0]
        body = scene.bodies[g["body"].value]
        # body energies: two decades either side of the scene's value (log10 sliders); a value of
        # 0 gets the decades below LOG_ZERO_TOP[key] and 0 at the left end
        for key in BODY_PARAMS:
            x = float(getattr(body, key))
            centre = math.log10(x) if x > 0 else LOG_ZERO_TOP[key] - LOG_DECADES
            centre = round(centre / LOG_STEP) * LOG_STEP  # ends on the slider's notches
            g[key].min, g[key].max = centre - LOG_DECADES, centre + LOG_DECADES
            self._zero_at_min[key] = x <= 0.0
            self.show_slider(key, x)
        self.show_values(scene)
        self.sync_probe(scene)
        self.sync_targets(scene)
        if g["picker"].value != scene.name and scene.name in list_scenes():
            g["picker"].value = scene.name
        g["about"].content = f"**{scene.name}** — {scene.description}"
        g["save_path"].value = f"{scene.name}-saved.toml"
        g["overwrite"].value = False
        self.rebuild_lists(scene)

    def sync_targets(self, scene) -> None:
        targets = movable_targets(scene) or ("-",)
        self.g["edit_which"].options = targets
        self.g["edit_which"].value = targets[0]
        target = _target_of(scene, targets[0])
        if target is not None:
            self.g["edit_target"].value = target

    def rebuild_lists(self, scene) -> None:
        """The constraint list: an 'active' checkbox and a delete button per constraint."""
        gui, v = self.server.gui, self.viewer
        for h in list(self._list_handles.values()) + self._list_buttons:
            h.remove()
        self._list_handles, self._list_buttons = {}, []
        with self._list_folder:
            for c in scene.spec["constraints"]:
                name = c["name"]
                box = gui.add_checkbox(f"{name} ({c['type']})", bool(scene.objects[name].active))
                button = gui.add_button(f"Delete {name}", color="red")
                box.on_update(self._active_cb(name))
                button.on_click(lambda _ev, n=name: v.guarded(lambda: v.delete(n)))
                self._list_handles[name] = box
                self._list_buttons.append(button)

    def _active_cb(self, name: str):
        def cb(ev) -> None:
            if ev.client is not None:
                self.viewer.set_active(name, ev.target.value)

        return cb

    # ---- readouts ---------------------------------------------------------------------------

    def update_readouts(self, force: bool = False) -> None:
        """Refresh the numbers (5 Hz) and the plot; sync the constraint checkboxes."""
        now = time.perf_counter()
        if not force and now - self._last_readout < READOUT_PERIOD:
            return
        self._last_readout = now
        v = self.viewer
        st = v.state
        with st.lock:
            sc = v.scene
            try:
                w = sc.world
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
                forces = force_table(sc)
            except Exception as e:  # noqa: BLE001 - the readouts must never hide the status
                text = f"readouts unavailable: {type(e).__name__}: {e}"
                forces = ""
            actives = {n: bool(h.active) for n, h in sc.objects.items() if n in self._list_handles}
            hist = np.array(st.history) if len(st.history) > 1 else None
            # set under the lock too: a frame's numbers never land after a newer scene's
            self.g["numbers"].content = text
            self.g["forces"].content = forces
            self.g["status"].content = self.status_line()
            if hist is not None:
                self.plot(hist)
            for name, value in actives.items():
                self._list_handles[name].value = value

    def plot(self, hist: np.ndarray) -> None:
        """Energy and residual over time, each in the SI unit (J, mJ, µJ, ... / m, mm, µm, ...)
        that puts its largest value in [1, 1000): uPlot's default tick labels then show real
        numbers (in J and m, a residual of 1e-6 m was labelled 0 on every tick)."""
        (e, eu), (r, ru) = si_scaled(hist[:, 1], "J"), si_scaled(hist[:, 2], "m")
        if (eu, ru) != self._plot_units:
            self._plot_units = (eu, ru)
            series, axes = plot_layout(eu, ru)
            self.g["plot"].series, self.g["plot"].axes = series, axes
        self.g["plot"].data = (hist[:, 0], e, r)

    def status_line(self) -> str:
        st = self.viewer.state
        run = "**paused**" if st.paused else "**running**"
        if st.waiting:
            run = "**waiting for a browser**"
        rec = self.viewer.recording
        if rec is not None:
            run += f" <span style='color:#ff6b6b'>● recording ({len(rec)} frames)</span>"
        slow = " — <span style='color:#ff6b6b'>slower than real time</span>" if st.behind else ""
        err = f"<br><span style='color:#ff6b6b'>{html.escape(st.error)}</span>" if st.error else ""
        return f"{run}, t = {self.viewer.scene.time:.3f} s, ×{st.rate:.2f}{slow}{err}"


SI_PREFIXES = {-12: "p", -9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}


def si_scaled(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    """``values`` in ``unit`` scaled by 10^-3k, k the multiple of 3 with max |values| in
    [1, 1000) (clamped to p ... G), and the prefixed unit."""
    top = float(np.nanmax(np.abs(values))) if len(values) else 0.0
    if not math.isfinite(top) or top == 0.0:
        return np.asarray(values, dtype=float), unit
    k = min(max(3 * math.floor(math.log10(top) / 3), -12), 9)
    return np.asarray(values, dtype=float) * 10.0**-k, SI_PREFIXES[k] + unit


def plot_layout(energy_unit: str, residual_unit: str) -> tuple:
    """Series and axes of the readout plot, labelled with their units."""
    import viser.uplot as uplot

    series = (
        uplot.Series(label="t (s)"),
        uplot.Series(label=f"energy ({energy_unit})", stroke="#f5a623", width=2, scale="e"),
        uplot.Series(label=f"residual ({residual_unit})", stroke="#4a90e2", width=2, scale="r"),
    )
    axes = (
        uplot.Axis(stroke="#aaa", label="t (s)", labelSize=18),
        uplot.Axis(scale="e", stroke="#f5a623", label=f"energy ({energy_unit})", labelSize=18),
        uplot.Axis(
            scale="r", side=1, stroke="#4a90e2", label=f"residual ({residual_unit})", labelSize=18
        ),
    )
    return series, axes


def force_table(scene) -> str:
    """Each constraint's force on its (first) body in the last step, ``c.force`` (N): its
    magnitude and components, "released" when inactive (a markdown table)."""
    rows = ["| constraint | \\|F\\| (N) | F (N) |", "|---|---|---|"]
    for c in scene.spec["constraints"]:
        h = scene.objects[c["name"]]
        if not bool(h.active):
            rows.append(f"| {c['name']} | released | |")
            continue
        f = np.asarray(h.force, dtype=float)
        xyz = ", ".join(f"{x:.3g}" for x in f)
        rows.append(f"| {c['name']} | {float(np.linalg.norm(f)):.6g} | ({xyz}) |")
    return "\n".join(rows)


def _target_of(scene, name: str):
    h = scene.objects.get(name)
    if h is None or not hasattr(h, "target"):
        return None
    return tuple(float(x) for x in h.target)
