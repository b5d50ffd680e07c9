"""One palette for every picture (render and viewer): body colours in one order, marker colours.

A curve takes ``CURVE_COLORS[i]`` and a surface ``SURFACE_COLORS[j]`` where ``i`` (``j``) counts
the curves (surfaces) of the scene in file order, unless the scene gives ``color``; the frame
capture (``slidespline.frame``) assigns them once, so every consumer shows the same colours.
Colours are matplotlib colour strings; :func:`rgb255` converts them for the viewer.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "CURVE_COLORS",
    "SURFACE_COLORS",
    "MARKER_COLORS",
    "body_color",
    "rgb255",
    "readable_on_dark",
]

CURVE_COLORS = ("#1d3557", "#6a4c93", "#2a6f97", "#8d5524", "#3a5a40")
SURFACE_COLORS = ("#8ab6d6", "#e9b8a5", "#b7d3a8", "#d8c3e6")

#: what a marker style (``registry`` ``marker``) and the other overlays are drawn with
MARKER_COLORS = {
    "curve": CURVE_COLORS[0],
    "polygon": "0.6",
    "cross": "#d62828",
    "fixed": ("#2a9d3f", "#114d1e"),  # face, edge
    "sliding": ("white", "#202020"),
    "hole": ("white", "#202020"),
    "link": "#444444",
    "inactive": "0.72",
    "ring": "#6c6c6c",
    "scenery": "0.45",
    "probe": "#e76f51",
    "arrow": "#f4a261",
    "wire": "#33414f",
    "stake": "#9c6b3c",
    "obstacle": "#d9d4cc",  # fill of obstacles (issue 10), unless the scene gives color
    "contact": "#e63946",  # live contact points on an obstacle
}


def body_color(spec_color: str | None, index: int, surface: bool) -> str:
    """The colour of the ``index``-th curve (or surface) of a scene: its own, else the palette's."""
    if spec_color is not None:
        return spec_color
    palette = SURFACE_COLORS if surface else CURVE_COLORS
    return palette[index % len(palette)]


def rgb255(color: Any, default=(200, 200, 200)) -> tuple[int, int, int]:
    """A matplotlib colour string (or an RGB tuple in [0, 1]) as 0-255 integers."""
    if color is None:
        return default
    try:
        from matplotlib.colors import to_rgb

        return tuple(int(round(255 * c)) for c in to_rgb(color))
    except (ImportError, ValueError):
        return default


def readable_on_dark(color: tuple[int, int, int], amount: float = 0.55) -> tuple[int, int, int]:
    """``color`` lifted toward white until its luma is at least 100 of 255 (dark backgrounds keep
    the palette's hue; already bright colours are unchanged)."""
    r, g, b = color
    if 0.3 * r + 0.6 * g + 0.1 * b >= 100:
        return color
    return tuple(int(round(c + amount * (255 - c))) for c in color)
