//! Tessellate Poisson seeds in a periodic box and measure the classical Poisson-Voronoi
//! statistics, then fit the paper's volume laws (Table 3) to the exact cell volumes.
//!
//! Run with `cargo run --release --example tessellate_stats [SEEDS]` (default 20000).

use voronet::{Domain, Options, Tessellation};

fn main() -> voronet::Result<()> {
    let n: usize = match std::env::args().nth(1) {
        Some(s) => s
            .parse()
            .map_err(|_| voronet::Error::Input(format!("SEEDS must be a count, got `{s}`")))?,
        None => 20_000,
    };
    // A periodic box of side 46.4 (the paper's units of Mpc/h are only a scale here).
    let domain = Domain::cube(46.4, true)?;
    let seeds = voronet::seeds::try_poisson(n, &domain, 1)?;
    let t0 = std::time::Instant::now();
    let t = Tessellation::new(&domain, &seeds, &Options::default())?;
    let secs = t0.elapsed().as_secs_f64();
    let s = t.summary();
    println!(
        "{} cells in {secs:.2} s ({:.0} cells/s), {} faces stored, {:.0} bytes per cell",
        s.cells,
        s.cells as f64 / secs,
        t.faces.len(),
        t.bytes() as f64 / s.cells as f64
    );
    println!(
        "total volume / box volume - 1 = {:.1e} (the cells tile the box)",
        s.total_volume / s.box_volume - 1.0
    );
    // Poisson-Voronoi: <F> = 48 pi^2 / 35 + 2 = 15.535, Var(V / <V>) = 0.1790 (Gilbert 1962).
    println!("mean faces {:.3} (theory 15.535)", s.mean_faces);
    println!("variance of V/<V> {:.4} (theory 0.1790)", s.var_norm_volume);

    let volumes: Vec<f64> = t.cells.iter().map(|c| c.volume).collect();
    let v = voronet::analyse(&volumes, 30)?;
    println!(
        "Kiang fit: d = {:.3} +- {:.3} (chi^2 {:.1} on {} dof); MLE d = {:.3}",
        v.kiang_free_chi2.d,
        v.kiang_free_chi2.sigma_d,
        v.kiang_free_chi2.chi2.chi2,
        v.kiang_free_chi2.chi2.dof,
        v.kiang_mle.d
    );
    println!(
        "chi^2 of Ferenc-Neda d = 3: {:.1}; of Kiang d = 3: {:.1}",
        v.fn_d3.chi2, v.kiang_d3.chi2
    );
    assert!((s.total_volume / s.box_volume - 1.0).abs() < 1e-12);
    Ok(())
}
