//! Correlation functions: the grid pair counter against the O(N^2) brute force (walled,
//! periodic, weights, jackknife regions, points on bin edges and on the periodic boundary),
//! estimator closed forms on Poisson samples, power-law fit recovery, thread independence.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use voronet::correlation::estimators::{Totals, shell_volume};
use voronet::correlation::pairs::{brute_auto, brute_cross};
use voronet::correlation::*;

fn uniform(n: usize, l: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut r = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| [0, 1, 2].map(|_| l * r.random::<f64>()))
        .collect()
}

/// Clustered points (Gaussian blobs) so that many bins are populated unevenly.
fn clustered(n: usize, l: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut r = Pcg64::seed_from_u64(seed);
    let centres = uniform(8, l, seed + 100);
    (0..n)
        .map(|i| {
            let c = centres[i % 8];
            [0, 1, 2].map(|d| (c[d] + 0.05 * l * (r.random::<f64>() - 0.5)).rem_euclid(l))
        })
        .collect()
}

fn assert_same(a: &PairCounts, b: &PairCounts, what: &str) {
    assert_eq!(a.counts, b.counts, "{what}: counts differ from brute force");
    for (x, y) in a.weighted.iter().zip(&b.weighted) {
        // Sums of the same products in a different order: relative 1e-12.
        assert!(
            (x - y).abs() <= 1e-12 * y.abs().max(1.0),
            "{what}: weighted {x} vs {y}"
        );
    }
    assert_eq!(a.involving.len(), b.involving.len());
    for (x, y) in a.involving.iter().zip(&b.involving) {
        assert!(
            (x - y).abs() <= 1e-12 * y.abs().max(1.0),
            "{what}: jackknife {x} vs {y}"
        );
    }
}

#[test]
fn auto_and_cross_equal_brute_force_walled_and_periodic() {
    let l = 10.0;
    for (k, boundary) in [Boundary::Walled, Boundary::Periodic(l)]
        .into_iter()
        .enumerate()
    {
        for refine in [1, 2, 3] {
            let a = clustered(700, l, 1 + k as u64);
            let b = uniform(500, l, 9 + k as u64);
            let cfg = Config { boundary, refine };
            for bins in [
                Bins::linear(0.0, 2.5, 13).unwrap(),
                Bins::log(0.01, 5.0, 17).unwrap(),
                Bins::new(vec![0.3, 0.31, 1.0, 4.9]).unwrap(),
            ] {
                let what = format!("{boundary:?} refine {refine} bins {:?}", bins.edges().len());
                let sa = Sample::new(&a);
                let sb = Sample::new(&b);
                assert_same(
                    &count_auto(&sa, &bins, &cfg).unwrap(),
                    &brute_auto(&sa, &bins, &cfg).unwrap(),
                    &format!("auto {what}"),
                );
                assert_same(
                    &count_cross(&sa, &sb, &bins, &cfg).unwrap(),
                    &brute_cross(&sa, &sb, &bins, &cfg).unwrap(),
                    &format!("cross {what}"),
                );
            }
        }
    }
}

