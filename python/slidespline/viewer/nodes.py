"""The 3-D scene graph: viser nodes for curves, surfaces, markers, scenery, probes and gizmos.

:class:`SceneGraph` owns every node and gizmo that belongs to the scene shown.  A scene switch
calls :meth:`SceneGraph.build`, which removes all of them first and derives bounds, colours,
grid and camera from the new scene only: nothing of the previous scene survives (a node reused
across scenes kept the old scene's line widths and sizes).  Every frame, :meth:`SceneGraph.draw`
updates the nodes in place (creating nodes every frame makes the browser rebuild its buffers).
Drawing only; no physics and no scene bookkeeping here.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from ..geometry import Projection, frame_points, ring_points
from ..style import MARKER_COLORS, readable_on_dark, rgb255
from . import obstacles as obst

GRAB = "__grab__"  # gizmo name of the user's grab (probe or held control point)


def on_dark(color) -> tuple[int, int, int]:
    """A palette colour (``slidespline.style``) as RGB 0-255, lifted to show on the viewer's
    dark background."""
    return readable_on_dark(rgb255(color))


# marker colours by the registry's marker style (``frame`` markers carry it): the palette's
# face colours, lifted for the dark background
STYLE_RGB = {
    "fixed": on_dark(MARKER_COLORS["fixed"][0]),
    "sliding": on_dark(MARKER_COLORS["sliding"][0]),
    "hole": on_dark(MARKER_COLORS["hole"][0]),
    "link": on_dark(MARKER_COLORS["link"]),
}
INACTIVE_RGB = (110, 110, 110)  # the palette's inactive grey is for a white page
PROBE_RGB = on_dark(MARKER_COLORS["probe"])
ARROW_RGB = on_dark(MARKER_COLORS["arrow"])
POLYGON_RGB = (120, 160, 255)
RING_MAJOR, RING_MINOR = 2.2, 0.6  # sliding-point ring radii, in marker radii (tube radius)
SPHERE_FIXED, SPHERE_OTHER = 2.2, 1.5  # fixed-point / hole and link sphere radii, the same
SCENERY_RGB = (190, 190, 200)


# --------------------------------------------------------------------------------------------
# geometry for drawing


def segments(points: np.ndarray, closed: bool = False) -> np.ndarray:
    """Consecutive points as (N, 2, 3) line segments."""
    p = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    if closed:
        p = np.vstack([p, p[:1]])
    return np.stack([p[:-1], p[1:]], axis=1)


def grid_faces(m: int, n: int) -> np.ndarray:
    """Triangles (two per cell) of an ``m x n`` vertex grid stored row-major."""
    i, j = np.meshgrid(np.arange(m - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    b, c, d = a + n, a + 1, a + n + 1
    return np.concatenate([np.stack([a, b, c], 1), np.stack([c, b, d], 1)]).astype(np.uint32)


def net_segments(control: np.ndarray) -> np.ndarray:
    """The control net of a ``(nu, nv, 3)`` grid as (N, 2, 3) line segments."""
    q = np.asarray(control, dtype=np.float32)
    rows = [segments(q[i]) for i in range(q.shape[0])]
    cols = [segments(q[:, j]) for j in range(q.shape[1])]
    return np.concatenate(rows + cols)


def cylinder(base, height: float, radius: float, k: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A vertical (+z) closed cylinder as (vertices, faces), for stakes."""
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    rim = np.stack([radius * np.cos(t), radius * np.sin(t), np.zeros(k)], 1)
    b = np.asarray(base, dtype=float)
    top = rim + [0.0, 0.0, height]
    verts = np.vstack([b + rim, b + top, [b], [b + [0.0, 0.0, height]]])
    i = np.arange(k)
    j = (i + 1) % k
    side = np.concatenate([np.stack([i, j, i + k], 1), np.stack([j, j + k, i + k], 1)])
    caps = np.concatenate(
        [np.stack([np.full(k, 2 * k), j, i], 1), np.stack([np.full(k, 2 * k + 1), i + k, j + k], 1)]
    )
    return verts.astype(np.float32), np.concatenate([side, caps]).astype(np.uint32)


