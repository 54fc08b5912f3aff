//! The 2D and angular pair counts (r_p pi, s mu, theta) against their O(N^2) brute force on
//! every path (walled, periodic with shifted images and with the wrapped small grid, weights,
//! jackknife labels, z and midpoint line of sight), the estimators' closed forms (w_p and the
//! multipoles of a constant xi), the analytic periodic RR, the jackknife region builders, and
//! `voronet paircount --mode rppi|smu|theta` against the library's brute force.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use voronet::correlation::estimators::{Normalised, XiFlat, multipoles, wp};
use voronet::correlation::modes::{
    brute_auto2, brute_cross2, chord_bins, count_theta_auto, directions,
};
use voronet::correlation::pairs::brute_auto;
use voronet::correlation::survey::{regions_from_randoms, sky_regions};
use voronet::correlation::*;

fn uniform(n: usize, lo: f64, l: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut r = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| [0, 1, 2].map(|_| lo + l * r.random::<f64>()))
        .collect()
}

/// Gaussian-ish blobs (so that the small-separation bins are populated).
fn clustered(n: usize, l: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut r = Pcg64::seed_from_u64(seed);
    let c = uniform(6, 0.0, l, seed + 50);
    (0..n)
        .map(|i| {
            [0, 1, 2].map(|d| (c[i % 6][d] + 0.08 * l * (r.random::<f64>() - 0.5)).rem_euclid(l))
        })
        .collect()
}

fn assert_same(a: &PairCounts, b: &PairCounts, what: &str) {
    assert_eq!(a.counts, b.counts, "{what}: counts differ from brute force");
    assert!(a.total() > 0, "{what}: the test must count some pairs");
    for (x, y) in a
        .weighted
        .iter()
        .zip(&b.weighted)
        .chain(a.involving.iter().zip(&b.involving))
    {
        // The same products summed in another order: 1e-12 relative.
        assert!(
            (x - y).abs() <= 1e-12 * y.abs().max(1.0),
            "{what}: {x} vs {y}"
        );
    }
    assert_eq!(a.involving.len(), b.involving.len(), "{what}");
}

#[test]
fn rppi_and_smu_equal_brute_force_on_every_path() {
    let l = 10.0;
    let a = clustered(500, l, 1);
    let b = uniform(400, 0.0, l, 2);
    let mut r = Pcg64::seed_from_u64(3);
    let wa: Vec<f64> = (0..a.len()).map(|_| 0.5 + r.random::<f64>()).collect();
    let ja: Vec<u32> = a.iter().map(|p| (p[0] / l * 4.0) as u32 % 4).collect();
    let jb: Vec<u32> = b.iter().map(|p| (p[1] / l * 4.0) as u32 % 4).collect();
    let plain = (Sample::new(&a), Sample::new(&b));
    let rich = (
        Sample {
            pos: &a,
            weights: Some(&wa),
            regions: Some(&ja),
        },
        Sample {
            pos: &b,
            weights: None,
            regions: Some(&jb),
        },
    );
    let b2s = [
        Bins2::rppi(Bins::log(0.1, 2.5, 7).unwrap(), 2.0, 4, Los::Z).unwrap(),
        Bins2::rppi(Bins::linear(0.0, 1.5, 5).unwrap(), 3.0, 3, Los::Z).unwrap(),
        Bins2::smu(Bins::log(0.2, 3.0, 6).unwrap(), 1.0, 5, Los::Z).unwrap(),
        Bins2::smu(Bins::linear(0.0, 2.0, 4).unwrap(), 0.7, 3, Los::Z).unwrap(),
    ];
    for bins in &b2s {
        // refine 1 with reach 3.2 in a box of 10 has 3 cells per axis: the wrapped path.
        for (boundary, refine) in [
            (Boundary::Walled, 1),
            (Boundary::Walled, 3),
            (Boundary::Periodic(l), 1),
            (Boundary::Periodic(l), 3),
        ] {
            let cfg = Config { boundary, refine };
            for (name, (x, y)) in [("plain", plain), ("weights+jackknife", rich)] {
                let what = format!("{:?} {:?} refine {refine} {name}", bins.kind, boundary);
                assert_same(
                    &count_auto2(&x, bins, &cfg).unwrap(),
                    &brute_auto2(&x, bins, &cfg).unwrap(),
                    &format!("auto {what}"),
                );
                assert_same(
                    &count_cross2(&x, &y, bins, &cfg).unwrap(),
                    &brute_cross2(&x, &y, bins, &cfg).unwrap(),
                    &format!("cross {what}"),
                );
                // The explicit AVX2 loop (s mu along z, when the CPU has it) and the portable
                // one: each equal to brute force, and to each other bit for bit (the same
                // values pair by pair, added in the same order).
                let mut runs = Vec::new();
                for k in [Kernel::Avx2, Kernel::Portable] {
                    let auto = count_auto2_with(&x, bins, &cfg, k).unwrap();
                    let cross = count_cross2_with(&x, &y, bins, &cfg, k).unwrap();
                    let w = format!("{what} {k:?}");
                    assert_same(&auto, &brute_auto2(&x, bins, &cfg).unwrap(), &w);
                    assert_same(&cross, &brute_cross2(&x, &y, bins, &cfg).unwrap(), &w);
                    runs.push((auto, cross));
                }
                for (v, s) in [(&runs[0].0, &runs[1].0), (&runs[0].1, &runs[1].1)] {
                    assert_eq!(v.counts, s.counts, "{what}");
                    let bits = |c: &PairCounts| -> Vec<u64> {
                        c.weighted
                            .iter()
                            .chain(&c.involving)
                            .map(|x| x.to_bits())
                            .collect()
                    };
                    assert_eq!(bits(v), bits(s), "{what}: AVX2 and portable sums differ");
                }
            }
        }
    }
}

