//! Sample galaxies on the faces of a Voronoi network inside a spherical shell about an
//! observer (the sampler under the simulated surveys): pieces of faces are chosen by their
//! exact area, points are uniform on each piece.
//!
//! Run with `cargo run --release --example sample_survey`.

use voronet::sampling::multinomial_counts;
use voronet::{AreaTable, Domain, Options, Region, Shell, Tessellation};

fn main() -> voronet::Result<()> {
    // 4000 seeds in a periodic box of side 100 (cells of ~6 units): the observer at the centre.
    let domain = Domain::cube(100.0, true)?;
    let seeds = voronet::seeds::try_poisson(4000, &domain, 11)?;
    let t = Tessellation::new(&domain, &seeds, &Options::default())?;
    let observer = [50.0; 3];
    // Ten shells of width 4 from distance 5 to 45.
    let shell = Shell {
        observer,
        r_min: 5.0,
        r_max: 45.0,
    };
    let edges: Vec<f64> = (0..=10).map(|k| 5.0 + 4.0 * k as f64).collect();
    let table = AreaTable::new(&t, Region::Sky { shell, mask: None }, &edges)?;
    println!(
        "{} face pieces in the shells, face area {:.1}",
        table.pieces.len(),
        table.total_area()
    );
    // Galaxies per shell in proportion to the face area there (a uniform law on the faces).
    let counts = multinomial_counts(20_000, &table.shell_area, 5)?;
    let points = table.sample(&t, &counts, &|_, _| 1.0, None, 5)?;
    println!("{} galaxies sampled; the first three:", points.len());
    for p in points.iter().take(3) {
        println!("  {:?}", p);
    }
    // Every point lies in its shell (distances from the observer within [5, 45]).
    let r = |p: [f64; 3]| {
        ((p[0] - observer[0]).powi(2) + (p[1] - observer[1]).powi(2) + (p[2] - observer[2]).powi(2))
            .sqrt()
    };
    let (lo, hi) = points.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        let d = r(p.pos);
        (lo.min(d), hi.max(d))
    });
    println!("distances from the observer: {lo:.3} to {hi:.3}");
    assert!(lo >= 5.0 && hi <= 45.0);
    Ok(())
}