/// Every inner loop (explicit AVX-512 and AVX2 where the CPU has them, and portable) against
/// brute force on inputs aimed at each path of the ranged kernel: the bounding-box range
/// rounding at large coordinates (1e6 offset: the margin `delta` matters), whole point-cell
/// ranges inside one bin (counted without distances), 40 linear bins from 0 (ranges of 17-48
/// edges: compare-and-count with AVX-512, the lookup table otherwise), ranges spanning more
/// than 48 narrow bins (lookup-table fallback),
/// weights (vectorised masked sums), jackknife labels (cells in one region and cells across
/// two), and exact edge hits on a lattice.
#[test]
fn both_kernels_equal_brute_force_on_every_path() {
    let mut far = clustered(600, 4.0, 21);
    for p in &mut far {
        p[0] += 1e6;
        p[1] -= 3e5;
    }
    // Two tight clusters 2 apart: the cross-cluster pairs all fall in [1.9, 2.1).
    let mut two = Vec::new();
    let mut r = Pcg64::seed_from_u64(22);
    for c in [0.0, 2.0] {
        for _ in 0..150 {
            two.push([c + 0.01 * r.random::<f64>(), 0.01 * r.random::<f64>(), 0.0]);
        }
    }
    let lattice: Vec<[f64; 3]> = (0..216)
        .map(|i| [(i % 6) as f64, ((i / 6) % 6) as f64, (i / 36) as f64])
        .collect();
    let box10 = uniform(1500, 10.0, 23);
    let cases: Vec<(&str, &Vec<[f64; 3]>, Bins)> = vec![
        ("offset 1e6", &far, Bins::linear(0.0, 1.5, 9).unwrap()),
        (
            "40 linear bins",
            &box10,
            Bins::linear(0.0, 4.0, 40).unwrap(),
        ),
        (
            "two clusters",
            &two,
            Bins::new(vec![0.0, 0.5, 1.9, 2.1, 3.0]).unwrap(),
        ),
        (
            "60 narrow log bins",
            &far,
            Bins::log(1e-3, 1.5, 60).unwrap(),
        ),
        (
            "lattice edges",
            &lattice,
            Bins::new(vec![0.5, 1.0, 2.0, 3.0, 4.0]).unwrap(),
        ),
    ];
    let w: Vec<f64> = (0..far.len())
        .map(|i| 0.5 + (i % 7) as f64 * 0.25)
        .collect();
    // Jackknife slabs 1 wide in x: cells wholly inside one slab and cells across two.
    let reg: Vec<u32> = far.iter().map(|p| ((p[0] - 1e6) as u32).min(3)).collect();
    for (what, pts, bins) in &cases {
        for refine in [1, 2, 4] {
            let cfg = Config {
                boundary: Boundary::Walled,
                refine,
            };
            let s = Sample::new(pts);
            let brute = brute_auto(&s, bins, &cfg).unwrap();
            for k in [Kernel::Auto, Kernel::Avx2, Kernel::Portable] {
                let g = count_auto_with(&s, bins, &cfg, k).unwrap();
                assert_same(&g, &brute, &format!("{what} refine {refine} {k:?}"));
                let half = &pts[..pts.len() / 2];
                let rest = &pts[pts.len() / 2..];
                let (sa, sb) = (Sample::new(half), Sample::new(rest));
                assert_same(
                    &count_cross_with(&sa, &sb, bins, &cfg, k).unwrap(),
                    &brute_cross(&sa, &sb, bins, &cfg).unwrap(),
                    &format!("cross {what} refine {refine} {k:?}"),
                );
                if pts.len() == w.len() {
                    for (weights, regions) in [
                        (Some(&w[..]), None),
                        (None, Some(&reg[..])),
                        (Some(&w[..]), Some(&reg[..])),
                    ] {
                        let sw = Sample {
                            pos: pts,
                            weights,
                            regions,
                        };
                        let what = format!(
                            "{what} refine {refine} {k:?} weights {} regions {}",
                            weights.is_some(),
                            regions.is_some()
                        );
                        let g = count_auto_with(&sw, bins, &cfg, k).unwrap();
                        assert_eq!(g.regions, regions.map_or(0, |_| 4), "{what}");
                        assert_same(&g, &brute_auto(&sw, bins, &cfg).unwrap(), &what);
                    }
                }
            }
        }
    }
}

/// The constant-time bin lookup (a table over log2 r^2 plus forward corrections) against a
/// linear scan of the squared edges, at every squared edge and its neighbouring doubles (the
/// decisions that matter), at 0, and on a dense sweep: linear bins from 0 (everything below
/// r_1^2 in the first table cell), log bins over 7 decades, irregular bins with a bin narrower
/// than a table cell, and one bin.
#[test]
fn bin_lookup_equals_linear_scan() {
    for bins in [
        Bins::linear(0.0, 200.0, 40).unwrap(),
        Bins::log(0.1, 200.0, 40).unwrap(),
        Bins::log(1e-4, 1e3, 70).unwrap(),
        Bins::new(vec![0.3, 0.31, 0.310001, 1.0, 4.9, 1e5]).unwrap(),
        Bins::new(vec![0.0, 1e-100, 1.0]).unwrap(),
        Bins::linear(2.0, 3.0, 1).unwrap(),
    ] {
        let e = bins.edges();
        let e2: Vec<f64> = e.iter().map(|x| x * x).collect();
        let scan = |r2: f64| (0..bins.len()).find(|&k| e2[k] <= r2 && r2 < e2[k + 1]);
        let mut probes = vec![0.0, f64::MIN_POSITIVE, 1e300];
        for &x in &e2 {
            probes.extend([x, x.next_down(), x.next_up(), 0.5 * x, 1.01 * x]);
        }
        let top = e2[e2.len() - 1];
        probes.extend((0..20_000).map(|i| top * 1.1 * (i as f64 / 20_000.0).powi(3)));
        for r2 in probes.into_iter().filter(|r| *r >= 0.0) {
            assert_eq!(bins.bin_of_r2(r2), scan(r2), "r2 = {r2:e}, edges {e:?}");
        }
    }
}

/// Degenerate samples: no points, one point, all points identical (zero extent, every r^2 = 0),
/// and duplicated points with r_min = 0 (r = 0 belongs to the first bin, 0 <= r < r_1).
#[test]
fn degenerate_samples_equal_brute_force() {
    let bins = Bins::linear(0.0, 1.0, 4).unwrap();
    let cfg = Config::default();
    let empty: Vec<[f64; 3]> = Vec::new();
    let one = vec![[0.3, 0.3, 0.3]];
    let same = vec![[0.5, -2.0, 7.0]; 40];
    let mut dup = uniform(200, 3.0, 31);
    dup.extend_from_within(..50);
    for (what, pts, first_bin) in [
        ("empty", &empty, 0u64),
        ("one point", &one, 0),
        ("identical", &same, 40 * 39 / 2),
        ("duplicates", &dup, 0),
    ] {
        let s = Sample::new(pts);
        for k in [Kernel::Auto, Kernel::Avx2, Kernel::Portable] {
            let g = count_auto_with(&s, &bins, &cfg, k).unwrap();
            assert_same(&g, &brute_auto(&s, &bins, &cfg).unwrap(), what);
            if first_bin > 0 {
                assert_eq!(g.counts, vec![first_bin, 0, 0, 0], "{what}");
            }
        }
    }
    // The 50 duplicated pairs sit at r = 0, in the first bin with the close uniform pairs.
    let s = Sample::new(&dup);
    let g = count_auto(&s, &Bins::new(vec![0.0, 1e-100, 1.0]).unwrap(), &cfg).unwrap();
    assert_eq!(g.counts[0], 50);
}

