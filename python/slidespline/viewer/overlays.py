"""The per-frame overlay nodes of the scene graph, by node kind: constraint markers (rings,
spheres) and their names, tangent / normal arrows, probe lines and the grab, obstacles and
their contacts, scenery attached to a constraint, and the gizmos following scripted targets.
"""

from __future__ import annotations

import numpy as np

from . import obstacles as obst
from .meshes import ARROW_RGB, INACTIVE_RGB, PROBE_RGB, STYLE_RGB, quat_z_to, segments, torus

RING_MAJOR, RING_MINOR = 2.2, 0.6  # sliding-point ring radii, in marker radii (tube radius)
SPHERE_FIXED, SPHERE_OTHER = 2.2, 1.5  # fixed-point / hole and link sphere radii, the same
FORCE_LENGTH_MIN = 0.01  # a contact's force line is at least this many scene sizes long


class OverlayNodes:
    """The overlay methods of :class:`~slidespline.viewer.nodes.SceneGraph` (a mixin: they use
    its ``nodes``, ``gizmos``, ``size``, ``marker_radius`` and node primitives ``_lines``,
    ``_points``, ``_tube``, ``draggable``, ``path``)."""

    def _draw_markers(self, frame: dict) -> None:
        """Sliding points (and running knots) as rings around the curve, their axis along its
        tangent (``m["axis"]``, set by the viewer; a surface point's ring lies in the surface);
        fixed points as spheres; suture holes and link points as small spheres.  Colours by
        the registry style; released (inactive) constraints grey.  Every marker is draggable:
        dragging it moves the constraint's target."""
        sc, nodes = self.server.scene, self.nodes
        r = self.marker_radius
        for m in frame["markers"]:
            name = f"/marker/{m['name']}"
            color = STYLE_RGB.get(m["style"], STYLE_RGB["sliding"])
            if not m["active"]:
                color = INACTIVE_RGB
            ring = m["style"] == "sliding"
            wxyz = quat_z_to(m.get("axis", (0.0, 0.0, 1.0))) if ring else (1.0, 0.0, 0.0, 0.0)
            h = nodes.get(name)
            if h is None:
                if ring:
                    verts, faces = torus(RING_MAJOR * r, RING_MINOR * r)
                    h = sc.add_mesh_simple(
                        self.path(name), verts, faces, color=color, cast_shadow=True,
                        receive_shadow=False, wxyz=wxyz, position=tuple(m["pos"]),
                    )  # fmt: skip
                else:
                    k = SPHERE_FIXED if m["style"] == "fixed" else SPHERE_OTHER
                    h = sc.add_icosphere(
                        self.path(name), k * r, color, subdivisions=2, position=tuple(m["pos"]),
                        receive_shadow=False,
                    )  # fmt: skip
                nodes[name] = self.draggable(h, ("marker", m["name"]))
                continue
            if tuple(h.color) != tuple(color):
                h.color = color
            h.position = tuple(m["pos"])
            if ring:
                h.wxyz = wxyz
        self._draw_names(frame)

    def _draw_obstacles(self, obstacles: list[dict]) -> None:
        """Each obstacle as a shaded mesh (``obstacles.py``) whose pose follows the obstacle's
        fields every frame (a kinematic obstacle moves its node; a changed dimension rebuilds
        the mesh); its live contacts as yellow points at the curve's contact points with an
        orange line along the obstacle's normal, ``FORCE_SIZES`` scene sizes long for the
        largest normal force of the frame."""
        sc, nodes = self.server.scene, self.nodes
        while len(self.obstacle_keys) > len(obstacles):  # an obstacle removed from the world
            i = len(self.obstacle_keys) - 1
            self.obstacle_keys.pop()
            if f"/obstacle/{i}" in nodes:
                nodes.pop(f"/obstacle/{i}").remove()
        points, segs, forces = [], [], []
        for i, o in enumerate(obstacles):
            name = f"/obstacle/{i}"
            h = nodes.get(name)
            if h is None or self.obstacle_keys[i] != o["key"]:
                if h is not None:
                    h.remove()
                verts, faces = obst.obstacle_mesh(o["key"])
                plane = o["kind"] == "Plane"
                nodes[name] = sc.add_mesh_simple(
                    self.path(name),
                    verts,
                    faces,
                    color=obst.OBSTACLE_RGB,
                    opacity=0.55 if plane else None,
                    side="double",
                    cast_shadow=not plane,
                    receive_shadow=False,
                    position=tuple(float(x) for x in o["pos"]),
                    wxyz=o["wxyz"],
                )
                if i < len(self.obstacle_keys):
                    self.obstacle_keys[i] = o["key"]
                else:
                    self.obstacle_keys.append(o["key"])
            else:
                pos = tuple(float(x) for x in o["pos"])
                if tuple(h.position) != pos:
                    h.position = pos
                if tuple(h.wxyz) != tuple(o["wxyz"]):
                    h.wxyz = o["wxyz"]
            for p, n, f in o["contacts"]:
                points.append(p)
                forces.append(f)
                segs.append((p, n))
        top = max(forces, default=0.0)
        lines = [
            (p, p + FORCE_LENGTH_MIN * self.size * n + obst.FORCE_SIZES * self.size * (f / top) * n)
            if top > 0
            else (p, p + FORCE_LENGTH_MIN * self.size * n)
            for (p, n), f in zip(segs, forces)
        ]
        self._contacts(np.array(points).reshape(-1, 3), np.array(lines).reshape(-1, 2, 3))

    def _contacts(self, points: np.ndarray, lines: np.ndarray) -> None:
        """The frame's contact points and force lines (nodes replaced when the count
        changes, removed when there are none)."""
        for key, empty in (("/contacts", len(points) == 0), ("/forces", len(lines) == 0)):
            if empty and key in self.nodes:
                self.nodes.pop(key).remove()
        if len(points):
            self._points("/contacts", points, obst.CONTACT_RGB, 0.012)
            self._lines("/forces", lines.astype(np.float32), obst.FORCE_RGB, 0.003)

    def _draw_names(self, frame: dict) -> None:
        """Each constraint's name (and kind) beside its marker, when *Names* is ticked."""
        sc, nodes = self.server.scene, self.nodes
        for m in frame["markers"]:
            name = f"/label/{m['name']}"
            h = nodes.get(name)
            pos = tuple(float(x) for x in np.asarray(m["pos"], dtype=float))
            text = f"{m['name']} ({m['kind']}{'' if m['active'] else ', released'})"
            if h is None:
                if not self.show_names:
                    continue
                nodes[name] = sc.add_label(
                    self.path(name),
                    text,
                    position=pos,
                    font_screen_scale=0.8,
                    anchor="bottom-left",
                )
                continue
            if h.visible != self.show_names:
                h.visible = self.show_names
            if self.show_names:
                h.position = pos
                if h.text != text:
                    h.text = text

    def _draw_arrows(self, frame: dict) -> None:
        """Tangent / normal constraints: from the constrained point, the target direction
        (orange, grey when inactive) and the current one (thin, white), 6 % of the scene size
        long."""
        for i, a in enumerate(frame.get("arrows", [])):
            p = np.asarray(a["pos"], dtype=float)
            for key, color, width in (
                ("dir", ARROW_RGB, 0.003),
                ("actual", STYLE_RGB["sliding"], 0.0015),
            ):
                d = np.asarray(a[key], dtype=float)
                d = d / max(float(np.linalg.norm(d)), 1e-300)
                seg = segments(np.array([p, p + 0.06 * self.size * d]))
                on, off = (f"/arrow/{i}/{key}/on", f"/arrow/{i}/{key}/off")
                if not a["active"]:
                    on, off, color = off, on, INACTIVE_RGB
                if off in self.nodes:  # activity toggled: the colour changes with the node
                    self.nodes.pop(off).remove()
                self._lines(on, seg, color, width)

    def _draw_probes(self, frame: dict) -> None:
        """Each probe (and the grab): a line from the held point to its target."""
        for i, p in enumerate(frame["probes"]):
            seg = segments(np.array([p["from"], p["to"]]))
            self._lines(f"/probe/{i}", seg, PROBE_RGB, 0.003, p["active"])
        name = "/probe/grab"
        if frame.get("grab") is not None:
            # a thin tube (a mesh: the browser redrew an updated line node only now and then)
            self._tube(name, frame["grab"], 0.5 * self.marker_radius, PROBE_RGB, None)
        elif name in self.nodes:
            self.nodes.pop(name).remove()

    def _move_attached(self, frame: dict) -> None:
        """Rings and spheres attached to a constraint follow its target."""
        for i, it in enumerate(frame["scenery"]):
            if "attach" in it and f"/scenery/{i}" in self.nodes:
                self.nodes[f"/scenery/{i}"].position = tuple(it["center"])

    def _sync_gizmos(self, frame: dict) -> None:
        """Gizmos follow targets moved by the script (except the one being dragged)."""
        for name, t in frame.get("targets", {}).items():
            g = self.gizmos.get(name)
            if g is not None and name not in self.dragging:
                if np.linalg.norm(np.asarray(g.position) - t) > 1e-9 * self.size:
                    g.position = tuple(t)
