//! Curves and surfaces of a world: add, read, evaluate, set state and parameters (what the
//! methods do is in [`crate::bodies`]).

use super::World;
use crate::bodies::{self, CurveArgs, SurfaceArgs};
use crate::convert::{body, emit_warnings, py_err, to_array};
use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::{CurveParams, MassSpec, MaterialParams, SurfaceMaterialParams, SurfaceParams};

#[pymethods]
impl World {
    // ---- bodies ----

    #[pyo3(signature = (kind, points, degree, knots, mass, stretch, bend, damping, springs))]
    #[allow(clippy::too_many_arguments)]
    fn add_curve(
        &mut self,
        kind: &str,
        points: PyReadonlyArray2<'_, f64>,
        degree: usize,
        knots: Option<PyReadonlyArray1<'_, f64>>,
        mass: f64,
        stretch: f64,
        bend: f64,
        damping: f64,
        springs: Option<(f64, f64, usize)>,
    ) -> PyResult<usize> {
        let params = CurveParams { mass, stretch, bend, damping };
        let id = bodies::add_curve(&mut self.inner, CurveArgs { kind, points, degree, knots, params, springs })?;
        emit_warnings(&mut self.inner)?;
        Ok(id)
    }
    #[pyo3(signature = (kind, points, degree, knots, density, mass, stretch, bend, damping, springs, stretch_stiffness, bend_stiffness, radius))]
    #[allow(clippy::too_many_arguments)]
    fn add_material_curve(
        &mut self,
        kind: &str,
        points: PyReadonlyArray2<'_, f64>,
        degree: usize,
        knots: Option<PyReadonlyArray1<'_, f64>>,
        density: Option<f64>,
        mass: Option<f64>,
        stretch: f64,
        bend: f64,
        damping: f64,
        springs: Option<(f64, f64, usize)>,
        stretch_stiffness: f64,
        bend_stiffness: f64,
        radius: f64,
    ) -> PyResult<usize> {
        let spec = match (density, mass) {
            (Some(d), None) => MassSpec::Density(d),
            (None, Some(m)) => MassSpec::Total(m),
            _ => return Err(pyo3::exceptions::PyValueError::new_err("density: give exactly one of density= or mass=")),
        };
        let material = MaterialParams { density: 1.0, stretch_stiffness, bend_stiffness, radius };
        let params = CurveParams { mass: 1.0, stretch, bend, damping };
        let id = bodies::add_material_curve(
            &mut self.inner,
            CurveArgs { kind, points, degree, knots, params, springs },
            spec,
            material,
        )?;
        emit_warnings(&mut self.inner)?;
        Ok(id)
    }
    fn curve_points<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_array(py, self.inner.curve(body(id)).map_err(py_err)?.control_points())
    }
    fn curve_velocities<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_array(py, self.inner.curve(body(id)).map_err(py_err)?.velocities())
    }
    fn curve_kinks(&self, id: usize) -> PyResult<Vec<f64>> {
        Ok(self.inner.curve(body(id)).map_err(py_err)?.kinks().to_vec())
    }
    fn set_curve_kinks(&mut self, id: usize, kinks: Vec<f64>) -> PyResult<()> {
        self.inner.curve_mut(body(id)).map_err(py_err)?.set_kink_knots(&kinks).map_err(py_err)
    }
    fn set_curve_state(&mut self, id: usize, which: &str, x: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let v = crate::convert::points_of(which, &x)?;
        self.inner.curve_mut(body(id)).map_err(py_err)?.set_state(which, &v).map_err(py_err)
    }
    fn curve_evaluate<'py>(
        &self,
        py: Python<'py>,
        id: usize,
        s: PyReadonlyArray1<'_, f64>,
        order: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        bodies::curve_evaluate(py, &self.inner, id, s, order)
    }
    fn curve_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        bodies::curve_info(py, &self.inner, id)
    }
    fn set_curve_params(&mut self, id: usize, stretch: f64, bend: f64, damping: f64) -> PyResult<()> {
        self.inner.curve_mut(body(id)).map_err(py_err)?.set_params(stretch, bend, damping).map_err(py_err)
    }
    #[getter]
    fn body_count(&self) -> usize {
        self.inner.bodies().len()
    }
    fn body_kind(&self, id: usize) -> PyResult<&'static str> {
        Ok(self.inner.body(body(id)).map_err(py_err)?.kind_name())
    }
    fn body_points<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_array(py, self.inner.body(body(id)).map_err(py_err)?.q())
    }
    fn body_velocities<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_array(py, self.inner.body(body(id)).map_err(py_err)?.qd())
    }
    #[pyo3(signature = (kinds, grid, nu, nv, degree, knots, mass, stretch, bend, damping, cloth))]
    #[allow(clippy::too_many_arguments)]
    fn add_surface(
        &mut self,
        kinds: (String, String),
        grid: PyReadonlyArray2<'_, f64>,
        nu: usize,
        nv: usize,
        degree: (usize, usize),
        knots: (Option<PyReadonlyArray1<'_, f64>>, Option<PyReadonlyArray1<'_, f64>>),
        mass: f64,
        stretch: f64,
        bend: f64,
        damping: f64,
        cloth: Option<(f64, f64, f64, usize)>,
    ) -> PyResult<usize> {
        let params = SurfaceParams { mass, stretch, bend, damping };
        let id =
            bodies::add_surface(&mut self.inner, SurfaceArgs { kinds, grid, nu, nv, degree, knots, params, cloth })?;
        emit_warnings(&mut self.inner)?;
        Ok(id)
    }
    #[pyo3(signature = (kinds, grid, nu, nv, degree, knots, density, mass, stretch, bend, damping, cloth, stretch_stiffness, poisson, bend_stiffness, thickness))]
    #[allow(clippy::too_many_arguments)]
    fn add_material_surface(
        &mut self,
        kinds: (String, String),
        grid: PyReadonlyArray2<'_, f64>,
        nu: usize,
        nv: usize,
        degree: (usize, usize),
        knots: (Option<PyReadonlyArray1<'_, f64>>, Option<PyReadonlyArray1<'_, f64>>),
        density: Option<f64>,
        mass: Option<f64>,
        stretch: f64,
        bend: f64,
        damping: f64,
        cloth: Option<(f64, f64, f64, usize)>,
        stretch_stiffness: f64,
        poisson: f64,
        bend_stiffness: f64,
        thickness: f64,
    ) -> PyResult<usize> {
        let spec = match (density, mass) {
            (Some(d), None) => MassSpec::Density(d),
            (None, Some(m)) => MassSpec::Total(m),
            _ => return Err(pyo3::exceptions::PyValueError::new_err("density: give exactly one of density= or mass=")),
        };
        let material = SurfaceMaterialParams { density: 1.0, stretch_stiffness, poisson, bend_stiffness, thickness };
        let params = SurfaceParams { mass: 1.0, stretch, bend, damping };
        let id = bodies::add_material_surface(
            &mut self.inner,
            SurfaceArgs { kinds, grid, nu, nv, degree, knots, params, cloth },
            spec,
            material,
        )?;
        emit_warnings(&mut self.inner)?;
        Ok(id)
    }
    fn set_body_state(&mut self, id: usize, which: &str, x: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        bodies::set_body_state(&mut self.inner, id, which, x)
    }
    #[pyo3(signature = (id, uv, du=0, dv=0))]
    fn surface_evaluate<'py>(
        &self,
        py: Python<'py>,
        id: usize,
        uv: PyReadonlyArray2<'_, f64>,
        du: usize,
        dv: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        bodies::surface_evaluate(py, &self.inner, id, uv, du, dv)
    }
    fn surface_normal<'py>(
        &self,
        py: Python<'py>,
        id: usize,
        uv: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        bodies::surface_normal(py, &self.inner, id, uv)
    }
    fn surface_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        bodies::surface_info(py, &self.inner, id)
    }
    fn set_surface_params(&mut self, id: usize, stretch: f64, bend: f64, damping: f64) -> PyResult<()> {
        self.inner.surface_mut(body(id)).map_err(py_err)?.set_params(stretch, bend, damping).map_err(py_err)
    }
}
