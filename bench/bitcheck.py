"""Bit-for-bit check of two builds on the explicit paths (and the implicit ring): run this file
with each build's interpreter, then compare the two saved states.

    /work/main/.venv/bin/python bench/bitcheck.py /tmp/a.npz
    .venv/bin/python bench/bitcheck.py /tmp/b.npz
    .venv/bin/python bench/bitcheck.py --compare /tmp/a.npz /tmp/b.npz

Cases: ``bench/run.py``'s shoelace (explicit, 1000 steps, end dragged) and ``line_world(300, 20)``
(300 steps, dragged) for each ``linear_solver``; the 41-point ring explicit (2000 steps of
10 µs) and the 161-point ring implicit (300 steps of 1 ms).
"""

from __future__ import annotations

import sys

import numpy as np
import run as R


def states() -> dict[str, np.ndarray]:
    out = {}
    for lin in ("auto", "schur", "kkt", "band"):
        w, end = R.shoelace(linear=lin, integrator="explicit")
        for _ in range(100):
            end.target = end.target + np.array([2e-3, 0.0, 0.0])
            w.step(10)
        out[f"shoelace_{lin}"] = w.curves[0].control_points.copy()
        w, end = R.line_world(300, 20, lin)
        for _ in range(30):
            end.target = end.target + np.array([2e-3, 0.0, 0.0])
            w.step(10)
        out[f"rope_{lin}"] = w.curves[0].control_points.copy()
    w = R.ring_world("explicit", 1e-5, 41)
    w.step(2000)
    out["ring_explicit"] = w.curves[0].control_points.copy()
    w = R.ring_world("implicit", 1e-3, 161)
    w.step(300)
    out["ring_implicit"] = w.curves[0].control_points.copy()
    return out


if __name__ == "__main__":
    if sys.argv[1] == "--compare":
        a, b = np.load(sys.argv[2]), np.load(sys.argv[3])
        for k in a.files:
            same, diff = np.array_equal(a[k], b[k]), np.abs(a[k] - b[k]).max()
            print(f"{k}: identical {same}, max |diff| {diff:.3e}")
    else:
        np.savez(sys.argv[1], **states())