/// Sparse grids (uniform points, about 2 per cell, a few cells above 8): cells of at most
/// 8 points take the cell-pair loop without a per-point kernel call, fuller ones the ranged
/// kernel; walled and periodic (shifted images at every face), auto and cross, plain and
/// weighted, against brute force; the 1- and 3-thread results bit for bit equal.
#[test]
fn sparse_cells_equal_brute_force() {
    let l = 10.0;
    let a = uniform(2000, l, 31);
    let b = uniform(1500, l, 32);
    let mut r = Pcg64::seed_from_u64(33);
    let wa: Vec<f64> = (0..a.len()).map(|_| 0.5 + r.random::<f64>()).collect();
    let wb: Vec<f64> = (0..b.len()).map(|_| 0.5 + r.random::<f64>()).collect();
    // r_max 1 with refine 1: 10^3 cells of width 1, 2 points per cell on average.
    let bins = Bins::log(0.05, 1.0, 10).unwrap();
    for boundary in [Boundary::Walled, Boundary::Periodic(l)] {
        let cfg = Config {
            boundary,
            refine: 1,
        };
        for (w1, w2) in [(None, None), (Some(&wa[..]), Some(&wb[..]))] {
            let sa = Sample {
                pos: &a,
                weights: w1,
                regions: None,
            };
            let sb = Sample {
                pos: &b,
                weights: w2,
                regions: None,
            };
            let what = format!("{boundary:?} weighted {}", w1.is_some());
            let g = count_auto(&sa, &bins, &cfg).unwrap();
            let brute = brute_auto(&sa, &bins, &cfg).unwrap();
            assert!(brute.total() > 1000, "{what}: {} pairs", brute.total());
            assert_same(&g, &brute, &format!("auto {what}"));
            assert_same(
                &count_cross(&sa, &sb, &bins, &cfg).unwrap(),
                &brute_cross(&sa, &sb, &bins, &cfg).unwrap(),
                &format!("cross {what}"),
            );
            let three = rayon::ThreadPoolBuilder::new()
                .num_threads(3)
                .build()
                .unwrap()
                .install(|| count_auto(&sa, &bins, &cfg).unwrap());
            assert_eq!(g, three, "{what}: 3 threads");
        }
    }
}

/// Counts in one [`Workspace`] reuse the sorted copies' buffers of earlier counts: a sequence
/// of counts of different sizes, dense cells (bounding boxes everywhere) and sparse ones
/// (boxes only above SMALL_RUN points), 1D and s mu, walled and periodic, auto and cross, each
/// must equal its brute force whatever the previous count left in the buffers.
#[test]
fn counts_after_counts_of_other_sizes_equal_brute_force() {
    let l = 20.0;
    let big = clustered(3000, l, 41);
    let small = uniform(700, l, 42);
    let dense = Bins::log(0.2, 6.0, 12).unwrap();
    let sparse = Bins::log(0.05, 2.0, 10).unwrap();
    let smu = Bins2::smu(Bins::log(0.2, 5.0, 8).unwrap(), 1.0, 5, Los::Z).unwrap();
    let mut ws = Workspace::new();
    for round in 0..2 {
        for boundary in [Boundary::Walled, Boundary::Periodic(l)] {
            let cfg = Config {
                boundary,
                refine: if round == 0 { 0 } else { 2 },
            };
            let what = format!("round {round} {boundary:?}");
            let (sb, ss) = (Sample::new(&big), Sample::new(&small));
            for (s, bins, name) in [
                (&sb, &dense, "big dense"),
                (&ss, &sparse, "small sparse"),
                (&sb, &sparse, "big sparse"),
                (&ss, &dense, "small dense"),
            ] {
                let brute = brute_auto(s, bins, &cfg).unwrap();
                assert!(
                    brute.total() > 100,
                    "{what} {name}: {} pairs",
                    brute.total()
                );
                assert_same(
                    &ws.count_auto(s, bins, &cfg).unwrap(),
                    &brute,
                    &format!("{what} {name}"),
                );
            }
            assert_same(
                &ws.count_cross(&sb, &ss, &dense, &cfg).unwrap(),
                &brute_cross(&sb, &ss, &dense, &cfg).unwrap(),
                &format!("{what} cross"),
            );
            let two = ws.count_auto2(&ss, &smu, &cfg).unwrap();
            let brute2 = voronet::correlation::modes::brute_auto2(&ss, &smu, &cfg).unwrap();
            assert!(
                brute2.total() > 100,
                "{what} s mu: {} pairs",
                brute2.total()
            );
            assert_eq!(two.counts, brute2.counts, "{what} s mu");
        }
    }
}

