//! Void statistics (`voronet volumes`, `voronet voids`) and photometry (`voronet photometry`)
//! as plain functions of numbers and arrays.

use crate::convert::{arr1, json, py_err, run, slice1, to_py, value_err};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::json;
use voronet::photometry::flux::PhotometricSetup;
use voronet::photometry::lf::Lf;
use voronet::photometry::{mle, nz, zmax};
use voronet::stats::fit::analyse;
use voronet::stats::laws::VolumeLaw;
use voronet::stats::tails::ratio_probabilities;

/// `voronet volumes`: the volume statistics of Table 3 (normalised volumes, the Kiang fits by
/// chi^2 and by maximum likelihood, chi^2 of Kiang and Ferenc-Neda at d = 3), as the library's
/// record (`stats::fit::VolumeStatistics`), plus the histogram and the normalised volumes.
#[pyfunction]
#[pyo3(signature = (volumes, nbin=40))]
fn volume_statistics<'py>(
    py: Python<'py>,
    volumes: PyReadonlyArray1<'_, f64>,
    nbin: usize,
) -> PyResult<Bound<'py, PyDict>> {
    voronet::limits::bins("--nbin", nbin, 2, None).map_err(py_err)?;
    let v = slice1("volumes", &volumes)?;
    let st = run(py, None, || analyse(v, nbin))?;
    let d = to_py(py, &st)?.cast_into::<PyDict>()?;
    d.set_item("edges", arr1(py, st.histogram.edges()))?;
    d.set_item("counts", arr1(py, st.histogram.counts.clone()))?;
    d.set_item("density", arr1(py, st.histogram.density()))?;
    d.set_item("normalised", arr1(py, st.normalised))?;
    Ok(d)
}

/// `voronet voids`: pdf and tail probabilities of a void `ratio` times the mean (FN d = 3,
/// Kiang d = kiang_d), read as a volume ratio and as a diameter ratio (the library's
/// `RatioProbabilities`).
#[pyfunction]
#[pyo3(signature = (ratio, kiang_d=2.75))]
fn void_probabilities<'py>(
    py: Python<'py>,
    ratio: f64,
    kiang_d: f64,
) -> PyResult<Bound<'py, PyAny>> {
    use voronet::limits as l;
    l::within("--ratio", ratio, 1e-100, 1e100).map_err(py_err)?;
    if !(kiang_d.is_finite() && kiang_d > 0.0 && kiang_d <= 80.0) {
        return Err(value_err(format!(
            "invalid --kiang-d {}: must be in (0, 80] (c_k = 2d; Gamma(2d) overflows beyond)",
            l::num(kiang_d)
        )));
    }
    to_py(py, &ratio_probabilities(ratio, kiang_d).map_err(py_err)?)
}

/// The pdf (or with `sf=True` the survival function P(X > x)) of a volume law at the
/// normalised volumes `x`: law "kiang" or "ferenc-neda" with parameter d.
#[pyfunction]
#[pyo3(signature = (x, law, d, sf=false))]
fn volume_law<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'_, f64>,
    law: &str,
    d: f64,
    sf: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let law = match law {
        "kiang" => VolumeLaw::kiang(d),
        "ferenc-neda" | "fn" => VolumeLaw::ferenc_neda(d),
        other => {
            return Err(value_err(format!(
                "invalid law {other:?}: \"kiang\" or \"ferenc-neda\""
            )));
        }
    }
    .map_err(py_err)?;
    let x = slice1("x", &x)?;
    let y: Vec<f64> = x
        .iter()
        .map(|&x| if sf { law.sf(x) } else { law.pdf(x) })
        .collect();
    Ok(arr1(py, y))
}

fn cosmology(h0: Option<f64>, h: Option<f64>, msun: f64) -> PyResult<PhotometricSetup> {
    let (h0, h) = match (h0, h) {
        (Some(h0), Some(h)) => (h0, h),
        (Some(h0), None) => (h0, h0 / 100.0),
        (None, Some(h)) => (100.0 * h, h),
        (None, None) => {
            let c = PhotometricSetup::default();
            (c.h0, c.h)
        }
    };
    PhotometricSetup::new(h0, h, msun).map_err(py_err)
}

fn laws(c: &PhotometricSetup) -> PyResult<[Lf; 2]> {
    let (s, m) = Lf::paper_presets(c).map_err(py_err)?;
    Ok([s, m])
}

/// Adds z_crit_<law> and z_pos_max_<law> of both laws to `v` (the keys of the CLI's JSON).
fn per_law(
    v: &mut serde_json::Value,
    cosmo: &PhotometricSetup,
    f: impl Fn(&Lf) -> voronet::Result<(f64, f64)>,
) -> PyResult<()> {
    for lf in &laws(cosmo)? {
        let (zc, zp) = f(lf).map_err(py_err)?;
        v[format!("z_crit_{}", lf.key())] = json!(zc);
        v[format!("z_pos_max_{}", lf.key())] = json!(zp);
    }
    Ok(())
}

