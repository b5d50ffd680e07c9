"""Cost of a surface with a physical material (issue 14, docs/materials.md "Surfaces").

A square of 1 mm cotton cloth (ρ = 0.3 kg/m², E t = 5e3 N/m, ν = 0.3, D = 5e-5 N·m; 0.3 m a
side) held at two corners, on 7 × 7 and 32 × 32 bicubic control grids, with the explicit and
the implicit step, against the same grid on the paper's energies (``mass``, ``stretch``).
Columns: time per step (median of repeats, from the same snapshot after a warm-up), and wall
seconds per simulated second. The explicit step runs at 0.8 × its largest stable step for the
material (bisected: a run of 0.02 s whose velocities stay finite and bounded).

Run: ``.venv/bin/python bench/surface_material.py [--quick]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np
import slidespline as ss

CLOTH = dict(density=0.3, stretch_stiffness=5e3, poisson=0.3, bend_stiffness=5e-5, thickness=1e-3)


def greville(n: int, p: int = 3) -> np.ndarray:
    inner = np.linspace(0.0, 1.0, n - p + 1)
    t = np.concatenate([np.zeros(p), inner, np.ones(p)])
    return np.array([t[i + 1 : i + p + 1].mean() for i in range(n)])


def cloth_world(
    n: int, integrator: str, h: float, material: bool = True
) -> tuple[ss.World, ss.Surface]:
    world = ss.World(timestep=h, gravity=(0.0, 0.0, -9.81), integrator=integrator)
    g = greville(n)
    grid = np.zeros((n, n, 3))
    grid[..., 0] = 0.3 * g[:, None]
    grid[..., 1] = 0.3 * g[None, :]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if material:
            sheet = world.add_surface(ss.bspline_surface(grid), damping=1.0, **CLOTH)
        else:
            sheet = world.add_surface(
                ss.bspline_surface(grid), mass=0.027, stretch=0.05, damping=1.0
            )
    world.add(ss.FixedPoint(sheet, uv=(0.0, 0.0)))
    world.add(ss.FixedPoint(sheet, uv=(0.0, 1.0)))
    return world, sheet


def stable(n: int, h: float, sim: float = 0.02) -> bool:
    world, sheet = cloth_world(n, "explicit", h)
    try:
        world.step(max(1, int(sim / h)))
    except (RuntimeError, ss.DivergenceError):
        return False
    v = sheet.velocities
    return bool(np.isfinite(v).all() and np.abs(v).max() < 10.0)


def largest_stable_step(n: int, lo: float, hi: float, halvings: int = 6) -> float:
    for _ in range(halvings):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if stable(n, mid) else (lo, mid)
    return lo


def per_step(world: ss.World, steps: int, repeats: int) -> float:
    world.step(min(steps, 20))
    snap = world.snapshot()
    runs = []
    for _ in range(repeats):
        world.restore(snap)
        t0 = time.perf_counter()
        world.step(steps)
        runs.append((time.perf_counter() - t0) / steps)
    return statistics.median(runs)


def fmt(t: float) -> str:
    return f"{t * 1e6:.1f} µs" if t < 1e-3 else f"{t * 1e3:.2f} ms"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    reps = 3 if args.quick else 5
    print("| grid | energies | integrator | h | per step | wall s / simulated s |")
    print("|---|---|---|---|---|---|")
    for n in (7, 32):
        steps = 200 if n == 7 else 20
        h_exp = 0.8 * largest_stable_step(n, 1e-6, 1e-3)
        rows = [
            ("paper (mass, stretch)", "explicit", 1e-3, False),
            ("paper (mass, stretch)", "implicit", 1 / 60, False),
            ("cotton material", "explicit", h_exp, True),
            ("cotton material", "implicit", 1e-3, True),
            ("cotton material", "implicit", 1 / 60, True),
        ]
        for label, integ, h, mat in rows:
            world, _ = cloth_world(n, integ, h, mat)
            t = per_step(world, steps, reps)
            hs = (
                f"{h * 1e6:.1f} µs"
                if h < 1e-4
                else (f"{h * 1e3:.0f} ms" if h >= 1e-3 and h < 1e-2 else "1/60 s")
            )
            print(f"| {n} × {n} | {label} | {integ} | {hs} | {fmt(t)} | {t / h:.3g} |")


if __name__ == "__main__":
    main()
