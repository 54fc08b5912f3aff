//! The survey mock (`surveys::mock`) and `voronet simulate survey`: galaxies lie in the
//! footprint and in their shell, the per-shell counts follow the data's N(z), the sky fraction of
//! a known footprint, thread-count independence, the comparison's chi^2, and bad input.
//!
//! The synthetic survey: 4000 galaxies with p(z) ~ z^2 on [0.01, 0.03] (30-90 Mpc/h), a footprint
//! of randoms uniform on the polar cap Dec >= 25 deg, cells of 20 Mpc/h (a network of ~6,400
//! seeds), so each mock takes well under a second.

use rand::{Rng, SeedableRng};
use std::path::PathBuf;
use std::process::Command;
use voronet::sampling::Thickness;
use voronet::surveys::mock::{self, MockParams};

const CAP_DEC: f64 = 25.0;

fn data_z(n: usize, seed: u64) -> Vec<f64> {
    let mut r = rand_pcg::Pcg64::seed_from_u64(seed);
    let (a, b) = (0.01f64.powi(3), 0.03f64.powi(3));
    (0..n)
        .map(|_| (a + (b - a) * r.random::<f64>()).cbrt())
        .collect()
}

/// Directions uniform on the cap Dec >= dec0 (uniform in RA and sin Dec).
fn cap(n: usize, dec0: f64, seed: u64) -> Vec<(f64, f64)> {
    let mut r = rand_pcg::Pcg64::seed_from_u64(seed);
    let s0 = dec0.to_radians().sin();
    (0..n)
        .map(|_| {
            let s = s0 + (1.0 - s0) * r.random::<f64>();
            (360.0 * r.random::<f64>(), s.asin().to_degrees())
        })
        .collect()
}

/// Test parameters: 20 Mpc/h cells, a 30 x 94 mask (14.6 deg^2 pixels: about 33 of the 12,000
/// cap randoms per pixel, so an interior pixel is empty with probability e^-33).
/// Dec of the lower edge of the mask row (of `rows`) holding the cap's edge.
fn edge_row_dec(rows: usize) -> f64 {
    let w = 2.0 / rows as f64;
    let k = ((CAP_DEC.to_radians().sin() + 1.0) / w).floor();
    (-1.0 + k * w).asin().to_degrees()
}

fn params(seed: u64) -> MockParams {
    MockParams {
        cell_diameter: 20.0,
        mask_rows: 30,
        ..MockParams::new(seed)
    }
}

#[test]
fn galaxies_lie_in_the_footprint_and_their_shell() {
    let zs = data_z(4000, 1);
    let fp = cap(12_000, CAP_DEC, 2);
    let m = mock::simulate(&zs, &fp, &params(3)).unwrap();
    assert_eq!(m.stats.galaxies, 4000);
    assert_eq!(m.stats.like_galaxies, 4000);
    assert_eq!(m.counts.iter().sum::<usize>(), 4000);
    assert!(m.dropped_shells.is_empty() && m.law_mass_dropped == 0.0);
    // Shells: 0.001 wide over the data's range (20 shells).
    assert_eq!(m.z_edges.len(), 21);
    let per_z = m.params.scale.per_z;
    let mut i = 0;
    for (k, &n) in m.counts.iter().enumerate() {
        let (a, b) = (m.z_edges[k] * per_z, m.z_edges[k + 1] * per_z);
        for g in &m.galaxies[i..i + n] {
            let r = g.pos.iter().map(|x| x * x).sum::<f64>().sqrt();
            // The sampler's exact boundary test, in floating point (1e-12 relative).
            assert!(
                r >= a * (1.0 - 1e-12) && r <= b * (1.0 + 1e-12),
                "shell {k}: r {r}"
            );
            assert!(m.mask.contains(g.pos), "{g:?} outside the mask");
            assert!((g.z - r / per_z).abs() < 1e-15);
            // Equatorial axes: lon is RA, lat is Dec; the cap's mask starts at its edge row.
            assert!(g.lat >= edge_row_dec(30) - 1e-9, "{g:?}");
        }
        i += n;
    }
    // Thick faces (sigma = 1 Mpc/h): the galaxies still lie in the mask and in the data's z
    // range (those moved out were redrawn), with the same total.
    let p = MockParams {
        thickness: Some(Thickness::new(1.0).unwrap()),
        ..params(3)
    };
    let t = mock::simulate(&zs, &fp, &p).unwrap();
    assert_eq!(t.galaxies.len(), 4000);
    assert!(t.redrawn > 0 && t.redraw_rounds >= 1);
    let (lo, hi) = (t.z_edges[0], t.z_edges[t.z_edges.len() - 1]);
    for g in &t.galaxies {
        assert!(t.mask.contains(g.pos));
        assert!(g.z >= lo && g.z <= hi);
    }
    // The offsets are along the normals: the galaxies are not on the thin mock's points.
    assert!(t.galaxies[0].pos != m.galaxies[0].pos);
}

