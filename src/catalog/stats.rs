//! What the catalog commands measure: counts, ranges and N(z) quantiles; counts versus galactic
//! latitude in strips with the isotropic expectation; the Zone-of-Avoidance deficit.

use super::{Catalog, ReadReport};
use crate::error::{Error, Result};

/// Counts, ranges and redshift quantiles of a catalog (`voronet catalog info`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub source: String,
    pub format: String,
    /// Rows in the catalog.
    pub rows: usize,
    /// Rows read from the file but not in the catalog (malformed + excluded).
    pub rejected: usize,
    pub report: ReadReport,
    /// Rows with a redshift.
    pub with_z: usize,
    pub z_min: Option<f64>,
    pub z_max: Option<f64>,
    pub z_median: Option<f64>,
    pub z_mean: Option<f64>,
    /// N(z) quantiles at 1, 5, 10, 25, 50, 75, 90, 95, 99 percent: (p, z_p).
    pub z_quantiles: Vec<(f64, f64)>,
    pub ra_range: Option<(f64, f64)>,
    pub dec_range: Option<(f64, f64)>,
    pub b_range: Option<(f64, f64)>,
    pub mag_range: Option<(f64, f64)>,
    /// Distances (Mpc) of z_min and z_max at the catalog's H0.
    pub d_min_mpc: Option<f64>,
    pub d_max_mpc: Option<f64>,
    pub h0_km_s_mpc: f64,
}

/// Quantile p in [0, 1] of sorted data, linear interpolation between order statistics
/// (the "type 7" rule of R and numpy's default).
pub(crate) fn quantile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() || !(0.0..=1.0).contains(&p) {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

fn range(it: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    it.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((a, b)) => Some((a.min(v), b.max(v))),
    })
}

impl Summary {
    /// Summarises a catalog.
    pub fn of(cat: &Catalog) -> Self {
        let mut zs: Vec<f64> = cat.galaxies.iter().filter_map(|g| g.z).collect();
        zs.sort_by(f64::total_cmp);
        let q = |p| quantile_sorted(&zs, p);
        let ps = [0.01, 0.05, 0.10, 0.25, 0.50, 0.75, 0.90, 0.95, 0.99];
        let z_min = zs.first().copied();
        let z_max = zs.last().copied();
        Summary {
            source: cat.source.clone(),
            format: cat.format.clone(),
            rows: cat.galaxies.len(),
            rejected: cat.report.rejected(),
            report: cat.report.clone(),
            with_z: zs.len(),
            z_min,
            z_max,
            z_median: q(0.5),
            z_mean: (!zs.is_empty()).then(|| zs.iter().sum::<f64>() / zs.len() as f64),
            z_quantiles: ps.iter().filter_map(|&p| q(p).map(|z| (p, z))).collect(),
            ra_range: range(cat.galaxies.iter().map(|g| g.ra)),
            dec_range: range(cat.galaxies.iter().map(|g| g.dec)),
            b_range: range(cat.galaxies.iter().map(|g| g.b)),
            mag_range: range(cat.galaxies.iter().filter_map(|g| g.mag)),
            d_min_mpc: z_min.map(|z| cat.cosmology.distance_mpc(z)),
            d_max_mpc: z_max.map(|z| cat.cosmology.distance_mpc(z)),
            h0_km_s_mpc: cat.cosmology.h0_km_s_mpc,
        }
    }
}

/// Solid angle (sr) of the strip 360 deg x [b1, b2] in galactic latitude:
/// 2 pi (sin b2 - sin b1). The paper's eq. (solid) writes the same with polar angles
/// theta = 90 - b: 2 pi (cos theta1 - cos theta2).
pub(crate) fn strip_solid_angle(b1_deg: f64, b2_deg: f64) -> f64 {
    2.0 * std::f64::consts::PI * (b2_deg.to_radians().sin() - b1_deg.to_radians().sin())
}

/// Bin width (in z) of the N(z) histogram whose fullest bin gives z_pos-max (Tables 4, 5).
pub const Z_POS_MAX_BIN: f64 = 0.002;

