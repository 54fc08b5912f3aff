//! One pair count of the Corrfunc bench workload through the library (62,563 uniform points in
//! a 500 Mpc/h cube, seed 1), for callgrind before/after comparisons (docs/correlation.md,
//! session 8): `pairs_harness log|lin|short walled|periodic THREADS REPS`, `REFINE=k` to force
//! the refine. Prints the best wall time of REPS counts, a checksum of every bin's count, and
//! (Unix) the first count's minor page faults and process CPU time (user + system, all
//! threads): the first count runs on fresh memory as in a CLI process, the later ones reuse
//! its buffers (one `Workspace` for all REPS counts, as `voronet paircount --repeat`).
//! Without arguments it runs the short-range count once (`short walled 1 1`, what CI runs).
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::time::Instant;
use voronet::correlation::{Bins, Boundary, Config, Sample, Workspace};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let which = a.get(1).map(|s| s.as_str()).unwrap_or("short");
    let bnd = a.get(2).map(|s| s.as_str()).unwrap_or("walled");
    let threads: usize = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let reps: usize = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let l = 500.0;
    let mut r = Pcg64::seed_from_u64(1);
    let pts: Vec<[f64; 3]> = (0..62_563)
        .map(|_| [0, 1, 2].map(|_| l * r.random::<f64>()))
        .collect();
    let bins = match which {
        "log" => Bins::log(0.1, 200.0, 40).unwrap(),
        "lin" => Bins::linear(0.0, 200.0, 40).unwrap(),
        _ => Bins::log(0.1, 16.0, 32).unwrap(),
    };
    let boundary = if bnd == "periodic" {
        Boundary::Periodic(l)
    } else {
        Boundary::Walled
    };
    let refine: usize = std::env::var("REFINE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let cfg = Config { boundary, refine };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let s = Sample::new(&pts);
    let mut best = f64::INFINITY;
    let mut sum = 0u64;
    let mut first = String::new();
    let mut ws = Workspace::new();
    for rep in 0..reps {
        let u0 = usage();
        let t = Instant::now();
        let c = pool.install(|| ws.count_auto(&s, &bins, &cfg)).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        if rep == 0
            && let (Some(a), Some(b)) = (u0, usage())
        {
            first = format!(" first: minflt={} cpu={:.4}s", b.0 - a.0, b.1 - a.1);
        }
        sum = c.counts.iter().enumerate().fold(0u64, |acc, (k, &v)| {
            acc.wrapping_mul(1_000_003).wrapping_add(v ^ k as u64)
        });
    }
    println!("{which} {bnd} t={threads} best={best:.4} checksum={sum:x}{first}");
}

/// The process's minor page faults and CPU seconds (user + system) so far.
#[cfg(unix)]
fn usage() -> Option<(i64, f64)> {
    // SAFETY: getrusage writes one rusage struct into the zeroed one passed.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return None;
    }
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Some((u.ru_minflt, s(u.ru_utime) + s(u.ru_stime)))
}

#[cfg(not(unix))]
fn usage() -> Option<(i64, f64)> {
    None
}
