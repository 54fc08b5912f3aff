//! Void statistics: the Kiang and Ferenc-Neda PDFs, tail-accurate survival functions, fits,
//! the Poisson-Voronoi literature, the paper's pdf values, large-void probabilities, CLI.

use rand::SeedableRng;
use rand_distr::{Distribution, Gamma};
use std::process::Command;
use voronet::numeric::gamma::{digamma, ln_gamma_p, ln_gamma_q, trigamma};
use voronet::stats::fit::{Histogram, fit_kiang_chi2, fit_kiang_mle, moments};
use voronet::stats::laws::{ferenc_neda_paper_pdf, kiang_paper_pdf};
use voronet::stats::tails::chi2_sf;
use voronet::stats::tails::{eridanus_ratios, expected_count, ratio_probabilities};
use voronet::stats::{VolumeLaw, analyse};
use voronet::tessellate::{Domain, Options, Tessellation, cell_statistics};
use voronet::volumes::{CellSelection, cell_volumes, parse_cell_volumes};

fn laws() -> Vec<VolumeLaw> {
    vec![
        VolumeLaw::Kiang { d: 3.0 },
        VolumeLaw::Kiang { d: 2.75 },
        VolumeLaw::Kiang { d: 1.0 },
        VolumeLaw::FerencNeda { d: 3.0 },
        VolumeLaw::FerencNeda { d: 2.0 },
        VolumeLaw::FerencNeda { d: 1.0 },
    ]
}

/// Composite Simpson of f on [a, b] with n (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn pdfs_integrate_to_one_with_mean_one_and_variance_one_over_shape() {
    for l in laws() {
        // Beyond x = 60 every law here is below e^-100; Simpson's error at 2e5 steps is ~1e-13.
        let z = simpson(|x| l.pdf(x), 0.0, 60.0, 200_000);
        let m = simpson(|x| x * l.pdf(x), 0.0, 60.0, 200_000);
        let v = simpson(|x| (x - 1.0).powi(2) * l.pdf(x), 0.0, 60.0, 200_000);
        assert!((z - 1.0).abs() < 1e-9, "{}: integral {z}", l.label());
        assert!((m - 1.0).abs() < 1e-9, "{}: mean {m}", l.label());
        assert!(
            (v - l.variance()).abs() < 1e-9,
            "{}: variance {v}",
            l.label()
        );
        assert!((l.raw_moment(2) - 1.0 - l.variance()).abs() < 1e-14);
    }
    // Kiang: variance 1/(2d); FN: 2/(3d+1), i.e. 0.2 at d = 3.
    assert!((VolumeLaw::FerencNeda { d: 3.0 }.variance() - 0.2).abs() < 1e-15);
    assert!((VolumeLaw::Kiang { d: 3.0 }.variance() - 1.0 / 6.0).abs() < 1e-15);
}

#[test]
fn pdfs_equal_the_papers_printed_formulas() {
    for d in [1.0, 2.0, 2.75, 3.0] {
        for x in [0.1, 0.5, 1.0, 2.0, 3.0, 7.0] {
            let k = VolumeLaw::Kiang { d }.pdf(x);
            let f = VolumeLaw::FerencNeda { d }.pdf(x);
            assert!(
                (k / kiang_paper_pdf(x, d) - 1.0).abs() < 1e-12,
                "H({x}; {d})"
            );
            assert!(
                (f / ferenc_neda_paper_pdf(x, d) - 1.0).abs() < 1e-12,
                "FN({x}; {d})"
            );
        }
    }
}

#[test]
fn papers_pdf_values_are_reproduced_as_pdf_values() {
    let fnl = VolumeLaw::FerencNeda { d: 3.0 };
    let k = VolumeLaw::Kiang { d: 2.75 };
    // The paper quotes 3.2e-3, 2.1e-3 and 1.47e-18 (two or three digits, truncated).
    let a = fnl.pdf(3.0);
    let b = k.pdf(3.0);
    let c = fnl.pdf(300.0 / 27.0);
    assert!((3.2e-3..3.3e-3).contains(&a), "FN(3;3) = {a:e}");
    assert!((2.1e-3..2.2e-3).contains(&b), "H(3;2.75) = {b:e}");
    assert!((1.47e-18..1.48e-18).contains(&c), "FN(300/27;3) = {c:e}");
    // ... and they are not the survival probabilities, which are smaller by factors 3.8 and 4.6.
    assert!(fnl.sf(3.0) < 0.3 * a && fnl.sf(300.0 / 27.0) < 0.25 * c);
}

