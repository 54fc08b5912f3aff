//! A large periodic Poisson-Voronoi run reproduces the literature's cell statistics.

use voronet::seeds::poisson;
use voronet::tessellate::{Domain, Options, cell_statistics};

#[test]
fn periodic_poisson_cells_match_literature() {
    let n = 150_000;
    // Unit density: a periodic cube of volume n.
    let side = (n as f64).cbrt();
    let d = Domain::cube(side, true).unwrap();
    let seeds = poisson(n, &d, 2024);
    let (cells, s) = cell_statistics(&d, &seeds, &Options::default()).unwrap();
    assert!((s.total_volume - d.volume()).abs() < 1e-12 * d.volume());
    let nf = n as f64;
    use voronet::stats::poisson_voronoi as pv;
    // Mean faces: 2 + 48 pi^2 / 35 = 15.5354 (Meijering 1953); sample sd ~3.33.
    let mean_faces = pv::mean_faces();
    let se_f = s.var_faces.sqrt() / nf.sqrt();
    assert!(
        (s.mean_faces - mean_faces).abs() < 4.0 * se_f,
        "mean faces {} vs {mean_faces} (se {se_f})",
        s.mean_faces
    );
    // Mean vertices: 96 pi^2 / 35 = 27.0709 (Meijering 1953). Vertices per cell are 2F - 4
    // for simple polyhedra, so its standard error is twice that of the faces.
    let mean_vertices = pv::mean_vertices();
    assert!(
        (s.mean_vertices - mean_vertices).abs() < 8.0 * se_f,
        "mean vertices {}",
        s.mean_vertices
    );
    // Variance of the normalised volume: 0.1790 (Kumar et al. 1992, simulation, +-0.0005).
    // Standard error of a sample variance for a gamma-like law with shape ~5.6:
    // sigma^2 sqrt((kurtosis - 1)/n), kurtosis = 3 + 6/5.6.
    let se_v = 0.179 * ((3.0 + 6.0 / 5.6 - 1.0) / nf).sqrt();
    assert!(
        (s.var_norm_volume - 0.1790).abs() < 4.0 * se_v + 0.0005,
        "var vol {} (se {se_v})",
        s.var_norm_volume
    );
    // Mean surface area at unit density: (256 pi / 3)^(1/3) Gamma(5/3) = 5.8209 (Meijering 1953).
    let mean_area = pv::mean_cell_area(1.0);
    assert!((mean_area - 5.8209).abs() < 1e-4, "{mean_area}");
    let sd_a = (cells
        .iter()
        .map(|c| (c.area - s.mean_area).powi(2))
        .sum::<f64>()
        / nf)
        .sqrt();
    let se_a = sd_a / nf.sqrt();
    assert!(
        (s.mean_area - mean_area).abs() < 4.0 * se_a,
        "mean area {} vs {mean_area} (se {se_a})",
        s.mean_area
    );
    // Euler per cell.
    assert!(cells.iter().all(|c| c.vertices + c.faces == c.edges + 2));
}