/// Centre of the fullest bin of width `bin` (bins start at 0; negative z fall in the first;
/// ties go to the lower bin).
///
/// ```
/// use voronet::catalog::stats::z_pos_max;
/// // Bins of 0.002 from 0: the fullest is [0.030, 0.032), centre 0.031; ties go to the lower bin.
/// assert_eq!(z_pos_max(&[0.0305, 0.0311, 0.0319, 0.020, 0.045], 0.002), Some(0.031));
/// assert_eq!(z_pos_max(&[0.0101, 0.0301], 0.002), Some(0.011));
/// assert_eq!(z_pos_max(&[], 0.002), None);
/// ```
pub fn z_pos_max(zs: &[f64], bin: f64) -> Option<f64> {
    if bin.is_nan() || bin <= 0.0 || zs.is_empty() {
        return None;
    }
    let top = zs
        .iter()
        .cloned()
        .filter(|z| z.is_finite())
        .fold(0.0, f64::max);
    let n = ((top / bin) as usize + 1).min(1 << 24);
    let mut h = vec![0usize; n];
    for &z in zs.iter().filter(|z| z.is_finite()) {
        h[((z.max(0.0) / bin) as usize).min(n - 1)] += 1;
    }
    let (i, _) = h
        .iter()
        .enumerate()
        .max_by_key(|&(i, c)| (*c, usize::MAX - i))?;
    Some((i as f64 + 0.5) * bin)
}

/// Counts versus galactic latitude in strips of 360 deg x delta_b, with two isotropic
/// expectations: the paper's N_i = M dOmega_i, M = max(F_i) / max(dOmega_i), and the
/// isotropic law normalised on the high-latitude sky |b| >= `norm_abs_b` (unaffected by the
/// Zone of Avoidance), N_i = N(|b| >= b0) dOmega_i / Omega(|b| >= b0).
#[derive(Debug, Clone, serde::Serialize)]
pub struct LatitudeHistogram {
    pub strip_deg: f64,
    /// Strip edges from -90 to 90 deg (len = strips + 1).
    pub edges: Vec<f64>,
    pub counts: Vec<usize>,
    pub solid_angle_sr: Vec<f64>,
    /// The paper's N_i = M dOmega_i.
    pub expected_paper: Vec<f64>,
    pub paper_m: f64,
    /// Isotropic expectation normalised on |b| >= norm_abs_b.
    pub expected_high_lat: Vec<f64>,
    pub norm_abs_b: f64,
    pub total: usize,
}

impl LatitudeHistogram {
    /// Builds the histogram of galactic latitudes `bs` (deg) in strips of `strip_deg`, which
    /// must divide 180 into a whole number of strips.
    pub fn new(bs: &[f64], strip_deg: f64, norm_abs_b: f64) -> Result<Self> {
        let (counts, n_hi) = Self::count(bs, strip_deg, norm_abs_b)?;
        Ok(Self::from_counts(
            strip_deg,
            norm_abs_b,
            counts,
            n_hi,
            bs.len(),
        ))
    }

    /// The counts of [`LatitudeHistogram::new`]: per strip, and of |b| >= `norm_abs_b`
    /// (integers: the counts of parts of a catalog add up to the whole catalog's).
    pub(crate) fn count(
        bs: &[f64],
        strip_deg: f64,
        norm_abs_b: f64,
    ) -> Result<(Vec<usize>, usize)> {
        let n = 180.0 / strip_deg;
        if !(strip_deg > 0.0 && (n - n.round()).abs() < 1e-9 && n.round() >= 2.0) {
            return Err(Error::param(
                "strip",
                strip_deg,
                "must divide 180 deg into at least two strips (e.g. 6)",
            ));
        }
        if !(0.0..90.0).contains(&norm_abs_b) {
            return Err(Error::param("norm_abs_b", norm_abs_b, "must be in [0, 90)"));
        }
        if n > crate::limits::MAX_STRIPS as f64 {
            return Err(Error::param(
                "strip",
                strip_deg,
                format!(
                    "{} strips: at most {} (docs/limits.md)",
                    n.round(),
                    crate::limits::MAX_STRIPS
                ),
            ));
        }
        let n = n.round() as usize;
        crate::limits::units("strips", n, crate::limits::BYTES_PER_STRIP)?;
        let mut counts = vec![0usize; n];
        for &b in bs {
            let i = (((b + 90.0) / strip_deg).floor() as isize).clamp(0, n as isize - 1);
            counts[i as usize] += 1;
        }
        let n_hi = bs.iter().filter(|b| b.abs() >= norm_abs_b).count();
        Ok((counts, n_hi))
    }