#[test]
fn survival_functions_match_quadrature_far_in_the_tail() {
    for l in laws() {
        let k = l.shape();
        for x0 in [0.3, 1.0, 3.0, 300.0 / 27.0, 100.0, 1371.742] {
            // ln SF(x0) = ln pdf(x0) + ln int_0^inf pdf(x0 + t)/pdf(x0) dt: the ratio is
            // (1 + t/x0)^(k-1) e^(-k t), negligible (< e^-80) beyond t = 80/k.
            let ratio = |t: f64| ((k - 1.0) * (t / x0).ln_1p() - k * t).exp();
            let i = simpson(ratio, 0.0, 80.0 / k, 100_000);
            let ln_sf = l.ln_pdf(x0) + i.ln();
            let got = l.ln_sf(x0);
            assert!(
                (got - ln_sf).abs() < 1e-9 * ln_sf.abs().max(1.0),
                "{} at {x0}: {got} vs quadrature {ln_sf}",
                l.label()
            );
            // CDF + SF = 1 where both are representable.
            if got > -30.0 {
                assert!((l.cdf(x0) + l.sf(x0) - 1.0).abs() < 1e-13);
            }
        }
    }
}

#[test]
fn incomplete_gamma_matches_closed_forms_and_statrs() {
    // Integer order n: Q(n, x) = e^-x sum_{j<n} x^j / j!, evaluated in logs (exact reference
    // down to x = 7000, where Q ~ 1e-2960 and statrs underflows to 0).
    for n in [1u32, 2, 5, 10] {
        for x in [0.01, 0.5, 3.0, 12.0, 55.5, 700.0, 6858.7] {
            let mut term: f64 = 0.0; // ln of x^j / j!
            let mut terms = vec![0.0];
            for j in 1..n {
                term += (x / j as f64).ln();
                terms.push(term);
            }
            let mx = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let ln_q = -x + mx + terms.iter().map(|t| (t - mx).exp()).sum::<f64>().ln();
            let got = ln_gamma_q(n as f64, x);
            assert!(
                (got - ln_q).abs() < 1e-12 * ln_q.abs().max(1.0),
                "Q({n}, {x}): {got} vs {ln_q}"
            );
            let q = ln_q.exp();
            if q > 1e-300 && q < 0.5 {
                let s = statrs::function::gamma::gamma_ur(n as f64, x);
                assert!(
                    (s / q - 1.0).abs() < 1e-12,
                    "statrs Q({n},{x}) = {s:e} vs {q:e}"
                );
            }
        }
    }
    // Small P keeps its relative accuracy: P(1, x) = -expm1(-x), 1e-8 at x = 1e-8.
    for x in [1e-8f64, 1e-3, 0.5] {
        let p: f64 = -(-x).exp_m1();
        assert!((ln_gamma_p(1.0, x) - p.ln()).abs() < 1e-13, "P(1, {x})");
    }
    // Half-integer order 1/2: Q(1/2, x) = erfc(sqrt x), against tabulated erfc (20 digits;
    // statrs 0.19's erfc(1) is off by 4e-11 relative, so it is not the reference here).
    for (x, e) in [
        (0.25, 0.479_500_122_186_953_5),
        (1.0, 0.157_299_207_050_285_13),
        (4.0, 4.677_734_981_047_266e-3),
        (9.0, 2.209_049_699_858_544e-5),
    ] {
        let q = ln_gamma_q(0.5, x).exp();
        assert!(
            (q / e - 1.0).abs() < 1e-13,
            "Q(1/2, {x}) = {q:e} vs erfc {e:e}"
        );
    }
    // chi^2 on 2 dof: p = exp(-chi2/2) exactly; chi2 = 1778 -> log10 p = -386.07.
    let (p, l10) = chi2_sf(1778.0, 2.0);
    assert_eq!(p, 0.0);
    assert!((l10 + 889.0 / std::f64::consts::LN_10).abs() < 1e-10);
    let (p, _) = chi2_sf(3.0, 2.0);
    assert!((p - (-1.5f64).exp()).abs() < 1e-15);
    // digamma / trigamma against known values: psi(1) = -gamma_E, psi'(1) = pi^2/6.
    assert!((digamma(1.0) + 0.577_215_664_901_532_9).abs() < 1e-14);
    assert!((trigamma(1.0) - std::f64::consts::PI.powi(2) / 6.0).abs() < 1e-14);
    assert!((trigamma(0.5) - std::f64::consts::PI.powi(2) / 2.0).abs() < 1e-13);
}

