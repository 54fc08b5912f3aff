//! Weighted linear least squares for a straight line, y = a + b x, by the normal equations
//! (A^T W A) p = A^T W y solved with nalgebra's Cholesky factorisation. The inverse of the
//! normal matrix is the parameters' formal covariance. Used by the correlation-function power
//! law fit and the lattice method's convergence order.

use crate::error::{Error, Result};
use nalgebra::{Matrix2, Vector2};

/// A fitted line y = a + b x with the formal (unscaled) covariance of (a, b).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    pub a: f64,
    pub b: f64,
    pub var_a: f64,
    pub var_b: f64,
    pub cov_ab: f64,
    /// Sum of squared normalised residuals ((y - a - b x) / s)^2.
    pub chi2: f64,
    /// Number of points fitted.
    pub points: usize,
}

/// Fits y = a + b x to the points (x_i, y_i), each with error s_i on y (`None`: unit errors).
///
/// Errors: fewer than two points, slices of unequal length, an error that is not finite and
/// positive, or points on a single abscissa (the normal matrix is singular).
///
/// ```
/// use voronet::numeric::lsq::fit_line;
/// // Three unit-error points on y = 1 + 2 x: exact parameters, chi^2 = 0, and the closed-form
/// // variances var_b = 1 / sum (x - mean)^2 = 1/2, var_a = sum x^2 / (n sum (x - mean)^2) = 5/6.
/// let f = fit_line(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0], None).unwrap();
/// assert!((f.a - 1.0).abs() < 1e-14 && (f.b - 2.0).abs() < 1e-14);
/// assert!(f.chi2 < 1e-26);
/// assert!((f.var_b - 0.5).abs() < 1e-14 && (f.var_a - 5.0 / 6.0).abs() < 1e-14);
/// assert!((f.cov_ab + 0.5).abs() < 1e-14); // -mean / sum (x - mean)^2
/// ```
pub fn fit_line(x: &[f64], y: &[f64], s: Option<&[f64]>) -> Result<LineFit> {
    if x.len() < 2 || x.len() != y.len() || s.is_some_and(|s| s.len() != x.len()) {
        return Err(Error::param(
            "fit",
            x.len(),
            "need at least two points, with as many ordinates (and errors) as abscissae",
        ));
    }
    let mut normal = Matrix2::<f64>::zeros();
    let mut rhs = Vector2::<f64>::zeros();
    for i in 0..x.len() {
        let si = s.map_or(1.0, |s| s[i]);
        if !(si > 0.0 && si.is_finite()) {
            return Err(Error::param(
                "fit",
                si,
                format!("error of point {i} must be finite and > 0"),
            ));
        }
        let w = 1.0 / (si * si);
        let row = Vector2::new(1.0, x[i]);
        normal += w * row * row.transpose();
        rhs += w * y[i] * row;
    }
    let cov = normal
        .cholesky()
        .map(|c| c.inverse())
        .filter(|c| c.iter().all(|v| v.is_finite()))
        .ok_or_else(|| Error::param("fit", x[0], "points have a single abscissa"))?;
    let p = cov * rhs;
    let (a, b) = (p[0], p[1]);
    let chi2 = (0..x.len())
        .map(|i| ((y[i] - a - b * x[i]) / s.map_or(1.0, |s| s[i])).powi(2))
        .sum();
    Ok(LineFit {
        a,
        b,
        var_a: cov[(0, 0)],
        var_b: cov[(1, 1)],
        cov_ab: cov[(0, 1)],
        chi2,
        points: x.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_abscissa_is_an_error() {
        // The normal matrix [[3, 3], [3, 3]] is singular.
        assert!(fit_line(&[1.0, 1.0, 1.0], &[0.0, 1.0, 2.0], None).is_err());
        assert!(fit_line(&[1.0], &[0.0], None).is_err());
        assert!(fit_line(&[0.0, 1.0], &[0.0, 1.0], Some(&[1.0, 0.0])).is_err());
    }

    #[test]
    fn weights_match_the_closed_form() {
        // Weighted sums: S = sum w, Sx, Sxx, Sy, Sxy; b = (S Sxy - Sx Sy) / D, D = S Sxx - Sx^2.
        let (x, y, s) = (
            [0.5, 1.5, 2.0, 4.0],
            [1.0, 2.5, 2.0, 5.5],
            [0.1, 0.3, 0.2, 0.5],
        );
        let f = fit_line(&x, &y, Some(&s)).unwrap();
        let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..4 {
            let w = 1.0 / (s[i] * s[i]);
            sw += w;
            sx += w * x[i];
            sy += w * y[i];
            sxx += w * x[i] * x[i];
            sxy += w * x[i] * y[i];
        }
        let d = sw * sxx - sx * sx;
        let rel = |u: f64, v: f64| (u - v).abs() / v.abs();
        assert!(rel(f.b, (sw * sxy - sx * sy) / d) < 1e-12);
        assert!(rel(f.a, (sxx * sy - sx * sxy) / d) < 1e-12);
        assert!(rel(f.var_a, sxx / d) < 1e-12 && rel(f.var_b, sw / d) < 1e-12);
        assert!(rel(f.cov_ab, -sx / d) < 1e-12);
    }
}
