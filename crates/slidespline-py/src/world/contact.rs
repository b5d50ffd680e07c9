//! Obstacles and contact of a world (shapes and contact dicts in [`crate::obstacles`]).

use super::World;
use crate::convert::{cid, py_err};
use pyo3::prelude::*;
use pyo3::types::PyDict;

#[pymethods]
impl World {
    // ---- obstacles and contact (`crate::obstacles`) ----

    fn add_obstacle(&mut self, shape: &Bound<'_, PyDict>, friction: f64) -> PyResult<usize> {
        let ob = slidespline::contact::Obstacle::new(crate::obstacles::shape_of(shape)?, friction).map_err(py_err)?;
        Ok(self.inner.contacts_mut().add(ob).to_raw() as usize)
    }
    fn set_obstacle_shape(&mut self, id: usize, shape: &Bound<'_, PyDict>) -> PyResult<()> {
        let sh = crate::obstacles::shape_of(shape)?;
        self.inner.contacts_mut().set_shape(crate::obstacles::oid(id), sh).map_err(py_err)
    }
    fn set_obstacle_friction(&mut self, id: usize, mu: f64) -> PyResult<()> {
        self.inner.contacts_mut().set_friction(crate::obstacles::oid(id), mu).map_err(py_err)
    }
    fn remove_obstacle(&mut self, id: usize) -> PyResult<()> {
        self.inner.contacts_mut().remove(crate::obstacles::oid(id)).map_err(py_err)
    }
    #[pyo3(signature = (id=None, candidates=false))]
    fn contacts<'py>(&self, py: Python<'py>, id: Option<usize>, candidates: bool) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let set = self.inner.contacts();
        if let Some(i) = id {
            set.get(crate::obstacles::oid(i)).map_err(py_err)?;
        }
        let of = id.map(crate::obstacles::oid);
        let list = if candidates { set.candidates(of) } else { set.contacts(of) };
        list.into_iter().map(|c| crate::obstacles::contact_dict(py, c)).collect()
    }
    fn constraint_force(&self, id: usize) -> PyResult<[f64; 3]> {
        self.inner.constraint_force(cid(id)).map_err(py_err)
    }
    #[getter]
    fn contact_subdivisions(&self) -> usize {
        self.inner.contacts().subdivisions()
    }
    #[setter]
    fn set_contact_subdivisions(&mut self, m: usize) -> PyResult<()> {
        self.inner.contacts_mut().set_subdivisions(m).map_err(py_err)
    }
    /// The contacts' warm start for the next step: one dict per candidate (obstacle, curve,
    /// piece, s, v, mode, slip_dir, slip_normal).
    fn contact_warm_start<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let mut out = Vec::new();
        for w in self.inner.contacts().warm_start() {
            let d = PyDict::new(py);
            d.set_item("obstacle", w.obstacle.to_raw() as usize)?;
            d.set_item("curve", w.body.index())?;
            d.set_item("piece", w.piece)?;
            d.set_item("s", w.s)?;
            d.set_item("v", w.v)?;
            d.set_item("mode", w.mode.name())?;
            d.set_item("slip_dir", w.slip_dir)?;
            d.set_item("slip_normal", w.slip_normal)?;
            out.push(d);
        }
        Ok(out)
    }
    /// Set the warm start: tuples (obstacle, curve, piece, s, v, mode, slip_dir, slip_normal)
    /// (`v` a surface contact's second parameter, 0 on a curve).
    #[allow(clippy::type_complexity)]
    fn set_contact_warm_start(
        &mut self,
        items: Vec<(usize, usize, usize, f64, f64, String, [f64; 3], f64)>,
    ) -> PyResult<()> {
        let mut ws = Vec::with_capacity(items.len());
        for (o, b, piece, s, v, mode, slip_dir, slip_normal) in items {
            let mode = slidespline::contact::Mode::from_name(&mode).map_err(py_err)?;
            if b >= self.inner.bodies().len() {
                return Err(pyo3::exceptions::PyValueError::new_err(format!("curve: no body {b} in this world")));
            }
            ws.push(slidespline::contact::WarmStart {
                body: crate::convert::body(b),
                obstacle: crate::obstacles::oid(o),
                piece,
                s,
                v,
                mode,
                slip_dir,
                slip_normal,
            });
        }
        self.inner.contacts_mut().set_warm_start(&ws).map_err(py_err)
    }
    #[getter]
    fn contact_iterations(&self) -> usize {
        self.inner.contacts().iterations()
    }
}