#[test]
fn shell_counts_follow_the_data() {
    // The mock's counts are a multinomial draw of the data's total with the data's shell
    // frequencies: Pearson's chi^2 against N p_k has K - 1 degrees of freedom. Significance
    // 1e-3 (the run is deterministic; this seed passes, and a mock that ignored the data's
    // N(z), e.g. uniform in volume, gives chi^2 ~ 10^2-10^3 here).
    let zs = data_z(4000, 11);
    let fp = cap(12_000, CAP_DEC, 12);
    let m = mock::simulate(&zs, &fp, &params(13)).unwrap();
    let n = m.counts.iter().sum::<usize>() as f64;
    let total: f64 = m.data_counts.iter().sum();
    let mut chi2 = 0.0;
    let mut k_used = 0;
    for (c, d) in m.counts.iter().zip(&m.data_counts) {
        if *d > 0.0 {
            let e = n * d / total;
            chi2 += (*c as f64 - e).powi(2) / e;
            k_used += 1;
        }
    }
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    let crit = ChiSquared::new((k_used - 1) as f64)
        .unwrap()
        .inverse_cdf(1.0 - 1e-3);
    assert!(chi2 < crit, "chi2 {chi2} >= {crit} ({k_used} shells)");
    // The galaxies' own redshifts fall in the shells as counted.
    let h = voronet::surveys::histogram_mass(
        &m.galaxies.iter().map(|g| g.z).collect::<Vec<_>>(),
        &m.z_edges,
    );
    let mismatched: f64 = h
        .iter()
        .zip(&m.counts)
        .map(|(a, &b)| (a - b as f64).abs())
        .sum();
    // Only a galaxy exactly on a shell edge (to rounding) could be binned in the next shell.
    assert!(mismatched <= 2.0, "{h:?} vs {:?}", m.counts);
    // The medians agree within the sampling error of a median (~ 1.25 sd / sqrt(n): sd of
    // z^2 on [0.01, 0.03] is 0.0043, so 1e-4; 5 of those).
    assert!(
        (m.stats.z_median - m.stats.like_z_median).abs() < 5e-4,
        "{:?}",
        m.stats
    );
}

