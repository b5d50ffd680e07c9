"""What the scene graph's nodes are made of: the palette's colours lifted for the viewer's dark
background, and the vertices and faces of line segments, grids, tubes (parallel-transport
frames), tori, cylinders, with the rotation taking +z to an axis.  Pure NumPy: no viser here.
"""

from __future__ import annotations

import numpy as np

from ..style import MARKER_COLORS, readable_on_dark, rgb255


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
