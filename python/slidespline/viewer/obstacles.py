"""Obstacles (``world.obstacles``: Plane, Sphere, Cylinder, Capsule, Box, Torus) as meshes, and
their live contacts.  Geometry only: the engine owns the shapes, this module turns each into a
triangle mesh in the obstacle's own frame plus a pose (position, rotation) that follows the
obstacle's current fields, so a kinematic obstacle that moves only moves its node.

Local frames (the mesh is built once per *shape*, the pose is sent every frame):

* Sphere: centred at the origin, radius r (a UV sphere).
* Cylinder: axis +z, from ``z = -length/2`` to ``+length/2``, caps closed; pose: ``center`` and
  the rotation taking +z to ``axis``.
* Capsule: the segment from ``(0, 0, -L/2)`` to ``(0, 0, L/2)``, ``L = |b - a|``, swept by r;
  pose: the midpoint of ``[a, b]`` and +z to ``b - a``.
* Box: ``[-h, h]`` per axis (flat faces: 4 vertices of their own each); pose: ``center`` and
  the rotation whose columns are the box's axes.
* Torus: around +z, centre circle ``radius``, tube ``tube_radius``; pose: +z to ``axis``.
* Plane: an infinite half-space drawn as a square of side ``PLANE_SIZES`` scene sizes in
  ``z = 0`` around the foot of the scene's centre on the plane; pose: +z to ``normal``.
"""

from __future__ import annotations

import math

import numpy as np

from . import meshes  # the drawing helpers (tube faces, rotations, tori)

PLANE_SIZES = 3.0  # side of the square drawn for a Plane, in scene sizes
SPHERE_SEGMENTS = (16, 32)  # latitude bands, longitude segments of a drawn sphere
ROUND_SEGMENTS = 32  # segments around a cylinder, capsule or torus
OBSTACLE_RGB = (190, 150, 110)  # obstacles: a warm tan, apart from the curves and the ground
CONTACT_RGB = (255, 220, 60)  # live contact points (yellow)
FORCE_RGB = (255, 140, 40)  # their normal force (orange): length FORCE_SIZES at the largest
FORCE_SIZES = 0.08  # the largest contact force of a frame is drawn this many scene sizes long


def quat_from_matrix(r) -> tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) of a rotation matrix ``r`` (Shepperd's method: the
    largest of ``4w², 4x², 4y², 4z²`` from the trace and diagonal, the others from the
    off-diagonal sums and differences)."""
    m = np.asarray(r, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = ((m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s)
    v = np.array(q)
    v /= np.linalg.norm(v)
    return tuple(float(x) for x in v)


def sphere_mesh(radius: float, bands: int, segments: int, z0: float = 0.0, z1: float = 0.0):
    """A UV sphere of ``radius`` as (vertices, faces); with ``z1 > z0`` its upper half is moved
    up by ``z1`` and its lower half down to ``z0`` (a capsule: the equator ring doubled)."""
    th = np.linspace(0.0, np.pi, bands + 1)  # polar angle from +z
    if z1 > z0:  # split at the equator: the upper hemisphere and the lower one
        half = bands // 2
        th = np.concatenate([th[: half + 1], th[half:]])
    ph = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    rows = []
    for k, t in enumerate(th):
        ring = np.stack([radius * np.sin(t) * np.cos(ph), radius * np.sin(t) * np.sin(ph)], axis=1)
        z = radius * math.cos(t) + (z1 if (z1 > z0 and k <= bands // 2) else z0)
        rows.append(np.column_stack([ring, np.full(segments, z)]))
    verts = np.concatenate(rows)
    # rows from +z down, each counter-clockwise seen from +z: tube_faces' (a, c, b) winding
    # gives (down) x (counter-clockwise) = outward normals
    return verts.astype(np.float32), meshes.tube_faces(len(th), segments)


def cylinder_mesh(radius: float, length: float, segments: int):
    """A closed cylinder around +z from ``-length/2`` to ``length/2`` (side and caps)."""
    t = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    rim = np.stack([radius * np.cos(t), radius * np.sin(t)], 1)
    h = 0.5 * length
    bottom = np.column_stack([rim, np.full(segments, -h)])
    top = np.column_stack([rim, np.full(segments, h)])
    verts = np.vstack([bottom, top, [[0.0, 0.0, -h]], [[0.0, 0.0, h]]])
    i = np.arange(segments)
    j = (i + 1) % segments
    k = segments
    side = np.concatenate([np.stack([i, j, i + k], 1), np.stack([j, j + k, i + k], 1)])
    caps = np.concatenate(
        [np.stack([np.full(k, 2 * k), j, i], 1), np.stack([np.full(k, 2 * k + 1), i + k, j + k], 1)]
    )
    return verts.astype(np.float32), np.concatenate([side, caps]).astype(np.uint32)


def box_mesh(half):
    """A box ``[-h, h]`` per axis: 6 faces of 4 vertices each (flat shading), 12 triangles."""
    h = np.asarray(half, dtype=float)
    verts, faces = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = (axis + 1) % 3, (axis + 2) % 3
            quad = []
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis], p[u], p[v] = sign * h[axis], a * h[u], b * h[v]
                quad.append(p)
            n = len(verts)
            verts += quad
            tri = [[n, n + 1, n + 2], [n, n + 2, n + 3]]
            faces += tri if sign > 0 else [t[::-1] for t in tri]
    return np.array(verts, dtype=np.float32), np.array(faces, dtype=np.uint32)


def plane_mesh(side: float):
    """A square of ``side`` in z = 0 around the origin (drawn double-sided)."""
    h = 0.5 * side
    verts = np.array([[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]], dtype=np.float32)
    return verts, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)


def obstacle_pose(ob, center, size: float):
    """``(shape key, position, wxyz)`` of obstacle ``ob`` now: the key changes only when the
    mesh must be rebuilt (a dimension changed), the pose every time the obstacle moves.
    ``center`` and ``size`` are the scene's (a Plane is drawn around the foot of ``center``)."""
    kind = ob.kind
    if kind == "Plane":
        n = np.asarray(ob.normal, dtype=float)
        n = n / np.linalg.norm(n)
        p0 = np.asarray(ob.point, dtype=float)
        foot = np.asarray(center, dtype=float) - ((np.asarray(center) - p0) @ n) * n
        return (kind, PLANE_SIZES * size), foot, meshes.quat_z_to(n)
    if kind == "Sphere":
        return (kind, float(ob.radius)), np.asarray(ob.center, dtype=float), (1.0, 0.0, 0.0, 0.0)
    if kind == "Cylinder":
        key = (kind, float(ob.radius), float(ob.length))
        return key, np.asarray(ob.center, dtype=float), meshes.quat_z_to(ob.axis)
    if kind == "Capsule":
        a, b = np.asarray(ob.a, dtype=float), np.asarray(ob.b, dtype=float)
        length = float(np.linalg.norm(b - a))
        axis = (b - a) if length > 0 else np.array([0.0, 0.0, 1.0])
        return (kind, float(ob.radius), length), 0.5 * (a + b), meshes.quat_z_to(axis)
    if kind == "Box":
        rot = ob.rotation
        wxyz = (1.0, 0.0, 0.0, 0.0) if rot is None else quat_from_matrix(rot)
        key = (kind, *(float(x) for x in ob.half_extents))
        return key, np.asarray(ob.center, dtype=float), wxyz
    if kind == "Torus":
        key = (kind, float(ob.radius), float(ob.tube_radius))
        return key, np.asarray(ob.center, dtype=float), meshes.quat_z_to(ob.axis)
    raise ValueError(f"obstacle kind {kind!r} has no drawing")


