//! The inputs of a correlation measurement assembled from files and options, so that the
//! command line (`voronet correlate`, `voronet paircount`) only parses flags: `x y z [w]` text
//! or FITS point tables, sky catalogs placed at comoving distances, randoms read from a file
//! or generated, jackknife labels, directions for angular counts, and the paper's thick-face
//! simulation. Errors about a flag's value are [`Error::Flag`] with the flag named.

use super::randoms::{Footprint, Radial, sky, to_cartesian_in, uniform_around};
use super::survey::{SkyPoints, ra_regions, regions_from_randoms, sky_regions};
use super::thick::{LocalParams, Method, local_analysis};
use crate::catalog::{self, Cosmology, Format, ReadOptions, fits};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Points and optional weights.
pub type Points = (Vec<[f64; 3]>, Option<Vec<f64>>);

/// An error whose message is printed as is (it names the flag or the file concerned).
fn flag(msg: String) -> Error {
    Error::Flag(msg)
}

/// Points `x y z [w]` of a text file (optional fourth column: weights) or of a FITS table
/// (X_MPC/Y_MPC/Z_MPC or X/Y/Z columns, optional WEIGHT). With `periodic = Some(L)` every
/// point must lie in [0, L]^3; the error names the file and line (FITS: row).
pub fn read_points(path: &Path, periodic: Option<f64>) -> Result<Points> {
    let (pts, w, lines) = if fits::is_fits_path(path) {
        let (p, w) = fits::read_points(path)?;
        let rows = (1..=p.len()).collect();
        (p, w, rows)
    } else {
        let text = crate::input::read_text(path)?;
        crate::seeds::parse_points_lines(&text, path, true)?
    };
    if let Some(l) = periodic {
        check_periodic(&pts, &lines, path, l)?;
    }
    Ok((pts, w))
}

/// Every point of `path` (at `lines`: text lines or FITS rows) in the periodic box
/// `[0, L]^3` of `--periodic L`; the first outside one is the error.
pub(crate) fn check_periodic(pts: &[[f64; 3]], lines: &[usize], path: &Path, l: f64) -> Result<()> {
    for (p, &ln) in pts.iter().zip(lines) {
        if let Some(d) = (0..3).find(|&d| !(p[d] >= 0.0 && p[d] <= l)) {
            let at = if fits::is_fits_path(path) {
                format!("{} row {ln}", path.display())
            } else {
                format!("{}:{ln}", path.display())
            };
            return Err(flag(format!(
                "{at}: point ({}, {}, {}) has {} = {} outside the periodic box [0, {}]^3 of \
                 --periodic {}",
                p[0],
                p[1],
                p[2],
                ["x", "y", "z"][d],
                p[d],
                l,
                l
            )));
        }
    }
    Ok(())
}

/// Replaces each point by its direction from the origin (a unit vector); `Err(i)` names the
/// first point at the origin (or not finite), which has none.
pub fn to_directions(v: &mut [[f64; 3]]) -> std::result::Result<(), usize> {
    for (i, p) in v.iter_mut().enumerate() {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if n.is_nan() || n <= 0.0 {
            return Err(i);
        }
        *p = p.map(|c| c / n);
    }
    Ok(())
}

/// The points of a `paircount` file: [`read_points`] without weights, as directions when
/// `directions` (angular counts).
pub fn read_pair_points(
    path: &Path,
    periodic: Option<f64>,
    directions: bool,
) -> Result<Vec<[f64; 3]>> {
    let mut v = read_points(path, periodic)?.0;
    if directions {
        pair_directions(&mut v, path, 0)?;
    }
    Ok(v)
}

/// The points of a `paircount` file as directions ([`to_directions`]); `first` is the index
/// in the file of `v[0]` (the error names the point's 1-based index in the file).
pub(crate) fn pair_directions(v: &mut [[f64; 3]], path: &Path, first: usize) -> Result<()> {
    to_directions(v).map_err(|i| {
        flag(format!(
            "{}: point {} is at the origin and has no direction",
            path.display(),
            first + i + 1
        ))
    })
}

/// Where the randoms come from: a number to generate, or a file.
#[derive(Debug, Clone, PartialEq)]
pub enum RandomsSource {
    Count(usize),
    File(PathBuf),
}

impl RandomsSource {
    /// `--randoms` as given: a count (`20000`, `1e6`) within the memory limit, else an existing
    /// file (`FILE.fits[HDU]` counts when FILE.fits exists).
    pub fn parse(s: &str) -> Result<RandomsSource> {
        match crate::limits::parse_count(s) {
            Ok(n) => Ok(RandomsSource::Count(crate::limits::size_mem(
                "--randoms",
                n,
                1,
                crate::limits::BYTES_PER_POINT,
                "random point",
                None,
            )?)),
            Err(why) => {
                let p = PathBuf::from(s);
                if fits::split_spec(&p).0.exists() {
                    Ok(RandomsSource::File(p))
                } else {
                    Err(flag(format!(
                        "invalid --randoms {s}: neither a count of randoms to generate ({why}) nor an existing file"
                    )))
                }
            }
        }
    }
}

