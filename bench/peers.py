"""slidespline against MuJoCo's cable and PyElastica on the same problems, in one run (issue 14).

Run: ``.venv/bin/python bench/peers.py [--quick]`` after ``pip install -e '.[bench]'`` (the peers,
``mujoco<4`` and ``pyelastica``, are a bench extra, never a product dependency). Prints Markdown
tables (paste them into bench/RESULTS.md, section "Peers").

Problems
--------
(a) **Elastic catenary**: L = 1 m, 0.1 kg, EA = 10⁴ N (and 100 N), EI = 10⁻⁵ N·m², radius 1 mm,
    straight along x at rest; one end pinned at the origin, the other brought from x = 1 to
    x = 0.8 in 0.5 s (smooth ramp ``1 − 0.2 (3a² − 2a³)``), then left to settle. Resolution 41
    and 161 (control points for slidespline, vertices for MuJoCo, nodes for PyElastica).
    Reference: Irvine's elastic catenary (``tests/analytic.py``) at the same Lagrangian
    coordinate. The error is the largest distance, in mm, between the engine's rest shape and
    the reference: at 401 parameters along the spline for slidespline, at the vertices or nodes
    for the peers (a peer is not penalised for what it draws between its points).
(b) **Thread through a frictionless ring** (``bench/run.py: ring_world``): one end fixed at the
    origin, a ring at (0.5, 0, 0), the free end hanging, 161 points, EA = 10⁴ N. Reference: the
    force balance of ``bench/kink.py: force_balance`` (the fixed span an elastic catenary whose
    end tension is the weight of the hanging part): the ring's material coordinate ℓ and the
    fixed span's sag. Only slidespline has a sliding point; see ``RING_PEERS`` for the peers.

Columns
-------
* largest stable step: the largest step for which max(0.05 s, 200 steps) of the problem from
  its initial state (the ramp running) stay finite, with every point slower than 20 m/s and
  the moving end within 1 cm of its target (MuJoCo's equality is soft: at 1/60 s it lets
  the end go by ~5 cm; while the end moves it lags by ~1 mm, which is not instability), and,
  for MuJoCo, no bad-acceleration warning (MuJoCo resets a diverged state silently).
  Found by quartering from 1/60 s, then ``bench/run.py``'s geometric bisection (6 halvings).
  ``≥ 1/60 s`` when 1/60 s is stable. The ring uses ``bench/run.py: largest_stable_step``
  itself (0.05 s finite, |q̇| < 20 m/s). A bisected step whose settle run then fails is
  retried at h/√2 (the column says so).
* µs per step: median over repeats of a chunk of steps from the settled state (after a
  warm-up), wall clock and this process's CPU time (on a shared machine the CPU time is the
  steadier of the two); wall (CPU) s per simulated s = µs per step / h.
* error: as above, after settling (chunks of 0.5 s until no point moves more than 10 µm in a
  chunk, at most ``--settle-max`` s after the ramp).

Engine settings (each engine's own way of stating the same thread):

* slidespline: ``add_curve(bspline(41 or 161 points), density=0.1, stretch_stiffness=EA,
  bend_stiffness=1e-5, radius=1e-3, damping=10)``, two ``FixedPoint``; implicit at 1 ms and
  1/60 s, explicit at its largest stable step.
* MuJoCo 3.x: ``<composite type="cable">`` with the ``mujoco.elasticity.cable`` plugin,
  ``bend = EI / (π r⁴/4)``, ``twist = GJ / (π r⁴/2)`` with GJ = EI/1.3 (Poisson 0.3), r = 1 mm
  capsules, 0.1 kg in total; ``initial="ball"`` pins the first vertex, a ``connect`` equality
  (solref 2 ms, solimp 0.9999: stiff, so the pinned end does not sag under the load) ties the last
  vertex to a mocap body that follows the ramp; joint damping 0.005·(n−1)/40 N·m·s (the cable's
  bending dissipation, ∝ 1/segment length; MuJoCo has no mass-proportional damping; of
  0.002, 0.005 and 0.02 at n = 41 the one that settles fastest); PGS solver (the fastest of
  Newton/CG/PGS measured on this scene). **The cable is inextensible**: stretch is not modelled,
  so EA does not enter and the 100 N case shows the missing stretch as error.
* PyElastica: ``CosseratRod.straight_rod`` (n − 1 elements, r = 1 mm, density 0.1/(πr²),
  E = EA/(πr²), shear modulus E/3), bending matrix set to EI (twist EI/1.3), nodes 0 and n − 1
  pinned by a position constraint (the last following the ramp), ``GravityForces``,
  ``AnalyticalLinearDamper(uniform_damping_constant=10)`` (the same −γv, γ = 10/s, as
  slidespline), ``PositionVerlet``. The first run compiles numba kernels (~20–45 s, cached).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import os
import statistics
import subprocess
import sys
import time
import warnings

import numpy as np
import slidespline as ss

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "tests"))

import analytic  # noqa: E402  (tests/analytic.py: Irvine's elastic catenary)
import run as bench_run  # noqa: E402  (bench/run.py: ring_world, largest_stable_step, time_steps)
from kink import force_balance  # noqa: E402  (bench/kink.py: the ring's force balance)

MASS, LENGTH, G = 0.1, 1.0, 9.81
EI, RADIUS, GAMMA = 1e-5, 1e-3, 10.0
SPAN, RAMP = 0.8, 0.5
STABLE_SIM, STABLE_STEPS, STABLE_VMAX, STABLE_GAP = 0.05, 200, 20.0, 1e-2
REST_MOVE = 1e-5  # m: "at rest" when no point moves more than this in a 0.5 s chunk
RING_PEERS = {
    "MuJoCo 3.x cable": (
        "not expressible: no sliding constraint on a cable (its bodies are rigid links; an "
        "equality ties fixed body frames). Closest honest approximation: a ring built from "
        "capsule geoms around the cable with frictionless contacts (condim 1), a contact "
        "problem with penetration and snagging at the links' joints; not built here."
    ),
    "PyElastica": (
        "not expressible: constraints act on fixed nodes or elements; a frictionless ring "
        "sliding along the rod would need a custom force on the nearest element (a penalty "
        "spring, not a constraint); not built here."
    ),
}


def ramp_x(t: float) -> float:
    """x of the moving end at time t: 1 → 0.8 over RAMP seconds, C¹ at both ends."""
    a = min(max(t / RAMP, 0.0), 1.0)
    return 1.0 - (1.0 - SPAN) * (3 * a * a - 2 * a**3)


# ---------------------------------------------------------------------------------- engines --


class Catenary:
    """One engine's catenary at one resolution, stiffness and step. Subclasses provide
    ``_advance(k)`` (k steps, the moving end following ``ramp_x``), ``points()`` (rest-shape
    sample points, shape (m, 3)), ``lagrangian()`` (their rest arc-length coordinate),
    ``speed()`` (largest point speed, m/s) and ``finite()``."""

    def __init__(self, n: int, ea: float, h: float):
        self.n, self.ea, self.h, self.t = n, ea, h, 0.0

    def advance(self, k: int) -> None:
        """k steps; while the ramp runs, one step at a time (the end target is set each step)."""
        ramp_steps = max(0, int(round((RAMP - self.t) / self.h)))
        r = min(k, ramp_steps)
        for _ in range(r):
            self._advance(1, ramp_x(self.t + self.h))
        if k > r:
            self._advance(k - r, SPAN)

    def stable(self) -> bool:
        """The stated criterion (module docstring): max(0.05 s, 200 steps) from the initial
        state stay finite, every point slower than 20 m/s, the moving end within 1 cm of its
        target."""
        steps = max(STABLE_STEPS, int(round(STABLE_SIM / self.h)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a diverging probe may warn: the answer is False
            try:
                self.advance(steps)
            except (RuntimeError, FloatingPointError, ValueError):
                return False
        return self.ok()

    def ok(self) -> bool:
        """Finite, every point slower than 20 m/s, the moving end within 1 cm of its target."""
        if not self.finite():
            return False
        target = np.array([ramp_x(self.t), 0.0, 0.0])
        gap = float(np.linalg.norm(self.points()[-1] - target))
        return self.speed() < STABLE_VMAX and gap < STABLE_GAP

    def settle(self, max_time: float) -> tuple[float, float]:
        """Ramp, then 0.5 s chunks until no point moves more than REST_MOVE in a chunk (or
        max_time after the ramp). Returns (simulated time after the ramp, last chunk's move)."""
        self.advance(int(round(RAMP / self.h)))
        chunk = max(1, int(round(0.5 / self.h)))
        t, move = 0.0, float("inf")
        while t < max_time and move > REST_MOVE:
            p = self.points().copy()
            self.advance(chunk)
            t += chunk * self.h
            move = float(np.abs(self.points() - p).max()) if self.finite() else float("nan")
            if not np.isfinite(move):
                break
        return t, move

    def error(self, ea: float | None = None) -> float:
        """Largest distance (m) of the sample points to Irvine's closed form (for ``ea``, by
        default the problem's own)."""
        ea = self.ea if ea is None else ea
        shape, _, _ = analytic.irvine_catenary(LENGTH, MASS * G, ea, SPAN)
        return float(np.linalg.norm(self.points() - shape(self.lagrangian()), axis=1).max())

    def time_per_step(self, steps: int, repeats: int) -> tuple[float, float]:
        """Median (wall, CPU) seconds per step over `repeats` chunks of `steps` (after one
        warm-up chunk). CPU is this process's time: on a shared machine the wall time also
        counts the time the process waited for a core."""
        self.advance(max(1, steps // 4))
        wall, cpu = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            self.advance(steps)
            wall.append((time.perf_counter() - t0) / steps)
            cpu.append((time.process_time() - c0) / steps)
        return statistics.median(wall), statistics.median(cpu)


class SlideSpline(Catenary):
    def __init__(self, n: int, ea: float, h: float, integrator: str = "implicit"):
        super().__init__(n, ea, h)
        self.w = ss.World(timestep=h, gravity=(0.0, 0.0, -G), integrator=integrator)
        self.c = self.w.add_curve(
            ss.bspline(np.linspace([0.0, 0.0, 0.0], [LENGTH, 0.0, 0.0], n)),
            density=MASS / LENGTH,
            stretch_stiffness=ea,
            bend_stiffness=EI,
            radius=RADIUS,
            damping=GAMMA,
        )
        self.w.add(ss.FixedPoint(self.c, 0.0, target=(0.0, 0.0, 0.0)))
        self.end = self.w.add(ss.FixedPoint(self.c, 1.0, target=(LENGTH, 0.0, 0.0)))
        self.u = np.linspace(0.0, 1.0, 401)
        # Straight at rest: the Lagrangian coordinate of parameter u is x of the rest shape.
        self.s = self.c.evaluate(self.u)[:, 0].copy()

    def _advance(self, k: int, x: float) -> None:
        self.end.target = (x, 0.0, 0.0)
        self.w.step(k)
        self.t += k * self.h

    def points(self) -> np.ndarray:
        return self.c.evaluate(self.u)

    def lagrangian(self) -> np.ndarray:
        return self.s

    def speed(self) -> float:
        return float(np.abs(self.c.velocities).max())

    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.c.control_points)))


