"""The control panel: run controls, scene picker, editing, readouts, files, parameters and the
constraint list.  Widgets only call :class:`~slidespline.viewer.app.Viewer` methods or set the
public API's properties; the per-scene parts (parameter values, target list, constraint list)
are rebuilt by :meth:`Panel.sync_scene` on every scene switch."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

from ..scene import list_scenes
from .edits import movable_targets
from .readouts import Readouts, force_table, plot_layout, si_scaled  # noqa: F401 (tests' names)
from .sliders import BODY_PARAMS, LOG_DECADES, LOG_STEP, LOG_ZERO_TOP, Sliders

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


class Panel(Sliders, Readouts):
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

    def show_recording(self, on: bool) -> None:
        """The Record button reads "Stop recording" while recording."""
        self.g["record"].label = "Stop recording" if on else "Record"
        self.g["record"].color = "red" if on else None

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


def _target_of(scene, name: str):
    h = scene.objects.get(name)
    if h is None or not hasattr(h, "target"):
        return None
    return tuple(float(x) for x in h.target)
