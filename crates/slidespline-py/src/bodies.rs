//! Curves and surfaces: creation, state, evaluation, info dicts.

use crate::convert::{body, points_of, py_err, to_array};
use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::body::Body;
use slidespline::{
    Basis, ClothParams, CurveKind, CurveParams, Error, MassSpec, MaterialParams, SpringParams, SurfaceMaterialParams,
    SurfaceParams, World,
};

/// Curve arguments as Python passes them.
pub struct CurveArgs<'a, 'py> {
    pub kind: &'a str,
    pub points: PyReadonlyArray2<'py, f64>,
    pub degree: usize,
    pub knots: Option<PyReadonlyArray1<'py, f64>>,
    pub params: CurveParams,
    pub springs: Option<(f64, f64, usize)>,
}

pub fn add_curve(w: &mut World, a: CurveArgs<'_, '_>) -> PyResult<usize> {
    let q = points_of("points", &a.points)?;
    let kind: CurveKind =
        a.kind.parse().map_err(|_| PyValueError::new_err(format!("kind: unknown curve kind {:?}", a.kind)))?;
    let knots = if kind == CurveKind::BSpline { a.knots.as_ref().map(|k| k.as_slice()).transpose()? } else { None };
    let basis = Basis::of_kind(kind, q.len(), a.degree, knots).map_err(py_err)?;
    let springs = a.springs.map(|(s, b, k)| SpringParams { stretch: s, bend: b, samples: k });
    Ok(w.add_curve(basis, q, a.params, springs).map_err(py_err)?.index())
}

/// A curve with a physical material: `density` (kg/m) or `mass` (kg), `EA`, `EI`, `radius`.
pub fn add_material_curve(
    w: &mut World,
    a: CurveArgs<'_, '_>,
    mass: MassSpec,
    material: MaterialParams,
) -> PyResult<usize> {
    let q = points_of("points", &a.points)?;
    let kind: CurveKind =
        a.kind.parse().map_err(|_| PyValueError::new_err(format!("kind: unknown curve kind {:?}", a.kind)))?;
    let knots = if kind == CurveKind::BSpline { a.knots.as_ref().map(|k| k.as_slice()).transpose()? } else { None };
    let basis = Basis::of_kind(kind, q.len(), a.degree, knots).map_err(py_err)?;
    let springs = a.springs.map(|(s, b, k)| SpringParams { stretch: s, bend: b, samples: k });
    Ok(w.add_material_curve(basis, q, a.params, springs, mass, material).map_err(py_err)?.index())
}

pub fn curve_evaluate<'py>(
    py: Python<'py>,
    w: &World,
    id: usize,
    s: PyReadonlyArray1<'_, f64>,
    order: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let c = w.curve(body(id)).map_err(py_err)?;
    if order > 4 {
        return Err(PyValueError::new_err(format!("order: must be in 0..=4, got {order}")));
    }
    let s = s.as_slice()?;
    if let Some(bad) = s.iter().find(|x| !(0.0..=1.0).contains(*x)) {
        return Err(PyValueError::new_err(format!("s: must be in [0, 1], got {bad}")));
    }
    let pts: Vec<[f64; 3]> = s.iter().map(|&x| c.eval(x, order)).collect();
    to_array(py, &pts)
}

pub fn curve_info<'py>(py: Python<'py>, w: &World, id: usize) -> PyResult<Bound<'py, PyDict>> {
    let c = w.curve(body(id)).map_err(py_err)?;
    let d = PyDict::new(py);
    let p = c.params();
    d.set_item("kind", c.basis().kind().name())?;
    d.set_item("degree", c.basis().degree())?;
    d.set_item("n", c.len())?;
    d.set_item("knots", c.basis().knots().map(|k| k.to_vec()))?;
    d.set_item("breaks", c.basis().breaks().to_vec())?;
    d.set_item("mass", p.mass)?;
    d.set_item("stretch", p.stretch)?;
    d.set_item("bend", p.bend)?;
    d.set_item("damping", p.damping)?;
    d.set_item("springs", c.spring_params().map(|s| (s.stretch, s.bend, s.samples)))?;
    d.set_item("length", c.length())?;
    d.set_item("material", c.material().map(|m| (m.density, m.stretch_stiffness, m.bend_stiffness, m.radius)))?;
    Ok(d)
}

/// Surface arguments as Python passes them.
pub struct SurfaceArgs<'py> {
    pub kinds: (String, String),
    pub grid: PyReadonlyArray2<'py, f64>,
    pub nu: usize,
    pub nv: usize,
    pub degree: (usize, usize),
    pub knots: (Option<PyReadonlyArray1<'py, f64>>, Option<PyReadonlyArray1<'py, f64>>),
    pub params: SurfaceParams,
    pub cloth: Option<(f64, f64, f64, usize)>,
}

