//! The paper's simulated surveys: galaxies sampled on the faces of the network
//! ([`crate::sampling`]) under a radial law, with redshifts from their distances and apparent
//! magnitudes from the luminosity function ([`crate::photometry`]).
//!
//! - [`twodf`]: the 2dFGRS slices (Table 4, Figs. `voro_2df_cones`, `voro_2df_cones_sel`);
//! - [`allsky`]: an all-sky catalog such as RC3 or 2MRS, with and without the Zone of
//!   Avoidance, and its radio sub-sample (Table 5, Figs. `mix_rc3`, `noavoid_rc3`, `rc3_radio`);
//! - [`mock`]: a mock of a real redshift survey (its footprint, N(z) and total).
//!
//! The radial law is followed shell by shell: the distance range is cut into shells of equal
//! width in z, the number of galaxies of each shell is drawn from a multinomial law whose
//! probabilities are the law's exact mass in the shell (closed-form integrals of N(z) for a
//! luminosity function; the data's counts for a catalog), renormalised over the shells that
//! hold face area, and inside a shell the galaxies are uniform on the face area. The mass of
//! shells without faces (near the observer, where a thin slice meets no face) is reported.

pub mod allsky;
pub mod mock;
pub mod observer;
pub mod twodf;

use crate::catalog::{self, Axes, Catalog, Galaxy};
use crate::error::{Error, Result};
use crate::photometry::flux::{C_KMS, PhotometricSetup};
use crate::photometry::lf::Lf;
use crate::photometry::nz::band_counts_below;
use crate::sampling::FacePoint;

/// Distance per unit redshift of the network's units: r = scale z (Hubble law). The paper's
/// networks are in km/s (scale = c); Mpc/h has scale c / 100.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DistanceScale {
    /// Distance per unit z, in the network's units.
    pub per_z: f64,
    /// Name of the unit ("km/s", "Mpc/h", "Mpc").
    pub unit: &'static str,
}

impl DistanceScale {
    /// r = c z in km/s (the paper's networks).
    pub const KM_S: DistanceScale = DistanceScale {
        per_z: C_KMS,
        unit: "km/s",
    };
    /// r = c z / (100 km/s/Mpc) in Mpc/h (survey analyses).
    pub const MPC_H: DistanceScale = DistanceScale {
        per_z: C_KMS / 100.0,
        unit: "Mpc/h",
    };
}

/// Summary of a redshift sample: the columns of the paper's Tables 4 and 5.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ZStats {
    pub n: usize,
    pub z_min: f64,
    /// Centre of the fullest bin of width [`catalog::stats::Z_POS_MAX_BIN`] (0.002).
    pub z_pos_max: f64,
    pub z_ave: f64,
    pub z_median: f64,
    pub z_max: f64,
}

impl ZStats {
    /// The statistics of `zs` (finite values only); None when empty.
    pub fn of(zs: &[f64]) -> Option<ZStats> {
        let mut v: Vec<f64> = zs.iter().copied().filter(|z| z.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        Some(ZStats {
            n,
            z_min: v[0],
            z_pos_max: catalog::stats::z_pos_max(&v, catalog::stats::Z_POS_MAX_BIN)?,
            z_ave: v.iter().sum::<f64>() / n as f64,
            z_median: catalog::stats::quantile_sorted(&v, 0.5).unwrap_or(f64::NAN),
            z_max: v[n - 1],
        })
    }
}

/// `shells` equal shells in z over [z_lo, z_hi]: the z edges.
pub fn z_edges(z_lo: f64, z_hi: f64, shells: usize) -> Result<Vec<f64>> {
    if !(z_lo.is_finite() && z_hi.is_finite() && z_lo >= 0.0 && z_hi > z_lo) {
        return Err(Error::param(
            "z_max",
            format!("[{z_lo}, {z_hi}]"),
            "need finite 0 <= z_min < z_max",
        ));
    }
    if shells == 0 || shells > crate::sampling::MAX_SHELLS {
        return Err(Error::param(
            "shells",
            shells,
            format!("need 1 to {} shells", crate::sampling::MAX_SHELLS),
        ));
    }
    Ok((0..=shells)
        .map(|k| {
            if k == shells {
                z_hi
            } else {
                z_lo + (z_hi - z_lo) * k as f64 / shells as f64
            }
        })
        .collect())
}

/// The law's mass per shell for a luminosity function over a magnitude band: the exact
/// integral of N(z) over each shell (closed form, [`band_counts_below`]), per steradian.
pub(crate) fn lf_shell_mass(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    mags: (f64, f64),
    z: &[f64],
) -> Result<Vec<f64>> {
    let band = cosmo.band(mags.0, mags.1)?;
    let cum: Vec<f64> = z
        .iter()
        .map(|&zz| band_counts_below(lf, cosmo, &band, zz))
        .collect::<Result<_>>()?;
    Ok(cum.windows(2).map(|w| (w[1] - w[0]).max(0.0)).collect())
}

/// The data's counts per shell (values outside the edges are not counted).
pub fn histogram_mass(zs: &[f64], z: &[f64]) -> Vec<f64> {
    let mut m = vec![0.0; z.len() - 1];
    for &v in zs {
        if v.is_finite() && v >= z[0] && v <= z[z.len() - 1] {
            let k = z.partition_point(|&e| e <= v).clamp(1, z.len() - 1) - 1;
            m[k] += 1.0;
        }
    }
    m
}

/// The law's mass restricted to the shells that hold face area, and the fraction left out.
pub(crate) fn mass_on_faces(mass: &[f64], shell_area: &[f64]) -> (Vec<f64>, f64) {
    let total: f64 = mass.iter().sum();
    let kept: Vec<f64> = mass
        .iter()
        .zip(shell_area)
        .map(|(&m, &a)| if a > 0.0 { m } else { 0.0 })
        .collect();
    let lost = if total > 0.0 {
        1.0 - kept.iter().sum::<f64>() / total
    } else {
        0.0
    };
    (kept, lost)
}

/// A simulated galaxy.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SimGalaxy {
    /// Position relative to the observer, in the network's units.
    pub pos: [f64; 3],
    /// Redshift |pos| / scale.
    pub z: f64,
    /// Longitude and latitude of the direction in the box axes (deg; longitude in [0, 360)).
    pub lon: f64,
    pub lat: f64,
    /// Apparent magnitude (NaN when the simulation draws none).
    pub mag: f64,
    /// The face it lies on.
    pub face: u32,
}

