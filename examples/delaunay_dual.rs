//! The Delaunay-dual engine (opt-in, first step) against the clipping engine on the same
//! Poisson seeds as `voronet tessellate --seeds N [--periodic]` (unit cube, RNG seed 1): the
//! streaming summary of each, one thread. For instruction counts (docs/engine.md):
//!
//! `valgrind --tool=callgrind --dump-instr=no target/release/examples/delaunay_dual 20000 periodic delaunay`
//!
//! Arguments: SEEDS (default 20000), `periodic` or `walled` (default periodic), `delaunay`,
//! `clip` or `both` (default both).

use voronet::tessellate::dual::delaunay_summary;
use voronet::{Domain, Options};

fn main() -> voronet::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = match a.get(1) {
        Some(s) => s
            .parse()
            .map_err(|_| voronet::Error::Input(format!("SEEDS must be a count, got `{s}`")))?,
        None => 20_000,
    };
    let periodic = a.get(2).map(|s| s != "walled").unwrap_or(true);
    let which = a.get(3).map(String::as_str).unwrap_or("both");
    let domain = Domain::cube(1.0, periodic)?;
    let seeds = voronet::seeds::try_poisson(n, &domain, 1)?;
    let opts = Options::default();
    // one thread for both engines (the dual's cells run on rayon's pool since session 11)
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| voronet::Error::Internal(e.to_string()))?;
    if which != "clip" {
        let t0 = std::time::Instant::now();
        let (s, c) = pool.install(|| delaunay_summary(&domain, &seeds, &opts))?;
        let dt = t0.elapsed().as_secs_f64();
        println!("delaunay: {s:?}");
        println!("delaunay: {c:?}, {:.0} cells/s", n as f64 / dt);
    }
    if which != "delaunay" {
        let t0 = std::time::Instant::now();
        let s = pool.install(|| voronet::tessellate::summary_only(&domain, &seeds, &opts))?;
        let dt = t0.elapsed().as_secs_f64();
        println!("clip:     {s:?}");
        println!("clip:     {:.0} cells/s", n as f64 / dt);
    }
    Ok(())
}
