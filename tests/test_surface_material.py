"""Surfaces in physical units (issue 14, "Material model": the same for surfaces).

Analytic references, written here and not taken from the engine:

* uniaxial stretch of a rectangular patch: strain ``F/(Y W)`` along the load (``Y = E t``) and
  the Poisson contraction ``-ν`` times it across;
* a plate strip under its own weight, clamped: tip deflection ``ρ g L⁴/(8 D)`` (per unit width,
  small deflection), with its convergence in the resolution;
* a patch at rest keeps its shape (zero force on the rest shape), with both integrators;
* mass = density × rest area; bad input named, the world unchanged.

Energy, force and Hessian against finite differences: the engine's unit tests
(``crates/slidespline/src/force/material/surface_tests.rs``).
"""

from __future__ import annotations

import numpy as np
import pytest
import slidespline as ss
from tolerance import (
    ROUNDOFF,
    SURF_CANTILEVER_ORDER,
    SURF_CANTILEVER_REL,
    SURF_INTEGRATORS_REL,
    SURF_REST_DRIFT,
    SURF_UNIAXIAL_REL,
    assert_close,
    assert_less,
)

G = 9.81


def greville(n: int, p: int) -> np.ndarray:
    """Greville abscissae of the clamped uniform B-spline basis of ``n`` functions, degree p:
    control points there make a linear function's parametrisation affine."""
    inner = np.linspace(0.0, 1.0, n - p + 1)
    t = np.concatenate([np.zeros(p), inner, np.ones(p)])
    return np.array([t[i + 1 : i + p + 1].mean() for i in range(n)])


def rect_grid(nu: int, nv: int, length: float, width: float, p: int = 3) -> np.ndarray:
    """A flat ``length × width`` rectangle in the xy-plane, control points at Greville."""
    gu, gv = greville(nu, p), greville(nv, p)
    grid = np.zeros((nu, nv, 3))
    grid[..., 0] = length * gu[:, None]
    grid[..., 1] = width * gv[None, :]
    return grid


