//! Maximum-likelihood estimates of z_crit (and so z_pos-max) from a sample of redshifts.
//!
//! For galaxies of one flux the redshift density is p(z | z_crit) ∝ z^4 phi(z^2 / z_crit^2).
//! Normalised, p(z | z_crit) = 2 z^4 phi(z^2/z_crit^2) / (z_crit^5 m), m = int x^(3/2) phi(x) dx,
//! so x = z^2 / z_crit^2 has density x^(3/2) phi(x) / m: Gamma(alpha + 5/2) for Schechter and,
//! for M-L, u = x^(1/a) is Gamma(c + 3a/2). Setting d ln L / d z_crit = 0 gives
//! - Schechter: z_crit = sqrt(sum z_i^2 / (n (alpha + 5/2)));
//! - M-L: z_crit = (sum z_i^(2/a) / (n (c + 3a/2)))^(a/2).
//!
//! The paper's appendix A keeps only z_crit^(-2 alpha) (resp. z_crit^(-2(c-a)/a)) of the
//! normalisation and obtains sqrt(sum z^2 / (n |alpha|)) and (sum z^(2/a) / (n |c - a|))^(a/2)
//! (eq. massimoschecherlike); those are the `_paper` functions here.

use super::flux::{FluxBand, PhotometricSetup, check_z};
use super::lf::Lf;
use super::nz::{band_counts, band_nz, z_crit};
use super::zmax::zpos_max_band;
use crate::error::{Error, Result};
use crate::numeric::golden_max;

fn check_sample(zs: &[f64]) -> Result<()> {
    if zs.is_empty() {
        return Err(Error::Input("the redshift sample is empty".into()));
    }
    zs.iter().try_for_each(|&z| check_z(z))
}

/// Corrected closed-form MLE of z_crit (from the normalised p(z | z_crit)).
pub fn zcrit_mle(lf: &Lf, zs: &[f64]) -> Result<f64> {
    check_sample(zs)?;
    let n = zs.len() as f64;
    match lf {
        Lf::Schechter(s) => {
            let k = s.alpha + 2.5;
            if !(k > 0.0) {
                return Err(Error::param(
                    "alpha",
                    s.alpha,
                    "p(z) is normalisable only for alpha > -5/2",
                ));
            }
            Ok((zs.iter().map(|z| z * z).sum::<f64>() / (n * k)).sqrt())
        }
        Lf::Ml(m) => {
            let k = m.c + 1.5 * m.a;
            let sum: f64 = zs.iter().map(|z| z.powf(2.0 / m.a)).sum();
            Ok((sum / (n * k)).powf(m.a / 2.0))
        }
    }
}

/// The paper's appendix-A estimator of z_crit (drops the z_crit dependence of the
/// normalisation; biased, see [`mle_ratio`]).
pub fn zcrit_mle_paper(lf: &Lf, zs: &[f64]) -> Result<f64> {
    check_sample(zs)?;
    let n = zs.len() as f64;
    match lf {
        Lf::Schechter(s) => {
            if s.alpha == 0.0 {
                return Err(Error::param(
                    "alpha",
                    0.0,
                    "the paper's MLE divides by |alpha|",
                ));
            }
            Ok((zs.iter().map(|z| z * z).sum::<f64>() / (n * s.alpha.abs())).sqrt())
        }
        Lf::Ml(m) => {
            if m.c == m.a {
                return Err(Error::param("c", m.c, "the paper's MLE divides by |c - a|"));
            }
            let sum: f64 = zs.iter().map(|z| z.powf(2.0 / m.a)).sum();
            Ok((sum / (n * (m.c - m.a).abs())).powf(m.a / 2.0))
        }
    }
}

/// Ratio corrected / paper of the two estimators (the same for every sample):
/// sqrt(|alpha| / (alpha + 5/2)) for Schechter, (|c - a| / (c + 3a/2))^(a/2) for M-L.
pub fn mle_ratio(lf: &Lf) -> Result<f64> {
    let one = [1.0];
    Ok(zcrit_mle(lf, &one)? / zcrit_mle_paper(lf, &one)?)
}

/// Normalised log-likelihood sum ln p(z_i | z_crit) of a single-flux sample.
pub fn log_likelihood(lf: &Lf, zs: &[f64], zc: f64) -> Result<f64> {
    check_sample(zs)?;
    check_z(zc)?;
    let ln_norm = (2.0 / lf.shape_moment(1.5)?).ln() - 5.0 * zc.ln();
    Ok(zs
        .iter()
        .map(|&z| ln_norm + 4.0 * z.ln() + lf.shape((z / zc).powi(2)).ln())
        .sum())
}

/// MLE of z_crit by direct numerical maximisation of [`log_likelihood`] (golden section in
/// ln z_crit): the check of the closed forms.
pub fn zcrit_mle_numeric(lf: &Lf, zs: &[f64]) -> Result<f64> {
    let guess = zcrit_mle(lf, zs)?.ln();
    let mut err = None;
    let best = golden_max(
        |u| match log_likelihood(lf, zs, u.exp()) {
            Ok(v) => v,
            Err(e) => {
                err = Some(e);
                f64::NEG_INFINITY
            }
        },
        guess - 3.0,
        guess + 3.0,
        1e-12,
    );
    match err {
        Some(e) => Err(e),
        None => Ok(best.exp()),
    }
}

