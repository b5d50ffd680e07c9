"""Issue 15: a thread through a frictionless ring, against the force balance.

A 1 m thread (0.1 kg, EA = 100 N through the paper's stretch springs, EI = 1e-7 N·m² through
its bending springs, 2 samples per span) is fixed at the origin and passes through a
frictionless ``SlidingPoint`` at (0.5, 0, 0); its free end hangs (gravity −z). At rest the ring
sits at the material coordinate ``ℓ`` where the tension of the fixed span (an elastic
catenary of material length ``ℓ`` between two points 0.5 m apart at the same height) equals
the weight of the hanging part ``w (1 − ℓ)``, ``w = 0.981 N/m``:

    x(ℓ) = H ℓ / EA + (2H / w) asinh(w ℓ / 2H) = 0.5,        sqrt(H² + (w ℓ / 2)²) = w (1 − ℓ)

(Irvine, *Cable Structures*, eq. 2.23 with the support reactions of a symmetric span), and the
sag of the fixed span is ``(T_end − H) / w + w ℓ² / (8 EA)``.

Usage::

    python bench/kink.py rest [--points 41 81 161] [--kink on|off]
    python bench/kink.py estar [--points 41] [--kink on|off] [--samples 50]
    python bench/kink.py cost [--points 81]
    python bench/kink.py rest|estar|cost --material [--integrator explicit|implicit] [--timestep h]

``rest`` prints the ring position and the sag at rest against the force balance, ``estar`` the
energy ``E*(s)`` with the ring pinned at ``s`` (a ``FixedPoint``) across three knot spans around
the balance, ``cost`` the CPU time per step with and without the kink treatment (steps 2000 to
12000 of the ring sliding from 0.5 towards the balance, best of five blocks of 2000).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import slidespline as ss
from scipy.optimize import fsolve

MASS = 0.1
LENGTH = 1.0
EA = 100.0
EI = 1e-7
G = 9.81
RING = (0.5, 0.0, 0.0)
SAMPLES = int(__import__("os").environ.get("KINK_SAMPLES", "2"))
W = MASS * G / LENGTH


def force_balance(ea: float = EA) -> tuple[float, float]:
    """(ℓ, sag): the ring's material coordinate and the fixed span's sag at the balance."""

    def eqs(v):
        h, ell = v
        x = h * ell / ea + 2.0 * h / W * np.arcsinh(W * ell / (2.0 * h))
        t_end = np.hypot(h, W * ell / 2.0)
        return [x - RING[0], t_end - W * (LENGTH - ell)]

    h, ell = fsolve(eqs, [0.3, 0.54], xtol=1e-12)
    t_end = np.hypot(h, W * ell / 2.0)
    return float(ell), float((t_end - h) / W + W * ell**2 / (8.0 * ea))


MATERIAL = {"on": False, "integrator": "explicit", "timestep": None}


def thread(n: int, kink: bool | None = None, timestep: float | None = None, damping: float = 6.0):
    """The scene at ``n`` control points: (world, curve, ring). Control points at the Greville
    abscissae, so that ``P(s) = (s, 0, 0)`` at rest (parameter = arc length). With
    ``--material`` the thread is the physical material (``stretch_stiffness=EA``,
    ``bend_stiffness=EI``, rest shape the straight line) instead of the paper's springs; the
    explicit step is then 0.2 of the axial wave's crossing time of one knot span."""
    if MATERIAL["on"]:
        return material_thread(n, kink, damping)
    spans = n - 3
    knots = np.concatenate([[0.0] * 3, np.linspace(0.0, 1.0, spans + 1), [1.0] * 3])
    greville = np.array([knots[i + 1 : i + 4].mean() for i in range(n)])
    pts = np.zeros((n, 3))
    pts[:, 0] = greville * LENGTH
    ls = LENGTH / (spans * SAMPLES)  # rest length of a stretch spring
    # Stretch: k = EA / l; bending spring over 2 l: k_b = EI / l³ (negligible at EI = 1e-7).
    springs = ss.Springs(stretch=EA / ls, bend=EI / ls**3, samples=SAMPLES)
    # Explicit stability: h below l / c, c = sqrt(EA / ρ) the speed of sound in the thread.
    h = timestep if timestep is not None else 0.3 * ls / np.sqrt(EA / (MASS / LENGTH))
    w = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator="explicit")
    c = w.add_curve(ss.bspline(pts), mass=MASS, damping=damping, springs=springs)
    w.add(ss.FixedPoint(c, s=0.0))
    kw = {} if kink is None else {"kink": kink}
    ring = w.add(ss.SlidingPoint(c, target=RING, s=0.5, **kw))
    return w, c, ring


