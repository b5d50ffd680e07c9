//! The `World` class: one thin method per engine call, split by concern (one `#[pymethods]`
//! block per file, PyO3's `multiple-pymethods`): the class, its constructor, stepping and
//! snapshots here; [`settings`] (settings and clock), [`bodies`] (curves and surfaces),
//! [`constraints`] (constraints and probes), [`contact`] (obstacles). What the methods do is
//! in [`crate::bodies`], [`crate::constraints`], [`crate::obstacles`]; conversions in
//! [`crate::convert`].

mod bodies;
mod constraints;
mod contact;
mod settings;

use crate::convert::{parse, py_err};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::world::State;
use std::sync::{Arc, Weak};

/// A saved world state (opaque; pass it back to `World.restore`).
#[pyclass(module = "slidespline._core", frozen)]
pub struct Snapshot {
    state: State,
}

#[pymethods]
impl Snapshot {
    /// Simulated time of the snapshot.
    #[getter]
    fn time(&self) -> f64 {
        self.state.time
    }
    fn __eq__(&self, other: &Snapshot) -> bool {
        self.state == other.state
    }
}

/// The engine's world. Use `slidespline.World`, which wraps this with handles.
#[pyclass(module = "slidespline._core")]
pub struct World {
    pub(crate) inner: slidespline::World,
    /// The batch this world belongs to (alive while that `Batch` is; `crate::batch`).
    batch: Weak<()>,
}

impl World {
    /// Whether a live batch holds this world.
    pub(crate) fn in_batch(&self) -> bool {
        self.batch.strong_count() > 0
    }
    /// Mark the world as held by the batch whose token is `token`.
    pub(crate) fn join_batch(&mut self, token: &Arc<()>) {
        self.batch = Arc::downgrade(token);
    }
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (timestep, gravity, solver, epsilon, tau, integrator="explicit", newton_iterations=1, newton_tolerance=slidespline::settings::DEFAULT_NEWTON_TOLERANCE))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        timestep: f64,
        gravity: [f64; 3],
        solver: &str,
        epsilon: f64,
        tau: Option<f64>,
        integrator: &str,
        newton_iterations: usize,
        newton_tolerance: f64,
    ) -> PyResult<Self> {
        let solver = parse(solver)?;
        let integrator = parse(integrator)?;
        let mut inner = slidespline::World::new(timestep, gravity).map_err(py_err)?;
        let s = inner.settings_mut();
        s.set_epsilon(epsilon).map_err(py_err)?;
        s.set_tau(tau).map_err(py_err)?;
        s.set_newton_iterations(newton_iterations).map_err(py_err)?;
        s.set_newton_tolerance(newton_tolerance).map_err(py_err)?;
        s.solver = solver;
        s.integrator = integrator;
        Ok(World { inner, batch: Weak::new() })
    }

    // ---- dynamics and state ----

    /// Run `n` steps with the GIL released.
    fn step(&mut self, py: Python<'_>, n: usize) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.step(n)).map_err(py_err)
    }
    fn energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in ["kinetic", "gravity", "elastic", "springs", "probe"].iter().zip(self.inner.energies()) {
            d.set_item(*k, v)?;
        }
        Ok(d)
    }
    fn energy(&self) -> f64 {
        self.inner.energy()
    }
    fn snapshot(&self) -> Snapshot {
        Snapshot { state: self.inner.state() }
    }
    fn restore(&mut self, snap: &Snapshot) -> PyResult<()> {
        self.inner.restore(&snap.state).map_err(py_err)
    }
}
