"""The shipped scenes ``cable-routing`` and ``lace-on-shoe`` (issue 10): how their control
points are made, and what a step of each costs.

    python bench/contact_scenes.py              # per-step cost, thread CPU time, by phase
    python bench/contact_scenes.py --write      # regenerate the two scene files' geometry

**Geometry.** Each thread is laid along a dense polyline (straight or helical pieces between
the clips / eyelets, with a sinusoidal bulge of slack), resampled evenly by arc length into
``n`` control points of a clamped uniform cubic B-spline (the scene files' default knots).
A cubic spline cannot pass through the sharp corner a clip or an eyelet makes, so the control
point nearest each corner is then moved until the curve passes through it: with the other
points fixed, ``P(s_e) = Σ_j N_j(s_e) q_j`` is solved for that point, ``q_i = (e − Σ_{j≠i}
N_j(s_e) q_j) / N_i(s_e)``, and ``s_e`` (the closest parameter) re-found, until the miss is
below 1e-9 m. The constraints then start satisfied (no jolt at t = 0), and the rest shape of
the material (its initial shape) has its corners at the clips.

**Cost.** Thread CPU time of ``Scene.advance`` over each phase of the script (the pull with
many contacts and slipping clips, the hold), per step; the median of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import BSpline

SCENES = Path(__file__).resolve().parent.parent / "python" / "slidespline" / "scenes"


# ---------------------------------------------------------------------------------------------
# geometry


def clamped_knots(n: int, degree: int = 3) -> np.ndarray:
    """The scene files' default knots: clamped, uniform interior (``n + degree + 1``)."""
    inner = np.linspace(0.0, 1.0, n - degree + 1)
    return np.concatenate([np.zeros(degree), inner, np.ones(degree)])


def resample(dense: np.ndarray, n: int) -> np.ndarray:
    """``n`` points evenly spaced by arc length along the polyline ``dense``."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    u = np.linspace(0.0, cum[-1], n)
    return np.column_stack([np.interp(u, cum, dense[:, k]) for k in range(3)])


def closest(spline: BSpline, point: np.ndarray, samples: int = 20001) -> float:
    """The parameter of the curve point closest to ``point`` (dense sampling, then a few
    Newton steps on (P − e)·P' = 0)."""
    s = np.linspace(0.0, 1.0, samples)
    i = int(np.argmin(np.linalg.norm(spline(s) - point, axis=1)))
    x = float(s[i])
    d1, d2 = spline.derivative(1), spline.derivative(2)
    for _ in range(20):
        r = spline(x) - point
        g = r @ d1(x)
        h = d1(x) @ d1(x) + r @ d2(x)
        x = float(np.clip(x - g / h, 0.0, 1.0))
    return x


def through(points: np.ndarray, corners: list[np.ndarray]) -> tuple[np.ndarray, list[float]]:
    """Move the control point nearest each corner until the curve passes through it (module
    docstring). Returns the control points and the corners' parameters."""
    q = np.array(points, dtype=float)
    n = len(q)
    knots = clamped_knots(n)
    index = [int(np.argmin(np.linalg.norm(q - c, axis=1))) for c in corners]
    for _ in range(50):
        spline = BSpline(knots, q, 3)
        params = [closest(spline, c) for c in corners]
        miss = max(float(np.linalg.norm(spline(s) - c)) for s, c in zip(params, corners))
        if miss < 1e-9:
            return q, params
        for i, s, c in zip(index, params, corners):
            basis = BSpline(knots, np.eye(n), 3)(s)  # N_j(s) for every j
            others = basis @ q - basis[i] * q[i]
            q[i] = (c - others) / basis[i]
    raise RuntimeError(f"corners not reached: miss {miss:.3e} m")


def fmt(p) -> str:
    return "[" + ", ".join(f"{x:.7f}" for x in p) + "]"


# cable-routing ------------------------------------------------------------------------------

CABLE_RADIUS = 0.002
#: the anchor and the clips hold the cable's centre 1 mm above where it rests on the board
CLIP_HEIGHT = CABLE_RADIUS + 0.001
RAMP = 0.015  # m
ANCHOR = (0.0, 0.03)
CLIPS = ((0.10, 0.00), (0.20, 0.08), (0.32, 0.08), (0.42, 0.00))
TAIL_END = (0.50, 0.03)
BULGES = (0.02, -0.025, 0.025, -0.025, 0.015)  # slack between the supports (m, sideways)


def cable_geometry(n: int = 73):
    nodes = np.array((ANCHOR, *CLIPS, TAIL_END))
    raised = [True] * (len(CLIPS) + 1) + [False]  # anchor and clips hold it 1 mm up
    dense = []

    def height(distance: float, up: bool) -> float:
        # on the board, rising to the clip height over the last RAMP before a clip or anchor
        w = 0.5 * (1.0 + np.cos(np.pi * min(distance / RAMP, 1.0))) if up else 0.0
        return CABLE_RADIUS + w * (CLIP_HEIGHT - CABLE_RADIUS)

    for k in range(len(nodes) - 1):
        a, b = nodes[k], nodes[k + 1]
        d = b - a
        seg = np.linalg.norm(d)
        side = np.array([-d[1], d[0]]) / seg
        for t in np.linspace(0.0, 1.0, 400, endpoint=False):
            xy = a + t * d + BULGES[k] * np.sin(np.pi * t) * side
            z = max(height(t * seg, raised[k]), height((1.0 - t) * seg, raised[k + 1]))
            dense.append([xy[0], xy[1], z])
    dense.append([*nodes[-1], CABLE_RADIUS])
    dense = np.array(dense)
    corners = [np.array([x, y, CLIP_HEIGHT]) for x, y in CLIPS]
    q, params = through(resample(dense, n), corners)
    route = float(np.sum(np.linalg.norm(np.diff(nodes[:-1], axis=0), axis=1)))
    length = float(np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1)))
    return q, corners, params, length - route


