//! Exact pair counts (the library's `correlation::pairs`): the core of `voronet.DD`.

use crate::convert::{arr1, rows3, run, slice1};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use voronet::correlation::pairs::{self, Bins, Boundary, Config, Sample};

/// Pair counts in the bins `edges` of the points (auto: every unordered pair once) or of the
/// pairs (points, points2) (cross); walled, or periodic in the cube [0, boxsize]^3 with the
/// minimum image. Returns counts, weighted sums (sum of w_i w_j) and the distances evaluated.
#[pyfunction]
#[pyo3(signature = (points, edges, boxsize=None, weights=None, points2=None, weights2=None, threads=None))]
#[allow(clippy::too_many_arguments)]
fn paircount<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'_, f64>,
    edges: Vec<f64>,
    boxsize: Option<f64>,
    weights: Option<PyReadonlyArray1<'_, f64>>,
    points2: Option<PyReadonlyArray2<'_, f64>>,
    weights2: Option<PyReadonlyArray1<'_, f64>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let a = Sample {
        pos: rows3("points", &points)?,
        weights: weights.as_ref().map(|w| slice1("weights", w)).transpose()?,
        regions: None,
    };
    let b = match &points2 {
        Some(p) => Some(Sample {
            pos: rows3("points2", p)?,
            weights: weights2
                .as_ref()
                .map(|w| slice1("weights2", w))
                .transpose()?,
            regions: None,
        }),
        None => None,
    };
    let cfg = Config {
        boundary: boxsize.map_or(Boundary::Walled, Boundary::Periodic),
        ..Config::default()
    };
    let c = run(py, threads, || {
        let bins = Bins::new(edges)?;
        match &b {
            Some(b) => pairs::count_cross(&a, b, &bins, &cfg),
            None => pairs::count_auto(&a, &bins, &cfg),
        }
    })?;
    let d = PyDict::new(py);
    d.set_item("edges", arr1(py, c.edges))?;
    d.set_item("counts", arr1(py, c.counts))?;
    d.set_item("weighted", arr1(py, c.weighted))?;
    d.set_item("evaluated", c.evaluated)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(paircount, m)?)?;
    Ok(())
}