def mujoco_xml(n: int, h: float) -> str:
    """The cable of the module docstring as MJCF."""
    e = EI / (np.pi * RADIUS**4 / 4)
    g = (EI / 1.3) / (np.pi * RADIUS**4 / 2)
    return f"""
<mujoco>
  <extension><plugin plugin="mujoco.elasticity.cable"/></extension>
  <option timestep="{h!r}" gravity="0 0 {-G}" solver="PGS"/>
  <worldbody>
    <composite prefix="c" type="cable" curve="s" count="{n} 1 1" size="{LENGTH}"
               offset="0 0 0" initial="ball">
      <plugin plugin="mujoco.elasticity.cable">
        <config key="twist" value="{g!r}"/><config key="bend" value="{e!r}"/>
      </plugin>
      <joint kind="main" damping="{0.005 * (n - 1) / 40!r}"/>
      <geom type="capsule" size="{RADIUS}" mass="{MASS / (n - 1)!r}" contype="0"
            conaffinity="0"/>
    </composite>
    <body name="anchor" mocap="true" pos="{LENGTH} 0 0"/>
  </worldbody>
  <equality>
    <connect body1="cB_last" body2="anchor" anchor="{LENGTH / (n - 1)!r} 0 0"
             solref="0.002 1" solimp="0.9999 0.9999 0.001"/>
  </equality>
</mujoco>"""


