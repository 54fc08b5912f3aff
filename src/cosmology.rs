//! Distances from redshifts, written once: the paper's Hubble law D = c z / H0 (eq. clz, its
//! low-redshift law) and the comoving distance of a flat Lambda-CDM cosmology,
//! D_C = (c / H0) int_0^z dz' / E(z'), E(z) = sqrt(Omega_m (1 + z)^3 + 1 - Omega_m), the
//! fiducial distance of survey analyses (Corrfunc's mocks, SDSS, 2dFGRS). H0 = 100 gives Mpc/h.

use crate::error::{Error, Result};

/// Speed of light [km/s].
pub const C_KMS: f64 = 299_792.458;
/// The paper's Hubble constant [km/s/Mpc] (Sandage et al. 2006).
pub const H0_PAPER: f64 = 62.3;
/// H0 that gives distances in Mpc/h [km/s/Mpc].
pub const H0_PER_H: f64 = 100.0;
/// Omega_m of the flat Lambda-CDM fiducial cosmology used by default for clustering.
pub const OMEGA_M_FIDUCIAL: f64 = 0.3;

/// Absolute error asked of the comoving-distance quadrature (double-exponential, the
/// integrand is analytic on [0, z]; the integral is of order z, so this is ~1e-14 relative at
/// the survey redshifts; the tests compare with the Einstein-de Sitter closed form to 1e-12).
const QUAD_ERROR: f64 = 1e-15;

/// How a redshift becomes a distance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Law {
    /// The paper's D = c z / H0.
    Hubble,
    /// Comoving distance of a flat universe with matter density `omega_m` and Lambda 1 - omega_m.
    FlatLcdm { omega_m: f64 },
}

/// Hubble constant, speed of light and distance law.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Cosmology {
    /// Hubble constant in km/s/Mpc (the paper's 62.3 by default).
    pub h0_km_s_mpc: f64,
    /// Speed of light in km/s.
    pub c_km_s: f64,
    /// Distance law (the paper's Hubble law by default).
    pub law: Law,
}

impl Default for Cosmology {
    fn default() -> Self {
        Cosmology {
            h0_km_s_mpc: H0_PAPER,
            c_km_s: C_KMS,
            law: Law::Hubble,
        }
    }
}

impl Cosmology {
    /// The Hubble law with the given H0 (km/s/Mpc); rejects non-positive or non-finite values.
    pub fn with_h0(h0: f64) -> Result<Self> {
        if !(h0.is_finite() && h0 > 0.0) {
            return Err(Error::param(
                "h0",
                h0,
                "must be a positive number (km/s/Mpc)",
            ));
        }
        Ok(Cosmology {
            h0_km_s_mpc: h0,
            ..Cosmology::default()
        })
    }

    /// Flat Lambda-CDM with the given H0 and 0 <= Omega_m <= 1.
    ///
    /// ```
    /// use voronet::cosmology::Cosmology;
    /// // Einstein-de Sitter (Omega_m = 1): D = (2 c / H0) (1 - 1 / sqrt(1 + z)) exactly.
    /// let eds = Cosmology::flat_lcdm(100.0, 1.0)?;
    /// let closed = 2.0 * eds.hubble_distance() * (1.0 - 1.0 / 1.5f64.sqrt());
    /// assert!((eds.distance_mpc(0.5) / closed - 1.0).abs() < 1e-12);
    /// // At low z every law tends to the paper's Hubble law c z / H0.
    /// let lcdm = Cosmology::flat_lcdm(100.0, 0.3)?;
    /// let hubble = Cosmology::with_h0(100.0)?;
    /// assert!((lcdm.distance_mpc(1e-4) / hubble.distance_mpc(1e-4) - 1.0).abs() < 1e-4);
    /// # Ok::<(), voronet::Error>(())
    /// ```
    pub fn flat_lcdm(h0: f64, omega_m: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&omega_m) {
            return Err(Error::param(
                "omega-m",
                omega_m,
                "Omega_m must lie in [0, 1] (flat: Omega_Lambda = 1 - Omega_m)",
            ));
        }
        Ok(Cosmology {
            law: Law::FlatLcdm { omega_m },
            ..Cosmology::with_h0(h0)?
        })
    }

    /// Hubble distance c / H0 [Mpc].
    pub fn hubble_distance(&self) -> f64 {
        self.c_km_s / self.h0_km_s_mpc
    }

    /// Distance in Mpc of redshift z >= 0 under the law (c z / H0 for the Hubble law).
    pub fn distance_mpc(&self, z: f64) -> f64 {
        match self.law {
            Law::Hubble => self.c_km_s * z / self.h0_km_s_mpc,
            Law::FlatLcdm { omega_m } => self.hubble_distance() * comoving_integral(z, omega_m),
        }
    }

    /// Redshift of a distance in Mpc (inverse of [`Cosmology::distance_mpc`]; bisection to the
    /// last bits for Lambda-CDM, which is monotonic).
    pub fn redshift(&self, d_mpc: f64) -> f64 {
        let zh = d_mpc * self.h0_km_s_mpc / self.c_km_s;
        match self.law {
            Law::Hubble => zh,
            Law::FlatLcdm { .. } => {
                // D_C <= c z / H0 (E >= 1 for z >= 0), so z >= zh; grow the bracket.
                let (mut lo, mut hi) = (zh.min(0.0), zh.max(0.0) + 1e-300);
                while self.distance_mpc(hi) < d_mpc && hi < 1e6 {
                    hi = 2.0 * hi.max(1e-3);
                }
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if self.distance_mpc(mid) < d_mpc {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                0.5 * (lo + hi)
            }
        }
    }
}

