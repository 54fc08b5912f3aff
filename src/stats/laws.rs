//! The two PDFs of normalised Voronoi cell volumes x = V / <V> (paper eqs. kiangd and rumeni).
//! Both are gamma laws of mean 1 (shape k, rate k), so one implementation serves both:
//! Kiang H(x; d) has k = c_k = 2d; Ferenc & Neda FN(x; d) has k = (3d + 1) / 2 (FN(x; 3) is the
//! gamma of shape 5, variance 0.2).

use crate::error::{Error, Result};
use crate::numeric::gamma::{ln_gamma_pq, ln_gamma_q};
use statrs::function::gamma::{gamma, ln_gamma};
use std::f64::consts::LN_10;

/// A PDF of normalised volumes: which family, with its dimension parameter d.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum VolumeLaw {
    /// Kiang's gamma variate H(x; d) = (2d / Gamma(2d)) (2d x)^(2d-1) exp(-2d x), c_k = 2d.
    Kiang { d: f64 },
    /// Ferenc & Neda FN(x; d) = Const x^((3d-1)/2) exp(-(3d+1) x / 2).
    FerencNeda { d: f64 },
}

impl VolumeLaw {
    /// Kiang with a given d (checked: finite, > 0).
    pub fn kiang(d: f64) -> Result<VolumeLaw> {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::param(
                "kiang d",
                d,
                "must be a positive finite number",
            ));
        }
        Ok(VolumeLaw::Kiang { d })
    }

    /// Ferenc & Neda with a given d (checked: finite, > 0).
    pub fn ferenc_neda(d: f64) -> Result<VolumeLaw> {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::param("FN d", d, "must be a positive finite number"));
        }
        Ok(VolumeLaw::FerencNeda { d })
    }

    /// The Kiang law with shape c_k = k (d = k / 2).
    ///
    /// ```
    /// use voronet::VolumeLaw;
    /// // Kiang with shape 6 (d = 3) is the gamma law of shape 6 and mean 1: cdf + sf = 1, and
    /// // its variance is 1 / 6, so P(X > 1) = Q(6, 6) = 0.44568 (regularised upper gamma).
    /// let k = VolumeLaw::kiang_shape(6.0)?;
    /// assert!((k.mean() - 1.0).abs() < 1e-15);
    /// assert!((k.cdf(1.0) + k.sf(1.0) - 1.0).abs() < 1e-15);
    /// assert!((k.sf(1.0) - 0.445_679_641_364_611_2).abs() < 1e-13, "{}", k.sf(1.0));
    /// # Ok::<(), voronet::Error>(())
    /// ```
    pub fn kiang_shape(k: f64) -> Result<VolumeLaw> {
        VolumeLaw::kiang(0.5 * k)
    }

    /// The dimension parameter d.
    pub fn d(&self) -> f64 {
        match *self {
            VolumeLaw::Kiang { d } | VolumeLaw::FerencNeda { d } => d,
        }
    }

    /// Gamma shape k (= rate, since the mean is 1).
    pub fn shape(&self) -> f64 {
        match *self {
            VolumeLaw::Kiang { d } => 2.0 * d,
            VolumeLaw::FerencNeda { d } => 0.5 * (3.0 * d + 1.0),
        }
    }

    /// A short label, e.g. "H(x; d=2.750)" or "FN(x; d=3)".
    pub fn label(&self) -> String {
        match *self {
            VolumeLaw::Kiang { d } => format!("H(x; d={d:.3})"),
            VolumeLaw::FerencNeda { d } => format!("FN(x; d={d})"),
        }
    }

    /// ln pdf(x) (-inf for x <= 0 when the shape exceeds 1).
    pub fn ln_pdf(&self, x: f64) -> f64 {
        let k = self.shape();
        if x < 0.0 {
            return f64::NEG_INFINITY;
        }
        if x == 0.0 {
            return if k > 1.0 {
                f64::NEG_INFINITY
            } else if k == 1.0 {
                0.0
            } else {
                f64::INFINITY
            };
        }
        k * k.ln() - ln_gamma(k) + (k - 1.0) * x.ln() - k * x
    }

    /// pdf(x) (0 where it underflows; see [`VolumeLaw::log10_pdf`]).
    pub fn pdf(&self, x: f64) -> f64 {
        self.ln_pdf(x).exp()
    }

    /// log10 pdf(x), finite far beyond the underflow of `pdf`.
    pub fn log10_pdf(&self, x: f64) -> f64 {
        self.ln_pdf(x) / LN_10
    }

    /// P(X <= x).
    pub fn cdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let k = self.shape();
        ln_gamma_pq(k, k * x).0.exp()
    }

    /// ln P(X > x), accurate far in the tail.
    pub fn ln_sf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let k = self.shape();
        ln_gamma_q(k, k * x)
    }

    /// P(X > x) (0 where it underflows; see [`VolumeLaw::log10_sf`]).
    pub fn sf(&self, x: f64) -> f64 {
        self.ln_sf(x).exp()
    }

    /// log10 P(X > x).
    pub fn log10_sf(&self, x: f64) -> f64 {
        self.ln_sf(x) / LN_10
    }

    /// P(a < X <= b) computed from the side of the smaller tail (no cancellation in the tail).
    pub fn prob_between(&self, a: f64, b: f64) -> f64 {
        if b <= a {
            return 0.0;
        }
        if a >= 1.0 {
            self.sf(a) - self.sf(b)
        } else {
            self.cdf(b) - self.cdf(a)
        }
    }

    /// Mean (1 by construction).
    pub fn mean(&self) -> f64 {
        1.0
    }

    /// Variance 1 / k (Kiang: 1 / (2d); FN: 2 / (3d + 1)).
    pub fn variance(&self) -> f64 {
        1.0 / self.shape()
    }

    /// Skewness 2 / sqrt(k).
    pub fn skewness(&self) -> f64 {
        2.0 / self.shape().sqrt()
    }

    /// Excess kurtosis 6 / k.
    pub fn excess_kurtosis(&self) -> f64 {
        6.0 / self.shape()
    }

    /// Raw moment E[X^n] = Gamma(k + n) / (Gamma(k) k^n).
    pub fn raw_moment(&self, n: u32) -> f64 {
        let k = self.shape();
        (0..n).map(|i| (k + i as f64) / k).product()
    }
}

/// The paper's normalising constant of FN(x; d), written exactly as printed (used to check
/// that FN is the gamma law of shape (3d + 1) / 2 and rate (3d + 1) / 2).
pub(crate) fn ferenc_neda_const(d: f64) -> f64 {
    2f64.sqrt() * (3.0 * d + 1.0).sqrt()
        / (2.0 * 2f64.powf(1.5 * d) * (3.0 * d + 1.0).powf(-1.5 * d) * gamma(1.5 * d + 0.5))
}

/// FN(x; d) evaluated with the paper's printed formula (for comparison with [`VolumeLaw::pdf`]).
pub fn ferenc_neda_paper_pdf(x: f64, d: f64) -> f64 {
    ferenc_neda_const(d) * x.powf(0.5 * (3.0 * d - 1.0)) * (-(3.0 * d + 1.0) * x / 2.0).exp()
}

/// H(x; d) evaluated with the paper's printed formula (eq. kiangd).
pub fn kiang_paper_pdf(x: f64, d: f64) -> f64 {
    let c = 2.0 * d;
    c / gamma(c) * (c * x).powf(c - 1.0) * (-c * x).exp()
}