/// Normalised gamma samples of shape k.
fn gamma_sample(k: f64, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let g = Gamma::new(k, 1.0 / k).unwrap();
    (0..n).map(|_| g.sample(&mut rng)).collect()
}

#[test]
fn fits_recover_d_from_gamma_samples_with_honest_errors() {
    // 40 replicas of N = 2000 gamma(5.5) volumes: pulls (d_hat - d) / sigma must have mean ~0
    // (|mean| < 0.5, i.e. 3 sigma of a mean of 40) and rms in [0.7, 1.35] (chi distribution
    // with 40 dof: 3 sigma band), for both fits.
    let (k, n, reps) = (5.5, 2000, 40);
    let mut pulls = [Vec::new(), Vec::new()];
    for r in 0..reps {
        let v = gamma_sample(k, n, 1000 + r);
        let st = analyse(&v, 40).unwrap();
        pulls[0].push((st.kiang_mle.shape - k) / st.kiang_mle.sigma_shape);
        pulls[1].push((st.kiang_free_chi2.shape - k) / st.kiang_free_chi2.sigma_shape);
        // The true law fits: chi^2 below dof + 5 sqrt(2 dof).
        let c = st.kiang_mle.chi2;
        assert!(
            c.chi2 < c.dof as f64 + 5.0 * (2.0 * c.dof as f64).sqrt(),
            "replica {r}: chi2 {c:?}"
        );
    }
    for (name, p) in ["mle", "chi2"].iter().zip(&pulls) {
        let mean = p.iter().sum::<f64>() / reps as f64;
        let rms = (p.iter().map(|x| x * x).sum::<f64>() / reps as f64).sqrt();
        println!("{name}: mean pull {mean:.3}, rms pull {rms:.3}");
        assert!(mean.abs() < 0.5, "{name}: mean pull {mean}");
        assert!((0.7..1.35).contains(&rms), "{name}: rms pull {rms}");
    }
    // A large sample: d within 4 sigma, sigma ~ k / sqrt(N (k psi'(k) - 1)) / 2.
    let v = gamma_sample(6.0, 100_000, 7);
    let x = voronet::stats::fit::normalise(&v).unwrap();
    let h = Histogram::new(&x, 40).unwrap();
    let m = fit_kiang_mle(&x, &h).unwrap();
    let c = fit_kiang_chi2(&h).unwrap();
    let sigma = 0.5 * (6.0 / (1e5 * (6.0 * trigamma(6.0) - 1.0))).sqrt();
    assert!((m.sigma_d / sigma - 1.0).abs() < 0.02);
    assert!((m.d - 3.0).abs() < 4.0 * sigma, "mle d {}", m.d);
    assert!((c.d - 3.0).abs() < 4.0 * sigma, "chi2 d {}", c.d);
    // Too few cells for a chi^2 fit: a clear error, not a number.
    let e = analyse(&[1.0, 2.0, 1.5, 0.7, 1.1, 0.9], 40)
        .unwrap_err()
        .to_string();
    assert!(e.contains("6 cells") && e.contains("chi^2"), "{e}");
    let mo = moments(&x);
    assert!((mo.variance - 1.0 / 6.0).abs() < 4.0 * mo.variance_error);
}