def gauss_edge(nv: int, p: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre points and weights (summing to 1) on each knot span of [0, 1]: exact for
    ``∫ b_j(v) dv``, so point loads ``F w_k`` at ``v_k`` are the consistent uniform traction."""
    x, w = np.polynomial.legendre.leggauss(p + 1)
    breaks = np.linspace(0.0, 1.0, nv - p + 1)
    vs, ws = [], []
    for a, b in zip(breaks[:-1], breaks[1:], strict=True):
        vs.extend(a + (b - a) * (x + 1) / 2)
        ws.extend((b - a) / 2 * w)
    return np.array(vs), np.array(ws)


# --- uniaxial stretch ---------------------------------------------------------------------


@pytest.mark.parametrize("poisson", [0.0, 0.3, 0.5])
def test_uniaxial_stretch_strain_and_poisson_contraction(poisson):
    """A 0.2 m × 0.1 m patch (Y = E t = 1000 N/m, ρ = 0.2 kg/m²) pulled at u = 1 by a uniform
    traction of total F = 0.1 N, its edge u = 0 held along x (free to contract along y):
    strain ``F/(Y W) = 1e-3`` and transverse strain ``-ν`` times it, within 1 %.

    The load is exact: probes at the Gauss points of the pulled edge with forces ``F w_k``
    (a probe of stiffness ``k`` pulling towards a target ``D = 1e4`` m away gives ``k D`` to
    ``δ/D ≈ 1e-8``). The uniform state lies in the spline space (affine maps are), so the
    only difference from ``F/(Y W)`` is the model's own: SVK is linear in the Green strain
    ``e + e²/2`` and the traction is nominal (``P = F S``), so ``e (1 + 3e/2) ≈ F/(Y W)``:
    0.15 % at ``e = 1e-3``, inside the 1 % of the brief. Measured: strain −0.150 % from
    ``F/(Y W)`` (that term), contraction −0.085 % (ν = 0.3) and −0.075 % (ν = 0.5) from ``−ν e``."""
    length, width, y, rho, force = 0.2, 0.1, 1000.0, 0.2, 0.1
    nu_, nv_ = 6, 5
    world = ss.World(timestep=1e-2, gravity=(0.0, 0.0, 0.0))
    sheet = world.add_surface(
        ss.bspline_surface(rect_grid(nu_, nv_, length, width)),
        density=rho,
        stretch_stiffness=y,
        poisson=poisson,
        damping=5.0,
    )
    for v in greville(nv_, 3):
        world.add(ss.FixedPoint(sheet, uv=(0.0, v), axes="xz"))
    world.add(ss.FixedPoint(sheet, uv=(0.0, 0.5), axes="y"))
    far = 1e4
    for v, w in zip(*gauss_edge(nv_), strict=True):
        p = sheet.evaluate((1.0, v))
        world.add(
            ss.Probe(sheet, uv=(1.0, v), target=p + [far, 0.0, 0.0], stiffness=force * w / far)
        )
    world.step(400)
    assert_less(float(np.abs(sheet.velocities).max()), 1e-9, "at rest (m/s)")
    q = sheet.control_points
    strain = (q[-1, :, 0].mean() - q[0, :, 0].mean()) / length - 1.0
    across = (q[:, -1, 1] - q[:, 0, 1]).mean() / width - 1.0
    want = force / (y * width)
    assert_close(strain, want, SURF_UNIAXIAL_REL, "strain vs F/(E t W)", relative=True)
    if poisson == 0.0:
        assert_less(abs(across), SURF_UNIAXIAL_REL * want, "no contraction at ν = 0")
    else:
        assert_close(
            across, -poisson * want, SURF_UNIAXIAL_REL, "Poisson contraction", relative=True
        )


# --- cantilever plate strip ---------------------------------------------------------------


def cantilever_tip(
    nu_: int, integrator: str = "implicit", h: float = 1e-2, steps: int = 400, damping: float = 60.0
):
    """A strip 2L × W held along its centre line u = 1/2: by symmetry the slope there is zero,
    so each half is a cantilever of length L clamped at the centre. Returns the mean
    deflection of the two free edges and the sheet."""
    half, width, rho, d, y = 0.1, 0.05, 0.2, 0.1, 1e3
    world = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator=integrator)
    sheet = world.add_surface(
        ss.bspline_surface(rect_grid(nu_, 4, 2 * half, width)),
        density=rho,
        stretch_stiffness=y,
        poisson=0.3,
        bend_stiffness=d,
        damping=damping,
    )
    for v in greville(4, 3):
        world.add(ss.FixedPoint(sheet, uv=(0.5, v)))
    world.step(steps)
    ends = sheet.evaluate(np.array([[0.0, 0.5], [1.0, 0.5]]))
    return -ends[:, 2].mean(), rho * G * half**4 / (8 * d), sheet


def test_cantilever_plate_strip_tip_deflection_and_convergence():
    """Tip deflection against ``ρ g L⁴/(8 D)`` (L = 0.1 m, ρ = 0.2 kg/m², D = 0.1 N·m:
    2.45e-4 m, small: w/L = 2.5e-3).

    Measured relative errors (odd point counts: the held centre line is a knot line):
    5 points -1.6e-5, 7 points -5.6e-6, 9 -4.4e-6, 11 -4.26e-6, 19 -4.24e-6; the floor is the
    geometric nonlinearity of a finite deflection, of order (w/L)² = 6e-6, not the
    discretisation. Asserted: within SURF_CANTILEVER_REL at 7 points, and the distance to the
    finest (35 points) falls by at least SURF_CANTILEVER_ORDER per refinement 5 → 7 → 9 → 11.
    (With an even count the centre line falls inside a span, whose symmetric cubic cannot
    take the clamp's shape: -4.5 % at 6 points. Hold a strip on a knot line.)"""
    tips = {n: cantilever_tip(n)[0] for n in (5, 7, 9, 11, 35)}
    want = cantilever_tip(5)[1]
    print("cantilever tip / reference - 1:", {n: t / want - 1 for n, t in tips.items()})
    assert_close(tips[7], want, SURF_CANTILEVER_REL, "tip at 7 control points", relative=True)
    assert_close(tips[35], want, SURF_CANTILEVER_REL, "tip at 35 control points", relative=True)
    dist = [abs(tips[n] - tips[35]) for n in (5, 7, 9, 11)]
    for a, b in zip(dist[:-1], dist[1:], strict=True):
        assert_less(b * SURF_CANTILEVER_ORDER, a, "convergence to the finest strip")


def test_cantilever_explicit_and_implicit_agree():
    """Both integrators on the 7-point strip: the explicit step at 5 µs (stable: the bending
    wave across one span needs h below about 7 µs), overdamped (γ = 500/s: the fundamental,
    ω₁ = 1.875² √(D/(ρ L⁴)) = 248 rad/s, decays at ω₁²/γ = 123/s), settles in 0.15 s to the
    implicit step's equilibrium."""
    tip_i, want, _ = cantilever_tip(7)
    tip_e, _, sheet = cantilever_tip(7, integrator="explicit", h=5e-6, steps=30_000, damping=500.0)
    assert_less(float(np.abs(sheet.velocities).max()), 1e-6, "explicit run at rest (m/s)")
    assert_close(tip_e, tip_i, SURF_INTEGRATORS_REL, "explicit vs implicit tip", relative=True)
    assert_close(tip_i, want, 0.1, "coarse strip near the reference", relative=True)


# --- rest shape, mass, input --------------------------------------------------------------


def curved_grid(n: int = 6) -> np.ndarray:
    g = rect_grid(n, n, 0.3, 0.2)
    g[..., 2] = 0.05 * np.sin(3 * g[..., 0]) * np.cos(4 * g[..., 1])
    return g


@pytest.mark.parametrize("integrator", ["implicit", "explicit"])
def test_patch_at_rest_keeps_its_shape(integrator):
    """A curved 6 × 6 patch with every material term, no gravity: its rest shape carries no
    force, so 200 steps leave it where it is (to round-off)."""
    world = ss.World(timestep=1e-4, gravity=(0.0, 0.0, 0.0), integrator=integrator)
    grid = curved_grid()
    sheet = world.add_surface(
        ss.bspline_surface(grid),
        density=0.3,
        stretch_stiffness=500.0,
        poisson=0.4,
        bend_stiffness=1e-3,
        thickness=1e-3,
    )
    world.step(200)
    assert_close(sheet.control_points, grid, SURF_REST_DRIFT, "rest shape after 200 steps")
    assert_less(float(np.abs(sheet.velocities).max()), SURF_REST_DRIFT, "velocities at rest")


def test_mass_is_density_times_rest_area():
    """A planar patch (a trapezoid with unevenly spaced control points: a non-affine
    parametrisation) has area ``(a + b)/2 · h`` exactly (its area element ``|det J|`` is a
    polynomial the rule integrates exactly); the mass is ρ times it, and ``mass=`` gives the
    same surface as ``density=`` of ``mass/area``."""
    n = 5
    s = np.linspace(0, 1, n) ** 1.3
    t = np.linspace(0, 1, n) ** 0.8
    a, b, hgt = 0.4, 0.2, 0.3
    grid = np.zeros((n, n, 3))
    for i, si in enumerate(s):
        for j, tj in enumerate(t):
            wdt = a + (b - a) * tj
            grid[i, j] = [wdt * (si - 0.5), hgt * tj, 0.0]
    area = (a + b) / 2 * hgt
    world = ss.World(gravity=(0.0, 0.0, -G))
    sheet = world.add_surface(ss.bspline_surface(grid), density=0.15, stretch_stiffness=10.0)
    assert_close(sheet.material["rest_area"], area, ROUNDOFF, "rest area", relative=True)
    assert_close(sheet.mass, 0.15 * area, ROUNDOFF, "mass = density x area", relative=True)
    other = world.add_surface(ss.bspline_surface(grid), mass=0.15 * area, stretch_stiffness=10.0)
    assert_close(other.material["density"], 0.15, ROUNDOFF, "density from mass", relative=True)
    assert sheet.material["poisson"] == 0.3  # the documented default
    # Gravity: the total weight is m g (the force on the free-falling sheet: a = g).
    world.step(1)
    v = sheet.velocities[..., 2]
    assert_close(v, -G * world.timestep, ROUNDOFF * 10, "free fall: every point at -g h")


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"density": 0.0, "stretch_stiffness": 1.0}, "density"),
        ({"density": 0.1, "stretch_stiffness": -1.0}, "stretch_stiffness"),
        ({"density": 0.1, "poisson": 0.7}, "poisson"),
        ({"density": 0.1, "poisson": -0.1}, "poisson"),
        ({"density": 0.1, "bend_stiffness": float("nan")}, "bend_stiffness"),
        ({"density": 0.1, "thickness": -1e-3}, "thickness"),
        ({"density": 0.1, "mass": 1.0}, "density"),
        ({"stretch_stiffness": 1.0}, "density"),
        ({"density": "heavy"}, "density"),
    ],
)
def test_bad_material_input_is_named_and_the_world_unchanged(kwargs, name):
    world = ss.World()
    kw = dict(kwargs)
    mass = kw.pop("mass", None)
    with pytest.raises((ValueError, TypeError), match=name):
        world.add_surface(ss.bspline_surface(curved_grid(4)), mass=mass, **kw)
    assert len(world.bodies) == 0


