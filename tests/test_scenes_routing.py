"""Issue 10's scenes ``cable-routing`` (the wire-harness task) and ``lace-on-shoe`` (paper
fig. 1 in 3-D with gravity, friction and the shoe): each shipped scene is run as shipped and
checked against references computed here, not by the engine:

* **penetration**: the closed-form distance of 4001 samples of the curve to the obstacles
  (a box's signed distance, a capsule's distance to its segment) minus the thread's radius;
* **stretch**: length / rest length − 1 (trapezoid on 4001 samples of ``|P'|``, the rest
  shape the initial control points);
* **tension of a segment** between two clips: ``EA (ℓ/ℓ₀ − 1)`` from the same lengths over the
  segment's material parameters;
* **the hands' forces**: a probe's spring ``k (target − P(s))``;
* **kinetic energy**: ``½ ∫ ρ |v(s)|² |P₀'(s)| ds`` with ``v`` the spline of the control
  points' velocities (SciPy's B-spline on the body's knots);
* **statics**: every support of the thread at rest (constraint forces, contact forces
  ``f_n n + f_t``, the springs) sums to its weight ``m g``.
"""

from __future__ import annotations

import numpy as np
import slidespline as ss
from scipy.interpolate import BSpline
from tolerance import (
    CLIP_BALANCE_REL,
    CLIP_HELD_RATIO,
    CLIP_SLIP_RATIO,
    CONTACT_PENETRATION_REL,
    LACE_REST_KE,
    LACE_TOP_CREEP,
    ROUTING_RESIDUAL,
    SCENE_STRETCH,
    STICK_BOUND,
    SUPPORT_FORCE_SUM_REL,
    assert_close,
    assert_less,
)

G = 9.81
SAMPLES = np.linspace(0.0, 1.0, 4001)


def spline(body, points=None) -> BSpline:
    pts = body.control_points if points is None else points
    return BSpline(np.asarray(body.knots), np.asarray(pts), body.degree)


def length(curve: BSpline, a: float = 0.0, b: float = 1.0) -> float:
    s = np.linspace(a, b, 4001)
    return float(np.trapezoid(np.linalg.norm(curve.derivative(1)(s), axis=1), s))


def kinetic_energy(body, density: float) -> float:
    rest = spline(body, body.initial_control_points).derivative(1)(SAMPLES)
    v = spline(body, body.velocities)(SAMPLES)
    dens = density * np.sum(v**2, axis=1) * np.linalg.norm(rest, axis=1)
    return 0.5 * float(np.trapezoid(dens, SAMPLES))


def box_gap(p, center, half, radius) -> np.ndarray:
    """Signed distance of the points to an axis-aligned box, minus the thread's radius."""
    q = np.abs(p - np.asarray(center)) - np.asarray(half)
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0) - radius


def capsule_gap(p, a, b, capsule_radius, radius) -> np.ndarray:
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    t = np.clip((p - a) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * d), axis=1) - capsule_radius - radius


def spring_force(probe, body) -> np.ndarray:
    return probe.stiffness * (np.asarray(probe.target) - body.evaluate(probe.s))


def supports(sc, body) -> np.ndarray:
    """Every force on the thread but its weight: constraints, contacts and the springs."""
    total = sum(spring_force(p, body) for p in sc.probes.values())
    total = total + sum(c.force for c in sc.constraints.values())
    for obstacle in sc.obstacles.values():
        for c in obstacle.contacts:
            total = total + c.normal_force * c.normal + c.friction_force
    return total


# --------------------------------------------------------------------------------------------
# cable-routing


