//! Luminosity functions: Schechter (1976) and the mass-luminosity ("M-L") function of
//! Zaninetti (2008), in luminosity and in absolute magnitude, with the h-scaling of the
//! published tables (M -> M - 5 log10 h, Phi* -> Phi* h^3).
//!
//! Both are written as density * phi(x) / L* with x = L / L* and a dimensionless shape phi, so
//! the N(z) and MLE code is shared: Schechter phi(x) = x^alpha e^-x; M-L
//! phi(x) = x^((c-a)/a) exp(-x^(1/a)) / (a Gamma(c)).

use super::flux::PhotometricSetup;
use crate::error::{Error, Result};
use crate::numeric::incomplete::{gamma_fn, lower_gamma, upper_gamma};
use std::f64::consts::LN_10;

/// The Schechter function Phi(L) = (Phi*/L*) (L/L*)^alpha exp(-L/L*).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Schechter {
    /// M* [mag] at the setup's h.
    pub m_star: f64,
    pub alpha: f64,
    /// Phi* [Mpc^-3] at the setup's h.
    pub phi_star: f64,
}

/// The M-L function Psi(L) = (Psi*/(L* a Gamma(c))) (L/L*)^((c-a)/a) exp(-(L/L*)^(1/a)).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MassLuminosity {
    /// M* [mag] at the setup's h.
    pub m_star: f64,
    /// Dimensionality of the fragmentation (> 0).
    pub c: f64,
    /// 1/a is the mass-luminosity exponent (> 0).
    pub a: f64,
    /// Psi* [Mpc^-3] at the setup's h (the total number density: the function is normalised).
    pub psi_star: f64,
}

impl Schechter {
    /// From the tables' h-units: M* - 5 log10 h [mag], alpha, Phi* [h^3 Mpc^-3].
    pub fn from_h_units(m_star_h: f64, alpha: f64, phi_star_h3: f64, h: f64) -> Result<Self> {
        finite("m_star", m_star_h)?;
        finite("alpha", alpha)?;
        positive("phi_star", phi_star_h3)?;
        positive("h", h)?;
        Ok(Schechter {
            m_star: m_star_h + 5.0 * h.log10(),
            alpha,
            phi_star: phi_star_h3 * h.powi(3),
        })
    }

    /// 2dFGRS, Madgwick et al. (2002), Table 3 line 1 (the paper's Table `parameters`):
    /// M* - 5 log10 h = -19.79, alpha = -1.19, Phi* = 1.59e-2 h^3 Mpc^-3.
    pub fn madgwick2002(h: f64) -> Result<Self> {
        Self::from_h_units(-19.79, -1.19, 1.59e-2, h)
    }
}

impl MassLuminosity {
    /// From the tables' h-units: M* - 5 log10 h [mag], c, a, Psi* [h^3 Mpc^-3].
    pub fn from_h_units(m_star_h: f64, c: f64, a: f64, psi_star_h3: f64, h: f64) -> Result<Self> {
        finite("m_star", m_star_h)?;
        positive("c", c)?;
        positive("a", a)?;
        positive("psi_star", psi_star_h3)?;
        positive("h", h)?;
        Ok(MassLuminosity {
            m_star: m_star_h + 5.0 * h.log10(),
            c,
            a,
            psi_star: psi_star_h3 * h.powi(3),
        })
    }

    /// 2dFGRS triplet of the paper's Table `para_physical`: c = 0.1, M* - 5 log10 h = -19,
    /// Psi* = 0.4 h^3 Mpc^-3, a = 1.3.
    pub fn zaninetti2008_2dfgrs(h: f64) -> Result<Self> {
        Self::from_h_units(-19.0, 0.1, 1.3, 0.4, h)
    }
}

/// Either luminosity function; every formula downstream is written once against this type.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "law")]
pub enum Lf {
    Schechter(Schechter),
    Ml(MassLuminosity),
}