/// What a measurement reads: the options of `voronet correlate` about its inputs, as given
/// (formats and laws are parsed only where they apply, as the command always did).
#[derive(Debug, Clone)]
pub struct InputSpec<'a> {
    pub data: &'a Path,
    /// `xyz` (Cartesian points) or a catalog format name.
    pub format: &'a str,
    /// A count of randoms to generate or a file ([`RandomsSource::parse`]).
    pub randoms: Option<&'a str>,
    /// Randoms file format (default: zcat-randoms for zcat data, else the data's format).
    pub randoms_format: Option<&'a str>,
    /// Radial law of catalog randoms: `nz` (the data's N(z)) or `z2` (p(z) ~ z^2).
    pub random_z: &'a str,
    pub periodic: Option<f64>,
    /// K jackknife regions (catalogs: equal-area sky cells; xyz: equal-random x slabs).
    pub jackknife: Option<usize>,
    /// Regions from the randoms file's own index column.
    pub jackknife_column: bool,
    pub h0: f64,
    pub omega_m: f64,
    /// Distances by D = c z / H0 instead of flat Lambda-CDM.
    pub hubble_law: bool,
    /// Angular counts: the points become directions.
    pub theta: bool,
    pub seed: u64,
}

/// The points of one measurement: data, randoms, weights and jackknife labels (data, randoms,
/// number of regions).
#[derive(Debug, Clone)]
pub struct Input {
    pub label: String,
    pub d: Vec<[f64; 3]>,
    pub dw: Option<Vec<f64>>,
    pub r: Option<Vec<[f64; 3]>>,
    pub rw: Option<Vec<f64>>,
    pub regions: Option<(Vec<u32>, Vec<u32>, usize)>,
}

/// The paper's thick-face simulation (`thick-exact`, `thick-grid` or `thick-pixels`) with
/// `galaxies` galaxies, and as many uniform randoms in its walled box.
pub fn simulated(sim: &str, galaxies: usize, seed: u64) -> Result<Input> {
    let method = match sim {
        "thick-exact" => Method::Exact,
        "thick-grid" => Method::Grid {
            pixels: crate::presets::THICK_FACE_PIXELS,
        },
        "thick-pixels" => Method::Pixels {
            pixels: crate::presets::THICK_FACE_PIXELS,
        },
        _ => {
            return Err(flag(format!(
                "invalid --simulate {sim:?}: expected thick-exact, thick-grid or thick-pixels"
            )));
        }
    };
    let mut p = LocalParams::paper(method, seed);
    p.galaxies = galaxies;
    let res = local_analysis(&p)?;
    let r = uniform_around(
        &res.galaxies,
        None,
        res.galaxies.len(),
        seed.wrapping_add(7),
    )?;
    Ok(Input {
        label: format!("simulation {sim}"),
        d: res.galaxies,
        dw: None,
        r: Some(r),
        rw: None,
        regions: None,
    })
}

/// The format of a catalog file: FITS when its name says so, else `given`.
fn catalog_format(path: &Path, given: Format) -> Format {
    if fits::is_fits_path(path) {
        Format::Fits
    } else {
        given
    }
}

fn read_sky(path: &Path, format: Format, cosmo: &Cosmology, need_z: bool) -> Result<SkyPoints> {
    let opts = ReadOptions {
        cosmology: *cosmo,
        ..ReadOptions::default()
    };
    Ok(SkyPoints::of(&catalog::read(path, format, &opts)?, need_z))
}

