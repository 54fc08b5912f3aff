//! Regularised incomplete gamma functions P(a, x) and Q(a, x) = 1 - P(a, x) for a > 0, with
//! their natural logarithms, which stay finite far in the tail where the values underflow.
//!
//! Method: the prefactor x^a e^(-x) / Gamma(a) is kept as a logarithm; below x = a + 1 the power
//! series of P, above it the Legendre continued fraction of Q (modified Lentz). The complement
//! is formed only on the side where it is not small (ln_1p), so both ln P and ln Q keep full
//! relative accuracy (~1e-14) from the body to x of many thousands, where statrs 0.19's
//! `gamma_ur` returns 0 (docs/voids.md gives the measured comparison).

use statrs::function::gamma::ln_gamma;

const EPS: f64 = 1e-16;
const MAX_ITER: usize = 100_000;
const TINY: f64 = 1e-300;

/// ln of x^a e^(-x) / Gamma(a) (the common prefactor of both expansions).
fn ln_prefactor(a: f64, x: f64) -> f64 {
    a * x.ln() - x - ln_gamma(a)
}

/// The series S(a, x) = sum_n x^n / (a (a+1) ... (a+n)) with gamma(a, x) = x^a e^(-x) S(a, x),
/// a > 0 (fast for x < a + 1; shared with [`super::incomplete`]).
pub(crate) fn lower_series(a: f64, x: f64) -> f64 {
    let mut term = 1.0 / a;
    let mut sum = term;
    let mut ap = a;
    for _ in 0..MAX_ITER {
        ap += 1.0;
        term *= x / ap;
        sum += term;
        if term.abs() < sum.abs() * EPS {
            break;
        }
    }
    sum
}

/// The Legendre continued fraction C(a, x) with Gamma(a, x) = x^a e^(-x) C(a, x), for any real
/// a and x > 0, converging fast for x >= a + 1 (modified Lentz; shared with
/// [`super::incomplete`]).
pub(crate) fn legendre_cf(a: f64, x: f64) -> f64 {
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..MAX_ITER {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + an / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// Checks a > 0 finite and x >= 0 (x = +inf allowed).
fn valid(a: f64, x: f64) -> bool {
    a.is_finite() && a > 0.0 && x >= 0.0
}

/// (ln P(a, x), ln Q(a, x)); NaN for a <= 0, non-finite a, or x < 0 / NaN.
pub(crate) fn ln_gamma_pq(a: f64, x: f64) -> (f64, f64) {
    if !valid(a, x) {
        return (f64::NAN, f64::NAN);
    }
    if x == 0.0 {
        return (f64::NEG_INFINITY, 0.0);
    }
    if x.is_infinite() {
        return (0.0, f64::NEG_INFINITY);
    }
    let lf = ln_prefactor(a, x);
    if x < a + 1.0 {
        let lp = lf + lower_series(a, x).ln();
        (lp, (-lp.exp()).ln_1p())
    } else {
        let lq = lf + legendre_cf(a, x).ln();
        ((-lq.exp()).ln_1p(), lq)
    }
}

/// ln P(a, x), the log of the regularised lower incomplete gamma (a CDF for shape a, rate 1).
pub fn ln_gamma_p(a: f64, x: f64) -> f64 {
    ln_gamma_pq(a, x).0
}

/// ln Q(a, x), the log of the regularised upper incomplete gamma (the survival function).
pub fn ln_gamma_q(a: f64, x: f64) -> f64 {
    ln_gamma_pq(a, x).1
}

/// P(a, x) (0 where it underflows; use [`ln_gamma_p`] there).
///
/// ```
/// use voronet::numeric::gamma::{gamma_p, gamma_q};
/// // Shape 1 is the exponential law: P(1, x) = 1 - e^-x; Q(1/2, x) = erfc(sqrt x), here x = 1.
/// assert!((gamma_p(1.0, 2.0) - (1.0 - (-2.0f64).exp())).abs() < 1e-15);
/// assert!((gamma_q(0.5, 1.0) - 0.157_299_207_050_285_13).abs() < 1e-15);
/// ```
pub fn gamma_p(a: f64, x: f64) -> f64 {
    ln_gamma_p(a, x).exp()
}

/// Q(a, x) (0 where it underflows; use [`ln_gamma_q`] there).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    ln_gamma_q(a, x).exp()
}

/// Digamma psi(x) = d ln Gamma / dx (statrs' implementation).
pub use statrs::function::gamma::digamma;

/// Trigamma psi'(x) for x > 0: recurrence up to x >= 12, then the asymptotic series
/// 1/x + 1/(2x^2) + sum B_2k / x^(2k+1) (absolute error < 1e-14).
///
/// ```
/// // psi'(1) = pi^2 / 6.
/// let t = voronet::numeric::gamma::trigamma(1.0);
/// assert!((t - std::f64::consts::PI.powi(2) / 6.0).abs() < 1e-14);
/// ```
pub fn trigamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 12.0 {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    let f = 1.0 / (x * x);
    acc + 1.0 / x
        + 0.5 * f
        + f / x
            * (1.0 / 6.0 - f * (1.0 / 30.0 - f * (1.0 / 42.0 - f * (1.0 / 30.0 - f * 5.0 / 66.0))))
}