impl Lf {
    /// The two 2dFGRS presets of the paper at the setup's h: (Schechter, M-L).
    pub fn paper_presets(cosmo: &PhotometricSetup) -> Result<(Lf, Lf)> {
        Ok((
            Lf::Schechter(Schechter::madgwick2002(cosmo.h)?),
            Lf::Ml(MassLuminosity::zaninetti2008_2dfgrs(cosmo.h)?),
        ))
    }

    /// Short name used in keys and legends: "schechter" or "ml".
    pub fn key(&self) -> &'static str {
        match self {
            Lf::Schechter(_) => "schechter",
            Lf::Ml(_) => "ml",
        }
    }

    /// Characteristic absolute magnitude M* [mag].
    pub fn m_star(&self) -> f64 {
        match self {
            Lf::Schechter(s) => s.m_star,
            Lf::Ml(m) => m.m_star,
        }
    }

    /// Normalisation Phi* or Psi* [Mpc^-3].
    pub fn density(&self) -> f64 {
        match self {
            Lf::Schechter(s) => s.phi_star,
            Lf::Ml(m) => m.psi_star,
        }
    }

    /// L* [L_sun] = 10^(0.4 (M_sun - M*)).
    pub fn l_star(&self, cosmo: &PhotometricSetup) -> f64 {
        cosmo.luminosity(self.m_star())
    }

    /// Dimensionless shape phi(x), x = L / L*: Phi(L) = density phi(L/L*) / L*.
    pub fn shape(&self, x: f64) -> f64 {
        if !(x > 0.0) {
            return 0.0;
        }
        match self {
            Lf::Schechter(s) => (s.alpha * x.ln() - x).exp(),
            Lf::Ml(m) => {
                let lx = x.ln();
                ((m.c - m.a) / m.a * lx - (lx / m.a).exp()).exp() / (m.a * gamma_fn(m.c))
            }
        }
    }

    /// int_x^inf phi(t) dt: Schechter Gamma(alpha + 1, x); M-L Gamma(c, x^(1/a)) / Gamma(c).
    pub fn shape_upper(&self, x: f64) -> Result<f64> {
        match self {
            Lf::Schechter(s) => upper_gamma(s.alpha + 1.0, x),
            Lf::Ml(m) => Ok(upper_gamma(m.c, x.powf(1.0 / m.a))? / gamma_fn(m.c)),
        }
    }

    /// int_0^X t^p phi(t) dt: Schechter gamma(alpha + 1 + p, X); M-L
    /// gamma(c + a p, X^(1/a)) / Gamma(c). Needs the order to be positive.
    pub fn shape_moment_lower(&self, p: f64, x: f64) -> Result<f64> {
        let (order, arg, norm) = self.moment_order(p, x)?;
        Ok(lower_gamma(order, arg)? / norm)
    }

    /// int_0^inf t^p phi(t) dt: Schechter Gamma(alpha + 1 + p); M-L Gamma(c + a p) / Gamma(c).
    pub fn shape_moment(&self, p: f64) -> Result<f64> {
        let (order, _, norm) = self.moment_order(p, 1.0)?;
        Ok(gamma_fn(order) / norm)
    }

    fn moment_order(&self, p: f64, x: f64) -> Result<(f64, f64, f64)> {
        let (order, arg, norm) = match self {
            Lf::Schechter(s) => (s.alpha + 1.0 + p, x, 1.0),
            Lf::Ml(m) => (m.c + m.a * p, x.powf(1.0 / m.a), gamma_fn(m.c)),
        };
        if order > 0.0 {
            Ok((order, arg, norm))
        } else {
            Err(Error::param(
                "alpha",
                self.slope_param(),
                format!("the moment of order {p} of this luminosity function diverges"),
            ))
        }
    }

    fn slope_param(&self) -> f64 {
        match self {
            Lf::Schechter(s) => s.alpha,
            Lf::Ml(m) => m.c,
        }
    }

    /// Phi(L) [Mpc^-3 L_sun^-1].
    pub fn per_luminosity(&self, lum: f64, cosmo: &PhotometricSetup) -> f64 {
        let ls = self.l_star(cosmo);
        self.density() * self.shape(lum / ls) / ls
    }

    /// Phi(M) [Mpc^-3 mag^-1] = 0.4 ln 10 density x phi(x), x = 10^(0.4 (M* - M)).
    pub fn per_magnitude(&self, abs_mag: f64) -> f64 {
        let x = 10f64.powf(0.4 * (self.m_star() - abs_mag));
        0.4 * LN_10 * self.density() * x * self.shape(x)
    }

    /// Number density [Mpc^-3] of galaxies with L in [l1, l2] (closed form).
    pub fn number_density(&self, l1: f64, l2: f64, cosmo: &PhotometricSetup) -> Result<f64> {
        if !(l1 > 0.0 && l1 <= l2) {
            return Err(Error::param("l1", l1, "need 0 < l1 <= l2"));
        }
        let ls = self.l_star(cosmo);
        Ok(self.density() * (self.shape_upper(l1 / ls)? - self.shape_upper(l2 / ls)?))
    }

    /// Luminosity density [L_sun Mpc^-3] = density L* int x phi(x) dx (finite for both laws).
    ///
    /// ```
    /// use voronet::photometry::{Lf, PhotometricSetup, Schechter};
    /// let setup = PhotometricSetup::default(); // H0 = 62.3, M_sun = 5.33
    /// let s = Schechter::madgwick2002(setup.h)?;
    /// let lf = Lf::Schechter(s);
    /// // Schechter: j = Phi* L* Gamma(alpha + 2), Gamma(0.81) = 1.1531805660312517.
    /// let j = lf.luminosity_density(&setup)?;
    /// let closed = s.phi_star * lf.l_star(&setup) * 1.153_180_566_031_251_7;
    /// assert!((j / closed - 1.0).abs() < 1e-12);
    /// // Phi(M) dM = Phi(L) dL: Phi(M) = 0.4 ln 10 L Phi(L) at the L of M.
    /// let m = -20.5;
    /// let lum = 10f64.powf(0.4 * (setup.msun - m));
    /// let ratio = lf.per_magnitude(m) / (0.4 * std::f64::consts::LN_10 * lum * lf.per_luminosity(lum, &setup));
    /// assert!((ratio - 1.0).abs() < 1e-12);
    /// # Ok::<(), voronet::Error>(())
    /// ```
    pub fn luminosity_density(&self, cosmo: &PhotometricSetup) -> Result<f64> {
        Ok(self.density() * self.l_star(cosmo) * self.shape_moment(1.0)?)
    }

    /// z_pos-max / z_crit for a single flux: Schechter sqrt(alpha + 2) (eq. massimoschecher),
    /// M-L (c + a)^(a/2) (eq. zmassimomia). Needs alpha > -2 (resp. c + a > 0).
    pub fn zpos_factor(&self) -> Result<f64> {
        match self {
            Lf::Schechter(s) => {
                if s.alpha > -2.0 {
                    Ok((s.alpha + 2.0).sqrt())
                } else {
                    Err(Error::param(
                        "alpha",
                        s.alpha,
                        "z_pos-max = z_crit sqrt(alpha + 2) needs alpha > -2",
                    ))
                }
            }
            Lf::Ml(m) => Ok((m.c + m.a).powf(m.a / 2.0)),
        }
    }
}