    /// The histogram of [`LatitudeHistogram::count`]'s counts (`strip_deg` and `norm_abs_b`
    /// checked there) of a catalog of `total` latitudes.
    pub(crate) fn from_counts(
        strip_deg: f64,
        norm_abs_b: f64,
        counts: Vec<usize>,
        n_hi: usize,
        total: usize,
    ) -> Self {
        let n = counts.len();
        let edges: Vec<f64> = (0..=n).map(|i| -90.0 + i as f64 * strip_deg).collect();
        let solid: Vec<f64> = edges
            .windows(2)
            .map(|w| strip_solid_angle(w[0], w[1]))
            .collect();
        let max_f = *counts.iter().max().unwrap_or(&0) as f64;
        let max_o = solid.iter().cloned().fold(0.0, f64::max);
        let paper_m = max_f / max_o;
        let n_hi = n_hi as f64;
        let omega_hi = 2.0 * strip_solid_angle(norm_abs_b, 90.0);
        LatitudeHistogram {
            strip_deg,
            expected_paper: solid.iter().map(|o| paper_m * o).collect(),
            paper_m,
            expected_high_lat: solid.iter().map(|o| n_hi * o / omega_hi).collect(),
            norm_abs_b,
            edges,
            counts,
            solid_angle_sr: solid,
            total,
        }
    }
}

/// The Zone-of-Avoidance deficit: galaxies observed at |b| < b_cut against the isotropic
/// expectation normalised on |b| >= norm_abs_b.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ZoneOfAvoidance {
    pub b_cut_deg: f64,
    pub norm_abs_b: f64,
    pub observed: usize,
    /// N(|b| >= b0) * Omega(|b| < b_cut) / Omega(|b| >= b0).
    pub expected: f64,
    /// 1 - observed / expected.
    pub deficit: f64,
    /// One-sigma error of the deficit from Poisson counts in both regions.
    pub deficit_sigma: f64,
    /// Fraction of the sky with |b| < b_cut, sin(b_cut).
    pub sky_fraction: f64,
    /// Fraction of the catalog found there.
    pub catalog_fraction: f64,
    /// Smallest |b| of any galaxy (deg): a sharp survey edge shows as a large value.
    pub min_abs_b: Option<f64>,
}

impl ZoneOfAvoidance {
    /// Measures the deficit for latitudes `bs` (deg).
    pub fn measure(bs: &[f64], b_cut: f64, norm_abs_b: f64) -> Result<Self> {
        if !(b_cut > 0.0 && b_cut <= norm_abs_b && norm_abs_b < 90.0) {
            return Err(Error::param(
                "b_cut",
                b_cut,
                format!("need 0 < b_cut <= norm_abs_b = {norm_abs_b} < 90"),
            ));
        }
        let obs = bs.iter().filter(|b| b.abs() < b_cut).count();
        let hi = bs.iter().filter(|b| b.abs() >= norm_abs_b).count();
        if hi == 0 {
            return Err(Error::Input(format!(
                "no galaxies at |b| >= {norm_abs_b} deg to normalise the isotropic expectation"
            )));
        }
        let ratio = strip_solid_angle(-b_cut, b_cut) / (2.0 * strip_solid_angle(norm_abs_b, 90.0));
        let expected = hi as f64 * ratio;
        let r = obs as f64 / expected;
        // Var(obs/exp) with independent Poisson obs and hi: r^2 (1/obs + 1/hi).
        let sigma = r * (1.0 / (obs.max(1) as f64) + 1.0 / hi as f64).sqrt();
        Ok(ZoneOfAvoidance {
            b_cut_deg: b_cut,
            norm_abs_b,
            observed: obs,
            expected,
            deficit: 1.0 - r,
            deficit_sigma: sigma,
            sky_fraction: b_cut.to_radians().sin(),
            catalog_fraction: obs as f64 / bs.len().max(1) as f64,
            min_abs_b: bs.iter().map(|b| b.abs()).min_by(f64::total_cmp),
        })
    }
}

/// Observed against isotropic counts in one band a <= |b| < c of galactic latitude.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BandRatio {
    pub abs_b_min: f64,
    pub abs_b_max: f64,
    pub observed: usize,
    /// N(|b| >= b0) * Omega(band) / Omega(|b| >= b0).
    pub expected: f64,
    /// observed / expected.
    pub ratio: f64,
}

