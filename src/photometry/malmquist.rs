//! Malmquist bias: the faintest absolute magnitude visible at z in a catalog limited at m_L
//! (eq. absolutel), the completeness eps(z) (eq. range), and the redshift where it ends.

use super::flux::{PhotometricSetup, check_z};
use crate::error::{Error, Result};

/// The 2dFGRS limiting magnitude quoted by the paper.
pub const M_LIMIT_2DFGRS: f64 = 19.61;
/// Faint end M_max - 5 log10 h of the LF range that reproduces the paper's z <= 0.0442.
pub const ABS_MAX_H_PAPER: f64 = -16.0;
/// Bright end M_min - 5 log10 h used with it (does not move the completeness boundary).
pub const ABS_MIN_H_PAPER: f64 = -22.0;

/// The LF's absolute-magnitude interval [M_min, M_max] (M_min the bright end) and the
/// catalog's limiting apparent magnitude m_L.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Completeness {
    pub m_limit: f64,
    pub abs_min: f64,
    pub abs_max: f64,
}

impl Completeness {
    /// A validated setup: M_min < M_max, all finite.
    pub fn new(m_limit: f64, abs_min: f64, abs_max: f64) -> Result<Self> {
        if !(m_limit.is_finite() && abs_min.is_finite() && abs_max.is_finite()) {
            return Err(Error::param(
                "mag_limit",
                m_limit,
                "magnitudes must be finite",
            ));
        }
        if !(abs_min < abs_max) {
            return Err(Error::param(
                "abs_min",
                abs_min,
                format!("M_min (bright end) must be < M_max = {abs_max}"),
            ));
        }
        Ok(Completeness {
            m_limit,
            abs_min,
            abs_max,
        })
    }

    /// The paper's 2dFGRS case at the setup's h: m_L = 19.61, M - 5 log10 h in [-22, -16].
    pub fn paper_2dfgrs(cosmo: &PhotometricSetup) -> Self {
        let s = 5.0 * cosmo.h.log10();
        Completeness {
            m_limit: M_LIMIT_2DFGRS,
            abs_min: ABS_MIN_H_PAPER + s,
            abs_max: ABS_MAX_H_PAPER + s,
        }
    }

    /// M_L(z) = m_L - 5 log10(c z / H0) - 25 (eq. absolutel).
    pub fn abs_limit(&self, cosmo: &PhotometricSetup, z: f64) -> Result<f64> {
        check_z(z)?;
        Ok(self.m_limit - 5.0 * cosmo.distance(z).log10() - 25.0)
    }

    /// eps(z) = (M_L - M_min) / (M_max - M_min) x 100 (eq. range); >= 100 means complete.
    pub fn eps(&self, cosmo: &PhotometricSetup, z: f64) -> Result<f64> {
        Ok((self.abs_limit(cosmo, z)? - self.abs_min) / (self.abs_max - self.abs_min) * 100.0)
    }

    /// The largest z with eps(z) >= 100, i.e. M_L(z) = M_max:
    /// z = (H0 / c) 10^((m_L - M_max - 25) / 5).
    pub fn z_complete(&self, cosmo: &PhotometricSetup) -> f64 {
        10f64.powf((self.m_limit - self.abs_max - 25.0) / 5.0) / cosmo.hubble_distance()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_completeness_boundary() {
        // The paper: 2dFGRS complete for z <= 0.0442. With M_max - 5 log10 h = -16 the
        // boundary is (100 / c) 10^2.122 = 0.044175, independent of h; tolerance 5e-5, the
        // paper's last digit.
        for h in [0.623, 1.0] {
            let cosmo = PhotometricSetup::new(100.0 * h, h, 5.33).unwrap();
            let c = Completeness::paper_2dfgrs(&cosmo);
            let z = c.z_complete(&cosmo);
            assert!((z - 0.0442).abs() < 5e-5, "h = {h}: z = {z}");
            assert!((c.eps(&cosmo, z).unwrap() - 100.0).abs() < 1e-9);
            assert!(c.eps(&cosmo, 0.9 * z).unwrap() > 100.0);
            assert!(c.eps(&cosmo, 1.1 * z).unwrap() < 100.0);
        }
    }

    #[test]
    fn abs_limit_is_the_distance_modulus() {
        // M_L at D = 100 Mpc (z = 100 H0 / c) is m_L - 35 exactly.
        let cosmo = PhotometricSetup::default();
        let c = Completeness::new(19.61, -22.0, -16.0).unwrap();
        let z = 100.0 / cosmo.hubble_distance();
        assert!((c.abs_limit(&cosmo, z).unwrap() - (19.61 - 35.0)).abs() < 1e-12);
        assert!(c.abs_limit(&cosmo, 0.0).is_err());
        assert!(Completeness::new(19.61, -16.0, -22.0).is_err());
    }
}
