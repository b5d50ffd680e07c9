//! The `World` class: one thin method per engine call. Bodies are in [`crate::bodies`],
//! constraints and probes in [`crate::constraints`], conversions in [`crate::convert`].

use crate::bodies::{self, CurveArgs, SurfaceArgs};
use crate::constraints::{self as cons, on_exit, side, ProbeEdit};
use crate::convert::{body, cid, cid_out, emit_warnings, parse, pid, pid_out, py_err, to_array};
use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slidespline::world::State;
use slidespline::{
    Axes, ConstraintSpec as S, CurveParams, MassSpec, MaterialParams, SurfaceMaterialParams, SurfaceParams,
};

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
    inner: slidespline::World,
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
        Ok(World { inner })
    }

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
    fn constraint_ids(&self) -> Vec<usize> {
        self.inner.constraint_ids().into_iter().map(cid_out).collect()
    }
    /// Everything about one constraint, as a dict.
    fn constraint_info<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyDict>> {
        cons::info(py, &self.inner, id)
    }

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
    /// piece, s, mode, slip_dir, slip_normal).
    fn contact_warm_start<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let mut out = Vec::new();
        for w in self.inner.contacts().warm_start() {
            let d = PyDict::new(py);
            d.set_item("obstacle", w.obstacle.to_raw() as usize)?;
            d.set_item("curve", w.body.index())?;
            d.set_item("piece", w.piece)?;
            d.set_item("s", w.s)?;
            d.set_item("mode", w.mode.name())?;
            d.set_item("slip_dir", w.slip_dir)?;
            d.set_item("slip_normal", w.slip_normal)?;
            out.push(d);
        }
        Ok(out)
    }
    /// Set the warm start: tuples (obstacle, curve, piece, s, mode, slip_dir, slip_normal).
    #[allow(clippy::type_complexity)]
    fn set_contact_warm_start(
        &mut self,
        items: Vec<(usize, usize, usize, f64, String, [f64; 3], f64)>,
    ) -> PyResult<()> {
        let mut ws = Vec::with_capacity(items.len());
        for (o, b, piece, s, mode, slip_dir, slip_normal) in items {
            let mode = slidespline::contact::Mode::from_name(&mode).map_err(py_err)?;
            if b >= self.inner.bodies().len() {
                return Err(pyo3::exceptions::PyValueError::new_err(format!("curve: no body {b} in this world")));
            }
            ws.push(slidespline::contact::WarmStart {
                body: crate::convert::body(b),
                obstacle: crate::obstacles::oid(o),
                piece,
                s,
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