def material_thread(n: int, kink: bool | None, damping: float = 6.0):
    spans = n - 3
    knots = np.concatenate([[0.0] * 3, np.linspace(0.0, 1.0, spans + 1), [1.0] * 3])
    pts = np.zeros((n, 3))
    pts[:, 0] = LENGTH * np.array([knots[i + 1 : i + 4].mean() for i in range(n)])
    h = MATERIAL["timestep"] or 0.2 * (LENGTH / spans) / np.sqrt(EA / (MASS / LENGTH))
    w = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator=MATERIAL["integrator"])
    c = w.add_curve(
        ss.bspline(pts), mass=MASS, stretch_stiffness=EA, bend_stiffness=EI, damping=damping
    )
    w.add(ss.FixedPoint(c, s=0.0))
    kw = {} if kink is None else {"kink": kink}
    ring = w.add(ss.SlidingPoint(c, target=RING, s=0.5, **kw))
    return w, c, ring


def settle(w, c, max_time: float = 60.0, chunk: float = 0.5, ke_stop: float = 1e-14) -> float:
    """Step until the kinetic energy is below ``ke_stop``; returns the simulated time."""
    t = 0.0
    n = max(1, int(chunk / w.timestep))
    while t < max_time:
        w.step(n)
        t += n * w.timestep
        if w.energies()["kinetic"] < ke_stop:
            break
    return t


def sag(c) -> float:
    """Lowest point of the fixed span (s ≤ ring), below the supports."""
    s = np.linspace(0.0, 1.0, 20001)
    p = c.evaluate(s)
    mask = p[:, 0] <= RING[0]
    mask &= np.arange(len(s)) < np.argmax(p[:, 0])
    return float(-p[mask, 2].min())


def cmd_rest(args):
    ell, sg = force_balance()
    print(f"force balance: ring at {1e3 * ell:.2f} mm, sag {1e3 * sg:.2f} mm")
    print("| points | ring (mm) | error (mm) | sag (mm) | sag error (mm) | KE (J) | sim time (s) |")
    print("|---|---|---|---|---|---|---|")
    for n in args.points:
        w, c, ring = thread(n, kink=args.kink)
        t = settle(w, c, max_time=args.max_time, ke_stop=1e-18 if MATERIAL["on"] else 1e-14)
        s = ring.s
        sgn = sag(c)
        ke = w.energies()["kinetic"]
        print(
            f"| {n} | {1e3 * s:.2f} | {1e3 * (s - ell):+.2f} | {1e3 * sgn:.2f} |"
            f" {1e3 * (sgn - sg):+.2f} | {ke:.1e} | {t:.1f} |",
            flush=True,
        )