#[test]
fn periodic_poisson_voronoi_volumes_against_the_literature() {
    // 1e5 periodic cells (~2-4 s). Literature: var(V/<V>) = 0.1790 (Kumar et al. 1992), i.e. a
    // gamma of the same variance has c_k = 5.587, d = 2.793.
    let n = 100_000;
    let d = Domain::cube((n as f64).cbrt(), true).unwrap();
    let seeds = voronet::seeds::poisson(n, &d, 7);
    let (cells, _) = cell_statistics(&d, &seeds, &Options::default()).unwrap();
    let v: Vec<f64> = cells.iter().map(|c| c.volume).collect();
    let st = analyse(&v, 40).unwrap();
    let m = &st.moments;
    let k_lit = 1.0 / 0.1790;
    println!(
        "periodic {n}: var {:.5} +- {:.5}; c_k moments {:.4} +- {:.4}; mle {:.4} +- {:.4}; chi2 fit {:.4} +- {:.4}",
        m.variance,
        m.variance_error,
        m.shape_moments,
        m.shape_moments_error,
        st.kiang_mle.shape,
        st.kiang_mle.sigma_shape,
        st.kiang_free_chi2.shape,
        st.kiang_free_chi2.sigma_shape
    );
    println!(
        "chi2 (nbin 40): Kiang free {:.1} ({} dof), Kiang d=3 {:.1}, FN d=3 {:.1} ({} dof)",
        st.kiang_free_chi2.chi2.chi2,
        st.kiang_free_chi2.chi2.dof,
        st.kiang_d3.chi2,
        st.fn_d3.chi2,
        st.fn_d3.dof
    );
    // The moment shape 1/var agrees with the literature within 3 standard errors.
    assert!(
        (m.shape_moments - k_lit).abs() < 3.0 * m.shape_moments_error,
        "c_k {}",
        m.shape_moments
    );
    // MLE and min-chi^2 shapes agree with each other (same information) within 2 sigma ...
    let (a, b) = (&st.kiang_mle, &st.kiang_free_chi2);
    assert!((a.shape - b.shape).abs() < 2.0 * a.sigma_shape);
    // ... and sit below 1/var by 0.06-0.16: Poisson-Voronoi volumes are not exactly gamma
    // (measured gap 0.091-0.114 over five seeds at N = 1e5, scatter 0.009).
    let gap = m.shape_moments - a.shape;
    assert!((0.06..0.16).contains(&gap), "moment - MLE shape gap {gap}");
    // The best gamma is still rejected at this N (chi^2 ~ 100-130 on 34 dof measured) and both
    // fixed laws are far worse (chi^2 430-730 measured): ordering free < {d=3, FN}.
    assert!(b.chi2.chi2 < 200.0 && b.chi2.log10_p_value < -3.0);
    assert!(st.kiang_d3.chi2 > 2.0 * b.chi2.chi2 && st.fn_d3.chi2 > 2.0 * b.chi2.chi2);
}

#[test]
fn large_void_probabilities_both_readings() {
    let p = ratio_probabilities(3.0, 2.75).unwrap();
    assert_eq!(p.as_diameter.x, 27.0);
    assert!(p.as_diameter.sf_fn < p.as_volume.sf_fn);
    let (r_paper, r_h) = eridanus_ratios(0.623);
    assert!((r_paper - 11.111_111_111_111_11).abs() < 1e-12);
    assert!((r_h - 6.922_222_222_222_22).abs() < 1e-12);
    let e = ratio_probabilities(r_paper, 2.75).unwrap();
    // x = 1371.74: the survival probability underflows f64; its log10 does not. FN tail:
    // log10 Q(5, 5x) = (-5x + 4 ln(5x) - ln 24 + ln(1 + 3/(5x) + ...)) / ln 10.
    assert_eq!(e.as_diameter.sf_fn, 0.0);
    let y = 5.0 * e.as_diameter.x;
    let approx = (-y + 4.0 * y.ln() - 24f64.ln() + (1.0 + 4.0 / y + 12.0 / (y * y)).ln())
        / std::f64::consts::LN_10;
    assert!((e.as_diameter.log10_sf_fn - approx).abs() < 1e-6);
    // Expected count = cells x probability.
    let (cells, le) = expected_count(1e10, 1e5, -3.0).unwrap();
    assert!((cells - 1e5).abs() < 1e-6 && (le - 2.0).abs() < 1e-12);
    assert!(expected_count(-1.0, 1.0, 0.0).is_err());
    assert!(ratio_probabilities(0.0, 2.75).is_err() && ratio_probabilities(2.0, -1.0).is_err());
}

