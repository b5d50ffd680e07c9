//! Constraints and probes: one engine call each, ids converted at the boundary.

use crate::convert::{body, cid, cid_out, free_dict, parse, pid, py_err};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::constraint::link::Side;
use slidespline::constraint::Kind;
use slidespline::error as check;
use slidespline::{ConstraintSpec, World};

/// Add the constraint `spec`; its id for Python.
pub fn add(w: &mut World, spec: ConstraintSpec) -> PyResult<usize> {
    w.add_constraint(&spec).map(cid_out).map_err(py_err)
}

/// One side of a link from Python's `(body, at, slide)`.
pub fn side(b: usize, at: [f64; 2], free: bool) -> Side {
    Side { body: body(b), at, free }
}

/// Everything about one constraint, as a dict.
pub fn info<'py>(py: Python<'py>, w: &World, id: usize) -> PyResult<Bound<'py, PyDict>> {
    let id = cid(id);
    let c = w.constraint(id).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("kind", c.kind.name())?;
    d.set_item("body", c.terms[0].body.index())?;
    d.set_item("enabled", c.enabled)?;
    d.set_item("active", w.is_active(id).map_err(py_err)?)?;
    d.set_item("target", c.user_target())?;
    d.set_item("rows", c.dirs.len())?;
    d.set_item("residual", w.residual(id).map_err(py_err)?)?;
    d.set_item("conflict", w.conflicts().contains(&id))?;
    match &c.kind {
        Kind::FixedPoint { s } => d.set_item("s_fixed", *s)?,
        Kind::FixedControlPoint { index } => d.set_item("index", *index)?,
        Kind::RunningKnot { anchor } => d.set_item("anchor", *anchor)?,
        Kind::TangentSliding { of, direction_only, normal_of, .. } => {
            d.set_item("of", cid_out(*of))?;
            d.set_item("direction_only", *direction_only)?;
            d.set_item("normal_of", normal_of.map(|(b, uv)| (b.index(), uv)))?;
        }
        Kind::CurvatureSliding { of } => d.set_item("of", cid_out(*of))?,
        Kind::SurfaceFixedPoint { uv } => d.set_item("uv_fixed", *uv)?,
        Kind::Link { free } => {
            d.set_item("slide", *free)?;
            d.set_item("bodies", (c.terms[0].body.index(), c.terms[1].body.index()))?;
        }
        Kind::SlidingPoint | Kind::DoubleSliding | Kind::SurfaceSlidingPoint => {}
    }
    free_dict(&d, &w.constraint_free_vars(id).map_err(py_err)?)?;
    // Friction and drive at the free parameters (issue 10, `constraint/slide.rs`).
    use slidespline::constraint::slide::Drive;
    let sl = &c.slide;
    d.set_item("friction", sl.friction)?;
    d.set_item("speed", if let Drive::Speed(v) = sl.drive { Some(v) } else { None })?;
    d.set_item("drive_force", if let Drive::Force(f) = sl.drive { Some(f) } else { None })?;
    d.set_item("stuck", sl.vars.iter().map(|v| v.stuck).collect::<Vec<_>>())?;
    d.set_item("normal_force", sl.vars.iter().map(|v| v.normal).collect::<Vec<_>>())?;
    d.set_item("tangential_force", sl.vars.iter().map(|v| v.tangential).collect::<Vec<_>>())?;
    d.set_item("slip_dir", sl.vars.iter().map(|v| v.dir).collect::<Vec<_>>())?;
    d.set_item("applied_force", sl.applied)?;
    Ok(d)
}

/// A probe as a dict.
pub fn probe_info<'py>(py: Python<'py>, w: &World, id: usize) -> PyResult<Bound<'py, PyDict>> {
    let p = w.probe(pid(id)).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("body", p.body.index())?;
    d.set_item("s", p.at[0])?;
    d.set_item("uv", p.at)?;
    d.set_item("target", p.target)?;
    d.set_item("stiffness", p.stiffness)?;
    d.set_item("active", p.enabled)?;
    Ok(d)
}

/// What `set_probe` may change.
pub struct ProbeEdit {
    pub target: Option<[f64; 3]>,
    pub stiffness: Option<f64>,
    pub s: Option<f64>,
    pub active: Option<bool>,
    pub uv: Option<[f64; 2]>,
}

/// Change a probe; everything is validated first so that a bad value changes nothing.
pub fn set_probe(w: &mut World, id: usize, e: ProbeEdit) -> PyResult<()> {
    let target = e.target.map(|t| check::finite3("target", t)).transpose().map_err(py_err)?;
    let stiffness = e.stiffness.map(|k| check::non_negative("stiffness", k)).transpose().map_err(py_err)?;
    let s = e.s.map(|x| check::unit("s", x)).transpose().map_err(py_err)?;
    let uv = e
        .uv
        .map(|x| -> slidespline::Result<[f64; 2]> { Ok([check::unit("uv[0]", x[0])?, check::unit("uv[1]", x[1])?]) })
        .transpose()
        .map_err(py_err)?;
    let p = w.probe_mut(pid(id)).map_err(py_err)?;
    if let Some(t) = target {
        p.target = t;
    }
    if let Some(k) = stiffness {
        p.stiffness = k;
    }
    if let Some(x) = s {
        p.at[0] = x;
    }
    if let Some(x) = uv {
        p.at = x;
    }
    if let Some(a) = e.active {
        p.enabled = a;
    }
    Ok(())
}

/// `on_exit` from its name.
pub fn on_exit(s: &str) -> PyResult<slidespline::OnExit> {
    parse(s)
}
