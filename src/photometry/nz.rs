//! The joint distribution of galaxies in redshift and flux, and N(z) for a flux band.
//!
//! dN/(dOmega dz df) = 4 pi (c/H0)^5 z^4 Phi(L) with L / L* = z^2 / z_crit^2 and
//! z_crit^2 = H0^2 L* / (4 pi f c^2) (eqs. nfunctionz, nfunctionz_mia). Integrated over
//! f in [f_min, f_max] (eqs. integrale_schechter, integrale_mia) it has the closed form
//! dN/(dOmega dz) = (c/H0)^3 density z^2 [G(z^2/z_crit(f_min)^2) - G(z^2/z_crit(f_max)^2)],
//! G(x) = int_x^inf phi: Gamma(alpha + 1, x) for Schechter, Gamma(c, x^(1/a)) / Gamma(c) for
//! M-L. The paper says no analytic solution exists; [`band_nz_quadrature`] is the numerical
//! cross-check (tanh-sinh in ln f).

use super::flux::{FluxBand, PhotometricSetup, check_z};
use super::lf::Lf;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// z_crit(f) = (H0/c) sqrt(L* / (4 pi f)): the redshift at which a galaxy of luminosity L*
/// has flux f.
pub fn z_crit(lf: &Lf, cosmo: &PhotometricSetup, flux: f64) -> Result<f64> {
    FluxBand::new(flux, flux)?;
    Ok((lf.l_star(cosmo) / (4.0 * PI * flux)).sqrt() / cosmo.hubble_distance())
}

/// dN/(dOmega dz df) [sr^-1 (L_sun/Mpc^2)^-1] at (z, f) (eqs. nfunctionz, nfunctionz_mia).
pub fn joint_density(lf: &Lf, cosmo: &PhotometricSetup, z: f64, flux: f64) -> Result<f64> {
    check_z(z)?;
    let zc = z_crit(lf, cosmo, flux)?;
    let dh = cosmo.hubble_distance();
    let x = (z / zc).powi(2);
    Ok(4.0 * PI * dh.powi(5) * z.powi(4) * lf.density() / lf.l_star(cosmo) * lf.shape(x))
}

/// The band's two z_crit (at f_min, f_max), and the prefactor (c/H0)^3 density.
fn band_scales(lf: &Lf, cosmo: &PhotometricSetup, band: &FluxBand) -> Result<(f64, f64, f64)> {
    let z1 = z_crit(lf, cosmo, band.f_min)?;
    let z2 = z_crit(lf, cosmo, band.f_max)?;
    Ok((z1, z2, cosmo.hubble_distance().powi(3) * lf.density()))
}

/// N(z) = dN/(dOmega dz) [sr^-1] for the flux band, in closed form (incomplete gammas).
///
/// ```
/// use voronet::photometry::{PhotometricSetup, Lf, nz};
/// let c = PhotometricSetup::default();
/// let (schechter, _) = Lf::paper_presets(&c)?;
/// let band = c.band(15.27, 15.65)?;
/// // The closed form and the quadrature of the joint distribution over the flux agree to
/// // better than 1e-10 (two independent computations of the same integral).
/// let closed = nz::band_nz(&schechter, &c, &band, 0.03)?;
/// let quad = nz::band_nz_quadrature(&schechter, &c, &band, 0.03)?;
/// assert!((closed / quad - 1.0).abs() < 1e-10, "{closed} vs {quad}");
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn band_nz(lf: &Lf, cosmo: &PhotometricSetup, band: &FluxBand, z: f64) -> Result<f64> {
    check_z(z)?;
    let (z1, z2, k) = band_scales(lf, cosmo, band)?;
    let g1 = lf.shape_upper((z / z1).powi(2))?;
    let g2 = lf.shape_upper((z / z2).powi(2))?;
    Ok(k * z * z * (g1 - g2))
}

/// N(z) for the band by quadrature of the joint distribution over ln f (tanh-sinh, target
/// relative error 1e-14; the two agree to better than 1e-10, see the tests).
pub fn band_nz_quadrature(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    band: &FluxBand,
    z: f64,
) -> Result<f64> {
    check_z(z)?;
    if band.f_min == band.f_max {
        return Ok(0.0);
    }
    // Validate once; the integrand below then cannot fail.
    joint_density(lf, cosmo, z, band.f_min)?;
    let f = |u: f64| {
        let fl = u.exp();
        joint_density(lf, cosmo, z, fl).unwrap_or(0.0) * fl
    };
    let (a, b) = (band.f_min.ln(), band.f_max.ln());
    Ok(crate::numeric::integrate_de(f, a, b, 1e-14))
}

/// Derivative dN/dz of the band's N(z), in closed form:
/// 2 k z [G(x1) - G(x2) - (x1 phi(x1) - x2 phi(x2))], x_i = z^2 / z_crit_i^2.
pub(crate) fn band_nz_derivative(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    band: &FluxBand,
    z: f64,
) -> Result<f64> {
    check_z(z)?;
    let (z1, z2, k) = band_scales(lf, cosmo, band)?;
    let (x1, x2) = ((z / z1).powi(2), (z / z2).powi(2));
    let dg = lf.shape_upper(x1)? - lf.shape_upper(x2)?;
    Ok(2.0 * k * z * (dg - (x1 * lf.shape(x1) - x2 * lf.shape(x2))))
}

