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
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["command"], "paper");
    std::fs::remove_dir_all(&dir).unwrap();
}