#[test]
fn midpoint_line_of_sight_equals_brute_force_far_from_the_origin() {
    // A survey-like patch 80-90 units from the observer, coordinates offset (the rounding
    // margins of the grid are exercised), with the midpoint line of sight.
    let a: Vec<[f64; 3]> = clustered(600, 10.0, 11)
        .iter()
        .map(|p| [p[0] + 80.0, p[1] - 5.0, p[2] + 3.0])
        .collect();
    let b: Vec<[f64; 3]> = uniform(400, 0.0, 10.0, 12)
        .iter()
        .map(|p| [p[0] + 80.0, p[1] - 5.0, p[2] + 3.0])
        .collect();
    let cfg = Config::default();
    for bins in [
        Bins2::rppi(Bins::log(0.1, 2.0, 6).unwrap(), 3.0, 3, Los::Midpoint).unwrap(),
        Bins2::smu(Bins::log(0.1, 3.0, 6).unwrap(), 1.0, 4, Los::Midpoint).unwrap(),
    ] {
        let (x, y) = (Sample::new(&a), Sample::new(&b));
        assert_same(
            &count_auto2(&x, &bins, &cfg).unwrap(),
            &brute_auto2(&x, &bins, &cfg).unwrap(),
            "midpoint auto",
        );
        assert_same(
            &count_cross2(&x, &y, &bins, &cfg).unwrap(),
            &brute_cross2(&x, &y, &bins, &cfg).unwrap(),
            "midpoint cross",
        );
    }
    // A periodic box has no observer: refused.
    let bins = Bins2::rppi(Bins::log(0.1, 2.0, 6).unwrap(), 3.0, 3, Los::Midpoint).unwrap();
    let cfg = Config {
        boundary: Boundary::Periodic(200.0),
        refine: 0,
    };
    assert!(count_auto2(&Sample::new(&a), &bins, &cfg).is_err());
}