/// `voronet photometry flux`: flux of an apparent magnitude, z_crit and z_pos-max of both
/// luminosity functions (the paper's presets).
#[pyfunction]
#[pyo3(signature = (mag, h0=None, h=None, msun=voronet::photometry::flux::MSUN_BJ))]
fn photometry_flux<'py>(
    py: Python<'py>,
    mag: f64,
    h0: Option<f64>,
    h: Option<f64>,
    msun: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let cosmo = cosmology(h0, h, msun)?;
    let f = cosmo.flux(mag).map_err(py_err)?;
    let mut v = json!({ "mag": mag, "flux": f });
    per_law(&mut v, &cosmo, |lf| {
        Ok((
            nz::z_crit(lf, &cosmo, f)?,
            zmax::zpos_max_single(lf, &cosmo, f)?,
        ))
    })?;
    json(py, &v)
}

/// `voronet photometry zmax`: the maximum of N(z) of a magnitude band, both laws.
#[pyfunction]
#[pyo3(signature = (mag_min, mag_max, h0=None, h=None, msun=voronet::photometry::flux::MSUN_BJ))]
fn photometry_zmax<'py>(
    py: Python<'py>,
    mag_min: f64,
    mag_max: f64,
    h0: Option<f64>,
    h: Option<f64>,
    msun: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let cosmo = cosmology(h0, h, msun)?;
    let band = cosmo.band(mag_min, mag_max).map_err(py_err)?;
    let mut v = json!({ "flux_min": band.f_min, "flux_max": band.f_max });
    per_law(&mut v, &cosmo, |lf| {
        Ok((
            nz::z_crit(lf, &cosmo, band.f_min)?,
            zmax::zpos_max_band(lf, &cosmo, &band)?,
        ))
    })?;
    json(py, &v)
}

/// `voronet photometry nz`: N(z) = dN/(dOmega dz) [sr^-1] of a magnitude band at redshifts
/// `z`, both laws: {"n_schechter": ..., "n_ml": ...}.
#[pyfunction]
#[pyo3(signature = (z, mag_min, mag_max, h0=None, h=None, msun=voronet::photometry::flux::MSUN_BJ))]
fn photometry_nz<'py>(
    py: Python<'py>,
    z: PyReadonlyArray1<'_, f64>,
    mag_min: f64,
    mag_max: f64,
    h0: Option<f64>,
    h: Option<f64>,
    msun: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let cosmo = cosmology(h0, h, msun)?;
    let band = cosmo.band(mag_min, mag_max).map_err(py_err)?;
    let zs = slice1("z", &z)?;
    let d = PyDict::new(py);
    for lf in laws(&cosmo)? {
        let n = run(py, None, || {
            zs.iter()
                .map(|&z| nz::band_nz(&lf, &cosmo, &band, z))
                .collect::<voronet::Result<Vec<f64>>>()
        })?;
        d.set_item(format!("n_{}", lf.key()), arr1(py, n))?;
    }
    Ok(d)
}

/// Maximum-likelihood z_crit of a sample of redshifts (corrected closed form and the paper's
/// formula), with z_pos-max = z_crit x the law's factor, for both laws.
#[pyfunction]
#[pyo3(signature = (z, h0=None, h=None, msun=voronet::photometry::flux::MSUN_BJ))]
fn photometry_mle<'py>(
    py: Python<'py>,
    z: PyReadonlyArray1<'_, f64>,
    h0: Option<f64>,
    h: Option<f64>,
    msun: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let cosmo = cosmology(h0, h, msun)?;
    let zs = slice1("z", &z)?;
    let mut v = json!({ "n": zs.len() });
    for lf in &laws(&cosmo)? {
        let k = lf.key();
        let zc = mle::zcrit_mle(lf, zs).map_err(py_err)?;
        let zp = mle::zcrit_mle_paper(lf, zs).map_err(py_err)?;
        let fac = lf.zpos_factor().map_err(py_err)?;
        v[format!("z_crit_{k}")] = json!(zc);
        v[format!("z_pos_max_{k}")] = json!(zc * fac);
        v[format!("z_crit_{k}_paper")] = json!(zp);
        v[format!("z_pos_max_{k}_paper")] = json!(zp * fac);
    }
    json(py, &v)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(volume_statistics, m)?)?;
    m.add_function(wrap_pyfunction!(void_probabilities, m)?)?;
    m.add_function(wrap_pyfunction!(volume_law, m)?)?;
    m.add_function(wrap_pyfunction!(photometry_flux, m)?)?;
    m.add_function(wrap_pyfunction!(photometry_zmax, m)?)?;
    m.add_function(wrap_pyfunction!(photometry_nz, m)?)?;
    m.add_function(wrap_pyfunction!(photometry_mle, m)?)?;
    Ok(())
}
