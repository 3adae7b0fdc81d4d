//! Python bindings of mko (module `mko._native`). This crate only translates types: every
//! algorithm lives in mko-core. Long calls release the GIL; whole-trial solves stop on Ctrl-C; a tracker's
//! step releases it for the solve alone (no worker thread: a step takes tens of microseconds).

mod batch;
mod calibrate;
mod convert;
mod errors;
mod model;
mod solve;
mod track;
mod trial;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Model>()?;
    m.add_class::<trial::Trial>()?;
    m.add_class::<solve::PyResult_>()?;
    m.add_class::<trial::Synthetic>()?;
    m.add_class::<track::Tracker>()?;
    m.add_class::<track::FrameResult>()?;
    m.add_function(wrap_pyfunction!(trial::read_trc, m)?)?;
    m.add_function(wrap_pyfunction!(trial::read_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(trial::write_trc, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve, m)?)?;
    m.add_function(wrap_pyfunction!(batch::solve_many, m)?)?;
    m.add_function(wrap_pyfunction!(batch::check_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::write_batch_summary, m)?)?;
    m.add_function(wrap_pyfunction!(trial::synthesize, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate::synthetic_subject, m)?)?;
    Ok(())
}