#[test]
fn weights_and_regions_equal_brute_force() {
    let l = 8.0;
    let a = clustered(600, l, 3);
    let b = uniform(400, l, 4);
    let mut r = Pcg64::seed_from_u64(5);
    let wa: Vec<f64> = (0..a.len()).map(|_| 0.5 + r.random::<f64>()).collect();
    let wb: Vec<f64> = (0..b.len()).map(|_| 0.5 + r.random::<f64>()).collect();
    let ra: Vec<u32> = a.iter().map(|p| (p[0] / 2.0) as u32).collect();
    let rb: Vec<u32> = b.iter().map(|p| (p[0] / 2.0) as u32).collect();
    for boundary in [Boundary::Walled, Boundary::Periodic(l)] {
        let cfg = Config {
            boundary,
            refine: 2,
        };
        let bins = Bins::log(0.05, 3.0, 12).unwrap();
        let sa = Sample {
            pos: &a,
            weights: Some(&wa),
            regions: Some(&ra),
        };
        let sb = Sample {
            pos: &b,
            weights: Some(&wb),
            regions: Some(&rb),
        };
        let g = count_auto(&sa, &bins, &cfg).unwrap();
        assert_eq!(g.regions, 4);
        assert_same(&g, &brute_auto(&sa, &bins, &cfg).unwrap(), "weighted auto");
        assert_same(
            &count_cross(&sa, &sb, &bins, &cfg).unwrap(),
            &brute_cross(&sa, &sb, &bins, &cfg).unwrap(),
            "weighted cross",
        );
        // One side weighted only.
        let su = Sample {
            pos: &b,
            weights: None,
            regions: Some(&rb),
        };
        assert_same(
            &count_cross(&sa, &su, &bins, &cfg).unwrap(),
            &brute_cross(&sa, &su, &bins, &cfg).unwrap(),
            "half-weighted cross",
        );
    }
}

#[test]
fn points_on_bin_edges_and_periodic_boundary() {
    // A cubic lattice of spacing 1 in [0, 6]: separations sqrt(integer), many exactly on the
    // integer edges; coordinates 0 and 6 sit on the periodic boundary (the same plane).
    let l = 6.0;
    let mut pts = Vec::new();
    for i in 0..=6 {
        for j in 0..=6 {
            for k in 0..=6 {
                pts.push([i as f64, j as f64, k as f64]);
            }
        }
    }
    let bins = Bins::new(vec![0.0, 1.0, 2.0, 3.0]).unwrap();
    for boundary in [Boundary::Walled, Boundary::Periodic(l)] {
        for refine in [1, 2, 4] {
            let cfg = Config { boundary, refine };
            let s = Sample::new(&pts);
            let g = count_auto(&s, &bins, &cfg).unwrap();
            assert_same(
                &g,
                &brute_auto(&s, &bins, &cfg).unwrap(),
                &format!("lattice {boundary:?} {refine}"),
            );
        }
    }
    // Walled closed form: pairs at r = 1 exactly fall in [1, 2): 3 * 6 * 7 * 7 nearest
    // neighbours; r = sqrt(2) also in [1, 2): 3 * 6 * 6 * 7 * 2.
    let cfg = Config {
        boundary: Boundary::Walled,
        refine: 2,
    };
    let g = count_auto(&Sample::new(&pts), &bins, &cfg).unwrap();
    assert_eq!(
        g.counts[0], 0,
        "no pair below r = 1 (lower edge excluded from bin 0 only by r)"
    );
    let nn = 3 * 6 * 7 * 7;
    let diag2 = 3 * 6 * 6 * 7 * 2;
    let diag3 = 6 * 6 * 6 * 4; // r = sqrt(3) < 2
    assert_eq!(g.counts[1], (nn + diag2 + diag3) as u64);
    // Periodic: a point at x = 0 and one at x = L are the same place: separation 0 lands in
    // bin [0, 1) (r^2 = 0 >= 0).
    let two = [[0.0, 1.0, 1.0], [6.0, 1.0, 1.0]];
    let cfg = Config {
        boundary: Boundary::Periodic(l),
        refine: 2,
    };
    let g = count_auto(&Sample::new(&two), &bins, &cfg).unwrap();
    assert_eq!(g.counts, vec![1, 0, 0]);
    // Across the boundary: 0.5 and 5.5 are 1 apart (edge 1 -> bin 1).
    let two = [[0.5, 1.0, 1.0], [5.5, 1.0, 1.0]];
    let g = count_auto(&Sample::new(&two), &bins, &cfg).unwrap();
    assert_eq!(g.counts, vec![0, 1, 0]);
}

