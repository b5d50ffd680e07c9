"""Closed forms for the physical-material tests (issue 14, tests/test_implicit.py).

Independent of the engine: NumPy and SciPy only.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq


def irvine_catenary(rest_length: float, weight: float, ea: float, span: float):
    """Irvine's elastic catenary (Irvine, *Cable Structures*, 1981, eq. 2.7-2.8): a cable of
    unstretched length ``L0``, total weight ``W`` (uniform per unstretched length
    ``w = W/L0``), axial stiffness ``EA``, hung between two supports at the same level ``span``
    apart. With ``H`` the horizontal tension and ``V = W/2`` the vertical reaction at the left
    support, at the Lagrangian (unstretched arc-length) coordinate ``s``:

        x(s) = H s/EA + (H/w) [asinh(V/H) - asinh((V - w s)/H)]
        z(s) = -(w s/EA)(V/w - s/2) - (H/w) [sqrt(1 + (V/H)^2) - sqrt(1 + ((V - w s)/H)^2)]

    (``z`` up, the cable below the supports); ``H`` solves ``x(L0) = span``, i.e.
    ``span = H L0/EA + (2 H L0/W) asinh(W/(2H))``. The stretched length is
    ``L0 + (1/EA) int_0^L0 T ds`` with ``T = sqrt(H^2 + (V - w s)^2)``.

    Returns ``(shape, length, H)``: ``shape(s)`` gives the points ``(len(s), 3)`` (y = 0).
    """
    w = weight / rest_length
    v = weight / 2.0

    def span_of(h):
        return h * rest_length / ea + 2.0 * h * rest_length / weight * np.arcsinh(
            weight / (2.0 * h)
        )

    h = brentq(lambda x: span_of(x) - span, 1e-9 * weight, 1e9 * weight, xtol=1e-15, rtol=1e-15)

    def shape(s):
        s = np.asarray(s, dtype=float)
        x = h * s / ea + h / w * (np.arcsinh(v / h) - np.arcsinh((v - w * s) / h))
        z = -(w * s / ea) * (v / w - s / 2.0) - h / w * (
            np.sqrt(1.0 + (v / h) ** 2) - np.sqrt(1.0 + ((v - w * s) / h) ** 2)
        )
        return np.stack([x, np.zeros_like(x), z], axis=-1)

    # int_0^L0 sqrt(H^2 + (V - w s)^2) ds in closed form (u = V - w s).
    def prim(u):
        return 0.5 * (u * np.sqrt(h * h + u * u) + h * h * np.arcsinh(u / h))

    length = rest_length + (prim(v) - prim(v - w * rest_length)) / (w * ea)
    return shape, float(length), float(h)


def cantilever_tip(line_density: float, g: float, length: float, ei: float) -> float:
    """Tip deflection of a cantilever under its own weight, small deflection (Euler-Bernoulli):
    ``q L^4 / (8 EI)`` with ``q = rho A g``."""
    return line_density * g * length**4 / (8.0 * ei)


def string_frequency(tension: float, mass: float, length: float) -> float:
    """Fundamental frequency of a taut string fixed at both ends: ``(1/2L) sqrt(T/mu)`` with
    ``mu = mass / L`` the mass per (stretched) length."""
    return np.sqrt(tension / (mass / length)) / (2.0 * length)


def greville(n: int, degree: int) -> np.ndarray:
    """Greville abscissae of the clamped uniform knot vector on [0, 1]: control points at these
    positions make a straight clamped B-spline uniformly parametrised (``P(s) = s``)."""
    interior = np.linspace(0.0, 1.0, n - degree + 1)
    t = np.concatenate([np.zeros(degree), interior, np.ones(degree)])
    return np.array([t[i + 1 : i + degree + 1].mean() for i in range(n)])
