"""The top eyelets of ``lace-on-shoe`` step by step at rest (issue 10, session 4).

Loads the scene, advances to ``--start`` s, then prints for ``--steps`` single steps each top
eyelet's stick/slip state, the material's speed through it ``ṡ |P'(s)|`` (m/s) and
``|f_t| / (μ f_n)`` from its read-outs (bench/RESULTS.md, "Friction state and the stick test").

    python bench/lace_top_eyelets.py --start 2.5 --steps 12
"""

from __future__ import annotations

import argparse

import numpy as np
import slidespline as ss


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--start", type=float, default=2.5)
    ap.add_argument("--steps", type=int, default=12)
    a = ap.parse_args()
    sc = ss.load_scene("lace-on-shoe")
    lace = sc.bodies["lace"]
    top = [sc.constraints[n] for n in ("eyeletL4", "eyeletR4")]
    sc.advance(a.start)
    h = sc.world.timestep
    for _ in range(a.steps):
        sc.advance(h)
        out = []
        for c in top:
            v = c.free_velocities[0] * float(np.linalg.norm(lace.derivative(c.s)))
            ratio = abs(c.tangential_force[0]) / (c.friction * c.normal_force[0])
            out.append(f"stuck={c.stuck[0]!s:5} v={v:+.3e} m/s |f_t|/(mu f_n)={ratio:.6f}")
        print(f"t={sc.time:.4f}  " + " | ".join(out))


if __name__ == "__main__":
    main()