/// Above the parallel set-up's block size (16,384 points: the counting sort, the bounding box
/// of the points, the checks run over fixed blocks in parallel): grid = brute force walled and
/// periodic, on a short range (about 2 points per cell: the sparse-cell path) and a long one
/// (the AVX2 count, periodic images shifted on one, two or three axes), and the same counts
/// on 1 and 2 threads.
#[test]
fn large_samples_equal_brute_force_on_any_thread_count() {
    let l = 100.0;
    let a = uniform(20_000, l, 31);
    let s = Sample::new(&a);
    for boundary in [Boundary::Walled, Boundary::Periodic(l)] {
        for bins in [
            Bins::log(0.05, 4.0, 16).unwrap(),
            Bins::log(0.5, 30.0, 20).unwrap(),
        ] {
            let cfg = Config {
                boundary,
                refine: 0,
            };
            let what = format!("{boundary:?} r_max {}", bins.rmax());
            let brute = brute_auto(&s, &bins, &cfg).unwrap();
            for t in [1, 2] {
                let g = rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .unwrap()
                    .install(|| count_auto(&s, &bins, &cfg).unwrap());
                assert_same(&g, &brute, &format!("{what} threads {t}"));
            }
        }
    }
}

#[test]
fn counts_do_not_depend_on_thread_count() {
    let l = 20.0;
    let a = clustered(3000, l, 11);
    let mut r = Pcg64::seed_from_u64(12);
    let w: Vec<f64> = (0..a.len()).map(|_| r.random::<f64>()).collect();
    let bins = Bins::log(0.1, 5.0, 20).unwrap();
    let cfg = Config {
        boundary: Boundary::Periodic(l),
        refine: 2,
    };
    let s = Sample {
        pos: &a,
        weights: Some(&w),
        regions: None,
    };
    let run = |t| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(|| count_auto(&s, &bins, &cfg).unwrap())
    };
    let one = run(1);
    // Bit-identical weighted sums: fixed chunks summed in order.
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn periodic_rr_matches_shell_volumes_and_poisson_xi_is_zero() {
    // N uniform points in a periodic box: E[RR] = N(N-1)/2 * shell / V exactly, variance
    // ~ E[RR] for thin shells (Poisson). Check each bin within 4 sigma and the chi^2.
    let (n, l) = (20_000, 100.0);
    let pts = uniform(n, l, 21);
    let bins = Bins::linear(1.0, 10.0, 9).unwrap();
    let cfg = Config {
        boundary: Boundary::Periodic(l),
        refine: 2,
    };
    let s = Sample::new(&pts);
    let rr = count_auto(&s, &bins, &cfg).unwrap();
    let expect = Normalised::analytic_rr(&bins, n, l * l * l);
    let mut chi2 = 0.0;
    for b in 0..bins.len() {
        let e = expect.counts[b];
        let z = (rr.counts[b] as f64 - e) / e.sqrt();
        assert!(
            z.abs() < 4.0,
            "bin {b}: RR {} vs expected {e:.1} ({z:.2} sigma)",
            rr.counts[b]
        );
        chi2 += z * z;
    }
    // chi^2 with 9 dof: P(> 27.9) = 0.001.
    assert!(chi2 < 27.9, "chi2 {chi2}");
    // Natural estimator with the analytic RR: xi consistent with 0 within its Poisson error.
    let nd = Normalised::auto(&rr, &Totals::of(&s, 0));
    let out = xi(Estimator::Natural, &bins, &nd, None, &expect, &rr.counts).unwrap();
    for x in &out {
        assert!(
            x.xi.abs() < 4.0 * x.xi_err_poisson,
            "xi {} +- {}",
            x.xi,
            x.xi_err_poisson
        );
    }
    // Closed form: shell [1,2) volume = 4 pi (8-1)/3.
    assert!((shell_volume(1.0, 2.0) - 28.0 * std::f64::consts::PI / 3.0).abs() < 1e-12);
}

#[test]
fn landy_szalay_of_poisson_data_is_zero_and_jackknife_errors_are_sane() {
    // Walled box: data and randoms both Poisson; LS is unbiased and consistent with 0; the
    // jackknife error is within a factor 3 of the Poisson error for Poisson data.
    let l = 50.0;
    let d = uniform(4000, l, 31);
    let r = uniform(12_000, l, 32);
    let reg = |p: &[[f64; 3]]| -> Vec<u32> {
        p.iter()
            .map(|q| ((q[0] / 12.5) as u32).min(3) * 4 + ((q[1] / 12.5) as u32).min(3))
            .collect()
    };
    let (rd, rrg) = (reg(&d), reg(&r));
    let sd = Sample {
        pos: &d,
        weights: None,
        regions: Some(&rd),
    };
    let sr = Sample {
        pos: &r,
        weights: None,
        regions: Some(&rrg),
    };
    let bins = Bins::log(1.0, 10.0, 6).unwrap();
    let cfg = Config::default();
    let dd = count_auto(&sd, &bins, &cfg).unwrap();
    let dr = count_cross(&sd, &sr, &bins, &cfg).unwrap();
    let rr = count_auto(&sr, &bins, &cfg).unwrap();
    let k = dd.regions;
    assert_eq!(k, 16);
    let (td, tr) = (Totals::of(&sd, k), Totals::of(&sr, k));
    let out = xi(
        Estimator::LandySzalay,
        &bins,
        &Normalised::auto(&dd, &td),
        Some(&Normalised::cross(&dr, &td, &tr)),
        &Normalised::auto(&rr, &tr),
        &dd.counts,
    )
    .unwrap();
    for x in &out {
        let j = x.xi_err_jack.unwrap();
        assert!(
            x.xi.abs() < 4.0 * j.max(x.xi_err_poisson),
            "LS {} +- {j}",
            x.xi
        );
        let ratio = j / x.xi_err_poisson;
        assert!((0.33..3.0).contains(&ratio), "jackknife/poisson = {ratio}");
    }
}

