"""One captured frame drawn on a matplotlib axes, in the paper's visual language (see
``render``): curves and control polygons, shaded surfaces, constraint markers, arrows, probes,
scenery, stakes, obstacles and their contacts.  The colours come from ``style``.  No figure or
file here (``render`` makes those), no physics."""

from __future__ import annotations

import numpy as np

from .geometry import Projection, convex_hull, obstacle_points, scenery_points
from .style import MARKER_COLORS

_C = MARKER_COLORS
CURVE_COLOR, POLYGON_COLOR, CROSS_COLOR = _C["curve"], _C["polygon"], _C["cross"]
FIXED_FACE, FIXED_EDGE = _C["fixed"]
SLIDE_FACE, SLIDE_EDGE = _C["sliding"]
HOLE_FACE, HOLE_EDGE = _C["hole"]
INACTIVE_EDGE, RING_COLOR, SCENERY_COLOR = _C["inactive"], _C["ring"], _C["scenery"]
PROBE_COLOR, TANGENT_COLOR, WIRE_COLOR = _C["probe"], _C["arrow"], _C["wire"]
LINK_COLOR, STAKE_COLOR = _C["link"], _C["stake"]
OBSTACLE_COLOR, CONTACT_COLOR = _C["obstacle"], _C["contact"]


def _sphere(ax, xy, face, edge, size, z, alpha=1.0):
    """A marker that reads as a small shaded sphere (disc + highlight)."""
    ax.plot(*xy, marker="o", ms=size, mfc=face, mec=edge, mew=1.1, ls="none", zorder=z, alpha=alpha)
    if face != "none":
        import matplotlib.transforms as mtrans

        off = mtrans.offset_copy(
            ax.transData, fig=ax.figure, x=-size * 0.16, y=size * 0.16, units="points"
        )
        ax.plot(
            *xy,
            marker="o",
            ms=size * 0.3,
            mfc="white",
            mec="none",
            alpha=0.75 * alpha,
            ls="none",
            zorder=z + 0.1,
            transform=off,
        )