#[test]
fn sky_fraction_of_a_polar_cap() {
    // The cap Dec >= 25 deg covers (1 - sin 25 deg) / 2 = 0.28869 of the sky. The mask's rows
    // are bands of equal width 2 / rows in sin(Dec): the rows wholly inside the cap are in (an
    // interior pixel is empty with probability e^-33), the row holding the edge is in too (it
    // holds randoms in each pixel unless the cap covers a sliver of it), so the mask's fraction
    // lies in [true - 1/rows, true + 1/rows] and, here, is that of the rows from the edge row up.
    let fp = cap(12_000, CAP_DEC, 21);
    let p = params(1);
    let mask = mock::footprint_mask(&fp, &p).unwrap();
    let truth = (1.0 - CAP_DEC.to_radians().sin()) / 2.0;
    let f = mask.sky_fraction();
    assert!((f - truth).abs() <= 1.0 / 30.0, "{f} vs {truth}");
    let edge_row = ((CAP_DEC.to_radians().sin() + 1.0) / 2.0 * 30.0).floor();
    let rows_up = (30.0 - edge_row) / 30.0;
    assert!((f - rows_up).abs() < 1e-12, "{f} vs rows {rows_up}");
    // The mock reports the same, and every random lies in the mask.
    let m = mock::simulate(&data_z(500, 4), &fp, &p).unwrap();
    assert_eq!(m.stats.sky_fraction, f);
    assert_eq!(m.footprint_directions, fp.len());
    // The default mask (1.011 deg^2 pixels) holds 1.17 of these randoms per pixel: a fraction
    // e^-1.17 = 0.31 of the cap's pixels are holes, so its fraction is about 0.69 of the cap's
    // (binomial spread over ~10^4 pixels: 0.5 %). The default suits ~13 randoms per deg^2.
    let fine = mock::footprint_mask(&fp, &MockParams::new(1)).unwrap();
    let ratio = fine.sky_fraction() / truth;
    assert!(ratio > 0.62 && ratio < 0.76, "{ratio}");
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let zs = data_z(3000, 31);
    let fp = cap(12_000, CAP_DEC, 32);
    let p = MockParams {
        thickness: Some(Thickness::new(1.5).unwrap()),
        ..params(33)
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| mock::simulate(&zs, &fp, &p).unwrap())
    };
    let (a, b) = (run(1), run(2));
    // Positions, redshifts and faces (the magnitude is NaN: no photometry in a mock).
    let key = |m: &mock::MockResult| -> Vec<([f64; 3], f64, u32)> {
        m.galaxies.iter().map(|g| (g.pos, g.z, g.face)).collect()
    };
    assert_eq!(a.galaxies.len(), 3000);
    assert!(key(&a) == key(&b), "1 and 2 threads differ");
    assert_eq!(a.counts, b.counts);
    assert_eq!(a.pilot_hits, b.pilot_hits);
    // A different seed gives a different mock.
    let c = mock::simulate(&zs, &fp, &MockParams { seed: 34, ..p }).unwrap();
    assert!(key(&a) != key(&c));
}

#[test]
fn chi2_of_identical_and_shifted_xi() {
    use voronet::correlation::estimators::XiBin;
    let bin = |r: f64, xi: f64, e: f64| XiBin {
        rmin: r * 0.9,
        rmax: r * 1.1,
        r,
        dd: 0.0,
        dr: None,
        rr: 1.0,
        xi,
        xi_err_poisson: e,
        xi_err_jack: Some(e),
    };
    let data: Vec<XiBin> = [0.5, 2.0, 20.0, 80.0]
        .iter()
        .map(|&r| bin(r, 1.0 / r, 0.1))
        .collect();
    let c = mock::chi2(&data, &data, 1.0, 50.0).unwrap();
    assert_eq!((c.chi2, c.bins), (0.0, 2));
    // Shifted by one error in each of the two bins inside 1-50: chi2 = 2; with the mock's own
    // errors added in quadrature (equal errors): 2 / 2 = 1.
    let shifted: Vec<XiBin> = data.iter().map(|b| bin(b.r, b.xi + 0.1, 0.1)).collect();
    let c = mock::chi2(&shifted, &data, 1.0, 50.0).unwrap();
    assert!((c.chi2 - 2.0).abs() < 1e-12 && (c.chi2_both - 1.0).abs() < 1e-12);
    assert!(mock::chi2(&data[..3], &data, 1.0, 50.0).is_err());
    assert!(mock::chi2(&data, &data, 100.0, 200.0).is_err());
}