#[test]
fn power_law_fit_recovers_parameters() {
    // Exact power law with 5.0 Mpc and gamma 1.8: recovered to 1e-10; with 2% noise the
    // pull of gamma is within 4 sigma.
    use voronet::correlation::estimators::XiBin;
    let bins = Bins::log(0.5, 20.0, 12).unwrap();
    let make = |noise: &dyn Fn(usize) -> f64| -> Vec<XiBin> {
        bins.centres()
            .iter()
            .enumerate()
            .map(|(k, &r)| {
                let x = (r / 5.0f64).powf(-1.8) * (1.0 + noise(k));
                XiBin {
                    rmin: bins.edges()[k],
                    rmax: bins.edges()[k + 1],
                    r,
                    dd: 0.0,
                    dr: None,
                    rr: 0.0,
                    xi: x,
                    xi_err_poisson: 0.02 * x,
                    xi_err_jack: None,
                }
            })
            .collect()
    };
    let f = fit_power_law(&make(&|_| 0.0), 0.0, 100.0).unwrap();
    assert!(
        (f.gamma - 1.8).abs() < 1e-10 && (f.r0 - 5.0).abs() < 1e-9,
        "{f:?}"
    );
    assert!(f.chi2 < 1e-15);
    let mut r = Pcg64::seed_from_u64(41);
    let noise: Vec<f64> = (0..12)
        .map(|_| {
            // Box-Muller normal deviate times 2%.
            let (u, v): (f64, f64) = (r.random(), r.random());
            0.02 * (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        })
        .collect();
    let f = fit_power_law(&make(&|k| noise[k]), 0.0, 100.0).unwrap();
    assert!(((f.gamma - 1.8) / f.sigma_gamma).abs() < 4.0, "{f:?}");
    assert!(((f.r0 - 5.0) / f.sigma_r0).abs() < 4.0, "{f:?}");
}

#[test]
fn bad_input_is_an_error() {
    let pts = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]];
    assert!(Bins::new(vec![1.0]).is_err());
    assert!(Bins::new(vec![1.0, 1.0]).is_err());
    assert!(Bins::log(0.0, 1.0, 3).is_err());
    let bins = Bins::linear(0.0, 3.0, 3).unwrap();
    let per = Config {
        boundary: Boundary::Periodic(4.0),
        refine: 2,
    };
    // rmax 3 > L/2 = 2.
    assert!(count_auto(&Sample::new(&pts), &bins, &per).is_err());
    let per = Config {
        boundary: Boundary::Periodic(10.0),
        refine: 2,
    };
    assert!(count_auto(&Sample::new(&[[11.0, 0.0, 0.0]]), &bins, &per).is_err());
    let nan = [[f64::NAN, 0.0, 0.0]];
    assert!(count_auto(&Sample::new(&nan), &bins, &Config::default()).is_err());
    let w = [1.0];
    let s = Sample {
        pos: &pts,
        weights: Some(&w),
        regions: None,
    };
    assert!(count_auto(&s, &bins, &Config::default()).is_err());
}

#[test]
fn polygon_distance_closed_forms() {
    use voronet::correlation::thick::closest_point_on_polygon;
    // Unit square in z = 0 (CCW from +z); the normal's sign does not matter.
    let sq = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    for n in [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]] {
        // Above the interior: the foot of the perpendicular.
        assert_eq!(
            closest_point_on_polygon([0.3, 0.6, 2.0], &sq, n),
            [0.3, 0.6, 0.0]
        );
        // Beyond an edge: the edge point; beyond a corner: the corner.
        assert_eq!(
            closest_point_on_polygon([2.0, 0.5, 1.0], &sq, n),
            [1.0, 0.5, 0.0]
        );
        assert_eq!(
            closest_point_on_polygon([-1.0, -2.0, 0.5], &sq, n),
            [0.0, 0.0, 0.0]
        );
    }
}