class MuJoCo(Catenary):
    def __init__(self, n: int, ea: float, h: float):
        import mujoco

        super().__init__(n, ea, h)
        self.mj = mujoco
        self.m = mujoco.MjModel.from_xml_string(mujoco_xml(n, h))
        self.d = mujoco.MjData(self.m)
        self.tip = self.m.site("cS_last").id
        mujoco.mj_forward(self.m, self.d)

    def _advance(self, k: int, x: float) -> None:
        self.d.mocap_pos[0, 0] = x
        self.mj.mj_step(self.m, self.d, k)
        self.t += k * self.h

    def points(self) -> np.ndarray:
        # mj_step leaves the kinematics of the step's start in d.xpos: recompute for the
        # current state (mj_forward does not advance time).
        self.mj.mj_forward(self.m, self.d)
        return np.vstack([self.d.xpos[1 : self.n], self.d.site_xpos[self.tip][None]])

    def lagrangian(self) -> np.ndarray:
        return np.linspace(0.0, LENGTH, self.n)  # inextensible links of equal length

    def speed(self) -> float:
        """Largest linear speed of a body's frame origin (the cable's vertices)."""
        self.mj.mj_forward(self.m, self.d)
        res, vmax = np.zeros(6), 0.0
        for b in range(1, self.n):
            self.mj.mj_objectVelocity(self.m, self.d, self.mj.mjtObj.mjOBJ_BODY, b, res, 0)
            vmax = max(vmax, float(np.linalg.norm(res[3:])))
        return vmax

    def finite(self) -> bool:
        # A diverged MuJoCo state is reset to the initial one, warnings and time included: a
        # clock behind ours is the sign.
        bad = self.d.warning[self.mj.mjtWarning.mjWARN_BADQACC].number
        in_time = abs(self.d.time - self.t) < 0.5 * self.h
        return bool(bad == 0 and in_time and np.all(np.isfinite(self.d.qpos)))


