//! Integration tests of the photometry: MLE bias on synthetic samples (independent sampler),
//! the synthetic flux-limited catalog against the closed-form distributions, the paper's
//! numbers, the readers on fixtures, the CLI and the paper section.

use rand::SeedableRng;
use rand_distr::{Distribution, Gamma};
use std::path::Path;
use std::process::Command;
use voronet::catalog::photometric::{Format, read_catalog};
use voronet::photometry::mle::{band_mle, zcrit_mle, zcrit_mle_paper};
use voronet::photometry::nz::{band_counts_below, z_crit};
use voronet::photometry::synthetic::{SyntheticSpec, flux_limited_catalog, single_flux_redshifts};
use voronet::photometry::{Lf, PhotometricSetup};

fn setup() -> (PhotometricSetup, Lf, Lf) {
    let c = PhotometricSetup::default();
    let (s, m) = Lf::paper_presets(&c).unwrap();
    (c, s, m)
}

/// Kolmogorov-Smirnov distance of a sample from a CDF.
fn ks(mut xs: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = xs.len() as f64;
    xs.iter()
        .enumerate()
        .map(|(i, &x)| {
            let f = cdf(x);
            (f - i as f64 / n).abs().max((f - (i + 1) as f64 / n).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn corrected_mle_is_unbiased_and_the_papers_is_not() {
    // Samples from the model drawn with rand_distr's Gamma (independent of our incomplete
    // gamma): Schechter x = z^2/z_crit^2 ~ Gamma(alpha + 5/2); M-L u = (z/z_crit)^(2/a) ~
    // Gamma(c + 3a/2). The relative s.d. of the estimate is (p/2) / sqrt(k n) with p = 1
    // (Schechter) or a (M-L), k the Gamma shape; we demand |bias| < 5 s.d. for ours, and the
    // paper's within 5 s.d. of its predicted bias 1/ratio - 1 and more than 10 s.d. from 0.
    let (c, s, m) = setup();
    let f = c.flux(15.65).unwrap();
    let n = 20_000;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    for (lf, k, p) in [(s, -1.19f64 + 2.5, 1.0f64), (m, 0.1 + 1.95, 1.3)] {
        let zc = z_crit(&lf, &c, f).unwrap();
        let g = Gamma::new(k, 1.0).unwrap();
        let zs: Vec<f64> = (0..n)
            .map(|_| zc * g.sample(&mut rng).powf(p / 2.0))
            .collect();
        let sd = 0.5 * p / (k * n as f64).sqrt();
        let ours = zcrit_mle(&lf, &zs).unwrap() / zc - 1.0;
        let paper = zcrit_mle_paper(&lf, &zs).unwrap() / zc - 1.0;
        let ratio = zcrit_mle(&lf, &[1.0]).unwrap() / zcrit_mle_paper(&lf, &[1.0]).unwrap();
        assert!(ours.abs() < 5.0 * sd, "{}: bias {ours} (sd {sd})", lf.key());
        assert!(((1.0 + paper) * ratio - 1.0).abs() < 5.0 * sd);
        assert!(paper.abs() > 10.0 * sd, "{}: paper bias {paper}", lf.key());
    }
}

#[test]
fn single_flux_sampler_follows_the_model() {
    // KS distance of our inverse-CDF sampler from the Gamma CDF computed by rand_distr-free
    // closed form P(k, x) (statrs): D < 1.95 / sqrt(n) (0.1 % level).
    let (c, s, m) = setup();
    let f = c.flux(15.0).unwrap();
    let n = 4000;
    for (lf, k, p) in [(s, 1.31f64, 1.0f64), (m, 2.05, 1.3)] {
        let zc = z_crit(&lf, &c, f).unwrap();
        let zs = single_flux_redshifts(&lf, &c, f, n, 5).unwrap();
        let d = ks(zs, |z| {
            statrs::function::gamma::gamma_lr(k, (z / zc).powf(2.0 / p))
        });
        assert!(d < 1.95 / (n as f64).sqrt(), "{}: D = {d}", lf.key());
    }
}

#[test]
fn synthetic_catalog_has_the_model_distributions() {
    // Redshifts: KS against the closed-form cumulative N(< z) of the band; magnitudes: KS
    // against the Euclidean counts N(< m) ∝ 10^(0.6 m) (exact for a homogeneous population;
    // the z cuts 0.001..0.3 remove < 1e-6 of it for m <= 16.94). D < 1.95 / sqrt(n).
    let (c, s, m) = setup();
    let n = 3000;
    for lf in [s, m] {
        let spec = SyntheticSpec {
            lf,
            cosmo: c,
            mag_min: 14.0,
            mag_max: 16.94,
            z_min: 0.001,
            z_max: 0.3,
            n,
            seed: 3,
        };
        let cat = flux_limited_catalog(&spec).unwrap();
        let band = c.band(14.0, 16.94).unwrap();
        let lo = band_counts_below(&lf, &c, &band, 0.001).unwrap();
        let hi = band_counts_below(&lf, &c, &band, 0.3).unwrap();
        let dz = ks(cat.iter().map(|g| g.z).collect(), |z| {
            (band_counts_below(&lf, &c, &band, z).unwrap() - lo) / (hi - lo)
        });
        let dm = ks(cat.iter().map(|g| g.mag).collect(), |mm| {
            (10f64.powf(0.6 * (mm - 14.0)) - 1.0) / (10f64.powf(0.6 * 2.94) - 1.0)
        });
        let lim = 1.95 / (n as f64).sqrt();
        assert!(dz < lim && dm < lim, "{}: D_z = {dz}, D_m = {dm}", lf.key());
    }
}

#[test]
fn band_mle_recovers_l_star_from_a_flux_limited_band() {
    // The band model's MLE of z_crit(f_min) on 4000 synthetic galaxies of 15.0..16.0 mag:
    // within 5 % of the truth (7 s.d. of the single-flux estimator's 0.5/sqrt(1.31 n) = 0.7 %;
    // the band's spread in flux widens the band estimator's own s.d.).
    let (c, s, _) = setup();
    let spec = SyntheticSpec {
        lf: s,
        cosmo: c,
        mag_min: 15.0,
        mag_max: 16.0,
        z_min: 0.001,
        z_max: 0.3,
        n: 4000,
        seed: 9,
    };
    let zs: Vec<f64> = flux_limited_catalog(&spec)
        .unwrap()
        .iter()
        .map(|g| g.z)
        .collect();
    let band = c.band(15.0, 16.0).unwrap();
    let (zc, zmax) = band_mle(&s, &c, &band, &zs, (0.001, 0.3)).unwrap();
    let truth = z_crit(&s, &c, band.f_min).unwrap();
    assert!((zc / truth - 1.0).abs() < 0.05, "{zc} vs {truth}");
    let zmax_truth = voronet::photometry::zmax::zpos_max_band(&s, &c, &band).unwrap();
    assert!((zmax / zmax_truth - 1.0).abs() < 0.05);
}

#[test]
fn readers_on_fixtures() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let csv = read_catalog(&dir.join("photometry_sample.csv"), Format::Csv).unwrap();
    assert_eq!(csv.rows.len(), 40);
    assert!(
        csv.rows
            .iter()
            .all(|r| r.mag.is_some_and(|m| (15.0..=16.0).contains(&m)))
    );
    let two = read_catalog(&dir.join("2dfgrs_sample.txt"), Format::TwoDf).unwrap();
    // 5 sources: one with z_helio = 0 (quality 1) and one of quality 2 are unreliable.
    assert_eq!((two.rows.len(), two.unreliable), (3, 2));
    assert_eq!(two.rows[0].z, 0.031498);
    assert_eq!(two.rows[0].mag, Some(15.401));
    let missing = read_catalog(&dir.join("no-such-file.csv"), Format::Csv);
    assert!(
        missing
            .unwrap_err()
            .to_string()
            .contains("no-such-file.csv")
    );
}

fn voronet(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_voronet"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (ok, out, err) = voronet(args);
    assert!(ok, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn cli_reproduces_the_papers_numbers() {
    // 15.65 mag -> 59253 L_sun/Mpc^2 (paper) within 0.05 %; band maximum near 0.03
    // (+- 0.005, the paper's one-digit precision); complete for z <= 0.0442 (+- 5e-5).
    let v = json(&["photometry", "flux", "--mag", "15.65", "--json"]);
    assert!((v["flux"].as_f64().unwrap() / 59253.0 - 1.0).abs() < 5e-4);
    let v = json(&[
        "photometry",
        "zmax",
        "--mag-min",
        "15.27",
        "--mag-max",
        "15.65",
        "--json",
    ]);
    for k in ["z_pos_max_schechter", "z_pos_max_ml"] {
        assert!((v[k].as_f64().unwrap() - 0.03).abs() < 0.005, "{k}: {v}");
    }
    assert!(v["flux_min"].as_f64().unwrap() < v["flux_max"].as_f64().unwrap());
    let v = json(&[
        "photometry",
        "completeness",
        "--mag-limit",
        "19.61",
        "--json",
    ]);
    assert!((v["z_complete"].as_f64().unwrap() - 0.0442).abs() < 5e-5);
    let fixture = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/photometry_sample.csv"
    );
    let v = json(&["photometry", "mle", "--catalog", fixture, "--json"]);
    assert_eq!(v["n"], 40);
    let ratio =
        v["z_crit_schechter"].as_f64().unwrap() / v["z_crit_schechter_paper"].as_f64().unwrap();
    assert!((ratio - (1.19f64 / 1.31).sqrt()).abs() < 1e-12);
    let v = json(&[
        "photometry",
        "nz",
        "--mag-min",
        "15",
        "--mag-max",
        "16",
        "--json",
    ]);
    assert_eq!(v["rows"].as_array().unwrap().len(), 30);
}

#[test]
fn cli_bad_input_is_a_clear_error() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["photometry", "zmax", "--mag-min", "16", "--mag-max", "15"],
            "empty",
        ),
        (
            &[
                "photometry",
                "zmax",
                "--mag-min",
                "15",
                "--mag-max",
                "16",
                "--alpha",
                "-2.0",
            ],
            "alpha > -2",
        ),
        (&["photometry", "flux", "--mag", "15", "--h0", "-70"], "h0"),
        (
            &[
                "photometry",
                "completeness",
                "--abs-min",
                "-16",
                "--abs-max",
                "-22",
            ],
            "M_min",
        ),
        (
            &[
                "photometry",
                "mle",
                "--catalog",
                concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/fixtures/photometry_sample.csv"
                ),
                "--mag-min",
                "18",
                "--mag-max",
                "19",
            ],
            "no galaxy",
        ),
    ];
    for (args, needle) in cases {
        let (ok, _, err) = voronet(args);
        assert!(!ok, "{args:?} succeeded");
        assert!(
            err.contains("voronet: error:") && err.contains(needle),
            "{args:?}: {err}"
        );
    }
    // A CSV with a negative redshift names the file and line.
    let dir = std::env::temp_dir().join(format!("voronet-phot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "z,mag\n0.02,15.3\n-0.01,15.4\n").unwrap();
    let (ok, _, err) = voronet(&["photometry", "mle", "--catalog", bad.to_str().unwrap()]);
    assert!(!ok && err.contains("bad.csv:3"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cli_synth_then_mle_and_test_end_to_end() {
    // The photometric test without the 2dFGRS: synth writes catalogs, mle and test read them.
    // On 4000 galaxies of 15.27..15.65 mag the band MLE must recover the band maximum of the
    // generating Schechter law (0.03377) within 3.5 % (5 s.d. of 0.5 / sqrt(1.31 n) = 0.7 %).
    let dir = std::env::temp_dir().join(format!("voronet-phot-e2e-{}", std::process::id()));
    let path = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let (band, all) = (path("band.csv"), path("all.csv"));
    let v = json(&[
        "photometry",
        "synth",
        "--n",
        "4000",
        "--mag-min",
        "15.27",
        "--mag-max",
        "15.65",
        "--seed",
        "4",
        "--out",
        &band,
        "--json",
    ]);
    assert_eq!(v["n"], 4000);
    let v = json(&[
        "photometry",
        "mle",
        "--catalog",
        &band,
        "--mag-min",
        "15.27",
        "--mag-max",
        "15.65",
        "--json",
    ]);
    let zb = v["z_pos_max_schechter_band"].as_f64().unwrap();
    assert!((zb / 0.03377 - 1.0).abs() < 0.035, "{v}");
    json(&[
        "photometry",
        "synth",
        "--n",
        "3000",
        "--seed",
        "5",
        "--out",
        &all,
        "--json",
    ]);
    let out = path("figs");
    let v = json(&[
        "photometry",
        "test",
        "--catalog",
        &all,
        "--out",
        &out,
        "--json",
    ]);
    assert_eq!(v["bands"].as_array().unwrap().len(), 3);
    let out = Path::new(&out);
    assert!(out.join("zeta_max_flux.svg").exists() && out.join("maximum_flux.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn paper_section_quick_run_writes_figures_and_numbers() {
    let dir = std::env::temp_dir().join(format!("voronet-phot-paper-{}", std::process::id()));
    let ctx = voronet::paper::PaperContext::new(dir.clone(), 1, true, false);
    // Only this section (the full paper run also holds the other capabilities' sections).
    std::fs::create_dir_all(&dir).unwrap();
    let mut report = voronet::paper::Report::default();
    voronet::paper::photometry::run(&ctx, &mut report).unwrap();
    assert!(report.markdown.contains("up to z = 0.04418"));
    for stem in [
        "maximum_flux",
        "maximum_flux_2",
        "maximum_flux_all",
        "zeta_max_flux",
    ] {
        for ext in ["png", "svg", "csv"] {
            let name = format!("{stem}.{ext}");
            assert!(report.outputs.contains(&name), "{name} missing");
            assert!(std::fs::metadata(dir.join(&name)).unwrap().len() > 500);
        }
    }
    let p = &report.numbers["photometry"];
    assert!((p["flux_15_65"].as_f64().unwrap() / 59253.0 - 1.0).abs() < 5e-4);
    assert!((p["z_complete"].as_f64().unwrap() - 0.0442).abs() < 5e-5);
    // The synthetic catalog is drawn from the Schechter law: its chi^2 in the narrow band
    // must be compatible with the dof (within 5 sqrt(2 dof)).
    let b = &p["bands"][0];
    let (chi2, dof) = (
        b["chi2_schechter"].as_f64().unwrap(),
        b["dof"].as_f64().unwrap(),
    );
    assert!(
        (chi2 - dof).abs() < 5.0 * (2.0 * dof).sqrt(),
        "chi2 {chi2} on {dof}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
