//! The photometric test on a catalog: select a magnitude band, bin N(z) with sqrt(N) errors,
//! scale each theory curve to the same total, and report chi^2, the observed maximum, the MLE
//! maximum and the completeness boundary (the paper's Figs. maximum_flux, maximum_flux_2,
//! maximum_flux_all).

use super::flux::{FluxBand, PhotometricSetup};
use super::lf::Lf;
use super::malmquist::Completeness;
use super::mle::{zcrit_mle, zcrit_mle_paper};
use super::nz::band_counts;
use super::zmax::zpos_max_band;
use crate::error::{Error, Result};

/// One catalog entry: redshift and, when known, apparent magnitude.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Row {
    pub z: f64,
    pub mag: Option<f64>,
}

/// A histogram of redshifts on equal bins.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Histogram {
    pub edges: Vec<f64>,
    pub counts: Vec<u64>,
}

impl Histogram {
    /// Bins `zs` on `nbins` equal bins of [z_lo, z_hi] (values outside are ignored; z_hi is
    /// included in the last bin).
    pub fn new(zs: &[f64], z_lo: f64, z_hi: f64, nbins: usize) -> Result<Self> {
        crate::limits::classes("nbins", nbins)?;
        if !(z_lo >= 0.0 && z_lo < z_hi && z_hi.is_finite()) {
            return Err(Error::param(
                "z_lo",
                z_lo,
                format!("need 0 <= z_lo < z_hi = {z_hi}"),
            ));
        }
        if nbins == 0 {
            return Err(Error::param("bins", 0, "need at least one bin"));
        }
        let w = (z_hi - z_lo) / nbins as f64;
        let edges = (0..=nbins).map(|i| z_lo + w * i as f64).collect();
        let mut counts = vec![0u64; nbins];
        for &z in zs {
            if z >= z_lo && z <= z_hi {
                counts[(((z - z_lo) / w) as usize).min(nbins - 1)] += 1;
            }
        }
        Ok(Histogram { edges, counts })
    }

    /// Bin centres.
    pub fn centers(&self) -> Vec<f64> {
        self.edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
    }

    /// Total count.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// Centre of the most populated bin (the first one on ties).
    pub fn peak(&self) -> f64 {
        let mut best = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            if c > self.counts[best] {
                best = i;
            }
        }
        self.centers()[best]
    }
}

/// chi^2 of observed counts against expected ones with sigma^2 = N_obs (the paper's sqrt(N)
/// error bars); empty bins carry no error and are left out.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ChiSquare {
    pub chi2: f64,
    /// Bins used minus one (the normalisation is fixed by the total).
    pub dof: usize,
    pub reduced: f64,
}

/// chi^2 of `hist` against `expected` (same bins).
pub fn chi_square(hist: &Histogram, expected: &[f64]) -> Result<ChiSquare> {
    if expected.len() != hist.counts.len() {
        return Err(Error::Input(format!(
            "{} expected values for {} bins",
            expected.len(),
            hist.counts.len()
        )));
    }
    let mut chi2 = 0.0;
    let mut used = 0usize;
    for (&o, &e) in hist.counts.iter().zip(expected) {
        if o > 0 {
            let o = o as f64;
            chi2 += (o - e).powi(2) / o;
            used += 1;
        }
    }
    if used < 2 {
        return Err(Error::Input(format!(
            "chi^2 needs at least two non-empty bins, found {used}"
        )));
    }
    let dof = used - 1;
    Ok(ChiSquare {
        chi2,
        dof,
        reduced: chi2 / dof as f64,
    })
}

/// Expected counts per bin: exact bin integrals of the band's N(z), scaled so their sum is the
/// histogram's total.
pub fn expected_counts(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    band: &FluxBand,
    hist: &Histogram,
) -> Result<Vec<f64>> {
    let raw = hist
        .edges
        .windows(2)
        .map(|w| band_counts(lf, cosmo, band, w[0], w[1]))
        .collect::<Result<Vec<f64>>>()?;
    let sum: f64 = raw.iter().sum();
    let total = hist.total() as f64;
    Ok(raw.into_iter().map(|v| v * total / sum).collect())
}