class Elastica(Catenary):
    def __init__(self, n: int, ea: float, h: float):
        import elastica as el

        super().__init__(n, ea, h)

        class Sim(el.BaseSystemCollection, el.Constraints, el.Forcing, el.Damping):
            pass

        class PinnedEnds(el.ConstraintBase):
            """Node 0 at the origin, node n−1 at (ramp_x(t), 0, 0)."""

            def constrain_values(self, system, time):
                system.position_collection[:, 0] = 0.0
                system.position_collection[:, -1] = (ramp_x(float(time)), 0.0, 0.0)

            def constrain_rates(self, system, time):
                system.velocity_collection[:, 0] = 0.0
                a = float(time) / RAMP
                v = -(1.0 - SPAN) * (6 * a - 6 * a * a) / RAMP if a < 1.0 else 0.0
                system.velocity_collection[:, -1] = (v, 0.0, 0.0)

        area = np.pi * RADIUS**2
        rod = el.CosseratRod.straight_rod(
            n - 1,
            np.zeros(3),
            np.array([1.0, 0.0, 0.0]),
            np.array([0.0, 0.0, 1.0]),
            LENGTH,
            RADIUS,
            MASS / (LENGTH * area),
            youngs_modulus=ea / area,
            shear_modulus=ea / area / 3.0,
        )
        rod.bend_matrix[0, 0, :] = EI
        rod.bend_matrix[1, 1, :] = EI
        rod.bend_matrix[2, 2, :] = EI / 1.3
        self.sim = Sim()
        self.sim.append(rod)
        self.sim.constrain(rod).using(PinnedEnds)
        self.sim.add_forcing_to(rod).using(el.GravityForces, acc_gravity=np.array([0, 0, -G]))
        self.sim.dampen(rod).using(
            el.AnalyticalLinearDamper, uniform_damping_constant=GAMMA, time_step=h
        )
        self.sim.finalize()
        self.rod = rod
        self.stepper = el.PositionVerlet()
        self.s = rod.position_collection[0].copy()
        self.time = np.float64(0.0)

    def advance(self, k: int) -> None:
        # The ramp is in the constraint (a function of time): no per-step target to set.
        step, sim, h = self.stepper.step, self.sim, np.float64(self.h)
        with np.errstate(all="ignore"):
            for _ in range(k):
                self.time = step(sim, self.time, h)
        self.t += k * self.h

    def points(self) -> np.ndarray:
        return self.rod.position_collection.T

    def lagrangian(self) -> np.ndarray:
        return self.s

    def speed(self) -> float:
        return float(np.abs(self.rod.velocity_collection).max())

    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.rod.position_collection)))


