//! Incomplete gamma functions of any real order (the band integrals of N(z) need the upper one
//! at order alpha + 1, negative for the 2dFGRS Schechter law, which statrs 0.19 rejects).
//!
//! Method: for x >= 1 (or x >= s + 1 when s > 0) the Legendre continued fraction (modified
//! Lentz), valid for every real order; below that, the power series of the lower function for
//! a positive order, and for s <= 0 the downward recurrence
//! Gamma(t - 1, x) = (Gamma(t, x) - x^(t-1) e^(-x)) / (t - 1) from an order in (0, 1] (or from
//! E1 = Gamma(0, x) when s is an integer). Relative accuracy is ~1e-14 for the orders used here;
//! for an order within d of an integer <= 0 the recurrence start loses about log10(1/d) digits.

use crate::error::{Error, Result};
use statrs::function::gamma::gamma;

const EPS: f64 = 1e-16;
const MAX_ITER: usize = 10_000;
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// Upper incomplete gamma Gamma(s, x) = int_x^inf t^(s-1) e^(-t) dt for any real `s` and
/// x > 0 (x = 0 is allowed for s > 0, giving Gamma(s)).
///
/// ```
/// use voronet::numeric::incomplete::upper_gamma;
/// // Gamma(0, 1) = E1(1) = 0.2193839343955203; a negative order by the recurrence:
/// // Gamma(-1/2, 1) = 2 (e^-1 - sqrt(pi) erfc(1)) = 0.17814771178156075.
/// assert!((upper_gamma(0.0, 1.0)? - 0.219_383_934_395_520_3).abs() < 1e-14);
/// assert!((upper_gamma(-0.5, 1.0)? - 0.178_147_711_781_560_75).abs() < 1e-14);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn upper_gamma(s: f64, x: f64) -> Result<f64> {
    if !s.is_finite() {
        return Err(Error::param("s", s, "the order must be finite"));
    }
    if !(x >= 0.0) {
        return Err(Error::param("x", x, "the argument must be >= 0"));
    }
    if x.is_infinite() {
        return Ok(0.0);
    }
    if x == 0.0 {
        return if s > 0.0 {
            Ok(gamma(s))
        } else {
            Err(Error::param(
                "x",
                x,
                format!("Gamma({s}, 0) diverges for an order <= 0"),
            ))
        };
    }
    if s > 0.0 {
        if x < s + 1.0 {
            Ok(gamma(s) - lower_series(s, x))
        } else {
            Ok(upper_cf(s, x))
        }
    } else if x >= 1.0 {
        Ok(upper_cf(s, x))
    } else {
        // Start at t0 in (0, 1] (or 0 when s is an integer) and recur down to s.
        let n = (-s).floor();
        let is_int = s == -n;
        let (mut t, mut g) = if is_int {
            (0.0, e1_series(x))
        } else {
            let t0 = s + n + 1.0;
            (t0, gamma(t0) - lower_series(t0, x))
        };
        while t > s + 0.5 {
            let tm1 = t - 1.0;
            g = (g - (tm1 * x.ln() - x).exp()) / tm1;
            t = tm1;
        }
        Ok(g)
    }
}

/// Lower incomplete gamma gamma(s, x) = int_0^x t^(s-1) e^(-t) dt for s > 0, x >= 0.
///
/// ```
/// use voronet::numeric::incomplete::lower_gamma;
/// // gamma(2, x) = 1 - (1 + x) e^-x.
/// let x: f64 = 1.5;
/// assert!((lower_gamma(2.0, x)? - (1.0 - (1.0 + x) * (-x).exp())).abs() < 1e-15);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn lower_gamma(s: f64, x: f64) -> Result<f64> {
    if !(s > 0.0) || !s.is_finite() {
        return Err(Error::param(
            "s",
            s,
            "the lower incomplete gamma needs a positive order",
        ));
    }
    if !(x >= 0.0) {
        return Err(Error::param("x", x, "the argument must be >= 0"));
    }
    if x == 0.0 {
        return Ok(0.0);
    }
    if x.is_infinite() {
        return Ok(gamma(s));
    }
    if x < s + 1.0 {
        Ok(lower_series(s, x))
    } else {
        Ok(gamma(s) - upper_cf(s, x))
    }
}

/// Complete gamma function (statrs' Lanczos approximation).
pub fn gamma_fn(s: f64) -> f64 {
    gamma(s)
}

/// gamma(s, x) = x^s e^-x sum_n x^n / (s (s+1) ... (s+n)), s > 0.
fn lower_series(s: f64, x: f64) -> f64 {
    super::gamma::lower_series(s, x) * (s * x.ln() - x).exp()
}

/// Legendre continued fraction for Gamma(s, x), any real s, x > 0 (modified Lentz).
fn upper_cf(s: f64, x: f64) -> f64 {
    (s * x.ln() - x).exp() * super::gamma::legendre_cf(s, x)
}

