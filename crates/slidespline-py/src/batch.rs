//! The `Batch` class (issue 12): many worlds stepped at once on a rayon thread pool with the
//! GIL released, their state read back as stacked arrays. Each world is one
//! [`slidespline::batch::Member`] (its scene script and status): a world that diverges or
//! errors is marked and left alone, the others go on.
//!
//! Ownership: the batch holds the Python `World` objects; while it lives, a world cannot join
//! another batch (a token in the world, [`World::in_batch`]). A step borrows every world
//! mutably for its duration, so a world used by another thread at the same time makes the
//! step refuse (nothing stepped), and that thread's call on a world the batch is stepping
//! fails with PyO3's "Already mutably borrowed".
//!
//! Arrays: `(N, …)` stacks need the same shape in every world; a difference is a
//! `ValueError` naming the first world that differs (no padding).

use crate::convert::{body, cid, pid};
use crate::world::World;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use rayon::prelude::*;
use slidespline::batch::{Event, Member, Object, Path, Script};
use std::collections::HashMap;
use std::sync::Arc;

/// A script event from Python: `(time, is_probe, id, enable)`.
type EventArgs = (f64, bool, usize, bool);
/// A script path from Python: `(is_probe, id, times, points)`.
type PathArgs = (bool, usize, Vec<f64>, Vec<[f64; 3]>);
/// A scene's script from Python: `(events, paths, time offset, fired flags)`.
type ScriptArgs = (Vec<EventArgs>, Vec<PathArgs>, f64, Vec<bool>);

/// The most threads a batch may ask for.
const MAX_THREADS: usize = 1024;
/// Stack of each pool thread: the main thread's 8 MiB (a spawned thread gets 2 MiB).
const STACK_BYTES: usize = 8 << 20;

/// Worlds stepped together on a thread pool. Use `slidespline.Batch`.
#[pyclass(module = "slidespline._core")]
pub struct Batch {
    worlds: Vec<Py<World>>,
    members: Vec<Member>,
    pool: rayon::ThreadPool,
    threads: usize,
    /// Alive as long as the batch: the worlds hold a weak reference to it.
    _token: Arc<()>,
}

fn object(is_probe: bool, id: usize) -> Object {
    if is_probe {
        Object::Probe(pid(id))
    } else {
        Object::Constraint(cid(id))
    }
}

fn script_of(i: usize, args: ScriptArgs) -> PyResult<Script> {
    let (events, paths, offset, fired) = args;
    let events = events.into_iter().map(|(time, p, id, enable)| Event { time, object: object(p, id), enable });
    let paths = paths.into_iter().map(|(p, id, times, points)| Path { object: object(p, id), times, points });
    Script::new(events.collect(), paths.collect(), offset, fired)
        .map_err(|e| PyValueError::new_err(format!("scripts[{i}].{e}")))
}

fn pool(threads: Option<usize>) -> PyResult<(rayon::ThreadPool, usize)> {
    let t = match threads {
        None => std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        Some(t) if (1..=MAX_THREADS).contains(&t) => t,
        Some(t) => {
            return Err(PyValueError::new_err(format!(
                "threads: expected 1..={MAX_THREADS} (or None: every core), got {t}"
            )))
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(t)
        .stack_size(STACK_BYTES)
        .thread_name(|k| format!("slidespline-batch-{k}"))
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("threads: cannot start {t} threads: {e}")))?;
    Ok((pool, t))
}

fn busy(i: usize) -> PyErr {
    PyRuntimeError::new_err(format!(
        "worlds[{i}]: in use by another thread (stepped concurrently?); the batch did nothing"
    ))
}

/// `(N, shape…)` from one vector per world, each of `shape` (the first world's); `what`
/// names the quantity in the error when a world's shape differs.
fn stack<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    rows: Vec<(Vec<T>, Vec<usize>)>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let shape0 = rows.first().map(|r| r.1.clone()).unwrap_or_default();
    if let Some((i, (_, s))) = rows.iter().enumerate().find(|(_, r)| r.1 != shape0) {
        return Err(PyValueError::new_err(format!(
            "{what}: worlds[{i}] has shape {s:?} but worlds[0] has {shape0:?}; a batch stacks equal shapes only \
             (read worlds of other sizes one by one: batch.worlds[i])"
        )));
    }
    let mut shape = vec![rows.len()];
    shape.extend(&shape0);
    let flat: Vec<T> = rows.into_iter().flat_map(|r| r.0).collect();
    PyArray1::from_vec(py, flat).reshape(shape)
}

