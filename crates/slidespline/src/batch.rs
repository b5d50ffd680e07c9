//! One member of a batch of worlds (issue 12): a world's scripted interaction replayed
//! between steps, and its status, so that many worlds can be stepped side by side (the
//! binding steps the members on a thread pool; nothing here is parallel, and nothing here
//! is physics).
//!
//! [`Script`] is the scene file's `[script]` (keyframed target paths, enable/disable events)
//! applied between steps exactly as `python/slidespline/scene/script.py` (`Scene.advance`)
//! applies it: the same tests in the same order, the same linear interpolation as
//! `numpy.interp`, so that a world advanced here and the same world advanced by its Scene
//! agree to round-off (`tests/test_batch.py` compares them). A step that fails (divergence,
//! non-finite state, an engine error, even a panic) marks the member ([`Status`]) and the
//! member is not stepped again; the other members of the batch are not affected.

use crate::error::{self, Error, Result};
use crate::term::{ConstraintId, ProbeId};
use crate::world::World;

/// What a script entry drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Object {
    /// A constraint: its target (path) or its active flag (event).
    Constraint(ConstraintId),
    /// A probe: its target (path) or its active flag (event).
    Probe(ProbeId),
}

/// An event of the script: at `time`, switch `object` on (`enable`) or off.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Time (s) at which the event fires.
    pub time: f64,
    /// What it switches.
    pub object: Object,
    /// `true`: enable; `false`: disable.
    pub enable: bool,
}

/// A keyframed path of the script: `object`'s target follows the piecewise-linear curve
/// through `points` at `times` (strictly increasing).
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    /// Whose target it drives.
    pub object: Object,
    /// Keyframe times (s), strictly increasing, at least one.
    pub times: Vec<f64>,
    /// Keyframe targets, one per time.
    pub points: Vec<[f64; 3]>,
}

/// A scene's script with its progress (which events have fired).
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    events: Vec<Event>,
    paths: Vec<Path>,
    /// Scene time minus the world's clock (a loaded time the engine clock could not take).
    offset: f64,
    fired: Vec<bool>,
}

/// Slack of the path time tests (s), as `Scene._apply_script` and `Scene._quiet_steps`.
const PATH_SLACK: f64 = 1e-12;
/// Slack of the quiet-step count (in steps), as `Scene._quiet_steps`.
const QUIET_SLACK: f64 = 1e-9;
/// "No script entry ahead": `Scene._quiet_steps` returns `1 << 62` then.
const FOREVER: usize = 1 << 62;

impl Script {
    /// A script; `fired[i]` says whether event `i` has already fired (as the Scene's own
    /// record has it). Checks the shapes: `fired` one per event, each path with as many
    /// points as times, at least one, times strictly increasing and finite.
    pub fn new(events: Vec<Event>, paths: Vec<Path>, offset: f64, fired: Vec<bool>) -> Result<Self> {
        error::finite("offset", offset)?;
        if fired.len() != events.len() {
            return Err(Error::arg(
                "fired",
                format!("expected {} flags (one per event), got {}", events.len(), fired.len()),
            ));
        }
        for (i, e) in events.iter().enumerate() {
            error::finite(&format!("events[{i}].time"), e.time)?;
        }
        for (i, p) in paths.iter().enumerate() {
            if p.times.is_empty() || p.times.len() != p.points.len() {
                return Err(Error::arg(
                    &format!("paths[{i}]"),
                    format!(
                        "expected as many points as times (at least one), got {} and {}",
                        p.points.len(),
                        p.times.len()
                    ),
                ));
            }
            for (k, t) in p.times.iter().enumerate() {
                error::finite(&format!("paths[{i}].times[{k}]"), *t)?;
                if k > 0 && *t <= p.times[k - 1] {
                    return Err(Error::arg(&format!("paths[{i}].times[{k}]"), "expected times in increasing order"));
                }
            }
            for (k, q) in p.points.iter().enumerate() {
                error::finite3(&format!("paths[{i}].points[{k}]"), *q)?;
            }
        }
        Ok(Script { events, paths, offset, fired })
    }

