//! Obstacles and contact (`slidespline::contact`): a shape from a dict `{"kind": ..., fields}`
//! (the Python classes in `obstacles.py` build it), contacts out as dicts. No physics.

use crate::convert::py_err;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::contact::{Contact, ObstacleId, Shape};

fn item<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?.ok_or_else(|| PyValueError::new_err(format!("{key}: missing")))
}
fn bad(key: &str, e: PyErr) -> PyErr {
    PyValueError::new_err(format!("{key}: {e}"))
}
fn vec3(d: &Bound<'_, PyDict>, key: &str) -> PyResult<[f64; 3]> {
    item(d, key)?.extract::<[f64; 3]>().map_err(|e| bad(key, e))
}
fn num(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    item(d, key)?.extract::<f64>().map_err(|e| bad(key, e))
}
fn rotation(d: &Bound<'_, PyDict>) -> PyResult<Option<[[f64; 3]; 3]>> {
    let r = item(d, "rotation")?;
    if r.is_none() {
        return Ok(None);
    }
    r.extract::<[[f64; 3]; 3]>().map(Some).map_err(|e| bad("rotation", e))
}

/// The engine shape of a dict `{"kind": "Plane" | "Sphere" | ..., fields}`.
pub fn shape_of(d: &Bound<'_, PyDict>) -> PyResult<Shape> {
    let kind: String = item(d, "kind")?.extract::<String>().map_err(|e| bad("kind", e))?;
    let v = |k: &str| vec3(d, k);
    let x = |k: &str| num(d, k);
    match kind.as_str() {
        "Plane" => Shape::plane(v("point")?, v("normal")?),
        "Sphere" => Shape::sphere(v("center")?, x("radius")?),
        "Cylinder" => Shape::cylinder(v("center")?, v("axis")?, x("radius")?, x("length")?),
        "Capsule" => Shape::capsule(v("a")?, v("b")?, x("radius")?),
        "Box" => Shape::cuboid(v("center")?, v("half_extents")?, rotation(d)?),
        "Torus" => Shape::torus(v("center")?, v("axis")?, x("radius")?, x("tube_radius")?),
        other => return Err(PyValueError::new_err(format!("kind: unknown obstacle {other:?}"))),
    }
    .map_err(py_err)
}

/// An obstacle id from Python.
pub fn oid(id: usize) -> ObstacleId {
    ObstacleId::from_raw(id as u64)
}

/// A contact as a dict: curve, s, point, normal, gap, mode, normal_force, friction_force.
pub fn contact_dict<'py>(py: Python<'py>, c: &Contact) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("curve", c.body.index())?;
    d.set_item("s", c.s)?;
    d.set_item("uv", c.uv)?;
    d.set_item("point", c.point)?;
    d.set_item("normal", c.normal)?;
    d.set_item("gap", c.gap)?;
    d.set_item("mode", c.mode.name())?;
    d.set_item("normal_force", c.normal_force)?;
    d.set_item("friction_force", c.friction_force)?;
    Ok(d)
}
