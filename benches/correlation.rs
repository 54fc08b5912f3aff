//! Pair-counter throughput on the Corrfunc workloads: 62,563 uniform points in a
//! periodic 500 Mpc/h cube, (a) 40 log bins 0.1-200 Mpc/h, (b) 32 log bins 0.1-16 Mpc/h, one
//! and two threads. Prints in-range pairs per second next to criterion's timings.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::time::Instant;
use voronet::correlation::{Bins, Boundary, Config, Sample, count_auto};

fn points(n: usize, l: f64) -> Vec<[f64; 3]> {
    let mut r = Pcg64::seed_from_u64(1);
    (0..n)
        .map(|_| [0, 1, 2].map(|_| l * r.random::<f64>()))
        .collect()
}

fn bench(c: &mut Criterion) {
    let l = 500.0;
    let pts = points(62_563, l);
    let cases = [
        ("40 bins to 200", Bins::log(0.1, 200.0, 40).unwrap()),
        ("32 bins to 16", Bins::log(0.1, 16.0, 32).unwrap()),
    ];
    let mut g = c.benchmark_group("paircount");
    g.sample_size(10);
    for (name, bins) in &cases {
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for refine in [1, 2, 3] {
                let cfg = Config {
                    boundary: Boundary::Periodic(l),
                    refine,
                };
                let s = Sample::new(&pts);
                let t = Instant::now();
                let pc = pool.install(|| count_auto(&s, bins, &cfg).unwrap());
                let dt = t.elapsed().as_secs_f64();
                println!(
                    "{name}, {threads} thread(s), refine {refine}: {:.3} s, {} pairs in range, {:.3e} pairs/s, {:.3e} distances/s",
                    dt,
                    pc.total(),
                    pc.total() as f64 / dt,
                    pc.evaluated as f64 / dt
                );
            }
            let cfg = Config {
                boundary: Boundary::Periodic(l),
                refine: 2,
            };
            g.bench_function(format!("{name}, {threads} thread(s)"), |b| {
                b.iter(|| pool.install(|| count_auto(&Sample::new(&pts), bins, &cfg).unwrap()))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
