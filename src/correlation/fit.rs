//! Power-law fit of a correlation function: weighted least squares on log10 xi = a + b log10 r
//! (the paper's regression), r_0 = 10^(-a/b), gamma = -b, with propagated uncertainties.

use super::estimators::XiBin;
use crate::error::{Error, Result};

/// The fitted law xi = (r / r0)^(-gamma) with its uncertainties.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct PowerLaw {
    pub a: f64,
    pub b: f64,
    pub sigma_a: f64,
    pub sigma_b: f64,
    pub cov_ab: f64,
    pub r0: f64,
    pub sigma_r0: f64,
    pub gamma: f64,
    pub sigma_gamma: f64,
    /// Chi^2 of the fit and its degrees of freedom (points - 2).
    pub chi2: f64,
    pub ndof: usize,
    /// Range actually fitted and points used.
    pub rmin: f64,
    pub rmax: f64,
    pub points: usize,
}

impl PowerLaw {
    /// xi predicted at r.
    pub fn at(&self, r: f64) -> f64 {
        10f64.powf(self.a + self.b * r.log10())
    }
}

/// Fits log10 xi = a + b log10 r over the bins with rmin <= r <= rmax and xi > 0, weighting by
/// the bins' quoted errors (jackknife or Poisson) mapped to log space: s = err / (xi ln 10).
pub fn fit_power_law(bins: &[XiBin], rmin: f64, rmax: f64) -> Result<PowerLaw> {
    let ln10 = std::f64::consts::LN_10;
    let used: Vec<&XiBin> = bins
        .iter()
        .filter(|b| {
            b.r >= rmin
                && b.r <= rmax
                && b.r > 0.0
                && b.xi > 0.0
                && b.err().is_finite()
                && b.err() > 0.0
        })
        .collect();
    if used.len() < 2 {
        return Err(Error::param(
            "fit range",
            format!("[{rmin}, {rmax}]"),
            format!("only {} bins with xi > 0 and a finite error", used.len()),
        ));
    }
    let x: Vec<f64> = used.iter().map(|b| b.r.log10()).collect();
    let y: Vec<f64> = used.iter().map(|b| b.xi.log10()).collect();
    let s: Vec<f64> = used.iter().map(|b| b.err() / (b.xi * ln10)).collect();
    let crate::numeric::lsq::LineFit {
        a,
        b,
        var_a: va,
        var_b: vb,
        cov_ab: cab,
        chi2,
        ..
    } = crate::numeric::lsq::fit_line(&x, &y, Some(&s))?;
    let r0 = 10f64.powf(-a / b);
    // ln r0 = -ln10 a / b: gradient (-ln10/b, ln10 a/b^2).
    let (ga, gb) = (-ln10 / b, ln10 * a / (b * b));
    let var_ln = ga * ga * va + gb * gb * vb + 2.0 * ga * gb * cab;
    Ok(PowerLaw {
        a,
        b,
        sigma_a: va.sqrt(),
        sigma_b: vb.sqrt(),
        cov_ab: cab,
        r0,
        sigma_r0: r0 * var_ln.max(0.0).sqrt(),
        gamma: -b,
        sigma_gamma: vb.sqrt(),
        chi2,
        ndof: used.len() - 2,
        rmin: used[0].rmin,
        rmax: used[used.len() - 1].rmax,
        points: used.len(),
    })
}