def obstacle_mesh(key: tuple):
    """(vertices, faces) in the obstacle's frame for a shape ``key`` of :func:`obstacle_pose`."""
    kind = key[0]
    if kind == "Plane":
        return plane_mesh(key[1])
    if kind == "Sphere":
        return sphere_mesh(key[1], *SPHERE_SEGMENTS)
    if kind == "Cylinder":
        return cylinder_mesh(key[1], key[2], ROUND_SEGMENTS)
    if kind == "Capsule":
        r, length = key[1], key[2]
        return sphere_mesh(r, SPHERE_SEGMENTS[0], SPHERE_SEGMENTS[1], -0.5 * length, 0.5 * length)
    if kind == "Box":
        return box_mesh(key[1:])
    if kind == "Torus":
        return meshes.torus(key[1], key[2], k=2 * ROUND_SEGMENTS, sides=16)
    raise ValueError(f"obstacle kind {kind!r} has no drawing")


def rotate(wxyz, points) -> np.ndarray:
    """``points`` rotated by the unit quaternion ``wxyz``: ``p + 2w (v × p) + 2 v × (v × p)``."""
    w, v = float(wxyz[0]), np.asarray(wxyz[1:], dtype=float)
    p = np.asarray(points, dtype=float)
    c = np.cross(v, p)
    return p + 2.0 * w * c + 2.0 * np.cross(v, c)


def capture_obstacles(world, center, size: float) -> list[dict]:
    """Every obstacle of ``world`` now: its shape key, pose, world-space bounding points (its
    mesh's vertices posed; none for a Plane) and live contacts (point, normal, normal force)."""
    out = []
    for ob in world.obstacles:
        key, pos, wxyz = obstacle_pose(ob, center, size)
        contacts = [
            (np.asarray(c.point, dtype=float), np.asarray(c.normal, dtype=float), c.normal_force)
            for c in ob.contacts
        ]
        out.append({"kind": ob.kind, "key": key, "pos": pos, "wxyz": wxyz, "contacts": contacts})
    return out


def obstacle_points(obstacles: list[dict]) -> np.ndarray:
    """World points of the finite obstacles (their posed mesh vertices), for the bounds."""
    pts = [
        rotate(o["wxyz"], obstacle_mesh(o["key"])[0]) + o["pos"]
        for o in obstacles
        if o["kind"] != "Plane"
    ]
    return np.concatenate(pts) if pts else np.zeros((0, 3))