def draw_frame(ax, frame, proj: Projection, view: dict, xlim, ylim, *, title=None, span=None):
    ax.clear()
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()
    if span is None:
        span = max(xlim[1] - xlim[0], ylim[1] - ylim[0])
    show_inactive = view.get("show_inactive", True)

    for it in frame["scenery"]:
        t = it["type"]
        color = it.get("color", RING_COLOR if t == "ring" else SCENERY_COLOR)
        if t == "sphere":
            import matplotlib.patches as mpatches

            c = proj(np.asarray(it["center"], dtype=float))
            ax.add_patch(
                mpatches.Circle(
                    c, it["radius"], fc=it.get("color", "0.85"), ec="0.4", lw=0.8, zorder=1
                )
            )
            continue
        if t == "stake":
            _draw_stake(ax, it, proj, span)
            continue
        pts = proj(scenery_points(it))
        if t == "polyline" and it.get("closed"):
            pts = np.vstack([pts, pts[:1]])
        lw = it.get("width", 2.6 if t == "ring" else 3.0)
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=lw, solid_capstyle="round", zorder=1)

    for o in frame.get("obstacle_shapes", []):
        _draw_obstacle(ax, o, proj, xlim, ylim)

    for sf in frame.get("surfaces", []):
        _draw_surface(ax, sf, proj, view)

    for c in frame["curves"]:
        ctl = proj(c["control"])
        if view.get("show_polygon", True):
            ax.plot(ctl[:, 0], ctl[:, 1], color=POLYGON_COLOR, lw=0.7, ls=(0, (3, 2)), zorder=2)
        smp = proj(c["samples"])
        ax.plot(smp[:, 0], smp[:, 1], color=c["color"], lw=2.2, solid_capstyle="round", zorder=3)
        if view.get("show_control_points", True):
            ax.plot(
                ctl[:, 0],
                ctl[:, 1],
                ls="none",
                marker="x",
                ms=5,
                mew=1.3,
                color=CROSS_COLOR,
                zorder=4,
            )

    for p in frame["probes"]:
        if not p["active"] and not show_inactive:
            continue
        a, b = proj(p["from"]), proj(p["to"])
        alpha = 1.0 if p["active"] else 0.35
        ax.plot(
            [a[0], b[0]],
            [a[1], b[1]],
            color=PROBE_COLOR,
            lw=1.2,
            ls=(0, (4, 2)),
            zorder=5,
            alpha=alpha,
        )
        ax.plot(*b, marker="D", ms=5, color=PROBE_COLOR, zorder=6, alpha=alpha, ls="none")

    for a in frame["arrows"]:
        if not a["active"] and not show_inactive:
            continue
        base = proj(a["pos"])
        d = proj(a["dir"]) - proj(np.zeros(3))
        nd = np.linalg.norm(d)
        if nd < 1e-12:
            continue
        d = d / nd * 0.08 * span
        ax.annotate(
            "",
            xy=base + d,
            xytext=base - d,
            arrowprops={
                "arrowstyle": "->",
                "color": TANGENT_COLOR,
                "lw": 1.6,
                "alpha": 1.0 if a["active"] else 0.35,
            },
            zorder=6,
        )

    for m in frame["markers"]:
        xy = proj(m["pos"])
        if not m["active"]:
            if show_inactive:
                ax.plot(
                    *xy,
                    marker="o",
                    ms=7,
                    mfc="none",
                    mec=INACTIVE_EDGE,
                    mew=1.0,
                    ls="none",
                    zorder=7,
                )
            continue
        if m["style"] == "fixed":
            _sphere(ax, xy, FIXED_FACE, FIXED_EDGE, 9, 8)
        elif m["style"] == "link":
            ax.plot(*xy, marker="o", ms=3.5, mfc=LINK_COLOR, mec="none", ls="none", zorder=7)
        elif m["style"] == "hole":
            _sphere(ax, xy, HOLE_FACE, HOLE_EDGE, 6.5, 8)
        else:
            _sphere(ax, xy, SLIDE_FACE, SLIDE_EDGE, 8, 8)
    if title:
        ax.set_title(title, fontsize=11)


def _draw_surface(ax, sf, proj: Projection, view: dict):
    """A surface as a lit mesh (painter's order along the view direction) plus its
    iso-parameter wireframe; the control net (grey, red crosses) on request."""
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import to_rgb

    mesh, nrm = sf["mesh"], sf["normals"]
    quads = np.stack([mesh[:-1, :-1], mesh[1:, :-1], mesh[1:, 1:], mesh[:-1, 1:]], axis=2)
    qn = (nrm[:-1, :-1] + nrm[1:, :-1] + nrm[1:, 1:] + nrm[:-1, 1:]).reshape(-1, 3)
    qn /= np.maximum(np.linalg.norm(qn, axis=1, keepdims=True), 1e-12)
    quads = quads.reshape(-1, 4, 3)
    depth = quads.mean(axis=1) @ proj.normal
    order = np.argsort(depth)
    light = proj.normal + 0.6 * proj.up - 0.3 * proj.right
    light /= np.linalg.norm(light)
    shade = 0.45 + 0.55 * np.abs(qn @ light)  # two-sided: both faces of a sheet are lit
    base = np.array(to_rgb(sf["color"]))
    faces = np.clip(base[None] * shade[:, None], 0, 1)
    poly = PolyCollection(
        proj(quads[order]),
        facecolors=faces[order],
        edgecolors=faces[order],
        linewidths=0.3,
        alpha=0.92,
        zorder=1.5,
    )
    ax.add_collection(poly)
    for line in sf["lines"]:
        xy = proj(line)
        ax.plot(xy[:, 0], xy[:, 1], color=WIRE_COLOR, lw=0.55, alpha=0.75, zorder=1.6)
    ctl = proj(sf["control"])
    if view.get("show_polygon", False):
        net = [ctl[k] for k in range(ctl.shape[0])] + [ctl[:, k] for k in range(ctl.shape[1])]
        for row in net:
            ax.plot(row[:, 0], row[:, 1], color=POLYGON_COLOR, lw=0.5, ls=(0, (3, 2)), zorder=2)
    if view.get("show_control_points", True):
        ax.plot(
            ctl[..., 0].ravel(),
            ctl[..., 1].ravel(),
            ls="none",
            marker="x",
            ms=4,
            mew=1.0,
            color=CROSS_COLOR,
            zorder=4,
        )