def estar(n: int, svals, kink: bool | None, settle_time: float = 2.0):
    """E*(s): the ring pinned at material coordinate s (a ``FixedPoint`` at the ring, with the
    same ``kink`` as the ring), the rest of the thread settled. The sweep starts from the rest of
    the sliding ring ``s*`` and walks away from it on each side in the steps of ``svals``
    (increasing), each sample starting from the rest shape of its neighbour nearer ``s*``."""
    w, c, ring = thread(n, kink=kink)
    settle(w, c, max_time=30.0)
    w.remove(ring)
    start = w.snapshot()
    svals = np.asarray(svals, dtype=float)
    split = int(np.searchsorted(svals, ring.s))
    out = np.empty(len(svals))
    for order in (range(split, len(svals)), range(split - 1, -1, -1)):
        w.restore(start)
        pin = None
        for k in order:
            if pin is not None:
                w.remove(pin)
            pin = w.add(ss.FixedPoint(c, s=float(svals[k]), target=RING, kink=kink is not False))
            settle(w, c, max_time=settle_time, chunk=0.25, ke_stop=1e-18)
            e = w.energies()
            out[k] = e["gravity"] + e.get("springs", 0.0) + e["elastic"]
        if pin is not None:
            w.remove(pin)
    return out


def cmd_estar(args):
    n = args.points[0]
    ell, _ = force_balance()
    h = 1.0 / (n - 3)
    s = np.linspace(ell - 1.5 * h, ell + 1.5 * h, args.samples)
    e = estar(n, s, args.kink)
    # Dips: the depth of each local minimum below the lower of its neighbouring maxima.
    print(f"n = {n}, span = {1e3 * h:.2f} mm, E* from {e.min():.6f} to {e.max():.6f} J")
    for si, ei in zip(s, e):
        print(f"  s = {si:.5f}  E* = {ei:.8f}")
    print(
        f"largest dip: {largest_dip(e):.3e} J; second differences:"
        f" {np.array2string(np.diff(e, 2), precision=2)}"
    )
    i = int(np.argmin(e))
    print(f"minimum at s = {s[i]:.5f} (force balance {ell:.5f})")


def largest_dip(e) -> float:
    """The deepest trap of ``e``: over the local minima other than the global one, the rise
    from the minimum to the highest value between it and the global minimum (0 when ``e`` has
    a single minimum). A ring left at such a minimum stays there: this is the energy a
    frictionless ring would need to get out."""
    e = np.asarray(e, dtype=float)
    g = int(np.argmin(e))
    worst = 0.0
    for i in range(1, len(e) - 1):
        if i != g and e[i] <= e[i - 1] and e[i] <= e[i + 1]:
            between = e[min(i, g) : max(i, g) + 1]
            worst = max(worst, float(between.max() - e[i]))
    return worst


def cmd_cost(args):
    for n in args.points:
        row = []
        for kink in (False, True):
            w, c, ring = thread(n, kink=kink)
            w.step(2000)
            best = np.inf
            for _ in range(5):
                # CPU time of this thread: on a shared machine the wall clock counts the
                # time the scheduler gave to others (measured: 0.25 CPU utilised at load 8).
                t0 = time.thread_time()
                w.step(2000)
                best = min(best, (time.thread_time() - t0) / 2000)
            row.append(best)
        print(
            f"n = {n}: {1e6 * row[0]:.2f} µs/step without kink,"
            f" {1e6 * row[1]:.2f} with ({row[1] / row[0]:.2f}×)"
        )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["rest", "estar", "cost"])
    ap.add_argument("--points", type=int, nargs="+", default=[41, 81, 161])
    ap.add_argument("--kink", choices=["on", "off", "default"], default="default")
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--max-time", type=float, default=40.0)
    ap.add_argument("--material", action="store_true", help="the physical material thread")
    ap.add_argument("--integrator", choices=["explicit", "implicit"], default="explicit")
    ap.add_argument("--timestep", type=float, default=None)
    args = ap.parse_args()
    MATERIAL.update(on=args.material, integrator=args.integrator, timestep=args.timestep)
    args.kink = {"on": True, "off": False, "default": None}[args.kink]
    {"rest": cmd_rest, "estar": cmd_estar, "cost": cmd_cost}[args.what](args)


if __name__ == "__main__":
    main()
