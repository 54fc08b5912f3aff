//! The face sampler, the simulated catalogs (2dFGRS, all-sky, survey mock) and catalog reading.

use crate::convert::{arr1, arr2, json, py_err, run, slice1, to_py, value_err};
use crate::tess::PyTessellation;
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use voronet::presets::NetworkPreset;
use voronet::sampling::{AreaTable, FacePoint, Region, Shell, Thickness};
use voronet::surveys::{SimGalaxy, allsky, mock, twodf};
use voronet::tessellate::{Options, Tessellation};

/// Galaxies as columns: x, y, z (relative to the observer), redshift, lon, lat, mag, face.
fn galaxy_columns<'py>(py: Python<'py>, g: &[SimGalaxy]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("x", arr1(py, g.iter().map(|g| g.pos[0]).collect()))?;
    d.set_item("y", arr1(py, g.iter().map(|g| g.pos[1]).collect()))?;
    d.set_item("z", arr1(py, g.iter().map(|g| g.pos[2]).collect()))?;
    d.set_item("redshift", arr1(py, g.iter().map(|g| g.z).collect()))?;
    d.set_item("lon", arr1(py, g.iter().map(|g| g.lon).collect()))?;
    d.set_item("lat", arr1(py, g.iter().map(|g| g.lat).collect()))?;
    d.set_item("mag", arr1(py, g.iter().map(|g| g.mag).collect()))?;
    d.set_item("face", arr1(py, g.iter().map(|g| g.face).collect()))?;
    Ok(d)
}

fn point_columns<'py>(py: Python<'py>, p: &[FacePoint]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("pos", arr2(py, p.iter().map(|p| p.pos).collect())?)?;
    d.set_item("face", arr1(py, p.iter().map(|p| p.face).collect()))?;
    d.set_item("image", arr2(py, p.iter().map(|p| p.image).collect())?)?;
    d.set_item("shell", arr1(py, p.iter().map(|p| p.shell).collect()))?;
    d.set_item("offset", arr1(py, p.iter().map(|p| p.offset).collect()))?;
    Ok(d)
}

/// Points uniform on the faces: on every interior face of the network, or (with r_max) on the
/// faces inside the shell r_min <= |x - observer| <= r_max; thick faces with sigma.
#[pyfunction]
#[pyo3(signature = (tess, n, seed=1, sigma=None, observer=None, r_min=0.0, r_max=None, threads=None))]
#[allow(clippy::too_many_arguments)]
fn sample_faces<'py>(
    py: Python<'py>,
    tess: &PyTessellation,
    n: usize,
    seed: u64,
    sigma: Option<f64>,
    observer: Option<[f64; 3]>,
    r_min: f64,
    r_max: Option<f64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = tess.tessellation()?;
    // The library's point and the numpy columns made of it, within the memory budget.
    let bytes = 2 * std::mem::size_of::<FacePoint>() as u64;
    voronet::limits::size_mem("n", n, 0, bytes, "face point", None).map_err(py_err)?;
    let thickness = sigma.map(Thickness::new).transpose().map_err(py_err)?;
    let (region, edges) = match r_max {
        None => (Region::Network, Vec::new()),
        Some(r_max) => {
            let observer = crate::tess::observer_or_centre(t, observer);
            (
                Region::Sky {
                    shell: Shell {
                        observer,
                        r_min,
                        r_max,
                    },
                    mask: None,
                },
                vec![r_min, r_max],
            )
        }
    };
    let pts = run(py, threads, || {
        let table = AreaTable::new(t, region, &edges)?;
        table.sample(t, &[n], &|_, _| 1.0, thickness, seed)
    })?;
    point_columns(py, &pts)
}

/// The walled network of a simulation about the observer at the origin, as `voronet simulate`
/// builds it (`--seeds --side --amplify --seed`).
fn network(
    seeds: usize,
    side: f64,
    amplify: f64,
    seed: u64,
) -> voronet::Result<(Tessellation, f64)> {
    let p = NetworkPreset {
        seeds,
        side,
        amplify,
    };
    let domain = p.seeded_box()?;
    let pts = voronet::seeds::try_poisson(p.seeds, &domain, seed)?;
    let t0 = std::time::Instant::now();
    let t = Tessellation::new(&domain, &pts, &Options::default())?;
    Ok((t, t0.elapsed().as_secs_f64()))
}

fn preset(seeds: usize, side: f64, amplify: f64) -> PyResult<NetworkPreset> {
    voronet::limits::network_seeds(seeds).map_err(py_err)?;
    voronet::limits::side("--side", side).map_err(py_err)?;
    voronet::limits::amplify(amplify).map_err(py_err)?;
    let p = NetworkPreset {
        seeds,
        side,
        amplify,
    };
    p.validate().map_err(py_err)?;
    Ok(p)
}

/// `voronet simulate 2dfgrs`: the paper's two slices on the faces (on `tess` about `observer`
/// when given, else on the paper's network built from `seeds`, `side`, `amplify`, `seed`).
#[pyfunction]
#[pyo3(signature = (tess=None, observer=None, seeds=137_998, side=131_908.0, amplify=1.2, seed=1,
    galaxies=62_563, mag_min=13.34, mag_max=16.94, band_min=15.02, band_max=15.31, z_min=0.001,
    z_max=0.2, alpha=3.0, strip_width=75.0, shells=200, sigma=None, threads=None))]
