//! A synthetic flux-limited catalog: the galaxies of a homogeneous Poisson population with a
//! given luminosity function that fall in an apparent-magnitude band, drawn exactly from the
//! model (redshift from the band's N(z), then luminosity from Phi(L) restricted to the band's
//! fluxes at that redshift), so the photometric test can run end to end without the 2dFGRS.
//!
//! Both draws invert closed-form cumulative distributions (incomplete gammas) by safeguarded
//! Newton iteration, to ~1e-12 relative: no binning or rejection approximations.

use super::flux::{FluxBand, PhotometricSetup};
use super::lf::Lf;
use super::nz::{band_counts, band_counts_below, band_nz, z_crit};
use crate::error::{Error, Result};
use crate::numeric::invert_increasing;
use rand::{Rng, SeedableRng};

/// One synthetic galaxy.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Galaxy {
    pub z: f64,
    /// Apparent magnitude.
    pub mag: f64,
    /// Absolute magnitude.
    pub abs_mag: f64,
}

/// What to generate: `n` galaxies with mag_min <= m <= mag_max and z_min <= z <= z_max.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SyntheticSpec {
    pub lf: Lf,
    pub cosmo: PhotometricSetup,
    pub mag_min: f64,
    pub mag_max: f64,
    pub z_min: f64,
    pub z_max: f64,
    pub n: usize,
    pub seed: u64,
}

impl SyntheticSpec {
    /// Expected number of such galaxies over a solid angle [sr] for the LF's density: what a
    /// survey of that area would see (use it to choose `n` like a real survey's).
    pub fn expected_count(&self, solid_angle: f64) -> Result<f64> {
        let band = self.band()?;
        Ok(solid_angle * band_counts(&self.lf, &self.cosmo, &band, self.z_min, self.z_max)?)
    }

    fn band(&self) -> Result<FluxBand> {
        if !(self.mag_min < self.mag_max) {
            return Err(Error::param(
                "mag_min",
                self.mag_min,
                format!("need mag_min < mag_max = {}", self.mag_max),
            ));
        }
        self.cosmo.band(self.mag_min, self.mag_max)
    }
}

/// Draws the catalog (deterministic for a given seed).
pub fn flux_limited_catalog(spec: &SyntheticSpec) -> Result<Vec<Galaxy>> {
    crate::limits::units("n", spec.n, crate::limits::BYTES_PER_SYNTH_GALAXY)?;
    let band = spec.band()?;
    if !(spec.z_min > 0.0 && spec.z_min < spec.z_max && spec.z_max.is_finite()) {
        return Err(Error::param(
            "z_min",
            spec.z_min,
            format!("need 0 < z_min < z_max = {}", spec.z_max),
        ));
    }
    let (lf, cosmo) = (&spec.lf, &spec.cosmo);
    let c_lo = band_counts_below(lf, cosmo, &band, spec.z_min)?;
    let c_hi = band_counts_below(lf, cosmo, &band, spec.z_max)?;
    if !(c_hi > c_lo) {
        return Err(Error::Input(format!(
            "the band {}..{} mag holds no galaxies in z = {}..{}",
            spec.mag_min, spec.mag_max, spec.z_min, spec.z_max
        )));
    }
    let zc1 = z_crit(lf, cosmo, band.f_min)?;
    let zc2 = z_crit(lf, cosmo, band.f_max)?;
    let l_star = lf.l_star(cosmo);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(spec.seed);
    let mut out = Vec::with_capacity(spec.n);
    for _ in 0..spec.n {
        let target = c_lo + rng.random::<f64>() * (c_hi - c_lo);
        let z = invert_increasing(
            |z| band_counts_below(lf, cosmo, &band, z),
            |z| band_nz(lf, cosmo, &band, z),
            spec.z_min,
            spec.z_max,
            target,
        )?;
        let x = draw_x_given_z(lf, z, zc1, zc2, rng.random::<f64>())?;
        let lum = x * l_star;
        // Clamp away rounding at the band edges (~1e-12 mag).
        let mag = cosmo.apparent_mag(lum, z).clamp(spec.mag_min, spec.mag_max);
        out.push(Galaxy {
            z,
            mag,
            abs_mag: cosmo.abs_mag(lum),
        });
    }
    Ok(out)
}

