//! The world's settings and clock: one getter/setter per engine setting.

use super::World;
use crate::convert::{cid_out, emit_warnings, parse, py_err};
use pyo3::prelude::*;

#[pymethods]
impl World {
    // ---- settings ----

    #[getter]
    fn timestep(&self) -> f64 {
        self.inner.settings().timestep()
    }
    #[setter]
    fn set_timestep(&mut self, h: f64) -> PyResult<()> {
        self.inner.set_timestep(h).map_err(py_err)?;
        emit_warnings(&mut self.inner)
    }
    /// Whether a time step beyond the bodies' stability limit gives a warning at set time.
    #[getter]
    fn timestep_check(&self) -> bool {
        self.inner.timestep_check()
    }
    #[setter]
    fn set_timestep_check(&mut self, on: bool) {
        self.inner.set_timestep_check(on)
    }
    /// Whether the divergence guard's energy check runs (issue 9 §2).
    #[getter]
    fn divergence_check(&self) -> bool {
        self.inner.divergence_check()
    }
    #[setter]
    fn set_divergence_check(&mut self, on: bool) {
        self.inner.set_divergence_check(on)
    }
    /// The largest stable step of `integrator` (default: the world's) for the bodies now.
    #[pyo3(signature = (integrator=None))]
    fn stable_timestep(&mut self, integrator: Option<&str>) -> PyResult<f64> {
        let i = match integrator {
            Some(s) => parse(s)?,
            None => self.inner.settings().integrator,
        };
        Ok(self.inner.stable_timestep(i))
    }
    #[getter]
    fn gravity(&self) -> [f64; 3] {
        self.inner.settings().gravity()
    }
    #[setter]
    fn set_gravity(&mut self, g: [f64; 3]) -> PyResult<()> {
        self.inner.settings_mut().set_gravity(g).map_err(py_err)
    }
    #[getter]
    fn solver(&self) -> &'static str {
        self.inner.settings().solver.name()
    }
    #[setter]
    fn set_solver(&mut self, s: &str) -> PyResult<()> {
        self.inner.settings_mut().solver = parse(s)?;
        Ok(())
    }
    #[getter]
    fn linear_solver(&self) -> &'static str {
        self.inner.settings().linear.name()
    }
    #[setter]
    fn set_linear_solver(&mut self, s: &str) -> PyResult<()> {
        self.inner.set_linear_solver(parse(s)?).map_err(py_err)
    }
    #[getter]
    fn integrator(&self) -> &'static str {
        self.inner.settings().integrator.name()
    }
    #[setter]
    fn set_integrator(&mut self, s: &str) -> PyResult<()> {
        self.inner.set_integrator(parse(s)?).map_err(py_err)?;
        emit_warnings(&mut self.inner)
    }
    #[getter]
    fn drift(&self) -> f64 {
        self.inner.settings().drift()
    }
    #[setter]
    fn set_drift(&mut self, beta: f64) -> PyResult<()> {
        self.inner.settings_mut().set_drift(beta).map_err(py_err)
    }
    #[getter]
    fn newton_iterations(&self) -> usize {
        self.inner.settings().newton_iterations()
    }
    #[setter]
    fn set_newton_iterations(&mut self, k: usize) -> PyResult<()> {
        self.inner.settings_mut().set_newton_iterations(k).map_err(py_err)
    }
    #[getter]
    fn newton_tolerance(&self) -> f64 {
        self.inner.settings().newton_tolerance()
    }
    #[setter]
    fn set_newton_tolerance(&mut self, tol: f64) -> PyResult<()> {
        self.inner.settings_mut().set_newton_tolerance(tol).map_err(py_err)
    }
    /// The Newton step norms (m) of the last implicit step, one per iteration.
    #[getter]
    fn newton_history(&self) -> Vec<f64> {
        self.inner.newton_history().to_vec()
    }
    #[getter]
    fn epsilon(&self) -> f64 {
        self.inner.settings().epsilon()
    }
    #[setter]
    fn set_epsilon(&mut self, e: f64) -> PyResult<()> {
        self.inner.settings_mut().set_epsilon(e).map_err(py_err)
    }
    #[getter]
    fn tau(&self) -> f64 {
        self.inner.settings().tau()
    }
    fn set_tau(&mut self, tau: Option<f64>) -> PyResult<()> {
        self.inner.settings_mut().set_tau(tau).map_err(py_err)
    }
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    #[setter]
    fn set_time(&mut self, t: f64) -> PyResult<()> {
        self.inner.set_time(t).map_err(py_err)
    }
    #[getter]
    fn conflicts(&self) -> Vec<usize> {
        self.inner.conflicts().iter().copied().map(cid_out).collect()
    }
    #[getter]
    fn max_residual(&self) -> f64 {
        self.inner.max_residual()
    }
    #[getter]
    fn kkt_analyses(&self) -> usize {
        self.inner.kkt_analyses()
    }
}
