"""The 3-D scene graph: viser nodes for curves, surfaces, markers, scenery, probes and gizmos.

:class:`SceneGraph` owns every node and gizmo that belongs to the scene shown.  A scene switch
calls :meth:`SceneGraph.build`, which removes all of them first and derives bounds, colours,
grid and camera from the new scene only: nothing of the previous scene survives (a node reused
across scenes kept the old scene's line widths and sizes).  Every frame, :meth:`SceneGraph.draw`
updates the nodes in place (creating nodes every frame makes the browser rebuild its buffers).
Drawing only; no physics and no scene bookkeeping here.  The overlays (markers, names,
arrows, probes, obstacles and contacts) are :class:`~.overlays.OverlayNodes`, which
:class:`SceneGraph` extends; colours and meshes come from ``meshes``.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from ..geometry import Projection, frame_points, ring_points
from . import obstacles as obst
from .meshes import (
    POLYGON_RGB,
    SCENERY_RGB,
    TUBE_SIDES,
    cylinder,
    grid_faces,
    net_segments,
    on_dark,
    segments,
    tube_faces,
    tube_vertices,
)
from .overlays import FORCE_LENGTH_MIN, RING_MAJOR, OverlayNodes  # noqa: F401 (tests' names)

GRAB = "__grab__"  # gizmo name of the user's grab (probe or held control point)
MIN_TUBE = 0.004  # thinnest tube radius drawn, fraction of the scene size (≈ 3 px at 1.15 sizes)
PANEL_HEIGHTS = 0.45  # the control panel's width in view heights (340 px of 700-800)
MIN_MARKER = 0.008  # smallest marker radius scale: a ring of ≈ 7 px radius, easy to press


def shown_points(frame: dict) -> np.ndarray:
    """Every point a frame shows: ``geometry.frame_points`` (curves, surfaces, markers,
    probes, scenery) and the finite obstacles' mesh vertices (``frame["obstacles"]``)."""
    extra = obst.obstacle_points(frame.get("obstacles", []))
    return np.concatenate([frame_points(frame), extra])


def scene_bounds(frame: dict) -> tuple[np.ndarray, float]:
    """Centre and size (largest extent, at least 1 mm) of what a frame shows, obstacles
    included (as ``geometry.bounds``)."""
    pts = shown_points(frame)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return 0.5 * (lo + hi), float(max(np.max(hi - lo), 1e-3))


def frame_min_z(frame: dict) -> float:
    """Lowest z of what a frame shows (curves, surfaces, markers, scenery, finite
    obstacles), for the ground."""
    return float(shown_points(frame)[:, 2].min())


GROUND_DROP = 0.1  # the ground plane lies this many scene sizes below the lowest point shown
GROUND_RGB = (58, 60, 68)  # the ground plane's colour (a little lighter than the background)
GROUND_OPACITY = 0.9
SHADOW_OPACITY = 0.6  # how dark a full shadow makes the ground (viser's grid shadow_opacity)
CAMERA_NEAR, CAMERA_FAR = 0.01, 10.0  # clipping planes, in scene sizes (see set_camera)


# --------------------------------------------------------------------------------------------
# the scene graph