#[test]
fn bad_input_is_an_error() {
    let zs = data_z(500, 41);
    let fp = cap(12_000, CAP_DEC, 42);
    let p = params(1);
    // An empty footprint: no directions, or no pixel with enough randoms.
    let e = mock::simulate(&zs, &[], &p).unwrap_err().to_string();
    assert!(e.contains("empty footprint"), "{e}");
    let sparse = MockParams {
        mask_min_randoms: 100_000,
        ..params(1)
    };
    let e = mock::simulate(&zs, &fp, &sparse).unwrap_err().to_string();
    assert!(e.contains("empty footprint"), "{e}");
    // Data without redshifts (NaN, or z <= 0), or a single redshift value.
    let e = mock::simulate(&[f64::NAN; 10], &fp, &p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("redshift"), "{e}");
    assert!(mock::simulate(&[0.0, -0.1], &fp, &p).is_err());
    assert!(mock::simulate(&[0.02, 0.02, 0.02], &fp, &p).is_err());
    // Parameters.
    for bad in [0.0, -3.0, f64::NAN] {
        let q = MockParams {
            cell_diameter: bad,
            ..params(1)
        };
        assert!(mock::simulate(&zs, &fp, &q).is_err());
    }
    // A network too large to build is refused before any work.
    let q = MockParams {
        cell_diameter: 0.5,
        ..params(1)
    };
    let e = mock::simulate(&zs, &fp, &q).unwrap_err().to_string();
    assert!(e.contains("seeds"), "{e}");
    assert!(Thickness::new(0.0).is_err());
}

// ---------------------------------------------------------------------------------------------
// The command line.

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voronet-mock-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A zcat file of the synthetic survey (directions inside the cap) and its randoms file.
fn write_survey(dir: &std::path::Path, n: usize) -> (String, String) {
    let zs = data_z(n, 51);
    let dirs = cap(n, CAP_DEC, 52);
    let mut data = String::new();
    for (z, (ra, dec)) in zs.iter().zip(&dirs) {
        data.push_str(&format!("{ra:.6} {dec:.6} {z:.6} 1 1\n"));
    }
    let mut rand = String::new();
    for (k, (ra, dec)) in cap(12_000, CAP_DEC, 53).iter().enumerate() {
        rand.push_str(&format!("{ra:.5} {dec:.5} {}\n", k % 10));
    }
    let (d, r) = (dir.join("zcat.dat"), dir.join("randoms.ijack"));
    std::fs::write(&d, data).unwrap();
    std::fs::write(&r, rand).unwrap();
    (d.display().to_string(), r.display().to_string())
}

fn voronet(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_voronet"))
        .args(args)
        .output()
        .expect("voronet runs")
}

#[test]
fn cli_writes_the_catalog_manifest_and_json() {
    let dir = tmpdir("ok");
    let (d, r) = write_survey(&dir, 3000);
    let out = dir.join("out");
    let o = voronet(&[
        "simulate",
        "survey",
        "--like",
        &d,
        "--format",
        "zcat",
        "--footprint",
        &r,
        "--out",
        out.to_str().unwrap(),
        "--seed",
        "5",
        "--cell-diameter",
        "20",
        "--mask-rows",
        "30",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "galaxies",
        "z_median",
        "like_galaxies",
        "like_z_median",
        "sky_fraction",
    ] {
        assert!(j[k].is_number(), "{k} missing in {j}");
    }
    assert_eq!(j["galaxies"], 3000);
    assert_eq!(j["like_galaxies"], 3000);
    let truth = (1.0 - CAP_DEC.to_radians().sin()) / 2.0;
    assert!((j["sky_fraction"].as_f64().unwrap() - truth).abs() < 1.0 / 30.0);
    let csv = std::fs::read_to_string(out.join("survey_mock.csv")).unwrap();
    assert!(
        csv.contains("cell_diameter_mpc_h"),
        "parameters in the header"
    );
    // 3000 rows after the header lines and the column row.
    let rows = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .count()
        .saturating_sub(1);
    assert_eq!(rows, 3000);
    assert!(out.join("survey_mock.fits").is_file());
    let man: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(man["command"], "simulate survey");
    assert_eq!(man["parameters"]["seed"], 5);
    // The same seed gives the same catalog.
    let out2 = dir.join("out2");
    let o2 = voronet(&[
        "simulate",
        "survey",
        "--like",
        &d,
        "--format",
        "zcat",
        "--footprint",
        &r,
        "--out",
        out2.to_str().unwrap(),
        "--seed",
        "5",
        "--cell-diameter",
        "20",
        "--mask-rows",
        "30",
        "--threads",
        "1",
    ]);
    assert!(o2.status.success());
    let body = |s: &str| -> String {
        s.lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(
        body(&csv),
        body(&std::fs::read_to_string(out2.join("survey_mock.csv")).unwrap())
    );
}

#[test]
fn cli_bad_input_fails_without_files() {
    let dir = tmpdir("bad");
    let (d, r) = write_survey(&dir, 500);
    let empty = dir.join("empty.ijack");
    std::fs::write(&empty, "").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        // An empty footprint file.
        (
            vec![
                "--like".into(),
                d.clone(),
                "--format".into(),
                "zcat".into(),
                "--footprint".into(),
                empty.display().to_string(),
            ],
            "footprint",
        ),
        // A --like file without redshifts (the randoms read as a random catalog).
        (
            vec![
                "--like".into(),
                r.clone(),
                "--format".into(),
                "zcat-randoms".into(),
                "--footprint".into(),
                r.clone(),
            ],
            "redshift",
        ),
        // A bad thickness.
        (
            vec![
                "--like".into(),
                d.clone(),
                "--format".into(),
                "zcat".into(),
                "--footprint".into(),
                r.clone(),
                "--sigma=-1".into(),
            ],
            "sigma",
        ),
    ];
    for (k, (args, word)) in cases.iter().enumerate() {
        let out = dir.join(format!("out{k}"));
        let mut a: Vec<String> = vec!["simulate".into(), "survey".into()];
        a.extend(args.iter().cloned());
        a.extend(["--out".into(), out.display().to_string()]);
        let refs: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
        let o = voronet(&refs);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "case {k} succeeded");
        assert!(err.to_lowercase().contains(word), "case {k}: {err}");
        let files: Vec<_> = std::fs::read_dir(&out)
            .map(|r| r.flatten().map(|e| e.file_name()).collect())
            .unwrap_or_default();
        assert!(files.is_empty(), "case {k} left {files:?}");
    }
}

