//! PyO3 bindings of the slidespline engine: thin, no physics. Every call maps to one
//! engine call; ids are integers at this boundary (see [`convert`]), and the Python package
//! wraps them in handles.
//!
//! [`world`] is the class, [`bodies`] and [`constraints`] hold what its methods do,
//! [`convert`] the conversions (errors, arrays, ids, enum names); [`batch`] steps many worlds
//! at once on a thread pool.

mod batch;
mod bodies;
mod constraints;
mod convert;
mod obstacles;
mod world;

use pyo3::prelude::*;

/// The native core of slidespline.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<world::World>()?;
    m.add_class::<world::Snapshot>()?;
    m.add_class::<batch::Batch>()?;
    m.add("DivergenceError", m.py().get_type::<convert::DivergenceError>())?;
    m.add("DEFAULT_EPSILON", slidespline::settings::DEFAULT_EPSILON)?;
    m.add("DEFAULT_NEWTON_TOLERANCE", slidespline::settings::DEFAULT_NEWTON_TOLERANCE)?;
    m.add("DEFAULT_TAU_STEPS", slidespline::settings::DEFAULT_TAU_STEPS)?;
    Ok(())
}