#[test]
fn rppi_pi_is_dz_and_rp_the_transverse_separation() {
    // Two points: dz = 1.5, transverse 0.8 -> rp bin [0.5, 1), pi bin [1, 2): one pair.
    let p = vec![[1.0, 1.0, 1.0], [1.8, 1.0, 2.5]];
    let bins = Bins2::rppi(Bins::linear(0.0, 2.0, 4).unwrap(), 3.0, 3, Los::Z).unwrap();
    let c = count_auto2(&Sample::new(&p), &bins, &Config::default()).unwrap();
    let mut want = vec![0u64; 12];
    want[3 + 1] = 1; // rp bin 1 (of 4) x 3 pi bins + pi bin 1
    assert_eq!(c.counts, want);
    // s mu: s = 1.7, mu = 1.5/1.7 = 0.882 -> s bin [1.5, 2), mu bin [0.8, 1.0) of 5.
    let bins = Bins2::smu(Bins::linear(0.0, 2.0, 4).unwrap(), 1.0, 5, Los::Z).unwrap();
    let c = count_auto2(&Sample::new(&p), &bins, &Config::default()).unwrap();
    assert_eq!(c.counts.iter().position(|&x| x == 1), Some(3 * 5 + 4));
    assert_eq!(c.total(), 1);
}

#[test]
fn theta_counts_equal_brute_force_chords_and_arccos() {
    let mut r = Pcg64::seed_from_u64(21);
    // A cap of the sky, RA 10-60, Dec 0-40, with a clump.
    let (mut ra, mut dec) = (Vec::new(), Vec::new());
    for i in 0..900 {
        let (a, d) = if i % 3 == 0 {
            (
                30.0 + 2.0 * r.random::<f64>(),
                20.0 + 2.0 * r.random::<f64>(),
            )
        } else {
            (10.0 + 50.0 * r.random::<f64>(), 40.0 * r.random::<f64>())
        };
        ra.push(a);
        dec.push(d);
    }
    let u = directions(&ra, &dec);
    let theta = Bins::log(0.05, 20.0, 12).unwrap();
    let c = count_theta_auto(&Sample::new(&u), &theta).unwrap();
    let chords = chord_bins(&theta).unwrap();
    let b = brute_auto(&Sample::new(&u), &chords, &Config::default()).unwrap();
    assert_eq!(c.counts, b.counts);
    assert_eq!(c.edges, theta.edges());
    // Independent reference: the angle by arccos of the dot product, for the pairs not within
    // 1e-9 degrees of an edge (none are, on random input; the count is checked).
    let mut want = vec![0u64; theta.len()];
    let mut near = 0;
    for i in 0..u.len() {
        for j in i + 1..u.len() {
            let dot: f64 = (0..3).map(|k| u[i][k] * u[j][k]).sum();
            let t = dot.clamp(-1.0, 1.0).acos().to_degrees();
            if theta.edges().iter().any(|e| (t - e).abs() < 1e-9) {
                near += 1;
                continue;
            }
            if let Some(k) = theta.edges().windows(2).position(|e| e[0] <= t && t < e[1]) {
                want[k] += 1;
            }
        }
    }
    assert_eq!(near, 0);
    assert_eq!(c.counts, want);
    assert!(c.total() > 10_000);
}

#[test]
fn periodic_rppi_and_smu_counts_match_the_analytic_volume() {
    // 6000 Poisson points in a periodic box of 40: DD per 2D bin vs N(N-1)/2 x volume / V.
    let l = 40.0;
    let p = uniform(6000, 0.0, l, 31);
    let cfg = Config {
        boundary: Boundary::Periodic(l),
        refine: 0,
    };
    for bins in [
        Bins2::rppi(Bins::linear(2.0, 10.0, 4).unwrap(), 8.0, 4, Los::Z).unwrap(),
        Bins2::smu(Bins::linear(4.0, 12.0, 4).unwrap(), 1.0, 4, Los::Z).unwrap(),
    ] {
        let c = count_auto2(&Sample::new(&p), &bins, &cfg).unwrap();
        let e = Normalised::analytic(&bins.analytic_fraction(l * l * l), p.len());
        // Poisson chi^2 over 16 bins: below 39.3 (p = 0.001 for 16 dof).
        let chi2: f64 = c
            .counts
            .iter()
            .zip(&e.counts)
            .map(|(&o, &m)| (o as f64 - m).powi(2) / m)
            .sum();
        assert!(chi2 < 39.3, "{:?}: chi2 {chi2}", bins.kind);
    }
}