def test_degenerate_rest_shape_is_refused():
    """A grid collapsed to a line has no rest metric: refused, naming the grid."""
    grid = rect_grid(4, 4, 1.0, 1.0)
    grid[..., 1] = 0.0
    world = ss.World()
    with pytest.raises(ValueError, match="grid"):
        world.add_surface(ss.bspline_surface(grid), density=0.1, stretch_stiffness=1.0)
    assert len(world.bodies) == 0


# --- scene files ----------------------------------------------------------------------------

SHEET = """
[world]
timestep = 1e-3
gravity = [0.0, 0.0, -9.81]

[[bodies]]
name = "pad"
kind = "bspline_surface"
density = 0.55
stretch_stiffness = 600.0
poisson = 0.48
bend_stiffness = 1.6e-5
thickness = 5e-4
damping = 5.0
generator = { type = "plane", center = [0.0, 0.0, 0.0], size = [0.1, 0.08], n = [6, 5] }
"""


def test_scene_keys_build_save_and_reload_a_material_surface(tmp_path):
    """The surface keys of docs/scenes.md build the material through ``add_surface``; a saved
    scene holds them (and the rest shape in ``grid``) and reloads to the same world."""
    from slidespline.scene import load_scene, save_scene, scene_from_text

    scene = scene_from_text(SHEET, "pad.toml")
    pad = scene.world.surfaces[0]
    want = {
        "density": 0.55,
        "stretch_stiffness": 600.0,
        "poisson": 0.48,
        "bend_stiffness": 1.6e-5,
        "thickness": 5e-4,
    }
    for k, v in want.items():
        assert pad.material[k] == v, k
    assert_close(pad.mass, 0.55 * 0.1 * 0.08, ROUNDOFF, "mass = ρ A", relative=True)
    scene.world.step(20)
    path = tmp_path / "pad.toml"
    save_scene(scene.world, path)
    again = load_scene(path).world
    pad2 = again.surfaces[0]
    assert pad2.material == pad.material
    assert_close(pad2.control_points, pad.control_points, ROUNDOFF, "reloaded state")
    scene.world.step(20)
    again.step(20)
    assert_close(pad2.control_points, pad.control_points, ROUNDOFF, "same motion after reload")


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("poisson = 0.48", "poisson = 0.6", "bodies[0].poisson"),
        ("density = 0.55", "density = 0.0", "bodies[0].density"),
        ("thickness = 5e-4", "thickness = -1.0", "bodies[0].thickness"),
        ("density = 0.55", "density = 0.55\nmass = 1.0", "bodies[0].density"),
        ("bend_stiffness = 1.6e-5", "bend_stiffness = -1.0", "bodies[0].bend_stiffness"),
    ],
)
def test_scene_surface_material_bad_values_name_the_key(old, new, key):
    from slidespline.scene import SceneError, scene_from_text

    with pytest.raises(SceneError) as e:
        scene_from_text(SHEET.replace(old, new), "pad.toml")
    assert str(e.value).startswith(f"pad.toml: {key}: "), str(e.value)


def test_info_shows_a_surface_material(capsys):
    """``slidespline info`` prints a surface's material (suture-tissue: the silicone pad)."""
    from slidespline import cli

    assert cli.main(["info", "suture-tissue"]) == 0
    out = capsys.readouterr().out
    assert "mass 0.198 kg" in out  # 0.55 kg/m² × 0.6 m × 0.6 m
    assert "material density 0.55 kg/m^2, E t 600 N/m, poisson 0.48, D 1.6e-05 N m" in out