impl Batch {
    /// `f(world, member)` for every world, read under a shared borrow.
    fn each<T>(
        &self,
        py: Python<'_>,
        mut f: impl FnMut(usize, &slidespline::World, &Member) -> PyResult<T>,
    ) -> PyResult<Vec<T>> {
        let mut out = Vec::with_capacity(self.worlds.len());
        for (i, (w, m)) in self.worlds.iter().zip(&self.members).enumerate() {
            let r = w.bind(py).try_borrow().map_err(|_| busy(i))?;
            out.push(f(i, &r.inner, m)?);
        }
        Ok(out)
    }
}

#[pymethods]
impl Batch {
    /// A batch of `worlds`; `scripts[i]` is world i's scene script or None; `threads`
    /// pool threads (None: every core).
    #[new]
    #[pyo3(signature = (worlds, scripts, threads=None))]
    fn new(
        py: Python<'_>,
        worlds: Vec<Py<World>>,
        scripts: Vec<Option<ScriptArgs>>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        if worlds.is_empty() {
            return Err(PyValueError::new_err("worlds: expected at least one world, got none"));
        }
        if scripts.len() != worlds.len() {
            return Err(PyValueError::new_err(format!(
                "scripts: expected {} entries (one per world), got {}",
                worlds.len(),
                scripts.len()
            )));
        }
        let mut seen = HashMap::new();
        for (i, w) in worlds.iter().enumerate() {
            if let Some(j) = seen.get(&w.as_ptr()) {
                return Err(PyValueError::new_err(format!(
                    "worlds[{i}]: the same world as worlds[{j}] (a batch steps each world once)"
                )));
            }
            seen.insert(w.as_ptr(), i);
            if w.bind(py).try_borrow().map_err(|_| busy(i))?.in_batch() {
                return Err(PyValueError::new_err(format!(
                    "worlds[{i}]: already in another Batch (a world belongs to one batch at a time: drop the other \
                     batch, or build another world)"
                )));
            }
        }
        let members: Vec<Member> = scripts
            .into_iter()
            .enumerate()
            .map(|(i, s)| Ok(Member::new(s.map(|s| script_of(i, s)).transpose()?)))
            .collect::<PyResult<_>>()?;
        let (pool, threads) = pool(threads)?;
        let token = Arc::new(());
        for (i, w) in worlds.iter().enumerate() {
            w.bind(py).try_borrow_mut().map_err(|_| busy(i))?.join_batch(&token);
        }
        Ok(Batch { worlds, members, pool, threads, _token: token })
    }