impl SimGalaxy {
    /// A galaxy at a sampled face point.
    pub fn at(p: &FacePoint, observer: [f64; 3], scale: DistanceScale) -> SimGalaxy {
        let x = [0, 1, 2].map(|c| p.pos[c] - observer[c]);
        let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let (lon, lat) = catalog::coords::lon_lat(x);
        SimGalaxy {
            pos: x,
            z: r / scale.per_z,
            lon: lon.rem_euclid(360.0),
            lat,
            mag: f64::NAN,
            face: p.face,
        }
    }
}

/// A catalog of simulated galaxies, with the box axes read as `axes` (equatorial: longitude is
/// RA, latitude Dec; galactic: l, b). Positions are in Mpc (D = c z / H0 of `h0`), ids are
/// serial numbers, tag is the face index.
pub fn to_catalog(
    gals: &[SimGalaxy],
    source: &str,
    axes: Axes,
    h0: f64,
    band: Option<&str>,
    m_sun: f64,
) -> Result<Catalog> {
    let cosmology = catalog::Cosmology::with_h0(h0)?;
    let galaxies = gals
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let (ra, dec, l, b) = match axes {
                Axes::Equatorial => {
                    let (l, b) = catalog::coords::equatorial_to_galactic(g.lon, g.lat);
                    (g.lon, g.lat, l, b)
                }
                Axes::Galactic => {
                    let (ra, dec) = catalog::coords::galactic_to_equatorial(g.lon, g.lat);
                    (ra, dec, g.lon, g.lat)
                }
            };
            let d = cosmology.distance_mpc(g.z);
            let r = (g.pos[0] * g.pos[0] + g.pos[1] * g.pos[1] + g.pos[2] * g.pos[2]).sqrt();
            let pos = if r > 0.0 {
                Some(g.pos.map(|c| c / r * d))
            } else {
                None
            };
            let mag = g.mag.is_finite().then_some(g.mag);
            Galaxy {
                id: (i + 1).to_string(),
                ra,
                dec,
                l,
                b,
                z: Some(g.z),
                mag,
                flux: mag.map(|m| crate::photometry::flux::flux_of_magnitude(m, m_sun)),
                pos,
                weight: 1.0,
                tag: g.face as i64,
                flags: 0,
            }
        })
        .collect();
    Ok(Catalog {
        source: source.into(),
        format: "voronet-simulation".into(),
        band: band.map(str::to_string),
        m_sun,
        cosmology,
        observer: [0.0; 3],
        axes,
        galaxies,
        report: Default::default(),
    })
}

/// A deterministic random stream for item `k` of a run (chunks of galaxies, experiments).
pub(crate) fn stream(seed: u64, purpose: u64, k: u64) -> rand_pcg::Pcg64 {
    rand_pcg::Pcg64::new(
        ((seed as u128) << 64) | purpose as u128,
        ((k as u128) << 1) | 1,
    )
}

/// Draws apparent magnitudes for the galaxies from the LF conditional on their z and on the
/// band `mags`, in parallel over fixed chunks with one stream per chunk (thread-independent).
pub(crate) fn draw_magnitudes(
    gals: &mut [SimGalaxy],
    lf: &Lf,
    cosmo: &PhotometricSetup,
    mags: (f64, f64),
    seed: u64,
) -> Result<()> {
    use rand::Rng;
    use rayon::prelude::*;
    const CHUNK: usize = 4096;
    gals.par_chunks_mut(CHUNK)
        .enumerate()
        .try_for_each(|(k, chunk)| -> Result<()> {
            let mut rng = stream(seed, 0x6d61_6773, k as u64);
            for g in chunk {
                let (m, _) = crate::photometry::synthetic::draw_magnitude_given_z(
                    lf,
                    cosmo,
                    mags,
                    g.z,
                    rng.random::<f64>(),
                )?;
                g.mag = m;
            }
            Ok(())
        })
}
