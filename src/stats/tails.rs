//! Probabilities of large voids (paper section "The Eridanus Supervoid", SPEC sections 4 and 9).
//!
//! The paper quotes pdf values as "probabilities": FN(3; 3) = 3.2e-3, H(3; 2.75) = 2.1e-3 and
//! FN(300/27; 3) = 1.47e-18, where 300/27 is a ratio of *diameters*. The probability of a cell
//! at least that large is the survival function P(X > x), with x the normalised *volume*: for a
//! diameter ratio R, x = R^3. Both readings are reported, each labelled.

use super::laws::VolumeLaw;
use crate::error::{Error, Result};

/// Upper-tail probability of a chi^2 with `dof` degrees of freedom, as (p, log10 p): the
/// log10 value stays finite when p underflows (chi^2 = 1778 on 37 dof gives ~1e-350).
///
/// ```
/// use voronet::stats::tails::chi2_sf;
/// // Two degrees of freedom: P(chi^2 > x) = exp(-x / 2) exactly.
/// let (p, lg) = chi2_sf(3.0, 2.0);
/// assert!((p / (-1.5f64).exp() - 1.0).abs() < 1e-13, "{p}");
/// assert!((lg - p.log10()).abs() < 1e-13);
/// // Far beyond f64's range the log10 stays finite (chi^2 = 1778 on 37 dof, about 1e-350).
/// let (p, lg) = chi2_sf(1778.0, 37.0);
/// assert_eq!(p, 0.0);
/// assert!(lg < -340.0 && lg > -360.0, "{lg}");
/// ```
pub fn chi2_sf(chi2: f64, dof: f64) -> (f64, f64) {
    let lq = crate::numeric::gamma::ln_gamma_q(0.5 * dof, 0.5 * chi2.max(0.0));
    (lq.exp(), lq / std::f64::consts::LN_10)
}

/// A probability given by its log10, printed as `m.mmme-N` even below f64's range.
pub fn format_log10(log10: f64) -> String {
    if log10 == f64::NEG_INFINITY {
        return "0".into();
    }
    if !log10.is_finite() {
        return format!("{}", 10f64.powf(log10));
    }
    let mut e = log10.floor();
    let mut m = 10f64.powf(log10 - e);
    if m >= 9.9995 {
        m /= 10.0;
        e += 1.0;
    }
    format!("{m:.3}e{e}")
}

/// Diameter of the Eridanus supervoid (Cold Spot) quoted by the paper, Mpc.
pub const ERIDANUS_DIAMETER_MPC: f64 = 300.0;
/// The paper's mean void diameter, 27/h Mpc (eq. dobserved), as the number 27 (units Mpc/h).
pub const MEAN_VOID_DIAMETER_MPC_H: f64 = 27.0;
/// h used by the paper.
pub const PAPER_H: f64 = 0.623;

/// The two laws compared at one normalised volume x.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TailValues {
    /// The normalised volume x = V / <V>.
    pub x: f64,
    pub pdf_fn: f64,
    pub pdf_kiang: f64,
    pub sf_fn: f64,
    pub sf_kiang: f64,
    pub log10_pdf_fn: f64,
    pub log10_pdf_kiang: f64,
    pub log10_sf_fn: f64,
    pub log10_sf_kiang: f64,
}

impl TailValues {
    /// FN(x; 3) and H(x; kiang_d) at x: pdf and P(X > x), plain and log10.
    ///
    /// ```
    /// use voronet::stats::tails::TailValues;
    /// let t = TailValues::at(3.0, 2.75)?;
    /// // FN(x; 3) is the gamma law of shape and rate 5: 5^5 / 4! x^4 e^(-5x); the paper quotes
    /// // FN(3; 3) = 3.2e-3 and P(X > 3) = e^(-15) sum_{k<5} 15^k / k!.
    /// let fn3 = 3125.0 / 24.0 * 81.0 * (-15.0f64).exp();
    /// assert!((t.pdf_fn / fn3 - 1.0).abs() < 1e-12, "{}", t.pdf_fn);
    /// let sf3 = (-15.0f64).exp() * (1.0 + 15.0 + 112.5 + 562.5 + 2109.375);
    /// assert!((t.sf_fn / sf3 - 1.0).abs() < 1e-12, "{}", t.sf_fn);
    /// // Kiang H(3; 2.75) is the gamma law of shape and rate c = 2d = 5.5, with
    /// // Gamma(5.5) = 4.5 * 3.5 * 2.5 * 1.5 * 0.5 sqrt(pi): 2.159e-3 (the paper prints 2.1e-3).
    /// let g55 = 4.5 * 3.5 * 2.5 * 1.5 * 0.5 * std::f64::consts::PI.sqrt();
    /// let h3 = 5.5 / g55 * 16.5f64.powf(4.5) * (-16.5f64).exp();
    /// assert!((t.pdf_kiang / h3 - 1.0).abs() < 1e-12, "{}", t.pdf_kiang);
    /// assert!(TailValues::at(0.0, 2.75).is_err());
    /// # Ok::<(), voronet::Error>(())
    /// ```
    pub fn at(x: f64, kiang_d: f64) -> Result<TailValues> {
        if !(x.is_finite() && x > 0.0) {
            return Err(Error::param(
                "x",
                x,
                "the normalised volume must be positive and finite",
            ));
        }
        let f = VolumeLaw::FerencNeda { d: 3.0 };
        let k = VolumeLaw::kiang(kiang_d)?;
        Ok(TailValues {
            x,
            pdf_fn: f.pdf(x),
            pdf_kiang: k.pdf(x),
            sf_fn: f.sf(x),
            sf_kiang: k.sf(x),
            log10_pdf_fn: f.log10_pdf(x),
            log10_pdf_kiang: k.log10_pdf(x),
            log10_sf_fn: f.log10_sf(x),
            log10_sf_kiang: k.log10_sf(x),
        })
    }
}

