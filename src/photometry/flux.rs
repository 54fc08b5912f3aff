//! Magnitudes, fluxes and distances in the paper's units: D = c z / H0 in Mpc (eq. clz),
//! flux f in L_sun / Mpc^2, absolute magnitudes referred to the Sun's M_sun in the band.

use crate::error::{Error, Result};
use std::f64::consts::PI;

pub use crate::cosmology::{C_KMS, H0_PAPER};
/// Absolute magnitude of the Sun in b_J used by the paper (Einasto 2009; Eke 2004).
pub const MSUN_BJ: f64 = 5.33;

/// Flux [L_sun/Mpc^2] of apparent magnitude `m` for a band where the Sun has absolute
/// magnitude `m_sun`: 10^(0.4 (M_sun + 25 - m)) / (4 pi), the distance modulus
/// m - M = 5 log10 D[Mpc] + 25 inverted (SPEC 5). The one place of this formula.
///
/// ```
/// use voronet::photometry::flux::flux_of_magnitude;
/// // bJ = 15.65 with M_sun = 5.33: 10^5.872 / (4 pi) = 59263.89; the paper prints 59253
/// // (0.02 % below, docs/photometry.md).
/// let f = flux_of_magnitude(15.65, 5.33);
/// assert!((f - 59263.88746286127).abs() < 1e-8, "{f}");
/// assert!((f / 59253.0 - 1.0).abs() < 2e-4);
/// // Five magnitudes fainter, a hundred times less flux.
/// let r = flux_of_magnitude(15.0, 5.33) / flux_of_magnitude(20.0, 5.33);
/// assert!((r - 100.0).abs() < 1e-10);
/// ```
pub fn flux_of_magnitude(m: f64, m_sun: f64) -> f64 {
    10f64.powf(0.4 * (m_sun + 25.0 - m)) / (4.0 * PI)
}

/// The observer's photometric setup: Hubble constant, the h that scales the LF tables, and
/// M_sun (not a cosmology: its distance law is [`crate::cosmology::Cosmology`], see `law()`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PhotometricSetup {
    /// Hubble constant [km/s/Mpc].
    pub h0: f64,
    /// The h of the LF tables' "M - 5 log10 h" and "h^3 Mpc^-3" (normally h0 / 100).
    pub h: f64,
    /// Absolute magnitude of the Sun in the band [mag].
    pub msun: f64,
}

impl Default for PhotometricSetup {
    /// The paper's choice: H0 = 62.3, h = 0.623, M_sun = 5.33.
    fn default() -> Self {
        PhotometricSetup {
            h0: H0_PAPER,
            h: H0_PAPER / 100.0,
            msun: MSUN_BJ,
        }
    }
}

impl PhotometricSetup {
    /// A validated setup (H0 > 0, h > 0, M_sun finite).
    pub fn new(h0: f64, h: f64, msun: f64) -> Result<Self> {
        if !(h0 > 0.0 && h0.is_finite()) {
            return Err(Error::param(
                "h0",
                h0,
                "H0 must be a positive number of km/s/Mpc",
            ));
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(Error::param("h", h, "h must be positive"));
        }
        if !msun.is_finite() {
            return Err(Error::param("msun", msun, "M_sun must be finite"));
        }
        Ok(PhotometricSetup { h0, h, msun })
    }

    /// The distance law of this setup (the paper's Hubble law with H0 = `h0`).
    pub fn law(&self) -> crate::cosmology::Cosmology {
        crate::cosmology::Cosmology {
            h0_km_s_mpc: self.h0,
            ..crate::cosmology::Cosmology::default()
        }
    }

    /// Hubble distance c / H0 [Mpc].
    pub fn hubble_distance(&self) -> f64 {
        self.law().hubble_distance()
    }

    /// Euclidean distance D = c z / H0 [Mpc] (eq. clz).
    pub fn distance(&self, z: f64) -> f64 {
        self.law().distance_mpc(z)
    }

    /// Luminosity [L_sun] of absolute magnitude `abs_mag`: 10^(0.4 (M_sun - M)).
    pub fn luminosity(&self, abs_mag: f64) -> f64 {
        10f64.powf(0.4 * (self.msun - abs_mag))
    }

    /// Absolute magnitude of a luminosity [L_sun].
    pub fn abs_mag(&self, lum: f64) -> f64 {
        self.msun - 2.5 * lum.log10()
    }

