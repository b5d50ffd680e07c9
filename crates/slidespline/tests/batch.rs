//! Issue 12: a batch of worlds stepped on a thread pool equals the same worlds stepped one by
//! one. The members are stepped the way the binding steps them (`crates/slidespline-py/src/
//! batch.rs`: rayon's `par_iter_mut` over worlds and members on a pool); rayon is a
//! dev-dependency here only, the engine itself has no thread.

use rayon::prelude::*;
use slidespline::batch::{Event, Member, Object, Path, Script, Status};
use slidespline::{Axes, Basis, ConstraintId, ConstraintSpec, CurveParams, Integrator, OnExit, World};

/// Equal operations in equal order give equal bits: the bound, 1e-12 (m, or units of
/// the parameter), is what a batch may differ by; the measured difference is 0.
const SAME: f64 = 1e-12;

fn line(n: usize) -> Vec<[f64; 3]> {
    (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect()
}

/// A rope held at both ends with a ring (sliding point) at s = 0.4; copy `k` has its own
/// stretch stiffness so that the copies differ.
fn rope(integrator: Integrator, k: usize) -> (World, ConstraintId, ConstraintId) {
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    w.set_integrator(integrator).unwrap();
    let params = CurveParams { mass: 0.1, stretch: 1.0 + 0.25 * k as f64, bend: 0.01, damping: 2.0 };
    let c = w.add_curve(Basis::bspline(12, 3).unwrap(), line(12), params, None).unwrap();
    w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 0.0, target: None, axes: Axes::XYZ }).unwrap();
    let end = w
        .add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: Some([1.0, 0.0, 0.0]), axes: Axes::XYZ })
        .unwrap();
    let ring = w
        .add_constraint(&ConstraintSpec::SlidingPoint {
            body: c,
            s: Some(0.4),
            target: Some([0.4, 0.0, 0.0]),
            on_exit: OnExit::Release,
        })
        .unwrap();
    (w, end, ring)
}

/// The ring dragged from t = 0.05 s to 0.25 s, the far end released at t = 0.15 s.
fn script(end: ConstraintId, ring: ConstraintId) -> Script {
    let path = Path {
        object: Object::Constraint(ring),
        times: vec![0.05, 0.15, 0.25],
        points: vec![[0.4, 0.0, 0.0], [0.3, 0.05, -0.1], [0.5, 0.0, -0.2]],
    };
    let event = Event { time: 0.15, object: Object::Constraint(end), enable: false };
    Script::new(vec![event], vec![path], 0.0, vec![false]).unwrap()
}

fn state(w: &World) -> Vec<f64> {
    let mut v: Vec<f64> = w.bodies().as_slice().iter().flat_map(|b| b.q().concat()).collect();
    v.extend(w.bodies().as_slice().iter().flat_map(|b| b.qd().concat()));
    for id in w.constraint_ids() {
        v.extend(w.constraint_free_vars(id).unwrap().iter().flat_map(|f| [f.value, f.velocity]));
    }
    v.push(w.time());
    v
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn parallel(worlds: &mut [World], members: &mut [Member], threads: usize, n: usize) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        worlds.par_iter_mut().zip(members.par_iter_mut()).for_each(|(w, m)| {
            m.advance(w, n);
        })
    });
}

#[test]
fn the_engine_world_and_a_member_are_send() {
    fn send<T: Send>() {}
    send::<World>();
    send::<Member>();
}