fn surface_basis(
    kind: &str,
    n: usize,
    p: usize,
    k: &Option<PyReadonlyArray1<'_, f64>>,
    which: &str,
) -> PyResult<Basis> {
    let kind: CurveKind = kind
        .parse()
        .map_err(|_| PyValueError::new_err(format!("kind: unknown surface kind {kind:?} along {which}")))?;
    let knots = if kind == CurveKind::BSpline { k.as_ref().map(|k| k.as_slice()).transpose()? } else { None };
    Basis::of_kind(kind, n, p, knots).map_err(|e| match e {
        // The 1-D basis names its control points "points"; on a surface they are the grid.
        Error::InvalidArgument { arg, msg } if arg == "points" => {
            PyValueError::new_err(format!("grid: {msg} (along {which})"))
        }
        e => PyValueError::new_err(format!("{e} (along {which})")),
    })
}

type SurfaceParts = (Basis, Basis, Vec<[f64; 3]>, Option<ClothParams>);

fn surface_parts(a: &SurfaceArgs<'_>) -> PyResult<SurfaceParts> {
    let (nu, nv) = (a.nu, a.nv);
    let q = points_of("grid", &a.grid)?;
    if q.len() != nu * nv {
        return Err(PyValueError::new_err(format!("grid: expected {nu} × {nv} points, got {}", q.len())));
    }
    let bu = surface_basis(&a.kinds.0, nu, a.degree.0, &a.knots.0, "u")?;
    let bv = surface_basis(&a.kinds.1, nv, a.degree.1, &a.knots.1, "v")?;
    let cloth = a.cloth.map(|(s, sh, b, k)| ClothParams { stretch: s, shear: sh, bend: b, samples: k });
    Ok((bu, bv, q, cloth))
}

pub fn add_surface(w: &mut World, a: SurfaceArgs<'_>) -> PyResult<usize> {
    let (bu, bv, q, cloth) = surface_parts(&a)?;
    Ok(w.add_surface(bu, bv, q, a.params, cloth).map_err(py_err)?.index())
}

pub fn add_material_surface(
    w: &mut World,
    a: SurfaceArgs<'_>,
    mass: MassSpec,
    material: SurfaceMaterialParams,
) -> PyResult<usize> {
    let (bu, bv, q, cloth) = surface_parts(&a)?;
    Ok(w.add_material_surface(bu, bv, q, a.params, cloth, mass, material).map_err(py_err)?.index())
}

pub fn set_body_state(w: &mut World, id: usize, which: &str, x: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
    let v = points_of(which, &x)?;
    let id = body(id);
    match w.body(id).map_err(py_err)? {
        Body::Curve(_) => w.curve_mut(id).map_err(py_err)?.set_state(which, &v).map_err(py_err),
        Body::Surface(_) => w.surface_mut(id).map_err(py_err)?.set_state(which, &v).map_err(py_err),
    }
}

pub fn surface_evaluate<'py>(
    py: Python<'py>,
    w: &World,
    id: usize,
    uv: PyReadonlyArray2<'_, f64>,
    du: usize,
    dv: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = w.surface(body(id)).map_err(py_err)?;
    if uv.shape()[1] != 2 {
        return Err(PyValueError::new_err(format!("uv: expected shape (k, 2), got {:?}", uv.shape())));
    }
    if du + dv > 4 {
        return Err(PyValueError::new_err("order: derivatives up to a total order of 4"));
    }
    let uv = uv.as_array();
    if let Some(bad) = uv.iter().find(|x| !(0.0..=1.0).contains(*x)) {
        return Err(PyValueError::new_err(format!("uv: must be in [0, 1], got {bad}")));
    }
    let pts: Vec<[f64; 3]> = uv.rows().into_iter().map(|r| s.eval(r[0], r[1], du, dv)).collect();
    to_array(py, &pts)
}

pub fn surface_normal<'py>(
    py: Python<'py>,
    w: &World,
    id: usize,
    uv: PyReadonlyArray2<'_, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = w.surface(body(id)).map_err(py_err)?;
    let uv = uv.as_array();
    if let Some(bad) = uv.iter().find(|x| !(0.0..=1.0).contains(*x)) {
        return Err(PyValueError::new_err(format!("uv: must be in [0, 1], got {bad}")));
    }
    let pts: Vec<[f64; 3]> = uv.rows().into_iter().map(|r| s.normal(r[0], r[1]).unwrap_or([f64::NAN; 3])).collect();
    to_array(py, &pts)
}

pub fn surface_info<'py>(py: Python<'py>, w: &World, id: usize) -> PyResult<Bound<'py, PyDict>> {
    let s = w.surface(body(id)).map_err(py_err)?;
    let d = PyDict::new(py);
    let (bu, bv) = s.bases();
    let p = s.params();
    d.set_item("shape", s.shape())?;
    d.set_item("kind", (bu.kind().name(), bv.kind().name()))?;
    d.set_item("degree", (bu.degree(), bv.degree()))?;
    d.set_item("knots", (bu.knots().map(|k| k.to_vec()), bv.knots().map(|k| k.to_vec())))?;
    d.set_item("mass", p.mass)?;
    d.set_item("stretch", p.stretch)?;
    d.set_item("bend", p.bend)?;
    d.set_item("damping", p.damping)?;
    d.set_item("cloth", s.cloth_params().map(|c| (c.stretch, c.shear, c.bend, c.samples)))?;
    d.set_item(
        "material",
        s.material().map(|m| (m.density, m.stretch_stiffness, m.poisson, m.bend_stiffness, m.thickness)),
    )?;
    d.set_item("rest_area", s.rest_area())?;
    Ok(d)
}
