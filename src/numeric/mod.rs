//! Small numeric solvers shared by every layer above the geometry: roots, a golden-section
//! maximiser, a bracketed Newton inversion, bisection on a sign change and two quadratures
//! (adaptive Gauss-Kronrod with a roundoff floor, two-pass tanh-sinh to a relative target),
//! plus the special functions of [`gamma`] and [`incomplete`] and the straight-line least
//! squares of [`lsq`]. Written once here so that
//! `stats`, `photometry`, `sections` and `surveys` do not import each other for them.

use crate::error::Result;

pub mod exact_sum;
pub mod gamma;
pub mod incomplete;
pub mod lsq;

/// Real roots of a t^2 + b t + c = 0 (numerically stable form; linear when a = 0).
///
/// ```
/// use voronet::numeric::quadratic_roots;
/// let mut r = quadratic_roots(1.0, -3.0, 2.0);
/// r.sort_by(f64::total_cmp);
/// assert_eq!(r, [1.0, 2.0]);
/// // t^2 - 1e8 t + 1: the small root 1e-8 keeps full accuracy (the textbook formula loses it
/// // to cancellation); the root product is 1.
/// let r = quadratic_roots(1.0, -1e8, 1.0);
/// let small = r.iter().cloned().fold(f64::INFINITY, f64::min);
/// assert!((small - 1e-8).abs() < 1e-22);
/// ```
pub fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a == 0.0 {
        return if b != 0.0 { vec![-c / b] } else { Vec::new() };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}

/// Adaptive Gauss-Kronrod (7-15) quadrature of `f` on [a, b] to absolute error `tol`;
/// `f` returns (value, roundoff scale of the value): panels stop at 20 eps times the
/// integral of the scale, below which the error estimate is only noise.
///
/// ```
/// use voronet::numeric::integrate_gk;
/// // int_0^pi sin = 2; the roundoff scale of sin x is |sin x|.
/// let v = integrate_gk(&|x: f64| (x.sin(), x.sin().abs()), 0.0, std::f64::consts::PI, 1e-13);
/// assert!((v - 2.0).abs() < 1e-12);
/// ```
pub fn integrate_gk(f: &dyn Fn(f64) -> (f64, f64), a: f64, b: f64, tol: f64) -> f64 {
    const XK: [f64; 8] = [
        0.991_455_371_120_812_6,
        0.949_107_912_342_758_5,
        0.864_864_423_359_769_1,
        0.741_531_185_599_394_4,
        0.586_087_235_467_691_1,
        0.405_845_151_377_397_2,
        0.207_784_955_007_898_5,
        0.0,
    ];
    const WK: [f64; 8] = [
        0.022_935_322_010_529_22,
        0.063_092_092_629_978_55,
        0.104_790_010_322_250_2,
        0.140_653_259_715_525_9,
        0.169_004_726_639_267_9,
        0.190_350_578_064_785_4,
        0.204_432_940_075_298_9,
        0.209_482_141_084_727_8,
    ];
    const WG: [f64; 4] = [
        0.129_484_966_168_869_7,
        0.279_705_391_489_276_7,
        0.381_830_050_505_118_9,
        0.417_959_183_673_469_4,
    ];
    /// Kronrod estimate, error estimate |K - G|, and the integral of the roundoff scale.
    fn gk(f: &dyn Fn(f64) -> (f64, f64), a: f64, b: f64) -> (f64, f64, f64) {
        let c = 0.5 * (a + b);
        let h = 0.5 * (b - a);
        let (fc, sc) = f(c);
        let mut k = WK[7] * fc;
        let mut g = WG[3] * fc;
        let mut abs = WK[7] * sc;
        for i in 0..7 {
            let ((f1, s1), (f2, s2)) = (f(c - h * XK[i]), f(c + h * XK[i]));
            k += WK[i] * (f1 + f2);
            abs += WK[i] * (s1 + s2);
            if i % 2 == 1 {
                g += WG[i / 2] * (f1 + f2);
            }
        }
        (k * h, (k - g).abs() * h.abs(), abs * h.abs())
    }
    /// Bisects until the error estimate meets the tolerance or the panel's roundoff floor, at
    /// most 30 levels deep.
    fn rec(f: &dyn Fn(f64) -> (f64, f64), a: f64, b: f64, tol: f64, depth: u32) -> f64 {
        let (k, err, abs) = gk(f, a, b);
        if err <= tol || err <= 20.0 * f64::EPSILON * abs || depth >= 30 {
            return k;
        }
        let m = 0.5 * (a + b);
        rec(f, a, m, 0.5 * tol, depth + 1) + rec(f, m, b, 0.5 * tol, depth + 1)
    }
    if a == b {
        return 0.0;
    }
    rec(f, a, b, tol, 0)
}