/// What to test: the magnitude band, the redshift range and the number of bins.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BandSpec {
    pub mag_min: f64,
    pub mag_max: f64,
    pub z_lo: f64,
    pub z_hi: f64,
    pub bins: usize,
}

/// One law's side of the test.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LawResult {
    pub law: &'static str,
    pub expected: Vec<f64>,
    pub chi2: ChiSquare,
    /// Maximum of the band's theoretical N(z).
    pub z_pos_max_theory: f64,
    /// z_pos-max from the corrected MLE of z_crit.
    pub z_pos_max_mle: f64,
    /// z_pos-max from the paper's appendix-A MLE.
    pub z_pos_max_mle_paper: f64,
}

/// The outcome of the photometric test for one band.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BandTest {
    pub spec: BandSpec,
    pub flux: FluxBand,
    pub n: usize,
    pub hist: Histogram,
    pub z_pos_max_observed: f64,
    pub z_complete: f64,
    pub laws: Vec<LawResult>,
}

/// Runs the photometric test on catalog rows (rows without a magnitude cannot be selected and
/// are an error).
pub fn band_test(
    rows: &[Row],
    lfs: &[Lf],
    cosmo: &PhotometricSetup,
    spec: &BandSpec,
    completeness: &Completeness,
) -> Result<BandTest> {
    let flux = cosmo.band(spec.mag_min, spec.mag_max)?;
    let mut zs = Vec::new();
    for r in rows {
        let m = r.mag.ok_or_else(|| {
            Error::Input("the photometric test needs a magnitude for every row".into())
        })?;
        if m >= spec.mag_min && m <= spec.mag_max && r.z >= spec.z_lo && r.z <= spec.z_hi {
            zs.push(r.z);
        }
    }
    if zs.is_empty() {
        return Err(Error::Input(format!(
            "the band {} <= m <= {} with {} <= z <= {} is empty",
            spec.mag_min, spec.mag_max, spec.z_lo, spec.z_hi
        )));
    }
    let hist = Histogram::new(&zs, spec.z_lo, spec.z_hi, spec.bins)?;
    let mut laws = Vec::new();
    for lf in lfs {
        let expected = expected_counts(lf, cosmo, &flux, &hist)?;
        let factor = lf.zpos_factor()?;
        laws.push(LawResult {
            law: lf.key(),
            chi2: chi_square(&hist, &expected)?,
            expected,
            z_pos_max_theory: zpos_max_band(lf, cosmo, &flux)?,
            z_pos_max_mle: zcrit_mle(lf, &zs)? * factor,
            z_pos_max_mle_paper: zcrit_mle_paper(lf, &zs)? * factor,
        });
    }
    Ok(BandTest {
        spec: *spec,
        flux,
        n: zs.len(),
        z_pos_max_observed: hist.peak(),
        z_complete: completeness.z_complete(cosmo),
        hist,
        laws,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_and_chi_square_by_hand() {
        let h = Histogram::new(&[0.05, 0.15, 0.25, 0.3, 0.31], 0.0, 0.3, 3).unwrap();
        assert_eq!(h.counts, vec![1, 1, 2]); // 0.3 goes in the last bin, 0.31 is outside
        assert!((h.peak() - 0.25).abs() < 1e-12);
        // (1-2)^2/1 + (1-1)^2/1 + (2-1)^2/2 = 1.5 on 2 dof.
        let c = chi_square(&h, &[2.0, 1.0, 1.0]).unwrap();
        assert!((c.chi2 - 1.5).abs() < 1e-12 && c.dof == 2);
        assert!(chi_square(&h, &[1.0]).is_err());
        assert!(Histogram::new(&[], 0.3, 0.1, 3).is_err());
    }
}
