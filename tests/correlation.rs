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