# ------------------------------------------------------------------------------ measurement --


def bisect(make, hi: float = 1 / 60, floor: float = 1e-8, halvings: int = 6) -> tuple[float, str]:
    """Largest stable step: from ``hi`` down by factors of 4 until a stable step is found (the
    cheap probes first), then ``bench/run.py``'s geometric bisection (6 halvings) between that
    step and the unstable one above it (resolution 4^(1/64), 2 %). ``make(h)`` builds a fresh
    problem. Returns (h, label)."""
    if make(hi).stable():
        return hi, f"≥ {fmt_h(hi)}"
    lo = hi / 4
    while not make(lo).stable():
        hi, lo = lo, lo / 4
        if lo < floor:
            return lo, f"< {fmt_h(floor)}"
    for _ in range(halvings):
        mid = (lo * hi) ** 0.5
        lo, hi = (mid, hi) if make(mid).stable() else (lo, mid)
    return lo, fmt_h(lo)


def fmt_h(h: float) -> str:
    if abs(h - 1 / 60) < 1e-12:
        return "1/60 s"
    return f"{h * 1e6:.2f} µs" if h < 1e-4 else f"{h * 1e3:.3g} ms"


def fmt_t(t: float) -> str:
    return f"{t * 1e6:,.1f}" if t < 1e-1 else f"{t * 1e6:,.0f}"


@dataclasses.dataclass
class Row:
    engine: str
    n: int
    ea: float
    h: float
    h_label: str
    per_step: float
    cpu: float
    err: float | None
    settle: str
    sim: object = dataclasses.field(default=None, repr=False)

    @property
    def cost(self) -> float:
        """Wall seconds per simulated second."""
        return self.per_step / self.h

    @property
    def cpu_cost(self) -> float:
        """CPU seconds per simulated second."""
        return self.cpu / self.h


def measure(
    engine: str,
    cls,
    n: int,
    ea: float,
    h: float,
    h_label: str,
    args,
    accuracy: bool,
    backoff: bool = False,
    **kw,
) -> Row:
    """Accuracy (settled shape against Irvine) and cost at step h. With ``backoff`` (a bisected
    step), a settle run that fails ``ok()`` (the short stability window missed a later
    divergence) is repeated at h/√2, up to 6 times, and the label says so."""
    tries = 7 if backoff else 1
    for attempt in range(tries):
        sim = cls(n, ea, h, **kw)
        err, settle = None, "skipped (--quick)"
        if not accuracy:
            sim.advance(int(round(RAMP / h)))
            break
        t, move = sim.settle(args.settle_max)
        if sim.ok():
            err = sim.error()
            settle = f"{t:.1f} s (last 0.5 s: {move * 1e6:.1f} µm)"
            break
        settle = "diverged"
        if attempt + 1 < tries:
            h /= 2**0.5
            h_label = f"{fmt_h(h)} (bisected {h_label} failed the settle run)"
    if not sim.ok():
        return Row(engine, n, ea, h, h_label, float("nan"), float("nan"), None, settle)
    # Steps to time: about `budget` wall seconds per repeat at most, at least 20 steps.
    probe, _ = sim.time_per_step(max(5, min(200, int(2e-3 / h))), 1)
    steps = int(min(max(20, args.budget / probe), 2000))
    wall, cpu = sim.time_per_step(steps, args.repeats)
    row = Row(engine, n, ea, h, h_label, wall, cpu, err, settle)
    row.sim = sim
    return row