/// The paper's section on the real SDSS zcat at quick size (9,156 galaxies, two mocks): 20 s,
/// hence ignored by default; run with
/// `cargo test --test surveys_mock -- --ignored --test-threads=1`. Then, with the data
/// directory pointed at an empty folder, the section says which files it needs.
#[test]
#[ignore]
fn paper_section_on_the_sdss_zcat_and_without_it() {
    use voronet::paper::{PaperContext, Report};
    let dir = tmpdir("paper");
    let ctx = PaperContext::new(dir.clone(), 1, true, false);
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/sdss-main-zcat/zcat.dat")
        .is_file()
        || std::env::var_os("VORONET_DATA").is_some();
    if data {
        let mut r = Report::default();
        voronet::paper::mock::run(&ctx, &mut r).unwrap();
        let n = &r.numbers["mock_sdss"];
        assert_eq!(
            n["rows"].as_array().unwrap().len(),
            4,
            "data, two mocks, null"
        );
        assert!(dir.join("mock_sdss_xi.png").is_file() && dir.join("mock_sdss_xi.csv").is_file());
        // The data's xi at the first bin (s = 1.12 Mpc/h) is far above 1 (about 14 in the full
        // sample); the thin-face mock's is below the data's.
        let d0 = n["rows"][0]["bins"][0]["xi"].as_f64().unwrap();
        let m0 = n["rows"][1]["bins"][0]["xi"].as_f64().unwrap();
        assert!(d0 > 3.0 && m0 < d0, "{d0} {m0}");
    } else {
        eprintln!("SDSS zcat absent: only the absent-data path is checked");
    }
    let empty = tmpdir("nodata");
    // SAFETY: this ignored test runs alone (--test-threads=1), no other thread reads the
    // environment meanwhile.
    unsafe { std::env::set_var("VORONET_DATA", &empty) };
    let mut r = Report::default();
    voronet::paper::mock::run(&ctx, &mut r).unwrap();
    assert!(r.markdown.contains("zcat.dat") && r.markdown.contains("sdss.org"));
    assert_eq!(r.numbers["mock_sdss"]["skipped"], "data absent");
    unsafe { std::env::remove_var("VORONET_DATA") };
}
