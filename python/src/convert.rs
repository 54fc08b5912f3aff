//! Conversions shared by the glue: errors, thread pools, numpy arrays in and out.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// A library error as the Python exception of its kind, with the library's message.
pub fn py_err(e: voronet::Error) -> PyErr {
    let msg = e.to_string();
    match e {
        voronet::Error::Io { .. } => PyOSError::new_err(msg),
        voronet::Error::Internal(_) => PyRuntimeError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// A `ValueError` with a message built by the glue (checks the CLI makes itself).
pub fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `f` with the GIL released, inside a rayon pool of `threads` workers (default: rayon's
/// choice, which respects RAYON_NUM_THREADS, as the CLI's `--threads`), catching panics.
pub fn run<T, F>(py: Python<'_>, threads: Option<usize>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> voronet::Result<T> + Send,
{
    let threads = voronet::limits::threads(threads).map_err(py_err)?;
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        b = b.num_threads(t);
    }
    let pool = b
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the thread pool: {e}")))?;
    let r = py.detach(|| catch_unwind(AssertUnwindSafe(|| pool.install(f))));
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(py_err(e)),
        Err(p) => Err(PyRuntimeError::new_err(format!(
            "internal error (please report): panic: {}",
            panic_message(p)
        ))),
    }
}

/// Rows of an (n, 3) C-contiguous float64 array, borrowed (no copy).
pub fn rows3<'a>(name: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [[f64; 3]]> {
    let shape = a.shape();
    if shape[1] != 3 {
        return Err(value_err(format!(
            "invalid {name}: shape ({}, {}), expected (n, 3)",
            shape[0], shape[1]
        )));
    }
    let flat = a
        .as_slice()
        .map_err(|_| value_err(format!("invalid {name}: the array must be C-contiguous")))?;
    let (rows, rest) = flat.as_chunks::<3>();
    debug_assert!(rest.is_empty());
    Ok(rows)
}

/// A C-contiguous 1-D array, borrowed (no copy).
pub fn slice1<'a, T: numpy::Element>(
    name: &str,
    a: &'a PyReadonlyArray1<'_, T>,
) -> PyResult<&'a [T]> {
    a.as_slice()
        .map_err(|_| value_err(format!("invalid {name}: the array must be C-contiguous")))
}

/// A 1-D numpy array owning `v` (no copy).
pub fn arr1<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v).into_any()
}

/// An (n, K) numpy array from rows.
pub fn arr2<'py, T: numpy::Element + Copy, const K: usize>(
    py: Python<'py>,
    rows: Vec<[T; K]>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = rows.len();
    let flat: Vec<T> = rows.into_iter().flatten().collect();
    Ok(PyArray1::from_vec(py, flat).reshape([n, K])?.into_any())
}

/// A JSON value as the Python object `json.loads` makes of it.
pub fn json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| PyRuntimeError::new_err(format!("internal error: JSON: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A serialisable library value as a Python object (through JSON).
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(v)
        .map_err(|e| PyRuntimeError::new_err(format!("internal error: JSON: {e}")))?;
    json(py, &v)
}
