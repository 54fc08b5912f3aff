//! The end-to-end measurement used by the CLI and the paper: counts DD (and DR, RR), the
//! estimator, errors and timing; plus helpers for sky catalogs (positions in Mpc/h, randoms
//! with the data's N(z), jackknife regions as equal-random RA slabs).

use super::estimators::{Estimator, Normalised, Totals, XiBin, xi};
use super::pairs::{Bins, Boundary, Config, PairCounts, Sample, count_auto, count_cross};
use crate::error::{Error, Result};

/// Counts, estimate and timing of one correlation measurement.
#[derive(Debug, Clone)]
pub struct Measurement {
    pub bins: Vec<XiBin>,
    pub dd: PairCounts,
    pub dr: Option<PairCounts>,
    /// RR counts (None when the analytic periodic RR was used).
    pub rr: Option<PairCounts>,
    /// Wall time of the pair counts.
    pub elapsed_s: f64,
    /// Pairs in range counted (DD + DR + RR) per second of counting.
    pub pairs_per_s: f64,
    pub regions: usize,
}

/// Measures xi with `est`. Without randoms the box must be periodic: RR (and DR) are then the
/// exact expectations of uniform points (shell volume / box volume), and LS equals natural.
pub fn measure(
    est: Estimator,
    data: &Sample,
    randoms: Option<&Sample>,
    bins: &Bins,
    cfg: &Config,
) -> Result<Measurement> {
    let t0 = std::time::Instant::now();
    let dd = count_auto(data, bins, cfg)?;
    let (dr, rr) = match randoms {
        Some(r) => {
            let dr = if est == Estimator::LandySzalay {
                Some(count_cross(data, r, bins, cfg)?)
            } else {
                None
            };
            (dr, Some(count_auto(r, bins, cfg)?))
        }
        None => (None, None),
    };
    let elapsed_s = t0.elapsed().as_secs_f64();
    let regions = [Some(&dd), dr.as_ref(), rr.as_ref()]
        .into_iter()
        .flatten()
        .map(|c| c.regions)
        .max()
        .unwrap_or(0);
    let td = Totals::of(data, regions);
    let nd = Normalised::auto(&dd, &td);
    let out = match (randoms, &rr) {
        (Some(r), Some(rrc)) => {
            let tr = Totals::of(r, regions);
            let nr = Normalised::auto(rrc, &tr);
            let ndr = dr.as_ref().map(|c| Normalised::cross(c, &td, &tr));
            xi(est, bins, &nd, ndr.as_ref(), &nr, &dd.counts)?
        }
        _ => {
            let Boundary::Periodic(l) = cfg.boundary else {
                return Err(Error::param(
                    "randoms",
                    "none",
                    "a walled sample needs randoms (analytic RR only in a periodic box)",
                ));
            };
            let nr = Normalised::analytic_rr(bins, data.pos.len(), l * l * l);
            xi(Estimator::Natural, bins, &nd, None, &nr, &dd.counts)?
        }
    };
    let total =
        dd.total() + dr.as_ref().map_or(0, |c| c.total()) + rr.as_ref().map_or(0, |c| c.total());
    Ok(Measurement {
        bins: out,
        dd,
        dr,
        rr,
        elapsed_s,
        pairs_per_s: total as f64 / elapsed_s.max(1e-12),
        regions,
    })
}

/// Jackknife labels: `k` slabs of RA with equal numbers of randoms (quantiles of the randoms'
/// RA), applied to data and randoms. Returns (data labels, random labels).
pub fn ra_regions(ra_data: &[f64], ra_randoms: &[f64], k: usize) -> Result<(Vec<u32>, Vec<u32>)> {
    if k < 2 || ra_randoms.len() < k {
        return Err(Error::param(
            "jackknife",
            k,
            format!(
                "need 2 <= regions <= number of randoms ({})",
                ra_randoms.len()
            ),
        ));
    }
    let mut s = ra_randoms.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let cuts: Vec<f64> = (1..k).map(|j| s[j * s.len() / k]).collect();
    let label = |ra: &f64| cuts.partition_point(|c| c <= ra) as u32;
    Ok((
        ra_data.iter().map(label).collect(),
        ra_randoms.iter().map(label).collect(),
    ))
}

/// The points of a sky catalog: positions (from the catalog's cosmology), weights, RA, Dec, z.
#[derive(Debug, Clone, Default)]
pub struct SkyPoints {
    pub pos: Vec<[f64; 3]>,
    pub w: Vec<f64>,
    pub ra: Vec<f64>,
    pub dec: Vec<f64>,
    /// NaN where the catalog has no redshift (random catalogs).
    pub z: Vec<f64>,
}

impl SkyPoints {
    /// Galaxies of `cat`; with `need_z`, only those with a Cartesian position (z > 0).
    pub fn of(cat: &crate::catalog::Catalog, need_z: bool) -> SkyPoints {
        let mut s = SkyPoints::default();
        for g in cat.galaxies.iter().filter(|g| !need_z || g.pos.is_some()) {
            s.pos.push(g.pos.unwrap_or([f64::NAN; 3]));
            s.w.push(g.weight);
            s.ra.push(g.ra);
            s.dec.push(g.dec);
            s.z.push(g.z.unwrap_or(f64::NAN));
        }
        s
    }

    /// Positions at distance `per_z` * z, drawing missing redshifts from `radial` (randoms
    /// given as directions only take the data's N(z) this way).
    pub fn place(
        &self,
        radial: &super::randoms::Radial,
        per_z: f64,
        seed: u64,
    ) -> Result<Vec<[f64; 3]>> {
        let zs = radial.sample(self.ra.len(), seed)?;
        let pts: Vec<(f64, f64, f64)> = (0..self.ra.len())
            .map(|i| {
                (
                    self.ra[i],
                    self.dec[i],
                    if self.z[i].is_finite() {
                        self.z[i]
                    } else {
                        zs[i]
                    },
                )
            })
            .collect();
        Ok(super::randoms::to_cartesian(&pts, per_z))
    }
}
