//! shareguard for Python: the native module `shareguard._shareguard`, re-exported by the package
//! `shareguard` (python/shareguard). Every function here converts Python values to the library's
//! types, calls the same library function the CLI calls, and converts the result back; the work
//! itself runs with the GIL released.

use pyo3::prelude::*;

mod analysis;
mod bag;
mod convert;
mod errors;
mod estimator;
mod fit;
mod reproduction;
mod study;
mod systems;

#[pymodule]
fn _shareguard(module: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(module)?;
    module.add_class::<systems::PyTransferFunction>()?;
    module.add_class::<estimator::PyEstimator>()?;
    module.add_class::<estimator::PyExperiment>()?;
    module.add_class::<study::PyStudy>()?;
    module.add_function(wrap_pyfunction!(analysis::analyze, module)?)?;
    module.add_function(wrap_pyfunction!(bag::read_bag, module)?)?;
    module.add_function(wrap_pyfunction!(fit::fit_response, module)?)?;
    module.add_function(wrap_pyfunction!(reproduction::reproduce, module)?)?;
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
