//! Closed forms of the 3D Poisson-Voronoi tessellation at seed density lambda (Meijering 1953;
//! the volume variance from Kumar et al. 1992), written once for the paper, the tests and the
//! examples.
//!
//! ```
//! use voronet::stats::poisson_voronoi as pv;
//! assert!((pv::mean_faces() - 15.5354).abs() < 1e-4);
//! // S_V = (32 pi / 3)^(1/3) Gamma(5/3) lambda^(1/3) = 2.9104 at unit density.
//! assert!((pv::face_area_per_volume(1.0) - 2.9104).abs() < 1e-4);
//! // Each face bounds two cells: the mean cell surface is 2 S_V / lambda.
//! assert!((pv::mean_cell_area(1.0) - 2.0 * pv::face_area_per_volume(1.0)).abs() < 1e-12);
//! ```

use std::f64::consts::PI;

/// Gamma(5/3), to 16 digits.
pub const GAMMA_5_3: f64 = 0.902_745_292_950_933_6;
/// Gamma(4/3), to 16 digits.
pub const GAMMA_4_3: f64 = 0.892_979_511_569_249_2;
/// Variance of the normalised cell volume V / <V> (Kumar et al. 1992, simulation, +-0.0005).
pub const VAR_NORM_VOLUME: f64 = 0.1790;

/// Mean number of faces of a cell, 2 + 48 pi^2 / 35 = 15.5354.
pub fn mean_faces() -> f64 {
    2.0 + 48.0 * PI * PI / 35.0
}

/// Mean number of vertices of a cell, 96 pi^2 / 35 = 27.0709.
pub fn mean_vertices() -> f64 {
    96.0 * PI * PI / 35.0
}

/// Face area per unit volume S_V = (32 pi / 3)^(1/3) Gamma(5/3) lambda^(1/3) (each face once).
pub fn face_area_per_volume(lambda: f64) -> f64 {
    (32.0 * PI / 3.0).cbrt() * GAMMA_5_3 * lambda.cbrt()
}

/// Mean surface area of a cell, (256 pi / 3)^(1/3) Gamma(5/3) lambda^(-2/3) = 2 S_V / lambda.
pub fn mean_cell_area(lambda: f64) -> f64 {
    (256.0 * PI / 3.0).cbrt() * GAMMA_5_3 * lambda.powf(-2.0 / 3.0)
}

/// Edge length per unit volume L_V = (16 / 15) (3 / 4)^(1/3) pi^(5/3) Gamma(4/3) lambda^(2/3).
///
/// ```
/// use voronet::stats::poisson_voronoi::edge_length_per_volume;
/// // L_V = 5.8319 lambda^(2/3) (Okabe et al. 2000, Table 5.5.1); it scales as lambda^(2/3).
/// assert!((edge_length_per_volume(1.0) - 5.8319).abs() < 1e-4);
/// assert!((edge_length_per_volume(8.0) / edge_length_per_volume(1.0) - 4.0).abs() < 1e-12);
/// ```
pub fn edge_length_per_volume(lambda: f64) -> f64 {
    16.0 / 15.0 * 0.75f64.cbrt() * PI.powf(5.0 / 3.0) * GAMMA_4_3 * lambda.powf(2.0 / 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_constants_match_statrs() {
        // statrs' Lanczos gamma is accurate to ~1e-15 relative here.
        let g = statrs::function::gamma::gamma;
        assert!((GAMMA_5_3 / g(5.0 / 3.0) - 1.0).abs() < 1e-14);
        assert!((GAMMA_4_3 / g(4.0 / 3.0) - 1.0).abs() < 1e-14);
    }
}