#[allow(clippy::too_many_arguments)]
fn simulate_2dfgrs<'py>(
    py: Python<'py>,
    tess: Option<&PyTessellation>,
    observer: Option<[f64; 3]>,
    seeds: usize,
    side: f64,
    amplify: f64,
    seed: u64,
    galaxies: usize,
    mag_min: f64,
    mag_max: f64,
    band_min: f64,
    band_max: f64,
    z_min: f64,
    z_max: f64,
    alpha: f64,
    strip_width: f64,
    shells: usize,
    sigma: Option<f64>,
    threads: Option<usize>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mut p = twodf::TwoDfParams::paper(seed).map_err(py_err)?;
    p.galaxies = galaxies;
    p.catalog_mags = (mag_min, mag_max);
    p.band_mags = (band_min, band_max);
    p.z_min = z_min;
    p.z_max = z_max;
    p.alpha_deg = alpha;
    p.strip_width_deg = strip_width;
    p.shells = shells;
    voronet::limits::simulation(galaxies, shells).map_err(py_err)?;
    p.thickness = sigma.map(Thickness::new).transpose().map_err(py_err)?;
    let (r, net_s) = match tess {
        Some(pt) => {
            let t = pt.tessellation()?;
            let obs = crate::tess::observer_or_centre(t, observer);
            (run(py, threads, || twodf::simulate(t, obs, &p))?, None)
        }
        None => {
            let preset = preset(seeds, side, amplify)?;
            // Negated so that a NaN z_max fails the check (the CLI's test, its message).
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(z_max * p.scale.per_z <= 0.5 * preset.side * preset.amplify) {
                return Err(value_err(format!(
                    "invalid --z-max {}: the slices reach r = c z = {} km/s, beyond the network's half side {} km/s",
                    z_max,
                    z_max * p.scale.per_z,
                    0.5 * preset.side * preset.amplify
                )));
            }
            twodf::slices(&p, [0.0; 3]).map_err(py_err)?;
            let (r, s) = run(py, threads, || {
                let (t, s) = network(seeds, side, amplify, seed)?;
                Ok((twodf::simulate(&t, [0.0; 3], &p)?, s))
            })?;
            (r, Some(s))
        }
    };
    let mut summary = voronet::paper::surveys::twodf_json(&r);
    if let Some(s) = net_s {
        summary["network_s"] = s.into();
    }
    let band: Vec<i64> = r.band.iter().map(|&i| i as i64).collect();
    Ok((
        galaxy_columns(py, &r.galaxies)?,
        arr1(py, band),
        json(py, &summary)?,
    ))
}

/// `voronet simulate allsky`: a catalog like the one given by its redshifts and galactic
/// latitudes (deg), with and without the Zone of Avoidance, and its radio sub-sample.
#[pyfunction]
#[pyo3(signature = (like_z, like_b, z_max=None, seeds=137_998, side=131_908.0, amplify=1.2,
    seed=1, shells=100, strip=6.0, p_radio=0.09, threads=None))]
#[allow(clippy::too_many_arguments)]
fn simulate_allsky<'py>(
    py: Python<'py>,
    like_z: PyReadonlyArray1<'_, f64>,
    like_b: PyReadonlyArray1<'_, f64>,
    z_max: Option<f64>,
    seeds: usize,
    side: f64,
    amplify: f64,
    seed: u64,
    shells: usize,
    strip: f64,
    p_radio: f64,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    if !(p_radio.is_finite() && (0.0..=1.0).contains(&p_radio)) {
        return Err(value_err(format!(
            "invalid --p-radio {p_radio}: a probability in [0, 1]"
        )));
    }
    voronet::limits::simulation(1, shells).map_err(py_err)?;
    let (zs, bs) = (slice1("like_z", &like_z)?, slice1("like_b", &like_b)?);
    if zs.len() != bs.len() {
        return Err(value_err(format!(
            "invalid like_b: {} latitudes for {} redshifts",
            bs.len(),
            zs.len()
        )));
    }
    let (zs, bs): (Vec<f64>, Vec<f64>) = zs
        .iter()
        .zip(bs)
        .filter(|(z, _)| **z > 0.0 && z.is_finite())
        .map(|(z, b)| (*z, *b))
        .unzip();
    if zs.len() < 2 {
        return Err(value_err(format!(
            "{} galaxies with a redshift (z > 0): --like needs a catalog with redshifts (at least 2)",
            zs.len()
        )));
    }
    let data_max = zs.iter().cloned().fold(0.0, f64::max);
    let z_top = z_max.unwrap_or(data_max);
    let preset = preset(seeds, side, amplify)?;
    let limit = 0.5 * preset.side * preset.amplify / voronet::photometry::flux::C_KMS;
    if !(z_top.is_finite() && z_top > 0.0 && z_top <= limit) {
        return Err(value_err(format!(
            "invalid z_max {z_top}{}: must be in (0, {limit}], where c z reaches the network's half side {} km/s (enlarge --side)",
            if z_max.is_none() {
                " (the catalog's largest z)"
            } else {
                ""
            },
            0.5 * preset.side * preset.amplify
        )));
    }
    let mut p = allsky::AllskyParams::paper(z_top, seed);
    p.shells = shells;
    p.strip_deg = strip;
    p.p_radio = p_radio;
    let (r, net_s) = run(py, threads, || {
        let (t, s) = network(seeds, side, amplify, seed)?;
        Ok((allsky::simulate(&t, [0.0; 3], &zs, &bs, &p)?, s))
    })?;
    let mut summary = voronet::paper::surveys::allsky_json(&r);
    summary["network_s"] = net_s.into();
    let d = PyDict::new(py);
    d.set_item("mix", galaxy_columns(py, &r.mix)?)?;
    d.set_item("noavoid", galaxy_columns(py, &r.noavoid)?)?;
    d.set_item(
        "radio",
        arr1(py, r.radio.iter().map(|&i| i as i64).collect()),
    )?;
    d.set_item("summary", json(py, &summary)?)?;
    Ok(d)
}