#[test]
fn wp_and_multipoles_of_a_constant_xi() {
    // xi = c in every bin: w_p = 2 c pimax; xi_0 = c (mu_max = 1), xi_2 = 0 (int_0^1 P_2 = 0).
    let c = 0.37;
    let rp = Bins2::rppi(Bins::log(0.1, 10.0, 3).unwrap(), 40.0, 40, Los::Z).unwrap();
    let f = XiFlat {
        xi: vec![c; rp.len()],
        jack: vec![vec![c; rp.len()]; 3],
    };
    for b in wp(&rp, &f, &vec![100; rp.len()]).unwrap() {
        assert!((b.wp - 2.0 * c * 40.0).abs() < 1e-12, "{}", b.wp);
        // Identical resamples: no spread, up to the rounding of their mean.
        assert!(b.wp_err_jack.unwrap() < 1e-12, "{:?}", b.wp_err_jack);
    }
    let sm = Bins2::smu(Bins::log(1.0, 10.0, 3).unwrap(), 1.0, 7, Los::Z).unwrap();
    let f = XiFlat {
        xi: vec![c; sm.len()],
        jack: Vec::new(),
    };
    for b in multipoles(&sm, &f).unwrap() {
        assert!(
            (b.xi0 - c).abs() < 1e-14 && b.xi2.abs() < 1e-14,
            "{} {}",
            b.xi0,
            b.xi2
        );
    }
    // xi(mu) = P_2(mu) sampled per bin as its bin average: xi_2 = 1 exactly, xi_0 = 0.
    let n = 10;
    let sm = Bins2::smu(Bins::log(1.0, 10.0, 1).unwrap(), 1.0, n, Los::Z).unwrap();
    let xi: Vec<f64> = (0..n)
        .map(|j| {
            let (a, b) = (j as f64 / n as f64, (j + 1) as f64 / n as f64);
            0.5 * ((b * b * b - b) - (a * a * a - a)) / (b - a)
        })
        .collect();
    let m = multipoles(
        &sm,
        &XiFlat {
            xi,
            jack: Vec::new(),
        },
    )
    .unwrap();
    // The bin averages of P_2 projected back: 5 sum_j avg_j^2 dmu = 1 - 5 int (P_2 - avg)^2,
    // and P_2' = 3 mu gives 5 int 9 mu^2 h^2 / 12 = 1.25 h^2 (h = 1/n) to leading order.
    let h2 = 1.0 / (n * n) as f64;
    assert!(m[0].xi0.abs() < 1e-14, "{}", m[0].xi0);
    assert!(
        (m[0].xi2 - (1.0 - 1.25 * h2)).abs() < 0.01 * h2,
        "{}",
        m[0].xi2
    );
}

#[test]
fn jackknife_regions_from_the_randoms_column_and_equal_area() {
    let mut r = Pcg64::seed_from_u64(41);
    let n = 3000;
    let rra: Vec<f64> = (0..n).map(|_| 100.0 + 60.0 * r.random::<f64>()).collect();
    let rdec: Vec<f64> = (0..n)
        .map(|_| (r.random::<f64>() * 0.6).asin().to_degrees())
        .collect();
    // The file's index: 7 RA strips numbered 10, 20, ..., 70.
    let tag: Vec<i64> = rra
        .iter()
        .map(|a| 10 * (1 + ((a - 100.0) / 60.0 * 7.0) as i64))
        .collect();
    let dra: Vec<f64> = (0..500).map(|_| 100.0 + 60.0 * r.random::<f64>()).collect();
    let ddec: Vec<f64> = (0..500)
        .map(|_| (r.random::<f64>() * 0.6).asin().to_degrees())
        .collect();
    let (du, ru) = (directions(&dra, &ddec), directions(&rra, &rdec));
    let (ld, lr, k) = regions_from_randoms(&du, &ru, &tag).unwrap();
    assert_eq!(k, 7);
    for (i, &l) in lr.iter().enumerate() {
        assert_eq!(tag[i], 10 * (l as i64 + 1));
    }
    // Each galaxy has the label of its nearest random (brute-force scan).
    for (i, d) in du.iter().enumerate() {
        let near = (0..ru.len())
            .min_by(|&a, &b| {
                let da: f64 = (0..3).map(|k| (ru[a][k] - d[k]).powi(2)).sum();
                let db: f64 = (0..3).map(|k| (ru[b][k] - d[k]).powi(2)).sum();
                da.total_cmp(&db)
            })
            .unwrap();
        assert_eq!(ld[i], lr[near]);
    }
    // Equal-area regions: 12 = 4 RA slabs x 3 Dec bands, each holding n/12 randoms (+-1
    // per cut).
    let (_, lr) = sky_regions((&dra, &ddec), (&rra, &rdec), 12).unwrap();
    for k in 0..12u32 {
        let c = lr.iter().filter(|&&x| x == k).count() as i64;
        assert!((c - n as i64 / 12).abs() <= 2, "region {k}: {c}");
    }
}

