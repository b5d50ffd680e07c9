"""Headless pictures of scenes (matplotlib, Agg), in the paper's visual language.

The curve is a solid line, the control polygon thin and grey with control points as red crosses,
a surface a lit, shaded mesh with its iso-parameter wireframe (optionally its control net),
fixed points are green spheres, sliding points white spheres with a dark edge, eyelets, rings
and stakes are drawn from the scene's ``[[scenery]]``.  Axes have equal scaling; 3-D scenes are
projected on the plane given by ``[view]`` (or the best axis-aligned plane).

Drawing works from *frames*: plain dictionaries of NumPy arrays captured from a scene with
:func:`capture`, so pictures of a run can be made after it has finished.  No physics here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .drawing import (  # noqa: F401 (render's names: the colours, draw_frame)
    CONTACT_COLOR,
    CROSS_COLOR,
    CURVE_COLOR,
    FIXED_EDGE,
    FIXED_FACE,
    HOLE_EDGE,
    HOLE_FACE,
    INACTIVE_EDGE,
    LINK_COLOR,
    OBSTACLE_COLOR,
    POLYGON_COLOR,
    PROBE_COLOR,
    RING_COLOR,
    SCENERY_COLOR,
    SLIDE_EDGE,
    SLIDE_FACE,
    STAKE_COLOR,
    TANGENT_COLOR,
    WIRE_COLOR,
    draw_frame,
)
from .frame import capture
from .geometry import Projection, frame_points

__all__ = [
    "capture",
    "Projection",
    "render_png",
    "render_strip",
    "render_gif",
    "plot_record",
]


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return matplotlib, plt


def _limits(frames, proj: Projection, view: dict):
    pts = proj(np.concatenate([frame_points(f) for f in frames]))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = max(float(np.max(hi - lo)), 1e-9)
    pad = 0.06 * span
    lo, hi = lo - pad, hi + pad
    # never flatter than 1:4 so a straight curve still gets a sensible picture
    for k in range(2):
        if hi[k] - lo[k] < 0.25 * span:
            mid = 0.5 * (hi[k] + lo[k])
            lo[k], hi[k] = mid - 0.125 * span, mid + 0.125 * span
    xlim = tuple(view.get("xlim", (lo[0], hi[0])))
    ylim = tuple(view.get("ylim", (lo[1], hi[1])))
    return xlim, ylim


def _title(frame, view) -> str:
    return f"{view.get('title', frame['name'])}  —  t = {frame['time']:.2f} s"


def _figsize(view, xlim, ylim, panels=1):
    if "size" in view:
        w, h = view["size"]
        return (w * panels, h)
    aspect = (ylim[1] - ylim[0]) / max(xlim[1] - xlim[0], 1e-12)
    w = 6.4 if panels == 1 else 3.6
    h = min(max(w * aspect, 1.6), 7.0) + 0.5
    return (w * panels, h)


def _projection(scene_or_view, frames, gravity=None):
    view = scene_or_view if isinstance(scene_or_view, dict) else scene_or_view.view
    if gravity is None and not isinstance(scene_or_view, dict):
        gravity = scene_or_view.spec["world"]["gravity"]
    pts = np.concatenate([frame_points(f) for f in frames])
    return view, Projection.for_scene(view, gravity if gravity is not None else (0, 0, 0), pts)


def render_png(scene, path, frames=None, *, gravity=None):
    """Draw one frame (the scene's current state unless ``frames=[frame]``) to a PNG."""
    _, plt = _mpl()
    if frames is None:
        frames = [capture(scene)]
    view, proj = _projection(scene, frames, gravity)
    xlim, ylim = _limits(frames, proj, view)
    fig = plt.figure(figsize=_figsize(view, xlim, ylim), dpi=view.get("dpi", 120))
    ax = fig.add_axes([0.02, 0.02, 0.96, 0.86])
    draw_frame(ax, frames[-1], proj, view, xlim, ylim, title=_title(frames[-1], view))
    fig.savefig(path, dpi=view.get("dpi", 120), facecolor="white")
    plt.close(fig)
    return Path(path)


def render_strip(scene, frames, path, *, gravity=None):
    """Frames side by side with shared limits (like the paper's multi-picture figures)."""
    _, plt = _mpl()
    view, proj = _projection(scene, frames, gravity)
    xlim, ylim = _limits(frames, proj, view)
    n = len(frames)
    aspect = (xlim[1] - xlim[0]) / max(ylim[1] - ylim[0], 1e-12)
    if aspect > 2.5 and "size" not in view:  # wide, flat scenes: stack the frames vertically
        w = 7.0
        h = w / aspect
        fig = plt.figure(figsize=(w, n * (h + 0.35) + 0.5), dpi=view.get("dpi", 120))
        top = 1 - 0.5 / fig.get_figheight()
        cell = top / n
        for i, fr in enumerate(frames):
            ax = fig.add_axes([0.02, top - (i + 1) * cell + 0.01, 0.96, cell * 0.8])
            draw_frame(ax, fr, proj, view, xlim, ylim, title=f"t = {fr['time']:.2f} s")
    else:
        fig = plt.figure(figsize=_figsize(view, xlim, ylim, panels=n), dpi=view.get("dpi", 120))
        for i, fr in enumerate(frames):
            ax = fig.add_axes([i / n + 0.01, 0.02, 1 / n - 0.02, 0.82])
            draw_frame(ax, fr, proj, view, xlim, ylim, title=f"t = {fr['time']:.2f} s")
    name = view.get("title", frames[0]["name"])
    fig.suptitle(name, fontsize=12, y=0.98)
    fig.savefig(path, dpi=view.get("dpi", 120), facecolor="white")
    plt.close(fig)
    return Path(path)


def render_gif(scene, frames, path, *, fps=None, gravity=None):
    """Animate captured frames into a GIF with matplotlib's Pillow writer."""
    _, plt = _mpl()
    from matplotlib.animation import PillowWriter

    view, proj = _projection(scene, frames, gravity)
    xlim, ylim = _limits(frames, proj, view)
    fps = float(fps or view.get("fps", 20))
    dpi = min(int(view.get("dpi", 120)), 100)
    fig = plt.figure(figsize=_figsize(view, xlim, ylim), dpi=dpi)
    ax = fig.add_axes([0.02, 0.02, 0.96, 0.86])
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi):
        for fr in frames:
            draw_frame(ax, fr, proj, view, xlim, ylim, title=_title(fr, view))
            writer.grab_frame(facecolor="white")
    plt.close(fig)
    return Path(path)