#[test]
fn cell_selection_is_explicit() {
    let d = Domain::cube(1.0, false).unwrap();
    let seeds = voronet::seeds::poisson(2000, &d, 3);
    let t = Tessellation::new(&d, &seeds, &Options::default()).unwrap();
    let all = cell_volumes(&t, &seeds, false, &CellSelection::All).unwrap();
    assert_eq!(all.len(), 2000);
    assert!((all.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    let sel = CellSelection::default_for(&d, 1.2).unwrap();
    let int = cell_volumes(&t, &seeds, false, &sel).unwrap();
    // Interior cells: seeds in the central (1/1.2)^3 = 58% of the box, minus those reaching a
    // wall: between 50% and 58% of 2000 (measured 1,0xx).
    assert!(int.len() < 1160 && int.len() > 1000, "{}", int.len());
    assert!(cell_volumes(&t, &seeds, false, &CellSelection::Periodic).is_err());
    let dp = Domain::cube(1.0, true).unwrap();
    let tp = Tessellation::new(&dp, &seeds, &Options::default()).unwrap();
    assert_eq!(
        cell_volumes(&tp, &seeds, true, &CellSelection::Periodic)
            .unwrap()
            .len(),
        2000
    );
    assert!(cell_volumes(&tp, &seeds, true, &sel).is_err());
    // Bad CSV: file:line errors.
    let p = std::path::Path::new("cells.csv");
    assert!(
        parse_cell_volumes("id,x\n1,2\n", p)
            .unwrap_err()
            .to_string()
            .contains("cells.csv:1:")
    );
    let e = parse_cell_volumes("# h\nid,volume\n0,1\n1,-2\n", p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cells.csv:4:"), "{e}");
    assert_eq!(
        parse_cell_volumes("id,volume\n0,1\n1,2.5\n", p).unwrap(),
        vec![1.0, 2.5]
    );
}

fn voronet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_voronet"))
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn cli_volumes_fresh_and_from_cells_file_agree() {
    let dir = std::env::temp_dir().join(format!("voronet-voids-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cells = dir.join("cells.csv");
    let st = voronet()
        .args([
            "tessellate",
            "--seeds",
            "3000",
            "--seed",
            "5",
            "--periodic",
            "--cells",
        ])
        .arg(&cells)
        .output()
        .unwrap();
    assert!(st.status.success());
    let a = json(
        &voronet()
            .args([
                "volumes",
                "--seeds",
                "3000",
                "--seed",
                "5",
                "--periodic",
                "--json",
            ])
            .output()
            .unwrap(),
    );
    let b = json(
        &voronet()
            .args(["volumes", "--json", "--cells"])
            .arg(&cells)
            .output()
            .unwrap(),
    );
    for key in [
        "cells",
        "nbin",
        "kiang_d_chi2",
        "kiang_d_mle",
        "chi2_kiang_free",
        "chi2_kiang_d3",
        "chi2_fn_d3",
        "mean",
        "variance",
    ] {
        let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
        // The CSV holds volumes to 17 significant digits ({:e}): equal to ~1e-12.
        assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(1.0),
            "{key}: {x} vs {y}"
        );
    }
    assert_eq!(a["cells"], 3000);
    // Bad file: file:line error, non-zero exit, no histogram written.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "id,volume\n0,1\n1,abc\n").unwrap();
    let hist = dir.join("h.csv");
    let out = voronet()
        .args(["volumes", "--cells"])
        .arg(&bad)
        .arg("--histogram")
        .arg(&hist)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.csv:3:"));
    assert!(!hist.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn cli_voids_reports_pdf_and_both_survival_readings() {
    let v = json(
        &voronet()
            .args(["voids", "--ratio", "3", "--kiang-d", "2.75", "--json"])
            .output()
            .unwrap(),
    );
    let fnl = VolumeLaw::FerencNeda { d: 3.0 };
    assert!((v["pdf_fn"].as_f64().unwrap() - fnl.pdf(3.0)).abs() < 1e-18);
    assert!((v["sf_fn_volume"].as_f64().unwrap() - fnl.sf(3.0)).abs() < 1e-18);
    assert!((v["sf_fn_diameter"].as_f64().unwrap() - fnl.sf(27.0)).abs() < 1e-60);
    for k in ["pdf_kiang", "sf_kiang_volume", "sf_kiang_diameter"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
        let l = v[format!("log10_{k}")].as_f64().unwrap();
        assert!(
            (10f64.powf(l) / v[k].as_f64().unwrap() - 1.0).abs() < 1e-9,
            "{k}"
        );
    }
    let e = json(
        &voronet()
            .args(["voids", "--ratio", "11.111111111111111", "--json"])
            .output()
            .unwrap(),
    );
    assert_eq!(e["sf_fn_diameter"].as_f64().unwrap(), 0.0);
    assert!(e["log10_sf_fn_diameter"].as_f64().unwrap() < -2900.0);
    let out = voronet().args(["voids", "--ratio", "-1"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("ratio"));
}

#[test]
fn paper_section_quick_writes_table_and_figures() {
    let dir = std::env::temp_dir().join(format!("voronet-voids-paper-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ctx = voronet::paper::PaperContext::new(dir.clone(), 1, true, false);
    let mut r = voronet::paper::Report::default();
    let s = voronet::paper::sections()
        .into_iter()
        .find(|s| s.key == "voids")
        .unwrap();
    (s.run)(&ctx, &mut r).unwrap();
    for f in ["gamma_kiang_6", "gamma_rumeni", "confronto"] {
        for ext in ["png", "svg"] {
            assert!(
                dir.join(format!("{f}.{ext}")).metadata().unwrap().len() > 1000,
                "{f}.{ext}"
            );
        }
    }
    assert!(r.markdown.contains("1778") && r.markdown.contains("1.47e-18"));
    let n = &r.numbers["voids"];
    assert!(n["statistics"]["cells"].as_u64().unwrap() > 5000);
    // The lattice column: quick lattice of 60 points per axis on the same seeds.
    let l = &n["lattice"];
    assert_eq!(l["pixels"], 60);
    assert!(!r.markdown.contains("not done (issue 3)"));
    let inside = &l["inside_cube"];
    let (vl, ve) = (
        inside["statistics_lattice"]["moments"]["variance"]
            .as_f64()
            .unwrap(),
        inside["statistics_exact"]["moments"]["variance"]
            .as_f64()
            .unwrap(),
    );
    // Same cells; at 2.6 spacings per mean cell size (5830 / 2236 km/s) the rms volume error
    // extrapolates to (5 / 2.6)^2 3.7e-2 = 0.14 from docs/lattice.md (pixels 25: ~5 spacings,
    // 3.7e-2; error ~ spacing^2): allow < 0.25. |dvar| <~ 2 sqrt(<x^4>) rms (see
    // lattice_volume_statistics_agree_with_exact_ones), sqrt(<x^4>) ~ 1.6.
    let rms = inside["volume_rel_err_rms"].as_f64().unwrap();
    assert!(rms < 0.25, "rms {rms}");
    assert!((vl - ve).abs() < 3.3 * rms, "{vl} vs {ve}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Lattice volumes of a small walled network (1728 seeds in a cube of side 1.2, lattice over
/// the central unit cube, ~10 cells across) at 100 points per axis (~10 spacings per cell).
#[test]
fn lattice_volume_statistics_agree_with_exact_ones() {
    use voronet::lattice::crosscheck::cells_inside;
    use voronet::volumes::{lattice_run, lattice_volumes};
    let seeded = Domain::new([-0.6; 3], [0.6; 3], false).unwrap();
    let analysis = Domain::new([-0.5; 3], [0.5; 3], false).unwrap();
    let seeds = voronet::seeds::poisson(1728, &seeded, 11);
    let t = Tessellation::new(&seeded, &seeds, &Options::default()).unwrap();
    let pixels = 100;
    let run = lattice_run(&seeded, &analysis, &seeds, pixels, None).unwrap();
    // Every lattice point is labelled once.
    assert_eq!(run.counts.iter().sum::<u64>(), (pixels as u64).pow(3));
    let mask = cells_inside(&t, run.lattice.lo, run.lattice.hi());
    let (ids, lat) = lattice_volumes(&run, Some(&mask)).unwrap();
    let (seen_ids, seen) = lattice_volumes(&run, None).unwrap();
    assert!(ids.iter().all(|i| seen_ids.contains(i)) && seen.len() > lat.len());
    let exact: Vec<f64> = ids.iter().map(|&i| t.cells[i].volume).collect();
    let rel: Vec<f64> = lat.iter().zip(&exact).map(|(l, e)| l / e - 1.0).collect();
    let rms = (rel.iter().map(|e| e * e).sum::<f64>() / rel.len() as f64).sqrt();
    let (sl, se) = (analyse(&lat, 40).unwrap(), analyse(&exact, 40).unwrap());
    eprintln!(
        "{} inside / {} seen cells; rms rel. volume error {rms:.3e}; var {:.5} / {:.5} (+- {:.5}); \
         d_mle {:.4} / {:.4} (+- {:.4}); seen var {:.4}",
        lat.len(),
        seen.len(),
        sl.moments.variance,
        se.moments.variance,
        se.moments.variance_error,
        sl.kiang_mle.d,
        se.kiang_mle.d,
        se.kiang_mle.sigma_d,
        analyse(&seen, 40).unwrap().moments.variance
    );
    // Discretisation error at ~10 spacings per mean cell size (0.1 / 0.0101): docs/lattice.md
    // measures rms 6.9e-3 at the same resolution (200 seeds, pixels 50); allow 2x (33 cells there).
    assert!(rms < 1.4e-2, "rms relative volume error {rms}");
    // var_L - var_E = mean(x_E^2 ((x_L/x_E)^2 - 1)) <= sqrt(mean x_E^4) rms((x_L/x_E)^2 - 1)
    // (Cauchy-Schwarz; x normalised by each sample's mean). With x_L/x_E = (1+e)/(1+e_mean),
    // rms(...) <= 2 (rms e + |e_mean|) to first order (2.05 covers the second): the tolerance.
    let (ml, me) = (
        lat.iter().sum::<f64>() / lat.len() as f64,
        exact.iter().sum::<f64>() / exact.len() as f64,
    );
    let m4 = exact.iter().map(|v| (v / me).powi(4)).sum::<f64>() / exact.len() as f64;
    let bound = 2.05 * m4.sqrt() * (rms + (ml / me - 1.0).abs());
    let dv = (sl.moments.variance - se.moments.variance).abs();
    assert!(dv <= bound, "var difference {dv} above the bound {bound}");
    // The discretisation shift is small against the statistical errors at this N, so the
    // fits on lattice volumes are as informative as on exact ones (measured: see docs/voids.md).
    assert!(dv < 0.5 * se.moments.variance_error, "var shift {dv}");
    let dd = (sl.kiang_mle.d - se.kiang_mle.d).abs();
    assert!(dd < 0.5 * se.kiang_mle.sigma_d, "d shift {dd}");
}

#[test]
fn cli_volumes_lattice() {
    let base = [
        "volumes",
        "--seeds",
        "1728",
        "--seed",
        "3",
        "--side",
        "1.2",
        "--amplify",
        "1.2",
    ];
    let a = json(
        &voronet()
            .args(base)
            .args(["--lattice", "40", "--json"])
            .output()
            .unwrap(),
    );
    for key in [
        "cells",
        "nbin",
        "kiang_d_chi2",
        "kiang_d_mle",
        "chi2_kiang_free",
        "chi2_kiang_d3",
        "chi2_fn_d3",
        "mean",
        "variance",
    ] {
        assert!(a[key].is_number(), "{key} missing: {a}");
    }
    // Normalised volumes have mean 1 to rounding.
    assert!((a["mean"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(a["lattice"]["pixels"], 40);
    assert_eq!(a["lattice"]["cells"], "Seen");
    assert_eq!(a["lattice"]["cells_used"], a["cells"]);
    let b = json(
        &voronet()
            .args(base)
            .args(["--lattice", "40", "--lattice-cells", "inside", "--json"])
            .output()
            .unwrap(),
    );
    assert_eq!(b["lattice"]["cells"], "Inside");
    assert!(b["cells"].as_u64().unwrap() < a["cells"].as_u64().unwrap());
    // Bad pixel count: rejected before the seeds are even drawn (5e6 seeds would take
    // minutes to tessellate), no output file.
    let hist = std::env::temp_dir().join(format!("voronet-vl-{}.csv", std::process::id()));
    let t0 = std::time::Instant::now();
    let out = voronet()
        .args([
            "volumes",
            "--seeds",
            "5000000",
            "--side",
            "1",
            "--lattice",
            "1",
        ])
        .arg("--histogram")
        .arg(&hist)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("invalid --lattice 1"), "{e}");
    assert!(t0.elapsed().as_secs_f64() < 5.0);
    assert!(!hist.exists());
    // A periodic box has no lattice cube.
    let out = voronet()
        .args([
            "volumes",
            "--seeds",
            "100",
            "--side",
            "1",
            "--periodic",
            "--lattice",
            "20",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
}