/// L / L* of a galaxy at redshift z whose flux lies in the band with z_crit(f_min) = `zc1` and
/// z_crit(f_max) = `zc2`, from the LF restricted to the band's luminosities at z: the quantile
/// `u` in [0, 1) of the law with density phi(x) on [x1, x2], x_i = z^2 / zc_i^2, by inverting
/// the closed-form cumulative G(x1) - G(x).
pub(crate) fn draw_x_given_z(lf: &Lf, z: f64, zc1: f64, zc2: f64, u: f64) -> Result<f64> {
    let (x1, x2) = ((z / zc1).powi(2), (z / zc2).powi(2));
    let (g1, g2) = (lf.shape_upper(x1)?, lf.shape_upper(x2)?);
    let target = u * (g1 - g2);
    // F(x) = G(x1) - G(x) rises from 0 to G(x1) - G(x2) with slope phi(x).
    invert_increasing(
        |x| Ok(g1 - lf.shape_upper(x)?),
        |x| Ok(lf.shape(x)),
        x1,
        x2,
        target,
    )
}

/// Apparent magnitude of a galaxy at redshift z drawn from the LF conditional on z and on its
/// flux lying in [f_min, f_max] of the magnitude band [mag_min, mag_max] (quantile u in [0, 1)).
/// Returns (apparent, absolute) magnitude; the apparent one is clamped to the band (rounding at
/// the edges, ~1e-12 mag).
pub(crate) fn draw_magnitude_given_z(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    mag_band: (f64, f64),
    z: f64,
    u: f64,
) -> Result<(f64, f64)> {
    let band = cosmo.band(mag_band.0, mag_band.1)?;
    let zc1 = z_crit(lf, cosmo, band.f_min)?;
    let zc2 = z_crit(lf, cosmo, band.f_max)?;
    let lum = draw_x_given_z(lf, z, zc1, zc2, u)? * lf.l_star(cosmo);
    let mag = cosmo.apparent_mag(lum, z).clamp(mag_band.0, mag_band.1);
    Ok((mag, cosmo.abs_mag(lum)))
}

/// Redshifts of `n` galaxies of a single flux `flux` (the model behind the MLEs): x = z^2 /
/// z_crit^2 has density x^(3/2) phi(x) / int x^(3/2) phi, drawn by inverting its closed-form
/// cumulative distribution (a lower incomplete gamma).
pub fn single_flux_redshifts(
    lf: &Lf,
    cosmo: &PhotometricSetup,
    flux: f64,
    n: usize,
    seed: u64,
) -> Result<Vec<f64>> {
    let zc = z_crit(lf, cosmo, flux)?;
    let total = lf.shape_moment(1.5)?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let u: f64 = rng.random();
        let target = u * total;
        // Bracket the quantile: [0, hi] with the cumulative at hi above the target.
        let mut hi = 4.0;
        while lf.shape_moment_lower(1.5, hi)? < target && hi < 1e6 {
            hi *= 2.0;
        }
        let x = invert_increasing(
            |x| lf.shape_moment_lower(1.5, x),
            |x| Ok(x.powf(1.5) * lf.shape(x)),
            0.0,
            hi,
            target,
        )?;
        out.push(zc * x.sqrt());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn galaxies_respect_the_band_and_the_luminosity_is_consistent() {
        let cosmo = PhotometricSetup::default();
        let (s, _) = Lf::paper_presets(&cosmo).unwrap();
        let spec = SyntheticSpec {
            lf: s,
            cosmo,
            mag_min: 15.27,
            mag_max: 15.65,
            z_min: 0.001,
            z_max: 0.3,
            n: 500,
            seed: 7,
        };
        let cat = flux_limited_catalog(&spec).unwrap();
        assert_eq!(cat.len(), 500);
        for g in &cat {
            assert!(g.z >= 0.001 && g.z <= 0.3);
            assert!(g.mag >= 15.27 && g.mag <= 15.65);
            // m - M = 5 log10 D + 25 to rounding (1e-9 mag).
            let dm = g.mag - g.abs_mag - 5.0 * cosmo.distance(g.z).log10() - 25.0;
            assert!(dm.abs() < 1e-9, "{dm}");
        }
        // Deterministic for a seed.
        assert_eq!(cat, flux_limited_catalog(&spec).unwrap());
        let bad = SyntheticSpec {
            mag_min: 16.0,
            ..spec
        };
        assert!(flux_limited_catalog(&bad).is_err());
    }
}