/// E1(x) = Gamma(0, x) = -gamma_E - ln x - sum_k (-x)^k / (k k!), for 0 < x < 1.
fn e1_series(x: f64) -> f64 {
    let mut sum = 0.0;
    let mut term = 1.0;
    for k in 1..MAX_ITER {
        term *= -x / k as f64;
        let add = term / k as f64;
        sum += add;
        if add.abs() < EPS * sum.abs().max(1e-300) {
            break;
        }
    }
    -EULER_GAMMA - x.ln() - sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gamma(s, x) by tanh-sinh quadrature of t^s e^-t dw over t = x e^w: w in [0, w1] with
    /// t(w1) = e^3 max(x, 1), then the tail by w = w1 + v / (1 - v).
    fn upper_by_quadrature(s: f64, x: f64) -> f64 {
        let g = |w: f64| {
            let t = x * w.exp();
            (s * t.ln() - t).exp()
        };
        let w1 = (x.max(1.0) / x).ln() + 3.0;
        let tail = |v: f64| {
            if v >= 1.0 {
                return 0.0;
            }
            g(w1 + v / (1.0 - v)) / ((1.0 - v) * (1.0 - v))
        };
        use quadrature::double_exponential::integrate as de;
        let rough = de(g, 0.0, w1, 1e-6).integral + de(tail, 0.0, 1.0, 1e-6).integral;
        let tol = 1e-15 * rough.abs();
        de(g, 0.0, w1, tol).integral + de(tail, 0.0, 1.0, tol).integral
    }

    #[test]
    fn upper_gamma_matches_mpmath() {
        // Reference values from mpmath 1.3 gammainc(s, x) at 20 digits; 1e-13 relative.
        for &(s, x, r) in &[
            (-0.19, 1e-4, 24.217_651_495_044_766),
            (-0.19, 0.5, 0.567_776_910_658_753_3),
            (-0.19, 3.0, 0.010_161_990_185_668_805),
            (-1.19, 0.2, 3.496_369_718_624_691_4),
            (-2.5, 0.7, 0.351_182_966_089_113_55),
            (0.1, 0.05, 2.135_414_919_690_309),
        ] {
            let a = upper_gamma(s, x).unwrap();
            assert!(((a - r) / r).abs() < 1e-13, "Gamma({s},{x}) = {a} vs {r}");
        }
    }

    #[test]
    fn upper_gamma_matches_quadrature_for_negative_and_positive_orders() {
        // Independent numerics: 1e-11 relative, the quadrature's own accuracy at this target.
        for &s in &[-2.5, -1.19, -0.19, -0.5, 0.0, 0.1, 0.81, 1.0, 2.3, 5.0] {
            for &x in &[1e-4, 0.01, 0.3, 0.99, 1.0, 2.5, 10.0, 40.0] {
                let a = upper_gamma(s, x).unwrap();
                let q = upper_by_quadrature(s, x);
                assert!(
                    ((a - q) / q).abs() < 1e-11,
                    "Gamma({s},{x}) = {a} vs quadrature {q}"
                );
            }
        }
    }

    #[test]
    fn upper_gamma_closed_forms() {
        // Gamma(1, x) = e^-x; Gamma(0.5, x) = sqrt(pi) erfc(sqrt x); Gamma(-1, x) =
        // e^-x / x - E1(x) with E1(1) = 0.219383934395520 (Abramowitz & Stegun 5.1).
        for &x in &[0.1, 1.0, 7.0] {
            let a = upper_gamma(1.0, x).unwrap();
            assert!((a / (-x).exp() - 1.0).abs() < 1e-14);
        }
        let e1 = upper_gamma(0.0, 1.0).unwrap();
        assert!((e1 - 0.219_383_934_395_520_3).abs() < 1e-14);
        let gm1 = upper_gamma(-1.0, 1.0).unwrap();
        assert!((gm1 - ((-1.0f64).exp() - 0.219_383_934_395_520_3)).abs() < 1e-14);
        // statrs' regularised upper gamma (independent code) for positive orders.
        for &(s, x) in &[(0.81, 0.5), (2.31, 3.0), (1.31, 0.2)] {
            let ours = upper_gamma(s, x).unwrap();
            let theirs = statrs::function::gamma::gamma_ur(s, x) * gamma(s);
            assert!(((ours - theirs) / theirs).abs() < 1e-13);
        }
    }

    #[test]
    fn recurrence_identity_holds() {
        // Gamma(s+1, x) = s Gamma(s, x) + x^s e^-x, across the branch boundary x = 1.
        for &s in &[-1.19, -0.19, 0.3] {
            for &x in &[0.5, 0.999, 1.001, 3.0] {
                let lhs = upper_gamma(s + 1.0, x).unwrap();
                let rhs = s * upper_gamma(s, x).unwrap() + x.powf(s) * (-x).exp();
                assert!(((lhs - rhs) / lhs).abs() < 1e-13, "s={s} x={x}");
            }
        }
    }

    #[test]
    fn lower_plus_upper_is_complete_gamma() {
        for &(s, x) in &[(1.31, 0.7), (2.05, 9.0), (0.1, 0.01)] {
            let sum = lower_gamma(s, x).unwrap() + upper_gamma(s, x).unwrap();
            assert!((sum / gamma(s) - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert!(upper_gamma(-0.5, 0.0).is_err());
        assert!(upper_gamma(1.0, -1.0).is_err());
        assert!(upper_gamma(f64::NAN, 1.0).is_err());
        assert!(lower_gamma(-0.5, 1.0).is_err());
    }
}