/// `voronet simulate survey`: a mock of a redshift survey (its redshifts and the RA, Dec in deg
/// of randoms tracing its footprint) on the faces of a network of cells of mean diameter
/// `cell_diameter` (Mpc/h).
#[pyfunction]
#[pyo3(signature = (z, footprint_ra, footprint_dec, cell_diameter=mock::PAPER_CELL_DIAMETER,
    sigma=None, shell_dz=0.001, mask_rows=114, mask_min_randoms=1, edge_completeness=true,
    seed=1, threads=None))]
#[allow(clippy::too_many_arguments)]
fn simulate_survey<'py>(
    py: Python<'py>,
    z: PyReadonlyArray1<'_, f64>,
    footprint_ra: PyReadonlyArray1<'_, f64>,
    footprint_dec: PyReadonlyArray1<'_, f64>,
    cell_diameter: f64,
    sigma: Option<f64>,
    shell_dz: f64,
    mask_rows: usize,
    mask_min_randoms: usize,
    edge_completeness: bool,
    seed: u64,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let zs = slice1("z", &z)?;
    let (ra, dec) = (
        slice1("footprint_ra", &footprint_ra)?,
        slice1("footprint_dec", &footprint_dec)?,
    );
    if ra.len() != dec.len() {
        return Err(value_err(format!(
            "invalid footprint_dec: {} declinations for {} right ascensions",
            dec.len(),
            ra.len()
        )));
    }
    let dirs: Vec<(f64, f64)> = ra.iter().zip(dec).map(|(a, d)| (*a, *d)).collect();
    let params = mock::MockParams {
        cell_diameter,
        thickness: sigma.map(Thickness::new).transpose().map_err(py_err)?,
        shell_dz,
        mask_rows,
        mask_min_randoms,
        edge_completeness,
        ..mock::MockParams::new(seed)
    };
    let m = run(py, threads, || mock::simulate(zs, &dirs, &params))?;
    let d = PyDict::new(py);
    d.set_item("galaxies", galaxy_columns(py, &m.galaxies)?)?;
    d.set_item("summary", to_py(py, &m)?)?;
    Ok(d)
}

/// Reads a galaxy catalog (`voronet catalog` formats): columns ra, dec, l, b, z (NaN when
/// missing), mag (NaN when missing), weight; and the catalog's metadata.
#[pyfunction]
#[pyo3(signature = (path, format, skip_bad=false))]
fn read_catalog<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    format: &str,
    skip_bad: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use voronet::catalog::{self, Format, ReadOptions};
    let format: Format = format.parse().map_err(|e: voronet::Error| py_err(e))?;
    let opts = ReadOptions {
        skip_bad,
        ..ReadOptions::default()
    };
    let cat = run(py, None, || catalog::read(&path, format, &opts))?;
    let g = &cat.galaxies;
    let d = PyDict::new(py);
    d.set_item("ra", arr1(py, g.iter().map(|g| g.ra).collect()))?;
    d.set_item("dec", arr1(py, g.iter().map(|g| g.dec).collect()))?;
    d.set_item("l", arr1(py, g.iter().map(|g| g.l).collect()))?;
    d.set_item("b", arr1(py, g.iter().map(|g| g.b).collect()))?;
    d.set_item(
        "z",
        arr1(py, g.iter().map(|g| g.z.unwrap_or(f64::NAN)).collect()),
    )?;
    d.set_item(
        "mag",
        arr1(py, g.iter().map(|g| g.mag.unwrap_or(f64::NAN)).collect()),
    )?;
    d.set_item("weight", arr1(py, g.iter().map(|g| g.weight).collect()))?;
    d.set_item("source", &cat.source)?;
    d.set_item("format", &cat.format)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sample_faces, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_2dfgrs, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_allsky, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_survey, m)?)?;
    m.add_function(wrap_pyfunction!(read_catalog, m)?)?;
    Ok(())
}