/// int_0^z dz' / sqrt(om (1 + z')^3 + 1 - om) by double-exponential quadrature.
fn comoving_integral(z: f64, om: f64) -> f64 {
    if z == 0.0 || !z.is_finite() {
        return if z.is_finite() { 0.0 } else { f64::NAN };
    }
    let f = |x: f64| 1.0 / (om * (1.0 + x).powi(3) + (1.0 - om)).sqrt();
    quadrature::double_exponential::integrate(f, 0.0, z, QUAD_ERROR).integral
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn einstein_de_sitter_closed_form() {
        // Omega_m = 1: D_C = 2 c/H0 (1 - 1/sqrt(1 + z)).
        let c = Cosmology::flat_lcdm(100.0, 1.0).unwrap();
        for z in [0.01f64, 0.165, 0.5, 1.0, 3.0] {
            let exact = 2.0 * c.hubble_distance() * (1.0 - 1.0 / (1.0 + z).sqrt());
            let d = c.distance_mpc(z);
            assert!((d - exact).abs() <= 1e-12 * exact, "z {z}: {d} vs {exact}");
        }
    }

    #[test]
    fn empty_universe_limit_is_the_hubble_law() {
        // Omega_m = 0: E = 1, D_C = c z / H0, the paper's law.
        let l = Cosmology::flat_lcdm(100.0, 0.0).unwrap();
        let h = Cosmology::with_h0(100.0).unwrap();
        for z in [0.02, 0.165, 1.0] {
            assert!((l.distance_mpc(z) - h.distance_mpc(z)).abs() <= 1e-12 * h.distance_mpc(z));
        }
    }

    #[test]
    fn lcdm_at_the_sdss_limit_and_inverse() {
        // Omega_m = 0.3, z = 0.165: D_C = 475.763 Mpc/h (Hogg 1999 eq. 15 by a 10^6-step
        // midpoint rule, evaluated separately in Python), 3.8% below c z / H0 = 494.66 Mpc/h.
        let c = Cosmology::flat_lcdm(100.0, 0.3).unwrap();
        let d = c.distance_mpc(0.165);
        let mut mid = 0.0;
        let n = 1_000_000;
        for k in 0..n {
            let z = (k as f64 + 0.5) * 0.165 / n as f64;
            mid += 1.0 / (0.3 * (1.0 + z).powi(3) + 0.7).sqrt();
        }
        let mid = mid * 0.165 / n as f64 * c.hubble_distance();
        assert!((d - mid).abs() < 1e-9 * d, "{d} vs {mid}");
        assert!((d - 475.763).abs() < 0.001, "{d}");
        assert!((c.redshift(d) - 0.165).abs() < 1e-13);
        assert!(Cosmology::flat_lcdm(100.0, 1.5).is_err());
        assert!(Cosmology::with_h0(0.0).is_err());
    }
}