fn finite(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::param(name, v, "must be finite"))
    }
}

fn positive(name: &'static str, v: f64) -> Result<()> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(Error::param(name, v, "must be positive"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        crate::numeric::integrate_de(f, a, b, 1e-13)
    }

    #[test]
    fn h_scaling_of_the_presets() {
        // M* - 5 log10 h = -19.79 at h = 0.623 is -19.79 + 5 log10 0.623 = -20.8176;
        // Phi* = 1.59e-2 * 0.623^3 = 3.8447e-3 Mpc^-3 (exact arithmetic, 1e-12).
        let s = Schechter::madgwick2002(0.623).unwrap();
        assert!((s.m_star - (-19.79 + 5.0 * 0.623f64.log10())).abs() < 1e-12);
        assert!((s.m_star + 20.8176).abs() < 1e-4);
        assert!((s.phi_star - 1.59e-2 * 0.623f64.powi(3)).abs() < 1e-15);
        let m = MassLuminosity::zaninetti2008_2dfgrs(1.0).unwrap();
        assert_eq!((m.m_star, m.psi_star), (-19.0, 0.4));
    }

    #[test]
    fn integrals_in_luminosity_and_magnitude_agree_with_closed_forms() {
        // Number density in [0.1 L*, 10 L*] three ways: closed form (incomplete gammas),
        // quadrature of Phi(L) dL, quadrature of Phi(M) dM. 1e-10 relative.
        let cosmo = PhotometricSetup::default();
        let (s, m) = Lf::paper_presets(&cosmo).unwrap();
        for lf in [s, m] {
            let ls = lf.l_star(&cosmo);
            let closed = lf.number_density(0.1 * ls, 10.0 * ls, &cosmo).unwrap();
            let by_l = quad(|l| lf.per_luminosity(l, &cosmo), 0.1 * ls, 10.0 * ls);
            let (m_bright, m_faint) = (lf.m_star() - 2.5, lf.m_star() + 2.5);
            let by_m = quad(|mm| lf.per_magnitude(mm), m_bright, m_faint);
            assert!((closed / by_l - 1.0).abs() < 1e-10, "{}", lf.key());
            assert!((closed / by_m - 1.0).abs() < 1e-10, "{}", lf.key());
        }
    }

    #[test]
    fn ml_function_is_normalised_to_psi_star() {
        // int_x0^inf phi = Gamma(c, x0^(1/a)) / Gamma(c) checked by quadrature in u = ln x
        // (upper tail beyond e^6 is < 1e-40); as x0 -> 0 it tends to 1, the analytic remainder
        // being x0^(c/a) / ((c/a) a Gamma(c)) to leading order.
        let cosmo = PhotometricSetup::default();
        let (_, ml) = Lf::paper_presets(&cosmo).unwrap();
        for x0 in [1e-8f64, 0.1, 2.0] {
            let q = quad(|u| ml.shape(u.exp()) * u.exp(), x0.ln(), 6.0);
            let closed = ml.shape_upper(x0).unwrap();
            assert!(
                (q / closed - 1.0).abs() < 1e-10,
                "x0 = {x0}: {q} vs {closed}"
            );
        }
        let Lf::Ml(m) = ml else { unreachable!() };
        let x0: f64 = 1e-30;
        let tail = x0.powf(m.c / m.a) / (m.c / m.a * m.a * gamma_fn(m.c));
        let rest = 1.0 - ml.shape_upper(x0).unwrap();
        assert!((rest / tail - 1.0).abs() < 1e-3, "{rest} vs {tail}");
        assert!((ml.shape_upper(0.0).unwrap() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn luminosity_density_closed_form() {
        // j = Phi* L* Gamma(alpha + 2) for Schechter: quadrature of L Phi(L) over ln L.
        let cosmo = PhotometricSetup::default();
        let (s, _) = Lf::paper_presets(&cosmo).unwrap();
        let ls = s.l_star(&cosmo);
        let j = s.luminosity_density(&cosmo).unwrap();
        let q = quad(
            |u| {
                let l = ls * u.exp();
                l * l * s.per_luminosity(l, &cosmo)
            },
            -40.0,
            5.0,
        );
        assert!((j / q - 1.0).abs() < 1e-9);
    }

    #[test]
    fn invalid_parameters() {
        assert!(Schechter::from_h_units(-19.79, -1.19, -1.0, 0.7).is_err());
        assert!(MassLuminosity::from_h_units(-19.0, 0.0, 1.3, 0.4, 0.7).is_err());
        let bad = Lf::Schechter(Schechter::from_h_units(-19.79, -2.0, 1e-2, 1.0).unwrap());
        assert!(bad.zpos_factor().is_err());
        assert!(bad.shape_moment(0.0).is_err());
    }
}