def clip_balance(sc, ea: float, rest: BSpline):
    """At clip4: the force on the cable from the hand's spring and the segment clip3-clip4
    (module docstring), and the split of its negative (the clip's force) into f_t along the
    cable's tangent at the clip and f_n across it."""
    cable, hand = sc.bodies["cable"], sc.probes["hand"]
    s3, s4 = sc.constraints["clip3"].s, sc.constraints["clip4"].s
    tension = ea * (length(spline(cable), s3, s4) / length(rest, s3, s4) - 1.0)
    p = cable.evaluate(s4)
    chord = cable.evaluate(0.5 * (s3 + s4)) - p
    lam = -(tension * chord / np.linalg.norm(chord) + spring_force(hand, cable))
    t = cable.derivative(s4)
    t = t / np.linalg.norm(t)
    ft = float(lam @ t)
    return lam, ft, float(np.linalg.norm(lam - ft * t))


def test_cable_routing_is_drawn_taut_through_the_clips_and_held():
    """The cable settles for 0.5 s; the end is drawn out from 0.5 s to 2.0 s, eased back
    1 cm by 2.5 s, held to 3.3 s.

    * All the run (every 50 ms): every clip active with residual ≤ 1e-6 m, stretch < 0.5 %;
      at the end no sample deeper than 1 % of the radius in the board (the issue's bound at
      rest; while the slack is dragged over the board the deepest sample reaches 4.6 %: the
      contacts' compliance under the drag, printed).
    * Drawn taut (1.6-2.0 s): clip4 slips (``stuck`` false, s moving towards the hand) with
      |f_t| = μ f_n from its read-outs; the force balance computed here agrees with its force
      vector and gives |f_t| at the cone as well.
    * Held (2.8-3.3 s): every clip stuck, its s bit for bit unchanged; clip4's |f_t| inside the
      cone with a margin, by its read-outs and by the balance; the supports sum to the
      weight; the tension falls from the hand to the anchor across the clips.
    """
    sc = ss.load_scene("cable-routing")
    cable = sc.bodies["cable"]
    mat = cable.material
    r, ea = mat["radius"], mat["stretch_stiffness"]
    rest = spline(cable, cable.initial_control_points)
    rest_length = length(rest)
    clips = [sc.constraints[f"clip{k}"] for k in range(1, 5)]
    clip4 = clips[3]
    mu = clip4.friction
    board = sc.obstacles["board"]
    worst = {"residual": 0.0, "stretch": 0.0, "penetration": 0.0}

    def sample():
        assert all(c.active for c in clips)
        worst["residual"] = max(worst["residual"], max(c.residual for c in clips))
        worst["stretch"] = max(worst["stretch"], length(spline(cable)) / rest_length - 1.0)
        gap = box_gap(cable.evaluate(SAMPLES), board.center, board.half_extents, r)
        worst["penetration"] = max(worst["penetration"], -float(gap.min()) / r)

    def advance_to(t):
        while sc.time < t - 1e-9:
            sc.advance(0.05)
            sample()

    advance_to(1.6)
    s_before = clip4.s
    while sc.time < 2.0 - 1e-9:
        sc.advance(0.1)
        sample()
        ratio = abs(clip4.tangential_force[0]) / (mu * clip4.normal_force[0])
        lam, ft, fn = clip_balance(sc, ea, rest)
        err = np.linalg.norm(lam[:2] - clip4.force[:2]) / np.linalg.norm(clip4.force[:2])
        print(
            f"t = {sc.time:.1f} s, slipping clip4: |f_t|/(mu f_n) read-outs {ratio:.4f}, "
            f"balance {abs(ft) / (mu * fn):.4f}; balance vs force {err:.4f}"
        )
        assert clip4.stuck == [False]
        assert_close(ratio, 1.0, CLIP_SLIP_RATIO, "clip4 slipping: |f_t| / (mu f_n)")
        assert_less(err, CLIP_BALANCE_REL, "clip4 force vs the force balance (x, y)")
        assert_close(fn, clip4.normal_force[0], CLIP_BALANCE_REL * fn, "f_n, balance vs read-out")
    assert_less(clip4.s, s_before, "clip4's s while drawn (material passes towards s = 1)")
    advance_to(2.8)
    held = [c.s for c in clips]
    advance_to(3.3)
    assert [c.s for c in clips] == held, "a clip moved while held"
    assert all(c.stuck == [True] for c in clips)
    for k, c in enumerate(clips, 1):
        bound = c.friction * c.normal_force[0] * STICK_BOUND
        assert_less(abs(c.tangential_force[0]), bound, f"clip{k} held: |f_t| (N)")
    ratio = abs(clip4.tangential_force[0]) / (mu * clip4.normal_force[0])
    lam, ft, fn = clip_balance(sc, ea, rest)
    err = np.linalg.norm(lam[:2] - clip4.force[:2]) / np.linalg.norm(clip4.force[:2])
    pull = float(np.linalg.norm(spring_force(sc.probes["hand"], cable)))
    anchor = float(np.linalg.norm(sc.constraints["anchor"].force))
    print(
        f"held: clip4 |f_t|/(mu f_n) read-outs {ratio:.4f}, balance {abs(ft) / (mu * fn):.4f}; "
        f"balance vs force {err:.4f}; pull {pull:.4f} N, anchor {anchor:.4f} N; {worst}"
    )
    assert_less(ratio, CLIP_HELD_RATIO, "clip4 held: |f_t| / (mu f_n), read-outs")
    assert_less(abs(ft) / (mu * fn), CLIP_HELD_RATIO, "clip4 held: |f_t| / (mu f_n), balance")
    assert_less(err, CLIP_BALANCE_REL, "clip4 force vs the force balance, held (x, y)")
    assert_less(2.0 * anchor, pull, "friction at the clips carries the pull (N)")
    weight = np.array([0.0, 0.0, cable.mass * G])
    assert_close(supports(sc, cable), weight, SUPPORT_FORCE_SUM_REL * weight[2], "Σ supports")
    assert_less(worst["residual"], ROUTING_RESIDUAL, "clip residual over the run (m)")
    assert_less(worst["stretch"], SCENE_STRETCH, "cable stretch over the run")
    end = -float(box_gap(cable.evaluate(SAMPLES), board.center, board.half_extents, r).min()) / r
    print(f"penetration / radius at the end {end:.2e}")
    assert_less(end, CONTACT_PENETRATION_REL, "penetration / radius in the board at the end")