# lace-on-shoe -------------------------------------------------------------------------------

LACE_RADIUS = 0.0015
UPPER_RADIUS = 0.045  # the shoe's upper: a capsule along x
UPPER_AXIS_Z = 0.06
EYELET_ANGLE = np.radians(40.0)  # from the top of the upper
EYELET_X = (-0.03, 0.0, 0.03, 0.06)  # four pairs, toe to ankle
EYELET_LIFT = 1e-3  # eyelets (rings about 2 mm thick) hold the lace 1 mm off the upper
SLACK_LIFT = 0.004  # the initial lace bulges 4 mm off the upper between eyelets
HANG = 0.005  # the ends reach 5 mm below the upper's widest line


def _on_upper(x: float, angle: float, rho: float) -> np.ndarray:
    return np.array([x, rho * np.sin(angle), UPPER_AXIS_Z + rho * np.cos(angle)])


def lace_geometry(n: int = 80):
    """Criss-cross lacing of four pairs: the bar across the toe-side pair, the two ends
    crossing over the instep to the ankle-side pair; the curve runs from end A (the +y side)
    through L4, R3, L2, R1, L1, R2, L3, R4 to end B."""
    rest = UPPER_RADIUS + LACE_RADIUS
    left = [(x, +EYELET_ANGLE) for x in EYELET_X]
    right = [(x, -EYELET_ANGLE) for x in EYELET_X]
    order = [left[3], right[2], left[1], right[0], left[0], right[1], left[2], right[3]]
    names = ["L4", "R3", "L2", "R1", "L1", "R2", "L3", "R4"]
    x_top = EYELET_X[3]
    dense = []
    # the ends lie on the upper from the top eyelets down its sides, then hang
    for z in np.linspace(UPPER_AXIS_Z - HANG, UPPER_AXIS_Z, 30, endpoint=False):
        dense.append([x_top, rest, z])
    for a in np.linspace(np.pi / 2, EYELET_ANGLE, 60, endpoint=False):
        dense.append(_on_upper(x_top, a, rest))
    for k in range(len(order) - 1):
        (xa, aa), (xb, ab) = order[k], order[k + 1]
        for t in np.linspace(0.0, 1.0, 200, endpoint=False):
            lift = SLACK_LIFT * np.sin(np.pi * t)
            dense.append(_on_upper(xa + t * (xb - xa), aa + t * (ab - aa), rest + lift))
    for a in np.linspace(-EYELET_ANGLE, -np.pi / 2, 60):
        dense.append(_on_upper(x_top, a, rest))
    for z in np.linspace(UPPER_AXIS_Z, UPPER_AXIS_Z - HANG, 30)[1:]:
        dense.append([x_top, -rest, z])
    dense = np.array(dense)
    corners = [_on_upper(x, a, rest + EYELET_LIFT) for x, a in order]
    q, params = through(resample(dense, n), corners)
    return q, corners, params, names