def _draw_obstacle(ax, o, proj: Projection, xlim, ylim):
    """An obstacle: the filled outline of its projection (a Plane: its trace across the
    picture, shaded on the inside), its live contact points as small dots."""
    import matplotlib.patches as mpatches

    face = o.get("color") or OBSTACLE_COLOR
    if o["type"] == "Plane":
        n2 = proj(o["normal"]) - proj(np.zeros(3))
        ln = np.linalg.norm(n2)
        if ln > 0.2 * np.linalg.norm(o["normal"]):  # seen edge-on enough to draw as a line
            n2 = n2 / ln
            p0 = proj(o["point"])
            t = np.array([-n2[1], n2[0]])
            big = 4.0 * max(xlim[1] - xlim[0], ylim[1] - ylim[0])
            c = np.array([0.5 * (xlim[0] + xlim[1]), 0.5 * (ylim[0] + ylim[1])])
            p0 = p0 + t * ((c - p0) @ t)
            quad = [p0 - big * t, p0 + big * t, p0 + big * t - big * n2, p0 - big * t - big * n2]
            ax.add_patch(mpatches.Polygon(quad, closed=True, fc=face, ec="none", zorder=0.9))
            ax.plot(*np.array([p0 - big * t, p0 + big * t]).T, color="0.35", lw=1.0, zorder=0.95)
    else:
        hull = convex_hull(proj(obstacle_points(o)))
        ax.add_patch(mpatches.Polygon(hull, closed=True, fc=face, ec="0.35", lw=0.9, zorder=0.9))
        if o["type"] == "Torus":
            n = np.asarray(o["axis"], dtype=float)
            n = n / np.linalg.norm(n)
            if abs(n @ proj.normal) > 0.5:  # the hole shows
                from .geometry import ring_points

                hole = proj(ring_points(o["center"], o["radius"] - o["tube_radius"], n))
                ax.add_patch(
                    mpatches.Polygon(hole, closed=True, fc="white", ec="0.35", lw=0.9, zorder=0.92)
                )
    if len(o.get("contacts", ())):
        xy = proj(o["contacts"])
        ax.plot(xy[:, 0], xy[:, 1], ls="none", marker=".", ms=2.5, color=CONTACT_COLOR, zorder=3.5)


def _draw_stake(ax, it, proj: Projection, span):
    """A vertical stake: a wooden cylinder silhouette with a darker tip."""
    import matplotlib.patches as mpatches

    base = np.asarray(it["base"], dtype=float)
    tip = base + [0.0, 0.0, it["height"]]
    a, b = proj(base), proj(tip)
    r = it.get("radius", 0.012 * span)
    d = b - a
    nd = np.linalg.norm(d)
    side = np.array([-d[1], d[0]]) / nd if nd > 1e-12 else np.array([1.0, 0.0])
    color = it.get("color", STAKE_COLOR)
    body = np.array([a + r * side, b + r * side, b - r * side, a - r * side])
    ax.add_patch(mpatches.Polygon(body, closed=True, fc=color, ec="0.25", lw=0.8, zorder=1.2))
    ax.add_patch(mpatches.Circle(b, r, fc=color, ec="0.25", lw=0.8, zorder=1.25))