/// Reads and assembles the inputs of `spec`.
pub fn assemble(spec: &InputSpec) -> Result<Input> {
    let path = spec.data;
    let label = path.display().to_string();
    if spec.jackknife_column && spec.format == "xyz" {
        return Err(flag(
            "--jackknife-column needs a sky catalog whose randoms file has a region column (e.g. zcat randoms)".into(),
        ));
    }
    if spec.format == "xyz" {
        return assemble_xyz(spec, label);
    }
    let format = catalog_format(path, spec.format.parse()?);
    let cosmo = if spec.hubble_law {
        Cosmology::with_h0(spec.h0)?
    } else {
        Cosmology::flat_lcdm(spec.h0, spec.omega_m)?
    };
    let theta = spec.theta;
    let d = read_sky(path, format, &cosmo, !theta)?;
    if d.ra.len() < 2 {
        return Err(flag(format!(
            "{}: {} galaxies{}: the data need at least 2 (a catalog without redshifts can serve \
             only as --randoms, or with --theta)",
            path.display(),
            d.ra.len(),
            if theta {
                ""
            } else {
                " with a redshift (z > 0)"
            }
        )));
    }
    let dz: Vec<f64> = d.z.iter().copied().filter(|z| z.is_finite()).collect();
    let radial = || -> Result<Radial> {
        Ok(match spec.random_z {
            "nz" => Radial::nz_of(&dz, 100)?,
            "z2" => Radial::Z2 {
                z_min: dz.iter().cloned().fold(f64::INFINITY, f64::min),
                z_max: dz.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            },
            o => return Err(flag(format!("invalid --random-z {o:?}: expected nz or z2"))),
        })
    };
    let rs_spec = spec
        .randoms
        .ok_or_else(|| flag("catalog data need --randoms FILE or N".into()))?;
    let rsky: SkyPoints = match RandomsSource::parse(rs_spec)? {
        RandomsSource::Count(n) => {
            if spec.jackknife_column {
                return Err(flag(
                    "--jackknife-column needs a randoms file with a region column, not a number of randoms".into(),
                ));
            }
            let fp = Footprint {
                ra_min: d.ra.iter().cloned().fold(f64::INFINITY, f64::min),
                ra_max: d.ra.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                dec_min: d.dec.iter().cloned().fold(f64::INFINITY, f64::min),
                dec_max: d.dec.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            };
            let rad = if theta {
                Radial::Z2 {
                    z_min: 0.01,
                    z_max: 0.02,
                }
            } else {
                radial()?
            };
            let pts = sky(n, &fp, &rad, spec.seed)?;
            SkyPoints {
                pos: to_cartesian_in(&pts, &cosmo),
                w: vec![1.0; pts.len()],
                ra: pts.iter().map(|p| p.0).collect(),
                dec: pts.iter().map(|p| p.1).collect(),
                z: pts.iter().map(|p| p.2).collect(),
                tag: vec![0; pts.len()],
            }
        }
        RandomsSource::File(_) => {
            let rf: Format = match spec.randoms_format {
                Some(f) => f.parse()?,
                None if format == Format::Zcat => Format::ZcatRandoms,
                None => format,
            };
            let rf = catalog_format(Path::new(rs_spec), rf);
            let mut r = read_sky(Path::new(rs_spec), rf, &cosmo, false)?;
            if !theta {
                // Randoms without redshifts get them from the radial law.
                r.pos = r.place(&radial()?, &cosmo, spec.seed)?;
            }
            r
        }
    };
    let regions = if spec.jackknife_column {
        Some(regions_from_randoms(
            &d.directions(),
            &rsky.directions(),
            &rsky.tag,
        )?)
    } else {
        spec.jackknife
            .map(|k| sky_regions((&d.ra, &d.dec), (&rsky.ra, &rsky.dec), k).map(|(x, y)| (x, y, k)))
            .transpose()?
    };
    let (dpos, rpos) = if theta {
        (d.directions(), rsky.directions())
    } else {
        (d.pos.clone(), rsky.pos)
    };
    Ok(Input {
        label,
        d: dpos,
        dw: Some(d.w),
        r: Some(rpos),
        rw: None,
        regions,
    })
}

/// `x y z [w]` data with randoms from a file or uniform in the data's box, x-slab jackknife
/// regions holding equal numbers of randoms, directions for angular counts.
fn assemble_xyz(spec: &InputSpec, label: String) -> Result<Input> {
    let (mut d, dw) = read_points(spec.data, spec.periodic)?;
    let (mut r, rw) = match spec.randoms {
        None => (None, None),
        Some(s) => match RandomsSource::parse(s)? {
            RandomsSource::Count(n) => (
                Some(
                    uniform_around(&d, spec.periodic, n, spec.seed)
                        .map_err(|e| flag(format!("invalid --randoms {s}: {e}")))?,
                ),
                None,
            ),
            RandomsSource::File(f) => {
                let (r, w) = read_points(&f, spec.periodic)?;
                (Some(r), w)
            }
        },
    };
    let regions = match (spec.jackknife, &r) {
        (Some(k), Some(r)) => {
            let xd: Vec<f64> = d.iter().map(|p| p[0]).collect();
            let xr: Vec<f64> = r.iter().map(|p| p[0]).collect();
            let (x, y) = ra_regions(&xd, &xr, k)?;
            Some((x, y, k))
        }
        (Some(_), None) => return Err(flag("--jackknife needs --randoms".into())),
        _ => None,
    };
    if spec.theta {
        let origin = |_| flag("--theta: a point at the origin has no direction".into());
        to_directions(&mut d).map_err(origin)?;
        if let Some(r) = r.as_mut() {
            to_directions(r).map_err(origin)?;
        }
    }
    Ok(Input {
        label,
        d,
        dw,
        r,
        rw,
        regions,
    })
}