# ---------------------------------------------------------------------------------------------
# writing the scene files: the geometry between the markers is replaced


def _replace(path: Path, marker: str, block: str) -> None:
    text = path.read_text(encoding="utf-8")
    begin, end = f"# <{marker}>\n", f"# </{marker}>\n"
    i, j = text.index(begin) + len(begin), text.index(end)
    path.write_text(text[:i] + block + text[j:], encoding="utf-8")


def write() -> None:
    q, corners, params, slack = cable_geometry()  # slack: the taut tail
    pts = "points = [\n" + "".join(f"    {fmt(p)},\n" for p in q) + "]\n"
    _replace(SCENES / "cable-routing.toml", "points", pts)
    for k, (c, s) in enumerate(zip(corners, params)):
        _replace(SCENES / "cable-routing.toml", f"clip{k + 1}", f"target = {fmt(c)}\ns = {s:.7f}\n")
    print(f"cable-routing: {len(q)} control points, {slack * 1e3:.1f} mm beyond clip4 once taut")
    q, corners, params, names = lace_geometry()
    pts = "points = [\n" + "".join(f"    {fmt(p)},\n" for p in q) + "]\n"
    _replace(SCENES / "lace-on-shoe.toml", "points", pts)
    for name, c, s in zip(names, corners, params):
        _replace(SCENES / "lace-on-shoe.toml", f"eyelet{name}", f"target = {fmt(c)}\ns = {s:.7f}\n")
    print(f"lace-on-shoe: {len(q)} control points; ends at {fmt(q[0])}, {fmt(q[-1])}")


# ---------------------------------------------------------------------------------------------
# cost


def phases(name: str) -> list[tuple[str, float, float]]:
    if name == "cable-routing":
        return [
            ("settling, then routing: slack on the board, clips slipping", 0.0, 2.0),
            ("eased and held", 2.0, 3.3),
        ]
    return [("tightening: ends pulled up, eyelets slipping", 0.0, 1.8), ("held", 1.8, 3.0)]


def cost(name: str) -> list[tuple[str, float, float]]:
    """Per phase: (label, seconds per step of thread CPU time, mean live contacts)."""
    import slidespline as ss

    sc = ss.load_scene(name)
    out = []
    for label, t0, t1 in phases(name):
        steps = int(round((t1 - t0) / sc.world.timestep))
        cpu, contacts = 0.0, 0
        for _ in range(steps // 10):
            c0 = time.thread_time()
            sc.advance(steps=10)
            cpu += time.thread_time() - c0
            contacts += sum(len(o.contacts) for o in sc.world.obstacles)
        out.append((label, cpu / steps, contacts / (steps // 10)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="regenerate the scene files' points")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    if args.write:
        write()
        return
    print("| scene | phase | per step (thread CPU) | live contacts (mean) |")
    print("|---|---|---|---|")
    for name in ("cable-routing", "lace-on-shoe"):
        runs = [cost(name) for _ in range(args.repeat)]
        for k, (label, _, contacts) in enumerate(runs[0]):
            med = statistics.median(r[k][1] for r in runs)
            print(f"| `{name}` | {label} | {med * 1e3:.2f} ms | {contacts:.0f} |")


if __name__ == "__main__":
    main()