#[test]
fn paircount_modes_on_the_command_line_equal_brute_force() {
    let dir = std::env::temp_dir().join(format!("voronet-modes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = clustered(300, 10.0, 61);
    let f = dir.join("a.txt");
    let text: String = a
        .iter()
        .map(|q| format!("{:e} {:e} {:e}\n", q[0], q[1], q[2]))
        .collect();
    std::fs::write(&f, text).unwrap();
    let run = |args: &[&str]| -> serde_json::Value {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_voronet"))
            .args(["paircount", "--data"])
            .arg(&f)
            .args(args)
            .arg("--json")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let cfg = Config {
        boundary: Boundary::Periodic(10.0),
        refine: 0,
    };
    let v = run(&[
        "--mode",
        "rppi",
        "--rmin",
        "0",
        "--rmax",
        "3",
        "--nbins",
        "3",
        "--pimax",
        "4",
        "--periodic",
        "10",
    ]);
    let b2 = Bins2::rppi(Bins::linear(0.0, 3.0, 3).unwrap(), 4.0, 4, Los::Z).unwrap();
    let want = brute_auto2(&Sample::new(&a), &b2, &cfg).unwrap();
    assert_eq!(v["bins"].as_array().unwrap().len(), 12);
    for k in 0..12 {
        let row = &v["bins"][k];
        assert_eq!(row["dd"].as_u64().unwrap(), want.counts[k]);
        assert_eq!(
            row["pi_max"].as_f64().unwrap() - row["pi_min"].as_f64().unwrap(),
            1.0
        );
        assert!(row["rp_min"].is_number() && row["rp_max"].is_number());
    }
    let v = run(&[
        "--mode", "smu", "--rmin", "0.5", "--rmax", "4", "--nbins", "4", "--log", "--nmu", "5",
    ]);
    let b2 = Bins2::smu(Bins::log(0.5, 4.0, 4).unwrap(), 1.0, 5, Los::Z).unwrap();
    let want = brute_auto2(&Sample::new(&a), &b2, &Config::default()).unwrap();
    for k in 0..20 {
        assert_eq!(v["bins"][k]["dd"].as_u64().unwrap(), want.counts[k]);
        assert!(v["bins"][k]["mu_max"].is_number() && v["bins"][k]["s_min"].is_number());
    }
    let v = run(&[
        "--mode", "theta", "--rmin", "1", "--rmax", "30", "--nbins", "5", "--log",
    ]);
    let u: Vec<[f64; 3]> = a
        .iter()
        .map(|p| {
            let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            p.map(|c| c / n)
        })
        .collect();
    let want = brute_auto(
        &Sample::new(&u),
        &chord_bins(&Bins::log(1.0, 30.0, 5).unwrap()).unwrap(),
        &Config::default(),
    )
    .unwrap();
    for k in 0..5 {
        assert_eq!(v["bins"][k]["dd"].as_u64().unwrap(), want.counts[k]);
        assert!(v["bins"][k]["theta_min"].is_number());
    }
    assert!(want.total() > 0);
    std::fs::remove_dir_all(&dir).ok();
}