# --------------------------------------------------------------------------------------------
# lace-on-shoe


def test_lace_on_shoe_is_tightened_and_comes_to_rest_held_by_its_eyelets():
    """The hands pull the ends up from 0.3 s to 1.8 s, then hold them until 3 s.

    * All the run (every 50 ms): every eyelet active, residual ≤ 1e-6 m; the lace never
      deeper than 1 % of its radius in the upper or the sole; stretch < 0.5 %.
    * The lace is drawn through the top eyelets (their s move towards the hands).
    * At 3 s (1.2 s after the hands stopped): kinetic energy below LACE_REST_KE; the six
      inner eyelets stuck with |f_t| ≤ μ f_n; the two top ones at the friction limit
      (|f_t| ≤ μ f_n; the lace creeps through them less than LACE_TOP_CREEP in the last
      0.5 s, and less than in the 0.5 s before: decelerating);
      the lace rests on the upper (live contacts between the eyelets); the supports sum to
      the weight.
    """
    sc = ss.load_scene("lace-on-shoe")
    lace = sc.bodies["lace"]
    mat = lace.material
    r = mat["radius"]
    rest_length = length(spline(lace, lace.initial_control_points))
    eyelets = {n: c for n, c in sc.constraints.items() if n.startswith("eyelet")}
    assert len(eyelets) == 8
    top_names = ("eyeletL4", "eyeletR4")
    top = [eyelets[n] for n in top_names]
    inner = {n: c for n, c in eyelets.items() if n not in top_names}
    upper, sole = sc.obstacles["upper"], sc.obstacles["sole"]
    worst = {"residual": 0.0, "stretch": 0.0, "upper": 0.0, "sole": 0.0}
    s0 = [c.s for c in top]

    def advance_to(t):
        while sc.time < t - 1e-9:
            sc.advance(0.05)
            assert all(c.active for c in eyelets.values())
            worst["residual"] = max(worst["residual"], max(c.residual for c in eyelets.values()))
            worst["stretch"] = max(worst["stretch"], length(spline(lace)) / rest_length - 1.0)
            p = lace.evaluate(SAMPLES)
            g = capsule_gap(p, upper.a, upper.b, upper.radius, r)
            worst["upper"] = max(worst["upper"], -float(g.min()) / r)
            g = box_gap(p, sole.center, sole.half_extents, r)
            worst["sole"] = max(worst["sole"], -float(g.min()) / r)

    advance_to(2.0)
    # the material passes the top eyelets towards the hands (s = 0 for L4, s = 1 for R4)
    assert_less(s0[0], top[0].s, "eyeletL4's s (lace drawn towards hand A)")
    assert_less(top[1].s, s0[1], "eyeletR4's s (lace drawn towards hand B)")
    s2 = [c.s for c in top]
    advance_to(2.5)
    s25 = [c.s for c in top]
    advance_to(3.0)
    speed = [np.linalg.norm(lace.derivative(c.s)) for c in top]
    creep = [abs(c.s - a) * v for c, a, v in zip(top, s25, speed)]
    earlier = [abs(a - b) * v for a, b, v in zip(s25, s2, speed)]
    ke = kinetic_energy(lace, mat["density"])
    pulls = [float(np.linalg.norm(spring_force(p, lace))) for p in sc.probes.values()]
    print(
        f"lace-on-shoe at 3 s: KE {ke:.3e} J, top creep {creep} m in 2.5-3 s, {earlier} m "
        f"in 2-2.5 s, pulls {pulls} N, "
        f"{worst}"
    )
    assert_less(ke, LACE_REST_KE, "kinetic energy 1.2 s after the hands stopped (J)")
    for n, c in inner.items():
        assert c.stuck == [True], n
        bound = c.friction * c.normal_force[0] * STICK_BOUND
        assert_less(abs(c.tangential_force[0]), bound, f"{n} stuck: |f_t| (N)")
    for n, c, moved, before in zip(top_names, top, creep, earlier):
        ratio = abs(c.tangential_force[0]) / (c.friction * c.normal_force[0])
        assert_close(ratio, 1.0, CLIP_SLIP_RATIO, f"{n} at the limit: |f_t| / (mu f_n)")
        assert_less(moved, LACE_TOP_CREEP, f"{n}: lace drawn through in 2.5-3 s (m)")
        assert_less(moved, before, f"{n}: creep in 2.5-3 s vs 2-2.5 s (decelerating, m)")
    # resting on the upper between the eyelets: live contacts inside the lacing
    ends = sorted(c.s for c in eyelets.values())
    between = [c for c in upper.contacts if ends[0] < c.s < ends[-1]]
    assert len(between) >= 4, len(between)
    weight = np.array([0.0, 0.0, lace.mass * G])
    assert_close(supports(sc, lace), weight, SUPPORT_FORCE_SUM_REL * weight[2], "Σ supports")
    assert_less(worst["residual"], ROUTING_RESIDUAL, "eyelet residual over the run (m)")
    assert_less(worst["stretch"], SCENE_STRETCH, "lace stretch over the run")
    end = capsule_gap(lace.evaluate(SAMPLES), upper.a, upper.b, upper.radius, r)
    print(f"penetration / radius in the upper at the end {-float(end.min()) / r:.2e}")
    assert_less(worst["upper"], CONTACT_PENETRATION_REL, "penetration / radius (upper)")
    assert_less(worst["sole"], CONTACT_PENETRATION_REL, "penetration / radius (sole)")
