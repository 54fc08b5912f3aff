//! Tessellation throughput: Poisson seeds, walled and periodic, full (faces kept) and streaming.
//! Run with `cargo bench --bench tessellate`; cells/s = elements/s in criterion's report.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use voronet::seeds::poisson;
use voronet::tessellate::{Domain, Options, Tessellation, cell_statistics};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("tessellate");
    g.sample_size(10);
    for &n in &[10_000usize, 100_000] {
        for periodic in [false, true] {
            let d = Domain::cube(1.0, periodic).unwrap();
            let seeds = poisson(n, &d, 1);
            let tag = if periodic { "periodic" } else { "walled" };
            g.throughput(Throughput::Elements(n as u64));
            g.bench_with_input(
                BenchmarkId::new(format!("stream-{tag}"), n),
                &seeds,
                |b, s| b.iter(|| cell_statistics(&d, s, &Options::default()).unwrap().1),
            );
            g.bench_with_input(
                BenchmarkId::new(format!("full-{tag}"), n),
                &seeds,
                |b, s| {
                    b.iter(|| {
                        Tessellation::new(&d, s, &Options::default())
                            .unwrap()
                            .faces
                            .len()
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
