//! Lattice labelling throughput on the paper's preset (137,998 seeds): the rasteriser, the
//! kd-tree nearest-seed labeller and the naive scan, per z-plane of pixels = 200 and 600.
//! Run with `cargo bench --bench lattice`; points/s = elements/s in criterion's report.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use voronet::lattice::{Labeller, Lattice, NearestSeed, Rasteriser, naive_nearest};
use voronet::presets::NetworkPreset;
use voronet::seeds::poisson;

fn bench(c: &mut Criterion) {
    let p = NetworkPreset::PAPER;
    let sd = p.seeded_box().unwrap();
    let seeds = poisson(p.seeds, &sd, 1);
    let mut g = c.benchmark_group("lattice");
    g.sample_size(10);
    for &px in &[200usize, 600] {
        let lat = Lattice::over(&p.analysis_box().unwrap(), px).unwrap();
        let near = NearestSeed::new(&seeds, lat).unwrap();
        let ras = Rasteriser::new(&sd, &seeds, lat, &near).unwrap();
        let mut buf = vec![0u32; lat.plane_len()];
        let k = lat.middle();
        g.throughput(Throughput::Elements(lat.plane_len() as u64));
        g.bench_function(BenchmarkId::new("raster-plane", px), |b| {
            b.iter(|| ras.label_plane(k, &mut buf))
        });
        g.bench_function(BenchmarkId::new("kdtree-plane", px), |b| {
            b.iter(|| near.label_plane(k, &mut buf))
        });
        // The naive scan tries every seed: one row of the plane is enough to time it.
        g.throughput(Throughput::Elements(px as u64));
        g.bench_function(BenchmarkId::new("naive-row", px), |b| {
            b.iter(|| {
                (0..px)
                    .map(|i| naive_nearest(&seeds, &lat.point(i, px / 2, k)).id as u64)
                    .sum::<u64>()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
