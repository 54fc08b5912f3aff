//! The simulated surveys: the paper-preset 2dFGRS simulation end to end (network, exact face
//! areas in 200 shells of the slices, sampling, magnitudes), its parts, and the face sampler's
//! throughput (points per second: criterion's elements/s).
//! Run with `cargo bench --bench surveys`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use voronet::presets::NetworkPreset;
use voronet::sampling::{AreaTable, Region, Shell};
use voronet::surveys::twodf::{TwoDfParams, simulate};
use voronet::tessellate::{Options, Tessellation};

fn bench(c: &mut Criterion) {
    let p = NetworkPreset::PAPER;
    let d = p.seeded_box().unwrap();
    let seeds = voronet::seeds::poisson(p.seeds, &d, 1);
    let mut g = c.benchmark_group("surveys");
    g.sample_size(10);
    let params = TwoDfParams::paper(1).unwrap();
    g.bench_function("2dfgrs-paper-with-network", |b| {
        b.iter(|| {
            let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
            simulate(&t, [0.0; 3], &params).unwrap().stats.n
        })
    });
    let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    g.bench_function("2dfgrs-paper-on-network", |b| {
        b.iter(|| simulate(&t, [0.0; 3], &params).unwrap().stats.n)
    });
    // The sampler alone: 10^6 points in 100 shells of a sphere of 30,000 km/s.
    let edges: Vec<f64> = (0..=100).map(|k| 300.0 * k as f64).collect();
    let region = Region::Sky {
        shell: Shell {
            observer: [0.0; 3],
            r_min: 0.0,
            r_max: 30_000.0,
        },
        mask: None,
    };
    let table = AreaTable::new(&t, region, &edges).unwrap();
    let n = 1_000_000usize;
    let total = table.total_area();
    let counts: Vec<usize> = table
        .shell_area
        .iter()
        .map(|a| (n as f64 * a / total).round() as usize)
        .collect();
    let m: usize = counts.iter().sum();
    g.throughput(Throughput::Elements(m as u64));
    g.bench_function(BenchmarkId::new("sampler-points", m), |b| {
        b.iter(|| {
            table
                .sample(&t, &counts, &|_, _| 1.0, None, 3)
                .unwrap()
                .len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
