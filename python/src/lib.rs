//! The `voronet._voronet` extension module: thin PyO3 glue over the voronet library.
//!
//! Every function here converts numpy arrays to the library's types (without copying when the
//! array is C-contiguous float64), calls one public library function with the GIL released
//! (`Python::detach`) inside a rayon pool of the requested size, and converts the result back.
//! Library errors become Python exceptions with the library's message (the text the CLI prints
//! after `voronet: error:`): I/O errors `OSError`, internal errors `RuntimeError`, everything
//! else `ValueError`. A panic never crosses into the interpreter: it is caught and raised as
//! `RuntimeError`. The Python-facing API (argument defaults, structured arrays, astropy) is in
//! `python/voronet/__init__.py`.

mod convert;
mod paircount;
mod stats;
mod surveys;
mod tess;

use pyo3::prelude::*;

#[pymodule]
fn _voronet(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    tess::register(m)?;
    surveys::register(m)?;
    paircount::register(m)?;
    stats::register(m)?;
    Ok(())
}