/// Cumulative counts N(< z) = int_0^z N(z') dz' [sr^-1], closed form: for each flux edge,
/// z^3/3 G(z^2/z_c^2) + z_c^3/3 int_0^(z^2/z_c^2) x^(3/2) phi(x) dx (integration by parts).
pub fn band_counts_below(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    band: &FluxBand,
    z: f64,
) -> Result<f64> {
    if z == 0.0 {
        return Ok(0.0);
    }
    check_z(z)?;
    let (z1, z2, k) = band_scales(lf, cosmo, band)?;
    let part = |zc: f64| -> Result<f64> {
        let x = (z / zc).powi(2);
        Ok(z.powi(3) / 3.0 * lf.shape_upper(x)?
            + zc.powi(3) / 3.0 * lf.shape_moment_lower(1.5, x)?)
    };
    Ok(k * (part(z1)? - part(z2)?))
}

/// Total counts of the band over all z [sr^-1]: (c/H0)^3 density int x^(3/2) phi / 3
/// (z_c(f_min)^3 - z_c(f_max)^3), the Euclidean N(> f) ∝ f^(-3/2) law.
pub fn band_total(lf: &Lf, cosmo: &PhotometricSetup, band: &FluxBand) -> Result<f64> {
    let (z1, z2, k) = band_scales(lf, cosmo, band)?;
    Ok(k * lf.shape_moment(1.5)? / 3.0 * (z1.powi(3) - z2.powi(3)))
}

/// Expected counts [sr^-1] of the band in a redshift range [z_lo, z_hi].
pub(crate) fn band_counts(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    band: &FluxBand,
    z_lo: f64,
    z_hi: f64,
) -> Result<f64> {
    if !(z_lo >= 0.0 && z_lo < z_hi) {
        return Err(Error::param(
            "z_lo",
            z_lo,
            format!("need 0 <= z_lo < z_hi = {z_hi}"),
        ));
    }
    Ok(band_counts_below(lf, cosmo, band, z_hi)? - band_counts_below(lf, cosmo, band, z_lo)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (PhotometricSetup, Lf, Lf) {
        let c = PhotometricSetup::default();
        let (s, m) = Lf::paper_presets(&c).unwrap();
        (c, s, m)
    }

    #[test]
    fn closed_form_matches_quadrature_to_1e10() {
        // The issue's requirement: closed form vs quadrature agree to 1e-10 (relative), for
        // both laws and the paper's three bands, over z = 0.002..0.3.
        let (c, s, m) = setup();
        for (lo, hi) in [(15.27, 15.65), (15.02, 15.31), (13.34, 16.94)] {
            let band = c.band(lo, hi).unwrap();
            for lf in [s, m] {
                for &z in &[0.002, 0.01, 0.03, 0.05, 0.1, 0.2, 0.3] {
                    let a = band_nz(&lf, &c, &band, z).unwrap();
                    let q = band_nz_quadrature(&lf, &c, &band, z).unwrap();
                    assert!(
                        ((a - q) / q).abs() < 1e-10,
                        "{} {lo}-{hi} z={z}: {a} vs {q}",
                        lf.key()
                    );
                }
            }
        }
    }

    #[test]
    fn derivative_and_cumulative_are_consistent() {
        // Central difference of N (h = 1e-6, error ~1e-9 relative) vs the closed derivative;
        // quadrature of N over [0.01, 0.08] vs the closed cumulative (1e-10).
        let (c, s, m) = setup();
        let band = c.band(13.34, 16.94).unwrap();
        for lf in [s, m] {
            for &z in &[0.01, 0.04, 0.09] {
                let h = 1e-6;
                let num = (band_nz(&lf, &c, &band, z + h).unwrap()
                    - band_nz(&lf, &c, &band, z - h).unwrap())
                    / (2.0 * h);
                let ana = band_nz_derivative(&lf, &c, &band, z).unwrap();
                let scale = band_nz(&lf, &c, &band, z).unwrap() / z;
                assert!(((num - ana) / scale).abs() < 1e-7, "{} z={z}", lf.key());
            }
            let f = |z: f64| band_nz(&lf, &c, &band, z).unwrap();
            let q = quadrature::double_exponential::integrate(f, 0.01, 0.08, 1e-6).integral;
            let cl = band_counts(&lf, &c, &band, 0.01, 0.08).unwrap();
            assert!((q / cl - 1.0).abs() < 1e-10, "{}: {q} vs {cl}", lf.key());
        }
    }

    #[test]
    fn total_counts_follow_euclidean_law() {
        // N(z < inf) = N(< 50) (the tail is negligible) and N(> f) scales as f^-3/2: the
        // band's total equals the closed form k m_{3/2} / 3 (zc1^3 - zc2^3) and doubling both
        // fluxes divides it by 2^1.5 (exact).
        let (c, s, m) = setup();
        let band = FluxBand::new(5e4, 8e4).unwrap();
        let band2 = FluxBand::new(1e5, 1.6e5).unwrap();
        for lf in [s, m] {
            let t = band_total(&lf, &c, &band).unwrap();
            let below = band_counts_below(&lf, &c, &band, 50.0).unwrap();
            assert!((below / t - 1.0).abs() < 1e-12, "{}", lf.key());
            let t2 = band_total(&lf, &c, &band2).unwrap();
            assert!((t / t2 / 2f64.powf(1.5) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn errors_on_bad_input() {
        let (c, s, _) = setup();
        let band = c.band(15.0, 16.0).unwrap();
        assert!(band_nz(&s, &c, &band, 0.0).is_err());
        assert!(band_nz(&s, &c, &band, -0.1).is_err());
        assert!(z_crit(&s, &c, -5.0).is_err());
        assert!(band_counts(&s, &c, &band, 0.2, 0.1).is_err());
    }
}
