//! Issue 9 §3: removed constraints and probes used to stay as dead slots that every step
//! walked (after 30 000 add/remove cycles `step(100)` on the shoelace went 1.3 ms → 107 ms).
//! The stores are generational arenas now: a removed slot is reused. The counts are
//! asserted here; the time is measured by `bench/run.py` (soak section).

use slidespline::{Axes, Basis, BodyId, ConstraintSpec, CurveParams, OnExit, SpringParams, World};

/// Add/remove cycles of the regression test (issue 9 §3 asks for 10⁵).
const CYCLES: usize = 100_000;

/// The shoelace-like scene of `examples/bench_step.rs`: 40 points, 6 rings, one fixed end.
fn shoelace() -> (World, BodyId) {
    let n = 40;
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).expect("valid world");
    let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
    let springs = Some(SpringParams { stretch: 200.0, bend: 2.0, samples: 2 });
    let params = CurveParams { mass: 0.05, stretch: 0.0, bend: 1e-6, damping: 2.0 };
    let c = w.add_curve(Basis::bspline(n, 3).expect("basis"), q, params, springs).expect("curve");
    for k in 0..6 {
        let s = Some(0.2 + 0.6 * k as f64 / 5.0);
        w.add_constraint(&ConstraintSpec::SlidingPoint { body: c, s, target: None, on_exit: OnExit::Release })
            .expect("ring");
    }
    w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: None, axes: Axes::XYZ }).expect("end");
    (w, c)
}

#[test]
fn removed_constraints_are_freed() {
    let (mut w, c) = shoelace();
    let live = w.constraints().len();
    let (slots0, free_slots0) = w.constraints().slot_counts();
    let free0 = w.constraints().free_count();
    w.step(10).expect("steps");
    for k in 0..CYCLES {
        // A sliding point (it owns a free variable) and a tangent sharing it, removed in order.
        let spec = ConstraintSpec::SlidingPoint { body: c, s: Some(0.5), target: None, on_exit: OnExit::Release };
        let ring = w.add_constraint(&spec).expect("ring");
        let tangent = w
            .add_constraint(&ConstraintSpec::TangentSliding { of: ring, tangent: None, direction_only: true })
            .expect("tangent");
        if k % 10_000 == 0 {
            w.step(1).expect("a step with the extra rows");
        }
        w.remove_constraint(tangent).expect("remove tangent");
        w.remove_constraint(ring).expect("remove ring");
        assert!(w.constraint(ring).is_err(), "a removed id stays stale");
    }
    assert_eq!(w.constraints().len(), live, "live constraints");
    assert_eq!(w.constraints().free_count(), free0, "live free variables");
    let (slots, free_slots) = w.constraints().slot_counts();
    assert_eq!(slots, slots0 + 2, "constraint slots: the two of one cycle, reused");
    assert_eq!(free_slots, free_slots0 + 1, "free-variable slots: the one of one cycle, reused");
    w.step(10).expect("steps after the soak");
}

#[test]
fn removed_probes_are_freed() {
    let (mut w, c) = shoelace();
    for _ in 0..CYCLES {
        let p = w.add_probe(c, [0.5, 0.0], None, 10.0).expect("probe");
        w.remove_probe(p).expect("remove");
        assert!(w.probe(p).is_err(), "a removed id stays stale");
    }
    assert_eq!(w.probe_counts(), (0, 1), "no live probe, one slot reused by every cycle");
}

#[test]
fn a_stale_constraint_id_gives_the_unknown_handle_error() {
    let (mut w, c) = shoelace();
    let spec = ConstraintSpec::SlidingPoint { body: c, s: Some(0.5), target: None, on_exit: OnExit::Release };
    let old = w.add_constraint(&spec).expect("ring");
    w.remove_constraint(old).expect("remove");
    let new = w.add_constraint(&spec).expect("ring in the same slot");
    assert_eq!(new.slot(), old.slot());
    assert_ne!(new, old);
    let e = w.set_target(old, [0.0; 3]).unwrap_err();
    assert_eq!(
        e,
        slidespline::Error::UnknownHandle(format!(
            "no constraint #{} in this world (removed, or of another world)",
            old.to_raw()
        ))
    );
    assert!(w.set_target(new, [0.5, 0.0, 0.0]).is_ok());
}