/// Golden-section maximiser of a unimodal `g` on [a, b], to an absolute width `tol`.
///
/// ```
/// use voronet::numeric::golden_max;
/// let x = golden_max(|x| -(x - 0.3) * (x - 0.3), 0.0, 1.0, 1e-9);
/// assert!((x - 0.3).abs() < 1e-8);
/// ```
pub fn golden_max(mut g: impl FnMut(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut gc, mut gd) = (g(c), g(d));
    while (b - a).abs() > tol {
        if gc > gd {
            b = d;
            d = c;
            gd = gc;
            c = b - r * (b - a);
            gc = g(c);
        } else {
            a = c;
            c = d;
            gc = gd;
            d = a + r * (b - a);
            gd = g(d);
        }
    }
    0.5 * (a + b)
}

/// Solves F(t) = target for an increasing F on [lo, hi] (F(lo) <= target <= F(hi)) by Newton
/// steps kept inside a shrinking bisection bracket.
///
/// ```
/// use voronet::numeric::invert_increasing;
/// // F(t) = t^3 = 2 on [0, 2]: the cube root of 2, to the 1e-13 relative step of the stop.
/// let t = invert_increasing(|t| Ok(t * t * t), |t| Ok(3.0 * t * t), 0.0, 2.0, 2.0)?;
/// assert!((t / 2f64.cbrt() - 1.0).abs() < 1e-12);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn invert_increasing(
    f: impl Fn(f64) -> Result<f64>,
    df: impl Fn(f64) -> Result<f64>,
    mut lo: f64,
    mut hi: f64,
    target: f64,
) -> Result<f64> {
    let mut t = 0.5 * (lo + hi);
    for _ in 0..200 {
        let r = f(t)? - target;
        if r > 0.0 {
            hi = t;
        } else {
            lo = t;
        }
        let d = df(t)?;
        let mut next = if d > 0.0 { t - r / d } else { f64::NAN };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - t).abs() <= 1e-13 * t.abs() || hi - lo <= 1e-15 * hi.abs() {
            return Ok(next);
        }
        t = next;
    }
    Ok(t)
}