def catenary_rows(args) -> list[Row]:
    rows = []
    mujoco_runs: dict[int, Row] = {}
    sizes = [41] if args.quick else [41, 161]
    eas = [1e4] if args.quick else [1e4, 100.0]
    for ea in eas:
        for n in sizes:
            for h in (1e-3, 1 / 60):
                rows.append(
                    measure("slidespline implicit", SlideSpline, n, ea, h, fmt_h(h), args, True)
                )
                print(f"  done: {row_line(rows[-1])}", flush=True)
            peers = [
                ("slidespline explicit", lambda n, ea, h: SlideSpline(n, ea, h, "explicit")),
                ("MuJoCo 3.x cable", MuJoCo),
                ("PyElastica", Elastica),
            ]
            for name, cls in peers:
                module = {"MuJoCo 3.x cable": "mujoco", "PyElastica": "elastica"}.get(name)
                if module is not None and importlib.util.find_spec(module) is None:
                    print(f"  skipped: {name} ({module} not installed: pip install -e '.[bench]')")
                    continue
                if name == "MuJoCo 3.x cable" and n in mujoco_runs:
                    # The cable is inextensible: EA does not enter, the simulation is the same
                    # (deterministic); only the reference changes.
                    first = mujoco_runs[n]
                    err = None if first.err is None else first.sim.error(ea)
                    rows.append(dataclasses.replace(first, ea=ea, err=err))
                    print(f"  reused: {name} n={n} (EA does not enter) for EA={ea:g}")
                    continue
                h, label = bisect(lambda h, cls=cls, n=n, ea=ea: cls(n, ea, h))
                accuracy = not args.quick or name != "PyElastica"
                rows.append(measure(name, cls, n, ea, h, label, args, accuracy, backoff=True))
                if name == "MuJoCo 3.x cable":
                    mujoco_runs[n] = rows[-1]
                print(f"  done: {row_line(rows[-1])}", flush=True)
    return rows


def ring_rows(args) -> list[tuple[str, float, str, float, float | None, float | None]]:
    """The 161-point ring: (label, h, h label, s per step, ring error, sag error, KE)."""
    ell, sag_ref = force_balance(1e4)
    out = []
    h_exp = bench_run.largest_stable_step("explicit", 1e-6, 1e-4)
    for label, integrator, h, hl in [
        ("slidespline explicit", "explicit", h_exp, fmt_h(h_exp) + " (bisected)"),
        ("slidespline implicit", "implicit", 1e-3, "1 ms"),
        ("slidespline implicit", "implicit", 1 / 60, "1/60 s"),
    ]:
        world = bench_run.ring_world(integrator, h)
        steps = max(20, min(500, int(args.budget / 5e-5)))
        t, cpu = ring_time(world, steps, args.repeats)
        rest = (None, None, None)
        if integrator == "implicit" or not args.quick:
            rest = ring_rest_error(integrator, h, ell, sag_ref, args.ring_settle)
        out.append((label, h, hl, t, cpu, *rest))
        print(f"  done: ring {out[-1]}", flush=True)
    return out