class SceneGraph(OverlayNodes):
    """Every viser node and gizmo of the scene shown, by name."""

    def __init__(self, server):
        self.server = server
        self.nodes: dict[str, Any] = {}  # scene node handles by name
        self.gizmos: dict[str, Any] = {}  # constraint / probe name -> transform controls
        self.dragging: set[str] = set()  # gizmos being dragged (not synced from the world)
        self.center = np.zeros(3)
        self.size = 1.0
        self.camera: tuple = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
        self.curve_colors: list = []  # RGB of each curve of the frame, in frame order
        self.surface_colors: list = []
        self.show_names = False  # constraint names next to their markers ("Names" checkbox)
        self.tube_radii: list = []  # drawn radius of each curve's tube, in frame order
        self.marker_radius = 0.0  # radius scale of the constraint markers
        self.generation = 0  # bumped by every build: viser names are never reused
        self.ground_z = 0.0  # height of the ground plane (the grid, which takes the shadows)
        self.obstacle_keys: list = []  # shape key of each obstacle's mesh (rebuilt on change)
        # ``drag_handler(key)`` -> the callback of a node's drag gesture; ``key`` says what is
        # dragged: ("curve", body), ("surface", body) or ("marker", constraint name)
        self.drag_handler: Callable[[tuple], Callable] | None = None
        self._root = None  # the frame /scene<generation> every node of the scene hangs from

    def path(self, name: str) -> str:
        """The viser name of node ``name`` in the current scene: ``/scene<generation><name>``.
        A name is never reused by a later scene: the browser kept the transform a removed node
        had been given (an attached ring's position) for a new node of the same name, so the
        shoe outline came out shifted and scaled after spiral-lace -> shoelace."""
        return f"/scene{self.generation}{name}"

    # ---- lifecycle ------------------------------------------------------------------------

    def clear(self) -> None:
        """Remove every node and gizmo of the scene (lights and GUI stay)."""
        for h in list(self.nodes.values()) + list(self.gizmos.values()):
            h.remove()
        self.nodes.clear()
        self.gizmos.clear()
        self.dragging.clear()
        self.obstacle_keys = []
        if self._root is not None:
            self._root.remove()
            self._root = None

    def build(self, scene, frame: dict, *, grid_visible: bool) -> None:
        """From nothing: bounds, colours, scenery, grid and camera of ``scene`` alone."""
        self.clear()
        self.generation += 1
        self._root = self.server.scene.add_frame(self.path(""), show_axes=False)
        self.center, self.size = scene_bounds(frame)
        # the frame carries the palette's colour of every body (one order, render's too)
        self.curve_colors = [on_dark(c["color"]) for c in frame["curves"]]
        self.surface_colors = [on_dark(sf["color"]) for sf in frame.get("surfaces", [])]
        self.tube_radii = [self.tube_radius(scene.bodies[c["name"]]) for c in frame["curves"]]
        self.marker_radius = max(self.tube_radii + [MIN_MARKER * self.size])
        self.add_static(frame, grid_visible=grid_visible)
        self.set_camera(scene, frame)

    def tube_radius(self, body) -> float:
        """The thread's radius (its material's ``radius``), never below ``MIN_TUBE`` sizes."""
        material = getattr(body, "material", None) or {}
        return max(float(material.get("radius", 0.0) or 0.0), MIN_TUBE * self.size)

    def draggable(self, handle, key: tuple):
        """Route left-drags on ``handle`` to the viewer (viser intercepts a left-drag that
        starts on a node with a drag callback: the camera does not orbit)."""
        if self.drag_handler is not None and key is not None:
            handle.on_drag("left")(self.drag_handler(key))
        return handle

    def add_static(self, frame: dict, *, grid_visible: bool) -> None:
        """Scenery (rings, spheres, segments, polylines, stakes) and the ground: a grid on a
        plane ``GROUND_DROP`` scene sizes below the lowest point shown (obstacles included),
        which takes the soft shadows of everything drawn (viser's grid ``shadow_opacity``; the
        shadow-casting light is the default key light, ``Panel``)."""
        sc = self.server.scene
        nodes = self.nodes
        w = self.size * 0.004
        for i, it in enumerate(frame["scenery"]):
            color = on_dark(it["color"]) if it.get("color") else SCENERY_RGB
            name = f"/scenery/{i}"
            if it["type"] == "ring":
                rim = ring_points((0.0, 0.0, 0.0), it["radius"], it.get("normal", [0, 0, 1]), 48)
                pts = segments(rim)
                nodes[name] = sc.add_line_segments(
                    self.path(name), pts, color, thickness=w, position=tuple(it["center"])
                )
            elif it["type"] == "sphere":
                nodes[name] = sc.add_icosphere(
                    self.path(name), it["radius"], color, opacity=0.6, position=tuple(it["center"])
                )
            elif it["type"] == "segment":
                pts = segments(np.array([it["start"], it["end"]]))
                nodes[name] = sc.add_line_segments(self.path(name), pts, color, thickness=w * 0.7)
            elif it["type"] == "stake":
                verts, faces = cylinder(it["base"], it["height"], it.get("radius", 0.01))
                nodes[name] = sc.add_mesh_simple(
                    self.path(name),
                    verts,
                    faces,
                    color=color,
                    cast_shadow=True,
                    receive_shadow=False,
                )
            elif "points" in it:
                pts = segments(np.array(it["points"]), closed=it.get("closed", False))
                nodes[name] = sc.add_line_segments(self.path(name), pts, color, thickness=w * 0.5)
        cell = 10.0 ** math.floor(math.log10(self.size / 4))
        self.ground_z = frame_min_z(frame) - GROUND_DROP * self.size
        nodes["/grid"] = sc.add_grid(
            self.path("/grid"),
            width=self.size * 3,
            height=self.size * 3,
            cell_size=cell,
            section_size=cell * 5,
            cell_color=(75, 77, 88),
            section_color=(95, 97, 110),
            plane_color=GROUND_RGB,
            plane_opacity=GROUND_OPACITY,
            shadow_opacity=SHADOW_OPACITY,
            position=(self.center[0], self.center[1], self.ground_z),
            visible=grid_visible,
        )

    def rebuild_static(self, frame: dict, *, grid_visible: bool) -> None:
        """Scenery and grid again (after a deletion removed attached scenery)."""
        for key in [k for k in self.nodes if k.startswith("/scenery/") or k == "/grid"]:
            self.nodes.pop(key).remove()
        self.add_static(frame, grid_visible=grid_visible)

    def remove_object(self, name: str) -> None:
        """The gizmo and marker of a deleted constraint."""
        g = self.gizmos.pop(name, None)
        if g is not None:
            g.remove()
        self.dragging.discard(name)
        m = self.nodes.pop(f"/marker/{name}", None)
        if m is not None:
            m.remove()

    def add_gizmo(self, name: str, position, visible: bool, on_update: Callable) -> Any:
        """A translation control at ``position``; ``on_update(ev)`` runs on every drag event."""
        g = self.server.scene.add_transform_controls(
            self.path(f"/gizmo/{name}"),
            scale=self.size * 0.07,
            disable_rotations=True,
            depth_test=False,
            line_width=2.0,
            position=tuple(float(x) for x in position),
            visible=visible,
        )
        g.on_update(on_update)
        old = self.gizmos.pop(name, None)
        if old is not None:
            old.remove()
        self.gizmos[name] = g
        return g

    def set_camera(self, scene, frame: dict) -> None:
        """Look at the scene along the normal of its [view] plane, from 1.15 sizes away, its
        centre in the middle of the area left of the control panel.

        The panel covers about ``PANEL_HEIGHTS`` of the view's height on the right: the camera
        and the point it looks at move right by half that, ``PANEL_HEIGHTS / 2 * 2 d
        tan(fov / 2)`` at the distance d, so the scene's centre lands that far left of the
        canvas centre (the same pose for every browser: one camera, whatever its size)."""
        # the plane render's pictures use: chosen from every point the frame shows
        proj = Projection.for_scene(scene.view, scene.world.gravity, frame_points(frame))
        d = self.size * 1.15
        fov = float(self.server.initial_camera.fov)
        right = np.cross(-proj.normal, proj.up)
        right = right / max(float(np.linalg.norm(right)), 1e-300)
        shift = right * PANEL_HEIGHTS * d * math.tan(0.5 * fov)
        position = tuple(float(x) for x in self.center + proj.normal * d + shift)
        look_at = tuple(float(x) for x in self.center + shift)
        up = tuple(float(x) for x in proj.up)
        given = scene.view.get("camera")
        if given is not None:  # the scene file's camera, as given (docs/scenes.md, [view])
            position = tuple(float(x) for x in given["position"])
            look_at = tuple(float(x) for x in given["look_at"])
            up = tuple(float(x) for x in given.get("up", up))
        self.camera = (position, look_at, up)
        # clipping planes from the scene's size: the cascaded shadow maps split [near, far]
        # (viser caps far at 20), so viser's default 0.01 ... 1000 m would spread a 20 cm
        # scene's shadows over texels of several mm; the orbit stops before far clips it
        distance = float(np.linalg.norm(np.subtract(position, look_at)))
        near, far = CAMERA_NEAR * self.size, max(CAMERA_FAR * self.size, 4.0 * distance)
        cam = self.server.initial_camera
        cam.position, cam.look_at, cam.up = position, look_at, up
        cam.near, cam.far = near, far
        cam.max_orbit_distance = 0.8 * far
        for client in self.server.get_clients().values():
            client.camera.near, client.camera.far = near, far
            # look_at first: viser's position setter translates look_at along with it
            client.camera.up_direction = up
            client.camera.look_at = look_at
            client.camera.position = position
            client.camera.look_at = look_at

    # ---- every frame ----------------------------------------------------------------------

    def draw(self, frame: dict, *, show_poly: bool) -> None:
        """Send the current shapes: curves, control polygons, markers, scenery, probes."""
        with self.server.atomic():
            for i, c in enumerate(frame["curves"]):
                color = on_dark(c["color"])
                radius = self.tube_radii[i] if i < len(self.tube_radii) else MIN_TUBE * self.size
                self._tube(f"/curve/{i}", c["samples"], radius, color, ("curve", c["name"]))
                self._lines(f"/polygon/{i}", segments(c["control"]), POLYGON_RGB, 0.002, show_poly)
                self._points(f"/cpoints/{i}", c["control"], POLYGON_RGB, 0.012, show_poly)
            for i, sf in enumerate(frame.get("surfaces", [])):
                color = on_dark(sf["color"])
                self._mesh(f"/surface/{i}", sf["mesh"], color, ("surface", sf["name"]))
                net = net_segments(sf["control"])
                self._lines(f"/net/{i}", net, POLYGON_RGB, 0.002, show_poly)
                cp = sf["control"].reshape(-1, 3)
                self._points(f"/netpoints/{i}", cp, POLYGON_RGB, 0.012, show_poly)
            self._draw_obstacles(frame.get("obstacles", []))
            self._draw_markers(frame)
            self._draw_arrows(frame)
            self._draw_probes(frame)
            self._move_attached(frame)
            self._sync_gizmos(frame)

    def _lines(self, name, segs, color, width, visible=True) -> None:
        """Line segments ``name``: created once, then only their points are updated."""
        h = self.nodes.get(name)
        if h is None or len(h.points) != len(segs):
            if h is not None:
                h.remove()
            self.nodes[name] = self.server.scene.add_line_segments(
                self.path(name), segs, color, thickness=self.size * width, visible=visible
            )
            return
        h.points = segs
        if h.visible != visible:
            h.visible = visible

    def _tube(self, name, samples, radius, color, key) -> None:
        """A curve as a shaded tube of ``radius`` through its samples, updated in place."""
        verts = tube_vertices(samples, radius)
        h = self.nodes.get(name)
        if h is None or len(h.vertices) != len(verts):
            if h is not None:
                h.remove()
            self.nodes[name] = self.draggable(
                self.server.scene.add_mesh_simple(
                    self.path(name),
                    verts,
                    tube_faces(len(verts) // TUBE_SIDES),
                    color=color,
                    cast_shadow=True,
                    receive_shadow=False,
                ),
                key,
            )
            return
        h.vertices = verts

    def _mesh(self, name, grid, color, key=None) -> None:
        """A shaded surface mesh from an ``(m, n, 3)`` grid of points, updated in place."""
        m, n = grid.shape[:2]
        verts = np.ascontiguousarray(grid.reshape(-1, 3), dtype=np.float32)
        h = self.nodes.get(name)
        if h is None or len(h.vertices) != len(verts):
            if h is not None:
                h.remove()
            h = self.server.scene.add_mesh_simple(
                self.path(name),
                verts,
                grid_faces(m, n),
                color=color,
                side="double",
                cast_shadow=True,
                receive_shadow=False,
            )
            self.nodes[name] = h if key is None else self.draggable(h, key)
            return
        h.vertices = verts

    def _points(self, name, points, color, size, visible=True) -> None:
        """A point cloud ``name`` (control points), updated in place like :meth:`_lines`."""
        pts = np.asarray(points, dtype=np.float32)
        h = self.nodes.get(name)
        if h is None or len(h.points) != len(pts):
            if h is not None:
                h.remove()
            self.nodes[name] = self.server.scene.add_point_cloud(
                self.path(name),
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