/// A size ratio read both ways: as a volume ratio (x = R) and as a diameter ratio (x = R^3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RatioProbabilities {
    pub ratio: f64,
    pub kiang_d: f64,
    /// x = R: the paper's pdf values are `as_volume.pdf_*`.
    pub as_volume: TailValues,
    /// x = R^3: the correct reading when R is a ratio of diameters.
    pub as_diameter: TailValues,
}

/// The probabilities of a void `ratio` times the mean (FN with d = 3, Kiang with `kiang_d`).
///
/// ```
/// use voronet::stats::tails::ratio_probabilities;
/// // The Eridanus void, R = 300/27 times the mean diameter: the paper's FN(300/27; 3) is the
/// // pdf at R read as a volume, 5^5 / 4! R^4 e^(-5R) = 1.4798e-18 (printed 1.47e-18); read
/// // as a diameter ratio, x = R^3 = 1372.
/// let r = ratio_probabilities(300.0 / 27.0, 2.75)?;
/// let x: f64 = 300.0 / 27.0;
/// let fn_r = 3125.0 / 24.0 * x.powi(4) * (-5.0 * x).exp();
/// assert!((r.as_volume.pdf_fn / fn_r - 1.0).abs() < 1e-12, "{}", r.as_volume.pdf_fn);
/// assert!((r.as_diameter.x / x.powi(3) - 1.0).abs() < 1e-15);
/// // log10 P(X > x) = (-5x + ln sum_{k<5} (5x)^k / k!) / ln 10 = -2964.735, finite far below
/// // f64's range.
/// assert!((r.as_diameter.log10_sf_fn + 2964.735138248236).abs() < 1e-9);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn ratio_probabilities(ratio: f64, kiang_d: f64) -> Result<RatioProbabilities> {
    if !(ratio.is_finite() && ratio > 0.0) {
        return Err(Error::param("ratio", ratio, "must be positive and finite"));
    }
    Ok(RatioProbabilities {
        ratio,
        kiang_d,
        as_volume: TailValues::at(ratio, kiang_d)?,
        as_diameter: TailValues::at(ratio.powi(3), kiang_d)?,
    })
}

/// Expected number of cells with x above a threshold in a survey of `survey_volume`, given the
/// mean cell volume (same units) and the survival probability (as log10, to survive underflow):
/// returns (N_cells, log10 of the expected count).
pub fn expected_count(
    survey_volume: f64,
    mean_cell_volume: f64,
    log10_sf: f64,
) -> Result<(f64, f64)> {
    for (name, v) in [
        ("survey volume", survey_volume),
        ("mean cell volume", mean_cell_volume),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::param(name, v, "must be positive and finite"));
        }
    }
    let cells = survey_volume / mean_cell_volume;
    Ok((cells, cells.log10() + log10_sf))
}

/// The Eridanus diameter ratios: (the paper's 300/27, which drops h, and 300 h / 27, which
/// compares 300 Mpc with 27/h Mpc at h = `h`).
pub fn eridanus_ratios(h: f64) -> (f64, f64) {
    (
        ERIDANUS_DIAMETER_MPC / MEAN_VOID_DIAMETER_MPC_H,
        ERIDANUS_DIAMETER_MPC * h / MEAN_VOID_DIAMETER_MPC_H,
    )
}