/// The profile of observed/isotropic counts in bands of |b| between consecutive `edges`
/// (deg), normalised on |b| >= `norm_abs_b` like [`ZoneOfAvoidance`].
pub fn band_profile(bs: &[f64], edges: &[f64], norm_abs_b: f64) -> Result<Vec<BandRatio>> {
    let hi = bs.iter().filter(|b| b.abs() >= norm_abs_b).count() as f64;
    if hi == 0.0 {
        return Err(Error::Input(format!(
            "no galaxies at |b| >= {norm_abs_b} deg to normalise the isotropic expectation"
        )));
    }
    let omega_hi = 2.0 * strip_solid_angle(norm_abs_b, 90.0);
    edges
        .windows(2)
        .map(|w| {
            if !(0.0 <= w[0] && w[0] < w[1] && w[1] <= 90.0) {
                return Err(Error::param(
                    "band edges",
                    format!("{} .. {}", w[0], w[1]),
                    "need 0 <= a < c <= 90, increasing",
                ));
            }
            let observed = bs
                .iter()
                .filter(|b| (w[0]..w[1]).contains(&b.abs()))
                .count();
            let expected = hi * 2.0 * strip_solid_angle(w[0], w[1]) / omega_hi;
            Ok(BandRatio {
                abs_b_min: w[0],
                abs_b_max: w[1],
                observed,
                expected,
                ratio: observed as f64 / expected,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_cover_the_sphere() {
        // The 30 six-degree strips add to 4 pi sr (to rounding, 1e-12).
        let total: f64 = (0..30)
            .map(|i| strip_solid_angle(-90.0 + 6.0 * i as f64, -84.0 + 6.0 * i as f64))
            .sum();
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn isotropic_sample_has_no_deficit() {
        // sin(b) uniform on [-1, 1] is isotropic: a regular grid in sin(b) of 180,000 points has
        // counts per strip equal to N dOmega / 4 pi within one point per strip.
        let n = 180_000;
        let bs: Vec<f64> = (0..n)
            .map(|i| {
                (-1.0 + 2.0 * (i as f64 + 0.5) / n as f64)
                    .asin()
                    .to_degrees()
            })
            .collect();
        let h = LatitudeHistogram::new(&bs, 6.0, 20.0).unwrap();
        for (c, e) in h.counts.iter().zip(&h.expected_high_lat) {
            assert!((*c as f64 - e).abs() <= 1.5, "count {c} vs {e}");
        }
        let z = ZoneOfAvoidance::measure(&bs, 10.0, 20.0).unwrap();
        assert!(z.deficit.abs() < 1e-3, "deficit {}", z.deficit);
        // The paper's M is set by the largest strip (the equatorial ones): same law here.
        assert!((h.expected_paper[15] - h.counts[15] as f64).abs() < 1e-9);
    }

    #[test]
    fn empty_band_is_full_deficit_and_bad_strips_rejected() {
        let bs = [30.0, -45.0, 60.0, 25.0];
        let z = ZoneOfAvoidance::measure(&bs, 10.0, 20.0).unwrap();
        assert_eq!(z.observed, 0);
        assert!((z.deficit - 1.0).abs() < 1e-12);
        assert!(LatitudeHistogram::new(&bs, 7.0, 20.0).is_err());
        assert!(LatitudeHistogram::new(&bs, 0.0, 20.0).is_err());
        assert!(ZoneOfAvoidance::measure(&[0.0], 10.0, 20.0).is_err());
        assert_eq!(z.min_abs_b, Some(25.0));
        let p = band_profile(&bs, &[0.0, 10.0, 20.0, 90.0], 20.0).unwrap();
        assert_eq!(
            p.iter().map(|r| r.observed).collect::<Vec<_>>(),
            vec![0, 0, 4]
        );
        // All four galaxies are at |b| >= 20: the last band's ratio is exactly 1.
        assert!((p[2].ratio - 1.0).abs() < 1e-12);
        assert!(band_profile(&bs, &[10.0, 5.0], 20.0).is_err());
    }

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&v, 0.5), Some(2.5));
        assert_eq!(quantile_sorted(&v, 0.0), Some(1.0));
        assert_eq!(quantile_sorted(&v, 1.0), Some(4.0));
        assert_eq!(quantile_sorted(&[], 0.5), None);
    }
}
