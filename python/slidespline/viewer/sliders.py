"""The panel's Parameters folder and the log10 sliders: timestep, solver, ε, τ, the body
energy weights (a slider at its left end is 0 when the scene's value is 0) and the grab
probe's stiffness range.  :class:`Sliders` is a :class:`~slidespline.viewer.gui.Panel` mixin
(it uses its ``viewer``, ``g``, ``_zero_at_min`` and ``sync_scene``)."""

from __future__ import annotations

import math

import numpy as np

BODY_PARAMS = ("stretch", "bend", "damping")  # the body energy weights with sliders
LOG_STEP = 0.05  # log10 slider step (12 % per notch)
LOG_DECADES = 2.0  # log10 sliders span this many decades either side of the scene's value
#: top of the range of a body weight the scene sets to 0 (the paper's energies, SI units)
LOG_ZERO_TOP = {"stretch": 1.0, "bend": -1.0, "damping": 1.0}
PROBE_WDT = 0.5  # default grab stiffness: ω dt of the lightest control point (see sync_probe)
PROBE_MAX_WDT = 1.0  # the stiffest grab the slider allows, the same measure


class Sliders:
    """The parameter-slider methods of :class:`~slidespline.viewer.gui.Panel` (a mixin)."""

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
