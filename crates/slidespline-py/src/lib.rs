//! PyO3 bindings of the slidespline engine: thin, no physics. Every call maps
//! to one engine call; ids index the engine's bodies, constraints and probes,
//! and the Python package wraps them in handles.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::body::Body;
use slidespline::constraint::link::Side;
use slidespline::constraint::{FreeVar, Kind};
use slidespline::world::State;
use slidespline::{
    Basis, ClothParams, CurveParams, Error, LinearSolver, OnExit, SolverKind, SpringParams, SurfaceParams,
};

fn py_err(e: Error) -> PyErr {
    match e {
        Error::NonFinite(m) => PyRuntimeError::new_err(m),
        other => PyValueError::new_err(other.to_string()),
    }
}

fn points_of(arg: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 3]>> {
    let shape = a.shape();
    if shape[1] != 3 {
        return Err(PyValueError::new_err(format!("{arg}: expected shape (n, 3), got ({}, {})", shape[0], shape[1])));
    }
    let v = a.as_array();
    Ok(v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

fn to_array<'py>(py: Python<'py>, pts: &[[f64; 3]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, pts.concat()).reshape([pts.len(), 3])
}

/// A saved world state (opaque; pass it back to `World.restore`).
#[pyclass(module = "slidespline._core", frozen)]
struct Snapshot {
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
struct World {
    inner: slidespline::World,
}

fn on_exit(s: &str) -> PyResult<OnExit> {
    OnExit::parse(s).map_err(py_err)
}

fn free_dict<'py>(py: Python<'py>, d: &Bound<'py, PyDict>, f: &[FreeVar]) -> PyResult<()> {
    let vals: Vec<f64> = f.iter().map(|v| v.value).collect();
    let vels: Vec<f64> = f.iter().map(|v| v.velocity).collect();
    d.set_item("s", vals)?;
    d.set_item("s_velocity", vels)?;
    d.set_item("exited", f.iter().any(|v| v.exited))?;
    if let Some(v) = f.first() {
        d.set_item("on_exit", v.on_exit.name())?;
    }
    let _ = py;
    Ok(())
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (timestep, gravity, solver, epsilon, tau))]
    fn new(timestep: f64, gravity: [f64; 3], solver: &str, epsilon: f64, tau: Option<f64>) -> PyResult<Self> {
        let solver = SolverKind::parse(solver).map_err(py_err)?;
        let mut inner = slidespline::World::new(timestep, gravity).map_err(py_err)?;
        inner.set_epsilon(epsilon).map_err(py_err)?;
        inner.set_tau(tau).map_err(py_err)?;
        inner.set_solver(solver);
        Ok(World { inner })
    }

    #[getter]
    fn timestep(&self) -> f64 {
        self.inner.timestep()
    }
    #[setter]
    fn set_timestep(&mut self, h: f64) -> PyResult<()> {
        self.inner.set_timestep(h).map_err(py_err)
    }
    #[getter]
    fn gravity(&self) -> [f64; 3] {
        self.inner.gravity()
    }
    #[setter]
    fn set_gravity(&mut self, g: [f64; 3]) -> PyResult<()> {
        self.inner.set_gravity(g).map_err(py_err)
    }
    #[getter]
    fn solver(&self) -> &'static str {
        self.inner.solver().name()
    }
    #[setter]
    fn set_solver(&mut self, s: &str) -> PyResult<()> {
        self.inner.set_solver(SolverKind::parse(s).map_err(py_err)?);
        Ok(())
    }
    #[getter]
    fn linear_solver(&self) -> &'static str {
        match self.inner.linear_solver() {
            LinearSolver::Auto => "auto",
            LinearSolver::Schur => "schur",
            LinearSolver::Kkt => "kkt",
        }
    }
    #[setter]
    fn set_linear_solver(&mut self, s: &str) -> PyResult<()> {
        let l = match s {
            "auto" => LinearSolver::Auto,
            "schur" => LinearSolver::Schur,
            "kkt" => LinearSolver::Kkt,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "linear_solver: must be \"auto\", \"schur\" or \"kkt\", got {s:?}"
                )))
            }
        };
        self.inner.set_linear_solver(l);
        Ok(())
    }
    #[getter]
    fn epsilon(&self) -> f64 {
        self.inner.epsilon()
    }
    #[setter]
    fn set_epsilon(&mut self, e: f64) -> PyResult<()> {
        self.inner.set_epsilon(e).map_err(py_err)
    }
    #[getter]
    fn tau(&self) -> f64 {
        self.inner.tau()
    }
    fn set_tau(&mut self, tau: Option<f64>) -> PyResult<()> {
        self.inner.set_tau(tau).map_err(py_err)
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
        self.inner.conflicts().to_vec()
    }
    #[getter]
    fn max_residual(&self) -> f64 {
        self.inner.max_residual()
    }
    #[getter]
    fn kkt_analyses(&self) -> usize {
        self.inner.kkt_analyses()
    }

    /// Run `n` steps with the GIL released.
    fn step(&mut self, py: Python<'_>, n: usize) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.step(n)).map_err(py_err)
    }

    fn energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.inner.energies();
        let d = PyDict::new(py);
        for (k, v) in ["kinetic", "gravity", "elastic", "springs", "probe"].iter().zip(e) {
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

    // ---- curves ----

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
        let q = points_of("points", &points)?;
        let n = q.len();
        let basis = match (kind, knots) {
            ("bspline", None) => Basis::bspline(n, degree),
            ("bspline", Some(k)) => Basis::bspline_with_knots(n, degree, k.as_slice()?),
            ("uniform_bspline", _) => Basis::uniform_bspline(n),
            ("catmull_rom", _) => Basis::catmull_rom(n),
            _ => return Err(PyValueError::new_err(format!("kind: unknown curve kind {kind:?}"))),
        }
        .map_err(py_err)?;
        let params = CurveParams { mass, stretch, bend, damping };
        let springs = springs.map(|(s, b, k)| SpringParams { stretch: s, bend: b, samples: k });
        self.inner.add_curve(basis, q, params, springs).map_err(py_err)
    }
    fn curve_points<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_array(py, self.inner.curve(id).map_err(py_err)?.control_points())
    }
    fn curve_velocities<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_array(py, self.inner.curve(id).map_err(py_err)?.velocities())
    }
    fn set_curve_state(&mut self, id: usize, which: &str, x: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let v = points_of(which, &x)?;
        self.inner.curve_mut(id).map_err(py_err)?.set_state(which, &v).map_err(py_err)
    }
    fn curve_evaluate<'py>(
        &self,
        py: Python<'py>,
        id: usize,
        s: PyReadonlyArray1<'_, f64>,
        order: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = self.inner.curve(id).map_err(py_err)?;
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
    fn curve_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.curve(id).map_err(py_err)?;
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
        Ok(d)
    }
    fn set_curve_params(&mut self, id: usize, stretch: f64, bend: f64, damping: f64) -> PyResult<()> {
        self.inner.curve_mut(id).map_err(py_err)?.set_params(stretch, bend, damping).map_err(py_err)
    }
    #[getter]
    fn body_count(&self) -> usize {
        self.inner.body_count()
    }
    fn body_kind(&self, id: usize) -> PyResult<&'static str> {
        Ok(self.inner.body(id).map_err(py_err)?.kind_name())
    }
    fn body_points<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_array(py, self.inner.body(id).map_err(py_err)?.q())
    }
    fn body_velocities<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_array(py, self.inner.body(id).map_err(py_err)?.qd())
    }

    // ---- surfaces ----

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
        let q = points_of("grid", &grid)?;
        if q.len() != nu * nv {
            return Err(PyValueError::new_err(format!("grid: expected {nu} × {nv} points, got {}", q.len())));
        }
        let make =
            |kind: &str, n: usize, p: usize, k: &Option<PyReadonlyArray1<'_, f64>>, which: &str| -> PyResult<Basis> {
                match (kind, k) {
                    ("bspline", None) => Basis::bspline(n, p),
                    ("bspline", Some(k)) => Basis::bspline_with_knots(n, p, k.as_slice()?),
                    ("uniform_bspline", _) => Basis::uniform_bspline(n),
                    ("catmull_rom", _) => Basis::catmull_rom(n),
                    _ => {
                        return Err(PyValueError::new_err(format!("kind: unknown surface kind {kind:?} along {which}")))
                    }
                }
                .map_err(|e| match e {
                    // The 1-D basis names its control points "points"; on a surface they are the grid.
                    Error::InvalidArgument { arg, msg } if arg == "points" => {
                        PyValueError::new_err(format!("grid: {msg} (along {which})"))
                    }
                    e => PyValueError::new_err(format!("{e} (along {which})")),
                })
            };
        let bu = make(&kinds.0, nu, degree.0, &knots.0, "u")?;
        let bv = make(&kinds.1, nv, degree.1, &knots.1, "v")?;
        let params = SurfaceParams { mass, stretch, bend, damping };
        let cloth = cloth.map(|(s, sh, b, k)| ClothParams { stretch: s, shear: sh, bend: b, samples: k });
        self.inner.add_surface(bu, bv, q, params, cloth).map_err(py_err)
    }
    fn set_body_state(&mut self, id: usize, which: &str, x: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let v = points_of(which, &x)?;
        match self.inner.body(id).map_err(py_err)? {
            Body::Curve(_) => self.inner.curve_mut(id).map_err(py_err)?.set_state(which, &v).map_err(py_err),
            Body::Surface(_) => self.inner.surface_mut(id).map_err(py_err)?.set_state(which, &v).map_err(py_err),
        }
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
        let s = self.inner.surface(id).map_err(py_err)?;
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
    fn surface_normal<'py>(
        &self,
        py: Python<'py>,
        id: usize,
        uv: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = self.inner.surface(id).map_err(py_err)?;
        let uv = uv.as_array();
        if let Some(bad) = uv.iter().find(|x| !(0.0..=1.0).contains(*x)) {
            return Err(PyValueError::new_err(format!("uv: must be in [0, 1], got {bad}")));
        }
        let pts: Vec<[f64; 3]> = uv.rows().into_iter().map(|r| s.normal(r[0], r[1]).unwrap_or([f64::NAN; 3])).collect();
        to_array(py, &pts)
    }
    fn surface_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.surface(id).map_err(py_err)?;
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
        Ok(d)
    }
    fn set_surface_params(&mut self, id: usize, stretch: f64, bend: f64, damping: f64) -> PyResult<()> {
        self.inner.surface_mut(id).map_err(py_err)?.set_params(stretch, bend, damping).map_err(py_err)
    }
    fn add_surface_fixed_point(
        &mut self,
        body: usize,
        uv: [f64; 2],
        target: Option<[f64; 3]>,
        axes: &str,
    ) -> PyResult<usize> {
        self.inner.add_surface_fixed_point(body, uv, target, axes).map_err(py_err)
    }
    fn add_surface_sliding_point(
        &mut self,
        body: usize,
        uv: Option<[f64; 2]>,
        target: Option<[f64; 3]>,
        on_exit: &str,
    ) -> PyResult<usize> {
        let e = self::on_exit(on_exit)?;
        self.inner.add_surface_sliding_point(body, uv, target, e).map_err(py_err)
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
        let e = self::on_exit(on_exit)?;
        let sa = Side { body: a, at: at_a, free: slide_a };
        let sb = Side { body: b, at: at_b, free: slide_b };
        self.inner.add_link(sa, sb, e).map_err(py_err)
    }
    fn add_tangent_along_normal(&mut self, of: usize, surface: usize, uv: [f64; 2]) -> PyResult<usize> {
        self.inner.add_tangent_along_normal(of, surface, uv).map_err(py_err)
    }

    // ---- constraints ----

    fn add_fixed_point(&mut self, body: usize, s: f64, target: Option<[f64; 3]>, axes: &str) -> PyResult<usize> {
        self.inner.add_fixed_point(body, s, target, axes).map_err(py_err)
    }
    fn add_fixed_control_point(
        &mut self,
        body: usize,
        index: usize,
        target: Option<[f64; 3]>,
        axes: &str,
    ) -> PyResult<usize> {
        self.inner.add_fixed_control_point(body, index, target, axes).map_err(py_err)
    }
    fn add_sliding_point(
        &mut self,
        body: usize,
        s: Option<f64>,
        target: Option<[f64; 3]>,
        on_exit: &str,
    ) -> PyResult<usize> {
        let e = self::on_exit(on_exit)?;
        self.inner.add_sliding_point(body, s, target, e).map_err(py_err)
    }
    fn add_running_knot(&mut self, body: usize, s: f64, anchor: f64, on_exit: &str) -> PyResult<usize> {
        let e = self::on_exit(on_exit)?;
        self.inner.add_running_knot(body, s, anchor, e).map_err(py_err)
    }
    fn add_double_sliding(&mut self, body: usize, s1: f64, s2: f64, on_exit: &str) -> PyResult<usize> {
        let e = self::on_exit(on_exit)?;
        self.inner.add_double_sliding(body, s1, s2, e).map_err(py_err)
    }
    fn add_tangent_sliding(&mut self, of: usize, tangent: Option<[f64; 3]>, direction_only: bool) -> PyResult<usize> {
        self.inner.add_tangent_sliding(of, tangent, direction_only).map_err(py_err)
    }
    fn add_curvature_sliding(&mut self, of: usize, curvature: Option<[f64; 3]>) -> PyResult<usize> {
        self.inner.add_curvature_sliding(of, curvature).map_err(py_err)
    }
    fn remove_constraint(&mut self, id: usize) -> PyResult<()> {
        self.inner.remove_constraint(id).map_err(py_err)
    }
    fn set_active(&mut self, id: usize, active: bool) -> PyResult<()> {
        self.inner.set_active(id, active).map_err(py_err)
    }
    fn set_target(&mut self, id: usize, target: [f64; 3]) -> PyResult<()> {
        self.inner.set_target(id, target).map_err(py_err)
    }
    fn set_free_value(&mut self, id: usize, which: usize, value: f64) -> PyResult<()> {
        self.inner.set_free_value(id, which, value).map_err(py_err)
    }
    fn constraint_ids(&self) -> Vec<usize> {
        self.inner.constraint_ids()
    }
    /// Everything about one constraint, as a dict.
    fn constraint_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.constraint(id).map_err(py_err)?;
        let d = PyDict::new(py);
        d.set_item("kind", c.kind.name())?;
        d.set_item("body", c.terms[0].body)?;
        d.set_item("enabled", c.enabled)?;
        d.set_item("active", self.inner.is_active(id).map_err(py_err)?)?;
        d.set_item("target", c.user_target())?;
        d.set_item("rows", c.dirs.len())?;
        d.set_item("residual", self.inner.residual(id).map_err(py_err)?)?;
        d.set_item("conflict", self.inner.conflicts().contains(&id))?;
        match &c.kind {
            Kind::FixedPoint { s } => d.set_item("s_fixed", *s)?,
            Kind::FixedControlPoint { index } => d.set_item("index", *index)?,
            Kind::RunningKnot { anchor } => d.set_item("anchor", *anchor)?,
            Kind::TangentSliding { of, direction_only, normal_of, .. } => {
                d.set_item("of", *of)?;
                d.set_item("direction_only", *direction_only)?;
                d.set_item("normal_of", normal_of.map(|(b, uv)| (b, uv)))?;
            }
            Kind::CurvatureSliding { of } => d.set_item("of", *of)?,
            Kind::SurfaceFixedPoint { uv } => d.set_item("uv_fixed", *uv)?,
            Kind::Link { free } => {
                d.set_item("slide", *free)?;
                d.set_item("bodies", (c.terms[0].body, c.terms[1].body))?;
            }
            Kind::SlidingPoint | Kind::DoubleSliding | Kind::SurfaceSlidingPoint => {}
        }
        free_dict(py, &d, &self.inner.constraint_free_vars(id).map_err(py_err)?)?;
        Ok(d)
    }

    // ---- probes ----

    fn add_probe(&mut self, body: usize, at: [f64; 2], target: Option<[f64; 3]>, stiffness: f64) -> PyResult<usize> {
        self.inner.add_probe(body, at, target, stiffness).map_err(py_err)
    }
    fn remove_probe(&mut self, id: usize) -> PyResult<()> {
        self.inner.remove_probe(id).map_err(py_err)
    }
    fn probe_ids(&self) -> Vec<usize> {
        self.inner.probe_ids()
    }
    fn probe_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        let p = self.inner.probe(id).map_err(py_err)?;
        let d = PyDict::new(py);
        d.set_item("body", p.body)?;
        d.set_item("s", p.at[0])?;
        d.set_item("uv", p.at)?;
        d.set_item("target", p.target)?;
        d.set_item("stiffness", p.stiffness)?;
        d.set_item("active", p.enabled)?;
        Ok(d)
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
        // Validate everything first so that a bad value changes nothing.
        let target = target.map(|t| slidespline::error::finite3("target", t)).transpose().map_err(py_err)?;
        let stiffness =
            stiffness.map(|k| slidespline::error::non_negative("stiffness", k)).transpose().map_err(py_err)?;
        let s = s.map(|x| slidespline::error::unit("s", x)).transpose().map_err(py_err)?;
        let uv = uv
            .map(|x| -> slidespline::Result<[f64; 2]> {
                Ok([slidespline::error::unit("uv[0]", x[0])?, slidespline::error::unit("uv[1]", x[1])?])
            })
            .transpose()
            .map_err(py_err)?;
        let p = self.inner.probe_mut(id).map_err(py_err)?;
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
        if let Some(a) = active {
            p.enabled = a;
        }
        Ok(())
    }
}

/// The native core of slidespline.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<World>()?;
    m.add_class::<Snapshot>()?;
    m.add("DEFAULT_EPSILON", slidespline::world::DEFAULT_EPSILON)?;
    m.add("DEFAULT_TAU_STEPS", slidespline::world::DEFAULT_TAU_STEPS)?;
    Ok(())
}
