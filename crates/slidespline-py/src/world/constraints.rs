//! Constraints and probes of a world: one engine call each (see [`crate::constraints`]).

use super::World;
use crate::constraints::{self as cons, on_exit, side, ProbeEdit};
use crate::convert::{body, cid, cid_out, parse, pid, pid_out, py_err};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::{Axes, ConstraintSpec as S};

/// One free parameter's stick/slip state: `(stuck, dir, normal, tangential, broke)`.
type SlideRow = (bool, f64, f64, f64, bool);

#[pymethods]
impl World {
    // ---- constraints ----

    fn add_fixed_point(&mut self, body: usize, s: f64, target: Option<[f64; 3]>, axes: &str) -> PyResult<usize> {
        let axes: Axes = parse(axes)?;
        cons::add(&mut self.inner, S::FixedPoint { body: crate::convert::body(body), s, target, axes })
    }
    fn add_fixed_control_point(
        &mut self,
        body: usize,
        index: usize,
        target: Option<[f64; 3]>,
        axes: &str,
    ) -> PyResult<usize> {
        let axes: Axes = parse(axes)?;
        cons::add(&mut self.inner, S::FixedControlPoint { body: crate::convert::body(body), index, target, axes })
    }
    fn add_sliding_point(
        &mut self,
        body: usize,
        s: Option<f64>,
        target: Option<[f64; 3]>,
        on_exit: &str,
    ) -> PyResult<usize> {
        let on_exit = self::on_exit(on_exit)?;
        cons::add(&mut self.inner, S::SlidingPoint { body: crate::convert::body(body), s, target, on_exit })
    }
    fn add_running_knot(&mut self, body: usize, s: f64, anchor: f64, on_exit: &str) -> PyResult<usize> {
        let on_exit = self::on_exit(on_exit)?;
        cons::add(&mut self.inner, S::RunningKnot { body: crate::convert::body(body), s, anchor, on_exit })
    }
    fn add_double_sliding(&mut self, body: usize, s1: f64, s2: f64, on_exit: &str) -> PyResult<usize> {
        let on_exit = self::on_exit(on_exit)?;
        cons::add(&mut self.inner, S::DoubleSliding { body: crate::convert::body(body), s1, s2, on_exit })
    }
    fn add_tangent_sliding(&mut self, of: usize, tangent: Option<[f64; 3]>, direction_only: bool) -> PyResult<usize> {
        cons::add(&mut self.inner, S::TangentSliding { of: cid(of), tangent, direction_only })
    }
    fn add_curvature_sliding(&mut self, of: usize, curvature: Option<[f64; 3]>) -> PyResult<usize> {
        cons::add(&mut self.inner, S::CurvatureSliding { of: cid(of), curvature })
    }
    fn add_surface_fixed_point(
        &mut self,
        body: usize,
        uv: [f64; 2],
        target: Option<[f64; 3]>,
        axes: &str,
    ) -> PyResult<usize> {
        let axes: Axes = parse(axes)?;
        cons::add(&mut self.inner, S::SurfaceFixedPoint { body: crate::convert::body(body), uv, target, axes })
    }
    fn add_surface_sliding_point(
        &mut self,
        body: usize,
        uv: Option<[f64; 2]>,
        target: Option<[f64; 3]>,
        on_exit: &str,
    ) -> PyResult<usize> {
        let on_exit = self::on_exit(on_exit)?;
        cons::add(&mut self.inner, S::SurfaceSlidingPoint { body: crate::convert::body(body), uv, target, on_exit })
    }
    #[allow(clippy::too_many_arguments)]
    fn add_link(
        &mut self,
        a: usize,
        at_a: [f64; 2],
        slide_a: bool,
        b: usize,
        at_b: [f64; 2],
        slide_b: bool,
        on_exit: &str,
    ) -> PyResult<usize> {
        let on_exit = self::on_exit(on_exit)?;
        cons::add(&mut self.inner, S::Link { a: side(a, at_a, slide_a), b: side(b, at_b, slide_b), on_exit })
    }
    fn add_tangent_along_normal(&mut self, of: usize, surface: usize, uv: [f64; 2]) -> PyResult<usize> {
        cons::add(&mut self.inner, S::TangentAlongNormal { of: cid(of), surface: body(surface), uv })
    }
    fn remove_constraint(&mut self, id: usize) -> PyResult<()> {
        self.inner.remove_constraint(cid(id)).map_err(py_err)
    }
    fn set_active(&mut self, id: usize, active: bool) -> PyResult<()> {
        self.inner.set_active(cid(id), active).map_err(py_err)
    }
    fn set_kink(&mut self, id: usize, on: bool) -> PyResult<()> {
        self.inner.set_kink(cid(id), on).map_err(py_err)
    }
    /// Friction μ at a constraint's free parameters (issue 10).
    fn set_friction(&mut self, id: usize, mu: f64) -> PyResult<()> {
        self.inner.set_friction(cid(id), mu).map_err(py_err)
    }
    /// Drive a constraint's free parameters: `speed` (m/s) or `force` (N), or neither (off).
    #[pyo3(signature = (id, speed=None, force=None))]
    fn set_drive(&mut self, id: usize, speed: Option<f64>, force: Option<f64>) -> PyResult<()> {
        let drive = slidespline::constraint::slide::drive_of(speed, force).map_err(py_err)?;
        self.inner.set_drive(cid(id), drive).map_err(py_err)
    }
    fn kink(&self, id: usize) -> PyResult<bool> {
        self.inner.kink(cid(id)).map_err(py_err)
    }
    fn set_target(&mut self, id: usize, target: [f64; 3]) -> PyResult<()> {
        self.inner.set_target(cid(id), target).map_err(py_err)
    }
    fn set_free_value(&mut self, id: usize, which: usize, value: f64) -> PyResult<()> {
        self.inner.set_free_value(cid(id), which, value).map_err(py_err)
    }
    /// Value, rate and end flags of one free variable, as a saved world had them.
    #[pyo3(signature = (id, which, value, velocity, pinned=false, exited=false))]
    fn set_free_state(
        &mut self,
        id: usize,
        which: usize,
        value: f64,
        velocity: f64,
        pinned: bool,
        exited: bool,
    ) -> PyResult<()> {
        let state = slidespline::FreeState { value, velocity, pinned, exited };
        self.inner.set_free_state(cid(id), which, state).map_err(py_err)
    }
    /// The force (N) a constraint's multiplier applied in the last step, without friction and
    /// drive (part of the state: the next implicit step's geometric stiffness reads it).
    fn last_force(&self, id: usize) -> PyResult<[f64; 3]> {
        self.inner.last_force(cid(id)).map_err(py_err)
    }
    /// Set it, as a saved world had it.
    fn set_last_force(&mut self, id: usize, force: [f64; 3]) -> PyResult<()> {
        self.inner.set_last_force(cid(id), force).map_err(py_err)
    }
    /// The stick/slip state of a constraint's free parameters: `(stuck, dir, normal,
    /// tangential, broke)` per parameter (empty without friction or a drive).
    fn slide_state(&self, id: usize) -> PyResult<Vec<SlideRow>> {
        let v = self.inner.slide_state(cid(id)).map_err(py_err)?;
        Ok(v.iter().map(|s| (s.stuck, s.dir, s.normal, s.tangential, s.broke)).collect())
    }
    /// Set it, as a saved world had it.
    fn set_slide_state(&mut self, id: usize, state: Vec<SlideRow>) -> PyResult<()> {
        let vars: Vec<_> = state
            .into_iter()
            .map(|(stuck, dir, normal, tangential, broke)| slidespline::constraint::slide::VarSlide {
                stuck,
                dir,
                normal,
                tangential,
                broke,
                caught: false,
            })
            .collect();
        self.inner.set_slide_state(cid(id), &vars).map_err(py_err)
    }
    fn constraint_ids(&self) -> Vec<usize> {
        self.inner.constraint_ids().into_iter().map(cid_out).collect()
    }
    /// Everything about one constraint, as a dict.
    fn constraint_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        cons::info(py, &self.inner, id)
    }

    // ---- probes ----

    fn add_probe(&mut self, body: usize, at: [f64; 2], target: Option<[f64; 3]>, stiffness: f64) -> PyResult<usize> {
        let id = self.inner.add_probe(crate::convert::body(body), at, target, stiffness).map_err(py_err)?;
        Ok(pid_out(id))
    }
    fn remove_probe(&mut self, id: usize) -> PyResult<()> {
        self.inner.remove_probe(pid(id)).map_err(py_err)
    }
    fn probe_ids(&self) -> Vec<usize> {
        self.inner.probe_ids().into_iter().map(pid_out).collect()
    }
    fn probe_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        cons::probe_info(py, &self.inner, id)
    }
    #[pyo3(signature = (id, target=None, stiffness=None, s=None, active=None, uv=None))]
    fn set_probe(
        &mut self,
        id: usize,
        target: Option<[f64; 3]>,
        stiffness: Option<f64>,
        s: Option<f64>,
        active: Option<bool>,
        uv: Option<[f64; 2]>,
    ) -> PyResult<()> {
        cons::set_probe(&mut self.inner, id, ProbeEdit { target, stiffness, s, active, uv })
    }
}