    /// Whether each event has fired.
    pub fn fired(&self) -> &[bool] {
        &self.fired
    }

    /// The scene's time: the world's clock plus the offset.
    pub fn time(&self, w: &World) -> f64 {
        w.time() + self.offset
    }

    /// Steps from `t` during which the script does nothing (`Scene._quiet_steps`): up to the
    /// next unfired event (fired at `time − h/2`) or the first keyframe of a path not yet
    /// over (driven from the step that ends at its first time).
    fn quiet_steps(&self, t: f64, h: f64) -> usize {
        let mut next = f64::INFINITY;
        for (e, fired) in self.events.iter().zip(&self.fired) {
            if !fired {
                next = next.min(e.time - 0.5 * h);
            }
        }
        for p in &self.paths {
            if t <= p.times[p.times.len() - 1] + PATH_SLACK {
                next = next.min(p.times[0] - h - PATH_SLACK);
            }
        }
        if next == f64::INFINITY {
            return FOREVER;
        }
        let k = ((next - t) / h - QUIET_SLACK).ceil();
        if k >= FOREVER as f64 {
            FOREVER
        } else if k > 0.0 {
            k as usize
        } else {
            0
        }
    }

    /// Apply what is due for the step that starts at `t` (`Scene._apply_script`): events
    /// with `time ≤ t + h/2` not yet fired, then every path whose span contains the step's
    /// end `t + h` sets its object's target to the interpolated keyframe.
    fn apply(&mut self, w: &mut World, t: f64, h: f64) -> Result<()> {
        for (e, fired) in self.events.iter().zip(self.fired.iter_mut()) {
            if !*fired && e.time <= t + 0.5 * h {
                *fired = true;
                match e.object {
                    Object::Constraint(c) => w.set_active(c, e.enable)?,
                    Object::Probe(p) => w.probe_mut(p)?.enabled = e.enable,
                }
            }
        }
        let tn = t + h;
        for p in &self.paths {
            if tn >= p.times[0] - PATH_SLACK && t <= p.times[p.times.len() - 1] + PATH_SLACK {
                let mut v = [0.0; 3];
                for (k, x) in v.iter_mut().enumerate() {
                    *x = interp(tn, &p.times, |j| p.points[j][k]);
                }
                match p.object {
                    Object::Constraint(c) => w.set_target(c, v)?,
                    Object::Probe(id) => w.probe_mut(id)?.target = error::finite3("target", v)?,
                }
            }
        }
        Ok(())
    }

    /// Advance `w` by `steps` steps with the script applied before every step that it
    /// touches (`Scene.advance(steps=...)`): runs of quiet steps go to [`World::step`] in
    /// one call, every other step is one call after [`Script::apply`].
    pub fn advance(&mut self, w: &mut World, steps: usize) -> Result<()> {
        let h = w.settings().timestep();
        let mut done = 0;
        while done < steps {
            let t = self.time(w);
            let quiet = self.quiet_steps(t, h);
            let n = if quiet >= 1 {
                (steps - done).min(quiet)
            } else {
                self.apply(w, t, h)?;
                1
            };
            w.step(n)?;
            done += n;
        }
        Ok(())
    }
}

