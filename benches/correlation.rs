//! Pair-counter throughput on the Corrfunc workloads: 62,563 uniform points in a
//! 500 Mpc/h cube (periodic and walled), (a) 40 log bins 0.1-200 Mpc/h, (b) 40 linear bins
//! 0-200 Mpc/h, (c) 32 log bins 0.1-16 Mpc/h, one and two threads, each vector unit
//! (`Kernel::Auto` is AVX-512 where the CPU has it). Prints wall and process CPU seconds and in-range pairs
//! per second (CPU time matters on a shared machine), then criterion's timings.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::time::Instant;
use voronet::correlation::{Bins, Boundary, Config, Kernel, Sample, count_auto, count_auto_with};

fn points(n: usize, l: f64) -> Vec<[f64; 3]> {
    let mut r = Pcg64::seed_from_u64(1);
    (0..n)
        .map(|_| [0, 1, 2].map(|_| l * r.random::<f64>()))
        .collect()
}

/// Process CPU seconds (user + system) from /proc/self/stat (Linux; 0 elsewhere).
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let t = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (t(11) + t(12)) / 100.0
}

fn bench(c: &mut Criterion) {
    let l = 500.0;
    let pts = points(62_563, l);
    let long = Bins::log(0.1, 200.0, 40).unwrap();
    let short = Bins::log(0.1, 16.0, 32).unwrap();
    let linear = Bins::linear(0.0, 200.0, 40).unwrap();
    let runs: Vec<(&str, &Bins, usize, usize, Kernel)> = vec![
        ("40 bins to 200", &long, 0, 1, Kernel::Auto),
        ("40 bins to 200", &long, 0, 1, Kernel::Avx2),
        ("40 bins to 200", &long, 0, 1, Kernel::Portable),
        ("40 linear bins to 200", &linear, 0, 1, Kernel::Auto),
        ("40 linear bins to 200", &linear, 0, 1, Kernel::Avx2),
        ("40 linear bins to 200", &linear, 0, 2, Kernel::Auto),
        ("40 bins to 200", &long, 3, 1, Kernel::Auto),
        ("40 bins to 200", &long, 0, 2, Kernel::Auto),
        ("32 bins to 16", &short, 0, 1, Kernel::Auto),
        ("32 bins to 16", &short, 0, 1, Kernel::Portable),
        ("32 bins to 16", &short, 2, 1, Kernel::Auto),
        ("32 bins to 16", &short, 0, 2, Kernel::Auto),
    ];
    for (name, bins, refine, threads, kernel) in runs {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for boundary in [Boundary::Periodic(l), Boundary::Walled] {
            let cfg = Config { boundary, refine };
            let s = Sample::new(&pts);
            // Best of 3 (the machine is shared): the minimum wall time and its CPU time.
            let mut best = (f64::INFINITY, 0.0, 0, 0);
            for _ in 0..3 {
                let (t, c0) = (Instant::now(), cpu_s());
                let pc = pool.install(|| count_auto_with(&s, bins, &cfg, kernel).unwrap());
                let (dt, dc) = (t.elapsed().as_secs_f64(), cpu_s() - c0);
                if dt < best.0 {
                    best = (dt, dc, pc.total(), pc.evaluated);
                }
            }
            let (dt, dc, total, evaluated) = best;
            println!(
                "{name}, {boundary:?}, {threads} thread(s), refine {refine}, {kernel:?}: wall {dt:.3} s, cpu {dc:.2} s, {total} pairs in range, {:.3e} pairs/s wall, {:.3e} pairs/cpu-s, {:.3e} distances",
                total as f64 / dt,
                total as f64 / dc.max(0.01),
                evaluated as f64
            );
        }
    }
    let mut g = c.benchmark_group("paircount");
    g.sample_size(10);
    for (name, bins, refine) in [("40 bins to 200", &long, 0), ("32 bins to 16", &short, 0)] {
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let cfg = Config {
                boundary: Boundary::Periodic(l),
                refine,
            };
            g.bench_function(format!("{name}, periodic, {threads} thread(s)"), |b| {
                b.iter(|| pool.install(|| count_auto(&Sample::new(&pts), bins, &cfg).unwrap()))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