/// The paper's P(i,j,k) from face pixels against the exact distance: a face pixel lies within
/// one spacing of an exact face (its segment to a differently labelled neighbour leaves its
/// cell through an interior face), so d_pix >= d_exact - delta; an exact face point whose
/// lattice cube is inside the lattice has a face pixel at a corner of that cube (the corners
/// of a convex cell's cube cannot all share one label when a face crosses it), so
/// d_pix <= d_exact + sqrt(3) delta. Checked at every grid point whose exact nearest face point
/// is at least one spacing inside the lattice (sigma = 50 Mpc keeps P far from underflow so
/// that d = sigma sqrt(-2 ln P) is recovered to ~1e-6 Mpc).
#[test]
fn paper_pixel_probability_is_within_the_lattice_bounds_of_the_exact_one() {
    use voronet::correlation::thick::{FaceNetwork, probability_grid, probability_grid_pixels};
    use voronet::presets::NetworkPreset;
    use voronet::tessellate::{Options, Tessellation};
    let pre = NetworkPreset::LOCAL_CORRELATION;
    let domain = pre.seeded_box().unwrap();
    let seeds = voronet::seeds::poisson(pre.seeds, &domain, 4);
    let t = Tessellation::new(&domain, &seeds, &Options::default()).unwrap();
    let net = FaceNetwork::new(&t, &seeds).unwrap();
    let (half, px, sigma) = (0.5 * pre.side, 30, 50.0);
    let delta = pre.side / (px - 1) as f64;
    let pe = probability_grid(&net, -half, half, px, sigma).unwrap();
    let pp = probability_grid_pixels(&seeds, -half, half, px, sigma).unwrap();
    let d = |p: f64| sigma * (-2.0 * p.ln()).max(0.0).sqrt();
    let mut checked = 0;
    let mut on_face = 0;
    for n in 0..px * px * px {
        let x = [n / (px * px), (n / px) % px, n % px].map(|i| -half + i as f64 * delta);
        let (de, q) = net.nearest_face(x).unwrap();
        assert!(
            (d(pe[n]) - de).abs() < 1e-6,
            "exact grid: {} vs {de}",
            d(pe[n])
        );
        if pp[n] == 1.0 {
            on_face += 1;
        }
        if q.iter().all(|c| c.abs() < half - delta) {
            let dp = d(pp[n]);
            assert!(
                dp >= de - delta - 1e-6 && dp <= de + 3f64.sqrt() * delta + 1e-6,
                "point {x:?}: face-pixel distance {dp} vs exact {de} (delta {delta})"
            );
            checked += 1;
        }
    }
    // Most points qualify, and the face pixels (P = 1) are a real fraction of the lattice.
    assert!(checked > px * px * px / 2, "{checked} points checked");
    assert!(
        on_face > 1000 && on_face < px * px * px / 2,
        "{on_face} face pixels"
    );
}

#[test]
fn thick_faces_cluster_and_grid_agrees_with_exact_beyond_the_voxel() {
    // The local analysis at reduced size: xi > 0 and decreasing at small r (galaxies concentrate
    // on the faces); the grid sampler's xi agrees with the exact one within 25% at 4-10 Mpc
    // (above the 1.63 Mpc voxel, where the grid's smoothing no longer matters), same network.
    use voronet::correlation::thick::{LocalParams, Method, local_analysis};
    let mut pe = LocalParams::paper(Method::Exact, 3);
    pe.galaxies = 3000;
    let mut pg = pe.clone();
    pg.method = Method::Grid { pixels: 60 };
    let (e, g) = (local_analysis(&pe).unwrap(), local_analysis(&pg).unwrap());
    assert_eq!(e.centre, g.centre);
    assert!(e.centre_distance < 0.5 * 96.24);
    for w in e.bins[1..8].windows(2) {
        assert!(
            w[0].xi > w[1].xi && w[1].xi > 0.0,
            "xi not decreasing: {} {}",
            w[0].xi,
            w[1].xi
        );
    }
    for (a, b) in e
        .bins
        .iter()
        .zip(&g.bins)
        .filter(|(a, _)| a.r > 4.0 && a.r < 10.0)
    {
        assert!(
            (a.xi - b.xi).abs() < 0.25 * a.xi + 3.0 * (a.err() + b.err()),
            "r {}: {} vs {}",
            a.r,
            a.xi,
            b.xi
        );
    }
    assert!(e.fit.is_some());
}