/// `numpy.interp(x, xp, fp)` for one `x` (`fp(j)` the value at `xp[j]`), in NumPy's
/// operations and order (`numpy/_core/src/multiarray/compiled_base.c`, `arr_interp`):
/// `fp[0]` left of `xp[0]`, `fp[last]` from `xp[last]` on, `fp[j]` at a keyframe, else
/// `slope·(x − xp[j]) + fp[j]` with `slope = (fp[j+1] − fp[j]) / (xp[j+1] − xp[j])`.
pub fn interp(x: f64, xp: &[f64], fp: impl Fn(usize) -> f64) -> f64 {
    let last = xp.len() - 1;
    if x.is_nan() {
        return x;
    }
    if last == 0 {
        return fp(0);
    }
    if x < xp[0] {
        return fp(0);
    }
    if x >= xp[last] {
        return fp(last);
    }
    // xp[j] <= x < xp[j + 1]
    let j = xp.partition_point(|&v| v <= x) - 1;
    if xp[j] == x {
        return fp(j);
    }
    let slope = (fp(j + 1) - fp(j)) / (xp[j + 1] - xp[j]);
    let y = slope * (x - xp[j]) + fp(j);
    if y.is_nan() {
        let y2 = slope * (x - xp[j + 1]) + fp(j + 1);
        if y2.is_nan() && fp(j) == fp(j + 1) {
            return fp(j);
        }
        return y2;
    }
    y
}

/// How a member of a batch stands.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Every step so far succeeded.
    Ok,
    /// A step diverged or produced a non-finite state ([`Error::Diverged`],
    /// [`Error::NonFinite`]); the world was rolled back by [`World::step`]. The message is
    /// the engine's.
    Diverged(String),
    /// Any other error (e.g. a script entry the world refused), or a panic inside the step.
    Failed(String),
}

impl Status {
    /// 0 ok, 1 diverged, 2 failed (the codes the binding exposes).
    pub fn code(&self) -> u8 {
        match self {
            Status::Ok => 0,
            Status::Diverged(_) => 1,
            Status::Failed(_) => 2,
        }
    }
    /// The error message, if any.
    pub fn message(&self) -> Option<&str> {
        match self {
            Status::Ok => None,
            Status::Diverged(m) | Status::Failed(m) => Some(m),
        }
    }
}

/// The batch's record of one world: its script (if it came from a scene) and status.
#[derive(Clone, Debug, PartialEq)]
pub struct Member {
    /// The scene's script, or `None` for a bare world.
    pub script: Option<Script>,
    /// Where it stands.
    pub status: Status,
}

impl Member {
    /// A member that has not failed yet.
    pub fn new(script: Option<Script>) -> Self {
        Member { script, status: Status::Ok }
    }

    /// The scene time of `w` (its clock plus the script's offset).
    pub fn time(&self, w: &World) -> f64 {
        self.script.as_ref().map_or(w.time(), |s| s.time(w))
    }

    /// Advance `w` by `steps` (with the script, if any) unless the member has failed; a
    /// failure (an error or a panic) is recorded in [`Member::status`], never propagated.
    /// Returns whether the member is still ok.
    pub fn advance(&mut self, w: &mut World, steps: usize) -> bool {
        if self.status != Status::Ok {
            return false;
        }
        let script = &mut self.script;
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match script {
            Some(s) => s.advance(w, steps),
            None => w.step(steps),
        }));
        self.status = match run {
            Ok(Ok(())) => Status::Ok,
            Ok(Err(e @ (Error::Diverged(_) | Error::NonFinite(_)))) => Status::Diverged(e.to_string()),
            Ok(Err(e)) => Status::Failed(e.to_string()),
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "(no message)".to_string());
                Status::Failed(format!("the engine panicked while stepping: {what}"))
            }
        };
        self.status == Status::Ok
    }
}

#[cfg(test)]
mod tests {
    use super::interp;

    #[test]
    fn interp_follows_numpy_at_the_ends_keyframes_and_between() {
        let xp = [0.0, 1.0, 3.0];
        let fp = [2.0, 4.0, -2.0];
        let f = |x| interp(x, &xp, |j| fp[j]);
        assert_eq!(f(-1.0), 2.0);
        assert_eq!(f(0.0), 2.0);
        assert_eq!(f(0.5), 3.0);
        assert_eq!(f(1.0), 4.0);
        assert_eq!(f(2.0), 1.0);
        assert_eq!(f(3.0), -2.0);
        assert_eq!(f(7.0), -2.0);
        assert_eq!(interp(5.0, &[1.0], |_| 9.0), 9.0);
    }
}
