//! The photometric maximum z_pos-max: closed forms for a single flux (eqs. massimoschecher /
//! zmax_sch and zmassimomia / zmax_mia) and the numerical maximum of N(z) for a flux band.

use super::flux::{FluxBand, PhotometricSetup};
use super::lf::Lf;
use super::nz::{band_nz_derivative, z_crit};
use crate::error::{Error, Result};
use crate::numeric::bisect_decreasing;

/// z_pos-max for a single flux f: z_crit(f) sqrt(alpha + 2) (Schechter) or
/// z_crit(f) (c + a)^(a/2) (M-L).
pub fn zpos_max_single(lf: &Lf, cosmo: &PhotometricSetup, flux: f64) -> Result<f64> {
    Ok(z_crit(lf, cosmo, flux)? * lf.zpos_factor()?)
}

/// The redshift of the maximum of the band's N(z), found as the root of the closed-form
/// dN/dz by bisection to 1e-13 relative. The root lies between the single-flux maxima of the
/// band's two edges (each flux's n(z, f) rises below its own maximum and falls above it).
pub fn zpos_max_band(lf: &Lf, cosmo: &PhotometricSetup, band: &FluxBand) -> Result<f64> {
    let mut lo = zpos_max_single(lf, cosmo, band.f_max)?;
    let mut hi = zpos_max_single(lf, cosmo, band.f_min)?;
    if hi - lo <= 1e-15 * hi {
        return Ok(0.5 * (lo + hi));
    }
    // Widen slightly so the endpoints carry strict signs despite rounding.
    lo *= 1.0 - 1e-9;
    hi *= 1.0 + 1e-9;
    let d_lo = band_nz_derivative(lf, cosmo, band, lo)?;
    let d_hi = band_nz_derivative(lf, cosmo, band, hi)?;
    if !(d_lo > 0.0 && d_hi < 0.0) {
        return Err(Error::Input(format!(
            "no maximum of N(z) bracketed in [{lo}, {hi}] (dN/dz = {d_lo}, {d_hi})"
        )));
    }
    bisect_decreasing(|z| band_nz_derivative(lf, cosmo, band, z), lo, hi, 1e-13)
}

#[cfg(test)]
mod tests {
    use super::super::nz::{band_nz, joint_density};
    use super::*;

    /// Golden-section maximum of g on [a, b] (independent of the derivative).
    fn golden_max(g: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        crate::numeric::golden_max(g, a, b, 1e-14)
    }

    #[test]
    fn single_flux_closed_form_is_the_maximum_of_the_joint_distribution() {
        // Golden-section search on dN/dOmega dz df at fixed f: its maximiser has a flat top, so
        // agreement is ~sqrt(eps) relative (1e-6).
        let c = PhotometricSetup::default();
        let (s, m) = Lf::paper_presets(&c).unwrap();
        let f = c.flux(15.65).unwrap();
        for lf in [s, m] {
            let z0 = zpos_max_single(&lf, &c, f).unwrap();
            let num = golden_max(|z| joint_density(&lf, &c, z, f).unwrap(), 0.001, 0.2);
            assert!((num / z0 - 1.0).abs() < 1e-6, "{}: {num} vs {z0}", lf.key());
        }
    }

    #[test]
    fn band_maximum_matches_golden_section_and_lies_between_the_edges() {
        let c = PhotometricSetup::default();
        let (s, m) = Lf::paper_presets(&c).unwrap();
        let band = c.band(15.27, 15.65).unwrap();
        for lf in [s, m] {
            let zb = zpos_max_band(&lf, &c, &band).unwrap();
            let num = golden_max(|z| band_nz(&lf, &c, &band, z).unwrap(), 0.001, 0.2);
            assert!((num / zb - 1.0).abs() < 1e-6, "{}: {num} vs {zb}", lf.key());
            let a = zpos_max_single(&lf, &c, band.f_max).unwrap();
            let b = zpos_max_single(&lf, &c, band.f_min).unwrap();
            assert!(a < zb && zb < b);
        }
    }

    #[test]
    fn paper_maximum_near_0_03_for_15_27_to_15_65() {
        // The paper: observed maximum at z = 0.03 for 15.27 <= bJ <= 15.65, h = 0.623. The
        // Schechter band maximum from the stated inputs is 0.03377; we accept 0.03 +- 0.005 (the
        // paper's quoted precision is one digit).
        let c = PhotometricSetup::default();
        let (s, _) = Lf::paper_presets(&c).unwrap();
        let band = c.band(15.27, 15.65).unwrap();
        let zb = zpos_max_band(&s, &c, &band).unwrap();
        assert!((zb - 0.03).abs() < 0.005, "z_pos-max = {zb}");
    }
}