#[test]
fn paircount_cli_equals_brute_force_and_reports_keys() {
    let dir = std::env::temp_dir().join(format!("voronet-paircount-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = clustered(300, 10.0, 51);
    let b = uniform(200, 10.0, 52);
    let write = |name: &str, p: &[[f64; 3]]| {
        let f = dir.join(name);
        let text: String = p
            .iter()
            .map(|q| format!("{:e} {:e} {:e}\n", q[0], q[1], q[2]))
            .collect();
        std::fs::write(&f, text).unwrap();
        f
    };
    let (fa, fb) = (write("a.txt", &a), write("b.txt", &b));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_voronet"))
        .args(["paircount", "--data"])
        .arg(&fa)
        .arg("--randoms")
        .arg(&fb)
        .args([
            "--rmin",
            "0",
            "--rmax",
            "4",
            "--nbins",
            "8",
            "--periodic",
            "10",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let bins = Bins::linear(0.0, 4.0, 8).unwrap();
    let cfg = Config {
        boundary: Boundary::Periodic(10.0),
        refine: 2,
    };
    // The files round-trip the coordinates exactly ({:e} prints the shortest exact form).
    let dd = brute_auto(&Sample::new(&a), &bins, &cfg).unwrap();
    let dr = brute_cross(&Sample::new(&a), &Sample::new(&b), &bins, &cfg).unwrap();
    for k in 0..8 {
        let row = &v["bins"][k];
        assert_eq!(row["dd"].as_u64().unwrap(), dd.counts[k]);
        assert_eq!(row["dr"].as_u64().unwrap(), dr.counts[k]);
        assert!(row["rmin"].is_number() && row["rmax"].is_number() && row["rr"].is_number());
    }
    assert!(v["pairs_per_s"].is_number() && v["elapsed_s"].is_number());
    assert!(v.get("repeat_s").is_none(), "repeat_s without --repeat");
    // --repeat 3: the same counts, and one time per run, the first the reported elapsed_s.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_voronet"))
        .args(["paircount", "--data"])
        .arg(&fa)
        .arg("--randoms")
        .arg(&fb)
        .args([
            "--rmin",
            "0",
            "--rmax",
            "4",
            "--nbins",
            "8",
            "--periodic",
            "10",
            "--json",
            "--threads",
            "2",
            "--repeat",
            "3",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let w: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(w["bins"], v["bins"], "counts with --repeat 3");
    let times = w["repeat_s"].as_array().expect("repeat_s with --repeat 3");
    assert_eq!(times.len(), 3);
    assert_eq!(times[0], w["elapsed_s"]);
    assert!(times.iter().all(|t| t.as_f64().is_some_and(|t| t > 0.0)));
    // correlate on the same points: the JSON keys of the issue.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_voronet"))
        .arg("correlate")
        .arg(&fa)
        .arg("--randoms")
        .arg(&fb)
        .args([
            "--rmin",
            "0.2",
            "--rmax",
            "4",
            "--bins",
            "6",
            "--periodic",
            "10",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["rmin", "rmax", "dd", "dr", "rr", "xi", "xi_err"] {
        assert!(!v["bins"][0][key].is_null(), "bins[0].{key} missing");
    }
    for key in ["r0", "gamma", "pairs_per_s", "elapsed_s"] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    // Bad input: a malformed points file names file and line, non-zero exit.
    std::fs::write(dir.join("bad.txt"), "1 2 3\n4 five 6\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_voronet"))
        .args(["paircount", "--data"])
        .arg(dir.join("bad.txt"))
        .args(["--rmin", "0", "--rmax", "1", "--nbins", "2"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.txt:2"), "{err}");
    // A sky catalog without redshifts cannot be the data: the error says why.
    std::fs::write(dir.join("noz.csv"), "ra,dec\n10,1\n20,2\n30,3\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_voronet"))
        .arg("correlate")
        .arg(dir.join("noz.csv"))
        .args(["--format", "csv", "--randoms", "100"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("noz.csv: 0 galaxies with a redshift") && err.contains("--randoms"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sdss_zcat_small_scale_slope_matches_the_literature() {
    // Real data: a random quarter of zcat and of its randoms, Landy-Szalay in redshift space
    // (Mpc/h, D = c z / 100) over 2-16 Mpc/h. Literature xi(s): s_0 ~ 8 Mpc/h (Zehavi et al.
    // 2002, SDSS), 6.28 Mpc/h and gamma 1.52 (Tucker et al. 1997, LCRS); the full zcat gives
    // 8.39 and 1.49 (docs/correlation.md). Accept s_0 in [6, 11] and gamma in [1.2, 1.9].
    use voronet::catalog::{self, Cosmology, Format, ReadOptions};
    use voronet::correlation::randoms::Radial;
    use voronet::correlation::survey::{SkyPoints, measure};
    let dir = std::path::Path::new("../shared/data/sdss-main-zcat");
    let (zf, rf) = (dir.join("zcat.dat"), dir.join("randoms.1E5.555.ijack"));
    if !(zf.is_file() && rf.is_file()) {
        eprintln!("skipped: ../shared/data/sdss-main-zcat absent");
        return;
    }
    let opts = ReadOptions {
        cosmology: Cosmology::with_h0(100.0).unwrap(),
        ..ReadOptions::default()
    };
    let d = SkyPoints::of(&catalog::read(&zf, Format::Zcat, &opts).unwrap(), true);
    let r = SkyPoints::of(
        &catalog::read(&rf, Format::ZcatRandoms, &opts).unwrap(),
        false,
    );
    let mut g = Pcg64::seed_from_u64(61);
    let dpos: Vec<[f64; 3]> = d
        .pos
        .iter()
        .filter(|_| g.random::<f64>() < 0.25)
        .copied()
        .collect();
    let rpos_all = r
        .place(&Radial::nz_of(&d.z, 145).unwrap(), &opts.cosmology, 1)
        .unwrap();
    let rpos: Vec<[f64; 3]> = rpos_all
        .iter()
        .filter(|_| g.random::<f64>() < 0.25)
        .copied()
        .collect();
    let bins = Bins::log(2.0, 16.0, 8).unwrap();
    let m = measure(
        Estimator::LandySzalay,
        &Sample::new(&dpos),
        Some(&Sample::new(&rpos)),
        &bins,
        &Config::default(),
    )
    .unwrap();
    let f = fit_power_law(&m.bins, 0.0, 100.0).unwrap();
    assert!(
        (6.0..11.0).contains(&f.r0) && (1.2..1.9).contains(&f.gamma),
        "{f:?}"
    );
}
