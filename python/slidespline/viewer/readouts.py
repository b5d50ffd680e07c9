"""The panel's readouts: the live numbers (5 Hz), the constraint forces, the status line and
the energy / residual plot in SI-prefixed units.  :class:`Readouts` is a
:class:`~slidespline.viewer.gui.Panel` mixin (it uses its ``viewer``, ``g`` and
``_list_handles``)."""

from __future__ import annotations

import html
import math
import time

import numpy as np

from .edits import free_variables

READOUT_PERIOD = 0.2  # seconds between refreshes of the numbers (5 Hz)


class Readouts:
    """The readout methods of :class:`~slidespline.viewer.gui.Panel` (a mixin)."""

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