/// Estimate of the band model: the L* (expressed as z_crit at f_min) that maximises the
/// likelihood of p(z) = N_band(z) / int_{z_lo}^{z_hi} N_band over the sample, with the shape
/// of the luminosity function held fixed. Returns (z_crit at f_min, z_pos-max of the band).
pub fn band_mle(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    band: &FluxBand,
    zs: &[f64],
    z_range: (f64, f64),
) -> Result<(f64, f64)> {
    check_sample(zs)?;
    if band.f_max <= band.f_min {
        return Err(Error::param(
            "f_max",
            band.f_max,
            "the band MLE needs f_max > f_min (use the single-flux MLE otherwise)",
        ));
    }
    if let Some(&z) = zs.iter().find(|&&z| z < z_range.0 || z > z_range.1) {
        return Err(Error::param(
            "z",
            z,
            "a redshift lies outside the fitted range",
        ));
    }
    let zc0 = z_crit(lf, cosmo, band.f_min)?;
    let scaled = |u: f64| with_zcrit(lf, zc0, u.exp());
    let loglik = |u: f64| -> Result<f64> {
        let l = scaled(u);
        let norm = band_counts(&l, cosmo, band, z_range.0, z_range.1)?;
        let mut sum = 0.0;
        for &z in zs {
            sum += (band_nz(&l, cosmo, band, z)? / norm).ln();
        }
        Ok(sum)
    };
    let guess = zcrit_mle(lf, zs)?.ln();
    let mut err = None;
    let best = golden_max(
        |u| match loglik(u) {
            Ok(v) if v.is_finite() => v,
            Ok(_) => f64::NEG_INFINITY,
            Err(e) => {
                err = Some(e);
                f64::NEG_INFINITY
            }
        },
        guess - 2.0,
        guess + 2.0,
        1e-10,
    );
    if let Some(e) = err {
        return Err(e);
    }
    let zc = best.exp();
    Ok((zc, zpos_max_band(&scaled(best), cosmo, band)?))
}

/// The same law with L* rescaled so that z_crit(f_min) becomes `zc` (z_crit ∝ sqrt(L*)).
fn with_zcrit(lf: &Lf, zc_now: f64, zc: f64) -> Lf {
    let dm = -5.0 * (zc / zc_now).log10();
    match *lf {
        Lf::Schechter(mut s) => {
            s.m_star += dm;
            Lf::Schechter(s)
        }
        Lf::Ml(mut m) => {
            m.m_star += dm;
            Lf::Ml(m)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratios_between_the_estimators() {
        // Closed forms: sqrt(1.19 / 1.31) = 0.953099 (Schechter, 2dFGRS alpha);
        // (1.2 / 2.05)^0.65 = 0.706038 (M-L, c = 0.1, a = 1.3). 1e-6.
        let c = PhotometricSetup::default();
        let (s, m) = Lf::paper_presets(&c).unwrap();
        assert!((mle_ratio(&s).unwrap() - (1.19f64 / 1.31).sqrt()).abs() < 1e-12);
        assert!((mle_ratio(&s).unwrap() - 0.953099).abs() < 1e-6);
        assert!((mle_ratio(&m).unwrap() - (1.2f64 / 2.05).powf(0.65)).abs() < 1e-12);
        assert!((mle_ratio(&m).unwrap() - 0.706038).abs() < 1e-6);
    }

    #[test]
    fn closed_form_is_the_maximum_of_the_normalised_likelihood() {
        // Any sample: the numerical maximiser of the normalised log-likelihood equals the
        // closed form to the golden-section tolerance (1e-12 in ln z_crit -> 1e-9 relative,
        // limited by the flat top of the likelihood).
        let c = PhotometricSetup::default();
        let (s, m) = Lf::paper_presets(&c).unwrap();
        let zs = [0.012, 0.025, 0.031, 0.04, 0.018, 0.055, 0.029];
        for lf in [s, m] {
            let a = zcrit_mle(&lf, &zs).unwrap();
            let b = zcrit_mle_numeric(&lf, &zs).unwrap();
            assert!((a / b - 1.0).abs() < 1e-6, "{}: {a} vs {b}", lf.key());
            // And the paper's estimate has a strictly lower likelihood.
            let p = zcrit_mle_paper(&lf, &zs).unwrap();
            assert!(log_likelihood(&lf, &zs, p).unwrap() < log_likelihood(&lf, &zs, a).unwrap());
        }
    }

    #[test]
    fn bad_samples() {
        let c = PhotometricSetup::default();
        let (s, _) = Lf::paper_presets(&c).unwrap();
        assert!(zcrit_mle(&s, &[]).is_err());
        assert!(zcrit_mle(&s, &[0.01, 0.0]).is_err());
        assert!(zcrit_mle_paper(&s, &[-0.01]).is_err());
    }
}
