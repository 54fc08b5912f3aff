//! The two-point correlation function of a catalog: galaxies sampled uniformly on the faces of
//! a periodic Voronoi network (cells of about 27 Mpc/h, the paper's mean void diameter), then
//! xi(r) with the natural estimator against the exact random-pair expectation of the periodic
//! box, and a power-law fit xi = (r / r0)^-gamma.
//!
//! Run with `cargo run --release --example correlate_catalog`.

use voronet::correlation::estimators::{Estimator, Normalised, Totals, xi};
use voronet::correlation::{Bins, Boundary, Config, Sample, count_auto, fit_power_law};
use voronet::sampling::multinomial_counts;
use voronet::{AreaTable, Domain, Options, Region, Tessellation};

fn main() -> voronet::Result<()> {
    // A periodic box of 200 Mpc/h holding cells of mean diameter 27 Mpc/h: N = V / (pi d^3 / 6).
    let side: f64 = 200.0;
    let cells = (side.powi(3) / (std::f64::consts::PI * 27f64.powi(3) / 6.0)).round() as usize;
    let domain = Domain::cube(side, true)?;
    let seeds = voronet::seeds::try_poisson(cells, &domain, 21)?;
    let t = Tessellation::new(&domain, &seeds, &Options::default())?;
    // 30,000 galaxies uniform on the faces (one region: the whole network).
    let table = AreaTable::new(&t, Region::Network, &[])?;
    let counts = multinomial_counts(30_000, &table.shell_area, 22)?;
    let points = table.sample(&t, &counts, &|_, _| 1.0, None, 23)?;
    // Face points are in their owner's frame: wrap them into the box.
    let pos: Vec<[f64; 3]> = points
        .iter()
        .map(|p| p.pos.map(|x| x.rem_euclid(side)))
        .collect();
    println!("{cells} cells, {} galaxies on their faces", pos.len());

    let bins = Bins::log(0.5, 40.0, 16)?;
    let cfg = Config {
        boundary: Boundary::Periodic(side),
        refine: 0,
    };
    let sample = Sample::new(&pos);
    let t0 = std::time::Instant::now();
    let dd = count_auto(&sample, &bins, &cfg)?;
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "DD: {} pairs in 0.5-40 Mpc/h, counted in {secs:.3} s",
        dd.counts.iter().sum::<u64>()
    );
    let dd_n = Normalised::auto(&dd, &Totals::of(&sample, 0));
    let rr = Normalised::analytic_rr(&bins, pos.len(), side.powi(3));
    let rows = xi(Estimator::Natural, &bins, &dd_n, None, &rr, &dd.counts)?;
    println!("{:>8} {:>8} {:>10} {:>9}", "r_min", "r_max", "xi", "error");
    for b in &rows {
        println!(
            "{:8.3} {:8.3} {:10.4} {:9.4}",
            b.rmin,
            b.rmax,
            b.xi,
            b.err()
        );
    }
    let fit = fit_power_law(&rows, 1.0, 10.0)?;
    println!(
        "power law over 1-10 Mpc/h: r0 = {:.2} +- {:.2} Mpc/h, gamma = {:.2} +- {:.2}",
        fit.r0, fit.sigma_r0, fit.gamma, fit.sigma_gamma
    );
    Ok(())
}
