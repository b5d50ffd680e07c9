//! Conversions at the boundary: engine errors to Python exceptions, `(n, 3)` arrays, ids
//! (Python sees every id as an integer: a body's index, or a generational id packed by
//! `slidespline::arena::Index::to_raw`), and enum names through their `FromStr`.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::constraint::FreeVar;
use slidespline::{BodyId, ConstraintId, Error, ProbeId};

pyo3::create_exception!(
    _core,
    DivergenceError,
    PyRuntimeError,
    "A run diverged (issue 9 §2): the world was rolled back to the last good state; the message \
     names the quantity, the step and time, and the largest stable explicit step."
);

/// `NonFinite` → `RuntimeError`, `Diverged` → `DivergenceError` (a `RuntimeError`),
/// everything else → `ValueError`, with the engine's message.
pub fn py_err(e: Error) -> PyErr {
    match e {
        Error::NonFinite(m) => PyRuntimeError::new_err(m),
        Error::Diverged(m) => DivergenceError::new_err(m),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// The engine's stability warnings (a time step beyond the bodies' explicit limit, set when a
/// body is added or the step or the integrator changes) as Python `RuntimeWarning`s.
pub fn emit_warnings(w: &mut slidespline::World) -> PyResult<()> {
    let msgs = w.take_warnings();
    if msgs.is_empty() {
        return Ok(());
    }
    Python::attach(|py| {
        for m in msgs {
            let c = std::ffi::CString::new(m.replace('\0', " ")).unwrap_or_default();
            PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyRuntimeWarning>(), &c, 2)?;
        }
        Ok(())
    })
}

/// Parse an enum name (solver, linear solver, on-exit, axes, curve kind).
pub fn parse<T: std::str::FromStr<Err = Error>>(s: &str) -> PyResult<T> {
    s.parse().map_err(py_err)
}

/// A body id from Python.
pub fn body(id: usize) -> BodyId {
    BodyId::new(id)
}
/// A constraint id from Python.
pub fn cid(id: usize) -> ConstraintId {
    ConstraintId::from_raw(id as u64)
}
/// A constraint id for Python.
pub fn cid_out(id: ConstraintId) -> usize {
    id.to_raw() as usize
}
/// A probe id from Python.
pub fn pid(id: usize) -> ProbeId {
    ProbeId::from_raw(id as u64)
}
/// A probe id for Python.
pub fn pid_out(id: ProbeId) -> usize {
    id.to_raw() as usize
}

/// Rows of an `(n, 3)` array; `arg` names it in the error.
pub fn points_of(arg: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 3]>> {
    let shape = a.shape();
    if shape[1] != 3 {
        return Err(PyValueError::new_err(format!("{arg}: expected shape (n, 3), got ({}, {})", shape[0], shape[1])));
    }
    let v = a.as_array();
    Ok(v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// An `(n, 3)` array of points.
pub fn to_array<'py>(py: Python<'py>, pts: &[[f64; 3]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, pts.concat()).reshape([pts.len(), 3])
}

/// The free-variable entries of a constraint's info dict.
pub fn free_dict(d: &Bound<'_, PyDict>, f: &[FreeVar]) -> PyResult<()> {
    let vals: Vec<f64> = f.iter().map(|v| v.value).collect();
    let vels: Vec<f64> = f.iter().map(|v| v.velocity).collect();
    d.set_item("s", vals)?;
    d.set_item("s_velocity", vels)?;
    d.set_item("exited", f.iter().any(|v| v.exited))?;
    d.set_item("s_exited", f.iter().map(|v| v.exited).collect::<Vec<_>>())?;
    d.set_item("s_pinned", f.iter().map(|v| v.pinned).collect::<Vec<_>>())?;
    if let Some(v) = f.first() {
        d.set_item("on_exit", v.on_exit.name())?;
    }
    Ok(())
}