def ring_time(world: ss.World, steps: int, repeats: int) -> tuple[float, float]:
    """``bench/run.py: time_steps`` (warm-up, snapshot, median of repeats from the snapshot),
    returning the median wall and CPU seconds per step."""
    world.step(min(steps, 50))
    snap = world.snapshot()
    wall, cpu = [], []
    for _ in range(repeats):
        world.restore(snap)
        t0, c0 = time.perf_counter(), time.process_time()
        world.step(steps)
        wall.append((time.perf_counter() - t0) / steps)
        cpu.append((time.process_time() - c0) / steps)
    return statistics.median(wall), statistics.median(cpu)


def ring_rest_error(integrator: str, h: float, ell: float, sag_ref: float, settle: float):
    """(ring error, sag error) in m and the kinetic energy (J) after `settle` simulated seconds
    of ring_world."""
    world = bench_run.ring_world(integrator, h)
    c = world.curves[0]
    grid = np.linspace(0.0, 1.0, 4001)
    rest_x = c.evaluate(grid)[:, 0].copy()  # straight rest: material coordinate of a parameter
    ring = next(k for k in world.constraints if isinstance(k, ss.SlidingPoint))
    world.step(max(1, int(round(settle / h))))
    ke = float(world.energies()["kinetic"])
    ring_s = float(np.interp(ring.s, grid, rest_x))
    p = c.evaluate(grid)
    mask = (p[:, 0] <= 0.5) & (np.arange(len(grid)) < np.argmax(p[:, 0]))
    sag = float(-p[mask, 2].min())
    return ring_s - ell, sag - sag_ref, ke


def machine_line() -> str:
    try:
        up = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        up = "uptime unavailable"
    return f"{bench_run.machine()}; `uptime`: {up}"


def versions() -> str:
    out = [f"slidespline {getattr(ss, '__version__', '?')}"]
    for mod in ("mujoco", "elastica", "numba"):
        try:
            m = __import__(mod)
            v = getattr(m, "__version__", None)
            if v is None:
                from importlib.metadata import version

                v = version("pyelastica" if mod == "elastica" else mod)
            out.append(f"{mod} {v}")
        except ImportError:
            out.append(f"{mod} missing")
    return ", ".join(out)


def row_line(r: Row) -> str:
    err = "—" if r.err is None else f"{r.err * 1e3:.3f}"
    return (
        f"| catenary | {r.engine} | {r.n} | {r.ea:g} | {r.h_label} | {fmt_t(r.per_step)} "
        f"| {fmt_t(r.cpu)} | {r.cost:.4g} | {r.cpu_cost:.4g} | {err} | {r.settle} |"
    )