#[test]
fn a_batch_on_two_threads_equals_the_worlds_stepped_one_by_one() {
    for integrator in [Integrator::Explicit, Integrator::Implicit] {
        let copies = 6;
        let (mut worlds, mut members): (Vec<World>, Vec<Member>) = (0..copies)
            .map(|k| {
                let (w, end, ring) = rope(integrator, k);
                let s = if k % 2 == 0 { Some(script(end, ring)) } else { None };
                (w, Member::new(s))
            })
            .unzip();
        // Twice, so that the second call starts from the state the first left.
        parallel(&mut worlds, &mut members, 2, 150);
        parallel(&mut worlds, &mut members, 2, 150);
        for k in 0..copies {
            let (mut alone, end, ring) = rope(integrator, k);
            if k % 2 == 0 {
                let mut s = script(end, ring);
                s.advance(&mut alone, 150).unwrap();
                s.advance(&mut alone, 150).unwrap();
                assert_eq!(s.fired(), &[true], "{integrator:?} copy {k}: the event fired");
                assert!(!alone.is_active(end).unwrap());
            } else {
                alone.step(300).unwrap();
            }
            assert_eq!(members[k].status, Status::Ok);
            let d = max_diff(&state(&worlds[k]), &state(&alone));
            assert!(d <= SAME, "{integrator:?} copy {k}: batch vs one by one differ by {d:e}");
            // the ring slid and the script moved it: a test that compares still worlds proves nothing
            let s_ring = alone.constraint_free_vars(ring).unwrap()[0].value;
            assert!((s_ring - 0.4).abs() > 1e-4, "{integrator:?} copy {k}: ring at s = {s_ring}");
        }
    }
}

#[test]
fn the_script_replays_its_path_by_linear_interpolation_and_fires_its_event_once() {
    // by hand: at the step starting at t the ring's target is the path at t + h, and the far
    // end is switched off before the step that starts within h/2 of 0.15 s
    let (mut a, end, ring) = rope(Integrator::Explicit, 0);
    let (mut b, _, _) = rope(Integrator::Explicit, 0);
    let mut s = script(end, ring);
    s.advance(&mut a, 300).unwrap();
    let h = 1e-3;
    let keys = [(0.05, [0.4, 0.0, 0.0]), (0.15, [0.3, 0.05, -0.1]), (0.25, [0.5, 0.0, -0.2])];
    for _ in 0..300 {
        let t = b.time();
        if (0.15 - t) <= 0.5 * h && b.is_active(end).unwrap() {
            b.set_active(end, false).unwrap();
        }
        let tn = t + h;
        if tn >= 0.05 - 1e-12 && t <= 0.25 + 1e-12 {
            let j = if tn < 0.15 { 0 } else { 1 };
            let (t0, p0) = keys[j];
            let (t1, p1) = keys[j + 1];
            let u = ((tn - t0) / (t1 - t0)).clamp(0.0, 1.0);
            let p = [0, 1, 2].map(|i| p0[i] + u * (p1[i] - p0[i]));
            b.set_target(ring, p).unwrap();
        }
        b.step(1).unwrap();
    }
    let d = max_diff(&state(&a), &state(&b));
    assert!(d <= SAME, "script vs the same steps by hand differ by {d:e}");
    assert_eq!(s.fired(), &[true]);
}

#[test]
fn a_diverging_member_is_marked_and_the_others_finish() {
    let mut worlds = Vec::new();
    let mut members = Vec::new();
    for k in 0..4 {
        let (mut w, _, _) = rope(Integrator::Explicit, k);
        if k == 2 {
            // 400x the stretch stiffness: far beyond the explicit step's limit at h = 1 ms
            w.curve_mut(slidespline::BodyId::new(0)).unwrap().set_params(400.0, 0.01, 0.0).unwrap();
        }
        worlds.push(w);
        members.push(Member::new(None));
    }
    parallel(&mut worlds, &mut members, 2, 2000);
    for (k, m) in members.iter().enumerate() {
        if k == 2 {
            assert!(matches!(m.status, Status::Diverged(_)), "copy 2: {:?}", m.status);
            assert_eq!(m.status.code(), 1);
            assert!(worlds[k].time() < 2.0, "copy 2 stopped at its divergence, t = {}", worlds[k].time());
        } else {
            assert_eq!(m.status, Status::Ok, "copy {k}");
            let (mut alone, _, _) = rope(Integrator::Explicit, k);
            alone.step(2000).unwrap();
            let d = max_diff(&state(&worlds[k]), &state(&alone));
            assert!(d <= SAME, "copy {k}: {d:e}");
        }
    }
    // a failed member is not stepped again
    let t = worlds[2].time();
    assert!(!members[2].advance(&mut worlds[2], 10));
    assert_eq!(worlds[2].time(), t);
}