    /// The worlds (the engine's objects, in order).
    #[getter]
    fn worlds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.worlds.iter().map(|w| w.clone_ref(py)))
    }

    fn __len__(&self) -> usize {
        self.worlds.len()
    }

    /// Threads of the pool; assigning starts a new pool.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }
    #[setter]
    fn set_threads(&mut self, threads: Option<usize>) -> PyResult<()> {
        (self.pool, self.threads) = pool(threads)?;
        Ok(())
    }

    /// Advance every world that has not failed by `n` steps (its script applied between
    /// steps), in parallel, with the GIL released. Returns the script events that fired, as
    /// `(world, event)` pairs. Every world is borrowed before anything runs: one in use
    /// elsewhere makes the call refuse with nothing stepped.
    fn step(&mut self, py: Python<'_>, n: usize) -> PyResult<Vec<(usize, usize)>> {
        let mut refs = Vec::with_capacity(self.worlds.len());
        for (i, w) in self.worlds.iter().enumerate() {
            refs.push(w.bind(py).try_borrow_mut().map_err(|_| busy(i))?);
        }
        let before: Vec<Vec<bool>> =
            self.members.iter().map(|m| m.script.as_ref().map_or(Vec::new(), |s| s.fired().to_vec())).collect();
        let mut inner: Vec<&mut slidespline::World> = refs.iter_mut().map(|r| &mut r.inner).collect();
        let members = &mut self.members;
        let pool = &self.pool;
        py.detach(|| {
            pool.install(|| {
                inner.par_iter_mut().zip(members.par_iter_mut()).for_each(|(w, m)| {
                    m.advance(w, n);
                })
            })
        });
        let mut fired = Vec::new();
        for (i, (m, was)) in self.members.iter().zip(before).enumerate() {
            if let Some(s) = &m.script {
                fired.extend(
                    s.fired().iter().zip(was).enumerate().filter(|(_, (now, was))| **now && !*was).map(|(e, _)| (i, e)),
                );
            }
        }
        Ok(fired)
    }

    /// `(N,)` status codes (0 ok, 1 diverged, 2 error) and the error messages (None if ok).
    fn status<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<u8>>, Vec<Option<String>>) {
        let codes = self.members.iter().map(|m| m.status.code()).collect();
        let msgs = self.members.iter().map(|m| m.status.message().map(str::to_string)).collect();
        (PyArray1::from_vec(py, codes), msgs)
    }

    /// `(N,)` scene times (s): the world's clock plus its script's offset.
    fn time<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let rows = self.each(py, |_, w, m| Ok((vec![m.time(w)], vec![])))?;
        stack(py, rows, "time")
    }

    /// `(N,)` total energies (J).
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let rows = self.each(py, |_, w, _| Ok((vec![w.energy()], vec![])))?;
        stack(py, rows, "energy")
    }

    /// `(N, 5)` energy terms: kinetic, gravity, elastic, springs, probe (J).
    fn energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let rows = self.each(py, |_, w, _| Ok((w.energies().to_vec(), vec![5])))?;
        stack(py, rows, "energies")
    }

    /// `(N, n, 3)` control points (or velocities) of body `ids[i]` of world i.
    #[pyo3(signature = (ids, velocities=false))]
    fn points<'py>(&self, py: Python<'py>, ids: Vec<usize>, velocities: bool) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        if ids.len() != self.worlds.len() {
            return Err(PyValueError::new_err(format!(
                "ids: expected {} body ids (one per world), got {}",
                self.worlds.len(),
                ids.len()
            )));
        }
        let rows = self.each(py, |i, w, _| {
            let b = w.body(body(ids[i])).map_err(|e| PyValueError::new_err(format!("worlds[{i}]: {e}")))?;
            let q = if velocities { b.qd() } else { b.q() };
            Ok((q.concat(), vec![q.len(), 3]))
        })?;
        stack(py, rows, if velocities { "velocities" } else { "control points" })
    }

    /// `(N, k)` free parameters (or their rates): those each constraint owns (a shared one,
    /// e.g. a tangent's at its sliding point, once), in each world's constraint order.
    #[pyo3(signature = (velocities=false))]
    fn free_parameters<'py>(&self, py: Python<'py>, velocities: bool) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let rows = self.each(py, |i, w, _| {
            let mut v = Vec::new();
            let err = |e: slidespline::Error| PyValueError::new_err(format!("worlds[{i}]: {e}"));
            for id in w.constraint_ids() {
                for f in &w.constraint(id).map_err(err)?.owns {
                    let x = w.constraints().free_var(*f).map_err(err)?;
                    v.push(if velocities { x.velocity } else { x.value });
                }
            }
            let k = v.len();
            Ok((v, vec![k]))
        })?;
        stack(py, rows, "free parameters")
    }

    /// `(N, m)` residuals `|g|` of every constraint, in each world's constraint order.
    fn residuals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let rows = self.each(py, |i, w, _| {
            let ids = w.constraint_ids();
            let v = ids
                .iter()
                .map(|id| w.residual(*id))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| PyValueError::new_err(format!("worlds[{i}]: {e}")))?;
            Ok((v, vec![ids.len()]))
        })?;
        stack(py, rows, "residuals")
    }

    /// `(N, m)` active flags of every constraint, in each world's constraint order.
    fn active<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let rows = self.each(py, |i, w, _| {
            let ids = w.constraint_ids();
            let v = ids
                .iter()
                .map(|id| w.is_active(*id))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| PyValueError::new_err(format!("worlds[{i}]: {e}")))?;
            Ok((v, vec![ids.len()]))
        })?;
        stack(py, rows, "active flags")
    }

    /// `(N,)` largest residual over the active constraints of each world.
    fn max_residual<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let rows = self.each(py, |_, w, _| Ok((vec![w.max_residual()], vec![])))?;
        stack(py, rows, "max_residual")
    }

    /// `(N,)` whether the last step of each world had constraints in conflict.
    fn conflict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let rows = self.each(py, |_, w, _| Ok((vec![!w.conflicts().is_empty()], vec![])))?;
        stack(py, rows, "conflict")
    }
}
