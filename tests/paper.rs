//! The paper reproduction runs end to end (quick sizes) and writes its report, numbers, figures.

#[test]
fn quick_paper_run_writes_report_numbers_and_figures() {
    let dir = std::env::temp_dir().join(format!("voronet-paper-{}", std::process::id()));
    let ctx = voronet::paper::PaperContext::new(dir.clone(), 1, true, false);
    let report = voronet::paper::run(&ctx).unwrap();
    for f in [
        "report.md",
        "numbers.json",
        "manifest.json",
        "engine_faces.png",
        "engine_statistics.csv",
        "voro_2df_cones.png",
        "voro_2df_cones_sel.png",
        "voro_2df_cones_lattice.png",
        "table4.csv",
        "table4_lattice.csv",
        "catalog.fits",
        "correlation_due.png",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    assert!(report.markdown.contains("The exact Voronoi network"));
    let numbers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("numbers.json")).unwrap()).unwrap();
    let s = &numbers["engine"]["paper_preset"]["summary"];
    let (tv, bv) = (
        s["total_volume"].as_f64().unwrap(),
        s["box_volume"].as_f64().unwrap(),
    );
    assert!(((tv - bv) / bv).abs() < 1e-12, "volume sum {tv} vs {bv}");
    // The periodic unit-density run (50,000 cells) is within 5 standard errors of Meijering's mean.
    let mf = numbers["engine"]["periodic"]["summary"]["mean_faces"]
        .as_f64()
        .unwrap();
    let lit = 2.0 + 48.0 * std::f64::consts::PI.powi(2) / 35.0;
    assert!((mf - lit).abs() < 5.0 * (11.1f64 / 50_000.0).sqrt(), "{mf}");
    // The simulated 2dFGRS (quick: 10,000 galaxies): the count, and z_ave near the paper's
    // 0.058 (the same N(z) law; 0.004 covers the smaller network's shell fluctuations).
    let tw = &numbers["surveys"]["twodf"];
    assert_eq!(tw["galaxies"], 10_000);
    assert!(
        (tw["z_ave"].as_f64().unwrap() - 0.058).abs() < 0.004,
        "{}",
        tw["z_ave"]
    );
    // The all-sky simulation runs when the shared 2MRS is present.
    if std::path::Path::new("../shared/data/2mrs-ned/allgalaxies_indexed.txt").is_file() {
        for f in [
            "mix_rc3.png",
            "noavoid_rc3.png",
            "rc3_radio.png",
            "table5.csv",
        ] {
            assert!(dir.join(f).exists(), "{f} missing");
        }
        let a = &numbers["surveys"]["allsky"];
        assert_eq!(a["galaxies"], a["like_galaxies"]);
    } else {
        eprintln!("skipped the all-sky checks: ../shared/data/2mrs-ned absent");
    }
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["command"], "paper");
    std::fs::remove_dir_all(&dir).unwrap();
}