# --------------------------------------------------------------------------------------------
# records


def plot_record(record, path):
    """Free parameters, constraint residuals and energies over time from a ``--record`` NPZ."""
    from .record import load_record

    _, plt = _mpl()
    rec = load_record(record) if not isinstance(record, dict) else record
    t = rec["time"]
    has_free = rec["free"].shape[1] > 0
    rows = 3 if has_free else 2
    fig, axes = plt.subplots(rows, 1, figsize=(7.5, 2.4 * rows + 0.6), sharex=True, dpi=110)
    axes = list(np.atleast_1d(axes))
    ax = axes.pop(0) if has_free else None
    if ax is not None:
        for k, name in enumerate(rec["free_names"]):
            ax.plot(t, rec["free"][:, k], lw=1.2, label=str(name))
        ax.set_ylabel("free parameter s")
        ax.set_ylim(-0.05, 1.05)
        if len(rec["free_names"]) <= 12:
            ax.legend(fontsize=7, ncol=3, loc="best", frameon=False)
    ax = axes.pop(0)
    res = np.where(rec["active"], rec["residual"], np.nan)
    floor = 1e-16
    for k, name in enumerate(rec["constraint_names"]):
        col = res[:, k]
        if np.any(np.isfinite(col)):
            ax.semilogy(t, np.maximum(col, floor), lw=0.9, label=str(name))
    ax.semilogy(t, np.maximum(rec["max_residual"], floor), color="k", lw=1.6, label="max")
    ax.set_ylabel("residual |g| (active)")
    if len(rec["constraint_names"]) <= 12:
        ax.legend(fontsize=7, ncol=4, loc="best", frameon=False)
    ax = axes.pop(0)
    for k, name in enumerate(rec["energy_names"]):
        ax.plot(t, rec["energies"][:, k], lw=1.0, label=str(name))
    ax.plot(t, rec["energy"], color="k", lw=1.6, label="total")
    ax.set_ylabel("energy (J)")
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=7, ncol=3, loc="best", frameon=False)
    fig.suptitle(f"{rec['scene_name']}: record of {len(t)} frames", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, facecolor="white")
    plt.close(fig)
    return Path(path)