TUBE_SIDES = 10  # vertices around a tube's cross-section
MIN_TUBE = 0.004  # thinnest tube radius drawn, fraction of the scene size (≈ 3 px at 1.15 sizes)
PANEL_HEIGHTS = 0.45  # the control panel's width in view heights (340 px of 700-800)
MIN_MARKER = 0.008  # smallest marker radius scale: a ring of ≈ 7 px radius, easy to press
FORCE_LENGTH_MIN = 0.01  # a contact's force line is at least this many scene sizes long


def tube_frames(samples: np.ndarray, closed: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals and binormals along a polyline by parallel transport (Bishop frame):
    ``n_{k+1} = n_k - (n_k·t_{k+1}) t_{k+1}``, renormalised, so a tube does not twist where a
    fixed reference axis would flip.  Tangents by central differences; ``closed``: the last
    sample repeats the first and the differences wrap round (no one-sided end tangents, which
    tilted a ring's end cross-sections by half a segment)."""
    p = np.asarray(samples, dtype=float).reshape(-1, 3)
    if closed:
        q = p[:-1]
        t = np.vstack([np.roll(q, -1, axis=0) - np.roll(q, 1, axis=0)] * 2)[: len(p)]
    else:
        t = np.gradient(p, axis=0)
    norm = np.linalg.norm(t, axis=1, keepdims=True)
    t = np.where(norm > 0, t / np.maximum(norm, 1e-300), [[1.0, 0.0, 0.0]])
    ref = np.eye(3)[int(np.argmin(np.abs(t[0])))]
    n = np.empty_like(p)
    n0 = ref - (ref @ t[0]) * t[0]
    n[0] = n0 / np.linalg.norm(n0)
    for k in range(1, len(p)):
        q = n[k - 1] - (n[k - 1] @ t[k]) * t[k]
        qn = np.linalg.norm(q)
        n[k] = q / qn if qn > 1e-12 else n[k - 1]
    return n, np.cross(t, n)


def tube_faces(count: int, sides: int = TUBE_SIDES) -> np.ndarray:
    """Triangles of a tube of ``count`` rings of ``sides`` vertices (open ends)."""
    i, j = np.meshgrid(np.arange(count - 1), np.arange(sides), indexing="ij")
    a = (i * sides + j).ravel()
    b = (i * sides + (j + 1) % sides).ravel()
    c, d = a + sides, b + sides
    return np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)]).astype(np.uint32)


def tube_vertices(
    samples: np.ndarray, radius: float, sides: int = TUBE_SIDES, closed: bool = False
) -> np.ndarray:
    """Vertices of a tube of ``radius`` around a polyline: ring k is
    ``p_k + r (cos θ n_k + sin θ b_k)`` (``count * sides`` rows, ring-major)."""
    p = np.asarray(samples, dtype=float).reshape(-1, 3)
    n, b = tube_frames(p, closed)
    th = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
    ring = np.cos(th)[None, :, None] * n[:, None, :] + np.sin(th)[None, :, None] * b[:, None, :]
    return np.ascontiguousarray((p[:, None, :] + radius * ring).reshape(-1, 3), dtype=np.float32)


def torus(major: float, minor: float, k: int = 32, sides: int = 8) -> tuple:
    """A ring (torus) around +z as (vertices, faces): a tube around the circle of ``major``."""
    th = np.linspace(0.0, 2.0 * np.pi, k + 1)
    circle = np.stack([major * np.cos(th), major * np.sin(th), np.zeros(k + 1)], 1)
    verts = tube_vertices(circle, minor, sides, closed=True)
    return verts, tube_faces(k + 1, sides)


def quat_z_to(axis) -> tuple[float, float, float, float]:
    """The rotation (w, x, y, z) taking +z to the unit vector along ``axis``:
    ``q = (1 + z·a, z × a)`` normalised (half-angle form); +z to -z is a turn about x."""
    a = np.asarray(axis, dtype=float)
    a = a / max(float(np.linalg.norm(a)), 1e-300)
    w = 1.0 + a[2]
    if w < 1e-9:
        return (0.0, 1.0, 0.0, 0.0)
    q = np.array([w, -a[1], a[0], 0.0])
    q /= np.linalg.norm(q)
    return tuple(float(x) for x in q)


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


class SceneGraph:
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