def print_tables(rows: list[Row], ring, args) -> None:
    print(
        "\n| problem | engine | n | EA (N) | step | µs per step (wall) | µs per step (CPU) "
        "| wall s per sim s | CPU s per sim s | error (mm) | settled after |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(row_line(r))

    print(
        "\n| problem | engine | step | µs per step (wall) | µs per step (CPU) "
        "| wall s per sim s | CPU s per sim s | ring error (mm) "
        f"| sag error (mm) | KE after {args.ring_settle:g} s (J) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, h, hl, t, cpu, re, se, ke in ring:
        res = "—" if re is None else f"{re * 1e3:+.2f}"
        ses = "—" if se is None else f"{se * 1e3:+.2f}"
        kes = "— (--quick)" if ke is None else f"{ke:.1e}"
        print(
            f"| ring, 161 points, EA = 10⁴ N | {label} | {hl} | {fmt_t(t)} | {fmt_t(cpu)} "
            f"| {t / h:.4g} | {cpu / h:.4g} | {res} | {ses} | {kes} |"
        )
    for name in RING_PEERS:
        print(
            f"| ring, 161 points, EA = 10⁴ N | {name} | not expressible (below) "
            "| — | — | — | — | — | — | — |"
        )
    print()
    for name, why in RING_PEERS.items():
        print(f"* {name}: {why}")

    print("\n**Targets** (measured in this run):\n")
    cost_exp, cpu_exp = ring[0][3] / ring[0][1], ring[0][4] / ring[0][1]
    cost_imp, cpu_imp = ring[1][3] / ring[1][1], ring[1][4] / ring[1][1]
    verdict = "met" if cost_imp * 50 <= cost_exp else "missed"
    print(
        f"* 161-point ring, implicit at 1 ms vs explicit at its largest stable step, per "
        f"simulated second: 1/{cost_exp / cost_imp:.1f} wall (1/{cpu_exp / cpu_imp:.1f} CPU) "
        f"(target ≤ 1/50): **{verdict}**."
    )
    for ea in sorted({r.ea for r in rows}, reverse=True):
        for n in sorted({r.n for r in rows}):
            case = [r for r in rows if r.n == n and r.ea == ea]
            peers = [r for r in case if not r.engine.startswith("slidespline") and r.err]
            ours = [r for r in case if r.engine.startswith("slidespline") and r.err is not None]
            if not peers or not ours:
                print(f"* catenary n = {n}, EA = {ea:g} N: no peer with a measured error.")
                continue
            fastest = min(peers, key=lambda r: r.cost)
            good = [r for r in ours if r.err <= fastest.err]
            if not good:
                best = min(ours, key=lambda r: (r.err, r.cost))
                print(
                    f"* catenary n = {n}, EA = {ea:g} N: no slidespline setting at or below the "
                    f"fastest peer's error ({fastest.engine} at {fastest.h_label}, "
                    f"{fastest.cost:.4g} wall s per sim s, {fastest.err * 1e3:.3f} mm); the most "
                    f"accurate, {best.engine.split()[1]} at {best.h_label} ({best.cost:.4g}, "
                    f"{best.err * 1e3:.3f} mm, {(best.err - fastest.err) * 1e6:+.1f} µm), is "
                    f"{fastest.cost / best.cost:.1f}× faster wall "
                    f"({fastest.cpu_cost / best.cpu_cost:.1f}× CPU): target **not met as stated**."
                )
                continue
            best = min(good, key=lambda r: r.cost)
            ratio = fastest.cost / best.cost
            cpu_ratio = fastest.cpu_cost / best.cpu_cost
            verdict = "met" if ratio >= 10 else "missed"
            print(
                f"* catenary n = {n}, EA = {ea:g} N: fastest peer {fastest.engine} at "
                f"{fastest.h_label} ({fastest.cost:.4g} wall s per sim s, "
                f"{fastest.err * 1e3:.3f} mm); slidespline {best.engine.split()[1]} at "
                f"{best.h_label} ({best.cost:.4g}, {best.err * 1e3:.3f} mm): **{ratio:.1f}×** wall "
                f"({cpu_ratio:.1f}× CPU) (target ≥ 10×): **{verdict}**."
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="41 points and EA = 10⁴ N only for "
        "the catenary, no PyElastica rest shape, fewer repeats (≤ 2 min)",
    )
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument(
        "--settle-max",
        type=float,
        default=None,
        help="simulated seconds after the ramp, at most (default 6; --quick 3)",
    )
    args = ap.parse_args()
    args.repeats = args.repeats or (3 if args.quick else 5)
    args.settle_max = args.settle_max or (3.0 if args.quick else 6.0)
    args.budget = 0.05 if args.quick else 0.2  # wall seconds per timed chunk, at most
    args.ring_settle = 10.0
    t0 = time.perf_counter()
    log = "MUJOCO_LOG.TXT"  # MuJoCo writes its warnings (a diverging probe) to the cwd
    had_log = os.path.exists(log)
    print(f"Command: `python bench/peers.py{' --quick' if args.quick else ''}`")
    print(f"Machine at start: {machine_line()}")
    print(f"Versions: {versions()}\n")
    print("Running (progress lines are not part of the table):", flush=True)
    ring = ring_rows(args)
    rows = catenary_rows(args)
    print_tables(rows, ring, args)
    print(f"\nMachine at end: {machine_line()}; total {time.perf_counter() - t0:.0f} s wall.")
    if not had_log and os.path.exists(log):
        os.remove(log)


if __name__ == "__main__":
    main()