    /// Flux [L_sun/Mpc^2] of apparent magnitude m: 10^(0.4 (M_sun + 25 - m)) / (4 pi), the
    /// distance modulus m - M = 5 log10 D[Mpc] + 25 inverted (SPEC 5; 15.65 -> 59253).
    pub fn flux(&self, m: f64) -> Result<f64> {
        if !m.is_finite() {
            return Err(Error::param("mag", m, "the magnitude must be finite"));
        }
        Ok(flux_of_magnitude(m, self.msun))
    }

    /// Apparent magnitude of a flux [L_sun/Mpc^2] (inverse of [`PhotometricSetup::flux`]).
    pub fn mag(&self, flux: f64) -> Result<f64> {
        check_flux("flux", flux)?;
        Ok(self.msun + 25.0 - 2.5 * (4.0 * PI * flux).log10())
    }

    /// Flux band [f_min, f_max] of a magnitude band [m_min, m_max] (the bright end m_min gives
    /// f_max).
    pub fn band(&self, m_min: f64, m_max: f64) -> Result<FluxBand> {
        if !(m_min <= m_max) {
            return Err(Error::param(
                "mag_min",
                m_min,
                format!("the band is empty: mag_min must be <= mag_max = {m_max}"),
            ));
        }
        FluxBand::new(self.flux(m_max)?, self.flux(m_min)?)
    }

    /// Apparent magnitude of a galaxy of luminosity `lum` at redshift z.
    pub fn apparent_mag(&self, lum: f64, z: f64) -> f64 {
        let d = self.distance(z);
        self.abs_mag(lum) + 5.0 * d.log10() + 25.0
    }
}

/// A flux interval [f_min, f_max] in L_sun / Mpc^2 (f_min = f_max is a single flux).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FluxBand {
    pub f_min: f64,
    pub f_max: f64,
}

impl FluxBand {
    /// A validated band: 0 < f_min <= f_max < inf.
    pub fn new(f_min: f64, f_max: f64) -> Result<Self> {
        check_flux("f_min", f_min)?;
        check_flux("f_max", f_max)?;
        if f_min > f_max {
            return Err(Error::param(
                "f_min",
                f_min,
                format!("f_min must be <= f_max = {f_max}"),
            ));
        }
        Ok(FluxBand { f_min, f_max })
    }
}

fn check_flux(name: &'static str, f: f64) -> Result<()> {
    if f > 0.0 && f.is_finite() {
        Ok(())
    } else {
        Err(Error::param(name, f, "a flux must be positive and finite"))
    }
}

/// Checks a redshift z > 0 (finite).
pub(crate) fn check_z(z: f64) -> Result<()> {
    if z > 0.0 && z.is_finite() {
        Ok(())
    } else {
        Err(Error::param("z", z, "a redshift must be > 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_flux_of_15_65_mag() {
        // The paper quotes 59253 L_sun/Mpc^2 for bJ = 15.65; the formula gives 59264.6
        // (10^5.872 / 4 pi), 0.02% above: the paper rounded differently. 1 unit tolerance on
        // our own exact value, 0.05% on the paper's.
        let c = PhotometricSetup::default();
        let f = c.flux(15.65).unwrap();
        assert!((f - 10f64.powf(5.872) / (4.0 * PI)).abs() < 1e-6);
        assert!((f / 59253.0 - 1.0).abs() < 5e-4, "f = {f}");
    }

    #[test]
    fn flux_mag_round_trip_and_inverse_square() {
        let c = PhotometricSetup::default();
        let m = c.mag(c.flux(17.3).unwrap()).unwrap();
        assert!((m - 17.3).abs() < 1e-12);
        // A galaxy of absolute magnitude M at D has flux L / (4 pi D^2): check both routes.
        let (abs, z) = (-20.5, 0.05);
        let l = c.luminosity(abs);
        let d = c.distance(z);
        let m_app = c.apparent_mag(l, z);
        let f = c.flux(m_app).unwrap();
        assert!((f / (l / (4.0 * PI * d * d)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_fluxes_and_bands() {
        let c = PhotometricSetup::default();
        assert!(FluxBand::new(-1.0, 2.0).is_err());
        assert!(FluxBand::new(3.0, 2.0).is_err());
        assert!(c.band(16.0, 15.0).is_err());
        assert!(c.mag(0.0).is_err());
        assert!(PhotometricSetup::new(-62.3, 0.623, 5.33).is_err());
        assert!(check_z(0.0).is_err());
    }
}