/// Bisection on a sign change: `f(lo) > 0 > f(hi)` (e.g. a derivative through a maximum);
/// returns the midpoint once the bracket is narrower than `rel` times `hi` (at most 200 halvings).
/// Errors of `f` propagate.
///
/// ```
/// use voronet::numeric::bisect_decreasing;
/// // The derivative 1 - x of x - x^2/2 changes sign at its maximum x = 1.
/// let x = bisect_decreasing(|x| Ok(1.0 - x), 0.0, 3.0, 1e-12)?;
/// assert!((x - 1.0).abs() < 1e-11);
/// # Ok::<(), voronet::Error>(())
/// ```
pub fn bisect_decreasing(
    mut f: impl FnMut(f64) -> Result<f64>,
    mut lo: f64,
    mut hi: f64,
    rel: f64,
) -> Result<f64> {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid)? > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < rel * hi {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Tanh-sinh (double-exponential) quadrature of `f` on [a, b] to `rel` relative accuracy: a
/// rough pass fixes the scale, the second pass meets `rel` times it (0 when the rough pass is 0).
/// For integrands analytic inside (a, b), including an infinite slope at an end (sqrt x); an
/// integrable infinity at an end (x^(-1/2)) gets only about 1e-7, because the nodes next to it
/// are rounded to the end's neighbourhood. voronet integrates smooth luminosity-function terms.
///
/// ```
/// use voronet::numeric::integrate_de;
/// // int_-1^2 e^x = e^2 - e^-1 and int_0^1 sqrt(x) = 2/3, to the 1e-13 asked.
/// let v = integrate_de(f64::exp, -1.0, 2.0, 1e-13);
/// assert!((v / (2f64.exp() - (-1f64).exp()) - 1.0).abs() < 1e-13);
/// let v = integrate_de(f64::sqrt, 0.0, 1.0, 1e-13);
/// assert!((v - 2.0 / 3.0).abs() < 1e-13);
/// ```
pub fn integrate_de(f: impl Fn(f64) -> f64, a: f64, b: f64, rel: f64) -> f64 {
    let rough = quadrature::double_exponential::integrate(&f, a, b, 1e-300).integral;
    if rough == 0.0 {
        return 0.0;
    }
    quadrature::double_exponential::integrate(&f, a, b, rel * rough.abs()).integral
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_roots_are_stable_for_tiny_products() {
        // t^2 - (1e8 + 1e-8) t + 1 = (t - 1e8)(t - 1e-8): the naive formula loses the small
        // root entirely; the stable form keeps both to 1e-15 relative.
        let mut r = quadratic_roots(1.0, -(1e8 + 1e-8), 1.0);
        r.sort_by(f64::total_cmp);
        assert!((r[0] / 1e-8 - 1.0).abs() < 1e-15 && (r[1] / 1e8 - 1.0).abs() < 1e-15);
        assert_eq!(quadratic_roots(0.0, 2.0, -1.0), vec![0.5]);
        assert!(quadratic_roots(1.0, 0.0, 1.0).is_empty());
    }

    #[test]
    fn golden_section_finds_the_maximum_of_a_parabola() {
        // -(x - 0.3)^2 on [0, 1]: maximum at 0.3; the bracket closes to the tolerance.
        let m = golden_max(|x| -(x - 0.3) * (x - 0.3), 0.0, 1.0, 1e-12);
        assert!((m - 0.3).abs() < 1e-11, "{m}");
    }

    #[test]
    fn inversion_and_bisection_recover_closed_forms() {
        // F(t) = t^3 on [0, 2], target 2: t = 2^(1/3), to the 1e-13 relative stop.
        let t = invert_increasing(|t| Ok(t * t * t), |t| Ok(3.0 * t * t), 0.0, 2.0, 2.0).unwrap();
        assert!((t / 2f64.cbrt() - 1.0).abs() < 1e-12, "{t}");
        // d/dx of x e^-x is (1 - x) e^-x: decreasing sign change at x = 1.
        let x = bisect_decreasing(|x| Ok((1.0 - x) * (-x).exp()), 0.5, 3.0, 1e-13).unwrap();
        assert!((x - 1.0).abs() < 1e-12, "{x}");
    }

    #[test]
    fn quadratures_match_closed_forms() {
        // int_0^pi sin = 2 (Gauss-Kronrod, roundoff scale |sin|); int_0^1 sqrt(x) = 2/3 (tanh-sinh
        // keeps full accuracy despite the infinite slope at 0) and int_-1^2 e^x = e^2 - e^-1.
        let gk = integrate_gk(
            &|x: f64| (x.sin(), x.sin().abs()),
            0.0,
            std::f64::consts::PI,
            1e-13,
        );
        assert!((gk - 2.0).abs() < 1e-12, "{gk}");
        let de = integrate_de(|x: f64| x.sqrt(), 0.0, 1.0, 1e-12);
        assert!((de - 2.0 / 3.0).abs() < 1e-12, "{de}");
        let ex = integrate_de(f64::exp, -1.0, 2.0, 1e-13);
        assert!(
            (ex / (2f64.exp() - (-1f64).exp()) - 1.0).abs() < 1e-12,
            "{ex}"
        );
        assert_eq!(integrate_de(|_| 0.0, 0.0, 1.0, 1e-12), 0.0);
    }
}
